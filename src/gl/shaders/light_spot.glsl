// light.frag's spot light (KHR_lights_punctual's cone and smooth falloff): the pixel's
// ray against the cone, its ISS tables, the falloff shell between the cones. One of the
// light pass's per-type files: pass_light.c composes light_common.glsl, light_spot.glsl,
// light_sun.glsl, light_point.glsl and light.frag, in that order, each type's code under
// its own TYN_LIGHT_* switch.
#if TYN_LIGHT_SPOT
uniform vec3 uSpotDir; /* the unit axis */
uniform vec2 uSpotCos; /* cos outer, cos inner */
/* The pixel's ray against the cone, in alpha: the point at alpha sees the light from the
 * direction -(sin(th) n + cos(th) u), th = gamma + alpha the scattering angle and n the
 * unit normal from the ray to the light, so its cosine to the axis is
 * sr cos(th - sphi): inside the outer cone where |th - sphi| < sbo (one interval, the
 * cone being convex), inside the inner one where |th - sphi| < sbi (< 0: nowhere). */
void spot_row(inout PixelRay pr, vec3 u, vec3 w, float t, float h)
{
    vec3 n = h > 0.0 ? cross(u, w) / h : vec3(0.0);
    float A = -dot(n, uSpotDir), B = -dot(u, uSpotDir);
    pr.sr = hyp(A, B);
    pr.sphi = atan(A, B);
    if (pr.sphi < -0.5 * PI_F) pr.sphi += 2.0 * PI_F; /* the window that meets [0, pi] */
    pr.sbo = pr.sr > uSpotCos.x ? acos(uSpotCos.x / pr.sr) : -1.0;
    pr.sbi = pr.sr > uSpotCos.y ? acos(min(uSpotCos.y / pr.sr, 1.0)) : -1.0;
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
float x_at(PixelRay pr, float al, float a_end, float x_end)
{
    if (al == a_end) return x_end;
    if (!(al < pr.span)) return 1.0 / 0.0;
    return sqrt(pr.d2) * sin(al) / sin(pr.gam + al);
}

/* the falloff shell between the cones over [a0, a1]: the kernel weighted by the mean of
 * s^2 over the piece with the integrand p(th) e^{-k (x + r)} as the weight (4-point
 * Gauss-Legendre in alpha, where dx / r^2 = d(alpha) / h; x + r = t + h tan(th / 2); k the
 * first channel's, for all three), which is exact wherever s^2 is constant and never
 * leaves [0, 1] */
vec3 shell(PixelRay pr, float t, float h, float x0, float x1, float a0, float a1)
{
    if (!(a1 > a0)) return vec3(0.0);
    vec3 K = kernel(pr, t, h, x0, x1, a0, a1);
    float num = 0.0, den = 0.0;
    float hk = max(h, H_FLOOR) * uExt.r, z0 = tan(0.5 * (pr.gam + a0));
    for (int q = 0; q < 4; q++) {
        float th = pr.gam + a0 + (a1 - a0) * GL4_X[q];
        float s = clamp((pr.sr * cos(th - pr.sphi) - uSpotCos.x) / (uSpotCos.y - uSpotCos.x), 0.0, 1.0);
        float f = GL4_W[q] * phase_table(th) * exp(-hk * (tan(0.5 * th) - z0));
        num += f * (s * s);
        den += f;
    }
    return K * (den > 0.0 ? num / den : 0.0);
}

/* the spot's hooks (light_common.glsl) */
void light_ray(inout PixelRay pr, vec3 u, vec3 w, float t, float h)
{
    if (kMedium) spot_row(pr, u, w, t, h);
}
vec3 light_stretch(PixelRay pr, vec3 u, float t, float h, float lo, float hi) { return positional_stretch(pr, u, t, h, lo, hi); }

/* the stretch [lo, hi] (at the angles a0, a1) clipped to the cone: the part inside the
 * inner cone as a point light's, the shell's weighted by the falloff, nothing outside
 * the outer cone */
vec3 stretch_in(PixelRay pr, float t, float h, float lo, float hi, float a0, float a1)
{
    float o0 = max(a0, pr.sphi - pr.gam - pr.sbo), o1 = min(a1, pr.sphi - pr.gam + pr.sbo);
    if (!(o1 > o0)) return vec3(0.0);
    float i0 = clamp(pr.sphi - pr.gam - pr.sbi, o0, o1), i1 = clamp(pr.sphi - pr.gam + pr.sbi, i0, o1);
    float xo0 = x_at(pr, o0, a0, lo), xo1 = x_at(pr, o1, a1, hi), xi0 = x_at(pr, i0, o0, xo0), xi1 = x_at(pr, i1, o1, xo1);
    return kernel(pr, t, h, xi0, xi1, i0, i1) + shell(pr, t, h, xo0, xi0, o0, i0) + shell(pr, t, h, xi1, xo1, i1, o1);
}

void light_towards(vec3 P, out vec3 ld, out float l, out float inv_l2, out float fall)
{
    positional_towards(P, ld, l, inv_l2);
    float sf = clamp((-dot(ld, uSpotDir) - uSpotCos.x) / (uSpotCos.y - uSpotCos.x), 0.0, 1.0);
    fall = sf * sf;
}

#if TYN_LIGHT_ISS
/* P's angle from the axis; the azimuths between the normal (the mirror direction R: the
 * Phong lobe's) and the axis around the line to the light; channel 0's Lambert factor,
 * the medium's where it ends too */
IssCone light_cone(vec3 nrm, vec3 R, vec3 ld, float l, float phi, vec3 ext)
{
    IssCone k;
    k.chi = acos(clamp(-dot(ld, uSpotDir), -1.0, 1.0));
    k.cd = cos_azimuth(nrm, uSpotDir, ld);
    k.cdr = cos_azimuth(R, uSpotDir, ld);
    k.F0 = spot_iss(0, k.chi, ext[0] * l, phi, k.cd);
    return k;
}
float cone_lambert(IssCone k, int c, float mu, float phi) { return c == 0 ? k.F0 : spot_iss(0, k.chi, mu, phi, k.cd); }
float cone_lobe(IssCone k, float r, float mu, float phir) { return spot_iss_lobe(r, k.chi, mu, phir, k.cdr); }
vec3 light_iss(vec3 P, vec3 n, vec3 R, vec3 ld, float l, float ndl, float rdl, vec4 dif, vec4 spc4, vec3 ext, float lpath)
{
    return positional_iss(P, n, R, ld, l, ndl, rdl, dif, spc4, ext);
}
#endif
#endif
