/* A bounding-volume hierarchy over triangles or boxes: binned SAH, built on the CPU,
 * laid out for a shader to walk as it is (the occluded ISS's backward rays,
 * docs/occluded-iss.md). Ray-triangle by Moller-Trumbore in float, the same operations
 * the shader does. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/base.h"
#include "tyndall/geom.h"

enum { BINS = 12, LEAF_MAX = 4, STACK = 64 };

typedef struct box { float lo[3], hi[3]; } box;

static void box_empty(box *b)
{
    for (int a = 0; a < 3; a++) { b->lo[a] = FLT_MAX; b->hi[a] = -FLT_MAX; }
}
static void box_grow(box *b, const float *p)
{
    for (int a = 0; a < 3; a++) { b->lo[a] = fminf(b->lo[a], p[a]); b->hi[a] = fmaxf(b->hi[a], p[a]); }
}
static void box_join(box *b, const box *c)
{
    for (int a = 0; a < 3; a++) { b->lo[a] = fminf(b->lo[a], c->lo[a]); b->hi[a] = fmaxf(b->hi[a], c->hi[a]); }
}
static double box_area(const box *b)
{
    double e[3];
    for (int a = 0; a < 3; a++) e[a] = b->hi[a] > b->lo[a] ? (double)b->hi[a] - b->lo[a] : 0.0;
    return e[0] * e[1] + e[1] * e[2] + e[2] * e[0];
}

typedef struct build {
    int *order;             /* the items in leaf order as the build partitions them */
    float *centroid;        /* 3 per input item */
    box *bounds;            /* per input item */
    float *nodes;
    int num_nodes;
} build;

static void node_set(build *b, int i, const box *bx, int index, int count)
{
    float *n = b->nodes + 8 * i;
    memcpy(n, bx->lo, sizeof(float) * 3);
    memcpy(n + 4, bx->hi, sizeof(float) * 3);
    int32_t w[2] = {index, count};
    memcpy(n + 3, &w[0], sizeof(float));
    memcpy(n + 7, &w[1], sizeof(float));
}

/* item t's bin along axis a over the centroids' box cb (extent ext > 0 on a) */
static int bin_of(const build *b, int t, int a, const box *cb, float ext)
{
    int j = (int)((b->centroid[3 * t + a] - cb->lo[a]) / ext * BINS);
    return j < 0 ? 0 : j >= BINS ? BINS - 1 : j;
}

/* node i over order[first .. first + count): a leaf, or split at the binned SAH's best
 * plane (in halves of the input's order where no plane pays and the items are too many
 * for a leaf) */
static void split(build *b, int i, int first, int count, int depth)
{
    box bx, cb;
    box_empty(&bx);
    box_empty(&cb);
    for (int k = first; k < first + count; k++) {
        box_join(&bx, &b->bounds[b->order[k]]);
        box_grow(&cb, b->centroid + 3 * b->order[k]);
    }
    if (count <= LEAF_MAX / 2 || depth >= STACK - 2) {
        node_set(b, i, &bx, first, count);
        return;
    }
    int best_axis = -1, best_bin = 0;
    double best = (double)count * box_area(&bx); /* the leaf's cost */
    for (int a = 0; a < 3; a++) {
        float ext = cb.hi[a] - cb.lo[a];
        if (!(ext > 0.0f)) continue;
        box bin[BINS];
        int num[BINS] = {0};
        for (int j = 0; j < BINS; j++) box_empty(&bin[j]);
        for (int k = first; k < first + count; k++) {
            int t = b->order[k], j = bin_of(b, t, a, &cb, ext);
            num[j]++;
            box_join(&bin[j], &b->bounds[t]);
        }
        double right_area[BINS];
        int right_num[BINS];
        box acc;
        box_empty(&acc);
        int n = 0;
        for (int j = BINS - 1; j > 0; j--) {
            box_join(&acc, &bin[j]);
            n += num[j];
            right_area[j] = box_area(&acc);
            right_num[j] = n;
        }
        box_empty(&acc);
        n = 0;
        for (int j = 1; j < BINS; j++) { /* the left side holds bins below j */
            box_join(&acc, &bin[j - 1]);
            n += num[j - 1];
            if (n == 0 || right_num[j] == 0) continue;
            double c = 0.125 * box_area(&bx) + n * box_area(&acc) + right_num[j] * right_area[j];
            if (c < best) { best = c; best_axis = a; best_bin = j; }
        }
    }
    int mid;
    if (best_axis >= 0) {
        float ext = cb.hi[best_axis] - cb.lo[best_axis];
        int lo = first, hi = first + count - 1;
        while (lo <= hi) {
            int t = b->order[lo];
            if (bin_of(b, t, best_axis, &cb, ext) < best_bin) lo++;
            else { b->order[lo] = b->order[hi]; b->order[hi--] = t; }
        }
        mid = lo;
    } else if (count <= LEAF_MAX) {
        node_set(b, i, &bx, first, count);
        return;
    } else { /* no plane pays (or centroids coincide): halves, in input order */
        mid = first + count / 2;
    }
    int left = b->num_nodes;
    b->num_nodes += 2;
    node_set(b, i, &bx, left, 0);
    split(b, left, first, mid - first, depth + 1);
    split(b, left + 1, mid, first + count - mid, depth + 1);
}

/* the hierarchy over n items, corners (9 floats each: triangles) or boxes (6 each: lo,
 * hi) as given; items with a non-finite coordinate left out */
static bool build_items(const float *corners, const float *boxes, int count, tyn_bvh *out, tyn_error *err)
{
    memset(out, 0, sizeof *out);
    if (count < 0) {
        tyn__set_error(err, "bvh: expected a count of 0 or more, got %d", count);
        return false;
    }
    build b = {0};
    b.order = tyn__xcalloc((size_t)count + 1, sizeof *b.order);
    b.centroid = tyn__xcalloc(3 * (size_t)count + 1, sizeof *b.centroid);
    b.bounds = tyn__xcalloc((size_t)count + 1, sizeof *b.bounds);
    int n = 0, per = corners ? 9 : 6;
    for (int t = 0; t < count; t++) {
        const float *c = (corners ? corners : boxes) + (size_t)per * t;
        bool ok = true;
        for (int k = 0; k < per; k++) ok = ok && isfinite(c[k]);
        if (!ok) { out->num_skipped++; continue; } /* nothing a ray can hit */
        box_empty(&b.bounds[t]);
        for (int v = 0; v < per / 3; v++) box_grow(&b.bounds[t], c + 3 * v);
        for (int a = 0; a < 3; a++)
            b.centroid[3 * t + a] = corners ? (c[a] + c[3 + a] + c[6 + a]) * (1.0f / 3.0f) : 0.5f * (c[a] + c[3 + a]);
        b.order[n++] = t;
    }
    b.nodes = tyn__xcalloc(8 * (size_t)(2 * n + 1), sizeof(float));
    b.num_nodes = 1;
    if (n > 0) split(&b, 0, 0, n, 0);
    else { /* one empty leaf: a box no ray enters */
        box e;
        box_empty(&e);
        node_set(&b, 0, &e, 0, 0);
        int32_t one = -1; /* a leaf of nothing, told from an interior node by index < 0 */
        memcpy(b.nodes + 3, &one, sizeof one);
    }
    out->num_nodes = b.num_nodes;
    out->num_triangles = n;
    out->nodes = tyn__xrealloc(b.nodes, 8 * sizeof(float) * (size_t)b.num_nodes);
    out->source = tyn__xcalloc((size_t)n + 1, sizeof(int32_t));
    if (corners) out->triangles = tyn__xcalloc(12 * (size_t)n + 1, sizeof(float));
    for (int k = 0; k < n; k++) {
        int t = b.order[k];
        out->source[k] = t;
        for (int v = 0; corners && v < 3; v++)
            memcpy(out->triangles + 12 * (size_t)k + 4 * v, corners + 9 * (size_t)t + 3 * v, sizeof(float) * 3);
    }
    free(b.order);
    free(b.centroid);
    free(b.bounds);
    return true;
}

bool tyn_bvh_build(const float *corners, int num_triangles, tyn_bvh *out, tyn_error *err)
{
    return build_items(corners, NULL, num_triangles, out, err);
}

bool tyn_bvh_build_boxes(const float *boxes, int num_boxes, tyn_bvh *out, tyn_error *err)
{
    return build_items(NULL, boxes, num_boxes, out, err);
}

void tyn_bvh_release(tyn_bvh *bvh)
{
    free(bvh->nodes);
    free(bvh->triangles);
    free(bvh->source);
    memset(bvh, 0, sizeof *bvh);
}

float tyn_triangle_hit(const float a[3], const float b[3], const float c[3], const float o[3], const float d[3])
{
    float e1[3], e2[3], s[3], p[3], q[3];
    for (int k = 0; k < 3; k++) { e1[k] = b[k] - a[k]; e2[k] = c[k] - a[k]; s[k] = o[k] - a[k]; }
    p[0] = d[1] * e2[2] - d[2] * e2[1];
    p[1] = d[2] * e2[0] - d[0] * e2[2];
    p[2] = d[0] * e2[1] - d[1] * e2[0];
    float det = e1[0] * p[0] + e1[1] * p[1] + e1[2] * p[2];
    /* edge-on within 1e-6 of the ray's angle to the plane, or a triangle of no area above
     * the rounding of det (where det is only rounding, u, v and t are noise) */
    float dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2], l1 = e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2],
          l2 = e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2];
    if (!(det * det > 1e-12f * dd * l1 * l2)) return INFINITY;
    float inv = 1.0f / det;
    float u = (s[0] * p[0] + s[1] * p[1] + s[2] * p[2]) * inv;
    if (!(u >= 0.0f && u <= 1.0f)) return INFINITY;
    q[0] = s[1] * e1[2] - s[2] * e1[1];
    q[1] = s[2] * e1[0] - s[0] * e1[2];
    q[2] = s[0] * e1[1] - s[1] * e1[0];
    float v = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) * inv;
    if (!(v >= 0.0f && u + v <= 1.0f)) return INFINITY;
    float t = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) * inv;
    return t;
}

/* the ray's entry and exit of node n's box (t0 > t1: missed) */
static void slab(const float *n, const float o[3], const float inv[3], float *t0, float *t1)
{
    float lo = -INFINITY, hi = INFINITY;
    for (int a = 0; a < 3; a++) {
        float p = (n[a] - o[a]) * inv[a], q = (n[4 + a] - o[a]) * inv[a];
        lo = fmaxf(lo, fminf(p, q));
        hi = fminf(hi, fmaxf(p, q));
    }
    *t0 = lo;
    *t1 = hi;
}

static int32_t node_int(const float *n, int k)
{
    int32_t v;
    memcpy(&v, n + k, sizeof v);
    return v;
}

/* whether the slab [t0, t1] meets [t_min, best] */
static bool meets(float t0, float t1, float t_min, float best) { return t0 <= t1 && t1 >= t_min && t0 <= best; }

float tyn_bvh_hit(const tyn_bvh *bvh, const float o[3], const float d[3], float t_min, float t_max, int *triangle)
{
    float inv[3];
    for (int a = 0; a < 3; a++) /* a zero component: a huge one of its sign, no 0 * inf */
        inv[a] = 1.0f / (fabsf(d[a]) > 1e-30f ? d[a] : copysignf(1e-30f, d[a]));
    float best = t_max, near[STACK];
    int hit = -1, stack[STACK], top = 0;
    /* both children's boxes tested at their parent, only those the ray meets pushed with
     * their entry, the nearer last so that it is taken first (light_occluded.glsl walks
     * the same way) */
    float r0, r1;
    slab(bvh->nodes, o, inv, &r0, &r1);
    if (meets(r0, r1, t_min, best)) {
        stack[top] = 0;
        near[top++] = r0;
    }
    while (top > 0) {
        --top;
        if (near[top] > best) continue; /* a nearer hit since it was pushed */
        const float *n = bvh->nodes + 8 * (size_t)stack[top];
        int32_t index = node_int(n, 3), count = node_int(n, 7);
        if (count > 0 || index < 0) {
            for (int k = index; k < index + count; k++) {
                const float *tr = bvh->triangles + 12 * (size_t)k;
                float t = tyn_triangle_hit(tr, tr + 4, tr + 8, o, d);
                if (t >= t_min && t < best) { best = t; hit = k; }
            }
            continue;
        }
        float a0, a1, b0, b1;
        slab(bvh->nodes + 8 * (size_t)index, o, inv, &a0, &a1);
        slab(bvh->nodes + 8 * (size_t)(index + 1), o, inv, &b0, &b1);
        bool ha = meets(a0, a1, t_min, best), hb = meets(b0, b1, t_min, best), a_first = a0 <= b0;
        if (ha && hb) {
            stack[top] = a_first ? index + 1 : index;
            near[top++] = a_first ? b0 : a0;
            stack[top] = a_first ? index : index + 1;
            near[top++] = a_first ? a0 : b0;
        } else if (ha || hb) {
            stack[top] = ha ? index : index + 1;
            near[top++] = ha ? a0 : b0;
        }
    }
    if (triangle) *triangle = hit >= 0 ? bvh->source[hit] : -1;
    return hit >= 0 ? best : INFINITY;
}
