// frame.glsl: what every pass reads, one std140 block filled once per draw (C:
// tyn__gl_frame_block in src/gl/internal.h, checked at link), the G-buffer's samplers
// (bound by tyn__gl_frame_bind_gbuffer) and the view ray of a pixel.
layout(std140, binding = 7) uniform Frame {
    vec3 uCamPos;  float uTanHalf;       // the eye, tan of half the vertical field of view
    vec3 uCamF;    float uAspect;        // forward, width / height
    vec3 uCamR;    float uLambdaScale;   // right; the Gamma table's row scale
    vec3 uCamU;    float uAngleScale;    // up; the Gamma table's column scale
    vec3 uExt;     float uMuScale;       // extinction (0 without medium); the surface tables' scale
    vec3 uScat;    bool uMedium;         // scattering coefficient; a medium in this mode
    vec3 uAmbient; float uFramePad0;     // the ambient radiance L_a
    vec2 uSize;    vec2 uFramePad1;      // the target's size in pixels
};
layout(binding = 3) uniform sampler2D uDist;
layout(binding = 4) uniform sampler2D uNormal;
layout(binding = 5) uniform sampler2D uDiffuseT;
layout(binding = 6) uniform sampler2D uSpecularT;

// the unit view ray through a fragment (gl_FragCoord.xy; GL rows bottom to top)
vec3 view_ray(vec2 frag)
{
    float x = (frag.x / uSize.x * 2.0 - 1.0) * uTanHalf * uAspect, y = (frag.y / uSize.y * 2.0 - 1.0) * uTanHalf;
    return normalize(uCamF + x * uCamR + y * uCamU);
}
