// Baselines: a cube shadow-map face, the radial distance from the light over uShadowFar;
// with TYN_SHADOW_ORTHO a sun's orthographic map: the rasterised depth as it is.
#ifndef TYN_SHADOW_ORTHO
in vec3 vPos;
in vec3 vNormal;
uniform vec3 uLightPos;
uniform float uShadowFar;

void main() { gl_FragDepth = length(vPos - uLightPos) / uShadowFar; }
#else
void main() {}
#endif
