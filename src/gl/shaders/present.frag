// The float target into the caller's framebuffer. uMode 0: linear radiance x exposure;
// 1: x exposure, then the sRGB curve (for an 8-bit, non-sRGB target); 2: composite the
// medium over the caller's own image with dual-source blending,
// dst = medium + dst * T per channel, T the transmittance of the pixel's ray inside the
// medium (the target holds only the medium's terms).
layout(binding = 10) uniform sampler2D uColor;  // the distance: frame.glsl's uDist
uniform int uMode;
uniform float uExposure;
uniform vec2 uOrigin, uScale;
layout(location = 0, index = 0) out vec4 oColor;
layout(location = 0, index = 1) out vec4 oFactor;

float srgb(float c)
{
    c = clamp(c, 0.0, 1.0);
    return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

void main()
{
    ivec2 size = textureSize(uColor, 0);
    ivec2 ip = clamp(ivec2((gl_FragCoord.xy - uOrigin) * uScale), ivec2(0), size - 1);
    vec3 c = texelFetch(uColor, ip, 0).rgb;
    oFactor = vec4(0.0);
    if (uMode == 2) {
        float d = texelFetch(uDist, ip, 0).r;
        oColor = vec4(c, 0.0);
        // the transmittance of the pixel's ray inside the medium (its box), 0 to infinity: 1
        vec3 u = view_ray(vec2(ip) + 0.5);
        oFactor = vec4(exp(-uExt * min(medium_length(uCamPos, u, d), 3.0e38)), 1.0);
    } else if (uMode == 1) {
        c *= uExposure;
        oColor = vec4(srgb(c.r), srgb(c.g), srgb(c.b), 1.0);
    } else {
        oColor = vec4(c * uExposure, 1.0);
    }
}
