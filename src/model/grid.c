/* The ISS correction grids over the box of a medium that ends (model.h): the nodes, the
 * quadrature over directions at each node, the lookup for a normal; a point light's
 * integrand here, the sun's in sun.c. */
#include <math.h>
#include <stdlib.h>

#include "model/internal.h"

/* A correction grid over the medium's box (tyn_sun_iss_grid_build, tyn_point_iss_grid_build):
 * at every node p (dense towards the faces), for the six axis normals
 *   sum_j a_j max(0, w_j . n) / pi f(p, w_j)
 * and the three mixed degree 2 harmonics (model.h),
 * f per channel from the callback, over a spherical Fibonacci set w_j (a_j = 4 pi / dirs),
 * or, around a point light, a midpoint rule in the angle psi to the direction towards it
 * and the azimuth (a_j = sin psi dpsi dphi, which cancels the 1/psi peak of what arrives
 * from near the light: the uniform set missed it where a light is near a face). */

void tyn_iss_grid_alloc(const tyn_medium *m, int max_nodes, int layers, tyn_iss_grid *g)
{
    g->layers = layers;
    double ext[3], span = 0;
    for (int i = 0; i < 3; i++) span = fmax(span, ext[i] = m->bounds_max[i] - m->bounds_min[i]);
    for (int i = 0; i < 3; i++) {
        int n = (int)lround(max_nodes * ext[i] / span);
        g->n[i] = n < 8 ? 8 : n > max_nodes ? max_nodes : n;
    }
    free(g->data);
    g->data = tyn__xcalloc((size_t)layers * g->n[0] * g->n[1] * g->n[2] * TYN_ISS_GRID_FACES * 4, sizeof(float));
}

/* fills the z-slices first, first + step, ... of the allocated grid g */
void tyn__iss_grid_fill(const tyn_medium *m, int dirs, tyn__grid_fn fn, const void *ctx, const float *around,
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
                int idx[3] = {x, y, z}, L = g->layers;
                double p[3], acc[TYN_SUN_GRID_LAYERS][TYN_ISS_GRID_FACES][3] = {{{0}}};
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
                    double d[TYN_SUN_GRID_LAYERS][3] = {{0}}, w[3], wt = 4 * TYN__PI / dirs;
                    if (around) {
                        double psi = (j / na + 0.5) * TYN__PI / np, phi = (j % na + 0.5) * 2 * TYN__PI / na;
                        for (int i = 0; i < 3; i++)
                            w[i] = cos(psi) * c[i] + sin(psi) * (cos(phi) * t[i] + sin(phi) * b[i]);
                        wt = sin(psi) * (TYN__PI / np) * (2 * TYN__PI / na);
                    } else {
                        for (int i = 0; i < 3; i++) w[i] = dir[j][i];
                    }
                    fn(ctx, p, w, d);
                    for (int l = 0; l < L; l++) {
                        for (int f = 0; f < 6; f++) {
                            double cn = (f & 1 ? -1.0 : 1.0) * w[f >> 1];
                            if (cn > 0)
                                for (int ch = 0; ch < 3; ch++) acc[l][f][ch] += wt * cn * d[l][ch];
                        }
                        for (int f = 0; f < 3; f++) { /* the degree 2 harmonics x y, y z, z x */
                            double q = 0.298416 * w[f] * w[(f + 1) % 3];
                            for (int ch = 0; ch < 3; ch++) acc[l][6 + f][ch] += wt * q * d[l][ch];
                        }
                    }
                }
                /* the Lambert cosine over pi */
                for (int l = 0; l < L; l++)
                    for (int f = 0; f < TYN_ISS_GRID_FACES; f++)
                        for (int ch = 0; ch < 3; ch++)
                            g->data[((((size_t)l * TYN_ISS_GRID_FACES + f) * g->n[2] + z) * g->n[1] + y) * g->n[0] * 4 +
                                    (size_t)x * 4 + ch] = (float)(acc[l][f][ch] / TYN__PI);
            }
    free(dir);
}

/* the grid's layer at p for the unit normal n: trilinear per face, combined as model.h says */
void tyn__iss_grid_at(const tyn_iss_grid *g, const tyn_medium *m, const double p[3], const double n[3], int layer,
                      double out[3])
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
            const float *d =
                &g->data[((((size_t)layer * TYN_ISS_GRID_FACES + face) * g->n[2] + z) * g->n[1] + y) * g->n[0] * 4 +
                         (size_t)x * 4];
            for (int ch = 0; ch < 3; ch++) v[face][ch] += wq * d[ch];
        }
    for (int ch = 0; ch < 3; ch++) {
        out[ch] = 0;
        for (int a = 0; a < 3; a++)
            out[ch] += n[a] * n[a] * 0.5 * (v[2 * a][ch] + v[2 * a + 1][ch]) + n[a] * 0.5 * (v[2 * a][ch] - v[2 * a + 1][ch]) +
                       n[a] * n[(a + 1) % 3] * v[6 + a][ch];
    }
}

typedef struct point_ctx { const tyn_medium *m; const float *s; const tyn_gamma_table *tab; } point_ctx;

/* a point light's in-scattering integral beyond where the backward ray leaves the box
 * (what the unbounded surface tables count and the box does not hold), per channel */
static void point_beyond_box(const void *v, const double p[3], const double u[3], double (*layers)[3])
{
    double *out = layers[0];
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
    tyn__iss_grid_fill(m, TYN_POINT_GRID_DIRS, point_beyond_box, &c, light, g, first, step);
}

void tyn_point_iss_grid_build(const tyn_medium *m, const float light[3], const tyn_gamma_table *tab, tyn_iss_grid *g)
{
    tyn_iss_grid_alloc(m, TYN_POINT_GRID_MAX, 1, g);
    tyn_point_iss_grid_fill(m, light, tab, g, 0, 1);
}

void tyn_point_iss_correction_at(const tyn_iss_grid *g, const tyn_medium *m, const double p[3], const double n[3],
                                 double out[3])
{
    tyn__iss_grid_at(g, m, p, n, 0, out);
}

void tyn_iss_grid_release(tyn_iss_grid *g)
{
    free(g->data);
    g->data = NULL;
}
