/* The adaptive Gauss-Kronrod integrator the references rely on. */
#include "testutil.h"

#include <math.h>

#include "model/internal.h"

static double f_poly(double x, void *c) { (void)c; return 3.0 * x * x - 2.0 * x + 1.0; }
static double f_peak(double x, void *c) { double h = *(double *)c; return h / (h * h + x * x); }
static double f_sqrt(double x, void *c) { (void)c; return sqrt(x); }

static void gk_is_exact_for_polynomials(void **state)
{
    double pts[] = {0.0, 2.0};
    tyn_quad_result r = tyn__integrate(f_poly, NULL, pts, 2, 1e-12, 0.0, 100);
    assert_true(fabs(r.value - 6.0) < 1e-13);
}

static void gk_resolves_a_narrow_peak_to_tolerance(void **state)
{
    double h = 1e-6, pts[] = {-1.0, 1.0};
    tyn_quad_result r = tyn__integrate(f_peak, &h, pts, 2, 1e-10, 0.0, 4000);
    double exact = 2.0 * atan(1.0 / h);
    assert_true(r.converged);
    assert_true(fabs(r.value - exact) < 1e-9 * exact);
}

static void gk_handles_an_endpoint_singularity(void **state)
{
    double pts[] = {0.0, 1.0};
    tyn_quad_result r = tyn__integrate(f_sqrt, NULL, pts, 2, 1e-10, 0.0, 4000);
    assert_true(fabs(r.value - 2.0 / 3.0) < 1e-9);
}

static void gauss_legendre_rules_integrate_degree_2n_minus_1(void **state)
{
    int ns[] = {4, 6, 8, 12};
    for (int i = 0; i < 4; i++) {
        int n = ns[i];
        const double *x = tyn__gauss_nodes(n), *w = tyn__gauss_weights(n);
        for (int d = 0; d <= 2 * n - 1; d++) {
            double s = 0.0;
            for (int q = 0; q < n; q++) s += w[q] * pow(x[q], d);
            assert_true(fabs(s - 1.0 / (d + 1)) < 1e-14);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(gk_is_exact_for_polynomials),
        cmocka_unit_test(gk_resolves_a_narrow_peak_to_tolerance),
        cmocka_unit_test(gk_handles_an_endpoint_singularity),
        cmocka_unit_test(gauss_legendre_rules_integrate_degree_2n_minus_1),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
