/* Claim: L_dss from the Gamma tables (the float32 path the shaders take) is within 0.5%
 * of direct double quadrature of model.md's first line, for every phase function, over
 * >= 100,000 seeded random rays that cover the light before, beside and behind the eye,
 * rays that hit nothing, lambda from 1e-4 to 100 and each numerical trap of model.md.
 * Where the exact value is below 1e-6 of the set's largest, the absolute error must be
 * below 1e-8 of that largest instead. Partial segments [x0, x1] of a ray (what shadows
 * produce) are measured relative to the same ray's unshadowed value. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model/internal.h"

#define TOL_REL 0.005
#define SMALL_FRACTION 1e-6
#define TOL_ABS_FRACTION 1e-8

enum { C_BEFORE, C_BESIDE, C_BEHIND, C_NOTHING, C_ON_LINE, C_GRAZING, C_THICK, C_SHORT, C_COUNT };
static const char *const cat_names[C_COUNT] = {"light before the eye", "light beside the eye", "light behind the eye",
                                               "ray hits nothing", "h -> 0 (light near the line)",
                                               "gamma -> +-pi/2", "large lambda", "short segment"};

typedef struct sample {
    int cat, chan;
    double ref, got;        /* full ray */
    double pref, pgot;      /* partial segment, measured against ref */
    double lam, t, h, k, x1, a, b;
} sample;

typedef struct stats { double max_rel, p99, max_abs_small; int n, fails; } stats;

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void random_unit(tyn_rng *r, float v[3])
{
    double z = tyn_rng_range(r, -1, 1), p = tyn_rng_range(r, 0, 2 * TYN__PI), s = sqrt(1 - z * z);
    v[0] = (float)(s * cos(p));
    v[1] = (float)(s * sin(p));
    v[2] = (float)z;
    double n = sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2]);
    for (int i = 0; i < 3; i++) v[i] = (float)(v[i] / n);
}

/* Draws a ray of category `cat`; fills the geometry in float and the exact t, h. */
static void draw(tyn_rng *r, int cat, tyn_dss_ray *ray, float light[3], float *k, double *t_out, double *h_out)
{
    double lam = tyn_rng_log(r, 1e-4, 100.0);
    double h = tyn_rng_log(r, 1e-3, 10.0), t, x1;
    switch (cat) {
    case C_BEFORE: t = h * tyn_rng_log(r, 1.0, 1e3); x1 = tyn_rng_uniform(r) < 0.5 ? INFINITY : t * tyn_rng_range(r, 0.05, 4.0); break;
    case C_BESIDE: t = h * tyn_rng_range(r, -1.0, 1.0); x1 = tyn_rng_uniform(r) < 0.3 ? INFINITY : h * tyn_rng_log(r, 0.01, 100.0); break;
    case C_BEHIND: t = -h * tyn_rng_log(r, 1.0, 1e4); x1 = tyn_rng_uniform(r) < 0.5 ? INFINITY : -t * tyn_rng_log(r, 0.01, 10.0);
        lam = fmin(lam, 200.0 * h / -t * tyn_rng_log(r, 0.01, 1.0) * 100.0); /* k |t| up to ~200 */
        break;
    case C_NOTHING: t = h * tyn_rng_range(r, -100.0, 100.0); x1 = INFINITY; break;
    case C_ON_LINE: t = tyn_rng_range(r, -10.0, 10.0); h = fabs(t) * tyn_rng_log(r, 1e-6, 1e-3);
        x1 = tyn_rng_uniform(r) < 0.3 ? INFINITY : fabs(t) * tyn_rng_log(r, 0.01, 3.0); break;
    case C_GRAZING: t = h * (tyn_rng_uniform(r) < 0.5 ? -1 : 1) * tyn_rng_log(r, 1e2, 1e4);
        x1 = tyn_rng_uniform(r) < 0.3 ? INFINITY : fabs(t) * tyn_rng_range(r, 0.5, 3.0);
        lam = tyn_rng_log(r, 1e-4, 1e-1); break;
    case C_THICK: lam = tyn_rng_log(r, 10.0, 100.0); t = h * tyn_rng_range(r, -3.0, 10.0);
        x1 = tyn_rng_uniform(r) < 0.3 ? INFINITY : h * tyn_rng_log(r, 0.01, 20.0); break;
    default: /* C_SHORT: the eye close to a surface */
        t = h * tyn_rng_range(r, -20.0, 20.0); x1 = h * tyn_rng_log(r, 1e-4, 1e-1); break;
    }
    *k = (float)(lam / h);
    if (cat == C_ON_LINE) {
        /* exactly representable geometry, so that the float inputs describe the same light */
        float o[3] = {0, 0, 0}, u[3] = {1, 0, 0};
        memcpy(ray->origin, o, sizeof o);
        memcpy(ray->dir, u, sizeof u);
        light[0] = (float)t;
        light[1] = (float)h;
        light[2] = 0.0f;
    } else {
        float u[3], n[3];
        random_unit(r, u);
        do {
            random_unit(r, n);
        } while (fabs((double)n[0] * u[0] + (double)n[1] * u[1] + (double)n[2] * u[2]) > 0.9);
        double d = (double)n[0] * u[0] + (double)n[1] * u[1] + (double)n[2] * u[2], nn = 0;
        double np[3];
        for (int i = 0; i < 3; i++) { np[i] = n[i] - d * u[i]; nn += np[i] * np[i]; }
        for (int i = 0; i < 3; i++) {
            ray->origin[i] = (float)tyn_rng_range(r, -10.0, 10.0);
            ray->dir[i] = u[i];
            light[i] = (float)(ray->origin[i] + t * u[i] + h * np[i] / sqrt(nn));
        }
    }
    ray->x0 = 0.0f;
    ray->x1 = (float)x1;
    /* the exact geometry of the float inputs */
    double a[3], ud[3], un = 0, tt = 0, c[3];
    for (int i = 0; i < 3; i++) { a[i] = (double)light[i] - ray->origin[i]; ud[i] = ray->dir[i]; un += ud[i] * ud[i]; }
    un = sqrt(un);
    for (int i = 0; i < 3; i++) { ud[i] /= un; tt += a[i] * ud[i]; }
    c[0] = a[1] * ud[2] - a[2] * ud[1];
    c[1] = a[2] * ud[0] - a[0] * ud[2];
    c[2] = a[0] * ud[1] - a[1] * ud[0];
    *t_out = tt;
    *h_out = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
}

static void run_phase(const tyn_test_phase *tp, int nrays)
{
    tyn_phase ph;
    tyn_gamma_table tab;
    tyn_error err;
    assert_true(tyn_phase_init(&tp->desc, &ph, &err));
    assert_true(tyn_gamma_build(&ph, &tab, &err));
    sample *s = tyn__xcalloc((size_t)nrays, sizeof *s);
    tyn_rng rng = {0x5eed0000u + (uint64_t)(tp - tyn_test_phases)};
    const float four_pi = (float)(4.0 * TYN__PI);
    double max_ref = 0.0;
    for (int i = 0; i < nrays; i++) {
        int cat = i % C_COUNT;
        tyn_dss_ray ray;
        float light[3], k;
        double t, h;
        draw(&rng, cat, &ray, light, &k, &t, &h);
        /* every fourth ray is an RGB medium: the three channels differ */
        int chan = (i / C_COUNT) % 4 == 3 ? (int)(tyn_rng_uniform(&rng) * 3) : 0;
        float ext[3] = {k, k, k}, ones[3] = {1, 1, 1}, inten[3] = {four_pi, four_pi, four_pi}, out[3];
        if (chan) { ext[0] = k * 0.5f; ext[1] = k; ext[2] = k * 2.0f; }
        tyn_dss_segment(&tab, ext, ones, light, inten, &ray, out);
        double kk = ext[chan];
        sample *sm = &s[i];
        sm->cat = cat;
        sm->chan = chan;
        sm->got = out[chan] / ((double)four_pi * (1.0 / (4.0 * TYN__PI)));
        sm->ref = tyn_ref_dss_kernel(&ph, kk, t, h, 0.0, ray.x1, 1e-9).value;
        sm->lam = kk * h; sm->t = t; sm->h = h; sm->k = kk; sm->x1 = ray.x1;
        /* a partial segment, as a shadow leaves it */
        double end = isinf(ray.x1) ? fmax(fabs(t), h) * 20.0 : ray.x1;
        float a = (float)(end * tyn_rng_uniform(&rng)), b = (float)(end * tyn_rng_uniform(&rng));
        if (a > b) { float tmp = a; a = b; b = tmp; }
        if (tyn_rng_uniform(&rng) < 0.2 && isinf(ray.x1)) b = INFINITY;
        tyn_dss_ray pr = ray;
        pr.x0 = a;
        pr.x1 = b;
        tyn_dss_segment(&tab, ext, ones, light, inten, &pr, out);
        sm->a = a; sm->b = b;
        sm->pgot = out[chan] / ((double)four_pi * (1.0 / (4.0 * TYN__PI)));
        sm->pref = b > a ? tyn_ref_dss_kernel(&ph, kk, t, h, a, b, 1e-9).value : 0.0;
        if (sm->ref > max_ref) max_ref = sm->ref;
    }
    stats full = {0}, part = {0};
    double *rel = tyn__xmalloc(sizeof(double) * (size_t)nrays), *prel = tyn__xmalloc(sizeof(double) * (size_t)nrays);
    int nrel = 0, nprel = 0, shown = 0;
    for (int i = 0; i < nrays; i++) {
        const sample *sm = &s[i];
        bool small = sm->ref < SMALL_FRACTION * max_ref;
        double e = fabs(sm->got - sm->ref), pe = fabs(sm->pgot - sm->pref);
        bool bad = false;
        if (small) {
            full.max_abs_small = fmax(full.max_abs_small, e / max_ref);
            part.max_abs_small = fmax(part.max_abs_small, pe / max_ref);
            bad = e > TOL_ABS_FRACTION * max_ref || pe > TOL_ABS_FRACTION * max_ref;
        } else {
            rel[nrel++] = e / sm->ref;
            prel[nprel++] = pe / sm->ref;
            full.max_rel = fmax(full.max_rel, e / sm->ref);
            part.max_rel = fmax(part.max_rel, pe / sm->ref);
            bad = e > TOL_REL * sm->ref || pe > TOL_REL * sm->ref;
        }
        if (!isfinite(sm->got) || !isfinite(sm->pgot)) bad = true;
        if (bad) {
            full.fails++;
            if (shown++ < 10)
                print_message("  FAIL [%s] lambda=%.3g k=%.3g t=%.6g h=%.6g x1=%.6g: ref %.9g got %.9g | "
                              "part [%.6g, %.6g] ref %.9g got %.9g\n",
                              cat_names[sm->cat], sm->lam, sm->k, sm->t, sm->h, sm->x1, sm->ref, sm->got, sm->a, sm->b,
                              sm->pref, sm->pgot);
        }
    }
    qsort(rel, (size_t)nrel, sizeof *rel, cmp_d);
    qsort(prel, (size_t)nprel, sizeof *prel, cmp_d);
    full.p99 = nrel ? rel[(size_t)(0.99 * (nrel - 1))] : 0;
    part.p99 = nprel ? prel[(size_t)(0.99 * (nprel - 1))] : 0;
    print_message("%-34s %d rays: full max %.3e p99 %.3e | partial max %.3e p99 %.3e | small: abs/max %.2e | "
                  "build %.1f ms\n",
                  tp->name, nrays, full.max_rel, full.p99, part.max_rel, part.p99,
                  fmax(full.max_abs_small, part.max_abs_small), tab.build_seconds * 1e3);
    free(rel);
    free(prel);
    free(s);
    tyn_gamma_release(&tab);
    tyn_phase_release(&ph);
    if (full.fails) fail_msg("%s: %d of %d rays outside 0.5%% (or 1e-8 of the largest)", tp->name, full.fails, nrays);
}

static void dss_from_tables_within_half_percent_of_quadrature(void **state)
{
    const tyn_test_phase *tp = *state;
    run_phase(tp, tyn_test_env_int("TYN_TEST_RAYS", 100000));
}

static void dss_is_linear_in_intensity_and_scattering(void **state)
{
    tyn_phase ph;
    tyn_gamma_table tab;
    assert_true(tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.4}, &ph, NULL));
    assert_true(tyn_gamma_build(&ph, &tab, NULL));
    tyn_dss_ray ray = {{0, 0, 0}, {0, 0, -1}, 0.0f, 8.0f};
    float light[3] = {1, 1, -4}, ext[3] = {0.1f, 0.1f, 0.1f};
    float s1[3] = {0.05f, 0.05f, 0.05f}, i1[3] = {10, 10, 10}, o1[3];
    float s2[3] = {0.05f, 0.1f, 0.02f}, i2[3] = {10, 5, 30}, o2[3];
    tyn_dss_segment(&tab, ext, s1, light, i1, &ray, o1);
    tyn_dss_segment(&tab, ext, s2, light, i2, &ray, o2);
    assert_true(o1[0] > 0.0f);
    assert_true(fabsf(o2[0] - o1[0]) <= 1e-6f * o1[0]);
    assert_true(fabsf(o2[1] - o1[1]) <= 1e-6f * o1[1]);
    assert_true(fabsf(o2[2] - 1.2f * o1[2]) <= 1e-6f * o1[2]);
    tyn_gamma_release(&tab);
}

static void gamma_table_fits_the_memory_budget_and_stays_finite(void **state)
{
    tyn_phase ph;
    tyn_gamma_table tab;
    assert_true(tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.99}, &ph, NULL));
    assert_true(tyn_gamma_build(&ph, &tab, NULL));
    assert_true(tyn_gamma_bytes(&tab) <= 600u * 1024u);
    for (size_t i = 0; i < 2 * (size_t)tab.n_lambda * tab.n_angle; i++) assert_true(isfinite(tab.data[i]));
    tyn_gamma_release(&tab);
}

int main(void)
{
    struct CMUnitTest tests[32];
    int n = 0;
    for (int i = 0; i < tyn_test_phase_count; i++) {
        tests[n] = (struct CMUnitTest)cmocka_unit_test_prestate(dss_from_tables_within_half_percent_of_quadrature,
                                                                (void *)&tyn_test_phases[i]);
        tests[n].name = tyn_test_phases[i].name;
        n++;
    }
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(dss_is_linear_in_intensity_and_scattering);
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(gamma_table_fits_the_memory_budget_and_stays_finite);
    return _cmocka_run_group_tests("dss", tests, (size_t)n, NULL, NULL);
}
