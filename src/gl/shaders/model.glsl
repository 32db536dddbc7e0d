// model.glsl: the Gamma and surface table lookups and the DSS kernel, operation for
// operation as src/model/{util,gamma,dss,surface}.c do them in float32 (the CPU mirror).
// Tables: uGamma (R32F 2D array: layer 0 head, 1 tail), uPhase (R32F 2D, one row),
// uSurface (R32F 2D array, linear: layer 0 Lambert, then one Phong layer per material
// exponent, resampled finer).

// Table scales: in the Frame block (frame.glsl). Constants: model.h's, through
// model_defines.glsl (generated at build time).
layout(binding = 0) uniform sampler2DArray uGamma;
layout(binding = 1) uniform sampler2D uPhase;
layout(binding = 2) uniform sampler2DArray uSurface;

const float PI_F = 3.14159265358979;
const float LAMBDA0 = TYN_GAMMA_LAMBDA0, ANGLE_MIN = TYN_GAMMA_ANGLE_MIN, ANGLE_KAPPA = TYN_GAMMA_ANGLE_KAPPA;
const float MU0 = TYN_SURF_MU0, MU_MAX = TYN_SURF_MU_MAX;
const float COND_TAU = TYN_DSS_COND_TAU;
const float H_FLOOR = TYN_DSS_H_FLOOR;

vec4 catmull_rom(float w)
{
    float w2 = w * w, w3 = w2 * w;
    return 0.5 * vec4(-w3 + 2.0 * w2 - w, 3.0 * w3 - 5.0 * w2 + 2.0, -3.0 * w3 + 4.0 * w2 + w, w3 - w2);
}

float fetch_row(sampler2DArray t, int layer, int r, vec4 wc, int c0, int ncol)
{
    float v[4];
    for (int j = 0; j < 4; j++) {
        int c = c0 - 1 + j;
        if (c < 0) v[j] = 2.0 * texelFetch(t, ivec3(0, r, layer), 0).r - texelFetch(t, ivec3(1, r, layer), 0).r;
        else if (c > ncol - 1) v[j] = 2.0 * texelFetch(t, ivec3(ncol - 1, r, layer), 0).r - texelFetch(t, ivec3(ncol - 2, r, layer), 0).r;
        else v[j] = texelFetch(t, ivec3(c, r, layer), 0).r;
    }
    return v[0] * wc.x + v[1] * wc.y + v[2] * wc.z + v[3] * wc.w;
}

float table_cubic(sampler2DArray t, int layer, float fr, float fc)
{
    ivec3 size = textureSize(t, 0);
    int ncol = size.x, nrow = size.y;
    fr = min(max(fr, 0.0), float(nrow - 1));
    fc = min(max(fc, 0.0), float(ncol - 1));
    int r0 = min(int(fr), nrow - 2), c0 = min(int(fc), ncol - 2);
    vec4 wr = catmull_rom(fr - float(r0)), wc = catmull_rom(fc - float(c0));
    float v[4];
    for (int i = 0; i < 4; i++) {
        int r = r0 - 1 + i;
        if (r >= 0 && r <= nrow - 1) v[i] = fetch_row(t, layer, r, wc, c0, ncol);
    }
    if (r0 == 0) v[0] = 2.0 * v[1] - v[2];
    if (r0 + 2 > nrow - 1) v[3] = 2.0 * v[2] - v[1];
    return max(v[0] * wr.x + v[1] * wr.y + v[2] * wr.z + v[3] * wr.w, 0.0);
}

float lambda_coord(float lambda) { return asinh(lambda * (1.0 / LAMBDA0)) * uLambdaScale; }
float angle_coord(float a) { return (log(a * (1.0 / ANGLE_MIN)) + ANGLE_KAPPA * a) * uAngleScale; }

float gamma_head(float lambda, float delta)
{
    if (delta < ANGLE_MIN) { lambda *= delta / ANGLE_MIN; delta = ANGLE_MIN; }
    return table_cubic(uGamma, 0, lambda_coord(lambda), angle_coord(delta));
}

float gamma_tail(float lambda, float eps)
{
    if (eps < ANGLE_MIN) { lambda *= ANGLE_MIN / max(eps, 1e-37); eps = ANGLE_MIN; }
    return table_cubic(uGamma, 1, lambda_coord(lambda), angle_coord(eps));
}

float phase_table(float theta)
{
    int n = textureSize(uPhase, 0).x;
    float u = min(max(theta * (float(n - 1) / PI_F), 0.0), float(n - 1));
    int i = min(int(u), n - 2);
    float w = u - float(i);
    float a = texelFetch(uPhase, ivec2(i, 0), 0).r, b = texelFetch(uPhase, ivec2(i + 1, 0), 0).r;
    return a + (b - a) * w;
}

const float GL8_X[8] = float[8](0.019855071751231856, 0.10166676129318658, 0.2372337950418355, 0.40828267875217511,
                                0.59171732124782495, 0.7627662049581645, 0.89833323870681348, 0.9801449282487682);
const float GL8_W[8] = float[8](0.050614268145188088, 0.11119051722668723, 0.15685332293894369, 0.181341891689181,
                                0.181341891689181, 0.15685332293894369, 0.11119051722668723, 0.050614268145188088);

float hyp(float a, float b)
{
    float m = max(abs(a), abs(b));
    if (m == 0.0) return 0.0;
    float x = a / m, y = b / m;
    return m * sqrt(x * x + y * y);
}

float atan_over(float h, float q)
{
    if (h <= 1e-4 * q) { float z = h / q; return (1.0 - z * z * (1.0 / 3.0)) / q; }
    return atan(h, q) / h;
}

float angle_span_over_h(float h, float qa, float qb, float dx)
{
    return atan_over(h * dx, h * h + qa * qb) * dx;
}

float quad_head(float k, float t, float h, float xa, float xb)
{
    float lam = k * h, qa = t - xa, qb = t - xb;
    float ra = hyp(h, qa), rb = hyp(h, qb);
    float ta = h / (ra + qa), tb = h / (rb + qb);
    float th_a = atan(h, qa), th_b = atan(h, qb);
    float e = lam * (tb - ta), s = 0.0;
    if (!(e > 1.0)) {
        float ca = cos(0.5 * th_a);
        for (int q = 0; q < 8; q++) {
            float th = th_a + (th_b - th_a) * GL8_X[q];
            float de = lam * sin(0.5 * (th - th_a)) / (ca * cos(0.5 * th));
            s += GL8_W[q] * phase_table(th) * exp(-de);
        }
        return s * angle_span_over_h(h, qa, qb, xb - xa);
    }
    float wb = exp(-e), m0 = lam * ta;
    for (int q = 0; q < 8; q++) {
        float w = wb + (1.0 - wb) * GL8_X[q], m = m0 - log(w);
        s += GL8_W[q] * phase_table(2.0 * atan(m, lam)) * 2.0 * k / (lam * lam + m * m);
    }
    return s * (1.0 - wb);
}

float quad_tail(float k, float t, float h, float xa, float xb)
{
    float lam = k * h, qa = xa - t, qb = xb - t;
    float ra = hyp(h, qa), rb = hyp(h, qb);
    float ea = atan(h, qa), eb = atan(h, qb);
    float e = k * (xb - xa) * (1.0 + (qa + qb) / (ra + rb)), s = 0.0;
    if (!(e > 1.0)) {
        float hs = h / sin(0.5 * ea);
        for (int q = 0; q < 8; q++) {
            float ep = eb + (ea - eb) * GL8_X[q];
            float de = k * hs * sin(0.5 * (ea - ep)) / sin(0.5 * ep);
            s += GL8_W[q] * phase_table(PI_F - ep) * exp(-de);
        }
        return s * angle_span_over_h(h, qa, qb, xb - xa);
    }
    float wb = exp(-e), m0 = k * (ra + qa);
    for (int q = 0; q < 8; q++) {
        float w = wb + (1.0 - wb) * GL8_X[q], m = m0 - log(w);
        s += GL8_W[q] * phase_table(PI_F - 2.0 * atan(lam, m)) * 2.0 * k / (lam * lam + m * m);
    }
    return s * (1.0 - wb);
}

float head_term(float lam, float h, float q)
{
    float th = atan(h, q);
    return gamma_head(lam, th) * atan_over(h, q) / (1.0 + 0.5 * lam * th);
}

float tail_term(float k, float lam, float h, float q, float r)
{
    float eps = atan(h, q), eh = atan_over(h, q), rq = r + q;
    float lfe = 0.5 * k * (h * h + rq * rq) * eh;
    return gamma_tail(lam, eps) * eh / (1.0 + lfe);
}

float head_part(float k, float t, float h, float xa, float xb)
{
    float lam = k * h, qa = t - xa, qb = t - xb, ra = hyp(h, qa);
    float ea = lam * (h / (ra + qa));
    if (ea < 60.0) {
        float pa = head_term(lam, h, qa), pb = head_term(lam, h, qb), d = pb - pa;
        if (d >= COND_TAU * pb) return d * exp(ea);
    }
    return quad_head(k, t, h, xa, xb);
}

float tail_part(float k, float t, float h, float xa, float xb)
{
    float lam = k * h, qa = xa - t, ra = hyp(h, qa);
    float pa = tail_term(k, lam, h, qa, ra);
    if (isinf(xb)) return pa;
    float qb = xb - t, rb = hyp(h, qb);
    float dv = (xb - xa) * (1.0 + (qa + qb) / (ra + rb));
    float pb = exp(-k * dv) * tail_term(k, lam, h, qb, rb), d = pa - pb;
    if (d >= COND_TAU * pa) return d;
    return quad_tail(k, t, h, xa, xb);
}

// K = int_{x0}^{x1} p~ e^{-k(x+r)}/r^2 dx, as tyn_dss_kernel; x1 may be +inf
float dss_kernel(float k, float t, float h, float x0, float x1)
{
    if (!(x1 > x0) || !(x0 >= 0.0) || !(k >= 0.0)) return 0.0;
    h = max(abs(h), H_FLOOR);
    float total = 0.0;
    if (x0 < t) total += head_part(k, t, h, x0, min(x1, t));
    if (x1 > t) {
        float xs = max(x0, t), part = tail_part(k, t, h, xs, x1);
        if (x0 < t) { float q0 = t - x0, r0 = hyp(h, q0); part *= exp(-k * (h - h * h / (r0 + q0))); }
        total += part;
    }
    if (!(total >= 0.0)) return 0.0;
    total = min(total, 3.0e38);
    float q = x0 - t, v0 = x0 + hyp(max(h, H_FLOOR), q);
    return total * exp(-k * v0);
}

// uSurface holds every layer resampled TYN_SURF_FINE times finer (frame.c): one bilinear
// fetch, as tyn_surface_resampled_at
float surface_lookup(int layer, float mu, float phi)
{
    vec2 size = vec2(textureSize(uSurface, 0).xy);
    float fr = asinh(mu * (1.0 / MU0)) * uMuScale * float(TYN_SURF_FINE);
    float fc = sqrt(max(phi, 0.0) * (1.0 / PI_F)) * (size.x - 1.0);
    return texture(uSurface, vec3((fc + 0.5) / size.x, (fr + 0.5) / size.y, float(layer))).r;
}

float surface_unscale(float gs, float mu) { return mu < MU_MAX ? gs * exp(-mu) / (1.0 + mu) : 0.0; }

float surface_lambert(float mu, float phi) { mu = max(mu, 0.0); return surface_unscale(surface_lookup(0, mu, phi), mu); }

// one material's Phong layer (frame.c: the four exponent layers of tyn_surface_phong
// combined once for its exponent), as tyn_surface_phong_at
float surface_phong(int layer, float mu, float phi)
{
    mu = max(mu, 0.0);
    return surface_unscale(surface_lookup(layer, mu, phi), mu);
}
