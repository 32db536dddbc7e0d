/* Baseline: shadow-mapped ray marching (raymarch.frag, docs/bench.md): per pixel, N
 * equal steps over the view ray inside the fog box and before the surface, one jitter
 * per pixel and frame, every light at once; added over the surface pass's terms. As engines
 * ship it (march_downsample): at one pixel per block, per light, a spot's steps inside its
 * cone, blurred by depth and upsampled bilaterally (raymarch_half.frag, _blur, _upsample). */
#include "gl/internal.h"

void tyn__gl_march_draw(tyn__gl_baselines *b, tyn__gl_frame *f, const tyn__gl_baseline_inputs *in, int steps)
{
    static const tyn__gl_pass_state state = {.no_depth_write = true, .blend = TYN__BLEND_ADD};
    tyn__gl_apply(&f->state, &state);
    const tyn__gl_program *p = &b->march;
    glUseProgram(p->id);
    tyn__gl_baseline_uniforms(p, f, in);
    tyn__gl_set_1i(p, TYN__U_STEPS, steps);
    tyn__gl_set_1f(p, TYN__U_FRAME, (float)(b->frame_index % 64u));
    tyn__gl_frame_fullscreen(f);
    b->frame_index++;
}

/* the low targets: the march's in-scattering (RGBA16F) and distance (R32F), the blur's */
static GLuint low_texture(GLenum format, int w, int h)
{
    GLuint t;
    glCreateTextures(GL_TEXTURE_2D, 1, &t);
    glTextureStorage2D(t, 1, format, w, h);
    tyn__gl_texture_linear(t, false);
    glTextureParameteri(t, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(t, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    return t;
}

static void low_targets(tyn__gl_baselines *b, int w, int h)
{
    if (b->fbo_low && b->low_size[0] == w && b->low_size[1] == h) return;
    GLuint t[3] = {b->tex_low_scatter, b->tex_low_dist, b->tex_low_blur};
    glDeleteTextures(3, t);
    if (!b->fbo_low) {
        glCreateFramebuffers(1, &b->fbo_low);
        glCreateFramebuffers(1, &b->fbo_blur);
    }
    b->tex_low_scatter = low_texture(GL_RGBA16F, w, h);
    b->tex_low_dist = low_texture(GL_R32F, w, h);
    b->tex_low_blur = low_texture(GL_RGBA16F, w, h);
    glNamedFramebufferTexture(b->fbo_low, GL_COLOR_ATTACHMENT0, b->tex_low_scatter, 0);
    glNamedFramebufferTexture(b->fbo_low, GL_COLOR_ATTACHMENT1, b->tex_low_dist, 0);
    static const GLenum two[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glNamedFramebufferDrawBuffers(b->fbo_low, 2, two);
    glNamedFramebufferTexture(b->fbo_blur, GL_COLOR_ATTACHMENT0, b->tex_low_blur, 0);
    glNamedFramebufferDrawBuffer(b->fbo_blur, GL_COLOR_ATTACHMENT0);
    b->low_size[0] = w;
    b->low_size[1] = h;
}

enum { UNIT_LOW_SCATTER = 8, UNIT_LOW_DIST = 9 }; /* raymarch_blur.frag's and raymarch_upsample.frag's */

void tyn__gl_march_half_draw(tyn__gl_baselines *b, tyn__gl_frame *f, const tyn__gl_baseline_inputs *in, int steps,
                             int ds)
{
    int w = (f->width + ds - 1) / ds, h = (f->height + ds - 1) / ds;
    low_targets(b, w, h);
    static const tyn__gl_pass_state plain = {.no_depth_write = true};
    tyn__gl_apply(&f->state, &plain);
    /* 1: the march at the blocks */
    glBindFramebuffer(GL_FRAMEBUFFER, b->fbo_low);
    glViewport(0, 0, w, h);
    const tyn__gl_program *p = &b->march_half;
    glUseProgram(p->id);
    tyn__gl_baseline_uniforms(p, f, in);
    tyn__gl_set_1i(p, TYN__U_STEPS, steps);
    tyn__gl_set_1f(p, TYN__U_FRAME, (float)(b->frame_index % 64u));
    tyn__gl_set_1i(p, TYN__U_DOWNSAMPLE, ds);
    tyn__gl_frame_fullscreen(f);
    b->frame_index++;
    /* 2: the depth-aware blur */
    glBindFramebuffer(GL_FRAMEBUFFER, b->fbo_blur);
    glUseProgram(b->march_blur.id);
    glBindTextureUnit(UNIT_LOW_SCATTER, b->tex_low_scatter);
    glBindTextureUnit(UNIT_LOW_DIST, b->tex_low_dist);
    tyn__gl_frame_fullscreen(f);
    /* 3: upsampled at every pixel, over the surfaces, added to the surface pass's terms */
    glBindFramebuffer(GL_FRAMEBUFFER, f->fbo);
    glViewport(0, 0, f->width, f->height);
    glDrawBuffer(GL_COLOR_ATTACHMENT0);
    static const tyn__gl_pass_state add = {.no_depth_write = true, .blend = TYN__BLEND_ADD};
    tyn__gl_apply(&f->state, &add);
    p = &b->march_up;
    glUseProgram(p->id);
    tyn__gl_baseline_uniforms(p, f, in);
    tyn__gl_set_1i(p, TYN__U_DOWNSAMPLE, ds);
    glBindTextureUnit(UNIT_LOW_SCATTER, b->tex_low_blur);
    glBindTextureUnit(UNIT_LOW_DIST, b->tex_low_dist);
    tyn__gl_frame_fullscreen(f);
}
