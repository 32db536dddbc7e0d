/* Surface tables: indirect single scattering onto Lambertian and Phong surfaces.
 *
 * With directions around the light direction (polar psi, azimuth phi), the radiance
 * in-scattered along psi towards P depends on psi alone, and it is
 *   k_s I / (4 pi l) E(mu, psi) / sin(psi),  E e^{mu} = sin(psi) K(mu, t=cos psi, h=sin psi)
 * (the ray kernel of dss.c with the light at distance 1). The azimuthal integral of the
 * BRDF lobe, W(psi, phi'), does not depend on the phase function, so a table entry is
 * the 1D integral  G(mu, phi') = int_0^pi E(mu, psi) W(psi, phi') dpsi. */
#include "internal.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#define N_LOG_CELLS 16     /* psi in [1e-6, PSI_SPLIT], geometric */
#define N_LIN_CELLS 256    /* psi in [PSI_SPLIT, pi], uniform */
#define PSI_SPLIT 0.02
#define N_PSI ((N_LOG_CELLS + N_LIN_CELLS) * 4)

static double psi_node[N_PSI], psi_weight[N_PSI];
static float *kernel; /* [N_PSI][SURF_LAYERS][N_PHI] */
static pthread_once_t kernel_once = PTHREAD_ONCE_INIT, psi_once = PTHREAD_ONCE_INIT;

static double table_mu(int i)
{
    return TYN_SURF_MU0 * sinh(asinh(TYN_SURF_MU_MAX / TYN_SURF_MU0) * i / (TYN_SURF_N_MU - 1));
}

static double table_phi(int j)
{
    double u = (double)j / (TYN_SURF_N_PHI - 1);
    return TYN__PI * u * u;
}

/* the Phong exponent of layer 1 + e */
static double layer_exponent(int e) { return pow(2.0, 0.5 * e); }

/* The azimuthal integrals  int_0^{2pi} max(0, a + b cos phi)^r dphi  for every layer
 * exponent r_e = 2^(e/2) at once, by a graded composite Gauss-Legendre rule (the lobe
 * peaks at phi = 0). Powers come from v and v^sqrt(2) by repeated squaring. */
static void lobe_azimuths(double a, double b, double out[TYN_PHONG_COUNT])
{
    for (int e = 0; e < TYN_PHONG_COUNT; e++) out[e] = 0.0;
    if (a + b <= 0.0) return;
    double phimax = a >= b ? TYN__PI : acos(-a / b);
    static const double edges[] = {0.0, 1.0 / 32, 1.0 / 16, 1.0 / 8, 1.0 / 4, 1.0 / 2, 1.0};
    const double *x = tyn__gauss_nodes(12), *w = tyn__gauss_weights(12);
    for (int p = 0; p < 6; p++) {
        double lo = edges[p] * phimax, hi = edges[p + 1] * phimax;
        for (int q = 0; q < 12; q++) {
            double v = a + b * cos(lo + (hi - lo) * x[q]);
            if (!(v > 0.0)) continue;
            double wq = w[q] * (hi - lo), pe = v, po = exp(1.4142135623730951 * log(v));
            for (int e = 0; e < TYN_PHONG_COUNT; e += 2) {
                out[e] += wq * pe;
                if (e + 1 < TYN_PHONG_COUNT) out[e + 1] += wq * po;
                pe *= pe;
                po *= po;
            }
        }
    }
    for (int e = 0; e < TYN_PHONG_COUNT; e++) out[e] *= 2.0;
}

static void build_psi(void)
{
    const double *x = tyn__gauss_nodes(4), *w = tyn__gauss_weights(4);
    int n = 0;
    for (int c = 0; c < N_LOG_CELLS + N_LIN_CELLS; c++) {
        double lo, hi;
        if (c < N_LOG_CELLS) {
            double l0 = log(1e-6), l1 = log(PSI_SPLIT);
            lo = c == 0 ? 0.0 : exp(l0 + (l1 - l0) * c / N_LOG_CELLS);
            hi = exp(l0 + (l1 - l0) * (c + 1) / N_LOG_CELLS);
        } else {
            int k = c - N_LOG_CELLS;
            lo = PSI_SPLIT + (TYN__PI - PSI_SPLIT) * k / N_LIN_CELLS;
            hi = PSI_SPLIT + (TYN__PI - PSI_SPLIT) * (k + 1) / N_LIN_CELLS;
        }
        for (int q = 0; q < 4; q++, n++) {
            psi_node[n] = lo + (hi - lo) * x[q];
            psi_weight[n] = (hi - lo) * w[q];
        }
    }
}

static void build_kernel(void)
{
    pthread_once(&psi_once, build_psi);
    kernel = tyn__xmalloc(sizeof(float) * (size_t)N_PSI * TYN_SURF_LAYERS * TYN_SURF_N_PHI);
    for (int k = 0; k < N_PSI; k++) {
        double cp = cos(psi_node[k]), sp = sin(psi_node[k]);
        for (int j = 0; j < TYN_SURF_N_PHI; j++) {
            double phi = table_phi(j);
            double a = cp * cos(phi), b = sp * sin(phi);
            float *row = kernel + ((size_t)k * TYN_SURF_LAYERS) * TYN_SURF_N_PHI + j;
            /* Lambert: clamped cosine, closed form */
            double lam;
            if (a >= b) lam = 2.0 * TYN__PI * a;
            else if (a <= -b) lam = 0.0;
            else lam = 2.0 * (a * acos(-a / b) + sqrt(b * b - a * a));
            row[0] = (float)lam;
            double az[TYN_PHONG_COUNT];
            lobe_azimuths(a, b, az);
            for (int e = 0; e < TYN_PHONG_COUNT; e++) {
                double r = layer_exponent(e);
                row[(size_t)(1 + e) * TYN_SURF_N_PHI] = (float)((r + 1.0) / (2.0 * TYN__PI) * az[e]);
            }
        }
    }
}

int tyn__psi_quadrature(const double **nodes, const double **weights)
{
    pthread_once(&psi_once, build_psi);
    *nodes = psi_node;
    *weights = psi_weight;
    return N_PSI;
}

bool tyn_surface_build(const tyn_gamma_table *gamma, tyn_surface_tables *out, tyn_error *err)
{
    memset(out, 0, sizeof *out);
    if (!gamma || !gamma->data) { tyn__set_error(err, "surface tables: no gamma table"); return false; }
    pthread_once(&kernel_once, build_kernel);
    double t0 = tyn__now_seconds();
    const int NM = TYN_SURF_N_MU, NP = TYN_SURF_N_PHI, NLY = TYN_SURF_LAYERS;
    out->n_mu = NM;
    out->n_phi = NP;
    out->n_layers = NLY;
    out->mu_scale = (float)((NM - 1) / asinh(TYN_SURF_MU_MAX / TYN_SURF_MU0));
    out->data = tyn__xmalloc(sizeof(float) * (size_t)NLY * NM * NP);
    double *acc = tyn__xmalloc(sizeof(double) * (size_t)NLY * NP);
    for (int i = 0; i < NM; i++) {
        double mu = table_mu(i);
        memset(acc, 0, sizeof(double) * (size_t)NLY * NP);
        for (int k = 0; k < N_PSI; k++) {
            double psi = psi_node[k];
            double e = sin(psi) * tyn_dss_kernel_scaled(gamma, (float)mu, (float)cos(psi), (float)sin(psi), 0.0f, INFINITY);
            double we = psi_weight[k] * e;
            const float *kr = kernel + (size_t)k * NLY * NP;
            for (int m = 0; m < NLY * NP; m++) acc[m] += we * kr[m];
        }
        for (int l = 0; l < NLY; l++)
            for (int j = 0; j < NP; j++)
                out->data[((size_t)l * NM + i) * NP + j] = (float)(acc[(size_t)l * NP + j] * (1.0 + mu));
    }
    free(acc);
    out->build_seconds = tyn__now_seconds() - t0;
    return true;
}

void tyn_surface_release(tyn_surface_tables *tab)
{
    if (!tab) return;
    free(tab->data);
    memset(tab, 0, sizeof *tab);
}

size_t tyn_surface_bytes(const tyn_surface_tables *tab)
{
    return sizeof(float) * (size_t)tab->n_layers * tab->n_mu * tab->n_phi;
}

/* (mu, phi) to a layer's fractional row and column */
static void surf_coords(const tyn_surface_tables *tab, float mu, float phi, float *fr, float *fc)
{
    *fr = asinhf(mu * (float)(1.0 / TYN_SURF_MU0)) * tab->mu_scale;
    *fc = sqrtf(fmaxf(phi, 0.0f) * (1.0f / TYN__PI_F)) * (float)(tab->n_phi - 1);
}

/* the bicubic lookup in one layer (n_mu x n_phi floats) */
static float layer_lookup(const tyn_surface_tables *tab, const float *layer, float mu, float phi)
{
    float fr, fc;
    surf_coords(tab, mu, phi, &fr, &fc);
    return tyn__table_cubic(layer, tab->n_mu, tab->n_phi, fr, fc);
}

static float surf_lookup(const tyn_surface_tables *tab, int layer, float mu, float phi)
{
    return layer_lookup(tab, tab->data + (size_t)layer * tab->n_mu * tab->n_phi, mu, phi);
}

static float unscale(float gs, float mu)
{
    if (!(mu < (float)TYN_SURF_MU_MAX)) return 0.0f;
    return gs * expf(-mu) / (1.0f + mu);
}

float tyn_surface_lambert(const tyn_surface_tables *tab, float mu, float phi)
{
    if (!(mu >= 0.0f)) mu = 0.0f;
    return unscale(surf_lookup(tab, 0, mu, phi), mu);
}

/* the four exponent layers tyn_surface_phong combines for this exponent and their weights
 * (Catmull-Rom in log2 r; a ghost layer past either end is the linear extrapolation of the
 * two beside it, folded into their weights): layers 1 + e[i], weights w[i] */
static void phong_weights(float exponent, int e[4], float w[4])
{
    float l = 2.0f * log2f(fminf(fmaxf(exponent, 1.0f), 256.0f)); /* layers at r = 2^(e/2) */
    if (!(l >= 0.0f)) l = 0.0f;
    int l0 = (int)l;
    if (l0 > TYN_PHONG_COUNT - 2) l0 = TYN_PHONG_COUNT - 2;
    float cr[4];
    tyn__catmull_rom(l - (float)l0, cr);
    for (int i = 0; i < 4; i++) { e[i] = l0 - 1 + i; w[i] = cr[i]; }
    if (l0 == 0) { e[0] = 0; w[1] += 2.0f * w[0]; w[2] -= w[0]; w[0] = 0.0f; }
    if (l0 + 2 > TYN_PHONG_COUNT - 1) { e[3] = TYN_PHONG_COUNT - 1; w[2] += 2.0f * w[3]; w[1] -= w[3]; w[3] = 0.0f; }
}

void tyn_surface_phong_layer(const tyn_surface_tables *tab, float exponent, float *out)
{
    int e[4];
    float w[4];
    phong_weights(exponent, e, w);
    size_t n = (size_t)tab->n_mu * tab->n_phi;
    const float *src[4];
    for (int i = 0; i < 4; i++) src[i] = tab->data + (size_t)(1 + e[i]) * n;
    for (size_t k = 0; k < n; k++)
        out[k] = w[0] * src[0][k] + w[1] * src[1][k] + w[2] * src[2][k] + w[3] * src[3][k];
}

float tyn_surface_phong_at(const tyn_surface_tables *tab, const float *layer, float mu, float phi_r)
{
    if (!(mu >= 0.0f)) mu = 0.0f;
    return unscale(layer_lookup(tab, layer, mu, phi_r), mu);
}

void tyn_surface_resample(const tyn_surface_tables *tab, const float *layer, float *out)
{
    int rows = TYN_SURF_FINE_ROWS(tab), cols = TYN_SURF_FINE_COLS(tab);
    for (int i = 0; i < rows; i++)
        for (int j = 0; j < cols; j++)
            out[(size_t)i * cols + j] = tyn__table_cubic(layer, tab->n_mu, tab->n_phi, (float)i / TYN_SURF_FINE,
                                                         (float)j / TYN_SURF_FINE);
}

float tyn_surface_resampled_at(const tyn_surface_tables *tab, const float *fine, float mu, float phi)
{
    if (!(mu >= 0.0f)) mu = 0.0f;
    int rows = TYN_SURF_FINE_ROWS(tab), cols = TYN_SURF_FINE_COLS(tab);
    float fr, fc;
    surf_coords(tab, mu, phi, &fr, &fc);
    fr *= TYN_SURF_FINE;
    fc *= TYN_SURF_FINE;
    /* bilinear, as a GL_LINEAR fetch with clamp-to-edge does it */
    fr = fminf(fmaxf(fr, 0.0f), (float)(rows - 1));
    fc = fminf(fmaxf(fc, 0.0f), (float)(cols - 1));
    int r0 = (int)fr, c0 = (int)fc;
    if (r0 > rows - 2) r0 = rows - 2;
    if (c0 > cols - 2) c0 = cols - 2;
    float a = fr - (float)r0, b = fc - (float)c0;
    const float *p = fine + (size_t)r0 * cols + c0;
    float top = p[0] + (p[1] - p[0]) * b, bottom = p[cols] + (p[cols + 1] - p[cols]) * b;
    return unscale(top + (bottom - top) * a, mu);
}

float tyn_surface_phong(const tyn_surface_tables *tab, float exponent, float mu, float phi_r)
{
    if (!(mu >= 0.0f)) mu = 0.0f;
    /* Catmull-Rom across the exponent layers, linear ghost layers past the ends */
    int e[4];
    float w[4], g = 0.0f;
    phong_weights(exponent, e, w);
    for (int i = 0; i < 4; i++)
        if (w[i] != 0.0f) g += w[i] * surf_lookup(tab, 1 + e[i], mu, phi_r);
    return unscale(fmaxf(g, 0.0f), mu);
}
