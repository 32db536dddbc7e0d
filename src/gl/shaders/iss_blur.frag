// The occluded ISS's probes (light_occluded.glsl) filtered at their own resolution before
// the light pass gathers them (iss_occluded.c): each probe's four sums the weighted sum of
// its 3 x 3 neighbours', weighted as the gather weighs them (the neighbour's point's
// distance to the probe's tangent plane, the normals' agreement), so that the gather's
// 4 x 4 probes hold 9 times the rays where the surface goes on, and no more across an
// edge. Sums, not means: the light pass takes their ratio.
layout(binding = 18) uniform sampler2D uLambertOcc;
layout(binding = 19) uniform sampler2D uLambertUn;
layout(binding = 20) uniform sampler2D uLobeOcc;
layout(binding = 21) uniform sampler2D uLobeUn;
uniform int uProbe;
layout(location = 0) out vec4 oLambertOcc;
layout(location = 1) out vec4 oLambertUn;
layout(location = 2) out vec4 oLobeOcc;
layout(location = 3) out vec4 oLobeUn;

vec3 probe_point(ivec2 pc, out vec3 n, out bool ok)
{
    ivec2 pp = min(pc * uProbe + uProbe / 2, ivec2(uSize) - 1);
    float d = texelFetch(uDist, pp, 0).r;
    n = texelFetch(uNormal, pp, 0).xyz;
    ok = !isinf(d);
    return uCamPos + (ok ? d : 0.0) * view_ray(vec2(pp) + 0.5);
}

void main()
{
    ivec2 pc = ivec2(gl_FragCoord.xy), np = textureSize(uLambertOcc, 0);
    vec3 n;
    bool ok;
    vec3 P = probe_point(pc, n, ok);
    oLambertOcc = oLambertUn = oLobeOcc = oLobeUn = vec4(0.0);
    if (!ok) return;
    float d = length(P - uCamPos);
    for (int j = -1; j <= 1; j++)
        for (int i = -1; i <= 1; i++) {
            ivec2 q = pc + ivec2(i, j);
            if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, np))) continue;
            vec3 nq;
            bool okq;
            vec3 Q = probe_point(q, nq, okq);
            vec4 lo = texelFetch(uLambertOcc, q, 0);
            if (!okq || !(lo.a > 0.0)) continue;
            float plane = abs(dot(n, Q - P)) / (0.01 * d + 1e-6), cn = max(dot(n, nq), 0.0);
            float wt = exp(-plane * plane) * cn * cn * cn * cn;
            oLambertOcc += wt * vec4(lo.rgb, 0.0);
            oLambertUn += wt * texelFetch(uLambertUn, q, 0);
            oLobeOcc += wt * texelFetch(uLobeOcc, q, 0);
            oLobeUn += wt * texelFetch(uLobeUn, q, 0);
        }
    oLambertOcc.a = 1.0;
}
