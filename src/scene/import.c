/* Mesh files through assimp: glTF 2.0, OBJ, PLY and whatever else assimp reads.
 * The only file that includes assimp. Node transforms are applied here (meshes are
 * instanced as the node tree says), materials map to ours, KHR_lights_punctual lights
 * become lights (their colour times intensity, candela or lux, converted to W/sr or W/m^2
 * at 683 lm/W: scene-format.md) and the first camera can become the scene's camera. */
#include "internal.h"

#include <assimp/cimport.h>
#include <assimp/light.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/base.h"

typedef struct mat4 { double m[4][4]; } mat4; /* row-major, as assimp's aiMatrix4x4 */

static mat4 from_ai(const struct aiMatrix4x4 *a)
{
    mat4 r = {{{a->a1, a->a2, a->a3, a->a4}, {a->b1, a->b2, a->b3, a->b4}, {a->c1, a->c2, a->c3, a->c4}, {a->d1, a->d2, a->d3, a->d4}}};
    return r;
}

static mat4 mul(const mat4 *a, const mat4 *b)
{
    mat4 r;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            double s = 0;
            for (int k = 0; k < 4; k++) s += a->m[i][k] * b->m[k][j];
            r.m[i][j] = s;
        }
    return r;
}

static void xform_point(const mat4 *m, const float p[3], float out[3])
{
    for (int i = 0; i < 3; i++) out[i] = (float)(m->m[i][0] * p[0] + m->m[i][1] * p[1] + m->m[i][2] * p[2] + m->m[i][3]);
}

static void xform_dir(const mat4 *m, const float d[3], float out[3])
{
    for (int i = 0; i < 3; i++) out[i] = (float)(m->m[i][0] * d[0] + m->m[i][1] * d[1] + m->m[i][2] * d[2]);
}

/* normals transform by the inverse transpose; the cofactor matrix is proportional to it */
static void xform_normal(const mat4 *m, const float n[3], float out[3])
{
    double a = m->m[0][0], b = m->m[0][1], c = m->m[0][2], d = m->m[1][0], e = m->m[1][1], f = m->m[1][2], g = m->m[2][0],
           h = m->m[2][1], k = m->m[2][2];
    double cof[3][3] = {{e * k - f * h, f * g - d * k, d * h - e * g},
                        {c * h - b * k, a * k - c * g, b * g - a * h},
                        {b * f - c * e, c * d - a * f, a * e - b * d}};
    double det = a * cof[0][0] + b * cof[0][1] + c * cof[0][2], sg = det < 0 ? -1.0 : 1.0;
    double r[3];
    for (int i = 0; i < 3; i++) r[i] = sg * (cof[i][0] * n[0] + cof[i][1] * n[1] + cof[i][2] * n[2]);
    double l = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    for (int i = 0; i < 3; i++) out[i] = l > 0 ? (float)(r[i] / l) : 0.0f;
}

static double det3(const mat4 *m)
{
    return m->m[0][0] * (m->m[1][1] * m->m[2][2] - m->m[1][2] * m->m[2][1]) -
           m->m[0][1] * (m->m[1][0] * m->m[2][2] - m->m[1][2] * m->m[2][0]) +
           m->m[0][2] * (m->m[1][0] * m->m[2][1] - m->m[1][1] * m->m[2][0]);
}

static void append_mesh(tyn__soup *s, const struct aiMesh *am, const mat4 *m)
{
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) return;
    int base = s->nv;
    for (unsigned i = 0; i < am->mNumVertices; i++) {
        float p[3] = {am->mVertices[i].x, am->mVertices[i].y, am->mVertices[i].z}, wp[3], wn[3] = {0, 0, 0};
        xform_point(m, p, wp);
        if (am->mNormals) {
            float n[3] = {am->mNormals[i].x, am->mNormals[i].y, am->mNormals[i].z};
            xform_normal(m, n, wn);
        }
        tyn__soup_vertex(s, wp[0], wp[1], wp[2], wn[0], wn[1], wn[2]);
    }
    bool flip = det3(m) < 0; /* a mirroring transform turns the winding around */
    for (unsigned f = 0; f < am->mNumFaces; f++) {
        const struct aiFace *face = &am->mFaces[f];
        if (face->mNumIndices != 3) continue;
        int a = base + (int)face->mIndices[0], b = base + (int)face->mIndices[1], c = base + (int)face->mIndices[2];
        if (face->mIndices[0] >= am->mNumVertices || face->mIndices[1] >= am->mNumVertices ||
            face->mIndices[2] >= am->mNumVertices)
            continue;
        if (flip) tyn__soup_triangle(s, a, c, b);
        else tyn__soup_triangle(s, a, b, c);
    }
}

static int import_material(tyn_scene *sc, const struct aiScene *as, unsigned index, const char *file)
{
    tyn_material m = {{0}, {0.8f, 0.8f, 0.8f}, {0, 0, 0}, 16.0f};
    const char *base = strrchr(file, '/');
    base = base ? base + 1 : file;
    struct aiString name;
    if (index < as->mNumMaterials) {
        const struct aiMaterial *am = as->mMaterials[index];
        struct aiColor4D col;
        if (aiGetMaterialColor(am, AI_MATKEY_BASE_COLOR, &col) == aiReturn_SUCCESS ||
            aiGetMaterialColor(am, AI_MATKEY_COLOR_DIFFUSE, &col) == aiReturn_SUCCESS) {
            m.diffuse[0] = fminf(fmaxf(col.r, 0.0f), 1.0f);
            m.diffuse[1] = fminf(fmaxf(col.g, 0.0f), 1.0f);
            m.diffuse[2] = fminf(fmaxf(col.b, 0.0f), 1.0f);
        }
        if (aiGetMaterialColor(am, AI_MATKEY_COLOR_SPECULAR, &col) == aiReturn_SUCCESS) {
            m.specular[0] = fminf(fmaxf(col.r, 0.0f), 1.0f);
            m.specular[1] = fminf(fmaxf(col.g, 0.0f), 1.0f);
            m.specular[2] = fminf(fmaxf(col.b, 0.0f), 1.0f);
        }
        float sh;
        if (aiGetMaterialFloatArray(am, AI_MATKEY_SHININESS, &sh, NULL) == aiReturn_SUCCESS && isfinite(sh) && sh >= 0)
            m.shininess = sh;
        if (aiGetMaterialString(am, AI_MATKEY_NAME, &name) == aiReturn_SUCCESS && name.length)
            snprintf(m.name, sizeof m.name, "%.30s:%.32s", base, name.data);
    }
    if (!m.name[0]) snprintf(m.name, sizeof m.name, "%.40s:material%u", base, index);
    for (int i = 0; i < sc->num_materials; i++)
        if (!strcmp(sc->materials[i].name, m.name)) return i;
    return tyn__scene_add_material(sc, &m);
}

typedef struct walk {
    tyn_scene *sc;
    const struct aiScene *as;
    const tyn__import_opts *o;
    tyn__soup merged;
    int merged_material;
    tyn_error *err;
    const char *label;              /* what a mesh's message names (tyn__import) */
    bool failed;
    int count;
} walk;

static bool emit(walk *w, tyn__soup *soup, int material, const char *name)
{
    tyn_mesh mesh;
    if (!tyn__soup_to_mesh(soup, w->label, &mesh, w->err)) return false;
    tyn_object *ob = tyn__scene_add_object(w->sc);
    ob->type = TYN_OBJECT_MESH;
    ob->mesh = mesh;
    ob->material = material;
    ob->casts_shadows = w->o->casts_shadows;
    ob->transform = w->o->transform;
    snprintf(ob->name, sizeof ob->name, "%s", name);
    return true;
}

static void walk_nodes(walk *w, const struct aiNode *node, const mat4 *parent)
{
    mat4 local = from_ai(&node->mTransformation), m = mul(parent, &local);
    for (unsigned i = 0; i < node->mNumMeshes && !w->failed; i++) {
        unsigned mi = node->mMeshes[i];
        if (mi >= w->as->mNumMeshes) continue;
        const struct aiMesh *am = w->as->mMeshes[mi];
        if (w->o->merge) {
            append_mesh(&w->merged, am, &m);
            if (w->merged_material < 0 && w->o->material < 0) w->merged_material = import_material(w->sc, w->as, am->mMaterialIndex, w->o->file);
        } else {
            tyn__soup s = {0};
            append_mesh(&s, am, &m);
            if (s.nt == 0) { tyn__soup_free(&s); continue; }
            int mat = w->o->material >= 0 ? w->o->material : import_material(w->sc, w->as, am->mMaterialIndex, w->o->file);
            char name[64];
            snprintf(name, sizeof name, "%.63s", am->mName.length ? am->mName.data : node->mName.data);
            if (!emit(w, &s, mat, name)) w->failed = true;
            w->count++;
        }
    }
    for (unsigned i = 0; i < node->mNumChildren && !w->failed; i++) walk_nodes(w, node->mChildren[i], &m);
}

static bool node_transform(const struct aiNode *node, const char *name, const mat4 *parent, mat4 *out)
{
    mat4 local = from_ai(&node->mTransformation), m = mul(parent, &local);
    if (!strcmp(node->mName.data, name)) { *out = m; return true; }
    for (unsigned i = 0; i < node->mNumChildren; i++)
        if (node_transform(node->mChildren[i], name, &m, out)) return true;
    return false;
}

/* The glTF text of a .gltf file, or the JSON chunk of a .glb; NULL if there is none to
 * read (assimp then says what is wrong with the file). */
static char *gltf_json(FILE *f, bool binary, size_t *len)
{
    const size_t cap = (size_t)1 << 30;
    size_t n = 0;
    if (binary) {
        unsigned char h[20];
        if (fread(h, 1, sizeof h, f) != sizeof h || memcmp(h, "glTF", 4) != 0 || memcmp(h + 16, "JSON", 4) != 0) return NULL;
        n = (size_t)h[12] | (size_t)h[13] << 8 | (size_t)h[14] << 16 | (size_t)h[15] << 24;
    } else {
        if (fseek(f, 0, SEEK_END) != 0) return NULL;
        long end = ftell(f);
        if (end < 0 || fseek(f, 0, SEEK_SET) != 0) return NULL;
        n = (size_t)end;
    }
    if (n == 0 || n > cap) return NULL;
    char *text = malloc(n);
    if (!text || fread(text, 1, n, f) != n) {
        free(text);
        return NULL;
    }
    *len = n;
    return text;
}

/* The number of nodes on the longest parent-to-child chain of a glTF's "nodes", without
 * recursion (the point is that assimp's recursion can overflow the stack); 0 when the
 * nodes cannot be read or form a cycle, which assimp refuses itself. */
static long gltf_chain_depth(const cJSON *nodes)
{
    int n = cJSON_GetArraySize(nodes);
    if (n <= 0) return 0;
    size_t *first = tyn__xcalloc((size_t)n + 1, sizeof *first);
    const cJSON **kids = tyn__xcalloc((size_t)n, sizeof *kids);
    int i = 0;
    for (const cJSON *node = nodes->child; node && i < n; node = node->next, i++) {
        kids[i] = cJSON_GetObjectItemCaseSensitive(node, "children");
        first[i + 1] = first[i] + (size_t)(cJSON_IsArray(kids[i]) ? cJSON_GetArraySize(kids[i]) : 0);
    }
    int *child = tyn__xcalloc(first[n] + 1, sizeof *child);
    for (i = 0; i < n; i++) {
        size_t k = first[i];
        for (const cJSON *c = cJSON_IsArray(kids[i]) ? kids[i]->child : NULL; c; c = c->next, k++)
            child[k] = cJSON_IsNumber(c) && c->valuedouble >= 0 && c->valuedouble < n ? (int)c->valuedouble : -1;
    }
    /* depth-first, post-order: height[i] is the chain length from node i down; 0 unseen,
     * -1 on the current path (a child on the path is a cycle) */
    long *height = tyn__xcalloc((size_t)n, sizeof *height), deepest = 0;
    int *stack = tyn__xmalloc(sizeof *stack * (size_t)n);
    size_t *next = tyn__xmalloc(sizeof *next * (size_t)n);
    for (int root = 0; root < n && deepest >= 0; root++) {
        if (height[root]) continue;
        int top = 0;
        stack[0] = root;
        next[root] = first[root];
        height[root] = -1;
        while (top >= 0) {
            int v = stack[top];
            if (next[v] < first[v + 1]) {
                int c = child[next[v]++];
                if (c < 0) continue;
                if (height[c] == -1) { deepest = -1; break; } /* a cycle */
                if (height[c] == 0) {
                    stack[++top] = c;
                    next[c] = first[c];
                    height[c] = -1;
                }
                continue;
            }
            long h = 1;
            for (size_t k = first[v]; k < first[v + 1]; k++)
                if (child[k] >= 0 && height[child[k]] + 1 > h) h = height[child[k]] + 1;
            height[v] = h;
            if (h > deepest) deepest = h;
            top--;
        }
    }
    free(first);
    free(kids);
    free(child);
    free(height);
    free(stack);
    free(next);
    return deepest > 0 ? deepest : 0;
}

/* What tyndall reads from a glTF's JSON itself, before assimp: the node hierarchy's
 * depth (20,000 levels overflowed assimp's recursion on an 8 MiB stack, so deeper ones
 * are refused), and the first camera's projection (assimp 5.2 stores yfov x aspect in
 * mHorizontalFOV, neither the vertical nor the horizontal angle). */
typedef struct gltf_facts {
    bool gltf;                      /* the JSON was read: a glTF 2.0 file */
    long depth;
    int camera;                     /* cameras[0]: 0 none (or not a glTF), 1 perspective, 2 orthographic */
    double yfov, aspect;            /* radians; aspect 0 when the file gives none */
} gltf_facts;

static void gltf_read_facts(const char *file, gltf_facts *g)
{
    memset(g, 0, sizeof *g);
    bool binary = tyn__has_suffix(file, ".glb");
    if (!binary && !tyn__has_suffix(file, ".gltf")) return;
    FILE *f = fopen(file, "rb");
    if (!f) return; /* the caller has opened it already; assimp will say */
    size_t len = 0;
    char *text = gltf_json(f, binary, &len);
    fclose(f);
    if (!text) return;
    cJSON *root = cJSON_ParseWithLength(text, len);
    free(text);
    g->gltf = root != NULL;
    g->depth = gltf_chain_depth(cJSON_GetObjectItemCaseSensitive(root, "nodes"));
    const cJSON *cams = cJSON_GetObjectItemCaseSensitive(root, "cameras");
    const cJSON *cam = cJSON_IsArray(cams) ? cams->child : NULL;
    const cJSON *type = cJSON_GetObjectItemCaseSensitive(cam, "type");
    if (cJSON_IsString(type) && !strcmp(type->valuestring, "perspective")) {
        const cJSON *pers = cJSON_GetObjectItemCaseSensitive(cam, "perspective");
        const cJSON *yfov = cJSON_GetObjectItemCaseSensitive(pers, "yfov"), *ar = cJSON_GetObjectItemCaseSensitive(pers, "aspectRatio");
        if (cJSON_IsNumber(yfov)) {
            g->camera = 1;
            g->yfov = yfov->valuedouble;
            g->aspect = cJSON_IsNumber(ar) && ar->valuedouble > 0 && isfinite(ar->valuedouble) ? ar->valuedouble : 0;
        }
    } else if (cJSON_IsString(type) && !strcmp(type->valuestring, "orthographic")) {
        g->camera = 2;
    }
    cJSON_Delete(root);
}

static bool import_file(tyn_scene *sc, const tyn__import_opts *o, const char *label, const gltf_facts *g, tyn_error *err);

typedef struct import_job {
    tyn_scene *sc;
    const tyn__import_opts *o;
    const char *label;
    const gltf_facts *g;
    tyn_error *err;
    bool ok;
} import_job;

static void *import_thread(void *p)
{
    import_job *j = p;
    j->ok = import_file(j->sc, j->o, j->label, j->g, j->err);
    return NULL;
}

bool tyn__import(tyn_scene *sc, const tyn__import_opts *o, tyn_error *err)
{
    const char *where = o->json_path && o->json_path[0] ? o->json_path : NULL;
    FILE *f = fopen(o->file, "rb");
    if (!f) {
        if (where) tyn__set_error(err, "%s: %s: cannot open mesh file '%s': %s", sc->path[0] ? sc->path : "(scene)", where, o->file, strerror(errno));
        else tyn__set_error(err, "%s: cannot open: %s", o->file, strerror(errno));
        return false;
    }
    fclose(f);
    char label[1400]; /* "scene.json: objects[0].file: mesh file 'x.obj'", or "x.obj" */
    if (where) snprintf(label, sizeof label, "%s: %s: mesh file '%s'", sc->path[0] ? sc->path : "(scene)", where, o->file);
    else snprintf(label, sizeof label, "%s", o->file);
    gltf_facts facts;
    gltf_read_facts(o->file, &facts);
    if (facts.depth > TYN_SCENE_MAX_NODE_DEPTH) {
        tyn__set_error(err, "%s: nodes: expected a node hierarchy at most %d levels deep, got %ld", label,
                       TYN_SCENE_MAX_NODE_DEPTH, facts.depth);
        return false;
    }
    /* assimp and the node walk below recurse once per level of the hierarchy: on a thread
     * of their own with a stack that holds TYN_SCENE_MAX_NODE_DEPTH levels whatever the
     * caller's thread has (an engine's loader threads often have 512 KiB) */
    import_job job = {sc, o, label, &facts, err, false};
    pthread_attr_t attr;
    pthread_t t;
    bool threaded = pthread_attr_init(&attr) == 0;
    if (threaded) {
        threaded = pthread_attr_setstacksize(&attr, (size_t)64 << 20) == 0 && pthread_create(&t, &attr, import_thread, &job) == 0;
        pthread_attr_destroy(&attr);
    }
    if (threaded) pthread_join(t, NULL);
    else import_thread(&job); /* no thread: on the caller's stack */
    return job.ok;
}

static float norm3(float v[3])
{
    float n = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (n > 0 && isfinite(n))
        for (int c = 0; c < 3; c++) v[c] /= n;
    return n;
}

/* The file's first camera: its pose from its node (the look and up vectors normalised,
 * since a node's scale shrinks them with it), its vertical field of view and aspect (the
 * image's height follows), and a target where the view ray runs through the scene's
 * bounds (the middle of its span inside them; the viewer orbits and flies at speeds that
 * scale with that distance). */
static bool import_camera(tyn_scene *sc, const struct aiScene *as, const gltf_facts *g, const char *label, tyn_error *err)
{
    mat4 id = {{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}}, m = id;
    const struct aiCamera *ac = as->mCameras[0];
    node_transform(as->mRootNode, ac->mName.data, &id, &m);
    float p[3] = {ac->mPosition.x, ac->mPosition.y, ac->mPosition.z}, la[3] = {ac->mLookAt.x, ac->mLookAt.y, ac->mLookAt.z},
          up[3] = {ac->mUp.x, ac->mUp.y, ac->mUp.z}, f[3], u[3], pos[3];
    if (g->camera == 1) { /* glTF: the camera sits at its node's origin looking down -Z, +Y up (assimp 5.2
                           * also copies the node's translation into mPosition, which the node's
                           * transform then applies a second time) */
        static const float o[3] = {0, 0, 0}, mz[3] = {0, 0, -1}, py[3] = {0, 1, 0};
        memcpy(p, o, sizeof p);
        memcpy(la, mz, sizeof la);
        memcpy(up, py, sizeof up);
    }
    xform_point(&m, p, pos);
    xform_dir(&m, la, f);
    xform_dir(&m, up, u);
    if (!(norm3(f) > 0) || !(norm3(u) > 0)) {
        tyn__set_error(err, "%s: camera '%s': expected a node transform that keeps its view and up directions, got a "
                       "degenerate one (scale 0?)", label, ac->mName.data);
        return false;
    }
    double aspect = g->camera == 1 ? g->aspect : ac->mAspect;
    double fy = g->camera == 1 ? g->yfov /* glTF's own yfov: the full vertical angle */
                : 2.0 * atan(tan(ac->mHorizontalFOV) / (aspect > 0 ? aspect : (double)sc->width / sc->height)); /* assimp: half of the horizontal */
    fy *= 180.0 / TYN__PI;
    if (!(fy > 0 && fy < 180)) {
        tyn__set_error(err, "%s: camera '%s': expected a vertical field of view in (0, 180) degrees, got %g", label,
                       ac->mName.data, fy);
        return false;
    }
    if (aspect > 0 && aspect < 1e3 && aspect > 1e-3) {
        long h = lround(sc->width / aspect);
        sc->height = (int)(h < 1 ? 1 : h > 16384 ? 16384 : h);
    }
    /* the view ray's span inside the bounds */
    float lo[3], hi[3];
    tyn_scene_bounds(sc, lo, hi);
    tyn_medium box = {.bounded = true};
    double o[3], dir[3], t0, t1;
    for (int c = 0; c < 3; c++) {
        box.bounds_min[c] = lo[c];
        box.bounds_max[c] = hi[c];
        o[c] = pos[c];
        dir[c] = f[c];
    }
    tyn_medium_span(&box, o, dir, &t0, &t1);
    float dist;
    if (t0 <= t1 && isfinite(t1)) dist = (float)(0.5 * (t0 + t1));
    else { /* the ray misses the bounds: as far as their centre lies along it, at least half their diagonal */
        float along = 0, diag = 0;
        for (int c = 0; c < 3; c++) {
            along += (0.5f * (lo[c] + hi[c]) - pos[c]) * f[c];
            diag += (hi[c] - lo[c]) * (hi[c] - lo[c]);
        }
        dist = fmaxf(along, 0.5f * sqrtf(diag));
    }
    if (!(dist > 0) || !isfinite(dist)) dist = 1;
    for (int c = 0; c < 3; c++) {
        sc->camera.position[c] = pos[c];
        sc->camera.target[c] = pos[c] + dist * f[c];
        sc->camera.up[c] = u[c];
    }
    sc->camera.fov_y = (float)fy;
    if (ac->mClipPlaneNear > 0 && ac->mClipPlaneFar > ac->mClipPlaneNear) {
        sc->camera.near_plane = ac->mClipPlaneNear;
        sc->camera.far_plane = ac->mClipPlaneFar;
    }
    return true;
}

static bool import_file(tyn_scene *sc, const tyn__import_opts *o, const char *label, const gltf_facts *g, tyn_error *err)
{
    const char *where = o->json_path && o->json_path[0] ? o->json_path : NULL;
    const struct aiScene *as = aiImportFile(o->file, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                                         aiProcess_SortByPType | aiProcess_GenSmoothNormals |
                                                         aiProcess_ValidateDataStructure);
    if (!as || !as->mRootNode) {
        const char *why = aiGetErrorString();
        if (where) tyn__set_error(err, "%s: %s: cannot read mesh file '%s': %s", sc->path[0] ? sc->path : "(scene)", where, o->file, why && why[0] ? why : "unknown format");
        else tyn__set_error(err, "%s: cannot read: %s", o->file, why && why[0] ? why : "unknown format");
        if (as) aiReleaseImport(as);
        return false;
    }
    mat4 id = {{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}};
    walk w = {.sc = sc, .as = as, .o = o, .merged_material = -1, .err = err, .label = label};
    int before = sc->num_objects;
    walk_nodes(&w, as->mRootNode, &id);
    bool ok = !w.failed;
    if (ok && o->merge) {
        if (w.merged.nt == 0) {
            tyn__soup_free(&w.merged);
        } else {
            const char *base = strrchr(o->file, '/');
            ok = emit(&w, &w.merged, o->material >= 0 ? o->material : w.merged_material,
                      o->object_name ? o->object_name : base ? base + 1 : o->file);
        }
    }
    if (ok && sc->num_objects == before) {
        if (where) tyn__set_error(err, "%s: %s: mesh file '%s' contains no triangles", sc->path[0] ? sc->path : "(scene)", where, o->file);
        else tyn__set_error(err, "%s: contains no triangles", o->file);
        ok = false;
    }
    if (ok && o->import_lights)
        for (unsigned i = 0; i < as->mNumLights; i++) {
            const struct aiLight *al = as->mLights[i];
            mat4 m = id;
            node_transform(as->mRootNode, al->mName.data, &id, &m);
            tyn_light *l = tyn__scene_add_light(sc);
            l->type = al->mType == aiLightSource_SPOT ? TYN_LIGHT_SPOT
                      : al->mType == aiLightSource_DIRECTIONAL ? TYN_LIGHT_DIRECTIONAL : TYN_LIGHT_POINT;
            float p[3] = {al->mPosition.x, al->mPosition.y, al->mPosition.z}, d[3] = {al->mDirection.x, al->mDirection.y, al->mDirection.z};
            xform_point(&m, p, l->position);
            xform_dir(&m, d, l->direction);
            float dl = sqrtf(l->direction[0] * l->direction[0] + l->direction[1] * l->direction[1] + l->direction[2] * l->direction[2]);
            for (int c = 0; c < 3; c++) l->direction[c] = dl > 0 ? l->direction[c] / dl : (c == 1 ? -1.0f : 0.0f);
            /* KHR_lights_punctual is photometric: candela (point, spot), lux (directional);
             * tyndall is radiometric: W/sr, W/m^2, at 683 lm/W */
            float unit = g->gltf ? 1.0f / TYN_LUMENS_PER_WATT : 1.0f;
            l->intensity[0] = fmaxf(al->mColorDiffuse.r, 0.0f) * unit;
            l->intensity[1] = fmaxf(al->mColorDiffuse.g, 0.0f) * unit;
            l->intensity[2] = fmaxf(al->mColorDiffuse.b, 0.0f) * unit;
            l->inner_cone_deg = (float)(al->mAngleInnerCone * 180.0 / TYN__PI);
            l->outer_cone_deg = (float)(al->mAngleOuterCone * 180.0 / TYN__PI);
            snprintf(l->name, sizeof l->name, "%.63s", al->mName.data);
            if (l->type == TYN_LIGHT_SPOT && !(l->inner_cone_deg >= 0 && l->inner_cone_deg < l->outer_cone_deg &&
                                               l->outer_cone_deg <= 90)) {
                tyn__set_error(err, "%s: light '%s': expected cone half-angles 0 <= inner < outer <= 90 degrees, got %g and %g",
                               o->file, l->name, l->inner_cone_deg, l->outer_cone_deg);
                ok = false;
                break;
            }
        }
    if (ok && o->import_camera && as->mNumCameras > 0 && g->camera != 2) /* orthographic: framed instead (scene-format.md) */
        ok = import_camera(sc, as, g, label, err);
    aiReleaseImport(as);
    return ok;
}
