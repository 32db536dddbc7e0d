// The light pass's generic part, after light_common.glsl (the pass's inputs, the table
// and kernel helpers, the light types' hooks) and the per-type files light_spot.glsl,
// light_sun.glsl and light_point.glsl: one lit stretch whatever the type (stretch), and
// main, which walks the pixel's crossings and adds the surface terms, calling the type's
// hooks (light_ray, light_stretch, light_towards, light_iss) without knowing the type.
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
/* pr.g0: G where the ray enters the medium (0 at the eye without bounds); pr.scale: 1 / h
 * times the attenuation to there */
void cumulative_setup(inout PixelRay pr, float t, float h)
{
    pr.g0 = vec3(0.0); /* the table's first column, alpha = 0 at the eye, is 0 */
    pr.scale = vec3(1.0 / max(h, H_FLOOR));
#if TYN_LIGHT_BOUNDED || TYN_LIGHT_REACH
    pr.g0 = table_g(pr, alpha_at(pr, pr.c0, t, h));
#endif
#if TYN_LIGHT_BOUNDED
    pr.scale *= exp(uExt * pr.b0);
#endif
}
vec3 cumulative(PixelRay pr, float t, float h, float x)
{
    float hi = x;
#if TYN_LIGHT_BOUNDED || TYN_LIGHT_REACH
    hi = clamp(x, pr.c0, pr.c1);
#endif
    return (table_g(pr, alpha_at(pr, hi, t, h)) - pr.g0) * pr.scale;
}
#endif

/* the single scattering of one lit stretch [a, b] per channel (a grey medium: once),
 * its part in the medium's box, by the light's type (light_stretch); out of order
 * (--shadows sorted only) the stretch runs backwards and counts negative */
vec3 stretch(PixelRay pr, vec3 u, float t, float h, float a, float b)
{
    float lo = min(a, b), hi = max(a, b), sg = a <= b ? 1.0 : -1.0;
#if TYN_LIGHT_BOUNDED || TYN_LIGHT_REACH
    lo = max(lo, pr.c0);
    hi = min(hi, pr.c1);
#endif
    if (!(hi > lo)) return vec3(0.0);
    return sg * light_stretch(pr, u, t, h, lo, hi);
}

/* the ray o + x u (the pixel's from the eye, or a backward ray from a surface) against the
 * light: t, the distance along it to the point nearest the light, h, the light's distance
 * from it, and what its stretches share */
PixelRay ray_setup(vec3 o, vec3 u, out float t, out float h)
{
    vec3 a = uLightPos - o;
    t = dot(a, u);
    vec3 w = vec3(diff_of_products(a.y, u.z, a.z, u.y), diff_of_products(a.z, u.x, a.x, u.z),
                  diff_of_products(a.x, u.y, a.y, u.x)); /* a x u */
    h = length(w);
    PixelRay pr = pixel_ray(o);
    if (kMedium) table_row(pr, t, h);
    light_ray(pr, u, w, t, h);
#if TYN_LIGHT_BOUNDED
    vec2 span = medium_span(o, u);
    pr.b0 = span.x;
    pr.b1 = span.y > span.x ? span.y : span.x;
    pr.c0 = pr.b0;
    pr.c1 = pr.b1;
#endif
#if TYN_LIGHT_REACH
    /* the ray's part inside the reach's sphere (empty where it passes outside) */
    float half_chord = sqrt(max(uReach * uReach - h * h, 0.0));
    pr.c0 = max(pr.c0, t - half_chord);
    pr.c1 = h < uReach ? min(pr.c1, t + half_chord) : 0.0;
    pr.c1 = max(pr.c1, pr.c0);
#endif
#if TYN_LIGHT_CUMULATIVE
    if (kMedium) cumulative_setup(pr, t, h);
#endif
    return pr;
}

#if TYN_LIGHT_MAP || TYN_LIGHT_MESH
/* --shadows map: the lit stretch from the eye to x, F(x) (the cumulative form where the
 * variant has one) */
vec3 from_eye(PixelRay pr, vec3 u, float t, float h, float x)
{
#if TYN_LIGHT_CUMULATIVE
    return cumulative(pr, t, h, x);
#else
    return stretch(pr, u, t, h, 0.0, x);
#endif
}
#endif

#if TYN_LIGHT_MESH
/* --shadows map (docs/shadow-map-volumes.md): one fragment of a wall of the light's lit
 * region (lit_mesh.vert), in front of the visible surface (the depth test runs first), vH
 * its point (homogeneous: w = 0 at infinity). Along the view ray the walls in front of the
 * surface bound its lit stretches: an entry (a front face) adds -F and 1 to the pixel's
 * count, an exit +F and -1, F the single scattering from the eye to the wall, in any
 * order; the light pass then adds F(surface) where the count, the eye's included, says
 * the ray ends lit. */
layout(early_fragment_tests) in;
in vec4 vH;
void main()
{
    vec3 u = view_ray(gl_FragCoord.xy);
    ivec2 ip = ivec2(gl_FragCoord.xy);
    float d = texelFetch(uDist, ip, 0).r;
    float t, h;
    PixelRay pr = ray_setup(uCamPos, u, t, h);
    float x = vH.w > 0.0 ? max(dot(vH.xyz - uCamPos * vH.w, u) / vH.w, 0.0) : 1.0 / 0.0;
#if TYN_LIGHT_SUN
    if (x < pr.b0) discard; /* before the box: the count starts at its entry */
#endif
    x = min(x, d);
    vec3 F = from_eye(pr, u, t, h, x);
    imageAtomicAdd(uCount, ip, gl_FrontFacing ? 1u : 0xffffffffu);
    oColor = vec4((gl_FrontFacing ? -1.0 : 1.0) * uScat * uLightI * (1.0 / (4.0 * PI_F)) * F, 0.0);
}
#elif !TYN_LIGHT_DEFICIT /* the deficit's main: light_occluded.glsl */
/* crossing q of the pixel's list (its first TYN_SLOTS in its slots, base the first's
 * index, then its overflow nodes from i): its key (the distance, or with --shadows sorted
 * its plane's rank), distance and sign (+1 entering a volume); false where the overflow
 * nodes dropped it (more than they held) */
bool crossing_at(uint q, uint base, inout uint i, out float key, out float dist, out float sg)
{
    uint bits;
    key = 0.0;
    if (q < uint(TYN_SLOTS)) {
        bits = slot[base + q];
#if TYN_LIGHT_SORTED
        key = slot_rank[base + q];
#endif
    } else {
        if (i == 0u) { dist = 0.0; sg = 0.0; return false; }
        uvec4 e = node[i - 1u];
        bits = e.x;
        key = uintBitsToFloat(e.z);
        i = e.y;
    }
    dist = uintBitsToFloat(bits & 0x7fffffffu);
    sg = (bits & 0x80000000u) != 0u ? -1.0 : 1.0;
    if (!kSortedOrder) key = dist;
    return true;
}

/* the stencil test (classic's shadows, a downsampled medium's refined pixels) before the
 * shader, which writes many_cmd: a shader with side effects otherwise runs, and pays, for
 * every fragment the test then rejects */
layout(early_fragment_tests) in;
void main()
{
    vec3 u = view_ray(gl_FragCoord.xy);
    ivec2 ip = ivec2(gl_FragCoord.xy);
    float d = texelFetch(uDist, ip, 0).r;
    float t, h;
    PixelRay pr = ray_setup(uCamPos, u, t, h);

    int c0 = kShadows ? uEyeCount : 0; /* volumes containing the eye: the faces behind the
                                       * surface, which would give it, are not in the list */
    /* a lit surface lies on its volume's sides where they leave it: crossings within 2e-5
     * of d belong to the surface itself, not to what is in front of it. (1e-4 moved the
     * shadows' edges on surfaces by a tenth of a pixel where a volume's face meets them at
     * a grazing angle, window 1280x720: 1.1e-3 relative L1, 2e-5: 1.1e-4; 1e-5 let three
     * pixels by paper-2's 1080p silhouettes shadow themselves) */
    float dlim = d * (1.0 - 2e-5);

    vec3 L = vec3(0.0);
#if TYN_LIGHT_CUMULATIVE
    vec3 Lc = vec3(0.0); /* the lit stretches as sums of cumulative(): the ends minus the starts */
#endif
    int cnt = c0, at_d = c0; /* the count along the ray; at the visible surface */
    float start = cnt == 0 ? 0.0 : -1.0;

    /* the crossings in order: by distance, or with --shadows sorted by the global rank
     * (key) */
    uint n = kShadows ? imageLoad(uCount, ip).r : 0u;
#if TYN_LIGHT_REACH
    /* the volumes around the ray's entry into the reach: the eye's and those it crossed before */
    cnt += int(n) >> 16;
    at_d = cnt;
    start = cnt == 0 ? 0.0 : -1.0;
    n &= 0xffffu;
#endif
    uint base = (uint(ip.y) * uint(uSize.x) + uint(ip.x)) * uint(TYN_SLOTS);
    uint head = n > uint(TYN_SLOTS) ? imageLoad(uOverflow, ip).r : 0u;
    /* At most MAX_SORTED crossings: sorted by insertion, in one pass. More: left to the
     * TYN_LIGHT_MANY pass, which takes them in passes of MAX_SORTED, each a scan of the
     * whole list for the MAX_SORTED first after the last pass's last (ordered by key, then
     * by place in the list, so that ties are taken one by one and none is lost) into a
     * max-heap, then a heap sort: at most about n (6 + n / MAX_SORTED) steps. llvmpipe
     * stops every loop of an invocation once its loops together have run 65535 iterations,
     * silently: a selection of each next crossing by a scan of all n (n^2 steps) would be
     * wrong past about 256 */
    bool many = n > uint(MAX_SORTED);
#if TYN_LIGHT_SHADOWS
#if TYN_LIGHT_MANY
    if (!many) discard; /* the light's own pass drew it */
    many = true;
#else
    if (many) { /* for the TYN_LIGHT_MANY pass */
        many_cmd[1] = 1u;
        discard;
    }
    many = false;
#endif
#endif
    float ck[MAX_SORTED], cd[MAX_SORTED], cs[MAX_SORTED];
    uint cq[MAX_SORTED];
    int m = 0;
    if (!many) {
        uint i = head;
        for (uint q = 0u; q < n; q++) {
            float key, dd, s1;
            if (!crossing_at(q, base, i, key, dd, s1)) break;
            int j = m++;
            while (j > 0 && ck[j - 1] > key) { ck[j] = ck[j - 1]; cd[j] = cd[j - 1]; cs[j] = cs[j - 1]; j--; }
            ck[j] = key; cd[j] = dd; cs[j] = s1;
        }
    }
    /* the heap's order: entry a after entry b, or after the crossing (K, Q) */
#define AFTER(a, b) (ck[a] > ck[b] || (ck[a] == ck[b] && cq[a] > cq[b]))
#define AFTER_KQ(a, K, Q) (ck[a] > (K) || (ck[a] == (K) && cq[a] > (Q)))
    /* (K, D, S, Q) into the heap of its first N entries from the top, its largest child up
     * while that one is after it */
#define HEAP_DOWN(N, K, D, S, Q) \
    { \
        int j = 0; \
        for (;;) { \
            int c = 2 * j + 1; \
            if (c >= (N)) break; \
            if (c + 1 < (N) && AFTER(c + 1, c)) c++; \
            if (!AFTER_KQ(c, K, Q)) break; \
            ck[j] = ck[c]; cd[j] = cd[c]; cs[j] = cs[c]; cq[j] = cq[c]; \
            j = c; \
        } \
        ck[j] = (K); cd[j] = (D); cs[j] = (S); cq[j] = (Q); \
    }
    float last_key = -1.0; /* keys are >= 0 */
    uint last_q = 0u;
    bool walking = true;
    for (;;) {
        if (many) { /* the next pass */
            m = 0;
            uint i = head;
            for (uint q = 0u; q < n; q++) {
                float key, dd, s1;
                if (!crossing_at(q, base, i, key, dd, s1)) break;
                if (key < last_key || (key == last_key && q <= last_q)) continue; /* an earlier pass's */
                if (m < MAX_SORTED) { /* room: sifted up from the end */
                    int j = m++;
                    while (j > 0 && !AFTER_KQ((j - 1) / 2, key, q)) {
                        int p = (j - 1) / 2;
                        ck[j] = ck[p]; cd[j] = cd[p]; cs[j] = cs[p]; cq[j] = cq[p];
                        j = p;
                    }
                    ck[j] = key; cd[j] = dd; cs[j] = s1; cq[j] = q;
                } else if (AFTER_KQ(0, key, q)) { /* full: in place of the largest, if before it */
                    HEAP_DOWN(MAX_SORTED, key, dd, s1, q)
                }
            }
            for (int e = m - 1; e > 0; e--) { /* sorted ascending: the largest to the end, one at a time */
                float tk = ck[e], td = cd[e], ts = cs[e];
                uint tq = cq[e];
                ck[e] = ck[0]; cd[e] = cd[0]; cs[e] = cs[0]; cq[e] = cq[0];
                HEAP_DOWN(e, tk, td, ts, tq)
            }
        }
        for (int k = 0; k < m; k++) {
            float dist = cd[k], sg = cs[k];
            if (!(dist < dlim)) { if (kSortedOrder) continue; walking = false; break; }
            at_d += int(sg);
            if (!kMedium || !kVolumetric) continue;
            int before = cnt;
            cnt += int(sg);
#if TYN_LIGHT_CUMULATIVE
            /* a lit stretch ends (+) or starts (-) here; one evaluation per crossing, not two */
            float sgn = before == 0 && cnt != 0 ? 1.0 : before != 0 && cnt == 0 ? -1.0 : 0.0;
            if (sgn != 0.0) Lc += sgn * cumulative(pr, t, h, dist);
#else
            if (before == 0 && cnt != 0) {
                /* out of order (sorted mode only), the stretch runs backwards and counts negative */
                L += uScat * uLightI * (1.0 / (4.0 * PI_F)) * stretch(pr, u, t, h, start, dist);
            } else if (before != 0 && cnt == 0) {
                start = dist;
            }
#endif
        }
        if (!many || m < MAX_SORTED || !walking) break;
        last_key = ck[m - 1];
        last_q = cq[m - 1];
    }
#if TYN_LIGHT_MAP && TYN_LIGHT_VOLUMETRIC && TYN_LIGHT_MEDIUM
    /* --shadows map: the walls in front of the surface added their +-F; the ray's last lit
     * stretch ends at the surface where the count (the eye's, the walls' entries less their
     * exits) says it is lit */
#if TYN_LIGHT_SUN
    /* a sun's walls count from the ray's entry into the box: whether it is lit there */
    int c_start = sun_map_visibility(uCamPos + max(pr.b0, 0.0) * u, vec3(0.0)) > 0.5 ? 1 : 0;
#else
    int c_start = wall_info.x; /* the eye's */
#endif
    if (c_start + int(imageLoad(uCount, ip).r) > 0) {
        L += uScat * uLightI * (1.0 / (4.0 * PI_F)) * from_eye(pr, u, t, h, d);
    }
#endif
    if (kMedium && !(kMap && kVolumetric) && !kAlone) { /* --shadows map: the walls and the count above */
        if (!kVolumetric) { cnt = 0; start = 0.0; }
#if TYN_LIGHT_CUMULATIVE
        if (cnt == 0) Lc += cumulative(pr, t, h, d);
        L += uScat * uLightI * (1.0 / (4.0 * PI_F)) * max(Lc, vec3(0.0));
#else
        if (cnt == 0)
            L += uScat * uLightI * (1.0 / (4.0 * PI_F)) * stretch(pr, u, t, h, start, d);
#endif
    }
    if (!isinf(d) && kSurfaceTerms) {
        vec3 P = uCamPos + d * u;
        vec3 nrm = texelFetch(uNormal, ip, 0).xyz;
        vec4 dif = texelFetch(uDiffuseT, ip, 0);
        vec4 spc4 = texelFetch(uSpecularT, ip, 0);
        vec3 spc = spc4.rgb;
        vec3 ld;
        float l, inv_l2, fall;
        light_towards(P, ld, l, inv_l2, fall);
        vec3 R = u - 2.0 * dot(u, nrm) * nrm;
        float ndl = dot(nrm, ld), rdl = dot(R, ld);
        vec3 ext = kMedium ? uExt : vec3(0.0), S = vec3(0.0);
        float lpath = kMedium ? l : 0.0, dpath = d; /* the light's and the eye's paths in the medium (the
                                                     * sun's is infinite in clear air: 0 then) */
#if TYN_LIGHT_BOUNDED
        lpath = medium_length(P, ld, l);
        dpath = medium_length(uCamPos, u, d);
#endif
#if TYN_LIGHT_MAP && TYN_LIGHT_SURFACE && TYN_LIGHT_SUN
        fall *= ndl > 0.0 ? sun_map_visibility(P, nrm) : 0.0;
#elif TYN_LIGHT_MAP && TYN_LIGHT_SURFACE
        fall *= ndl > 0.0 ? cube_visibility(uMapShadow, float(uMapLayer), uLightPos, P, nrm, uShadowFar, uShadowTexel) : 0.0;
#endif
        bool lit = ndl > 0.0 && (at_d == 0 || !kShadows); /* the light reaches the surface */
        if (lit) {
            float spec = rdl > 0.0 ? (dif.a + 1.0) / (2.0 * PI_F) * pow(rdl, dif.a) : 0.0;
            S += max(uDirect, 0.0) * fall * uLightI * inv_l2 * exp(-ext * lpath) * (dif.rgb / PI_F * ndl + spc * spec);
        }
#if TYN_LIGHT_ISS
#if TYN_LIGHT_OCCLUDED
        /* scaled by what the walls and the shadows leave of it (light_occluded.glsl) */
        if (kMedium && kIss)
            S += deficit_ratio(ip, d, nrm, dif.rgb, spc, lit && fall > 0.0 && uDirect >= 0.0 ? 1.0 : 0.0) *
                 light_iss(P, nrm, R, ld, l, ndl, rdl, dif, spc4, ext, lpath);
#else
        if (kMedium && kIss) S += light_iss(P, nrm, R, ld, l, ndl, rdl, dif, spc4, ext, lpath);
#endif
#endif
#if TYN_LIGHT_REACH
        if (l > uReach) S = vec3(0.0); /* beyond the reach: the light adds nothing here */
#endif
        L += kAlone ? S : exp(-ext * dpath) * S; /* alone: the composite attenuates it */
    }
    oColor = vec4(L, 1.0);
}
#endif
