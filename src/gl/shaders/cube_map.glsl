// A light's visibility at p from its cube map of radial distance over far (cube_maps.c:
// layer the light's index in the array): 2 x 2 PCF of the distance less 1.5 texel
// footprints (texel: 2 / texels per side), a surface's point (n its normal; 0 in the
// medium) also moved off along n by as much. The baselines' and --shadows map's surfaces.
float cube_visibility(samplerCubeArrayShadow map, float layer, vec3 lp, vec3 p, vec3 n, float far, float texel)
{
    float foot = length(p - lp) * texel;
    vec3 w = p + n * (1.5 * foot) - lp;
    float ref = min((length(w) - 1.5 * foot) / far, 1.0);
    return texture(map, vec4(w, layer), ref);
}

// A sun's visibility at p (n: the surface normal, or 0) from its orthographic map over the
// fog box (layer: the light's; ls: the map's view-projection rows, to [-1, 1] over the
// box; to_sun: the unit direction towards it; foot: a texel in metres, zscale: depth
// units per metre): the depth less 1.5 texel footprints, surfaces' slope-scaled (across a
// texel a surface's depth in the map changes by the tangent of its angle from the sun).
float ortho_visibility(sampler2DArrayShadow map, float layer, mat3x4 ls, vec3 p, vec3 n, vec3 to_sun, float foot,
                       float zscale)
{
    vec4 q = vec4(p, 1.0);
    vec3 s = vec3(dot(ls[0], q), dot(ls[1], q), dot(ls[2], q));
    float cn = n == vec3(0.0) ? 1.0 : clamp(dot(n, to_sun), 0.2, 1.0);
    float bias = (1.5 + 1.5 * sqrt(1.0 - cn * cn) / cn) * foot * zscale;
    return texture(map, vec4(0.5 * s.xy + 0.5, layer, min(0.5 * (s.z - bias) + 0.5, 1.0)));
}
