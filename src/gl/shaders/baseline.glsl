// baseline.glsl: what the two baselines share (docs/bench.md), after model.glsl: the
// camera rays, the lights from a storage buffer, cube shadow maps with 2 x 2 PCF, the
// surfaces' direct light (the light pass's Phong, times the shadow map's visibility),
// the in-scattering at a point, and the fog box both baselines integrate inside.
// a light: its position (w: a spot's cos inner), intensity, and a spot's axis (w: its
// cos outer; < -1 for a point light)
struct BLight { vec4 pos; vec4 intensity; vec4 spot; };
layout(std430, binding = 3) readonly buffer BLights { BLight blight[]; };
uniform int uNumLights;
layout(binding = 7) uniform samplerCubeArrayShadow uShadowMap;
uniform float uShadowFar, uShadowTexel;   // the maps' radial range; 2 / texels per side
uniform vec3 uBoxLo, uBoxHi;
uniform float uZ0, uZFar;                 // froxels: slice depths z(w) = z0 ((1 + Z / z0)^w - 1)

// the light's visibility at p (n: the surface normal, or 0 in the medium): the radial
// distance, less 1.5 texel footprints, against the map; surfaces also move off along n
float shadow_visibility(int li, vec3 p, vec3 n)
{
    vec3 lp = blight[li].pos.xyz;
    float foot = length(p - lp) * uShadowTexel;
    vec3 w = p + n * (1.5 * foot) - lp;
    float ref = min((length(w) - 1.5 * foot) / uShadowFar, 1.0);
    return texture(uShadowMap, vec4(w, float(li)), ref);
}

// the light's falloff towards -ld (ld: the unit direction from the point to the light)
float falloff(int li, vec3 ld)
{
    vec4 sp = blight[li].spot;
    if (sp.w < -1.0) return 1.0;
    float s = clamp((-dot(ld, sp.xyz) - sp.w) / (blight[li].pos.w - sp.w), 0.0, 1.0);
    return s * s;
}

// sum over the lights of p(theta) I e^{-k l} / l^2 V at x seen along u (per unit sigma_s)
vec3 inscatter(vec3 x, vec3 u, vec3 ext)
{
    vec3 s = vec3(0.0);
    for (int li = 0; li < uNumLights; li++) {
        vec3 I = blight[li].intensity.rgb;
        if (I == vec3(0.0)) continue;
        vec3 ld = blight[li].pos.xyz - x;
        float l2 = max(dot(ld, ld), 1e-12), l = sqrt(l2);
        float V = shadow_visibility(li, x, vec3(0.0)) * falloff(li, ld / l);
        if (V <= 0.0) continue;
        float th = acos(clamp(dot(u, ld) / l, -1.0, 1.0));
        s += V * phase_table(th) * (1.0 / (4.0 * PI_F)) * I * exp(-ext * medium_length(x, ld / l, l)) / l2;
    }
    return s;
}

vec3 surface_direct(vec3 P, vec3 nrm, vec3 u, vec4 dif, vec3 spc, vec3 ext)
{
    vec3 S = vec3(0.0), R = u - 2.0 * dot(u, nrm) * nrm;
    for (int li = 0; li < uNumLights; li++) {
        vec3 I = blight[li].intensity.rgb;
        vec3 ld = blight[li].pos.xyz - P;
        float l = length(ld);
        ld /= l;
        float ndl = dot(nrm, ld);
        if (ndl <= 0.0 || I == vec3(0.0)) continue;
        float V = shadow_visibility(li, P, nrm) * falloff(li, ld);
        if (V <= 0.0) continue;
        float rdl = dot(R, ld);
        float spec = rdl > 0.0 ? (dif.a + 1.0) / (2.0 * PI_F) * pow(rdl, dif.a) : 0.0;
        S += V * I / (l * l) * exp(-ext * medium_length(P, ld, l)) * (dif.rgb / PI_F * ndl + spc * spec);
    }
    return S;
}

// the ray's [t0, t1] inside the fog box (t1 <= t0: it misses), t0 >= 0
vec2 box_span(vec3 o, vec3 u)
{
    vec3 uu = u;
    for (int c = 0; c < 3; c++) if (abs(uu[c]) < 1e-20) uu[c] = 1e-20;
    vec3 a = (uBoxLo - o) / uu, b = (uBoxHi - o) / uu;
    vec3 lo = min(a, b), hi = max(a, b);
    return vec2(max(max(lo.x, lo.y), max(lo.z, 0.0)), min(min(hi.x, hi.y), hi.z));
}

bool in_box(vec3 p) { return all(greaterThanEqual(p, uBoxLo)) && all(lessThanEqual(p, uBoxHi)); }

// int_0^len e^{-k s} ds per channel
vec3 step_weight(vec3 ext, float len)
{
    vec3 w;
    for (int c = 0; c < 3; c++)
        w[c] = ext[c] * len > 1e-4 ? (1.0 - exp(-ext[c] * len)) / ext[c] : len * (1.0 - 0.5 * ext[c] * len);
    return w;
}

float slice_depth(float w) { return uZ0 * (pow(1.0 + uZFar / uZ0, w) - 1.0); }

vec3 froxel_dir(vec2 cell, vec2 grid)   // not normalised: its component along uCamF is 1
{
    vec2 ndc = cell / grid * 2.0 - 1.0;
    return uCamF + ndc.x * uTanHalf * uAspect * uCamR + ndc.y * uTanHalf * uCamU;
}
