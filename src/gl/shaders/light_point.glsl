// light.frag's point light in a medium that ends: the in-scattering arriving along a
// backward ray, and the ISS by directions where the tables cannot serve (a surface outside
// the box, or the light outside it). One of the light pass's per-type files
// (light_spot.glsl says how they are put together).
#if TYN_LIGHT_ISS && TYN_LIGHT_BOUNDED && !TYN_LIGHT_SUN
/* a point light's in-scattering along P + x w inside the box, attenuated from where the ray
 * enters it, per channel: 4 Gauss-Legendre nodes in the angle th at the point between the
 * ray and the light (dx / r^2 = dth / h takes the 1 / r^2 peak), x = t - h cot th, r = h /
 * sin th (a light outside the box: its path's part inside instead of r). Not the table
 * (it is the eye's) nor dss_kernel: llvmpipe runs a loop's body at least once even where
 * no pixel of the block needs it, and dss_kernel in a branch no pixel took still cost
 * 90 ms a frame at 640x360 per call */
vec3 point_arriving(vec3 P, vec3 w)
{
    vec2 sp = medium_span(P, w);
    if (!(sp.y > sp.x)) return vec3(0.0);
    vec3 a = uLightPos - P, v = vec3(0.0);
    float t = dot(a, w), h = max(length(cross(a, w)), 1e-6 * length(a));
    float th0 = atan(h, t - sp.x), th1 = isinf(sp.y) ? PI_F : atan(h, t - sp.y);
    for (int q = 0; q < 4; q++) {
        float th = th0 + (th1 - th0) * GL4_X[q], r = h / sin(th), x = t - h * cos(th) / sin(th);
#if TYN_LIGHT_OUTSIDE
        vec3 Q = P + x * w;
        r = medium_length(Q, (uLightPos - Q) / r, r);
#endif
        v += GL4_W[q] * phase_table(th) * exp(-uExt * (x - sp.x + r));
    }
    return v * ((th1 - th0) / h);
}

/* the ISS (per unit sigma_s I / (4 pi)) of a surface outside the box, or of any surface
 * when the light is outside it: the diffuse part by
 * a midpoint rule in (psi, phi) around the direction to the light, where the arriving
 * radiance peaks as 1 / psi (cancelled by dw = sin psi dpsi dphi: a rule in the normal's
 * frame misses the peak and measured 20 % low); the Phong lobe by the mirror direction */
#if TYN_LIGHT_OUTSIDE /* the light outside the box: the box's faces seen from P cut the arriving
                      * radiance, and 8 x 8 gave 8.7 % of pixels over 5 % (16 x 16: 0.78 %) */
const int POINT_OUT_PSI = 16, POINT_OUT_PHI = 16;
#else
const int POINT_OUT_PSI = 8, POINT_OUT_PHI = 8;
#endif
vec3 point_iss_directions(vec3 P, vec3 n, vec3 R, vec3 rho_d, vec3 rho_s)
{
    vec3 Pn = P + n * (1e-5 * length(uMediumHi - uMediumLo)), acc = vec3(0.0), ld = normalize(uLightPos - P);
    vec3 t, b;
    frame_around(ld, t, b);
    const float dpsi = PI_F / float(POINT_OUT_PSI), dphi = 2.0 * PI_F / float(POINT_OUT_PHI);
    if (rho_d.r + rho_d.g + rho_d.b > 0.0)
        for (int i = 0; i < POINT_OUT_PSI; i++) {
            float psi = (float(i) + 0.5) * dpsi, sp = sin(psi), cp = cos(psi);
            for (int j = 0; j < POINT_OUT_PHI; j++) {
                float phi = (float(j) + 0.5) * dphi;
                vec3 w = cp * ld + sp * (cos(phi) * t + sin(phi) * b);
                float cn = dot(w, n);
                if (cn > 0.0) acc += cn * sp * point_arriving(Pn, w);
            }
        }
    vec3 iss = rho_d * acc * (dpsi * dphi / PI_F);
    if (rho_s.r + rho_s.g + rho_s.b > 0.0) iss += rho_s * point_arriving(Pn, R);
    return iss;
}
#endif

#if !TYN_LIGHT_SUN
/* a positional light's lit stretch [lo, hi] (inside the box): its kernel between the
 * angles at the ends (stretch_in: a spot's clipped to its cone), a light outside the box
 * by its mean factor, attenuated from where the ray enters the box */
vec3 positional_stretch(PixelRay pr, vec3 u, float t, float h, float lo, float hi)
{
    float a0 = alpha_at(pr, lo, t, h), a1 = alpha_at(pr, hi, t, h);
    vec3 v = stretch_in(pr, t, h, lo, hi, a0, a1);
#if TYN_LIGHT_OUTSIDE
    v *= outside_factor(pr, u, t, h, a0, a1);
#endif
#if TYN_LIGHT_BOUNDED
    v *= exp(uExt * pr.b0);
#endif
    return v;
}

void positional_towards(vec3 P, out vec3 ld, out float l, out float inv_l2)
{
    ld = uLightPos - P;
    l = length(ld);
    ld /= l;
    inv_l2 = 1.0 / (l * l);
}

#if TYN_LIGHT_ISS
/* a positional light's ISS at P: the surface tables per channel (a grey medium: once),
 * times the type's factors; in a medium that ends, the grid's correction inside the box,
 * by directions outside it or with the light outside it */
vec3 positional_iss(vec3 P, vec3 nrm, vec3 R, vec3 ld, float l, float ndl, float rdl, vec4 dif, vec4 spc4, vec3 ext)
{
    vec3 spc = spc4.rgb;
    float phi = acos(clamp(ndl, -1.0, 1.0)), phir = acos(clamp(rdl, -1.0, 1.0));
    vec3 glam = vec3(0.0), gp = vec3(0.0);
    IssCone k = light_cone(nrm, R, ld, l, phi, ext);
    for (int c = 0; c < 3; c++) {
        if (c > 0 && ext[c] == ext[0]) { glam[c] = glam[0]; gp[c] = gp[0]; continue; }
        float mu = ext[c] * l;
        if (dif.r + dif.g + dif.b > 0.0) glam[c] = surface_lambert(mu, phi);
        if (spc.r + spc.g + spc.b > 0.0) gp[c] = surface_phong(int(spc4.a + 0.5), mu, phir);
        if (dif.r + dif.g + dif.b > 0.0) glam[c] *= cone_lambert(k, c, mu, phi);
        if (spc.r + spc.g + spc.b > 0.0) gp[c] *= cone_lobe(k, dif.a, mu, phir);
    }
    vec3 iss = uScat * uLightI / (4.0 * PI_F * l) * (dif.rgb / PI_F * glam + spc * gp);
#if TYN_LIGHT_BOUNDED
    /* a medium that ends */
#if TYN_LIGHT_OUTSIDE
    /* the light outside the box: the tables' attenuation is wrong everywhere, so every
     * surface by directions */
    iss = k.F0 * uScat * uLightI * (1.0 / (4.0 * PI_F)) * point_iss_directions(P, nrm, R, dif.rgb, spc);
#else
    if (in_medium(P)) /* the tables count what lies beyond the box along each backward ray */
        iss -= k.F0 * uScat * uLightI * (1.0 / (4.0 * PI_F)) * dif.rgb * grid_correction(P, nrm, 0, 1);
    else              /* clear air: what reaches P from the box, by directions */
        iss = k.F0 * uScat * uLightI * (1.0 / (4.0 * PI_F)) * point_iss_directions(P, nrm, R, dif.rgb, spc);
#endif
#endif
    return iss;
}
#endif
#endif

#if !TYN_LIGHT_SPOT && !TYN_LIGHT_SUN
/* the point light's hooks (light_common.glsl) */
void light_ray(inout PixelRay pr, vec3 u, vec3 w, float t, float h) {}
vec3 light_stretch(PixelRay pr, vec3 u, float t, float h, float lo, float hi) { return positional_stretch(pr, u, t, h, lo, hi); }
vec3 stretch_in(PixelRay pr, float t, float h, float lo, float hi, float a0, float a1) { return kernel(pr, t, h, lo, hi, a0, a1); }
void light_towards(vec3 P, out vec3 ld, out float l, out float inv_l2, out float fall)
{
    positional_towards(P, ld, l, inv_l2);
    fall = 1.0;
}
#if TYN_LIGHT_ISS
IssCone light_cone(vec3 nrm, vec3 R, vec3 ld, float l, float phi, vec3 ext) { return IssCone(0.0, 1.0, 1.0, 1.0); }
float cone_lambert(IssCone k, int c, float mu, float phi) { return 1.0; }
float cone_lobe(IssCone k, float r, float mu, float phir) { return 1.0; }
vec3 light_iss(vec3 P, vec3 n, vec3 R, vec3 ld, float l, float ndl, float rdl, vec4 dif, vec4 spc4, vec3 ext, float lpath)
{
    return positional_iss(P, n, R, ld, l, ndl, rdl, dif, spc4, ext);
}
#endif
#endif
