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

#ifndef TYN_SHADOW_REACH
#define TYN_SHADOW_REACH 0
#endif
#if TYN_SHADOW_REACH
// A light's reach (docs/light-reach.md): only the crossings inside its sphere matter, so
// a crossing beyond the ray's exit from it is dropped, one before its entry only adds its
// sign to the count of volumes at the entry (the count image's high 16 bits; the low 16
// count the pixel's listed crossings), and the list holds those inside
uniform vec3 uLightPos;
uniform float uReach;
#endif

void main()
{
    vec3 p = vWorld.xyz / vWorld.w;
    float dist = length(p - uCamPos);
    uint bits = floatBitsToUint(dist) | (gl_FrontFacing ? 0u : 0x80000000u);
    ivec2 ip = ivec2(gl_FragCoord.xy);
#if TYN_SHADOW_REACH
    vec3 u = (p - uCamPos) / dist, a = uLightPos - uCamPos;
    float t = dot(a, u), h2 = max(dot(a, a) - t * t, 0.0), r2 = uReach * uReach;
    if (h2 >= r2) return; /* the ray misses the sphere: nothing of this light matters on it */
    float half_chord = sqrt(r2 - h2);
    if (dist > t + half_chord) return;
    if (dist < t - half_chord) {
        imageAtomicAdd(uCount, ip, gl_FrontFacing ? 0x00010000u : 0xffff0000u);
        return;
    }
    uint k = imageAtomicAdd(uCount, ip, 1u) & 0xffffu;
#else
    uint k = imageAtomicAdd(uCount, ip, 1u);
#endif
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
