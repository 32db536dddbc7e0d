// A sun's lit volume (pass_shadow_map.c; docs/occluded-iss.md): per texel of its
// orthographic map over the fog box, the length of the texel's sun ray that is inside the
// box and before the first caster the map saw; 0 beyond the map's texels (the target's
// side is the power of two at or above the map's). Its mips' means make a hierarchy the
// occluded ISS's probes draw points from, uniform over the volume the sun lights
// (light_occluded.glsl's sun_lit_point). The box from the Frame block.
layout(local_size_x = 16, local_size_y = 16) in;
layout(binding = 17) uniform sampler2DArray uSunRaw; // the map's depths: nearest, no comparison
layout(binding = 6, r32f) uniform writeonly image2DArray uLitOut;
uniform mat4 uSunInv;        // the map's normalised coordinates to the world
uniform int uLattice, uMapLayer; // the map's texels per side; the sun's layer

void main()
{
    ivec2 t = ivec2(gl_GlobalInvocationID.xy);
    int side = imageSize(uLitOut).x;
    if (t.x >= side || t.y >= side) return;
    float len = 0.0;
    if (t.x < uLattice && t.y < uLattice) {
        vec2 ndc = (vec2(t) + 0.5) * (2.0 / float(uLattice)) - 1.0;
        vec3 a = (uSunInv * vec4(ndc, -1.0, 1.0)).xyz, d = 2.0 * uSunInv[2].xyz; /* the near plane to the far */
        float depth = length(d);
        d /= depth;
        float caster = texelFetch(uSunRaw, ivec3(t, uMapLayer), 0).r * depth; /* depth is linear: orthographic */
        vec2 span = ray_box_span(a, d, uMediumLo, uMediumHi);
        len = max(min(span.y, caster) - span.x, 0.0);
    }
    imageStore(uLitOut, ivec3(t, uMapLayer), vec4(len));
}
