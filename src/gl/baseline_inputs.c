/* The baselines' shared inputs (docs/bench.md): the uniforms of baseline.glsl that ray
 * marching and the froxels both set (lights, shadow maps, the fog box, the slices).
 * Both baselines call down into this file; baseline.c, which runs them, calls down into
 * theirs. */
#include "gl/internal.h"

/* a uniform of baseline.glsl, where p has it (each program uses a part of the file) */
static void opt_1f(const tyn__gl_program *p, tyn__uniform u, float v)
{
    if (p->loc[u] >= 0) tyn__gl_set_1f(p, u, v);
}

void tyn__gl_baseline_uniforms(const tyn__gl_program *p, const tyn__gl_frame *f, const tyn__gl_baseline_inputs *in)
{
    if (p->loc[TYN__U_NUM_LIGHTS] >= 0) tyn__gl_set_1i(p, TYN__U_NUM_LIGHTS, f->num_lights);
    opt_1f(p, TYN__U_SHADOW_FAR, in->shadow_far);
    opt_1f(p, TYN__U_SHADOW_TEXEL, 2.0f / (float)in->smap_size);
    if (p->loc[TYN__U_BOX_LO] >= 0) {
        tyn__gl_set_3fv(p, TYN__U_BOX_LO, in->lo);
        tyn__gl_set_3fv(p, TYN__U_BOX_HI, in->hi);
    }
    opt_1f(p, TYN__U_Z0, in->z0);
    opt_1f(p, TYN__U_ZFAR, in->zfar);
    if (p->loc[TYN__U_SURFACE_TERMS] >= 0) tyn__gl_set_1i(p, TYN__U_SURFACE_TERMS, f->surface_terms);
}
