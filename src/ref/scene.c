/* The reference renderer's scenes: Embree's (what camera rays see, what shadow rays
 * test), visibility, the lit intervals of a ray, the medium's box and the sun's
 * in-scattering along a ray (docs/reference-renderer.md). */
#include "ref/internal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ---------------------------------------------------------------------------------- */

void tyn__ref_mat_point(const float m[16], const float p[3], float o[3])
{
    for (int c = 0; c < 3; c++) o[c] = m[c] * p[0] + m[4 + c] * p[1] + m[8 + c] * p[2] + m[12 + c];
}

/* a normal through the normal matrix nm (tyn__normal_matrix), renormalised */
void tyn__ref_mat_normal(const float nm[9], const float n[3], float o[3])
{
    double r[3], l = 0;
    for (int i = 0; i < 3; i++) {
        r[i] = (double)nm[i] * n[0] + (double)nm[3 + i] * n[1] + (double)nm[6 + i] * n[2];
        l += r[i] * r[i];
    }
    l = sqrt(l);
    for (int i = 0; i < 3; i++) o[i] = l > 0 ? (float)(r[i] / l) : 0.0f;
}

void tyn_ref_camera_ray(const tyn_scene *s, int width, int height, double px, double py, float origin[3], float dir[3])
{
    double f[3], r[3], u[3];
    tyn_camera_basis(&s->camera, f, r, u);
    double th = tan(0.5 * s->camera.fov_y * TYN__PI / 180.0), aspect = (double)width / height;
    double x = (px / width * 2.0 - 1.0) * th * aspect, y = (1.0 - py / height * 2.0) * th, d[3], l = 0;
    for (int i = 0; i < 3; i++) { d[i] = f[i] + x * r[i] + y * u[i]; l += d[i] * d[i]; }
    l = sqrt(l);
    for (int i = 0; i < 3; i++) { origin[i] = s->camera.position[i]; dir[i] = (float)(d[i] / l); }
}

/* ---------------------------------------------------------------------------------- */

/* nothing of the shadow scene on x + t w, t in [tnear, tfar] (w unit) */
bool tyn__ref_unoccluded(tyn_ref_context *c, const double x[3], const double w[3], double tnear, double tfar)
{
    struct RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    struct RTCRay ray = {0};
    ray.org_x = (float)x[0];
    ray.org_y = (float)x[1];
    ray.org_z = (float)x[2];
    ray.dir_x = (float)w[0];
    ray.dir_y = (float)w[1];
    ray.dir_z = (float)w[2];
    ray.tnear = (float)tnear;
    ray.tfar = (float)tfar;
    ray.mask = 0xffffffffu;
    rtcOccluded1(c->shadow, &ictx, &ray);
    atomic_fetch_add_explicit(&c->shadow_rays, 1, memory_order_relaxed);
    return ray.tfar >= 0.0f;
}

bool tyn__ref_visible(tyn_ref_context *c, const double x[3], const float s[3], double eps)
{
    double d[3] = {s[0] - x[0], s[1] - x[1], s[2] - x[2]};
    double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(l > eps)) return true;
    for (int i = 0; i < 3; i++) d[i] /= l;
    return tyn__ref_unoccluded(c, x, d, eps, l - eps);
}

void tyn__ref_point_on(const ray_geom *g, double x, double p[3])
{
    for (int i = 0; i < 3; i++) p[i] = g->o[i] + x * g->u[i];
}

int tyn__ref_cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* the point x sees the sun: nothing along the unit w (towards the sun) to infinity */
bool tyn__ref_visible_dir(tyn_ref_context *c, const double x[3], const double w[3], double eps)
{
    return tyn__ref_unoccluded(c, x, w, eps, INFINITY);
}

/* the light at s, or the sun towards the unit sun_dir (s unused) */
static bool sees(tyn_ref_context *c, const double p[3], const float s[3], const double *sun_dir, double eps)
{
    return sun_dir ? tyn__ref_visible_dir(c, p, sun_dir, eps) : tyn__ref_visible(c, p, s, eps);
}

/* lit intervals of [0, D] (D finite) for the light at s (sun_dir NULL) or the sun towards
 * sun_dir; the last may be extended to infinity by the caller */
static int lit_intervals_of(tyn_ref_context *c, const ray_geom *g, const float s[3], const double *sun_dir, double D,
                            int V, double tol, double *iv, int cap)
{
    double *x = tyn__xmalloc(sizeof(double) * (size_t)(2 * V + 2));
    int n = 0;
    double eps = 1e-7 * (c->span + D);
    if (!sun_dir && g->h > 0) {
        double a0 = atan2(-g->t, g->h), a1 = atan2(D - g->t, g->h);
        for (int i = 0; i < V; i++) {
            double a = a0 + (a1 - a0) * i / (V - 1), xi = g->t + g->h * tan(a);
            if (xi >= 0 && xi <= D) x[n++] = xi;
        }
    }
    for (int i = 0; i < V; i++) x[n++] = D * i / (V - 1);
    qsort(x, (size_t)n, sizeof *x, tyn__ref_cmp_d);
    double hi_end = D * (1.0 - 1e-9);
    int m = 0;
    for (int i = 0; i < n; i++) {
        double xi = fmin(x[i], hi_end);
        if (m == 0 || xi > x[m - 1]) x[m++] = xi;
    }
    int count = 0;
    double p[3];
    tyn__ref_point_on(g, x[0], p);
    bool prev = sees(c, p, s, sun_dir, eps);
    double start = prev ? 0.0 : -1.0;
    for (int i = 1; i < m; i++) {
        tyn__ref_point_on(g, x[i], p);
        bool cur = sees(c, p, s, sun_dir, eps);
        if (cur == prev) continue;
        double lo = x[i - 1], hi = x[i];
        while (hi - lo > tol * D) {
            double mid = 0.5 * (lo + hi);
            tyn__ref_point_on(g, mid, p);
            if (sees(c, p, s, sun_dir, eps) == prev) lo = mid;
            else hi = mid;
        }
        double edge = 0.5 * (lo + hi);
        if (prev && count < cap) { iv[2 * count] = start; iv[2 * count + 1] = edge; count++; }
        else start = edge;
        prev = cur;
    }
    if (prev && count < cap) { iv[2 * count] = start; iv[2 * count + 1] = D; count++; }
    free(x);
    return count;
}

int tyn__ref_lit_intervals(tyn_ref_context *c, const ray_geom *g, const float s[3], double D, int V, double tol, double *iv,
                         int cap)
{
    return lit_intervals_of(c, g, s, NULL, D, V, tol, iv, cap);
}

/* ---------------------------------------------------------------------------------- */
/* The medium's box (medium.bounds; docs/lights.md): clear air outside it                */

/* the length inside the box of the ray p + s w (w unit, s >= 0), to the distance l */
double tyn__ref_in_box(const tyn_medium *m, const double p[3], const double w[3], double l)
{
    double t0, t1;
    tyn_medium_span(m, p, w, &t0, &t1);
    return fmax(0.0, fmin(t1, l) - t0);
}

/* the length inside the box of the segment from a to the light at b */
double tyn__ref_in_box_to(const tyn_medium *m, const double a[3], const float b[3])
{
    double w[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, l = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    if (!(l > 0)) return 0.0;
    for (int i = 0; i < 3; i++) w[i] /= l;
    return tyn__ref_in_box(m, a, w, l);
}

/* The sun's in-scattering integral along the ray g over its part [b0, xe] in the box,
 * per channel, without sigma_s E p (constant along the ray): the lit stretches (Embree
 * visibility towards the sun when occluded, the whole part otherwise) each in closed
 * form by tyn_sun_stretch, attenuated from b0 (V visibility samples, edges to tol of the
 * length); brute force (brute_steps > 0): uniform steps with the path and (occluded) a
 * visibility query at each. w: unit, towards the sun. */
void tyn__ref_sun_inscatter(tyn_ref_context *c, const ray_geom *g, const double w[3], double b0, double xe, bool occluded,
                          int V, double tol, int brute_steps, double S[3])
{
    const tyn_medium *m = &c->medium;
    S[0] = S[1] = S[2] = 0;
    if (!(xe > b0) || !isfinite(xe)) return;
    if (brute_steps > 0) {
        double dx = (xe - b0) / brute_steps, eps = 1e-7 * (c->span + xe);
        for (int i = 0; i < brute_steps; i++) {
            double x = b0 + (i + 0.5) * dx, p[3];
            tyn__ref_point_on(g, x, p);
            if (occluded && !tyn__ref_visible_dir(c, p, w, eps)) continue;
            double l = tyn__ref_in_box(m, p, w, INFINITY);
            for (int ch = 0; ch < 3; ch++) S[ch] += exp(-m->extinction[ch] * (x - b0 + l)) * dx;
        }
        return;
    }
    double iv[512];
    int ni = 1;
    iv[0] = b0;
    iv[1] = xe;
    if (occluded) {
        ni = lit_intervals_of(c, g, NULL, w, xe, V, tol, iv, 256);
        atomic_fetch_add_explicit(&c->intervals, ni, memory_order_relaxed);
    }
    for (int k = 0; k < ni; k++) {
        double x0 = fmax(iv[2 * k], b0), x1 = fmin(iv[2 * k + 1], xe);
        if (!(x1 > x0)) continue;
        for (int ch = 0; ch < 3; ch++) {
            if (ch > 0 && m->extinction[ch] == m->extinction[ch - 1]) { S[ch] = S[ch - 1]; continue; }
            S[ch] += tyn_sun_stretch(m, g->o, g->u, w, m->extinction[ch], b0, x0, x1);
        }
    }
}

