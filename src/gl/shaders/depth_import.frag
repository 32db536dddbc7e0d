// The caller's depth in place of the surface pass (tyn_renderer_composite_view,
// docs/embedding.md): the distance along each view ray to the caller's surface (or to
// the maximum fog distance; the sky's is infinite), the ambient fog L_a (1 - T) up to
// there, no surface terms (the G-buffer's normal zero), and that distance as tyndall's
// own reversed-Z depth, for the shadow volumes' depth test.
layout(binding = 11) uniform sampler2D uCallerDepth;
uniform vec2 uOrigin;      // the viewport's corner in the caller's depth texture
uniform vec4 uDepthMap;    // a, b: eye depth b / (z_ndc + a); the sky's depth; 1: GL_ZERO_TO_ONE
uniform vec3 uOurDepth;    // tyndall's reversed Z, depth = y / z - x; z: the maximum fog distance (0: none)
layout(location = 0) out vec4 oColor;
layout(location = 1) out float oDist;
layout(location = 2) out vec4 oNormal;
layout(location = 3) out vec4 oDiffuse;
layout(location = 4) out vec4 oSpecular;

void main()
{
    float d = texelFetch(uCallerDepth, ivec2(gl_FragCoord.xy + uOrigin), 0).r;
    vec3 ray = ndc_ray(gl_FragCoord.xy / uSize * 2.0 - 1.0);  // its component along uCamF is 1
    float len = length(ray);
    float zn = uDepthMap.w > 0.5 ? d : 2.0 * d - 1.0, z = uDepthMap.y / (zn + uDepthMap.x);  // eye depth
    if (d == uDepthMap.z || !(z > 0.0)) z = 1.0 / 0.0;  // the far end (the sky), or beyond an infinite far plane
    float dist = z * len;
    if (uOurDepth.z > 0.0) dist = min(dist, uOurDepth.z);
    z = dist / len;
    vec3 tau = uExt * min(medium_length(uCamPos, ray / len, dist), 3.0e38);  // extinction 0 and infinity: 0
    oColor = vec4(uMedium ? uAmbient * (1.0 - exp(-tau)) : vec3(0.0), 1.0);
    oDist = dist;
    oNormal = vec4(0.0);
    oDiffuse = vec4(0.0);
    oSpecular = vec4(0.0);
    gl_FragDepth = isinf(z) ? 0.0 : clamp(uOurDepth.y / z - uOurDepth.x, 0.0, 1.0);
}
