/* Claim: the Lambertian and Phong surface tables (float32 lookups, as the shaders do
 * them) are within 1% of the hemisphere (lobe) integral of the in-scattered radiance
 * computed from the definitions, wherever the value is >= 1e-4 of the largest value
 * of the set; exponents between the tabulated ones included. The same for a Phong lookup
 * in one exponent's combined layer (tyn_surface_phong_layer, what the GL light pass
 * reads in its combined form), which also equals the four-layer lookup to 1e-5 of the
 * set's largest value, and for the bilinear lookup in the resampled layer
 * (tyn_surface_resample), which is what the GL light pass reads. */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>

#include "model/internal.h"

#define TOL_REL 0.01
#define SMALL_FRACTION 1e-4

static void surface_tables_within_one_percent_of_the_hemisphere_integral(void **state)
{
    const tyn_test_phase *tp = *state;
    tyn_phase ph;
    tyn_gamma_table gt;
    tyn_surface_tables st;
    assert_true(tyn_phase_init(&tp->desc, &ph, NULL));
    assert_true(tyn_gamma_build(&ph, &gt, NULL));
    assert_true(tyn_surface_build(&gt, &st, NULL));
    /* Lambert (exponent 0), tabulated exponents and exponents between them */
    static const double exps[] = {0, 1, 1.7, 2, 3, 8, 12, 32, 50, 100, 256};
    const int nexp = (int)(sizeof exps / sizeof exps[0]);
    int npts = tyn_test_env_int("TYN_TEST_SURFACE_POINTS", 24);
    tyn_rng rng = {0xfacade00u + (uint64_t)(tp - tyn_test_phases)};
    for (int e = 0; e < nexp; e++) {
        double ref[64], got[64], one[64], fine[64], mu[64], phi[64], largest = 0.0;
        float *layer = malloc(sizeof(float) * (size_t)st.n_mu * (size_t)st.n_phi);
        float *fl = malloc(sizeof(float) * (size_t)TYN_SURF_FINE_ROWS(&st) * (size_t)TYN_SURF_FINE_COLS(&st));
        if (exps[e] > 0.0) tyn_surface_phong_layer(&st, (float)exps[e], layer);
        tyn_surface_resample(&st, exps[e] > 0.0 ? layer : st.data, fl);
        for (int p = 0; p < npts && p < 64; p++) {
            mu[p] = p == 0 ? 0.0 : tyn_rng_log(&rng, 1e-3, 20.0);
            phi[p] = p == 1 ? 0.0 : tyn_rng_range(&rng, 0.0, TYN__PI);
            tyn_quad_result q = tyn_ref_surface(&ph, exps[e], mu[p], phi[p], 1e-6);
            if (!q.converged) fail_msg("reference did not converge at mu=%g phi=%g", mu[p], phi[p]);
            ref[p] = q.value;
            got[p] = exps[e] <= 0.0 ? tyn_surface_lambert(&st, (float)mu[p], (float)phi[p])
                                    : tyn_surface_phong(&st, (float)exps[e], (float)mu[p], (float)phi[p]);
            one[p] = exps[e] <= 0.0 ? got[p] : tyn_surface_phong_at(&st, layer, (float)mu[p], (float)phi[p]);
            fine[p] = tyn_surface_resampled_at(&st, fl, (float)mu[p], (float)phi[p]);
            largest = fmax(largest, ref[p]);
        }
        free(layer);
        free(fl);
        double worst = 0.0, worst_fine = 0.0;
        int fails = 0;
        for (int p = 0; p < npts && p < 64; p++) {
            if (!(fabs(one[p] - got[p]) <= 1e-5 * largest)) {
                fails++;
                print_message("  FAIL %s r=%g mu=%g phi=%g: four layers %.8g, combined layer %.8g\n", tp->name,
                              exps[e], mu[p], phi[p], got[p], one[p]);
            }
            if (ref[p] < SMALL_FRACTION * largest) continue;
            double rel = fmax(fabs(got[p] - ref[p]), fabs(one[p] - ref[p])) / ref[p];
            double rel_fine = fabs(fine[p] - ref[p]) / ref[p];
            worst = fmax(worst, rel);
            worst_fine = fmax(worst_fine, rel_fine);
            if (rel_fine > TOL_REL || !isfinite(fine[p])) {
                fails++;
                print_message("  FAIL %s r=%g mu=%g phi=%g: ref %.8g resampled %.8g (%.3f%%)\n", tp->name, exps[e],
                              mu[p], phi[p], ref[p], fine[p], 100.0 * rel_fine);
            }
            if (rel > TOL_REL || !isfinite(got[p]) || !isfinite(one[p])) {
                fails++;
                print_message("  FAIL %s r=%g mu=%g phi=%g: ref %.8g table %.8g (%.3f%%)\n", tp->name, exps[e], mu[p],
                              phi[p], ref[p], got[p], 100.0 * rel);
            }
        }
        print_message("%-34s %-8s r=%-5g max rel error %.3e, resampled %.3e, over %d points\n", tp->name,
                      exps[e] <= 0 ? "lambert" : "phong", exps[e], worst, worst_fine, npts);
        if (fails) fail_msg("%s: %d surface table values outside 1%%", tp->name, fails);
    }
    tyn_surface_release(&st);
    tyn_gamma_release(&gt);
    tyn_phase_release(&ph);
}

static void surface_lookups_are_finite_and_zero_in_opaque_media(void **state)
{
    tyn_phase ph;
    tyn_gamma_table gt;
    tyn_surface_tables st;
    assert_true(tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_ISOTROPIC}, &ph, NULL));
    assert_true(tyn_gamma_build(&ph, &gt, NULL));
    assert_true(tyn_surface_build(&gt, &st, NULL));
    assert_true(tyn_surface_bytes(&st) + tyn_gamma_bytes(&gt) <= 1024u * 1024u); /* all tables within 1 MiB */
    float mus[] = {0.0f, 1e-30f, 1.0f, 99.9f, 100.0f, 1e6f, INFINITY, NAN, -1.0f};
    float phis[] = {0.0f, 1.0f, 3.2f, -1.0f, 100.0f, NAN};
    for (int i = 0; i < 9; i++)
        for (int j = 0; j < 6; j++) {
            float a = tyn_surface_lambert(&st, mus[i], phis[j]), b = tyn_surface_phong(&st, 16.0f, mus[i], phis[j]);
            float c = tyn_surface_phong(&st, NAN, mus[i], phis[j]);
            assert_true(isfinite(a) && a >= 0.0f);
            assert_true(isfinite(b) && b >= 0.0f);
            assert_true(isfinite(c) && c >= 0.0f);
        }
    assert_true(tyn_surface_lambert(&st, 1e6f, 0.5f) == 0.0f);
    tyn_surface_release(&st);
    tyn_gamma_release(&gt);
}

int main(void)
{
    struct CMUnitTest tests[32];
    int n = 0;
    for (int i = 0; i < tyn_test_phase_count; i++) {
        tests[n] = (struct CMUnitTest)cmocka_unit_test_prestate(surface_tables_within_one_percent_of_the_hemisphere_integral,
                                                                (void *)&tyn_test_phases[i]);
        tests[n].name = tyn_test_phases[i].name;
        n++;
    }
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(surface_lookups_are_finite_and_zero_in_opaque_media);
    return _cmocka_run_group_tests("surface", tests, (size_t)n, NULL, NULL);
}
