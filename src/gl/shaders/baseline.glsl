// baseline.glsl: what the two baselines share (docs/bench.md), after model.glsl: the
// camera rays, the lights from a storage buffer, cube shadow maps with 2 x 2 PCF (suns:
// orthographic maps over the fog box), the
// surfaces' direct light (the light pass's Phong, times the shadow map's visibility),
// the in-scattering at a point, and the fog box both baselines integrate inside.
// a light: its position (w: a spot's cos inner; a sun: the unit direction towards it),
// intensity, and a spot's axis (w: its cos outer; -2 for a point light, -3 for a sun; a
// sun's x: its map's texel in metres, y: depth units per metre); a sun's light space
// (ls: the rows of baseline.c's sun_space, to [-1, 1] over the fog box)
struct BLight { vec4 pos; vec4 intensity; vec4 spot; vec4 ls[3]; };
layout(std430, binding = 3) readonly buffer BLights { BLight blight[]; };
uniform int uNumLights;
layout(binding = 7) uniform samplerCubeArrayShadow uShadowMap;
layout(binding = 10) uniform sampler2DArrayShadow uSunMap; // the suns' orthographic maps over the fog box
uniform float uShadowFar, uShadowTexel;   // the maps' radial range; 2 / texels per side
uniform vec3 uBoxLo, uBoxHi;
uniform float uZ0, uZFar;                 // froxels: slice depths z(w) = z0 ((1 + Z / z0)^w - 1)

// the light's visibility at p (n: the surface normal, or 0 in the medium; cube_map.glsl)
float shadow_visibility(int li, vec3 p, vec3 n)
{
    return cube_visibility(uShadowMap, float(li), blight[li].pos.xyz, p, n, uShadowFar, uShadowTexel);
}

bool is_sun(int li) { return blight[li].spot.w < -2.5; }

// a sun's visibility at p (n: the surface normal, or 0; cube_map.glsl)
float sun_visibility(int li, vec3 p, vec3 n)
{
    mat3x4 ls = mat3x4(blight[li].ls[0], blight[li].ls[1], blight[li].ls[2]);
    return ortho_visibility(uSunMap, float(li), ls, p, n, blight[li].pos.xyz, blight[li].spot.x, blight[li].spot.y);
}

// the light's falloff towards -ld (ld: the unit direction from the point to the light)
float falloff(int li, vec3 ld)
{
    vec4 sp = blight[li].spot;
    if (sp.w < -1.0) return 1.0;
    float s = clamp((-dot(ld, sp.xyz) - sp.w) / (blight[li].pos.w - sp.w), 0.0, 1.0);
    return s * s;
}

// light li's p(theta) I e^{-k l} / l^2 V at x seen along u (per unit sigma_s)
vec3 inscatter_one(int li, vec3 x, vec3 u, vec3 ext)
{
    vec3 I = blight[li].intensity.rgb;
    if (I == vec3(0.0)) return vec3(0.0);
    if (is_sun(li)) { /* irradiance from the unit direction pos, through the box */
        vec3 w = blight[li].pos.xyz;
        float V = sun_visibility(li, x, vec3(0.0));
        if (V <= 0.0) return vec3(0.0);
        float th = acos(clamp(dot(u, w), -1.0, 1.0));
        return V * phase_table(th) * (1.0 / (4.0 * PI_F)) * I * exp(-ext * medium_length(x, w, 1e30));
    }
    vec3 ld = blight[li].pos.xyz - x;
    float l2 = max(dot(ld, ld), 1e-12), l = sqrt(l2);
    float V = shadow_visibility(li, x, vec3(0.0)) * falloff(li, ld / l);
    if (V <= 0.0) return vec3(0.0);
    float th = acos(clamp(dot(u, ld) / l, -1.0, 1.0));
    return V * phase_table(th) * (1.0 / (4.0 * PI_F)) * I * exp(-ext * medium_length(x, ld / l, l)) / l2;
}

// the sum over the lights of inscatter_one
vec3 inscatter(vec3 x, vec3 u, vec3 ext)
{
    vec3 s = vec3(0.0);
    for (int li = 0; li < uNumLights; li++) s += inscatter_one(li, x, u, ext);
    return s;
}

vec3 surface_direct(vec3 P, vec3 nrm, vec3 u, vec4 dif, vec3 spc, vec3 ext)
{
    vec3 S = vec3(0.0), R = u - 2.0 * dot(u, nrm) * nrm;
    for (int li = 0; li < uNumLights; li++) {
        vec3 I = blight[li].intensity.rgb;
        bool sun = is_sun(li);
        vec3 ld = sun ? blight[li].pos.xyz : blight[li].pos.xyz - P;
        float l = sun ? 1e30 : length(ld), inv_l2 = sun ? 1.0 : 1.0 / (l * l);
        if (!sun) ld /= l;
        float ndl = dot(nrm, ld);
        if (ndl <= 0.0 || I == vec3(0.0)) continue;
        float V = sun ? sun_visibility(li, P, nrm) : shadow_visibility(li, P, nrm) * falloff(li, ld);
        if (V <= 0.0) continue;
        float rdl = dot(R, ld);
        float spec = rdl > 0.0 ? (dif.a + 1.0) / (2.0 * PI_F) * pow(rdl, dif.a) : 0.0;
        S += V * I * inv_l2 * exp(-ext * medium_length(P, ld, l)) * (dif.rgb / PI_F * ndl + spc * spec);
    }
    return S;
}

// the ray's [t0, t1] inside the fog box (t1 <= t0: it misses), t0 >= 0
vec2 box_span(vec3 o, vec3 u) { return ray_box_span(o, u, uBoxLo, uBoxHi); }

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
    return ndc_ray(ndc);
}

// raymarch-half's blur and upsampling: how much a block at distance dn counts for a pixel
// or block at d (either may be infinite: the sky)
float depth_weight(float d, float dn)
{
    if (isinf(d) || isinf(dn)) return isinf(d) && isinf(dn) ? 1.0 : 0.0;
    return 1.0 / (1.0 + 50.0 * abs(dn - d) / max(d, 1e-6));
}
