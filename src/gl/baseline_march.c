/* Baseline: shadow-mapped ray marching (raymarch.frag, docs/bench.md): per pixel, N
 * equal steps over the view ray inside the fog box and before the surface, one jitter
 * per pixel and frame, every light at once; added over the surface pass's terms. */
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
