// Per light, deferred: the lit stretches of every view ray from the sorted crossings in
// front of the surface (count 0 = lit, starting from the count at the eye, which the CPU
// gives: the faces behind the surface are rejected by the depth test), direct single scattering integrated over each lit stretch as a robust segment
// (model.glsl), and the surface terms: direct light masked by the count at the surface,
// indirect single scattering from the tables (unoccluded, as the model says).
// A pixel's crossings (shadow.frag): its first TYN_SLOTS in its own slots, the rest in its
// overflow list. The light pass sorts up to MAX_SORTED; a pixel with more is left to the
// TYN_LIGHT_MANY pass, which takes them in order MAX_SORTED at a time (light.frag): exact
// for any number of crossings.
#define MAX_SORTED 32
#if TYN_LIGHT_SHADOWS
/* the TYN_LIGHT_MANY pass's indirect draw: its instance count, set to 1 by a pixel that
 * needs it */
layout(std430, binding = 12) buffer Many { uint many_cmd[4]; };
#endif
layout(binding = 0, r32ui) uniform coherent uimage2D uCount;
layout(binding = 5, r32ui) uniform coherent uimage2D uOverflow;
layout(std430, binding = 1) buffer Nodes { uint used; uint pad0, pad1, pad2; uvec4 node[]; };
layout(std430, binding = 3) buffer Slots { uint slot[]; };
#if TYN_LIGHT_SORTED
layout(std430, binding = 4) buffer SlotRanks { float slot_rank[]; };
#endif
uniform vec3 uLightPos, uLightI;
uniform int uEyeCount;  // the light's volumes containing the eye (the CPU counts them)
#if TYN_LIGHT_REACH
// The light's reach (docs/light-reach.md): nothing of it outside this sphere around it,
// and the count image's high 16 bits the signs of the crossings before the ray enters it
uniform float uReach;
#endif
// The variant: pass_light.c compiles one program per combination a frame uses, each
// TYN_LIGHT_* 0 or 1, because llvmpipe pays for every path behind a uniform branch
// whether it is taken or not (docs/bench-results.md measures what each costs).
const bool kMedium = TYN_LIGHT_MEDIUM != 0;        // the medium's terms (not classic)
const bool kVolumetric = TYN_LIGHT_VOLUMETRIC != 0; // volumetric shadows (full)
const bool kIss = TYN_LIGHT_ISS != 0;              // indirect single scattering on surfaces
const bool kShadows = TYN_LIGHT_SHADOWS != 0;      // the light has shadow volumes
const bool kSurfaceTerms = TYN_LIGHT_SURFACE != 0; // the surfaces' terms (off: composite)
const bool kAlone = TYN_LIGHT_ALONE != 0;          // the surfaces' light as it leaves them: no
                                                   // in-scattering, no attenuation towards the eye
                                                   // (a downsampled medium's full-resolution half)
uniform float uDirect;     // 1: the surfaces' direct light; 0: their ISS alone (the caller's surfaces, composite_view);
                           // -1: their ISS alone, the light known not to reach them (the stencil's shadow)
const bool kSortedOrder = TYN_LIGHT_SORTED != 0;   // --shadows sorted
const bool kTable = TYN_LIGHT_TABLE != 0;          // the stretches from this light's table
const bool kMap = TYN_LIGHT_MAP != 0;              // --shadows map: the surfaces' shadows from the
                                                   // map, the volumetric ones from the lit region's mesh
#if TYN_LIGHT_MAP && (TYN_LIGHT_SURFACE || TYN_LIGHT_DEFICIT) && !TYN_LIGHT_SUN
layout(binding = 15) uniform samplerCubeArrayShadow uMapShadow; // cube_maps.c's
uniform int uMapLayer;                             // the light's cube in it
uniform float uShadowFar, uShadowTexel;            // its radial range; 2 / texels per side
#endif
#if TYN_LIGHT_MAP && TYN_LIGHT_SUN && (TYN_LIGHT_SURFACE || TYN_LIGHT_DEFICIT || (TYN_LIGHT_VOLUMETRIC && TYN_LIGHT_MEDIUM))
// a sun's orthographic map over the fog box (pass_shadow_map.c): its layer, its
// view-projection (to [-1, 1] over the box), a texel in metres and depth units per metre
layout(binding = 17) uniform sampler2DArrayShadow uSunMapShadow;
uniform int uMapLayer;
uniform mat4 uSunSpace;
uniform vec2 uSunFoot;
float sun_map_visibility(vec3 p, vec3 n)
{
    return ortho_visibility(uSunMapShadow, float(uMapLayer), mat3x4(transpose(uSunSpace)), p, n, uLightPos, uSunFoot.x,
                            uSunFoot.y);
}
#endif
#if TYN_LIGHT_MAP && TYN_LIGHT_VOLUMETRIC && TYN_LIGHT_MEDIUM
layout(std430, binding = 6) readonly buffer Walls { uvec4 wall_cmd; ivec4 wall_info; }; // lit_walls.comp's: x the eye's count
#endif
layout(binding = 11) uniform sampler2D uInscatter; // inscatter_table.comp's G(gamma, alpha)
out vec4 oColor;
const float GL4_X[4] = float[4](0.069431844202973712, 0.33000947820757187, 0.66999052179242813, 0.93056815579702629);
const float GL4_W[4] = float[4](0.17392742256872693, 0.32607257743127307, 0.32607257743127307, 0.17392742256872693);

float diff_of_products(float a, float b, float c, float d)
{
    float w = c * d;
    return fma(a, b, -w) + fma(-c, d, w);
}

/* What every stretch of the pixel's ray shares: set once per pixel in main (table_row
 * and the per-type setups) and handed to what reads it, so that no function talks to
 * another through a global. */
struct PixelRay {
    float row, d2, span, gam;       /* the light's table row; |S - E|^2; pi - gamma; gamma, the
                                     * angle at the eye between the ray and the light */
    float b0, b1;                   /* medium.bounds: the ray's part in the box (the light's path
                                     * is attenuated only inside it); [0, inf) without */
    float c0, c1;                   /* the part a stretch is clipped to: the box's, and with a
                                     * reach only inside its sphere (TYN_LIGHT_REACH) */
    float sr, sphi, sbo, sbi;       /* a spot: the ray against its cone (spot_row) */
    float phase;                    /* a sun: p~ at the ray's one scattering angle */
    vec3 g0, scale;                 /* the cumulative variants' (cumulative_setup) */
    vec3 o;                         /* the ray's origin: the eye, or a surface point's backward
                                     * ray (the occluded ISS's deficit) */
};
PixelRay pixel_ray(vec3 o) { return PixelRay(0.0, 0.0, 0.0, 0.0, 0.0, 1.0 / 0.0, 0.0, 1.0 / 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, vec3(0.0), vec3(0.0), o); }

/* the pixel's row of the light's table and its angles */
void table_row(inout PixelRay pr, float t, float h)
{
    float gam = atan(h, t);
    pr.d2 = t * t + h * h;
    pr.gam = gam;
    pr.span = PI_F - gam;
    if (!kTable) return;
    pr.row = (sqrt(gam / PI_F) * (float(textureSize(uInscatter, 0).y) - 1.0) + 0.5) / float(textureSize(uInscatter, 0).y);
}

/* alpha, the angle at the light between the eye and the point at x of the ray (the
 * table's column coordinate, 0 at the eye, pr.span at infinity) */
float alpha_at(PixelRay pr, float x, float t, float h) { return isinf(x) ? pr.span : atan(x * h, pr.d2 - x * t); }

/* G at the angle a of the pixel's row of the light's table (inscatter_table.comp) */
vec3 table_g(PixelRay pr, float a)
{
    float nx = float(textureSize(uInscatter, 0).x);
    return texture(uInscatter, vec2((a / pr.span * (nx - 1.0) + 0.5) / nx, pr.row)).rgb;
}

/* the kernel of [lo, hi] (lo <= hi), whose ends are at the angles a0, a1 */
vec3 kernel(PixelRay pr, float t, float h, float lo, float hi, float a0, float a1)
{
    vec3 v = vec3(0.0);
    if (!(hi > lo)) return v;
    if (kTable) /* G at the two ends */
        return max(table_g(pr, a1) - table_g(pr, a0), vec3(0.0)) / max(h, H_FLOOR);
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
vec3 grid_correction(vec3 P, vec3 n, int layer, int layers)
{
    vec3 size = vec3(textureSize(uIssGrid, 0)), g = clamp((P - uMediumLo) / (uMediumHi - uMediumLo), 0.0, 1.0);
    g = acos(1.0 - 2.0 * g) * (1.0 / PI_F);
    float nz = size.z / float(TYN_ISS_GRID_FACES * layers), l0 = float(layer * TYN_ISS_GRID_FACES);
    vec2 xy = (g.xy * (size.xy - 1.0) + 0.5) / size.xy;
    float z = g.z * (nz - 1.0) + 0.5;
    vec3 corr = vec3(0.0);
    /* C(n) = sum_a n_a^2 (C_a+ + C_a-) / 2 + n_a (C_a+ - C_a-) / 2 + n_a n_(a+1) Q_a (model.h) */
    for (int a = 0; a < 3; a++) {
        vec3 cp = texture(uIssGrid, vec3(xy, ((l0 + float(2 * a)) * nz + z) / size.z)).rgb;
        vec3 cm = texture(uIssGrid, vec3(xy, ((l0 + float(2 * a + 1)) * nz + z) / size.z)).rgb;
        vec3 q = texture(uIssGrid, vec3(xy, ((l0 + float(6 + a)) * nz + z) / size.z)).rgb;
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
vec3 outside_factor(PixelRay pr, vec3 u, float t, float h, float a0, float a1)
{
    vec3 num = vec3(0.0), den = vec3(0.0);
    float hh = max(h, H_FLOOR), z0 = tan(0.5 * (pr.gam + a0)), D = sqrt(pr.d2);
    for (int q = 0; q < 4; q++) {
        float al = a0 + (a1 - a0) * GL4_X[q], th = pr.gam + al;
        float x = D * sin(al) / sin(th);
        vec3 Q = pr.o + x * u, w = uLightPos - Q;
        float r = length(w), l = medium_length(Q, w / r, r);
        vec3 f = GL4_W[q] * phase_table(th) * exp(-uExt * (hh * (tan(0.5 * th) - z0)));
        num += f * exp(uExt * (r - l));
        den += f;
    }
    return vec3(den.x > 0.0 ? num.x / den.x : 1.0, den.y > 0.0 ? num.y / den.y : 1.0, den.z > 0.0 ? num.z / den.z : 1.0);
}
#endif

/* Each light type's file defines the same hooks, under its own switch (light_spot.glsl
 * TYN_LIGHT_SPOT, light_sun.glsl TYN_LIGHT_SUN, light_point.glsl neither), which
 * light.frag's stretch and main call without knowing the type:
 *   light_ray(pr, u, w, t, h)              the pixel's ray against the light, once per ray
 *   light_stretch(pr, u, t, h, lo, hi)     a lit stretch [lo, hi] inside the medium's box
 *   light_towards(P, ld, l, inv_l2, fall)  from a surface point: the unit direction to the
 *                                          light, its distance, the irradiance's 1 / l^2
 *                                          (1 for the sun), a falloff (a spot's)
 *   light_iss(P, n, R, ld, l, ndl, rdl, dif, spc4, ext, lpath)   the ISS at P (with ISS)
 * The positional lights (point and spot) share light_point.glsl's positional_* and differ
 * in stretch_in (a spot's is clipped to its cone) and in their ISS factors (light_cone,
 * cone_lambert, cone_lobe: a spot's tables, 1 for a point light). */
#if !TYN_LIGHT_SUN
vec3 stretch_in(PixelRay pr, float t, float h, float lo, float hi, float a0, float a1);
vec3 positional_stretch(PixelRay pr, vec3 u, float t, float h, float lo, float hi);
void positional_towards(vec3 P, out vec3 ld, out float l, out float inv_l2);
#if TYN_LIGHT_ISS
/* what a type's ISS factors need at P: its angle from a spot's axis, the azimuths of the
 * normal and of the mirror direction, channel 0's Lambert factor */
struct IssCone { float chi, cd, cdr, F0; };
IssCone light_cone(vec3 nrm, vec3 R, vec3 ld, float l, float phi, vec3 ext);
float cone_lambert(IssCone k, int c, float mu, float phi);
float cone_lobe(IssCone k, float r, float mu, float phir);
vec3 positional_iss(vec3 P, vec3 nrm, vec3 R, vec3 ld, float l, float ndl, float rdl, vec4 dif, vec4 spc4, vec3 ext);
#endif
#endif
