// Shadow-volume faces: homogeneous world positions (w = 0 at infinity).
layout(location = 0) in vec4 aPos;
uniform mat4 uViewProj;
out vec4 vWorld;

void main()
{
    vWorld = aPos;
    gl_Position = uViewProj * aPos;
}
