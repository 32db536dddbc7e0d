/* Sunlight in a medium that ends (docs/lights.md): the closed form of its in-scattering
 * along a ray through the box, its ISS over a slab (a table per phase function), and its
 * ISS correction grid over the box (grid.c's quadrature, the sun's integrand). */
#include <math.h>
#include <stdlib.h>

#include "model/internal.h"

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

float tyn_sun_iss_value(const tyn_sun_iss_table *t, float chi, float mu)
{
    return bilinear(t->data, TYN_SUN_ISS_N_MU, TYN_SUN_ISS_N_CHI, asinhf(fmaxf(mu, 0.0f) / (float)TYN_SURF_MU0) * t->mu_scale,
                    chi / (float)TYN__PI * (TYN_SUN_ISS_N_CHI - 1));
}

/* int_{x0}^{x1} e^{-k (x - b0)} e^{-k l(x)} dx in closed form, l(x) the path from the point
 * x of the ray o + x u to the box's boundary towards the sun (unit w), [x0, x1] inside the
 * box: l is the least of three affine functions (one per axis), so the integral is a sum
 * of exponentials over the pieces where one of them is the least */
/* tyn_sun_stretch, and with per_axis: each piece attenuated from b0 + D[a] instead of b0
 * and added to per_axis[a] as well, a the axis of the face nearest towards the sun along
 * it (the face the light there entered through) */
static double sun_stretch_core(const tyn_medium *m, const double o[3], const double u[3], const double w[3], double k,
                               double b0, double x0, double x1, const double D[3], double per_axis[3])
{
    double A[3], B[3], cut[8];
    int na = 0, nc = 0, axis[3];
    for (int i = 0; i < 3; i++) {
        if (w[i] == 0) continue;
        double f = w[i] > 0 ? m->bounds_max[i] : m->bounds_min[i];
        A[na] = (f - o[i]) / w[i];
        B[na] = -u[i] / w[i];
        axis[na++] = i;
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
        double from = per_axis ? b0 + D[axis[best]] : b0, piece;
        double lam = k * (1 + B[best]), z = lam * (b - a), ga = -k * (a - from + fmax(A[best] + B[best] * a, 0.0));
        if (fabs(z) < 1e-9) piece = exp(ga - 0.5 * z) * (b - a);
        else if (z > 0) piece = exp(ga) * (-expm1(-z) / lam);
        else piece = exp(ga - z) * (expm1(z) / lam);
        total += piece;
        if (per_axis) per_axis[axis[best]] += piece;
    }
    return total;
}

double tyn_sun_stretch(const tyn_medium *m, const double o[3], const double u[3], const double w[3], double k, double b0,
                       double x0, double x1)
{
    return sun_stretch_core(m, o, u, w, k, b0, x0, x1, NULL, NULL);
}

/* the sun's integral along the ray o + s u through the box, from where it enters to
 * where it leaves, attenuated from its entry, times e^{k D0}; with per_axis also split by
 * the axis of the face each stretch's light entered through, the part of axis a times
 * e^{k (D0 + D[a])} instead; 0 when it misses */
static double sun_through_box(const tyn_medium *m, const double o[3], const double u[3], const double w[3], double k,
                              double D0, const double D[3], double per_axis[3])
{
    double lo, hi;
    if (per_axis) per_axis[0] = per_axis[1] = per_axis[2] = 0;
    tyn_medium_span(m, o, u, &lo, &hi);
    return hi > lo ? sun_stretch_core(m, o, u, w, k, lo + D0, lo, hi, D, per_axis) : 0.0;
}

/* the path from p to the box's boundary towards the sun (unit w), p inside; *axis: that
 * face's axis */
static double sun_depth(const tyn_medium *m, const double p[3], const double w[3], int *axis)
{
    double l = INFINITY;
    for (int i = 0; i < 3; i++)
        if (w[i] != 0) {
            double li = ((w[i] > 0 ? m->bounds_max[i] : m->bounds_min[i]) - p[i]) / w[i];
            if (li < l) { l = li; *axis = i; }
        }
    return fmax(l, 0.0);
}

/* the distances from p to the box's faces the sunlight enters through, per axis (0 where
 * it enters through none on that axis) */
static void sun_face_distances(const tyn_medium *m, const double p[3], const double w[3], double d[3])
{
    for (int i = 0; i < 3; i++)
        d[i] = w[i] == 0 ? 0.0 : fmax(w[i] > 0 ? m->bounds_max[i] - p[i] : p[i] - m->bounds_min[i], 0.0);
}

/* one layer's scale at a point (inside) for extinction k, from its distances D to the
 * faces the sunlight enters through (sun_face_distances): e^{-k D} = sum over those faces
 * of e^{-k D[a]}: smooth where the nearest face changes (that face's term alone has a
 * kink where two are equally near: the middle of a 100 km box in haze of 1e-4 per metre,
 * 7 % dark); D as a distance, from the nearest face so that nothing underflows */
static double sun_scale_distance(const double D[3], const double w[3], double k)
{
    double lo = INFINITY, sum = 0;
    for (int i = 0; i < 3; i++)
        if (w[i] != 0) lo = fmin(lo, D[i]);
    if (!(lo < INFINITY)) return 0.0;
    for (int i = 0; i < 3; i++)
        if (w[i] != 0) sum += exp(-k * (D[i] - lo));
    return lo - log(sum) / k;
}

int tyn_sun_iss_grid_layers(const tyn_medium *m)
{
    double k = INFINITY, L = 0;
    for (int i = 0; i < 3; i++) {
        if (m->extinction[i] > 0) k = fmin(k, m->extinction[i]);
        L = fmax(L, m->bounds_max[i] - m->bounds_min[i]);
    }
    return k < INFINITY && 2.0 * TYN_SUN_SKIN / k <= L ? TYN_SUN_GRID_LAYERS : 1;
}

/* the slab's weight in the box's ISS for extinction k: min(1, 2 k L), L the box's largest
 * extent. The slab (a half-space below the face the light enters through) holds haze to
 * infinity where the box ends, of the order of 1/k, while the box holds of the order of
 * L: in an optically thin box (a centimetre of haze of 1e-4 per metre) the grid's
 * correction would have to cancel all but 1e-11 of the slab's term (GL was 1500 times too
 * bright in the shade), and its nine harmonics cannot follow the slab's lobe. Weighted
 * so, both terms stay of the order of the ISS; whole from k L = 1/2 on (a room 8 m wide
 * in haze of 0.12 per metre has k L = 0.96, any haze layer far more). */
static double sun_slab_weight(const tyn_medium *m, double k)
{
    double L = 0;
    for (int i = 0; i < 3; i++) L = fmax(L, m->bounds_max[i] - m->bounds_min[i]);
    return fmin(1.0, 2 * k * L);
}

typedef struct sun_ctx { const tyn_medium *m; const double *w; const tyn_gamma_table *tab; int layers; } sun_ctx;

/* the box's arriving radiance minus the slab's, times the phase (per unit sigma_s E), in
 * layers by the axis of the face the light entered through (the slab's: p's), each over
 * e^{-k d} of that face at p: whatever reaches p through a face has crossed at least its
 * distance of haze, so the layer decays as fast as the sunlight into the haze from that
 * face, by e^{-18} over a box 700 m tall in light haze, which a few nodes interpolated
 * linearly could not follow (2.7 % off at 300 m, 853 % and negative at 700 m); scaled,
 * it changes slowly between nodes. One scale for the sum of the faces' parts had a kink
 * where two faces are equally near (the middle of a 100 km box in haze of 1e-4 per metre,
 * 7 % dark), or, smooth, could not follow the sum's parts that decay from different faces
 * with different factors (the floor deep in a 100 m box of k = 1: 0.8 to 1.45) */
static void sun_correction(const void *v, const double p[3], const double u[3], double (*out)[3])
{
    const sun_ctx *c = v;
    const double *w = c->w;
    int entry = 0;
    double cs = u[0] * w[0] + u[1] * w[1] + u[2] * w[2], lp = sun_depth(c->m, p, w, &entry), D[3], part[3];
    double ph = tyn_phase_table_eval(c->tab, (float)acos(fmax(-1.0, fmin(1.0, cs)))) / (4 * TYN__PI);
    sun_face_distances(c->m, p, w, D);
    for (int ch = 0; ch < 3; ch++) {
        double k = fmax(c->m->extinction[ch], 1e-20);
        if (ch > 0 && c->m->extinction[ch] == c->m->extinction[ch - 1]) {
            for (int l = 0; l < c->layers; l++) out[l][ch] = out[l][ch - 1];
            continue;
        }
        if (c->layers == 1) { /* all faces in one layer, over the sum of their terms */
            double Ds = sun_scale_distance(D, w, k);
            double slab = sun_slab_weight(c->m, k) * exp(-k * (lp - Ds)) * tyn_sun_slab_g(k * lp, cs) / k;
            out[0][ch] = ph * (sun_through_box(c->m, p, u, w, k, Ds, NULL, NULL) - slab);
            continue;
        }
        sun_through_box(c->m, p, u, w, k, 0.0, D, part);
        double slab = sun_slab_weight(c->m, k) * exp(-k * (lp - D[entry])) * tyn_sun_slab_g(k * lp, cs) / k;
        for (int l = 0; l < TYN_SUN_GRID_LAYERS; l++) out[l][ch] = ph * (part[l] - (l == entry ? slab : 0.0));
    }
}

void tyn_sun_iss_grid_fill(const tyn_medium *m, const double w[3], const tyn_gamma_table *tab, tyn_iss_grid *g,
                           int first, int step)
{
    sun_ctx c = {m, w, tab, g->layers};
    tyn__iss_grid_fill(m, 1024, sun_correction, &c, NULL, g, first, step);
}

void tyn_sun_iss_grid_build(const tyn_medium *m, const double w[3], const tyn_gamma_table *tab, tyn_iss_grid *g)
{
    tyn_iss_grid_alloc(m, TYN_SUN_GRID_MAX, tyn_sun_iss_grid_layers(m), g);
    tyn_sun_iss_grid_fill(m, w, tab, g, 0, 1);
}

void tyn_sun_iss_at(const tyn_sun_iss_table *t, const tyn_iss_grid *g, const tyn_medium *m, const double w[3],
                    const double p[3], const double n[3], double out[3])
{
    int entry = 0;
    double corr[TYN_SUN_GRID_LAYERS][3], c = n[0] * w[0] + n[1] * w[1] + n[2] * w[2], lp = sun_depth(m, p, w, &entry), D[3];
    sun_face_distances(m, p, w, D);
    for (int l = 0; l < g->layers; l++) tyn__iss_grid_at(g, m, p, n, l, corr[l]);
    for (int ch = 0; ch < 3; ch++) {
        double k = fmax(m->extinction[ch], 1e-20), mu = k * lp, sum = 0;
        double slab = exp(-mu) / k * tyn_sun_iss_value(t, (float)acos(fmax(-1.0, fmin(1.0, c))), (float)mu);
        /* each layer holds its part over e^{-k d} of its face (one layer: over the sum of
         * the faces' terms); the sum is a radiance, >= 0 where the interpolated correction
         * overshoots the slab */
        if (g->layers == 1) sum = exp(-k * sun_scale_distance(D, w, k)) * corr[0][ch];
        else
            for (int l = 0; l < g->layers; l++)
                if (w[l] != 0) sum += exp(-k * D[l]) * corr[l][ch];
        out[ch] = fmax(0.0, sun_slab_weight(m, k) * slab + sum);
    }
}
