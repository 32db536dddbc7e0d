/* The baselines' shared inputs (docs/bench.md): the uniforms of baseline.glsl that ray
 * marching and the froxels both set (lights, shadow maps, the fog box, the slices), and
 * a sun's light space over the fog box (its shadow map and its BLight record).
 * Both baselines call down into this file; baseline.c, which runs them, calls down into
 * theirs. */
#include <math.h>
#include <string.h>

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

void tyn__gl_sun_space(const float dir[3], const float lo[3], const float hi[3], int size, float vp[16], float *foot,
                       float *zscale)
{
    const float *d = dir; /* unit (the renderer's lights) */
    float a[3] = {0, 1, 0};
    if (fabsf(d[1]) >= 0.9f) { a[0] = 1; a[1] = 0; }
    float rt[3] = {d[1] * a[2] - d[2] * a[1], d[2] * a[0] - d[0] * a[2], d[0] * a[1] - d[1] * a[0]};
    float lr = sqrtf(rt[0] * rt[0] + rt[1] * rt[1] + rt[2] * rt[2]);
    for (int i = 0; i < 3; i++) rt[i] /= lr;
    float up[3] = {rt[1] * d[2] - rt[2] * d[1], rt[2] * d[0] - rt[0] * d[2], rt[0] * d[1] - rt[1] * d[0]};
    const float *ax[3] = {rt, up, d};
    float mn[3] = {INFINITY, INFINITY, INFINITY}, mx[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int k = 0; k < 8; k++) {
        float q[3] = {k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]};
        for (int r = 0; r < 3; r++) {
            float v = ax[r][0] * q[0] + ax[r][1] * q[1] + ax[r][2] * q[2];
            mn[r] = fminf(mn[r], v);
            mx[r] = fmaxf(mx[r], v);
        }
    }
    memset(vp, 0, 16 * sizeof(float));
    for (int r = 0; r < 3; r++) {
        float e = fmaxf(0.5f * (mx[r] - mn[r]), 1e-6f), c = 0.5f * (mx[r] + mn[r]);
        for (int k = 0; k < 3; k++) vp[k * 4 + r] = ax[r][k] / e;
        vp[12 + r] = -c / e;
        if (r == 2) *zscale = 1 / e;
    }
    vp[15] = 1;
    *foot = fmaxf(mx[0] - mn[0], mx[1] - mn[1]) / (float)size;
}
