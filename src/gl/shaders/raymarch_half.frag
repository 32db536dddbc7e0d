// Baseline: ray marching as engines ship it (raymarch-half, docs/bench.md), pass 1 of 3:
// at one pixel per uDownsample x uDownsample block (the block's middle pixel's ray and
// distance), per light uSteps dithered steps over the part of the ray that light can
// light: the fog box before the surface, clipped to a spot's cone (cone clipping). Out:
// the block's in-scattered radiance and its distance, for the depth-aware blur and the
// bilateral upsampling that follow.
uniform int uSteps;
uniform float uFrame;
uniform int uDownsample;
layout(location = 0) out vec4 oScatter;
layout(location = 1) out float oDist;

float ign(vec2 p) { return fract(52.9829189 * fract(dot(p, vec2(0.06711056, 0.00583715)))); }

// whether o + t u (w = o - the apex) is inside the forward nappe of the cone (axis a, cos c)
bool in_cone(vec3 w, vec3 u, vec3 a, float c, float t)
{
    vec3 m = w + t * u;
    float ma = dot(m, a);
    return ma >= 0.0 && ma * ma >= c * c * dot(m, m);
}

// the ray o + t u's part inside light li's cone (its forward nappe, half-angle <= 90
// degrees: convex, so one interval), intersected with [lo, hi]; empty: y <= x. Its ends
// are among lo, hi, the roots of (w + t u).a^2 = c^2 |w + t u|^2 and of (w + t u).a = 0:
// the interval starts at the first of them just after which the ray is inside and ends
// at the last just before which it is
vec2 cone_clip(int li, vec3 o, vec3 u, float lo, float hi)
{
    vec4 sp = blight[li].spot;
    if (sp.w < -1.0) return vec2(lo, hi); /* a point light or a sun: no cone */
    vec3 a = sp.xyz, w = o - blight[li].pos.xyz;
    float c = max(sp.w, 0.0), ua = dot(u, a), wa = dot(w, a);
    float A = ua * ua - c * c, B = 2.0 * (ua * wa - c * c * dot(u, w)), C = wa * wa - c * c * dot(w, w);
    float r1 = lo, r2 = lo, r3 = ua != 0.0 ? -wa / ua : lo, disc = B * B - 4.0 * A * C;
    if (abs(A) > 1e-12 && disc >= 0.0) {
        float q = -0.5 * (B + (B >= 0.0 ? 1.0 : -1.0) * sqrt(disc));
        r1 = q / A;
        r2 = q != 0.0 ? C / q : r1;
    } else if (abs(A) <= 1e-12 && B != 0.0) {
        r1 = r2 = -C / B;
    }
    float x[5] = float[5](lo, hi, clamp(r1, lo, hi), clamp(r2, lo, hi), clamp(r3, lo, hi));
    float eps = 1e-4 * (hi - lo), first = 1e30, last = -1e30;
    for (int i = 0; i < 5; i++) {
        if (x[i] < hi && in_cone(w, u, a, c, x[i] + eps)) first = min(first, x[i]);
        if (x[i] > lo && in_cone(w, u, a, c, x[i] - eps)) last = max(last, x[i]);
    }
    return vec2(first, last);
}

void main()
{
    ivec2 block = ivec2(gl_FragCoord.xy);
    ivec2 ip = min(block * uDownsample + uDownsample / 2, ivec2(uSize) - 1); /* its middle pixel */
    vec3 u = view_ray(vec2(ip) + 0.5);
    float d = texelFetch(uDist, ip, 0).r;
    vec3 ext = uMedium ? uExt : vec3(0.0), L = vec3(0.0);
    vec2 span = box_span(uCamPos, u);
    float t0 = span.x, t1 = min(span.y, d), j = ign(gl_FragCoord.xy + 5.588238 * uFrame);
    for (int li = 0; li < uNumLights && uMedium && t1 > t0; li++) {
        vec2 c = cone_clip(li, uCamPos, u, t0, t1);
        if (!(c.y > c.x)) continue;
        float dt = (c.y - c.x) / float(uSteps);
        vec3 wt = step_weight(ext, dt);
        for (int i = 0; i < uSteps; i++) {
            float ts = c.x + float(i) * dt;
            /* attenuated from the eye, or in a medium that ends from where the ray enters it */
            L += exp(-ext * (uBounded ? ts - t0 : ts)) * wt * inscatter_one(li, uCamPos + (ts + j * dt) * u, u, ext);
        }
    }
    oScatter = vec4(uScat * L, 1.0);
    oDist = d;
}
