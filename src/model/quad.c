/* Globally adaptive Gauss-Kronrod (G7-K15) quadrature for the double references.
 * The interval with the largest error estimate is bisected until the summed estimate
 * is below max(abs_tol, rel_tol |value|) or the interval budget is spent. */
#include "internal.h"

#include <math.h>
#include <stdlib.h>

static const double xgk[8] = {0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
                              0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
                              0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
                              0.207784955007898467600689403773245, 0.0};
static const double wgk[8] = {0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
                              0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
                              0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
                              0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
static const double wg[4] = {0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
                             0.381830050505118944950369775488975, 0.417959183673469387755102040816327};

typedef struct interval { double a, b, value, error; } interval;

static interval gk15(tyn__integrand f, void *ctx, double a, double b)
{
    double c = 0.5 * (a + b), hw = 0.5 * (b - a);
    double fc = f(c, ctx);
    double k = fc * wgk[7], g = fc * wg[3];
    for (int j = 0; j < 7; j++) {
        double dx = hw * xgk[j];
        double s = f(c - dx, ctx) + f(c + dx, ctx);
        k += wgk[j] * s;
        if (j & 1) g += wg[j / 2] * s;
    }
    interval iv = {a, b, k * hw, fabs((k - g) * hw)};
    return iv;
}

tyn_quad_result tyn__integrate(tyn__integrand f, void *ctx, const double *points, int npoints,
                               double rel_tol, double abs_tol, int max_intervals)
{
    tyn_quad_result res = {0.0, 0.0, 0, true};
    if (npoints < 2) return res;
    if (max_intervals < npoints) max_intervals = npoints;
    interval *iv = tyn__xmalloc(sizeof *iv * (size_t)max_intervals);
    int n = 0;
    for (int i = 0; i + 1 < npoints; i++) {
        if (!(points[i + 1] > points[i])) continue;
        iv[n++] = gk15(f, ctx, points[i], points[i + 1]);
        res.evaluations += 15;
    }
    for (;;) {
        double total = 0.0, err = 0.0;
        int worst = -1;
        for (int i = 0; i < n; i++) {
            total += iv[i].value;
            err += iv[i].error;
            if (worst < 0 || iv[i].error > iv[worst].error) worst = i;
        }
        res.value = total;
        res.error = err;
        if (worst < 0 || err <= fmax(abs_tol, rel_tol * fabs(total))) break;
        if (n >= max_intervals) { res.converged = false; break; }
        double a = iv[worst].a, b = iv[worst].b, m = 0.5 * (a + b);
        if (!(m > a && m < b)) { res.converged = false; break; } /* interval at float resolution */
        iv[worst] = gk15(f, ctx, a, m);
        iv[n++] = gk15(f, ctx, m, b);
        res.evaluations += 30;
    }
    free(iv);
    return res;
}
