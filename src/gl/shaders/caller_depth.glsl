// caller_depth.glsl: the caller's depth texture (tyn_view) as a distance along a view
// ray, for depth_import.frag and present.frag's upsampling composite
layout(binding = 11) uniform sampler2D uCallerDepth;
uniform vec4 uDepthMap;    // a, b: eye depth b / (z_ndc + a); the sky's depth; 1: GL_ZERO_TO_ONE
uniform vec3 uOurDepth;    // tyndall's reversed Z, depth = y / z - x; z: the maximum fog distance (0: none)
uniform ivec3 uDownsample; // n: one low pixel per n x n block; the viewport's last pixel (x, y)

// the distance along ray (ndc_ray's: component 1 along uCamF, length len) to the
// caller's depth d, or to the maximum fog distance (cut); the sky's (or beyond an infinite
// far plane) is infinite
float caller_distance(float d, float len, out bool sky, out bool cut)
{
    float zn = uDepthMap.w > 0.5 ? d : 2.0 * d - 1.0, z = uDepthMap.y / (zn + uDepthMap.x);  // eye depth
    sky = d == uDepthMap.z || !(z > 0.0);
    if (sky) z = 1.0 / 0.0;
    float dist = z * len;
    cut = uOurDepth.z > 0.0 && dist > uOurDepth.z;  // the fog ends before the surface
    return cut ? uOurDepth.z : dist;
}
