// The scene's surfaces: object-space positions and normals to world space.
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
uniform mat4 uModel;
uniform mat3 uNormalMat;
uniform mat4 uViewProj;
out vec3 vPos;
out vec3 vNormal;

void main()
{
    vec4 w = uModel * vec4(aPos, 1.0);
    vPos = w.xyz;
    vNormal = uNormalMat * aNormal;
    gl_Position = uViewProj * w;
}
