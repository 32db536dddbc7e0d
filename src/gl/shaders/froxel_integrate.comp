// Baseline, froxels, pass 2: front to back along each column, every slice's scattering
// integrated against its own transmittance, S (1 - e^{-k len}) / k, added to what the
// slices before it scattered times their transmittance; stored at the slice's far end.
#ifndef TYN_FX_FORMAT
#define TYN_FX_FORMAT rgba32f
#endif
layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;
layout(binding = 1, TYN_FX_FORMAT) uniform readonly image3D uInject;
layout(binding = 2, TYN_FX_FORMAT) uniform writeonly image3D uFxL;
layout(binding = 3, TYN_FX_FORMAT) uniform writeonly image3D uFxT;
uniform ivec3 uGrid;

void main()
{
    ivec2 id = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(id, uGrid.xy))) return;
    vec3 dir = froxel_dir(vec2(id) + 0.5, vec2(uGrid.xy));
    float dl = length(dir);
    vec2 span = medium_span(uCamPos, dir / dl); /* a medium that ends: only its box's part */
    vec3 L = vec3(0.0), T = vec3(1.0);
    float z0 = 0.0;
    for (int k = 0; k < uGrid.z; k++) {
        float z1 = slice_depth(float(k + 1) / float(uGrid.z));
        float len = max(0.0, min(z1 * dl, span.y) - max(z0 * dl, span.x));
        L += T * imageLoad(uInject, ivec3(id, k)).rgb * step_weight(uExt, len);
        T *= exp(-uExt * len);
        imageStore(uFxL, ivec3(id, k), vec4(L, 0.0));
        imageStore(uFxT, ivec3(id, k), vec4(T, 0.0));
        z0 = z1;
    }
}
