/* The JSON scene reader (cJSON). Strict: unknown fields, wrong types, NaN, negative
 * sizes and absurd requests are errors naming the file and the JSON path of the field. */
#include "internal.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/base.h"
#include "json_read.h"

bool tyn__scene_files_allowed = true;
long tyn__scene_max_triangles = TYN__MAX_TRIANGLES_PER_OBJECT;

/* ---------------------------------------------------------------------------------- */

static bool read_camera(jctx *c, const cJSON *v, tyn_camera *cam)
{
    static const char *const fields[] = {"position", "target", "up", "fov_y", "near", "far", NULL};
    if (!tyn__json_want_object(c, v) || !tyn__json_check_fields(c, v, fields)) return false;
    tyn_camera d = *cam;
    double fov, nearp, farp;
    if (!tyn__json_get_vec(c, v, "position", 3, false, d.position, R_ANY, cam->position) ||
        !tyn__json_get_vec(c, v, "target", 3, false, d.target, R_ANY, cam->target) ||
        !tyn__json_get_vec(c, v, "up", 3, false, d.up, R_ANY, cam->up) || !tyn__json_get_num(c, v, "fov_y", false, d.fov_y, R_ANY, &fov) ||
        !tyn__json_get_num(c, v, "near", false, d.near_plane, R_POS, &nearp) ||
        !tyn__json_get_num(c, v, "far", false, d.far_plane, R_POS, &farp))
        return false;
    cam->fov_y = (float)fov;
    cam->near_plane = (float)nearp;
    cam->far_plane = (float)farp;
    tyn_error e;
    return tyn__json_jcheck(c, tyn_camera_validate(cam, c->path, &e), &e); /* what the API's setter checks */
}

static bool read_track(jctx *c, const cJSON *keys, const char *field, int n, range r, tyn_track3 *tr, bool rgb)
{
    /* keys were validated as an array of objects with "time"; collect those with field */
    int count = 0;
    for (const cJSON *k = keys->child; k; k = k->next)
        if (cJSON_GetObjectItemCaseSensitive(k, field)) count++;
    if (!count) return true;
    tr->keys = tyn__xcalloc((size_t)count, sizeof *tr->keys);
    int i = 0, j = 0;
    for (const cJSON *k = keys->child; k; k = k->next, j++) {
        const cJSON *v = cJSON_GetObjectItemCaseSensitive(k, field);
        if (!v) continue;
        size_t s = tyn__json_push_index(c, j);
        double t;
        bool ok = tyn__json_get_num(c, k, "time", true, 0, R_NONNEG, &t);
        if (ok) {
            size_t s2 = tyn__json_push_key(c, field);
            ok = rgb ? tyn__json_rgb_value(c, v, r, tr->keys[i].value) : tyn__json_vec_value(c, v, n, tr->keys[i].value, r);
            tyn__json_pop(c, s2);
        }
        if (ok && i > 0 && !(t > tr->keys[i - 1].time)) {
            size_t s2 = tyn__json_push_key(c, "time");
            ok = tyn__json_jfail(c, "expected times in increasing order, got %g after %g", t, tr->keys[i - 1].time);
            tyn__json_pop(c, s2);
        }
        tyn__json_pop(c, s);
        if (!ok) { tr->count = i; return false; }
        tr->keys[i].time = (float)t;
        i++;
    }
    tr->count = i;
    return true;
}

static bool read_keys(jctx *c, const cJSON *obj, const char *const *fields, float *duration, const cJSON **out)
{
    const cJSON *keys;
    if (!tyn__json_get_array(c, obj, "keys", &keys)) return false;
    *out = keys;
    if (!keys) return true;
    size_t s = tyn__json_push_key(c, "keys");
    int i = 0;
    for (const cJSON *k = keys->child; k; k = k->next, i++) {
        size_t s2 = tyn__json_push_index(c, i);
        bool ok = tyn__json_want_object(c, k) && tyn__json_check_fields(c, k, fields);
        double t = 0;
        if (ok) ok = tyn__json_get_num(c, k, "time", true, 0, R_NONNEG, &t);
        tyn__json_pop(c, s2);
        if (!ok) { tyn__json_pop(c, s); return false; }
        if (t > *duration) *duration = (float)t;
    }
    tyn__json_pop(c, s);
    return true;
}

static bool read_phase(jctx *c, const cJSON *v, tyn_phase *out)
{
    static const char *const fields[] = {"type", "g", "k", "lobes", "samples", NULL};
    if (!tyn__json_want_object(c, v) || !tyn__json_check_fields(c, v, fields)) return false;
    const char *type;
    if (!tyn__json_get_string(c, v, "type", true, &type)) return false;
    tyn_phase_desc d = {0};
    size_t s;
    if (!tyn_phase_type_from_name(type, &d.type)) {
        s = tyn__json_push_key(c, "type");
        tyn__json_jfail(c, "unknown phase function '%s' (expected isotropic, henyey-greenstein, schlick, rayleigh, mie-hazy, "
                 "mie-murky, lobes or tabulated)", type);
        tyn__json_pop(c, s);
        return false;
    }
    double g = 0, k = 0;
    if (d.type == TYN_PHASE_HENYEY_GREENSTEIN && !tyn__json_get_num(c, v, "g", true, 0, R_ASYM, &g)) return false;
    if (d.type == TYN_PHASE_SCHLICK && !tyn__json_get_num(c, v, "k", true, 0, R_ASYM, &k)) return false;
    d.g = g;
    d.k = k;
    double *samples = NULL;
    if (d.type == TYN_PHASE_LOBES) {
        const cJSON *lobes;
        if (!tyn__json_get_array(c, v, "lobes", &lobes)) return false;
        s = tyn__json_push_key(c, "lobes");
        int n = lobes ? cJSON_GetArraySize(lobes) : 0;
        if (n < 1 || n > TYN_PHASE_MAX_LOBES) {
            tyn__json_jfail(c, "expected 1 to %d lobes, got %d", TYN_PHASE_MAX_LOBES, n);
            tyn__json_pop(c, s);
            return false;
        }
        int i = 0;
        for (const cJSON *l = lobes->child; l; l = l->next, i++) {
            static const char *const lf[] = {"type", "g", "k", "weight", NULL};
            size_t s2 = tyn__json_push_index(c, i);
            const char *lt;
            double w, p = 0;
            bool ok = tyn__json_want_object(c, l) && tyn__json_check_fields(c, l, lf) && tyn__json_get_string(c, l, "type", true, &lt);
            if (ok && (!tyn_phase_type_from_name(lt, &d.lobes[i].type) || d.lobes[i].type == TYN_PHASE_LOBES ||
                       d.lobes[i].type == TYN_PHASE_TABULATED)) {
                size_t s3 = tyn__json_push_key(c, "type");
                ok = tyn__json_jfail(c, "expected isotropic, henyey-greenstein, schlick, rayleigh, mie-hazy or mie-murky, got '%s'", lt);
                tyn__json_pop(c, s3);
            }
            if (ok && d.lobes[i].type == TYN_PHASE_HENYEY_GREENSTEIN) ok = tyn__json_get_num(c, l, "g", true, 0, R_ASYM, &p);
            if (ok && d.lobes[i].type == TYN_PHASE_SCHLICK) ok = tyn__json_get_num(c, l, "k", true, 0, R_ASYM, &p);
            if (ok) ok = tyn__json_get_num(c, l, "weight", false, 1.0, R_POS, &w);
            tyn__json_pop(c, s2);
            if (!ok) { tyn__json_pop(c, s); return false; }
            d.lobes[i].param = p;
            d.lobes[i].weight = w;
        }
        d.num_lobes = n;
        tyn__json_pop(c, s);
    }
    if (d.type == TYN_PHASE_TABULATED) {
        const cJSON *arr;
        if (!tyn__json_get_array(c, v, "samples", &arr)) return false;
        s = tyn__json_push_key(c, "samples");
        int n = arr ? cJSON_GetArraySize(arr) : 0;
        if (n < 2 || n > TYN_PHASE_MAX_SAMPLES) {
            tyn__json_jfail(c, "expected 2 to %d samples of p(theta), theta uniform on [0, pi], got %d", TYN_PHASE_MAX_SAMPLES, n);
            tyn__json_pop(c, s);
            return false;
        }
        samples = tyn__xmalloc(sizeof(double) * (size_t)n);
        int i = 0;
        for (const cJSON *e = arr->child; e; e = e->next, i++) {
            size_t s2 = tyn__json_push_index(c, i);
            bool ok = tyn__json_num_value(c, e, &samples[i]) && tyn__json_check_range(c, samples[i], R_NONNEG);
            tyn__json_pop(c, s2);
            if (!ok) { free(samples); tyn__json_pop(c, s); return false; }
        }
        tyn__json_pop(c, s);
        d.num_samples = n;
        d.samples = samples;
    }
    tyn_error perr;
    bool ok = tyn_phase_init(&d, out, &perr);
    free(samples);
    if (!ok) {
        /* the phase layer names its own fields ("phase.samples: ..."): graft them onto the path */
        const char *m = strncmp(perr.msg, "phase", 5) == 0 ? perr.msg + 5 : perr.msg;
        const char *colon = strchr(m, ':');
        if (m[0] == '.' && colon) {
            size_t n = strlen(c->path);
            snprintf(c->path + n, sizeof c->path - n, "%.*s", (int)(colon - m), m);
            tyn__json_jfail(c, "%s", colon[1] == ' ' ? colon + 2 : colon + 1);
            tyn__json_pop(c, n);
            return false;
        }
        return tyn__json_jfail(c, "%s", m[0] == ':' ? m + 2 : m);
    }
    return true;
}

static bool read_medium(jctx *c, const cJSON *v, tyn_scene *sc)
{
    static const char *const fields[] = {"extinction", "albedo", "phase", "ambient", "bounds", "keys", NULL};
    if (!tyn__json_want_object(c, v) || !tyn__json_check_fields(c, v, fields)) return false;
    const cJSON *bx = cJSON_GetObjectItemCaseSensitive(v, "bounds");
    if (bx) { /* an axis-aligned box, clear air outside */
        static const char *const bf[] = {"min", "max", NULL};
        size_t s = tyn__json_push_key(c, "bounds");
        float lo[3], hi[3];
        bool ok = tyn__json_want_object(c, bx) && tyn__json_check_fields(c, bx, bf) && tyn__json_get_vec(c, bx, "min", 3, true, NULL, R_ANY, lo) &&
                  tyn__json_get_vec(c, bx, "max", 3, true, NULL, R_ANY, hi);
        for (int i = 0; ok && i < 3; i++)
            if (!(lo[i] < hi[i])) {
                size_t s2 = tyn__json_push_key(c, "max");
                tyn__json_push_index(c, i);
                ok = tyn__json_jfail(c, "expected a number > min[%d] (%g), got %g", i, lo[i], hi[i]);
                tyn__json_pop(c, s2);
            }
        tyn__json_pop(c, s);
        if (!ok) return false;
        sc->medium.bounded = true;
        for (int i = 0; i < 3; i++) {
            sc->medium.bounds_min[i] = lo[i];
            sc->medium.bounds_max[i] = hi[i];
        }
    }
    float e[3], a[3], l[3];
    if (!tyn__json_get_rgb(c, v, "extinction", false, 0.1f, R_NONNEG, e) || !tyn__json_get_rgb(c, v, "albedo", false, 0.9f, R_UNIT, a) ||
        !tyn__json_get_rgb(c, v, "ambient", false, 0.0f, R_NONNEG, l))
        return false;
    for (int i = 0; i < 3; i++) {
        sc->medium.extinction[i] = e[i];
        sc->medium.albedo[i] = a[i];
        sc->medium.ambient[i] = l[i];
    }
    const cJSON *ph = cJSON_GetObjectItemCaseSensitive(v, "phase");
    if (ph) {
        size_t s = tyn__json_push_key(c, "phase");
        tyn_phase p;
        bool ok = read_phase(c, ph, &p);
        tyn__json_pop(c, s);
        if (!ok) return false;
        tyn_phase_release(&sc->phase);
        sc->phase = p;
    }
    static const char *const kf[] = {"time", "extinction", "albedo", "ambient", NULL};
    const cJSON *keys;
    if (!read_keys(c, v, kf, &sc->duration, &keys)) return false;
    if (keys) {
        size_t s = tyn__json_push_key(c, "keys");
        bool ok = read_track(c, keys, "extinction", 3, R_NONNEG, &sc->medium_anim.extinction, true) &&
                  read_track(c, keys, "albedo", 3, R_UNIT, &sc->medium_anim.albedo, true) &&
                  read_track(c, keys, "ambient", 3, R_NONNEG, &sc->medium_anim.ambient, true);
        tyn__json_pop(c, s);
        if (!ok) return false;
    }
    sc->has_medium = true;
    return true;
}

static bool read_light(jctx *c, const cJSON *v, tyn_scene *sc)
{
    static const char *const fields[] = {"type", "name", "position", "direction", "intensity",
                                         "inner_cone_deg", "outer_cone_deg", "keys", NULL};
    if (!tyn__json_want_object(c, v) || !tyn__json_check_fields(c, v, fields)) return false;
    const char *type, *name;
    if (!tyn__json_get_string(c, v, "type", false, &type) || !tyn__json_get_string(c, v, "name", false, &name)) return false;
    tyn_light l = {0};
    if (!type) l.type = TYN_LIGHT_POINT;
    else if (!tyn_light_type_parse(type, &l.type)) {
        size_t s = tyn__json_push_key(c, "type");
        tyn__json_jfail(c, "unknown light type '%s' (expected point, spot or directional)", type);
        tyn__json_pop(c, s);
        return false;
    }
    static const float zero[3] = {0, 0, 0}, down[3] = {0, -1, 0};
    double inner, outer;
    if (l.type == TYN_LIGHT_DIRECTIONAL && cJSON_GetObjectItemCaseSensitive(v, "position")) {
        size_t s = tyn__json_push_key(c, "position");
        tyn__json_jfail(c, "not for a directional light (it is infinitely far: give its direction of travel only)");
        tyn__json_pop(c, s);
        return false;
    }
    if (!tyn__json_get_vec(c, v, "position", 3, l.type != TYN_LIGHT_DIRECTIONAL, zero, R_ANY, l.position) ||
        !tyn__json_get_vec(c, v, "direction", 3, false, down, R_ANY, l.direction) ||
        !tyn__json_get_rgb(c, v, "intensity", true, 0, R_NONNEG, l.intensity) ||
        !tyn__json_get_num(c, v, "inner_cone_deg", false, 0.0, R_NONNEG, &inner) ||
        !tyn__json_get_num(c, v, "outer_cone_deg", false, 45.0, R_NONNEG, &outer))
        return false;
    double dl = sqrt((double)l.direction[0] * l.direction[0] + (double)l.direction[1] * l.direction[1] +
                     (double)l.direction[2] * l.direction[2]);
    if (!(dl > 0)) {
        size_t s = tyn__json_push_key(c, "direction");
        tyn__json_jfail(c, "expected a non-zero vector");
        tyn__json_pop(c, s);
        return false;
    }
    for (int i = 0; i < 3; i++) l.direction[i] = (float)(l.direction[i] / dl);
    l.inner_cone_deg = (float)inner;
    l.outer_cone_deg = (float)outer;
    tyn_error e; /* a spot's cone (KHR_lights_punctual's half-angles) and the limits, as the API's setters */
    if (!tyn__json_jcheck(c, tyn_light_validate(&l, c->path, &e), &e)) return false;
    if (name) snprintf(l.name, sizeof l.name, "%s", name);
    static const char *const kf[] = {"time", "position", "intensity", NULL};
    const cJSON *keys;
    if (!read_keys(c, v, kf, &sc->duration, &keys)) return false;
    tyn_light *dst = tyn__scene_add_light(sc);
    *dst = l;
    tyn__scene_finish(sc);
    if (keys) {
        size_t s = tyn__json_push_key(c, "keys");
        tyn_light_anim *a = &sc->light_anim[sc->num_lights - 1];
        bool ok = read_track(c, keys, "position", 3, R_ANY, &a->position, false) &&
                  read_track(c, keys, "intensity", 3, R_NONNEG, &a->intensity, true);
        tyn__json_pop(c, s);
        if (!ok) return false;
    }
    return true;
}

static bool read_material(jctx *c, const cJSON *v, tyn_scene *sc)
{
    static const char *const fields[] = {"name", "diffuse", "specular", "shininess", NULL};
    if (!tyn__json_want_object(c, v) || !tyn__json_check_fields(c, v, fields)) return false;
    const char *name;
    tyn_material m = {0};
    double sh;
    if (!tyn__json_get_string(c, v, "name", true, &name) || !tyn__json_get_rgb(c, v, "diffuse", false, 0.8f, R_UNIT, m.diffuse) ||
        !tyn__json_get_rgb(c, v, "specular", false, 0.0f, R_UNIT, m.specular) ||
        !tyn__json_get_num(c, v, "shininess", false, 16.0, R_NONNEG, &sh))
        return false;
    if (strlen(name) >= sizeof m.name || !name[0]) {
        size_t s = tyn__json_push_key(c, "name");
        tyn__json_jfail(c, "expected a name of 1 to %zu characters", sizeof m.name - 1);
        tyn__json_pop(c, s);
        return false;
    }
    for (int i = 0; i < sc->num_materials; i++)
        if (!strcmp(sc->materials[i].name, name)) {
            size_t s = tyn__json_push_key(c, "name");
            tyn__json_jfail(c, "material '%s' is defined twice", name);
            tyn__json_pop(c, s);
            return false;
        }
    snprintf(m.name, sizeof m.name, "%s", name);
    m.shininess = (float)sh;
    tyn__scene_add_material(sc, &m);
    return true;
}

static int default_material(tyn_scene *sc)
{
    for (int i = 0; i < sc->num_materials; i++)
        if (!strcmp(sc->materials[i].name, "default")) return i;
    tyn_material m = {"default", {0.8f, 0.8f, 0.8f}, {0, 0, 0}, 16.0f};
    return tyn__scene_add_material(sc, &m);
}

/* true (and an error) when a tessellation asks for more triangles than an object may have */
static bool too_many(jctx *c, double n)
{
    if (n > (double)tyn__scene_max_triangles) {
        tyn__json_jfail(c, "this tessellation would make %.3g triangles; at most %ld per object", n, tyn__scene_max_triangles);
        return true;
    }
    return false;
}

static void resolve_path(const jctx *c, const char *file, char *out, size_t n)
{
    if (file[0] == '/' || !c->dir[0]) snprintf(out, n, "%s", file);
    else snprintf(out, n, "%s/%s", c->dir, file);
}

/* the keyframes of the object just added (keys validated by read_keys; NULL: none) */
static bool object_keys(jctx *c, const cJSON *keys, tyn_scene *sc)
{
    if (!keys) return true;
    size_t s = tyn__json_push_key(c, "keys");
    tyn_object_anim *a = &sc->object_anim[sc->num_objects - 1];
    bool ok = read_track(c, keys, "translate", 3, R_ANY, &a->translate, false) &&
              read_track(c, keys, "rotate_deg", 3, R_ANY, &a->rotate_deg, false) &&
              read_track(c, keys, "scale", 3, R_POS, &a->scale, true);
    tyn__json_pop(c, s);
    return ok;
}

static bool read_object(jctx *c, const cJSON *v, tyn_scene *sc)
{
    static const char *const common[] = {"type", "name", "material", "casts_shadows", "translate", "rotate_deg", "scale", "keys"};
    if (!tyn__json_want_object(c, v)) return false;
    const char *type;
    if (!tyn__json_get_string(c, v, "type", true, &type)) return false;
    tyn_object_type ot = TYN_OBJECT_TYPE_COUNT;
    for (int i = 0; i < TYN_OBJECT_TYPE_COUNT; i++)
        if (!strcmp(type, tyn_object_type_name((tyn_object_type)i))) ot = (tyn_object_type)i;
    if (ot == TYN_OBJECT_TYPE_COUNT) {
        size_t s = tyn__json_push_key(c, "type");
        tyn__json_jfail(c, "unknown object type '%s' (expected plane, box, sphere, cylinder, cone, torus, heightfield or mesh)", type);
        tyn__json_pop(c, s);
        return false;
    }
    static const char *const specific[TYN_OBJECT_TYPE_COUNT][8] = {
        {"point", "normal", "size", "subdivisions"},
        {"min", "max"},
        {"center", "radius", "subdivisions"},
        {"base", "radius", "height", "segments", "caps"},
        {"base", "radius", "height", "segments", "cap"},
        {"center", "major_radius", "minor_radius", "segments", "rings"},
        {"center", "size", "resolution", "heights", "amplitude", "seed"},
        {"file"},
    };
    const char *fields[20];
    int nf = 0;
    for (int i = 0; i < 8; i++) fields[nf++] = common[i];
    for (int i = 0; i < 8 && specific[ot][i]; i++) fields[nf++] = specific[ot][i];
    fields[nf] = NULL;
    if (!tyn__json_check_fields(c, v, fields)) return false;

    const char *name, *matname;
    bool shadows;
    tyn_transform tr;
    tyn__transform_identity(&tr);
    static const float zero[3] = {0, 0, 0};
    if (!tyn__json_get_string(c, v, "name", false, &name) || !tyn__json_get_string(c, v, "material", false, &matname) ||
        !tyn__json_get_bool(c, v, "casts_shadows", true, &shadows) ||
        !tyn__json_get_vec(c, v, "translate", 3, false, zero, R_ANY, tr.translate) ||
        !tyn__json_get_vec(c, v, "rotate_deg", 3, false, zero, R_ANY, tr.rotate_deg) ||
        !tyn__json_get_rgb(c, v, "scale", false, 1.0f, R_POS, tr.scale))
        return false;
    int mat = -1;
    if (matname) {
        for (int i = 0; i < sc->num_materials; i++)
            if (!strcmp(sc->materials[i].name, matname)) mat = i;
        if (mat < 0) {
            size_t s = tyn__json_push_key(c, "material");
            tyn__json_jfail(c, "undefined material '%s' (define it under \"materials\")", matname);
            tyn__json_pop(c, s);
            return false;
        }
    }
    static const char *const kf[] = {"time", "translate", "rotate_deg", "scale", NULL};
    const cJSON *keys;
    if (!read_keys(c, v, kf, &sc->duration, &keys)) return false;

    tyn__soup soup = {0};
    bool ok = true;
    size_t s;
    switch (ot) {
    case TYN_OBJECT_PLANE: {
        float p[3], n[3];
        double size;
        int sub;
        static const float up[3] = {0, 1, 0};
        ok = tyn__json_get_vec(c, v, "point", 3, false, zero, R_ANY, p) && tyn__json_get_vec(c, v, "normal", 3, false, up, R_ANY, n) &&
             tyn__json_get_num(c, v, "size", true, 0, R_POS, &size) && tyn__json_get_int(c, v, "subdivisions", 1, 1, INT_MAX, &sub);
        if (!ok) break;
        s = tyn__json_push_key(c, "subdivisions");
        if (too_many(c, 2.0 * sub * sub)) ok = false;
        tyn__json_pop(c, s);
        double nl = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
        if (ok && !(nl > 0)) {
            s = tyn__json_push_key(c, "normal");
            ok = tyn__json_jfail(c, "expected a non-zero vector");
            tyn__json_pop(c, s);
        }
        if (!ok) break;
        for (int i = 0; i < 3; i++) n[i] = (float)(n[i] / nl);
        tyn__gen_plane(&soup, p, n, (float)size, sub);
        break;
    }
    case TYN_OBJECT_BOX: {
        float lo[3], hi[3];
        ok = tyn__json_get_vec(c, v, "min", 3, true, zero, R_ANY, lo) && tyn__json_get_vec(c, v, "max", 3, true, zero, R_ANY, hi);
        if (!ok) break;
        for (int i = 0; i < 3 && ok; i++)
            if (!(hi[i] > lo[i])) {
                s = tyn__json_push_key(c, "max");
                size_t s2 = tyn__json_push_index(c, i);
                ok = tyn__json_jfail(c, "expected a number > min[%d] (%g), got %g", i, lo[i], hi[i]);
                tyn__json_pop(c, s2);
                tyn__json_pop(c, s);
            }
        if (ok) tyn__gen_box(&soup, lo, hi);
        break;
    }
    case TYN_OBJECT_SPHERE: {
        float ce[3];
        double r;
        int sub;
        ok = tyn__json_get_vec(c, v, "center", 3, false, zero, R_ANY, ce) && tyn__json_get_num(c, v, "radius", true, 0, R_POS, &r) &&
             tyn__json_get_int(c, v, "subdivisions", 3, 0, INT_MAX, &sub);
        if (!ok) break;
        s = tyn__json_push_key(c, "subdivisions");
        if (too_many(c, 20.0 * pow(4.0, sub))) ok = false;
        tyn__json_pop(c, s);
        if (ok) tyn__gen_sphere(&soup, ce, (float)r, sub);
        break;
    }
    case TYN_OBJECT_CYLINDER:
    case TYN_OBJECT_CONE: {
        float b[3];
        double r, h;
        int seg;
        bool caps;
        bool cyl = ot == TYN_OBJECT_CYLINDER;
        ok = tyn__json_get_vec(c, v, "base", 3, false, zero, R_ANY, b) && tyn__json_get_num(c, v, "radius", true, 0, R_POS, &r) &&
             tyn__json_get_num(c, v, "height", true, 0, R_POS, &h) && tyn__json_get_int(c, v, "segments", 32, 3, INT_MAX, &seg) &&
             tyn__json_get_bool(c, v, cyl ? "caps" : "cap", true, &caps);
        if (!ok) break;
        s = tyn__json_push_key(c, "segments");
        if (too_many(c, 4.0 * seg)) ok = false;
        tyn__json_pop(c, s);
        if (!ok) break;
        if (cyl) tyn__gen_cylinder(&soup, b, (float)r, (float)h, seg, caps);
        else tyn__gen_cone(&soup, b, (float)r, (float)h, seg, caps);
        break;
    }
    case TYN_OBJECT_TORUS: {
        float ce[3];
        double R, r;
        int seg, rings;
        ok = tyn__json_get_vec(c, v, "center", 3, false, zero, R_ANY, ce) && tyn__json_get_num(c, v, "major_radius", true, 0, R_POS, &R) &&
             tyn__json_get_num(c, v, "minor_radius", true, 0, R_POS, &r) && tyn__json_get_int(c, v, "segments", 48, 3, INT_MAX, &seg) &&
             tyn__json_get_int(c, v, "rings", 24, 3, INT_MAX, &rings);
        if (!ok) break;
        s = tyn__json_push_key(c, "segments");
        if (too_many(c, 2.0 * seg * rings)) ok = false;
        tyn__json_pop(c, s);
        if (ok) tyn__gen_torus(&soup, ce, (float)R, (float)r, seg, rings);
        break;
    }
    case TYN_OBJECT_HEIGHTFIELD: {
        float ce[3], size[2], res[2] = {64, 64}, def_res[2] = {64, 64};
        double amp;
        int seed;
        ok = tyn__json_get_vec(c, v, "center", 3, false, zero, R_ANY, ce) && tyn__json_get_vec(c, v, "size", 2, true, zero, R_POS, size) &&
             tyn__json_get_vec(c, v, "resolution", 2, false, def_res, R_ANY, res) &&
             tyn__json_get_num(c, v, "amplitude", false, 1.0, R_ANY, &amp) && tyn__json_get_int(c, v, "seed", 1, 0, INT_MAX, &seed);
        if (!ok) break;
        s = tyn__json_push_key(c, "resolution");
        for (int i = 0; i < 2 && ok; i++)
            if (!(res[i] >= 2 && res[i] == floorf(res[i]))) {
                size_t s2 = tyn__json_push_index(c, i);
                ok = tyn__json_jfail(c, "expected an integer >= 2 (vertices along the side), got %g", res[i]);
                tyn__json_pop(c, s2);
            }
        if (ok && too_many(c, 2.0 * (res[0] - 1.0) * (res[1] - 1.0))) ok = false;
        tyn__json_pop(c, s);
        if (!ok) break;
        int nx = (int)res[0], nz = (int)res[1];
        const cJSON *hs;
        float *heights = NULL;
        ok = tyn__json_get_array(c, v, "heights", &hs);
        if (ok && hs) {
            s = tyn__json_push_key(c, "heights");
            if (cJSON_GetArraySize(hs) != nx * nz) ok = tyn__json_jfail(c, "expected %d numbers (resolution[0] x resolution[1]), got %d", nx * nz, cJSON_GetArraySize(hs));
            if (ok) {
                heights = tyn__xmalloc(sizeof(float) * (size_t)nx * nz);
                int i = 0;
                for (const cJSON *e = hs->child; e && ok; e = e->next, i++) {
                    size_t s2 = tyn__json_push_index(c, i);
                    double d;
                    ok = tyn__json_num_value(c, e, &d);
                    heights[i] = (float)d;
                    tyn__json_pop(c, s2);
                }
            }
            tyn__json_pop(c, s);
        }
        if (ok) tyn__gen_heightfield(&soup, ce, size, nx, nz, heights, (float)amp, (unsigned)seed);
        free(heights);
        break;
    }
    case TYN_OBJECT_MESH: {
        const char *file;
        ok = tyn__json_get_string(c, v, "file", true, &file);
        if (!ok) break;
        if (!tyn__scene_files_allowed) {
            s = tyn__json_push_key(c, "file");
            ok = tyn__json_jfail(c, "mesh files are not read here");
            tyn__json_pop(c, s);
            break;
        }
        char full[2048];
        resolve_path(c, file, full, sizeof full);
        s = tyn__json_push_key(c, "file");
        char jp[512];
        snprintf(jp, sizeof jp, "%s", c->path);
        tyn__json_pop(c, s);
        tyn__import_opts io = {.file = full, .json_path = jp, .material = mat, .merge = true,
                               .transform = tr, .casts_shadows = shadows, .object_name = name};
        int before = sc->num_objects;
        if (!tyn__import(sc, &io, c->err)) {
            c->failed = true;
            return false;
        }
        if (mat < 0)
            for (int i = before; i < sc->num_objects; i++)
                if (sc->objects[i].material < 0) sc->objects[i].material = default_material(sc);
        tyn__scene_finish(sc);
        return object_keys(c, keys, sc);
    }
    default: break;
    }
    if (!ok) { tyn__soup_free(&soup); return false; }
    char label[600];
    snprintf(label, sizeof label, "%s: %s", c->file, c->path);
    tyn_mesh mesh;
    if (!tyn__soup_to_mesh(&soup, label, &mesh, c->err)) { c->failed = true; return false; }
    tyn_object *o = tyn__scene_add_object(sc);
    o->type = ot;
    o->mesh = mesh;
    o->material = mat >= 0 ? mat : default_material(sc);
    o->casts_shadows = shadows;
    o->transform = tr;
    snprintf(o->name, sizeof o->name, "%s", name ? name : type);
    tyn__scene_finish(sc);
    return object_keys(c, keys, sc);
}

static bool read_list(jctx *c, const cJSON *root, const char *key, tyn_scene *sc,
                      bool (*item)(jctx *, const cJSON *, tyn_scene *))
{
    const cJSON *arr;
    if (!tyn__json_get_array(c, root, key, &arr)) return false;
    if (!arr) return true;
    size_t s = tyn__json_push_key(c, key);
    int i = 0;
    for (const cJSON *e = arr->child; e; e = e->next, i++) {
        size_t s2 = tyn__json_push_index(c, i);
        bool ok = item(c, e, sc);
        tyn__json_pop(c, s2);
        if (!ok) { tyn__json_pop(c, s); return false; }
    }
    tyn__json_pop(c, s);
    return true;
}

static void line_col(const char *text, size_t off, int *line, int *col)
{
    *line = 1;
    *col = 1;
    for (size_t i = 0; i < off && text[i]; i++) {
        if (text[i] == '\n') { (*line)++; *col = 1; }
        else (*col)++;
    }
}

bool tyn_scene_parse_json(const char *text, size_t len, const char *path, tyn_scene *out, tyn_error *err)
{
    if (!tyn__have(text, "tyn_scene_parse_json: text", err) || !tyn__have(out, "tyn_scene_parse_json: out", err))
        return false;
    tyn__scene_defaults(out);
    jctx c = {.file = path ? path : "(scene)", .err = err};
    if (path) {
        const char *slash = strrchr(path, '/');
        if (slash) snprintf(c.dir, sizeof c.dir, "%.*s", (int)(slash - path), path);
        snprintf(out->path, sizeof out->path, "%s", path);
    }
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts(text, len, &end, false);
    if (!root) {
        size_t off = end && end >= text ? (size_t)(end - text) : 0;
        int line, col;
        line_col(text, off, &line, &col);
        tyn__json_jfail(&c, "not valid JSON (line %d, column %d)", line, col);
        tyn_scene_release(out);
        return false;
    }
    bool ok = tyn__json_want_object(&c, root);
    static const char *const fields[] = {"name", "camera", "image", "medium", "lights", "materials", "objects", NULL};
    if (ok) ok = tyn__json_check_fields(&c, root, fields);
    const char *name = NULL;
    if (ok) ok = tyn__json_get_string(&c, root, "name", false, &name);
    if (ok) {
        const char *base = path ? strrchr(path, '/') : NULL;
        snprintf(out->name, sizeof out->name, "%s", name ? name : base ? base + 1 : path ? path : "scene");
    }
    const cJSON *v;
    if (ok && (v = cJSON_GetObjectItemCaseSensitive(root, "camera"))) {
        size_t s = tyn__json_push_key(&c, "camera");
        ok = read_camera(&c, v, &out->camera);
        tyn__json_pop(&c, s);
    }
    if (ok && (v = cJSON_GetObjectItemCaseSensitive(root, "image"))) {
        static const char *const f[] = {"width", "height", NULL};
        size_t s = tyn__json_push_key(&c, "image");
        ok = tyn__json_want_object(&c, v) && tyn__json_check_fields(&c, v, f) && tyn__json_get_int(&c, v, "width", 640, 1, 16384, &out->width) &&
             tyn__json_get_int(&c, v, "height", 360, 1, 16384, &out->height);
        tyn__json_pop(&c, s);
    }
    if (ok && (v = cJSON_GetObjectItemCaseSensitive(root, "medium"))) {
        size_t s = tyn__json_push_key(&c, "medium");
        ok = read_medium(&c, v, out);
        tyn__json_pop(&c, s);
    }
    if (ok) ok = read_list(&c, root, "materials", out, read_material);
    if (ok) ok = read_list(&c, root, "lights", out, read_light);
    if (ok) ok = read_list(&c, root, "objects", out, read_object);
    /* sunlight in an unbounded medium never arrives: a directional light needs bounds */
    for (int i = 0; ok && out->has_medium && !out->medium.bounded && i < out->num_lights; i++)
        if (out->lights[i].type == TYN_LIGHT_DIRECTIONAL) {
            size_t s = tyn__json_push_key(&c, "medium");
            size_t s2 = tyn__json_push_key(&c, "bounds");
            ok = tyn__json_jfail(&c, "missing: light %d is directional, and sunlight in an unbounded medium never arrives: give "
                           "the medium a box ({\"min\": [x, y, z], \"max\": [x, y, z]}) outside which the air is clear",
                       i);
            tyn__json_pop(&c, s2);
            tyn__json_pop(&c, s);
        }
    cJSON_Delete(root);
    if (!ok) {
        tyn_scene_release(out);
        return false;
    }
    tyn__scene_finish(out);
    if (!tyn_scene_validate(out, err)) { /* what the fields' own checks leave: the limits */
        tyn_scene_release(out);
        return false;
    }
    return true;
}
