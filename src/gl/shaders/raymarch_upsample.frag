// Baseline raymarch-half, pass 3 of 3, at every pixel: the blurred low-resolution
// in-scattering brought up by a bilateral upsampling (the 4 nearest blocks, bilinear
// weights times how close each block's distance is to the pixel's; the nearest-distance
// block where none is close), over the surfaces' shadow-mapped direct light attenuated
// exactly at the pixel's own distance.
layout(binding = 8) uniform sampler2D uLowScatter;
layout(binding = 9) uniform sampler2D uLowDist;
uniform bool uSurfaceTerms;
uniform int uDownsample;
out vec4 oColor;

void main()
{
    vec3 u = view_ray(gl_FragCoord.xy);
    ivec2 ip = ivec2(gl_FragCoord.xy), size = textureSize(uLowScatter, 0);
    float d = texelFetch(uDist, ip, 0).r;
    /* the block grid's coordinates of this pixel (block centres at the middle pixels) */
    vec2 g = (gl_FragCoord.xy - 0.5 - float(uDownsample / 2)) / float(uDownsample);
    ivec2 b0 = ivec2(floor(g));
    vec2 f = g - vec2(b0);
    vec3 sum = vec3(0.0), nearest = vec3(0.0);
    float wsum = 0.0, best = 1e30;
    for (int k = 0; k < 4; k++) {
        ivec2 o = ivec2(k & 1, k >> 1), q = clamp(b0 + o, ivec2(0), size - 1);
        float dq = texelFetch(uLowDist, q, 0).r;
        vec3 s = texelFetch(uLowScatter, q, 0).rgb;
        float bil = (o.x == 1 ? f.x : 1.0 - f.x) * (o.y == 1 ? f.y : 1.0 - f.y);
        float wd = depth_weight(d, dq);
        sum += bil * wd * s;
        wsum += bil * wd;
        float gap = isinf(d) && isinf(dq) ? 0.0 : isinf(d) || isinf(dq) ? 1e29 : abs(dq - d);
        if (gap < best) { best = gap; nearest = s; }
    }
    vec3 L = wsum > 1e-3 ? sum / wsum : nearest;
    if (!isinf(d) && uSurfaceTerms) {
        vec3 ext = uMedium ? uExt : vec3(0.0), nrm = texelFetch(uNormal, ip, 0).xyz;
        L += exp(-ext * medium_length(uCamPos, u, d)) * surface_direct(uCamPos + d * u, nrm, u, texelFetch(uDiffuseT, ip, 0),
                                            texelFetch(uSpecularT, ip, 0).rgb, ext);
    }
    oColor = vec4(L, 1.0);
}
