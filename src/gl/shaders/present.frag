// The float target into the caller's framebuffer. uMode 0: linear radiance x exposure;
// 1: x exposure, then the sRGB curve (for an 8-bit, non-sRGB target); 2: composite the
// medium over the caller's own image with dual-source blending,
// dst = medium + dst * T per channel, T the transmittance of the pixel's ray inside the
// medium (the target holds only the medium's terms). With TYN_UPSAMPLE (its own
// program): that composite from a
// downsampled view's target (one texel per uDownsample.x^2 block of the viewport), at
// every pixel of the viewport: T from the caller's own depth there, the medium's terms
// upsampled by depth (bilinear where the four nearest texels' distances agree with the
// pixel's, else the texel of the nearest distance). With TYN_OWN as well, tyndall's own
// frame (medium_downsample, docs/downsampled-medium.md): the pixel's distance from the
// frame's distance texture (on unit 11) instead of a caller's depth; TYN_MARK: the pixels
// the upsampling cannot be trusted at (refine_here) kept (the stencil marks them), the
// others discarded; TYN_FOG: at those, the ambient fog exact and T, their in-scattering
// left to the light pass at every pixel.
layout(binding = 10) uniform sampler2D uColor;  // the distance: frame.glsl's uDist
uniform int uMode;
uniform float uExposure;
uniform vec2 uOrigin, uScale;
layout(location = 0, index = 0) out vec4 oColor;
layout(location = 0, index = 1) out vec4 oFactor;

float srgb(float c)
{
    c = clamp(c, 0.0, 1.0);
    return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

#ifdef TYN_UPSAMPLE
const float SAME_DEPTH = 0.05;  // texels within 5 % of a pixel's distance (in 1 / distance) agree

// 1 / distance, 0 at infinity: sky and far surfaces compare without infinities
float closeness(float d) { return isinf(d) ? 0.0 : 1.0 / max(d, 1e-30); }

#ifdef TYN_OWN
uniform float uRefine;  // > 0: refine_here's tolerance
#endif

void upsampled_composite()
{
    int n = uDownsample.x;
    ivec2 P = ivec2(gl_FragCoord.xy - uOrigin);  // the viewport's pixel
    // where it is in the low grid, whose texel i is the viewport's pixel n i + n / 2
    vec2 q = (vec2(P) - float(n / 2)) / float(n);
    vec3 ray = ndc_ray((q + 0.5) / uSize * 2.0 - 1.0);  // the pixel's own ray
    float len = length(ray);
#ifdef TYN_OWN
    float dist = texelFetch(uCallerDepth, ivec2(gl_FragCoord.xy), 0).r;  // the frame's own distance
#else
    bool sky, cut;
    float dist = caller_distance(texelFetch(uCallerDepth, ivec2(gl_FragCoord.xy), 0).r, len, sky, cut);
#endif
    vec3 T = exp(-uExt * min(medium_length(uCamPos, ray / len, dist), 3.0e38));
#ifdef TYN_FOG
    oColor = vec4(uAmbient * (1.0 - T), 0.0);
    oFactor = vec4(T, 1.0);
    return;
#endif
    float c0 = closeness(dist);
    ivec2 size = textureSize(uColor, 0), i0 = ivec2(floor(q));
    vec2 fr = q - floor(q);
    vec3 sum = vec3(0.0), nearest = vec3(0.0);
    float wsum = 0.0, best = 1.0 / 0.0;
    bool agree = true;
    // the texels the bilinear weights use: their agreement and their spread (refine_here)
    bool used_agree = true;
    float lo = 1.0 / 0.0, hi = 0.0, lsum = 0.0, used = 0.0;
    for (int k = 0; k < 4; k++) {
        ivec2 o = ivec2(k & 1, k >> 1), t = clamp(i0 + o, ivec2(0), size - 1);
        float ck = closeness(texelFetch(uDist, t, 0).r), diff = abs(ck - c0);
        vec3 c = texelFetch(uColor, t, 0).rgb;
        float w = (o.x == 1 ? fr.x : 1.0 - fr.x) * (o.y == 1 ? fr.y : 1.0 - fr.y);
        sum += w * c;
        wsum += w;
        bool same = diff <= SAME_DEPTH * max(ck, c0);
        agree = agree && same;
        if (w > 0.0) {
            float l = c.r + c.g + c.b;
            // a texel beyond the low grid's edge (the image's border) stands in for one it lacks
            used_agree = used_agree && same && t == i0 + o;
            lo = min(lo, l);
            hi = max(hi, l);
            lsum += l;
            used += 1.0;
        }
        if (diff < best) {
            best = diff;
            nearest = c;
        }
    }
#ifdef TYN_MARK
    // refine_here: not a block's middle pixel (exact), and the texels it would be made of
    // disagree with its depth (or lie beyond the grid's edge) or differ by more than
    // uRefine of their mean
    bool refine = used > 1.0 && (!used_agree || hi - lo > uRefine * (lsum / used));
    if (!refine) discard;
#endif
    oColor = vec4(agree ? sum / wsum : nearest, 0.0);
    oFactor = vec4(T, 1.0);
}
#endif

#ifdef TYN_UPSAMPLE
void main() { upsampled_composite(); }
#else
void main()
{
    ivec2 size = textureSize(uColor, 0);
    ivec2 ip = clamp(ivec2((gl_FragCoord.xy - uOrigin) * uScale), ivec2(0), size - 1);
    vec3 c = texelFetch(uColor, ip, 0).rgb;
    oFactor = vec4(0.0);
    if (uMode == 2) {
        float d = texelFetch(uDist, ip, 0).r;
        oColor = vec4(c, 0.0);
        // the transmittance of the pixel's ray inside the medium (its box), 0 to infinity: 1
        vec3 u = view_ray(vec2(ip) + 0.5);
        oFactor = vec4(exp(-uExt * min(medium_length(uCamPos, u, d), 3.0e38)), 1.0);
    } else if (uMode == 1) {
        c *= uExposure;
        oColor = vec4(srgb(c.r), srgb(c.g), srgb(c.b), 1.0);
    } else {
        oColor = vec4(c * uExposure, 1.0);
    }
}
#endif
