// Every crossing of a view ray with a shadow-volume face in front of the visible surface
// goes into its pixel's crossings: its distance from the eye, with the sign bit set for
// a back face (leaving a volume). The first TYN_SLOTS of a pixel go into its own slots
// (no global counter, no pointers: one per-pixel atomic), the rest into an overflow
// list of nodes (rare: a pixel seen through many faces). Depth clamp is on, so faces
// between the eye and the near plane are not lost. The depth test against the visible
// surfaces runs before this shader (early_fragment_tests): without it a shader with side
// effects runs, and appends, for every fragment, the ones behind the surface included.
layout(early_fragment_tests) in;
in vec4 vWorld;
uniform uint uCapacity; // overflow nodes
layout(binding = 0, r32ui) uniform coherent uimage2D uCount;    // the pixel's crossings
layout(binding = 5, r32ui) uniform coherent uimage2D uOverflow; // its overflow list (node + 1)
layout(std430, binding = 1) buffer Nodes { uint used; uint pad0, pad1, pad2; uvec4 node[]; }; // dist, next, rank
layout(std430, binding = 3) buffer Slots { uint slot[]; };       // TYN_SLOTS per pixel
#if TYN_SHADOW_SORTED
// --shadows sorted: the face's place in the paper's global back-to-front order (from the
// CPU), which the light pass then uses instead of the per-pixel distance
layout(std430, binding = 2) readonly buffer Ranks { float rank[]; };
layout(std430, binding = 4) buffer SlotRanks { float slot_rank[]; };
#endif

void main()
{
    vec3 p = vWorld.xyz / vWorld.w;
    uint bits = floatBitsToUint(length(p - uCamPos)) | (gl_FrontFacing ? 0u : 0x80000000u);
    ivec2 ip = ivec2(gl_FragCoord.xy);
    uint k = imageAtomicAdd(uCount, ip, 1u);
    if (k < uint(TYN_SLOTS)) {
        uint at = (uint(ip.y) * uint(uSize.x) + uint(ip.x)) * uint(TYN_SLOTS) + k;
        slot[at] = bits;
#if TYN_SHADOW_SORTED
        slot_rank[at] = rank[gl_PrimitiveID];
#endif
        return;
    }
    uint i = atomicAdd(used, 1u);
    if (i < uCapacity) {
        uint next = imageAtomicExchange(uOverflow, ip, i + 1u);
#if TYN_SHADOW_SORTED
        node[i] = uvec4(bits, next, floatBitsToUint(rank[gl_PrimitiveID]), 0u);
#else
        node[i] = uvec4(bits, next, 0u, 0u);
#endif
    }
}
