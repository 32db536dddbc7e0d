/* The CPU reference renderer: Embree ray casting, exact lit intervals, adaptive
 * quadrature of the definitions. See docs/reference-renderer.md. The only file that
 * includes Embree. */
#include "tyndall/ref.h"

#include <embree3/rtcore.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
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
    double iss_tol;                 /* occluded ISS: target error relative to the unoccluded value */
    int iss_budget;                 /* occluded ISS: integrand evaluations per surface point and light */
    atomic_long iss_evals;
    atomic_long shadow_rays, intervals, unconverged;
    double max_rel_error;
    pthread_mutex_t lock;
};

/* ---------------------------------------------------------------------------------- */

static void mat_point(const float m[16], const float p[3], float o[3])
{
    for (int c = 0; c < 3; c++) o[c] = m[c] * p[0] + m[4 + c] * p[1] + m[8 + c] * p[2] + m[12 + c];
}

/* a normal through the normal matrix nm (tyn__normal_matrix), renormalised */
static void mat_normal(const float nm[9], const float n[3], float o[3])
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
static bool unoccluded(tyn_ref_context *c, const double x[3], const double w[3], double tnear, double tfar)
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

static bool visible(tyn_ref_context *c, const double x[3], const float s[3], double eps)
{
    double d[3] = {s[0] - x[0], s[1] - x[1], s[2] - x[2]};
    double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(l > eps)) return true;
    for (int i = 0; i < 3; i++) d[i] /= l;
    return unoccluded(c, x, d, eps, l - eps);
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

/* the point x sees the sun: nothing along the unit w (towards the sun) to infinity */
static bool visible_dir(tyn_ref_context *c, const double x[3], const double w[3], double eps)
{
    return unoccluded(c, x, w, eps, INFINITY);
}

/* the light at s, or the sun towards the unit sun_dir (s unused) */
static bool sees(tyn_ref_context *c, const double p[3], const float s[3], const double *sun_dir, double eps)
{
    return sun_dir ? visible_dir(c, p, sun_dir, eps) : visible(c, p, s, eps);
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
    bool prev = sees(c, p, s, sun_dir, eps);
    double start = prev ? 0.0 : -1.0;
    for (int i = 1; i < m; i++) {
        point_on(g, x[i], p);
        bool cur = sees(c, p, s, sun_dir, eps);
        if (cur == prev) continue;
        double lo = x[i - 1], hi = x[i];
        while (hi - lo > tol * D) {
            double mid = 0.5 * (lo + hi);
            point_on(g, mid, p);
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

static int lit_intervals(tyn_ref_context *c, const ray_geom *g, const float s[3], double D, int V, double tol, double *iv,
                         int cap)
{
    return lit_intervals_of(c, g, s, NULL, D, V, tol, iv, cap);
}

/* ---------------------------------------------------------------------------------- */
/* The medium's box (medium.bounds; docs/lights.md): clear air outside it                */

/* the length inside the box of the ray p + s w (w unit, s >= 0), to the distance l */
static double in_box(const tyn_medium *m, const double p[3], const double w[3], double l)
{
    double t0, t1;
    tyn_medium_span(m, p, w, &t0, &t1);
    return fmax(0.0, fmin(t1, l) - t0);
}

/* the length inside the box of the segment from a to the light at b */
static double in_box_to(const tyn_medium *m, const double a[3], const float b[3])
{
    double w[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, l = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    if (!(l > 0)) return 0.0;
    for (int i = 0; i < 3; i++) w[i] /= l;
    return in_box(m, a, w, l);
}

/* The sun's in-scattering integral along the ray g over its part [b0, xe] in the box,
 * per channel, without sigma_s E p (constant along the ray): the lit stretches (Embree
 * visibility towards the sun when occluded, the whole part otherwise) each in closed
 * form by tyn_sun_stretch, attenuated from b0 (V visibility samples, edges to tol of the
 * length); brute force (brute_steps > 0): uniform steps with the path and (occluded) a
 * visibility query at each. w: unit, towards the sun. */
static void sun_inscatter(tyn_ref_context *c, const ray_geom *g, const double w[3], double b0, double xe, bool occluded,
                          int V, double tol, int brute_steps, double S[3])
{
    const tyn_medium *m = &c->medium;
    S[0] = S[1] = S[2] = 0;
    if (!(xe > b0) || !isfinite(xe)) return;
    if (brute_steps > 0) {
        double dx = (xe - b0) / brute_steps, eps = 1e-7 * (c->span + xe);
        for (int i = 0; i < brute_steps; i++) {
            double x = b0 + (i + 0.5) * dx, p[3];
            point_on(g, x, p);
            if (occluded && !visible_dir(c, p, w, eps)) continue;
            double l = in_box(m, p, w, INFINITY);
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

/* ---------------------------------------------------------------------------------- */
/* Indirect single scattering without occlusion                                        */

typedef struct iss_job { tyn_ref_context *c; iss_table *t; atomic_int next; } iss_job;

static void iss_worker(void *arg, int part, int parts)
{
    (void)part;
    (void)parts;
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
}

static int thread_count(const tyn_ref_desc *d)
{
    if (d->threads > 0) return d->threads;
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

/* A process-wide cache of E tables, so that tests and tools making several contexts for
 * one medium build each table once (it takes seconds). An entry stays while a context
 * uses it; at most ISS_CACHE_UNUSED unused ones are kept. */
#define ISS_CACHE_UNUSED 4
typedef struct iss_entry {
    struct iss_entry *next;
    tyn_phase phase;                /* samples: an owned copy */
    double k, mu_max, *e;
    int refs;
} iss_entry;
static iss_entry *iss_cache;
static pthread_mutex_t iss_cache_lock = PTHREAD_MUTEX_INITIALIZER;

static bool same_phase(const tyn_phase *a, const tyn_phase *b)
{
    if (a->type != b->type || a->g != b->g || a->k != b->k || a->num_lobes != b->num_lobes || a->num_samples != b->num_samples)
        return false;
    for (int i = 0; i < a->num_lobes; i++)
        if (a->lobes[i].type != b->lobes[i].type || a->lobes[i].param != b->lobes[i].param ||
            a->lobes[i].weight != b->lobes[i].weight)
            return false;
    for (int i = 0; i < a->num_samples; i++)
        if (a->samples[i] != b->samples[i]) return false;
    return true;
}

static void iss_cache_release(const double *e)
{
    pthread_mutex_lock(&iss_cache_lock);
    int unused = 0;
    for (iss_entry **pp = &iss_cache; *pp;) {
        iss_entry *x = *pp;
        if (x->e == e) x->refs--;
        if (x->refs == 0 && ++unused > ISS_CACHE_UNUSED) { /* newest first: drop the oldest unused */
            *pp = x->next;
            free(x->phase.samples);
            free(x->e);
            free(x);
            continue;
        }
        pp = &x->next;
    }
    pthread_mutex_unlock(&iss_cache_lock);
}

static void build_iss(tyn_ref_context *c, iss_table *t, double k, double lmax)
{
    t->k = k;
    t->mu_max = fmin(fmax(k * lmax, 1e-2), 300.0);
    t->scale = 1.0 / (asinh(t->mu_max / ISS_MU0) / (ISS_N_MU - 1)); /* row = asinh(mu/MU0) * scale */
    const tyn_phase *ph = &c->scene->phase;
    pthread_mutex_lock(&iss_cache_lock); /* held while building: a second context waits for the first */
    for (iss_entry *x = iss_cache; x; x = x->next)
        if (x->k == k && x->mu_max == t->mu_max && same_phase(&x->phase, ph)) {
            x->refs++;
            t->e = x->e;
            pthread_mutex_unlock(&iss_cache_lock);
            return;
        }
    t->e = tyn__xmalloc(sizeof(double) * ISS_N_MU * (size_t)c->n_psi);
    iss_job j = {c, t, 0};
    tyn__parallel_for(thread_count(&c->desc), iss_worker, &j); /* the rows from a shared counter */
    iss_entry *x = tyn__xcalloc(1, sizeof *x);
    x->phase = *ph;
    if (ph->num_samples > 0) {
        x->phase.samples = tyn__xmalloc(sizeof(double) * (size_t)ph->num_samples);
        memcpy(x->phase.samples, ph->samples, sizeof(double) * (size_t)ph->num_samples);
    }
    x->k = k;
    x->mu_max = t->mu_max;
    x->e = t->e;
    x->refs = 1;
    x->next = iss_cache;
    iss_cache = x;
    pthread_mutex_unlock(&iss_cache_lock);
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
    const double *x = tyn__gauss_nodes(8), *w = tyn__gauss_weights(8);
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
/* Indirect single scattering with occlusion: the unoccluded value minus a deficit       */

#define ISS_PIXEL_TOL 2e-3  /* occluded ISS: error target relative to the pixel, all lights together */
#define ISS_VIS_SAMPLES 32   /* visibility samples along a secondary ray, each of angle and distance */
#define ISS_BRUTE_STEPS 1500 /* brute force: uniform steps along each secondary ray */

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* geometry of the ray o + x u (u unit) relative to the light at S */
static void ray_setup(ray_geom *g, const double o[3], const double u[3], const float S[3])
{
    double a[3];
    for (int i = 0; i < 3; i++) { g->o[i] = o[i]; g->u[i] = u[i]; a[i] = S[i] - o[i]; }
    g->t = dot3(a, u);
    double cx = a[1] * u[2] - a[2] * u[1], cy = a[2] * u[0] - a[0] * u[2], cz = a[0] * u[1] - a[1] * u[0];
    g->h = sqrt(cx * cx + cy * cy + cz * cz);
}

/* distance to the first surface along o + x u, or infinity */
static double first_hit(tyn_ref_context *c, const double o[3], const double u[3])
{
    struct RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    struct RTCRayHit rh;
    memset(&rh, 0, sizeof rh);
    rh.ray.org_x = (float)o[0]; rh.ray.org_y = (float)o[1]; rh.ray.org_z = (float)o[2];
    rh.ray.dir_x = (float)u[0]; rh.ray.dir_y = (float)u[1]; rh.ray.dir_z = (float)u[2];
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = INFINITY;
    rh.ray.mask = 0xffffffffu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(c->rtc, &ictx, &rh);
    return rh.hit.geomID != RTC_INVALID_GEOMETRY_ID ? (double)rh.ray.tfar : INFINITY;
}

/* far end used for a ray to infinity: past it visibility is held constant */
static double far_end(const tyn_ref_context *c, const ray_geom *g)
{
    double a[3] = {g->t * g->u[0], g->t * g->u[1], g->t * g->u[2]}, alen = sqrt(g->h * g->h + dot3(a, a));
    return fmax(g->t, 0.0) + 4.0 * (c->span + alen);
}

/* A spot light's cone (made once per light and ray) and its falloff at a point; NULL
 * stands for a point light (falloff 1) */
typedef struct spot_ray { double o[3], u[3], s[3], a[3], ci, co; } spot_ray;

static void spot_of(const tyn_light *lt, const ray_geom *g, spot_ray *sr)
{
    for (int i = 0; i < 3; i++) {
        sr->s[i] = lt->position[i];
        sr->a[i] = lt->direction[i];
        sr->o[i] = g->o[i];
        sr->u[i] = g->u[i];
    }
    sr->ci = cos(lt->inner_cone_deg * TYN__PI / 180.0);
    sr->co = cos(lt->outer_cone_deg * TYN__PI / 180.0);
}

static double falloff_at(const spot_ray *sr, const double p[3])
{
    if (!sr) return 1.0;
    double w[3] = {p[0] - sr->s[0], p[1] - sr->s[1], p[2] - sr->s[2]}, l = sqrt(dot3(w, w));
    return l > 0 ? tyn_spot_falloff(dot3(w, sr->a) / l, sr->ci, sr->co) : 1.0;
}

/* the falloff at distance x along the spot_ray's ray */
static double spot_weight(double x, void *v)
{
    const spot_ray *sr = v;
    double p[3];
    for (int i = 0; i < 3; i++) p[i] = sr->o[i] + x * sr->u[i];
    return falloff_at(sr, p);
}

/* the single scattering of a spot over a lit stretch [x0, x1] per channel, added to K:
 * clipped to the outer cone exactly; inside the inner cone the point light's kernel, in
 * the shell between them the kernel weighted by the falloff (relative tolerance tol); *qerr
 * gets the error estimates weighted by err_w per channel */
static void spot_stretch(tyn_ref_context *c, const ray_geom *g, spot_ray *sr, double x0, double x1, double tol,
                         const double err_w[3], double K[3], double *qerr)
{
    const tyn_medium *m = &c->medium;
    const tyn_phase *ph = &c->scene->phase;
    double outer[4];
    int no = tyn_cone_intervals(sr->o, sr->u, sr->s, sr->a, sr->co, x0, x1, outer);
    for (int k = 0; k < no; k++) {
        double p0 = outer[2 * k], p1 = outer[2 * k + 1], inner[4];
        int ni = sr->ci < 1.0 ? tyn_cone_intervals(sr->o, sr->u, sr->s, sr->a, sr->ci, p0, p1, inner) : 0;
        double piece[12];
        bool weighted[6];
        int np = 0;
        double cur = p0;
        for (int j = 0; j < ni; j++) {
            piece[2 * np] = cur; piece[2 * np + 1] = inner[2 * j]; weighted[np++] = true;
            piece[2 * np] = inner[2 * j]; piece[2 * np + 1] = inner[2 * j + 1]; weighted[np++] = false;
            cur = inner[2 * j + 1];
        }
        piece[2 * np] = cur; piece[2 * np + 1] = p1; weighted[np++] = true;
        for (int q = 0; q < np; q++) {
            if (!(piece[2 * q + 1] > piece[2 * q])) continue;
            for (int ch = 0; ch < 3; ch++) {
                if (ch > 0 && m->extinction[ch] == m->extinction[ch - 1]) continue;
                tyn_quad_result r = tyn_ref_dss_kernel_weighted(ph, m->extinction[ch], g->t, g->h, piece[2 * q],
                                                                piece[2 * q + 1], weighted[q] ? spot_weight : NULL, sr, tol);
                if (!r.converged) atomic_fetch_add_explicit(&c->unconverged, 1, memory_order_relaxed);
                K[ch] += r.value;
                *qerr += err_w[ch] * r.error;
            }
        }
    }
    for (int ch = 1; ch < 3; ch++)
        if (m->extinction[ch] == m->extinction[ch - 1]) K[ch] = K[ch - 1];
}

/* the kernel's weight for a light outside the medium's box: e^{-k l} for its light's path
 * l inside the box instead of the kernel's e^{-k r}, times a spot's falloff */
typedef struct box_light { spot_ray *spot; const tyn_medium *m; const float *s; const ray_geom *g; double k; } box_light;

static double box_weight(double x, void *v)
{
    const box_light *b = v;
    double p[3];
    point_on(b->g, x, p);
    double w[3] = {b->s[0] - p[0], b->s[1] - p[1], b->s[2] - p[2]}, r = sqrt(dot3(w, w));
    return falloff_at(b->spot, p) * exp(b->k * (r - in_box_to(b->m, p, b->s)));
}

/* What occlusion removes from the unoccluded in-scattering integral K(0, inf) along the
 * secondary ray from po in direction w, in two parts: DEFICIT_HIT, everything past the
 * first surface; DEFICIT_SHADOW, the stretches before it where the light is hidden.
 * blocked: w points into the surface itself (all of it is the hit part). Per channel; the
 * quadrature error estimates go to *qerr. */
enum { DEFICIT_HIT = 1, DEFICIT_SHADOW = 2 };

static void deficit_exact(tyn_ref_context *c, const double po[3], const double w[3], bool blocked, const tyn_light *lt,
                          int part, double Kd[3], double *qerr)
{
    ray_geom g;
    ray_setup(&g, po, w, lt->position);
    double thit = blocked ? 0.0 : first_hit(c, po, w);
    double sh[2 * 72 + 2];
    int ns = 0;
    if ((part & DEFICIT_SHADOW) && thit > 0) {
        double D = isfinite(thit) ? thit : far_end(c, &g), lit[2 * 64];
        int nl = lit_intervals(c, &g, lt->position, D, ISS_VIS_SAMPLES, 1e-4, lit, 64);
        double x = 0;
        for (int k = 0; k < nl; k++) {
            if (lit[2 * k] > x) { sh[2 * ns] = x; sh[2 * ns + 1] = lit[2 * k]; ns++; }
            x = lit[2 * k + 1];
        }
        if (x < D) { sh[2 * ns] = x; sh[2 * ns + 1] = isfinite(thit) ? D : INFINITY; ns++; }
    }
    if ((part & DEFICIT_HIT) && isfinite(thit)) { sh[2 * ns] = thit; sh[2 * ns + 1] = INFINITY; ns++; }
    const tyn_medium *m = &c->medium;
    for (int ch = 0; ch < 3; ch++) {
        if (ch > 0 && m->extinction[ch] == m->extinction[ch - 1]) { Kd[ch] = Kd[ch - 1]; continue; }
        Kd[ch] = 0;
        for (int k = 0; k < ns; k++) {
            tyn_quad_result q = tyn_ref_dss_kernel(&c->scene->phase, m->extinction[ch], g.t, g.h, sh[2 * k], sh[2 * k + 1], 1e-3);
            if (!q.converged) atomic_fetch_add_explicit(&c->unconverged, 1, memory_order_relaxed);
            Kd[ch] += q.value;
            if (ch == 0) *qerr += q.error;
        }
    }
}

/* The same by brute force (for the tests): uniform steps over [0, min(hit, far end)]
 * with an occlusion query each, and over [hit, far end]; no tail past the far end. */
static void deficit_brute(tyn_ref_context *c, const double po[3], const double w[3], bool blocked, const tyn_light *lt,
                          int part, double Kd[3])
{
    ray_geom g;
    ray_setup(&g, po, w, lt->position);
    double thit = blocked ? 0.0 : first_hit(c, po, w), D = far_end(c, &g), eps = 1e-7 * (c->span + D);
    for (int ch = 0; ch < 3; ch++) Kd[ch] = 0;
    for (int stretch = 0; stretch < 2; stretch++) {
        double x0 = stretch == 0 ? 0.0 : fmin(thit, D), x1 = stretch == 0 ? fmin(thit, D) : D;
        if (!(part & (stretch == 0 ? DEFICIT_SHADOW : DEFICIT_HIT)) || !(x1 > x0)) continue;
        double dx = (x1 - x0) / ISS_BRUTE_STEPS;
        for (int i = 0; i < ISS_BRUTE_STEPS; i++) {
            double x = x0 + (i + 0.5) * dx, p[3];
            point_on(&g, x, p);
            if (stretch == 0 && visible(c, p, lt->position, eps)) continue;
            double q = g.t - x, r2 = g.h * g.h + q * q, r = sqrt(r2);
            double v = q > 0 ? g.t + g.h * g.h / (r + q) : x + r;
            double pt = 4 * TYN__PI * tyn_phase_eval(&c->scene->phase, atan2(g.h, q));
            for (int ch = 0; ch < 3; ch++) Kd[ch] += pt * exp(-c->medium.extinction[ch] * v) / r2 * dx;
        }
    }
}

/* The deficit along the secondary ray from po in direction w of a spot light or of any
 * light in a medium that ends, relative to the point light's K(0, inf) in the unbounded
 * medium times fall_p (the falloff towards the surface point, 1 for a point light):
 * fall_p K(0, inf) - int s^2 V K_box over the lit stretches (occluded: before the first
 * surface, with Embree visibility; unoccluded: the whole ray, V = 1), K_box the kernel
 * as the view ray's (its part in the box, attenuated from the box's entry b0, a light
 * outside the box weighted by its path inside). Signed. For a spot in an unbounded
 * medium, or a light and point inside the box, it vanishes towards the light (s^2 =
 * fall_p there), so the cubature never meets the 1/psi peak there. Per channel. */
static void deficit_general(tyn_ref_context *c, const double po[3], const double w[3], bool blocked, const tyn_light *lt,
                            bool occluded, double fall_p, double Kd[3], double *qerr)
{
    ray_geom g;
    ray_setup(&g, po, w, lt->position);
    spot_ray sr, *spot = NULL;
    if (lt->type == TYN_LIGHT_SPOT) spot_of(lt, &g, spot = &sr);
    const tyn_medium *m = &c->medium;
    double lit[2 * 64];
    int nl = 1;
    lit[0] = 0;
    lit[1] = INFINITY;
    if (occluded) {
        double thit = blocked ? 0.0 : first_hit(c, po, w);
        nl = 0;
        if (thit > 0) {
            double D = isfinite(thit) ? thit : far_end(c, &g);
            nl = lit_intervals(c, &g, lt->position, D, ISS_VIS_SAMPLES, 1e-4, lit, 64);
            if (!isfinite(thit) && nl > 0 && lit[2 * nl - 1] >= D) lit[2 * nl - 1] = INFINITY;
        }
    }
    double b0, b1;
    tyn_medium_span(m, po, w, &b0, &b1);
    bool outside = !tyn_medium_contains(m, lt->position);
    static const double err_w[3] = {1, 0, 0};
    double S[3] = {0, 0, 0};
    for (int k = 0; k < nl; k++) {
        double x0 = fmax(lit[2 * k], b0), x1 = fmin(lit[2 * k + 1], b1);
        if (!(x1 > x0)) continue;
        if (spot && !outside) {
            spot_stretch(c, &g, spot, x0, x1, 1e-3, err_w, S, qerr);
            continue;
        }
        box_light bl = {.spot = spot, .m = m, .s = lt->position, .g = &g};
        for (int ch = 0; ch < 3; ch++) {
            if (ch > 0 && m->extinction[ch] == m->extinction[ch - 1]) { S[ch] = S[ch - 1]; continue; }
            bl.k = m->extinction[ch];
            tyn_quad_result q = outside ? tyn_ref_dss_kernel_weighted(&c->scene->phase, bl.k, g.t, g.h, x0, x1, box_weight, &bl, 1e-3)
                                        : tyn_ref_dss_kernel(&c->scene->phase, bl.k, g.t, g.h, x0, x1, 1e-3);
            if (!q.converged) atomic_fetch_add_explicit(&c->unconverged, 1, memory_order_relaxed);
            S[ch] += q.value;
            if (ch == 0) *qerr += q.error;
        }
    }
    for (int ch = 0; ch < 3; ch++) {
        if (ch > 0 && m->extinction[ch] == m->extinction[ch - 1]) { Kd[ch] = Kd[ch - 1]; continue; }
        tyn_quad_result q = tyn_ref_dss_kernel(&c->scene->phase, m->extinction[ch], g.t, g.h, 0.0, INFINITY, 1e-3);
        if (!q.converged) atomic_fetch_add_explicit(&c->unconverged, 1, memory_order_relaxed);
        /* (S is 0 where the ray misses the box, whose b0 may then be infinite) */
        Kd[ch] = fall_p * q.value - (S[ch] != 0 && b0 > 0 ? exp(m->extinction[ch] * b0) * S[ch] : S[ch]);
        if (ch == 0) *qerr += fall_p * q.error;
    }
}

/* The same by brute force (for the tests): ISS_BRUTE_STEPS uniform steps in the angle th
 * at the point between the ray and the light, over the whole ray (dx / r^2 = dth / h),
 * each step's integrand fall_p e^{-k (x + r)} minus, inside the box, s^2 V e^{-k (x - b0
 * + l)} (l: the light's path inside the box; V: an occlusion query and 0 past the first
 * surface when occluded, else 1). */
static void deficit_general_brute(tyn_ref_context *c, const double po[3], const double w[3], bool blocked,
                                  const tyn_light *lt, bool occluded, double fall_p, double Kd[3])
{
    ray_geom g;
    ray_setup(&g, po, w, lt->position);
    spot_ray sr, *spot = NULL;
    if (lt->type == TYN_LIGHT_SPOT) spot_of(lt, &g, spot = &sr);
    const tyn_medium *m = &c->medium;
    for (int ch = 0; ch < 3; ch++) Kd[ch] = 0;
    if (!(g.h > 0)) return;
    double thit = occluded ? (blocked ? 0.0 : first_hit(c, po, w)) : INFINITY, b0, b1;
    tyn_medium_span(m, po, w, &b0, &b1);
    double th0 = atan2(g.h, g.t), dth = (TYN__PI - th0) / ISS_BRUTE_STEPS, eps = 1e-7 * c->span;
    for (int i = 0; i < ISS_BRUTE_STEPS; i++) {
        double th = th0 + (i + 0.5) * dth, x = g.t - g.h / tan(th), r = g.h / sin(th), p[3];
        point_on(&g, x, p);
        bool in = x >= b0 && x <= b1;
        double V = !in ? 0.0 : !occluded ? 1.0 : x < thit && visible(c, p, lt->position, eps * (1 + x)) ? 1.0 : 0.0;
        double s2 = V > 0 ? falloff_at(spot, p) : 0.0, l = m->bounded ? in_box_to(m, p, lt->position) : r;
        double pt = 4 * TYN__PI * tyn_phase_eval(&c->scene->phase, th);
        for (int ch = 0; ch < 3; ch++) {
            double k = m->extinction[ch];
            Kd[ch] += pt * (fall_p * exp(-k * (x + r)) - (s2 > 0 ? s2 * exp(-k * (x - b0 + l)) : 0.0)) * dth / g.h;
        }
    }
}

/* The sun's in-scattered radiance arriving at po from direction w, without sigma_s E: the
 * phase at the angle to the sun times sun_inscatter along the backward ray in the box,
 * up to the first surface when occluded (none when w points into the surface). */
static void sun_arriving(tyn_ref_context *c, const double po[3], const double w[3], const double sun[3], bool blocked,
                         bool occluded, bool brute, double k3[3])
{
    ray_geom g = {.t = 0, .h = 0};
    for (int i = 0; i < 3; i++) { g.o[i] = po[i]; g.u[i] = w[i]; }
    double b0, b1, S[3];
    tyn_medium_span(&c->medium, po, w, &b0, &b1);
    double xe = !occluded ? b1 : blocked ? 0.0 : fmin(b1, first_hit(c, po, w));
    sun_inscatter(c, &g, sun, b0, xe, occluded, 4 * ISS_VIS_SAMPLES, 1e-4, brute ? ISS_BRUTE_STEPS : 0, S);
    double ph = tyn_phase_eval(&c->scene->phase, acos(fmax(-1.0, fmin(1.0, dot3(w, sun)))));
    for (int ch = 0; ch < 3; ch++) k3[ch] = ph * S[ch];
}

/* an orthonormal frame (t, b, z) around the unit vector z */
static void frame_around(const double z[3], double t[3], double b[3])
{
    double a[3] = {fabs(z[0]) < 0.9 ? 1.0 : 0.0, fabs(z[0]) < 0.9 ? 0.0 : 1.0, 0.0};
    t[0] = a[1] * z[2] - a[2] * z[1]; t[1] = a[2] * z[0] - a[0] * z[2]; t[2] = a[0] * z[1] - a[1] * z[0];
    double l = sqrt(dot3(t, t));
    for (int i = 0; i < 3; i++) t[i] /= l;
    b[0] = z[1] * t[2] - z[2] * t[1]; b[1] = z[2] * t[0] - z[0] * t[2]; b[2] = z[0] * t[1] - z[1] * t[0];
}

/* One surface point and light: the deficit integrand over directions w, parametrised by
 * the angle psi to the light and the azimuth phi around it. In those coordinates
 * dw = sin psi dpsi dphi cancels the in-scattering's 1/psi peak towards the light, so
 * the integrand (BRDF x deficit x sin psi) is bounded; what is left are the
 * discontinuities at silhouettes seen from P and the BRDF's lobe, which the adaptive
 * cubature below refines. */
typedef struct iss_site {
    tyn_ref_context *c;
    double po[3], ng[3], n[3], R[3], ld[3], t[3], b[3], r;
    const tyn_material *mat;
    const tyn_light *lt;
    bool brute;
    bool general, occluded;         /* a spot's or a bounded medium's deficit (deficit_general); occlusion counted */
    bool sun;                       /* the sun's radiance itself (sun_arriving), not a deficit; ld towards the sun */
    double fall_p;                  /* a spot's falloff towards the surface point */
    double cuts[8];                 /* azimuths the first level's cells must not straddle */
    int ncuts;
    double qerr;
    int evals;
} iss_site;

static void site_eval(iss_site *st, double psi, double phi, double f[3])
{
    double sp = sin(psi), cp = cos(psi), w[3];
    for (int k = 0; k < 3; k++) w[k] = cp * st->ld[k] + sp * (cos(phi) * st->t[k] + sin(phi) * st->b[k]);
    double cn = dot3(w, st->n), cr = dot3(w, st->R);
    double wd = cn > 0 ? cn / TYN__PI : 0.0, ws = cr > 0 ? (st->r + 1) / (2 * TYN__PI) * pow(cr, st->r) : 0.0;
    double g[3], any = 0;
    for (int ch = 0; ch < 3; ch++) any += g[ch] = st->mat->diffuse[ch] * wd + st->mat->specular[ch] * ws;
    if (!(any > 0) || !(sp > 0)) { f[0] = f[1] = f[2] = 0; return; }
    bool blocked = dot3(w, st->ng) <= 0;
    double k3[3], q = 0;
    if (st->sun) sun_arriving(st->c, st->po, w, st->ld, blocked, st->occluded, st->brute, k3);
    else if (st->general && st->brute) deficit_general_brute(st->c, st->po, w, blocked, st->lt, st->occluded, st->fall_p, k3);
    else if (st->general) deficit_general(st->c, st->po, w, blocked, st->lt, st->occluded, st->fall_p, k3, &q);
    else if (st->brute) deficit_brute(st->c, st->po, w, blocked, st->lt, DEFICIT_HIT | DEFICIT_SHADOW, k3);
    else deficit_exact(st->c, st->po, w, blocked, st->lt, DEFICIT_HIT | DEFICIT_SHADOW, k3, &q);
    st->qerr += q * g[0] * sp;
    st->evals++;
    for (int ch = 0; ch < 3; ch++) f[ch] = g[ch] * k3[ch] * sp;
}

typedef struct iss_cell {
    double psi0, phi0, dpsi, dphi;
    double sub[4][3];               /* the integrand at the centres of the four quarters */
    double q[3], err;               /* the quarters' estimate; half its difference from the centre's */
} iss_cell;

static void cell_fill(iss_site *st, iss_cell *cl, const double centre[3])
{
    double a = cl->dpsi * cl->dphi / 4;
    cl->err = 0;
    for (int i = 0; i < 4; i++)
        site_eval(st, cl->psi0 + cl->dpsi * (0.25 + 0.5 * (i & 1)), cl->phi0 + cl->dphi * (0.25 + 0.5 * (i >> 1)), cl->sub[i]);
    for (int ch = 0; ch < 3; ch++) {
        cl->q[ch] = a * (cl->sub[0][ch] + cl->sub[1][ch] + cl->sub[2][ch] + cl->sub[3][ch]);
        cl->err = fmax(cl->err, 0.5 * fabs(cl->q[ch] - 4 * a * centre[ch]));
    }
}

/* The azimuths around ld (the direction from P to a spot's apex, in the frame t, b) of the
 * half-planes through that line that touch the spot's cone of cosine c (the axis a unit):
 * seen from P, the cone's edge runs along them from the apex, whatever the polar angle, so
 * the ISS integrand steps there (a hard edge) or bends; none where P is inside the cone
 * or its mirror. The plane at azimuth f has the normal m = -sin f t + cos f b, and touches
 * the cone where |m . a| = sin(half-angle): R cos(f + d) = +-s, R cos d = a.b, R sin d = a.t. */
static int cone_azimuths(const double t[3], const double b[3], const float a[3], double c, double out[4])
{
    double at = 0, ab = 0;
    for (int i = 0; i < 3; i++) { at += a[i] * t[i]; ab += a[i] * b[i]; }
    double R = sqrt(at * at + ab * ab), s = sqrt(fmax(0.0, 1 - c * c));
    if (!(R > s)) return 0;
    double d = atan2(at, ab), q = acos(s / R), f[4] = {-d + q, -d - q, -d + TYN__PI + q, -d + TYN__PI - q};
    for (int k = 0; k < 4; k++) out[k] = f[k] - 2 * TYN__PI * floor(f[k] / (2 * TYN__PI));
    return 4;
}

/* The deficit integral per channel by adaptive cubature: 4 x 8 cells (the sun: 8 x 16), then the cell with
 * the largest error is split into its quarters (whose centres are known) until the summed
 * error estimate is below tol (or rel times the largest channel's estimate) or the
 * evaluation budget is spent; returns that error estimate. */
static double site_integrate(iss_site *st, double tol, double rel, int budget, double out[3])
{
    /* the sun's first level is finer: its cubature carries all of the ISS, and a sunbeam
     * seen from P can be narrow */
    int NP = st->sun ? 8 : 4, NA = st->sun ? 16 : 8;
    int cap = NP * (NA + st->ncuts) + 3 * (budget / 16 + 1), nc = 0;
    iss_cell *cells = tyn__xmalloc(sizeof *cells * (size_t)cap);
    /* the azimuths in pieces at the cuts (one piece, [0, 2 pi), without), each piece in
     * cells of at most 2 pi / NA */
    double edge[9];
    int ne = st->ncuts;
    for (int k = 0; k < ne; k++) edge[k] = st->cuts[k];
    if (ne == 0) edge[ne++] = 0.0;
    qsort(edge, (size_t)ne, sizeof *edge, cmp_d);
    edge[ne] = edge[0] + 2 * TYN__PI;
    for (int i = 0; i < NP; i++)
        for (int e = 0; e < ne; e++) {
            double span = edge[e + 1] - edge[e];
            int cuts = (int)ceil(span / (2 * TYN__PI / NA) - 1e-9);
            for (int j = 0; j < cuts; j++) {
                iss_cell *cl = &cells[nc++];
                cl->dpsi = TYN__PI / NP;
                cl->dphi = span / cuts;
                cl->psi0 = i * cl->dpsi;
                cl->phi0 = edge[e] + j * cl->dphi;
                double centre[3];
                site_eval(st, cl->psi0 + cl->dpsi / 2, cl->phi0 + cl->dphi / 2, centre);
                cell_fill(st, cl, centre);
            }
        }
    for (;;) {
        double total = 0, sum[3] = {0, 0, 0};
        int worst = 0;
        for (int i = 0; i < nc; i++) {
            total += cells[i].err;
            for (int ch = 0; ch < 3; ch++) sum[ch] += cells[i].q[ch];
            if (cells[i].err > cells[worst].err) worst = i;
        }
        double scale = fmax(fabs(sum[0]), fmax(fabs(sum[1]), fabs(sum[2])));
        if (total <= fmax(tol, rel * scale) || st->evals + 16 > budget || nc + 3 > cap) break;
        iss_cell parent = cells[worst];
        for (int k = 0; k < 4; k++) {
            iss_cell *cl = k == 0 ? &cells[worst] : &cells[nc++];
            cl->dpsi = parent.dpsi / 2;
            cl->dphi = parent.dphi / 2;
            cl->psi0 = parent.psi0 + cl->dpsi * (k & 1);
            cl->phi0 = parent.phi0 + cl->dphi * (k >> 1);
            cell_fill(st, cl, parent.sub[k]);
        }
    }
    double err = 0;
    out[0] = out[1] = out[2] = 0;
    for (int i = 0; i < nc; i++) {
        for (int ch = 0; ch < 3; ch++) out[ch] += cells[i].q[ch];
        err += cells[i].err;
    }
    free(cells);
    return err;
}

/* the unoccluded ISS of one light at a surface point, per channel, from the E table */
static void iss_unoccluded(const tyn_ref_context *c, int mi, const tyn_light *lt, double l, double ndl, double rdl,
                           double v[3])
{
    const tyn_medium *m = &c->medium;
    const tyn_material *mat = &c->scene->materials[mi];
    double phi = acos(fmax(-1.0, fmin(1.0, ndl))), phir = acos(fmax(-1.0, fmin(1.0, rdl)));
    for (int ch = 0; ch < 3; ch++) {
        const iss_table *t = &c->iss[c->iss_of_channel[ch]];
        double pre = m->albedo[ch] * m->extinction[ch] * lt->intensity[ch] / (4 * TYN__PI * l), mu = m->extinction[ch] * l;
        double g = 0;
        if (mat->diffuse[ch] > 0) g += mat->diffuse[ch] / TYN__PI * iss_g(c, t, mu, phi, NULL);
        if (mat->specular[ch] > 0) g += mat->specular[ch] * iss_g(c, t, mu, phir, c->lobe[mi]);
        v[ch] = pre * g;
    }
}

/* both the light and the surface point are in the medium's box (always, unbounded): the
 * surface tables' attenuation is then the true one, the box only cuts rays short */
static bool light_and_point_in_box(const tyn_medium *m, const tyn_light *lt, const double P[3])
{
    const float Pf[3] = {(float)P[0], (float)P[1], (float)P[2]};
    return tyn_medium_contains(m, lt->position) && tyn_medium_contains(m, Pf);
}

/* Subtracts from surf what occlusion (if occluded) removes from one light's ISS at P, and
 * for a spot what its falloff over the in-scattering rays changes from fall_p times the
 * point light's (d: distance from the eye; v: the point light's unoccluded ISS there,
 * from the table); returns the error estimate, in radiance at the eye. */
static double iss_deficit(tyn_ref_context *c, const double P[3], const double ng[3], const double n[3], const double R[3],
                          const tyn_material *mat, const tyn_light *lt, const double ld[3], const double v[3], bool brute,
                          bool occluded, double fall_p, double tol_abs, double surf[3], double d)
{
    const tyn_medium *m = &c->medium;
    bool spot = lt->type == TYN_LIGHT_SPOT;
    iss_site st = {.c = c, .mat = mat, .lt = lt, .brute = brute, .r = fmax(mat->shininess, 0.0),
                   .general = spot || m->bounded, .occluded = occluded, .fall_p = fall_p};
    double eps = 1e-6 * c->span, pre[3], u = 0;
    for (int i = 0; i < 3; i++) {
        st.po[i] = P[i] + ng[i] * eps;
        st.ng[i] = ng[i]; st.n[i] = n[i]; st.R[i] = R[i]; st.ld[i] = ld[i];
    }
    frame_around(ld, st.t, st.b);
    if (spot) {
        st.ncuts = cone_azimuths(st.t, st.b, lt->direction, cos(lt->outer_cone_deg * TYN__PI / 180.0), st.cuts);
        if (lt->inner_cone_deg > 0)
            st.ncuts += cone_azimuths(st.t, st.b, lt->direction, cos(lt->inner_cone_deg * TYN__PI / 180.0),
                                      st.cuts + st.ncuts);
    }
    for (int ch = 0; ch < 3; ch++) {
        pre[ch] = m->albedo[ch] * m->extinction[ch] * lt->intensity[ch] / (4 * TYN__PI);
        if (pre[ch] > 0) u = fmax(u, v[ch] / pre[ch]); /* the unoccluded value in the integral's units */
    }
    /* target: tol of the light's unoccluded ISS (a spot's: of fall_p times it), or tol_abs
     * at the eye, whichever is larger */
    if (spot) u *= fall_p;
    double tol = fmax(c->iss_tol * u, tol_abs / fmax(pre[0] * tyn_transmittance(m->extinction[0], d), 1e-300));
    double out[3];
    /* a spot: twice the directions (the cone's edges seen from P are more to resolve) */
    /* the light or P outside the box: the table's attenuation is wrong there and the
     * cubature carries the bulk, four times the directions */
    bool within = light_and_point_in_box(m, lt, P);
    double e = site_integrate(&st, tol, 0.0, (!within ? 4 : spot ? 2 : 1) * c->iss_budget, out);
    atomic_fetch_add_explicit(&c->iss_evals, st.evals, memory_order_relaxed);
    for (int ch = 0; ch < 3; ch++) surf[ch] -= pre[ch] * out[ch];
    return pre[0] * tyn_transmittance(m->extinction[0], d) * (e + st.qerr);
}

/* ---------------------------------------------------------------------------------- */

/* Adds to surf the ISS of the sun at P: no table (the paper's tables are a point
 * light's), the cubature over the directions (around the sun's direction, where the
 * phase function peaks) of the BRDF times sun_arriving, to iss_tol of its value or
 * tol_abs at the eye; returns the error estimate, in radiance at the eye. */
static double iss_sun(tyn_ref_context *c, const double P[3], const double ng[3], const double n[3], const double R[3],
                      const tyn_material *mat, const tyn_light *lt, bool brute, bool occluded, double tol_abs, double surf[3],
                      double d)
{
    const tyn_medium *m = &c->medium;
    iss_site st = {.c = c, .mat = mat, .lt = lt, .brute = brute, .r = fmax(mat->shininess, 0.0), .sun = true,
                   .occluded = occluded, .fall_p = 1.0};
    double eps = 1e-6 * c->span, pre[3];
    for (int i = 0; i < 3; i++) {
        st.po[i] = P[i] + ng[i] * eps;
        st.ng[i] = ng[i]; st.n[i] = n[i]; st.R[i] = R[i]; st.ld[i] = -lt->direction[i];
    }
    frame_around(st.ld, st.t, st.b);
    for (int ch = 0; ch < 3; ch++) pre[ch] = m->albedo[ch] * m->extinction[ch] * lt->intensity[ch];
    double out[3];
    /* four times the directions: no table carries the bulk, the cubature is all of it */
    double e = site_integrate(&st, tol_abs / fmax(pre[0] * tyn_transmittance(m->extinction[0], d), 1e-300), c->iss_tol,
                              4 * c->iss_budget, out);
    atomic_fetch_add_explicit(&c->iss_evals, st.evals, memory_order_relaxed);
    for (int ch = 0; ch < 3; ch++) surf[ch] += pre[ch] * out[ch];
    return pre[0] * tyn_transmittance(m->extinction[0], d) * e;
}

/* A directional light (the sun; docs/lights.md): irradiance E along its direction, which
 * enters the medium's box unattenuated. Along the view ray the scattering angle is
 * constant, so each lit stretch inside [b0, b1] is tyn_sun_stretch's closed form
 * (sun_inscatter). Surfaces: E e^{-k l} with l the path towards the sun inside the box,
 * if the sun is not hidden. Adds to L and surf. */
static void sun_light(tyn_ref_context *c, const ray_geom *g, const tyn_light *lt, bool hit, double d, double b0, double b1,
                      int brute_steps, const double P[3], const double n[3], const double R[3], const tyn_material *mat,
                      double L[3], double surf[3])
{
    const tyn_scene *s = c->scene;
    const tyn_medium *m = &c->medium;
    bool fog = s->has_medium;
    double w[3] = {-lt->direction[0], -lt->direction[1], -lt->direction[2]};
    double xe = fmin(hit ? d : INFINITY, b1);
    if (fog && xe > b0 && isfinite(xe)) {
        double ph = tyn_phase_eval(&s->phase, acos(fmax(-1.0, fmin(1.0, dot3(g->u, w))))), S[3];
        sun_inscatter(c, g, w, b0, xe, true, c->desc.visibility_samples, 1e-6, brute_steps, S);
        for (int ch = 0; ch < 3; ch++) L[ch] += m->albedo[ch] * m->extinction[ch] * lt->intensity[ch] * ph * S[ch];
    }
    if (!hit) return;
    double ndl = dot3(n, w), rdl = dot3(R, w), eps = 1e-6 * c->span, po[3];
    for (int i = 0; i < 3; i++) po[i] = P[i] + n[i] * eps;
    if (!(ndl > 0) || !visible_dir(c, po, w, eps)) return;
    double spec = rdl > 0 ? (mat->shininess + 1) / (2 * TYN__PI) * pow(rdl, mat->shininess) : 0.0;
    double l = fog ? in_box(m, P, w, INFINITY) : 0.0;
    for (int ch = 0; ch < 3; ch++)
        surf[ch] += lt->intensity[ch] * (fog ? exp(-m->extinction[ch] * l) : 1.0) *
                    (mat->diffuse[ch] / TYN__PI * ndl + mat->specular[ch] * spec);
}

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
    bool any_spot = false;

    /* the surface */
    double P[3], n[3] = {0, 1, 0}, ng[3] = {0, 1, 0};
    const tyn_material *mat = NULL;
    int ob_mat = 0;
    if (hit) {
        point_on(&g, d, P);
        ob_mat = s->objects[rh.hit.geomID].material;
        mat = &s->materials[ob_mat];
        const float *nn = c->normals[rh.hit.geomID] + 9 * (size_t)rh.hit.primID;
        double bu = rh.hit.u, bv = rh.hit.v, bw = 1 - bu - bv, l = 0;
        for (int i = 0; i < 3; i++) { n[i] = bw * nn[i] + bu * nn[3 + i] + bv * nn[6 + i]; l += n[i] * n[i]; }
        l = sqrt(l);
        ng[0] = rh.hit.Ng_x; ng[1] = rh.hit.Ng_y; ng[2] = rh.hit.Ng_z;
        double lg = sqrt(dot3(ng, ng));
        for (int i = 0; i < 3; i++) ng[i] = lg > 0 ? ng[i] / lg : 0.0;
        for (int i = 0; i < 3; i++) n[i] = l > 0 ? n[i] / l : ng[i];
        if (dot3(ng, g.u) > 0) /* back face: both normals to the viewer's side */
            for (int i = 0; i < 3; i++) { n[i] = -n[i]; ng[i] = -ng[i]; }
        for (int ch = 0; ch < 3; ch++) surf[ch] = mat->diffuse[ch] * (fog ? m->ambient[ch] : 0.0);
    }
    double udn = g.u[0] * n[0] + g.u[1] * n[1] + g.u[2] * n[2], R[3];
    for (int i = 0; i < 3; i++) R[i] = g.u[i] - 2 * udn * n[i];
    /* the view ray's part in the medium (all of it without bounds): light scatters in
     * [b0, b1] only, attenuated from b0 on; ld_path is the medium's length before d */
    double b0, b1;
    tyn_medium_span(m, g.o, g.u, &b0, &b1);
    if (!fog || !(b1 > b0)) b0 = b1 = 0;
    double ld_path = fog ? (m->bounded ? fmax(0.0, fmin(d, b1) - b0) : d) : 0.0;

    for (int li = 0; li < s->num_lights; li++) {
        const tyn_light *lt = &c->lights[li];
        if (lt->type == TYN_LIGHT_DIRECTIONAL) {
            sun_light(c, &g, lt, hit, d, b0, b1, brute_steps, P, n, R, mat, L, surf);
            continue;
        }
        double a[3] = {lt->position[0] - g.o[0], lt->position[1] - g.o[1], lt->position[2] - g.o[2]};
        g.t = a[0] * g.u[0] + a[1] * g.u[1] + a[2] * g.u[2];
        double cx = a[1] * g.u[2] - a[2] * g.u[1], cy = a[2] * g.u[0] - a[0] * g.u[2], cz = a[0] * g.u[1] - a[1] * g.u[0];
        g.h = sqrt(cx * cx + cy * cy + cz * cz);
        spot_ray spot_cone, *spot = NULL;
        if (lt->type == TYN_LIGHT_SPOT) spot_of(lt, &g, spot = &spot_cone);
        if (fog) {
            double alen = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]), pre[3];
            for (int ch = 0; ch < 3; ch++) pre[ch] = m->albedo[ch] * m->extinction[ch] * lt->intensity[ch] / (4 * TYN__PI);
            double D = hit ? d : fmax(g.t, 0.0) + 4.0 * (c->span + alen);
            double K[3] = {0, 0, 0};
            /* a light outside the medium's box: its light is attenuated only inside it */
            bool outside = !tyn_medium_contains(m, lt->position);
            if (brute_steps > 0) {
                /* uniform steps over the ray's part in the medium */
                double xa = m->bounded ? b0 : 0.0, xb = m->bounded ? fmin(D, b1) : D;
                double eps = 1e-7 * (c->span + D), dx = (xb - xa) / brute_steps;
                for (int i = 0; i < brute_steps && xb > xa; i++) {
                    double x = xa + (i + 0.5) * dx, p[3];
                    point_on(&g, x, p);
                    if (!visible(c, p, lt->position, eps)) continue;
                    double q = g.t - x, r2 = g.h * g.h + q * q, r = sqrt(r2);
                    double v = q > 0 ? g.t + g.h * g.h / (r + q) : x + r;
                    if (m->bounded) v = x + in_box_to(m, p, lt->position);
                    double pt = 4 * TYN__PI * tyn_phase_eval(&s->phase, atan2(g.h, q)) * falloff_at(spot, p);
                    for (int ch = 0; ch < 3; ch++) K[ch] += pt * exp(-m->extinction[ch] * (v - b0)) / r2 * dx;
                }
            } else {
                double iv[512];
                int ni = lit_intervals(c, &g, lt->position, D, c->desc.visibility_samples, 1e-6, iv, 256);
                atomic_fetch_add_explicit(&c->intervals, ni, memory_order_relaxed);
                for (int k = 0; k < ni; k++) {
                    double x0 = iv[2 * k], x1 = iv[2 * k + 1];
                    if (!hit && k == ni - 1 && x1 >= D) x1 = INFINITY;
                    x0 = fmax(x0, b0);
                    x1 = fmin(x1, b1);
                    if (!(x1 > x0)) continue;
                    if (outside) {
                        box_light bl = {.spot = spot, .m = m, .s = lt->position, .g = &g};
                        for (int ch = 0; ch < 3; ch++) {
                            if (ch > 0 && m->extinction[ch] == m->extinction[ch - 1]) continue; /* copied below */
                            bl.k = m->extinction[ch];
                            tyn_quad_result q = tyn_ref_dss_kernel_weighted(&s->phase, bl.k, g.t, g.h, x0, x1, box_weight,
                                                                            &bl, 1e-6);
                            if (!q.converged) atomic_fetch_add_explicit(&c->unconverged, 1, memory_order_relaxed);
                            K[ch] += q.value;
                            qerr += pre[ch] * q.error;
                        }
                        continue;
                    }
                    if (spot) {
                        spot_stretch(c, &g, spot, x0, x1, 1e-6, pre, K, &qerr);
                        continue;
                    }
                    for (int ch = 0; ch < 3; ch++) {
                        if (ch > 0 && m->extinction[ch] == m->extinction[ch - 1]) { K[ch] = K[ch - 1]; continue; }
                        tyn_quad_result q = tyn_ref_dss_kernel(&s->phase, m->extinction[ch], g.t, g.h, x0, x1, 1e-6);
                        if (!q.converged) atomic_fetch_add_explicit(&c->unconverged, 1, memory_order_relaxed);
                        K[ch] += q.value;
                        qerr += m->albedo[ch] * m->extinction[ch] * lt->intensity[ch] / (4 * TYN__PI) * q.error;
                    }
                }
            }
            if (outside)
                for (int ch = 1; ch < 3; ch++)
                    if (m->extinction[ch] == m->extinction[ch - 1]) K[ch] = K[ch - 1];
            /* attenuated from the box's entry b0, not from the eye (brute force: already) */
            double entry = brute_steps > 0 ? 0.0 : b0;
            for (int ch = 0; ch < 3; ch++) L[ch] += pre[ch] * exp(m->extinction[ch] * entry) * K[ch];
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
        double fall = falloff_at(spot, P);
        if (ndl > 0 && fall > 0 && visible(c, po, lt->position, eps)) {
            double spec = fall * (rdl > 0 ? (mat->shininess + 1) / (2 * TYN__PI) * pow(rdl, mat->shininess) : 0.0);
            double path = m->bounded ? in_box_to(m, P, lt->position) : l;
            for (int ch = 0; ch < 3; ch++) {
                double att = fog ? exp(-m->extinction[ch] * path) : 1.0;
                surf[ch] += lt->intensity[ch] / (l * l) * att * (mat->diffuse[ch] / TYN__PI * ndl * fall + mat->specular[ch] * spec);
            }
        }
        if (fog && c->desc.iss != TYN_REF_ISS_OFF) {
            /* a spot's: the point light's times the falloff towards P, corrected below */
            double v[3];
            iss_unoccluded(c, ob_mat, lt, l, ndl, rdl, v);
            for (int ch = 0; ch < 3; ch++) surf[ch] += fall * v[ch];
            any_spot |= spot != NULL;
        }
    }
    bool any_sun = false;
    for (int li = 0; li < s->num_lights; li++) any_sun |= c->lights[li].type == TYN_LIGHT_DIRECTIONAL;
    if (hit && fog && c->desc.iss != TYN_REF_ISS_OFF &&
        (c->desc.iss == TYN_REF_ISS_OCCLUDED || any_spot || any_sun || m->bounded)) {
        /* subtract what occlusion removes (occluded ISS), what a spot's falloff over the
         * in-scattering rays and the medium's bounds change, light by light, to 2e-3 of
         * the pixel; a light whose whole unoccluded ISS here is below 1e-4 of the pixel is
         * left as it is where the deficit is at most that (not when the light or P is
         * outside the box: the table's attenuation is then too strong). The sun's ISS is
         * the cubature itself. */
        double total = 0;
        for (int ch = 0; ch < 3; ch++)
            total += L[ch] + tyn_transmittance(m->extinction[ch], d) * surf[ch] + tyn_ambient_fog(m->ambient[ch], m->extinction[ch], d);
        for (int li = 0; li < s->num_lights; li++) {
            const tyn_light *lt = &c->lights[li];
            bool occluded = c->desc.iss == TYN_REF_ISS_OCCLUDED;
            if (lt->type == TYN_LIGHT_DIRECTIONAL) {
                qerr += iss_sun(c, P, ng, n, R, mat, lt, brute_steps > 0, occluded, ISS_PIXEL_TOL * total / 3 / s->num_lights,
                                surf, d);
                continue;
            }
            if (!occluded && lt->type != TYN_LIGHT_SPOT && !m->bounded) continue;
            double ld[3] = {lt->position[0] - P[0], lt->position[1] - P[1], lt->position[2] - P[2]};
            double l = sqrt(dot3(ld, ld));
            if (!(l > 0)) continue;
            for (int i = 0; i < 3; i++) ld[i] /= l;
            double v[3], bound = 0;
            iss_unoccluded(c, ob_mat, lt, l, dot3(n, ld), dot3(R, ld), v);
            for (int ch = 0; ch < 3; ch++) bound += tyn_transmittance(m->extinction[ch], d) * v[ch];
            bool within = light_and_point_in_box(m, lt, P);
            if (within && bound <= 1e-4 * total) { qerr += bound / 3; continue; }
            double fall = 1.0;
            if (lt->type == TYN_LIGHT_SPOT) {
                spot_ray sr;
                spot_of(lt, &g, &sr);
                fall = falloff_at(&sr, P);
            }
            qerr += iss_deficit(c, P, ng, n, R, mat, lt, ld, v, brute_steps > 0, occluded, fall,
                                ISS_PIXEL_TOL * total / 3 / s->num_lights, surf, d);
        }
    }
    for (int ch = 0; ch < 3; ch++) {
        double k = fog ? m->extinction[ch] : 0.0;
        double tr = hit ? tyn_transmittance(k, ld_path) : 0.0;
        out[ch] = L[ch] + tr * surf[ch] + (fog ? tyn_ambient_fog(m->ambient[ch], k, ld_path) : 0.0);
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
    /* the adaptive cubature's first level around a light takes 160 directions */
    if (desc->iss_directions != 0 && desc->iss_directions < TYN_REF_ISS_DIRECTIONS_MIN) {
        tyn__set_error(err, "reference renderer: iss_directions must be 0 (512) or at least %d, got %d",
                       TYN_REF_ISS_DIRECTIONS_MIN, desc->iss_directions);
        return NULL;
    }
    /* what is not computed yet is refused, not left out (docs/lights.md) */
    if (s->has_medium && !tyn_medium_validate(&s->medium, err)) return NULL;
    for (int i = 0; i < s->num_lights && s->has_medium && !s->medium.bounded; i++)
        if (s->lights[i].type == TYN_LIGHT_DIRECTIONAL) {
            tyn__set_error(err, "reference renderer: light %d is directional and the medium has no bounds: sunlight in "
                                "an unbounded medium never arrives (medium.bounds)", i);
            return NULL;
        }
    if (!(fabsf(desc->pixel_offset[0]) <= 1e6f && fabsf(desc->pixel_offset[1]) <= 1e6f)) {
        tyn__set_error(err, "reference renderer: pixel_offset: expected finite pixels, got %g %g",
                       (double)desc->pixel_offset[0], (double)desc->pixel_offset[1]);
        return NULL;
    }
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
    /* watertight: a ray exactly through an edge or a vertex that triangles share hits
     * one of them (without it, rays through the seams of a wall of four boxes slipped
     * through: test_ref rays_through_shared_edges_and_vertices_are_stopped) */
    rtcSetSceneFlags(c->rtc, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneFlags(c->shadow, RTC_SCENE_FLAG_ROBUST);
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
        float NM[9];
        tyn__normal_matrix(M, NM);
        for (int k = 0; k < 3 * me->num_triangles; k++) mat_normal(NM, me->normals + 3 * (size_t)k, c->normals[i] + 3 * (size_t)k);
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
    c->iss_budget = c->desc.iss_directions > 0 ? c->desc.iss_directions : 512;
    c->iss_tol = 1e-3;
    if (s->has_medium && c->desc.iss != TYN_REF_ISS_OFF) {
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
    for (int i = 0; i < 3; i++)
        if (c->iss[i].e) iss_cache_release(c->iss[i].e);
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

static void render_worker(void *arg, int part, int parts)
{
    (void)part;
    (void)parts;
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
                    tyn_ref_camera_ray(c->scene, c->width, c->height, x + c->desc.pixel_offset[0] + (sx + 0.5) / n,
                                       y + c->desc.pixel_offset[1] + (sy + 0.5) / n, o, d);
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
}

bool tyn_ref_render(const tyn_scene *s, const tyn_ref_desc *desc, tyn_image *out, tyn_ref_stats *stats, tyn_error *err)
{
    memset(out, 0, sizeof *out);
    double t0 = tyn__now_seconds();
    tyn_ref_context *c = tyn_ref_create(s, desc, err);
    if (!c) return false;
    if (!tyn_image_alloc(out, c->width, c->height, err)) { tyn_ref_destroy(c); return false; }
    render_job j = {c, out, 0, 0, tyn__now_seconds()};
    tyn__parallel_for(thread_count(desc), render_worker, &j); /* the rows from a shared counter */
    if (stats) {
        stats->seconds = tyn__now_seconds() - t0;
        stats->shadow_rays = atomic_load(&c->shadow_rays);
        stats->intervals = atomic_load(&c->intervals);
        stats->unconverged = atomic_load(&c->unconverged);
        stats->max_rel_error = c->max_rel_error;
        stats->iss_directions = atomic_load(&c->iss_evals);
    }
    tyn_ref_destroy(c);
    return true;
}
