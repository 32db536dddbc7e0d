// --shadows map with an engine's cube map (tyn_renderer_set_light_shadow_map): one face of
// tyndall's map from it. The texel's direction by GL's cube-map faces (uFace: +X, -X, +Y,
// -Y, +Z, -Z; the face's s, t from the texel's centre), the engine's value there (nearest)
// turned into the radial distance over the maps' range (cube_maps.c): uImport.x the
// encoding (tyn_cube_map_encoding), .y, .z its near and far planes, .w its scale.
layout(binding = 16) uniform samplerCube uEngineMap;
uniform int uFace;
uniform vec4 uImport;
uniform float uShadowFar, uShadowTexel; // the maps' range; 2 / texels per side

void main()
{
    vec2 st = gl_FragCoord.xy * uShadowTexel - 1.0; /* sc, tc in [-1, 1] */
    vec3 d = uFace == 0 ? vec3(1.0, -st.y, -st.x) : uFace == 1 ? vec3(-1.0, -st.y, st.x)
           : uFace == 2 ? vec3(st.x, 1.0, st.y) : uFace == 3 ? vec3(st.x, -1.0, -st.y)
           : uFace == 4 ? vec3(st.x, -st.y, 1.0) : vec3(-st.x, -st.y, -1.0);
    float v = texture(uEngineMap, d).r, n = uImport.y, f = uImport.z, r;
    int enc = int(uImport.x);
    if (enc == 0) { /* the radial distance */
        r = v * uImport.w;
        if (!(r < f)) r = 1.0 / 0.0;
    } else { /* the window depth of the face's perspective: the depth along its axis, then radial */
        float z;
        if (enc == 1) z = 2.0 * f * n / (f + n - (2.0 * v - 1.0) * (f - n));
        else if (enc == 2) z = f * n / (f - v * (f - n));
        else z = f * n / (n + v * (f - n));
        bool open = enc == 3 ? v <= 0.0 : v >= 1.0;
        r = open ? 1.0 / 0.0 : z * length(d); /* d's major component is 1 */
    }
    gl_FragDepth = isinf(r) ? 1.0 : min(max(r, 0.0) / uShadowFar, 1.0);
}
