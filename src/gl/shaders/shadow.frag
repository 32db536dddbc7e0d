// Every crossing of a view ray with a shadow-volume face goes into a per-pixel list:
// its distance from the eye and +1 entering (front face) or -1 leaving (back face).
// Depth clamp is on, so faces between the eye and the near plane are not lost. The depth
// test against the visible surfaces runs before this shader (early_fragment_tests):
// without it a shader with side effects runs, and appends, for every fragment, the ones
// behind the surface included.
layout(early_fragment_tests) in;
in vec4 vWorld;
uniform uint uCapacity;
layout(binding = 0, r32ui) uniform coherent uimage2D uHeads;
layout(std430, binding = 1) buffer Nodes { uint count; uint pad0, pad1, pad2; vec4 node[]; };
// --shadows sorted: the face's place in the paper's global back-to-front order (from the
// CPU), which the light pass then uses instead of the per-pixel distance
layout(std430, binding = 2) readonly buffer Ranks { float rank[]; };
uniform bool uSorted;

void main()
{
    vec3 p = vWorld.xyz / vWorld.w;
    float dist = length(p - uCamPos);
    uint i = atomicAdd(count, 1u);
    if (i < uCapacity) {
        uint next = imageAtomicExchange(uHeads, ivec2(gl_FragCoord.xy), i + 1u);
        node[i] = vec4(dist, gl_FrontFacing ? 1.0 : -1.0, uintBitsToFloat(next), uSorted ? rank[gl_PrimitiveID] : dist);
    }
}
