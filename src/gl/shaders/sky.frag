// A medium that ends (medium.bounds): a pixel that sees no surface gets the ambient fog of
// its ray's part inside the box, L_a (1 - e^{-k l}), instead of the unbounded L_a
// (pass_surface.c; drawn over a cleared 0, added).
out vec4 oColor;

void main()
{
    vec3 u = view_ray(gl_FragCoord.xy);
    if (!isinf(texelFetch(uDist, ivec2(gl_FragCoord.xy), 0).r)) discard;
    float l = medium_length(uCamPos, u, 1.0 / 0.0);
    oColor = vec4(uAmbient * (1.0 - exp(-uExt * l)), 1.0);
}
