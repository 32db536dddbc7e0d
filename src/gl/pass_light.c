/* Step 3 per light, full screen, added into the float target: the pixel's crossings
 * sorted, the lit stretches of its view ray integrated with the robust segment kernel,
 * the surface's direct light masked by the count at the surface, and the indirect
 * single scattering from the surface tables (light.frag). */
#include "gl/internal.h"

static const tyn__uniform uniforms[] = {TYN__U_LIGHT_POS, TYN__U_LIGHT_I,      TYN__U_ISS,          TYN__U_VOLUMETRIC,
                                        TYN__U_SHADOWS,   TYN__U_SURFACE_TERMS, TYN__U_SORTED_ORDER};
static const tyn__gl_pass_state state = {.no_depth_write = true, .blend = TYN__BLEND_ADD};

bool tyn__gl_light_create(tyn__gl_light_pass *p, tyn_error *err)
{
    const tyn__gl_program_desc d = {"fullscreen.vert", "light.frag", NULL, uniforms, sizeof uniforms / sizeof *uniforms};
    return tyn__gl_program_link(&d, &p->prog, err);
}

void tyn__gl_light_destroy(tyn__gl_light_pass *p) { tyn__gl_program_release(&p->prog); }

void tyn__gl_light_draw(tyn__gl_light_pass *p, tyn__gl_frame *f, const tyn_light *light, tyn__gl_light_flags flags)
{
    static const GLenum color[1] = {GL_COLOR_ATTACHMENT0};
    glDrawBuffers(1, color);
    tyn__gl_apply(&f->state, &state);
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
    tyn__gl_frame_bind_gbuffer(f);
    const tyn__gl_program *g = &p->prog;
    glUseProgram(g->id);
    tyn__gl_set_3fv(g, TYN__U_LIGHT_POS, light->position);
    tyn__gl_set_3fv(g, TYN__U_LIGHT_I, light->intensity);
    tyn__gl_set_1i(g, TYN__U_ISS, flags.iss);
    tyn__gl_set_1i(g, TYN__U_VOLUMETRIC, flags.volumetric);
    tyn__gl_set_1i(g, TYN__U_SHADOWS, flags.shadows);
    tyn__gl_set_1i(g, TYN__U_SURFACE_TERMS, f->surface_terms);
    tyn__gl_set_1i(g, TYN__U_SORTED_ORDER, flags.sorted);
    tyn__gl_frame_fullscreen(f);
    tyn__gl_frame_stamp(f, TYN__STAMP_LIGHT);
}
