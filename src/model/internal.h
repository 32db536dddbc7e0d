/* Private helpers of the model's files (tyn__ prefix): quadrature rules and table lookups;
 * what every layer shares is base/base.h. */
#ifndef TYN_MODEL_INTERNAL_H
#define TYN_MODEL_INTERNAL_H

#include "tyndall/model.h"

#include "base/base.h"

/* Gauss-Legendre nodes and weights on [0, 1] for n = 4, 6, 8, 12. */
const double *tyn__gauss_nodes(int n);
const double *tyn__gauss_weights(int n);

/* Adaptive Gauss-Kronrod (7-15) on [a, b] with a list of breakpoints. */
typedef double (*tyn__integrand)(double x, void *ctx);
tyn_quad_result tyn__integrate(tyn__integrand f, void *ctx, const double *points, int npoints,
                               double rel_tol, double abs_tol, int max_intervals);

/* Catmull-Rom weights of the 4 samples around a fractional position w in [0, 1). */
void tyn__catmull_rom(float w, float out[4]);
/* Bicubic (Catmull-Rom) lookup of a row-major nrow x ncol float layer at fractional
 * (row, column), from 4 x 4 samples with linear ghost samples past the edges; >= 0. */
float tyn__table_cubic(const float *layer, int nrow, int ncol, float fr, float fc);

/* The quadrature over the polar angle psi from the light direction that the surface
 * tables use (log-spaced cells near 0, uniform above; Gauss-Legendre 4 per cell). */
int tyn__psi_quadrature(const double **nodes, const double **weights);

/* grid.c: a correction grid's quadrature (the comment above tyn_iss_grid_alloc): fn gives
 * the integrand per channel at node p for the unit direction w; around: a point light's
 * position (a midpoint rule around it), or NULL (a spherical Fibonacci set of dirs);
 * fills the z-slices first, first + step, ...; and its value at p for the unit normal n */
typedef void (*tyn__grid_fn)(const void *ctx, const double p[3], const double w[3], double (*out)[3]);
void tyn__iss_grid_fill(const tyn_medium *m, int dirs, tyn__grid_fn fn, const void *ctx, const float *around,
                        tyn_iss_grid *g, int first, int step);
void tyn__iss_grid_at(const tyn_iss_grid *g, const tyn_medium *m, const double p[3], const double n[3], int layer,
                      double out[3]);

#endif
