/* Sunlight on the C side (internal.h's light types; light.frag's side: light_sun.glsl):
 * a directional light, from the point at infinity -direction, whose light arrives only
 * through a medium that ends (medium.bounds): its closed form along a ray (variant
 * TYN_LIGHT_SUN, no in-scattering table), its ISS table over a slab, the box's ISS
 * grid, and its orthographic shadow map and BLight record for the baselines. */
#include <stdlib.h>
#include <string.h>

#include "gl/internal.h"

static int sun_variant(const tyn__gl_frame *f, int k)
{
    /* one closed form per crossing: no table; the sun is never outside the box; a box
     * dense for its ISS: the grid's layers and the glow's bands (tyn_sun_iss_grid_layers),
     * compiled only there (llvmpipe pays for a branch's code taken or not: the bands cost
     * ref-sun-window-outside 11 % of its frame where no pixel used them) */
    if (!(k & (TYN__V_MEDIUM | TYN__V_SURFACE))) return k;
    bool dense = (k & TYN__V_ISS) && f->medium && f->medium->bounded && tyn_sun_iss_grid_layers(f->medium) > 1;
    return (k & ~(TYN__V_TABLE | TYN__V_SPOT | TYN__V_OUTSIDE)) | TYN__V_SUN | (dense ? TYN__V_DENSE : 0);
}

/* the sun's ISS table (tyn_sun_iss_build), one for every sun, built again when the phase
 * function changed */
static void sun_iss_table(tyn__gl_light_pass *p, const tyn__gl_frame *f)
{
    if (!p->tex_sun_iss) {
        glCreateTextures(GL_TEXTURE_2D, 1, &p->tex_sun_iss);
        glTextureStorage2D(p->tex_sun_iss, 1, GL_R32F, TYN_SUN_ISS_N_CHI, TYN_SUN_ISS_N_MU);
        tyn__gl_texture_linear(p->tex_sun_iss, false);
    }
    if (!p->sun_iss_built || p->sun_iss_serial != f->phase_serial) {
        tyn_sun_iss_table *t = tyn__xmalloc(sizeof *t);
        tyn_sun_iss_build(&f->gamma, t);
        glTextureSubImage2D(p->tex_sun_iss, 0, 0, 0, TYN_SUN_ISS_N_CHI, TYN_SUN_ISS_N_MU, GL_RED, GL_FLOAT, t->data);
        free(t);
        p->sun_iss_serial = f->phase_serial;
        p->sun_iss_built = true;
    }
}

/* the variants that read the ISS table: ISS on the surfaces */
static bool reads_table(int key) { return (key & TYN__V_ISS) && (key & TYN__V_SURFACE) && (key & TYN__V_SUN); }

static void sun_tables(tyn__gl_light_pass *p, const tyn__gl_frame *f, int key, int index, const tyn_light *l)
{
    if (reads_table(key)) sun_iss_table(p, f);
    tyn__gl_light_iss_grid(p, f, key, index, l);
}

static void sun_bind(const tyn__gl_light_pass *p, const tyn__gl_program *g, int key, int index, const tyn_light *l)
{
    (void)g;
    (void)l;
    if (reads_table(key)) glBindTextureUnit(TYN__UNIT_SUN_ISS, p->tex_sun_iss);
    tyn__gl_light_iss_grid_bind(p, key, index);
}

/* the unit direction towards the sun; -3 marks it; spot.x, .y: the map's texel footprint
 * and depth scale; ls: its light space */
static void sun_baseline(const tyn_light *l, const tyn__gl_baseline_inputs *in, float *o)
{
    for (int i = 0; i < 3; i++) o[i] = -l->direction[i];
    memcpy(o + 4, l->intensity, 3 * sizeof(float));
    o[11] = -3.0f;
    float vp[16];
    tyn__gl_sun_space(l->direction, in->lo, in->hi, in->smap_size, vp, &o[8], &o[9]);
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 4; k++) o[12 + 4 * r + k] = vp[k * 4 + r]; /* ls[r] */
}

const tyn__gl_light_type tyn__gl_light_sun = {.name = "directional", .needs_bounds = true, .directed = true,
                                              .at_infinity = true, .variant = sun_variant, .tables = sun_tables, .bind = sun_bind,
                                              .baseline = sun_baseline};
