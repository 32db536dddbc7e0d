/* The renderer (include/tyndall/gl.h): the per-frame state behind the public API, and
 * the frame in the order the paper gives it (docs/gl-renderer.md, docs/gl-passes.md):
 * step 2, the surfaces; per light, steps 1 and 4 (the shadow volumes) and 5 (their
 * crossings), then step 3 (the light pass); or, for the baselines, their passes after
 * the surfaces. Every call that touches GL runs between tyn__gl_enter and tyn__gl_leave,
 * which keep the caller's state and count this call's GL errors. */
#include "tyndall/gl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl/internal.h"

struct tyn_renderer {
    const tyn_scene *scene;
    tyn_renderer_desc desc;
    tyn__gl_debug debug;
    tyn__gl_frame frame;
    tyn__gl_surface_pass surface;
    tyn__gl_shadow_pass shadow;
    tyn__gl_light_pass light;
    tyn__gl_present_pass present;
    tyn__gl_baselines baselines;
    /* the per-frame state: from the scene's animation (tyn_renderer_set_time) or set by the caller */
    tyn_camera camera;
    tyn_light *lights;
    int num_lights, lights_cap;
    tyn_medium medium;
    bool has_medium;
    tyn_transform *transforms;      /* the scene's objects' */
    tyn_frame_timing timing;
    /* what the passes see: the scene with the caller's instances appended to its objects
     * (work.objects = objects), and every object's model matrix */
    tyn_scene work;
    tyn_object *objects;
    float *models;
    /* the caller's meshes (tyn_renderer_add_mesh) and instances of them */
    tyn_mesh *meshes;
    int num_meshes, meshes_cap;
    struct instance { int mesh, object; bool live; } *instances;
    int num_instances, instances_cap;
    tyn_scene *owned;               /* create_effect's scene, released with the renderer */
    /* the per-size state of other sizes that views used, kept for their next turn */
    tyn__gl_size_state sizes[TYN__VIEW_SIZES - 1];
    unsigned long size_clock;
};

/* Makes w x h the current size: a kept one swapped in, or a new one made; the current one
 * is kept (the least recently used kept one released when all TYN__VIEW_SIZES are taken).
 * Inside a GL scope. On failure (out of memory) the current size stays. */
static bool use_size(tyn_renderer *r, int w, int h, tyn_error *err)
{
    tyn__gl_frame *f = &r->frame;
    if (f->width == w && f->height == h) return true;
    int n = TYN__VIEW_SIZES - 1, slot = -1, lru = 0;
    for (int i = 0; i < n; i++) {
        if (r->sizes[i].width == w && r->sizes[i].height == h) slot = i;
        if (r->sizes[i].used < r->sizes[lru].used) lru = i;
    }
    if (slot >= 0) {
        tyn__gl_size_swap(f, &r->shadow, &r->sizes[slot]);
        r->sizes[slot].used = ++r->size_clock;
        return true;
    }
    for (int i = 0; i < n && slot < 0; i++)
        if (r->sizes[i].width == 0) slot = i;
    if (slot < 0) tyn__gl_size_release(&r->sizes[slot = lru]);
    tyn__gl_size_swap(f, &r->shadow, &r->sizes[slot]); /* the current one kept; the frame's now empty */
    r->sizes[slot].used = ++r->size_clock;
    if (tyn__gl_frame_resize(f, w, h, err)) {
        tyn__gl_shadow_resize(&r->shadow, f);
        return true;
    }
    tyn__gl_size_swap(f, &r->shadow, &r->sizes[slot]); /* the failed targets out, the old size back */
    tyn__gl_size_release(&r->sizes[slot]);
    return false;
}

static void release_sizes(tyn_renderer *r)
{
    for (int i = 0; i < TYN__VIEW_SIZES - 1; i++) tyn__gl_size_release(&r->sizes[i]);
}

static bool create_passes(tyn_renderer *r, int width, int height, tyn_error *err)
{
    return tyn__gl_frame_create(&r->frame, &r->work, width, height, err) && tyn__gl_surface_create(&r->surface, err) &&
           tyn__gl_shadow_create(&r->shadow, &r->frame, r->desc.shadows == TYN_SHADOWS_SORTED, err) &&
           tyn__gl_light_create(&r->light, r->desc.mode, !r->desc.no_iss, r->desc.shadows == TYN_SHADOWS_SORTED,
                                r->desc.dss == TYN_DSS_TABLE, err) &&
           tyn__gl_present_create(&r->present, err);
}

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

static bool size_ok(int width, int height, tyn_error *err)
{
    GLint max_size = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
    if (width < 1 || height < 1 || width > max_size || height > max_size) {
        tyn__set_error(err, "renderer: width and height must be 1..%d (GL_MAX_TEXTURE_SIZE of %s), got %dx%d", max_size,
                       tyn_gl_renderer_string(), width, height);
        return false;
    }
    return true;
}

/* sunlight needs a medium that ends */
static bool lights_supported(const tyn_medium *m, const tyn_light *lights, int n, tyn_error *err)
{
    for (int i = 0; i < n; i++)
        if (lights[i].type == TYN_LIGHT_DIRECTIONAL && !m->bounded) {
            tyn__set_error(err, "light %d is directional and the medium has no bounds: sunlight in an unbounded medium "
                                "never arrives (medium.bounds)", i);
            return false;
        }
    return true;
}

tyn_renderer *tyn_renderer_create(const tyn_scene *s, const tyn_renderer_desc *desc, tyn_error *err)
{
    if (!desc) {
        tyn__set_error(err, "renderer: desc is NULL (zero-initialise a tyn_renderer_desc for the defaults)");
        return NULL;
    }
    if (!tyn_scene_validate(s, err)) return NULL;
    if (!glGetString(GL_VERSION)) {
        tyn__set_error(err, "renderer: no OpenGL context is current on this thread: make an OpenGL 4.5 core context "
                            "current first (tyn_gl_headless_create, or your window's)");
        return NULL;
    }
    if (epoxy_gl_version() < 45) {
        tyn__set_error(err, "renderer: OpenGL 4.5 is needed, the current context is %s (%s)",
                       (const char *)glGetString(GL_VERSION), tyn_gl_renderer_string());
        return NULL;
    }
    if (!tyn__gl_baseline_check(&desc->baseline, err)) return NULL;
    if (s->has_medium && !lights_supported(&s->medium, s->lights, s->num_lights, err)) return NULL;
    int width = desc->width > 0 ? desc->width : s->width, height = desc->height > 0 ? desc->height : s->height;
    if (!size_ok(width, height, err)) return NULL;
    tyn_renderer *r = tyn__xcalloc(1, sizeof *r);
    r->scene = s;
    r->desc = *desc;
    r->work = *s;
    r->objects = tyn__xcalloc((size_t)s->num_objects + 1, sizeof *r->objects);
    if (s->num_objects) memcpy(r->objects, s->objects, sizeof *r->objects * (size_t)s->num_objects);
    r->work.objects = r->objects;
    r->models = tyn__xcalloc(16 * ((size_t)s->num_objects + 1), sizeof *r->models);
    tyn__gl_caller_state saved;
    tyn__gl_enter(&r->debug, &saved, &r->frame.state);
    bool ok = create_passes(r, width, height, err);
    ok = tyn__gl_leave(&r->debug, &saved, "renderer: creating", ok ? err : NULL) && ok;
    if (!ok) {
        tyn_renderer_destroy(r);
        return NULL;
    }
    r->lights_cap = s->num_lights + 4;
    r->lights = tyn__xcalloc((size_t)r->lights_cap, sizeof *r->lights);
    tyn__gl_shadow_reserve(&r->shadow, r->lights_cap);
    r->transforms = tyn__xcalloc((size_t)s->num_objects + 1, sizeof *r->transforms);
    tyn_renderer_set_time(r, 0.0f);
    return r;
}

tyn_renderer *tyn_renderer_create_effect(const tyn_effect_desc *d, tyn_error *err)
{
    if (!tyn__have(d, "effect: desc", err) || !tyn__have(d->medium, "effect: medium", err)) return NULL;
    if (d->num_lights < 0 || (d->num_lights > 0 && !d->lights)) {
        tyn__set_error(err, "effect: lights: expected num_lights >= 0 lights, got %d and %s", d->num_lights,
                       d->lights ? "an array" : "NULL");
        return NULL;
    }
    /* a scene of its own: the medium and the lights, one material, no objects, a camera
     * that views replace */
    tyn_scene *s = tyn__xcalloc(1, sizeof *s);
    snprintf(s->name, sizeof s->name, "effect");
    s->width = d->width;
    s->height = d->height;
    s->camera = (tyn_camera){.position = {0, 0, 1}, .up = {0, 1, 0}, .fov_y = 45, .near_plane = 0.05f, .far_plane = 200};
    s->has_medium = true;
    s->medium = *d->medium;
    s->num_materials = 1;
    s->materials = tyn__xcalloc(1, sizeof *s->materials);
    snprintf(s->materials[0].name, sizeof s->materials[0].name, "default");
    for (int c = 0; c < 3; c++) s->materials[0].diffuse[c] = 0.8f;
    s->num_lights = d->num_lights;
    s->lights = tyn__xcalloc((size_t)d->num_lights + 1, sizeof *s->lights);
    if (d->num_lights) memcpy(s->lights, d->lights, sizeof *s->lights * (size_t)d->num_lights);
    tyn_renderer *r = NULL;
    if (tyn_phase_init(&d->phase, &s->phase, err)) {
        tyn_renderer_desc rd = d->options;
        rd.width = d->width;
        rd.height = d->height;
        r = tyn_renderer_create(s, &rd, err);
    }
    if (!r) {
        tyn_scene_release(s);
        free(s);
        return NULL;
    }
    r->owned = s;
    return r;
}

void tyn_renderer_destroy(tyn_renderer *r)
{
    if (!r) return;
    /* the passes a failed create did not make are zero: their destroys do nothing */
    tyn__gl_caller_state saved;
    tyn__gl_enter(&r->debug, &saved, &r->frame.state);
    release_sizes(r);
    tyn__gl_baselines_destroy(&r->baselines);
    tyn__gl_present_destroy(&r->present);
    tyn__gl_light_destroy(&r->light);
    tyn__gl_shadow_destroy(&r->shadow);
    tyn__gl_surface_destroy(&r->surface);
    tyn__gl_frame_destroy(&r->frame);
    tyn__gl_leave(&r->debug, &saved, "renderer: destroying", NULL);
    free(r->lights);
    free(r->transforms);
    free(r->objects);
    free(r->models);
    for (int i = 0; i < r->num_meshes; i++) tyn_mesh_release(&r->meshes[i]);
    free(r->meshes);
    free(r->instances);
    if (r->owned) {
        tyn_scene_release(r->owned);
        free(r->owned);
    }
    free(r);
}

bool tyn_renderer_set_baseline(tyn_renderer *r, const tyn_baseline_desc *b, tyn_error *err)
{
    if (!tyn__gl_baseline_check(b, err)) return false;
    r->desc.baseline = *b;
    return true;
}

static void grow_lights(tyn_renderer *r, int cap)
{
    r->lights = tyn__xrealloc(r->lights, sizeof *r->lights * (size_t)cap);
    tyn__gl_shadow_reserve(&r->shadow, cap);
    r->lights_cap = cap;
}

/* a spot's or a sun's direction made unit (the passes take it as one); every light that
 * reaches here passed tyn_light_validate, so it has a length */
static void unit_direction(tyn_light *l)
{
    if (l->type != TYN_LIGHT_SPOT && l->type != TYN_LIGHT_DIRECTIONAL) return;
    double d = sqrt((double)l->direction[0] * l->direction[0] + (double)l->direction[1] * l->direction[1] +
                    (double)l->direction[2] * l->direction[2]);
    if (d > 0 && isfinite(d))
        for (int i = 0; i < 3; i++) l->direction[i] = (float)(l->direction[i] / d);
}

void tyn_renderer_set_time(tyn_renderer *r, float time)
{
    if (!r) return;
    const tyn_scene *s = r->scene;
    if (r->lights_cap < s->num_lights + 1) grow_lights(r, s->num_lights + 4);
    tyn_scene_at_time(s, time, r->lights, &r->medium, r->transforms);
    for (int i = 0; i < s->num_lights; i++) unit_direction(&r->lights[i]); /* (a loaded scene's are already) */
    r->num_lights = s->num_lights;
    r->camera = s->camera;
    r->has_medium = s->has_medium;
}

bool tyn_renderer_set_camera(tyn_renderer *r, const tyn_camera *camera, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err) || !tyn_camera_validate(camera, "camera", err)) return false;
    r->camera = *camera;
    return true;
}
void tyn_renderer_set_mode(tyn_renderer *r, tyn_render_mode mode, bool no_iss)
{
    if (!r) return;
    r->desc.mode = mode;
    r->desc.no_iss = no_iss;
}
int tyn_renderer_width(const tyn_renderer *r) { return r->frame.width; }
int tyn_renderer_height(const tyn_renderer *r) { return r->frame.height; }
const tyn_camera *tyn_renderer_camera(const tyn_renderer *r) { return &r->camera; }
int tyn_renderer_num_lights(const tyn_renderer *r) { return r->num_lights; }
const tyn_light *tyn_renderer_light(const tyn_renderer *r, int index)
{
    return index >= 0 && index < r->num_lights ? &r->lights[index] : NULL;
}

/* checks a light from the API (as the loader does) and stores it in *out, its direction
 * unit */
static bool light_ok(const tyn_light *l, tyn_light *out, tyn_error *err)
{
    if (!tyn_light_validate(l, "light", err)) return false;
    *out = *l;
    unit_direction(out); /* finite and not zero: tyn_light_validate */
    return true;
}

int tyn_renderer_add_light(tyn_renderer *r, const tyn_light *light, tyn_error *err)
{
    tyn_light l;
    if (!tyn__have(r, "renderer", err)) return -1;
    if (!light_ok(light, &l, err)) return -1;
    if (r->num_lights == r->lights_cap) grow_lights(r, 2 * r->lights_cap + 4);
    r->lights[r->num_lights] = l;
    tyn__gl_shadow_forget(&r->shadow, r->num_lights);
    return r->num_lights++;
}

bool tyn_renderer_set_light(tyn_renderer *r, int index, const tyn_light *light, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    if (index < 0 || index >= r->num_lights) {
        tyn__set_error(err, "light %d: no such light (the renderer has %d)", index, r->num_lights);
        return false;
    }
    tyn_light l;
    if (!light_ok(light, &l, err)) return false;
    r->lights[index] = l;
    return true;
}

bool tyn_renderer_remove_light(tyn_renderer *r, int index, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    if (index < 0 || index >= r->num_lights) {
        tyn__set_error(err, "light %d: no such light (the renderer has %d)", index, r->num_lights);
        return false;
    }
    memmove(&r->lights[index], &r->lights[index + 1], sizeof *r->lights * (size_t)(r->num_lights - index - 1));
    tyn__gl_shadow_remove(&r->shadow, index);
    r->num_lights--;
    return true;
}

bool tyn_renderer_set_transform(tyn_renderer *r, int object, const tyn_transform *t, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err) || !tyn__have(t, "transform", err)) return false;
    if (object < 0 || object >= r->scene->num_objects) {
        tyn__set_error(err, "object %d: no such object (the scene has %d)", object, r->scene->num_objects);
        return false;
    }
    for (int i = 0; i < 3; i++)
        if (!isfinite(t->translate[i]) || !isfinite(t->rotate_deg[i]) || !isfinite(t->scale[i]) || t->scale[i] == 0) {
            tyn__set_error(err, "object %d: transform must be finite with non-zero scale", object);
            return false;
        }
    r->transforms[object] = *t;
    return true;
}

bool tyn_renderer_set_medium(tyn_renderer *r, const tyn_medium *m, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    if (m && (!tyn_medium_validate(m, err) || !lights_supported(m, r->lights, r->num_lights, err)))
        return false;
    r->has_medium = m != NULL;
    if (m) r->medium = *m;
    return true;
}

const tyn_medium *tyn_renderer_medium(const tyn_renderer *r) { return r->has_medium ? &r->medium : NULL; }

bool tyn_renderer_set_phase(tyn_renderer *r, const tyn_phase_desc *desc, tyn_error *err)
{
    tyn_phase ph;
    if (!tyn__have(r, "renderer", err) || !tyn__have(desc, "phase", err)) return false;
    if (!tyn_phase_init(desc, &ph, err)) return false;
    tyn__gl_caller_state saved;
    tyn__gl_enter(&r->debug, &saved, &r->frame.state);
    bool ok = tyn__gl_frame_set_phase(&r->frame, &ph, err);
    ok = tyn__gl_leave(&r->debug, &saved, "set_phase", ok ? err : NULL) && ok;
    tyn_phase_release(&ph);
    return ok;
}

/* per light: steps 1 and 4, step 5, then step 3; adds the CPU seconds of steps 1 and 4 */
static bool light_passes(tyn_renderer *r, double *cpu, tyn_error *err)
{
    tyn__gl_frame *f = &r->frame;
    bool ok = true;
    tyn__gl_shadow_begin(&r->shadow, f);
    for (int li = 0; li < r->num_lights; li++) {
        bool sun = r->lights[li].type == TYN_LIGHT_DIRECTIONAL;
        int eye_count = 0;
        /* without a medium only the count at the surfaces matters: the stencil buffer */
        bool stencil = f->medium == NULL;
        size_t nv = tyn__gl_shadow_draw(&r->shadow, f, li, stencil, &eye_count, cpu);
        tyn__gl_light_flags flags = {.iss = f->medium && !r->desc.no_iss,
                                     .volumetric = r->desc.mode == TYN_MODE_FULL,
                                     .shadows = nv > 0,
                                     .sorted = r->desc.shadows == TYN_SHADOWS_SORTED,
                                     .table = r->desc.dss == TYN_DSS_TABLE && !sun,
                                     .sun = sun,
                                     .spot = r->lights[li].type == TYN_LIGHT_SPOT,
                                     .index = li,
                                     .outside = !sun && f->medium && !tyn_medium_contains(f->medium, r->lights[li].position),
                                     .stencil = stencil,
                                     .eye_count = eye_count};
        if (!(ok = tyn__gl_light_draw(&r->light, f, &r->lights[li], flags, err))) break;
    }
    r->timing.volumes_rebuilt = r->shadow.rebuilt;
    r->timing.volumes_reused = r->shadow.reused;
    r->timing.caster_volumes_rebuilt = r->shadow.casters_rebuilt;
    return ok;
}

static bool draw_passes(tyn_renderer *r, bool medium_only, const tyn__gl_view *view, tyn_error *err)
{
    double t_start = tyn__now_seconds(), t_cpu = 0;
    bool medium = r->has_medium && r->desc.mode != TYN_MODE_CLASSIC;
    if (medium && (!tyn_medium_validate(&r->medium, err) ||
                   !lights_supported(&r->medium, r->lights, r->num_lights, err)))
        return false;
    tyn__gl_frame *f = &r->frame;
    f->camera = &r->camera;
    f->view = view;
    f->lights = r->lights;
    f->num_lights = r->num_lights;
    for (int i = 0; i < r->scene->num_objects; i++) tyn_transform_matrix(&r->transforms[i], r->models + 16 * (size_t)i);
    f->models = r->models;
    f->num_drawn = r->scene->num_objects;
    f->medium = medium ? &r->medium : NULL;
    /* composite_view over the caller's surfaces: their ISS, not their direct light */
    bool caller_iss = view && view->albedo_texture && r->desc.mode == TYN_MODE_FULL && !r->desc.no_iss;
    f->surface_terms = !medium_only || caller_iss;
    f->direct_terms = !medium_only;
    tyn__gl_caller_state saved;
    tyn__gl_enter(&r->debug, &saved, &f->state);
    tyn__gl_save_stencil(&saved, f->fbo); /* classic counts shadows in the stencil buffer */
    bool ok = true;
    /* a frame whose crossings overflowed the nodes is drawn again, with more (rare: the
     * buffer only grows) */
    for (int attempt = 0; attempt < 4; attempt++) {
        tyn__gl_frame_begin(f);
        tyn__gl_frame_stamp(f, TYN__STAMP_START);
        tyn__gl_surface_draw(&r->surface, f);
        r->timing.volumes_rebuilt = r->timing.volumes_reused = r->timing.caster_volumes_rebuilt = 0;
        t_cpu = 0;
        if (r->desc.mode == TYN_MODE_RAYMARCH || r->desc.mode == TYN_MODE_FROXEL) {
            ok = tyn__gl_baseline_draw(&r->baselines, f, &r->desc.baseline, r->desc.mode, err);
            break;
        }
        ok = light_passes(r, &t_cpu, err);
        if (!ok || !tyn__gl_shadow_overflowed(&r->shadow, r->num_lights)) break;
    }
    glFinish();
    r->timing.frame_ms = 1e3 * (tyn__now_seconds() - t_start);
    tyn__gl_frame_read_stamps(f, &r->timing.gpu_surface_ms, &r->timing.gpu_shadow_ms, &r->timing.gpu_light_ms);
    r->timing.cpu_volumes_ms = 1e3 * t_cpu;
    return tyn__gl_leave(&r->debug, &saved, "render", ok ? err : NULL) && ok;
}

bool tyn_renderer_draw(tyn_renderer *r, tyn_error *err)
{
    return tyn__have(r, "renderer", err) && draw_passes(r, false, NULL, err);
}

bool tyn_renderer_render(tyn_renderer *r, float time, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    tyn_renderer_set_time(r, time);
    return tyn_renderer_draw(r, err);
}

bool tyn_renderer_read(tyn_renderer *r, tyn_image *out, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err) || !tyn__have(out, "image", err)) return false;
    const tyn__gl_frame *f = &r->frame;
    if (!tyn_image_alloc(out, f->width, f->height, err)) return false;
    size_t n = (size_t)f->width * f->height;
    float *rgba = tyn__xmalloc(sizeof(float) * 4 * n);
    tyn__gl_caller_state saved;
    tyn__gl_enter(&r->debug, &saved, &r->frame.state);
    glGetTextureImage(f->tex_color, 0, GL_RGBA, GL_FLOAT, (GLsizei)(sizeof(float) * 4 * n), rgba);
    if (!tyn__gl_leave(&r->debug, &saved, "read", err)) {
        free(rgba);
        tyn_image_release(out);
        return false;
    }
    for (int y = 0; y < f->height; y++) /* GL rows run bottom to top */
        for (int x = 0; x < f->width; x++)
            memcpy(out->data + 3 * ((size_t)y * f->width + x), rgba + 4 * ((size_t)(f->height - 1 - y) * f->width + x),
                   3 * sizeof(float));
    free(rgba);
    return true;
}

unsigned tyn_renderer_texture(const tyn_renderer *r) { return r->frame.tex_color; }

static bool present(tyn_renderer *r, unsigned framebuffer, int x, int y, int w, int h, float exposure, int mode,
                    tyn_error *err)
{
    if (w <= 0 || h <= 0 || !isfinite(exposure) || exposure < 0) {
        tyn__set_error(err, "present: expected a positive viewport and a finite exposure >= 0 (got %dx%d, %g)", w, h,
                       (double)exposure);
        return false;
    }
    tyn__gl_caller_state saved;
    tyn__gl_enter(&r->debug, &saved, &r->frame.state);
    tyn__gl_present_draw(&r->present, &r->frame, framebuffer, x, y, w, h, exposure, mode);
    return tyn__gl_leave(&r->debug, &saved, "present", err);
}

bool tyn_renderer_present(tyn_renderer *r, unsigned framebuffer, int x, int y, int w, int h, float exposure, bool srgb,
                          tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    return present(r, framebuffer, x, y, w, h, exposure, srgb ? TYN__PRESENT_SRGB : TYN__PRESENT_LINEAR, err);
}

bool tyn_renderer_composite(tyn_renderer *r, unsigned framebuffer, int x, int y, int w, int h, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    return draw_passes(r, true, NULL, err) && present(r, framebuffer, x, y, w, h, 1.0f, TYN__PRESENT_COMPOSITE, err);
}

/* A texture the caller names in its view: a GL_TEXTURE_2D (single-sampled: `hint` says
 * what to do otherwise); its internal format. Its size is checked by covers(), after the
 * caller has checked the format, so that a texture wrong in both is named for its format. */
static bool texture_2d(unsigned t, const char *name, const char *hint, GLint *format, tyn_error *err)
{
    if (t == 0 || !glIsTexture(t)) {
        tyn__set_error(err, "view: %s: %u is not a texture name", name, t);
        return false;
    }
    GLint target = 0;
    glGetTextureParameteriv(t, GL_TEXTURE_TARGET, &target);
    if (target != GL_TEXTURE_2D) {
        tyn__set_error(err, "view: %s: expected a GL_TEXTURE_2D (single-sampled%s), got target 0x%x", name, hint,
                       (unsigned)target);
        return false;
    }
    glGetTextureLevelParameteriv(t, 0, GL_TEXTURE_INTERNAL_FORMAT, format);
    return true;
}

/* the texture's level 0 holds the viewport's far corner */
static bool covers(const tyn__gl_view *v, unsigned t, const char *name, tyn_error *err)
{
    GLint w = 0, h = 0;
    glGetTextureLevelParameteriv(t, 0, GL_TEXTURE_WIDTH, &w);
    glGetTextureLevelParameteriv(t, 0, GL_TEXTURE_HEIGHT, &h);
    if (w < v->viewport[0] + v->viewport[2] || h < v->viewport[1] + v->viewport[3]) {
        tyn__set_error(err, "view: %s: %dx%d does not cover the viewport (%d, %d, %d x %d)", name, w, h, v->viewport[0],
                       v->viewport[1], v->viewport[2], v->viewport[3]);
        return false;
    }
    return true;
}

/* the caller's depth texture: a single-sampled 2D depth texture covering the viewport */
static bool depth_texture_ok(const tyn__gl_view *v, tyn_error *err)
{
    GLuint t = v->depth_texture;
    GLint format = 0, mode = GL_DEPTH_COMPONENT;
    if (!texture_2d(t, "depth_texture", "; resolve MSAA depth first", &format, err)) return false;
    if (format != GL_DEPTH_COMPONENT24 && format != GL_DEPTH_COMPONENT32F && format != GL_DEPTH24_STENCIL8 &&
        format != GL_DEPTH32F_STENCIL8) {
        tyn__set_error(err, "view: depth_texture: expected GL_DEPTH_COMPONENT24, GL_DEPTH_COMPONENT32F, GL_DEPTH24_STENCIL8 "
                            "or GL_DEPTH32F_STENCIL8, got internal format 0x%x", (unsigned)format);
        return false;
    }
    if (format == GL_DEPTH24_STENCIL8 || format == GL_DEPTH32F_STENCIL8)
        glGetTextureParameteriv(t, GL_DEPTH_STENCIL_TEXTURE_MODE, &mode);
    if (mode != GL_DEPTH_COMPONENT) {
        tyn__set_error(err, "view: depth_texture: its GL_DEPTH_STENCIL_TEXTURE_MODE is GL_STENCIL_INDEX; expected "
                            "GL_DEPTH_COMPONENT");
        return false;
    }
    return covers(v, t, "depth_texture", err);
}

/* the caller's normal or albedo texture: a single-sampled 2D colour texture covering the viewport */
static bool surface_texture_ok(const tyn__gl_view *v, unsigned t, const char *name, tyn_error *err)
{
    GLint format = 0, red = 0, green = 0, blue = 0, depth = 0;
    if (!texture_2d(t, name, "", &format, err)) return false;
    glGetTextureLevelParameteriv(t, 0, GL_TEXTURE_RED_SIZE, &red);
    glGetTextureLevelParameteriv(t, 0, GL_TEXTURE_GREEN_SIZE, &green);
    glGetTextureLevelParameteriv(t, 0, GL_TEXTURE_BLUE_SIZE, &blue);
    glGetTextureLevelParameteriv(t, 0, GL_TEXTURE_DEPTH_SIZE, &depth);
    if (depth > 0 || red == 0 || green == 0 || blue == 0) {
        tyn__set_error(err, "view: %s: expected a colour texture with red, green and blue (RGB values), got internal "
                            "format 0x%x", name, (unsigned)format);
        return false;
    }
    return covers(v, t, name, err);
}

bool tyn_renderer_composite_view(tyn_renderer *r, const tyn_view *view, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err) || !tyn__have(view, "view", err)) return false;
    if (r->desc.mode == TYN_MODE_CLASSIC) {
        tyn__set_error(err, "composite_view: the renderer's mode is classic, which has no medium: set full, scatter, "
                            "raymarch or froxel (tyn_renderer_set_mode)");
        return false;
    }
    tyn__gl_view v;
    if (!tyn__gl_view_from(view, &v, err)) return false;
    const int *vp = view->viewport;
    if (vp[0] < 0 || vp[1] < 0) {
        tyn__set_error(err, "view: viewport: expected x, y >= 0, got (%d, %d, %d x %d)", vp[0], vp[1], vp[2], vp[3]);
        return false;
    }
    tyn__gl_caller_state saved;
    tyn__gl_enter(&r->debug, &saved, &r->frame.state);
    /* a view of another size: that size's state, kept from its last turn or made */
    bool ok = size_ok(vp[2], vp[3], err) && depth_texture_ok(&v, err) &&
              (!v.albedo_texture || (surface_texture_ok(&v, v.normal_texture, "normal_texture", err) &&
                                     surface_texture_ok(&v, v.albedo_texture, "albedo_texture", err))) &&
              use_size(r, vp[2], vp[3], err);
    if (!tyn__gl_leave(&r->debug, &saved, "composite_view", ok ? err : NULL) || !ok) return false;
    return draw_passes(r, true, &v, err) &&
           present(r, view->framebuffer, vp[0], vp[1], vp[2], vp[3], 1.0f, TYN__PRESENT_COMPOSITE, err);
}

/* ---- the caller's casters: meshes from memory, instances with model matrices ---- */

int tyn_renderer_add_mesh(tyn_renderer *r, const tyn_mesh_data *d, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err) || !tyn__have(d, "mesh data", err)) return -1;
    if (!d->positions || d->num_vertices < 3 || d->stride < 3 * sizeof(float)) {
        tyn__set_error(err, "mesh: expected positions, num_vertices >= 3 and a stride of at least 12 bytes (got %s, %d, %zu)",
                       d->positions ? "positions" : "NULL", d->num_vertices, d->stride);
        return -1;
    }
    if (d->indices && d->index_size != 2 && d->index_size != 4) {
        tyn__set_error(err, "mesh: index_size: expected 2 or 4 bytes, got %d", d->index_size);
        return -1;
    }
    int ni = d->indices ? d->num_indices : d->num_vertices;
    if (ni < 3 || ni % 3) {
        tyn__set_error(err, "mesh: expected a positive multiple of 3 %s, got %d", d->indices ? "indices" : "vertices", ni);
        return -1;
    }
    float *pos = tyn__xmalloc(sizeof(float) * 3 * (size_t)d->num_vertices);
    for (int i = 0; i < d->num_vertices; i++) /* the caller's interleaved vertices, unaligned */
        memcpy(pos + 3 * (size_t)i, (const char *)d->positions + (size_t)i * d->stride, 3 * sizeof(float));
    uint32_t *idx = NULL;
    if (d->indices) {
        idx = tyn__xmalloc(sizeof(uint32_t) * (size_t)ni);
        for (int i = 0; i < ni; i++) {
            if (d->index_size == 2) {
                uint16_t v;
                memcpy(&v, (const char *)d->indices + 2 * (size_t)i, 2);
                idx[i] = v;
            } else {
                memcpy(&idx[i], (const char *)d->indices + 4 * (size_t)i, 4);
            }
        }
    }
    if (r->num_meshes == r->meshes_cap) {
        r->meshes_cap = 2 * r->meshes_cap + 4;
        r->meshes = tyn__xrealloc(r->meshes, sizeof *r->meshes * (size_t)r->meshes_cap);
    }
    char name[32];
    snprintf(name, sizeof name, "mesh %d", r->num_meshes);
    tyn_mesh_desc md = {.positions = pos, .num_vertices = d->num_vertices, .indices = idx, .num_triangles = ni / 3,
                        .name = name};
    bool ok = tyn_mesh_build(&md, &r->meshes[r->num_meshes], err);
    free(pos);
    free(idx);
    return ok ? r->num_meshes++ : -1;
}

static bool model_ok(const float *m, const char *what, tyn_error *err)
{
    if (!tyn__have(m, what, err)) return false;
    for (int i = 0; i < 16; i++)
        if (!isfinite(m[i]) || fabsf(m[i]) > TYN_COORD_MAX) {
            tyn__set_error(err, "%s: element %d is not a finite number within +-%g", what, i, TYN_COORD_MAX);
            return false;
        }
    if (m[3] != 0 || m[7] != 0 || m[11] != 0 || m[15] != 1 || !(fabs(tyn__det3(m)) > 1e-30)) {
        tyn__set_error(err, "%s: expected an affine, invertible matrix (last row 0 0 0 1)", what);
        return false;
    }
    return true;
}

/* the objects the passes see: the scene's, then the live instances'; the passes remade */
static void objects_changed(tyn_renderer *r)
{
    int n = r->scene->num_objects, live = 0;
    for (int i = 0; i < r->num_instances; i++) live += r->instances[i].live;
    float *models = tyn__xcalloc(16 * ((size_t)n + live + 1), sizeof *models);
    memcpy(models, r->models, 16 * sizeof(float) * (size_t)n);
    tyn_object *objects = tyn__xcalloc((size_t)n + live + 1, sizeof *objects);
    if (n) memcpy(objects, r->scene->objects, sizeof *objects * (size_t)n);
    int k = n;
    for (int i = 0; i < r->num_instances; i++) {
        struct instance *in = &r->instances[i];
        if (!in->live) continue;
        memcpy(models + 16 * (size_t)k, r->models + 16 * (size_t)in->object, 16 * sizeof(float));
        /* the model matrix places it (f->models); its transform stays the identity */
        objects[k] = (tyn_object){.type = TYN_OBJECT_MESH, .mesh = r->meshes[in->mesh], .casts_shadows = true,
                                  .transform = {.scale = {1, 1, 1}}};
        snprintf(objects[k].name, sizeof objects[k].name, "instance %d", i);
        in->object = k++;
    }
    free(r->models);
    free(r->objects);
    r->models = models;
    r->objects = objects;
    r->work.objects = objects;
    r->work.num_objects = k;
    tyn__gl_caller_state saved;
    tyn__gl_enter(&r->debug, &saved, &r->frame.state);
    tyn__gl_frame_objects_changed(&r->frame);
    tyn__gl_shadow_objects_changed(&r->shadow, &r->frame);
    tyn__gl_leave(&r->debug, &saved, "instances", NULL);
}

int tyn_renderer_add_instance(tyn_renderer *r, int mesh, const float model[16], tyn_error *err)
{
    if (!tyn__have(r, "renderer", err) || !model_ok(model, "instance: model", err)) return -1;
    if (mesh < 0 || mesh >= r->num_meshes) {
        tyn__set_error(err, "instance: mesh %d: no such mesh (%d added)", mesh, r->num_meshes);
        return -1;
    }
    int id = 0; /* a removed instance's id is given again */
    while (id < r->num_instances && r->instances[id].live) id++;
    if (id == r->instances_cap) {
        r->instances_cap = 2 * r->instances_cap + 4;
        r->instances = tyn__xrealloc(r->instances, sizeof *r->instances * (size_t)r->instances_cap);
    }
    if (id == r->num_instances) r->num_instances++;
    /* its matrix at a new last object, for objects_changed to copy */
    int n = r->work.num_objects;
    r->models = tyn__xrealloc(r->models, 16 * sizeof(float) * ((size_t)n + 1));
    memcpy(r->models + 16 * (size_t)n, model, 16 * sizeof(float));
    r->instances[id] = (struct instance){.mesh = mesh, .object = n, .live = true};
    objects_changed(r);
    return id;
}

static struct instance *live_instance(tyn_renderer *r, int id, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return NULL;
    if (id < 0 || id >= r->num_instances || !r->instances[id].live) {
        tyn__set_error(err, "instance %d: no such instance", id);
        return NULL;
    }
    return &r->instances[id];
}

bool tyn_renderer_set_instance(tyn_renderer *r, int id, const float model[16], tyn_error *err)
{
    struct instance *in = live_instance(r, id, err);
    if (!in || !model_ok(model, "instance: model", err)) return false;
    memcpy(r->models + 16 * (size_t)in->object, model, 16 * sizeof(float)); /* its volumes rebuilt at the next draw */
    return true;
}

bool tyn_renderer_remove_instance(tyn_renderer *r, int id, tyn_error *err)
{
    struct instance *in = live_instance(r, id, err);
    if (!in) return false;
    in->live = false;
    objects_changed(r);
    return true;
}

bool tyn_renderer_resize(tyn_renderer *r, int width, int height, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err) || !size_ok(width, height, err)) return false;
    tyn__gl_caller_state saved;
    tyn__gl_enter(&r->debug, &saved, &r->frame.state);
    release_sizes(r); /* the views' other sizes are of the old window */
    if (width == r->frame.width && height == r->frame.height) return tyn__gl_leave(&r->debug, &saved, "resize", err);
    int w0 = r->frame.width, h0 = r->frame.height;
    bool ok = tyn__gl_frame_resize(&r->frame, width, height, err);
    if (ok) tyn__gl_shadow_resize(&r->shadow, &r->frame);
    else tyn__gl_frame_resize(&r->frame, w0, h0, NULL); /* the old size back */
    return tyn__gl_leave(&r->debug, &saved, "resize", ok ? err : NULL) && ok;
}

long tyn_renderer_gl_errors(const tyn_renderer *r) { return r->debug.errors; }

tyn_frame_timing tyn_renderer_timing(const tyn_renderer *r) { return r->timing; }
