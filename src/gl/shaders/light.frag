// Per light, deferred: the lit stretches of every view ray from the sorted crossings in
// front of the surface (count 0 = lit, starting from the count at the eye, which the CPU
// gives: the faces behind the surface are rejected by the depth test), direct single scattering integrated over each lit stretch as a robust segment
// (model.glsl), and the surface terms: direct light masked by the count at the surface,
// indirect single scattering from the tables (unoccluded, as the model says).
#define MAX_CROSSINGS 128
layout(binding = 0, r32ui) uniform coherent uimage2D uHeads;
layout(std430, binding = 1) buffer Nodes { uint count; uint pad0, pad1, pad2; vec4 node[]; };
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
const bool kSortedOrder = TYN_LIGHT_SORTED != 0;   // --shadows sorted
const bool kTable = TYN_LIGHT_TABLE != 0;          // the stretches from this light's table
layout(binding = 11) uniform sampler2D uInscatter; // inscatter_table.comp's G(gamma, alpha)
out vec4 oColor;

float diff_of_products(float a, float b, float c, float d)
{
    float w = c * d;
    return fma(a, b, -w) + fma(-c, d, w);
}

/* the single scattering of one lit stretch [a, b] per channel (a grey medium: once);
 * out of order (--shadows sorted only) the stretch runs backwards and counts negative */
/* the pixel's row of the light's table and what every stretch of the pixel shares
 * (set once per pixel by table_row, read by stretch) */
float tRow, tD2, tSpan;
void table_row(float t, float h)
{
    float gam = atan(h, t);
    tD2 = t * t + h * h;
    tSpan = PI_F - gam;
    tRow = (sqrt(gam / PI_F) * (float(textureSize(uInscatter, 0).y) - 1.0) + 0.5) / float(textureSize(uInscatter, 0).y);
}

vec3 stretch(float t, float h, float a, float b)
{
    float lo = min(a, b), hi = max(a, b), sg = a <= b ? 1.0 : -1.0;
    vec3 v = vec3(0.0);
    if (kTable) { /* G at the two ends from the light's table (inscatter_table.comp) */
        if (!(hi > lo)) return v;
        float nx = float(textureSize(uInscatter, 0).x);
        float s0 = atan(lo * h, tD2 - lo * t) / tSpan;
        float s1 = isinf(hi) ? 1.0 : atan(hi * h, tD2 - hi * t) / tSpan;
        vec3 g0 = texture(uInscatter, vec2((s0 * (nx - 1.0) + 0.5) / nx, tRow)).rgb;
        vec3 g1 = texture(uInscatter, vec2((s1 * (nx - 1.0) + 0.5) / nx, tRow)).rgb;
        return sg * max(g1 - g0, vec3(0.0)) / max(h, H_FLOOR);
    }
    for (int c = 0; c < 3; c++) v[c] = c > 0 && uExt[c] == uExt[0] ? v[0] : dss_kernel(uExt[c], t, h, lo, hi);
    return sg * v;
}

void main()
{
    vec3 u = view_ray(gl_FragCoord.xy);
    ivec2 ip = ivec2(gl_FragCoord.xy);
    float d = texelFetch(uDist, ip, 0).r;

    /* the crossings, sorted by distance */
    float cd[MAX_CROSSINGS];
    float cs[MAX_CROSSINGS]; /* the sign; with --shadows sorted, sign x (1 + the global rank), the order */
    cd[0] = 0.0;
    cs[0] = 0.0;
    int n = 0;
    if (kShadows) {
        uint i = imageLoad(uHeads, ip).r;
        while (i != 0u && n < MAX_CROSSINGS) {
            vec4 e = node[i - 1u];
            float dist = e.x, sg = kSortedOrder ? e.y * (1.0 + e.w) : e.y;
            int j = n++;
            if (kSortedOrder)
                while (j > 0 && abs(cs[j - 1]) > abs(sg)) { cd[j] = cd[j - 1]; cs[j] = cs[j - 1]; j--; }
            else
                while (j > 0 && cd[j - 1] > dist) { cd[j] = cd[j - 1]; cs[j] = cs[j - 1]; j--; }
            cd[j] = dist;
            cs[j] = sg;
            i = floatBitsToUint(e.z);
        }
    }
    int c0 = kShadows ? uEyeCount : 0; /* volumes containing the eye: the faces behind the
                                       * surface, which would give it, are not in the list */
    /* a lit surface lies on the near cap of its own volume: crossings within 1e-4 of d
     * belong to the surface itself, not to what is in front of it */
    float dlim = d * (1.0 - 1e-4);

    vec3 a = uLightPos - uCamPos;
    float t = dot(a, u);
    float h = length(vec3(diff_of_products(a.y, u.z, a.z, u.y), diff_of_products(a.z, u.x, a.x, u.z),
                          diff_of_products(a.x, u.y, a.y, u.x)));
    if (kTable && kMedium) table_row(t, h);
    vec3 L = vec3(0.0);
    int cnt = c0;
    if (kMedium) {
        float start = cnt == 0 ? 0.0 : -1.0;
        for (int k = 0; kVolumetric && k < n; k++) {
            if (!(cd[k] < dlim)) { if (kSortedOrder) continue; else break; }
            int before = cnt;
            cnt += int(sign(cs[k]));
            if (before == 0 && cnt != 0) {
                /* out of order (sorted mode only), the stretch runs backwards and counts negative */
                L += uScat * uLightI * (1.0 / (4.0 * PI_F)) * stretch(t, h, start, cd[k]);
            } else if (before != 0 && cnt == 0) {
                start = cd[k];
            }
        }
        if (!kVolumetric) { cnt = 0; start = 0.0; }
        if (cnt == 0)
            L += uScat * uLightI * (1.0 / (4.0 * PI_F)) * stretch(t, h, start, d);
    }
    /* the count at the visible surface, for its direct light */
    int at_d = c0;
    for (int k = 0; k < n; k++) {
        if (!(cd[k] < dlim)) { if (kSortedOrder) continue; else break; }
        at_d += int(sign(cs[k]));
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
        vec3 R = u - 2.0 * dot(u, nrm) * nrm;
        float ndl = dot(nrm, ld), rdl = dot(R, ld);
        vec3 ext = kMedium ? uExt : vec3(0.0), S = vec3(0.0);
        if (ndl > 0.0 && (at_d == 0 || !kShadows)) {
            float spec = rdl > 0.0 ? (dif.a + 1.0) / (2.0 * PI_F) * pow(rdl, dif.a) : 0.0;
            S += uLightI / (l * l) * exp(-ext * l) * (dif.rgb / PI_F * ndl + spc * spec);
        }
        if (kMedium && kIss) {
            float phi = acos(clamp(ndl, -1.0, 1.0)), phir = acos(clamp(rdl, -1.0, 1.0));
            vec3 glam = vec3(0.0), gp = vec3(0.0);
            for (int c = 0; c < 3; c++) {
                /* a grey medium: the tables once, not per channel */
                if (c > 0 && ext[c] == ext[0]) { glam[c] = glam[0]; gp[c] = gp[0]; continue; }
                float mu = ext[c] * l;
                if (dif.r + dif.g + dif.b > 0.0) glam[c] = surface_lambert(mu, phi);
                if (spc.r + spc.g + spc.b > 0.0) gp[c] = surface_phong(int(spc4.a + 0.5), mu, phir);
            }
            S += uScat * uLightI / (4.0 * PI_F * l) * (dif.rgb / PI_F * glam + spc * gp);
        }
        L += exp(-ext * d) * S;
    }
    oColor = vec4(L, 1.0);
}
