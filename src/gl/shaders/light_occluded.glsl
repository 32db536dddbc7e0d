// light.frag's occluded ISS (docs/occluded-iss.md): what the walls and the volumetric
// shadows leave of the paper's unoccluded ISS. TYN_LIGHT_DEFICIT: its own main, a probe
// per uProbe x uProbe block of pixels (iss_occluded.c), backward rays from the surface
// point, each ending at its first hit in the scene's hierarchies (src/geom/bvh.c) and
// shadowed where the light's shadow map says so; TYN_LIGHT_OCCLUDED: the light pass's
// ISS scaled by the ratio occluded / unoccluded gathered from the probes around the pixel.
uniform int uProbe;           // pixels per probe and side (iss_occluded.c's spacing)
// backward rays per probe for the Lambert term: over the 4 x 4 probes of a block, 256 for
// a sun, 128 for a positional light (16 a probe: fig1 1.09 against 1.15 %, paper-1 0.21
// against 0.24 % at 80 x 45, for a quarter more time a frame)
#if TYN_LIGHT_SUN
const int DEFICIT_DIRS = 16;
#else
const int DEFICIT_DIRS = 8;
#endif
const int DEFICIT_STRETCHES = 8; // visibility samples along each ray's lit part
const int POINT_SAMPLES = 4;     // a sun's points in its lit volume per probe, joined to it
const int LOBE_DIRS = 8;         // backward rays per probe in a Phong lobe (a specular surface's)

/* the lower hemisphere's fold of the octahedral map, its own inverse */
vec2 octahedral_fold(vec2 p) { return (1.0 - abs(p.yx)) * vec2(p.x >= 0.0 ? 1.0 : -1.0, p.y >= 0.0 ? 1.0 : -1.0); }
/* a unit vector's octahedral coordinates in [-1, 1]^2 (a probe's normal in two floats), and back */
vec2 octahedral(vec3 n)
{
    vec2 p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    return n.z >= 0.0 ? p : octahedral_fold(p);
}
vec3 from_octahedral(vec2 p)
{
    vec3 n = vec3(p, 1.0 - abs(p.x) - abs(p.y));
    if (n.z < 0.0) n.xy = octahedral_fold(n.xy);
    return normalize(n);
}

#if TYN_LIGHT_DEFICIT
layout(std430, binding = 9) readonly buffer OccNodes { vec4 occ_node[]; }; // the meshes' hierarchies, 2 per node
layout(std430, binding = 10) readonly buffer OccTris { vec4 occ_tri[]; };  // their triangles, 3 per triangle
/* the instances' hierarchy: occ_top[0].x the instances' offset (int bits), 2 per node from
 * occ_top[1]; per instance (a leaf's index and count in this order) the rows of its
 * inverse model matrix and its mesh's root in occ_node (iss_occluded.c) */
layout(std430, binding = 11) readonly buffer OccTop { vec4 occ_top[]; };

PixelRay ray_setup(vec3 o, vec3 u, out float t, out float h);
vec3 stretch(PixelRay pr, vec3 u, float t, float h, float a, float b);

/* tyn_triangle_hit's float operations: t where o + t d meets the triangle, inf if not */
float triangle_hit(vec3 a, vec3 b, vec3 c, vec3 o, vec3 d)
{
    vec3 e1 = b - a, e2 = c - a, s = o - a, p = cross(d, e2);
    float det = dot(e1, p);
    if (!(det * det > 1e-12 * dot(d, d) * dot(e1, e1) * dot(e2, e2))) return 1.0 / 0.0;
    float inv = 1.0 / det, u = dot(s, p) * inv;
    if (!(u >= 0.0 && u <= 1.0)) return 1.0 / 0.0;
    vec3 q = cross(s, e1);
    float v = dot(d, q) * inv;
    if (!(v >= 0.0 && u + v <= 1.0)) return 1.0 / 0.0;
    return dot(e2, q) * inv;
}

/* the ray's entry and exit of a box */
vec2 box_slab(vec4 lo, vec4 hi, vec3 o, vec3 inv)
{
    vec3 a = (lo.xyz - o) * inv, b = (hi.xyz - o) * inv;
    vec3 l = min(a, b), h = max(a, b);
    return vec2(max(max(l.x, l.y), l.z), min(min(h.x, h.y), h.z));
}

vec3 inverse_dir(vec3 d)
{
    for (int c = 0; c < 3; c++) if (abs(d[c]) < 1e-30) d[c] = 1e-30;
    return 1.0 / d;
}

/* whether the ray's slab s (entry, exit) meets [0, best] */
bool slab_meets(vec2 s, float best) { return s.x <= s.y && s.y >= 0.0 && s.x <= best; }

/* the children index and index + 1 of slabs A and B pushed on the walk's stack (stack,
 * near, top) where the ray meets them before best, the farther first, the nearer on top
 * (a macro: the arrays are the caller's own) */
#define PUSH_MET(A, B, index) \
    { \
        bool ha = slab_meets(A, best), hb = slab_meets(B, best), a_first = A.x <= B.x; \
        if (ha && hb && top < 63) { \
            stack[top] = a_first ? index + 1 : index; \
            near[top++] = a_first ? B.x : A.x; \
            stack[top] = a_first ? index : index + 1; \
            near[top++] = a_first ? A.x : B.x; \
        } else if ((ha || hb) && top < 64) { \
            stack[top] = ha ? index : index + 1; \
            near[top++] = ha ? A.x : B.x; \
        } \
    }

/* the nearest hit of o + t d, t in [0, best), in the mesh hierarchy at root (tyn_bvh_hit's
 * walk, o and d in the mesh's space: the same t as in the world's). Both children's boxes
 * are tested at their parent and only those the ray meets are pushed, with their entry,
 * the nearer last: each iteration a node the ray meets, not one to test and drop (a frame
 * of fig1 640x360 406 -> 377 ms, paper-1 233 -> 203, the same image) */
float mesh_hit(int root, vec3 o, vec3 d, float best)
{
    vec3 inv = inverse_dir(d);
    int stack[64];
    float near[64];
    vec2 s = box_slab(occ_node[2 * root], occ_node[2 * root + 1], o, inv);
    int top = slab_meets(s, best) ? 1 : 0;
    stack[0] = root;
    near[0] = s.x;
    while (top > 0) {
        --top;
        int i = stack[top];
        if (near[top] > best) continue; /* a nearer hit since it was pushed */
        int index = floatBitsToInt(occ_node[2 * i].w), count = floatBitsToInt(occ_node[2 * i + 1].w);
        if (count > 0 || index < 0) {
            for (int k = index; k < index + count; k++) {
                float t = triangle_hit(occ_tri[3 * k].xyz, occ_tri[3 * k + 1].xyz, occ_tri[3 * k + 2].xyz, o, d);
                if (t >= 0.0 && t < best) best = t;
            }
            continue;
        }
        vec2 a = box_slab(occ_node[2 * index], occ_node[2 * index + 1], o, inv);
        vec2 b = box_slab(occ_node[2 * index + 2], occ_node[2 * index + 3], o, inv);
        PUSH_MET(a, b, index)
    }
    return best;
}

/* the nearest hit of the world's ray o + t d, t in [0, t_max), over every instance: the
 * instances' hierarchy, then each instance's mesh with the ray in its space. Every loop
 * iteration of an invocation counts against llvmpipe's 65535 (gallivm's loop limiter,
 * across all loops of the shader): past it every loop runs once. 24 rays a probe walk a
 * few thousand; a variant of 1024 rays a probe reached it (ref-sun-window: 653 rays
 * traced). One loop over one stack for both levels instead was 38 % slower (fig1
 * 640x360: 578 against 420 ms; llvmpipe runs each kind of entry's code for all). */
float occluder_hit(vec3 o, vec3 d, float t_max)
{
    vec3 inv = inverse_dir(d);
    float best = t_max;
    int base = floatBitsToInt(occ_top[0].x);
    int stack[64];
    float near[64];
    vec2 s = box_slab(occ_top[1], occ_top[2], o, inv);
    int top = slab_meets(s, best) ? 1 : 0;
    stack[0] = 0;
    near[0] = s.x;
    while (top > 0) {
        --top;
        int i = stack[top];
        if (near[top] > best) continue;
        int index = floatBitsToInt(occ_top[1 + 2 * i].w), count = floatBitsToInt(occ_top[2 + 2 * i].w);
        if (count > 0 || index < 0) {
            for (int k = index; k < index + count; k++) {
                int r = base + 4 * k;
                vec4 o4 = vec4(o, 1.0);
                vec3 oo = vec3(dot(occ_top[r], o4), dot(occ_top[r + 1], o4), dot(occ_top[r + 2], o4));
                vec3 dd = vec3(dot(occ_top[r].xyz, d), dot(occ_top[r + 1].xyz, d), dot(occ_top[r + 2].xyz, d));
                best = mesh_hit(floatBitsToInt(occ_top[r + 3].x), oo, dd, best);
            }
            continue;
        }
        vec2 a = box_slab(occ_top[1 + 2 * index], occ_top[2 + 2 * index], o, inv);
        vec2 b = box_slab(occ_top[3 + 2 * index], occ_top[4 + 2 * index], o, inv);
        PUSH_MET(a, b, index)
    }
    return best;
}

/* the light's visibility at a point of the medium, from its shadow map */
float deficit_visibility(vec3 Q)
{
#if !TYN_LIGHT_MAP
    return 1.0; /* nothing casts a shadow (effect.c: no maps then) */
#elif TYN_LIGHT_SUN
    return sun_map_visibility(Q, vec3(0.0));
#else
    return cube_visibility(uMapShadow, float(uMapLayer), uLightPos, Q, vec3(0.0), uShadowFar, uShadowTexel);
#endif
}

#if TYN_LIGHT_SUN && TYN_LIGHT_MAP
/* The volume the sun lights inside the box, from its map (pass_shadow_map.c, sun_lit.comp):
 * per map texel the length of its ray lit inside the box, with the mips of their means */
layout(binding = 22) uniform sampler2DArray uSunLit;
uniform mat4 uSunInv; // the map's normalised coordinates to the world

/* the lit volume in cubic metres (0 where the sun lights none of the box) */
float sun_lit_volume()
{
    int side = textureSize(uSunLit, 0).x, n = textureSize(uSunMapShadow, 0).x;
    vec3 ex = uSunInv[0].xyz * (2.0 / float(n)), ey = uSunInv[1].xyz * (2.0 / float(n));
    float mean = texelFetch(uSunLit, ivec3(0, 0, uMapLayer), textureQueryLevels(uSunLit) - 1).r;
    return mean * float(side) * float(side) * length(cross(ex, ey));
}

/* a point of it, uniform over it (density 1 / sun_lit_volume()): a texel by its lit
 * length, down the mips by xi (each level's 2 x 2 by their means, first the column, then
 * the row), a point of the texel by xj.xy, and along its ray's lit part by xj.z */
vec3 sun_lit_point(vec2 xi, vec3 xj)
{
    int top = textureQueryLevels(uSunLit) - 1, n = textureSize(uSunMapShadow, 0).x;
    ivec2 c = ivec2(0);
    for (int lv = top - 1; lv >= 0; lv--) {
        c *= 2;
        float a = texelFetch(uSunLit, ivec3(c, uMapLayer), lv).r, b = texelFetch(uSunLit, ivec3(c + ivec2(1, 0), uMapLayer), lv).r;
        float d = texelFetch(uSunLit, ivec3(c + ivec2(0, 1), uMapLayer), lv).r, e = texelFetch(uSunLit, ivec3(c + ivec2(1, 1), uMapLayer), lv).r;
        float left = a + d, all = left + b + e;
        bool right = !(xi.x * all < left);
        xi.x = right ? (xi.x * all - left) / max(all - left, 1e-30) : xi.x * all / max(left, 1e-30);
        float lo = right ? b : a, col = lo + (right ? e : d);
        bool up = !(xi.y * col < lo);
        xi.y = up ? (xi.y * col - lo) / max(col - lo, 1e-30) : xi.y * col / max(lo, 1e-30);
        xi = clamp(xi, 0.0, 1.0);
        c += ivec2(right ? 1 : 0, up ? 1 : 0);
    }
    float len = texelFetch(uSunLit, ivec3(c, uMapLayer), 0).r;
    vec2 ndc = (vec2(c) + xj.xy) * (2.0 / float(n)) - 1.0;
    vec3 a = (uSunInv * vec4(ndc, -1.0, 1.0)).xyz, d = normalize(uSunInv[2].xyz);
    return a + (ray_box_span(a, d, uMediumLo, uMediumHi).x + xj.z * len) * d;
}
#endif

#if TYN_LIGHT_SUN
/* the density of a sun's Lambert rays at w: the cosine's about n, with two also half the
 * rays by the Henyey-Greenstein density of mean cosine g about the sun (main) */
float sun_ray_density(vec3 w, vec3 n, float g, bool two)
{
    float pcos = max(dot(w, n), 0.0) / PI_F, dh = 1.0 + g * g - 2.0 * g * dot(w, uLightPos);
    return two ? 0.5 * pcos + 0.5 * (1.0 - g * g) / (4.0 * PI_F * dh * sqrt(dh)) : pcos;
}
#endif

/* the Phong lobe's density (r + 1) / (2 pi) cos^r at the cosine c to the mirror direction:
 * its rays' and its integrand's */
float lobe_density(float c, float r) { return (r + 1.0) / (2.0 * PI_F) * pow(max(c, 0.0), r); }

/* a hash of three integers in [0, 1) (the probes' jitter: fixed, so a frame is the same twice) */
float hash3(uvec3 v)
{
    v = v * 1664525u + 1013904223u;
    v.x += v.y * v.z; v.y += v.z * v.x; v.z += v.x * v.y;
    v ^= v >> 16u;
    v.x += v.y * v.z; v.y += v.z * v.x; v.z += v.x * v.y;
    return float(v.x >> 8) * (1.0 / 16777216.0);
}

/* the in-scattering arriving at P along the backward ray P + x w, per unit sigma_s I /
 * (4 pi): unocc, the whole ray's (the paper's), and occ, its part before the first hit
 * weighted by the light's visibility from its map. */
#if TYN_LIGHT_SUN
/* A sun: the type's closed form over the ray's box span, and before the hit over
 * DEFICIT_STRETCHES stretches uniform in x, each weighted by the visibility at its middle */
void ray_arriving(vec3 P, vec3 w, float mis, out vec3 occ, out vec3 unocc)
{
    float t, h;
    PixelRay pr = ray_setup(P, w, t, h);
    unocc = stretch(pr, w, t, h, 0.0, 1.0 / 0.0);
    occ = vec3(0.0);
    float hit = occluder_hit(P, w, 1.0 / 0.0);
    float lo = max(pr.c0, 0.0), hi = min(pr.c1, hit);
    if (hi > lo && isinf(hi)) occ = unocc; /* (a sun has a medium that ends) */
    if (hi > lo && !isinf(hi)) {
        float xa = lo;
        for (int j = 0; j < DEFICIT_STRETCHES; j++) {
            float xm = mix(lo, hi, (float(j) + 0.5) / float(DEFICIT_STRETCHES));
            float xb = j + 1 == DEFICIT_STRETCHES ? hi : mix(lo, hi, float(j + 1) / float(DEFICIT_STRETCHES));
            float V = deficit_visibility(P + xm * w);
            if (V > 0.0) occ += V / (1.0 + mis * xm * xm) * stretch(pr, w, t, h, xa, xb);
            xa = xb;
        }
    }
    occ = min(occ, unocc);
}
#else
/* A positional light: a midpoint rule of DEFICIT_STRETCHES nodes in the angle th at the
 * point between the ray and the light (dx / r^2 = dth / h takes the 1 / r^2 peak, x = t -
 * h cot th), over the ray's part in the box and the reach (a spot's: in its outer cone,
 * |th - sphi| < sbo), for occ up to the hit with the visibility at each node: the same
 * nodes for both where nothing occludes, so that their ratio is then exactly 1. Not the
 * light pass's exact stretches: the robust segment kernel per stretch cost 95 % of the
 * probes' time (fig1 640x360: 6.1 s a frame against 0.34 s without). */
vec3 arriving_density(vec3 P, vec3 w, float t, float h, float th, float x0)
{
    float x = t - h * cos(th) / sin(th);
    vec3 Q = P + x * w, ld;
    float l, inv_l2, fall;
    light_towards(Q, ld, l, inv_l2, fall);
    float r = l;
#if TYN_LIGHT_BOUNDED
    r = medium_length(Q, ld, l); /* attenuated inside the box only */
#endif
    return fall * phase_table(th) * exp(-uExt * (x - x0 + r));
}

void ray_arriving(vec3 P, vec3 w, float mis, out vec3 occ, out vec3 unocc)
{
    float t, h;
    PixelRay pr = ray_setup(P, w, t, h);
    h = max(h, 1e-6 * length(uLightPos - P));
    occ = unocc = vec3(0.0);
    float lo = max(pr.c0, 0.0), hi = pr.c1;
    float th0 = atan(h, t - lo), th1 = isinf(hi) ? PI_F : atan(h, t - hi);
#if TYN_LIGHT_SPOT
    th0 = max(th0, pr.sphi - pr.sbo); /* the ray misses the cone where sbo < 0 */
    th1 = pr.sbo < 0.0 ? th0 : min(th1, pr.sphi + pr.sbo);
#endif
    if (hi > lo && th1 > th0) {
        float hit = occluder_hit(P, w, 1.0 / 0.0), x0 = pr.b0;
        float thh = min(th1, isinf(hit) ? PI_F : atan(h, t - hit));
        float du = (th1 - th0) / float(DEFICIT_STRETCHES), dd = max(thh - th0, 0.0) / float(DEFICIT_STRETCHES);
        for (int j = 0; j < DEFICIT_STRETCHES; j++) {
            float tu = th0 + (float(j) + 0.5) * du;
            unocc += arriving_density(P, w, t, h, tu, x0);
            float td = th0 + (float(j) + 0.5) * dd, x = t - h * cos(td) / sin(td);
            float V = dd > 0.0 ? deficit_visibility(P + x * w) : 0.0;
            if (V > 0.0) occ += V * arriving_density(P, w, t, h, td, x0);
        }
        unocc *= du / h;
        occ = min(occ * (dd / h), unocc);
    }
}
#endif

/* The probe at its block's middle pixel: the ISS's integrals over its backward rays,
 * occluded and not, per unit sigma_s I / (4 pi), for the Lambert term ((1 / pi) int L
 * cos dw; oLambertOcc.a the probe's distance on a surface, 0 elsewhere) and the Phong
 * lobe's (int (r + 1) / (2 pi) cos^r L dw; their alphas the probe's octahedral normal).
 * The light pass scales the tables' ISS by their ratio (deficit_ratio): a
 * ratio estimator, exact where nothing occludes, and as exact relative to what is left
 * where nearly everything is (a room). DEFICIT_DIRS directions stratified over the 4 x 4
 * probes of a block together (each probe a 4 x DEFICIT_DIRS / 4 subset of a 16 x
 * 4 DEFICIT_DIRS grid, which the gather's probes hold): a positional light's around the direction to it, psi of
 * density 2 (pi - psi) / pi^2 (the in-scattering's (pi - psi) / sin psi without
 * extinction, times dw = sin psi dpsi dphi), a sun's cosine-distributed and by the phase
 * function around it; the lobe's LOBE_DIRS by its own density (4 x 2 per probe).
 * oLambertUn.a: whether the light reaches the probe's point (the gather's guide). */
layout(location = 1) out vec4 oLambertUn;
layout(location = 2) out vec4 oLobeOcc;
layout(location = 3) out vec4 oLobeUn;
void main()
{
    ivec2 pc = ivec2(gl_FragCoord.xy), full = ivec2(uSize);
    ivec2 ip = min(pc * uProbe + uProbe / 2, full - 1);
    float d = texelFetch(uDist, ip, 0).r;
    oColor = oLambertUn = oLobeOcc = oLobeUn = vec4(0.0);
    if (isinf(d)) return;
    vec3 u = view_ray(vec2(ip) + 0.5), n = texelFetch(uNormal, ip, 0).xyz;
    vec3 P = uCamPos + d * u, R = u - 2.0 * dot(u, n) * n;
    vec4 dif = texelFetch(uDiffuseT, ip, 0);
    vec3 spc = texelFetch(uSpecularT, ip, 0).rgb;
    P += n * (1e-4 * max(d, 1e-3)); /* off the surface it starts on */
    int q = (pc.x & 3) + 4 * (pc.y & 3);
    vec3 occ = vec3(0.0), un = vec3(0.0), ax, bx, z, o1, u1;
#if TYN_LIGHT_SUN
    z = n;
    vec3 sx, sy; /* the frame around the direction to the sun */
    frame_around(uLightPos, sx, sy);
    float g = clamp(uPhaseG, 0.0, 0.95);
    bool two = g > 0.05; /* forward scattering: half the rays by the phase function */
#if TYN_LIGHT_MAP
    float vol = sun_lit_volume();
#else
    float vol = 0.0; /* no caster, no map: the rays alone, which then need no help */
#endif
    int points = vol > 0.0 ? POINT_SAMPLES : 0;
#else
    z = normalize(uLightPos - P);
#endif
    frame_around(z, ax, bx);
    for (int k = 0; k < DEFICIT_DIRS && dif.r + dif.g + dif.b > 0.0; k++) {
        /* ray k's stratum: of a 16 x 4 DEFICIT_DIRS grid over the 4 x 4 probes; a sun's
         * in-scattering along w follows the phase function at the angle between w and the
         * sun: with g > 0.05 half the rays (odd k) by a Henyey-Greenstein density of the
         * phase's mean cosine around the sun, half by the cosine, each of a 16 x 2
         * DEFICIT_DIRS grid, weighted by the balance heuristic */
#if TYN_LIGHT_SUN
        int kk = two ? k >> 1 : k;
        float rows = float(two ? DEFICIT_DIRS / 2 : DEFICIT_DIRS);
#else
        int kk = k;
        float rows = float(DEFICIT_DIRS);
#endif
        float s1 = (float(4 * (kk & 3) + (q & 3)) + hash3(uvec3(pc, 2 * k))) / 16.0;
        float s2 = (float(4 * (kk >> 2) + (q >> 2)) + hash3(uvec3(pc, 2 * k + 1))) / rows;
        float phi = 2.0 * PI_F * s2, weight;
        vec3 w;
#if TYN_LIGHT_SUN
        if (two && (k & 1) == 1) {
            float f = (1.0 - g * g) / (1.0 - g + 2.0 * g * s1), ch = clamp((1.0 + g * g - f * f) / (2.0 * g), -1.0, 1.0);
            w = ch * uLightPos + sqrt(max(1.0 - ch * ch, 0.0)) * (cos(phi) * sx + sin(phi) * sy);
        } else {
            float ct = sqrt(1.0 - s1), st = sqrt(s1);
            w = ct * z + st * (cos(phi) * ax + sin(phi) * bx);
        }
        weight = max(dot(w, n), 0.0) / (PI_F * sun_ray_density(w, n, g, two)); /* (cos / pi) / density */
#else
        float psi = PI_F * (1.0 - sqrt(1.0 - s1)), sp = sin(psi);
        w = cos(psi) * z + sp * (cos(phi) * ax + sin(phi) * bx);
        weight = max(dot(w, n), 0.0) * sp * PI_F * PI_F / max(PI_F - psi, 1e-6); /* (cos / pi) / density */
#endif
        if (dot(w, n) > 0.0) {
            float mis = 0.0;
#if TYN_LIGHT_SUN
            mis = points > 0 ? float(points) / (vol * float(DEFICIT_DIRS) * sun_ray_density(w, n, g, two)) : 0.0;
#endif
            ray_arriving(P, w, mis, o1, u1);
            occ += weight * o1;
            un += weight * u1;
        }
    }
#if TYN_LIGHT_SUN && TYN_LIGHT_MAP
    /* points uniform over the volume the sun lights, each joined to P: the beams, which the
     * rays find only where a few cross one (a room seen through a window); weighted
     * against the rays by the balance heuristic (the rays' density at the point) */
    vec3 opts = vec3(0.0), lpts = vec3(0.0); /* the Lambert term's, the lobe's */
    for (int k = 0; k < points && dif.r + dif.g + dif.b + spc.r + spc.g + spc.b > 0.0; k++) {
        uint s = uint(5 * k);
        vec3 X = sun_lit_point(vec2((float(q + 16 * k) + hash3(uvec3(pc, 128 + s))) / float(16 * points), hash3(uvec3(pc, 129 + s))),
                               vec3(hash3(uvec3(pc, 130 + s)), hash3(uvec3(pc, 131 + s)), hash3(uvec3(pc, 132 + s))));
        vec3 dv = X - P;
        float x2 = dot(dv, dv), x = sqrt(x2);
        if (!(x > 1e-6)) continue;
        vec3 w = dv / x;
        float c = dot(w, n);
        if (!(c > 0.0)) continue;
        float V = deficit_visibility(X);
        if (!(V > 0.0)) continue;
        if (occluder_hit(P, w, x) < x * (1.0 - 1e-4)) continue;
        float t, h;
        PixelRay pr = ray_setup(P, w, t, h);
        vec3 gx = pr.phase * exp(-uExt * (x - pr.b0 + medium_length(X, uLightPos, 1.0 / 0.0)));
        float wp = float(points) * x2 / (float(points) * x2 + float(DEFICIT_DIRS) * sun_ray_density(w, n, g, two) * vol);
        opts += V * (c / PI_F) * gx * (vol / x2) * wp;
        /* the lobe's (its rays' density is its own integrand) */
        float fl = lobe_density(dot(w, R), dif.a);
        lpts += V * fl * gx * (vol / x2) * (float(points) * x2 / (float(points) * x2 + float(LOBE_DIRS) * fl * vol));
    }
    if (points > 0) occ += opts * (float(DEFICIT_DIRS) / float(points));
#endif
    oColor = vec4(occ / float(DEFICIT_DIRS), d); /* and where the probe is, for the gather */
    /* whether the light reaches the probe's point: the gather does not mix lit and
     * shadowed points (their occluded ISS differs most: rays towards the light) */
    vec3 ldp;
    float lp, ilp, fallp;
    light_towards(P, ldp, lp, ilp, fallp);
    float litp = dot(ldp, n) > 0.0 && fallp > 0.0 ? deficit_visibility(P + n * (1e-3 * max(d, 1e-3))) : 0.0;
    oLambertUn = vec4(un / float(DEFICIT_DIRS), litp);
    occ = un = vec3(0.0);
    frame_around(R, ax, bx);
    for (int k = 0; k < LOBE_DIRS && spc.r + spc.g + spc.b > 0.0; k++) {
        float s1 = (float(4 * (k & 3) + (q & 3)) + hash3(uvec3(pc, 64 + 2 * k))) / 16.0;
        float s2 = (float(4 * (k >> 2) + (q >> 2)) + hash3(uvec3(pc, 65 + 2 * k))) / 8.0;
        float ca = pow(max(s1, 1e-12), 1.0 / (dif.a + 1.0)), sa = sqrt(max(1.0 - ca * ca, 0.0)), phi = 2.0 * PI_F * s2;
        vec3 w = ca * R + sa * (cos(phi) * ax + sin(phi) * bx);
        if (dot(w, n) > 0.0) {
            float mis = 0.0;
#if TYN_LIGHT_SUN && TYN_LIGHT_MAP
            mis = points > 0 ? float(points) / (vol * float(LOBE_DIRS) * max(lobe_density(ca, dif.a), 1e-30)) : 0.0;
#endif
            ray_arriving(P, w, mis, o1, u1);
            occ += o1;
            un += u1;
        }
    }
#if TYN_LIGHT_SUN && TYN_LIGHT_MAP
    if (points > 0) occ += lpts * (float(LOBE_DIRS) / float(points));
#endif
    vec2 on = octahedral(n); /* its normal */
    oLobeOcc = vec4(occ / float(LOBE_DIRS), on.x);
    oLobeUn = vec4(un / float(LOBE_DIRS), on.y);
}
#endif

#if TYN_LIGHT_OCCLUDED
layout(binding = 18) uniform sampler2D uLambertOcc; // the probes (TYN_LIGHT_DEFICIT)
layout(binding = 19) uniform sampler2D uLambertUn;
layout(binding = 20) uniform sampler2D uLobeOcc;
layout(binding = 21) uniform sampler2D uLobeUn;

/* the occluded ISS over the unoccluded at the pixel ip (its surface at distance d, normal
 * n, albedos rho_d and rho_s, lit: 1 where the light reaches it), per channel: the ratio
 * of the sums over the 4 x 4 probes around it (each holds other directions), each probe
 * weighted by how near its point is to the pixel's tangent plane, how alike their normals
 * are, and 0.02 where the light reaches one point of the two only; 1 where no probe serves */
vec3 deficit_ratio(ivec2 ip, float d, vec3 n, vec3 rho_d, vec3 rho_s, float lit)
{
    ivec2 full = ivec2(uSize), np = (full + uProbe - 1) / uProbe; /* this frame's probes (the textures may be larger) */
    vec2 u = vec2(ip - uProbe / 2) / float(uProbe);
    ivec2 base = ivec2(floor(u + 0.5)) - 2;
    vec3 P = uCamPos + d * view_ray(vec2(ip) + 0.5), occ = vec3(0.0), un = vec3(0.0);
    for (int j = 0; j < 5; j++)
        for (int i = 0; i < 5; i++) {
            vec2 k = vec2(base + ivec2(i, j));
            vec2 bw = clamp(min(k + 0.5, u + 2.0) - max(k - 0.5, u - 2.0), 0.0, 1.0);
            ivec2 pc = clamp(base + ivec2(i, j), ivec2(0), np - 1);
            vec4 v = texelFetch(uLambertOcc, pc, 0), lu = texelFetch(uLambertUn, pc, 0);
            vec4 lo = texelFetch(uLobeOcc, pc, 0), lw = texelFetch(uLobeUn, pc, 0);
            /* the probe's point (v.a its distance, 0 where it saw no surface) and normal */
            vec3 Pp = uCamPos + v.a * view_ray(vec2(min(pc * uProbe + uProbe / 2, full - 1)) + 0.5);
            float plane = abs(dot(n, Pp - P)) / (0.01 * d + 1e-6), cn = max(dot(n, from_octahedral(vec2(lo.a, lw.a))), 0.0);
            float wl = (abs(lu.a - lit) > 0.5 ? 0.1 : 1.0) * bw.x * bw.y;
            float c4 = cn * cn * cn * cn, wt = v.a > 0.0 ? wl * exp(-4.0 * plane * plane) * c4 * c4 * c4 * c4 : 0.0;
            occ += wt * (rho_d * v.rgb + rho_s * lo.rgb);
            un += wt * (rho_d * lu.rgb + rho_s * lw.rgb);
        }
    vec3 r;
    for (int c = 0; c < 3; c++) r[c] = un[c] > 0.0 ? clamp(occ[c] / un[c], 0.0, 1.0) : 1.0;
    return r;
}
#endif
