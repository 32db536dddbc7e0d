/* Spot lights' geometry (issue 13, docs/lights.md): where a view ray runs inside a cone,
 * and KHR_lights_punctual's falloff between the inner and the outer cone; the spot's and
 * the sun's ISS tables. */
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

/* bilinear in a rows x cols table at fractional row fr (>= 0) and column fc, clamped to
 * the table, as a GL_LINEAR fetch */
static float bilinear(const float *data, int rows, int cols, float fr, float fc)
{
    fr = fminf(fmaxf(fr, 0.0f), (float)(rows - 1));
    fc = fminf(fmaxf(fc, 0.0f), (float)(cols - 1));
    int r0 = (int)fr < rows - 2 ? (int)fr : rows - 2, c0 = (int)fc < cols - 2 ? (int)fc : cols - 2;
    float wr = fr - (float)r0, wc = fc - (float)c0;
    const float *d = data + r0 * cols + c0;
    float lo = d[0] + (d[1] - d[0]) * wc, hi = d[cols] + (d[cols + 1] - d[cols]) * wc;
    return lo + (hi - lo) * wr;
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

/* ---------------------------------------------------------------------------------- */
/* The sun's ISS over a slab (tyn_sun_iss_build)                                       */

/* (1/pi) int_0^{2 pi} max(0, cos n.w) dphi for w at polar angle psi around the sun's
 * direction and the normal n at chi from it: a = cos psi cos chi, b = sin psi sin chi */
static double lambert_azimuth(double psi, double chi)
{
    double a = cos(psi) * cos(chi), b = sin(psi) * sin(chi);
    if (a >= b) return 2 * a;
    if (a <= -b) return 0.0;
    return 2 / TYN__PI * (a * acos(-a / b) + sqrt(b * b - a * a));
}

/* the slab's backward-ray integral in units of 1/k: G = (1 - e^{-mu (1 - c) / c}) / (1 - c)
 * towards the sun's side (c > 0, the ray reaches the face the light enters through), 1 /
 * (1 - c) away from it */
double tyn_sun_slab_g(double mu, double c)
{
    if (!(c > 0)) return 1 / (1 - c);
    double z = mu * (1 - c) / c;
    return z < 1e-6 ? mu / c * (1 - 0.5 * z) : -expm1(-z) / (1 - c);
}

#define SUN_PANELS 128
void tyn_sun_iss_build(const tyn_gamma_table *tab, tyn_sun_iss_table *out)
{
    const double *x = tyn__gauss_nodes(4), *w = tyn__gauss_weights(4);
    out->mu_scale = (float)((TYN_SUN_ISS_N_MU - 1) / asinh(TYN_SURF_MU_MAX / TYN_SURF_MU0));
    /* psi = pi s^2: nodes dense towards the sun, where the phase function peaks */
    enum { N = 4 * SUN_PANELS };
    double *psi = tyn__xmalloc(sizeof(double) * N * 2), *wp = psi + N;
    for (int p = 0; p < SUN_PANELS; p++)
        for (int q = 0; q < 4; q++) {
            double sv = (p + x[q]) / SUN_PANELS;
            psi[4 * p + q] = TYN__PI * sv * sv;
            wp[4 * p + q] = w[q] / SUN_PANELS * 2 * TYN__PI * sv * sin(psi[4 * p + q]) *
                            (double)tyn_phase_table_eval(tab, (float)psi[4 * p + q]) / (4 * TYN__PI);
        }
    for (int r = 0; r < TYN_SUN_ISS_N_MU; r++) {
        double mu = TYN_SURF_MU0 * sinh(r / (double)out->mu_scale);
        for (int j = 0; j < TYN_SUN_ISS_N_CHI; j++) {
            double chi = TYN__PI * j / (TYN_SUN_ISS_N_CHI - 1), s = 0;
            for (int i = 0; i < N; i++) s += wp[i] * tyn_sun_slab_g(mu, cos(psi[i])) * lambert_azimuth(psi[i], chi);
            out->data[r * TYN_SUN_ISS_N_CHI + j] = (float)s;
        }
    }
    free(psi);
}

float tyn_sun_iss_value(const tyn_sun_iss_table *t, float chi, float mu)
{
    return bilinear(t->data, TYN_SUN_ISS_N_MU, TYN_SUN_ISS_N_CHI, asinhf(fmaxf(mu, 0.0f) / (float)TYN_SURF_MU0) * t->mu_scale,
                    chi / (float)TYN__PI * (TYN_SUN_ISS_N_CHI - 1));
}

/* int_{x0}^{x1} e^{-k (x - b0)} e^{-k l(x)} dx in closed form, l(x) the path from the point
 * x of the ray o + x u to the box's boundary towards the sun (unit w), [x0, x1] inside the
 * box: l is the least of three affine functions (one per axis), so the integral is a sum
 * of exponentials over the pieces where one of them is the least */
double tyn_sun_stretch(const tyn_medium *m, const double o[3], const double u[3], const double w[3], double k, double b0,
                       double x0, double x1)
{
    double A[3], B[3], cut[8];
    int na = 0, nc = 0;
    for (int i = 0; i < 3; i++) {
        if (w[i] == 0) continue;
        double f = w[i] > 0 ? m->bounds_max[i] : m->bounds_min[i];
        A[na] = (f - o[i]) / w[i];
        B[na] = -u[i] / w[i];
        na++;
    }
    cut[nc++] = x0;
    for (int i = 0; i < na; i++)
        for (int j = i + 1; j < na; j++)
            if (B[i] != B[j]) {
                double x = (A[j] - A[i]) / (B[i] - B[j]);
                if (x > x0 && x < x1) cut[nc++] = x;
            }
    cut[nc++] = x1;
    for (int i = 1; i < nc; i++) /* insertion sort: at most five */
        for (int j = i; j > 0 && cut[j - 1] > cut[j]; j--) { double t = cut[j]; cut[j] = cut[j - 1]; cut[j - 1] = t; }
    double total = 0;
    for (int p = 0; p + 1 < nc; p++) {
        double a = cut[p], b = cut[p + 1], mid = 0.5 * (a + b);
        if (!(b > a)) continue;
        int best = 0;
        for (int i = 1; i < na; i++)
            if (A[i] + B[i] * mid < A[best] + B[best] * mid) best = i;
        /* the piece is (f(a) - f(b)) / lam with f(a) = e^{ga} and f(b) = e^{ga - z}, both
         * at most 1: taken from its larger end, so that neither overflows where the other
         * underflows (lam < 0: the integrand grows along the piece) */
        double lam = k * (1 + B[best]), z = lam * (b - a), ga = -k * (a - b0 + fmax(A[best] + B[best] * a, 0.0));
        if (fabs(z) < 1e-9) total += exp(ga - 0.5 * z) * (b - a);
        else if (z > 0) total += exp(ga) * (-expm1(-z) / lam);
        else total += exp(ga - z) * (expm1(z) / lam);
    }
    return total;
}

/* the sun's integral along the ray o + s u through the box, from where it enters to
 * where it leaves, attenuated from its entry and times e^{k D}; 0 when it misses */
static double sun_through_box(const tyn_medium *m, const double o[3], const double u[3], const double w[3], double k,
                              double D)
{
    double lo, hi;
    tyn_medium_span(m, o, u, &lo, &hi);
    return hi > lo ? tyn_sun_stretch(m, o, u, w, k, lo + D, lo, hi) : 0.0;
}

/* the path from p to the box's boundary towards the sun (unit w), p inside */
static double sun_depth(const tyn_medium *m, const double p[3], const double w[3])
{
    double l = INFINITY;
    for (int i = 0; i < 3; i++)
        if (w[i] != 0) l = fmin(l, ((w[i] > 0 ? m->bounds_max[i] : m->bounds_min[i]) - p[i]) / w[i]);
    return fmax(l, 0.0);
}

/* the distance from p (inside) to the nearest face the sunlight enters through: whatever
 * reaches p from the box's sunlit haze has come at least that far through the medium, so
 * the ISS at p is at most of the order of e^{-k D} / k (the grid's scale) */
static double sun_face_distance(const tyn_medium *m, const double p[3], const double w[3])
{
    double l = INFINITY;
    for (int i = 0; i < 3; i++)
        if (w[i] != 0) l = fmin(l, w[i] > 0 ? m->bounds_max[i] - p[i] : p[i] - m->bounds_min[i]);
    return fmax(l, 0.0);
}

/* A correction grid over the medium's box (tyn_sun_iss_grid_build, tyn_point_iss_grid_build):
 * at every node p (dense towards the faces), for the six axis normals
 *   sum_j a_j max(0, w_j . n) / pi f(p, w_j)
 * and the three mixed degree 2 harmonics (model.h),
 * f per channel from the callback, over a spherical Fibonacci set w_j (a_j = 4 pi / dirs),
 * or, around a point light, a midpoint rule in the angle psi to the direction towards it
 * and the azimuth (a_j = sin psi dpsi dphi, which cancels the 1/psi peak of what arrives
 * from near the light: the uniform set missed it where a light is near a face). */
typedef void (*grid_fn)(const void *ctx, const double p[3], const double w[3], double out[3]);

void tyn_iss_grid_alloc(const tyn_medium *m, int max_nodes, tyn_iss_grid *g)
{
    double ext[3], span = 0;
    for (int i = 0; i < 3; i++) span = fmax(span, ext[i] = m->bounds_max[i] - m->bounds_min[i]);
    for (int i = 0; i < 3; i++) {
        int n = (int)lround(max_nodes * ext[i] / span);
        g->n[i] = n < 8 ? 8 : n > max_nodes ? max_nodes : n;
    }
    free(g->data);
    g->data = tyn__xcalloc((size_t)g->n[0] * g->n[1] * g->n[2] * TYN_ISS_GRID_FACES * 4, sizeof(float));
}

/* fills the z-slices first, first + step, ... of the allocated grid g */
static void grid_fill(const tyn_medium *m, int dirs, grid_fn fn, const void *ctx, const float *around,
                      tyn_iss_grid *g, int first, int step)
{
    double ext[3];
    for (int i = 0; i < 3; i++) ext[i] = m->bounds_max[i] - m->bounds_min[i];
    double (*dir)[3] = around ? NULL : tyn__xmalloc(sizeof *dir * (size_t)dirs);
    for (int j = 0; !around && j < dirs; j++) {
        double z = 1 - 2 * (j + 0.5) / dirs, r = sqrt(fmax(0.0, 1 - z * z)), f = 2.399963229728653 * j;
        dir[j][0] = r * cos(f); dir[j][1] = r * sin(f); dir[j][2] = z;
    }
    for (int z = first; z < g->n[2]; z += step)
        for (int y = 0; y < g->n[1]; y++)
            for (int x = 0; x < g->n[0]; x++) {
                int idx[3] = {x, y, z};
                double p[3], acc[TYN_ISS_GRID_FACES][3] = {{0}};
                /* nodes dense towards the faces (Chebyshev-Lobatto), where the corrections
                 * change fastest: at 0.5 - 0.5 cos(pi t), t uniform */
                for (int i = 0; i < 3; i++)
                    p[i] = m->bounds_min[i] + ext[i] * (0.5 - 0.5 * cos(TYN__PI * idx[i] / (g->n[i] - 1)));
                /* around a light: the frame (t, b, c) with c towards it */
                double c[3] = {0, 0, 1}, t[3] = {1, 0, 0}, b[3] = {0, 1, 0}, lc = 0;
                for (int i = 0; around && i < 3; i++) {
                    c[i] = around[i] - p[i];
                    lc += c[i] * c[i];
                }
                if (around && lc > 0) {
                    lc = sqrt(lc);
                    for (int i = 0; i < 3; i++) c[i] /= lc;
                    double a[3] = {fabs(c[0]) < 0.9 ? 1.0 : 0.0, fabs(c[0]) < 0.9 ? 0.0 : 1.0, 0};
                    t[0] = c[1] * a[2] - c[2] * a[1]; t[1] = c[2] * a[0] - c[0] * a[2]; t[2] = c[0] * a[1] - c[1] * a[0];
                    double lt = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
                    for (int i = 0; i < 3; i++) t[i] /= lt;
                    b[0] = c[1] * t[2] - c[2] * t[1]; b[1] = c[2] * t[0] - c[0] * t[2]; b[2] = c[0] * t[1] - c[1] * t[0];
                }
                int np = 16, na = dirs / np;
                for (int j = 0; j < dirs; j++) {
                    double d[3], w[3], wt = 4 * TYN__PI / dirs;
                    if (around) {
                        double psi = (j / na + 0.5) * TYN__PI / np, phi = (j % na + 0.5) * 2 * TYN__PI / na;
                        for (int i = 0; i < 3; i++)
                            w[i] = cos(psi) * c[i] + sin(psi) * (cos(phi) * t[i] + sin(phi) * b[i]);
                        wt = sin(psi) * (TYN__PI / np) * (2 * TYN__PI / na);
                    } else {
                        for (int i = 0; i < 3; i++) w[i] = dir[j][i];
                    }
                    fn(ctx, p, w, d);
                    for (int f = 0; f < 6; f++) {
                        double cn = (f & 1 ? -1.0 : 1.0) * w[f >> 1];
                        if (cn > 0)
                            for (int ch = 0; ch < 3; ch++) acc[f][ch] += wt * cn * d[ch];
                    }
                    for (int f = 0; f < 3; f++) { /* the degree 2 harmonics x y, y z, z x */
                        double q = 0.298416 * w[f] * w[(f + 1) % 3];
                        for (int ch = 0; ch < 3; ch++) acc[6 + f][ch] += wt * q * d[ch];
                    }
                }
                /* the Lambert cosine over pi */
                for (int f = 0; f < TYN_ISS_GRID_FACES; f++)
                    for (int ch = 0; ch < 3; ch++)
                        g->data[(((size_t)f * g->n[2] + z) * g->n[1] + y) * g->n[0] * 4 + (size_t)x * 4 + ch] =
                            (float)(acc[f][ch] / TYN__PI);
            }
    free(dir);
}

/* the grid at p for the unit normal n: trilinear per face, combined as model.h says */
static void grid_at(const tyn_iss_grid *g, const tyn_medium *m, const double p[3], const double n[3], double out[3])
{
    double f[3];
    int i0[3];
    for (int i = 0; i < 3; i++) {
        double e = m->bounds_max[i] - m->bounds_min[i], v = fmin(fmax((p[i] - m->bounds_min[i]) / e, 0.0), 1.0);
        double u = acos(1 - 2 * v) / TYN__PI * (g->n[i] - 1);
        i0[i] = (int)u < g->n[i] - 2 ? (int)u : g->n[i] - 2;
        f[i] = u - i0[i];
    }
    double v[TYN_ISS_GRID_FACES][3] = {{0}};
    for (int face = 0; face < TYN_ISS_GRID_FACES; face++)
        for (int q = 0; q < 8; q++) {
            int x = i0[0] + (q & 1), y = i0[1] + (q >> 1 & 1), z = i0[2] + (q >> 2);
            double wq = (q & 1 ? f[0] : 1 - f[0]) * (q >> 1 & 1 ? f[1] : 1 - f[1]) * (q >> 2 ? f[2] : 1 - f[2]);
            const float *d = &g->data[(((size_t)face * g->n[2] + z) * g->n[1] + y) * g->n[0] * 4 + (size_t)x * 4];
            for (int ch = 0; ch < 3; ch++) v[face][ch] += wq * d[ch];
        }
    for (int ch = 0; ch < 3; ch++) {
        out[ch] = 0;
        for (int a = 0; a < 3; a++)
            out[ch] += n[a] * n[a] * 0.5 * (v[2 * a][ch] + v[2 * a + 1][ch]) + n[a] * 0.5 * (v[2 * a][ch] - v[2 * a + 1][ch]) +
                       n[a] * n[(a + 1) % 3] * v[6 + a][ch];
    }
}

typedef struct sun_ctx { const tyn_medium *m; const double *w; const tyn_gamma_table *tab; } sun_ctx;

/* the box's arriving radiance minus the slab's, times the phase (per unit sigma_s E), over
 * e^{-k D} at p (sun_face_distance): the correction decays as fast as the sunlight into
 * the haze, by e^{-18} over a box 700 m tall in light haze, which a few nodes
 * interpolated linearly could not follow (2.7 % off at 300 m, 853 % and negative at
 * 700 m); the scaled value changes slowly between nodes */
static void sun_correction(const void *v, const double p[3], const double u[3], double out[3])
{
    const sun_ctx *c = v;
    const double *w = c->w;
    double cs = u[0] * w[0] + u[1] * w[1] + u[2] * w[2], lp = sun_depth(c->m, p, w), D = sun_face_distance(c->m, p, w);
    double ph = tyn_phase_table_eval(c->tab, (float)acos(fmax(-1.0, fmin(1.0, cs)))) / (4 * TYN__PI);
    for (int ch = 0; ch < 3; ch++) {
        double k = fmax(c->m->extinction[ch], 1e-20);
        if (ch > 0 && c->m->extinction[ch] == c->m->extinction[ch - 1]) { out[ch] = out[ch - 1]; continue; }
        out[ch] = ph * (sun_through_box(c->m, p, u, w, k, D) - exp(-k * (lp - D)) * tyn_sun_slab_g(k * lp, cs) / k);
    }
}

void tyn_sun_iss_grid_fill(const tyn_medium *m, const double w[3], const tyn_gamma_table *tab, tyn_iss_grid *g,
                           int first, int step)
{
    sun_ctx c = {m, w, tab};
    grid_fill(m, 1024, sun_correction, &c, NULL, g, first, step);
}

void tyn_sun_iss_grid_build(const tyn_medium *m, const double w[3], const tyn_gamma_table *tab, tyn_iss_grid *g)
{
    tyn_iss_grid_alloc(m, TYN_SUN_GRID_MAX, g);
    tyn_sun_iss_grid_fill(m, w, tab, g, 0, 1);
}

typedef struct point_ctx { const tyn_medium *m; const float *s; const tyn_gamma_table *tab; } point_ctx;

/* a point light's in-scattering integral beyond where the backward ray leaves the box
 * (what the unbounded surface tables count and the box does not hold), per channel */
static void point_beyond_box(const void *v, const double p[3], const double u[3], double out[3])
{
    const point_ctx *c = v;
    double lo, hi, a[3];
    tyn_medium_span(c->m, p, u, &lo, &hi); /* p inside: where the ray leaves */
    for (int i = 0; i < 3; i++) a[i] = c->s[i] - p[i];
    double t = a[0] * u[0] + a[1] * u[1] + a[2] * u[2];
    double cx = a[1] * u[2] - a[2] * u[1], cy = a[2] * u[0] - a[0] * u[2], cz = a[0] * u[1] - a[1] * u[0];
    double h = sqrt(cx * cx + cy * cy + cz * cz);
    for (int ch = 0; ch < 3; ch++) {
        if (ch > 0 && c->m->extinction[ch] == c->m->extinction[ch - 1]) { out[ch] = out[ch - 1]; continue; }
        out[ch] = tyn_dss_kernel(c->tab, (float)c->m->extinction[ch], (float)t, (float)h, (float)fmax(hi, 0.0), INFINITY);
    }
}

void tyn_point_iss_grid_fill(const tyn_medium *m, const float light[3], const tyn_gamma_table *tab, tyn_iss_grid *g,
                             int first, int step)
{
    point_ctx c = {m, light, tab};
    grid_fill(m, TYN_POINT_GRID_DIRS, point_beyond_box, &c, light, g, first, step);
}

void tyn_point_iss_grid_build(const tyn_medium *m, const float light[3], const tyn_gamma_table *tab, tyn_iss_grid *g)
{
    tyn_iss_grid_alloc(m, TYN_POINT_GRID_MAX, g);
    tyn_point_iss_grid_fill(m, light, tab, g, 0, 1);
}

void tyn_point_iss_correction_at(const tyn_iss_grid *g, const tyn_medium *m, const double p[3], const double n[3],
                                 double out[3])
{
    grid_at(g, m, p, n, out);
}

void tyn_iss_grid_release(tyn_iss_grid *g)
{
    free(g->data);
    g->data = NULL;
}

void tyn_sun_iss_at(const tyn_sun_iss_table *t, const tyn_iss_grid *g, const tyn_medium *m, const double w[3],
                    const double p[3], const double n[3], double out[3])
{
    double corr[3], c = n[0] * w[0] + n[1] * w[1] + n[2] * w[2], lp = sun_depth(m, p, w), D = sun_face_distance(m, p, w);
    grid_at(g, m, p, n, corr);
    for (int ch = 0; ch < 3; ch++) {
        double k = fmax(m->extinction[ch], 1e-20), mu = k * lp;
        /* the grid holds the correction over e^{-k D}; the sum is a radiance, >= 0 where
         * the interpolated correction overshoots the slab */
        out[ch] = fmax(0.0, exp(-mu) / k * tyn_sun_iss_value(t, (float)acos(fmax(-1.0, fmin(1.0, c))), (float)mu) +
                                exp(-k * D) * corr[ch]);
    }
}
