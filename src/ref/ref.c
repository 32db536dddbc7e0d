/* The CPU reference renderer: Embree ray casting, exact lit intervals, adaptive
 * quadrature of the definitions. See docs/reference-renderer.md. The only file that
 * includes Embree. */
#include "tyndall/ref.h"

#include <embree3/rtcore.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "model/internal.h"

#define ISS_N_MU 256
#define ISS_MU0 1e-3
#define LOBE_N_PHI 1024 /* Phong azimuthal kernels tabulated over phi_R in [0, pi], cubic */

typedef struct iss_table {
    double k;                       /* extinction this table is for */
    double mu_max, scale;           /* row = asinh(mu / MU0) * scale */
    double *e;                      /* [ISS_N_MU][n_psi]: E(mu, psi) e^{mu} */
} iss_table;

struct tyn_ref_context {
    const tyn_scene *scene;
    tyn_ref_desc desc;
    int width, height;
    RTCDevice device;
    RTCScene rtc;                   /* everything: what camera rays see */
    RTCScene shadow;                /* the objects that cast shadows: what shadow rays test */
    float **normals;                /* per object: 9 per triangle, world space */
    tyn_light *lights;
    tyn_medium medium;
    double span;                    /* diagonal of the geometry's bounds */
    int n_psi;
    const double *psi, *psi_w;
    iss_table iss[3];
    int iss_of_channel[3];
    double **lobe;                  /* per material with a specular lobe: [n_psi][LOBE_N_PHI] */
    atomic_long shadow_rays, intervals, unconverged;
    double max_rel_error;
    pthread_mutex_t lock;
};

/* ---------------------------------------------------------------------------------- */

static void mat_point(const float m[16], const float p[3], float o[3])
{
    for (int c = 0; c < 3; c++) o[c] = m[c] * p[0] + m[4 + c] * p[1] + m[8 + c] * p[2] + m[12 + c];
}

static void mat_normal(const float m[16], const float n[3], float o[3])
{
    /* cofactor matrix of the upper 3x3: proportional to the inverse transpose */
    double a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6], k = m[10];
    double cof[3][3] = {{e * k - f * h, f * g - d * k, d * h - e * g},
                        {c * h - b * k, a * k - c * g, b * g - a * h},
                        {b * f - c * e, c * d - a * f, a * e - b * d}};
    double det = a * cof[0][0] + b * cof[0][1] + c * cof[0][2], s = det < 0 ? -1 : 1, r[3], l = 0;
    for (int i = 0; i < 3; i++) { r[i] = s * (cof[i][0] * n[0] + cof[i][1] * n[1] + cof[i][2] * n[2]); l += r[i] * r[i]; }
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

static bool visible(tyn_ref_context *c, const double x[3], const float s[3], double eps)
{
    double d[3] = {s[0] - x[0], s[1] - x[1], s[2] - x[2]};
    double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(l > eps)) return true;
    struct RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    struct RTCRay ray = {0};
    ray.org_x = (float)x[0];
    ray.org_y = (float)x[1];
    ray.org_z = (float)x[2];
    ray.dir_x = (float)(d[0] / l);
    ray.dir_y = (float)(d[1] / l);
    ray.dir_z = (float)(d[2] / l);
    ray.tnear = (float)eps;
    ray.tfar = (float)(l - eps);
    ray.mask = 0xffffffffu;
    rtcOccluded1(c->shadow, &ictx, &ray);
    atomic_fetch_add_explicit(&c->shadow_rays, 1, memory_order_relaxed);
    return ray.tfar >= 0.0f;
}

typedef struct ray_geom { double o[3], u[3], t, h; } ray_geom;

static void point_on(const ray_geom *g, double x, double p[3])
{
    for (int i = 0; i < 3; i++) p[i] = g->o[i] + x * g->u[i];
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* lit intervals of [0, D] (D finite); the last may be extended to infinity by the caller */
static int lit_intervals(tyn_ref_context *c, const ray_geom *g, const float s[3], double D, double *iv, int cap)
{
    int V = c->desc.visibility_samples;
    double *x = tyn__xmalloc(sizeof(double) * (size_t)(2 * V + 2));
    int n = 0;
    double eps = 1e-7 * (c->span + D);
    if (g->h > 0) {
        double a0 = atan2(-g->t, g->h), a1 = atan2(D - g->t, g->h);
        for (int i = 0; i < V; i++) {
            double a = a0 + (a1 - a0) * i / (V - 1), xi = g->t + g->h * tan(a);
            if (xi >= 0 && xi <= D) x[n++] = xi;
        }
    }
    for (int i = 0; i < V; i++) x[n++] = D * i / (V - 1);
    qsort(x, (size_t)n, sizeof *x, cmp_d);
    double hi_end = D * (1.0 - 1e-9);
    int m = 0;
    for (int i = 0; i < n; i++) {
        double xi = fmin(x[i], hi_end);
        if (m == 0 || xi > x[m - 1]) x[m++] = xi;
    }
    int count = 0;
    double p[3];
    point_on(g, x[0], p);
    bool prev = visible(c, p, s, eps);
    double start = prev ? 0.0 : -1.0;
    for (int i = 1; i < m; i++) {
        point_on(g, x[i], p);
        bool cur = visible(c, p, s, eps);
        if (cur == prev) continue;
        double lo = x[i - 1], hi = x[i];
        while (hi - lo > 1e-6 * D) {
            double mid = 0.5 * (lo + hi);
            point_on(g, mid, p);
            if (visible(c, p, s, eps) == prev) lo = mid;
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

/* ---------------------------------------------------------------------------------- */
/* Indirect single scattering without occlusion                                        */

typedef struct iss_job { tyn_ref_context *c; iss_table *t; atomic_int next; } iss_job;

static void *iss_worker(void *arg)
{
    iss_job *j = arg;
    for (;;) {
        int i = atomic_fetch_add(&j->next, 1);
        if (i >= ISS_N_MU) break;
        double mu = ISS_MU0 * sinh(i / j->t->scale);
        for (int q = 0; q < j->c->n_psi; q++) {
            double psi = j->c->psi[q];
            tyn_quad_result r = tyn_ref_dss_kernel(&j->c->scene->phase, mu, cos(psi), sin(psi), 0.0, INFINITY, 1e-7);
            j->t->e[(size_t)i * j->c->n_psi + q] = sin(psi) * r.value * exp(mu); /* E e^{mu} */
        }
    }
    return NULL;
}

static int thread_count(const tyn_ref_desc *d)
{
    if (d->threads > 0) return d->threads;
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

static void build_iss(tyn_ref_context *c, iss_table *t, double k, double lmax)
{
    t->k = k;
    t->mu_max = fmin(fmax(k * lmax, 1e-2), 300.0);
    t->scale = 1.0 / (asinh(t->mu_max / ISS_MU0) / (ISS_N_MU - 1)); /* row = asinh(mu/MU0) * scale */
    t->e = tyn__xmalloc(sizeof(double) * ISS_N_MU * (size_t)c->n_psi);
    iss_job j = {c, t, 0};
    int nt = thread_count(&c->desc);
    pthread_t th[64];
    if (nt > 64) nt = 64;
    for (int i = 0; i < nt; i++) pthread_create(&th[i], NULL, iss_worker, &j);
    for (int i = 0; i < nt; i++) pthread_join(th[i], NULL);
}

/* E e^{mu} at psi node q, cubic in the row coordinate */
static double iss_e(const iss_table *t, int n_psi, double fr, int q)
{
    if (fr < 0) fr = 0;
    if (fr > ISS_N_MU - 1) fr = ISS_N_MU - 1;
    int r0 = (int)fr;
    if (r0 > ISS_N_MU - 2) r0 = ISS_N_MU - 2;
    double w = fr - r0, v[4];
    for (int i = 0; i < 4; i++) {
        int r = r0 - 1 + i;
        if (r < 0) r = 0;
        if (r > ISS_N_MU - 1) r = ISS_N_MU - 1;
        v[i] = t->e[(size_t)r * n_psi + q];
    }
    if (r0 == 0) v[0] = 2 * v[1] - v[2];
    if (r0 + 2 > ISS_N_MU - 1) v[3] = 2 * v[2] - v[1];
    double w2 = w * w, w3 = w2 * w;
    return 0.5 * ((-w3 + 2 * w2 - w) * v[0] + (3 * w3 - 5 * w2 + 2) * v[1] + (-3 * w3 + 4 * w2 + w) * v[2] + (w3 - w2) * v[3]);
}

static double lobe_azimuth(double a, double b, double r)
{
    if (a + b <= 0.0) return 0.0;
    double phimax = a >= b ? TYN__PI : acos(-a / b);
    static const double edges[] = {0.0, 1.0 / 32, 1.0 / 16, 1.0 / 8, 1.0 / 4, 1.0 / 2, 1.0};
    const double *x = tyn__gl_nodes(8), *w = tyn__gl_weights(8);
    double s = 0;
    for (int p = 0; p < 6; p++) {
        double lo = edges[p] * phimax, hi = edges[p + 1] * phimax;
        for (int q = 0; q < 8; q++) {
            double v = a + b * cos(lo + (hi - lo) * x[q]);
            if (v > 0) s += w[q] * (hi - lo) * pow(v, r);
        }
    }
    return 2.0 * s;
}

/* the lobe's azimuthal kernel (r+1)/(2 pi) int max(0, a + b cos)^r at psi node q and angle phi, cubic in phi */
static double lobe_kernel(const double *tab, int q, double phi)
{
    double f = phi / TYN__PI * (LOBE_N_PHI - 1);
    if (f < 0) f = 0;
    if (f > LOBE_N_PHI - 1) f = LOBE_N_PHI - 1;
    int i0 = (int)f;
    if (i0 > LOBE_N_PHI - 2) i0 = LOBE_N_PHI - 2;
    double w = f - i0, v[4];
    const double *row = tab + (size_t)q * LOBE_N_PHI;
    for (int i = 0; i < 4; i++) {
        int j = i0 - 1 + i;
        /* the kernel is even in phi about 0 and about pi */
        if (j < 0) j = -j;
        if (j > LOBE_N_PHI - 1) j = 2 * (LOBE_N_PHI - 1) - j;
        v[i] = row[j];
    }
    double w2 = w * w, w3 = w2 * w;
    double g = 0.5 * ((-w3 + 2 * w2 - w) * v[0] + (3 * w3 - 5 * w2 + 2) * v[1] + (-3 * w3 + 4 * w2 + w) * v[2] + (w3 - w2) * v[3]);
    return g > 0 ? g : 0;
}

static double *build_lobe(const tyn_ref_context *c, double r)
{
    double *tab = tyn__xmalloc(sizeof(double) * (size_t)c->n_psi * LOBE_N_PHI);
    for (int q = 0; q < c->n_psi; q++)
        for (int j = 0; j < LOBE_N_PHI; j++) {
            double phi = TYN__PI * j / (LOBE_N_PHI - 1), psi = c->psi[q];
            double a = cos(psi) * cos(phi), b = fabs(sin(psi) * sin(phi)), peak = cos(psi - phi);
            tab[(size_t)q * LOBE_N_PHI + j] =
                peak > 0 && pow(peak, r) >= 1e-14 ? (r + 1) / (2 * TYN__PI) * lobe_azimuth(a, b, r) : 0.0;
        }
    return tab;
}

/* G (lobe NULL: Lambert) at (mu, phi) from the E table; includes e^{-mu} */
static double iss_g(const tyn_ref_context *c, const iss_table *t, double mu, double phi, const double *lobe)
{
    if (mu > t->mu_max * (1 + 1e-9)) mu = t->mu_max; /* beyond: e^{-mu} makes it negligible */
    double fr = asinh(mu / ISS_MU0) * t->scale, s = 0;
    double cf = cos(phi), sf = sin(phi);
    for (int q = 0; q < c->n_psi; q++) {
        double psi = c->psi[q], a = cos(psi) * cf, b = fabs(sin(psi) * sf), w;
        if (!lobe) {
            if (a >= b) w = 2 * TYN__PI * a;
            else if (a <= -b) continue;
            else w = 2 * (a * acos(-a / b) + sqrt(b * b - a * a));
        } else {
            w = lobe_kernel(lobe, q, phi);
            if (w == 0) continue;
        }
        s += c->psi_w[q] * iss_e(t, c->n_psi, fr, q) * w;
    }
    return s * exp(-mu);
}

/* ---------------------------------------------------------------------------------- */

/* radiance along one ray; *err_out (if not NULL) gets the quadratures' summed error estimate */
static void radiance(tyn_ref_context *c, const float of[3], const float df[3], int brute_steps, double out[3],
                     double *err_out)
{
    double qerr = 0;
    const tyn_scene *s = c->scene;
    ray_geom g;
    double dl = 0;
    for (int i = 0; i < 3; i++) { g.o[i] = of[i]; g.u[i] = df[i]; dl += g.u[i] * g.u[i]; }
    dl = sqrt(dl);
    for (int i = 0; i < 3; i++) g.u[i] /= dl;
    struct RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    struct RTCRayHit rh;
    memset(&rh, 0, sizeof rh);
    rh.ray.org_x = of[0]; rh.ray.org_y = of[1]; rh.ray.org_z = of[2];
    rh.ray.dir_x = (float)g.u[0]; rh.ray.dir_y = (float)g.u[1]; rh.ray.dir_z = (float)g.u[2];
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = INFINITY;
    rh.ray.mask = 0xffffffffu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(c->rtc, &ictx, &rh);
    bool hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    double d = hit ? rh.ray.tfar : INFINITY;
    const tyn_medium *m = &c->medium;
    bool fog = s->has_medium;
    double L[3] = {0, 0, 0}, surf[3] = {0, 0, 0};

    /* the surface */
    double P[3], n[3] = {0, 1, 0};
    const tyn_material *mat = NULL;
    if (hit) {
        point_on(&g, d, P);
        const tyn_object *ob = &s->objects[rh.hit.geomID];
        mat = &s->materials[ob->material];
        const float *nn = c->normals[rh.hit.geomID] + 9 * (size_t)rh.hit.primID;
        double bu = rh.hit.u, bv = rh.hit.v, bw = 1 - bu - bv, l = 0;
        for (int i = 0; i < 3; i++) { n[i] = bw * nn[i] + bu * nn[3 + i] + bv * nn[6 + i]; l += n[i] * n[i]; }
        l = sqrt(l);
        double ng[3] = {rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z};
        for (int i = 0; i < 3; i++) n[i] = l > 0 ? n[i] / l : ng[i];
        if (ng[0] * g.u[0] + ng[1] * g.u[1] + ng[2] * g.u[2] > 0) for (int i = 0; i < 3; i++) n[i] = -n[i]; /* back face */
        for (int ch = 0; ch < 3; ch++) surf[ch] = mat->diffuse[ch] * (fog ? m->ambient[ch] : 0.0);
    }
    double udn = g.u[0] * n[0] + g.u[1] * n[1] + g.u[2] * n[2], R[3];
    for (int i = 0; i < 3; i++) R[i] = g.u[i] - 2 * udn * n[i];

    for (int li = 0; li < s->num_lights; li++) {
        const tyn_light *lt = &c->lights[li];
        if (lt->type != TYN_LIGHT_POINT) continue;
        double a[3] = {lt->position[0] - g.o[0], lt->position[1] - g.o[1], lt->position[2] - g.o[2]};
        g.t = a[0] * g.u[0] + a[1] * g.u[1] + a[2] * g.u[2];
        double cx = a[1] * g.u[2] - a[2] * g.u[1], cy = a[2] * g.u[0] - a[0] * g.u[2], cz = a[0] * g.u[1] - a[1] * g.u[0];
        g.h = sqrt(cx * cx + cy * cy + cz * cz);
        if (fog) {
            double alen = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
            double D = hit ? d : fmax(g.t, 0.0) + 4.0 * (c->span + alen);
            double K[3] = {0, 0, 0};
            if (brute_steps > 0) {
                double eps = 1e-7 * (c->span + D), dx = D / brute_steps;
                for (int i = 0; i < brute_steps; i++) {
                    double x = (i + 0.5) * dx, p[3];
                    point_on(&g, x, p);
                    if (!visible(c, p, lt->position, eps)) continue;
                    double q = g.t - x, r2 = g.h * g.h + q * q, r = sqrt(r2);
                    double v = q > 0 ? g.t + g.h * g.h / (r + q) : x + r;
                    double pt = 4 * TYN__PI * tyn_phase_eval(&s->phase, atan2(g.h, q));
                    for (int ch = 0; ch < 3; ch++) K[ch] += pt * exp(-m->extinction[ch] * v) / r2 * dx;
                }
            } else {
                double iv[512];
                int ni = lit_intervals(c, &g, lt->position, D, iv, 256);
                atomic_fetch_add_explicit(&c->intervals, ni, memory_order_relaxed);
                for (int k = 0; k < ni; k++) {
                    double x0 = iv[2 * k], x1 = iv[2 * k + 1];
                    if (!hit && k == ni - 1 && x1 >= D) x1 = INFINITY;
                    for (int ch = 0; ch < 3; ch++) {
                        if (ch > 0 && m->extinction[ch] == m->extinction[ch - 1]) { K[ch] = K[ch - 1]; continue; }
                        tyn_quad_result q = tyn_ref_dss_kernel(&s->phase, m->extinction[ch], g.t, g.h, x0, x1, 1e-6);
                        if (!q.converged) atomic_fetch_add_explicit(&c->unconverged, 1, memory_order_relaxed);
                        K[ch] += q.value;
                        qerr += m->albedo[ch] * m->extinction[ch] * lt->intensity[ch] / (4 * TYN__PI) * q.error;
                    }
                }
            }
            for (int ch = 0; ch < 3; ch++) L[ch] += m->albedo[ch] * m->extinction[ch] * lt->intensity[ch] / (4 * TYN__PI) * K[ch];
        }
        if (!hit) continue;
        double ld[3] = {lt->position[0] - P[0], lt->position[1] - P[1], lt->position[2] - P[2]};
        double l = sqrt(ld[0] * ld[0] + ld[1] * ld[1] + ld[2] * ld[2]);
        if (!(l > 0)) continue;
        for (int i = 0; i < 3; i++) ld[i] /= l;
        double ndl = n[0] * ld[0] + n[1] * ld[1] + n[2] * ld[2];
        double rdl = R[0] * ld[0] + R[1] * ld[1] + R[2] * ld[2];
        double eps = 1e-6 * (c->span + l), po[3];
        for (int i = 0; i < 3; i++) po[i] = P[i] + n[i] * eps;
        if (ndl > 0 && visible(c, po, lt->position, eps)) {
            double spec = rdl > 0 ? (mat->shininess + 1) / (2 * TYN__PI) * pow(rdl, mat->shininess) : 0.0;
            for (int ch = 0; ch < 3; ch++) {
                double att = fog ? exp(-m->extinction[ch] * l) : 1.0;
                surf[ch] += lt->intensity[ch] / (l * l) * att * (mat->diffuse[ch] / TYN__PI * ndl + mat->specular[ch] * spec);
            }
        }
        if (fog && c->desc.iss == TYN_REF_ISS_UNOCCLUDED) {
            double phi = acos(fmax(-1.0, fmin(1.0, ndl))), phir = acos(fmax(-1.0, fmin(1.0, rdl)));
            for (int ch = 0; ch < 3; ch++) {
                const iss_table *t = &c->iss[c->iss_of_channel[ch]];
                double pre = m->albedo[ch] * m->extinction[ch] * lt->intensity[ch] / (4 * TYN__PI * l), mu = m->extinction[ch] * l;
                double v = 0;
                if (mat->diffuse[ch] > 0) v += mat->diffuse[ch] / TYN__PI * iss_g(c, t, mu, phi, NULL);
                if (mat->specular[ch] > 0) v += mat->specular[ch] * iss_g(c, t, mu, phir, c->lobe[s->objects[rh.hit.geomID].material]);
                surf[ch] += pre * v;
            }
        }
    }
    for (int ch = 0; ch < 3; ch++) {
        double k = fog ? m->extinction[ch] : 0.0;
        double tr = hit ? tyn_transmittance(k, d) : 0.0;
        out[ch] = L[ch] + tr * surf[ch] + (fog ? tyn_ambient_fog(m->ambient[ch], k, d) : 0.0);
        if (!hit && !fog) out[ch] = 0.0;
    }
    if (err_out) *err_out = qerr;
}

void tyn_ref_trace(tyn_ref_context *c, const float o[3], const float d[3], double rgb[3]) { radiance(c, o, d, 0, rgb, NULL); }

void tyn_ref_trace_brute(tyn_ref_context *c, const float o[3], const float d[3], int steps, double rgb[3])
{
    radiance(c, o, d, steps > 0 ? steps : 1, rgb, NULL);
}

/* ---------------------------------------------------------------------------------- */

tyn_ref_context *tyn_ref_create(const tyn_scene *s, const tyn_ref_desc *desc, tyn_error *err)
{
    tyn_ref_context *c = tyn__xcalloc(1, sizeof *c);
    c->scene = s;
    c->desc = *desc;
    if (c->desc.spp <= 0) c->desc.spp = 1;
    if (c->desc.visibility_samples <= 0) c->desc.visibility_samples = 512;
    if (c->desc.visibility_samples < 2) c->desc.visibility_samples = 2;
    c->width = desc->width > 0 ? desc->width : s->width;
    c->height = desc->height > 0 ? desc->height : s->height;
    pthread_mutex_init(&c->lock, NULL);
    c->device = rtcNewDevice(NULL);
    if (!c->device) {
        tyn__set_error(err, "reference renderer: cannot create an Embree device (error %d)", (int)rtcGetDeviceError(NULL));
        free(c);
        return NULL;
    }
    c->rtc = rtcNewScene(c->device);
    c->shadow = rtcNewScene(c->device);
    rtcSetSceneBuildQuality(c->rtc, RTC_BUILD_QUALITY_HIGH);
    rtcSetSceneBuildQuality(c->shadow, RTC_BUILD_QUALITY_HIGH);
    c->lights = tyn__xcalloc((size_t)s->num_lights + 1, sizeof *c->lights);
    tyn_transform *tr = tyn__xcalloc((size_t)s->num_objects + 1, sizeof *tr);
    tyn_scene_at_time(s, desc->time, c->lights, &c->medium, tr);
    c->normals = tyn__xcalloc((size_t)s->num_objects + 1, sizeof *c->normals);
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int i = 0; i < s->num_objects; i++) {
        const tyn_mesh *me = &s->objects[i].mesh;
        float M[16];
        tyn_transform_matrix(&tr[i], M);
        RTCGeometry geom = rtcNewGeometry(c->device, RTC_GEOMETRY_TYPE_TRIANGLE);
        float *vb = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                            (size_t)me->num_vertices);
        unsigned *ib = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                               (size_t)me->num_triangles);
        if (!vb || !ib) {
            tyn__set_error(err, "reference renderer: Embree could not allocate buffers for object %d", i);
            rtcReleaseGeometry(geom);
            free(tr);
            tyn_ref_destroy(c);
            return NULL;
        }
        for (int v = 0; v < me->num_vertices; v++) {
            mat_point(M, me->positions + 3 * (size_t)v, vb + 3 * (size_t)v);
            for (int k = 0; k < 3; k++) { lo[k] = fminf(lo[k], vb[3 * v + k]); hi[k] = fmaxf(hi[k], vb[3 * v + k]); }
        }
        memcpy(ib, me->indices, sizeof(unsigned) * 3 * (size_t)me->num_triangles);
        c->normals[i] = tyn__xmalloc(sizeof(float) * 9 * (size_t)me->num_triangles);
        for (int k = 0; k < 3 * me->num_triangles; k++) mat_normal(M, me->normals + 3 * (size_t)k, c->normals[i] + 3 * (size_t)k);
        rtcCommitGeometry(geom);
        rtcAttachGeometryByID(c->rtc, geom, (unsigned)i);
        if (s->objects[i].casts_shadows) rtcAttachGeometryByID(c->shadow, geom, (unsigned)i);
        rtcReleaseGeometry(geom);
    }
    free(tr);
    rtcCommitScene(c->rtc);
    rtcCommitScene(c->shadow);
    c->span = 0;
    if (s->num_objects > 0)
        c->span = sqrt((double)(hi[0] - lo[0]) * (hi[0] - lo[0]) + (double)(hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (double)(hi[2] - lo[2]) * (hi[2] - lo[2]));
    if (!(c->span > 0)) c->span = 1.0;
    if (s->has_medium && c->desc.iss == TYN_REF_ISS_UNOCCLUDED) {
        c->n_psi = tyn__psi_quadrature(&c->psi, &c->psi_w);
        double lmax = c->span;
        for (int i = 0; i < s->num_lights; i++) {
            double dd = 0;
            for (int k = 0; k < 3; k++) {
                double e = fmax(fabs(c->lights[i].position[k] - lo[k]), fabs(c->lights[i].position[k] - hi[k]));
                dd += e * e;
            }
            lmax = fmax(lmax, sqrt(dd));
        }
        c->lobe = tyn__xcalloc((size_t)s->num_materials + 1, sizeof *c->lobe);
        for (int i = 0; i < s->num_materials; i++) {
            const tyn_material *mt = &s->materials[i];
            if (mt->specular[0] <= 0 && mt->specular[1] <= 0 && mt->specular[2] <= 0) continue;
            for (int k = 0; k < i && !c->lobe[i]; k++) /* share between equal exponents */
                if (c->lobe[k] && s->materials[k].shininess == mt->shininess) c->lobe[i] = c->lobe[k];
            if (!c->lobe[i]) c->lobe[i] = build_lobe(c, fmax(mt->shininess, 0.0));
        }
        int nt = 0;
        for (int ch = 0; ch < 3; ch++) {
            int found = -1;
            for (int k = 0; k < nt; k++)
                if (c->iss[k].k == c->medium.extinction[ch]) found = k;
            if (found < 0) { build_iss(c, &c->iss[nt], c->medium.extinction[ch], lmax * 1.01); found = nt++; }
            c->iss_of_channel[ch] = found;
        }
    }
    return c;
}

void tyn_ref_destroy(tyn_ref_context *c)
{
    if (!c) return;
    for (int i = 0; i < 3; i++) free(c->iss[i].e);
    if (c->lobe)
        for (int i = 0; i < c->scene->num_materials; i++) {
            bool shared = false;
            for (int k = 0; k < i; k++) shared |= c->lobe[k] == c->lobe[i];
            if (!shared) free(c->lobe[i]);
        }
    free(c->lobe);
    if (c->normals)
        for (int i = 0; i < c->scene->num_objects; i++) free(c->normals[i]);
    free(c->normals);
    free(c->lights);
    if (c->rtc) rtcReleaseScene(c->rtc);
    if (c->shadow) rtcReleaseScene(c->shadow);
    if (c->device) rtcReleaseDevice(c->device);
    pthread_mutex_destroy(&c->lock);
    free(c);
}

/* ---------------------------------------------------------------------------------- */

typedef struct render_job {
    tyn_ref_context *c;
    tyn_image *img;
    atomic_int next_row, rows_done;
    double t0;
} render_job;

static void *render_worker(void *arg)
{
    render_job *j = arg;
    tyn_ref_context *c = j->c;
    int n = c->desc.spp;
    double worst = 0;
    for (;;) {
        int y = atomic_fetch_add(&j->next_row, 1);
        if (y >= c->height) break;
        for (int x = 0; x < c->width; x++) {
            double acc[3] = {0, 0, 0};
            for (int sy = 0; sy < n; sy++)
                for (int sx = 0; sx < n; sx++) {
                    float o[3], d[3];
                    double rgb[3], e;
                    tyn_ref_camera_ray(c->scene, c->width, c->height, x + (sx + 0.5) / n, y + (sy + 0.5) / n, o, d);
                    radiance(c, o, d, 0, rgb, &e);
                    double tot = rgb[0] + rgb[1] + rgb[2];
                    if (tot > 0 && e / tot > worst) worst = e / tot;
                    for (int k = 0; k < 3; k++) acc[k] += rgb[k];
                }
            float *px = j->img->data + 3 * ((size_t)y * c->width + x);
            for (int k = 0; k < 3; k++) px[k] = (float)(acc[k] / (n * n));
        }
        int done = atomic_fetch_add(&j->rows_done, 1) + 1;
        if (c->desc.progress && isatty(2)) {
            double el = tyn__now_seconds() - j->t0, eta = el / done * (c->height - done);
            int bar = 30 * done / c->height;
            pthread_mutex_lock(&c->lock);
            fprintf(stderr, "\r[%.*s%*s] %3d%%  %4.0f s left ", bar, "##############################", 30 - bar, "",
                    100 * done / c->height, eta);
            if (done == c->height) fprintf(stderr, "\n");
            pthread_mutex_unlock(&c->lock);
        }
    }
    pthread_mutex_lock(&c->lock);
    if (worst > c->max_rel_error) c->max_rel_error = worst;
    pthread_mutex_unlock(&c->lock);
    return NULL;
}

bool tyn_ref_render(const tyn_scene *s, const tyn_ref_desc *desc, tyn_image *out, tyn_ref_stats *stats, tyn_error *err)
{
    memset(out, 0, sizeof *out);
    if (desc->iss == TYN_REF_ISS_OCCLUDED && s->has_medium) {
        tyn__set_error(err, "reference renderer: indirect single scattering with occlusion is not implemented yet; "
                            "use --iss-unoccluded or --no-iss");
        return false;
    }
    double t0 = tyn__now_seconds();
    tyn_ref_context *c = tyn_ref_create(s, desc, err);
    if (!c) return false;
    if (!tyn_image_alloc(out, c->width, c->height, err)) { tyn_ref_destroy(c); return false; }
    render_job j = {c, out, 0, 0, tyn__now_seconds()};
    int nt = thread_count(desc);
    if (nt > 64) nt = 64;
    pthread_t th[64];
    for (int i = 0; i < nt; i++) pthread_create(&th[i], NULL, render_worker, &j);
    for (int i = 0; i < nt; i++) pthread_join(th[i], NULL);
    if (stats) {
        stats->seconds = tyn__now_seconds() - t0;
        stats->shadow_rays = atomic_load(&c->shadow_rays);
        stats->intervals = atomic_load(&c->intervals);
        stats->unconverged = atomic_load(&c->unconverged);
        stats->max_rel_error = c->max_rel_error;
    }
    tyn_ref_destroy(c);
    return true;
}
