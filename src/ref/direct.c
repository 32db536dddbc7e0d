/* The reference renderer's radiance along a ray (docs/reference-renderer.md): the
 * direct single scattering of each light over its lit intervals, the surface it hits
 * (direct light, ISS, ambient), the ambient fog. */
#include "ref/internal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* A directional light (the sun; docs/lights.md): irradiance E along its direction, which
 * enters the medium's box unattenuated. Along the view ray the scattering angle is
 * constant, so each lit stretch inside [b0, b1] is tyn_sun_stretch's closed form
 * (sun_inscatter). Surfaces: E e^{-k l} with l the path towards the sun inside the box,
 * if the sun is not hidden. Adds to L and surf. */
static void sun_light(tyn_ref_context *c, const ray_geom *g, const tyn_light *lt, bool hit, double d, double b0, double b1,
                      int brute_steps, const double P[3], const double n[3], const double R[3], const tyn_material *mat,
                      double L[3], double surf[3])
{
    const tyn_scene *s = c->scene;
    const tyn_medium *m = &c->medium;
    bool fog = s->has_medium;
    double w[3] = {-lt->direction[0], -lt->direction[1], -lt->direction[2]};
    double xe = fmin(hit ? d : INFINITY, b1);
    if (fog && xe > b0 && isfinite(xe)) {
        double ph = tyn_phase_eval(&s->phase, acos(fmax(-1.0, fmin(1.0, tyn__ref_dot3(g->u, w))))), S[3];
        tyn__ref_sun_inscatter(c, g, lt, w, b0, xe, true, c->desc.visibility_samples, 1e-6, brute_steps, S);
        for (int ch = 0; ch < 3; ch++) L[ch] += m->albedo[ch] * m->extinction[ch] * lt->intensity[ch] * ph * S[ch];
    }
    if (!hit) return;
    double ndl = tyn__ref_dot3(n, w), rdl = tyn__ref_dot3(R, w), eps = 1e-6 * c->span, po[3];
    for (int i = 0; i < 3; i++) po[i] = P[i] + n[i] * eps;
    if (!(ndl > 0) || !tyn__ref_visible_dir(c, po, w, eps)) return;
    double spec = rdl > 0 ? (mat->shininess + 1) / (2 * TYN__PI) * pow(rdl, mat->shininess) : 0.0;
    double l = fog ? tyn__ref_in_box(m, P, w, INFINITY) : 0.0;
    for (int ch = 0; ch < 3; ch++)
        surf[ch] += lt->intensity[ch] * (fog ? exp(-m->extinction[ch] * l) : 1.0) *
                    (mat->diffuse[ch] / TYN__PI * ndl + mat->specular[ch] * spec);
}

/* radiance along one ray; *err_out (if not NULL) gets the quadratures' summed error estimate */
void tyn__ref_radiance(tyn_ref_context *c, const float of[3], const float df[3], int brute_steps, double out[3],
                     double *err_out)
{
    double qerr = 0;
    const tyn_scene *s = c->scene;
    ray_geom g;
    double dl = 0;
    for (int i = 0; i < 3; i++) { g.o[i] = of[i]; g.u[i] = df[i]; dl += g.u[i] * g.u[i]; }
    dl = sqrt(dl);
    for (int i = 0; i < 3; i++) g.u[i] /= dl;
    struct RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    struct RTCRayHit rh;
    memset(&rh, 0, sizeof rh);
    rh.ray.org_x = of[0]; rh.ray.org_y = of[1]; rh.ray.org_z = of[2];
    rh.ray.dir_x = (float)g.u[0]; rh.ray.dir_y = (float)g.u[1]; rh.ray.dir_z = (float)g.u[2];
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = INFINITY;
    rh.ray.mask = 0xffffffffu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(c->rtc, &ictx, &rh);
    bool hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    double d = hit ? rh.ray.tfar : INFINITY;
    const tyn_medium *m = &c->medium;
    bool fog = s->has_medium;
    double L[3] = {0, 0, 0}, surf[3] = {0, 0, 0};
    bool any_spot = false;

    /* the surface */
    double P[3], n[3] = {0, 1, 0}, ng[3] = {0, 1, 0};
    const tyn_material *mat = NULL;
    int ob_mat = 0;
    if (hit) {
        tyn__ref_point_on(&g, d, P);
        ob_mat = s->objects[rh.hit.geomID].material;
        mat = &s->materials[ob_mat];
        const float *nn = c->normals[rh.hit.geomID] + 9 * (size_t)rh.hit.primID;
        double bu = rh.hit.u, bv = rh.hit.v, bw = 1 - bu - bv, l = 0;
        for (int i = 0; i < 3; i++) { n[i] = bw * nn[i] + bu * nn[3 + i] + bv * nn[6 + i]; l += n[i] * n[i]; }
        l = sqrt(l);
        ng[0] = rh.hit.Ng_x; ng[1] = rh.hit.Ng_y; ng[2] = rh.hit.Ng_z;
        double lg = sqrt(tyn__ref_dot3(ng, ng));
        for (int i = 0; i < 3; i++) ng[i] = lg > 0 ? ng[i] / lg : 0.0;
        for (int i = 0; i < 3; i++) n[i] = l > 0 ? n[i] / l : ng[i];
        if (tyn__ref_dot3(ng, g.u) > 0) /* back face: both normals to the viewer's side */
            for (int i = 0; i < 3; i++) { n[i] = -n[i]; ng[i] = -ng[i]; }
        for (int ch = 0; ch < 3; ch++) surf[ch] = mat->diffuse[ch] * (fog ? m->ambient[ch] : 0.0);
    }
    double udn = g.u[0] * n[0] + g.u[1] * n[1] + g.u[2] * n[2], R[3];
    for (int i = 0; i < 3; i++) R[i] = g.u[i] - 2 * udn * n[i];
    /* the view ray's part in the medium (all of it without bounds): light scatters in
     * [b0, b1] only, attenuated from b0 on; ld_path is the medium's length before d */
    double b0, b1;
    tyn_medium_span(m, g.o, g.u, &b0, &b1);
    if (!fog || !(b1 > b0)) b0 = b1 = 0;
    double ld_path = fog ? (m->bounded ? fmax(0.0, fmin(d, b1) - b0) : d) : 0.0;

    for (int li = 0; li < s->num_lights; li++) {
        const tyn_light *lt = &c->lights[li];
        if (lt->type == TYN_LIGHT_DIRECTIONAL) {
            sun_light(c, &g, lt, hit, d, b0, b1, brute_steps, P, n, R, mat, L, surf);
            continue;
        }
        double a[3] = {lt->position[0] - g.o[0], lt->position[1] - g.o[1], lt->position[2] - g.o[2]};
        g.t = a[0] * g.u[0] + a[1] * g.u[1] + a[2] * g.u[2];
        double cx = a[1] * g.u[2] - a[2] * g.u[1], cy = a[2] * g.u[0] - a[0] * g.u[2], cz = a[0] * g.u[1] - a[1] * g.u[0];
        g.h = sqrt(cx * cx + cy * cy + cz * cz);
        spot_ray spot_cone, *spot = NULL;
        if (lt->type == TYN_LIGHT_SPOT) tyn__ref_spot_of(lt, &g, spot = &spot_cone);
        if (fog) {
            double alen = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]), pre[3];
            for (int ch = 0; ch < 3; ch++) pre[ch] = m->albedo[ch] * m->extinction[ch] * lt->intensity[ch] / (4 * TYN__PI);
            double D = hit ? d : fmax(g.t, 0.0) + 4.0 * (c->span + alen);
            double K[3] = {0, 0, 0};
            /* a light outside the medium's box: its light is attenuated only inside it */
            bool outside = !tyn_medium_contains(m, lt->position);
            if (brute_steps > 0) {
                /* uniform steps over the ray's part in the medium */
                double xa = m->bounded ? b0 : 0.0, xb = m->bounded ? fmin(D, b1) : D;
                double eps = 1e-7 * (c->span + D), dx = (xb - xa) / brute_steps;
                for (int i = 0; i < brute_steps && xb > xa; i++) {
                    double x = xa + (i + 0.5) * dx, p[3];
                    tyn__ref_point_on(&g, x, p);
                    if (!tyn__ref_visible(c, p, lt->position, eps)) continue;
                    double q = g.t - x, r2 = g.h * g.h + q * q, r = sqrt(r2);
                    double v = q > 0 ? g.t + g.h * g.h / (r + q) : x + r;
                    if (m->bounded) v = x + tyn__ref_in_box_to(m, p, lt->position);
                    double pt = 4 * TYN__PI * tyn_phase_eval(&s->phase, atan2(g.h, q)) * tyn__ref_falloff_at(spot, p);
                    for (int ch = 0; ch < 3; ch++) K[ch] += pt * exp(-m->extinction[ch] * (v - b0)) / r2 * dx;
                }
            } else {
                double iv[512];
                int ni = tyn__ref_lit_intervals(c, &g, lt, D, c->desc.visibility_samples, 1e-6, iv, 256);
                atomic_fetch_add_explicit(&c->intervals, ni, memory_order_relaxed);
                for (int k = 0; k < ni; k++) {
                    double x0 = iv[2 * k], x1 = iv[2 * k + 1];
                    if (!hit && k == ni - 1 && x1 >= D) x1 = INFINITY;
                    x0 = fmax(x0, b0);
                    x1 = fmin(x1, b1);
                    if (!(x1 > x0)) continue;
                    if (outside) {
                        box_light bl = {.spot = spot, .m = m, .s = lt->position, .g = &g};
                        for (int ch = 0; ch < 3; ch++) {
                            if (ch > 0 && m->extinction[ch] == m->extinction[ch - 1]) continue; /* copied below */
                            bl.k = m->extinction[ch];
                            tyn_quad_result q = tyn_ref_dss_kernel_weighted(&s->phase, bl.k, g.t, g.h, x0, x1, tyn__ref_box_weight,
                                                                            &bl, 1e-6);
                            if (!q.converged) atomic_fetch_add_explicit(&c->unconverged, 1, memory_order_relaxed);
                            K[ch] += q.value;
                            qerr += pre[ch] * q.error;
                        }
                        continue;
                    }
                    if (spot) {
                        tyn__ref_spot_stretch(c, &g, spot, x0, x1, 1e-6, pre, K, &qerr);
                        continue;
                    }
                    for (int ch = 0; ch < 3; ch++) {
                        if (ch > 0 && m->extinction[ch] == m->extinction[ch - 1]) { K[ch] = K[ch - 1]; continue; }
                        tyn_quad_result q = tyn_ref_dss_kernel(&s->phase, m->extinction[ch], g.t, g.h, x0, x1, 1e-6);
                        if (!q.converged) atomic_fetch_add_explicit(&c->unconverged, 1, memory_order_relaxed);
                        K[ch] += q.value;
                        qerr += m->albedo[ch] * m->extinction[ch] * lt->intensity[ch] / (4 * TYN__PI) * q.error;
                    }
                }
            }
            if (outside)
                for (int ch = 1; ch < 3; ch++)
                    if (m->extinction[ch] == m->extinction[ch - 1]) K[ch] = K[ch - 1];
            /* attenuated from the box's entry b0, not from the eye (brute force: already) */
            double entry = brute_steps > 0 ? 0.0 : b0;
            for (int ch = 0; ch < 3; ch++) L[ch] += pre[ch] * exp(m->extinction[ch] * entry) * K[ch];
        }
        if (!hit) continue;
        double ld[3] = {lt->position[0] - P[0], lt->position[1] - P[1], lt->position[2] - P[2]};
        double l = sqrt(ld[0] * ld[0] + ld[1] * ld[1] + ld[2] * ld[2]);
        if (!(l > 0)) continue;
        for (int i = 0; i < 3; i++) ld[i] /= l;
        double ndl = n[0] * ld[0] + n[1] * ld[1] + n[2] * ld[2];
        double rdl = R[0] * ld[0] + R[1] * ld[1] + R[2] * ld[2];
        double eps = 1e-6 * (c->span + l), po[3];
        for (int i = 0; i < 3; i++) po[i] = P[i] + n[i] * eps;
        double fall = tyn__ref_falloff_at(spot, P);
        if (ndl > 0 && fall > 0 && tyn__ref_visible(c, po, lt->position, eps)) {
            double spec = fall * (rdl > 0 ? (mat->shininess + 1) / (2 * TYN__PI) * pow(rdl, mat->shininess) : 0.0);
            double path = m->bounded ? tyn__ref_in_box_to(m, P, lt->position) : l;
            for (int ch = 0; ch < 3; ch++) {
                double att = fog ? exp(-m->extinction[ch] * path) : 1.0;
                surf[ch] += lt->intensity[ch] / (l * l) * att * (mat->diffuse[ch] / TYN__PI * ndl * fall + mat->specular[ch] * spec);
            }
        }
        if (fog && c->desc.iss != TYN_REF_ISS_OFF) {
            /* a spot's: the point light's times the falloff towards P, corrected below */
            double v[3];
            tyn__ref_iss_unoccluded(c, ob_mat, lt, l, ndl, rdl, v);
            for (int ch = 0; ch < 3; ch++) surf[ch] += fall * v[ch];
            any_spot |= spot != NULL;
        }
    }
    bool any_sun = false;
    for (int li = 0; li < s->num_lights; li++) any_sun |= c->lights[li].type == TYN_LIGHT_DIRECTIONAL;
    if (hit && fog && c->desc.iss != TYN_REF_ISS_OFF &&
        (c->desc.iss == TYN_REF_ISS_OCCLUDED || any_spot || any_sun || m->bounded)) {
        /* subtract what occlusion removes (occluded ISS), what a spot's falloff over the
         * in-scattering rays and the medium's bounds change, light by light, to 2e-3 of
         * the pixel; a light whose whole unoccluded ISS here is below 1e-4 of the pixel is
         * left as it is where the deficit is at most that (not when the light or P is
         * outside the box: the table's attenuation is then too strong). The sun's ISS is
         * the cubature itself. */
        double total = 0;
        for (int ch = 0; ch < 3; ch++)
            total += L[ch] + tyn_transmittance(m->extinction[ch], d) * surf[ch] + tyn_ambient_fog(m->ambient[ch], m->extinction[ch], d);
        for (int li = 0; li < s->num_lights; li++) {
            const tyn_light *lt = &c->lights[li];
            bool occluded = c->desc.iss == TYN_REF_ISS_OCCLUDED;
            if (lt->type == TYN_LIGHT_DIRECTIONAL) {
                qerr += tyn__ref_iss_sun(c, P, ng, n, R, mat, lt, brute_steps > 0, occluded, ISS_PIXEL_TOL * total / 3 / s->num_lights,
                                surf, d);
                continue;
            }
            if (!occluded && lt->type != TYN_LIGHT_SPOT && !m->bounded) continue;
            double ld[3] = {lt->position[0] - P[0], lt->position[1] - P[1], lt->position[2] - P[2]};
            double l = sqrt(tyn__ref_dot3(ld, ld));
            if (!(l > 0)) continue;
            for (int i = 0; i < 3; i++) ld[i] /= l;
            double v[3], bound = 0;
            tyn__ref_iss_unoccluded(c, ob_mat, lt, l, tyn__ref_dot3(n, ld), tyn__ref_dot3(R, ld), v);
            for (int ch = 0; ch < 3; ch++) bound += tyn_transmittance(m->extinction[ch], d) * v[ch];
            bool within = tyn__ref_light_and_point_in_box(m, lt, P);
            if (within && bound <= 1e-4 * total) { qerr += bound / 3; continue; }
            double fall = 1.0;
            if (lt->type == TYN_LIGHT_SPOT) {
                spot_ray sr;
                tyn__ref_spot_of(lt, &g, &sr);
                fall = tyn__ref_falloff_at(&sr, P);
            }
            qerr += tyn__ref_iss_deficit(c, P, ng, n, R, mat, lt, ld, v, brute_steps > 0, occluded, fall,
                                ISS_PIXEL_TOL * total / 3 / s->num_lights, surf, d);
        }
    }
    for (int ch = 0; ch < 3; ch++) {
        double k = fog ? m->extinction[ch] : 0.0;
        double tr = hit ? tyn_transmittance(k, ld_path) : 0.0;
        out[ch] = L[ch] + tr * surf[ch] + (fog ? tyn_ambient_fog(m->ambient[ch], k, ld_path) : 0.0);
        if (!hit && !fog) out[ch] = 0.0;
    }
    if (err_out) *err_out = qerr;
}

void tyn_ref_trace(tyn_ref_context *c, const float o[3], const float d[3], double rgb[3]) { tyn__ref_radiance(c, o, d, 0, rgb, NULL); }

void tyn_ref_trace_brute(tyn_ref_context *c, const float o[3], const float d[3], int steps, double rgb[3])
{
    tyn__ref_radiance(c, o, d, steps > 0 ? steps : 1, rgb, NULL);
}

