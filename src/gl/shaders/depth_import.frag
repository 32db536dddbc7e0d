// The caller's depth in place of the surface pass (tyn_renderer_composite_view,
// docs/embedding.md): the distance along each view ray to the caller's surface (or to
// the maximum fog distance; the sky's is infinite), the ambient fog L_a (1 - T) up to
// there, and that distance as tyndall's own reversed-Z depth, for the shadow volumes'
// depth test. Where the caller gave its surfaces' normals and albedo (uCallerSurfaces),
// they go into the G-buffer for the light pass's ISS, and rho_d L_a T into the colour;
// otherwise (and at the sky, or a surface beyond the maximum fog distance) the G-buffer's
// normal and albedo are zero: no surface terms. A downsampled view (uDownsample.x > 1)
// reads one pixel of each block: the one its ray goes through.
uniform vec2 uOrigin;      // the viewport's corner in the caller's depth texture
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
    // a downsampled view: its block's middle pixel, where this pixel's ray goes (tyn__gl_view)
    ivec2 ip = min(ivec2(gl_FragCoord.xy) * uDownsample.x + uDownsample.x / 2, uDownsample.yz) + ivec2(uOrigin);
    float d = texelFetch(uCallerDepth, ip, 0).r;
    vec3 ray = ndc_ray(gl_FragCoord.xy / uSize * 2.0 - 1.0);  // its component along uCamF is 1
    float len = length(ray);
    bool sky, cut;
    float dist = caller_distance(d, len, sky, cut);
    float z = dist / len;
    vec3 T = exp(-uExt * min(medium_length(uCamPos, ray / len, dist), 3.0e38));  // extinction 0 and infinity: 1
    vec3 n = vec3(0.0), albedo = vec3(0.0);
    if (uCallerSurfaces != 0 && !sky && !cut) {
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
