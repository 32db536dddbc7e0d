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

/* ---------------------------------------------------------------------------------- */
/* Exact lit intervals (docs/reference-renderer.md). The shadow of a set of triangles is
 * the union of each triangle's shadow frustum, whose sides are its edges extruded away
 * from the light; so along a ray visibility can change only where the ray crosses such
 * a quad, a *wedge*. Every crossing is found (Embree, each wedge scene watertight), each
 * stretch between two is classified by one occlusion query at its middle, and each
 * change is located to the tolerance around the crossing that causes it. */

typedef struct edge_key { unsigned a, b, third; } edge_key;

static int cmp_edge(const void *x, const void *y)
{
    const edge_key *p = x, *q = y;
    return p->a != q->a ? (p->a > q->a) - (p->a < q->a) : (p->b > q->b) - (p->b < q->b);
}

typedef struct placed_vertex { float p[3]; unsigned i; } placed_vertex;

static int cmp_place(const void *x, const void *y)
{
    const placed_vertex *a = x, *b = y;
    for (int k = 0; k < 3; k++)
        if (a->p[k] != b->p[k]) return (a->p[k] > b->p[k]) - (a->p[k] < b->p[k]);
    return (a->i > b->i) - (a->i < b->i);
}

void tyn__ref_add_edges(ref_edges *e, const float *world, const unsigned *indices, int num_triangles)
{
    size_t n = 3 * (size_t)num_triangles, m = 0, nv = 0;
    for (size_t i = 0; i < n; i++) nv = indices[i] + 1 > nv ? indices[i] + 1 : nv;
    /* the vertices welded by place: each one's first of the same place */
    placed_vertex *order = tyn__xmalloc(sizeof *order * (nv ? nv : 1));
    unsigned *weld = tyn__xmalloc(sizeof *weld * (nv ? nv : 1));
    for (size_t i = 0; i < nv; i++) {
        memcpy(order[i].p, world + 3 * i, sizeof order[i].p);
        order[i].i = (unsigned)i;
    }
    qsort(order, nv, sizeof *order, cmp_place);
    for (size_t i = 0; i < nv; i++)
        weld[order[i].i] = i > 0 && order[i].p[0] == order[i - 1].p[0] && order[i].p[1] == order[i - 1].p[1] &&
                                   order[i].p[2] == order[i - 1].p[2]
                               ? weld[order[i - 1].i]
                               : order[i].i;
    free(order);
    edge_key *k = tyn__xmalloc(sizeof *k * (n ? n : 1));
    for (size_t t = 0; t < n; t += 3)
        for (int j = 0; j < 3; j++) {
            unsigned a = weld[indices[t + j]], b = weld[indices[t + (j + 1) % 3]], c = indices[t + (j + 2) % 3];
            if (a != b) k[m++] = (edge_key){a < b ? a : b, a < b ? b : a, c};
        }
    free(weld);
    qsort(k, m, sizeof *k, cmp_edge);
    for (size_t i = 0, j; i < m; i = j) {
        for (j = i + 1; j < m && k[j].a == k[i].a && k[j].b == k[i].b; j++) {}
        if (e->n == e->cap) {
            e->cap = 2 * e->cap + 1024;
            e->v = tyn__xrealloc(e->v, sizeof(float) * 12 * e->cap);
            e->tris = tyn__xrealloc(e->tris, e->cap);
        }
        float *v = e->v + 12 * e->n;
        memcpy(v, world + 3 * (size_t)k[i].a, 3 * sizeof(float));
        memcpy(v + 3, world + 3 * (size_t)k[i].b, 3 * sizeof(float));
        memcpy(v + 6, world + 3 * (size_t)k[i].third, 3 * sizeof(float));
        memcpy(v + 9, world + 3 * (size_t)k[j - 1].third, 3 * sizeof(float));
        e->tris[e->n++] = (unsigned char)(j - i > 3 ? 3 : j - i);
    }
    free(k);
}

/* whether the edge's wedge can bound the light's shadow: an open border, a place where
 * three or more triangles meet, or a silhouette, where both triangles lie on one side of
 * the plane through the edge and the light (or the sun's direction); an edge between
 * triangles on either side of it is inside the union of their shadows */
static bool silhouette(const float *v, int tris, const tyn_light *lt)
{
    if (tris != 2) return true;
    double a[3], b[3], d[3], nrm[3], s1 = 0, s2 = 0;
    for (int k = 0; k < 3; k++) {
        a[k] = v[k];
        b[k] = v[3 + k] - a[k];
        d[k] = lt->type == TYN_LIGHT_DIRECTIONAL ? lt->direction[k] : a[k] - lt->position[k];
    }
    nrm[0] = b[1] * d[2] - b[2] * d[1];
    nrm[1] = b[2] * d[0] - b[0] * d[2];
    nrm[2] = b[0] * d[1] - b[1] * d[0];
    for (int k = 0; k < 3; k++) {
        s1 += nrm[k] * (v[6 + k] - a[k]);
        s2 += nrm[k] * (v[9 + k] - a[k]);
    }
    return !(s1 * s2 < 0);
}

/* the wedges of all the lights together, at most (64 bytes each and Embree's hierarchy):
 * past it a light's visibility is sampled instead */
#define WEDGES_MAX 4000000

/* x moved by radius away from the light; false where x is on the light */
static bool away_from(const float x[3], const tyn_light *lt, double radius, float out[3])
{
    double d[3], l = 0;
    for (int k = 0; k < 3; k++) {
        d[k] = lt->type == TYN_LIGHT_DIRECTIONAL ? lt->direction[k] : x[k] - lt->position[k];
        l += d[k] * d[k];
    }
    l = sqrt(l);
    for (int k = 0; k < 3; k++) out[k] = (float)(x[k] + (l > 0 ? radius * d[k] / l : 0));
    return l > 1e-9 * radius;
}

/* the edge's wedge for the light: its ends, then them moved away; false where it cannot
 * bound the shadow (inside it), or the light is on one of its ends (the neighbouring
 * wedges bound it) */
static bool wedge_of(const float *edge, int tris, const tyn_light *lt, double radius, float q[12])
{
    if (!silhouette(edge, tris, lt)) return false;
    memcpy(q, edge, 6 * sizeof(float));
    return away_from(edge + 3, lt, radius, q + 6) && away_from(edge, lt, radius, q + 9);
}

bool tyn__ref_build_wedges(tyn_ref_context *c, const ref_edges *e)
{
    double radius = c->wedge_radius;
    int nl = c->scene->num_lights;
    c->wedges = tyn__xcalloc((size_t)nl + 1, sizeof *c->wedges);
    size_t total = 0;
    float q[12];
    for (int li = 0; li < nl && e->n > 0; li++) {
        const tyn_light *lt = &c->lights[li];
        size_t n = 0;
        for (size_t i = 0; i < e->n; i++) n += wedge_of(e->v + 12 * i, e->tris[i], lt, radius, q);
        if ((total += n) > WEDGES_MAX) break; /* this light and the rest: sampled */
        RTCScene sc = rtcNewScene(c->device);
        rtcSetSceneFlags(sc, RTC_SCENE_FLAG_ROBUST); /* a ray through two wedges' seam meets one */
        rtcSetSceneBuildQuality(sc, RTC_BUILD_QUALITY_HIGH);
        if (n > 0) {
            RTCGeometry geom = rtcNewGeometry(c->device, RTC_GEOMETRY_TYPE_QUAD);
            float *vb = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4 * n);
            unsigned *ib = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 4 * sizeof(unsigned), n);
            if (!vb || !ib) {
                rtcReleaseGeometry(geom);
                rtcReleaseScene(sc);
                return false;
            }
            for (size_t i = 0, k = 0; i < e->n; i++) {
                if (!wedge_of(e->v + 12 * i, e->tris[i], lt, radius, q)) continue;
                memcpy(vb + 12 * k, q, sizeof q);
                for (int j = 0; j < 4; j++) ib[4 * k + j] = (unsigned)(4 * k + j);
                k++;
            }
            rtcCommitGeometry(geom);
            rtcAttachGeometry(sc, geom);
            rtcReleaseGeometry(geom);
        }
        rtcCommitScene(sc);
        c->wedges[li] = sc;
    }
    return true;
}

/* the wedge scene of lt, one of c->lights (NULL: none) */
static RTCScene wedges_of(const tyn_ref_context *c, const tyn_light *lt)
{
    ptrdiff_t i = lt - c->lights;
    return c->wedges && i >= 0 && i < c->scene->num_lights ? c->wedges[i] : NULL;
}

double tyn__ref_first_hit(RTCScene sc, const double o[3], const double u[3], float tnear, float tfar)
{
    struct RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    struct RTCRayHit rh;
    memset(&rh, 0, sizeof rh);
    rh.ray.org_x = (float)o[0];
    rh.ray.org_y = (float)o[1];
    rh.ray.org_z = (float)o[2];
    rh.ray.dir_x = (float)u[0];
    rh.ray.dir_y = (float)u[1];
    rh.ray.dir_z = (float)u[2];
    rh.ray.tnear = tnear;
    rh.ray.tfar = tfar;
    rh.ray.mask = 0xffffffffu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(sc, &ictx, &rh);
    return rh.hit.geomID != RTC_INVALID_GEOMETRY_ID ? (double)rh.ray.tfar : INFINITY;
}

/* the wedges' crossings of g in (0, D), in order, into *t (grown as needed); their count */
static int wedge_crossings(tyn_ref_context *c, RTCScene sc, const ray_geom *g, double D, double **t, int *cap)
{
    int n = 0;
    float t0 = 0.0f;
    for (;;) {
        double th = tyn__ref_first_hit(sc, g->o, g->u, t0, (float)D);
        atomic_fetch_add_explicit(&c->shadow_rays, 1, memory_order_relaxed);
        if (!(th < D)) return n;
        if (n == *cap) {
            *cap = 2 * *cap + 64;
            *t = tyn__xrealloc(*t, sizeof **t * (size_t)*cap);
        }
        (*t)[n++] = th;
        t0 = nextafterf((float)th, INFINITY); /* past it: a wedge of the same crossing adds nothing */
    }
}

/* lt (one of c->lights) seen from x + u t: a positional light at its place, the sun
 * towards the unit sun_dir (NULL for a positional light) */
typedef struct seen_light { const tyn_light *lt; const double *sun_dir; double eps; } seen_light;

static bool sees_at(tyn_ref_context *c, const ray_geom *g, double x, const seen_light *l)
{
    double p[3];
    tyn__ref_point_on(g, x, p);
    return l->sun_dir ? tyn__ref_visible_dir(c, p, l->sun_dir, l->eps) : tyn__ref_visible(c, p, l->lt->position, l->eps);
}

/* the change of visibility in [lo, hi] (seen from lo: was), to tol: at the crossing x that
 * causes it when both sides of x agree (x NaN: none known), else by bisection */
static double edge_between(tyn_ref_context *c, const ray_geom *g, double lo, double hi, double x, bool was,
                           const seen_light *l, double tol)
{
    double d = 0.25 * tol;
    if (x - d > lo && x + d < hi && sees_at(c, g, x - d, l) == was && sees_at(c, g, x + d, l) != was) return x;
    while (hi - lo > tol) {
        double mid = 0.5 * (lo + hi);
        if (sees_at(c, g, mid, l) == was) lo = mid;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* the lit intervals of [0, D] from visibility at the m ordered points x (x[0] standing for
 * 0 on): between two that differ the edge, near the crossing hint[i - 1] between x[i - 1]
 * and x[i] (hint NULL: none known) */
static int intervals_from(tyn_ref_context *c, const ray_geom *g, const seen_light *l, const double *x, const double *hint,
                          int m, double D, double tol, double *iv, int cap)
{
    int count = 0;
    double start = 0;
    bool prev = sees_at(c, g, x[0], l);
    for (int i = 1; i < m; i++) {
        bool cur = sees_at(c, g, x[i], l);
        if (cur == prev) continue;
        double edge = edge_between(c, g, x[i - 1], x[i], hint ? hint[i - 1] : NAN, prev, l, tol * D);
        if (prev && count < cap) { iv[2 * count] = start; iv[2 * count + 1] = edge; count++; }
        else start = edge;
        prev = cur;
    }
    if (prev && count < cap) { iv[2 * count] = start; iv[2 * count + 1] = D; count++; }
    return count;
}

/* lit intervals of [0, D] from the wedges' crossings: one point in the middle of each
 * stretch between two, the crossing between two stretches their edge's hint; -1 where
 * there are no wedges */
static int lit_intervals_exact(tyn_ref_context *c, const ray_geom *g, const seen_light *l, double D, double tol,
                               double *iv, int cap)
{
    RTCScene sc = wedges_of(c, l->lt);
    if (!sc) return -1;
    /* a segment the wedges may not reach: a point whose shadow from a light (or the sun)
     * lies farther than it from an edge, more than the wedges' radius (a ray from far
     * away: tyn_ref_trace) */
    for (int e = 0; e < 2; e++) {
        double d2 = 0;
        for (int k = 0; k < 3; k++) {
            double v = g->o[k] + (e ? D * g->u[k] : 0.0) - c->wedge_mid[k];
            d2 += v * v;
        }
        if (!(sqrt(d2) <= c->wedge_radius - c->wedge_reach)) return -1;
    }
    int cap_x = 0, nx;
    double *x = NULL;
    nx = wedge_crossings(c, sc, g, D, &x, &cap_x);
    /* the stretches: 0, the crossings, D; those of no length (two crossings at one point)
     * left out */
    double *mid = tyn__xmalloc(sizeof *mid * (size_t)(2 * nx + 2)), *hint = mid + nx + 1;
    int m = 0;
    for (int k = 0; k <= nx; k++) {
        double lo = k > 0 ? x[k - 1] : 0.0, hi = k < nx ? x[k] : D;
        if (k > 0 && !(hi > lo)) continue;
        if (m > 0) hint[m - 1] = lo;
        mid[m++] = 0.5 * (lo + hi);
    }
    int count = intervals_from(c, g, l, mid, hint, m, D, tol, iv, cap);
    free(mid);
    free(x);
    return count;
}

/* lit intervals of [0, D] (D finite) for lt (sun_dir NULL) or the sun lt towards sun_dir;
 * the last may be extended to infinity by the caller. Exact from the wedges where the
 * light has them; else from V samples of visibility (see the docs), each change bisected */
static int lit_intervals_of(tyn_ref_context *c, const ray_geom *g, const tyn_light *lt, const double *sun_dir, double D,
                            int V, double tol, double *iv, int cap)
{
    const seen_light l = {lt, sun_dir, 1e-7 * (c->span + D)};
    int exact = lit_intervals_exact(c, g, &l, D, tol, iv, cap);
    if (exact >= 0) return exact;
    double *x = tyn__xmalloc(sizeof(double) * (size_t)(2 * V + 2));
    int n = 0;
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
    int count = intervals_from(c, g, &l, x, NULL, m, D, tol, iv, cap);
    free(x);
    return count;
}

int tyn__ref_lit_intervals(tyn_ref_context *c, const ray_geom *g, const tyn_light *lt, double D, int V, double tol,
                           double *iv, int cap)
{
    return lit_intervals_of(c, g, lt, NULL, D, V, tol, iv, cap);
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
void tyn__ref_sun_inscatter(tyn_ref_context *c, const ray_geom *g, const tyn_light *lt, const double w[3], double b0,
                            double xe, bool occluded, int V, double tol, int brute_steps, double S[3])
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
        ni = lit_intervals_of(c, g, lt, w, xe, V, tol, iv, 256);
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

