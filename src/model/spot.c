/* Spot lights' geometry (issue 13, docs/lights.md): where a view ray runs inside a cone,
 * and KHR_lights_punctual's falloff between the inner and the outer cone. */
#include <math.h>

#include "model/internal.h"

double tyn_spot_falloff(double cos_angle, double cos_inner, double cos_outer)
{
    if (!(cos_inner > cos_outer)) return cos_angle >= cos_outer ? 1.0 : 0.0;
    double s = (cos_angle - cos_outer) / (cos_inner - cos_outer);
    s = s < 0 ? 0 : s > 1 ? 1 : s;
    return s * s;
}

/* the roots of a2 x^2 + a1 x + a0 (a2 != 0), stable; false when there are none */
static bool roots(double a2, double a1, double a0, double *r1, double *r2)
{
    double disc = a1 * a1 - 4 * a2 * a0;
    if (disc < 0) return false;
    double q = -0.5 * (a1 + copysign(sqrt(disc), a1));
    double x = q / a2, y = q != 0 ? a0 / q : x;
    *r1 = fmin(x, y);
    *r2 = fmax(x, y);
    return true;
}

/* [lo, hi] ∩ [x0, x1] appended to out when not empty */
static int add(double lo, double hi, double x0, double x1, double *out, int n)
{
    lo = fmax(lo, x0);
    hi = fmin(hi, x1);
    if (!(lo < hi)) return n;
    if (n > 0 && lo <= out[2 * n - 1]) { /* touching the previous one: merge */
        out[2 * n - 1] = fmax(out[2 * n - 1], hi);
        return n;
    }
    out[2 * n] = lo;
    out[2 * n + 1] = hi;
    return n + 1;
}

int tyn_cone_intervals(const double o[3], const double u[3], const double apex[3], const double axis[3],
                       double cos_half, double x0, double x1, double out[4])
{
    if (!(x1 > x0)) return 0;
    double m[3] = {o[0] - apex[0], o[1] - apex[1], o[2] - apex[2]};
    /* w(x) = m + x u: w.axis = B + A x, |w|^2 = E + 2 C x + x^2 */
    double A = u[0] * axis[0] + u[1] * axis[1] + u[2] * axis[2];
    double B = m[0] * axis[0] + m[1] * axis[1] + m[2] * axis[2];
    double C = m[0] * u[0] + m[1] * u[1] + m[2] * u[2];
    double E = m[0] * m[0] + m[1] * m[1] + m[2] * m[2];
    /* the forward half-space w.axis >= 0 */
    double h0 = -INFINITY, h1 = INFINITY;
    if (A > 0) h0 = -B / A;
    else if (A < 0) h1 = -B / A;
    else if (B < 0) return 0;
    if (cos_half <= 0) return add(h0, h1, x0, x1, out, 0); /* a half-angle of 90 degrees */
    /* inside both nappes: q(x) = (B + A x)^2 - c^2 |w|^2 >= 0 */
    double c2 = cos_half * cos_half;
    double a2 = A * A - c2, a1 = 2 * (A * B - c2 * C), a0 = B * B - c2 * E;
    double lo0 = fmax(x0, h0), hi0 = fmin(x1, h1);
    if (!(lo0 < hi0)) return 0;
    double scale = fabs(A * A) + c2;
    int n = 0;
    if (fabs(a2) <= 1e-12 * scale) { /* the ray parallel to a generator of the cone: q is linear */
        if (a1 == 0) return a0 >= 0 ? add(lo0, hi0, x0, x1, out, 0) : 0;
        double r = -a0 / a1;
        return a1 > 0 ? add(fmax(lo0, r), hi0, x0, x1, out, 0) : add(lo0, fmin(hi0, r), x0, x1, out, 0);
    }
    double r1, r2;
    bool real = roots(a2, a1, a0, &r1, &r2);
    if (a2 > 0) { /* q >= 0 outside the roots (everywhere without them) */
        if (!real) return add(lo0, hi0, x0, x1, out, 0);
        n = add(lo0, fmin(hi0, r1), x0, x1, out, n);
        n = add(fmax(lo0, r2), hi0, x0, x1, out, n);
        return n;
    }
    if (!real) return 0; /* q >= 0 between the roots (nowhere without them) */
    return add(fmax(lo0, r1), fmin(hi0, r2), x0, x1, out, 0);
}
