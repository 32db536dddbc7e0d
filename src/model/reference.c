/* Double-precision references straight from the definitions of model.md, by adaptive
 * Gauss-Kronrod quadrature. They never touch the tables: the tables are tested
 * against these. */
#include "internal.h"

#include <math.h>
#include <stdlib.h>

typedef struct ray_ctx {
    const tyn_phase *phase;
    double k, t, h;
    double tail_from, tail_len;    /* for the mapped infinite part */
    tyn_ref_weight weight;         /* NULL: 1 */
    void *weight_ctx;
} ray_ctx;

/* p~(theta) e^{-k (x + r)} / r^2 : the first line of model.md, per unit k_s I/(4 pi) */
static double ray_integrand(double x, void *vctx)
{
    const ray_ctx *c = vctx;
    double q = c->t - x, r2 = c->h * c->h + q * q, r = sqrt(r2);
    if (!(r2 > 0.0)) return 0.0;
    double v = q > 0.0 ? c->t + c->h * c->h / (r + q) : x + r; /* x + r without cancellation */
    double theta = atan2(c->h, q);
    double w = c->weight ? c->weight(x, c->weight_ctx) : 1.0;
    return w == 0.0 ? 0.0 : w * 4.0 * TYN__PI * tyn_phase_eval(c->phase, theta) * exp(-c->k * v) / r2;
}

static double ray_integrand_mapped(double u, void *vctx)
{
    const ray_ctx *c = vctx;
    if (u >= 1.0) return 0.0;
    double s = 1.0 - u;
    double x = c->tail_from + c->tail_len * u / s;
    return ray_integrand(x, vctx) * c->tail_len / (s * s);
}

static int add_point(double *pts, int n, double p, double lo, double hi)
{
    if (p > lo && p < hi && isfinite(p)) pts[n++] = p;
    return n;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

tyn_quad_result tyn_ref_dss_kernel(const tyn_phase *phase, double k, double t, double h, double x0, double x1,
                                   double rel_tol)
{
    return tyn_ref_dss_kernel_weighted(phase, k, t, h, x0, x1, NULL, NULL, rel_tol);
}

tyn_quad_result tyn_ref_dss_kernel_weighted(const tyn_phase *phase, double k, double t, double h, double x0, double x1,
                                            tyn_ref_weight weight, void *weight_ctx, double rel_tol)
{
    tyn_quad_result res = {0.0, 0.0, 0, true};
    h = fabs(h);
    if (!(x1 > x0)) return res;
    if (h == 0.0 && t >= x0 && t <= x1) { res.value = INFINITY; return res; }
    ray_ctx c = {phase, k, t, h, 0.0, 0.0, weight, weight_ctx};
    double end = isinf(x1) ? fmax(x0, t) + 1000.0 * fmax(h, 1e-300) + (k > 0 ? 10.0 / k : 0.0) : x1;
    if (isinf(x1) && end <= x0) end = x0 + fmax(h, 1.0);
    double pts[64];
    int n = 0;
    pts[n++] = x0;
    static const double scales[] = {0.0, 0.01, 0.1, 0.3, 1.0, 3.0, 10.0, 100.0, 1000.0};
    for (size_t i = 0; i < sizeof scales / sizeof scales[0]; i++) {
        n = add_point(pts, n, t + scales[i] * h, x0, end);
        n = add_point(pts, n, t - scales[i] * h, x0, end);
    }
    if (k > 0.0)
        for (double m = 0.1; m <= 100.0; m *= 10.0) n = add_point(pts, n, x0 + m / k, x0, end);
    pts[n++] = end;
    qsort(pts, (size_t)n, sizeof pts[0], cmp_double);
    res = tyn__integrate(ray_integrand, &c, pts, n, rel_tol, 1e-300, 4000);
    if (isinf(x1)) {
        c.tail_from = end;
        c.tail_len = fmax(fmax(h, fabs(end - t)), 1e-300);
        double upts[] = {0.0, 0.5, 0.9, 0.99, 1.0};
        tyn_quad_result tail = tyn__integrate(ray_integrand_mapped, &c, upts, 5, rel_tol, 1e-300, 4000);
        res.value += tail.value;
        res.error += tail.error;
        res.evaluations += tail.evaluations;
        res.converged = res.converged && tail.converged;
    }
    return res;
}

/* ---------------------------------------------------------------------------------- */
/* Surface: the in-scattered radiance integrated over the hemisphere or a Phong lobe.   */
/* Directions are written around the light direction: polar angle psi, azimuth phi.     */
/* ---------------------------------------------------------------------------------- */

typedef struct kern_ctx { double a, b, r; } kern_ctx;

static double lobe_integrand(double phi, void *vctx)
{
    const kern_ctx *c = vctx;
    double v = c->a + c->b * cos(phi);
    return v > 0.0 ? pow(v, c->r) : 0.0;
}

/* int_0^{2 pi} max(0, a + b cos phi)^r dphi, b >= 0 */
static double azimuth_kernel(double a, double b, double r, bool lambert)
{
    if (a >= b) {
        if (lambert) return 2.0 * TYN__PI * a;
    } else if (a <= -b) {
        return 0.0;
    }
    double phimax = a >= b ? TYN__PI : acos(-a / b);
    if (lambert) return 2.0 * (a * phimax + sqrt(b * b - a * a));
    kern_ctx c = {a, b, r};
    double pts[] = {0.0, 0.25 * phimax, 0.5 * phimax, phimax};
    tyn_quad_result q = tyn__integrate(lobe_integrand, &c, pts, 4, 1e-10, 1e-300, 400);
    return 2.0 * q.value;
}

typedef struct surf_ctx {
    const tyn_phase *phase;
    double mu, phi, r, rel;
    bool lambert;
    bool converged;
} surf_ctx;

static double surf_integrand(double psi, void *vctx)
{
    surf_ctx *c = vctx;
    double a = cos(psi) * cos(c->phi), b = sin(psi) * sin(c->phi);
    double kern = azimuth_kernel(a, fabs(b), c->r, c->lambert);
    if (kern == 0.0) return 0.0;
    if (!c->lambert) kern *= (c->r + 1.0) / (2.0 * TYN__PI);
    /* in-scattered radiance along direction psi from P, light at distance 1 */
    tyn_quad_result f = tyn_ref_dss_kernel(c->phase, c->mu, cos(psi), sin(psi), 0.0, INFINITY, c->rel);
    if (!f.converged) c->converged = false;
    return sin(psi) * f.value * kern;
}

tyn_quad_result tyn_ref_surface(const tyn_phase *phase, double exponent, double mu, double phi, double rel_tol)
{
    surf_ctx c = {phase, mu, phi, exponent, rel_tol * 0.1, exponent <= 0.0, true};
    if (c.lambert) c.r = 1.0;
    double pts[64];
    int n = 0;
    pts[n++] = 0.0;
    for (double p = 1e-7; p < 0.2; p *= 10.0) pts[n++] = p;
    n = add_point(pts, n, fabs(0.5 * TYN__PI - phi), 0.1, TYN__PI);
    n = add_point(pts, n, 0.5 * TYN__PI + phi, 0.1, TYN__PI);
    if (!c.lambert) {
        double w = 1.0 / sqrt(c.r);
        for (int m = -3; m <= 3; m++) n = add_point(pts, n, phi + m * w, 0.1, TYN__PI);
    }
    pts[n++] = TYN__PI;
    qsort(pts, (size_t)n, sizeof pts[0], cmp_double);
    tyn_quad_result res = tyn__integrate(surf_integrand, &c, pts, n, rel_tol, 1e-300, 2000);
    res.converged = res.converged && c.converged;
    return res;
}
