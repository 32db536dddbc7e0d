// Baseline, froxels, pass 3: at each pixel, the grid's accumulated scattering and
// transmittance at the surface's view depth (trilinear; in front of the first slice's
// far end, interpolated from nothing), over the surfaces' shadow-mapped direct light.
layout(binding = 8) uniform sampler3D uFxL;
layout(binding = 9) uniform sampler3D uFxT;
uniform ivec3 uGrid;
uniform bool uSurfaceTerms;
out vec4 oColor;

void main()
{
    vec3 u = view_ray(gl_FragCoord.xy);
    ivec2 ip = ivec2(gl_FragCoord.xy);
    float d = texelFetch(uDist, ip, 0).r;
    float z = isinf(d) ? uZFar : d * dot(u, uCamF);
    float w = min(log(1.0 + max(z, 0.0) / uZ0) / log(1.0 + uZFar / uZ0), 1.0) * float(uGrid.z);
    vec3 tc = vec3(gl_FragCoord.xy / uSize, (max(w, 1.0) - 0.5) / float(uGrid.z));
    vec3 L = texture(uFxL, tc).rgb, T = texture(uFxT, tc).rgb;
    if (w < 1.0) { L *= w; T = mix(vec3(1.0), T, w); }
    if (!isinf(d) && uSurfaceTerms) {
        vec3 nrm = texelFetch(uNormal, ip, 0).xyz;
        L += T * surface_direct(uCamPos + d * u, nrm, u, texelFetch(uDiffuseT, ip, 0), texelFetch(uSpecularT, ip, 0).rgb,
                                uExt);
    }
    oColor = vec4(L, 1.0);
}
