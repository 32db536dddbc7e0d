/* Spot lights on the C side (internal.h's light types; light.frag's side:
 * light_spot.glsl): KHR_lights_punctual's cone and smooth falloff (variant
 * TYN_LIGHT_SPOT, uniforms uSpotDir and uSpotCos), its ISS factors per Phong exponent
 * bin (tyn_spot_iss_build: TYN_LIGHT_LOBE_MIX where an exponent sits between two bins),
 * the box's ISS grid as a point light's, and its cone in the baselines' BLight record. */
#include <stdlib.h>
#include <string.h>

#include "gl/internal.h"

/* the exponent bins the frame's materials need (bit k: r = 2^k): 0 (the Lambert
 * cosine) always; for a material with a specular part the two bins around its exponent
 * in log2 (one where it is a bin's), as light.frag's spot_iss_lobe reads them; between:
 * whether one is between two bins (the variants that mix two: TYN_LIGHT_LOBE_MIX) */
static unsigned spot_bins_needed(const tyn__gl_frame *f, bool *between)
{
    unsigned bins = 1u;
    *between = false;
    for (int i = 0; i < f->num_materials; i++) {
        const tyn_material *m = &f->materials[i];
        if (!(m->specular[0] + m->specular[1] + m->specular[2] > 0)) continue;
        float kb = tyn__gl_spot_bin(m->shininess);
        int lo = (int)kb < TYN_SPOT_ISS_BINS - 2 ? (int)kb : TYN_SPOT_ISS_BINS - 2;
        bins |= 1u << lo;
        if (kb > (float)lo) {
            bins |= 1u << (lo + 1);
            *between = true;
        }
    }
    return bins;
}

typedef struct spot_job {
    const tyn_gamma_table *tab;
    tyn_spot_iss_basis *basis;
    tyn_spot_iss_table *table;
    double ci, co;
} spot_job;

static void basis_part(void *ctx, int first, int step)
{
    const spot_job *j = ctx;
    tyn_spot_iss_basis_fill(j->tab, j->basis, first, step);
}

static void table_part(void *ctx, int first, int step)
{
    const spot_job *j = ctx;
    tyn_spot_iss_fill(j->basis, j->ci, j->co, j->table, first, step);
}

/* light index's spot ISS factors (tyn_spot_iss_build), one per exponent bin in use, in
 * its slices; built again when its cone, the phase function or the bins in use changed
 * (each bin's basis once per phase function; on threads), or copied from another spot's
 * with the same cone */
static void spot_iss_layer(tyn__gl_light_pass *p, const tyn__gl_frame *f, int index, const tyn_light *light)
{
    enum { SLICES = TYN_SPOT_ISS_N_M / 4 * TYN_SPOT_ISS_N_NRM };
    bool between;
    unsigned bins = spot_bins_needed(f, &between);
    int slots = __builtin_popcount(bins);
    if (p->spot_layers < f->num_lights || p->spot_bins != bins) {
        glDeleteTextures(1, &p->tex_spot_iss);
        glCreateTextures(GL_TEXTURE_3D, 1, &p->tex_spot_iss);
        glTextureStorage3D(p->tex_spot_iss, 1, GL_RGBA32F, TYN_SPOT_ISS_N_CHI, TYN_SPOT_ISS_N_MU,
                           SLICES * slots * f->num_lights);
        tyn__gl_texture_linear(p->tex_spot_iss, false);
        free(p->spot_key);
        p->spot_key = tyn__xcalloc((size_t)f->num_lights, sizeof *p->spot_key);
        p->spot_layers = f->num_lights;
        p->spot_bins = bins;
    }
    float cone[2];
    tyn__gl_spot_cosines(light, cone);
    float ci = cone[1], co = cone[0];
    struct tyn__gl_spot_key *k = &p->spot_key[index];
    if (!k->built || k->ci != ci || k->co != co || k->phase_serial != f->phase_serial) {
        for (int j = 0; j < p->spot_layers; j++) { /* another spot with this cone: a copy of its slices */
            const struct tyn__gl_spot_key *o = &p->spot_key[j];
            if (j == index || !o->built || o->ci != ci || o->co != co || o->phase_serial != f->phase_serial) continue;
            glCopyImageSubData(p->tex_spot_iss, GL_TEXTURE_3D, 0, 0, 0, j * slots * SLICES, p->tex_spot_iss, GL_TEXTURE_3D,
                               0, 0, 0, index * slots * SLICES, TYN_SPOT_ISS_N_CHI, TYN_SPOT_ISS_N_MU, slots * SLICES);
            *k = *o;
            return;
        }
        tyn_spot_iss_table *t = tyn__xmalloc(sizeof *t);
        int slot = 0;
        for (int bin = 0; bin < TYN_SPOT_ISS_BINS; bin++) {
            if (!(bins & (1u << bin))) continue;
            tyn_spot_iss_basis *b = &p->spot_basis[bin];
            spot_job job = {.tab = &f->gamma, .basis = b, .table = t, .ci = ci, .co = co};
            if (!b->w || p->spot_basis_serial[bin] != f->phase_serial) {
                tyn_spot_iss_basis_release(b);
                tyn_spot_iss_basis_init(b, (float)(1 << bin));
                tyn__gl_parallel_items(basis_part, &job, TYN_SPOT_ISS_N_B);
                p->spot_basis_serial[bin] = f->phase_serial;
            }
            tyn__gl_parallel_items(table_part, &job, TYN_SPOT_ISS_N_CHI);
            glTextureSubImage3D(p->tex_spot_iss, 0, 0, 0, (index * slots + slot) * SLICES, TYN_SPOT_ISS_N_CHI,
                                TYN_SPOT_ISS_N_MU, SLICES, GL_RGBA, GL_FLOAT, t->data);
            slot++;
        }
        free(t);
        *k = (struct tyn__gl_spot_key){ci, co, f->phase_serial, true};
    }
}

static int spot_variant(const tyn__gl_frame *f, int k)
{
    if (k & (TYN__V_MEDIUM | TYN__V_SURFACE)) k |= TYN__V_SPOT;
    bool between = false; /* a Phong exponent between the spot ISS bins: two of them mixed */
    if ((k & TYN__V_SPOT) && (k & TYN__V_ISS) && (k & TYN__V_SURFACE)) spot_bins_needed(f, &between);
    return between ? k | TYN__V_LOBE_MIX : k;
}

/* the variants that read the ISS factors (and have uSpotLayer, uSpotBins) */
static bool reads_factors(int key) { return (key & TYN__V_SPOT) && (key & TYN__V_ISS) && (key & TYN__V_SURFACE); }

static void spot_tables(tyn__gl_light_pass *p, const tyn__gl_frame *f, int key, int index, const tyn_light *l)
{
    if (reads_factors(key)) spot_iss_layer(p, f, index, l);
    tyn__gl_light_iss_grid(p, f, key, index, l);
}

static void spot_bind(const tyn__gl_light_pass *p, const tyn__gl_program *g, int key, int index, const tyn_light *l)
{
    if (key & TYN__V_SPOT) {
        tyn__gl_set_3fv(g, TYN__U_SPOT_DIR, l->direction);
        float cone[2];
        tyn__gl_spot_cosines(l, cone);
        tyn__gl_set_2f(g, TYN__U_SPOT_COS, cone[0], cone[1]);
    }
    if (reads_factors(key)) {
        glBindTextureUnit(TYN__UNIT_SPOT_ISS, p->tex_spot_iss);
        tyn__gl_set_1i(g, TYN__U_SPOT_LAYER, index);
        tyn__gl_set_1ui(g, TYN__U_SPOT_BINS, p->spot_bins);
    }
    tyn__gl_light_iss_grid_bind(p, key, index);
}

/* the position, the unit direction and the cone's cosines (inner in .w of the position,
 * outer in .w of the direction) */
static void spot_baseline(const tyn_light *l, const tyn__gl_baseline_inputs *in, float *o)
{
    (void)in;
    memcpy(o, l->position, 3 * sizeof(float));
    memcpy(o + 4, l->intensity, 3 * sizeof(float));
    memcpy(o + 8, l->direction, 3 * sizeof(float));
    float cone[2];
    tyn__gl_spot_cosines(l, cone);
    o[3] = cone[1];
    o[11] = cone[0];
}

const tyn__gl_light_type tyn__gl_light_spot = {.name = "spot", .directed = true, .variant = spot_variant,
                                               .tables = spot_tables, .bind = spot_bind, .baseline = spot_baseline};
