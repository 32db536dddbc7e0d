/* Spot lights (docs/lights.md): where a view ray runs inside a cone, KHR_lights_punctual's
 * falloff between the inner and the outer cone, and the spot's ISS factors. The sun is
 * in sun.c, the ISS correction grids of a medium that ends in grid.c. */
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
/* The ISS factor (model.h): F = int s^2 W / int W over the directions v from the light,
 * in polar coordinates (b, phi) around the direction to the point (l = 1):
 *   W(b, phi) sin b = int_0^{pi - b} p~(b + al) e^{-mu (cos b + sin b tan((b + al) / 2) - 1)}
 *                     lobe(cos al cos nu + sin al sin nu cos phi) dal,
 * the DSS kernel of the ray from the light along v in the angle al at the point (dx / r^2
 * = dal / h; x + r = cos b + sin b tan(th / 2), th = b + al), the lobe max(0, c)^r of the
 * direction from the point to the ray's point, c its cosine to the lobe's axis (the
 * normal, r = 1: Lambert; the mirror direction: Phong) at nu from the direction to the
 * light and at azimuth 0 (the constant e^{mu} only keeps the values in float range). In
 * phi, W = sum_m w_m(b) cos(m phi) from the lobe's Fourier coefficients (lobe_harmonics)
 * and s^2 = sum_m s_m(b) cos(m (phi - dphi)) (falloff_harmonics), so that
 *   F = sum_b (2 w_0 s_0 + sum_{m>=1} w_m s_m cos(m dphi)) / (2 sum_b w_0).
 * The basis holds w_m (the phase function's and the lobe's), the table its products with
 * one cone's s_m. */

enum { B_PANELS = TYN_SPOT_ISS_N_B / 4, AL_PANELS = 48, N_B = TYN_SPOT_ISS_N_B, N_AL = AL_PANELS * 4, LOBE_AL = 1024,
       LOBE_PHI = 128 };
#define SPOT_M TYN_SPOT_ISS_N_M
#define BASIS_AT(mu, nu, b) (((size_t)(mu) * TYN_SPOT_ISS_N_NRM + (nu)) * N_B + (b)) * SPOT_M

/* the Fourier coefficients of max(0, A + B cos phi) (B >= 0) in cos(m phi), m < SPOT_M:
 * c_0 its mean, c_m = (1 / pi) int_{-pi}^{pi} f cos(m phi) */
static void clip_cosine(double A, double B, double c[SPOT_M])
{
    for (int m = 0; m < SPOT_M; m++) c[m] = 0;
    if (A >= B) { c[0] = A; c[1] = B; return; }
    if (A <= -B) return;
    double f0 = acos(-A / B), S[SPOT_M + 1];
    S[0] = f0;
    for (int j = 1; j <= SPOT_M; j++) S[j] = sin(j * f0) / j;
    c[0] = (A * f0 + B * S[1]) / TYN__PI;
    for (int m = 1; m < SPOT_M; m++) c[m] = (2 * A * S[m] + B * (S[m - 1] + S[m + 1])) / TYN__PI;
}

/* the same for max(0, A + B cos phi)^r, midpoints in phi over [0, pi] (the lobe is even);
 * cs[k * SPOT_M + m] = cos(m phi_k) */
static void lobe_harmonics(double A, double B, double r, const double *cs, double c[SPOT_M])
{
    for (int m = 0; m < SPOT_M; m++) c[m] = 0;
    if (A + B <= 0) return;
    for (int k = 0; k < LOBE_PHI; k++) {
        const double *ck = cs + k * SPOT_M;
        double v = A + B * ck[1];
        if (!(v > 0)) continue;
        v = pow(v, r);
        for (int m = 0; m < SPOT_M; m++) c[m] += v * ck[m];
    }
    c[0] /= LOBE_PHI;
    for (int m = 1; m < SPOT_M; m++) c[m] *= 2.0 / LOBE_PHI;
}

static double b_node(int i, double *weight)
{
    const double *x = tyn__gauss_nodes(4), *w = tyn__gauss_weights(4);
    double db = TYN__PI / B_PANELS;
    *weight = w[i % 4] * db;
    return (i / 4 + x[i % 4]) * db;
}

void tyn_spot_iss_basis_init(tyn_spot_iss_basis *out, float exponent)
{
    out->exponent = exponent > 1 ? exponent : 1.0f;
    out->mu_scale = (float)((TYN_SPOT_ISS_N_MU - 1) / asinh(TYN_SURF_MU_MAX / TYN_SURF_MU0));
    out->w = tyn__xcalloc((size_t)TYN_SPOT_ISS_N_MU * TYN_SPOT_ISS_N_NRM * N_B * SPOT_M, sizeof *out->w);
    /* the lobe's harmonics on LOBE_AL + 1 angles al in [0, pi] per nu, linear between (the
     * clipped cosine's in closed form, a Phong lobe's by midpoints in phi) */
    out->lobe = tyn__xmalloc(sizeof *out->lobe * (size_t)TYN_SPOT_ISS_N_NRM * (LOBE_AL + 1) * SPOT_M);
    double cs[LOBE_PHI * SPOT_M];
    for (int k = 0; k < LOBE_PHI; k++)
        for (int m = 0; m < SPOT_M; m++) cs[k * SPOT_M + m] = cos(m * (k + 0.5) * TYN__PI / LOBE_PHI);
    for (int n = 0; n < TYN_SPOT_ISS_N_NRM; n++) {
        double nu = TYN__PI * n / (TYN_SPOT_ISS_N_NRM - 1);
        for (int a = 0; a <= LOBE_AL; a++) {
            double al = TYN__PI * a / LOBE_AL, c[SPOT_M];
            if (out->exponent == 1.0f) clip_cosine(cos(al) * cos(nu), sin(al) * sin(nu), c);
            else lobe_harmonics(cos(al) * cos(nu), sin(al) * sin(nu), out->exponent, cs, c);
            for (int m = 0; m < SPOT_M; m++) out->lobe[((size_t)n * (LOBE_AL + 1) + a) * SPOT_M + m] = c[m];
        }
    }
}

/* the lobe's harmonics at al for the normal (or mirror direction) n */
static void lobe_at(const tyn_spot_iss_basis *b, int n, double al, double c[SPOT_M])
{
    double fa = fmin(fmax(al / TYN__PI, 0.0), 1.0) * LOBE_AL;
    int a0 = (int)fa < LOBE_AL ? (int)fa : LOBE_AL - 1;
    double t = fa - a0;
    const double *lo = &b->lobe[((size_t)n * (LOBE_AL + 1) + a0) * SPOT_M];
    for (int m = 0; m < SPOT_M; m++) c[m] = lo[m] + (lo[SPOT_M + m] - lo[m]) * t;
}

void tyn_spot_iss_basis_fill(const tyn_gamma_table *tab, tyn_spot_iss_basis *out, int first, int step)
{
    const double *x = tyn__gauss_nodes(4), *w = tyn__gauss_weights(4);
    double mus[TYN_SPOT_ISS_N_MU];
    for (int r = 0; r < TYN_SPOT_ISS_N_MU; r++) mus[r] = TYN_SURF_MU0 * sinh(r / (double)out->mu_scale);
    double *E = tyn__xmalloc(sizeof(double) * TYN_SPOT_ISS_N_MU * N_AL);
    enum { NM = TYN_SPOT_ISS_N_NRM * SPOT_M };
    double *C = tyn__xmalloc(sizeof(double) * N_AL * NM); /* [al][nu][m]: contiguous per al */
    for (int i = first; i < N_B; i += step) {
        double wb, b = b_node(i, &wb), cb = cos(b), sb = sin(b), dal = (TYN__PI - b) / AL_PANELS;
        for (int a = 0; a < N_AL; a++) {
            double al = (a / 4 + x[a % 4]) * dal, th = b + al, wa = w[a % 4] * dal * wb;
            double p = tyn_phase_table_eval(tab, (float)th), e = cb + sb * tan(0.5 * th) - 1;
            for (int r = 0; r < TYN_SPOT_ISS_N_MU; r++) E[r * N_AL + a] = wa * p * exp(-mus[r] * e);
            for (int n = 0; n < TYN_SPOT_ISS_N_NRM; n++) lobe_at(out, n, al, &C[(size_t)a * NM + n * SPOT_M]);
        }
        for (int r = 0; r < TYN_SPOT_ISS_N_MU; r++) {
            double acc[NM] = {0};
            for (int a = 0; a < N_AL; a++) {
                double e = E[r * N_AL + a];
                const double *c = &C[(size_t)a * NM];
                for (int k = 0; k < NM; k++) acc[k] += e * c[k];
            }
            for (int n = 0; n < TYN_SPOT_ISS_N_NRM; n++) {
                float *o = &out->w[BASIS_AT(r, n, i)];
                for (int m = 0; m < SPOT_M; m++) o[m] = (float)acc[n * SPOT_M + m];
            }
        }
    }
    free(E);
    free(C);
}

void tyn_spot_iss_basis_build(const tyn_gamma_table *tab, float exponent, tyn_spot_iss_basis *out)
{
    tyn_spot_iss_basis_init(out, exponent);
    tyn_spot_iss_basis_fill(tab, out, 0, 1);
}

void tyn_spot_iss_basis_release(tyn_spot_iss_basis *b)
{
    free(b->w);
    free(b->lobe);
    b->w = NULL;
    b->lobe = NULL;
}

/* the Fourier coefficients in cos(m phi) of s^2(cos b cos chi + sin b sin chi cos phi),
 * the falloff on the circle at polar angle b around a direction at chi from the axis:
 * split where the circle crosses either cone, 8-point Gauss-Legendre in each piece */
static void falloff_harmonics(double b, double chi, double ci, double co, double out[SPOT_M])
{
    const double *x = tyn__gauss_nodes(8), *w = tyn__gauss_weights(8);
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
    for (int m = 0; m < SPOT_M; m++) out[m] = 0;
    for (int k = 0; k < nc; k++) {
        double lo = cut[k], hi = cut[k + 1];
        for (int q = 0; q < 8; q++) {
            double phi = lo + (hi - lo) * x[q], f = w[q] * (hi - lo) * tyn_spot_falloff(a0 + a1 * cos(phi), ci, co);
            for (int m = 0; m < SPOT_M; m++) out[m] += f * cos(m * phi);
        }
    }
    out[0] /= TYN__PI;
    for (int m = 1; m < SPOT_M; m++) out[m] *= 2 / TYN__PI;
}

void tyn_spot_iss_fill(const tyn_spot_iss_basis *basis, double cos_inner, double cos_outer, tyn_spot_iss_table *out,
                       int first, int step)
{
    out->mu_scale = basis->mu_scale;
    float *S = tyn__xmalloc(sizeof(float) * N_B * SPOT_M); /* float, as the basis: sums that vectorise */
    double sh[SPOT_M], totals[TYN_SPOT_ISS_N_MU][TYN_SPOT_ISS_N_NRM];
    for (int r = 0; r < TYN_SPOT_ISS_N_MU; r++)
        for (int n = 0; n < TYN_SPOT_ISS_N_NRM; n++) {
            const float *wm = &basis->w[BASIS_AT(r, n, 0)];
            double total = 0;
            for (int i = 0; i < N_B; i++) total += wm[i * SPOT_M];
            totals[r][n] = total;
        }
    for (int j = first; j < TYN_SPOT_ISS_N_CHI; j += step) {
        for (int i = 0; i < N_B; i++) {
            double wb, b = b_node(i, &wb);
            falloff_harmonics(b, TYN__PI * j / (TYN_SPOT_ISS_N_CHI - 1), cos_inner, cos_outer, sh);
            for (int m = 0; m < SPOT_M; m++) S[(size_t)i * SPOT_M + m] = (float)sh[m];
        }
        for (int r = 0; r < TYN_SPOT_ISS_N_MU; r++)
            for (int n = 0; n < TYN_SPOT_ISS_N_NRM; n++) {
                const float *wm = &basis->w[BASIS_AT(r, n, 0)];
                float acc[SPOT_M] = {0};
                double total = totals[r][n];
                for (int i = 0; i < N_B; i++)
                    for (int m = 0; m < SPOT_M; m++) acc[m] += wm[i * SPOT_M + m] * S[i * SPOT_M + m];
                for (int m = 0; m < SPOT_M; m++)
                    out->data[m / 4][n][r][j][m % 4] = total > 0 ? (float)(acc[m] / (m == 0 ? total : 2 * total)) : 0.0f;
            }
    }
    free(S);
}

void tyn_spot_iss_build(const tyn_spot_iss_basis *basis, double cos_inner, double cos_outer, tyn_spot_iss_table *out)
{
    tyn_spot_iss_fill(basis, cos_inner, cos_outer, out, 0, 1);
}

float tyn_spot_iss_factor(const tyn_spot_iss_table *t, float chi, float mu, float nu, float cos_dphi)
{
    float fr = fminf(asinhf(fmaxf(mu, 0.0f) / (float)TYN_SURF_MU0) * t->mu_scale, (float)(TYN_SPOT_ISS_N_MU - 1));
    float fc = fminf(fmaxf(chi / (float)TYN__PI, 0.0f), 1.0f) * (TYN_SPOT_ISS_N_CHI - 1);
    float fn = fminf(fmaxf(nu / (float)TYN__PI, 0.0f), 1.0f) * (TYN_SPOT_ISS_N_NRM - 1);
    int r0 = (int)fr < TYN_SPOT_ISS_N_MU - 2 ? (int)fr : TYN_SPOT_ISS_N_MU - 2;
    int c0 = (int)fc < TYN_SPOT_ISS_N_CHI - 2 ? (int)fc : TYN_SPOT_ISS_N_CHI - 2;
    int n0 = (int)fn < TYN_SPOT_ISS_N_NRM - 2 ? (int)fn : TYN_SPOT_ISS_N_NRM - 2;
    float wr = fr - (float)r0, wc = fc - (float)c0, wn = fn - (float)n0;
    float cd = fminf(fmaxf(cos_dphi, -1.0f), 1.0f), tm = 1.0f, tm1 = cd, F = 0.0f;
    for (int m = 0; m < TYN_SPOT_ISS_N_M; m++) {
        float v = 0.0f;
        for (int dn = 0; dn < 2; dn++)
            for (int dr = 0; dr < 2; dr++)
                for (int dc = 0; dc < 2; dc++)
                    v += (dn ? wn : 1 - wn) * (dr ? wr : 1 - wr) * (dc ? wc : 1 - wc) *
                         t->data[m / 4][n0 + dn][r0 + dr][c0 + dc][m % 4];
        F += v * tm; /* cos(m dphi) = T_m(cos dphi), by the Chebyshev recurrence */
        float next = m == 0 ? cd : 2.0f * cd * tm - tm1;
        tm1 = tm;
        tm = next;
    }
    return fminf(fmaxf(F, 0.0f), 1.0f); /* the harmonics cut short may ring a little past [0, 1] */
}
