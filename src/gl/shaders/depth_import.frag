// The caller's depth in place of the surface pass (tyn_renderer_composite_view,
// docs/embedding.md): the distance along each view ray to the caller's surface (or to
// the maximum fog distance; the sky's is infinite), the ambient fog L_a (1 - T) up to
// there, and that distance as tyndall's own reversed-Z depth, for the shadow volumes'
// depth test. Where the caller gave its surfaces' normals and albedo (uCallerSurfaces),
// they go into the G-buffer for the light pass's ISS, and rho_d L_a T into the colour;
// otherwise (and at the sky, or a surface beyond the maximum fog distance) the G-buffer's
// normal and albedo are zero: no surface terms.
layout(binding = 11) uniform sampler2D uCallerDepth;
uniform vec2 uOrigin;      // the viewport's corner in the caller's depth texture
uniform vec4 uDepthMap;    // a, b: eye depth b / (z_ndc + a); the sky's depth; 1: GL_ZERO_TO_ONE
uniform vec3 uOurDepth;    // tyndall's reversed Z, depth = y / z - x; z: the maximum fog distance (0: none)
layout(binding = 12) uniform sampler2D uCallerNormal;
layout(binding = 13) uniform sampler2D uCallerAlbedo;
uniform int uCallerSurfaces; // 0: none; 1: signed normals; 2: normals as n * 0.5 + 0.5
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
    bool sky = d == uDepthMap.z || !(z > 0.0);
    if (sky) z = 1.0 / 0.0;  // the far end (the sky), or beyond an infinite far plane
    float dist = z * len;
    bool cut = uOurDepth.z > 0.0 && dist > uOurDepth.z;  // the fog ends before the surface
    if (cut) dist = uOurDepth.z;
    z = dist / len;
    vec3 T = exp(-uExt * min(medium_length(uCamPos, ray / len, dist), 3.0e38));  // extinction 0 and infinity: 1
    vec3 n = vec3(0.0), albedo = vec3(0.0);
    if (uCallerSurfaces != 0 && !sky && !cut) {
        ivec2 ip = ivec2(gl_FragCoord.xy + uOrigin);
        n = texelFetch(uCallerNormal, ip, 0).rgb;
        if (uCallerSurfaces == 2) n = 2.0 * n - 1.0;
        n = dot(n, n) > 0.0 ? normalize(n) : vec3(0.0);
        if (dot(n, ray) > 0.0) n = -n;  // towards the eye, as the surface pass's back faces
        albedo = clamp(texelFetch(uCallerAlbedo, ip, 0).rgb, 0.0, 1.0);
    }
    oColor = vec4(uMedium ? uAmbient * (1.0 - T) + T * albedo * uAmbient : vec3(0.0), 1.0);
    oDist = dist;
    oNormal = vec4(n, 0.0);
    oDiffuse = vec4(albedo, 0.0);
    oSpecular = vec4(0.0);
    gl_FragDepth = isinf(z) ? 0.0 : clamp(uOurDepth.y / z - uOurDepth.x, 0.0, 1.0);
}
