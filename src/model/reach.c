/* A positional light's reach (docs/light-reach.md): the radius outside which what the
 * light adds to any pixel is at most a stated radiance, from bounds on the in-scattering
 * of a view ray's parts outside the sphere, a surface's direct light and its ISS. */
#include <math.h>
#include <stdlib.h>

#include "model/internal.h"

enum { REACH_SAMPLES = 4096 };
#define REACH_S0 1e-4
#define REACH_S_STEP 1.02
/* the trapezoid sums below undercount a peak between samples by far less than this */
#define REACH_MARGIN 1.05

tyn_reach_phase tyn_reach_phase_of(const tyn_phase *phase)
{
    /* F: the cumulative integral of p over theta, by the trapezoid rule */
    double *F = malloc(sizeof(double) * (REACH_SAMPLES + 1));
    double dt = TYN__PI / REACH_SAMPLES, prev = tyn_phase_eval(phase, 0.0), pmax = prev;
    F[0] = 0;
    for (int j = 1; j <= REACH_SAMPLES; j++) {
        double p = tyn_phase_eval(phase, j * dt);
        if (p > pmax) pmax = p;
        F[j] = F[j - 1] + 0.5 * (prev + p) * dt;
        prev = p;
    }
    /* s -> 0: 2 W(asin s) / s -> 2 p_max; below REACH_S0, asin(s) / s < 1.0001 */
    double total = F[REACH_SAMPLES], c = fmax(total, 2 * pmax * 1.0001);
    for (double s_lo = REACH_S0; s_lo < 1; s_lo *= REACH_S_STEP) {
        /* for s in [s_lo, s_hi]: 2 W(asin s) / s <= 2 W(asin s_hi) / s_lo (W grows with its width) */
        double s_hi = fmin(1.0, s_lo * REACH_S_STEP), w = asin(s_hi);
        /* a window w wide, anywhere, lies in ceil(w / dt) + 1 whole cells, and holds at most
         * p_max w */
        int cells = (int)ceil(w / dt) + 1;
        if (cells > REACH_SAMPLES) cells = REACH_SAMPLES;
        double most = 0;
        for (int j = 0; j + cells <= REACH_SAMPLES; j++)
            if (F[j + cells] - F[j] > most) most = F[j + cells] - F[j];
        most = fmin(most, pmax * w);
        if (2 * most / s_lo > c) c = 2 * most / s_lo;
    }
    free(F);
    return (tyn_reach_phase){.ray = REACH_MARGIN * c, .total = REACH_MARGIN * total};
}

tyn_reach tyn_reach_of(const tyn_reach_phase *ph, const tyn_medium *m, bool iss, double brdf_max,
                       const float position[3], const float intensity[3])
{
    tyn_reach r = {.ray_within = INFINITY};
    if (m && m->bounded) { /* the box's corner farthest from the light */
        double far2 = 0;
        for (int i = 0; i < 3; i++) {
            double d = fmax(fabs(m->bounds_min[i] - position[i]), fabs(m->bounds_max[i] - position[i]));
            far2 += d * d;
        }
        r.ray_within = sqrt(far2);
    }
    for (int c = 0; c < 3; c++) {
        double I = intensity[c] > 0 ? intensity[c] : 0;
        r.surface[c] = brdf_max * I;
        if (!m) continue;
        double ks = m->albedo[c] * m->extinction[c];
        r.k[c] = m->bounded ? 0.0 : m->extinction[c]; /* clear air outside a box attenuates nothing */
        r.ray[c] = ks * I * ph->ray;
        r.iss[c] = iss ? brdf_max * 2 * TYN__PI * TYN__PI * ks * I * ph->total : 0.0;
    }
    return r;
}

double tyn_reach_bound(const tyn_reach *r, double radius, double eye_distance)
{
    double most = 0;
    for (int c = 0; c < 3; c++) {
        double a = (radius < r->ray_within ? r->ray[c] : 0.0) + r->iss[c];
        double v = exp(-r->k[c] * fmax(radius, eye_distance)) * (a / radius + r->surface[c] / (radius * radius));
        if (v > most) most = v;
    }
    return most;
}

double tyn_reach_radius(const tyn_reach *r, double eye_distance, double eps)
{
    if (!(eps > 0) || !isfinite(eps)) return INFINITY;
    double lo = 1e-9, hi = 1e9;
    if (tyn_reach_bound(r, hi, eye_distance) > eps) return INFINITY;
    if (tyn_reach_bound(r, lo, eye_distance) <= eps) return lo;
    for (int i = 0; i < 80; i++) { /* geometric bisection: the bound falls with the radius */
        double mid = sqrt(lo * hi);
        if (tyn_reach_bound(r, mid, eye_distance) <= eps) hi = mid;
        else lo = mid;
    }
    return hi;
}
