/* Spot lights' geometry (issue 13, docs/lights.md): where a view ray runs inside a cone,
 * and KHR_lights_punctual's falloff between the inner and the outer cone. */
#include <math.h>
#include <stdlib.h>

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

/* ---------------------------------------------------------------------------------- */
/* The ISS factor (model.h): F(chi, mu) = int s^2 W / int W over the directions v from
 * the light, in polar coordinates (b, phi) around the direction to the point:
 *   W(b) sin b = int_b^pi p~(th) exp(-mu (cos b + sin b tan(th / 2))) dth  (l = 1; the DSS
 *   kernel in the angle th, where dx / r^2 = dth / h and x + r = t + h tan(th / 2)),
 *   A(b, chi) = (1 / pi) int_0^pi s^2(cos b cos chi + sin b sin chi cos phi) dphi. */

enum { B_PANELS = 64, TH_PANELS = 32, N_B = B_PANELS * 4 };

/* int_b^{b + pi/2} p~(th) e^{-mu (cos b + sin b tan(th/2))} cos(th - b) dth (th <= pi):
 * the points of the ray that a surface facing the light sees, with its Lambert cosine
 * (cos(th - b) is the cosine between the normal, towards the light, and the direction to
 * the point); 4-point Gauss-Legendre panels */
static double w_sin(const tyn_gamma_table *tab, double b, double mu)
{
    const double *x = tyn__gl_nodes(4), *w = tyn__gl_weights(4);
    double cb = cos(b), sb = sin(b), hi = fmin(TYN__PI, b + 0.5 * TYN__PI), dth = (hi - b) / TH_PANELS, s = 0;
    for (int p = 0; p < TH_PANELS; p++)
        for (int q = 0; q < 4; q++) {
            double th = b + (p + x[q]) * dth, e = mu * (cb + sb * tan(0.5 * th));
            s += w[q] * (double)tyn_phase_table_eval(tab, (float)th) * (mu > 0 ? exp(-e) : 1.0) * cos(th - b);
        }
    return s * dth;
}

/* the azimuthal mean of s^2 at polar angle b around a direction at chi from the axis:
 * split where the circle crosses either cone, 8-point Gauss-Legendre in each piece */
static double azimuthal_falloff(double b, double chi, double ci, double co)
{
    const double *x = tyn__gl_nodes(8), *w = tyn__gl_weights(8);
    double a0 = cos(b) * cos(chi), a1 = sin(b) * sin(chi), cut[4] = {0, 0, 0, TYN__PI};
    int nc = 1;
    double cs[2] = {co, ci};
    for (int k = 0; k < 2; k++) /* cos(angle to axis) = a0 + a1 cos(phi) = cone's cosine */
        if (a1 > 0) {
            double c = (cs[k] - a0) / a1;
            if (c > -1 && c < 1) cut[nc++] = acos(c);
        }
    if (nc == 3 && cut[2] < cut[1]) { double t = cut[1]; cut[1] = cut[2]; cut[2] = t; }
    cut[nc] = TYN__PI;
    double s = 0;
    for (int k = 0; k < nc; k++) {
        double lo = cut[k], hi = cut[k + 1];
        for (int q = 0; q < 8; q++) s += w[q] * (hi - lo) * tyn_spot_falloff(a0 + a1 * cos(lo + (hi - lo) * x[q]), ci, co);
    }
    return s / TYN__PI;
}

void tyn_spot_iss_build(const tyn_gamma_table *tab, double cos_inner, double cos_outer, tyn_spot_iss_table *out)
{
    const double *x = tyn__gl_nodes(4), *w = tyn__gl_weights(4);
    double b[N_B], wb[N_B], db = TYN__PI / B_PANELS;
    for (int p = 0; p < B_PANELS; p++)
        for (int q = 0; q < 4; q++) {
            b[4 * p + q] = (p + x[q]) * db;
            wb[4 * p + q] = w[q] * db;
        }
    out->mu_scale = (float)((TYN_SPOT_ISS_N_MU - 1) / asinh(TYN_SURF_MU_MAX / TYN_SURF_MU0));
    double *A = tyn__xmalloc(sizeof(double) * N_B * TYN_SPOT_ISS_N_CHI);
    for (int j = 0; j < TYN_SPOT_ISS_N_CHI; j++)
        for (int i = 0; i < N_B; i++)
            A[(size_t)j * N_B + i] = azimuthal_falloff(b[i], TYN__PI * j / (TYN_SPOT_ISS_N_CHI - 1), cos_inner, cos_outer);
    for (int r = 0; r < TYN_SPOT_ISS_N_MU; r++) {
        double mu = TYN_SURF_MU0 * sinh(r / (double)out->mu_scale), W[N_B], total = 0;
        for (int i = 0; i < N_B; i++) total += W[i] = wb[i] * w_sin(tab, b[i], mu);
        for (int j = 0; j < TYN_SPOT_ISS_N_CHI; j++) {
            double s = 0;
            for (int i = 0; i < N_B; i++) s += W[i] * A[(size_t)j * N_B + i];
            out->data[r * TYN_SPOT_ISS_N_CHI + j] = total > 0 ? (float)(s / total) : 0.0f;
        }
    }
    free(A);
}

float tyn_spot_iss_factor(const tyn_spot_iss_table *t, float chi, float mu)
{
    float fr = asinhf(fmaxf(mu, 0.0f) / (float)TYN_SURF_MU0) * t->mu_scale;
    float fc = fminf(fmaxf(chi, 0.0f), (float)TYN__PI) / (float)TYN__PI * (TYN_SPOT_ISS_N_CHI - 1);
    fr = fminf(fr, TYN_SPOT_ISS_N_MU - 1);
    int r0 = (int)fr < TYN_SPOT_ISS_N_MU - 2 ? (int)fr : TYN_SPOT_ISS_N_MU - 2;
    int c0 = (int)fc < TYN_SPOT_ISS_N_CHI - 2 ? (int)fc : TYN_SPOT_ISS_N_CHI - 2;
    float wr = fr - (float)r0, wc = fc - (float)c0;
    const float *d = t->data + r0 * TYN_SPOT_ISS_N_CHI + c0;
    float lo = d[0] + (d[1] - d[0]) * wc, hi = d[TYN_SPOT_ISS_N_CHI] + (d[TYN_SPOT_ISS_N_CHI + 1] - d[TYN_SPOT_ISS_N_CHI]) * wc;
    return lo + (hi - lo) * wr;
}
