/* The medium: validation, attenuation and the ambient fog term. */
#include "testutil.h"

#include <math.h>
#include <string.h>

static void expect_refused(tyn_medium m, const char *field)
{
    tyn_error err = {{0}};
    if (tyn_medium_validate(&m, &err)) fail_msg("accepted an invalid medium (expected an error naming %s)", field);
    if (!strstr(err.msg, field)) fail_msg("error '%s' does not name '%s'", err.msg, field);
}

static void invalid_media_are_refused_never_clamped(void **state)
{
    tyn_medium ok = {.extinction = {0.1, 0.1, 0.1}, .albedo = {0.9, 0.9, 0.9}, .ambient = {0.01, 0.01, 0.01}};
    assert_true(tyn_medium_validate(&ok, NULL));
    tyn_medium m = ok;
    m.extinction[1] = -0.1;
    expect_refused(m, "medium.extinction");
    m = ok;
    m.extinction[0] = NAN;
    expect_refused(m, "medium.extinction");
    m = ok;
    m.extinction[2] = INFINITY;
    expect_refused(m, "medium.extinction");
    m = ok;
    m.albedo[0] = 1.01;
    expect_refused(m, "medium.albedo");
    m = ok;
    m.albedo[2] = -0.01;
    expect_refused(m, "medium.albedo");
    m = ok;
    m.ambient[1] = NAN;
    expect_refused(m, "medium.ambient");
    /* bounds: a box with min < max on every axis, finite */
    m = ok;
    m.bounded = true;
    m.bounds_min[0] = m.bounds_min[1] = m.bounds_min[2] = -1;
    m.bounds_max[0] = m.bounds_max[1] = m.bounds_max[2] = 1;
    assert_true(tyn_medium_validate(&m, NULL));
    m.bounds_max[1] = -2;
    expect_refused(m, "medium.bounds");
    m.bounds_max[1] = -1; /* empty: min = max */
    expect_refused(m, "medium.bounds");
    m.bounds_max[1] = INFINITY;
    expect_refused(m, "medium.bounds");
}

static void attenuation_and_ambient_follow_model_md(void **state)
{
    assert_true(fabs(tyn_transmittance(0.5, 2.0) - exp(-1.0)) < 1e-15);
    assert_true(tyn_transmittance(0.5, INFINITY) == 0.0);
    assert_true(tyn_transmittance(0.0, INFINITY) == 1.0);
    /* L_a (1 - e^{-k d}), not the paper's misprinted L_a e^{-k d} */
    assert_true(fabs(tyn_ambient_fog(2.0, 0.5, 2.0) - 2.0 * (1.0 - exp(-1.0))) < 1e-15);
    assert_true(tyn_ambient_fog(2.0, 0.5, INFINITY) == 2.0);
    assert_true(tyn_ambient_fog(2.0, 0.0, INFINITY) == 0.0);
    assert_true(fabs(tyn_ambient_fog(1.0, 1e-12, 1.0) - 1e-12) < 1e-24); /* no cancellation */
}

/* tyn_medium_span: the slab test of the medium's box, its misses and its parallel rays */
static void the_box_span_is_where_a_ray_is_inside(void **state)
{
    (void)state;
    tyn_medium m = {.bounded = true, .bounds_min = {-1, 0, -2}, .bounds_max = {1, 3, 2}};
    double t0, t1;
    tyn_medium_span(&m, (double[3]){-5, 1, 0}, (double[3]){1, 0, 0}, &t0, &t1); /* through it along x */
    assert_float_equal(t0, 4, 1e-12);
    assert_float_equal(t1, 6, 1e-12);
    tyn_medium_span(&m, (double[3]){0, 1, 0}, (double[3]){0, 2, 0}, &t0, &t1); /* from inside, u of length 2 */
    assert_float_equal(t0, 0, 0);
    assert_float_equal(t1, 1, 1e-12);
    tyn_medium_span(&m, (double[3]){-5, 5, 0}, (double[3]){1, 0, 0}, &t0, &t1); /* parallel, above it */
    assert_true(t1 < t0);
    tyn_medium_span(&m, (double[3]){-5, 1, 0}, (double[3]){-1, 0, 0}, &t0, &t1); /* away from it */
    assert_true(t1 < t0);
    tyn_medium_span(&m, (double[3]){0, -1, 0}, (double[3]){0.6, 0.8, 0}, &t0, &t1); /* enters at y 0, leaves at x 1 */
    assert_float_equal(t0, 1.25, 1e-12);
    assert_float_equal(t1, 1 / 0.6, 1e-12);
    m.bounded = false;
    tyn_medium_span(&m, (double[3]){-5, 5, 0}, (double[3]){1, 0, 0}, &t0, &t1);
    assert_true(t0 == 0 && isinf(t1));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_box_span_is_where_a_ray_is_inside),
        cmocka_unit_test(invalid_media_are_refused_never_clamped),
        cmocka_unit_test(attenuation_and_ambient_follow_model_md),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
