/* The methods engines use instead of the paper's (docs/bench.md), in the same renderer
 * after its surface pass: a cube shadow map per point light, then the medium by ray
 * marching (N jittered steps per pixel) or by a froxel grid (inject, integrate, apply).
 * Same lights, medium, phase table and surface shading as the paper's passes. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl/internal.h"

enum { DEFAULT_STEPS = 64, DEFAULT_FX = 160, DEFAULT_FY = 90, DEFAULT_FZ = 64, DEFAULT_SMAP = 1024 };
enum { UNIT_SMAP = 7, UNIT_FX_L = 8, UNIT_FX_T = 9 };

bool tyn__baseline_check(const tyn_baseline_desc *b, tyn_error *err)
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
    if (b->shadow_map_size != 0 && (b->shadow_map_size < 16 || b->shadow_map_size > 8192)) {
        tyn__set_error(err, "baseline: shadow_map_size must be 16..8192 (0: %d), got %d", DEFAULT_SMAP, b->shadow_map_size);
        return false;
    }
    return true;
}

bool tyn_renderer_set_baseline(tyn_renderer *r, const tyn_baseline_desc *b, tyn_error *err)
{
    if (!tyn__baseline_check(b, err)) return false;
    r->desc.baseline = *b;
    return true;
}

/* The five programs, linked on first use. A failure is kept with its message: nothing
 * linked so far leaks, and later calls give the same error without linking again. */
static bool ensure_programs(tyn_renderer *r, tyn_error *err)
{
    if (r->prog_apply) return true;
    if (r->baseline_failed) {
        tyn__set_error(err, "%s", r->baseline_error);
        return false;
    }
    static const char *const names[5][3] = {{"surface.vert", "shadowmap.frag", NULL},
                                            {"fullscreen.vert", "raymarch.frag", "baseline.glsl"},
                                            {NULL, "froxel_inject.comp", "baseline.glsl"},
                                            {NULL, "froxel_integrate.comp", "baseline.glsl"},
                                            {"fullscreen.vert", "froxel_apply.frag", "baseline.glsl"}};
    GLuint p[5] = {0};
    tyn_error e = {{0}};
    for (int i = 0; i < 5; i++) {
        p[i] = tyn__gl_program(names[i][0], names[i][1], names[i][2], &e);
        if (!p[i]) {
            for (int k = 0; k < i; k++) glDeleteProgram(p[k]);
            r->baseline_failed = true;
            memcpy(r->baseline_error, e.msg, sizeof r->baseline_error);
            tyn__set_error(err, "%s", r->baseline_error);
            return false;
        }
    }
    r->prog_smap = p[0];
    r->prog_march = p[1];
    r->prog_inject = p[2];
    r->prog_integrate = p[3];
    r->prog_apply = p[4];
    return true;
}

/* the fog box: the scene's bounds with its lights, grown by 10 % of its diagonal */
static void fog_box(const tyn_renderer *r, float lo[3], float hi[3])
{
    tyn_scene_bounds(r->scene, lo, hi);
    for (int li = 0; li < r->num_lights; li++)
        for (int i = 0; i < 3; i++) {
            lo[i] = fminf(lo[i], r->lights[li].position[i]);
            hi[i] = fmaxf(hi[i], r->lights[li].position[i]);
        }
    if (!(lo[0] <= hi[0] && lo[1] <= hi[1] && lo[2] <= hi[2])) /* no geometry and no lights */
        for (int i = 0; i < 3; i++) { lo[i] = r->camera.position[i]; hi[i] = r->camera.position[i]; }
    float diag = 0;
    for (int i = 0; i < 3; i++) diag += (hi[i] - lo[i]) * (hi[i] - lo[i]);
    float grow = 0.1f * sqrtf(diag) + 1e-3f;
    for (int i = 0; i < 3; i++) { lo[i] -= grow; hi[i] += grow; }
}

/* every light's six faces of radial distance, into one cube-map array */
static void shadow_maps(tyn_renderer *r, float shadow_far)
{
    int nl = r->num_lights > 0 ? r->num_lights : 1;
    int size = r->desc.baseline.shadow_map_size ? r->desc.baseline.shadow_map_size : DEFAULT_SMAP;
    if (r->smap_lights < nl || r->smap_size != size) {
        if (r->tex_smap) glDeleteTextures(1, &r->tex_smap);
        glCreateTextures(GL_TEXTURE_CUBE_MAP_ARRAY, 1, &r->tex_smap);
        glTextureStorage3D(r->tex_smap, 1, GL_DEPTH_COMPONENT32F, size, size, 6 * nl);
        glTextureParameteri(r->tex_smap, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTextureParameteri(r->tex_smap, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTextureParameteri(r->tex_smap, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
        glTextureParameteri(r->tex_smap, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
        glTextureParameteri(r->tex_smap, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTextureParameteri(r->tex_smap, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        r->smap_lights = nl;
        r->smap_size = size;
    }
    if (!r->fbo_smap) {
        glCreateFramebuffers(1, &r->fbo_smap);
        glNamedFramebufferDrawBuffer(r->fbo_smap, GL_NONE);
        glNamedFramebufferReadBuffer(r->fbo_smap, GL_NONE);
    }
    /* the GL cube-map faces: +X, -X, +Y, -Y, +Z, -Z, each with the up that makes the
     * rendered image match the face's (s, t) orientation */
    static const float dirs[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    static const float ups[6][3] = {{0, -1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {0, -1, 0}, {0, -1, 0}};
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_smap);
    glViewport(0, 0, size, size);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    GLuint p = r->prog_smap;
    glUseProgram(p);
    glUniform1f(glGetUniformLocation(p, "uShadowFar"), shadow_far);
    for (int li = 0; li < r->num_lights; li++) {
        const float *L = r->lights[li].position;
        glUniform3fv(glGetUniformLocation(p, "uLightPos"), 1, L);
        for (int face = 0; face < 6; face++) {
            const float *f = dirs[face], *up = ups[face];
            float rt[3] = {f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0]};
            float vp[16];
            tyn__gl_view_proj(L, f, rt, up, 1.0f, 1.0f, 0.01f, shadow_far, vp);
            glNamedFramebufferTextureLayer(r->fbo_smap, GL_DEPTH_ATTACHMENT, r->tex_smap, 0, 6 * li + face);
            glClearBufferfv(GL_DEPTH, 0, (const float[]){1.0f});
            glUniformMatrix4fv(glGetUniformLocation(p, "uViewProj"), 1, GL_FALSE, vp);
            tyn__gl_draw_objects(r, p, true);
        }
    }
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
}

/* what baseline.glsl needs: camera, lights, shadow maps, fog box, froxel slices */
static void set_baseline_uniforms(const tyn_renderer *r, GLuint p, const float lo[3], const float hi[3],
                                  float shadow_far, float z0, float zfar)
{
    const tyn_camera *c = &r->camera;
    float f[3], rt[3], up[3];
    tyn__gl_camera_frame(c, f, rt, up);
    glUniform3fv(glGetUniformLocation(p, "uCamPos"), 1, c->position);
    glUniform3fv(glGetUniformLocation(p, "uCamF"), 1, f);
    glUniform3fv(glGetUniformLocation(p, "uCamR"), 1, rt);
    glUniform3fv(glGetUniformLocation(p, "uCamU"), 1, up);
    glUniform1f(glGetUniformLocation(p, "uTanHalf"), tanf(0.5f * c->fov_y * TYN__PI_F / 180.0f));
    glUniform1f(glGetUniformLocation(p, "uAspect"), (float)r->width / r->height);
    glUniform2f(glGetUniformLocation(p, "uSize"), (float)r->width, (float)r->height);
    glUniform1i(glGetUniformLocation(p, "uNumLights"), r->num_lights);
    glUniform1i(glGetUniformLocation(p, "uShadowMap"), UNIT_SMAP);
    glUniform1f(glGetUniformLocation(p, "uShadowFar"), shadow_far);
    glUniform1f(glGetUniformLocation(p, "uShadowTexel"), 2.0f / (float)r->smap_size);
    glUniform3fv(glGetUniformLocation(p, "uBoxLo"), 1, lo);
    glUniform3fv(glGetUniformLocation(p, "uBoxHi"), 1, hi);
    glUniform1f(glGetUniformLocation(p, "uZ0"), z0);
    glUniform1f(glGetUniformLocation(p, "uZFar"), zfar);
}

static GLuint texture_3d(const int dims[3])
{
    GLuint t;
    glCreateTextures(GL_TEXTURE_3D, 1, &t);
    glTextureStorage3D(t, 1, GL_RGBA32F, dims[0], dims[1], dims[2]);
    glTextureParameteri(t, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(t, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(t, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(t, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTextureParameteri(t, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
    return t;
}

bool tyn__baseline_draw(tyn_renderer *r, bool medium, bool medium_only, tyn_error *err)
{
    if (!ensure_programs(r, err)) return false;
    const tyn_medium *m = &r->medium;
    float lo[3], hi[3];
    fog_box(r, lo, hi);
    float diag = 0;
    for (int i = 0; i < 3; i++) diag += (hi[i] - lo[i]) * (hi[i] - lo[i]);
    float shadow_far = 2.0f * sqrtf(diag);

    /* the lights, for every pass */
    int nl = r->num_lights;
    float *bl = tyn__xcalloc((size_t)(nl > 0 ? nl : 1), 8 * sizeof(float));
    for (int li = 0; li < nl; li++) {
        memcpy(bl + 8 * li, r->lights[li].position, 3 * sizeof(float));
        if (r->lights[li].type == TYN_LIGHT_POINT) memcpy(bl + 8 * li + 4, r->lights[li].intensity, 3 * sizeof(float));
    }
    if (!r->ssbo_blights) glCreateBuffers(1, &r->ssbo_blights);
    glNamedBufferData(r->ssbo_blights, (GLsizeiptr)(8 * sizeof(float) * (size_t)(nl > 0 ? nl : 1)), bl, GL_STREAM_DRAW);
    free(bl);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, r->ssbo_blights);

    shadow_maps(r, shadow_far);
    tyn__gl_stamp(r, STAMP_SHADOW);
    glBindTextureUnit(UNIT_SMAP, r->tex_smap);

    /* the froxel slices reach the fog box's farthest view depth */
    const tyn_camera *c = &r->camera;
    float f[3], rt[3], up[3];
    tyn__gl_camera_frame(c, f, rt, up);
    float zfar = c->near_plane;
    for (int k = 0; k < 8; k++) {
        float q[3] = {k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]}, z = 0;
        for (int i = 0; i < 3; i++) z += (q[i] - c->position[i]) * f[i];
        zfar = fmaxf(zfar, z);
    }
    zfar = fminf(zfar, c->far_plane);
    float z0 = zfar / 32.0f;

    bool froxel = r->desc.mode == TYN_MODE_FROXEL && medium;
    if (froxel) {
        int dims[3];
        static const int def[3] = {DEFAULT_FX, DEFAULT_FY, DEFAULT_FZ};
        for (int i = 0; i < 3; i++) dims[i] = r->desc.baseline.froxels[i] ? r->desc.baseline.froxels[i] : def[i];
        if (memcmp(dims, r->fx_dims, sizeof dims)) {
            if (r->tex_fx_in) {
                GLuint t[3] = {r->tex_fx_in, r->tex_fx_l, r->tex_fx_t};
                glDeleteTextures(3, t);
            }
            r->tex_fx_in = texture_3d(dims);
            r->tex_fx_l = texture_3d(dims);
            r->tex_fx_t = texture_3d(dims);
            memcpy(r->fx_dims, dims, sizeof dims);
        }
        GLuint p = r->prog_inject;
        glUseProgram(p);
        tyn__gl_set_common(p, r, m, true);
        set_baseline_uniforms(r, p, lo, hi, shadow_far, z0, zfar);
        glUniform3iv(glGetUniformLocation(p, "uGrid"), 1, dims);
        glBindImageTexture(1, r->tex_fx_in, 0, GL_TRUE, 0, GL_WRITE_ONLY, GL_RGBA32F);
        glDispatchCompute((GLuint)(dims[0] + 3) / 4, (GLuint)(dims[1] + 3) / 4, (GLuint)(dims[2] + 3) / 4);
        glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
        p = r->prog_integrate;
        glUseProgram(p);
        tyn__gl_set_common(p, r, m, true);
        set_baseline_uniforms(r, p, lo, hi, shadow_far, z0, zfar);
        glUniform3iv(glGetUniformLocation(p, "uGrid"), 1, dims);
        glBindImageTexture(1, r->tex_fx_in, 0, GL_TRUE, 0, GL_READ_ONLY, GL_RGBA32F);
        glBindImageTexture(2, r->tex_fx_l, 0, GL_TRUE, 0, GL_WRITE_ONLY, GL_RGBA32F);
        glBindImageTexture(3, r->tex_fx_t, 0, GL_TRUE, 0, GL_WRITE_ONLY, GL_RGBA32F);
        glDispatchCompute((GLuint)(dims[0] + 7) / 8, (GLuint)(dims[1] + 7) / 8, 1);
        glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
    }

    /* the full-screen pass, added to the surface pass's ambient terms */
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo);
    glViewport(0, 0, r->width, r->height);
    glDrawBuffer(GL_COLOR_ATTACHMENT0);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE);
    GLuint p = froxel ? r->prog_apply : r->prog_march;
    glUseProgram(p);
    tyn__gl_set_common(p, r, m, medium);
    set_baseline_uniforms(r, p, lo, hi, shadow_far, z0, zfar);
    tyn__gl_bind_gbuffer(r, p);
    glUniform1i(glGetUniformLocation(p, "uSurfaceTerms"), !medium_only);
    if (froxel) {
        glBindTextureUnit(UNIT_FX_L, r->tex_fx_l);
        glBindTextureUnit(UNIT_FX_T, r->tex_fx_t);
        glUniform1i(glGetUniformLocation(p, "uFxL"), UNIT_FX_L);
        glUniform1i(glGetUniformLocation(p, "uFxT"), UNIT_FX_T);
        glUniform3iv(glGetUniformLocation(p, "uGrid"), 1, r->fx_dims);
    } else {
        int steps = r->desc.baseline.march_steps ? r->desc.baseline.march_steps : DEFAULT_STEPS;
        glUniform1i(glGetUniformLocation(p, "uSteps"), r->desc.mode == TYN_MODE_RAYMARCH ? steps : 0);
        glUniform1f(glGetUniformLocation(p, "uFrame"), (float)(r->frame_index % 64u));
    }
    glBindVertexArray(r->vao_empty);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glDisable(GL_BLEND);
    tyn__gl_stamp(r, STAMP_LIGHT);
    r->frame_index++;
    return true;
}

void tyn__baseline_release(tyn_renderer *r)
{
    GLuint progs[5] = {r->prog_smap, r->prog_march, r->prog_inject, r->prog_integrate, r->prog_apply};
    for (int i = 0; i < 5; i++)
        if (progs[i]) glDeleteProgram(progs[i]);
    GLuint tex[4] = {r->tex_smap, r->tex_fx_in, r->tex_fx_l, r->tex_fx_t};
    glDeleteTextures(4, tex);
    if (r->fbo_smap) glDeleteFramebuffers(1, &r->fbo_smap);
    if (r->ssbo_blights) glDeleteBuffers(1, &r->ssbo_blights);
}
