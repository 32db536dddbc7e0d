// frame.glsl: what every pass reads, one std140 block filled once per draw (C:
// tyn__gl_frame_block in src/gl/internal.h, checked at link), the G-buffer's samplers
// (bound by tyn__gl_frame_bind_gbuffer) and the view ray of a pixel.
layout(std140, binding = 7) uniform Frame {
    vec3 uCamPos;  float uRaySX;         // the eye; the eye-space ray through NDC (x, y) is
    vec3 uCamF;    float uRaySY;         // (x sx + ox, y sy + oy, -1): forward, sy
    vec3 uCamR;    float uLambdaScale;   // right; the Gamma table's row scale
    vec3 uCamU;    float uAngleScale;    // up; the Gamma table's column scale
    vec3 uExt;     float uMuScale;       // extinction (0 without medium); the surface tables' scale
    vec3 uScat;    bool uMedium;         // scattering coefficient; a medium in this mode
    vec3 uAmbient; float uFramePad0;     // the ambient radiance L_a
    vec2 uSize;    vec2 uRayOff;         // the target's size in pixels; (ox, oy)
    vec3 uMediumLo; bool uBounded;       // medium.bounds: the medium fills this box only
    vec3 uMediumHi; float uPhaseG;       // the phase function's mean cosine
};
layout(binding = 3) uniform sampler2D uDist;
layout(binding = 4) uniform sampler2D uNormal;
layout(binding = 5) uniform sampler2D uDiffuseT;
layout(binding = 6) uniform sampler2D uSpecularT;

// the view ray through NDC (x, y), its component along uCamF 1 (a camera's: sx = tan of
// half the vertical field of view times the aspect, sy that tan, o = 0; a caller's
// projection: its x and y rows, off-centre or jittered)
vec3 ndc_ray(vec2 ndc)
{
    vec2 e = ndc * vec2(uRaySX, uRaySY) + uRayOff;
    return uCamF + e.x * uCamR + e.y * uCamU;
}

// the unit view ray through a fragment (gl_FragCoord.xy; GL rows bottom to top)
vec3 view_ray(vec2 frag) { return normalize(ndc_ray(frag / uSize * 2.0 - 1.0)); }

// the part [t0, t1] of the ray o + x u (x >= 0) inside the box [lo, hi] (t1 <= t0: it
// misses): the slab test, tyn_medium_span's twin (model.h)
vec2 ray_box_span(vec3 o, vec3 u, vec3 lo, vec3 hi)
{
    vec3 uu = u;
    for (int c = 0; c < 3; c++) if (abs(uu[c]) < 1e-30) uu[c] = 1e-30;
    vec3 a = (lo - o) / uu, b = (hi - o) / uu;
    vec3 tn = min(a, b), tf = max(a, b);
    return vec2(max(max(tn.x, tn.y), max(tn.z, 0.0)), min(min(tf.x, tf.y), tf.z));
}

// the part of the ray o + x u inside the medium's box ([0, inf) unbounded)
vec2 medium_span(vec3 o, vec3 u) { return uBounded ? ray_box_span(o, u, uMediumLo, uMediumHi) : vec2(0.0, 1.0 / 0.0); }

// the length inside the medium of the ray o + x u, x in [0, l]
float medium_length(vec3 o, vec3 u, float l)
{
    if (!uBounded) return l;
    vec2 s = medium_span(o, u);
    return max(0.0, min(s.y, l) - s.x);
}
