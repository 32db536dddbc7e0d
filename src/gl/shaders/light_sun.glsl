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
vec3 sun_stretch_faces(vec3 D, vec3 u, float b0, float x0, float x1);
vec3 sun_stretch(PixelRay pr, vec3 u, float x0, float x1) { return pr.phase * sun_stretch_from(pr.o, u, pr.b0, x0, x1); }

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
    return sun_stretch_faces(mix(uMediumLo, uMediumHi, greaterThan(uLightPos, vec3(0.0))) - o, u, b0, x0, x1);
}

/* the same with D the offsets from the ray's origin to the faces the sunlight enters
 * through, per axis (given, they can be more exact than the origin's coordinates) */
vec3 sun_stretch_faces(vec3 D, vec3 u, float b0, float x0, float x1)
{
    vec3 w = uLightPos;
    float A[3], B[3];
    bool ok[3];
    for (int i = 0; i < 3; i++) {
        ok[i] = abs(w[i]) > 1e-12;
        A[i] = ok[i] ? D[i] / w[i] : 1e30;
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

#if TYN_LIGHT_DENSE
/* The glow of a dense box seen from outside it. Where the box is many mean free paths
 * across, its haze glows only in a skin about 1/k thick under the faces the sunlight
 * enters through, and a face that P sees and the sunlight does not enter shows that glow
 * only in bands along its edges with those faces: far too thin for the hemisphere's
 * directions (a 2000 m box of k = 1 seen from its shade: 1.58 relative L1, the glow
 * missed or hit by one direction). Each band, SUN_SKIN / k wide, is integrated over its
 * area instead, across it by Gauss nodes in e^{-k e} (e the distance from the edge),
 * along it by Gauss nodes in the angle seen from P; the hemisphere's directions that
 * enter the box through a band are left out. A band is used where it is at most half
 * its face, below that the hemisphere's directions resolve the glow. */
const float SUN_SKIN = float(TYN_SUN_SKIN);
const float SKIN_X[6] = float[6](0.0337652429, 0.1693953068, 0.3806904070, 0.6193095930, 0.8306046932, 0.9662347571);
const float SKIN_W[6] = float[6](0.0856622462, 0.1803807865, 0.2339569673, 0.2339569673, 0.1803807865, 0.0856622462);
const float EDGE_X[8] = float[8](0.0198550718, 0.1016667613, 0.2372337950, 0.4082826788, 0.5917173212, 0.7627662050,
                                 0.8983332387, 0.9801449282);
const float EDGE_W[8] = float[8](0.0506142681, 0.1111905172, 0.1568533229, 0.1813418917, 0.1813418917, 0.1568533229,
                                 0.1111905172, 0.0506142681);

/* the unit vector of axis i and a vector's component along it: the bands' axes vary with
 * the face, so components are picked by dot products rather than by indices that vary
 * per pixel (which llvmpipe has got wrong elsewhere: sun_stretch_faces' sort) */
vec3 unit_axis(int i) { return vec3(i == 0 ? 1.0 : 0.0, i == 1 ? 1.0 : 0.0, i == 2 ? 1.0 : 0.0); }
float along(vec3 v, int i) { return dot(v, unit_axis(i)); }

/* the band of face a (axis b, the edge towards the sun at uMediumLo/Hi along b) as seen
 * from P: whether it is used, and the edge's coordinate along b */
bool sun_band(vec3 P, int a, int b, float width, out float edge)
{
    float sa = along(uLightPos, a), sb = along(uLightPos, b), pa = along(P, a);
    bool lo = pa < along(uMediumLo, a), hi = pa > along(uMediumHi, a);
    edge = sb > 0.0 ? along(uMediumHi, b) : along(uMediumLo, b);
    /* P sees face a, the sunlight does not enter through it, it enters through the face
     * at the edge, and the band is at most half the face */
    return (lo || hi) && !(lo ? sa < 0.0 : sa > 0.0) && sb != 0.0 && width <= 0.5 * along(uMediumHi - uMediumLo, b);
}

/* the face a that P sees, as its coordinate along a */
float seen_face(vec3 P, int a) { return along(P, a) < along(uMediumLo, a) ? along(uMediumLo, a) : along(uMediumHi, a); }

/* whether the ray from P in direction w enters the box through a band (sun_band) */
bool sun_in_band(vec3 P, vec3 w, float width)
{
    vec2 sp = medium_span(P, w);
    if (!(sp.y > sp.x)) return false;
    vec3 Q = P + sp.x * w;
    for (int a = 0; a < 3; a++) {
        /* the face it enters through */
        if (abs(along(Q, a) - seen_face(P, a)) > 1e-4 * along(uMediumHi - uMediumLo, a)) continue;
        for (int j = 1; j < 3; j++) {
            int b = (a + j) % 3;
            float edge;
            if (sun_band(P, a, b, width, edge) && abs(along(Q, b) - edge) < width) return true;
        }
    }
    return false;
}

/* the bands' part of the ISS outside the box, per unit rho_d sigma_s E (sun_iss's units) */
vec3 sun_bands(vec3 P, vec3 Pn, vec3 n, float width, float kw)
{
    vec3 sw = uLightPos, acc = vec3(0.0);
    for (int a = 0; a < 3; a++) {
        float f = seen_face(P, a), da = abs(along(P, a) - f), e1;
        bool first = sun_band(P, a, (a + 1) % 3, width, e1);
        for (int j = 1; j < 3; j++) {
            int b = (a + j) % 3, c = (a + 3 - j) % 3;
            float edge;
            if (!sun_band(P, a, b, width, edge)) continue;
            /* along the edge: c over the face, less the first band where this is the second */
            float c0 = along(uMediumLo, c), c1 = along(uMediumHi, c), pb = along(P, b), pc = along(P, c);
            if (j == 2 && first) {
                if (e1 > 0.5 * (c0 + c1)) c1 -= width;
                else c0 += width;
            }
            float into = edge > 0.5 * (along(uMediumLo, b) + along(uMediumHi, b)) ? -1.0 : 1.0;
            float span = 1.0 - exp(-kw * width);
            vec3 ea = unit_axis(a), eb = unit_axis(b), ec = unit_axis(c);
            vec3 toward = mix(uMediumLo, uMediumHi, greaterThan(sw, vec3(0.0)));
            for (int i = 0; i < 6; i++) {
                /* e from the edge into the face, distributed as e^{-k e} over the band */
                float t = SKIN_X[i] * span, e = -log(1.0 - t) / kw, de = SKIN_W[i] * span / (kw * (1.0 - t));
                float qb = edge + into * e, d = sqrt(da * da + (qb - pb) * (qb - pb));
                float th0 = atan((c0 - pc) / d), th1 = atan((c1 - pc) / d);
                for (int q = 0; q < 8; q++) {
                    float th = mix(th0, th1, EDGE_X[q]), ct = cos(th), dq = d * tan(th);
                    /* the entry Q in offsets from P, and from Q to the box's faces: to the
                     * band's edge exactly e, whatever the box's size (from Q's
                     * coordinates a 100 km box's float lost 3 % of a 1 m skin) */
                    vec3 v = (f - along(P, a)) * ea + (qb - pb) * eb + dq * ec;
                    float r2 = dot(v, v), r = sqrt(r2);
                    vec3 w = v / r;
                    float cp = dot(n, w);
                    if (!(cp > 0.0)) continue;
                    vec3 away = mix(uMediumLo, uMediumHi, greaterThan(w, vec3(0.0)));
                    vec3 D = (along(toward, a) - f) * ea - into * e * eb + (along(toward, c) - pc - dq) * ec;
                    vec3 X = (along(away, a) - f) * ea + (along(away, b) - edge - into * e) * eb +
                             (along(away, c) - pc - dq) * ec;
                    float exit = 1e38;
                    for (int i = 0; i < 3; i++)
                        if (abs(along(w, i)) > 1e-12) exit = min(exit, along(X, i) / along(w, i));
                    float dc = EDGE_W[q] * (th1 - th0) * d / (ct * ct);
                    acc += de * dc * cp * (da / r) / r2 * phase_table(acos(clamp(dot(w, sw), -1.0, 1.0))) *
                           sun_stretch_faces(D, w, 0.0, 0.0, max(exit, 0.0));
                }
            }
        }
    }
    return acc * (1.0 / (4.0 * PI_F * PI_F));
}
#endif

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
        bool banded = false;
#if TYN_LIGHT_DENSE
        /* the bands of a dense box's glow (sun_bands), for the least extinction */
        float kw = max(min(k.r, min(k.g, k.b)), 1e-20), width = SUN_SKIN / kw, edge;
        for (int a = 0; a < 3; a++)
            for (int j = 1; j < 3; j++) banded = banded || sun_band(P, a, (a + j) % 3, width, edge);
#endif
        for (int i = 0; i < SUN_OUT_DIRS; i++) {
            float r = sqrt((float(i) + 0.5) / float(SUN_OUT_DIRS)), f = 2.3999632 * float(i);
            vec3 w = r * (cos(f) * t + sin(f) * b) + sqrt(max(0.0, 1.0 - r * r)) * n;
#if TYN_LIGHT_DENSE
            if (banded && sun_in_band(Pn, w, width)) continue;
#endif
            acc += phase_table(acos(clamp(dot(w, sw), -1.0, 1.0))) * sun_arriving(Pn, w);
        }
        iss += rho_d * acc * (1.0 / (4.0 * PI_F * float(SUN_OUT_DIRS)));
#if TYN_LIGHT_DENSE
        if (banded) iss += rho_d * sun_bands(P, Pn, n, width, kw);
#endif
    } else if (rho_d.r + rho_d.g + rho_d.b > 0.0) {
        /* the slab's weight min(1, 2 k L), L the box's largest extent (sun_slab_weight in sun.c:
         * optically thin boxes) */
        vec3 ext = uMediumHi - uMediumLo, beta = min(vec3(1.0), 2.0 * k * max(ext.x, max(ext.y, ext.z)));
        vec3 base, mu = k * lP;
        float chi = acos(clamp(dot(n, sw), -1.0, 1.0));
        for (int c = 0; c < 3; c++) {
            if (c > 0 && k[c] == k[0]) { base[c] = base[0]; continue; }
            base[c] = exp(-mu[c]) / k[c] * texture(uSunIss, iss_table_coords(vec2(textureSize(uSunIss, 0)), chi, mu[c])).r;
        }
        /* in a dense box the grid's layers hold the correction through the face the
         * sunlight enters by on each axis over that face's e^{-k d}, elsewhere one layer
         * the whole over e^{-k D} = sum of the faces' terms (tyn_sun_iss_at); a radiance,
         * so >= 0 */
        vec3 D = max(mix(P - uMediumLo, uMediumHi - P, greaterThan(sw, vec3(0.0))), vec3(0.0)), corr = vec3(0.0);
#if TYN_LIGHT_DENSE
        for (int a = 0; a < 3; a++)
            if (along(sw, a) != 0.0)
                corr += exp(-k * along(D, a)) * grid_correction(P, n, a, TYN_SUN_GRID_LAYERS);
#else
        float Dm = 1e38;
        for (int i = 0; i < 3; i++)
            if (sw[i] != 0.0) Dm = min(Dm, D[i]);
        vec3 sum = vec3(0.0);
        for (int i = 0; i < 3; i++)
            if (sw[i] != 0.0) sum += exp(-k * (D[i] - Dm));
        corr = exp(-k * Dm) * sum * grid_correction(P, n, 0, 1);
#endif
        iss += rho_d * max(beta * base + corr, vec3(0.0));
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
