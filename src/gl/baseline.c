/* The methods engines use instead of the paper's (docs/bench.md), after the same surface
 * pass: a cube shadow map per point or spot light, an orthographic one over the fog box
 * per directional light (cube_maps.c, here), then the medium by ray marching
 * (baseline_march.c) or by a froxel grid (baseline_froxel.c). Same lights, medium,
 * phase table and surface shading as the paper's passes. This file: their programs,
 * their shared inputs (the fog box, the lights' buffer, the shadow maps) and the order. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl/internal.h"

enum { DEFAULT_STEPS = 64, DEFAULT_FX = 160, DEFAULT_FY = 90, DEFAULT_FZ = 64, DEFAULT_SMAP = TYN__CUBE_MAP_DEFAULT };
enum { UNIT_SMAP = 7, UNIT_SUNMAP = 10 }; /* baseline.glsl's uShadowMap, uSunMap */

bool tyn__gl_baseline_check(const tyn_baseline_desc *b, tyn_error *err)
{
    if (b->march_steps < 0 || b->march_steps > 4096) {
        tyn__set_error(err, "baseline: march_steps must be 1..4096 (0: %d), got %d", DEFAULT_STEPS, b->march_steps);
        return false;
    }
    static const int fmax[3] = {1024, 1024, 512};
    static const char *names[3] = {"width", "height", "depth"};
    for (int i = 0; i < 3; i++)
        if (b->froxels[i] < 0 || b->froxels[i] > fmax[i]) {
            tyn__set_error(err, "baseline: froxel grid %s must be 1..%d (0: the default), got %d", names[i], fmax[i],
                           b->froxels[i]);
            return false;
        }
    if (b->march_downsample < 0 || b->march_downsample > 4) {
        tyn__set_error(err, "baseline: march_downsample must be 0..4 (0 or 1: every pixel), got %d", b->march_downsample);
        return false;
    }
    if (b->froxel_tile != 0 && (b->froxel_tile < 2 || b->froxel_tile > 64)) {
        tyn__set_error(err, "baseline: froxel_tile must be 2..64 pixels (0: the froxel grid as given), got %d",
                       b->froxel_tile);
        return false;
    }
    if (b->shadow_map_size != 0 && (b->shadow_map_size < 16 || b->shadow_map_size > 8192)) {
        tyn__set_error(err, "baseline: shadow_map_size must be 16..8192 (0: %d), got %d", DEFAULT_SMAP, b->shadow_map_size);
        return false;
    }
    return true;
}

#define LIST(...) (const tyn__uniform[]){__VA_ARGS__}, sizeof((const tyn__uniform[]){__VA_ARGS__}) / sizeof(tyn__uniform)
#define LIGHTS TYN__U_NUM_LIGHTS, TYN__U_SHADOW_FAR, TYN__U_SHADOW_TEXEL

/* The baselines' programs (shadow maps, marching, froxels, and the engines' variants of
 * both), linked on first use. A failure is kept with its message: nothing
 * linked so far leaks, and later calls give the same error without linking again. */
static bool ensure_programs(tyn__gl_baselines *b, tyn_error *err)
{
    if (b->linked) return true;
    enum { N = 10 };
    const tyn__gl_program_desc descs[N] = {
        {"surface.vert", "shadowmap.frag", NULL, "#define TYN_SHADOW_ORTHO 1\n", LIST(TYN__U_VIEW_PROJ, TYN__U_MODEL)},
        {"fullscreen.vert", "raymarch.frag", "cube_map.glsl baseline.glsl", NULL,
         LIST(LIGHTS, TYN__U_BOX_LO, TYN__U_BOX_HI, TYN__U_SURFACE_TERMS, TYN__U_STEPS, TYN__U_FRAME)},
        {NULL, "froxel_inject.comp", "cube_map.glsl baseline.glsl", NULL,
         LIST(LIGHTS, TYN__U_BOX_LO, TYN__U_BOX_HI, TYN__U_Z0, TYN__U_ZFAR, TYN__U_GRID)},
        {NULL, "froxel_integrate.comp", "cube_map.glsl baseline.glsl", NULL, LIST(TYN__U_Z0, TYN__U_ZFAR, TYN__U_GRID)},
        {"fullscreen.vert", "froxel_apply.frag", "cube_map.glsl baseline.glsl", NULL,
         LIST(LIGHTS, TYN__U_Z0, TYN__U_ZFAR, TYN__U_GRID, TYN__U_SURFACE_TERMS)},
        {NULL, "froxel_inject.comp", "cube_map.glsl baseline.glsl", "#define TYN_FROXEL_TEMPORAL 1\n#define TYN_FX_FORMAT rgba16f\n",
         LIST(LIGHTS, TYN__U_BOX_LO, TYN__U_BOX_HI, TYN__U_Z0, TYN__U_ZFAR, TYN__U_GRID, TYN__U_JITTER,
              TYN__U_PREV_VIEW_PROJ, TYN__U_PREV_SLICES)},
        {NULL, "froxel_integrate.comp", "cube_map.glsl baseline.glsl", "#define TYN_FX_FORMAT rgba16f\n",
         LIST(TYN__U_Z0, TYN__U_ZFAR, TYN__U_GRID)},
        {"fullscreen.vert", "raymarch_half.frag", "cube_map.glsl baseline.glsl", NULL,
         LIST(LIGHTS, TYN__U_BOX_LO, TYN__U_BOX_HI, TYN__U_STEPS, TYN__U_FRAME, TYN__U_DOWNSAMPLE)},
        {"fullscreen.vert", "raymarch_blur.frag", "cube_map.glsl baseline.glsl", NULL, NULL, 0},
        {"fullscreen.vert", "raymarch_upsample.frag", "cube_map.glsl baseline.glsl", NULL,
         LIST(LIGHTS, TYN__U_SURFACE_TERMS, TYN__U_DOWNSAMPLE)},
    };
    tyn__gl_program *progs[N] = {&b->smap_ortho, &b->march, &b->inject, &b->integrate, &b->apply,
                                 &b->inject_t, &b->integrate_h, &b->march_half, &b->march_blur, &b->march_up};
    for (int i = 0; i < N; i++)
        if (!tyn__gl_program_link_kept(&descs[i], progs[i], &b->kept, err)) {
            for (int k = 0; k < i; k++) tyn__gl_program_release(progs[k]);
            return false;
        }
    b->linked = true;
    return true;
}

void tyn__gl_baselines_destroy(tyn__gl_baselines *b)
{
    tyn__gl_program *progs[10] = {&b->smap_ortho, &b->march, &b->inject, &b->integrate, &b->apply,
                                  &b->inject_t, &b->integrate_h, &b->march_half, &b->march_blur, &b->march_up};
    for (int i = 0; i < 10; i++) tyn__gl_program_release(progs[i]);
    GLuint low[3] = {b->tex_low_scatter, b->tex_low_dist, b->tex_low_blur};
    glDeleteTextures(3, low);
    GLuint lf[2] = {b->fbo_low, b->fbo_blur};
    glDeleteFramebuffers(2, lf);
    GLuint tex[4] = {b->tex_fx_in, b->tex_fx_l, b->tex_fx_t, b->tex_sunmap};
    glDeleteTextures(4, tex);
    tyn__gl_cube_maps_destroy(&b->cubes);
    glDeleteFramebuffers(1, &b->fbo_smap);
    glDeleteBuffers(1, &b->ssbo_lights);
    glDeleteTextures(1, &b->tex_fx_hist);
    memset(b, 0, sizeof *b);
}

/* the fog box: the objects' bounds where their model matrices put them this frame (the
 * caller's instances too), with the lights, grown by 10 % of its diagonal */
static void fog_box(const tyn__gl_frame *f, float lo[3], float hi[3])
{
    for (int c = 0; c < 3; c++) { lo[c] = INFINITY; hi[c] = -INFINITY; }
    for (int i = 0; i < f->num_objects; i++)
        tyn_mesh_bounds_placed(&f->objects[i].mesh, f->models + 16 * (size_t)i, lo, hi);
    for (int li = 0; li < f->num_lights; li++)
        for (int i = 0; i < 3; i++) {
            lo[i] = fminf(lo[i], f->lights[li].position[i]);
            hi[i] = fmaxf(hi[i], f->lights[li].position[i]);
        }
    if (!(lo[0] <= hi[0] && lo[1] <= hi[1] && lo[2] <= hi[2])) /* no geometry and no lights */
        for (int i = 0; i < 3; i++) { lo[i] = f->eye.pos[i]; hi[i] = f->eye.pos[i]; }
    float diag = 0;
    for (int i = 0; i < 3; i++) diag += (hi[i] - lo[i]) * (hi[i] - lo[i]);
    float grow = 0.1f * sqrtf(diag) + 1e-3f;
    for (int i = 0; i < 3; i++) { lo[i] -= grow; hi[i] += grow; }
    /* a medium that ends: its own box */
    for (int i = 0; f->medium && f->medium->bounded && i < 3; i++) {
        lo[i] = (float)f->medium->bounds_min[i];
        hi[i] = (float)f->medium->bounds_max[i];
    }
}

/* every directional light's depth along its direction over the fog box, into one 2D
 * array (a layer per light index; points' layers unused) */
static void sun_maps(tyn__gl_baselines *b, tyn__gl_frame *f, const tyn__gl_baseline_inputs *in)
{
    int nl = f->num_lights > 0 ? f->num_lights : 1, size = in->smap_size;
    if (!b->tex_sunmap || b->sunmap_lights < nl || b->sunmap_size != size) {
        glDeleteTextures(1, &b->tex_sunmap);
        glCreateTextures(GL_TEXTURE_2D_ARRAY, 1, &b->tex_sunmap);
        glTextureStorage3D(b->tex_sunmap, 1, GL_DEPTH_COMPONENT32F, size, size, nl);
        tyn__gl_texture_linear(b->tex_sunmap, true);
        b->sunmap_lights = nl;
        b->sunmap_size = size;
    }
    if (!b->fbo_smap) {
        glCreateFramebuffers(1, &b->fbo_smap);
        glNamedFramebufferDrawBuffer(b->fbo_smap, GL_NONE);
        glNamedFramebufferReadBuffer(b->fbo_smap, GL_NONE);
    }
    static const tyn__gl_pass_state state = {.depth_test = true};
    glBindFramebuffer(GL_FRAMEBUFFER, b->fbo_smap);
    glViewport(0, 0, size, size);
    tyn__gl_apply(&f->state, &state);
    const tyn__gl_program *p = &b->smap_ortho;
    glUseProgram(p->id);
    glEnable(GL_DEPTH_CLAMP); /* casters beyond the box towards the sun: depth 0, not clipped */
    for (int li = 0; li < f->num_lights; li++) {
        if (!tyn__gl_type_of(&f->lights[li])->at_infinity) continue;
        float vp[16], foot, zs;
        tyn__gl_sun_space(f->lights[li].direction, in->lo, in->hi, size, vp, &foot, &zs);
        glNamedFramebufferTextureLayer(b->fbo_smap, GL_DEPTH_ATTACHMENT, b->tex_sunmap, 0, li);
        glClearBufferfv(GL_DEPTH, 0, (const float[]){1.0f});
        tyn__gl_set_mat4(p, TYN__U_VIEW_PROJ, vp);
        tyn__gl_frame_draw_objects(f, p, true);
    }
    glDisable(GL_DEPTH_CLAMP);
}

bool tyn__gl_baseline_draw(tyn__gl_baselines *b, tyn__gl_frame *f, const tyn_baseline_desc *d, tyn_render_mode mode,
                           tyn_error *err)
{
    if (!ensure_programs(b, err)) return false;
    tyn__gl_baseline_inputs in;
    fog_box(f, in.lo, in.hi);
    float diag = 0;
    for (int i = 0; i < 3; i++) diag += (in.hi[i] - in.lo[i]) * (in.hi[i] - in.lo[i]);
    in.shadow_far = 2.0f * sqrtf(diag);
    in.smap_size = d->shadow_map_size ? d->shadow_map_size : DEFAULT_SMAP;

    /* the lights, for every pass */
    int nl = f->num_lights;
    enum { STRIDE = 24 }; /* baseline.glsl's BLight */
    float *bl = tyn__xcalloc((size_t)(nl > 0 ? nl : 1), STRIDE * sizeof(float));
    for (int li = 0; li < nl; li++) tyn__gl_type_of(&f->lights[li])->baseline(&f->lights[li], &in, bl + STRIDE * li);
    if (!b->ssbo_lights) glCreateBuffers(1, &b->ssbo_lights);
    glNamedBufferData(b->ssbo_lights, (GLsizeiptr)(STRIDE * sizeof(float) * (size_t)(nl > 0 ? nl : 1)), bl,
                      GL_STREAM_DRAW);
    free(bl);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, b->ssbo_lights);

    if (!tyn__gl_cube_maps_draw(&b->cubes, f, in.smap_size, in.shadow_far, err)) return false;
    bool suns = false;
    for (int li = 0; li < nl; li++) suns |= tyn__gl_type_of(&f->lights[li])->at_infinity;
    if (suns || !b->tex_sunmap) sun_maps(b, f, &in); /* made once even without suns: the sampler needs a texture */
    glBindTextureUnit(UNIT_SUNMAP, b->tex_sunmap);
    /* the maps' draws finished before the passes that sample them: on llvmpipe a compute
     * pass (the froxels' injection) right after a few draws into the maps sometimes read
     * them unfinished (test_baseline's kept maps differed from a new renderer's in 2 runs
     * of 5; none in 4 with this barrier), though GL orders draws before fetches */
    glMemoryBarrier(GL_ALL_BARRIER_BITS);
    tyn__gl_frame_stamp(f, TYN__STAMP_SHADOW);
    glBindTextureUnit(UNIT_SMAP, b->cubes.tex);

    /* the froxel slices reach the fog box's farthest view depth */
    const tyn__gl_eye *c = &f->eye;
    in.zfar = c->near_plane;
    for (int k = 0; k < 8; k++) {
        float q[3] = {k & 1 ? in.hi[0] : in.lo[0], k & 2 ? in.hi[1] : in.lo[1], k & 4 ? in.hi[2] : in.lo[2]}, z = 0;
        for (int i = 0; i < 3; i++) z += (q[i] - c->pos[i]) * c->f[i];
        in.zfar = fmaxf(in.zfar, z);
    }
    in.zfar = fminf(in.zfar, c->far_plane);
    in.z0 = in.zfar / 32.0f;

    /* the full-screen pass, added to the surface pass's ambient terms */
    glBindFramebuffer(GL_FRAMEBUFFER, f->fbo);
    glViewport(0, 0, f->width, f->height);
    glDrawBuffer(GL_COLOR_ATTACHMENT0);
    tyn__gl_frame_bind_gbuffer(f);
    if (mode == TYN_MODE_FROXEL && f->medium) {
        static const int def[3] = {DEFAULT_FX, DEFAULT_FY, DEFAULT_FZ};
        int dims[3];
        for (int i = 0; i < 3; i++) dims[i] = d->froxels[i] ? d->froxels[i] : def[i];
        if (d->froxel_tile) { /* one froxel per tile x tile pixels */
            dims[0] = (f->width + d->froxel_tile - 1) / d->froxel_tile;
            dims[1] = (f->height + d->froxel_tile - 1) / d->froxel_tile;
        }
        tyn__gl_froxel_draw(b, f, &in, dims, d->froxel_temporal);
    } else if (mode == TYN_MODE_RAYMARCH && f->medium && d->march_downsample > 1) {
        tyn__gl_march_half_draw(b, f, &in, d->march_steps ? d->march_steps : DEFAULT_STEPS, d->march_downsample);
    } else {
        tyn__gl_march_draw(b, f, &in, mode == TYN_MODE_RAYMARCH ? (d->march_steps ? d->march_steps : DEFAULT_STEPS) : 0);
    }
    tyn__gl_frame_stamp(f, TYN__STAMP_LIGHT);
    return true;
}
