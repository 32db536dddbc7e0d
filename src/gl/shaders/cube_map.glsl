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
