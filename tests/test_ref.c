/* Claim: the reference renderer's exact lit intervals and adaptive quadrature agree with
 * brute force (uniform steps, an Embree occlusion query per step) on tiny images of the
 * cases that decide volumetric shadows; its output does not depend on the thread count;
 * its unoccluded indirect single scattering is the hemisphere integral of the definition;
 * its ISS tables are shared only by the contexts given one cache. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model/internal.h"
#include "ref/internal.h"
#include "tyndall/ref.h"

#define SRC TYN_TEST_SOURCE_DIR
#define BRUTE_STEPS 40000
#define TOL 2e-3

static void load(const char *name, tyn_scene *s)
{
    char path[1024];
    tyn_error err;
    snprintf(path, sizeof path, "%s/tests/scenes/%s.json", SRC, name);
    if (!tyn_scene_load(path, s, &err)) fail_msg("%s", err.msg);
}

/* every pixel: exact vs brute force, relative to the pixel's value */
static void agrees_with_brute_force(const char *name)
{
    tyn_scene s;
    load(name, &s);
    tyn_error err;
    tyn_ref_desc d = {.iss = TYN_REF_ISS_OFF, .threads = 1};
    tyn_ref_context *c = tyn_ref_create(&s, &d, &err);
    if (!c) fail_msg("%s", err.msg);
    double worst = 0;
    int fails = 0;
    for (int y = 0; y < s.height; y++)
        for (int x = 0; x < s.width; x++) {
            float o[3], u[3];
            double a[3], b[3];
            tyn_ref_camera_ray(&s, s.width, s.height, x + 0.5, y + 0.5, o, u);
            tyn_ref_trace(c, o, u, a);
            tyn_ref_trace_brute(c, o, u, BRUTE_STEPS, b);
            for (int ch = 0; ch < 3; ch++) {
                double e = fabs(a[ch] - b[ch]) / fmax(b[ch], 1e-12);
                worst = fmax(worst, e);
                if (e > TOL) {
                    if (fails++ < 5) print_message("  %s pixel (%d, %d) channel %d: exact %.8g brute %.8g\n", name, x, y, ch, a[ch], b[ch]);
                }
            }
        }
    print_message("%-22s %dx%d pixels: largest difference from brute force %.2e\n", name, s.width, s.height, worst);
    tyn_ref_destroy(c);
    tyn_scene_release(&s);
    if (fails) fail_msg("%s: %d pixel channels differ from brute force by more than %g", name, fails, TOL);
}

static void overlapping_shadow_volumes_match_brute_force(void **state) { agrees_with_brute_force("ref-overlap"); }

/* 180 plates 5 cm apart (gl-many-crossings-360): the lit gaps between their shadows are
 * narrower than 512 visibility samples' spacing, which missed some (10 % too dark); the
 * lit intervals from the shadows' wedges find them all. Rays through the row against
 * brute force (400000 steps: 0.05 mm; 40000 are 3.6e-3 off) */
static void lit_gaps_thinner_than_the_samples_match_brute_force(void **state)
{
    tyn_scene s;
    load("gl-many-crossings-360", &s);
    tyn_error err;
    tyn_ref_desc d = {.iss = TYN_REF_ISS_OFF, .threads = 1};
    tyn_ref_context *c = tyn_ref_create(&s, &d, &err);
    if (!c) fail_msg("%s", err.msg);
    double worst = 0;
    for (int y = 17; y <= 18; y++)
        for (int x = 26; x <= 37; x++) {
            float o[3], u[3];
            double a[3], b[3];
            tyn_ref_camera_ray(&s, 64, 36, x + 0.5, y + 0.5, o, u);
            tyn_ref_trace(c, o, u, a);
            tyn_ref_trace_brute(c, o, u, 400000, b);
            double e = fabs(a[0] - b[0]) / fmax(b[0], 1e-12);
            if (e > TOL) print_message("  pixel (%d, %d) of 64x36: exact %.8g brute %.8g\n", x, y, a[0], b[0]);
            worst = fmax(worst, e);
        }
    print_message("gl-many-crossings-360: 24 rays through the row: largest difference from brute force %.2e\n", worst);
    tyn_ref_destroy(c);
    tyn_scene_release(&s);
    assert_true(worst <= TOL);
}
static void eye_inside_a_shadow_volume_matches_brute_force(void **state) { agrees_with_brute_force("ref-eye-in-shadow"); }
static void light_behind_the_eye_and_open_mesh_match_brute_force(void **state) { agrees_with_brute_force("ref-light-behind"); }
static void light_in_view_matches_brute_force(void **state) { agrees_with_brute_force("ref-light-in-view"); }
/* spot lights: the stretches clipped to the outer cone, the falloff integrated in the
 * shell (brute force: the falloff at every step) */
static void spot_light_seen_from_outside_matches_brute_force(void **state) { agrees_with_brute_force("ref-spot"); }
static void eye_inside_a_spot_cone_matches_brute_force(void **state) { agrees_with_brute_force("ref-spot-eye-inside"); }
/* A medium that ends (medium.bounds): scattering and extinction only inside the box, a
 * light's path attenuated only where it runs inside (brute force: every step's own path
 * length in the box) */
static void bounded_medium_light_inside_eye_outside_matches_brute_force(void **state)
{
    agrees_with_brute_force("ref-bounds-point");
}
static void bounded_medium_light_outside_matches_brute_force(void **state)
{
    agrees_with_brute_force("ref-bounds-light-outside");
}
/* Directional lights: the closed form over each lit stretch (brute force: the path to the
 * box's boundary towards the sun and a visibility query at every step) */
static void sunlight_through_a_window_eye_inside_matches_brute_force(void **state)
{
    agrees_with_brute_force("ref-sun-window");
}
static void sunlight_through_a_window_eye_outside_matches_brute_force(void **state)
{
    agrees_with_brute_force("ref-sun-window-outside");
}
static void grazing_sun_matches_brute_force(void **state) { agrees_with_brute_force("ref-sun-grazing"); }
static void two_suns_a_spot_and_a_point_light_match_brute_force(void **state)
{
    agrees_with_brute_force("ref-sun-mixed");
}

static void shadows_are_really_there_and_follow_casts_shadows(void **state)
{
    /* a ray under both boxes: the shadowed stretch must remove light (the brute-force
     * comparisons above are not vacuous), and objects marked casts_shadows = false must not */
    tyn_scene s, no_cast;
    load("ref-overlap", &s);
    load("ref-overlap", &no_cast);
    for (int i = 1; i < no_cast.num_objects; i++) no_cast.objects[i].casts_shadows = false;
    tyn_ref_desc d = {.iss = TYN_REF_ISS_OFF, .threads = 1};
    tyn_ref_context *a = tyn_ref_create(&s, &d, NULL), *b = tyn_ref_create(&no_cast, &d, NULL);
    float o[3] = {0, 1.0f, 6}, u[3] = {0, 0, -1};
    double la[3], lb[3], bb[3];
    tyn_ref_trace(a, o, u, la);
    tyn_ref_trace(b, o, u, lb);
    tyn_ref_trace_brute(b, o, u, BRUTE_STEPS, bb);
    assert_true(la[0] < 0.9 * lb[0]);
    assert_true(fabs(lb[0] - bb[0]) < TOL * bb[0]);
    tyn_ref_destroy(a);
    tyn_ref_destroy(b);
    tyn_scene_release(&s);
    tyn_scene_release(&no_cast);
}

/* The E tables are kept in a cache that the contexts given it share (a tool or a test
 * rendering one medium again builds them once), and a context given none has its own:
 * no process-wide state. */
static void contexts_share_iss_tables_only_through_a_cache(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_error err;
    load("ref-iss-plane", &s);
    tyn_ref_cache *cache = tyn_ref_cache_create();
    tyn_ref_desc shared = {.cache = cache, .iss = TYN_REF_ISS_UNOCCLUDED, .threads = 2},
                 alone = {.iss = TYN_REF_ISS_UNOCCLUDED, .threads = 2};
    tyn_ref_context *a = tyn_ref_create(&s, &shared, &err), *b = tyn_ref_create(&s, &shared, &err),
                    *c = tyn_ref_create(&s, &alone, &err);
    if (!a || !b || !c) fail_msg("%s", err.msg);
    assert_non_null(a->iss[0].e);
    assert_ptr_equal(a->iss[0].e, b->iss[0].e);     /* built once, for both */
    assert_ptr_not_equal(a->iss[0].e, c->iss[0].e); /* its own */
    float o[3] = {0, 1.5f, 4}, u[3] = {0, -0.6f, -0.8f};
    double la[3], lc[3];
    tyn_ref_trace(a, o, u, la);
    tyn_ref_trace(c, o, u, lc);
    for (int ch = 0; ch < 3; ch++) assert_true(la[ch] == lc[ch]); /* the same tables, built apart */
    tyn_ref_destroy(a);
    tyn_ref_destroy(c);
    tyn_ref_context *d = tyn_ref_create(&s, &shared, &err); /* after a was released: b's kept */
    assert_ptr_equal(d->iss[0].e, b->iss[0].e);
    tyn_ref_destroy(b);
    tyn_ref_destroy(d);
    tyn_ref_cache_destroy(cache);
    tyn_scene_release(&s);
}

static void output_is_identical_for_any_thread_count(void **state)
{
    tyn_scene s;
    load("ref-eye-in-shadow", &s);
    tyn_image one, two;
    tyn_error err;
    tyn_ref_desc d1 = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_UNOCCLUDED, .threads = 1, .width = 24, .height = 16};
    tyn_ref_desc d2 = d1;
    d2.threads = 2;
    if (!tyn_ref_render(&s, &d1, &one, NULL, &err) || !tyn_ref_render(&s, &d2, &two, NULL, &err)) fail_msg("%s", err.msg);
    assert_memory_equal(one.data, two.data, sizeof(float) * 3 * 24 * 16);
    tyn_image_release(&one);
    tyn_image_release(&two);
    tyn_scene_release(&s);
}

/* pixel_mask: the masked pixels alone, each as the whole image has it, the others NaN */
static void a_masked_reference_renders_its_pixels_alone_and_the_same_values(void **state)
{
    tyn_scene s;
    load("ref-eye-in-shadow", &s);
    enum { W = 26, H = 17 };
    unsigned char mask[W * H];
    int masked = 0;
    for (int i = 0; i < W * H; i++) masked += mask[i] = (unsigned char)((i % W) * 7 + (i / W) * 3) % 5 == 0;
    tyn_image full, part;
    tyn_error err;
    tyn_ref_desc d = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_UNOCCLUDED, .width = W, .height = H};
    tyn_ref_desc dm = d;
    dm.pixel_mask = mask;
    if (!tyn_ref_render(&s, &d, &full, NULL, &err) || !tyn_ref_render(&s, &dm, &part, NULL, &err)) fail_msg("%s", err.msg);
    int finite = 0, lit = 0;
    for (int i = 0; i < W * H; i++) {
        const float *p = part.data + 3 * i, *q = full.data + 3 * i;
        for (int c = 0; c < 3; c++) assert_true(mask[i] ? isfinite(p[c]) : isnan(p[c]));
        if (!mask[i]) continue;
        finite++;
        lit += q[0] > 0;
        assert_memory_equal(p, q, 3 * sizeof(float));
    }
    assert_int_equal(finite, masked);
    assert_true(lit > masked / 2); /* the values compared are not all black */
    tyn_image_release(&full);
    tyn_image_release(&part);
    tyn_scene_release(&s);
}

/* ISS on the floor, with a Lambertian and (spec > 0) a Phong lobe, against tyn_ref_surface */
static double iss_against_definition(double spec, double shininess)
{
    tyn_scene s;
    load("ref-iss-plane", &s);
    s.materials[0].specular[0] = s.materials[0].specular[1] = s.materials[0].specular[2] = (float)spec;
    s.materials[0].shininess = (float)shininess;
    tyn_error err;
    tyn_ref_desc on = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_UNOCCLUDED, .threads = 1}, off = {.iss = TYN_REF_ISS_OFF, .threads = 1};
    tyn_ref_context *a = tyn_ref_create(&s, &on, &err), *b = tyn_ref_create(&s, &off, &err);
    assert_non_null(a);
    assert_non_null(b);
    const double k = 0.3, ks = 0.27, I = 20, rho = 0.7;
    double worst = 0;
    for (int p = 0; p < 6; p++) {
        float o[3], u[3];
        tyn_ref_camera_ray(&s, s.width, s.height, 1.0 + p * 1.2, 2.0 + 0.6 * p, o, u);
        double la[3], lb[3];
        tyn_ref_trace(a, o, u, la);
        tyn_ref_trace(b, o, u, lb);
        /* where the ray meets the floor y = 0; the mirror direction of the view there */
        double tt = -o[1] / u[1], P[3] = {o[0] + tt * u[0], 0, o[2] + tt * u[2]};
        double L[3] = {0.5 - P[0], 1.5, -0.5 - P[2]}, l = sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2]);
        double R[3] = {u[0], -u[1], u[2]}, rdl = (R[0] * L[0] + R[1] * L[1] + R[2] * L[2]) / l;
        double g = rho / TYN__PI * tyn_ref_surface(&s.phase, 0, k * l, acos(L[1] / l), 1e-7).value;
        if (spec > 0) g += spec * tyn_ref_surface(&s.phase, shininess, k * l, acos(rdl), 1e-7).value;
        double want = exp(-k * tt) * ks * I / (4 * TYN__PI * l) * g;
        worst = fmax(worst, fabs((la[0] - lb[0]) - want) / want);
    }
    tyn_ref_destroy(a);
    tyn_ref_destroy(b);
    tyn_scene_release(&s);
    return worst;
}

static void unoccluded_iss_is_the_hemisphere_integral(void **state)
{
    double lambert = iss_against_definition(0, 0), phong = iss_against_definition(0.3, 20);
    print_message("unoccluded ISS vs the hemisphere (lobe) integral: Lambert %.2e, Lambert + Phong 20 %.2e\n", lambert, phong);
    assert_true(lambert < 1e-4);
    assert_true(phong < 1e-4);
}

/* The ISS of a pixel: trace with it minus trace without it (so with the attenuation to the eye) */
static void iss_of(tyn_ref_context *with, tyn_ref_context *without, const float o[3], const float u[3], bool brute,
                   double out[3])
{
    double a[3], b[3];
    if (brute) tyn_ref_trace_brute(with, o, u, 2000, a);
    else tyn_ref_trace(with, o, u, a);
    if (brute) tyn_ref_trace_brute(without, o, u, 2000, b);
    else tyn_ref_trace(without, o, u, b);
    for (int ch = 0; ch < 3; ch++) out[ch] = a[ch] - b[ch];
}

/* Occluded ISS (the unoccluded value minus the deficit: adaptive cubature over the
 * directions, exact lit intervals and Gauss-Kronrod along each) on a floor beside a
 * pillar and on the pillar, relative to the pixel: (1) against the same cubature with
 * brute-force secondary rays (uniform steps, an occlusion query each): the ray part;
 * (2) against 8 times the direction budget: the direction part. Also: it is below the
 * unoccluded ISS everywhere and occlusion really removes a good part somewhere. */
static void occluded_iss_matches_brute_force_and_converges(void **state)
{
    tyn_scene s;
    load("ref-iss-occluded", &s);
    tyn_error err;
    tyn_ref_desc occ = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_OCCLUDED, .threads = 1},
                 unocc = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_UNOCCLUDED, .threads = 1},
                 off = {.iss = TYN_REF_ISS_OFF, .threads = 1},
                 fine = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_OCCLUDED, .threads = 1, .iss_directions = 4096};
    tyn_ref_context *a = tyn_ref_create(&s, &occ, &err), *b = tyn_ref_create(&s, &unocc, &err),
                    *z = tyn_ref_create(&s, &off, &err), *f = tyn_ref_create(&s, &fine, &err);
    assert_non_null(a);
    assert_non_null(b);
    assert_non_null(z);
    assert_non_null(f);
    double worst_brute = 0, worst_fine = 0, least_ratio = 1;
    int n = 0, step = getenv("TYN_TEST_SURFACE_POINTS") ? 3 : 2;
    for (int y = 0; y < s.height; y += step)
        for (int x = (y / step) & 1; x < s.width; x += 2) {
            float o[3], u[3];
            tyn_ref_camera_ray(&s, s.width, s.height, x + 0.5, y + 0.5, o, u);
            double fast[3], brute[3], full[3], finer[3], pix[3];
            tyn_ref_trace(a, o, u, pix);
            iss_of(a, z, o, u, false, fast);
            iss_of(a, z, o, u, true, brute);
            iss_of(b, z, o, u, false, full);
            iss_of(f, z, o, u, false, finer);
            if (!(full[0] > 0)) continue;
            double eb = fabs(fast[0] - brute[0]) / pix[0], ef = fabs(fast[0] - finer[0]) / pix[0];
            worst_brute = fmax(worst_brute, eb);
            worst_fine = fmax(worst_fine, ef);
            least_ratio = fmin(least_ratio, fast[0] / full[0]);
            assert_true(fast[0] <= full[0] * (1 + 1e-9));
            if (eb > 2e-3 || ef > 5e-3)
                print_message("  pixel (%d, %d): occluded %.6g brute %.6g finer %.6g unoccluded %.6g pixel %.6g\n", x, y,
                              fast[0], brute[0], finer[0], full[0], pix[0]);
            n++;
        }
    print_message("occluded ISS, %d pixels, largest difference relative to the pixel: from brute-force rays %.2e, "
                  "from 8x the directions %.2e; least occluded/unoccluded %.3f\n",
                  n, worst_brute, worst_fine, least_ratio);
    tyn_ref_destroy(a);
    tyn_ref_destroy(b);
    tyn_ref_destroy(z);
    tyn_ref_destroy(f);
    tyn_scene_release(&s);
    assert_true(n >= 6);
    assert_true(worst_brute < 2e-3);
    assert_true(worst_fine < 5e-3);
    assert_true(least_ratio < 0.8); /* the pillar hides a good part of the fog somewhere */
}

/* A spot's ISS (the point light's times the falloff towards P, corrected by the cubature
 * of what the falloff changes along every in-scattering ray; occluded: with the lit
 * stretches too), unoccluded and occluded, on the floor and the occluder of ref-spot,
 * relative to the pixel: against brute-force secondary rays (the falloff and visibility
 * at every step) within 2e-3, against 8 times the directions within 5e-3; never above
 * the same light as a point light's, and well below it somewhere (outside the cone);
 * occluded never above unoccluded. */
static void spot_iss_matches_brute_force_and_converges(void **state)
{
    tyn_scene s, pt;
    load("ref-spot", &s);
    load("ref-spot", &pt);
    pt.lights[0].type = TYN_LIGHT_POINT;
    tyn_error err;
    tyn_ref_desc unocc = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_UNOCCLUDED, .threads = 1},
                 occ = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_OCCLUDED, .threads = 1},
                 off = {.iss = TYN_REF_ISS_OFF, .threads = 1},
                 fine = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_UNOCCLUDED, .threads = 1, .iss_directions = 4096};
    tyn_ref_context *a = tyn_ref_create(&s, &unocc, &err), *o = tyn_ref_create(&s, &occ, &err),
                    *z = tyn_ref_create(&s, &off, &err), *f = tyn_ref_create(&s, &fine, &err),
                    *p = tyn_ref_create(&pt, &unocc, &err), *pz = tyn_ref_create(&pt, &off, &err);
    assert_non_null(a);
    assert_non_null(o);
    assert_non_null(z);
    assert_non_null(f);
    assert_non_null(p);
    assert_non_null(pz);
    double worst_brute = 0, worst_brute_occ = 0, worst_fine = 0, least_ratio = 1;
    int n = 0, step = getenv("TYN_TEST_SURFACE_POINTS") ? 4 : 2; /* fewer under the sanitizers */
    for (int y = 0; y < s.height; y += 2)
        for (int x = (y / 2) & 1; x < s.width; x += step) {
            float or[3], u[3];
            tyn_ref_camera_ray(&s, s.width, s.height, x + 0.5, y + 0.5, or, u);
            double fast[3], brute[3], finer[3], occl[3], occl_brute[3], point[3], pix[3];
            tyn_ref_trace(a, or, u, pix);
            iss_of(a, z, or, u, false, fast);
            iss_of(a, z, or, u, true, brute);
            iss_of(f, z, or, u, false, finer);
            iss_of(o, z, or, u, false, occl);
            iss_of(o, z, or, u, true, occl_brute);
            iss_of(p, pz, or, u, false, point);
            if (!(point[0] > 1e-3 * pix[0])) continue;
            double eb = fabs(fast[0] - brute[0]) / pix[0], ef = fabs(fast[0] - finer[0]) / pix[0];
            double eo = fabs(occl[0] - occl_brute[0]) / pix[0];
            worst_brute = fmax(worst_brute, eb);
            worst_brute_occ = fmax(worst_brute_occ, eo);
            worst_fine = fmax(worst_fine, ef);
            least_ratio = fmin(least_ratio, fast[0] / point[0]);
            assert_true(fast[0] <= point[0] * (1 + 1e-9) + 2e-3 * pix[0]);
            assert_true(occl[0] <= fast[0] + 2e-3 * pix[0]);
            if (eb > 2e-3 || ef > 5e-3 || eo > 2e-3)
                print_message("  pixel (%d, %d): spot ISS %.6g brute %.6g finer %.6g occluded %.6g brute %.6g point %.6g "
                              "pixel %.6g\n", x, y, fast[0], brute[0], finer[0], occl[0], occl_brute[0], point[0], pix[0]);
            n++;
        }
    print_message("spot ISS, %d pixels, largest difference relative to the pixel: unoccluded from brute-force rays %.2e, "
                  "occluded %.2e, from 8x the directions %.2e; least spot/point %.3f\n",
                  n, worst_brute, worst_brute_occ, worst_fine, least_ratio);
    tyn_ref_context *all[6] = {a, o, z, f, p, pz};
    for (int i = 0; i < 6; i++) tyn_ref_destroy(all[i]);
    tyn_scene_release(&s);
    tyn_scene_release(&pt);
    assert_true(n >= 12 / step);
    assert_true(worst_brute < 2e-3);
    assert_true(worst_brute_occ < 2e-3);
    assert_true(worst_fine < 5e-3);
    assert_true(least_ratio < 0.5); /* outside the cone the falloff removes most of it */
}

/* The ISS factor of a spot at a floor point P outside its cone, straight from the volume
 * integral in the light's frame: the directions v inside the cone (Gauss-Legendre in the
 * angle to the axis, the inner cone's edge a panel edge, midpoints in the azimuth), the
 * distance s along each (Gauss-Legendre panels, dense up to 4 times P's distance; e^{-60}
 * beyond the last), each point Q = L + s v weighted by s^2
 * times the phase function, e^{-k (s + |QP|)} and the Lambert cosine at P over |QP|^2
 * (the 1/s^2 of the light and the volume element's s^2 cancel), relative to the point
 * light's Lambertian ISS at P (the surface integral, tyn_ref_surface): what the
 * reference's ISS of the spot over that of the same light as a point light must be. */
static double spot_factor_in_the_light_frame(const tyn_scene *s, const double P[3])
{
    const tyn_light *lt = &s->lights[0];
    double L[3], a[3], la = 0, lp = 0, ld[3], k = s->medium.extinction[0];
    for (int i = 0; i < 3; i++) {
        L[i] = lt->position[i];
        a[i] = lt->direction[i];
        la += a[i] * a[i];
        lp += (P[i] - L[i]) * (P[i] - L[i]);
    }
    la = sqrt(la);
    lp = sqrt(lp);
    for (int i = 0; i < 3; i++) { a[i] /= la; ld[i] = (L[i] - P[i]) / lp; }
    double e1[3] = {a[1], -a[0], 0}, e2[3], le = sqrt(e1[0] * e1[0] + e1[1] * e1[1]); /* a is not vertical here */
    for (int i = 0; i < 3; i++) e1[i] /= le;
    e2[0] = a[1] * e1[2] - a[2] * e1[1];
    e2[1] = a[2] * e1[0] - a[0] * e1[2];
    e2[2] = a[0] * e1[1] - a[1] * e1[0];
    double ci = cos(lt->inner_cone_deg * M_PI / 180), co = cos(lt->outer_cone_deg * M_PI / 180), sum = 0;
    const double *gx = tyn__gauss_nodes(4), *gw = tyn__gauss_weights(4);
    enum { NC = 16, NF = 128, NS = 100 };
    for (int part = 0; part < 2; part++) {
        double c0 = part ? lt->inner_cone_deg : 0, c1 = part ? lt->outer_cone_deg : lt->inner_cone_deg;
        c0 *= M_PI / 180;
        c1 *= M_PI / 180;
        for (int ic = 0; ic < NC * 4; ic++) {
            double dc = (c1 - c0) / NC, c = c0 + (ic / 4 + gx[ic % 4]) * dc, wc = gw[ic % 4] * dc * sin(c);
            double s2 = tyn_spot_falloff(cos(c), ci, co);
            for (int jf = 0; jf < NF; jf++) {
                double f = (jf + 0.5) * 2 * M_PI / NF, v[3], acc = 0;
                for (int q = 0; q < 3; q++) v[q] = cos(c) * a[q] + sin(c) * (cos(f) * e1[q] + sin(f) * e2[q]);
                for (int is = 0; is < NS * 4; is++) { /* [0, 4 l] in 3/4 of the panels, then to 4 l + 60 / k */
                    int pnl = is / 4, near = pnl < 3 * NS / 4;
                    double ds = near ? 4 * lp / (3 * NS / 4) : 60 / k / (NS / 4);
                    double x = (near ? 0 : 4 * lp) + ((near ? pnl : pnl - 3 * NS / 4) + gx[is % 4]) * ds;
                    double QP[3], d = 0, cn, cs = 0;
                    for (int q = 0; q < 3; q++) { QP[q] = L[q] + x * v[q] - P[q]; d += QP[q] * QP[q]; }
                    d = sqrt(d);
                    cn = QP[1] / d; /* the floor's normal is y */
                    if (!(cn > 0)) continue;
                    for (int q = 0; q < 3; q++) cs -= v[q] * QP[q] / d; /* v against the way to P */
                    acc += gw[is % 4] * ds * tyn_phase_eval(&s->phase, acos(fmax(-1.0, fmin(1.0, cs)))) *
                           exp(-k * (x + d)) * cn / (d * d);
                }
                sum += wc * (2 * M_PI / NF) * s2 * acc;
            }
        }
    }
    double G = tyn_ref_surface(&s->phase, 0, k * lp, acos(ld[1]), 1e-7).value;
    return 4 * M_PI * lp * sum / G;
}

/* A spot with a nearly hard edge (29 / 30 degrees) and a forward phase function
 * (gl-spot-hard-edge): on floor points outside its cone, near its edge and far from it,
 * the reference's unoccluded ISS over that of the same light as a point light against
 * the volume integral over the cone (spot_factor_in_the_light_frame) within 1 %. Seen
 * from such a point the cone's edge runs along two azimuths around the direction to the
 * light at every polar angle; the cubature's first cells used to straddle them and
 * missed 7-10 % of the ISS there. */
static void hard_edged_spot_iss_is_the_integral_over_its_cone(void **state)
{
    tyn_scene s, pt;
    load("gl-spot-hard-edge", &s);
    load("gl-spot-hard-edge", &pt);
    pt.lights[0].type = TYN_LIGHT_POINT;
    tyn_error err;
    tyn_ref_desc on = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_UNOCCLUDED, .threads = 1}, off = {.iss = TYN_REF_ISS_OFF, .threads = 1};
    tyn_ref_context *a = tyn_ref_create(&s, &on, &err), *z = tyn_ref_create(&s, &off, &err),
                    *p = tyn_ref_create(&pt, &on, &err), *pz = tyn_ref_create(&pt, &off, &err);
    assert_non_null(a);
    assert_non_null(z);
    assert_non_null(p);
    assert_non_null(pz);
    const double pixels[][2] = {{21.5, 40.5}, {16.5, 33.5}, {24.5, 35.5}, {14.5, 32.5}}; /* of 64 x 48 */
    int n = getenv("TYN_TEST_SURFACE_POINTS") ? 2 : 4;
    double worst = 0;
    for (int i = 0; i < n; i++) {
        float o[3], u[3];
        tyn_ref_camera_ray(&s, 64, 48, pixels[i][0], pixels[i][1], o, u);
        double t = -o[1] / u[1], P[3] = {o[0] + t * u[0], 0, o[2] + t * u[2]}, spot[3], point[3];
        iss_of(a, z, o, u, false, spot);
        iss_of(p, pz, o, u, false, point);
        double want = spot_factor_in_the_light_frame(&s, P), got = spot[0] / point[0];
        print_message("  P (%.2f, 0, %.2f): reference's spot/point ISS %.5f, integral over the cone %.5f\n", P[0], P[2],
                      got, want);
        worst = fmax(worst, fabs(got / want - 1));
    }
    print_message("hard-edged spot ISS: largest difference from the integral over the cone %.2e (relative)\n", worst);
    tyn_ref_context *all[4] = {a, z, p, pz};
    for (int i = 0; i < 4; i++) tyn_ref_destroy(all[i]);
    tyn_scene_release(&s);
    tyn_scene_release(&pt);
    assert_true(worst < 1e-2);
}

/* The ISS of the sun on a matte floor at the bottom of a slab of isotropic haze of depth
 * H (ref-sun-iss-slab: wide enough to be infinite), the sun straight down: along the
 * backward ray at cosine mu from the zenith the sunlight's path is H - s mu, so
 * L(mu) = sigma_s E / (4 pi) e^{-k H} (1 - e^{-k H (1 - mu) / mu}) / (k (1 - mu)) and the
 * ISS is rho / pi 2 pi int_0^1 mu L(mu) dmu (Simpson, 20000 intervals): against the
 * reference's cubature of sun_arriving, unoccluded and occluded (nothing hides the sky),
 * within its target, 2e-3 of the pixel. */
static void sun_iss_over_a_slab_is_its_closed_form(void **state)
{
    tyn_scene s;
    load("ref-sun-iss-slab", &s);
    double k = s.medium.extinction[0], H = s.medium.bounds_max[1], E = s.lights[0].intensity[0];
    double sigma = s.medium.albedo[0] * k, rho = s.materials[s.objects[0].material].diffuse[0], sum = 0;
    int N = 20000;
    for (int i = 0; i <= N; i++) {
        double mu = (double)i / N, f = 0;
        if (mu > 0) f = mu * (mu < 1 ? -expm1(-k * H * (1 - mu) / mu) / (k * (1 - mu)) : H);
        sum += f * (i == 0 || i == N ? 1 : i % 2 ? 4 : 2);
    }
    double want = rho / TYN__PI * 2 * TYN__PI * sigma * E / (4 * TYN__PI) * exp(-k * H) * sum / (3.0 * N);
    const float o[3] = {0, 2, 0}, u[3] = {0, -1, 0};
    tyn_error err;
    double worst = 0;
    for (int mode = 0; mode < 2; mode++) {
        tyn_ref_desc with = {.cache = tyn_test_ref_cache(), .iss = mode ? TYN_REF_ISS_OCCLUDED : TYN_REF_ISS_UNOCCLUDED, .threads = 1},
                     off = {.iss = TYN_REF_ISS_OFF, .threads = 1};
        tyn_ref_context *a = tyn_ref_create(&s, &with, &err), *z = tyn_ref_create(&s, &off, &err);
        if (!a || !z) fail_msg("%s", err.msg);
        double got[3], pix[3], T = exp(-k * 2.0); /* to the floor: 2 m of haze to the eye */
        iss_of(a, z, o, u, false, got);
        tyn_ref_trace(a, o, u, pix);
        double e = fabs(got[0] - T * want) / pix[0];
        print_message("sun ISS over the slab, %s: %.8g, closed form %.8g (%.2e of it, %.2e of the pixel)\n",
                      mode ? "occluded" : "unoccluded", got[0] / T, want, fabs(got[0] / T - want) / want, e);
        worst = fmax(worst, e);
        tyn_ref_destroy(a);
        tyn_ref_destroy(z);
    }
    tyn_scene_release(&s);
    assert_true(want > 0);
    assert_true(worst < 2e-3);
}

/* The ISS of the sun on the ground outside a dense box of haze (2000 x 1000 x 2000 m,
 * k = 1 per metre), in the box's shade, where only the box's glow lights it: a skin about
 * 1 m thick along the edges of the face it sees with the faces the sunlight enters
 * through. Against the area integral over that face on a grid graded towards those edges
 * (1500 x 1500 cells, converged to 1e-4), unoccluded and occluded (nothing is in the
 * way), within 3e-3: the directions' cells had missed the skin, 20 times too dark. */
static void sun_iss_outside_a_dense_box_is_its_area_integral(void **state)
{
    const char *json =
        "{\"camera\": {\"position\": [-1600, 1.7, 200], \"target\": [0, 1.7, 0], \"near\": 1e-3, \"far\": 1e5},"
        " \"medium\": {\"extinction\": 1, \"albedo\": 0.9, \"phase\": {\"type\": \"henyey-greenstein\", \"g\": 0.6},"
        "  \"bounds\": {\"min\": [-1000, -10, -1000], \"max\": [1000, 1000, 1000]}},"
        " \"lights\": [{\"type\": \"directional\", \"direction\": [-0.5, -0.7, -0.3], \"intensity\": 3}],"
        " \"materials\": [{\"name\": \"matte\", \"diffuse\": 0.5}],"
        " \"objects\": [{\"type\": \"plane\", \"size\": 8000, \"material\": \"matte\"}]}";
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_parse_json(json, strlen(json), "dense-box", &s, &err)) fail_msg("%s", err.msg);
    const tyn_medium *m = &s.medium;
    double w[3] = {0.5, 0.7, 0.3}, lw = sqrt(0.83), k = m->extinction[0];
    for (int i = 0; i < 3; i++) w[i] /= lw;
    const double pts[][2] = {{-1600, 200}, {-1300, 150}, {-1100, -500}};
    double worst = 0, want[3] = {0, 0, 0};
    for (int mode = 0; mode < 2; mode++) {
        tyn_ref_desc with = {.cache = tyn_test_ref_cache(), .iss = mode ? TYN_REF_ISS_OCCLUDED : TYN_REF_ISS_UNOCCLUDED, .threads = 1},
                     off = {.iss = TYN_REF_ISS_OFF, .threads = 1};
        tyn_ref_context *a = tyn_ref_create(&s, &with, &err), *z = tyn_ref_create(&s, &off, &err);
        if (!a || !z) fail_msg("%s", err.msg);
        for (size_t p = 0; p < sizeof pts / sizeof *pts; p++) {
            double P[3] = {pts[p][0], 0, pts[p][1]}, fx = m->bounds_min[0], sum = 0;
            double ylo = m->bounds_min[1], yhi = m->bounds_max[1], zlo = m->bounds_min[2], zhi = m->bounds_max[2];
            enum { N = 1500 };
            for (int i = 0; i < N && mode == 0; i++) {
                double y0 = yhi - (yhi - ylo) * pow((double)i / N, 4), y1 = yhi - (yhi - ylo) * pow((double)(i + 1) / N, 4);
                for (int j = 0; j < N; j++) {
                    double z0 = zhi - (zhi - zlo) * pow((double)j / N, 4), z1 = zhi - (zhi - zlo) * pow((double)(j + 1) / N, 4);
                    double v[3] = {fx - P[0], 0.5 * (y0 + y1) - P[1], 0.5 * (z0 + z1) - P[2]};
                    double r2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2], r = sqrt(r2), u[3] = {v[0] / r, v[1] / r, v[2] / r};
                    if (!(u[1] > 0)) continue;
                    double lo, hi;
                    tyn_medium_span(m, P, u, &lo, &hi);
                    if (!(hi > lo)) continue;
                    double c = u[0] * w[0] + u[1] * w[1] + u[2] * w[2];
                    sum += tyn_phase_eval(&s.phase, acos(fmax(-1.0, fmin(1.0, c)))) * tyn_sun_stretch(m, P, u, w, k, lo, lo, hi) *
                           u[1] / TYN__PI * (fabs(v[0]) / r) / r2 * (y0 - y1) * (z0 - z1);
                }
            }
            if (mode == 0) want[p] = s.materials[0].diffuse[0] * m->albedo[0] * k * s.lights[0].intensity[0] * sum;
            const float o[3] = {(float)P[0], 2, (float)P[2]}, u[3] = {0, -1, 0};
            double got[3];
            iss_of(a, z, o, u, false, got);
            double e = fabs(got[0] / want[p] - 1);
            print_message("  %s, ground at (%g, 0, %g): reference %.6g, area integral %.6g (%.2e)\n",
                          mode ? "occluded" : "unoccluded", P[0], P[2], got[0], want[p], e);
            worst = fmax(worst, e);
        }
        tyn_ref_destroy(a);
        tyn_ref_destroy(z);
    }
    print_message("sun ISS outside a dense box: largest difference from the area integral %.2e\n", worst);
    tyn_scene_release(&s);
    assert_true(worst < 3e-3);
}

/* The ISS of every light in a scene where it is a cubature over the directions (the sun;
 * any light in a medium that ends: the table's value corrected by what the box removes
 * or adds along every in-scattering ray), unoccluded and occluded, on every second
 * surface pixel of the scene, relative to the pixel: against the same cubature with
 * brute-force secondary rays within brute_max (occluded; unoccluded 2e-3), against 8x
 * the directions within fine_max and 2e-3 on average, occluded never above unoccluded;
 * returns the least occluded / unoccluded ratio. */
static double cubature_iss_agrees(const char *name, int step, double brute_max, double fine_max)
{
    tyn_scene s;
    load(name, &s);
    tyn_error err;
    tyn_ref_desc occ = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_OCCLUDED, .threads = 1},
                 unocc = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_UNOCCLUDED, .threads = 1},
                 off = {.iss = TYN_REF_ISS_OFF, .threads = 1},
                 fine = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_OCCLUDED, .threads = 1, .iss_directions = 4096};
    tyn_ref_context *a = tyn_ref_create(&s, &occ, &err), *b = tyn_ref_create(&s, &unocc, &err),
                    *z = tyn_ref_create(&s, &off, &err), *f = tyn_ref_create(&s, &fine, &err);
    if (!a || !b || !z || !f) fail_msg("%s: %s", name, err.msg);
    double worst_brute = 0, worst_brute_u = 0, worst_fine = 0, mean_fine = 0, least_ratio = 1;
    int n = 0;
    for (int y = 0; y < s.height; y += step)
        for (int x = (y / step) & 1; x < s.width; x += 2) {
            float o[3], u[3];
            tyn_ref_camera_ray(&s, s.width, s.height, x + 0.5, y + 0.5, o, u);
            double fast[3], brute[3], full[3], full_brute[3], finer[3], pix[3];
            tyn_ref_trace(a, o, u, pix);
            iss_of(a, z, o, u, false, fast);
            iss_of(b, z, o, u, false, full);
            assert_true(isfinite(pix[0]) && isfinite(fast[0]) && isfinite(full[0]));
            if (!(full[0] > 1e-3 * pix[0])) continue;
            iss_of(a, z, o, u, true, brute);
            iss_of(b, z, o, u, true, full_brute);
            iss_of(f, z, o, u, false, finer);
            double eb = fabs(fast[0] - brute[0]) / pix[0], eu = fabs(full[0] - full_brute[0]) / pix[0];
            double ef = fabs(fast[0] - finer[0]) / pix[0];
            worst_brute = fmax(worst_brute, eb);
            worst_brute_u = fmax(worst_brute_u, eu);
            worst_fine = fmax(worst_fine, ef);
            mean_fine += ef;
            least_ratio = fmin(least_ratio, fast[0] / full[0]);
            if (eb > 2e-3 || eu > 2e-3 || ef > 5e-3 || fast[0] > full[0] + 2e-3 * pix[0])
                print_message("  %s pixel (%d, %d): occluded %.6g brute %.6g finer %.6g unoccluded %.6g brute %.6g "
                              "pixel %.6g\n", name, x, y, fast[0], brute[0], finer[0], full[0], full_brute[0], pix[0]);
            assert_true(fast[0] <= full[0] + 2e-3 * pix[0]);
            n++;
        }
    print_message("%s ISS, %d pixels, largest difference relative to the pixel: from brute-force rays %.2e occluded, "
                  "%.2e unoccluded, from 8x the directions %.2e (mean %.2e); least occluded/unoccluded %.3f\n",
                  name, n, worst_brute, worst_brute_u, worst_fine, mean_fine / fmax(n, 1), least_ratio);
    tyn_ref_context *all[4] = {a, b, z, f};
    for (int i = 0; i < 4; i++) tyn_ref_destroy(all[i]);
    tyn_scene_release(&s);
    assert_true(n >= 4);
    assert_true(worst_brute < brute_max);
    assert_true(worst_brute_u < 2e-3);
    assert_true(worst_fine < fine_max);
    assert_true(mean_fine / n < 2e-3);
    return least_ratio;
}

static void sun_iss_matches_brute_force_and_converges(void **state)
{
    /* the room's walls hide most of the sky's haze from the floor somewhere; the occluded
     * cubature converges slowest beside the table, whose silhouette cuts the beam seen from
     * the floor (1.1e-2 of the pixel there at the default budget, 5e-4 on average; the
     * brute-force rays' cubature takes another path there: 1.2e-3 on every second pixel,
     * 3.2e-3 on every third) */
    assert_true(cubature_iss_agrees("ref-sun-window", getenv("TYN_TEST_SURFACE_POINTS") ? 3 : 2, 5e-3, 1.5e-2) < 0.8);
}

static void bounded_iss_matches_brute_force_and_converges(void **state)
{
    cubature_iss_agrees("ref-bounds-point", 3, 2e-3, 5e-3); /* every third pixel: at least 4 on the surfaces */
    cubature_iss_agrees("ref-bounds-light-outside", 3, 2e-3, 5e-3);
}

/* A lone Lambertian floor hides nothing from its own upper hemisphere: occluded = unoccluded */
static void occluded_iss_of_a_lone_floor_is_the_unoccluded_one(void **state)
{
    tyn_scene s;
    load("ref-iss-plane", &s);
    tyn_error err;
    tyn_ref_desc occ = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_OCCLUDED, .threads = 1},
                 unocc = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_UNOCCLUDED, .threads = 1};
    tyn_ref_context *a = tyn_ref_create(&s, &occ, &err), *b = tyn_ref_create(&s, &unocc, &err);
    assert_non_null(a);
    assert_non_null(b);
    double worst = 0;
    for (int p = 0; p < 6; p++) {
        float o[3], u[3];
        tyn_ref_camera_ray(&s, s.width, s.height, 1.0 + p * 1.2, 2.0 + 0.6 * p, o, u);
        double la[3], lb[3];
        tyn_ref_trace(a, o, u, la);
        tyn_ref_trace(b, o, u, lb);
        worst = fmax(worst, fabs(la[0] - lb[0]) / lb[0]);
    }
    print_message("lone floor: occluded vs unoccluded ISS %.2e\n", worst);
    tyn_ref_destroy(a);
    tyn_ref_destroy(b);
    tyn_scene_release(&s);
    assert_true(worst < 1e-9);
}

/* An ISS direction budget below the cubature's first level is refused, naming the field,
 * not silently raised; 0 (the default) and the minimum are accepted */
static void too_few_iss_directions_are_refused(void **state)
{
    tyn_scene s;
    load("ref-iss-occluded", &s);
    tyn_error err;
    int bad[] = {1, 100, TYN_REF_ISS_DIRECTIONS_MIN - 1, -5};
    for (int i = 0; i < 4; i++) {
        tyn_ref_desc d = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_OCCLUDED, .threads = 1, .iss_directions = bad[i]};
        err.msg[0] = 0;
        assert_null(tyn_ref_create(&s, &d, &err));
        assert_non_null(strstr(err.msg, "iss_directions"));
    }
    int good[] = {0, TYN_REF_ISS_DIRECTIONS_MIN};
    for (int i = 0; i < 2; i++) {
        tyn_ref_desc d = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_OCCLUDED, .threads = 1, .iss_directions = good[i]};
        tyn_ref_context *c = tyn_ref_create(&s, &d, &err);
        assert_non_null(c);
        tyn_ref_destroy(c);
    }
    tyn_scene_release(&s);
}

/* The ground truth is watertight: a wall of four boxes meeting at its middle, a light
 * behind it, the eye in front on the light's line, in fog. Every camera ray aimed exactly
 * at a shared edge or vertex (the boxes' seams, the faces' diagonals) must stop on the
 * wall, and every shadow ray from the fog in front (all of which cross the wall on its
 * x = 0 seam) must be blocked: the radiance is exactly 0. */
static void rays_through_shared_edges_and_vertices_are_stopped(void **state)
{
    (void)state;
    const char *json =
        "{\"camera\": {\"position\": [0, 1, 5], \"target\": [0, 1, 0], \"fov_y\": 60},"
        " \"image\": {\"width\": 8, \"height\": 8},"
        " \"medium\": {\"extinction\": 0.2, \"albedo\": 0.9, \"phase\": {\"type\": \"isotropic\"}},"
        " \"lights\": [{\"position\": [0, 1, -3], \"intensity\": 50}],"
        " \"objects\": [{\"type\": \"box\", \"min\": [-2, 0, -0.1], \"max\": [0, 1, 0]},"
        "  {\"type\": \"box\", \"min\": [0, 0, -0.1], \"max\": [2, 1, 0]},"
        "  {\"type\": \"box\", \"min\": [-2, 1, -0.1], \"max\": [0, 2, 0]},"
        "  {\"type\": \"box\", \"min\": [0, 1, -0.1], \"max\": [2, 2, 0]}]}";
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_parse_json(json, strlen(json), "seams", &s, &err)) fail_msg("%s", err.msg);
    tyn_ref_context *c = tyn_ref_create(&s, &(tyn_ref_desc){.iss = TYN_REF_ISS_OFF, .threads = 1}, &err);
    if (!c) fail_msg("%s", err.msg);
    const float o[3] = {0, 1, 5};
    /* points on the wall's front (z = 0): the vertex the four boxes share, points along
     * the seams, the corners' diagonals of each box face */
    const float pts[][2] = {{0, 1}, {0, 0.5f}, {0, 1.5f}, {0, 0.25f}, {-1, 1}, {1, 1}, {-0.5f, 1},
                            {0.5f, 0.5f}, {-0.5f, 0.5f}, {1.5f, 1.5f}, {-1.25f, 1.75f}, {0, 0.999999f}};
    int leaks = 0;
    for (size_t i = 0; i < sizeof pts / sizeof *pts; i++) {
        float d[3] = {pts[i][0] - o[0], pts[i][1] - o[1], 0 - o[2]};
        float l = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (int k = 0; k < 3; k++) d[k] /= l;
        double rgb[3];
        tyn_ref_trace(c, o, d, rgb);
        if (rgb[0] != 0 || rgb[1] != 0 || rgb[2] != 0) {
            print_message("  towards (%g, %g, 0): radiance %g %g %g\n", pts[i][0], pts[i][1], rgb[0], rgb[1], rgb[2]);
            leaks++;
        }
    }
    tyn_ref_destroy(c);
    tyn_scene_release(&s);
    assert_int_equal(leaks, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(overlapping_shadow_volumes_match_brute_force),
        cmocka_unit_test(lit_gaps_thinner_than_the_samples_match_brute_force),
        cmocka_unit_test(contexts_share_iss_tables_only_through_a_cache),
        cmocka_unit_test(rays_through_shared_edges_and_vertices_are_stopped),
        cmocka_unit_test(eye_inside_a_shadow_volume_matches_brute_force),
        cmocka_unit_test(light_behind_the_eye_and_open_mesh_match_brute_force),
        cmocka_unit_test(light_in_view_matches_brute_force),
        cmocka_unit_test(spot_light_seen_from_outside_matches_brute_force),
        cmocka_unit_test(eye_inside_a_spot_cone_matches_brute_force),
        cmocka_unit_test(bounded_medium_light_inside_eye_outside_matches_brute_force),
        cmocka_unit_test(bounded_medium_light_outside_matches_brute_force),
        cmocka_unit_test(sunlight_through_a_window_eye_inside_matches_brute_force),
        cmocka_unit_test(sunlight_through_a_window_eye_outside_matches_brute_force),
        cmocka_unit_test(grazing_sun_matches_brute_force),
        cmocka_unit_test(two_suns_a_spot_and_a_point_light_match_brute_force),
        cmocka_unit_test(shadows_are_really_there_and_follow_casts_shadows),
        cmocka_unit_test(output_is_identical_for_any_thread_count),
        cmocka_unit_test(a_masked_reference_renders_its_pixels_alone_and_the_same_values),
        cmocka_unit_test(unoccluded_iss_is_the_hemisphere_integral),
        cmocka_unit_test(occluded_iss_matches_brute_force_and_converges),
        cmocka_unit_test(occluded_iss_of_a_lone_floor_is_the_unoccluded_one),
        cmocka_unit_test(spot_iss_matches_brute_force_and_converges),
        cmocka_unit_test(hard_edged_spot_iss_is_the_integral_over_its_cone),
        cmocka_unit_test(sun_iss_over_a_slab_is_its_closed_form),
        cmocka_unit_test(sun_iss_outside_a_dense_box_is_its_area_integral),
        cmocka_unit_test(sun_iss_matches_brute_force_and_converges),
        cmocka_unit_test(bounded_iss_matches_brute_force_and_converges),
        cmocka_unit_test(too_few_iss_directions_are_refused),
    };
    tyn_test_filter_from_env();
    return cmocka_run_group_tests(tests, NULL, NULL);
}
