/* Step 2, deferred: one draw per object into the float target: the ambient terms
 * (colour), the distance to the eye, and the G-buffer the light pass shades from.
 * Pixels that see no surface keep the ambient fog of a ray to infinity, L_a, or in a
 * medium that ends the ambient fog of their ray's part in its box (sky.frag). */
#include <math.h>

#include "gl/internal.h"

static const tyn__uniform uniforms[] = {TYN__U_VIEW_PROJ, TYN__U_MODEL,     TYN__U_NORMAL_MAT,   TYN__U_DIFFUSE,
                                        TYN__U_SPECULAR,  TYN__U_SHININESS, TYN__U_ISS_LAYER, TYN__U_SURFACE_TERMS};
static const tyn__gl_pass_state state = {.depth_test = true, .reversed_z = true};

bool tyn__gl_surface_create(tyn__gl_surface_pass *p, tyn_error *err)
{
    const tyn__gl_program_desc d = {"surface.vert", "gbuffer.frag", NULL, NULL, uniforms, sizeof uniforms / sizeof *uniforms};
    const tyn__gl_program_desc sky = {"fullscreen.vert", "sky.frag", NULL, NULL, NULL, 0};
    static const tyn__uniform import_uniforms[] = {TYN__U_ORIGIN, TYN__U_DEPTH_MAP, TYN__U_OUR_DEPTH,
                                                   TYN__U_CALLER_SURFACES, TYN__U_DOWNSAMPLE};
    const tyn__gl_program_desc import = {"fullscreen.vert", "depth_import.frag", "caller_depth.glsl", NULL, import_uniforms,
                                         sizeof import_uniforms / sizeof *import_uniforms};
    p->sampler = tyn__gl_sampler_nearest();
    return tyn__gl_program_link(&d, &p->prog, err) && tyn__gl_program_link(&sky, &p->sky, err) &&
           tyn__gl_program_link(&import, &p->import, err);
}

void tyn__gl_surface_destroy(tyn__gl_surface_pass *p)
{
    tyn__gl_program_release(&p->prog);
    tyn__gl_program_release(&p->sky);
    tyn__gl_program_release(&p->import);
    if (p->sampler) glDeleteSamplers(1, &p->sampler);
    p->sampler = 0;
}

/* the caller's depth (f->view) into the distance, the ambient fog and tyndall's depth;
 * its normals and albedo, if it gave them, into the G-buffer */
static void import_depth(tyn__gl_surface_pass *p, tyn__gl_frame *f)
{
    /* the depth cleared to the far plane (0), then written through GEQUAL: always */
    static const tyn__gl_pass_state import_state = {.depth_test = true, .depth_lequal = true, .reversed_z = true};
    const tyn__gl_view *v = f->view;
    const tyn__gl_eye *e = &f->eye;
    tyn__gl_apply(&f->state, &import_state);
    glClearBufferfi(GL_DEPTH_STENCIL, 0, 0.0f, 0);
    glBindTextureUnit(11, v->depth_texture);
    glBindSampler(11, p->sampler);
    bool surfaces = v->albedo_texture != 0;
    if (surfaces) { /* depth_import.frag's uCallerNormal, uCallerAlbedo */
        glBindTextureUnit(12, v->normal_texture);
        glBindTextureUnit(13, v->albedo_texture);
        glBindSampler(12, p->sampler);
        glBindSampler(13, p->sampler);
    }
    const tyn__gl_program *g = &p->import;
    glUseProgram(g->id);
    tyn__gl_set_2f(g, TYN__U_ORIGIN, (float)v->viewport[0], (float)v->viewport[1]);
    tyn__gl_view_uniforms(g, v, e);
    tyn__gl_set_1i(g, TYN__U_CALLER_SURFACES, !surfaces ? 0 : v->normal_unsigned ? 2 : 1);
    tyn__gl_frame_fullscreen(f);
    glBindSampler(11, 0);
    if (surfaces) { /* the light pass's 3D tables use these units too */
        glBindSampler(12, 0);
        glBindSampler(13, 0);
        glBindTextureUnit(12, 0);
        glBindTextureUnit(13, 0);
    }
}

void tyn__gl_surface_draw(tyn__gl_surface_pass *p, tyn__gl_frame *f)
{
    const tyn_medium *m = f->medium;
    glBindFramebuffer(GL_FRAMEBUFFER, f->fbo);
    glViewport(0, 0, f->width, f->height);
    static const GLenum bufs[5] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2,
                                   GL_COLOR_ATTACHMENT3, GL_COLOR_ATTACHMENT4};
    glDrawBuffers(5, bufs);
    tyn__gl_apply(&f->state, &state);
    /* then the sky's ambient fog comes from sky.frag; none with the surfaces alone (the
     * downsampled medium's) */
    bool bounded = m && m->bounded && !f->surfaces_alone, fog = m && !m->bounded && !f->surfaces_alone;
    const float sky[4] = {fog ? (float)m->ambient[0] : 0.0f, fog ? (float)m->ambient[1] : 0.0f,
                          fog ? (float)m->ambient[2] : 0.0f, 0.0f};
    static const float far_away[4] = {INFINITY, 0, 0, 0}, zero4[4] = {0, 0, 0, 0};
    if (f->view) {
        import_depth(p, f);
        tyn__gl_frame_stamp(f, TYN__STAMP_SURFACE);
        return;
    }
    glClearBufferfv(GL_COLOR, 0, sky);
    glClearBufferfv(GL_COLOR, 1, far_away);
    for (int i = 2; i < 5; i++) glClearBufferfv(GL_COLOR, i, zero4);
    glClearBufferfi(GL_DEPTH_STENCIL, 0, 0.0f, 0); /* reversed Z: 0 is the far plane */
    tyn__gl_set_mat4(&p->prog, TYN__U_VIEW_PROJ, f->view_proj);
    tyn__gl_set_1i(&p->prog, TYN__U_SURFACE_TERMS, !f->surface_terms ? 0 : f->surfaces_alone ? 2 : 1);
    tyn__gl_frame_draw_objects(f, &p->prog, false);
    if (bounded) {
        static const tyn__gl_pass_state sky_state = {.no_depth_write = true, .blend = TYN__BLEND_ADD};
        glDrawBuffers(1, bufs);
        tyn__gl_apply(&f->state, &sky_state);
        glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
        tyn__gl_frame_bind_gbuffer(f);
        glUseProgram(p->sky.id);
        tyn__gl_frame_fullscreen(f);
    }
    tyn__gl_frame_stamp(f, TYN__STAMP_SURFACE);
}
