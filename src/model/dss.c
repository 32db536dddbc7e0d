/* Direct single scattering along a ray segment, float32, as the shaders compute it.
 *
 * The segment [x0, x1] is split at the foot t of the light. Before the foot the
 * integral is a difference of head-table terms, after it a difference of tail-table
 * terms; every exponential is taken relative to the start of its part, so nothing
 * overflows. Where the difference cancels (the part holds less than TYN_DSS_COND_TAU
 * of the larger term) it is replaced by Gauss-Legendre quadrature of the integrand. */
#include "internal.h"

#include <float.h>
#include <math.h>


static const float gl8_x[8] = {0.019855071751231856f, 0.10166676129318658f, 0.2372337950418355f, 0.40828267875217511f,
                               0.59171732124782495f, 0.7627662049581645f, 0.89833323870681348f, 0.9801449282487682f};
static const float gl8_w[8] = {0.050614268145188088f, 0.11119051722668723f, 0.15685332293894369f, 0.181341891689181f,
                               0.181341891689181f, 0.15685332293894369f, 0.11119051722668723f, 0.050614268145188088f};

/* atan(h/q)/h for h > 0, q >= 0, accurate as h/q -> 0 */
static float atan_over(float h, float q)
{
    if (h <= 1e-4f * q) {
        float z = h / q;
        return (1.0f - z * z * (1.0f / 3.0f)) / q;
    }
    return atan2f(h, q) / h;
}

/* |atan2(h, qa) - atan2(h, qb)| / h for qa, qb >= 0 (same side of the foot) with
 * |qa - qb| = dx, without the cancellation of subtracting the two angles */
static float angle_span_over_h(float h, float qa, float qb, float dx)
{
    float den = h * h + qa * qb;
    return atan_over(h * dx, den) * dx;
}

/* Quadrature over a part before the foot, relative to e^{-k (xa + ra)}. */
static float quad_head(const tyn_gamma_table *tab, float k, float t, float h, float xa, float xb)
{
    float lam = k * h;
    float qa = t - xa, qb = t - xb;
    float ra = hypotf(h, qa), rb = hypotf(h, qb);
    float ta = h / (ra + qa), tb = h / (rb + qb);          /* tan(theta/2) */
    float th_a = atan2f(h, qa), th_b = atan2f(h, qb);
    float e = lam * (tb - ta);
    float s = 0.0f;
    if (!(e > 1.0f)) {
        float ca = cosf(0.5f * th_a);
        for (int q = 0; q < 8; q++) {
            float th = th_a + (th_b - th_a) * gl8_x[q];
            float de = lam * sinf(0.5f * (th - th_a)) / (ca * cosf(0.5f * th));
            s += gl8_w[q] * tyn_phase_table_eval(tab, th) * expf(-de);
        }
        return s * angle_span_over_h(h, qa, qb, xb - xa);
    }
    float wb = expf(-e), m0 = lam * ta;
    for (int q = 0; q < 8; q++) {
        float w = wb + (1.0f - wb) * gl8_x[q];
        float m = m0 - logf(w);                           /* k (v - t) at the node */
        float th = 2.0f * atan2f(m, lam);
        s += gl8_w[q] * tyn_phase_table_eval(tab, th) * 2.0f * k / (lam * lam + m * m);
    }
    return s * (1.0f - wb);
}

/* Quadrature over a part after the foot, relative to e^{-k (xa + ra)}; xb finite. */
static float quad_tail(const tyn_gamma_table *tab, float k, float t, float h, float xa, float xb)
{
    float lam = k * h;
    float qa = xa - t, qb = xb - t;
    float ra = hypotf(h, qa), rb = hypotf(h, qb);
    float ea = atan2f(h, qa), eb = atan2f(h, qb);
    float e = k * (xb - xa) * (1.0f + (qa + qb) / (ra + rb));
    float s = 0.0f;
    if (!(e > 1.0f)) {
        float hs = h / sinf(0.5f * ea);
        for (int q = 0; q < 8; q++) {
            float ep = eb + (ea - eb) * gl8_x[q];
            float de = k * hs * sinf(0.5f * (ea - ep)) / sinf(0.5f * ep);
            s += gl8_w[q] * tyn_phase_table_eval(tab, TYN__PI_F - ep) * expf(-de);
        }
        return s * angle_span_over_h(h, qa, qb, xb - xa);
    }
    float wb = expf(-e), m0 = k * (ra + qa);              /* lam cot(eps/2) at the start */
    for (int q = 0; q < 8; q++) {
        float w = wb + (1.0f - wb) * gl8_x[q];
        float m = m0 - logf(w);
        float ep = 2.0f * atan2f(lam, m);
        s += gl8_w[q] * tyn_phase_table_eval(tab, TYN__PI_F - ep) * 2.0f * k / (lam * lam + m * m);
    }
    return s * (1.0f - wb);
}

/* head-table term H(lambda, theta)/h at distance q = t - x >= 0 before the foot */
static float head_term(const tyn_gamma_table *tab, float lam, float h, float q)
{
    float th = atan2f(h, q);
    return tyn_gamma_head(tab, lam, th) * atan_over(h, q) / (1.0f + 0.5f * lam * th);
}

/* tail-table term T(lambda, eps)/h at distance q = x - t >= 0 after the foot */
static float tail_term(const tyn_gamma_table *tab, float k, float lam, float h, float q, float r)
{
    float eps = atan2f(h, q), eh = atan_over(h, q);
    float rq = r + q;
    float lfe = 0.5f * k * (h * h + rq * rq) * eh;        /* lambda f' eps */
    return tyn_gamma_tail(tab, lam, eps) * eh / (1.0f + lfe);
}

static float head_part(const tyn_gamma_table *tab, float k, float t, float h, float xa, float xb)
{
    float lam = k * h;
    float qa = t - xa, qb = t - xb;
    float ra = hypotf(h, qa);
    float ea = lam * (h / (ra + qa));                     /* k (v_a - t) >= 0 */
    if (ea < 60.0f) {
        float pa = head_term(tab, lam, h, qa), pb = head_term(tab, lam, h, qb);
        float d = pb - pa;
        if (d >= TYN_DSS_COND_TAU * pb) return d * expf(ea);
    }
    return quad_head(tab, k, t, h, xa, xb);
}

static float tail_part(const tyn_gamma_table *tab, float k, float t, float h, float xa, float xb)
{
    float lam = k * h;
    float qa = xa - t, ra = hypotf(h, qa);
    float pa = tail_term(tab, k, lam, h, qa, ra);
    if (isinf(xb)) return pa;
    float qb = xb - t, rb = hypotf(h, qb);
    float dv = (xb - xa) * (1.0f + (qa + qb) / (ra + rb));
    float pb = expf(-k * dv) * tail_term(tab, k, lam, h, qb, rb);
    float d = pa - pb;
    if (d >= TYN_DSS_COND_TAU * pa) return d;
    return quad_tail(tab, k, t, h, xa, xb);
}

float tyn_dss_kernel_scaled(const tyn_gamma_table *tab, float k, float t, float h, float x0, float x1)
{
    if (!(x1 > x0) || !(x0 >= 0.0f) || !(k >= 0.0f) || isnan(t) || isnan(h)) return 0.0f;
    h = fmaxf(fabsf(h), TYN_DSS_H_FLOOR);
    float total = 0.0f;
    if (x0 < t) total += head_part(tab, k, t, h, x0, fminf(x1, t));
    if (x1 > t) {
        float xs = fmaxf(x0, t);
        float part = tail_part(tab, k, t, h, xs, x1);
        if (x0 < t) {
            float q0 = t - x0, r0 = hypotf(h, q0);
            part *= expf(-k * (h - h * h / (r0 + q0)));  /* e^{-k((t + h) - (x0 + r0))} */
        }
        total += part;
    }
    if (!(total >= 0.0f)) return 0.0f;                    /* NaN cannot arise; keep the promise anyway */
    return fminf(total, FLT_MAX);
}

float tyn_dss_kernel(const tyn_gamma_table *tab, float k, float t, float h, float x0, float x1)
{
    float s = tyn_dss_kernel_scaled(tab, k, t, h, x0, x1);
    if (s == 0.0f) return 0.0f;
    float q = x0 - t;
    float v0 = x0 + hypotf(fmaxf(h, TYN_DSS_H_FLOOR), q);
    return s * expf(-k * v0);
}

/* a*b - c*d to within an ulp or two (Kahan, with fma) */
static float diff_of_products(float a, float b, float c, float d)
{
    float w = c * d;
    float e = fmaf(-c, d, w);
    float f = fmaf(a, b, -w);
    return f + e;
}

void tyn_dss_segment(const tyn_gamma_table *tab, const float ext[3], const float scat[3], const float light[3],
                     const float intensity[3], const tyn_dss_ray *ray, float out[3])
{
    float a[3] = {light[0] - ray->origin[0], light[1] - ray->origin[1], light[2] - ray->origin[2]};
    const float *u = ray->dir;
    float t = a[0] * u[0] + a[1] * u[1] + a[2] * u[2];
    float cx = diff_of_products(a[1], u[2], a[2], u[1]);
    float cy = diff_of_products(a[2], u[0], a[0], u[2]);
    float cz = diff_of_products(a[0], u[1], a[1], u[0]);
    float h = hypotf(hypotf(cx, cy), cz);
    for (int c = 0; c < 3; c++) {
        float kern = tyn_dss_kernel(tab, ext[c], t, h, ray->x0, ray->x1);
        float v = scat[c] * intensity[c] * (float)(1.0 / (4.0 * TYN__PI)) * kern;
        out[c] = (v >= 0.0f) ? fminf(v, FLT_MAX) : 0.0f;
    }
}
