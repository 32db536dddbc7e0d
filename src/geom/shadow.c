/* Shadow volumes for one caster and one point light (the paper's step 1).
 *
 * The casting triangles of a mesh (casters_of: whichever side faces the light, those
 * turned away flipped) form patches; every edge of a caster whose neighbour does not
 * cast on the same side (a silhouette edge), is open, non-manifold or borders a
 * degenerate triangle gets a side quad extruded to infinity, and each caster is a near
 * cap with its reversed copy at infinity as the far cap. That closes every
 * volume, open meshes included. Faces are oriented outwards, so a view ray entering a
 * volume crosses a front face. Vertices are homogeneous: w = 1 in the mesh, w = 0 at
 * infinity (p - S). */
#include "tyndall/geom.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/base.h"

static void push(float *out, size_t *n, const float p[4])
{
    memcpy(out + 4 * *n, p, 4 * sizeof(float));
    (*n)++;
}

size_t tyn_shadow_volume_max_vertices(const tyn_mesh *m) { return (size_t)m->num_triangles * 24; }

/* a vertex in world space, the same float arithmetic everywhere */
static void to_world(const float model[16], const float *p, float *w)
{
    for (int c = 0; c < 3; c++) w[c] = model[c] * p[0] + model[4 + c] * p[1] + model[8 + c] * p[2] + model[12 + c];
}

/* the light in the mesh's own space, and the sign of model's determinant (a mirror flips
 * which side is in front); false if model is singular or nearly so */
static bool light_in_object(const float model[16], const float light[4], double out[3], double *sign)
{
    const double a = model[0], b = model[4], c = model[8], d = model[1], e = model[5], f = model[9], g = model[2],
                 h = model[6], i = model[10];
    double A = e * i - f * h, B = f * g - d * i, C = d * h - e * g;
    double det = a * A + b * B + c * C;
    double scale = fabs(a) + fabs(b) + fabs(c) + fabs(d) + fabs(e) + fabs(f) + fabs(g) + fabs(h) + fabs(i);
    if (!(fabs(det) > 1e-9 * scale * scale * scale)) return false;
    /* a point (w = 1) less the translation; a direction (w = 0) as it is */
    double x = light[0] - light[3] * model[12], y = light[1] - light[3] * model[13], z = light[2] - light[3] * model[14];
    /* the inverse is the adjugate over det */
    out[0] = (A * x + (c * h - b * i) * y + (b * f - c * e) * z) / det;
    out[1] = (B * x + (a * i - c * g) * y + (c * d - a * f) * z) / det;
    out[2] = (C * x + (b * g - a * h) * y + (a * e - b * d) * z) / det;
    *sign = det > 0 ? 1.0 : -1.0;
    return true;
}

/* Which side of each triangle the light is on: in the mesh's own space from its planes
 * when model is invertible (four products per triangle), else in world space from
 * world_tmp (filled by side_setup) */
typedef struct side_ctx {
    const tyn_mesh *m;
    const float *light, *world;
    double lo[3], sign;
} side_ctx;

static bool side_setup(side_ctx *c, const tyn_mesh *m, const float model[16], const float light[4], float *world_tmp)
{
    c->m = m;
    c->light = light;
    c->world = NULL;
    if (m->planes && light_in_object(model, light, c->lo, &c->sign)) return false;
    for (int v = 0; v < m->num_vertices; v++) to_world(model, m->positions + 3 * (size_t)v, world_tmp + 3 * (size_t)v);
    c->world = world_tmp;
    return true;
}

/* > 0: the light strictly in front of triangle t, < 0: behind it, 0: in its plane */
static double side_of(const side_ctx *c, int t)
{
    const float *light = c->light;
    if (!c->world) {
        const float *pl = c->m->planes + 4 * (size_t)t;
        return c->sign * (pl[0] * c->lo[0] + pl[1] * c->lo[1] + pl[2] * c->lo[2] + pl[3] * light[3]);
    }
    const uint32_t *ix = c->m->indices + 3 * (size_t)t;
    const float *a = c->world + 3 * (size_t)ix[0], *b = c->world + 3 * (size_t)ix[1], *d = c->world + 3 * (size_t)ix[2];
    double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    return n[0] * (light[0] - light[3] * a[0]) + n[1] * (light[1] - light[3] * a[1]) + n[2] * (light[2] - light[3] * a[2]);
}

/* A face casts a shadow whichever of its sides faces the light, as engines cast by
 * default (and as the reference's rays see it): a lantern's closed housing around its
 * light, a one-sided ground plane above a light. A closed, consistently oriented mesh
 * casts through its faces turned away from the light, each taken as if flipped: the
 * same silhouette as its light-facing faces, and right with the light inside it too
 * (where no face is turned towards it). Any other mesh casts through all its faces, the
 * ones turned away flipped, so that every patch of either side closes its own volume
 * (an edge between a facing and a flipped face is a side for both: the count there is
 * 2, still "in shadow"). Edge-on and zero-area faces cast nothing. */
static bool closed_caster(const tyn_mesh *m)
{
    return m->num_open_edges == 0 && m->num_nonmanifold_edges == 0 && m->num_flipped_edges == 0;
}

static void casters_of(const side_ctx *c, bool *casts)
{
    bool closed = closed_caster(c->m);
    for (int t = 0; t < c->m->num_triangles; t++) {
        double s = side_of(c, t);
        casts[t] = closed ? s < 0.0 : s != 0.0;
    }
}

/* vertex v of the mesh: its world position (w = 1) and its direction from the light (the
 * point at infinity, w = 0) */
static void corner(const tyn_mesh *m, const float model[16], const float light[4], const float *world, uint32_t v,
                   float p[4], float q[4])
{
    float w[3];
    if (world) memcpy(w, world + 3 * (size_t)v, sizeof w);
    else to_world(model, m->positions + 3 * (size_t)v, w);
    /* away from a point light; along a directional light's travel (-light) */
    for (int c = 0; c < 3; c++) { p[c] = w[c]; q[c] = light[3] != 0 ? w[c] - light[c] : -light[c]; }
    p[3] = 1.0f;
    q[3] = 0.0f;
}

/* the volume into out (closed: near cap, far cap and sides per facing triangle) or, with
 * sides_only, the sides into out and the near caps alone into caps (if not NULL) */
static size_t build(const tyn_mesh *m, const float model[16], const float light[4], float *out, bool sides_only,
                    float *caps, size_t *num_caps, bool *facing_tmp, float *world_tmp)
{
    side_ctx sc;
    const float *world = side_setup(&sc, m, model, light, world_tmp) ? world_tmp : NULL;
    casters_of(&sc, facing_tmp);
    bool all = !sides_only || caps, closed = closed_caster(m); /* every corner of a caster is needed */
    size_t count = 0, ncaps = 0;
    for (int t = 0; t < m->num_triangles; t++) {
        if (!facing_tmp[t]) continue;
        /* a caster turned away from the light is taken flipped: its corners 0, 2, 1 */
        bool flip = closed || side_of(&sc, t) < 0.0;
        const int32_t *nb = m->neighbors + 3 * (size_t)t;
        bool inner[3];
        for (int k = 0; k < 3; k++) /* an edge two casters of the same side share bounds neither volume */
            inner[k] = nb[k] >= 0 && facing_tmp[nb[k]] && (closed || (side_of(&sc, nb[k]) < 0.0) == flip);
        if (!all && inner[0] && inner[1] && inner[2]) continue;
        float p[3][4], q[3][4];
        for (int k = 0; k < 3; k++) corner(m, model, light, world, m->indices[3 * t + k], p[k], q[k]);
        int i1 = flip ? 2 : 1, i2 = flip ? 1 : 2;
        if (sides_only) {
            if (caps) { push(caps, &ncaps, p[0]); push(caps, &ncaps, p[i1]); push(caps, &ncaps, p[i2]); } /* near cap */
        } else {
            push(out, &count, p[0]); push(out, &count, p[i1]); push(out, &count, p[i2]);   /* near cap */
            push(out, &count, q[0]); push(out, &count, q[i2]); push(out, &count, q[i1]);   /* far cap */
        }
        for (int k = 0; k < 3; k++) {
            if (inner[k]) continue;
            /* the edge (a, b) as the caster runs it: (v_k, v_k+1), or reversed if flipped;
             * its outward side (b, a, a_inf), (b, a_inf, b_inf) */
            int a = flip ? (k + 1) % 3 : k, b = flip ? k : (k + 1) % 3;
            push(out, &count, p[b]); push(out, &count, p[a]); push(out, &count, q[a]);
            push(out, &count, p[b]); push(out, &count, q[a]); push(out, &count, q[b]);
        }
    }
    if (num_caps) *num_caps = ncaps;
    return count;
}

size_t tyn_shadow_volume(const tyn_mesh *m, const float model[16], const float light[3], float *out, bool *facing_tmp,
                         float *world_tmp)
{
    const float l4[4] = {light[0], light[1], light[2], 1.0f};
    return build(m, model, l4, out, false, NULL, NULL, facing_tmp, world_tmp);
}

size_t tyn_shadow_volume_sides_max_vertices(const tyn_mesh *m) { return (size_t)m->num_triangles * 18; }

size_t tyn_shadow_volume_sides(const tyn_mesh *m, const float model[16], const float light[3], float *sides,
                               float *caps, size_t *num_caps, bool *facing_tmp, float *world_tmp)
{
    const float l4[4] = {light[0], light[1], light[2], 1.0f};
    return build(m, model, l4, sides, true, caps, num_caps, facing_tmp, world_tmp);
}

size_t tyn_shadow_volume_sides4(const tyn_mesh *m, const float model[16], const float light[4], float *sides,
                                float *caps, size_t *num_caps, bool *facing_tmp, float *world_tmp)
{
    return build(m, model, light, sides, true, caps, num_caps, facing_tmp, world_tmp);
}

/* The segment from the light o to p, p moved off any edge or vertex a segment could meet
 * exactly (axis-aligned scenes with the eye right under the light): by 1e-6 of the
 * distance, along a direction no mesh is likely to align with. */
static void segment(const float light[3], const float p[3], double o[3], double d[3])
{
    for (int i = 0; i < 3; i++) {
        o[i] = light[i];
        d[i] = (double)p[i] - o[i];
    }
    double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) * 1e-6;
    static const double jitter[3] = {0.5773502691896258, 0.2357022603955158, 0.7821925551724141};
    for (int i = 0; i < 3; i++) d[i] += len * jitter[i];
}

/* Moller-Trumbore, segment parameter in (0, 1], barycentrics half-open */
static int crosses(const double o[3], const double d[3], const float *a, const float *b, const float *c)
{
    double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double q[3] = {d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2], d[0] * e2[1] - d[1] * e2[0]};
    double det = e1[0] * q[0] + e1[1] * q[1] + e1[2] * q[2];
    if (det == 0) return 0;
    double s[3] = {o[0] - a[0], o[1] - a[1], o[2] - a[2]}, inv = 1.0 / det;
    double u = inv * (s[0] * q[0] + s[1] * q[1] + s[2] * q[2]);
    if (!(u >= 0 && u < 1)) return 0;
    double r[3] = {s[1] * e1[2] - s[2] * e1[1], s[2] * e1[0] - s[0] * e1[2], s[0] * e1[1] - s[1] * e1[0]};
    double v = inv * (d[0] * r[0] + d[1] * r[1] + d[2] * r[2]);
    if (!(v >= 0 && u + v < 1)) return 0;
    double tt = inv * (e2[0] * r[0] + e2[1] * r[1] + e2[2] * r[2]);
    return tt > 0 && tt <= 1;
}

int tyn_shadow_volume_count_at(const float *volume, size_t num_vertices, const float light[3], const float p[3])
{
    double o[3], d[3];
    segment(light, p, o, d);
    int count = 0;
    for (size_t t = 0; t + 2 < num_vertices; t += 3) {
        const float *a = volume + 4 * t, *b = a + 4, *c = a + 8;
        if (a[3] == 0 || b[3] == 0 || c[3] == 0) continue; /* sides and far caps */
        count += crosses(o, d, a, b, c);
    }
    return count;
}

int tyn_shadow_count_mesh(const tyn_mesh *m, const float model[16], const bool *facing, const float light[3],
                          const float p[3])
{
    const float l4[4] = {light[0], light[1], light[2], 1.0f};
    return tyn_shadow_count_mesh4(m, model, facing, l4, p);
}

int tyn_shadow_count_mesh4(const tyn_mesh *m, const float model[16], const bool *facing, const float light[4],
                           const float p[3])
{
    /* the mesh's bounds in world space (its box's corners placed by model) */
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int k = 0; k < 8; k++) {
        float c[3] = {k & 1 ? m->bounds_max[0] : m->bounds_min[0], k & 2 ? m->bounds_max[1] : m->bounds_min[1],
                      k & 4 ? m->bounds_max[2] : m->bounds_min[2]}, w[3];
        to_world(model, c, w);
        for (int i = 0; i < 3; i++) { lo[i] = fmin(lo[i], w[i]); hi[i] = fmax(hi[i], w[i]); }
    }
    /* a directional light: the segment from p towards it to beyond the mesh's bounds */
    float from[3] = {light[0], light[1], light[2]};
    if (light[3] == 0) {
        double reach = 1;
        for (int i = 0; i < 3; i++) reach += fabs(p[i] - lo[i]) + fabs(p[i] - hi[i]);
        double ll = sqrt((double)light[0] * light[0] + (double)light[1] * light[1] + (double)light[2] * light[2]);
        for (int i = 0; i < 3; i++) from[i] = (float)(p[i] + 2 * reach * light[i] / ll);
    }
    double o[3], d[3];
    segment(from, p, o, d);
    /* the segment against those bounds, padded by 1e-5 of their size: most casters are
     * nowhere near it */
    double t0 = 0, t1 = 1;
    for (int i = 0; i < 3; i++) {
        double pad = 1e-5 * (hi[i] - lo[i]) + 1e-6 * (fabs(lo[i]) + fabs(hi[i]));
        double a = lo[i] - pad, b = hi[i] + pad;
        if (d[i] == 0) {
            if (o[i] < a || o[i] > b) return 0;
            continue;
        }
        double ta = (a - o[i]) / d[i], tb = (b - o[i]) / d[i];
        if (ta > tb) { double x = ta; ta = tb; tb = x; }
        t0 = fmax(t0, ta);
        t1 = fmin(t1, tb);
        if (!(t0 <= t1)) return 0;
    }
    int count = 0;
    for (int t = 0; t < m->num_triangles; t++) {
        if (!facing[t]) continue;
        float a[3], b[3], c[3];
        to_world(model, m->positions + 3 * (size_t)m->indices[3 * t], a);
        to_world(model, m->positions + 3 * (size_t)m->indices[3 * t + 1], b);
        to_world(model, m->positions + 3 * (size_t)m->indices[3 * t + 2], c);
        count += crosses(o, d, a, b, c);
    }
    return count;
}
