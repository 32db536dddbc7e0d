/* Step 3 per light, full screen, added into the float target: the pixel's crossings
 * sorted, the lit stretches of its view ray integrated with the robust segment kernel,
 * the surface's direct light masked by the count at the surface, and the indirect
 * single scattering from the surface tables (light.frag).
 *
 * One program per variant: light.frag's paths (medium, volumetric shadows, ISS, shadow
 * volumes present, surface terms, the sorted order) are compile-time constants, because
 * llvmpipe pays for every path behind a uniform branch whether or not it is taken. The
 * variants of the renderer's mode are linked at create; any other on first use. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gl/internal.h"

enum { V_MEDIUM = 1, V_VOLUMETRIC = 2, V_ISS = 4, V_SHADOWS = 8, V_SURFACE = 16, V_SORTED = 32, V_TABLE = 64, V_SPOT = 128, V_BOUNDED = 256, V_OUTSIDE = 512, V_SUN = 1024,
       V_LOBE_MIX = 2048 };
/* light.frag's uInscatter, inscatter_table.comp's uTable, light.frag's uSpotIss, uSunIss, uIssGrid */
enum { UNIT_TABLE = 11, IMAGE_TABLE = 4, UNIT_SPOT_ISS = 12, UNIT_SUN_ISS = 13, UNIT_ISS_GRID = 14 };
static const tyn__gl_pass_state state = {.no_depth_write = true, .blend = TYN__BLEND_ADD};

static unsigned spot_bins_needed(const tyn__gl_frame *f, bool *between);

static int variant_key(const tyn__gl_frame *f, tyn__gl_light_flags flags)
{
    int k = 0;
    if (f->medium) k |= V_MEDIUM | (flags.volumetric ? V_VOLUMETRIC : 0) | (flags.iss ? V_ISS : 0) | (flags.table ? V_TABLE : 0);
    if (flags.shadows && !flags.stencil) k |= V_SHADOWS | (flags.sorted ? V_SORTED : 0);
    if (f->surface_terms) k |= V_SURFACE;
    if (flags.spot && (k & (V_MEDIUM | V_SURFACE))) k |= V_SPOT;
    if (f->medium && f->medium->bounded) k |= V_BOUNDED | (flags.outside ? V_OUTSIDE : 0);
    if (flags.sun && (k & (V_MEDIUM | V_SURFACE))) k = (k & ~(V_TABLE | V_SPOT | V_OUTSIDE)) | V_SUN;
    bool between = false; /* a Phong exponent between the spot ISS bins: two of them mixed */
    if ((k & V_SPOT) && (k & V_ISS) && (k & V_SURFACE)) spot_bins_needed(f, &between);
    if (between) k |= V_LOBE_MIX;
    return k;
}

static const tyn__gl_program *variant(tyn__gl_light_pass *p, int key, tyn_error *err)
{
    tyn__gl_program *v = &p->variant[key];
    if (v->id) return v;
    char defines[460];
    snprintf(defines, sizeof defines,
             "%s#define TYN_LIGHT_MEDIUM %d\n#define TYN_LIGHT_VOLUMETRIC %d\n#define TYN_LIGHT_ISS %d\n"
             "#define TYN_LIGHT_SHADOWS %d\n#define TYN_LIGHT_SURFACE %d\n#define TYN_LIGHT_SORTED %d\n"
             "#define TYN_LIGHT_TABLE %d\n#define TYN_LIGHT_SPOT %d\n#define TYN_LIGHT_BOUNDED %d\n"
             "#define TYN_LIGHT_OUTSIDE %d\n#define TYN_LIGHT_SUN %d\n#define TYN_LIGHT_LOBE_MIX %d\n",
             tyn__gl_slots_define, !!(key & V_MEDIUM), !!(key & V_VOLUMETRIC), !!(key & V_ISS), !!(key & V_SHADOWS), !!(key & V_SURFACE),
             !!(key & V_SORTED), !!(key & V_TABLE), !!(key & V_SPOT), !!(key & V_BOUNDED), !!(key & V_OUTSIDE),
             !!(key & V_SUN), !!(key & V_LOBE_MIX));
    /* a variant with neither the medium nor the surfaces adds nothing and reads no light */
    tyn__uniform uniforms[8];
    int nu = 0;
    if (key & (V_MEDIUM | V_SURFACE)) { uniforms[nu++] = TYN__U_LIGHT_POS; uniforms[nu++] = TYN__U_LIGHT_I; }
    if (key & V_SPOT) { uniforms[nu++] = TYN__U_SPOT_DIR; uniforms[nu++] = TYN__U_SPOT_COS; }
    if ((key & V_SPOT) && (key & V_ISS) && (key & V_SURFACE)) {
        uniforms[nu++] = TYN__U_SPOT_LAYER;
        uniforms[nu++] = TYN__U_SPOT_BINS;
    }
    if ((key & V_SHADOWS) && (key & (V_SURFACE | V_VOLUMETRIC))) uniforms[nu++] = TYN__U_EYE_COUNT;
    if (key & V_SURFACE) uniforms[nu++] = TYN__U_DIRECT;
    const tyn__gl_program_desc d = {"fullscreen.vert", "light.frag",
                                    "light_common.glsl light_spot.glsl light_sun.glsl light_point.glsl", defines, uniforms, nu};
    return tyn__gl_program_link_kept(&d, v, &p->kept, err) ? v : NULL;
}

bool tyn__gl_light_create(tyn__gl_light_pass *p, tyn_render_mode mode, bool iss, bool sorted, bool table,
                          tyn_error *err)
{
    memset(p, 0, sizeof *p);
    if (mode != TYN_MODE_CLASSIC && mode != TYN_MODE_SCATTER && mode != TYN_MODE_FULL) return true;
    int base = V_SURFACE | (mode != TYN_MODE_CLASSIC ? V_MEDIUM | (iss ? V_ISS : 0) | (table ? V_TABLE : 0) : 0) |
               (mode == TYN_MODE_FULL ? V_VOLUMETRIC : 0);
    return variant(p, base, err) && variant(p, base | V_SHADOWS | (sorted ? V_SORTED : 0), err);
}

void tyn__gl_light_destroy(tyn__gl_light_pass *p)
{
    for (int k = 0; k < TYN__LIGHT_VARIANTS; k++) tyn__gl_program_release(&p->variant[k]);
    tyn__gl_program_release(&p->build);
    glDeleteTextures(1, &p->tex_table);
    glDeleteTextures(1, &p->tex_spot_iss);
    glDeleteTextures(1, &p->tex_sun_iss);
    for (int i = 0; i < p->iss_grids; i++) glDeleteTextures(1, &p->iss_grid[i].tex);
    free(p->iss_grid);
    free(p->spot_key);
    for (int k = 0; k < TYN_SPOT_ISS_BINS; k++) tyn_spot_iss_basis_release(&p->spot_basis[k]);
}

/* fn(ctx, first, step) on as many parts as cores online (at most TYN__GRID_THREADS and
 * items), part t doing the items t, t + n, ...: disjoint parts, so that what they fill
 * is the same for any thread count */
static void parallel(void (*fn)(void *ctx, int first, int step), void *ctx, int items)
{
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    int nt = cores < 1 ? 1 : cores > TYN__GRID_THREADS ? TYN__GRID_THREADS : (int)cores;
    if (nt > items) nt = items < 1 ? 1 : items;
    tyn__parallel_for(nt, fn, ctx);
}

/* a correction grid's build, its z-slices shared by threads */
typedef struct grid_job {
    const tyn_medium *m;
    const tyn_gamma_table *tab;
    tyn_iss_grid *g;
    const float *light;
    double w[3];
    bool sun;
} grid_job;

static void grid_part(void *ctx, int first, int step)
{
    const grid_job *j = ctx;
    if (j->sun) tyn_sun_iss_grid_fill(j->m, j->w, j->tab, j->g, first, step);
    else tyn_point_iss_grid_fill(j->m, j->light, j->tab, j->g, first, step);
}

/* light index's ISS correction grid over the medium's box (a sun's: tyn_sun_iss_grid_build;
 * a point or spot light's: tyn_point_iss_grid_build), built again when the light's
 * direction or position, the box, the extinction or the phase function changed */
static void iss_grid(tyn__gl_light_pass *p, const tyn__gl_frame *f, int index, const tyn_light *light)
{
    if (p->iss_grids < f->num_lights) {
        p->iss_grid = tyn__xrealloc(p->iss_grid, sizeof *p->iss_grid * (size_t)f->num_lights);
        memset(p->iss_grid + p->iss_grids, 0, sizeof *p->iss_grid * (size_t)(f->num_lights - p->iss_grids));
        p->iss_grids = f->num_lights;
    }
    struct tyn__gl_iss_grid *k = &p->iss_grid[index];
    const tyn_medium *m = f->medium;
    bool sun = light->type == TYN_LIGHT_DIRECTIONAL;
    const float *key = sun ? light->direction : light->position;
    bool same = k->tex && k->phase_serial == f->phase_serial && k->sun == sun;
    for (int i = 0; i < 3 && same; i++)
        same = k->dir[i] == key[i] && k->ext[i] == m->extinction[i] && k->lo[i] == m->bounds_min[i] &&
               k->hi[i] == m->bounds_max[i];
    if (!same) {
        tyn_iss_grid g = {.data = NULL};
        grid_job job = {.m = m, .tab = &f->gamma, .g = &g, .light = light->position, .sun = sun};
        for (int i = 0; sun && i < 3; i++) job.w[i] = -light->direction[i]; /* unit (the renderer's lights) */
        tyn_iss_grid_alloc(m, sun ? TYN_SUN_GRID_MAX : TYN_POINT_GRID_MAX, &g);
        parallel(grid_part, &job, g.n[2]);
        if (!k->tex || k->n[0] != g.n[0] || k->n[1] != g.n[1] || k->n[2] != g.n[2]) {
            glDeleteTextures(1, &k->tex);
            glCreateTextures(GL_TEXTURE_3D, 1, &k->tex);
            glTextureStorage3D(k->tex, 1, GL_RGBA32F, g.n[0], g.n[1], TYN_ISS_GRID_FACES * g.n[2]);
            tyn__gl_texture_linear(k->tex, false);
        }
        glTextureSubImage3D(k->tex, 0, 0, 0, 0, g.n[0], g.n[1], TYN_ISS_GRID_FACES * g.n[2], GL_RGBA, GL_FLOAT,
                            g.data);
        for (int i = 0; i < 3; i++) {
            k->n[i] = g.n[i];
            k->dir[i] = key[i];
            k->ext[i] = m->extinction[i];
            k->lo[i] = m->bounds_min[i];
            k->hi[i] = m->bounds_max[i];
        }
        k->phase_serial = f->phase_serial;
        k->sun = sun;
        tyn_iss_grid_release(&g);
    }
    glBindTextureUnit(UNIT_ISS_GRID, k->tex);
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
    glBindTextureUnit(UNIT_SUN_ISS, p->tex_sun_iss);
}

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
            glBindTextureUnit(UNIT_SPOT_ISS, p->tex_spot_iss);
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
                parallel(basis_part, &job, TYN_SPOT_ISS_N_B);
                p->spot_basis_serial[bin] = f->phase_serial;
            }
            parallel(table_part, &job, TYN_SPOT_ISS_N_CHI);
            glTextureSubImage3D(p->tex_spot_iss, 0, 0, 0, (index * slots + slot) * SLICES, TYN_SPOT_ISS_N_CHI,
                                TYN_SPOT_ISS_N_MU, SLICES, GL_RGBA, GL_FLOAT, t->data);
            slot++;
        }
        free(t);
        *k = (struct tyn__gl_spot_key){ci, co, f->phase_serial, true};
    }
    glBindTextureUnit(UNIT_SPOT_ISS, p->tex_spot_iss);
}

/* this light's G(gamma, alpha) for the frame (inscatter_table.comp); the program and the
 * texture are made on first use (classic, --dss exact and the baselines never need them) */
static bool build_table(tyn__gl_light_pass *p, const tyn_light *light, tyn_error *err)
{
    if (!p->build.id) {
        static const tyn__uniform build[] = {TYN__U_LIGHT_POS};
        const tyn__gl_program_desc d = {NULL, "inscatter_table.comp", NULL, NULL, build, 1};
        if (!tyn__gl_program_link_kept(&d, &p->build, &p->kept, err)) return false;
        glCreateTextures(GL_TEXTURE_2D, 1, &p->tex_table);
        glTextureStorage2D(p->tex_table, 1, GL_RGBA32F, TYN__TABLE_COLUMNS, TYN__TABLE_ROWS);
        tyn__gl_texture_linear(p->tex_table, false);
    }
    glUseProgram(p->build.id);
    tyn__gl_set_3fv(&p->build, TYN__U_LIGHT_POS, light->position);
    glBindImageTexture(IMAGE_TABLE, p->tex_table, 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA32F);
    glDispatchCompute((TYN__TABLE_ROWS + 15) / 16, 1, 1);
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
    glBindTextureUnit(UNIT_TABLE, p->tex_table);
    return true;
}

bool tyn__gl_light_draw(tyn__gl_light_pass *p, tyn__gl_frame *f, const tyn_light *light, tyn__gl_light_flags flags,
                        tyn_error *err)
{
    int key = variant_key(f, flags);
    const tyn__gl_program *g = variant(p, key, err);
    if (!g) return false;
    if ((key & V_TABLE) && !build_table(p, light, err)) return false;
    static const GLenum color[1] = {GL_COLOR_ATTACHMENT0};
    glDrawBuffers(1, color);
    tyn__gl_pass_state st = state;
    if (flags.stencil && flags.shadows) { /* lit where the count, the eye's included, is 0 */
        st.stencil = TYN__STENCIL_EQUAL;
        st.stencil_ref = (256 - flags.eye_count % 256) % 256;
    }
    tyn__gl_apply(&f->state, &st);
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
    tyn__gl_frame_bind_gbuffer(f);
    glUseProgram(g->id);
    if (key & (V_MEDIUM | V_SURFACE)) { /* a directional light: the direction towards it */
        float l4[4];
        tyn__gl_light4(light, l4);
        tyn__gl_set_3fv(g, TYN__U_LIGHT_POS, l4);
        tyn__gl_set_3fv(g, TYN__U_LIGHT_I, light->intensity);
    }
    if (key & V_SPOT) {
        tyn__gl_set_3fv(g, TYN__U_SPOT_DIR, light->direction);
        float cone[2];
        tyn__gl_spot_cosines(light, cone);
        tyn__gl_set_2f(g, TYN__U_SPOT_COS, cone[0], cone[1]);
    }
    if (g->loc[TYN__U_SPOT_LAYER] >= 0) {
        spot_iss_layer(p, f, flags.index, light);
        tyn__gl_set_1i(g, TYN__U_SPOT_LAYER, flags.index);
        tyn__gl_set_1ui(g, TYN__U_SPOT_BINS, p->spot_bins);
    }
    if ((key & V_ISS) && (key & V_SURFACE) && (key & V_SUN)) sun_iss_table(p, f);
    if ((key & V_ISS) && (key & V_SURFACE) && (key & V_BOUNDED) && !(key & V_OUTSIDE)) iss_grid(p, f, flags.index, light);
    if (g->loc[TYN__U_EYE_COUNT] >= 0) tyn__gl_set_1i(g, TYN__U_EYE_COUNT, flags.eye_count);
    if (g->loc[TYN__U_DIRECT] >= 0) tyn__gl_set_1f(g, TYN__U_DIRECT, f->direct_terms ? 1.0f : 0.0f);
    tyn__gl_frame_fullscreen(f);
    tyn__gl_frame_stamp(f, TYN__STAMP_LIGHT);
    return true;
}
