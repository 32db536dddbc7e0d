// Baseline, froxels (Wronski 2014, Hillaire 2015), pass 1: each froxel's centre gets
// sigma_s times the in-scattered radiance of every light, with its shadow map (in a medium
// that ends, a slice partly inside its box at the middle of that part).
// With TYN_FROXEL_TEMPORAL (froxel_temporal, as engines ship it): the point is jittered
// inside its froxel each frame (uJitter, in cells), and the result blended with the
// last frame's at the froxel's centre, found through the last frame's camera and slices
// (a 10 % exponential history), where that lies inside the last frame's grid.
#ifndef TYN_FX_FORMAT
#define TYN_FX_FORMAT rgba32f
#endif
#ifndef TYN_FROXEL_TEMPORAL
#define TYN_FROXEL_TEMPORAL 0
#endif
layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;
layout(binding = 1, TYN_FX_FORMAT) uniform writeonly image3D uInject;
uniform ivec3 uGrid;
#if TYN_FROXEL_TEMPORAL
uniform vec3 uJitter;       // each in [-0.5, 0.5)
uniform mat4 uPrevViewProj;
uniform vec3 uPrevSlices;   // the last frame's z0 (< 0: no history), zfar; the new frame's weight
layout(binding = 12) uniform sampler3D uHistory;

// the last frame's injection at x, or the current value c where x was outside its grid
vec3 history(vec3 x, vec3 c)
{
    if (uPrevSlices.x < 0.0) return c;
    vec4 q = uPrevViewProj * vec4(x, 1.0);
    if (!(q.w > 0.0)) return c;
    vec3 tc = vec3(0.5 * q.xy / q.w + 0.5, log(1.0 + q.w / uPrevSlices.x) / log(1.0 + uPrevSlices.y / uPrevSlices.x));
    if (any(lessThan(tc, vec3(0.0))) || any(greaterThan(tc, vec3(1.0)))) return c;
    return texture(uHistory, tc).rgb;
}
#endif

void main()
{
    ivec3 id = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(id, uGrid))) return;
    vec3 cell = vec3(id) + 0.5;
#if TYN_FROXEL_TEMPORAL
    vec3 centre = uCamPos + slice_depth(cell.z / float(uGrid.z)) * froxel_dir(cell.xy, vec2(uGrid.xy));
    cell += uJitter;
#endif
    vec3 dir = froxel_dir(cell.xy, vec2(uGrid.xy));
    vec3 x = uCamPos + slice_depth(cell.z / float(uGrid.z)) * dir;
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
#if TYN_FROXEL_TEMPORAL
    s = mix(history(centre, s), s, uPrevSlices.z);
#endif
    imageStore(uInject, id, vec4(s, 0.0));
}
