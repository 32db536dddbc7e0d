/* Baseline: froxel fog (docs/bench.md): a view-aligned grid with exponential slices;
 * inject (compute: shadow-mapped in-scattering at each froxel's centre), integrate
 * (compute: front to back along each column), apply (full screen: the grid at the
 * surface's view depth, over the shadow-mapped surfaces). With temporal (engines' way:
 * Godot 4, UE, HDRP), each frame injects at a jittered point of every froxel and blends
 * it with the last frame's injection reprojected to the froxel's centre, in half floats. */
#include <string.h>

#include "gl/internal.h"

enum { UNIT_FX_L = 8, UNIT_FX_T = 9, UNIT_FX_HISTORY = 12 }; /* froxel_apply.frag's uFxL, uFxT; the history */

static GLuint texture_3d(const int dims[3], bool half)
{
    GLuint t;
    glCreateTextures(GL_TEXTURE_3D, 1, &t);
    glTextureStorage3D(t, 1, half ? GL_RGBA16F : GL_RGBA32F, dims[0], dims[1], dims[2]);
    tyn__gl_texture_linear(t, false);
    return t;
}

/* the radical inverse of i in base b: the jitter's low-discrepancy sequence (Halton 2, 3, 5) */
static float radical_inverse(unsigned i, unsigned b)
{
    float inv = 1.0f / (float)b, f = inv, r = 0;
    for (; i; i /= b, f *= inv) r += f * (float)(i % b);
    return r;
}

void tyn__gl_froxel_draw(tyn__gl_baselines *b, tyn__gl_frame *f, const tyn__gl_baseline_inputs *in, const int dims[3],
                         bool temporal)
{
    if (memcmp(dims, b->fx_dims, sizeof b->fx_dims) || b->fx_half != temporal) {
        GLuint t[4] = {b->tex_fx_in, b->tex_fx_l, b->tex_fx_t, b->tex_fx_hist};
        glDeleteTextures(4, t);
        b->tex_fx_in = texture_3d(dims, temporal);
        b->tex_fx_l = texture_3d(dims, temporal);
        b->tex_fx_t = texture_3d(dims, temporal);
        b->tex_fx_hist = temporal ? texture_3d(dims, true) : 0;
        memcpy(b->fx_dims, dims, sizeof b->fx_dims);
        b->fx_half = temporal;
        b->fx_history = false;
    }
    GLenum format = temporal ? GL_RGBA16F : GL_RGBA32F;
    const tyn__gl_program *p = temporal ? &b->inject_t : &b->inject;
    glUseProgram(p->id);
    tyn__gl_baseline_uniforms(p, f, in);
    tyn__gl_set_3iv(p, TYN__U_GRID, dims);
    if (temporal) {
        unsigned k = ++b->fx_frame % 1024 + 1;
        float jitter[3] = {radical_inverse(k, 2) - 0.5f, radical_inverse(k, 3) - 0.5f, radical_inverse(k, 5) - 0.5f};
        tyn__gl_set_3fv(p, TYN__U_JITTER, jitter);
        /* the history: last frame's blended injection, seen through last frame's camera;
         * none after a resize or a new grid (x < 0) */
        float slices[3] = {b->fx_history ? b->prev_z0 : -1.0f, b->prev_zfar, 0.1f};
        tyn__gl_set_3fv(p, TYN__U_PREV_SLICES, slices);
        tyn__gl_set_mat4(p, TYN__U_PREV_VIEW_PROJ, b->fx_history ? b->prev_view_proj : f->view_proj);
        glBindTextureUnit(UNIT_FX_HISTORY, b->tex_fx_hist);
    }
    glBindImageTexture(1, b->tex_fx_in, 0, GL_TRUE, 0, GL_WRITE_ONLY, format);
    glDispatchCompute((GLuint)(dims[0] + 3) / 4, (GLuint)(dims[1] + 3) / 4, (GLuint)(dims[2] + 3) / 4);
    glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT | GL_TEXTURE_FETCH_BARRIER_BIT);
    p = temporal ? &b->integrate_h : &b->integrate;
    glUseProgram(p->id);
    tyn__gl_baseline_uniforms(p, f, in);
    tyn__gl_set_3iv(p, TYN__U_GRID, dims);
    glBindImageTexture(1, b->tex_fx_in, 0, GL_TRUE, 0, GL_READ_ONLY, format);
    glBindImageTexture(2, b->tex_fx_l, 0, GL_TRUE, 0, GL_WRITE_ONLY, format);
    glBindImageTexture(3, b->tex_fx_t, 0, GL_TRUE, 0, GL_WRITE_ONLY, format);
    glDispatchCompute((GLuint)(dims[0] + 7) / 8, (GLuint)(dims[1] + 7) / 8, 1);
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
    if (temporal) { /* this frame's injection is the next one's history */
        GLuint t = b->tex_fx_hist;
        b->tex_fx_hist = b->tex_fx_in;
        b->tex_fx_in = t;
        memcpy(b->prev_view_proj, f->view_proj, sizeof b->prev_view_proj);
        b->prev_z0 = in->z0;
        b->prev_zfar = in->zfar;
        b->fx_history = true;
    }

    static const tyn__gl_pass_state state = {.no_depth_write = true, .blend = TYN__BLEND_ADD};
    tyn__gl_apply(&f->state, &state);
    p = &b->apply;
    glUseProgram(p->id);
    tyn__gl_baseline_uniforms(p, f, in);
    tyn__gl_set_3iv(p, TYN__U_GRID, dims);
    glBindTextureUnit(UNIT_FX_L, b->tex_fx_l);
    glBindTextureUnit(UNIT_FX_T, b->tex_fx_t);
    tyn__gl_frame_fullscreen(f);
}
