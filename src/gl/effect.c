/* The effect (effect.h, docs/gl-passes.md): the renderer's core, with no scene. Its
 * state (medium, phase tables, lights, materials, meshes and instances, camera, per-size
 * state), and the frame in the order the paper gives it (docs/gl-renderer.md): step 2,
 * the surfaces (or the caller's depth, composite_view); per light, steps 1 and 4 (the
 * shadow volumes) and 5 (their crossings), then step 3 (the light pass); or, for the
 * baselines, their passes after the surfaces. Every call that touches GL runs between
 * tyn__gl_enter and tyn__gl_leave, which keep the caller's state and count this call's
 * GL errors. The scene layer (renderer.c) makes an effect from a scene. */
#include "tyndall/gl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl/effect.h"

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

static bool create_passes(tyn_renderer *r, const tyn_phase *phase, int width, int height, tyn_error *err)
{
    return tyn__gl_frame_create(&r->frame, phase, r->materials, r->num_materials, width, height, err) &&
           tyn__gl_surface_create(&r->surface, err) &&
           tyn__gl_shadow_create(&r->shadow, &r->frame, r->desc.shadows == TYN_SHADOWS_SORTED, err) &&
           tyn__gl_light_create(&r->light, r->desc.mode, !r->desc.no_iss, r->desc.shadows == TYN_SHADOWS_SORTED,
                                r->desc.dss == TYN_DSS_TABLE, err) &&
           tyn__gl_present_create(&r->present, err);
}

static bool cutoff_ok(float radiance, tyn_error *err)
{
    if (!(radiance >= 0) || !isfinite(radiance)) {
        tyn__set_error(err, "renderer: radiance_cutoff must be a radiance >= 0 (W/(m^2 sr); 0: off), got %g",
                       (double)radiance);
        return false;
    }
    return true;
}

/* a downsampled medium (medium_downsample): 0 to 4, in a mode with a medium of tyndall's
 * own light pass, with shadow volumes and the unoccluded ISS */
static bool downsample_ok(const tyn_renderer_desc *d, tyn_error *err)
{
    int n = d->medium_downsample;
    if (n < 0 || n > 4) {
        tyn__set_error(err, "renderer: medium_downsample: expected 0 or 1 (every pixel), 2, 3 or 4, got %d", n);
        return false;
    }
    if (!(d->medium_refine >= 0) || !isfinite(d->medium_refine)) {
        tyn__set_error(err, "renderer: medium_refine: expected a finite fraction >= 0 (0: none), got %g",
                       (double)d->medium_refine);
        return false;
    }
    if (n <= 1) return true;
    const char *why = d->mode != TYN_MODE_FULL && d->mode != TYN_MODE_SCATTER ? "a mode with tyndall's medium (full or scatter)"
                      : d->shadows == TYN_SHADOWS_MAP                      ? "shadow volumes (shadows EXACT or SORTED, not MAP)"
                                                                            : NULL;
    if (why) {
        tyn__set_error(err, "renderer: medium_downsample %d needs %s", n, why);
        return false;
    }
    return true;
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

/* a light type that needs a medium that ends (sunlight) gets one; first: the index of
 * lights[0] among the renderer's lights */
static bool lights_supported(const tyn_medium *m, const tyn_light *lights, int n, int first, tyn_error *err)
{
    for (int i = 0; i < n; i++)
        if (tyn__gl_type_of(&lights[i])->needs_bounds && !m->bounded) {
            tyn__set_error(err, "light %d is %s and the medium has no bounds: its light in an unbounded medium "
                                "never arrives (medium.bounds)", first + i, tyn__gl_type_of(&lights[i])->name);
            return false;
        }
    return true;
}

static void grow_lights(tyn_renderer *r, int cap)
{
    r->lights = tyn__xrealloc(r->lights, sizeof *r->lights * (size_t)cap);
    r->light_maps = tyn__xrealloc(r->light_maps, sizeof *r->light_maps * (size_t)cap);
    memset(r->light_maps + r->lights_cap, 0, sizeof *r->light_maps * (size_t)(cap - r->lights_cap));
    tyn__gl_shadow_reserve(&r->shadow, cap);
    r->lights_cap = cap;
}

/* a directed light's direction (a spot's, a sun's) made unit (the passes take it as one);
 * every light that reaches here passed tyn_light_validate, so it has a length */
static void unit_direction(tyn_light *l)
{
    if (!tyn__gl_type_of(l)->directed) return;
    double d = sqrt((double)l->direction[0] * l->direction[0] + (double)l->direction[1] * l->direction[1] +
                    (double)l->direction[2] * l->direction[2]);
    if (d > 0 && isfinite(d))
        for (int i = 0; i < 3; i++) l->direction[i] = (float)(l->direction[i] / d);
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

tyn_renderer *tyn__effect_create(const tyn__effect_init *in, tyn_error *err)
{
    const tyn_renderer_desc *desc = &in->desc;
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
    if (!tyn__gl_baseline_check(&desc->baseline, err) || !cutoff_ok(desc->radiance_cutoff, err) ||
        !downsample_ok(desc, err))
        return NULL;
    if (in->medium && !lights_supported(in->medium, in->lights, in->num_lights, 0, err)) return NULL;
    if (!size_ok(desc->width, desc->height, err)) return NULL;
    tyn_renderer *r = tyn__xcalloc(1, sizeof *r);
    r->desc = *desc;
    tyn__gl_occluded_init(&r->occluded);
    r->size[0] = desc->width;
    r->size[1] = desc->height;
    r->camera = in->camera;
    r->has_medium = in->medium != NULL;
    if (in->medium) r->medium = *in->medium;
    r->num_materials = in->num_materials;
    r->materials = tyn__xcalloc((size_t)in->num_materials + 1, sizeof *r->materials);
    if (in->num_materials) memcpy(r->materials, in->materials, sizeof *r->materials * (size_t)in->num_materials);
    r->objects = tyn__xcalloc(1, sizeof *r->objects);
    r->models = tyn__xcalloc(16, sizeof *r->models);
    tyn__gl_caller_state saved;
    tyn__effect_enter(r, &saved);
    bool ok = create_passes(r, in->phase, desc->width, desc->height, err) &&
              (!(desc->radiance_cutoff > 0) || tyn__gl_shadow_use_reach(&r->shadow, err));
    ok = tyn__effect_leave(r, &saved, "renderer: creating", ok ? err : NULL) && ok;
    if (!ok) {
        tyn__effect_destroy(r);
        return NULL;
    }
    r->frame.objects = r->objects; /* none yet */
    r->frame.models = r->models;
    r->lights_cap = in->num_lights + 4;
    r->lights = tyn__xcalloc((size_t)r->lights_cap, sizeof *r->lights);
    r->light_maps = tyn__xcalloc((size_t)r->lights_cap, sizeof *r->light_maps);
    tyn__gl_shadow_reserve(&r->shadow, r->lights_cap);
    tyn__effect_set_lights(r, in->lights, in->num_lights);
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
    tyn_error e;
    if (!tyn_medium_validate(d->medium, &e)) {
        tyn__set_error(err, "effect: medium: %s", e.msg);
        return NULL;
    }
    for (int i = 0; i < d->num_lights; i++) {
        char where[32];
        snprintf(where, sizeof where, "effect: lights[%d]", i);
        if (!tyn_light_validate(&d->lights[i], where, err)) return NULL;
    }
    /* one material (the caller draws its own surfaces; tyndall's draw and composite show
     * them in it), a camera that views replace */
    tyn_material material = {.name = "default", .diffuse = {0.8f, 0.8f, 0.8f}};
    tyn__effect_init in = {
        .desc = d->options, .medium = d->medium, .lights = d->lights, .num_lights = d->num_lights,
        .materials = &material, .num_materials = 1,
        .camera = {.position = {0, 0, 1}, .up = {0, 1, 0}, .fov_y = 45, .near_plane = 0.05f, .far_plane = 200}};
    in.desc.width = d->width;
    in.desc.height = d->height;
    tyn_phase phase;
    if (!tyn_phase_init(&d->phase, &phase, err)) return NULL;
    in.phase = &phase;
    tyn_renderer *r = tyn__effect_create(&in, err);
    tyn_phase_release(&phase);
    return r;
}

void tyn__effect_destroy(tyn_renderer *r)
{
    if (!r) return;
    /* the passes a failed create did not make are zero: their destroys do nothing */
    tyn__gl_caller_state saved;
    tyn__effect_enter(r, &saved);
    release_sizes(r);
    glDeleteFramebuffers(1, &r->fbo_own);
    tyn__gl_baselines_destroy(&r->baselines);
    tyn__gl_present_destroy(&r->present);
    tyn__gl_light_destroy(&r->light);
    tyn__gl_shadow_destroy(&r->shadow);
    tyn__gl_map_destroy(&r->map);
    tyn__gl_occluded_destroy(&r->occluded);
    tyn__gl_surface_destroy(&r->surface);
    tyn__gl_frame_destroy(&r->frame);
    tyn__effect_leave(r, &saved, "renderer: destroying", NULL);
    free(r->lights);
    free(r->light_maps);
    free(r->materials);
    free(r->objects);
    free(r->models);
    for (int i = 0; i < r->num_meshes; i++)
        if (r->meshes[i].owned) tyn_mesh_release(&r->meshes[i].mesh);
    free(r->meshes);
    free(r->instances);
    free(r);
}

void tyn__effect_enter(tyn_renderer *r, tyn__gl_caller_state *saved) { tyn__gl_enter(&r->debug, saved, &r->frame.state); }

bool tyn__effect_leave(tyn_renderer *r, const tyn__gl_caller_state *saved, const char *what, tyn_error *err)
{
    return tyn__gl_leave(&r->debug, saved, what, err);
}

bool tyn_renderer_set_baseline(tyn_renderer *r, const tyn_baseline_desc *b, tyn_error *err)
{
    if (!tyn__gl_baseline_check(b, err)) return false;
    r->desc.baseline = *b;
    return true;
}

bool tyn_renderer_set_radiance_cutoff(tyn_renderer *r, float radiance, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err) || !cutoff_ok(radiance, err)) return false;
    if (radiance > 0 && !r->shadow.prog_reach.id) {
        tyn__gl_caller_state saved;
        tyn__effect_enter(r, &saved);
        bool ok = tyn__gl_shadow_use_reach(&r->shadow, err);
        if (!(tyn__effect_leave(r, &saved, "set_radiance_cutoff", ok ? err : NULL) && ok)) return false;
    }
    r->desc.radiance_cutoff = radiance;
    return true;
}

bool tyn_renderer_set_medium_downsample(tyn_renderer *r, int n, float refine, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    tyn_renderer_desc d = r->desc;
    d.medium_downsample = n;
    d.medium_refine = refine;
    if (!downsample_ok(&d, err)) return false;
    r->desc.medium_downsample = n;
    r->desc.medium_refine = refine;
    return true;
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

void tyn_renderer_set_iss(tyn_renderer *r, tyn_iss_method iss)
{
    if (r && (iss == TYN_ISS_UNOCCLUDED || iss == TYN_ISS_OCCLUDED)) r->desc.iss = iss;
}

int tyn_renderer_width(const tyn_renderer *r) { return r->frame.width; }
int tyn_renderer_height(const tyn_renderer *r) { return r->frame.height; }
const tyn_camera *tyn_renderer_camera(const tyn_renderer *r) { return &r->camera; }
int tyn_renderer_num_lights(const tyn_renderer *r) { return r->num_lights; }
const tyn_light *tyn_renderer_light(const tyn_renderer *r, int index)
{
    return index >= 0 && index < r->num_lights ? &r->lights[index] : NULL;
}

int tyn_renderer_add_light(tyn_renderer *r, const tyn_light *light, tyn_error *err)
{
    tyn_light l;
    if (!tyn__have(r, "renderer", err)) return -1;
    if (!light_ok(light, &l, err) || (r->has_medium && !lights_supported(&r->medium, &l, 1, r->num_lights, err)))
        return -1;
    if (r->num_lights == r->lights_cap) grow_lights(r, 2 * r->lights_cap + 4);
    r->lights[r->num_lights] = l;
    r->light_maps[r->num_lights] = (tyn_light_shadow_map){0};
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
    if (!light_ok(light, &l, err) || (r->has_medium && !lights_supported(&r->medium, &l, 1, index, err))) return false;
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
    memmove(&r->light_maps[index], &r->light_maps[index + 1], sizeof *r->light_maps * (size_t)(r->num_lights - index - 1));
    r->light_maps[r->num_lights - 1] = (tyn_light_shadow_map){0};
    tyn__gl_shadow_remove(&r->shadow, index);
    r->num_lights--;
    return true;
}

void tyn__effect_set_lights(tyn_renderer *r, const tyn_light *lights, int n)
{
    if (r->lights_cap < n + 1) grow_lights(r, n + 4);
    if (n) memcpy(r->lights, lights, sizeof *r->lights * (size_t)n);
    for (int i = 0; i < n; i++) unit_direction(&r->lights[i]); /* (a loaded scene's are already) */
    r->num_lights = n;
}

bool tyn_renderer_set_medium(tyn_renderer *r, const tyn_medium *m, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    if (m && (!tyn_medium_validate(m, err) || !lights_supported(m, r->lights, r->num_lights, 0, err)))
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

/* no reach: the light everywhere, the whole target */
static tyn__gl_reach no_reach(const tyn__gl_frame *f) { return (tyn__gl_reach){INFINITY, {0, 0, f->width, f->height}}; }

/* light li's light pass flags (its shadow volumes: nv vertices, eye_count of them around
 * the eye, its reach); without a medium, or with the surfaces alone, only the count at
 * the surfaces matters: the stencil buffer */
static tyn__gl_light_flags light_flags(const tyn_renderer *r, int li, size_t nv, int eye_count, tyn__gl_reach reach)
{
    const tyn__gl_frame *f = &r->frame;
    const tyn_light *l = &r->lights[li];
    return (tyn__gl_light_flags){.iss = f->medium && !r->desc.no_iss,
                                 .volumetric = r->desc.mode == TYN_MODE_FULL && !f->surfaces_alone,
                                 .shadows = nv > 0,
                                 .sorted = r->desc.shadows == TYN_SHADOWS_SORTED,
                                 .table = r->desc.dss == TYN_DSS_TABLE && !f->surfaces_alone, /* no in-scattering */
                                 .direct = f->direct_terms,
                                 .index = li,
                                 .outside = !tyn__gl_type_of(l)->at_infinity && f->medium &&
                                            !tyn_medium_contains(f->medium, l->position),
                                 .stencil = f->medium == NULL || f->surfaces_alone,
                                 .eye_count = eye_count,
                                 .reach = reach};
}

/* the largest value of the surfaces' BRDFs (Lambert + normalised Phong at its peak), and
 * at least a white Lambert surface's (a caller's, composite_view) */
static double brdf_max(const tyn__gl_frame *f)
{
    double most = 1 / TYN__PI;
    for (int i = 0; i < f->num_materials; i++)
        for (int c = 0; c < 3; c++) {
            const tyn_material *m = &f->materials[i];
            double v = m->diffuse[c] / TYN__PI + m->specular[c] * (m->shininess + 1) / (2 * TYN__PI);
            if (v > most) most = v;
        }
    return most;
}

/* p's clip coordinates in the frame's view-projection */
static void clip_of(const tyn__gl_frame *f, const float p[3], float clip[4])
{
    const float *m = f->view_proj;
    for (int i = 0; i < 4; i++) clip[i] = m[i] * p[0] + m[4 + i] * p[1] + m[8 + i] * p[2] + m[12 + i];
}

/* the target's pixels that the sphere (c, radius) can cover: its bounding box's corners
 * projected, widened by a pixel; none when the box lies behind the eye (no view ray, all
 * starting at the eye, meets it), the whole target when it straddles the eye's plane */
static void reach_rect(const tyn__gl_frame *f, const float c[3], float radius, int rect[4])
{
    float lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    int behind = 0;
    bool straddles = false;
    for (int k = 0; k < 8; k++) {
        float p[3] = {c[0] + (k & 1 ? radius : -radius), c[1] + (k & 2 ? radius : -radius),
                      c[2] + (k & 4 ? radius : -radius)};
        float clip[4];
        clip_of(f, p, clip);
        if (!(clip[3] > 1e-6f * radius)) { /* clip.w: the depth in front of the eye's plane */
            behind += clip[3] < 0;
            straddles = true;
            continue;
        }
        for (int i = 0; i < 2; i++) {
            lo[i] = fminf(lo[i], clip[i] / clip[3]);
            hi[i] = fmaxf(hi[i], clip[i] / clip[3]);
        }
    }
    if (behind == 8) { /* wholly behind the eye */
        rect[0] = rect[1] = rect[2] = rect[3] = 0;
        return;
    }
    if (straddles) {
        rect[0] = rect[1] = 0;
        rect[2] = f->width;
        rect[3] = f->height;
        return;
    }
    int size[2] = {f->width, f->height};
    for (int i = 0; i < 2; i++) {
        double a = floor((lo[i] * 0.5 + 0.5) * size[i]) - 1, b = ceil((hi[i] * 0.5 + 0.5) * size[i]) + 1;
        a = a < 0 ? 0 : a > size[i] ? size[i] : a;
        b = b < a ? a : b > size[i] ? size[i] : b;
        rect[i] = (int)a;
        rect[2 + i] = (int)(b - a);
    }
}

/* light li's reach this frame (docs/light-reach.md): none for a sun or without a cutoff,
 * nor where it would clip nothing of cost: its rectangle the whole target and its sphere
 * holding every caster (the casters' world box lo, hi); brdf: the frame's brdf_max */
static tyn__gl_reach light_reach(const tyn_renderer *r, int li, const float lo[3], const float hi[3], double brdf)
{
    const tyn__gl_frame *f = &r->frame;
    const tyn_light *l = &r->lights[li];
    tyn__gl_reach rc = no_reach(f);
    if (!(r->desc.radiance_cutoff > 0) || tyn__gl_type_of(l)->at_infinity) return rc;
    tyn_reach b = tyn_reach_of(&f->reach_phase, f->medium, f->medium && !r->desc.no_iss, brdf, l->position,
                               l->intensity);
    double d2 = 0;
    for (int i = 0; i < 3; i++) d2 += ((double)l->position[i] - f->eye.pos[i]) * ((double)l->position[i] - f->eye.pos[i]);
    double radius = tyn_reach_radius(&b, sqrt(d2), r->desc.radiance_cutoff);
    if (!(radius < 1e30)) return rc;
    tyn__gl_reach cut = {(float)radius, {0}};
    reach_rect(f, l->position, cut.radius, cut.rect);
    double far2 = 0; /* the casters' box corner farthest from the light */
    for (int i = 0; i < 3; i++) {
        double d = fmax(fabs((double)lo[i] - l->position[i]), fabs((double)hi[i] - l->position[i]));
        far2 += d * d;
    }
    bool whole = cut.rect[0] == 0 && cut.rect[1] == 0 && cut.rect[2] == f->width && cut.rect[3] == f->height;
    return whole && far2 <= radius * radius ? rc : cut;
}

/* whether this frame's ISS is the occluded one: FULL, a medium, ISS on, the surfaces' terms
 * (tyndall's own, or under composite_view the caller's, from its depth, normals and
 * albedo in the G-buffer: the probes read them there alike) */
static bool occluded_iss(const tyn_renderer *r)
{
    return r->desc.iss == TYN_ISS_OCCLUDED && r->desc.mode == TYN_MODE_FULL && r->frame.medium && !r->desc.no_iss &&
           r->frame.surface_terms;
}

/* per light: steps 1 and 4, step 5, then step 3; adds the CPU seconds of steps 1 and 4 */
static bool light_passes(tyn_renderer *r, double *cpu, tyn_error *err)
{
    tyn__gl_frame *f = &r->frame;
    bool ok = true;
    tyn__gl_shadow_begin(&r->shadow, f);
    r->timing.lights_unseen = 0;
    /* what every light's reach reads: the casters' world box, the surfaces' largest BRDF */
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int i = 0; i < f->num_objects && r->desc.radiance_cutoff > 0; i++)
        if (f->objects[i].casts_shadows) tyn_mesh_bounds_placed(&f->objects[i].mesh, f->models + 16 * (size_t)i, lo, hi);
    double brdf = r->desc.radiance_cutoff > 0 ? brdf_max(f) : 0;
    /* --shadows map: the lights' cube maps, where they or the casters moved; the occluded
     * ISS's shadows from the same maps, whatever the shadows' method */
    bool use_map = r->desc.shadows == TYN_SHADOWS_MAP;
    bool occluded = occluded_iss(r);
    /* maps that only the occluded ISS's probes read are smaller: the ISS is smooth (its
     * error the same at 256 as at 1024, docs/occluded-iss.md) */
    int map_size = r->desc.baseline.shadow_map_size ? r->desc.baseline.shadow_map_size
                   : use_map                         ? TYN__CUBE_MAP_DEFAULT
                                                     : TYN__ISS_MAP_DEFAULT;
    if ((use_map || occluded) && !tyn__gl_map_begin(&r->map, f, map_size, occluded, err)) return false;
    if (occluded) tyn__gl_occluded_begin(&r->occluded, f);
    for (int li = 0; li < r->num_lights; li++) {
        int eye_count = 0;
        tyn__gl_reach reach = light_reach(r, li, lo, hi, brdf);
        if (reach.rect[2] == 0 || reach.rect[3] == 0) { /* its reach is out of sight: it adds nothing */
            r->timing.lights_unseen++;
            continue;
        }
        const tyn_light *l = &r->lights[li];
        bool map = use_map && tyn__gl_map_light(&r->map, l);
        size_t nv = map ? 0
                        : tyn__gl_shadow_draw(&r->shadow, f, li, f->medium == NULL || f->surfaces_alone, &reach,
                                              &eye_count, cpu);
        tyn__gl_light_flags flags = light_flags(r, li, nv, eye_count, reach);
        flags.map = map;
        flags.map_range = r->map.range;
        flags.map_size = map_size;
        flags.deficit_map = occluded && tyn__gl_map_light(&r->map, l);
        if ((map || flags.deficit_map) && tyn__gl_type_of(l)->at_infinity) flags.map_sun = tyn__gl_map_sun(&r->map, li);
        if (occluded) { /* the probes first, their visibility from the light's map where it has one */
            flags.occluded = true;
            flags.probe = r->occluded.spacing;
            if (!(ok = tyn__gl_occluded_draw(&r->occluded, &r->light, f, l, flags, err))) break;
        }
        /* the lit region's mesh adds the in-scattering with its shadows (without volumetric
         * shadows the light pass adds its own, unshadowed; the map shadows the surfaces) */
        if (map && f->medium && flags.volumetric && !(ok = tyn__gl_map_draw(&r->map, &r->light, &r->shadow, f, l, flags, err))) break;
        if (f->surfaces_alone && flags.iss && flags.shadows) {
            /* the stencil test masks the direct light; the ISS, which shadows do not
             * touch, in a second draw without it; the occluded ISS's gather tells lit
             * pixels from shadowed ones, so it is drawn with the direct light where the
             * count is 0 and alone, unlit, where it is not */
            tyn__gl_light_flags direct = flags, iss = flags;
            direct.iss = flags.occluded;
            iss.shadows = false;
            iss.direct = false;
            iss.in_shadow = flags.occluded;
            if (!(ok = tyn__gl_light_draw(&r->light, f, l, direct, err) && tyn__gl_light_draw(&r->light, f, l, iss, err)))
                break;
            continue;
        }
        if (!(ok = tyn__gl_light_draw(&r->light, f, l, flags, err))) break;
    }
    r->timing.volumes_rebuilt = r->shadow.rebuilt;
    r->timing.volumes_reused = r->shadow.reused;
    r->timing.caster_volumes_rebuilt = r->shadow.casters_rebuilt;
    return ok;
}

/* what a draw's passes add: everything (draw), the medium's terms only (composite,
 * composite_view, a downsampled medium's low half), the surfaces alone (its full half) or
 * the medium's terms only where the stencil is 1, over the frame as it is (its refined
 * pixels: no surface pass, the G-buffer and the depth of its surfaces' draw; a frame
 * whose crossings overflowed is not drawn again but says so in r->refine_grew) */
typedef enum { DRAW_ALL, DRAW_MEDIUM, DRAW_SURFACES, DRAW_REFINE } draw_what;

static bool draw_passes(tyn_renderer *r, draw_what what, const tyn__gl_view *view, tyn_error *err)
{
    bool medium_only = what == DRAW_MEDIUM || what == DRAW_REFINE;
    double t_start = tyn__now_seconds(), t_cpu = 0;
    /* (the medium and the lights were checked when they were set: set_medium, add_light,
     * set_light, or the scene's load for its animation) */
    bool medium = r->has_medium && r->desc.mode != TYN_MODE_CLASSIC;
    tyn__gl_frame *f = &r->frame;
    f->camera = &r->camera;
    f->view = view;
    f->lights = r->lights;
    f->light_maps = r->desc.shadows == TYN_SHADOWS_MAP ? r->light_maps : NULL;
    f->num_lights = r->num_lights;
    f->models = r->models;
    f->medium = medium ? &r->medium : NULL;
    /* composite_view over the caller's surfaces: their ISS, not their direct light */
    bool caller_iss = view && view->albedo_texture && r->desc.mode == TYN_MODE_FULL && !r->desc.no_iss;
    f->surface_terms = !medium_only || caller_iss;
    f->direct_terms = !medium_only;
    f->surfaces_alone = what == DRAW_SURFACES && medium;
    f->refine = what == DRAW_REFINE;
    r->refine_grew = false;
    tyn__gl_caller_state saved;
    tyn__gl_enter(&r->debug, &saved, &f->state);
    /* draw and composite at the renderer's own size, whatever size the last view had */
    if (!view && !use_size(r, r->size[0], r->size[1], err)) {
        tyn__gl_leave(&r->debug, &saved, "render", NULL);
        return false;
    }
    tyn__gl_save_stencil(&saved, f->fbo); /* classic counts shadows in the stencil buffer */
    bool ok = true;
    bool baseline = r->desc.mode == TYN_MODE_RAYMARCH || r->desc.mode == TYN_MODE_FROXEL;
    /* a frame whose crossings overflowed the nodes is drawn again, with more (rare: the
     * buffer only grows) */
    for (int attempt = 0; attempt < 4; attempt++) {
        tyn__gl_frame_begin(f);
        /* the lights' tables (a spot's ISS factors, a sun's ISS table, the box's ISS grids),
         * made or kept before the passes, so that the light pass binds them; after the
         * frame's block, which the grids' compute pass reads */
        for (int li = 0; li < r->num_lights && !baseline; li++)
            tyn__gl_light_tables(&r->light, f, &r->lights[li], light_flags(r, li, 0, 0, no_reach(f)));
        tyn__gl_frame_stamp(f, TYN__STAMP_START);
        if (f->refine) { /* over the frame as it is */
            glBindFramebuffer(GL_FRAMEBUFFER, f->fbo);
            glViewport(0, 0, f->width, f->height);
            tyn__gl_frame_stamp(f, TYN__STAMP_SURFACE);
        } else {
            tyn__gl_surface_draw(&r->surface, f);
        }
        r->timing.volumes_rebuilt = r->timing.volumes_reused = r->timing.caster_volumes_rebuilt = 0;
        t_cpu = 0;
        if (baseline) {
            ok = tyn__gl_baseline_draw(&r->baselines, f, &r->desc.baseline, r->desc.mode, err);
            break;
        }
        ok = light_passes(r, &t_cpu, err);
        bool grew = ok && tyn__gl_shadow_overflowed(&r->shadow, r->num_lights);
        if (ok && r->desc.shadows == TYN_SHADOWS_MAP) grew |= tyn__gl_map_overflowed(&r->map, r->num_lights);
        r->refine_grew = grew && f->refine;
        if (!grew || f->refine) break;
    }
    f->refine = false;
    glFinish();
    r->timing.frame_ms = 1e3 * (tyn__now_seconds() - t_start);
    r->timing.tables_built = r->light.tables_built; /* the frame's so far (tyn__gl_light_frame_begin) */
    r->timing.tables_kept = r->light.tables_kept;
    tyn__gl_frame_read_stamps(f, &r->timing.gpu_surface_ms, &r->timing.gpu_shadow_ms, &r->timing.gpu_light_ms);
    r->timing.cpu_volumes_ms = 1e3 * t_cpu;
    return tyn__gl_leave(&r->debug, &saved, "render", ok ? err : NULL) && ok;
}

static bool present(tyn_renderer *r, unsigned framebuffer, int x, int y, int w, int h, float exposure, int mode,
                    const tyn__gl_view *view, tyn_error *err);

/* the own camera's view of the frame's own depth (reversed Z, GL_ZERO_TO_ONE: eye depth
 * B / (depth + A), the far plane at 0), downsampled n times: the low half of a
 * downsampled medium, read as composite_view reads a caller's */
static void own_view(const tyn_renderer *r, int n, tyn__gl_view *v)
{
    const tyn__gl_frame *f = &r->frame;
    memset(v, 0, sizeof *v);
    v->eye = f->eye; /* the surfaces' draw's */
    tyn__gl_eye_depth_row(&f->eye, &v->a, &v->b);
    v->zero_to_one = true;
    v->sky_depth = 0.0f;
    v->depth_texture = f->tex_depth;
    v->viewport[2] = f->width;
    v->viewport[3] = f->height;
    v->downsample = n;
    tyn__gl_view_downsample(v);
}

/* the rectangles (x, y, w, h) of (2 n + 1) x (2 n + 1) own pixels around each point and spot
 * light the eye sees (in front of it, within n pixels of the image): a light's glow peaks
 * at its own pixel, between the low texels, where no texel's value shows it; at most
 * max of them */
static int light_marks(const tyn_renderer *r, int n, int (*marks)[4], int max)
{
    int W = r->frame.width, H = r->frame.height, k = 0;
    for (int li = 0; li < r->num_lights && k < max; li++) {
        const tyn_light *l = &r->lights[li];
        if (tyn__gl_type_of(l)->at_infinity) continue;
        float clip[4];
        clip_of(&r->frame, l->position, clip); /* clip.w: the depth in front of the eye */
        if (!(clip[3] > 0)) continue;
        float px = (clip[0] / clip[3] + 1) * 0.5f * W, py = (clip[1] / clip[3] + 1) * 0.5f * H;
        if (!(px > -n && px < W + n && py > -n && py < H + n)) continue;
        int cx = (int)floorf(px), cy = (int)floorf(py);
        int x0 = cx - n < 0 ? 0 : cx - n, y0 = cy - n < 0 ? 0 : cy - n;
        int x1 = cx + n + 1 > W ? W : cx + n + 1, y1 = cy + n + 1 > H ? H : cy + n + 1;
        if (x1 <= x0 || y1 <= y0) continue;
        marks[k][0] = x0;
        marks[k][1] = y0;
        marks[k][2] = x1 - x0;
        marks[k][3] = y1 - y0;
        k++;
    }
    return k;
}

/* timing's GPU and CPU figures with add's added; the frame's table counts add's (they
 * count from the frame's start) */
static void timing_add(tyn_frame_timing *timing, const tyn_frame_timing *add)
{
    timing->tables_built = add->tables_built;
    timing->tables_kept = add->tables_kept;
    timing->gpu_surface_ms += add->gpu_surface_ms;
    timing->gpu_shadow_ms += add->gpu_shadow_ms;
    timing->gpu_light_ms += add->gpu_light_ms;
    timing->cpu_volumes_ms += add->cpu_volumes_ms;
    timing->volumes_rebuilt += add->volumes_rebuilt;
    timing->caster_volumes_rebuilt += add->caster_volumes_rebuilt;
}

/* medium_downsample (docs/downsampled-medium.md): the surfaces alone at every pixel, their
 * shadows in the stencil buffer; the medium's terms at the low size from the frame's own
 * depth; composited by the upsampling present into the frame's colour (colour = medium +
 * colour x T); with medium_refine, the pixels the upsampling cannot be trusted at marked
 * and their in-scattering drawn at every pixel. The own size is current afterwards, so
 * that read, texture and present give the whole image. */
static bool draw_downsampled(tyn_renderer *r, tyn_error *err)
{
    double t0 = tyn__now_seconds();
    float refine = r->desc.medium_refine;
    tyn_frame_timing sum = {0};
    /* a refinement whose crossings overflowed the nodes: the frame drawn again (the
     * buffer only grows) */
    for (int attempt = 0; attempt < 4; attempt++) {
        if (!draw_passes(r, DRAW_SURFACES, NULL, err)) return false;
        sum = r->timing;
        tyn__gl_view v;
        own_view(r, r->desc.medium_downsample, &v);
        enum { MAX_MARKS = 256 };
        int marks[MAX_MARKS][4], num_marks = refine > 0 ? light_marks(r, 3 * r->desc.medium_downsample, marks, MAX_MARKS) : 0;
        GLuint color = r->frame.tex_color, depth = r->frame.tex_depth, dist = r->frame.tex_dist, fbo = r->frame.fbo;
        tyn__gl_caller_state saved;
        tyn__gl_enter(&r->debug, &saved, &r->frame.state);
        if (!r->fbo_own) glCreateFramebuffers(1, &r->fbo_own);
        /* the colour and the stencil; not the distance, which the composite reads */
        glNamedFramebufferTexture(r->fbo_own, GL_COLOR_ATTACHMENT0, color, 0);
        glNamedFramebufferTexture(r->fbo_own, GL_DEPTH_STENCIL_ATTACHMENT, depth, 0);
        bool ok = use_size(r, v.low[0], v.low[1], err);
        if (!tyn__gl_leave(&r->debug, &saved, "render", ok ? err : NULL) || !ok) return false;
        ok = draw_passes(r, DRAW_MEDIUM, &v, err);
        timing_add(&sum, &r->timing);
        tyn__gl_enter(&r->debug, &saved, &r->frame.state);
        /* the refinement's marks; the caller's references read with the own size's framebuffer
         * bound, which has been drawn to (Mesa reads them clamped to the stencil bits of a
         * framebuffer it has validated, and fbo_own's attachments are new) */
        tyn__gl_save_stencil(&saved, fbo);
        if (ok) tyn__gl_present_own(&r->present, &r->frame, r->fbo_own, dist, &v, refine, (const int (*)[4])marks, num_marks);
        bool back = use_size(r, r->size[0], r->size[1], err); /* kept: a swap */
        if (!tyn__gl_leave(&r->debug, &saved, "render", ok && back ? err : NULL) || !ok || !back) return false;
        if (!(refine > 0)) break;
        if (!draw_passes(r, DRAW_REFINE, NULL, err)) return false;
        timing_add(&sum, &r->timing);
        if (!r->refine_grew) break;
    }
    r->timing = sum;
    r->timing.frame_ms = 1e3 * (tyn__now_seconds() - t0);
    return true;
}

bool tyn_renderer_draw(tyn_renderer *r, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    tyn__gl_light_frame_begin(&r->light);
    if (r->desc.medium_downsample <= 1) return draw_passes(r, DRAW_ALL, NULL, err);
    /* the mode, the shadows or the ISS set since may no longer allow it */
    return downsample_ok(&r->desc, err) && (r->has_medium ? draw_downsampled(r, err) : draw_passes(r, DRAW_ALL, NULL, err));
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
                    const tyn__gl_view *view, tyn_error *err)
{
    if (w <= 0 || h <= 0 || !isfinite(exposure) || exposure < 0) {
        tyn__set_error(err, "present: expected a positive viewport and a finite exposure >= 0 (got %dx%d, %g)", w, h,
                       (double)exposure);
        return false;
    }
    tyn__gl_caller_state saved;
    tyn__gl_enter(&r->debug, &saved, &r->frame.state);
    tyn__gl_present_draw(&r->present, &r->frame, framebuffer, x, y, w, h, exposure, mode, view);
    return tyn__gl_leave(&r->debug, &saved, "present", err);
}

bool tyn_renderer_present(tyn_renderer *r, unsigned framebuffer, int x, int y, int w, int h, float exposure, bool srgb,
                          tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    return present(r, framebuffer, x, y, w, h, exposure, srgb ? TYN__PRESENT_SRGB : TYN__PRESENT_LINEAR, NULL, err);
}

bool tyn_renderer_composite(tyn_renderer *r, unsigned framebuffer, int x, int y, int w, int h, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    tyn__gl_light_frame_begin(&r->light);
    return draw_passes(r, DRAW_MEDIUM, NULL, err) &&
           present(r, framebuffer, x, y, w, h, 1.0f, TYN__PRESENT_COMPOSITE, NULL, err);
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
    /* a view of another size (or downsampled: its low size): that size's state, kept from
     * its last turn or made */
    bool ok = size_ok(vp[2], vp[3], err) && depth_texture_ok(&v, err) &&
              (!v.albedo_texture || (surface_texture_ok(&v, v.normal_texture, "normal_texture", err) &&
                                     surface_texture_ok(&v, v.albedo_texture, "albedo_texture", err))) &&
              use_size(r, v.low[0], v.low[1], err);
    if (!tyn__gl_leave(&r->debug, &saved, "composite_view", ok ? err : NULL) || !ok) return false;
    tyn__gl_light_frame_begin(&r->light);
    return draw_passes(r, DRAW_MEDIUM, &v, err) &&
           present(r, view->framebuffer, vp[0], vp[1], vp[2], vp[3], 1.0f, TYN__PRESENT_COMPOSITE, &v, err);
}

bool tyn_renderer_resize(tyn_renderer *r, int width, int height, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err) || !size_ok(width, height, err)) return false;
    tyn__gl_caller_state saved;
    tyn__gl_enter(&r->debug, &saved, &r->frame.state);
    release_sizes(r); /* the views' other sizes are of the old window */
    int own[2] = {r->size[0], r->size[1]};
    r->size[0] = width;
    r->size[1] = height;
    if (width == r->frame.width && height == r->frame.height) return tyn__gl_leave(&r->debug, &saved, "resize", err);
    int w0 = r->frame.width, h0 = r->frame.height;
    bool ok = tyn__gl_frame_resize(&r->frame, width, height, err);
    if (ok) tyn__gl_shadow_resize(&r->shadow, &r->frame);
    else { /* the old size back */
        tyn__gl_frame_resize(&r->frame, w0, h0, NULL);
        r->size[0] = own[0];
        r->size[1] = own[1];
    }
    return tyn__gl_leave(&r->debug, &saved, "resize", ok ? err : NULL) && ok;
}

long tyn_renderer_gl_errors(const tyn_renderer *r) { return r->debug.errors; }

tyn_frame_timing tyn_renderer_timing(const tyn_renderer *r) { return r->timing; }
