/* Phase functions, each normalised so that its integral over the sphere is 1. */
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const type_names[TYN_PHASE_TYPE_COUNT] = {
    "isotropic", "henyey-greenstein", "schlick", "rayleigh", "mie-hazy", "mie-murky", "lobes", "tabulated",
};

const char *tyn_phase_type_name(tyn_phase_type type)
{
    return (type >= 0 && type < TYN_PHASE_TYPE_COUNT) ? type_names[type] : "unknown";
}

bool tyn_phase_type_from_name(const char *name, tyn_phase_type *out)
{
    for (int i = 0; i < TYN_PHASE_TYPE_COUNT; i++)
        if (name && strcmp(name, type_names[i]) == 0) { *out = (tyn_phase_type)i; return true; }
    return false;
}

static bool check_asym(const char *what, double v, tyn_error *err)
{
    if (!isfinite(v) || !(v > -1.0 && v < 1.0)) {
        tyn__set_error(err, "%s: expected a number in (-1, 1), got %g", what, v);
        return false;
    }
    return true;
}

static bool is_analytic(tyn_phase_type t) { return t >= TYN_PHASE_ISOTROPIC && t <= TYN_PHASE_MIE_MURKY; }

/* Sphere integral of a piecewise-linear-in-theta function, exactly. */
static double tabulated_sphere_integral(const double *p, int n)
{
    double d = TYN__PI / (n - 1), sum = 0.0;
    for (int i = 0; i + 1 < n; i++) {
        double a = d * i, b = d * (i + 1);
        double ca = cos(a), cb = cos(b), sa = sin(a), sb = sin(b);
        sum += p[i] * (ca - cb) + (p[i + 1] - p[i]) / d * (sb - sa - d * cb);
    }
    return 2.0 * TYN__PI * sum;
}

bool tyn_phase_init(const tyn_phase_desc *desc, tyn_phase *out, tyn_error *err)
{
    memset(out, 0, sizeof *out);
    if (!desc) { tyn__set_error(err, "phase: no description given"); return false; }
    tyn_phase ph;
    memset(&ph, 0, sizeof ph);
    ph.type = desc->type;
    switch (desc->type) {
    case TYN_PHASE_ISOTROPIC:
    case TYN_PHASE_RAYLEIGH:
    case TYN_PHASE_MIE_HAZY:
    case TYN_PHASE_MIE_MURKY:
        break;
    case TYN_PHASE_HENYEY_GREENSTEIN:
        if (!check_asym("phase.g (henyey-greenstein asymmetry)", desc->g, err)) return false;
        ph.g = desc->g;
        break;
    case TYN_PHASE_SCHLICK:
        if (!check_asym("phase.k (schlick parameter)", desc->k, err)) return false;
        ph.k = desc->k;
        break;
    case TYN_PHASE_LOBES: {
        if (desc->num_lobes < 1 || desc->num_lobes > TYN_PHASE_MAX_LOBES) {
            tyn__set_error(err, "phase.lobes: expected 1 to %d lobes, got %d", TYN_PHASE_MAX_LOBES, desc->num_lobes);
            return false;
        }
        double wsum = 0.0;
        for (int i = 0; i < desc->num_lobes; i++) {
            const tyn_phase_lobe *l = &desc->lobes[i];
            char what[96];
            if (!is_analytic(l->type)) {
                tyn__set_error(err, "phase.lobes[%d].type: expected one of isotropic, henyey-greenstein, schlick, "
                               "rayleigh, mie-hazy, mie-murky", i);
                return false;
            }
            if (l->type == TYN_PHASE_HENYEY_GREENSTEIN || l->type == TYN_PHASE_SCHLICK) {
                snprintf(what, sizeof what, "phase.lobes[%d].%s", i, l->type == TYN_PHASE_SCHLICK ? "k" : "g");
                if (!check_asym(what, l->param, err)) return false;
            }
            if (!isfinite(l->weight) || !(l->weight > 0.0)) {
                tyn__set_error(err, "phase.lobes[%d].weight: expected a finite number > 0, got %g", i, l->weight);
                return false;
            }
            wsum += l->weight;
            ph.lobes[i] = *l;
        }
        if (!isfinite(wsum)) { tyn__set_error(err, "phase.lobes: the weights' sum is not finite"); return false; }
        for (int i = 0; i < desc->num_lobes; i++) ph.lobes[i].weight /= wsum;
        ph.num_lobes = desc->num_lobes;
        break;
    }
    case TYN_PHASE_TABULATED: {
        int n = desc->num_samples;
        if (n < 2 || n > TYN_PHASE_MAX_SAMPLES || !desc->samples) {
            tyn__set_error(err, "phase.samples: expected 2 to %d samples of p(theta), got %d", TYN_PHASE_MAX_SAMPLES,
                           desc->samples ? n : 0);
            return false;
        }
        for (int i = 0; i < n; i++) {
            if (!isfinite(desc->samples[i]) || desc->samples[i] < 0.0) {
                tyn__set_error(err, "phase.samples[%d]: expected a finite number >= 0, got %g", i, desc->samples[i]);
                return false;
            }
        }
        double total = tabulated_sphere_integral(desc->samples, n);
        if (!(total > 0.0) || !isfinite(total)) {
            tyn__set_error(err, "phase.samples: the samples integrate to %g over the sphere; expected > 0", total);
            return false;
        }
        ph.samples = tyn__xmalloc(sizeof(double) * (size_t)n);
        for (int i = 0; i < n; i++) ph.samples[i] = desc->samples[i] / total;
        ph.num_samples = n;
        break;
    }
    default:
        tyn__set_error(err, "phase.type: unknown phase function type %d", (int)desc->type);
        return false;
    }
    *out = ph;
    return true;
}

void tyn_phase_release(tyn_phase *phase)
{
    if (!phase) return;
    free(phase->samples);
    phase->samples = NULL;
    phase->num_samples = 0;
}

static double powi(double x, int n) /* x^n for n a power of two */
{
    while (n > 1) { x *= x; n >>= 1; }
    return x;
}

/* c = cos(theta), s2 = sin^2(theta/2) = (1 - c)/2, passed separately so that forward
 * peaks keep their precision when theta is small. */
static double analytic(tyn_phase_type type, double param, double c, double s2)
{
    const double inv4pi = 1.0 / (4.0 * TYN__PI);
    switch (type) {
    case TYN_PHASE_ISOTROPIC: return inv4pi;
    case TYN_PHASE_HENYEY_GREENSTEIN: {
        double g = param, d = (1.0 - g) * (1.0 - g) + 4.0 * g * s2;
        return inv4pi * (1.0 - g * g) / (d * sqrt(d));
    }
    case TYN_PHASE_SCHLICK: {
        double k = param, d = (1.0 - k) + 2.0 * k * s2;
        return inv4pi * (1.0 - k * k) / (d * d);
    }
    case TYN_PHASE_RAYLEIGH: return 3.0 / (16.0 * TYN__PI) * (1.0 + c * c);
    case TYN_PHASE_MIE_HAZY: return (1.0 + 9.0 * powi(1.0 - s2, 8)) / (8.0 * TYN__PI);
    case TYN_PHASE_MIE_MURKY: return (1.0 + 50.0 * powi(1.0 - s2, 32)) * 33.0 / (332.0 * TYN__PI);
    default: return 0.0;
    }
}

static double param_of(tyn_phase_type type, double g, double k)
{
    return type == TYN_PHASE_SCHLICK ? k : g;
}

static double eval_cs(const tyn_phase *ph, double c, double s2)
{
    if (ph->type == TYN_PHASE_LOBES) {
        double s = 0.0;
        for (int i = 0; i < ph->num_lobes; i++)
            s += ph->lobes[i].weight * analytic(ph->lobes[i].type, ph->lobes[i].param, c, s2);
        return s;
    }
    return analytic(ph->type, param_of(ph->type, ph->g, ph->k), c, s2);
}

double tyn_phase_eval_cos(const tyn_phase *ph, double c)
{
    if (!(c >= -1.0)) c = -1.0; /* also maps NaN to backward: callers pass geometry-derived cosines */
    if (c > 1.0) c = 1.0;
    if (ph->type == TYN_PHASE_TABULATED) return tyn_phase_eval(ph, acos(c));
    return eval_cs(ph, c, 0.5 * (1.0 - c));
}

double tyn_phase_eval(const tyn_phase *ph, double theta)
{
    if (!(theta >= 0.0)) theta = 0.0;
    if (theta > TYN__PI) theta = TYN__PI;
    if (ph->type == TYN_PHASE_TABULATED) {
        int n = ph->num_samples;
        double u = theta / TYN__PI * (n - 1);
        int i = (int)u;
        if (i >= n - 1) i = n - 2;
        double w = u - i;
        return ph->samples[i] * (1.0 - w) + ph->samples[i + 1] * w;
    }
    double sh = sin(0.5 * theta);
    return eval_cs(ph, cos(theta), sh * sh);
}

/* ---------------------------------------------------------------------------------- */

bool tyn_medium_validate(const tyn_medium *m, tyn_error *err)
{
    static const char *ch[3] = {"r", "g", "b"};
    if (!tyn__have(m, "medium", err)) return false;
    for (int c = 0; c < 3; c++) {
        if (!(m->extinction[c] >= 0.0 && m->extinction[c] <= TYN_EXTINCTION_MAX)) {
            tyn__set_error(err, "medium.extinction (%s): expected a number in [0, %g] (1/m), got %g", ch[c],
                           TYN_EXTINCTION_MAX, m->extinction[c]);
            return false;
        }
        if (!isfinite(m->albedo[c]) || m->albedo[c] < 0.0 || m->albedo[c] > 1.0) {
            tyn__set_error(err, "medium.albedo (%s): expected a number in [0, 1], got %g", ch[c], m->albedo[c]);
            return false;
        }
        if (!(m->ambient[c] >= 0.0 && m->ambient[c] <= TYN_INTENSITY_MAX)) {
            tyn__set_error(err, "medium.ambient (%s): expected a number in [0, %g], got %g", ch[c], TYN_INTENSITY_MAX,
                           m->ambient[c]);
            return false;
        }
    }
    for (int c = 0; m->bounded && c < 3; c++)
        if (!(fabs(m->bounds_min[c]) <= TYN_COORD_MAX) || !(fabs(m->bounds_max[c]) <= TYN_COORD_MAX) ||
            !(m->bounds_min[c] < m->bounds_max[c])) {
            tyn__set_error(err, "medium.bounds: expected min < max within +-%g m on every axis, got %g and %g on axis %c",
                           TYN_COORD_MAX, m->bounds_min[c], m->bounds_max[c], "xyz"[c]);
            return false;
        }
    return true;
}

bool tyn_medium_contains(const tyn_medium *m, const float p[3])
{
    for (int i = 0; m->bounded && i < 3; i++)
        if (p[i] < m->bounds_min[i] || p[i] > m->bounds_max[i]) return false;
    return true;
}

void tyn_medium_span(const tyn_medium *m, const double o[3], const double u[3], double *t0, double *t1)
{
    double lo = 0, hi = INFINITY;
    for (int i = 0; m->bounded && i < 3; i++) {
        if (u[i] != 0) {
            double a = (m->bounds_min[i] - o[i]) / u[i], b = (m->bounds_max[i] - o[i]) / u[i];
            lo = fmax(lo, fmin(a, b));
            hi = fmin(hi, fmax(a, b));
        } else if (o[i] < m->bounds_min[i] || o[i] > m->bounds_max[i]) {
            hi = -1; /* parallel to the slab, outside it */
        }
    }
    *t0 = lo;
    *t1 = hi;
}

double tyn_transmittance(double k, double d)
{
    if (!(k > 0.0) || !(d > 0.0)) return 1.0;
    return exp(-k * d); /* d = INFINITY gives 0 */
}

double tyn_ambient_fog(double la, double k, double d)
{
    if (!(k > 0.0) || !(d > 0.0)) return 0.0;
    if (isinf(d)) return la;
    return -la * expm1(-k * d);
}
