/* Steps 1, 4 and 5 per light. On the CPU (src/geom/shadow.c), the shadow volumes of
 * every caster, kept per light until it or a caster moves: their sides, which are drawn,
 * and which triangles face the light, which give the count at the eye
 * (tyn_shadow_count_mesh). On the GPU, the sides drawn with
 * depth clamp (nothing lost between the eye and the near plane) and the depth test
 * against the visible surfaces: each fragment in front of them adds its crossing
 * (distance from the eye, the sign bit set leaving a volume) to its pixel's crossings:
 * the first TYN__SLOTS into the pixel's own slots, the rest into an overflow list, which
 * the light pass sorts and walks from the count at the eye. No cap is drawn: a near cap
 * is the caster's own facing triangle, which a view ray meets only where it ends, and a
 * far cap lies at infinity. The overflow nodes grow, and the frame is drawn again, when a
 * light wanted more than they hold (checked once per frame, after it). Without a medium
 * the same sides are counted in the stencil buffer instead (count_only). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gl/internal.h"
#include "tyndall/geom.h"

static const tyn__uniform uniforms[] = {TYN__U_VIEW_PROJ, TYN__U_CAPACITY};
const char tyn__gl_slots_define[] = "#define TYN_SLOTS 8\n";
_Static_assert(TYN__SLOTS == 8, "tyn__gl_slots_define says TYN__SLOTS");
/* depth test against the surfaces (reversed Z, GEQUAL: faces clamped to the far plane
 * still count in pixels that see no surface), depth clamp (nothing lost before the near
 * plane) */
static const tyn__gl_pass_state state = {.depth_test = true, .depth_lequal = true, .reversed_z = true,
                                         .no_depth_write = true, .depth_clamp = true};
/* the same faces counted in the stencil buffer (z-pass, wrapping: a count of 256 volumes
 * in front of a surface reads as 0) */
static const tyn__gl_pass_state state_count = {.depth_test = true, .depth_lequal = true, .reversed_z = true,
                                               .no_depth_write = true, .depth_clamp = true, .stencil = TYN__STENCIL_COUNT};

/* the per-pixel state: counts, overflow heads, slots (and their ranks), the node list */
static void per_size_create(tyn__gl_shadow_pass *p, const tyn__gl_frame *f)
{
    GLuint tex[2];
    glCreateTextures(GL_TEXTURE_2D, 2, tex);
    p->tex_count = tex[0];
    p->tex_overflow = tex[1];
    glTextureStorage2D(p->tex_count, 1, GL_R32UI, f->width, f->height);
    glTextureStorage2D(p->tex_overflow, 1, GL_R32UI, f->width, f->height);
    size_t slots = (size_t)f->width * (size_t)f->height * TYN__SLOTS;
    glCreateBuffers(1, &p->ssbo_slots);
    glNamedBufferData(p->ssbo_slots, (GLsizeiptr)(sizeof(GLuint) * slots), NULL, GL_DYNAMIC_DRAW);
    if (p->sorted) {
        glCreateBuffers(1, &p->ssbo_slot_ranks);
        glNamedBufferData(p->ssbo_slot_ranks, (GLsizeiptr)(sizeof(float) * slots), NULL, GL_DYNAMIC_DRAW);
    }
    p->capacity = (GLuint)((size_t)f->width * f->height / 4 + 1024); /* grows when a frame needs more */
    glCreateBuffers(1, &p->ssbo_nodes);
    glNamedBufferData(p->ssbo_nodes, 16 + 16 * (GLsizeiptr)p->capacity, NULL, GL_DYNAMIC_DRAW);
}

static void per_size_destroy(tyn__gl_shadow_pass *p)
{
    GLuint t[2] = {p->tex_count, p->tex_overflow};
    glDeleteTextures(2, t);
    GLuint b[3] = {p->ssbo_nodes, p->ssbo_slots, p->ssbo_slot_ranks};
    glDeleteBuffers(3, b);
    p->tex_count = p->tex_overflow = p->ssbo_nodes = p->ssbo_slots = p->ssbo_slot_ranks = 0;
}

void tyn__gl_shadow_resize(tyn__gl_shadow_pass *p, const tyn__gl_frame *f)
{
    per_size_destroy(p);
    per_size_create(p, f);
}

/* the per-object state: every caster's slab of the volume buffer (its most vertices, one
 * after the other), the threads' scratch, the volume buffer, the ranks (sorted), the
 * models the cached volumes were built with */
static void objects_create(tyn__gl_shadow_pass *p, const tyn__gl_frame *f)
{
    bool sorted = p->sorted;
    p->slab = tyn__xcalloc((size_t)f->num_objects + 1, sizeof *p->slab);
    p->slab_count = tyn__xcalloc((size_t)f->num_objects + 1, sizeof *p->slab_count);
    p->tri_slab = tyn__xcalloc((size_t)f->num_objects + 1, sizeof *p->tri_slab);
    size_t maxv = 0;
    int maxvert = 1;
    for (int i = 0; i < f->num_objects; i++) {
        p->slab[i] = maxv;
        p->tri_slab[i] = (size_t)p->caster_triangles;
        if (f->objects[i].casts_shadows) {
            maxv += tyn_shadow_volume_sides_max_vertices(&f->objects[i].mesh);
            p->caster_triangles += f->objects[i].mesh.num_triangles;
        }
        if (f->objects[i].mesh.num_vertices > maxvert) maxvert = f->objects[i].mesh.num_vertices;
    }
    p->volume_cap = maxv ? maxv : 1;
    p->volume = tyn__xmalloc(sizeof(float) * 4 * p->volume_cap);
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    p->threads = cores > 1 ? (cores > TYN__SHADOW_THREADS ? TYN__SHADOW_THREADS : (int)cores) : 1;
    p->max_vertices = maxvert;
    p->world = tyn__xmalloc(sizeof(float) * 3 * (size_t)maxvert * (size_t)p->threads);
    if (sorted) {
        size_t nt = p->volume_cap / 3 + 1;
        p->ranks = tyn__xmalloc(sizeof(float) * nt);
        p->rank_key = tyn__xmalloc(sizeof(float) * nt);
        p->rank_index = tyn__xmalloc(sizeof(int) * nt);
        glCreateBuffers(1, &p->ssbo_ranks);
        glNamedBufferData(p->ssbo_ranks, (GLsizeiptr)(sizeof(float) * nt), NULL, GL_STREAM_DRAW);
    }
    glCreateBuffers(1, &p->vbo_volume);
    glNamedBufferData(p->vbo_volume, (GLsizeiptr)(sizeof(float) * 4 * p->volume_cap), NULL, GL_STREAM_DRAW);
    glCreateVertexArrays(1, &p->vao_volume);
    glVertexArrayVertexBuffer(p->vao_volume, 0, p->vbo_volume, 0, 4 * sizeof(float));
    glEnableVertexArrayAttrib(p->vao_volume, 0);
    glVertexArrayAttribFormat(p->vao_volume, 0, 4, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribBinding(p->vao_volume, 0, 0);
    p->cache_models = tyn__xcalloc(16 * ((size_t)f->num_objects + 1), sizeof *p->cache_models);
}

static void objects_destroy(tyn__gl_shadow_pass *p)
{
    GLuint b[2] = {p->vbo_volume, p->ssbo_ranks};
    glDeleteBuffers(2, b);
    glDeleteVertexArrays(1, &p->vao_volume);
    p->vbo_volume = p->ssbo_ranks = p->vao_volume = 0;
    free(p->ranks);
    free(p->rank_key);
    free(p->rank_index);
    free(p->volume);
    free(p->world);
    free(p->slab);
    free(p->slab_count);
    free(p->tri_slab);
    free(p->cache_models);
    p->ranks = p->rank_key = NULL;
    p->rank_index = NULL;
    p->volume = p->world = p->cache_models = NULL;
    p->slab = p->slab_count = p->tri_slab = NULL;
    p->caster_triangles = 0;
    /* the cached volumes were of the old objects (their facing flags too: sized by them) */
    for (int i = 0; i < p->cache_cap; i++) {
        tyn__gl_volume_cache *c = &p->cache[i];
        free(c->facing);
        free(c->obj_at);
        free(c->obj_n);
        free(c->obj_ok);
        free(c->obj_far);
        c->facing = NULL;
        c->obj_at = c->obj_n = NULL;
        c->obj_ok = c->obj_far = NULL;
        c->valid = c->eye_valid = false;
    }
}

void tyn__gl_shadow_objects_changed(tyn__gl_shadow_pass *p, const tyn__gl_frame *f)
{
    objects_destroy(p);
    objects_create(p, f);
}

bool tyn__gl_shadow_create(tyn__gl_shadow_pass *p, const tyn__gl_frame *f, bool sorted, tyn_error *err)
{
    memset(p, 0, sizeof *p);
    char defines[96];
    snprintf(defines, sizeof defines, "%s#define TYN_SHADOW_SORTED %d\n", tyn__gl_slots_define, sorted ? 1 : 0);
    const tyn__gl_program_desc d = {"shadow.vert", "shadow.frag", NULL, defines, uniforms, sizeof uniforms / sizeof *uniforms};
    if (!tyn__gl_program_link(&d, &p->prog, err)) return false;
    const tyn__gl_program_desc dc = {"shadow.vert", "stencil.frag", NULL, "#define TYN_SHADOW_COUNT 1\n", uniforms, 1};
    if (!tyn__gl_program_link(&dc, &p->prog_count, err)) {
        tyn__gl_program_release(&p->prog);
        return false;
    }
    p->sorted = sorted;
    per_size_create(p, f);
    objects_create(p, f);
    return true;
}

void tyn__gl_shadow_destroy(tyn__gl_shadow_pass *p)
{
    tyn__gl_program_release(&p->prog);
    tyn__gl_program_release(&p->prog_count);
    tyn__gl_program_release(&p->prog_reach);
    per_size_destroy(p);
    objects_destroy(p);
    for (int i = 0; i < p->cache_cap; i++) free(p->cache[i].v);
    free(p->cache);
    glDeleteBuffers(1, &p->ssbo_log);
    memset(p, 0, sizeof *p);
}

void tyn__gl_shadow_reserve(tyn__gl_shadow_pass *p, int lights)
{
    if (lights <= p->cache_cap) return;
    p->cache = tyn__xrealloc(p->cache, sizeof *p->cache * (size_t)lights);
    memset(p->cache + p->cache_cap, 0, sizeof *p->cache * (size_t)(lights - p->cache_cap));
    p->cache_cap = lights;
}

void tyn__gl_shadow_forget(tyn__gl_shadow_pass *p, int light) { p->cache[light].valid = false; }

void tyn__gl_shadow_remove(tyn__gl_shadow_pass *p, int light)
{
    tyn__gl_volume_cache gone = p->cache[light];
    memmove(&p->cache[light], &p->cache[light + 1], sizeof *p->cache * (size_t)(p->cache_cap - light - 1));
    gone.valid = false;
    p->cache[p->cache_cap - 1] = gone; /* keeps its buffer for reuse */
}

void tyn__gl_shadow_begin(tyn__gl_shadow_pass *p, const tyn__gl_frame *f)
{
    /* a caster that moved: its own volumes of every light are built again, the others' kept */
    for (int i = 0; i < f->num_objects; i++)
        if (f->objects[i].casts_shadows &&
            memcmp(f->models + 16 * (size_t)i, p->cache_models + 16 * (size_t)i, 16 * sizeof(float))) {
            for (int li = 0; li < p->cache_cap; li++)
                if (p->cache[li].obj_ok) {
                    p->cache[li].obj_ok[i] = false;
                    p->cache[li].eye_valid = false;
                }
            memcpy(p->cache_models + 16 * (size_t)i, f->models + 16 * (size_t)i, 16 * sizeof(float));
        }
    p->rebuilt = p->reused = p->casters_rebuilt = 0;
    /* the overflow log: one counter per light, zero for the lights that draw no list */
    if (p->log_cap < f->num_lights) {
        glDeleteBuffers(1, &p->ssbo_log);
        p->log_cap = f->num_lights + 8;
        glCreateBuffers(1, &p->ssbo_log);
        glNamedBufferData(p->ssbo_log, (GLsizeiptr)(sizeof(GLuint) * (size_t)p->log_cap), NULL, GL_DYNAMIC_READ);
    }
    static const GLuint zero = 0;
    if (p->log_cap) glClearNamedBufferData(p->ssbo_log, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
}

/* --shadows sorted, the paper's step 4: every shadow-volume triangle ranked by the
 * distance of its centroid from the eye, back to front (a vertex at infinity stands at
 * the far plane's distance from the light); the light pass then takes each pixel's
 * crossings in that global order instead of its own distances */
static const float *rank_key_of;
static int cmp_rank(const void *a, const void *b)
{
    float x = rank_key_of[*(const int *)a], y = rank_key_of[*(const int *)b];
    return (x < y) - (x > y); /* far first */
}

static void rank_triangles(tyn__gl_shadow_pass *p, const tyn__gl_frame *f, const float *volume, size_t nv,
                           const float light[3])
{
    size_t nt = nv / 3;
    const float *eye = f->eye.pos, far = isinf(f->eye.far_plane) ? 1e6f * f->eye.near_plane : f->eye.far_plane;
    for (size_t t = 0; t < nt; t++) {
        float c[3] = {0, 0, 0};
        for (int k = 0; k < 3; k++) {
            const float *v = volume + 4 * (3 * t + (size_t)k);
            for (int i = 0; i < 3; i++) c[i] += (v[3] != 0 ? v[i] / v[3] : light[i] + far * v[i]) / 3;
        }
        float d = 0;
        for (int i = 0; i < 3; i++) d += (c[i] - eye[i]) * (c[i] - eye[i]);
        p->rank_key[t] = d;
        p->rank_index[t] = (int)t;
    }
    rank_key_of = p->rank_key;
    qsort(p->rank_index, nt, sizeof(int), cmp_rank);
    for (size_t i = 0; i < nt; i++) p->ranks[p->rank_index[i]] = (float)(nt - 1 - i); /* nearest first in the walk */
    glNamedBufferSubData(p->ssbo_ranks, 0, (GLsizeiptr)(sizeof(float) * (nt ? nt : 1)), p->ranks);
}

/* Steps 1 and 4 of the objects first, first + step, ... into each one's own slab of the
 * volume buffer (every object's most vertices apart), with the thread's own scratch */
typedef struct volume_job {
    const tyn__gl_shadow_pass *p;
    const tyn__gl_frame *f;
    const float *light;
    bool *facing;               /* the cache entry's, every object at its tri_slab */
    const bool *ok;             /* the objects whose volumes are kept (skipped here) */
    float reach;                /* the light's reach (INFINITY: none) */
    bool *far;                  /* the cache entry's: objects beyond it */
} volume_job;

/* whether object i's world bounds (its mesh's box through its model matrix) lie farther
 * than reach from the light at l: then its shadow lies outside the reach's sphere too (a
 * point of it is farther from the light than the caster) */
static bool beyond_reach(const tyn__gl_frame *f, int i, const float *l, float reach)
{
    if (!isfinite(reach) || l[3] == 0) return false;
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    tyn_mesh_bounds_placed(&f->objects[i].mesh, f->models + 16 * (size_t)i, lo, hi);
    double d2 = 0;
    for (int a = 0; a < 3; a++) {
        double q = l[a] < lo[a] ? lo[a] - l[a] : l[a] > hi[a] ? l[a] - hi[a] : 0;
        d2 += q * q;
    }
    return d2 > (double)reach * reach * (1 + 1e-5);
}

static void volume_worker(void *arg, int first, int step)
{
    const volume_job *j = arg;
    const tyn__gl_shadow_pass *p = j->p;
    const tyn__gl_frame *f = j->f;
    float *world = p->world + 3 * (size_t)p->max_vertices * (size_t)first;
    for (int i = first; i < f->num_objects; i += step) {
        if (j->ok[i]) continue;
        p->slab_count[i] = 0;
        j->far[i] = false;
        if (!f->objects[i].casts_shadows) continue;
        if ((j->far[i] = beyond_reach(f, i, j->light, j->reach))) continue;
        size_t caps;
        p->slab_count[i] = tyn_shadow_volume_sides4(&f->objects[i].mesh, f->models + 16 * (size_t)i, j->light,
                                                    p->volume + 4 * p->slab[i], NULL, &caps, j->facing + p->tri_slab[i],
                                                    world);
    }
}

/* steps 1 and 4 for light li into its cache entry, for the objects whose volumes it does
 * not hold already (all of them when the light moved; a caster that moved, its own).
 * Scenes with many caster triangles share the objects among threads; the volumes are
 * then packed in object order, so they are the same as from one thread and as a full
 * rebuild, vertex for vertex. */
static tyn__gl_volume_cache *volumes(tyn__gl_shadow_pass *p, const tyn__gl_frame *f, int li, float reach)
{
    int no = f->num_objects;
    float l4[4];
    tyn__gl_light4(&f->lights[li], l4);
    tyn__gl_volume_cache *vc = &p->cache[li];
    if (!vc->obj_ok) {
        vc->obj_at = tyn__xcalloc((size_t)no + 1, sizeof *vc->obj_at);
        vc->obj_n = tyn__xcalloc((size_t)no + 1, sizeof *vc->obj_n);
        vc->obj_ok = tyn__xcalloc((size_t)no + 1, sizeof *vc->obj_ok);
        vc->obj_far = tyn__xcalloc((size_t)no + 1, sizeof *vc->obj_far);
        vc->valid = false;
    }
    /* a new light, or a reach beyond the one they were built for or below half of it:
     * every object again (INFINITY, no reach, is kept by INFINITY only) */
    bool reach_kept = reach <= vc->reach && (reach >= 0.5f * vc->reach || isinf(reach));
    if (!vc->valid || memcmp(vc->light, l4, sizeof vc->light) || !reach_kept) {
        memset(vc->obj_ok, 0, sizeof *vc->obj_ok * (size_t)no);
        vc->reach = reach;
    }
    int todo = 0, todo_triangles = 0;
    for (int i = 0; i < no; i++)
        if (!vc->obj_ok[i]) {
            todo++;
            todo_triangles += f->objects[i].casts_shadows ? f->objects[i].mesh.num_triangles : 0;
        }
    if (vc->valid && todo == 0) {
        p->reused++;
        return vc;
    }
    if (!vc->facing) vc->facing = tyn__xmalloc(sizeof(bool) * ((size_t)p->caster_triangles + 1));
    /* the objects interleaved over the parts, each part with its own scratch (world) */
    volume_job job = {p, f, l4, vc->facing, vc->obj_ok, vc->reach, vc->obj_far};
    tyn__parallel_for(todo_triangles >= TYN__SHADOW_THREADED_TRIANGLES ? p->threads : 1, volume_worker, &job);
    /* packed in object order: the new volumes from their slabs, the kept ones from v */
    size_t nv = 0;
    for (int i = 0; i < no; i++) nv += vc->obj_ok[i] ? vc->obj_n[i] : p->slab_count[i];
    float *packed = tyn__xmalloc(sizeof(float) * 4 * (nv ? nv : 1));
    size_t at = 0;
    for (int i = 0; i < no; i++) {
        size_t n = vc->obj_ok[i] ? vc->obj_n[i] : p->slab_count[i];
        const float *from = vc->obj_ok[i] ? vc->v + 4 * vc->obj_at[i] : p->volume + 4 * p->slab[i];
        if (n) memcpy(packed + 4 * at, from, sizeof(float) * 4 * n);
        if (!vc->obj_ok[i] && f->objects[i].casts_shadows) p->casters_rebuilt++;
        vc->obj_at[i] = at;
        vc->obj_n[i] = n;
        vc->obj_ok[i] = true;
        at += n;
    }
    free(vc->v);
    vc->v = packed;
    vc->nv = nv;
    memcpy(vc->light, l4, sizeof vc->light);
    vc->valid = true;
    vc->eye_valid = false;
    p->rebuilt++;
    return vc;
}

bool tyn__gl_shadow_use_reach(tyn__gl_shadow_pass *p, tyn_error *err)
{
    if (p->prog_reach.id) return true;
    static const tyn__uniform reach_uniforms[] = {TYN__U_VIEW_PROJ, TYN__U_CAPACITY, TYN__U_LIGHT_POS, TYN__U_REACH};
    char defines[128];
    snprintf(defines, sizeof defines, "%s#define TYN_SHADOW_SORTED %d\n#define TYN_SHADOW_REACH 1\n", tyn__gl_slots_define,
             p->sorted ? 1 : 0);
    const tyn__gl_program_desc d = {"shadow.vert", "shadow.frag", NULL, defines, reach_uniforms, 4};
    return tyn__gl_program_link(&d, &p->prog_reach, err);
}

size_t tyn__gl_shadow_draw(tyn__gl_shadow_pass *p, tyn__gl_frame *f, int li, bool count_only,
                           const tyn__gl_reach *reach, int *eye_count, double *cpu_seconds)
{
    double t0 = tyn__now_seconds();
    tyn__gl_volume_cache *vc = volumes(p, f, li, reach->radius);
    size_t nv = vc->nv;
    const float *eye = f->eye.pos;
    /* sorted: a vertex at infinity placed at the far-plane distance from the light, or from
     * the eye for a directional light */
    if (nv && p->sorted)
        rank_triangles(p, f, vc->v, nv, vc->light[3] != 0 ? f->lights[li].position : f->eye.pos);
    if (!vc->eye_valid || memcmp(vc->eye, eye, sizeof vc->eye)) { /* the eye or the volumes moved */
        vc->eye_count = 0;
        for (int i = 0; i < f->num_objects && nv; i++) {
            if (!f->objects[i].casts_shadows || vc->obj_far[i]) continue;
            vc->eye_count += tyn_shadow_count_mesh4(&f->objects[i].mesh, f->models + 16 * (size_t)i,
                                                    vc->facing + p->tri_slab[i],
                                                    vc->light, eye);
        }
        memcpy(vc->eye, eye, sizeof vc->eye);
        vc->eye_valid = true;
    }
    *eye_count = vc->eye_count;
    *cpu_seconds += tyn__now_seconds() - t0;
    tyn__gl_frame_stamp(f, TYN__STAMP_GAP);
    if (nv) glNamedBufferSubData(p->vbo_volume, 0, (GLsizeiptr)(sizeof(float) * 4 * nv), vc->v);
    bool reached = isfinite(reach->radius);
    if (count_only) {
        static const GLint zero = 0;
        tyn__gl_pass_state st = state_count; /* the stencil cleared and counted inside the reach's rectangle */
        tyn__gl_scissor_to(&st, reach);
        tyn__gl_apply(&f->state, &st);
        glClearBufferiv(GL_STENCIL, 0, &zero);
        if (nv) {
            glDrawBuffers(0, NULL);
            glUseProgram(p->prog_count.id);
            tyn__gl_set_mat4(&p->prog_count, TYN__U_VIEW_PROJ, f->view_proj);
            glBindVertexArray(p->vao_volume);
            glDrawArrays(GL_TRIANGLES, 0, (GLsizei)nv);
        }
        tyn__gl_frame_stamp(f, TYN__STAMP_SHADOW);
        return nv;
    }
    tyn__gl_pass_state st = state;
    tyn__gl_scissor_to(&st, reach);
    if (f->refine) { /* only the pixels to refine (early_fragment_tests: before the shader) */
        st.stencil = TYN__STENCIL_EQUAL;
        st.stencil_ref = 1;
    }
    tyn__gl_apply(&f->state, &st);
    glBindImageTexture(0, p->tex_count, 0, GL_FALSE, 0, GL_READ_WRITE, GL_R32UI);
    glBindImageTexture(5, p->tex_overflow, 0, GL_FALSE, 0, GL_READ_WRITE, GL_R32UI);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, p->ssbo_nodes);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, p->ssbo_slots);
    if (p->sorted) glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, p->ssbo_slot_ranks);
    if (p->sorted) glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, p->ssbo_ranks);
    static const GLuint zero = 0;
    if (reached) { /* the light pass reads only the reach's rectangle */
        const int *b = reach->rect;
        glClearTexSubImage(p->tex_count, 0, b[0], b[1], 0, b[2], b[3], 1, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
        glClearTexSubImage(p->tex_overflow, 0, b[0], b[1], 0, b[2], b[3], 1, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    } else {
        glClearTexImage(p->tex_count, 0, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
        glClearTexImage(p->tex_overflow, 0, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    }
    glClearNamedBufferSubData(p->ssbo_nodes, GL_R32UI, 0, 4, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    if (nv) {
        glDrawBuffers(0, NULL);
        const tyn__gl_program *g = reached ? &p->prog_reach : &p->prog;
        glUseProgram(g->id);
        tyn__gl_set_mat4(g, TYN__U_VIEW_PROJ, f->view_proj);
        tyn__gl_set_1ui(g, TYN__U_CAPACITY, p->capacity);
        if (reached) {
            tyn__gl_set_3fv(g, TYN__U_LIGHT_POS, f->lights[li].position);
            tyn__gl_set_1f(g, TYN__U_REACH, reach->radius);
        }
        glBindVertexArray(p->vao_volume);
        glDrawArrays(GL_TRIANGLES, 0, (GLsizei)nv);
        glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT | GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
        /* the overflow nodes this light wanted, into its place in the log, read once
         * after the frame (tyn__gl_shadow_overflowed): no wait for the GPU per light */
        if (li < p->log_cap)
            glCopyNamedBufferSubData(p->ssbo_nodes, p->ssbo_log, 0, (GLintptr)(sizeof(GLuint) * (size_t)li), sizeof(GLuint));
    }
    tyn__gl_frame_stamp(f, TYN__STAMP_SHADOW);
    return nv;
}

bool tyn__gl_shadow_overflowed(tyn__gl_shadow_pass *p, int lights)
{
    if (lights <= 0 || p->log_cap <= 0) return false;
    int n = lights < p->log_cap ? lights : p->log_cap;
    GLuint *used = tyn__xmalloc(sizeof(GLuint) * (size_t)n), most = 0;
    glGetNamedBufferSubData(p->ssbo_log, 0, (GLsizeiptr)(sizeof(GLuint) * (size_t)n), used);
    for (int i = 0; i < n; i++)
        if (used[i] > most) most = used[i];
    free(used);
    if (most <= p->capacity) return false;
    /* more overflow crossings than room: grow; the frame is drawn again */
    p->capacity = most + most / 2;
    glNamedBufferData(p->ssbo_nodes, 16 + 16 * (GLsizeiptr)p->capacity, NULL, GL_DYNAMIC_DRAW);
    return true;
}

void tyn__gl_shadow_count_image(tyn__gl_shadow_pass *p, const tyn__gl_reach *reach)
{
    static const GLuint zero = 0;
    const int *b = reach->rect;
    glClearTexSubImage(p->tex_count, 0, b[0], b[1], 0, b[2], b[3], 1, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    glBindImageTexture(0, p->tex_count, 0, GL_FALSE, 0, GL_READ_WRITE, GL_R32UI);
}
