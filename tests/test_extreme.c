/* Claim: no entry point of the model returns NaN or Inf for any finite input: h = 0,
 * d = 0, k_t = 0, k_t = 1e6 and beyond, the light on the eye, huge and tiny lengths.
 * A randomized test of extreme values against every entry point. (The double
 * references are the exception by design: they return +INFINITY exactly where the
 * integral diverges, a light on a lit part of the ray with h = 0; checked below.) */
#include "testutil.h"

#include <float.h>
#include <math.h>

#include "model/internal.h"

static const double specials[] = {0.0, 1e-300, 1e-45, 1e-38, 1e-30, 1e-12, 1e-6, 1e-3, 0.5, 1.0, 2.0, 1e3, 1e6,
                                  1e12, 1e30, 3.0e38, 1e300};

/* an extreme double: a special value or a log-uniform magnitude, random sign */
static double extreme(tyn_rng *r, double maxmag)
{
    double v;
    if (tyn_rng_uniform(r) < 0.5) {
        do {
            v = specials[(int)(tyn_rng_uniform(r) * (sizeof specials / sizeof specials[0]))];
        } while (v > maxmag);
    } else {
        v = exp(tyn_rng_range(r, log(1e-300), log(maxmag)));
    }
    return tyn_rng_uniform(r) < 0.5 ? -v : v;
}

static float extreme_f(tyn_rng *r)
{
    double v = extreme(r, (double)FLT_MAX);
    return (float)fmax(fmin(v, (double)FLT_MAX), -(double)FLT_MAX);
}
static float extreme_nonneg_f(tyn_rng *r) { return fabsf(extreme_f(r)); }

#define EXPECT_FINITE(name, expr, fmt, ...)                                                                      \
    do {                                                                                                         \
        double v_ = (double)(expr);                                                                              \
        if (!isfinite(v_)) fail_msg("%s = %g for " fmt, name, v_, __VA_ARGS__);                                  \
    } while (0)

static void no_nan_or_inf_from_any_entry_point(void **state)
{
    int n = tyn_test_env_int("TYN_TEST_EXTREME", 200000);
    tyn_rng r = {0xe47e3e11u};
    tyn_phase ph[3];
    tyn_gamma_table gt;
    tyn_surface_tables st;
    assert_true(tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.95}, &ph[0], NULL));
    assert_true(tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_SCHLICK, .k = -0.9}, &ph[1], NULL));
    assert_true(tyn_phase_init(&tyn_test_phases[tyn_test_phase_count - 1].desc, &ph[2], NULL));
    assert_true(tyn_gamma_build(&ph[0], &gt, NULL));
    assert_true(tyn_surface_build(&gt, &st, NULL));
    for (int i = 0; i < n; i++) {
        double a = extreme(&r, DBL_MAX), b = extreme(&r, DBL_MAX);
        const tyn_phase *p = &ph[i % 3];
        EXPECT_FINITE("tyn_phase_eval", tyn_phase_eval(p, a), "theta=%g", a);
        EXPECT_FINITE("tyn_phase_eval_cos", tyn_phase_eval_cos(p, a), "cos=%g", a);
        EXPECT_FINITE("tyn_transmittance", tyn_transmittance(fabs(a), fabs(b)), "k=%g d=%g", fabs(a), fabs(b));
        EXPECT_FINITE("tyn_ambient_fog", tyn_ambient_fog(1.0, fabs(a), fabs(b)), "k=%g d=%g", fabs(a), fabs(b));

        float k = extreme_nonneg_f(&r), t = extreme_f(&r), h = extreme_f(&r);
        float x0 = extreme_nonneg_f(&r), x1 = tyn_rng_uniform(&r) < 0.2 ? INFINITY : extreme_nonneg_f(&r);
        if (i % 7 == 0) { t = 0.0f; h = 0.0f; x0 = 0.0f; }      /* the light on the eye */
        if (i % 7 == 1) { h = 0.0f; }                           /* the light on the ray's line */
        if (i % 7 == 2) { x1 = x0; }                            /* d = 0 */
        if (i % 7 == 3) { k = 0.0f; }
        if (i % 7 == 4) { k = 1e6f; }
        if (x1 < x0) { float tmp = x0; x0 = x1; x1 = tmp; }
        EXPECT_FINITE("tyn_dss_kernel", tyn_dss_kernel(&gt, k, t, h, x0, x1), "k=%g t=%g h=%g x0=%g x1=%g", k, t, h, x0, x1);
        EXPECT_FINITE("tyn_dss_kernel_scaled", tyn_dss_kernel_scaled(&gt, k, t, h, x0, x1), "k=%g t=%g h=%g x0=%g x1=%g", k, t, h, x0, x1);
        EXPECT_FINITE("tyn_gamma_head", tyn_gamma_head(&gt, k, fabsf(h)), "lambda=%g delta=%g", k, fabsf(h));
        EXPECT_FINITE("tyn_gamma_tail", tyn_gamma_tail(&gt, k, fabsf(h)), "lambda=%g eps=%g", k, fabsf(h));
        EXPECT_FINITE("tyn_phase_table_eval", tyn_phase_table_eval(&gt, t), "theta=%g", t);
        EXPECT_FINITE("tyn_surface_lambert", tyn_surface_lambert(&st, k, t), "mu=%g phi=%g", k, t);
        EXPECT_FINITE("tyn_surface_phong", tyn_surface_phong(&st, h, k, t), "r=%g mu=%g phi=%g", h, k, t);

        tyn_dss_ray ray = {{extreme_f(&r), extreme_f(&r), extreme_f(&r)}, {0, 0, 0}, x0, x1};
        float dir[3] = {(float)tyn_rng_range(&r, -1, 1), (float)tyn_rng_range(&r, -1, 1), (float)tyn_rng_range(&r, -1, 1)};
        float dn = sqrtf(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
        for (int c = 0; c < 3; c++) ray.dir[c] = dn > 0 ? dir[c] / dn : 0.0f;
        float light[3] = {extreme_f(&r), extreme_f(&r), extreme_f(&r)};
        if (i % 5 == 0) for (int c = 0; c < 3; c++) light[c] = ray.origin[c]; /* light on the eye */
        float ext[3] = {k, extreme_nonneg_f(&r), 0.0f}, scat[3] = {1.0f, extreme_nonneg_f(&r), 0.5f};
        float inten[3] = {extreme_nonneg_f(&r), 1.0f, FLT_MAX}, out[3];
        tyn_dss_segment(&gt, ext, scat, light, inten, &ray, out);
        for (int c = 0; c < 3; c++)
            if (!isfinite(out[c]) || out[c] < 0.0f)
                fail_msg("tyn_dss_segment channel %d = %g (origin %g %g %g, light %g %g %g, k %g)", c, out[c],
                         ray.origin[0], ray.origin[1], ray.origin[2], light[0], light[1], light[2], ext[c]);
    }
    tyn_surface_release(&st);
    tyn_gamma_release(&gt);
    tyn_phase_release(&ph[2]);
}

static void references_are_finite_except_where_the_integral_diverges(void **state)
{
    tyn_phase ph;
    assert_true(tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.5}, &ph, NULL));
    /* light on the line, outside the segment: finite */
    assert_true(isfinite(tyn_ref_dss_kernel(&ph, 0.1, 5.0, 0.0, 0.0, 4.0, 1e-8).value));
    assert_true(isfinite(tyn_ref_dss_kernel(&ph, 0.1, -1.0, 0.0, 0.0, INFINITY, 1e-8).value));
    assert_true(isfinite(tyn_ref_dss_kernel(&ph, 1e6, 1.0, 1e-3, 0.0, INFINITY, 1e-8).value));
    assert_true(isfinite(tyn_ref_dss_kernel(&ph, 0.0, 1.0, 1e-3, 0.0, INFINITY, 1e-8).value));
    /* light on the line, inside the segment: the integral is infinite */
    assert_true(isinf(tyn_ref_dss_kernel(&ph, 0.1, 2.0, 0.0, 0.0, 4.0, 1e-8).value));
    /* an empty segment integrates to 0 */
    assert_true(tyn_ref_dss_kernel(&ph, 0.1, 2.0, 0.5, 3.0, 3.0, 1e-8).value == 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(no_nan_or_inf_from_any_entry_point),
        cmocka_unit_test(references_are_finite_except_where_the_integral_diverges),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
