/* The float target into the caller's framebuffer, one full-screen triangle: radiance
 * times an exposure (linear, or through the sRGB curve), or the composite of the medium
 * over the caller's own image, colour = medium + colour x e^{-k d} per channel, with
 * dual-source blending (present.frag). */
#include <string.h>

#include "gl/internal.h"

static const tyn__uniform uniforms[] = {TYN__U_MODE, TYN__U_EXPOSURE, TYN__U_ORIGIN, TYN__U_SCALE};
static const tyn__uniform upsample_uniforms[] = {TYN__U_ORIGIN, TYN__U_DEPTH_MAP, TYN__U_OUR_DEPTH, TYN__U_DOWNSAMPLE};
static const tyn__uniform own_uniforms[] = {TYN__U_ORIGIN, TYN__U_DOWNSAMPLE, TYN__U_REFINE};

bool tyn__gl_present_create(tyn__gl_present_pass *p, tyn_error *err)
{
    const tyn__gl_program_desc d = {"fullscreen.vert", "present.frag", NULL, NULL, uniforms, sizeof uniforms / sizeof *uniforms};
    const tyn__gl_program_desc u = {"fullscreen.vert", "present.frag", "caller_depth.glsl", "#define TYN_UPSAMPLE 1\n",
                                    upsample_uniforms, sizeof upsample_uniforms / sizeof *upsample_uniforms};
    const tyn__gl_program_desc own = {"fullscreen.vert", "present.frag", "caller_depth.glsl",
                                      "#define TYN_UPSAMPLE 1\n#define TYN_OWN 1\n", own_uniforms, 2};
    const tyn__gl_program_desc mark = {"fullscreen.vert", "present.frag", "caller_depth.glsl",
                                       "#define TYN_UPSAMPLE 1\n#define TYN_OWN 1\n#define TYN_MARK 1\n", own_uniforms, 3};
    const tyn__gl_program_desc fog = {"fullscreen.vert", "present.frag", "caller_depth.glsl",
                                      "#define TYN_UPSAMPLE 1\n#define TYN_OWN 1\n#define TYN_FOG 1\n", own_uniforms, 2};
    p->sampler = tyn__gl_sampler_nearest(); /* the caller's depth: nearest, no comparison */
    return tyn__gl_program_link(&d, &p->prog, err) && tyn__gl_program_link(&u, &p->upsample, err) &&
           tyn__gl_program_link(&own, &p->own, err) && tyn__gl_program_link(&mark, &p->own_mark, err) &&
           tyn__gl_program_link(&fog, &p->own_fog, err);
}

void tyn__gl_present_destroy(tyn__gl_present_pass *p)
{
    tyn__gl_program_release(&p->prog);
    tyn__gl_program_release(&p->upsample);
    tyn__gl_program_release(&p->own);
    tyn__gl_program_release(&p->own_mark);
    tyn__gl_program_release(&p->own_fog);
    if (p->sampler) glDeleteSamplers(1, &p->sampler);
    p->sampler = 0;
}

void tyn__gl_present_draw(tyn__gl_present_pass *p, tyn__gl_frame *f, unsigned framebuffer, int x, int y, int w, int h,
                          float exposure, int mode, const tyn__gl_view *view)
{
    const tyn__gl_pass_state state = {.no_depth_write = true,
                                      .blend = mode == TYN__PRESENT_COMPOSITE ? TYN__BLEND_COMPOSITE : TYN__BLEND_NONE};
    bool up = view && view->downsample > 1;
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, framebuffer);
    glViewport(x, y, w, h);
    /* the caller's draw buffer 0 alone (dual-source blending takes one, and a caller's
     * G-buffer framebuffer has several), its list put back afterwards */
    enum { MAX_SAVED = 8 };
    GLint saved[MAX_SAVED], nbuf = 0;
    glGetIntegerv(GL_MAX_DRAW_BUFFERS, &nbuf);
    if (nbuf > MAX_SAVED) nbuf = MAX_SAVED;
    bool several = false;
    for (int i = 0; i < nbuf; i++) {
        glGetIntegerv(GL_DRAW_BUFFER0 + i, &saved[i]);
        if (i > 0 && saved[i] != GL_NONE) several = true;
    }
    if (several) glNamedFramebufferDrawBuffer(framebuffer, (GLenum)saved[0]);
    tyn__gl_apply(&f->state, &state);
    tyn__gl_frame_bind_block(f);
    glBindTextureUnit(10, f->tex_color);
    glBindTextureUnit(TYN__UNIT_DIST, f->tex_dist);
    const tyn__gl_program *g = up ? &p->upsample : &p->prog;
    glUseProgram(g->id);
    tyn__gl_set_2f(g, TYN__U_ORIGIN, (float)x, (float)y);
    if (up) { /* the caller's depth, read as the import did */
        glBindTextureUnit(11, view->depth_texture);
        glBindSampler(11, p->sampler);
        tyn__gl_view_uniforms(g, view, &f->eye);
    } else {
        tyn__gl_set_1i(g, TYN__U_MODE, mode);
        tyn__gl_set_1f(g, TYN__U_EXPOSURE, exposure);
        tyn__gl_set_2f(g, TYN__U_SCALE, (float)f->width / (float)w, (float)f->height / (float)h);
    }
    tyn__gl_frame_fullscreen(f);
    if (up) {
        glBindSampler(11, 0);
        glBindTextureUnit(11, 0);
    }
    if (several) {
        GLenum list[MAX_SAVED];
        for (int i = 0; i < nbuf; i++) list[i] = (GLenum)saved[i];
        glNamedFramebufferDrawBuffers(framebuffer, nbuf, list);
    }
}

/* one full-screen draw of g over the own frame's viewport in the pass state st */
static void own_draw(tyn__gl_frame *f, const tyn__gl_program *g, const tyn__gl_view *v, const tyn__gl_pass_state *st,
                     float refine)
{
    tyn__gl_apply(&f->state, st);
    glUseProgram(g->id);
    tyn__gl_set_2f(g, TYN__U_ORIGIN, 0.0f, 0.0f);
    const int ds[3] = {v->downsample, v->viewport[2] - 1, v->viewport[3] - 1};
    tyn__gl_set_3iv(g, TYN__U_DOWNSAMPLE, ds);
    if (g->loc[TYN__U_REFINE] >= 0) tyn__gl_set_1f(g, TYN__U_REFINE, refine);
    tyn__gl_frame_fullscreen(f);
}

void tyn__gl_present_own(tyn__gl_present_pass *p, tyn__gl_frame *f, GLuint fbo, GLuint dist, const tyn__gl_view *v,
                         float refine, const int (*marks)[4], int num_marks)
{
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo);
    glViewport(0, 0, v->viewport[2], v->viewport[3]);
    tyn__gl_frame_bind_block(f);
    glBindTextureUnit(10, f->tex_color);
    glBindTextureUnit(TYN__UNIT_DIST, f->tex_dist);
    glBindTextureUnit(11, dist);
    glBindSampler(11, p->sampler);
    tyn__gl_pass_state st = {.no_depth_write = true, .blend = TYN__BLEND_COMPOSITE};
    if (refine > 0) {
        /* the pixels to refine marked 1, the others 0; composited apart */
        static const GLint zero = 0;
        tyn__gl_pass_state mark = {.no_depth_write = true, .stencil = TYN__STENCIL_MARK, .stencil_ref = 1};
        tyn__gl_apply(&f->state, &mark);
        glClearBufferiv(GL_STENCIL, 0, &zero);
        glDrawBuffer(GL_NONE);
        own_draw(f, &p->own_mark, v, &mark, refine);
        static const GLint one = 1;
        for (int i = 0; i < num_marks; i++) {
            tyn__gl_pass_state box = mark;
            box.scissor = true;
            memcpy(box.scissor_box, marks[i], sizeof box.scissor_box);
            tyn__gl_apply(&f->state, &box);
            glClearBufferiv(GL_STENCIL, 0, &one);
        }
        glDrawBuffer(GL_COLOR_ATTACHMENT0);
        st.stencil = TYN__STENCIL_EQUAL;
        st.stencil_ref = 1;
        own_draw(f, &p->own_fog, v, &st, refine);
        st.stencil_ref = 0;
    }
    own_draw(f, &p->own, v, &st, refine);
    glBindSampler(11, 0);
    glBindTextureUnit(11, 0);
}
