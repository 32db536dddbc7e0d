// light.frag's directional light (the sun in a medium that ends): the closed form of a
// lit stretch, the sun's ISS. One of the light pass's per-type files (light_spot.glsl says
// how they are put together).
#if TYN_LIGHT_SUN
/* A directional light (uLightPos: the unit direction towards it): the scattering angle is
 * the same all along the ray (pr.phase: p~ there), so a lit stretch [x0, x1] inside the box
 * is p~ int e^{-k (x - b0)} e^{-k l(x)} dx in closed form, l(x) the path from the point to
 * the box's boundary towards the sun: the least of three affine functions of x, so a sum
 * of exponentials over at most three pieces (as the reference's sun_stretch) */
vec3 sun_stretch_from(vec3 o, vec3 u, float b0, float x0, float x1);
vec3 sun_stretch(PixelRay pr, vec3 u, float x0, float x1) { return pr.phase * sun_stretch_from(uCamPos, u, pr.b0, x0, x1); }

/* the piece [a, b] of sun_stretch_from, where one face of the box is nearest towards the
 * sun all along (l(x) = A + B x for that face) */
vec3 sun_piece(float A[3], float B[3], bool ok[3], float b0, float a, float b)
{
    if (!(b > a)) return vec3(0.0);
    float mid = 0.5 * (a + b), Ab = 0.0, Bb = 0.0, bl = 1e38;
    for (int i = 0; i < 3; i++)
        if (ok[i] && A[i] + B[i] * mid < bl) { bl = A[i] + B[i] * mid; Ab = A[i]; Bb = B[i]; }
    /* (f(a) - f(b)) / lam, f(a) = e^ga, f(b) = e^{ga - z}, from the larger end (as
     * tyn_sun_stretch): where the integrand grows along the piece (lam < 0) the other
     * way round gives 0 * inf */
    vec3 lam = uExt * (1.0 + Bb), z = lam * (b - a), ga = -uExt * (a - b0 + max(Ab + Bb * a, 0.0)), total;
    for (int ch = 0; ch < 3; ch++)
        total[ch] = abs(z[ch]) < 1e-4 ? exp(ga[ch] - 0.5 * z[ch]) * (b - a)
                  : z[ch] > 0.0       ? exp(ga[ch]) * (1.0 - exp(-z[ch])) / lam[ch]
                                      : exp(ga[ch] - z[ch]) * (exp(z[ch]) - 1.0) / lam[ch];
    return total;
}

/* the same integral along the ray o + x u attenuated from b0, without the phase */
vec3 sun_stretch_from(vec3 o, vec3 u, float b0, float x0, float x1)
{
    vec3 w = uLightPos;
    float A[3], B[3];
    bool ok[3];
    for (int i = 0; i < 3; i++) {
        ok[i] = abs(w[i]) > 1e-12;
        float f = w[i] > 0.0 ? uMediumHi[i] : uMediumLo[i];
        A[i] = ok[i] ? (f - o[i]) / w[i] : 1e30;
        B[i] = ok[i] ? -u[i] / w[i] : 0.0;
    }
    /* where two faces' lines cross inside (x0, x1) (x1 where they do not), sorted by a
     * network of three exchanges: an insertion sort of an array indexed per pixel came
     * out up to 0.4 % off on llvmpipe where a stretch spans two or more crossings (from
     * the eye to far along a ray in `window`), a difference of 28 % on a narrow shaft */
    float m[3];
    int k = 0;
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++) {
            float x = x1;
            if (ok[i] && ok[j] && B[i] != B[j]) {
                float y = (A[j] - A[i]) / (B[i] - B[j]);
                if (y > x0 && y < x1) x = y;
            }
            m[k++] = x;
        }
    float m0 = min(m[0], m[1]), m1 = max(m[0], m[1]), m2 = m[2];
    float t1 = min(m1, m2);
    m2 = max(m1, m2);
    m1 = max(m0, t1);
    m0 = min(m0, t1);
    return sun_piece(A, B, ok, b0, x0, m0) + sun_piece(A, B, ok, b0, m0, m1) + sun_piece(A, B, ok, b0, m1, m2) +
           sun_piece(A, B, ok, b0, m2, x1);
}

#if TYN_LIGHT_ISS
/* The sun's ISS at P (docs/lights.md), per unit sigma_s E: the slab's table
 * (tyn_sun_iss_build: the box ending only where the light enters, P at depth lP below
 * that face) plus the box's correction from the grid (grid_correction); outside the
 * box by directions; the Phong lobe by directions distributed as it is. Unoccluded, as
 * the point lights'. */
layout(binding = 13) uniform sampler2D uSunIss;
const int SUN_OUT_DIRS = 128;

/* the sun's in-scattering along P + s w in the box, per channel, without the phase */
vec3 sun_arriving(vec3 P, vec3 w)
{
    vec2 sp = medium_span(P, w);
    return sp.y > sp.x ? sun_stretch_from(P, w, sp.x, sp.x, sp.y) : vec3(0.0);
}

const int SUN_LOBE_DIRS = 16;
vec3 sun_iss(vec3 P, vec3 n, vec3 R, vec3 rho_d, vec3 rho_s, float shininess, float lP)
{
    vec3 sw = uLightPos, k = max(uExt, vec3(1e-20)), iss = vec3(0.0);
    vec3 Pn = P + n * (1e-5 * length(uMediumHi - uMediumLo));
    bool inside = in_medium(P);
    if (!inside && rho_d.r + rho_d.g + rho_d.b > 0.0) {
        /* outside the box (clear air): what reaches P from the box, by SUN_OUT_DIRS
         * cosine-distributed directions, each the box's closed form */
        vec3 t, b, acc = vec3(0.0);
        frame_around(n, t, b);
        for (int i = 0; i < SUN_OUT_DIRS; i++) {
            float r = sqrt((float(i) + 0.5) / float(SUN_OUT_DIRS)), f = 2.3999632 * float(i);
            vec3 w = r * (cos(f) * t + sin(f) * b) + sqrt(max(0.0, 1.0 - r * r)) * n;
            acc += phase_table(acos(clamp(dot(w, sw), -1.0, 1.0))) * sun_arriving(Pn, w);
        }
        iss += rho_d * acc * (1.0 / (4.0 * PI_F * float(SUN_OUT_DIRS)));
    } else if (rho_d.r + rho_d.g + rho_d.b > 0.0) {
        /* the slab's weight min(1, 2 k L), L the box's largest extent (tyn__sun_slab_weight:
         * optically thin boxes) */
        vec3 ext = uMediumHi - uMediumLo, beta = min(vec3(1.0), 2.0 * k * max(ext.x, max(ext.y, ext.z)));
        vec3 base, mu = k * lP;
        float chi = acos(clamp(dot(n, sw), -1.0, 1.0));
        for (int c = 0; c < 3; c++) {
            if (c > 0 && k[c] == k[0]) { base[c] = base[0]; continue; }
            base[c] = exp(-mu[c]) / k[c] * texture(uSunIss, iss_table_coords(vec2(textureSize(uSunIss, 0)), chi, mu[c])).r;
        }
        /* the grid holds the correction over e^{-k D} = sum over the faces the sunlight
         * enters through of e^{-k d_i} (tyn__sun_scale_distance: smooth where the nearest
         * face changes); a radiance, so >= 0 */
        vec3 D = max(mix(P - uMediumLo, uMediumHi - P, greaterThan(sw, vec3(0.0))), vec3(0.0));
        float Dm = 1e38;
        for (int i = 0; i < 3; i++)
            if (sw[i] != 0.0) Dm = min(Dm, D[i]);
        vec3 sum = vec3(0.0);
        for (int i = 0; i < 3; i++)
            if (sw[i] != 0.0) sum += exp(-k * (D[i] - Dm));
        iss += rho_d * max(beta * base + exp(-k * Dm) * sum * grid_correction(P, n), vec3(0.0));
    }
    if (rho_s.r + rho_s.g + rho_s.b > 0.0) {
        /* the normalised Phong lobe by SUN_LOBE_DIRS directions distributed as it is (cos a =
         * u^(1 / (r + 1)), u stratified): the mirror direction alone measured 6e-2 on
         * `window`'s wooden floor (r = 24), where the phase function peaks inside the lobe */
        vec3 t, b, acc = vec3(0.0);
        frame_around(R, t, b);
        for (int i = 0; i < SUN_LOBE_DIRS; i++) {
            float ca = pow((float(i) + 0.5) / float(SUN_LOBE_DIRS), 1.0 / (shininess + 1.0));
            float sa = sqrt(max(0.0, 1.0 - ca * ca)), f = 2.3999632 * float(i);
            vec3 w = ca * R + sa * (cos(f) * t + sin(f) * b);
            acc += phase_table(acos(clamp(dot(w, sw), -1.0, 1.0))) * sun_arriving(Pn, w);
        }
        iss += rho_s * acc * (1.0 / (4.0 * PI_F * float(SUN_LOBE_DIRS)));
    }
    return iss;
}
#endif

/* the sun's hooks (light_common.glsl) */
void light_ray(inout PixelRay pr, vec3 u, vec3 w, float t, float h)
{
    pr.phase = phase_table(acos(clamp(dot(u, uLightPos), -1.0, 1.0)));
}
vec3 light_stretch(PixelRay pr, vec3 u, float t, float h, float lo, float hi) { return sun_stretch(pr, u, lo, hi); }
/* towards the sun, which is infinitely far: irradiance */
void light_towards(vec3 P, out vec3 ld, out float l, out float inv_l2, out float fall)
{
    ld = uLightPos;
    l = 1.0 / 0.0;
    inv_l2 = 1.0;
    fall = 1.0;
}
#if TYN_LIGHT_ISS
vec3 light_iss(vec3 P, vec3 n, vec3 R, vec3 ld, float l, float ndl, float rdl, vec4 dif, vec4 spc4, vec3 ext, float lpath)
{
    return uScat * uLightI * sun_iss(P, n, R, dif.rgb, spc4.rgb, dif.a, lpath);
}
#endif
#endif
