/* Meshes: welding coincident vertices and linking triangles across their edges. */
#include "tyndall/geom.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/base.h"

/* ---- welding: a hash grid of cell size eps, each vertex compared with 27 cells ---- */

typedef struct weld_grid {
    int64_t *keys;      /* packed cell coordinates, INT64_MIN = empty */
    int *heads;         /* first welded vertex in the cell */
    size_t cap;
} weld_grid;

static uint64_t mix(uint64_t x)
{
    x ^= x >> 31;
    x *= 0x7fb5d329728ea185ULL;
    x ^= x >> 27;
    x *= 0x81dadef4bc2dd44dULL;
    return x ^ (x >> 33);
}

static int64_t cell_key(int64_t x, int64_t y, int64_t z)
{
    return ((x & 0x1fffff) << 42) | ((y & 0x1fffff) << 21) | (z & 0x1fffff);
}

static size_t grid_slot(const weld_grid *g, int64_t key)
{
    size_t i = (size_t)mix((uint64_t)key) & (g->cap - 1);
    while (g->keys[i] != INT64_MIN && g->keys[i] != key) i = (i + 1) & (g->cap - 1);
    return i;
}

typedef struct edge { uint32_t a, b; int32_t tri; int8_t slot, fwd; } edge;

static int cmp_edge(const void *x, const void *y)
{
    const edge *p = x, *q = y;
    if (p->a != q->a) return p->a < q->a ? -1 : 1;
    if (p->b != q->b) return p->b < q->b ? -1 : 1;
    return (p->tri > q->tri) - (p->tri < q->tri);
}

bool tyn_mesh_build(const tyn_mesh_desc *d, tyn_mesh *m, tyn_error *err)
{
    memset(m, 0, sizeof *m);
    const char *name = d->name ? d->name : "mesh";
    if (d->num_vertices <= 0 || d->num_triangles <= 0 || !d->positions) {
        tyn__set_error(err, "%s: no triangles", name);
        return false;
    }
    int nv = d->num_vertices, nt = d->num_triangles;
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int i = 0; i < nv; i++)
        for (int c = 0; c < 3; c++) {
            float v = d->positions[3 * (size_t)i + c];
            if (!isfinite(v)) {
                tyn__set_error(err, "%s: vertex %d has a non-finite coordinate", name, i);
                return false;
            }
            if (fabsf(v) > TYN_COORD_MAX) {
                tyn__set_error(err, "%s: vertex %d: expected coordinates within +-%g m of the origin, got %g", name, i,
                               TYN_COORD_MAX, (double)v);
                return false;
            }
            lo[c] = fminf(lo[c], v);
            hi[c] = fmaxf(hi[c], v);
        }
    if (d->indices)
        for (size_t i = 0; i < 3 * (size_t)nt; i++)
            if (d->indices[i] >= (uint32_t)nv) {
                tyn__set_error(err, "%s: triangle %zu uses vertex %u, but there are only %d vertices", name, i / 3,
                               d->indices[i], nv);
                return false;
            }
    double diag = sqrt((double)(hi[0] - lo[0]) * (hi[0] - lo[0]) + (double)(hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (double)(hi[2] - lo[2]) * (hi[2] - lo[2]));
    double eps = d->weld_epsilon > 0.0f ? d->weld_epsilon : 1e-6 * diag;
    if (!(eps >= 1e-12 * diag)) eps = 1e-12 * diag; /* keeps cell coordinates within int64 */
    if (!(eps > 0.0)) eps = 1e-30;                  /* all vertices at one point */

    /* weld */
    int *remap = tyn__xmalloc(sizeof(int) * (size_t)nv);
    int *next = tyn__xmalloc(sizeof(int) * (size_t)nv);
    float *pos = tyn__xmalloc(sizeof(float) * 3 * (size_t)nv);
    weld_grid g;
    g.cap = 1;
    while (g.cap < 2 * (size_t)nv) g.cap <<= 1;
    g.keys = tyn__xmalloc(sizeof(int64_t) * g.cap);
    g.heads = tyn__xmalloc(sizeof(int) * g.cap);
    for (size_t i = 0; i < g.cap; i++) g.keys[i] = INT64_MIN;
    int nw = 0;
    double inv = 1.0 / eps;
    for (int i = 0; i < nv; i++) {
        const float *p = d->positions + 3 * (size_t)i;
        int64_t cx = (int64_t)floor((p[0] - lo[0]) * inv), cy = (int64_t)floor((p[1] - lo[1]) * inv),
                cz = (int64_t)floor((p[2] - lo[2]) * inv);
        int found = -1;
        for (int dx = -1; dx <= 1 && found < 0; dx++)
            for (int dy = -1; dy <= 1 && found < 0; dy++)
                for (int dz = -1; dz <= 1 && found < 0; dz++) {
                    size_t s = grid_slot(&g, cell_key(cx + dx, cy + dy, cz + dz));
                    if (g.keys[s] == INT64_MIN) continue;
                    for (int w = g.heads[s]; w >= 0; w = next[w]) {
                        const float *q = pos + 3 * (size_t)w;
                        double ddx = p[0] - q[0], ddy = p[1] - q[1], ddz = p[2] - q[2];
                        if (ddx * ddx + ddy * ddy + ddz * ddz <= eps * eps) { found = w; break; }
                    }
                }
        if (found < 0) {
            found = nw++;
            memcpy(pos + 3 * (size_t)found, p, 3 * sizeof(float));
            size_t s = grid_slot(&g, cell_key(cx, cy, cz));
            if (g.keys[s] == INT64_MIN) { g.keys[s] = cell_key(cx, cy, cz); g.heads[s] = -1; }
            next[found] = g.heads[s];
            g.heads[s] = found;
        } else {
            m->num_welded++;
        }
        remap[i] = found;
    }
    free(g.keys);
    free(g.heads);
    free(next);

    /* triangles: drop those whose corners were welded together */
    uint32_t *idx = tyn__xmalloc(sizeof(uint32_t) * 3 * (size_t)nt);
    float *nrm = tyn__xmalloc(sizeof(float) * 9 * (size_t)nt);
    int kept = 0;
    for (int t = 0; t < nt; t++) {
        uint32_t src[3], v[3];
        for (int c = 0; c < 3; c++) {
            src[c] = d->indices ? d->indices[3 * (size_t)t + c] : (uint32_t)(3 * t + c);
            if (!d->indices && src[c] >= (uint32_t)nv) src[c] = (uint32_t)nv - 1;
            v[c] = (uint32_t)remap[src[c]];
        }
        if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0]) { m->num_collapsed++; continue; }
        const float *a = pos + 3 * (size_t)v[0], *b = pos + 3 * (size_t)v[1], *c3 = pos + 3 * (size_t)v[2];
        double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c3[0] - a[0], c3[1] - a[1], c3[2] - a[2]};
        double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (len == 0.0) m->num_degenerate++;
        for (int c = 0; c < 3; c++) {
            idx[3 * (size_t)kept + c] = v[c];
            float *out = nrm + 9 * (size_t)kept + 3 * c;
            const float *in = d->normals ? d->normals + 3 * (size_t)src[c] : NULL;
            double il = in ? sqrt((double)in[0] * in[0] + (double)in[1] * in[1] + (double)in[2] * in[2]) : 0.0;
            if (in && il > 0.0 && isfinite(il)) {
                for (int k = 0; k < 3; k++) out[k] = (float)(in[k] / il);
            } else if (len > 0.0) {
                for (int k = 0; k < 3; k++) out[k] = (float)(n[k] / len);
            } else {
                out[0] = 0.0f; out[1] = 1.0f; out[2] = 0.0f;
            }
        }
        kept++;
    }
    free(remap);
    if (kept == 0) {
        free(pos);
        free(idx);
        free(nrm);
        tyn__set_error(err, "%s: no triangles left after welding coincident vertices", name);
        return false;
    }

    /* adjacency: sort the edges by their (min, max) vertex pair and group them */
    size_t ne = 3 * (size_t)kept;
    edge *edges = tyn__xmalloc(sizeof(edge) * ne);
    for (int t = 0; t < kept; t++)
        for (int c = 0; c < 3; c++) {
            uint32_t u = idx[3 * (size_t)t + c], w = idx[3 * (size_t)t + (c + 1) % 3];
            edge *e = &edges[3 * (size_t)t + c];
            e->a = u < w ? u : w;
            e->b = u < w ? w : u;
            e->tri = t;
            e->slot = (int8_t)c;
            e->fwd = (int8_t)(u < w);
        }
    qsort(edges, ne, sizeof(edge), cmp_edge);
    int32_t *nb = tyn__xmalloc(sizeof(int32_t) * ne);
    for (size_t i = 0; i < ne;) {
        size_t j = i + 1;
        while (j < ne && edges[j].a == edges[i].a && edges[j].b == edges[i].b) j++;
        size_t count = j - i;
        if (count == 1) {
            nb[3 * (size_t)edges[i].tri + edges[i].slot] = TYN_EDGE_OPEN;
            m->num_open_edges++;
        } else if (count == 2) {
            nb[3 * (size_t)edges[i].tri + edges[i].slot] = edges[i + 1].tri;
            nb[3 * (size_t)edges[i + 1].tri + edges[i + 1].slot] = edges[i].tri;
            if (edges[i].fwd == edges[i + 1].fwd) m->num_flipped_edges++;
        } else {
            for (size_t k = i; k < j; k++) nb[3 * (size_t)edges[k].tri + edges[k].slot] = TYN_EDGE_NONMANIFOLD;
            m->num_nonmanifold_edges++;
        }
        i = j;
    }
    free(edges);

    m->num_vertices = nw;
    m->num_triangles = kept;
    m->positions = pos;
    m->indices = idx;
    m->normals = nrm;
    m->neighbors = nb;
    for (int c = 0; c < 3; c++) { m->bounds_min[c] = lo[c]; m->bounds_max[c] = hi[c]; }
    /* the triangles' planes: which side of each a light is on, with four products
     * (src/geom/shadow.c) */
    m->planes = tyn__xmalloc(sizeof(float) * 4 * (size_t)kept);
    for (int t = 0; t < kept; t++) {
        const float *a = pos + 3 * (size_t)idx[3 * t], *b = pos + 3 * (size_t)idx[3 * t + 1],
                    *c = pos + 3 * (size_t)idx[3 * t + 2];
        double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        float *pl = m->planes + 4 * (size_t)t;
        if (!(len > 0.0)) {
            pl[0] = pl[1] = pl[2] = pl[3] = 0.0f;
            continue;
        }
        for (int k = 0; k < 3; k++) pl[k] = (float)(n[k] / len);
        pl[3] = (float)(-(n[0] * a[0] + n[1] * a[1] + n[2] * a[2]) / len);
    }
    return true;
}

void tyn_mesh_bounds_placed(const tyn_mesh *me, const float M[16], float lo[3], float hi[3])
{
    for (int k = 0; k < 8; k++) {
        float p[3] = {(k & 1) ? me->bounds_max[0] : me->bounds_min[0], (k & 2) ? me->bounds_max[1] : me->bounds_min[1],
                      (k & 4) ? me->bounds_max[2] : me->bounds_min[2]};
        for (int c = 0; c < 3; c++) {
            float w = M[c] * p[0] + M[4 + c] * p[1] + M[8 + c] * p[2] + M[12 + c];
            lo[c] = fminf(lo[c], w);
            hi[c] = fmaxf(hi[c], w);
        }
    }
}

void tyn_mesh_release(tyn_mesh *m)
{
    if (!m) return;
    free(m->positions);
    free(m->indices);
    free(m->normals);
    free(m->neighbors);
    free(m->planes);
    memset(m, 0, sizeof *m);
}

bool tyn_mesh_is_closed(const tyn_mesh *m)
{
    return m->num_open_edges == 0 && m->num_nonmanifold_edges == 0;
}
