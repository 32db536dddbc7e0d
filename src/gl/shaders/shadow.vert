// Shadow-volume faces: homogeneous world positions (w = 0 at infinity).
layout(location = 0) in vec4 aPos;
uniform mat4 uViewProj;
out vec4 vWorld;

void main()
{
    vWorld = aPos;
    gl_Position = uViewProj * aPos;
#ifdef TYN_SHADOW_COUNT
    // counted in the stencil buffer: each face pushed back by 2e-5 of its distance (reversed
    // Z: its depth scaled down), so that a lit surface's own silhouette faces, which touch
    // it, are not counted in front of it (the lists' margin in the light pass, light.frag)
    gl_Position.z *= 1.0 - 2e-5;
#endif
}
