// Baseline raymarch-half, pass 2 of 3: a depth-aware 3 x 3 blur of the low-resolution
// in-scattering (binomial weights, times how close each neighbour's distance is to the
// block's own: baseline.glsl's depth_weight), which smooths the dither of the steps without bleeding across edges.
layout(binding = 8) uniform sampler2D uLowScatter;
layout(binding = 9) uniform sampler2D uLowDist;
out vec4 oColor;

void main()
{
    ivec2 q = ivec2(gl_FragCoord.xy), size = textureSize(uLowScatter, 0);
    float d = texelFetch(uLowDist, q, 0).r;
    vec3 sum = vec3(0.0);
    float wsum = 0.0;
    for (int y = -1; y <= 1; y++)
        for (int x = -1; x <= 1; x++) {
            ivec2 n = clamp(q + ivec2(x, y), ivec2(0), size - 1);
            float w = float((2 - abs(x)) * (2 - abs(y))) * depth_weight(d, texelFetch(uLowDist, n, 0).r);
            sum += w * texelFetch(uLowScatter, n, 0).rgb;
            wsum += w;
        }
    oColor = vec4(sum / wsum, 1.0);
}
