/* Baseline: froxel fog (docs/bench.md): a view-aligned grid with exponential slices;
 * inject (compute: shadow-mapped in-scattering at each froxel's centre), integrate
 * (compute: front to back along each column), apply (full screen: the grid at the
 * surface's view depth, over the shadow-mapped surfaces). */
#include <string.h>

#include "gl/internal.h"

enum { UNIT_FX_L = 8, UNIT_FX_T = 9 }; /* froxel_apply.frag's uFxL, uFxT */

static GLuint texture_3d(const int dims[3])
{
    GLuint t;
    glCreateTextures(GL_TEXTURE_3D, 1, &t);
    glTextureStorage3D(t, 1, GL_RGBA32F, dims[0], dims[1], dims[2]);
    tyn__gl_texture_linear(t, false);
    return t;
}

void tyn__gl_froxel_draw(tyn__gl_baselines *b, tyn__gl_frame *f, const tyn__gl_baseline_inputs *in, const int dims[3])
{
    if (memcmp(dims, b->fx_dims, sizeof b->fx_dims)) {
        GLuint t[3] = {b->tex_fx_in, b->tex_fx_l, b->tex_fx_t};
        glDeleteTextures(3, t);
        b->tex_fx_in = texture_3d(dims);
        b->tex_fx_l = texture_3d(dims);
        b->tex_fx_t = texture_3d(dims);
        memcpy(b->fx_dims, dims, sizeof b->fx_dims);
    }
    const tyn__gl_program *p = &b->inject;
    glUseProgram(p->id);
    tyn__gl_baseline_uniforms(p, f, in);
    tyn__gl_set_3iv(p, TYN__U_GRID, dims);
    glBindImageTexture(1, b->tex_fx_in, 0, GL_TRUE, 0, GL_WRITE_ONLY, GL_RGBA32F);
    glDispatchCompute((GLuint)(dims[0] + 3) / 4, (GLuint)(dims[1] + 3) / 4, (GLuint)(dims[2] + 3) / 4);
    glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
    p = &b->integrate;
    glUseProgram(p->id);
    tyn__gl_baseline_uniforms(p, f, in);
    tyn__gl_set_3iv(p, TYN__U_GRID, dims);
    glBindImageTexture(1, b->tex_fx_in, 0, GL_TRUE, 0, GL_READ_ONLY, GL_RGBA32F);
    glBindImageTexture(2, b->tex_fx_l, 0, GL_TRUE, 0, GL_WRITE_ONLY, GL_RGBA32F);
    glBindImageTexture(3, b->tex_fx_t, 0, GL_TRUE, 0, GL_WRITE_ONLY, GL_RGBA32F);
    glDispatchCompute((GLuint)(dims[0] + 7) / 8, (GLuint)(dims[1] + 7) / 8, 1);
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);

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
