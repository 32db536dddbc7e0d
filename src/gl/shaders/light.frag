// Per light, deferred: the lit stretches of every view ray from the sorted crossings in
// front of the surface (count 0 = lit, starting from the count at the eye, which the CPU
// gives: the faces behind the surface are rejected by the depth test), direct single scattering integrated over each lit stretch as a robust segment
// (model.glsl), and the surface terms: direct light masked by the count at the surface,
// indirect single scattering from the tables (unoccluded, as the model says).
// A pixel's crossings (shadow.frag): its first TYN_SLOTS in its own slots, the rest in its
// overflow list. Up to MAX_SORTED are sorted in registers; a pixel with more is walked by
// selection (each step the next distance, scanning them all): slow, rare, and exact for
// any number of crossings.
#define MAX_SORTED 32
layout(binding = 0, r32ui) uniform coherent uimage2D uCount;
layout(binding = 5, r32ui) uniform coherent uimage2D uOverflow;
layout(std430, binding = 1) buffer Nodes { uint used; uint pad0, pad1, pad2; uvec4 node[]; };
layout(std430, binding = 3) buffer Slots { uint slot[]; };
#if TYN_LIGHT_SORTED
layout(std430, binding = 4) buffer SlotRanks { float slot_rank[]; };
#endif
uniform vec3 uLightPos, uLightI;
uniform int uEyeCount;  // the light's volumes containing the eye (the CPU counts them)
// The variant: pass_light.c compiles one program per combination a frame uses, each
// TYN_LIGHT_* 0 or 1, because llvmpipe pays for every path behind a uniform branch
// whether it is taken or not (docs/bench-results.md measures what each costs).
const bool kMedium = TYN_LIGHT_MEDIUM != 0;        // the medium's terms (not classic)
const bool kVolumetric = TYN_LIGHT_VOLUMETRIC != 0; // volumetric shadows (full)
const bool kIss = TYN_LIGHT_ISS != 0;              // indirect single scattering on surfaces
const bool kShadows = TYN_LIGHT_SHADOWS != 0;      // the light has shadow volumes
const bool kSurfaceTerms = TYN_LIGHT_SURFACE != 0; // the surfaces' terms (off: composite)
uniform float uDirect;     // 1: the surfaces' direct light; 0: their ISS alone (the caller's surfaces, composite_view)
const bool kSortedOrder = TYN_LIGHT_SORTED != 0;   // --shadows sorted
const bool kTable = TYN_LIGHT_TABLE != 0;          // the stretches from this light's table
layout(binding = 11) uniform sampler2D uInscatter; // inscatter_table.comp's G(gamma, alpha)
out vec4 oColor;
const float GL4_X[4] = float[4](0.069431844202973712, 0.33000947820757187, 0.66999052179242813, 0.93056815579702629);
const float GL4_W[4] = float[4](0.17392742256872693, 0.32607257743127307, 0.32607257743127307, 0.17392742256872693);

float diff_of_products(float a, float b, float c, float d)
{
    float w = c * d;
    return fma(a, b, -w) + fma(-c, d, w);
}

/* the pixel's row of the light's table and what every stretch of the pixel shares
 * (set once per pixel by table_row, read by stretch) */
float tRow, tD2, tSpan, tGam;
void table_row(float t, float h)
{
    float gam = atan(h, t);
    tD2 = t * t + h * h;
    tGam = gam;
    tSpan = PI_F - gam;
    if (!kTable) return;
    tRow = (sqrt(gam / PI_F) * (float(textureSize(uInscatter, 0).y) - 1.0) + 0.5) / float(textureSize(uInscatter, 0).y);
}

/* medium.bounds: the pixel's ray in the box, [sB0, sB1] (set in main with
 * TYN_LIGHT_BOUNDED); the light's path is attenuated only inside it */
float sB0 = 0.0, sB1 = 1.0 / 0.0;

/* alpha, the angle at the light between the eye and the point at x of the ray (the
 * table's column coordinate, 0 at the eye, tSpan at infinity) */
float alpha_at(float x, float t, float h) { return isinf(x) ? tSpan : atan(x * h, tD2 - x * t); }

/* G at the angle a of the pixel's row of the light's table (inscatter_table.comp) */
vec3 table_g(float a)
{
    float nx = float(textureSize(uInscatter, 0).x);
    return texture(uInscatter, vec2((a / tSpan * (nx - 1.0) + 0.5) / nx, tRow)).rgb;
}

/* the kernel of [lo, hi] (lo <= hi), whose ends are at the angles a0, a1 */
vec3 kernel(float t, float h, float lo, float hi, float a0, float a1)
{
    vec3 v = vec3(0.0);
    if (!(hi > lo)) return v;
    if (kTable) /* G at the two ends */
        return max(table_g(a1) - table_g(a0), vec3(0.0)) / max(h, H_FLOOR);
    for (int c = 0; c < 3; c++) v[c] = c > 0 && uExt[c] == uExt[0] ? v[0] : dss_kernel(uExt[c], t, h, lo, hi);
    return v;
}

/* texture coordinates in a lights' ISS table (tyn_spot_iss_build, tyn_sun_iss_build):
 * columns chi in [0, pi], rows mu = MU0 sinh(row / scale) up to MU_MAX */
vec2 iss_table_coords(vec2 size, float chi, float mu)
{
    float fr = asinh(max(mu, 0.0) * (1.0 / MU0)) * ((size.y - 1.0) / asinh(MU_MAX / MU0));
    float fc = chi * (1.0 / PI_F) * (size.x - 1.0);
    return vec2((fc + 0.5) / size.x, (fr + 0.5) / size.y);
}

#if TYN_LIGHT_SPOT
uniform vec3 uSpotDir; /* the unit axis */
uniform vec2 uSpotCos; /* cos outer, cos inner */
/* The pixel's ray against the cone, in alpha: the point at alpha sees the light from the
 * direction -(sin(th) n + cos(th) u), th = gamma + alpha the scattering angle and n the
 * unit normal from the ray to the light, so its cosine to the axis is
 * sR cos(th - sPhi): inside the outer cone where |th - sPhi| < sBo (one interval, the
 * cone being convex), inside the inner one where |th - sPhi| < sBi (< 0: nowhere). */
float sR, sPhi, sBo, sBi;
void spot_row(vec3 u, vec3 w, float t, float h)
{
    vec3 n = h > 0.0 ? cross(u, w) / h : vec3(0.0);
    float A = -dot(n, uSpotDir), B = -dot(u, uSpotDir);
    sR = hyp(A, B);
    sPhi = atan(A, B);
    if (sPhi < -0.5 * PI_F) sPhi += 2.0 * PI_F; /* the window that meets [0, pi] */
    sBo = sR > uSpotCos.x ? acos(uSpotCos.x / sR) : -1.0;
    sBi = sR > uSpotCos.y ? acos(min(uSpotCos.y / sR, 1.0)) : -1.0;
}

#if TYN_LIGHT_ISS
/* the spot's ISS factor F (tyn_spot_iss_build) at P for the lobe of exponent bin 2^bin
 * (0: the Lambert cosine): chi its angle from the axis, nu the lobe axis' from the
 * direction to the light, cd the cosine of the azimuth between the lobe's axis and the
 * spot's around the line from the light; this light's slices for that bin (uSpotBins:
 * the bins in use), trilinear in (chi, mu, nu) within each set of four harmonics, summed
 * in cos(m dphi) */
layout(binding = 12) uniform sampler3D uSpotIss;
uniform int uSpotLayer;
uniform uint uSpotBins;
float spot_iss(int bin, float chi, float mu, float nu, float cd)
{
    const float N = float(TYN_SPOT_ISS_N_NRM);
    vec3 size = vec3(textureSize(uSpotIss, 0));
    vec2 xy = iss_table_coords(size.xy, chi, mu);
    int slot = bitCount(uSpotBins & ((1u << uint(bin)) - 1u)), slots = bitCount(uSpotBins);
    float fz = clamp(nu * (1.0 / PI_F), 0.0, 1.0) * (N - 1.0) + 0.5, base = float(2 * (uSpotLayer * slots + slot)) * N;
    vec4 lo = texture(uSpotIss, vec3(xy, (base + fz) / size.z));
    vec4 hi = texture(uSpotIss, vec3(xy, (base + N + fz) / size.z));
    /* cos(m dphi), m = 0..7, by the Chebyshev recurrence */
    float c2 = 2.0 * cd * cd - 1.0, c3 = 2.0 * cd * c2 - cd, c4 = 2.0 * cd * c3 - c2;
    float c5 = 2.0 * cd * c4 - c3, c6 = 2.0 * cd * c5 - c4, c7 = 2.0 * cd * c6 - c5;
    return clamp(dot(lo, vec4(1.0, cd, c2, c3)) + dot(hi, vec4(c4, c5, c6, c7)), 0.0, 1.0);
}
/* the cosine of the azimuth between v and a around the unit ld (1 where either is along it,
 * where the factor's harmonics beyond the first vanish) */
float cos_azimuth(vec3 v, vec3 a, vec3 ld)
{
    vec3 vx = v - dot(v, ld) * ld, ax = a - dot(a, ld) * ld;
    float d = dot(vx, vx) * dot(ax, ax);
    return d > 1e-12 ? dot(vx, ax) * inversesqrt(d) : 1.0;
}
/* a Phong lobe of exponent r: linear in log2 r between the bins around it (snapped to a
 * whole bin within 1e-4, as tyn__gl_spot_bin) */
float spot_iss_lobe(float r, float chi, float mu, float nu, float cd)
{
    float kb = log2(clamp(r, 1.0, float(1 << (TYN_SPOT_ISS_BINS - 1)))), kn = round(kb);
    if (abs(kb - kn) < 1e-4) kb = kn;
    int lo = min(int(kb), TYN_SPOT_ISS_BINS - 2);
    float F = spot_iss(lo, chi, mu, nu, cd);
#if TYN_LIGHT_LOBE_MIX
    /* (compiled in only where a material's exponent is between two bins: llvmpipe pays
     * for the branch's fetches wherever no pixel takes it) */
    float w = kb - float(lo);
    if (w > 0.0) F = mix(F, spot_iss(lo + 1, chi, mu, nu, cd), w);
#endif
    return F;
}
#endif

/* the distance along the ray at the angle al: the ray's own end where al is that end's */
float x_at(float al, float a_end, float x_end)
{
    if (al == a_end) return x_end;
    if (!(al < tSpan)) return 1.0 / 0.0;
    return sqrt(tD2) * sin(al) / sin(tGam + al);
}

/* the falloff shell between the cones over [a0, a1]: the kernel weighted by the mean of
 * s^2 over the piece with the integrand p(th) e^{-k (x + r)} as the weight (4-point
 * Gauss-Legendre in alpha, where dx / r^2 = d(alpha) / h; x + r = t + h tan(th / 2); k the
 * first channel's, for all three), which is exact wherever s^2 is constant and never
 * leaves [0, 1] */
vec3 shell(float t, float h, float x0, float x1, float a0, float a1)
{
    if (!(a1 > a0)) return vec3(0.0);
    vec3 K = kernel(t, h, x0, x1, a0, a1);
    float num = 0.0, den = 0.0;
    float hk = max(h, H_FLOOR) * uExt.r, z0 = tan(0.5 * (tGam + a0));
    for (int q = 0; q < 4; q++) {
        float th = tGam + a0 + (a1 - a0) * GL4_X[q];
        float s = clamp((sR * cos(th - sPhi) - uSpotCos.x) / (uSpotCos.y - uSpotCos.x), 0.0, 1.0);
        float f = GL4_W[q] * phase_table(th) * exp(-hk * (tan(0.5 * th) - z0));
        num += f * (s * s);
        den += f;
    }
    return K * (den > 0.0 ? num / den : 0.0);
}
#endif

/* an orthonormal frame (t, b, z) around the unit z */
void frame_around(vec3 z, out vec3 t, out vec3 b)
{
    t = normalize(cross(z, abs(z.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));
    b = cross(z, t);
}

#if TYN_LIGHT_ISS && TYN_LIGHT_BOUNDED
/* this light's ISS correction over the medium's box (tyn_sun_iss_grid_build,
 * tyn_point_iss_grid_build): TYN_ISS_GRID_FACES faces per node (six axis normals, three
 * mixed harmonics), the nodes at 0.5 - 0.5 cos(pi t) of the box (t uniform), trilinear,
 * combined for the normal n as model.h says */
layout(binding = 14) uniform sampler3D uIssGrid;
vec3 grid_correction(vec3 P, vec3 n)
{
    vec3 size = vec3(textureSize(uIssGrid, 0)), g = clamp((P - uMediumLo) / (uMediumHi - uMediumLo), 0.0, 1.0);
    g = acos(1.0 - 2.0 * g) * (1.0 / PI_F);
    float nz = size.z / float(TYN_ISS_GRID_FACES);
    vec2 xy = (g.xy * (size.xy - 1.0) + 0.5) / size.xy;
    float z = g.z * (nz - 1.0) + 0.5;
    vec3 corr = vec3(0.0);
    /* C(n) = sum_a n_a^2 (C_a+ + C_a-) / 2 + n_a (C_a+ - C_a-) / 2 + n_a n_(a+1) Q_a (model.h) */
    for (int a = 0; a < 3; a++) {
        vec3 cp = texture(uIssGrid, vec3(xy, (float(2 * a) * nz + z) / size.z)).rgb;
        vec3 cm = texture(uIssGrid, vec3(xy, (float(2 * a + 1) * nz + z) / size.z)).rgb;
        vec3 q = texture(uIssGrid, vec3(xy, (float(6 + a) * nz + z) / size.z)).rgb;
        corr += n[a] * n[a] * 0.5 * (cp + cm) + n[a] * 0.5 * (cp - cm) + n[a] * n[(a + 1) % 3] * q;
    }
    return corr;
}

/* P within the medium's box (a surface on its faces included) */
bool in_medium(vec3 P)
{
    vec3 e = 1e-4 * (uMediumHi - uMediumLo);
    return all(greaterThanEqual(P, uMediumLo - e)) && all(lessThanEqual(P, uMediumHi + e));
}
#endif

#if TYN_LIGHT_OUTSIDE
/* a light outside the medium's box: the kernel's e^{-k r} is e^{-k l} with l the light's
 * path inside the box; the stretch's kernel times the integrand-weighted mean of
 * e^{k (r - l)} (4-point Gauss-Legendre in alpha, as the spot's shell) */
vec3 outside_factor(vec3 u, float t, float h, float a0, float a1)
{
    vec3 num = vec3(0.0), den = vec3(0.0);
    float hh = max(h, H_FLOOR), z0 = tan(0.5 * (tGam + a0)), D = sqrt(tD2);
    for (int q = 0; q < 4; q++) {
        float al = a0 + (a1 - a0) * GL4_X[q], th = tGam + al;
        float x = D * sin(al) / sin(th);
        vec3 Q = uCamPos + x * u, w = uLightPos - Q;
        float r = length(w), l = medium_length(Q, w / r, r);
        vec3 f = GL4_W[q] * phase_table(th) * exp(-uExt * (hh * (tan(0.5 * th) - z0)));
        num += f * exp(uExt * (r - l));
        den += f;
    }
    return vec3(den.x > 0.0 ? num.x / den.x : 1.0, den.y > 0.0 ? num.y / den.y : 1.0, den.z > 0.0 ? num.z / den.z : 1.0);
}
#endif

#if TYN_LIGHT_SUN
/* A directional light (uLightPos: the unit direction towards it): the scattering angle is
 * the same all along the ray (sPhase: p~ there), so a lit stretch [x0, x1] inside the box
 * is p~ int e^{-k (x - b0)} e^{-k l(x)} dx in closed form, l(x) the path from the point to
 * the box's boundary towards the sun: the least of three affine functions of x, so a sum
 * of exponentials over at most three pieces (as the reference's sun_stretch) */
float sPhase = 0.0;
vec3 sun_stretch_from(vec3 o, vec3 u, float b0, float x0, float x1);
vec3 sun_stretch(vec3 u, float x0, float x1) { return sPhase * sun_stretch_from(uCamPos, u, sB0, x0, x1); }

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
        vec3 base, mu = k * lP;
        float chi = acos(clamp(dot(n, sw), -1.0, 1.0));
        for (int c = 0; c < 3; c++) {
            if (c > 0 && k[c] == k[0]) { base[c] = base[0]; continue; }
            base[c] = exp(-mu[c]) / k[c] * texture(uSunIss, iss_table_coords(vec2(textureSize(uSunIss, 0)), chi, mu[c])).r;
        }
        /* the grid holds the correction over e^{-k D}, D the distance to the nearest face
         * the sunlight enters through (tyn_sun_iss_at); a radiance, so >= 0 */
        vec3 D = mix(P - uMediumLo, uMediumHi - P, greaterThan(sw, vec3(0.0)));
        float Dm = 1e38;
        for (int i = 0; i < 3; i++)
            if (sw[i] != 0.0) Dm = min(Dm, D[i]);
        iss += rho_d * max(base + exp(-k * max(Dm, 0.0)) * grid_correction(P, n), vec3(0.0));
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
#endif

/* The variants whose stretch [a, b] is C(b) - C(a) for one function C of the distance
 * along the ray (cumulative: the stretch from the eye): a point light from the table,
 * its medium ending or not (the box's clip and the attenuation from where the ray enters
 * it are the same for every stretch of the ray). Not a spot (its falloff shell is a
 * quadrature per stretch), a light outside the box (a mean over each stretch), --dss
 * exact (the robust segment kernel is not a difference), nor the sun (its stretch is
 * additive, `window` 6.73e-4 against the per-stretch form's 6.70e-4, but one closed form
 * per crossing either way: nothing to save). The light pass then evaluates C once per
 * crossing where a lit stretch starts or ends, instead of a stretch (two ends) per lit
 * stretch inside its loop, which llvmpipe runs for every crossing whether or not one
 * ends there. */
#define TYN_LIGHT_CUMULATIVE (TYN_LIGHT_TABLE && !TYN_LIGHT_SPOT && !TYN_LIGHT_OUTSIDE && !TYN_LIGHT_SUN)
#if TYN_LIGHT_CUMULATIVE
vec3 cG0, cScale; /* G where the ray enters the medium (0 at the eye without bounds), and
                   * 1 / h times the attenuation to there */
void cumulative_setup(float t, float h)
{
    cG0 = vec3(0.0); /* the table's first column, alpha = 0 at the eye, is 0 */
    cScale = vec3(1.0 / max(h, H_FLOOR));
#if TYN_LIGHT_BOUNDED
    cG0 = table_g(alpha_at(sB0, t, h));
    cScale *= exp(uExt * sB0);
#endif
}
vec3 cumulative(float t, float h, float x)
{
    float hi = x;
#if TYN_LIGHT_BOUNDED
    hi = clamp(x, sB0, sB1);
#endif
    return (table_g(alpha_at(hi, t, h)) - cG0) * cScale;
}
#endif

vec3 stretch_in(float t, float h, float lo, float hi, float a0, float a1);
/* the single scattering of one lit stretch [a, b] per channel (a grey medium: once);
 * out of order (--shadows sorted only) the stretch runs backwards and counts negative.
 * A spot's: the part inside the inner cone as a point light's, the shell's weighted by
 * the falloff, nothing outside the outer cone. */
vec3 stretch(vec3 u, float t, float h, float a, float b)
{
    float lo = min(a, b), hi = max(a, b), sg = a <= b ? 1.0 : -1.0;
#if TYN_LIGHT_BOUNDED
    /* the part in the medium's box, attenuated from where the ray enters it */
    lo = max(lo, sB0);
    hi = min(hi, sB1);
#endif
    if (!(hi > lo)) return vec3(0.0);
#if TYN_LIGHT_SUN
    return sg * sun_stretch(u, lo, hi);
#endif
    float a0 = alpha_at(lo, t, h), a1 = alpha_at(hi, t, h);
    vec3 v = stretch_in(t, h, lo, hi, a0, a1);
#if TYN_LIGHT_OUTSIDE
    v *= outside_factor(u, t, h, a0, a1);
#endif
#if TYN_LIGHT_BOUNDED
    v *= exp(uExt * sB0);
#endif
    return sg * v;
}

/* the stretch [lo, hi] (at the angles a0, a1): a point light's kernel, a spot's clipped to
 * its cone */
vec3 stretch_in(float t, float h, float lo, float hi, float a0, float a1)
{
#if TYN_LIGHT_SPOT
    float o0 = max(a0, sPhi - tGam - sBo), o1 = min(a1, sPhi - tGam + sBo);
    if (!(o1 > o0)) return vec3(0.0);
    float i0 = clamp(sPhi - tGam - sBi, o0, o1), i1 = clamp(sPhi - tGam + sBi, i0, o1);
    float xo0 = x_at(o0, a0, lo), xo1 = x_at(o1, a1, hi), xi0 = x_at(i0, o0, xo0), xi1 = x_at(i1, o1, xo1);
    return kernel(t, h, xi0, xi1, i0, i1) + shell(t, h, xo0, xi0, o0, i0) + shell(t, h, xi1, xo1, i1, o1);
#else
    return kernel(t, h, lo, hi, a0, a1);
#endif
}

#if TYN_LIGHT_ISS && TYN_LIGHT_BOUNDED && !TYN_LIGHT_SUN
/* a point light's in-scattering along P + x w inside the box, attenuated from where the ray
 * enters it, per channel: 4 Gauss-Legendre nodes in the angle th at the point between the
 * ray and the light (dx / r^2 = dth / h takes the 1 / r^2 peak), x = t - h cot th, r = h /
 * sin th (a light outside the box: its path's part inside instead of r). Not the table
 * (it is the eye's) nor dss_kernel: llvmpipe runs a loop's body at least once even where
 * no pixel of the block needs it, and dss_kernel in a branch no pixel took still cost
 * 90 ms a frame at 640x360 per call */
vec3 point_arriving(vec3 P, vec3 w)
{
    vec2 sp = medium_span(P, w);
    if (!(sp.y > sp.x)) return vec3(0.0);
    vec3 a = uLightPos - P, v = vec3(0.0);
    float t = dot(a, w), h = max(length(cross(a, w)), 1e-6 * length(a));
    float th0 = atan(h, t - sp.x), th1 = isinf(sp.y) ? PI_F : atan(h, t - sp.y);
    for (int q = 0; q < 4; q++) {
        float th = th0 + (th1 - th0) * GL4_X[q], r = h / sin(th), x = t - h * cos(th) / sin(th);
#if TYN_LIGHT_OUTSIDE
        vec3 Q = P + x * w;
        r = medium_length(Q, (uLightPos - Q) / r, r);
#endif
        v += GL4_W[q] * phase_table(th) * exp(-uExt * (x - sp.x + r));
    }
    return v * ((th1 - th0) / h);
}

/* the ISS (per unit sigma_s I / (4 pi)) of a surface outside the box, or of any surface
 * when the light is outside it: the diffuse part by
 * a midpoint rule in (psi, phi) around the direction to the light, where the arriving
 * radiance peaks as 1 / psi (cancelled by dw = sin psi dpsi dphi: a rule in the normal's
 * frame misses the peak and measured 20 % low); the Phong lobe by the mirror direction */
#if TYN_LIGHT_OUTSIDE /* the light outside the box: the box's faces seen from P cut the arriving
                      * radiance, and 8 x 8 gave 8.7 % of pixels over 5 % (16 x 16: 0.78 %) */
const int POINT_OUT_PSI = 16, POINT_OUT_PHI = 16;
#else
const int POINT_OUT_PSI = 8, POINT_OUT_PHI = 8;
#endif
vec3 point_iss_directions(vec3 P, vec3 n, vec3 R, vec3 rho_d, vec3 rho_s)
{
    vec3 Pn = P + n * (1e-5 * length(uMediumHi - uMediumLo)), acc = vec3(0.0), ld = normalize(uLightPos - P);
    vec3 t, b;
    frame_around(ld, t, b);
    const float dpsi = PI_F / float(POINT_OUT_PSI), dphi = 2.0 * PI_F / float(POINT_OUT_PHI);
    if (rho_d.r + rho_d.g + rho_d.b > 0.0)
        for (int i = 0; i < POINT_OUT_PSI; i++) {
            float psi = (float(i) + 0.5) * dpsi, sp = sin(psi), cp = cos(psi);
            for (int j = 0; j < POINT_OUT_PHI; j++) {
                float phi = (float(j) + 0.5) * dphi;
                vec3 w = cp * ld + sp * (cos(phi) * t + sin(phi) * b);
                float cn = dot(w, n);
                if (cn > 0.0) acc += cn * sp * point_arriving(Pn, w);
            }
        }
    vec3 iss = rho_d * acc * (dpsi * dphi / PI_F);
    if (rho_s.r + rho_s.g + rho_s.b > 0.0) iss += rho_s * point_arriving(Pn, R);
    return iss;
}
#endif

void main()
{
    vec3 u = view_ray(gl_FragCoord.xy);
    ivec2 ip = ivec2(gl_FragCoord.xy);
    float d = texelFetch(uDist, ip, 0).r;

    int c0 = kShadows ? uEyeCount : 0; /* volumes containing the eye: the faces behind the
                                       * surface, which would give it, are not in the list */
    /* a lit surface lies on its volume's sides where they leave it: crossings within 1e-4
     * of d belong to the surface itself, not to what is in front of it */
    float dlim = d * (1.0 - 1e-4);

    vec3 a = uLightPos - uCamPos;
    float t = dot(a, u);
    vec3 w = vec3(diff_of_products(a.y, u.z, a.z, u.y), diff_of_products(a.z, u.x, a.x, u.z),
                  diff_of_products(a.x, u.y, a.y, u.x)); /* a x u */
    float h = length(w);
    if (kMedium) table_row(t, h);
#if TYN_LIGHT_SPOT
    if (kMedium) spot_row(u, w, t, h);
#endif
#if TYN_LIGHT_SUN
    sPhase = phase_table(acos(clamp(dot(u, uLightPos), -1.0, 1.0)));
#endif
#if TYN_LIGHT_BOUNDED
    vec2 span = medium_span(uCamPos, u);
    sB0 = span.x;
    sB1 = span.y > span.x ? span.y : span.x;
#endif
    vec3 L = vec3(0.0);
#if TYN_LIGHT_CUMULATIVE
    vec3 Lc = vec3(0.0); /* the lit stretches as sums of cumulative(): the ends minus the starts */
    if (kMedium) cumulative_setup(t, h);
#endif
    int cnt = c0, at_d = c0; /* the count along the ray; at the visible surface */
    float start = cnt == 0 ? 0.0 : -1.0;

    /* the crossings in order: by distance, or with --shadows sorted by the global rank
     * (key); sorted here when there are at most MAX_SORTED, else found one by one */
    uint n = kShadows ? imageLoad(uCount, ip).r : 0u;
    uint base = (uint(ip.y) * uint(uSize.x) + uint(ip.x)) * uint(TYN_SLOTS);
    uint head = n > uint(TYN_SLOTS) ? imageLoad(uOverflow, ip).r : 0u;
    bool many = n > uint(MAX_SORTED);
    float ck[MAX_SORTED], cd[MAX_SORTED], cs[MAX_SORTED];
    int m = 0;
    if (!many) {
        uint i = head;
        for (uint q = 0u; q < n; q++) {
            uint bits; float key = 0.0;
            if (q < uint(TYN_SLOTS)) {
                bits = slot[base + q];
#if TYN_LIGHT_SORTED
                key = slot_rank[base + q];
#endif
            } else {
                if (i == 0u) break; /* dropped: more than the overflow nodes held */
                uvec4 e = node[i - 1u];
                bits = e.x;
                key = uintBitsToFloat(e.z);
                i = e.y;
            }
            float dist = uintBitsToFloat(bits & 0x7fffffffu), sg = (bits & 0x80000000u) != 0u ? -1.0 : 1.0;
            if (!kSortedOrder) key = dist;
            int j = m++;
            while (j > 0 && ck[j - 1] > key) { ck[j] = ck[j - 1]; cd[j] = cd[j - 1]; cs[j] = cs[j - 1]; j--; }
            ck[j] = key;
            cd[j] = dist;
            cs[j] = sg;
        }
    }
    float last = -1.0; /* selection: the key of the last crossing taken (keys are >= 0) */
    for (int k = 0; kShadows; k++) {
        float dist, sg;
        if (!many) {
            if (k >= m) break;
            dist = cd[k];
            sg = cs[k];
        } else { /* the next key after last, and the sum of the signs of its ties */
            float best = 0.0;
            bool found = false;
            dist = 0.0;
            sg = 0.0;
            uint i = head;
            for (uint q = 0u; q < n; q++) {
                uint bits; float key = 0.0;
                if (q < uint(TYN_SLOTS)) {
                    bits = slot[base + q];
#if TYN_LIGHT_SORTED
                    key = slot_rank[base + q];
#endif
                } else {
                    if (i == 0u) break;
                    uvec4 e = node[i - 1u];
                    bits = e.x;
                    key = uintBitsToFloat(e.z);
                    i = e.y;
                }
                float dd = uintBitsToFloat(bits & 0x7fffffffu), s1 = (bits & 0x80000000u) != 0u ? -1.0 : 1.0;
                if (!kSortedOrder) key = dd;
                if (!(key > last)) continue;
                if (!found || key < best) { best = key; dist = dd; sg = s1; found = true; }
                else if (key == best) sg += s1;
            }
            if (!found) break;
            last = best;
        }
        if (!(dist < dlim)) { if (kSortedOrder) continue; else break; }
        at_d += int(sg);
        if (!kMedium || !kVolumetric) continue;
        int before = cnt;
        cnt += int(sg);
#if TYN_LIGHT_CUMULATIVE
        /* a lit stretch ends (+) or starts (-) here; one evaluation per crossing, not two */
        float sgn = before == 0 && cnt != 0 ? 1.0 : before != 0 && cnt == 0 ? -1.0 : 0.0;
        if (sgn != 0.0) Lc += sgn * cumulative(t, h, dist);
#else
        if (before == 0 && cnt != 0) {
            /* out of order (sorted mode only), the stretch runs backwards and counts negative */
            L += uScat * uLightI * (1.0 / (4.0 * PI_F)) * stretch(u, t, h, start, dist);
        } else if (before != 0 && cnt == 0) {
            start = dist;
        }
#endif
    }
    if (kMedium) {
        if (!kVolumetric) { cnt = 0; start = 0.0; }
#if TYN_LIGHT_CUMULATIVE
        if (cnt == 0) Lc += cumulative(t, h, d);
        L += uScat * uLightI * (1.0 / (4.0 * PI_F)) * max(Lc, vec3(0.0));
#else
        if (cnt == 0)
            L += uScat * uLightI * (1.0 / (4.0 * PI_F)) * stretch(u, t, h, start, d);
#endif
    }
    if (!isinf(d) && kSurfaceTerms) {
        vec3 P = uCamPos + d * u;
        vec3 nrm = texelFetch(uNormal, ip, 0).xyz;
        vec4 dif = texelFetch(uDiffuseT, ip, 0);
        vec4 spc4 = texelFetch(uSpecularT, ip, 0);
        vec3 spc = spc4.rgb;
        vec3 ld = uLightPos - P;
        float l = length(ld);
        ld /= l;
#if TYN_LIGHT_SUN
        ld = uLightPos; /* towards the sun, which is infinitely far */
        l = 1.0 / 0.0;
#endif
        vec3 R = u - 2.0 * dot(u, nrm) * nrm;
        float ndl = dot(nrm, ld), rdl = dot(R, ld);
        vec3 ext = kMedium ? uExt : vec3(0.0), S = vec3(0.0);
        float lpath = kMedium ? l : 0.0, dpath = d; /* the light's and the eye's paths in the medium (the
                                                     * sun's is infinite in clear air: 0 then) */
#if TYN_LIGHT_BOUNDED
        lpath = medium_length(P, ld, l);
        dpath = medium_length(uCamPos, u, d);
#endif
        float fall = 1.0; /* a spot's falloff towards P */
#if TYN_LIGHT_SPOT
        float sf = clamp((-dot(ld, uSpotDir) - uSpotCos.x) / (uSpotCos.y - uSpotCos.x), 0.0, 1.0);
        fall = sf * sf;
#endif
        float inv_l2 = 1.0 / (l * l);
#if TYN_LIGHT_SUN
        inv_l2 = 1.0; /* irradiance */
#endif
        if (ndl > 0.0 && (at_d == 0 || !kShadows)) {
            float spec = rdl > 0.0 ? (dif.a + 1.0) / (2.0 * PI_F) * pow(rdl, dif.a) : 0.0;
            S += uDirect * fall * uLightI * inv_l2 * exp(-ext * lpath) * (dif.rgb / PI_F * ndl + spc * spec);
        }
#if TYN_LIGHT_SUN && TYN_LIGHT_ISS
        if (kMedium && kIss) S += uScat * uLightI * sun_iss(P, nrm, R, dif.rgb, spc, dif.a, lpath);
#elif TYN_LIGHT_ISS
        if (kMedium && kIss) {
            float phi = acos(clamp(ndl, -1.0, 1.0)), phir = acos(clamp(rdl, -1.0, 1.0));
            vec3 glam = vec3(0.0), gp = vec3(0.0);
#if TYN_LIGHT_SPOT && TYN_LIGHT_ISS
            float chi = acos(clamp(-dot(ld, uSpotDir), -1.0, 1.0)); /* P's angle from the axis */
            /* the azimuths between the normal (the mirror direction R: the Phong lobe's) and
             * the axis around the line to the light */
            float cd = cos_azimuth(nrm, uSpotDir, ld), cdr = cos_azimuth(R, uSpotDir, ld);
            /* channel 0's Lambert factor, the medium's where it ends too */
            float F0 = spot_iss(0, chi, ext[0] * l, phi, cd);
#endif
            for (int c = 0; c < 3; c++) {
                /* a grey medium: the tables once, not per channel */
                if (c > 0 && ext[c] == ext[0]) { glam[c] = glam[0]; gp[c] = gp[0]; continue; }
                float mu = ext[c] * l;
                if (dif.r + dif.g + dif.b > 0.0) glam[c] = surface_lambert(mu, phi);
                if (spc.r + spc.g + spc.b > 0.0) gp[c] = surface_phong(int(spc4.a + 0.5), mu, phir);
#if TYN_LIGHT_SPOT && TYN_LIGHT_ISS
                if (dif.r + dif.g + dif.b > 0.0) glam[c] *= c == 0 ? F0 : spot_iss(0, chi, mu, phi, cd);
                if (spc.r + spc.g + spc.b > 0.0) gp[c] *= spot_iss_lobe(dif.a, chi, mu, phir, cdr);
#endif
            }
            vec3 iss = uScat * uLightI / (4.0 * PI_F * l) * (dif.rgb / PI_F * glam + spc * gp);
#if TYN_LIGHT_BOUNDED
            /* a medium that ends (the light inside it: the renderer refuses the others) */
#if !TYN_LIGHT_SPOT
            float F0 = 1.0;
#endif
#if TYN_LIGHT_OUTSIDE
            /* the light outside the box: the tables' attenuation is wrong everywhere, so
             * every surface by directions */
            iss = F0 * uScat * uLightI * (1.0 / (4.0 * PI_F)) * point_iss_directions(P, nrm, R, dif.rgb, spc);
#else
            if (in_medium(P)) /* the tables count what lies beyond the box along each backward ray */
                iss -= F0 * uScat * uLightI * (1.0 / (4.0 * PI_F)) * dif.rgb * grid_correction(P, nrm);
            else              /* clear air: what reaches P from the box, by directions */
                iss = F0 * uScat * uLightI * (1.0 / (4.0 * PI_F)) * point_iss_directions(P, nrm, R, dif.rgb, spc);
#endif
#endif
            S += iss;
        }
#endif
        L += exp(-ext * dpath) * S;
    }
    oColor = vec4(L, 1.0);
}
