/* Scenes: ownership, defaults, animation evaluation, summaries. */
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/base.h"

static const char *const object_names[TYN_OBJECT_TYPE_COUNT] = {"plane", "box", "sphere", "cylinder",
                                                                "cone", "torus", "heightfield", "mesh"};

static const char *const light_type_names[] = {[TYN_LIGHT_POINT] = "point", [TYN_LIGHT_SPOT] = "spot",
                                               [TYN_LIGHT_DIRECTIONAL] = "directional"};
enum { LIGHT_TYPES = sizeof light_type_names / sizeof light_type_names[0] };

const char *tyn_light_type_name(tyn_light_type t)
{
    return (int)t >= 0 && (int)t < LIGHT_TYPES ? light_type_names[t] : NULL;
}

bool tyn_light_type_parse(const char *name, tyn_light_type *out)
{
    int t = tyn__name_find(light_type_names, LIGHT_TYPES, name);
    if (t >= 0 && out) *out = (tyn_light_type)t;
    return t >= 0;
}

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
        float m[16];
        tyn_transform_matrix(&s->objects[i].transform, m);
        tyn_mesh_bounds_placed(&s->objects[i].mesh, m, lo, hi);
    }
}

/* ---------------------------------------------------------------------------------- */
/* Validation: the one set of checks every way into a scene or a renderer runs          */

static bool coord_ok(double v) { return isfinite(v) && fabs(v) <= TYN_COORD_MAX; }

static bool vec_coords(const float v[3], const char *where, const char *field, tyn_error *err)
{
    for (int i = 0; i < 3; i++)
        if (!coord_ok(v[i])) {
            tyn__set_error(err, "%s.%s[%d]: expected a finite coordinate within +-%g m, got %g", where, field, i,
                           TYN_COORD_MAX, (double)v[i]);
            return false;
        }
    return true;
}

bool tyn_light_validate(const tyn_light *l, const char *where, tyn_error *err)
{
    if (!where) where = "light";
    if (!tyn__have(l, where, err)) return false;
    if (l->type != TYN_LIGHT_POINT && l->type != TYN_LIGHT_SPOT && l->type != TYN_LIGHT_DIRECTIONAL) {
        tyn__set_error(err, "%s.type: expected TYN_LIGHT_POINT, TYN_LIGHT_SPOT or TYN_LIGHT_DIRECTIONAL, got %d", where,
                       (int)l->type);
        return false;
    }
    if (l->type != TYN_LIGHT_DIRECTIONAL && !vec_coords(l->position, where, "position", err)) return false;
    for (int i = 0; i < 3; i++)
        if (!(l->intensity[i] >= 0 && l->intensity[i] <= TYN_INTENSITY_MAX)) {
            tyn__set_error(err, "%s.intensity[%d]: expected a number in [0, %g], got %g", where, i, TYN_INTENSITY_MAX,
                           (double)l->intensity[i]);
            return false;
        }
    if (l->type != TYN_LIGHT_POINT) {
        double dl = 0;
        for (int i = 0; i < 3; i++) dl += (double)l->direction[i] * l->direction[i];
        if (!(isfinite(dl) && dl > 0)) {
            tyn__set_error(err, "%s.direction: expected a finite non-zero vector", where);
            return false;
        }
    }
    if (l->type == TYN_LIGHT_SPOT &&
        !(l->inner_cone_deg >= 0 && l->inner_cone_deg < l->outer_cone_deg && l->outer_cone_deg <= 90)) {
        tyn__set_error(err, "%s.%s: expected 0 <= inner_cone_deg < outer_cone_deg <= 90 (half-angles in degrees), got %g and %g",
                       where, l->outer_cone_deg > 90 ? "outer_cone_deg" : "inner_cone_deg", (double)l->inner_cone_deg,
                       (double)l->outer_cone_deg);
        return false;
    }
    return true;
}

bool tyn_camera_validate(const tyn_camera *c, const char *where, tyn_error *err)
{
    if (!where) where = "camera";
    if (!tyn__have(c, where, err)) return false;
    if (!vec_coords(c->position, where, "position", err) || !vec_coords(c->target, where, "target", err)) return false;
    for (int i = 0; i < 3; i++)
        if (!isfinite(c->up[i])) {
            tyn__set_error(err, "%s.up[%d]: expected a finite number, got %g", where, i, (double)c->up[i]);
            return false;
        }
    if (!(c->fov_y > 0 && c->fov_y < 180)) {
        tyn__set_error(err, "%s.fov_y: expected degrees in (0, 180), got %g", where, (double)c->fov_y);
        return false;
    }
    if (!(c->near_plane > 0 && c->near_plane <= TYN_COORD_MAX)) {
        tyn__set_error(err, "%s.near: expected a number > 0, got %g", where, (double)c->near_plane);
        return false;
    }
    if (!(c->far_plane > c->near_plane && isfinite(c->far_plane))) {
        tyn__set_error(err, "%s.far: expected a number > near (%g), got %g", where, (double)c->near_plane,
                       (double)c->far_plane);
        return false;
    }
    double f[3], fl = 0, ul = 0, cl = 0;
    for (int i = 0; i < 3; i++) {
        f[i] = (double)c->target[i] - c->position[i];
        fl += f[i] * f[i];
        ul += (double)c->up[i] * c->up[i];
    }
    double cx = f[1] * c->up[2] - f[2] * c->up[1], cy = f[2] * c->up[0] - f[0] * c->up[2], cz = f[0] * c->up[1] - f[1] * c->up[0];
    cl = cx * cx + cy * cy + cz * cz;
    if (!(fl > 0)) {
        tyn__set_error(err, "%s.target: expected a point other than the camera's position", where);
        return false;
    }
    if (!(ul > 0)) {
        tyn__set_error(err, "%s.up: expected a non-zero vector", where);
        return false;
    }
    if (!(sqrt(cl) > 1e-6 * sqrt(fl) * sqrt(ul))) {
        tyn__set_error(err, "%s.up: expected a vector not parallel to the view direction (target - position)", where);
        return false;
    }
    return true;
}

bool tyn_scene_validate(const tyn_scene *s, tyn_error *err)
{
    if (!tyn__have(s, "scene", err)) return false;
    const char *file = s->path[0] ? s->path : s->name;
    char where[160];
    tyn_error e;
    for (int i = 0; i < s->num_objects; i++) {
        const tyn_mesh *m = &s->objects[i].mesh;
        float M[16];
        tyn_transform_matrix(&s->objects[i].transform, M);
        for (int k = 0; k < 8; k++) { /* the mesh's box placed by its transform */
            float p[3] = {k & 1 ? m->bounds_max[0] : m->bounds_min[0], k & 2 ? m->bounds_max[1] : m->bounds_min[1],
                          k & 4 ? m->bounds_max[2] : m->bounds_min[2]};
            for (int r = 0; r < 3; r++) {
                double w = (double)M[r] * p[0] + (double)M[4 + r] * p[1] + (double)M[8 + r] * p[2] + M[12 + r];
                if (!coord_ok(w)) {
                    tyn__set_error(err, "%s: objects[%d] ('%s'): expected vertices within +-%g m of the origin, got a "
                                   "coordinate %g", file, i, s->objects[i].name, TYN_COORD_MAX, w);
                    return false;
                }
            }
        }
    }
    if (!tyn_camera_validate(&s->camera, "camera", &e)) {
        tyn__set_error(err, "%s: %s", file, e.msg);
        return false;
    }
    for (int i = 0; i < s->num_lights; i++) {
        snprintf(where, sizeof where, "lights[%d]", i);
        if (!tyn_light_validate(&s->lights[i], where, &e)) {
            tyn__set_error(err, "%s: %s%s%s%s", file, e.msg, s->lights[i].name[0] ? " (light '" : "", s->lights[i].name,
                           s->lights[i].name[0] ? "')" : "");
            return false;
        }
    }
    if (s->has_medium && !tyn_medium_validate(&s->medium, &e)) {
        tyn__set_error(err, "%s: %s", file, e.msg);
        return false;
    }
    /* every key of the medium's animation, as the medium it makes: what lies between two
     * keys is then valid too (each limit is an interval), so the renderer checks the
     * medium once, here, not at every time it is set to */
    const tyn_track3 *tracks[3] = {&s->medium_anim.extinction, &s->medium_anim.albedo, &s->medium_anim.ambient};
    for (int t = 0; s->has_medium && t < 3; t++)
        for (int k = 0; k < tracks[t]->count; k++) {
            tyn_medium m = s->medium;
            double *field = t == 0 ? m.extinction : t == 1 ? m.albedo : m.ambient;
            for (int c = 0; c < 3; c++) field[c] = tracks[t]->keys[k].value[c];
            if (!tyn_medium_validate(&m, &e)) {
                tyn__set_error(err, "%s: medium animation, key %d (time %g): %s", file, k, (double)tracks[t]->keys[k].time,
                               e.msg);
                return false;
            }
        }
    return true;
}
