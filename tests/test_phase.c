/* Phase functions: normalisation, shape, and refusal of invalid parameters. */
#include "testutil.h"

#include <math.h>
#include <string.h>

#include "model/internal.h"

typedef struct moment_ctx { const tyn_phase *ph; int power; } moment_ctx;

static double sphere_moment(double th, void *vc)
{
    const moment_ctx *c = vc;
    return 2.0 * TYN__PI * sin(th) * pow(cos(th), c->power) * tyn_phase_eval(c->ph, th);
}

static double moment(const tyn_phase *ph, int power)
{
    moment_ctx c = {ph, power};
    double pts[] = {0.0, 1e-3, 1e-2, 0.1, 0.5, 1.5, 2.5, 3.0, TYN__PI};
    return tyn__integrate(sphere_moment, &c, pts, 9, 1e-12, 0.0, 4000).value;
}

static void every_phase_function_integrates_to_one_over_the_sphere(void **state)
{
    for (int i = 0; i < tyn_test_phase_count; i++) {
        tyn_phase ph;
        tyn_error err;
        assert_true(tyn_phase_init(&tyn_test_phases[i].desc, &ph, &err));
        double total = moment(&ph, 0);
        if (fabs(total - 1.0) > 1e-9) fail_msg("%s integrates to %.12f", tyn_test_phases[i].name, total);
        tyn_phase_release(&ph);
    }
}

static void henyey_greenstein_mean_cosine_is_g(void **state)
{
    double gs[] = {-0.95, -0.5, 0.0, 0.3, 0.8, 0.99};
    for (int i = 0; i < 6; i++) {
        tyn_phase ph;
        assert_true(tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = gs[i]}, &ph, NULL));
        double m = moment(&ph, 1);
        if (fabs(m - gs[i]) > 1e-8) fail_msg("g=%g: mean cosine %.10f", gs[i], m);
    }
}

static void forward_is_cos_theta_one(void **state)
{
    tyn_phase hg, sch, hazy;
    assert_true(tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.5}, &hg, NULL));
    assert_true(tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_SCHLICK, .k = 0.5}, &sch, NULL));
    assert_true(tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_MIE_HAZY}, &hazy, NULL));
    assert_true(tyn_phase_eval(&hg, 0.0) > 10.0 * tyn_phase_eval(&hg, TYN__PI));
    double ratio = tyn_phase_eval(&sch, 0.0) / tyn_phase_eval(&sch, TYN__PI);
    assert_true(fabs(ratio - 9.0) < 1e-12); /* ((1+k)/(1-k))^2 */
    assert_true(fabs(tyn_phase_eval(&hazy, 0.0) - 10.0 / (8.0 * TYN__PI)) < 1e-15);
    assert_true(fabs(tyn_phase_eval_cos(&hg, cos(0.3)) - tyn_phase_eval(&hg, 0.3)) < 1e-12);
}

static void lobes_are_the_normalised_weighted_sum(void **state)
{
    tyn_phase ph, a, b;
    tyn_phase_desc d = {.type = TYN_PHASE_LOBES, .num_lobes = 2,
                        .lobes = {{TYN_PHASE_HENYEY_GREENSTEIN, 0.7, 3.0}, {TYN_PHASE_ISOTROPIC, 0, 1.0}}};
    assert_true(tyn_phase_init(&d, &ph, NULL));
    assert_true(tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.7}, &a, NULL));
    assert_true(tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_ISOTROPIC}, &b, NULL));
    for (double th = 0.0; th <= TYN__PI; th += 0.1) {
        double want = 0.75 * tyn_phase_eval(&a, th) + 0.25 * tyn_phase_eval(&b, th);
        assert_true(fabs(tyn_phase_eval(&ph, th) - want) < 1e-14 * want);
    }
}

static void tabulated_is_linear_in_theta_and_copied(void **state)
{
    double s[3] = {2.0, 1.0, 1.0};
    tyn_phase ph;
    assert_true(tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_TABULATED, .num_samples = 3, .samples = s}, &ph, NULL));
    s[0] = 100.0; /* the library keeps its own copy */
    double p0 = tyn_phase_eval(&ph, 0.0), pm = tyn_phase_eval(&ph, 0.25 * TYN__PI), p1 = tyn_phase_eval(&ph, 0.5 * TYN__PI);
    assert_true(fabs(p0 / p1 - 2.0) < 1e-12);
    assert_true(fabs(pm / p1 - 1.5) < 1e-12);
    tyn_phase_release(&ph);
}

static void expect_refused(const tyn_phase_desc *d, const char *field)
{
    tyn_phase ph;
    tyn_error err = {{0}};
    if (tyn_phase_init(d, &ph, &err)) fail_msg("accepted an invalid phase (expected an error naming %s)", field);
    if (!strstr(err.msg, field)) fail_msg("error '%s' does not name '%s'", err.msg, field);
}

static void invalid_parameters_are_refused_with_the_field_named(void **state)
{
    double neg[2] = {1.0, -0.5}, zero[2] = {0.0, 0.0}, nan2[2] = {1.0, NAN};
    expect_refused(&(tyn_phase_desc){.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 1.0}, "phase.g");
    expect_refused(&(tyn_phase_desc){.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = -1.0}, "phase.g");
    expect_refused(&(tyn_phase_desc){.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = NAN}, "phase.g");
    expect_refused(&(tyn_phase_desc){.type = TYN_PHASE_SCHLICK, .k = 1.5}, "phase.k");
    expect_refused(&(tyn_phase_desc){.type = TYN_PHASE_LOBES, .num_lobes = 0}, "phase.lobes");
    expect_refused(&(tyn_phase_desc){.type = TYN_PHASE_LOBES, .num_lobes = 5}, "phase.lobes");
    expect_refused(&(tyn_phase_desc){.type = TYN_PHASE_LOBES, .num_lobes = 1, .lobes = {{TYN_PHASE_ISOTROPIC, 0, 0.0}}},
                   "phase.lobes[0].weight");
    expect_refused(&(tyn_phase_desc){.type = TYN_PHASE_LOBES, .num_lobes = 2,
                                     .lobes = {{TYN_PHASE_ISOTROPIC, 0, 1.0}, {TYN_PHASE_HENYEY_GREENSTEIN, 2.0, 1.0}}},
                   "phase.lobes[1].g");
    expect_refused(&(tyn_phase_desc){.type = TYN_PHASE_LOBES, .num_lobes = 1, .lobes = {{TYN_PHASE_LOBES, 0, 1.0}}},
                   "phase.lobes[0].type");
    expect_refused(&(tyn_phase_desc){.type = TYN_PHASE_TABULATED, .num_samples = 1, .samples = neg}, "phase.samples");
    expect_refused(&(tyn_phase_desc){.type = TYN_PHASE_TABULATED, .num_samples = 2, .samples = neg}, "phase.samples[1]");
    expect_refused(&(tyn_phase_desc){.type = TYN_PHASE_TABULATED, .num_samples = 2, .samples = zero}, "phase.samples");
    expect_refused(&(tyn_phase_desc){.type = TYN_PHASE_TABULATED, .num_samples = 2, .samples = nan2}, "phase.samples[1]");
    expect_refused(&(tyn_phase_desc){.type = (tyn_phase_type)42}, "phase.type");
}

static void type_names_round_trip(void **state)
{
    for (int i = 0; i < TYN_PHASE_TYPE_COUNT; i++) {
        tyn_phase_type t;
        assert_true(tyn_phase_type_from_name(tyn_phase_type_name((tyn_phase_type)i), &t));
        assert_int_equal(t, i);
    }
    tyn_phase_type t;
    assert_false(tyn_phase_type_from_name("henyey_greenstein", &t));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_phase_function_integrates_to_one_over_the_sphere),
        cmocka_unit_test(henyey_greenstein_mean_cosine_is_g),
        cmocka_unit_test(forward_is_cos_theta_one),
        cmocka_unit_test(lobes_are_the_normalised_weighted_sum),
        cmocka_unit_test(tabulated_is_linear_in_theta_and_copied),
        cmocka_unit_test(invalid_parameters_are_refused_with_the_field_named),
        cmocka_unit_test(type_names_round_trip),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
