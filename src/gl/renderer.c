/* The scene layer (include/tyndall/gl.h, docs/gl-passes.md): a renderer made from a
 * tyn_scene is an effect (effect.c) made from the scene's medium, phase function, lights
 * and materials, with every scene object registered as a drawn instance of its own mesh
 * (borrowed from the scene, which outlives the renderer), through the same instance
 * path as an engine's casters. The scene's animation (set_time) and set_transform place
 * those instances and replace the lights, the medium and the camera. Also the render
 * modes' names. */
#include "tyndall/gl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gl/effect.h"

static const char *const mode_names[TYN_MODE_COUNT] = {
    [TYN_MODE_FULL] = "full", [TYN_MODE_CLASSIC] = "classic", [TYN_MODE_SCATTER] = "scatter",
    [TYN_MODE_RAYMARCH] = "raymarch", [TYN_MODE_FROXEL] = "froxel"};

const char *tyn_render_mode_name(tyn_render_mode mode)
{
    return (int)mode >= 0 && (int)mode < TYN_MODE_COUNT ? mode_names[mode] : NULL;
}

bool tyn_render_mode_parse(const char *name, tyn_render_mode *out)
{
    int m = tyn__name_find(mode_names, TYN_MODE_COUNT, name);
    if (m >= 0 && out) *out = (tyn_render_mode)m;
    return m >= 0;
}

tyn_renderer *tyn_renderer_create(const tyn_scene *s, const tyn_renderer_desc *desc, tyn_error *err)
{
    if (!desc) {
        tyn__set_error(err, "renderer: desc is NULL (zero-initialise a tyn_renderer_desc for the defaults)");
        return NULL;
    }
    if (!tyn_scene_validate(s, err)) return NULL;
    tyn__effect_init in = {.desc = *desc, .medium = s->has_medium ? &s->medium : NULL, .phase = &s->phase,
                           .lights = s->lights, .num_lights = s->num_lights, .materials = s->materials,
                           .num_materials = s->num_materials, .camera = s->camera};
    in.desc.width = desc->width > 0 ? desc->width : s->width;
    in.desc.height = desc->height > 0 ? desc->height : s->height;
    tyn_renderer *r = tyn__effect_create(&in, err);
    if (!r) return NULL;
    r->scene = s;
    r->transforms = tyn__xcalloc((size_t)s->num_objects + 1, sizeof *r->transforms);
    r->scene_lights = tyn__xcalloc((size_t)s->num_lights + 1, sizeof *r->scene_lights);
    /* each object an instance of its mesh, ids 0 .. n - 1; the caller's count from n */
    static const float identity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    tyn__gl_caller_state saved;
    tyn__effect_enter(r, &saved);
    for (int i = 0; i < s->num_objects; i++) {
        const tyn_object *o = &s->objects[i];
        tyn__effect_add_instance(r, tyn__effect_add_mesh(r, &o->mesh, false), identity, o->material, o->casts_shadows,
                                 true);
    }
    tyn__effect_leave(r, &saved, "renderer: meshes", NULL);
    r->base = s->num_objects;
    tyn__effect_objects_changed(r);
    tyn_renderer_set_time(r, 0.0f);
    return r;
}

void tyn_renderer_destroy(tyn_renderer *r)
{
    if (!r) return;
    free(r->transforms);
    free(r->scene_lights);
    tyn__effect_destroy(r);
}

/* the scene's objects where their transforms put them */
static void place_objects(tyn_renderer *r)
{
    for (int i = 0; i < r->scene->num_objects; i++) {
        float M[16];
        tyn_transform_matrix(&r->transforms[i], M);
        tyn__effect_place(r, i, M);
    }
}

void tyn_renderer_set_time(tyn_renderer *r, float time)
{
    if (!r || !r->scene) return; /* an effect from a desc has no animation */
    const tyn_scene *s = r->scene;
    tyn_scene_at_time(s, time, r->scene_lights, &r->medium, r->transforms);
    tyn__effect_set_lights(r, r->scene_lights, s->num_lights);
    r->camera = s->camera;
    r->has_medium = s->has_medium;
    place_objects(r);
}

bool tyn_renderer_set_transform(tyn_renderer *r, int object, const tyn_transform *t, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err) || !tyn__have(t, "transform", err)) return false;
    int n = r->scene ? r->scene->num_objects : 0;
    if (object < 0 || object >= n) {
        tyn__set_error(err, "object %d: no such object (the scene has %d)", object, n);
        return false;
    }
    for (int i = 0; i < 3; i++)
        if (!isfinite(t->translate[i]) || !isfinite(t->rotate_deg[i]) || !isfinite(t->scale[i]) || t->scale[i] == 0) {
            tyn__set_error(err, "object %d: transform must be finite with non-zero scale", object);
            return false;
        }
    float M[16];
    tyn_transform_matrix(t, M);
    tyn__effect_place(r, object, M);
    return true;
}

bool tyn_renderer_render(tyn_renderer *r, float time, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    tyn_renderer_set_time(r, time);
    return tyn_renderer_draw(r, err);
}
