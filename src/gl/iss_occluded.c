/* The occluded ISS's probes (docs/occluded-iss.md): the scene's triangles in two levels of
 * hierarchies (tyn_bvh) that the probes' backward rays walk in shader storage buffers:
 * one per mesh in its own space, built once, and one over the placed instances, rebuilt
 * on the CPU when an object moved (an instance of a singular matrix, which has no inverse
 * to carry a ray into its mesh's space, is placed in the world into one more mesh
 * instead). Per light, the probes are drawn into a target of one texel per spacing x
 * spacing pixels (light_occluded.glsl's TYN_LIGHT_DEFICIT), which the light pass's
 * occluded variant gathers. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/base.h"
#include "gl/internal.h"

void tyn__gl_occluded_init(tyn__gl_occluded *o)
{
    memset(o, 0, sizeof *o);
    o->models_n = -1;
    o->num_meshes = -1;
}

void tyn__gl_occluded_destroy(tyn__gl_occluded *o)
{
    GLuint b[3] = {o->ssbo_nodes, o->ssbo_tris, o->ssbo_top};
    glDeleteBuffers(3, b);
    glDeleteFramebuffers(1, &o->fbo);
    glDeleteTextures(4, o->tex);
    free(o->meshes);
    free(o->models);
    tyn__gl_occluded_init(o);
}

/* whether model M has no usable inverse: a mesh squashed flat (a determinant of at most
 * 1e-30, what tyn_renderer_add_instance refuses; a scene's scales of 1e-11 reach it) */
static bool singular(const float M[16])
{
    double d = tyn__det3(M);
    if (!(fabs(d) > 1e-30) || !isfinite(d)) return true;
    for (int i = 0; i < 16; i++)
        if (!isfinite(M[i])) return true;
    return false;
}

/* the rows of M's inverse (M affine, column-major): world to the mesh's space, 12 floats */
static void inverse_rows(const float M[16], float r[12])
{
    float inv[16];
    tyn__affine_inverse(M, inv);
    for (int row = 0; row < 3; row++)
        for (int col = 0; col < 4; col++) r[4 * row + col] = inv[4 * col + row];
}

typedef struct grow { float *v; size_t n, cap; } grow; /* floats */
static float *grow_by(grow *g, size_t n)
{
    if (g->n + n > g->cap) {
        g->cap = 2 * (g->n + n) + 1024;
        g->v = tyn__xrealloc(g->v, sizeof(float) * g->cap);
    }
    g->n += n;
    return g->v + g->n - n;
}

/* bvh appended to the nodes and triangles: its indices made the buffers' own; its root */
static int append(grow *nodes, grow *tris, const tyn_bvh *bvh)
{
    int base = (int)(nodes->n / 8), tri_base = (int)(tris->n / 12);
    float *nd = grow_by(nodes, 8 * (size_t)bvh->num_nodes);
    memcpy(nd, bvh->nodes, sizeof(float) * 8 * (size_t)bvh->num_nodes);
    for (int i = 0; i < bvh->num_nodes; i++) {
        int32_t index, count;
        memcpy(&index, nd + 8 * i + 3, sizeof index);
        memcpy(&count, nd + 8 * i + 7, sizeof count);
        if (index < 0) continue; /* an empty root */
        index += count > 0 ? tri_base : base;
        memcpy(nd + 8 * i + 3, &index, sizeof index);
    }
    memcpy(grow_by(tris, 12 * (size_t)bvh->num_triangles), bvh->triangles, sizeof(float) * 12 * (size_t)bvh->num_triangles);
    return base;
}

/* one mesh's triangles, 9 floats each, placed by M (NULL: its own space) */
static void mesh_corners(const tyn_mesh *m, const float *M, float *c)
{
    for (int t = 0; t < m->num_triangles; t++)
        for (int v = 0; v < 3; v++) {
            const float *p = m->positions + 3 * (size_t)m->indices[3 * t + v];
            float *q = c + 9 * (size_t)t + 3 * v;
            for (int a = 0; a < 3; a++) q[a] = M ? M[a] * p[0] + M[4 + a] * p[1] + M[8 + a] * p[2] + M[12 + a] : p[a];
        }
}

static void upload(GLuint *buf, const void *data, size_t bytes)
{
    if (!*buf) glCreateBuffers(1, buf);
    glNamedBufferData(*buf, (GLsizeiptr)(bytes > 16 ? bytes : 16), NULL, GL_STATIC_DRAW);
    if (bytes) glNamedBufferSubData(*buf, 0, (GLsizeiptr)bytes, data);
}

static bool meshes_current(const tyn__gl_occluded *o, const tyn__gl_frame *f, bool models_same)
{
    if (o->num_meshes != f->num_meshes) return false;
    bool any_singular = false;
    for (int i = 0; i < f->num_objects; i++) {
        const tyn__gl_object *ob = &f->objects[i];
        const struct tyn__gl_occ_mesh *m = &o->meshes[ob->gl_mesh];
        if (singular(f->models + 16 * (size_t)i)) { any_singular = true; continue; }
        if (m->root < 0 || m->positions != ob->mesh.positions || m->indices != ob->mesh.indices ||
            m->triangles != ob->mesh.num_triangles)
            return false;
    }
    /* the baked mesh follows its instances' matrices */
    return models_same || !(any_singular || o->baked);
}

/* every mesh an object uses, in its own space, and the singular instances in the world */
static void build_meshes(tyn__gl_occluded *o, const tyn__gl_frame *f)
{
    o->meshes = tyn__xrealloc(o->meshes, sizeof *o->meshes * ((size_t)f->num_meshes + 1));
    for (int g = 0; g < f->num_meshes; g++) o->meshes[g] = (struct tyn__gl_occ_mesh){NULL, NULL, 0, -1};
    o->num_meshes = f->num_meshes;
    grow nodes = {0}, tris = {0}, baked = {0};
    for (int i = 0; i < f->num_objects; i++) {
        const tyn__gl_object *ob = &f->objects[i];
        const float *M = f->models + 16 * (size_t)i;
        if (singular(M)) {
            mesh_corners(&ob->mesh, M, grow_by(&baked, 9 * (size_t)ob->mesh.num_triangles));
            continue;
        }
        struct tyn__gl_occ_mesh *m = &o->meshes[ob->gl_mesh];
        if (m->root >= 0) continue;
        float *c = tyn__xmalloc(sizeof(float) * 9 * ((size_t)ob->mesh.num_triangles + 1));
        mesh_corners(&ob->mesh, NULL, c);
        tyn_bvh bvh;
        if (!tyn_bvh_build(c, ob->mesh.num_triangles, &bvh, NULL)) memset(&bvh, 0, sizeof bvh); /* count >= 0 */
        *m = (struct tyn__gl_occ_mesh){ob->mesh.positions, ob->mesh.indices, ob->mesh.num_triangles, append(&nodes, &tris, &bvh)};
        tyn_bvh_release(&bvh);
        free(c);
    }
    o->baked = baked.n > 0;
    for (int a = 0; a < 3; a++) { o->baked_box[a] = INFINITY; o->baked_box[3 + a] = -INFINITY; }
    for (size_t k = 0; k < baked.n; k++) {
        o->baked_box[k % 3] = fminf(o->baked_box[k % 3], baked.v[k]);
        o->baked_box[3 + k % 3] = fmaxf(o->baked_box[3 + k % 3], baked.v[k]);
    }
    if (o->baked) {
        tyn_bvh bvh;
        if (!tyn_bvh_build(baked.v, (int)(baked.n / 9), &bvh, NULL)) memset(&bvh, 0, sizeof bvh);
        o->baked_root = append(&nodes, &tris, &bvh);
        tyn_bvh_release(&bvh);
    }
    upload(&o->ssbo_nodes, nodes.v, sizeof(float) * nodes.n);
    upload(&o->ssbo_tris, tris.v, sizeof(float) * tris.n);
    free(nodes.v);
    free(tris.v);
    free(baked.v);
}

/* the instances' hierarchy over their world boxes, and per instance in its leaf order
 * the rows of its inverse and its mesh's root: a header (the instances' offset, in
 * vec4s), 2 vec4 per node, 4 per instance */
static void build_top(tyn__gl_occluded *o, const tyn__gl_frame *f)
{
    int n = 0;
    float *boxes = tyn__xmalloc(sizeof(float) * 6 * ((size_t)f->num_objects + 1));
    float *inst = tyn__xmalloc(sizeof(float) * 16 * ((size_t)f->num_objects + 1));
    for (int i = 0; i < f->num_objects; i++) {
        const float *M = f->models + 16 * (size_t)i;
        if (singular(M)) continue;
        float *b = boxes + 6 * n, *r = inst + 16 * n;
        for (int a = 0; a < 3; a++) { b[a] = INFINITY; b[3 + a] = -INFINITY; }
        tyn_mesh_bounds_placed(&f->objects[i].mesh, M, b, b + 3);
        inverse_rows(M, r);
        int32_t root = o->meshes[f->objects[i].gl_mesh].root;
        memset(r + 12, 0, sizeof(float) * 4);
        memcpy(r + 12, &root, sizeof root);
        n++;
    }
    if (o->baked) { /* the world-space mesh: the identity */
        float *b = boxes + 6 * n, *r = inst + 16 * n;
        memcpy(b, o->baked_box, sizeof(float) * 6);
        memset(r, 0, sizeof(float) * 16);
        r[0] = r[5] = r[10] = 1.0f;
        memcpy(r + 12, &o->baked_root, sizeof o->baked_root);
        n++;
    }
    tyn_bvh top;
    if (!tyn_bvh_build_boxes(boxes, n, &top, NULL)) memset(&top, 0, sizeof top);
    size_t nv = 1 + 2 * (size_t)top.num_nodes, total = nv + 4 * (size_t)top.num_triangles;
    float *buf = tyn__xcalloc(4 * total, sizeof(float));
    int32_t base = (int32_t)nv;
    memcpy(buf, &base, sizeof base);
    memcpy(buf + 4, top.nodes, sizeof(float) * 8 * (size_t)top.num_nodes);
    for (int k = 0; k < top.num_triangles; k++) memcpy(buf + 4 * (nv + 4 * (size_t)k), inst + 16 * (size_t)top.source[k], sizeof(float) * 16);
    upload(&o->ssbo_top, buf, sizeof(float) * 4 * total);
    free(buf);
    tyn_bvh_release(&top);
    free(boxes);
    free(inst);
}

void tyn__gl_occluded_begin(tyn__gl_occluded *o, tyn__gl_frame *f)
{
    bool same = o->models_n == f->num_objects &&
                !memcmp(o->models, f->models, sizeof(float) * 16 * (size_t)f->num_objects);
    bool meshes = meshes_current(o, f, same);
    if (!same || !meshes) {
        if (!meshes) build_meshes(o, f);
        build_top(o, f);
        o->models = tyn__xrealloc(o->models, sizeof(float) * 16 * ((size_t)f->num_objects + 1));
        memcpy(o->models, f->models, sizeof(float) * 16 * (size_t)f->num_objects);
        o->models_n = f->num_objects;
    }
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, TYN__BINDING_OCC_NODES, o->ssbo_nodes);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, TYN__BINDING_OCC_TRIS, o->ssbo_tris);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, TYN__BINDING_OCC_TOP, o->ssbo_top);
    int sp = (int)lround(f->width / 160.0);
    sp = sp < 1 ? 1 : sp > TYN__ISS_PROBE_MAX ? TYN__ISS_PROBE_MAX : sp;
    o->spacing = sp;
    int w = (f->width + sp - 1) / sp, h = (f->height + sp - 1) / sp;
    o->size[0] = w;
    o->size[1] = h;
    if (o->cap[0] < w || o->cap[1] < h) {
        int cw = o->cap[0] > w ? o->cap[0] : w, ch = o->cap[1] > h ? o->cap[1] : h;
        glDeleteFramebuffers(1, &o->fbo);
        glDeleteTextures(4, o->tex);
        glCreateTextures(GL_TEXTURE_2D, 4, o->tex);
        glCreateFramebuffers(1, &o->fbo);
        for (int i = 0; i < 4; i++) {
            glTextureStorage2D(o->tex[i], 1, GL_RGBA32F, cw, ch);
            glTextureParameteri(o->tex[i], GL_TEXTURE_MIN_FILTER, GL_NEAREST);
            glTextureParameteri(o->tex[i], GL_TEXTURE_MAG_FILTER, GL_NEAREST);
            glNamedFramebufferTexture(o->fbo, GL_COLOR_ATTACHMENT0 + (GLenum)i, o->tex[i], 0);
        }
        static const GLenum color[4] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2, GL_COLOR_ATTACHMENT3};
        glNamedFramebufferDrawBuffers(o->fbo, 4, color); /* the probes' four sums */
        o->cap[0] = cw;
        o->cap[1] = ch;
    }
}

bool tyn__gl_occluded_draw(tyn__gl_occluded *o, tyn__gl_light_pass *lp, tyn__gl_frame *f, const tyn_light *light,
                           tyn__gl_light_flags flags, tyn_error *err)
{
    for (int i = 0; i < 4; i++) glBindTextureUnit(TYN__UNIT_DEFICIT + (GLuint)i, 0); /* not read while drawn */
    glBindFramebuffer(GL_FRAMEBUFFER, o->fbo);
    glViewport(0, 0, o->size[0], o->size[1]);
    bool ok = tyn__gl_light_deficit_draw(lp, f, light, flags, err);
    glBindFramebuffer(GL_FRAMEBUFFER, f->fbo);
    glViewport(0, 0, f->width, f->height);
    for (int i = 0; i < 4; i++) glBindTextureUnit(TYN__UNIT_DEFICIT + (GLuint)i, o->tex[i]);
    return ok;
}
