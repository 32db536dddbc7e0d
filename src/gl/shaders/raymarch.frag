// Baseline: shadow-mapped ray marching (docs/bench.md). Per pixel, uSteps equal steps
// over the view ray's part inside the fog box and before the surface, one jitter per
// pixel (interleaved gradient noise, shifted per frame); each step's in-scattering at
// its jittered point times the step's exact transmittance integral. All lights at once.
uniform bool uSurfaceTerms;
uniform int uSteps;
uniform float uFrame;
out vec4 oColor;

float ign(vec2 p) { return fract(52.9829189 * fract(dot(p, vec2(0.06711056, 0.00583715)))); }

void main()
{
    vec3 u = view_ray(gl_FragCoord.xy);
    ivec2 ip = ivec2(gl_FragCoord.xy);
    float d = texelFetch(uDist, ip, 0).r;
    vec3 ext = uMedium ? uExt : vec3(0.0), L = vec3(0.0);
    if (uMedium && uSteps > 0) {
        vec2 span = box_span(uCamPos, u);
        float t0 = span.x, t1 = min(span.y, d);
        if (t1 > t0) {
            float dt = (t1 - t0) / float(uSteps), j = ign(gl_FragCoord.xy + 5.588238 * uFrame);
            vec3 w = step_weight(ext, dt);
            for (int i = 0; i < uSteps; i++) {
                float ts = t0 + float(i) * dt;
                /* attenuated from the eye, or in a medium that ends from where the ray enters it */
                L += exp(-ext * (uBounded ? ts - t0 : ts)) * w * inscatter(uCamPos + (ts + j * dt) * u, u, ext);
            }
            L *= uScat;
        }
    }
    if (!isinf(d) && uSurfaceTerms) {
        vec3 nrm = texelFetch(uNormal, ip, 0).xyz;
        L += exp(-ext * medium_length(uCamPos, u, d)) * surface_direct(uCamPos + d * u, nrm, u, texelFetch(uDiffuseT, ip, 0),
                                            texelFetch(uSpecularT, ip, 0).rgb, ext);
    }
    oColor = vec4(L, 1.0);
}
