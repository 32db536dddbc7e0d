// Baseline, froxels (Wronski 2014, Hillaire 2015), pass 1: each froxel's centre gets
// sigma_s times the in-scattered radiance of every light, with its shadow map (in a medium
// that ends, a slice partly inside its box at the middle of that part).
layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;
layout(binding = 1, rgba32f) uniform writeonly image3D uInject;
uniform ivec3 uGrid;

void main()
{
    ivec3 id = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(id, uGrid))) return;
    vec3 dir = froxel_dir(vec2(id.xy) + 0.5, vec2(uGrid.xy));
    vec3 x = uCamPos + slice_depth((float(id.z) + 0.5) / float(uGrid.z)) * dir;
    bool any = in_box(x);
    if (uBounded) { /* a medium that ends: the middle of the slice's part in its box */
        float dl = length(dir);
        vec2 span = medium_span(uCamPos, dir / dl);
        float a = max(slice_depth(float(id.z) / float(uGrid.z)) * dl, span.x);
        float b = min(slice_depth(float(id.z + 1) / float(uGrid.z)) * dl, span.y);
        any = b > a;
        if (any && !in_box(x)) x = uCamPos + (0.5 * (a + b) / dl) * dir; /* partly inside */
    }
    vec3 s = any ? uScat * inscatter(x, normalize(dir), uExt) : vec3(0.0);
    imageStore(uInject, id, vec4(s, 0.0));
}
