/* Claim: a light's reach (tyn_reach_*, docs/light-reach.md) bounds what it drops. The
 * in-scattering of a view ray's parts outside the sphere, integrated independently
 * (tyn_ref_dss_kernel) on 3000 rays past, through and from inside spheres, for six phase
 * functions and three extinctions, is at most the bound's ray term; the surfaces' ISS
 * (tyn_ref_surface's G_d) at most its ISS term; and tyn_reach_radius is the smallest
 * radius whose bound meets the threshold, shrinking as the light recedes from the eye. */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>

#include "tyndall/model.h"

static const tyn_phase_desc phases[] = {
    {.type = TYN_PHASE_ISOTROPIC},
    {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.5},
    {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.9},
    {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = -0.7},
    {.type = TYN_PHASE_RAYLEIGH},
    {.type = TYN_PHASE_MIE_MURKY},
};

static void a_view_ray_outside_the_reach_holds_at_most_the_bound(void **state)
{
    (void)state;
    tyn_rng g = {12345};
    static const double ks[] = {0.0, 0.06, 0.8};
    double worst = 0; /* the largest ratio of what a ray dropped to its bound */
    for (size_t pi = 0; pi < sizeof phases / sizeof *phases; pi++) {
        tyn_phase ph;
        assert_true(tyn_phase_init(&phases[pi], &ph, NULL));
        tyn_reach_phase rp = tyn_reach_phase_of(&ph);
        assert_true(rp.ray > 0 && rp.total > 0 && isfinite(rp.ray));
        for (size_t ki = 0; ki < sizeof ks / sizeof *ks; ki++) {
            double k = ks[ki];
            /* the bound's ray term per unit sigma_s I: e^{-k max(R, D)} C / R */
            tyn_medium m = {.extinction = {k, k, k}, .albedo = {0.5, 0.5, 0.5}};
            const float I[3] = {2, 2, 2};
            const float L[3] = {0, 0, 0};
            tyn_reach r = tyn_reach_of(&rp, &m, false, 0.0, L, I);
            assert_true(r.k[0] == k && fabs(r.ray[0] - 0.5 * k * 2 * rp.ray) <= 1e-12 * r.ray[0] && r.surface[0] == 0 &&
                        r.iss[0] == 0 && isinf(r.ray_within));
            for (int i = 0; i < 170; i++) {
                double R = tyn_rng_log(&g, 0.1, 50), D = tyn_rng_log(&g, 0.02, 200);
                /* the ray at angle gam from the direction to the light; some through it */
                double gam = i % 10 == 0 ? 0.0 : tyn_rng_range(&g, 0, M_PI);
                if (i % 7 == 0) gam = asin(fmin(1.0, R / D) * tyn_rng_range(&g, 0.95, 1.0));
                double t = D * cos(gam), h = D * sin(gam), drop = 0;
                if (h >= R) {
                    drop = tyn_ref_dss_kernel(&ph, k, t, h, 0, INFINITY, 1e-7).value;
                } else {
                    double half = sqrt(R * R - h * h), xin = t - half, xout = t + half;
                    if (h == 0) xin = t - R, xout = t + R;
                    if (xin > 0) drop += tyn_ref_dss_kernel(&ph, k, t, h, 0, xin, 1e-7).value;
                    drop += tyn_ref_dss_kernel(&ph, k, t, h, fmax(xout, 0), INFINITY, 1e-7).value;
                }
                drop *= 1.0 / (4 * M_PI); /* sigma_s I p, p~ = 4 pi p */
                double bound = exp(-k * fmax(R, D)) * rp.ray / R;
                if (!(drop <= bound))
                    fail_msg("%s k %g R %g D %g gamma %g: dropped %.6g over the bound %.6g",
                             tyn_phase_type_name(ph.type), k, R, D, gam, drop, bound);
                if (drop / bound > worst) worst = drop / bound;
            }
        }
        tyn_phase_release(&ph);
    }
    print_message("the worst ray holds %.3f of its bound\n", worst);
    /* and not vacuous: some ray comes within a factor 4 of its bound */
    if (!(worst > 0.25)) fail_msg("the bound is loose: the worst ray holds %.3g of it", worst);
}

static void a_surfaces_iss_beyond_the_reach_is_at_most_the_bound(void **state)
{
    (void)state;
    for (size_t pi = 0; pi < sizeof phases / sizeof *phases; pi++) {
        tyn_phase ph;
        assert_true(tyn_phase_init(&phases[pi], &ph, NULL));
        tyn_reach_phase rp = tyn_reach_phase_of(&ph);
        /* a Lambert surface at l from the light: sigma_s I rho_d G_d(k l, phi) / (4 pi^2 l)
         * (light.frag's positional_iss); the bound's ISS term f 2 pi^2 sigma_s I P e^{-k l} / l
         * with f = rho_d / pi */
        static const double mus[] = {0.01, 0.3, 2.0, 8.0}, phis[] = {0.0, 1.0, 2.0, 3.0};
        for (int a = 0; a < 4; a++)
            for (int b = 0; b < 4; b++) {
                double gd = tyn_ref_surface(&ph, 0.0, mus[a], phis[b], 1e-6).value;
                double iss = gd / (4 * M_PI * M_PI), bound = 2 * M_PI * rp.total * exp(-mus[a]);
                if (!(iss <= bound))
                    fail_msg("%s mu %g phi %g: ISS %.6g over the bound %.6g", tyn_phase_type_name(ph.type), mus[a],
                             phis[b], iss, bound);
            }
        tyn_phase_release(&ph);
    }
}

static void the_radius_is_the_smallest_that_meets_the_threshold(void **state)
{
    (void)state;
    tyn_phase ph;
    tyn_phase_desc d = {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.5};
    assert_true(tyn_phase_init(&d, &ph, NULL));
    tyn_reach_phase rp = tyn_reach_phase_of(&ph);
    tyn_medium m = {.extinction = {0.06, 0.05, 0.04}, .albedo = {0.9, 0.9, 0.9}};
    const float I[3] = {18, 14, 9}, L[3] = {0, 4, 0};
    tyn_reach r = tyn_reach_of(&rp, &m, true, 1.0 / M_PI, L, I);
    double last = INFINITY;
    for (double D = 1; D <= 400; D *= 2) {
        double R = tyn_reach_radius(&r, D, 1e-5);
        assert_true(isfinite(R) && R > 0);
        assert_true(tyn_reach_bound(&r, R, D) <= 1e-5);
        assert_true(tyn_reach_bound(&r, R * (1 - 1e-6), D) > 1e-5);
        assert_true(R <= last); /* a light farther from the eye reaches less far */
        last = R;
    }
    /* the channel that reaches farthest decides */
    tyn_reach one = r;
    for (int c = 1; c < 3; c++) one.ray[c] = one.iss[c] = one.surface[c] = 0;
    assert_true(tyn_reach_radius(&one, 10, 1e-5) <= tyn_reach_radius(&r, 10, 1e-5));
    /* a medium that ends attenuates nothing outside it: k counts as 0, so it reaches farther */
    tyn_medium mb = m;
    mb.bounded = true;
    for (int i = 0; i < 3; i++) {
        mb.bounds_min[i] = -50;
        mb.bounds_max[i] = 50;
    }
    tyn_reach rb = tyn_reach_of(&rp, &mb, true, 1.0 / M_PI, L, I);
    assert_true(rb.k[0] == 0 && tyn_reach_radius(&rb, 10, 1e-5) > tyn_reach_radius(&r, 10, 1e-5));
    /* ... but a sphere that holds its box leaves no view ray anything to drop: without ISS
     * the reach is at most the larger of the box's farthest corner and the surfaces' own */
    mb.bounds_min[1] = 0;
    mb.bounds_max[1] = 6;
    for (int i = 0; i < 3; i += 2) {
        mb.bounds_min[i] = -5;
        mb.bounds_max[i] = 5;
    }
    tyn_reach small = tyn_reach_of(&rp, &mb, false, 1.0 / M_PI, L, I);
    double corner = sqrt(5 * 5 + 4 * 4 + 5 * 5), surfaces = sqrt(small.surface[0] / 1e-5);
    assert_true(fabs(small.ray_within - corner) < 1e-9);
    double Rs = tyn_reach_radius(&small, 10, 1e-5);
    assert_true(Rs <= fmax(corner, surfaces) * (1 + 1e-6));
    assert_true(tyn_reach_bound(&small, corner * 1.0001, 10) <= small.surface[0] / (corner * corner));
    /* no threshold, or one no radius meets: no reach */
    assert_true(isinf(tyn_reach_radius(&r, 10, 0)));
    assert_true(isinf(tyn_reach_radius(&r, 10, NAN)));
    assert_true(isinf(tyn_reach_radius(&rb, 10, 1e-30)));
    tyn_phase_release(&ph);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_view_ray_outside_the_reach_holds_at_most_the_bound),
        cmocka_unit_test(a_surfaces_iss_beyond_the_reach_is_at_most_the_bound),
        cmocka_unit_test(the_radius_is_the_smallest_that_meets_the_threshold),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
