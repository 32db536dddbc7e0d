/* Procedural shapes: plane, box, sphere (icosphere), cylinder, cone, torus, heightfield.
 * Triangles are counter-clockwise seen from outside. */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/base.h"

int tyn__soup_vertex(tyn__soup *s, float px, float py, float pz, float nx, float ny, float nz)
{
    if (s->nv == s->cap_v) {
        s->cap_v = s->cap_v ? 2 * s->cap_v : 256;
        float *p = realloc(s->pos, sizeof(float) * 3 * (size_t)s->cap_v), *n = realloc(s->nrm, sizeof(float) * 3 * (size_t)s->cap_v);
        if (!p || !n) abort();
        s->pos = p;
        s->nrm = n;
    }
    float *p = s->pos + 3 * (size_t)s->nv, *n = s->nrm + 3 * (size_t)s->nv;
    p[0] = px; p[1] = py; p[2] = pz;
    n[0] = nx; n[1] = ny; n[2] = nz;
    return s->nv++;
}

void tyn__soup_triangle(tyn__soup *s, int a, int b, int c)
{
    if (s->nt == s->cap_t) {
        s->cap_t = s->cap_t ? 2 * s->cap_t : 256;
        uint32_t *i = realloc(s->idx, sizeof(uint32_t) * 3 * (size_t)s->cap_t);
        if (!i) abort();
        s->idx = i;
    }
    uint32_t *i = s->idx + 3 * (size_t)s->nt++;
    i[0] = (uint32_t)a; i[1] = (uint32_t)b; i[2] = (uint32_t)c;
}

void tyn__soup_free(tyn__soup *s)
{
    free(s->pos);
    free(s->nrm);
    free(s->idx);
    memset(s, 0, sizeof *s);
}

bool tyn__soup_to_mesh(tyn__soup *s, const char *name, tyn_mesh *out, tyn_error *err)
{
    tyn_mesh_desc d = {.positions = s->pos, .num_vertices = s->nv, .indices = s->idx, .num_triangles = s->nt,
                       .normals = s->nrm, .name = name};
    bool ok = tyn_mesh_build(&d, out, err);
    tyn__soup_free(s);
    return ok;
}

static void basis(const float n[3], float u[3], float v[3])
{
    /* u, v, n right-handed: u x v = n */
    float a[3] = {fabsf(n[0]) < 0.9f ? 1.0f : 0.0f, fabsf(n[0]) < 0.9f ? 0.0f : 1.0f, 0.0f};
    v[0] = n[1] * a[2] - n[2] * a[1];
    v[1] = n[2] * a[0] - n[0] * a[2];
    v[2] = n[0] * a[1] - n[1] * a[0];
    float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int i = 0; i < 3; i++) v[i] /= l;
    u[0] = v[1] * n[2] - v[2] * n[1];
    u[1] = v[2] * n[0] - v[0] * n[2];
    u[2] = v[0] * n[1] - v[1] * n[0];
}

void tyn__gen_plane(tyn__soup *s, const float point[3], const float normal[3], float size, int n)
{
    float u[3], v[3];
    basis(normal, u, v);
    int base = s->nv;
    for (int j = 0; j <= n; j++)
        for (int i = 0; i <= n; i++) {
            float a = size * ((float)i / n - 0.5f), b = size * ((float)j / n - 0.5f);
            tyn__soup_vertex(s, point[0] + a * u[0] + b * v[0], point[1] + a * u[1] + b * v[1],
                             point[2] + a * u[2] + b * v[2], normal[0], normal[1], normal[2]);
        }
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            int k = base + j * (n + 1) + i;
            tyn__soup_triangle(s, k, k + 1, k + n + 2);
            tyn__soup_triangle(s, k, k + n + 2, k + n + 1);
        }
}

void tyn__gen_box(tyn__soup *s, const float lo[3], const float hi[3])
{
    for (int axis = 0; axis < 3; axis++)
        for (int side = 0; side < 2; side++) {
            float n[3] = {0, 0, 0};
            n[axis] = side ? 1.0f : -1.0f;
            int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
            int base = s->nv;
            for (int k = 0; k < 4; k++) {
                float p[3];
                p[axis] = side ? hi[axis] : lo[axis];
                int i = (k == 1 || k == 2), j = (k >= 2);
                p[a1] = i ? hi[a1] : lo[a1];
                p[a2] = j ? hi[a2] : lo[a2];
                tyn__soup_vertex(s, p[0], p[1], p[2], n[0], n[1], n[2]);
            }
            /* (a1, a2, axis) is right-handed: counter-clockwise in (a1, a2) faces +axis */
            if (side) {
                tyn__soup_triangle(s, base, base + 1, base + 2);
                tyn__soup_triangle(s, base, base + 2, base + 3);
            } else {
                tyn__soup_triangle(s, base, base + 2, base + 1);
                tyn__soup_triangle(s, base, base + 3, base + 2);
            }
        }
}

long tyn__sphere_triangles(int subdivisions)
{
    long n = 20;
    for (int i = 0; i < subdivisions; i++) n *= 4;
    return n;
}

/* midpoint cache for icosphere subdivision: sorted-pair hash table */
typedef struct mid_cache { uint64_t *keys; int *vals; size_t cap; } mid_cache;

static int midpoint(tyn__soup *s, mid_cache *mc, int a, int b, const float c[3], float r)
{
    uint64_t key = a < b ? ((uint64_t)a << 32) | (uint32_t)b : ((uint64_t)b << 32) | (uint32_t)a;
    size_t i = (size_t)((key * 0x9E3779B97F4A7C15ULL) >> 20) & (mc->cap - 1);
    while (mc->keys[i] && mc->keys[i] != key + 1) i = (i + 1) & (mc->cap - 1);
    if (mc->keys[i]) return mc->vals[i];
    float *pa = s->pos + 3 * (size_t)a, *pb = s->pos + 3 * (size_t)b;
    float d[3] = {(pa[0] + pb[0]) * 0.5f - c[0], (pa[1] + pb[1]) * 0.5f - c[1], (pa[2] + pb[2]) * 0.5f - c[2]};
    float l = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int k = 0; k < 3; k++) d[k] /= l;
    int v = tyn__soup_vertex(s, c[0] + r * d[0], c[1] + r * d[1], c[2] + r * d[2], d[0], d[1], d[2]);
    mc->keys[i] = key + 1;
    mc->vals[i] = v;
    return v;
}

void tyn__gen_sphere(tyn__soup *s, const float c[3], float r, int subdivisions)
{
    const float t = 1.6180339887f;
    static const int faces[20][3] = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                     {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                                     {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    float v[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                      {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    int base = s->nv;
    for (int i = 0; i < 12; i++) {
        float l = sqrtf(v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
        tyn__soup_vertex(s, c[0] + r * v[i][0] / l, c[1] + r * v[i][1] / l, c[2] + r * v[i][2] / l, v[i][0] / l,
                         v[i][1] / l, v[i][2] / l);
    }
    long nt = 20;
    int *tri = tyn__xmalloc(sizeof(int) * 3 * (size_t)tyn__sphere_triangles(subdivisions));
    for (int f = 0; f < 20; f++)
        for (int k = 0; k < 3; k++) tri[3 * f + k] = base + faces[f][k];
    for (int level = 0; level < subdivisions; level++) {
        mid_cache mc;
        mc.cap = 1;
        while (mc.cap < (size_t)nt * 4) mc.cap <<= 1;
        mc.keys = tyn__xcalloc(mc.cap, sizeof(uint64_t));
        mc.vals = tyn__xmalloc(sizeof(int) * mc.cap);
        int *nt2 = tyn__xmalloc(sizeof(int) * 12 * (size_t)nt);
        for (long f = 0; f < nt; f++) {
            int a = tri[3 * f], b = tri[3 * f + 1], cc = tri[3 * f + 2];
            int ab = midpoint(s, &mc, a, b, c, r), bc = midpoint(s, &mc, b, cc, c, r), ca = midpoint(s, &mc, cc, a, c, r);
            int q[12] = {a, ab, ca, b, bc, ab, cc, ca, bc, ab, bc, ca};
            memcpy(nt2 + 12 * f, q, sizeof q);
        }
        free(mc.keys);
        free(mc.vals);
        free(tri);
        tri = nt2;
        nt *= 4;
    }
    for (long f = 0; f < nt; f++) tyn__soup_triangle(s, tri[3 * f], tri[3 * f + 1], tri[3 * f + 2]);
    free(tri);
}

void tyn__gen_cylinder(tyn__soup *s, const float b[3], float r, float h, int n, bool caps)
{
    int ring0 = s->nv;
    for (int i = 0; i <= n; i++) {
        float a = 2.0f * TYN__PI_F * i / n, x = cosf(a), z = -sinf(a);
        tyn__soup_vertex(s, b[0] + r * x, b[1], b[2] + r * z, x, 0, z);
        tyn__soup_vertex(s, b[0] + r * x, b[1] + h, b[2] + r * z, x, 0, z);
    }
    for (int i = 0; i < n; i++) {
        int k = ring0 + 2 * i;
        tyn__soup_triangle(s, k, k + 2, k + 3);
        tyn__soup_triangle(s, k, k + 3, k + 1);
    }
    if (!caps) return;
    for (int top = 0; top < 2; top++) {
        float y = b[1] + (top ? h : 0.0f), ny = top ? 1.0f : -1.0f;
        int c = tyn__soup_vertex(s, b[0], y, b[2], 0, ny, 0), first = s->nv;
        for (int i = 0; i < n; i++) {
            float a = 2.0f * TYN__PI_F * i / n;
            tyn__soup_vertex(s, b[0] + r * cosf(a), y, b[2] - r * sinf(a), 0, ny, 0);
        }
        for (int i = 0; i < n; i++) {
            int p = first + i, q = first + (i + 1) % n;
            if (top) tyn__soup_triangle(s, c, p, q);
            else tyn__soup_triangle(s, c, q, p);
        }
    }
}

void tyn__gen_cone(tyn__soup *s, const float b[3], float r, float h, int n, bool cap)
{
    float sl = sqrtf(r * r + h * h), ny = r / sl, nr = h / sl;
    for (int i = 0; i < n; i++) {
        float a0 = 2.0f * TYN__PI_F * i / n, a1 = 2.0f * TYN__PI_F * (i + 1) / n, am = 0.5f * (a0 + a1);
        int p = tyn__soup_vertex(s, b[0] + r * cosf(a0), b[1], b[2] - r * sinf(a0), nr * cosf(a0), ny, -nr * sinf(a0));
        int q = tyn__soup_vertex(s, b[0] + r * cosf(a1), b[1], b[2] - r * sinf(a1), nr * cosf(a1), ny, -nr * sinf(a1));
        int apex = tyn__soup_vertex(s, b[0], b[1] + h, b[2], nr * cosf(am), ny, -nr * sinf(am));
        tyn__soup_triangle(s, p, q, apex);
    }
    if (!cap) return;
    int c = tyn__soup_vertex(s, b[0], b[1], b[2], 0, -1, 0), first = s->nv;
    for (int i = 0; i < n; i++) {
        float a = 2.0f * TYN__PI_F * i / n;
        tyn__soup_vertex(s, b[0] + r * cosf(a), b[1], b[2] - r * sinf(a), 0, -1, 0);
    }
    for (int i = 0; i < n; i++) tyn__soup_triangle(s, c, first + (i + 1) % n, first + i);
}

void tyn__gen_torus(tyn__soup *s, const float c[3], float R, float r, int n, int m)
{
    int base = s->nv;
    for (int i = 0; i < n; i++) {
        float u = 2.0f * TYN__PI_F * i / n;
        for (int j = 0; j < m; j++) {
            float v = 2.0f * TYN__PI_F * j / m;
            float nx = cosf(v) * cosf(u), ny = sinf(v), nz = -cosf(v) * sinf(u);
            tyn__soup_vertex(s, c[0] + (R + r * cosf(v)) * cosf(u), c[1] + r * sinf(v), c[2] - (R + r * cosf(v)) * sinf(u),
                             nx, ny, nz);
        }
    }
    for (int i = 0; i < n; i++)
        for (int j = 0; j < m; j++) {
            int a = base + i * m + j, b = base + ((i + 1) % n) * m + j;
            int a2 = base + i * m + (j + 1) % m, b2 = base + ((i + 1) % n) * m + (j + 1) % m;
            tyn__soup_triangle(s, a, b, b2);
            tyn__soup_triangle(s, a, b2, a2);
        }
}

static float hash_noise(unsigned seed, int x, int z)
{
    uint32_t h = seed * 0x9E3779B9u ^ (uint32_t)x * 0x85EBCA6Bu ^ (uint32_t)z * 0xC2B2AE35u;
    h ^= h >> 15;
    h *= 0x2C1B3C6Du;
    h ^= h >> 12;
    return (float)(h & 0xffffff) / (float)0xffffff;
}

static float value_noise(unsigned seed, float x, float z)
{
    int ix = (int)floorf(x), iz = (int)floorf(z);
    float fx = x - ix, fz = z - iz;
    fx = fx * fx * (3 - 2 * fx);
    fz = fz * fz * (3 - 2 * fz);
    float a = hash_noise(seed, ix, iz), b = hash_noise(seed, ix + 1, iz), c = hash_noise(seed, ix, iz + 1),
          d = hash_noise(seed, ix + 1, iz + 1);
    return (a + (b - a) * fx) + ((c + (d - c) * fx) - (a + (b - a) * fx)) * fz;
}

void tyn__gen_heightfield(tyn__soup *s, const float c[3], const float size[2], int nx, int nz, const float *heights,
                          float amplitude, unsigned seed)
{
    float *y = tyn__xmalloc(sizeof(float) * (size_t)nx * nz);
    for (int j = 0; j < nz; j++)
        for (int i = 0; i < nx; i++) {
            float h;
            if (heights) h = heights[(size_t)j * nx + i];
            else {
                float u = 4.0f * i / (nx - 1), v = 4.0f * j / (nz - 1);
                h = amplitude * (value_noise(seed, u, v) + 0.5f * value_noise(seed + 1, 2 * u, 2 * v) - 0.75f);
            }
            y[(size_t)j * nx + i] = h;
        }
    float dx = size[0] / (nx - 1), dz = size[1] / (nz - 1);
    int base = s->nv;
    for (int j = 0; j < nz; j++)
        for (int i = 0; i < nx; i++) {
            float hl = y[(size_t)j * nx + (i > 0 ? i - 1 : i)], hr = y[(size_t)j * nx + (i < nx - 1 ? i + 1 : i)];
            float hd = y[(size_t)(j > 0 ? j - 1 : j) * nx + i], hu = y[(size_t)(j < nz - 1 ? j + 1 : j) * nx + i];
            float gx = (hr - hl) / (dx * ((i > 0) + (i < nx - 1))), gz = (hu - hd) / (dz * ((j > 0) + (j < nz - 1)));
            float l = sqrtf(gx * gx + 1 + gz * gz);
            tyn__soup_vertex(s, c[0] - 0.5f * size[0] + i * dx, c[1] + y[(size_t)j * nx + i], c[2] - 0.5f * size[1] + j * dz,
                             -gx / l, 1 / l, -gz / l);
        }
    for (int j = 0; j + 1 < nz; j++)
        for (int i = 0; i + 1 < nx; i++) {
            int k = base + j * nx + i;
            tyn__soup_triangle(s, k, k + nx, k + nx + 1);
            tyn__soup_triangle(s, k, k + nx + 1, k + 1);
        }
    free(y);
}
