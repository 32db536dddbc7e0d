/* Opening scenes: JSON files, bare mesh files (glTF, OBJ, ...) and the built-in scenes. */
#include "internal.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/base.h"

/* the scenes under scenes/, embedded at build time (builtin_scenes.c, generated) */
extern const tyn__embedded tyn__builtin_scenes[];

static const char *const *names_list(void)
{
    static const char *names[64];
    if (!names[0]) {
        int n = 0;
        for (const tyn__embedded *e = tyn__builtin_scenes; e->name && n < 63; e++) names[n++] = e->name;
        names[n] = NULL;
    }
    return names;
}

const char *const *tyn_scene_builtin_names(void) { return names_list(); }

bool tyn_scene_builtin(const char *name, tyn_scene *out, tyn_error *err)
{
    const char *text = tyn__embedded_find(tyn__builtin_scenes, name);
    if (text) {
        char label[96];
        snprintf(label, sizeof label, "scenes/%s.json", name);
        if (!tyn_scene_parse_json(text, strlen(text), label, out, err)) return false;
        out->path[0] = '\0';
        return true;
    }
    tyn__set_error(err, "'%s' is not a built-in scene or a file", name);
    return false;
}

/* A camera that frames the bounds from the front and a little above. */
static void frame_bounds(tyn_scene *s)
{
    float lo[3], hi[3];
    tyn_scene_bounds(s, lo, hi);
    float c[3], ext = 0.0f;
    for (int i = 0; i < 3; i++) {
        c[i] = 0.5f * (lo[i] + hi[i]);
        ext = fmaxf(ext, hi[i] - lo[i]);
    }
    if (!(ext > 0.0f)) ext = 1.0f;
    float d = 1.2f * ext / tanf(0.5f * s->camera.fov_y * TYN__PI_F / 180.0f);
    s->camera.target[0] = c[0];
    s->camera.target[1] = c[1];
    s->camera.target[2] = c[2];
    s->camera.position[0] = c[0];
    s->camera.position[1] = c[1] + 0.35f * d;
    s->camera.position[2] = c[2] + d;
    s->camera.up[0] = 0.0f;
    s->camera.up[1] = 1.0f;
    s->camera.up[2] = 0.0f;
    s->camera.near_plane = 0.01f * d;
    s->camera.far_plane = 10.0f * d + 4.0f * ext;
}

static bool load_mesh_as_scene(const char *path, tyn_scene *out, tyn_error *err)
{
    tyn__scene_defaults(out);
    snprintf(out->path, sizeof out->path, "%s", path);
    const char *base = strrchr(path, '/');
    snprintf(out->name, sizeof out->name, "%s", base ? base + 1 : path);
    tyn__import_opts o = {.file = path, .json_path = "", .material = -1, .merge = false, .import_lights = true,
                          .import_camera = true, .casts_shadows = true};
    tyn__transform_identity(&o.transform);
    bool had_camera_default = true;
    tyn_camera before = out->camera;
    if (!tyn__import(out, &o, err)) {
        tyn_scene_release(out);
        return false;
    }
    had_camera_default = !memcmp(&before, &out->camera, sizeof before);
    if (had_camera_default) frame_bounds(out);
    /* defaults for what a mesh file does not say: a light fog, and a light above */
    float lo[3], hi[3];
    tyn_scene_bounds(out, lo, hi);
    float ext = fmaxf(fmaxf(hi[0] - lo[0], hi[1] - lo[1]), hi[2] - lo[2]);
    if (!(ext > 0.0f)) ext = 1.0f;
    out->has_medium = true;
    for (int c = 0; c < 3; c++) {
        out->medium.extinction[c] = 0.5f / ext;
        out->medium.albedo[c] = 0.9f;
        out->medium.ambient[c] = 0.0f;
    }
    /* sunlight needs the fog to end (docs/lights.md): with a directional light it is a
     * haze layer over the ground the model stands on, 100 sizes wide (opaque long before
     * its sides, so they are never seen), from the model's base (or below the camera) to a
     * size above the model's top (or above the camera), a sky above it. A box that hugged
     * the model showed as a glowing glass case around it. The sunlight crosses the layer
     * from its top (or for a low sun from its side) to the model: the extinction is also
     * at most 1 over that path, so that the sun still lights the model (a horizontal sun
     * across 50 sizes of haze arrived at e^-25) */
    for (int i = 0; i < out->num_lights; i++)
        if (out->lights[i].type == TYN_LIGHT_DIRECTIONAL) {
            const float *d = out->lights[i].direction, *eye = out->camera.position;
            float mid[3];
            out->medium.bounded = true;
            for (int c = 0; c < 3; c++) {
                mid[c] = 0.5f * (lo[c] + hi[c]);
                out->medium.bounds_min[c] = fminf(mid[c], eye[c]) - 50.0f * ext;
                out->medium.bounds_max[c] = fmaxf(mid[c], eye[c]) + 50.0f * ext;
            }
            out->medium.bounds_min[1] = fminf(lo[1], eye[1] - 0.25f * ext);
            out->medium.bounds_max[1] = fmaxf(hi[1] + ext, eye[1] + 0.5f * ext);
            /* the path from the model's centre towards the sun to the layer's face */
            double from[3] = {mid[0], mid[1], mid[2]}, to_sun[3] = {-d[0], -d[1], -d[2]}, t0, sun_path;
            tyn_medium_span(&out->medium, from, to_sun, &t0, &sun_path);
            for (int c = 0; c < 3; c++) out->medium.extinction[c] = fmin(out->medium.extinction[c], 1.0 / sun_path);
            break;
        }
    /* a file without lights gets one above the model */
    if (out->num_lights == 0) {
        tyn_light *l = tyn__scene_add_light(out);
        l->type = TYN_LIGHT_POINT;
        snprintf(l->name, sizeof l->name, "default");
        l->position[0] = 0.5f * (lo[0] + hi[0]) + 0.3f * ext;
        l->position[1] = hi[1] + 0.5f * ext;
        l->position[2] = 0.5f * (lo[2] + hi[2]) + 0.3f * ext;
        for (int c = 0; c < 3; c++) l->intensity[c] = 2.0f * ext * ext;
    }
    tyn__scene_finish(out);
    if (!tyn_scene_validate(out, err)) {
        tyn_scene_release(out);
        return false;
    }
    return true;
}

bool tyn_scene_load(const char *path, tyn_scene *out, tyn_error *err)
{
    if (!tyn__have(path, "tyn_scene_load: path", err) || !tyn__have(out, "tyn_scene_load: out", err)) return false;
    memset(out, 0, sizeof *out);
    if (!tyn__has_suffix(path, ".json")) return load_mesh_as_scene(path, out, err);
    FILE *f = fopen(path, "rb");
    if (!f) {
        tyn__set_error(err, "%s: cannot open: %s", path, strerror(errno));
        return false;
    }
    size_t cap = 1 << 16, len = 0;
    char *buf = tyn__xmalloc(cap);
    size_t n;
    while ((n = fread(buf + len, 1, cap - len, f)) > 0) {
        len += n;
        if (len == cap) {
            if (cap >= (size_t)256 << 20) {
                fclose(f);
                free(buf);
                tyn__set_error(err, "%s: larger than 256 MiB; not a scene file", path);
                return false;
            }
            cap *= 2;
            char *nb = realloc(buf, cap);
            if (!nb) abort();
            buf = nb;
        }
    }
    bool rd = !ferror(f);
    fclose(f);
    if (!rd) {
        free(buf);
        tyn__set_error(err, "%s: read error", path);
        return false;
    }
    bool ok = tyn_scene_parse_json(buf, len, path, out, err);
    free(buf);
    return ok;
}

bool tyn_scene_open(const char *name, tyn_scene *out, tyn_error *err)
{
    if (!tyn__have(name, "tyn_scene_open: name", err) || !tyn__have(out, "tyn_scene_open: out", err)) return false;
    for (const char *const *b = tyn_scene_builtin_names(); *b; b++)
        if (!strcmp(*b, name)) return tyn_scene_builtin(name, out, err);
    if (!strpbrk(name, "/.")) { /* a bare name: a built-in, else a file in the working folder */
        FILE *probe = fopen(name, "rb");
        if (!probe) {
            char list[512] = "";
            size_t n = 0;
            for (const char *const *b = tyn_scene_builtin_names(); *b && n < sizeof list; b++)
                n += (size_t)snprintf(list + n, sizeof list - n, "%s%s", n ? ", " : "", *b);
            tyn__set_error(err, "%s: not a built-in scene (the built-ins: %s), nor a file: %s", name, list, strerror(errno));
            memset(out, 0, sizeof *out);
            return false;
        }
        fclose(probe);
    }
    return tyn_scene_load(name, out, err);
}
