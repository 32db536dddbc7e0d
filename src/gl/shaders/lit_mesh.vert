// --shadows map (docs/shadow-map-volumes.md): the walls of a light's lit region, as
// lit_walls.comp appended them (homogeneous: w = 0 at infinity), wound outwards.
layout(std430, binding = 6) readonly buffer Walls { uvec4 cmd; ivec4 info; vec4 wv[]; };
uniform mat4 uViewProj;
out vec4 vH;

void main()
{
    vH = wv[gl_VertexID];
    gl_Position = uViewProj * vH;
}
