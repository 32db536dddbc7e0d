/* The reference renderer's indirect single scattering (docs/reference-renderer.md): the
 * unoccluded E tables and their cache, the spot's cone, and the occluded ISS as the
 * unoccluded value minus what occlusion removes, by adaptive cubature. */
#include "ref/internal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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

int tyn__ref_thread_count(const tyn_ref_desc *d)
{
    if (d->threads > 0) return d->threads;
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

/* A cache of E tables (ref.h), so that tests and tools making several contexts for one
 * medium build each table once (it takes seconds). An entry stays while a context uses
 * it; at most ISS_CACHE_UNUSED unused ones are kept. */
#define ISS_CACHE_UNUSED 4
typedef struct iss_entry {
    struct iss_entry *next;
    tyn_phase phase;                /* samples: an owned copy */
    double k, mu_max, *e;
    int refs;
} iss_entry;
struct tyn_ref_cache {
    iss_entry *entries;             /* newest first */
    pthread_mutex_t lock;
};

tyn_ref_cache *tyn_ref_cache_create(void)
{
    tyn_ref_cache *c = tyn__xcalloc(1, sizeof *c);
    pthread_mutex_init(&c->lock, NULL);
    return c;
}

void tyn_ref_cache_destroy(tyn_ref_cache *c)
{
    if (!c) return;
    for (iss_entry *x = c->entries, *next; x; x = next) {
        next = x->next;
        free(x->phase.samples);
        free(x->e);
        free(x);
    }
    pthread_mutex_destroy(&c->lock);
    free(c);
}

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

void tyn__ref_iss_cache_release(tyn_ref_cache *cache, const double *e)
{
    pthread_mutex_lock(&cache->lock);
    int unused = 0;
    for (iss_entry **pp = &cache->entries; *pp;) {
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
    pthread_mutex_unlock(&cache->lock);
}

void tyn__ref_build_iss(tyn_ref_context *c, iss_table *t, double k, double lmax)
{
    t->k = k;
    t->mu_max = fmin(fmax(k * lmax, 1e-2), 300.0);
    t->scale = 1.0 / (asinh(t->mu_max / ISS_MU0) / (ISS_N_MU - 1)); /* row = asinh(mu/MU0) * scale */
    const tyn_phase *ph = &c->scene->phase;
    tyn_ref_cache *cache = c->cache;
    pthread_mutex_lock(&cache->lock); /* held while building: a second context waits for the first */
    for (iss_entry *x = cache->entries; x; x = x->next)
        if (x->k == k && x->mu_max == t->mu_max && same_phase(&x->phase, ph)) {
            x->refs++;
            t->e = x->e;
            pthread_mutex_unlock(&cache->lock);
            return;
        }
    t->e = tyn__xmalloc(sizeof(double) * ISS_N_MU * (size_t)c->n_psi);
    iss_job j = {c, t, 0};
    tyn__parallel_for(tyn__ref_thread_count(&c->desc), iss_worker, &j); /* the rows from a shared counter */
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
    x->next = cache->entries;
    cache->entries = x;
    pthread_mutex_unlock(&cache->lock);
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

double *tyn__ref_build_lobe(const tyn_ref_context *c, double r)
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


/* geometry of the ray o + x u (u unit) relative to the light at S */
static void ray_setup(ray_geom *g, const double o[3], const double u[3], const float S[3])
{
    double a[3];
    for (int i = 0; i < 3; i++) { g->o[i] = o[i]; g->u[i] = u[i]; a[i] = S[i] - o[i]; }
    g->t = tyn__ref_dot3(a, u);
    double cx = a[1] * u[2] - a[2] * u[1], cy = a[2] * u[0] - a[0] * u[2], cz = a[0] * u[1] - a[1] * u[0];
    g->h = sqrt(cx * cx + cy * cy + cz * cz);
}

/* distance to the first surface along o + x u, or infinity */
static double first_hit(tyn_ref_context *c, const double o[3], const double u[3])
{
    return tyn__ref_first_hit(c->rtc, o, u, 0.0f, INFINITY);
}

/* far end used for a ray to infinity: past it visibility is held constant */
static double far_end(const tyn_ref_context *c, const ray_geom *g)
{
    double a[3] = {g->t * g->u[0], g->t * g->u[1], g->t * g->u[2]}, alen = sqrt(g->h * g->h + tyn__ref_dot3(a, a));
    return fmax(g->t, 0.0) + 4.0 * (c->span + alen);
}

void tyn__ref_spot_of(const tyn_light *lt, const ray_geom *g, spot_ray *sr)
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

double tyn__ref_falloff_at(const spot_ray *sr, const double p[3])
{
    if (!sr) return 1.0;
    double w[3] = {p[0] - sr->s[0], p[1] - sr->s[1], p[2] - sr->s[2]}, l = sqrt(tyn__ref_dot3(w, w));
    return l > 0 ? tyn_spot_falloff(tyn__ref_dot3(w, sr->a) / l, sr->ci, sr->co) : 1.0;
}

/* the falloff at distance x along the spot_ray's ray */
static double spot_weight(double x, void *v)
{
    const spot_ray *sr = v;
    double p[3];
    for (int i = 0; i < 3; i++) p[i] = sr->o[i] + x * sr->u[i];
    return tyn__ref_falloff_at(sr, p);
}

/* the single scattering of a spot over a lit stretch [x0, x1] per channel, added to K:
 * clipped to the outer cone exactly; inside the inner cone the point light's kernel, in
 * the shell between them the kernel weighted by the falloff (relative tolerance tol); *qerr
 * gets the error estimates weighted by err_w per channel */
void tyn__ref_spot_stretch(tyn_ref_context *c, const ray_geom *g, spot_ray *sr, double x0, double x1, double tol,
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

double tyn__ref_box_weight(double x, void *v)
{
    const box_light *b = v;
    double p[3];
    tyn__ref_point_on(b->g, x, p);
    double w[3] = {b->s[0] - p[0], b->s[1] - p[1], b->s[2] - p[2]}, r = sqrt(tyn__ref_dot3(w, w));
    return tyn__ref_falloff_at(b->spot, p) * exp(b->k * (r - tyn__ref_in_box_to(b->m, p, b->s)));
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
        int nl = tyn__ref_lit_intervals(c, &g, lt, D, ISS_VIS_SAMPLES, 1e-4, lit, 64);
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
            tyn__ref_point_on(&g, x, p);
            if (stretch == 0 && tyn__ref_visible(c, p, lt->position, eps)) continue;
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
    if (lt->type == TYN_LIGHT_SPOT) tyn__ref_spot_of(lt, &g, spot = &sr);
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
            nl = tyn__ref_lit_intervals(c, &g, lt, D, ISS_VIS_SAMPLES, 1e-4, lit, 64);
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
            tyn__ref_spot_stretch(c, &g, spot, x0, x1, 1e-3, err_w, S, qerr);
            continue;
        }
        box_light bl = {.spot = spot, .m = m, .s = lt->position, .g = &g};
        for (int ch = 0; ch < 3; ch++) {
            if (ch > 0 && m->extinction[ch] == m->extinction[ch - 1]) { S[ch] = S[ch - 1]; continue; }
            bl.k = m->extinction[ch];
            tyn_quad_result q = outside ? tyn_ref_dss_kernel_weighted(&c->scene->phase, bl.k, g.t, g.h, x0, x1, tyn__ref_box_weight, &bl, 1e-3)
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
    if (lt->type == TYN_LIGHT_SPOT) tyn__ref_spot_of(lt, &g, spot = &sr);
    const tyn_medium *m = &c->medium;
    for (int ch = 0; ch < 3; ch++) Kd[ch] = 0;
    if (!(g.h > 0)) return;
    double thit = occluded ? (blocked ? 0.0 : first_hit(c, po, w)) : INFINITY, b0, b1;
    tyn_medium_span(m, po, w, &b0, &b1);
    double th0 = atan2(g.h, g.t), dth = (TYN__PI - th0) / ISS_BRUTE_STEPS, eps = 1e-7 * c->span;
    for (int i = 0; i < ISS_BRUTE_STEPS; i++) {
        double th = th0 + (i + 0.5) * dth, x = g.t - g.h / tan(th), r = g.h / sin(th), p[3];
        tyn__ref_point_on(&g, x, p);
        bool in = x >= b0 && x <= b1;
        double V = !in ? 0.0 : !occluded ? 1.0 : x < thit && tyn__ref_visible(c, p, lt->position, eps * (1 + x)) ? 1.0 : 0.0;
        double s2 = V > 0 ? tyn__ref_falloff_at(spot, p) : 0.0, l = m->bounded ? tyn__ref_in_box_to(m, p, lt->position) : r;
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
static void sun_arriving(tyn_ref_context *c, const double po[3], const double w[3], const tyn_light *lt,
                         const double sun[3], bool blocked, bool occluded, bool brute, double k3[3])
{
    ray_geom g = {.t = 0, .h = 0};
    for (int i = 0; i < 3; i++) { g.o[i] = po[i]; g.u[i] = w[i]; }
    double b0, b1, S[3];
    tyn_medium_span(&c->medium, po, w, &b0, &b1);
    double xe = !occluded ? b1 : blocked ? 0.0 : fmin(b1, first_hit(c, po, w));
    tyn__ref_sun_inscatter(c, &g, lt, sun, b0, xe, occluded, 4 * ISS_VIS_SAMPLES, 1e-4, brute ? ISS_BRUTE_STEPS : 0, S);
    double ph = tyn_phase_eval(&c->scene->phase, acos(fmax(-1.0, fmin(1.0, tyn__ref_dot3(w, sun)))));
    for (int ch = 0; ch < 3; ch++) k3[ch] = ph * S[ch];
}

/* an orthonormal frame (t, b, z) around the unit vector z */
static void frame_around(const double z[3], double t[3], double b[3])
{
    double a[3] = {fabs(z[0]) < 0.9 ? 1.0 : 0.0, fabs(z[0]) < 0.9 ? 0.0 : 1.0, 0.0};
    t[0] = a[1] * z[2] - a[2] * z[1]; t[1] = a[2] * z[0] - a[0] * z[2]; t[2] = a[0] * z[1] - a[1] * z[0];
    double l = sqrt(tyn__ref_dot3(t, t));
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
    /* the sun seen from outside the box: cells over one face of the box that P sees (the
     * coordinates along fb and fc at face_at along fa) instead of directions, their first
     * level between the breakpoints bu (along fb) and bv (along fc) */
    bool on_face;
    int fa, fb, fc, nbu, nbv;
    double face_at, bu[40], bv[40];
    double qerr;
    int evals;
} iss_site;

/* the integrand for the unit direction w, times sp (the cell coordinates' measure) */
static void direction_eval(iss_site *st, const double w[3], double sp, double f[3])
{
    double cn = tyn__ref_dot3(w, st->n), cr = tyn__ref_dot3(w, st->R);
    double wd = cn > 0 ? cn / TYN__PI : 0.0, ws = cr > 0 ? (st->r + 1) / (2 * TYN__PI) * pow(cr, st->r) : 0.0;
    double g[3], any = 0;
    for (int ch = 0; ch < 3; ch++) any += g[ch] = st->mat->diffuse[ch] * wd + st->mat->specular[ch] * ws;
    if (!(any > 0) || !(sp > 0)) { f[0] = f[1] = f[2] = 0; return; }
    bool blocked = tyn__ref_dot3(w, st->ng) <= 0;
    double k3[3], q = 0;
    if (st->sun) sun_arriving(st->c, st->po, w, st->lt, st->ld, blocked, st->occluded, st->brute, k3);
    else if (st->general && st->brute) deficit_general_brute(st->c, st->po, w, blocked, st->lt, st->occluded, st->fall_p, k3);
    else if (st->general) deficit_general(st->c, st->po, w, blocked, st->lt, st->occluded, st->fall_p, k3, &q);
    else if (st->brute) deficit_brute(st->c, st->po, w, blocked, st->lt, DEFICIT_HIT | DEFICIT_SHADOW, k3);
    else deficit_exact(st->c, st->po, w, blocked, st->lt, DEFICIT_HIT | DEFICIT_SHADOW, k3, &q);
    st->qerr += q * g[0] * sp;
    st->evals++;
    for (int ch = 0; ch < 3; ch++) f[ch] = g[ch] * k3[ch] * sp;
}

/* at (psi, phi) around the light, dw = sin psi dpsi dphi; or, on a face of the box (x, y)
 * along fb and fc, dw = cos / r^2 dA */
static void site_eval(iss_site *st, double psi, double phi, double f[3])
{
    double w[3];
    if (st->on_face) {
        double v[3];
        v[st->fa] = st->face_at - st->po[st->fa];
        v[st->fb] = psi - st->po[st->fb];
        v[st->fc] = phi - st->po[st->fc];
        double r2 = tyn__ref_dot3(v, v), r = sqrt(r2);
        for (int k = 0; k < 3; k++) w[k] = v[k] / r;
        direction_eval(st, w, fabs(v[st->fa]) / (r * r2), f);
        return;
    }
    double sp = sin(psi), cp = cos(psi);
    for (int k = 0; k < 3; k++) w[k] = cp * st->ld[k] + sp * (cos(phi) * st->t[k] + sin(phi) * st->b[k]);
    direction_eval(st, w, sp, f);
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
    int cap = (st->on_face ? st->nbu * st->nbv : NP * (NA + st->ncuts)) + 3 * (budget / 16 + 1), nc = 0;
    iss_cell *cells = tyn__xmalloc(sizeof *cells * (size_t)cap);
    for (int i = 0; st->on_face && i + 1 < st->nbu; i++)
        for (int j = 0; j + 1 < st->nbv; j++) {
            iss_cell *cl = &cells[nc++];
            cl->psi0 = st->bu[i];
            cl->phi0 = st->bv[j];
            cl->dpsi = st->bu[i + 1] - st->bu[i];
            cl->dphi = st->bv[j + 1] - st->bv[j];
            double centre[3];
            site_eval(st, cl->psi0 + cl->dpsi / 2, cl->phi0 + cl->dphi / 2, centre);
            cell_fill(st, cl, centre);
        }
    if (st->on_face) NP = 0;
    /* the azimuths in pieces at the cuts (one piece, [0, 2 pi), without), each piece in
     * cells of at most 2 pi / NA */
    double edge[9];
    int ne = st->ncuts;
    for (int k = 0; k < ne; k++) edge[k] = st->cuts[k];
    if (ne == 0) edge[ne++] = 0.0;
    qsort(edge, (size_t)ne, sizeof *edge, tyn__ref_cmp_d);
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
void tyn__ref_iss_unoccluded(const tyn_ref_context *c, int mi, const tyn_light *lt, double l, double ndl, double rdl,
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
bool tyn__ref_light_and_point_in_box(const tyn_medium *m, const tyn_light *lt, const double P[3])
{
    const float Pf[3] = {(float)P[0], (float)P[1], (float)P[2]};
    return tyn_medium_contains(m, lt->position) && tyn_medium_contains(m, Pf);
}

/* Subtracts from surf what occlusion (if occluded) removes from one light's ISS at P, and
 * for a spot what its falloff over the in-scattering rays changes from fall_p times the
 * point light's (d: distance from the eye; v: the point light's unoccluded ISS there,
 * from the table); returns the error estimate, in radiance at the eye. */
double tyn__ref_iss_deficit(tyn_ref_context *c, const double P[3], const double ng[3], const double n[3], const double R[3],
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
    bool within = tyn__ref_light_and_point_in_box(m, lt, P);
    double e = site_integrate(&st, tol, 0.0, (!within ? 4 : spot ? 2 : 1) * c->iss_budget, out);
    atomic_fetch_add_explicit(&c->iss_evals, st.evals, memory_order_relaxed);
    for (int ch = 0; ch < 3; ch++) surf[ch] -= pre[ch] * out[ch];
    return pre[0] * tyn_transmittance(m->extinction[0], d) * (e + st.qerr);
}

/* ---------------------------------------------------------------------------------- */

/* The first level's breakpoints along axis b of a face of the box (at most 40, sorted):
 * its ends; from the end where the sunlight enters (sun: towards the sun) 1/(4 k),
 * 1/(2 k), 1/k, ... in; and around P's foot on the face (pb), delta / 4, delta, 4 delta, ... to
 * either side (delta: P's distance from the face) */
static int face_breakpoints(const tyn_medium *m, int b, const double sun[3], double k, double pb, double delta,
                            double out[40])
{
    double lo = m->bounds_min[b], hi = m->bounds_max[b], L = hi - lo;
    int n = 0;
    out[n++] = lo;
    out[n++] = hi;
    if (sun[b] != 0 && k < INFINITY)
        for (double s = 0.25 / k; s < L && n < 20; s *= 2) out[n++] = sun[b] > 0 ? hi - s : lo + s;
    if (pb > lo && pb < hi) out[n++] = pb;
    for (double s = 0.25 * delta; s > 0 && s < L && n < 38; s *= 4) {
        if (pb - s > lo && pb - s < hi) out[n++] = pb - s;
        if (pb + s > lo && pb + s < hi) out[n++] = pb + s;
    }
    qsort(out, (size_t)n, sizeof *out, tyn__ref_cmp_d);
    int u = 1;
    for (int i = 1; i < n; i++)
        if (out[i] - out[u - 1] > 1e-9 * L) out[u++] = out[i];
    out[u - 1] = hi;
    return u;
}

/* Adds to surf the ISS of the sun at P: no table (the paper's tables are a point
 * light's), the cubature over the directions (around the sun's direction, where the
 * phase function peaks) of the BRDF times sun_arriving, to iss_tol of its value or
 * tol_abs at the eye; returns the error estimate, in radiance at the eye. */
double tyn__ref_iss_sun(tyn_ref_context *c, const double P[3], const double ng[3], const double n[3], const double R[3],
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
    double out[3], tol = tol_abs / fmax(pre[0] * tyn_transmittance(m->extinction[0], d), 1e-300), e = 0;
    const float pf[3] = {(float)st.po[0], (float)st.po[1], (float)st.po[2]};
    if (m->bounded && !tyn_medium_contains(m, pf)) {
        /* outside the box: over the faces P sees (every direction with light enters
         * through one), each face's first cells graded towards its edges with the faces
         * the sunlight enters through, where a dense box's glow lies in a skin of 1/k
         * (the directions' cells missed it: 20 times too dark from a 2000 m box's shade
         * at k = 1), and towards P's foot on it */
        double kmin = INFINITY;
        for (int ch = 0; ch < 3; ch++)
            if (m->extinction[ch] > 0) kmin = fmin(kmin, m->extinction[ch]);
        out[0] = out[1] = out[2] = 0;
        for (int a = 0; a < 3; a++) {
            if (st.po[a] >= m->bounds_min[a] && st.po[a] <= m->bounds_max[a]) continue;
            st.on_face = true;
            st.fa = a;
            st.fb = (a + 1) % 3;
            st.fc = (a + 2) % 3;
            st.face_at = st.po[a] < m->bounds_min[a] ? m->bounds_min[a] : m->bounds_max[a];
            double delta = fabs(st.po[a] - st.face_at);
            st.nbu = face_breakpoints(m, st.fb, st.ld, kmin, st.po[st.fb], delta, st.bu);
            st.nbv = face_breakpoints(m, st.fc, st.ld, kmin, st.po[st.fc], delta, st.bv);
            st.evals = 0;
            double o[3];
            e += site_integrate(&st, tol, c->iss_tol, 4 * c->iss_budget + 5 * st.nbu * st.nbv, o);
            atomic_fetch_add_explicit(&c->iss_evals, st.evals, memory_order_relaxed);
            for (int ch = 0; ch < 3; ch++) out[ch] += o[ch];
        }
    } else {
        /* four times the directions: no table carries the bulk, the cubature is all of it */
        e = site_integrate(&st, tol, c->iss_tol, 4 * c->iss_budget, out);
        atomic_fetch_add_explicit(&c->iss_evals, st.evals, memory_order_relaxed);
    }
    for (int ch = 0; ch < 3; ch++) surf[ch] += pre[ch] * out[ch];
    return pre[0] * tyn_transmittance(m->extinction[0], d) * e;
}

