/* The Gamma tables: build (double precision) and float32 lookups (as the shaders do).
 * See model.h for the definitions and docs/model-tables.md for the design. */
#include "internal.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------------------------- */
/* Build                                                                                */
/* ---------------------------------------------------------------------------------- */

/* e^x E1(x) for x > 0 (series below 1, continued fraction above). */
static double exp_e1(double x)
{
    if (x <= 1.0) {
        double sum = 0.0, term = 1.0;
        for (int k = 1; k < 60; k++) {
            term *= -x / k;
            sum += term / k;
            if (fabs(term) < 1e-18) break;
        }
        return exp(x) * (-0.57721566490153286 - log(x) - sum);
    }
    double b = x + 1.0, c = 1e300, d = 1.0 / b, h = d;
    for (int i = 1; i < 500; i++) {
        double a = -(double)i * i;
        b += 2.0;
        d = 1.0 / (a * d + b);
        c = b + a / c;
        double del = c * d;
        h *= del;
        if (fabs(del - 1.0) < 1e-16) break;
    }
    return h;
}

/* K(c) = int_0^1 exp(-c (1/w - 1)) dw = 1 - c e^c E1(c). */
static double k_of(double c)
{
    if (c < 1e-12) return 1.0;
    if (c > 1e8) return 1.0 / c - 2.0 / (c * c);
    return 1.0 - c * exp_e1(c);
}

typedef struct cell_nodes {
    double p[12], val[12], jac[12];  /* p~ at the node, tan/cot data, weight * Jacobian */
} cell_nodes;

static double table_lambda(int i)
{
    double A = asinh(TYN_GAMMA_LAMBDA_MAX / TYN_GAMMA_LAMBDA0);
    return TYN_GAMMA_LAMBDA0 * sinh(A * i / (TYN_GAMMA_N_LAMBDA - 1));
}

/* column coordinate of an angle: logarithmic near 0, nearly uniform towards pi/2 */
static double angle_map(double a) { return log(a / TYN_GAMMA_ANGLE_MIN) + TYN_GAMMA_ANGLE_KAPPA * a; }

static double solve_angle(int j)
{
    if (j == TYN_GAMMA_N_ANGLE - 1) return 0.5 * TYN__PI;
    double c = angle_map(0.5 * TYN__PI) * j / (TYN_GAMMA_N_ANGLE - 1);
    double a = TYN_GAMMA_ANGLE_MIN * exp(c); /* Newton on log(a) from the kappa = 0 guess */
    for (int it = 0; it < 100; it++) {
        double la = log(a), f = angle_map(a) - c, d = 1.0 + TYN_GAMMA_ANGLE_KAPPA * a;
        double nla = la - f / d;
        a = exp(nla);
        if (fabs(nla - la) < 1e-15) break;
    }
    return a;
}

static double angles[TYN_GAMMA_N_ANGLE];
static pthread_once_t angles_once = PTHREAD_ONCE_INIT;

static void solve_angles(void)
{
    for (int j = 0; j < TYN_GAMMA_N_ANGLE; j++) angles[j] = solve_angle(j);
}

static double table_angle(int j) { return angles[j]; }

/* Nodes of cell [a_{j-1}, a_j] in u = ln(angle) for an n-point rule.
 * head: val = tan(node/2), p = p~(node); tail: val = cot(node/2) - cot(a_j/2), p = p~(pi - node). */
static void make_nodes(const tyn_phase *ph, int j, int n, bool tail, cell_nodes *c)
{
    const double *x = tyn__gauss_nodes(n), *w = tyn__gauss_weights(n);
    double a0 = table_angle(j - 1), a1 = table_angle(j);
    double u0 = log(a0), du = log(a1) - u0;
    for (int q = 0; q < n; q++) {
        double e = exp(u0 + du * x[q]);
        c->jac[q] = w[q] * du * e;
        if (tail) {
            c->p[q] = 4.0 * TYN__PI * tyn_phase_eval(ph, TYN__PI - e);
            c->val[q] = sin(0.5 * (a1 - e)) / (sin(0.5 * e) * sin(0.5 * a1));
        } else {
            c->p[q] = 4.0 * TYN__PI * tyn_phase_eval(ph, e);
            c->val[q] = tan(0.5 * e);
        }
    }
}

static void build_head(const tyn_phase *ph, float *out)
{
    const int NL = TYN_GAMMA_N_LAMBDA, NA = TYN_GAMMA_N_ANGLE;
    cell_nodes *n6 = tyn__xmalloc(sizeof *n6 * NA), *n12 = tyn__xmalloc(sizeof *n12 * NA);
    double pmax = 0.0;
    for (int j = 1; j < NA; j++) {
        make_nodes(ph, j, 6, false, &n6[j]);
        make_nodes(ph, j, 12, false, &n12[j]);
        for (int q = 0; q < 12; q++) pmax = fmax(pmax, n12[j].p[q]);
    }
    const double *x4 = tyn__gauss_nodes(4), *w4 = tyn__gauss_weights(4);
    double first_p[4], first_t[4];
    for (int q = 0; q < 4; q++) {
        double d = TYN_GAMMA_ANGLE_MIN * x4[q];
        first_p[q] = 4.0 * TYN__PI * tyn_phase_eval(ph, d);
        first_t[q] = tan(0.5 * d);
    }
    for (int i = 0; i < NL; i++) {
        double lam = table_lambda(i), H = 0.0;
        for (int q = 0; q < 4; q++) H += w4[q] * TYN_GAMMA_ANGLE_MIN * first_p[q] * exp(-lam * first_t[q]);
        out[(size_t)i * NA] = (float)(H * (1.0 + 0.5 * lam * TYN_GAMMA_ANGLE_MIN) / TYN_GAMMA_ANGLE_MIN);
        for (int j = 1; j < NA; j++) {
            double a0 = table_angle(j - 1), a1 = table_angle(j);
            double t0 = tan(0.5 * a0), t1 = tan(0.5 * a1);
            /* contributions below 1e-12 of what is accumulated cannot matter */
            if (!(pmax * (a1 - a0) * exp(-lam * t0) < 1e-12 * H)) {
                const cell_nodes *c = lam * (t1 - t0) < 1.0 ? &n6[j] : &n12[j];
                int n = lam * (t1 - t0) < 1.0 ? 6 : 12;
                double s = 0.0;
                for (int q = 0; q < n; q++) s += c->jac[q] * c->p[q] * exp(-lam * c->val[q]);
                H += s;
            }
            out[(size_t)i * NA + j] = (float)(H * (1.0 + 0.5 * lam * a1) / a1);
        }
    }
    free(n6);
    free(n12);
}

#define DENSE_N 8193 /* p~ on [pi/2, pi] for the fast-decay cells, linear interpolation */

static double dense_phase(const double *dense, double theta)
{
    double u = (theta - 0.5 * TYN__PI) * ((DENSE_N - 1) / (0.5 * TYN__PI));
    if (!(u > 0.0)) u = 0.0;
    if (u > DENSE_N - 1) u = DENSE_N - 1;
    int i = (int)u;
    if (i > DENSE_N - 2) i = DENSE_N - 2;
    double w = u - i;
    return dense[i] + (dense[i + 1] - dense[i]) * w;
}

static void build_tail(const tyn_phase *ph, float *out)
{
    const int NL = TYN_GAMMA_N_LAMBDA, NA = TYN_GAMMA_N_ANGLE;
    cell_nodes *n6 = tyn__xmalloc(sizeof *n6 * NA), *n12 = tyn__xmalloc(sizeof *n12 * NA);
    double *cot = tyn__xmalloc(sizeof *cot * NA), *dcot = tyn__xmalloc(sizeof *dcot * NA);
    for (int j = 0; j < NA; j++) {
        double a = table_angle(j);
        cot[j] = 1.0 / tan(0.5 * a);
        if (j > 0) {
            double a0 = table_angle(j - 1);
            dcot[j] = sin(0.5 * (a - a0)) / (sin(0.5 * a0) * sin(0.5 * a));
            make_nodes(ph, j, 6, true, &n6[j]);
            make_nodes(ph, j, 12, true, &n12[j]);
        }
    }
    double *dense = tyn__xmalloc(sizeof(double) * DENSE_N);
    for (int i = 0; i < DENSE_N; i++)
        dense[i] = 4.0 * TYN__PI * tyn_phase_eval(ph, 0.5 * TYN__PI * (1.0 + (double)i / (DENSE_N - 1)));
    const double *x12 = tyn__gauss_nodes(12), *w12 = tyn__gauss_weights(12);
    double p_first = 4.0 * TYN__PI * tyn_phase_eval(ph, TYN__PI - 0.5 * TYN_GAMMA_ANGLE_MIN);
    for (int i = 0; i < NL; i++) {
        double lam = table_lambda(i);
        double T = p_first * TYN_GAMMA_ANGLE_MIN * k_of(2.0 * lam / TYN_GAMMA_ANGLE_MIN);
        for (int j = 0; j < NA; j++) {
            double a = table_angle(j);
            if (j > 0) {
                double e = lam * dcot[j], s = 0.0;
                if (e <= 20.0) {
                    const cell_nodes *c = e <= 1.0 ? &n6[j] : &n12[j];
                    int n = e <= 1.0 ? 6 : 12;
                    for (int q = 0; q < n; q++) s += c->jac[q] * c->p[q] * exp(-lam * c->val[q]);
                } else {
                    /* fast decay: substitute w = exp(-lam (cot(eps/2) - cot(a/2))) */
                    double wb = exp(-e);
                    for (int q = 0; q < 12; q++) {
                        double w = wb + (1.0 - wb) * x12[q];
                        double c = cot[j] - log(w) / lam;
                        double eps = 2.0 * atan(1.0 / c);
                        s += w12[q] * dense_phase(dense, TYN__PI - eps) * 2.0 / (1.0 + c * c);
                    }
                    s *= (1.0 - wb) / lam;
                }
                T = exp(-e) * T + s;
            }
            double fp_eps = 0.5 * (1.0 + cot[j] * cot[j]) * a;
            out[(size_t)i * NA + j] = (float)(T * (1.0 + lam * fp_eps) / a);
        }
    }
    free(n6);
    free(n12);
    free(cot);
    free(dcot);
    free(dense);
}

bool tyn_gamma_build(const tyn_phase *phase, tyn_gamma_table *out, tyn_error *err)
{
    memset(out, 0, sizeof *out);
    if (!phase) { tyn__set_error(err, "gamma table: no phase function"); return false; }
    double t0 = tyn__now_seconds();
    pthread_once(&angles_once, solve_angles);
    const int NL = TYN_GAMMA_N_LAMBDA, NA = TYN_GAMMA_N_ANGLE;
    out->n_lambda = NL;
    out->n_angle = NA;
    out->lambda_scale = (float)((NL - 1) / asinh(TYN_GAMMA_LAMBDA_MAX / TYN_GAMMA_LAMBDA0));
    out->angle_scale = (float)((NA - 1) / angle_map(0.5 * TYN__PI));
    out->data = tyn__xmalloc(sizeof(float) * 2 * (size_t)NL * NA);
    build_head(phase, out->data);
    build_tail(phase, out->data + (size_t)NL * NA);
    out->n_phase = TYN_PHASE_TABLE_N;
    out->phase = tyn__xmalloc(sizeof(float) * TYN_PHASE_TABLE_N);
    for (int j = 0; j < TYN_PHASE_TABLE_N; j++)
        out->phase[j] = (float)(4.0 * TYN__PI * tyn_phase_eval(phase, TYN__PI * j / (TYN_PHASE_TABLE_N - 1)));
    for (size_t i = 0; i < 2 * (size_t)NL * NA; i++) {
        if (!isfinite(out->data[i]) || out->data[i] < 0.0f) {
            tyn__set_error(err, "gamma table: entry %zu is %g (internal error)", i, (double)out->data[i]);
            tyn_gamma_release(out);
            return false;
        }
    }
    out->build_seconds = tyn__now_seconds() - t0;
    return true;
}

void tyn_gamma_release(tyn_gamma_table *tab)
{
    if (!tab) return;
    free(tab->data);
    free(tab->phase);
    memset(tab, 0, sizeof *tab);
}

size_t tyn_gamma_bytes(const tyn_gamma_table *tab)
{
    return sizeof(float) * (2 * (size_t)tab->n_lambda * tab->n_angle + (size_t)tab->n_phase);
}

/* ---------------------------------------------------------------------------------- */
/* float32 lookups: what the shaders do, operation for operation                        */
/* ---------------------------------------------------------------------------------- */

static float lambda_coord(const tyn_gamma_table *tab, float lambda)
{
    return asinhf(lambda * (float)(1.0 / TYN_GAMMA_LAMBDA0)) * tab->lambda_scale;
}

static float angle_coord(const tyn_gamma_table *tab, float a)
{
    return (logf(a * (float)(1.0 / TYN_GAMMA_ANGLE_MIN)) + (float)TYN_GAMMA_ANGLE_KAPPA * a) * tab->angle_scale;
}

float tyn_gamma_head(const tyn_gamma_table *tab, float lambda, float delta)
{
    const float amin = (float)TYN_GAMMA_ANGLE_MIN;
    if (delta < amin) { lambda *= delta / amin; delta = amin; } /* lambda delta is the invariant */
    return tyn__table_cubic(tab->data, tab->n_lambda, tab->n_angle, lambda_coord(tab, lambda), angle_coord(tab, delta));
}

float tyn_gamma_tail(const tyn_gamma_table *tab, float lambda, float eps)
{
    const float amin = (float)TYN_GAMMA_ANGLE_MIN;
    if (eps < amin) { lambda *= amin / fmaxf(eps, 1e-37f); eps = amin; } /* lambda / eps is the invariant */
    return tyn__table_cubic(tab->data + (size_t)tab->n_lambda * tab->n_angle, tab->n_lambda, tab->n_angle,
                    lambda_coord(tab, lambda), angle_coord(tab, eps));
}

float tyn_phase_table_eval(const tyn_gamma_table *tab, float theta)
{
    float u = theta * ((float)(tab->n_phase - 1) / TYN__PI_F);
    u = fminf(fmaxf(u, 0.0f), (float)(tab->n_phase - 1));
    int i = (int)u;
    if (i > tab->n_phase - 2) i = tab->n_phase - 2;
    float w = u - (float)i;
    return tab->phase[i] + (tab->phase[i + 1] - tab->phase[i]) * w;
}
