// Baselines: a cube shadow-map face, the radial distance from the light over uShadowFar.
in vec3 vPos;
in vec3 vNormal;
uniform vec3 uLightPos;
uniform float uShadowFar;

void main() { gl_FragDepth = length(vPos - uLightPos) / uShadowFar; }
