/* Scenes: ownership, defaults, animation evaluation, summaries. */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model/internal.h"

static const char *const object_names[TYN_OBJECT_TYPE_COUNT] = {"plane", "box", "sphere", "cylinder",
                                                                "cone", "torus", "heightfield", "mesh"};

const char *tyn_object_type_name(tyn_object_type t)
{
    return t >= 0 && t < TYN_OBJECT_TYPE_COUNT ? object_names[t] : "unknown";
}

void tyn__transform_identity(tyn_transform *t)
{
    memset(t, 0, sizeof *t);
    t->scale[0] = t->scale[1] = t->scale[2] = 1.0f;
}

void tyn__scene_defaults(tyn_scene *s)
{
    memset(s, 0, sizeof *s);
    tyn_camera c = {{0, 1.5f, 6}, {0, 1, 0}, {0, 1, 0}, 45.0f, 0.05f, 200.0f};
    s->camera = c;
    s->width = 640;
    s->height = 360;
    tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_ISOTROPIC}, &s->phase, NULL);
}

/* grows arr (of count elements, capacity the next power of two) to hold one more */
#define GROW(arr, count)                                                                 \
    do {                                                                                 \
        size_t n_ = (size_t)(count);                                                     \
        if (n_ == 0 || (n_ & (n_ - 1)) == 0) {                                           \
            void *p_ = realloc((arr), sizeof *(arr) * (n_ ? 2 * n_ : 1));                \
            if (!p_) abort();                                                            \
            (arr) = p_;                                                                  \
        }                                                                                \
    } while (0)

tyn_object *tyn__scene_add_object(tyn_scene *s)
{
    GROW(s->objects, s->num_objects);
    tyn_object *o = &s->objects[s->num_objects++];
    memset(o, 0, sizeof *o);
    tyn__transform_identity(&o->transform);
    o->casts_shadows = true;
    return o;
}

int tyn__scene_add_material(tyn_scene *s, const tyn_material *m)
{
    GROW(s->materials, s->num_materials);
    s->materials[s->num_materials] = *m;
    return s->num_materials++;
}

tyn_light *tyn__scene_add_light(tyn_scene *s)
{
    GROW(s->lights, s->num_lights);
    tyn_light *l = &s->lights[s->num_lights++];
    memset(l, 0, sizeof *l);
    return l;
}

void tyn__scene_finish(tyn_scene *s)
{
    tyn_light_anim *la = tyn__xcalloc((size_t)s->num_lights + 1, sizeof *la);
    tyn_object_anim *oa = tyn__xcalloc((size_t)s->num_objects + 1, sizeof *oa);
    if (s->light_anim) memcpy(la, s->light_anim, sizeof *la * (size_t)s->num_lights);
    if (s->object_anim) memcpy(oa, s->object_anim, sizeof *oa * (size_t)s->num_objects);
    free(s->light_anim);
    free(s->object_anim);
    s->light_anim = la;
    s->object_anim = oa;
}

static void free_track(tyn_track3 *t)
{
    free(t->keys);
    t->keys = NULL;
    t->count = 0;
}

void tyn_scene_release(tyn_scene *s)
{
    if (!s) return;
    for (int i = 0; i < s->num_objects; i++) tyn_mesh_release(&s->objects[i].mesh);
    if (s->light_anim)
        for (int i = 0; i < s->num_lights; i++) { free_track(&s->light_anim[i].position); free_track(&s->light_anim[i].intensity); }
    if (s->object_anim)
        for (int i = 0; i < s->num_objects; i++) {
            free_track(&s->object_anim[i].translate);
            free_track(&s->object_anim[i].rotate_deg);
            free_track(&s->object_anim[i].scale);
        }
    free_track(&s->medium_anim.extinction);
    free_track(&s->medium_anim.albedo);
    free_track(&s->medium_anim.ambient);
    free(s->objects);
    free(s->lights);
    free(s->materials);
    free(s->light_anim);
    free(s->object_anim);
    tyn_phase_release(&s->phase);
    memset(s, 0, sizeof *s);
}

static bool sample(const tyn_track3 *tr, float t, float out[3])
{
    if (tr->count <= 0) return false;
    const tyn_key3 *k = tr->keys;
    if (t <= k[0].time || tr->count == 1) { memcpy(out, k[0].value, 3 * sizeof(float)); return true; }
    if (t >= k[tr->count - 1].time) { memcpy(out, k[tr->count - 1].value, 3 * sizeof(float)); return true; }
    int i = 0;
    while (i + 1 < tr->count && k[i + 1].time < t) i++;
    float w = (t - k[i].time) / (k[i + 1].time - k[i].time);
    for (int c = 0; c < 3; c++) out[c] = k[i].value[c] + (k[i + 1].value[c] - k[i].value[c]) * w;
    return true;
}

void tyn_scene_at_time(const tyn_scene *s, float t, tyn_light *lights, tyn_medium *medium, tyn_transform *transforms)
{
    if (lights)
        for (int i = 0; i < s->num_lights; i++) {
            lights[i] = s->lights[i];
            if (s->light_anim) {
                sample(&s->light_anim[i].position, t, lights[i].position);
                sample(&s->light_anim[i].intensity, t, lights[i].intensity);
            }
        }
    if (medium) {
        *medium = s->medium;
        float v[3];
        if (sample(&s->medium_anim.extinction, t, v)) for (int c = 0; c < 3; c++) medium->extinction[c] = v[c];
        if (sample(&s->medium_anim.albedo, t, v)) for (int c = 0; c < 3; c++) medium->albedo[c] = v[c];
        if (sample(&s->medium_anim.ambient, t, v)) for (int c = 0; c < 3; c++) medium->ambient[c] = v[c];
    }
    if (transforms)
        for (int i = 0; i < s->num_objects; i++) {
            transforms[i] = s->objects[i].transform;
            if (s->object_anim) {
                sample(&s->object_anim[i].translate, t, transforms[i].translate);
                sample(&s->object_anim[i].rotate_deg, t, transforms[i].rotate_deg);
                sample(&s->object_anim[i].scale, t, transforms[i].scale);
            }
        }
}

void tyn_camera_basis(const tyn_camera *c, double f[3], double r[3], double u[3])
{
    double fl = 0, rl = 0;
    for (int i = 0; i < 3; i++) { f[i] = (double)c->target[i] - c->position[i]; fl += f[i] * f[i]; }
    fl = sqrt(fl);
    for (int i = 0; i < 3; i++) f[i] /= fl;
    r[0] = f[1] * c->up[2] - f[2] * c->up[1];
    r[1] = f[2] * c->up[0] - f[0] * c->up[2];
    r[2] = f[0] * c->up[1] - f[1] * c->up[0];
    for (int i = 0; i < 3; i++) rl += r[i] * r[i];
    rl = sqrt(rl);
    for (int i = 0; i < 3; i++) r[i] /= rl;
    u[0] = r[1] * f[2] - r[2] * f[1];
    u[1] = r[2] * f[0] - r[0] * f[2];
    u[2] = r[0] * f[1] - r[1] * f[0];
}

void tyn_transform_matrix(const tyn_transform *t, float m[16])
{
    double r[3];
    for (int i = 0; i < 3; i++) r[i] = t->rotate_deg[i] * (TYN__PI / 180.0);
    double cx = cos(r[0]), sx = sin(r[0]), cy = cos(r[1]), sy = sin(r[1]), cz = cos(r[2]), sz = sin(r[2]);
    /* R = Rz Ry Rx: rotate about x first, then y, then z */
    double R[3][3] = {{cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx},
                      {sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx},
                      {-sy, cy * sx, cy * cx}};
    for (int col = 0; col < 3; col++) {
        for (int row = 0; row < 3; row++) m[col * 4 + row] = (float)(R[row][col] * t->scale[col]);
        m[col * 4 + 3] = 0.0f;
    }
    m[12] = t->translate[0];
    m[13] = t->translate[1];
    m[14] = t->translate[2];
    m[15] = 1.0f;
}

long tyn_scene_triangle_count(const tyn_scene *s)
{
    long n = 0;
    for (int i = 0; i < s->num_objects; i++) n += s->objects[i].mesh.num_triangles;
    return n;
}

void tyn_scene_bounds(const tyn_scene *s, float lo[3], float hi[3])
{
    for (int c = 0; c < 3; c++) { lo[c] = INFINITY; hi[c] = -INFINITY; }
    for (int i = 0; i < s->num_objects; i++) {
        const tyn_mesh *me = &s->objects[i].mesh;
        float m[16];
        tyn_transform_matrix(&s->objects[i].transform, m);
        for (int k = 0; k < 8; k++) {
            float p[3] = {(k & 1) ? me->bounds_max[0] : me->bounds_min[0], (k & 2) ? me->bounds_max[1] : me->bounds_min[1],
                          (k & 4) ? me->bounds_max[2] : me->bounds_min[2]};
            for (int c = 0; c < 3; c++) {
                float w = m[c] * p[0] + m[4 + c] * p[1] + m[8 + c] * p[2] + m[12 + c];
                lo[c] = fminf(lo[c], w);
                hi[c] = fmaxf(hi[c], w);
            }
        }
    }
}
