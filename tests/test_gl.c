/* Claim: the GL renderer's images are within 1% relative L1 of the reference renderer,
 * with at most 1% of the pixels over 5% relative error: `full` (volumetric and surface
 * shadows) against the reference with --no-iss or --iss-unoccluded in the cases that
 * decide volumetric shadows, `scatter` on scenes without occluders, `classic` against
 * the reference without medium; no GL error, no NaN or Inf, the same image twice.
 * On failure the two images and the error map are written to TYN_TEST_OUT. */
#include "testutil_gl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tyndall/geom.h"
#include "tyndall/ref.h"

/* s rendered by a renderer of rd, twice: no GL error, the same frame both times; the first */
static tyn_image render_twice(const tyn_scene *s, const tyn_renderer_desc *rd)
{
    tyn_error err;
    tyn_renderer *r = tyn_renderer_create(s, rd, &err);
    if (!r) fail_msg("%s", err.msg);
    tyn_image a, a2;
    if (!tyn_renderer_render(r, 0.0f, &err) || !tyn_renderer_read(r, &a, &err)) fail_msg("%s", err.msg);
    if (!tyn_renderer_render(r, 0.0f, &err) || !tyn_renderer_read(r, &a2, &err)) fail_msg("%s", err.msg);
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    assert_memory_equal(a.data, a2.data, sizeof(float) * 3 * (size_t)a.width * a.height);
    tyn_renderer_destroy(r);
    tyn_image_release(&a2);
    return a;
}

/* s rendered by a renderer of rd (twice, the same) against the reference of the same size
 * with iss (cached), within max_rel_l1 and max_over_5 of the pixels over 5 %; the images
 * and the error map in TYN_TEST_OUT when not */
static bool renders_as_the_reference(const tyn_scene *s, const tyn_renderer_desc *rd, tyn_ref_iss iss,
                                     const char *label, double max_rel_l1, double max_over_5)
{
    tyn_error err;
    tyn_image a = render_twice(s, rd), b;
    tyn_ref_desc d = {.cache = tyn_test_ref_cache(), .iss = iss, .width = rd->width, .height = rd->height};
    if (!tyn_ref_render(s, &d, &b, NULL, &err)) fail_msg("%s", err.msg);
    bool ok = tyn_test_expect_image(label, &a, &b, max_rel_l1, max_over_5, NULL);
    tyn_image_release(&a);
    tyn_image_release(&b);
    return ok;
}

/* name: a file under tests/scenes, or a built-in scene; phase: NULL to keep the scene's */
static void matches_reference_sized(const char *name, tyn_render_mode mode, bool iss, const tyn_phase_desc *phase,
                                    tyn_dss_method dss, int W, int H)
{
    tyn_scene s;
    tyn_error err;
    tyn_test_load_scene(name, &s);
    if (phase) {
        tyn_phase_release(&s.phase);
        if (!tyn_phase_init(phase, &s.phase, &err)) fail_msg("%s", err.msg);
    }
    if (mode == TYN_MODE_CLASSIC) s.has_medium = false; /* the reference of classic: no medium */
    tyn_renderer_desc rd = {.mode = mode, .no_iss = !iss, .width = W, .height = H, .dss = dss};
    char label[96];
    snprintf(label, sizeof label, "%s %s iss %s%s", name,
             mode == TYN_MODE_CLASSIC ? "classic" : mode == TYN_MODE_SCATTER ? "scatter" : "full", iss ? "on" : "off",
             dss == TYN_DSS_EXACT ? " dss exact" : "");
    bool ok = renders_as_the_reference(&s, &rd, iss ? TYN_REF_ISS_UNOCCLUDED : TYN_REF_ISS_OFF, label, 0.01, 0.01);
    tyn_scene_release(&s);
    if (!ok) fail_msg("%s: outside 1%% relative L1 / 1%% of pixels over 5%% (images in TYN_TEST_OUT)", name);
}

static void matches_reference_with(const char *name, tyn_render_mode mode, bool iss, const tyn_phase_desc *phase,
                                   tyn_dss_method dss)
{
    matches_reference_sized(name, mode, iss, phase, dss, 160, 120);
}

static void matches_reference(const char *name, tyn_render_mode mode, bool iss)
{
    matches_reference_with(name, mode, iss, NULL, TYN_DSS_TABLE);
}

static void glow_with_iss_matches_the_reference(void **state) { matches_reference("gl-glow", TYN_MODE_SCATTER, true); }
static void glow_without_iss_matches_the_reference(void **state) { matches_reference("gl-glow", TYN_MODE_SCATTER, false); }
static void rgb_medium_three_lights_light_behind_the_eye_match(void **state)
{
    matches_reference("gl-rgb-three-lights", TYN_MODE_SCATTER, true);
}
static void classic_matches_the_reference_without_medium(void **state)
{
    matches_reference("gl-clear-air", TYN_MODE_CLASSIC, false);
}

static void full_two_overlapping_volumes(void **state) { matches_reference("ref-overlap", TYN_MODE_FULL, false); }
static void full_eye_inside_a_shadow_volume(void **state) { matches_reference("ref-eye-in-shadow", TYN_MODE_FULL, false); }
static void full_light_behind_the_eye_open_mesh_rgb(void **state) { matches_reference("ref-light-behind", TYN_MODE_FULL, false); }
/* faces cast a shadow whichever side faces the light (as the reference's rays see them):
 * a light inside a closed box, all of whose faces point away from it (GL lit the fog
 * around it: relative L1 2.8e6 with the housing's light alone), and a light below a
 * one-sided ground plane seen from above (4.5e4) */
static void full_light_inside_a_closed_box(void **state) { matches_reference("gl-light-in-closed-box", TYN_MODE_FULL, false); }
static void classic_light_inside_a_closed_box(void **state)
{
    matches_reference("gl-light-in-closed-box", TYN_MODE_CLASSIC, false);
}
static void full_light_under_a_one_sided_plane(void **state)
{
    matches_reference("gl-light-under-one-sided-plane", TYN_MODE_FULL, false);
}
static void full_light_in_view(void **state) { matches_reference("ref-light-in-view", TYN_MODE_FULL, false); }
static void full_occluder_crossing_the_near_plane(void **state) { matches_reference("gl-near-plane", TYN_MODE_FULL, false); }
/* the camera's depth is 32-bit float with reversed Z: a near plane of 1e-7 m (with far
 * 1000 m) renders as the default 0.05 does; the 24-bit standard depth it had lost the
 * depth tests (relative L1 1.39 full, 1.71 classic) */
static void full_near_plane_of_1e_7(void **state) { matches_reference("gl-near-plane-1e-7", TYN_MODE_FULL, false); }
static void classic_near_plane_of_1e_7(void **state) { matches_reference("gl-near-plane-1e-7", TYN_MODE_CLASSIC, false); }
static void full_with_iss_matches_iss_unoccluded(void **state) { matches_reference("ref-eye-in-shadow", TYN_MODE_FULL, true); }
static void classic_with_surface_shadows(void **state) { matches_reference("ref-overlap", TYN_MODE_CLASSIC, false); }
/* classic counts its shadows in the stencil buffer from the CPU's count at the eye */
static void classic_eye_inside_a_shadow_volume(void **state) { matches_reference("ref-eye-in-shadow", TYN_MODE_CLASSIC, false); }
static void classic_occluder_crossing_the_near_plane(void **state) { matches_reference("gl-near-plane", TYN_MODE_CLASSIC, false); }
static void classic_paper_1(void **state) { matches_reference("paper-1", TYN_MODE_CLASSIC, false); }
static void full_sixteen_lights(void **state) { matches_reference("gl-sixteen-lights", TYN_MODE_FULL, false); }
static void full_fig1(void **state) { matches_reference("fig1", TYN_MODE_FULL, true); }
static void full_paper_1(void **state) { matches_reference("paper-1", TYN_MODE_FULL, false); }

/* Spot lights: the lit stretches clipped to the cone, the falloff shell integrated
 * (light.frag), the surfaces' direct light times the falloff, shadows as a point light's */
static void full_spot_seen_from_outside_its_cone(void **state) { matches_reference("ref-spot", TYN_MODE_FULL, false); }
static void full_spot_seen_from_outside_exact_kernel(void **state)
{
    matches_reference_with("ref-spot", TYN_MODE_FULL, false, NULL, TYN_DSS_EXACT);
}
/* inner = 0: the whole cone is falloff shell */
static void full_eye_inside_a_spot_cone(void **state) { matches_reference("ref-spot-eye-inside", TYN_MODE_FULL, false); }
static void full_spot_cone_crossing_the_near_plane(void **state)
{
    matches_reference("gl-spot-near-plane", TYN_MODE_FULL, false);
}
static void full_spot_overlapping_volumes_and_a_point_light(void **state)
{
    matches_reference("gl-spot-overlap", TYN_MODE_FULL, false);
}
static void full_spot_nearly_hard_edge_forward_phase(void **state)
{
    matches_reference("gl-spot-hard-edge", TYN_MODE_FULL, false);
}
static void scatter_spot_wide_shell_looking_at_the_light(void **state)
{
    matches_reference("gl-spot-wide-shell", TYN_MODE_SCATTER, false);
}
static void full_street(void **state) { matches_reference("street", TYN_MODE_FULL, false); }
static void full_window(void **state) { matches_reference("window", TYN_MODE_FULL, false); }
/* a medium that ends (medium.bounds): the stretches clipped to the box and attenuated
 * from its entry, the sky's ambient over the ray's part in it; a light outside the box
 * (its path's part in the box, by a weighted mean over each stretch) */
static void full_bounded_medium_light_inside_eye_outside(void **state)
{
    matches_reference("ref-bounds-point", TYN_MODE_FULL, false);
}
static void full_bounded_medium_light_outside(void **state)
{
    matches_reference("ref-bounds-light-outside", TYN_MODE_FULL, false);
}
/* Directional lights: volumes extruded along the direction, the count at the eye towards
 * the sun, each lit stretch in closed form in the box (light.frag's sun_stretch) */
static void full_sunlight_through_a_window_eye_inside(void **state)
{
    matches_reference("ref-sun-window", TYN_MODE_FULL, false);
}
static void full_sunlight_through_a_window_eye_outside(void **state)
{
    matches_reference("ref-sun-window-outside", TYN_MODE_FULL, false);
}
static void full_sun_grazing_the_box(void **state) { matches_reference("ref-sun-grazing", TYN_MODE_FULL, false); }
/* the sun's ISS (the slab's table plus the box's correction grid; outside the box by
 * directions) against the reference's unoccluded sun ISS, which is most of these images */
static void full_sun_iss_eye_inside(void **state) { matches_reference("ref-sun-window", TYN_MODE_FULL, true); }
static void full_sun_iss_eye_outside_ground_outside_the_box(void **state)
{
    matches_reference("ref-sun-window-outside", TYN_MODE_FULL, true);
}
static void full_sun_iss_grazing(void **state) { matches_reference("ref-sun-grazing", TYN_MODE_FULL, true); }
/* a point light's ISS in a medium that ends (the light inside): the tables less the
 * correction grid inside the box, the floor outside it by directions around the light */
static void full_bounded_iss_light_inside(void **state) { matches_reference("ref-bounds-point", TYN_MODE_FULL, true); }
/* the light outside the box: every surface by 16 x 16 directions around the light (at
 * 48x32: the reference's ISS of a light outside the box takes 50 ms a pixel) */
static void full_bounded_iss_light_outside(void **state)
{
    matches_reference_sized("ref-bounds-light-outside", TYN_MODE_FULL, true, NULL, TYN_DSS_TABLE, 48, 32);
}
static void full_two_suns_a_spot_and_a_point_light(void **state)
{
    matches_reference("ref-sun-mixed", TYN_MODE_FULL, false);
}
static void classic_sunlight_surface_shadows(void **state) { matches_reference("ref-sun-mixed", TYN_MODE_CLASSIC, false); }
static void classic_spot_surface_falloff_and_shadows(void **state)
{
    matches_reference("gl-spot-overlap", TYN_MODE_CLASSIC, false);
}

/* A spot's ISS in GL is the point light's from the surface tables times the factor F of
 * tyn_spot_iss_build (the falloff averaged over what reaches the surface point through
 * its lobe: the Lambert cosine by the normal's angle and azimuth, a Phong lobe by the
 * mirror direction's): against the reference's exact unoccluded spot ISS with the point
 * lights' thresholds (1 % relative L1, at most 1 % of pixels over 5 %) on a floor mostly
 * outside the cone, a wall facing the light (its normal turning from the direction to the
 * light away from the axis), two occluders inside the cone, the eye inside a cone, a
 * nearly hard edge with a forward phase function, and street (two spots, Phong materials
 * from exponent 8 to 128, on the GL renderer's bins; then 1.5 times, between them), and
 * two suns with a spot and a point light in a medium that ends; at 48 x 36, the
 * reference's spot ISS being costly. Without the ISS each image is more than 5 % off. (gl-spot-near-plane is left out: its box crosses
 * the near plane, where GL shows the box's inside and the reference's rays, from the eye,
 * its underside.) */
static void full_spot_iss_matches_the_reference(void **state)
{
    /* shininess: the scene's exponents times it (street's 1.5 times, 12 to 192: between the bins) */
    static const struct { const char *name; float shininess; } cases[] = {
        {"ref-spot", 1},          {"gl-spot-wall", 1}, {"gl-spot-overlap", 1}, {"ref-spot-eye-inside", 1},
        {"gl-spot-hard-edge", 1}, {"street", 1},       {"street", 1.5f},       {"ref-sun-mixed", 1}};
    bool ok = true;
    for (int i = 0; i < (int)(sizeof cases / sizeof *cases); i++) {
        tyn_scene s;
        tyn_error err;
        tyn_test_load_scene(cases[i].name, &s);
        for (int m = 0; m < s.num_materials; m++) s.materials[m].shininess *= cases[i].shininess;
        tyn_image img[2], ref;
        for (int k = 0; k < 2; k++) {
            tyn_renderer_desc rd = {.mode = TYN_MODE_FULL, .no_iss = k == 1, .width = 48, .height = 36};
            tyn_renderer *r = tyn_renderer_create(&s, &rd, &err);
            if (!r) fail_msg("%s", err.msg);
            if (!tyn_renderer_render(r, 0.0f, &err) || !tyn_renderer_read(r, &img[k], &err)) fail_msg("%s", err.msg);
            tyn_renderer_destroy(r);
        }
        tyn_ref_desc d = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_UNOCCLUDED, .width = 48, .height = 36};
        if (!tyn_ref_render(&s, &d, &ref, NULL, &err)) fail_msg("%s", err.msg);
        char label[96];
        char name[64];
        if (cases[i].shininess != 1) snprintf(name, sizeof name, "%s r x %g", cases[i].name, cases[i].shininess);
        else snprintf(name, sizeof name, "%s", cases[i].name);
        snprintf(label, sizeof label, "%s spot ISS", name);
        ok = tyn_test_expect_image(label, &img[0], &ref, 0.01, 0.01, NULL) && ok;
        snprintf(label, sizeof label, "%s without ISS", name);
        tyn_image_metrics without;
        tyn_test_expect_image(label, &img[1], &ref, -1, -1, &without);
        assert_true(without.rel_l1 > 0.05); /* the ISS is a large part of these images */
        for (int k = 0; k < 2; k++) tyn_image_release(&img[k]);
        tyn_image_release(&ref);
        tyn_scene_release(&s);
    }
    if (!ok) fail_msg("spot ISS: outside 1%% relative L1 / 1%% of pixels over 5%% (images in TYN_TEST_OUT)");
}

/* thin plates in a row above the view, the light above them: the rays beneath the row
 * cross more shadow-volume faces (counted here on the CPU along the central ray) than
 * min_crossings. Every such pixel must be right, not only the image on average: the
 * worst pixel within 3 % of the reference. */
static void many_crossings_are_right(const char *scene, int min_crossings)
{
    tyn_scene s;
    tyn_error err;
    tyn_test_load_scene(scene, &s);
    /* the central ray's crossings, from the count of volumes along it */
    const float *eye = s.camera.position, *light = s.lights[0].position;
    float dir[3], len = 0;
    for (int i = 0; i < 3; i++) {
        dir[i] = s.camera.target[i] - eye[i];
        len += dir[i] * dir[i];
    }
    len = sqrtf(len);
    size_t nc_all = 0, cap = 0;
    for (int i = 0; i < s.num_objects; i++) cap += 3 * (size_t)s.objects[i].mesh.num_triangles;
    float *caps = malloc(sizeof(float) * 4 * cap);
    for (int i = 0; i < s.num_objects; i++) {
        const tyn_mesh *m = &s.objects[i].mesh;
        float M[16], *sides = malloc(sizeof(float) * 4 * tyn_shadow_volume_sides_max_vertices(m));
        float *world = malloc(sizeof(float) * 3 * (size_t)m->num_vertices);
        bool *facing = malloc(sizeof(bool) * (size_t)m->num_triangles);
        size_t nc = 0;
        tyn_transform_matrix(&s.objects[i].transform, M);
        if (s.objects[i].casts_shadows) tyn_shadow_volume_sides(m, M, light, sides, caps + 4 * nc_all, &nc, facing, world);
        nc_all += nc;
        free(sides);
        free(world);
        free(facing);
    }
    int crossings = 0, prev = 0;
    for (int k = 0; k <= 6000; k++) { /* to 30 m, past the row's last volume, in 5 mm steps */
        float x = 0.005f * (float)k, p[3];
        for (int i = 0; i < 3; i++) p[i] = eye[i] + x * dir[i] / len;
        int c = tyn_shadow_volume_count_at(caps, nc_all, light, p);
        crossings += abs(c - prev);
        prev = c;
    }
    free(caps);
    print_message("the central ray crosses %d shadow-volume faces\n", crossings);
    assert_true(crossings > min_crossings);

    tyn_renderer_desc rd = {.mode = TYN_MODE_FULL, .no_iss = true};
    tyn_renderer *r = tyn_renderer_create(&s, &rd, &err);
    if (!r) fail_msg("%s", err.msg);
    tyn_image a, b;
    if (!tyn_renderer_render(r, 0.0f, &err) || !tyn_renderer_read(r, &a, &err)) fail_msg("%s", err.msg);
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    tyn_renderer_destroy(r);
    tyn_ref_desc d = {.iss = TYN_REF_ISS_OFF};
    if (!tyn_ref_render(&s, &d, &b, NULL, &err)) fail_msg("%s", err.msg);
    bool ok = tyn_test_expect_image(scene, &a, &b, 0.01, 0.01, NULL);
    double worst = 0, largest = 0;
    size_t n = (size_t)a.width * a.height;
    for (size_t i = 0; i < 3 * n; i++) largest = fmax(largest, b.data[i]);
    for (size_t i = 0; i < n; i++) {
        double ref = 0, e = 0;
        for (int c = 0; c < 3; c++) {
            ref = fmax(ref, b.data[3 * i + c]);
            e = fmax(e, fabs(a.data[3 * i + c] - b.data[3 * i + c]));
        }
        if (ref >= 1e-3 * largest) worst = fmax(worst, e / ref);
    }
    print_message("worst pixel %.2f %%\n", 100 * worst);
    tyn_image_release(&a);
    tyn_image_release(&b);
    tyn_scene_release(&s);
    assert_true(ok);
    assert_true(worst <= 0.03);
}

/* 90 plates, 180 faces: more than the light pass sorts in registers (32), more than a
 * pixel's own slots (8), and more than the 128 the light pass once kept and silently cut
 * (the cut lists gave a worst pixel of 47 %) */
static void a_pixel_crossed_by_180_faces_is_right(void **state)
{
    (void)state;
    many_crossings_are_right("gl-many-crossings", 128);
}

/* 180 plates, 348 faces on the central ray: past what llvmpipe lets one invocation's
 * loops run (65535 iterations, gallivm's loop limiter, after which every loop runs once,
 * silently): a walk that looked through all n crossings for each next one (n^2 steps)
 * stopped early (2.1 % of the pixels over 5 %, the worst 88 % off). (The reference finds the
 * 5 cm gaps between the plates' shadows from their wedges; its visibility samples, which it
 * used before, missed some: test_ref's lit_gaps_thinner_than_the_samples_match_brute_force) */
static void a_pixel_crossed_by_360_faces_is_right(void **state)
{
    (void)state;
    many_crossings_are_right("gl-many-crossings-360", 300);
}

/* the sun's shadows on the window scene's floor: their edges where the reference has them.
 * A crossing counted as the surface's own within 1e-4 of it moved them by a tenth of a
 * pixel where the mullions' and the sill's volumes meet the floor at a grazing angle:
 * 5.0e-4 relative L1 (7e-5 of the pixels over 5 %) at 640x360; within 2e-5, 1.5e-4 */
static void shadow_edges_on_surfaces_are_where_the_reference_has_them(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_test_load_scene("window", &s);
    tyn_renderer_desc rd = {.mode = TYN_MODE_FULL, .no_iss = true, .width = 640, .height = 360};
    bool ok = renders_as_the_reference(&s, &rd, TYN_REF_ISS_OFF, "window shadow edges", 3e-4, 4e-5);
    tyn_scene_release(&s);
    if (!ok) fail_msg("window 640x360 without ISS: over 3e-4 relative L1 or 0.004 %% of pixels over 5 %%");
}

/* The stencil buffer's shadows (classic; a downsampled medium's surfaces) count a face
 * where it is in front of the surface or at its depth: a lit surface lies on its own
 * volume's sides along its silhouette as seen from the light, and where a view ray meets
 * it at a grazing angle those faces shadowed it (paper-2 at 640 x 360: the cylinders' sides
 * by the lamps, lit in the reference, black: 1.69e-3 relative L1). The faces are counted
 * 2e-5 of their distance behind where they are, as the lists are (light.frag): 7.5e-4,
 * the rest at 69 pixels (0.03 %) of terminators that GL and Embree put apart */
static void classic_lit_surfaces_do_not_shadow_themselves(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_test_load_scene("paper-2", &s);
    s.has_medium = false; /* the reference of classic: no medium */
    tyn_renderer_desc rd = {.mode = TYN_MODE_CLASSIC, .no_iss = true, .width = 640, .height = 360};
    bool ok = renders_as_the_reference(&s, &rd, TYN_REF_ISS_OFF, "paper-2 classic 640x360", 1e-3, 5e-4);
    tyn_scene_release(&s);
    if (!ok) fail_msg("paper-2 classic 640x360: over 1e-3 relative L1 or 0.05 %% of pixels over 5 %%");
}

/* rel L1 of a against b over the pixels (x, y) with x % n == n / 2 and y % n == n / 2 (in
 * GL's rows: the images' rows run top to bottom) when middles, over the others when not */
static double blocks_rel_l1(const tyn_image *a, const tyn_image *b, int n, bool middles)
{
    double num = 0, den = 0;
    for (int y = 0; y < a->height; y++)
        for (int x = 0; x < a->width; x++) {
            int gy = a->height - 1 - y;
            if ((x % n == n / 2 && gy % n == n / 2) != middles) continue;
            for (int c = 0; c < 3; c++) {
                size_t i = 3 * ((size_t)y * a->width + x) + c;
                num += fabs(a->data[i] - b->data[i]);
                den += fabs(b->data[i]);
            }
        }
    return num / den;
}

/* medium_downsample (the engines' lever in tyndall's own frame): the medium's terms at one
 * pixel per n x n block, upsampled by depth; the surfaces, their stencil shadows, their
 * ISS and the attenuation at every pixel. At the blocks' middle pixels, whose rays the
 * low grid's are, the image is the full-resolution one's (the surfaces' shadows from the
 * stencil buffer instead of the lists: the same); elsewhere within the stated bounds of
 * the reference (the upsampling's error, measured at 160 x 120). With medium_refine the
 * pixels the upsampling cannot be trusted at are drawn again: the image then comes within
 * `refined` of the full-resolution one everywhere. */
static void a_downsampled_medium_is_the_full_one_at_the_blocks_middles(void **state)
{
    (void)state;
    static const struct { const char *scene; bool iss; int n; float refine; double mid, all, over, refined; } cases[] = {
        /* against the reference, measured: paper-1 1.8e-2 (1.3 % of pixels over 5 %) and
         * 6.9e-2 (7.4 %), window 1.3e-2 (3.5 %), ref-spot 3.8e-2 (3.8 %), ref-eye-in-shadow
         * with ISS 7.9e-4 (0.06 %); at the middles at most 5.5e-6 */
        {"paper-1", false, 2, 0, 2e-5, 0.025, 0.02, 1}, {"paper-1", false, 4, 0, 2e-5, 0.09, 0.1, 1},
        {"window", false, 2, 0, 2e-5, 0.02, 0.05, 1},   {"ref-spot", false, 2, 0, 2e-5, 0.05, 0.05, 1},
        {"ref-eye-in-shadow", true, 2, 0, 2e-5, 1.2e-3, 0.002, 1},
        /* refined (10 %), measured against the full-resolution image: 1.1e-3, 8.4e-4, 1.1e-3,
         * 9.5e-4, 2.0e-4; against the reference 1.1e-3 (0.04 %), 8.8e-4 (0.09 %), 1.2e-3
         * (0.15 %), 9.6e-4 (0.07 %), 2.3e-4 (0.06 %) */
        {"paper-1", false, 2, 0.1f, 2e-5, 2e-3, 0.002, 2e-3}, {"paper-1", false, 4, 0.1f, 2e-5, 2e-3, 0.003, 2e-3},
        {"window", false, 4, 0.1f, 2e-5, 2e-3, 0.003, 2e-3},  {"ref-spot", false, 2, 0.1f, 2e-5, 2e-3, 0.002, 2e-3},
        {"ref-eye-in-shadow", true, 4, 0.1f, 2e-5, 5e-4, 0.002, 5e-4},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        tyn_scene s;
        tyn_error err;
        tyn_test_load_scene(cases[k].scene, &s);
        tyn_renderer_desc rd = {.mode = TYN_MODE_FULL, .no_iss = !cases[k].iss, .width = 160, .height = 120};
        tyn_image full = render_twice(&s, &rd), low, ref;
        rd.medium_downsample = cases[k].n;
        rd.medium_refine = cases[k].refine;
        low = render_twice(&s, &rd);
        tyn_ref_desc d = {.cache = tyn_test_ref_cache(), .iss = cases[k].iss ? TYN_REF_ISS_UNOCCLUDED : TYN_REF_ISS_OFF,
                          .width = 160, .height = 120};
        if (!tyn_ref_render(&s, &d, &ref, NULL, &err)) fail_msg("%s", err.msg);
        double mid = blocks_rel_l1(&low, &full, cases[k].n, true), rest = blocks_rel_l1(&low, &full, cases[k].n, false);
        char label[96];
        snprintf(label, sizeof label, "%s medium_downsample %d refine %g iss %s", cases[k].scene, cases[k].n,
                 (double)cases[k].refine, cases[k].iss ? "on" : "off");
        tyn_image_metrics m;
        bool ok = tyn_test_expect_image(label, &low, &ref, cases[k].all, cases[k].over, &m);
        double whole = blocks_rel_l1(&low, &full, 1, true);
        print_message("  %s: %.2e relative L1 against the full-resolution image at the blocks' middles, %.2e "
                      "elsewhere, %.2e in all; %.2e against the reference (%.2f %% of pixels over 5 %%)\n",
                      label, mid, rest, whole, m.rel_l1, 100 * m.frac_over_5);
        assert_true(mid < cases[k].mid);
        assert_true(rest > 0); /* upsampled, not drawn at every pixel */
        assert_true(whole < cases[k].refined);
        tyn_image_release(&full);
        tyn_image_release(&low);
        tyn_image_release(&ref);
        tyn_scene_release(&s);
        if (!ok) fail_msg("%s: outside the stated bounds of the reference (images in TYN_TEST_OUT)", label);
    }
}

/* Claim: a downsampled, refined medium keeps the occluded ISS: the surfaces' pass draws
 * their probes and gathers them at every pixel, telling lit pixels from shadowed ones by
 * the stencil (the ISS with the direct light where the count is 0, alone and unlit where
 * it is not). Within 1.5e-3 relative L1 of the full-resolution occluded frame (the
 * medium's own downsampling error; measured 4.4e-4 and 7.2e-4 at 128 x 72, the unoccluded
 * pair's 1.4e-4 and 6.2e-4), and at least ten times nearer it than the paper's ISS is */
static void a_downsampled_medium_keeps_the_occluded_iss(void **state)
{
    (void)state;
    static const char *const scenes[] = {"window", "fig1"};
    for (int k = 0; k < 2; k++) {
        tyn_scene s;
        tyn_test_load_scene(scenes[k], &s);
        tyn_renderer_desc rd = {.mode = TYN_MODE_FULL, .iss = TYN_ISS_OCCLUDED, .width = 128, .height = 72};
        tyn_image full = render_twice(&s, &rd), low, paper;
        rd.medium_downsample = 4;
        rd.medium_refine = 0.1f;
        low = render_twice(&s, &rd);
        rd.iss = TYN_ISS_UNOCCLUDED;
        paper = render_twice(&s, &rd);
        double near = blocks_rel_l1(&low, &full, 1, true), far = blocks_rel_l1(&paper, &full, 1, true);
        print_message("  %s /4 refined, occluded ISS: %.2e relative L1 from the full-resolution frame; the paper's ISS %.2e\n",
                      scenes[k], near, far);
        assert_true(near < 1.5e-3);
        assert_true(far > 10 * near);
        tyn_image_release(&full);
        tyn_image_release(&low);
        tyn_image_release(&paper);
        tyn_scene_release(&s);
    }
}

/* A light seen in the image: its glow peaks at its own pixel, up to thousands of times
 * its surroundings, and where that pixel lies between the low texels, which see the glow
 * alike on either side of it, none of them shows it (the 1920 x 1080 street: one pixel of
 * 72 among 0.008s held 2.5e-3 relative L1 of the image). The refinement marks the pixels
 * around every light seen: there the image is the full-resolution one's. The camera looks
 * straight at the light, which so lies at the middle of the middle pixel of a 161 x 121
 * image, between the texels of a 2 x 2 downsampling. */
static void a_lights_glow_between_the_low_texels_is_refined(void **state)
{
    (void)state;
    static const char json[] =
        "{\"camera\": {\"position\": [0, 1.5, 6], \"target\": [0.3, 1.8, 0], \"fov_y\": 50},"
        " \"medium\": {\"extinction\": 0.15, \"albedo\": 0.9, \"ambient\": 0.002},"
        " \"lights\": [{\"position\": [0.3, 1.8, 0], \"intensity\": [20, 18, 15]}],"
        " \"objects\": [{\"type\": \"plane\", \"size\": 30}]}";
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_parse_json(json, strlen(json), "glow-centre.json", &s, &err)) fail_msg("%s", err.msg);
    tyn_renderer_desc rd = {.mode = TYN_MODE_FULL, .no_iss = true, .width = 161, .height = 121};
    tyn_image full = render_twice(&s, &rd);
    size_t peak = 60 * 161 + 80; /* the middle pixel: the light's */
    rd.medium_downsample = 2;
    tyn_image plain = render_twice(&s, &rd);
    rd.medium_refine = 0.1f;
    tyn_image refined = render_twice(&s, &rd);
    double want = 0, got = 0, up = 0, next = 0;
    for (int c = 0; c < 3; c++) {
        want += full.data[3 * peak + c];
        next += full.data[3 * (peak + 2) + c];
        got += refined.data[3 * peak + c];
        up += plain.data[3 * peak + c];
    }
    print_message("  the glow's peak %.4g at every pixel (two pixels to the right %.4g); downsampled %.4g, refined %.4g\n",
                  want, next, up, got);
    assert_true(want > 3 * next); /* the peak */
    assert_true(fabs(got - want) <= 1e-3 * want);
    tyn_image_release(&full);
    tyn_image_release(&plain);
    tyn_image_release(&refined);
    tyn_scene_release(&s);
}

static void animation_every_frame_matches(void **state)
{
    /* 60 frames of a light orbiting an occluder (small images), each within the
     * thresholds of the reference at that time */
    tyn_scene s;
    tyn_error err;
    tyn_test_load_scene("gl-orbit", &s);
    tyn_renderer_desc rd = {.mode = TYN_MODE_FULL, .no_iss = true};
    tyn_renderer *r = tyn_renderer_create(&s, &rd, &err);
    if (!r) fail_msg("%s", err.msg);
    double worst_l1 = 0, worst_over = 0;
    int bad = 0;
    for (int f = 0; f < 60; f++) {
        float t = 2.0f * f / 60.0f;
        tyn_image a, b;
        if (!tyn_renderer_render(r, t, &err) || !tyn_renderer_read(r, &a, &err)) fail_msg("%s", err.msg);
        tyn_ref_desc d = {.iss = TYN_REF_ISS_OFF, .time = t};
        if (!tyn_ref_render(&s, &d, &b, NULL, &err)) fail_msg("%s", err.msg);
        tyn_image_metrics m;
        char label[64];
        snprintf(label, sizeof label, "  orbit frame %d", f);
        if (!tyn_test_expect_image(label, &a, &b, 0.01, 0.01, &m)) bad++;
        worst_l1 = fmax(worst_l1, m.rel_l1);
        worst_over = fmax(worst_over, m.frac_over_5);
        tyn_image_release(&a);
        tyn_image_release(&b);
    }
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    print_message("orbit, 60 frames 64x48: worst rel L1 %.2e, worst share over 5%% %.4f\n", worst_l1, worst_over);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
    assert_int_equal(bad, 0);
}

static void full_each_phase_function(void **state)
{
    for (int i = 0; i < tyn_test_phase_count; i++) {
        print_message("  phase %s\n", tyn_test_phases[i].name);
        matches_reference_with("ref-light-in-view", TYN_MODE_FULL, false, &tyn_test_phases[i].desc, TYN_DSS_TABLE);
    }
}

/* --shadows sorted (the paper's one global back-to-front order of the shadow planes):
 * measured against the reference where two volumes overlap along the view; it is the
 * case the global order gets wrong, so its error is far above the exact default's */
static void sorted_shadows_are_measured_where_volumes_overlap(void **state)
{
    tyn_scene s;
    tyn_error err;
    tyn_test_load_scene("ref-overlap", &s);
    const int W = 96, H = 72;
    tyn_image img[2], ref;
    for (int k = 0; k < 2; k++) {
        tyn_renderer_desc rd = {.mode = TYN_MODE_FULL, .no_iss = true, .width = W, .height = H,
                                .shadows = k ? TYN_SHADOWS_SORTED : TYN_SHADOWS_EXACT};
        tyn_renderer *r = tyn_renderer_create(&s, &rd, &err);
        if (!r) fail_msg("%s", err.msg);
        if (!tyn_renderer_render(r, 0.0f, &err) || !tyn_renderer_read(r, &img[k], &err)) fail_msg("%s", err.msg);
        assert_int_equal(tyn_renderer_gl_errors(r), 0);
        tyn_renderer_destroy(r);
    }
    tyn_ref_desc d = {.iss = TYN_REF_ISS_OFF, .width = W, .height = H};
    if (!tyn_ref_render(&s, &d, &ref, NULL, &err)) fail_msg("%s", err.msg);
    tyn_image_metrics m[2];
    assert_true(tyn_test_expect_image("ref-overlap exact", &img[0], &ref, 0.01, -1, &m[0]));
    assert_true(tyn_test_expect_image("ref-overlap sorted", &img[1], &ref, -1, -1, &m[1]));
    assert_true(m[1].rel_l1 > 10 * m[0].rel_l1);
    for (int k = 0; k < 2; k++) tyn_image_release(&img[k]);
    tyn_image_release(&ref);
    tyn_scene_release(&s);
}

/* --shadows map (docs/shadow-map-volumes.md): a light's volumetric shadows from the walls
 * of its map's lit region (a point or spot light's cube map, a sun's orthographic map
 * over the medium's box), its surfaces' from the same map (2 x 2 PCF); against the
 * reference without ISS at 160 x 120, at the default 1024 texels per side: within 2 %
 * relative L1 and at most 3 % of the pixels over 5 % (a texel's staircase at the shadows'
 * edges) on a scene of the paper, sixteen lights, spots with a point light, the eye in a
 * shadow, a light in a closed box, a medium that ends with the light inside it and
 * outside, two suns with a spot and a point light, sunlight through a window with the eye
 * inside the box and outside it, the window room, fig1's colonnade; classic's surface
 * shadows on overlapping occluders; and on paper-1 the error at 256 texels more than at
 * 1024 (it is the map's). */
static tyn_image map_render(const tyn_scene *s, tyn_render_mode mode, int size, int W, int H)
{
    tyn_renderer_desc rd = {.mode = mode, .no_iss = true, .width = W, .height = H, .shadows = TYN_SHADOWS_MAP,
                            .baseline = {.shadow_map_size = size}};
    return render_twice(s, &rd); /* the second frame keeps the maps and the walls: the same image */
}

static void map_shadows_match_the_reference(void **state)
{
    static const struct { const char *name; tyn_render_mode mode; } cases[] = {
        {"paper-1", TYN_MODE_FULL},          {"gl-sixteen-lights", TYN_MODE_FULL}, {"gl-spot-overlap", TYN_MODE_FULL},
        {"ref-eye-in-shadow", TYN_MODE_FULL}, {"gl-light-in-closed-box", TYN_MODE_FULL},
        {"ref-bounds-point", TYN_MODE_FULL},  {"ref-bounds-light-outside", TYN_MODE_FULL},
        {"ref-sun-mixed", TYN_MODE_FULL},     {"ref-sun-window", TYN_MODE_FULL},
        {"ref-sun-window-outside", TYN_MODE_FULL}, {"window", TYN_MODE_FULL},
        {"fig1", TYN_MODE_FULL},              {"ref-overlap", TYN_MODE_CLASSIC}};
    const int W = 160, H = 120;
    bool ok = true;
    for (int i = 0; i < (int)(sizeof cases / sizeof *cases); i++) {
        tyn_scene s;
        tyn_error err;
        tyn_test_load_scene(cases[i].name, &s);
        if (cases[i].mode == TYN_MODE_CLASSIC) s.has_medium = false;
        tyn_image a = map_render(&s, cases[i].mode, 1024, W, H), b;
        tyn_ref_desc d = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_OFF, .width = W, .height = H};
        if (!tyn_ref_render(&s, &d, &b, NULL, &err)) fail_msg("%s", err.msg);
        char label[96];
        snprintf(label, sizeof label, "%s %s shadows map", cases[i].name,
                 cases[i].mode == TYN_MODE_CLASSIC ? "classic" : "full");
        tyn_image_metrics m;
        ok &= tyn_test_expect_image(label, &a, &b, 0.02, 0.03, &m);
        if (i == 0) { /* the map's error: a quarter of the texels' side, more of it */
            tyn_image c = map_render(&s, cases[i].mode, 256, W, H);
            tyn_image_metrics m256;
            ok &= tyn_test_expect_image("paper-1 full shadows map 256", &c, &b, -1, -1, &m256);
            if (!(m256.rel_l1 > m.rel_l1)) {
                fprintf(stderr, "paper-1: map 256 relative L1 %g, not more than 1024's %g\n", m256.rel_l1, m.rel_l1);
                ok = false;
            }
            tyn_image_release(&c);
        }
        tyn_image_release(&a);
        tyn_image_release(&b);
        tyn_scene_release(&s);
    }
    if (!ok) fail_msg("--shadows map: outside 2%% relative L1 / 3%% of pixels over 5%% (images in TYN_TEST_OUT)");
}

/* renders s at W x H in FULL with the ISS as asked (no_iss: none) */
static tyn_image iss_render(const tyn_scene *s, bool no_iss, tyn_iss_method iss, int W, int H)
{
    tyn_renderer_desc rd = {.mode = TYN_MODE_FULL, .no_iss = no_iss, .iss = iss, .width = W, .height = H};
    return render_twice(s, &rd);
}

/* Claim (issue 28): with --iss occluded, GL's full image is within each scene's stated
 * relative L1 of the reference's occluded ISS (the exact model) at 64 x 36, and nearer to
 * it than both the paper's unoccluded ISS and no ISS at all: rooms, colonnades and a
 * pillar, point lights, suns (through a window, the eye inside and outside; grazing) and
 * specular floors. The bounds: the goal's 2 % for every scene (the sunlit rooms, whose
 * occluded ISS is 0.1-25 % of the unoccluded, seen through a window, by the probes' points
 * in the sun's lit volume: docs/occluded-iss.md), ref-iss-occluded's 0.5 % and
 * ref-sun-grazing's 1 %. The reference's directions a point: 1024 on fig1 (its floor's ISS
 * is not converged at 512: 3.2e-3 of the image off 2048's, 1024 1.3e-3), 512 where that is
 * converged. */
static void full_occluded_iss_matches_the_occluded_reference(void **state)
{
    static const struct { const char *name; double max_rel_l1, max_over_5; int directions; } cases[] = {
        {"fig1", 0.02, 0.14, 1024}, {"window", 0.02, 0.18, 512}, {"ref-iss-occluded", 0.005, 0.02, 1024},
        {"ref-sun-window", 0.02, 0.18, 512}, {"ref-sun-window-outside", 0.02, 0.2, 512}, {"ref-sun-grazing", 0.01, 0.25, 512}};
    const int W = 64, H = 36;
    bool ok = true;
    for (int i = 0; i < (int)(sizeof cases / sizeof *cases); i++) {
        tyn_scene s;
        tyn_error err;
        tyn_test_load_scene(cases[i].name, &s);
        tyn_image occ = iss_render(&s, false, TYN_ISS_OCCLUDED, W, H), un = iss_render(&s, false, TYN_ISS_UNOCCLUDED, W, H),
                  none = iss_render(&s, true, TYN_ISS_UNOCCLUDED, W, H), ref;
        tyn_ref_desc d = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_OCCLUDED, .width = W, .height = H,
                          .iss_directions = cases[i].directions};
        if (!tyn_ref_render(&s, &d, &ref, NULL, &err)) fail_msg("%s", err.msg);
        char label[96];
        tyn_image_metrics mo, mu, mn;
        snprintf(label, sizeof label, "%s full iss occluded", cases[i].name);
        ok &= tyn_test_expect_image(label, &occ, &ref, cases[i].max_rel_l1, cases[i].max_over_5, &mo);
        snprintf(label, sizeof label, "%s full iss unoccluded vs occluded", cases[i].name);
        tyn_test_expect_image(label, &un, &ref, -1, -1, &mu);
        snprintf(label, sizeof label, "%s full no iss vs occluded", cases[i].name);
        tyn_test_expect_image(label, &none, &ref, -1, -1, &mn);
        if (!(mo.rel_l1 < mu.rel_l1 && mo.rel_l1 < mn.rel_l1)) {
            fprintf(stderr, "%s: occluded ISS %g relative L1, not below the unoccluded's %g and no ISS's %g\n",
                    cases[i].name, mo.rel_l1, mu.rel_l1, mn.rel_l1);
            ok = false;
        }
        tyn_image_release(&occ);
        tyn_image_release(&un);
        tyn_image_release(&none);
        tyn_image_release(&ref);
        tyn_scene_release(&s);
    }
    if (!ok) fail_msg("--iss occluded: outside the stated error of the occluded reference, or not nearer than both others");
}

/* whether scene name's occluded ISS is its unoccluded one at W x H, within 1e-5 relative L1 */
static bool occluded_is_unoccluded(const char *name, int W, int H)
{
    tyn_scene s;
    tyn_test_load_scene(name, &s);
    tyn_image occ = iss_render(&s, false, TYN_ISS_OCCLUDED, W, H), un = iss_render(&s, false, TYN_ISS_UNOCCLUDED, W, H);
    char label[96];
    snprintf(label, sizeof label, "%s iss occluded vs unoccluded", name);
    bool ok = tyn_test_expect_image(label, &occ, &un, 1e-5, 0.0, NULL);
    tyn_image_release(&occ);
    tyn_image_release(&un);
    tyn_scene_release(&s);
    return ok;
}

/* Claim: where nothing occludes (a light over a floor plane in fog: no ray from the floor
 * meets anything, no shadow in the medium), the occluded ISS is the unoccluded one: the
 * probes' ratio is exactly 1 (within 1e-5 relative L1) */
static void occluded_iss_is_the_paper_s_where_nothing_occludes(void **state)
{
    if (!occluded_is_unoccluded("gl-glow", 96, 72))
        fail_msg("gl-glow: the occluded ISS differs from the unoccluded where nothing occludes");
}

/* Claim: where nothing casts a shadow (a sun and a lamp in a fog box over a floor that
 * casts none: no shadow maps), the occluded ISS is drawn, and it is the unoccluded one
 * (the floor's rays meet nothing, the lights reach everywhere: within 1e-5) */
static void occluded_iss_without_shadow_casters(void **state)
{
    if (!occluded_is_unoccluded("gl-no-casters", 48, 36))
        fail_msg("gl-no-casters: the occluded ISS differs from the unoccluded where nothing casts a shadow");
}

/* Claim: the occluded ISS works with --shadows map (the lights' volumetric shadows from
 * their maps: the probes use the same maps): ref-iss-occluded and window within the maps'
 * 2 % relative L1 (the map test's bound) of the same with exact shadow volumes */
static void occluded_iss_with_map_shadows(void **state)
{
    static const char *names[] = {"ref-iss-occluded", "window"};
    bool ok = true;
    for (int i = 0; i < 2; i++) {
        tyn_scene s;
        tyn_test_load_scene(names[i], &s);
        tyn_renderer_desc rd = {.mode = TYN_MODE_FULL, .iss = TYN_ISS_OCCLUDED, .width = 64, .height = 36,
                                .shadows = TYN_SHADOWS_MAP};
        tyn_image map = render_twice(&s, &rd), exact = iss_render(&s, false, TYN_ISS_OCCLUDED, 64, 36);
        char label[96];
        snprintf(label, sizeof label, "%s iss occluded, shadows map vs exact", names[i]);
        ok &= tyn_test_expect_image(label, &map, &exact, 0.02, -1, NULL);
        tyn_image_release(&map);
        tyn_image_release(&exact);
        tyn_scene_release(&s);
    }
    if (!ok) fail_msg("--iss occluded with --shadows map: outside 2 %% of exact shadows");
}

/* ref-iss-occluded with its pillar squashed into a plate above the floor, by a scale of
 * sy in y, rendered once */
static tyn_image plate_render(const tyn_scene *s0, float sy)
{
    tyn_scene s = *s0;
    tyn_object objects[2] = {s0->objects[0], s0->objects[1]};
    objects[1].transform.scale[0] = objects[1].transform.scale[2] = 2.5f;
    objects[1].transform.scale[1] = sy;
    objects[1].transform.translate[1] = 1.5f;
    s.objects = objects;
    return iss_render(&s, false, TYN_ISS_OCCLUDED, 48, 27);
}

/* Claim: an object whose matrix has no usable inverse (a box squashed by a scale of 1e-31,
 * its determinant under the 1e-30 the API takes as invertible) still occludes the ISS's
 * backward rays (its triangles placed in the world instead of the rays in its space):
 * the image within 1e-3 relative L1 of the same box squashed to 1e-6 (an invertible
 * matrix), and not the image of the pillar */
static void a_flat_instance_occludes_the_iss(void **state)
{
    tyn_scene s;
    tyn_test_load_scene("ref-iss-occluded", &s);
    tyn_image flat = plate_render(&s, 1e-31f), thin = plate_render(&s, 1e-6f), pillar = plate_render(&s, 1.0f);
    tyn_image_metrics m;
    bool ok = tyn_test_expect_image("flat plate vs a thin one, iss occluded", &flat, &thin, 1e-3, -1, NULL);
    tyn_test_expect_image("a block vs a thin plate, iss occluded", &pillar, &thin, -1, -1, &m);
    if (!(m.rel_l1 > 1e-2)) {
        fprintf(stderr, "a block instead of the plate changed the image by %g only\n", m.rel_l1);
        ok = false;
    }
    tyn_image_release(&flat);
    tyn_image_release(&thin);
    tyn_image_release(&pillar);
    tyn_scene_release(&s);
    if (!ok) fail_msg("a flat object: not the thin one's image, or the same as a block's");
}

/* The default light pass (TYN_DSS_TABLE: the lit stretches from a per-light table built
 * each frame) against the exact per-pixel kernel (TYN_DSS_EXACT), for every phase
 * function, a scene with the light in view (the table's hardest rows: rays passing
 * close to the light) and RGB extinction: within 5e-4 relative L1, at most 0.1 % of the
 * pixels over 5 % */
static void the_inscattering_table_matches_the_exact_kernel(void **state)
{
    const char *scenes[2] = {"ref-light-in-view", "gl-rgb-three-lights"};
    for (int sc = 0; sc < 2; sc++)
        for (int i = 0; i < tyn_test_phase_count; i++) {
            tyn_scene s;
            tyn_error err;
            tyn_test_load_scene(scenes[sc], &s);
            tyn_phase_release(&s.phase);
            if (!tyn_phase_init(&tyn_test_phases[i].desc, &s.phase, &err)) fail_msg("%s", err.msg);
            tyn_image img[2];
            for (int k = 0; k < 2; k++) {
                tyn_renderer_desc rd = {.mode = TYN_MODE_FULL, .no_iss = true, .width = 160, .height = 120,
                                        .dss = k ? TYN_DSS_EXACT : TYN_DSS_TABLE};
                tyn_renderer *r = tyn_renderer_create(&s, &rd, &err);
                if (!r) fail_msg("%s", err.msg);
                if (!tyn_renderer_render(r, 0.0f, &err) || !tyn_renderer_read(r, &img[k], &err)) fail_msg("%s", err.msg);
                tyn_renderer_destroy(r);
            }
            char label[96];
            snprintf(label, sizeof label, "table vs exact %s %s", scenes[sc], tyn_test_phases[i].name);
            bool ok = tyn_test_expect_image(label, &img[0], &img[1], 5e-4, 0.001, NULL);
            tyn_image_release(&img[0]);
            tyn_image_release(&img[1]);
            tyn_scene_release(&s);
            if (!ok) fail_msg("%s: the table is too far from the exact kernel", label);
        }
}

/* The sun over a haze layer as an outdoor scene has it, hundreds of metres deep and seen
 * from the ground: full with the sun's ISS against the reference's unoccluded ISS, a box
 * 100, 300 and 700 m tall (the correction grid linear between nodes 230 m apart was 2.7 %
 * off at 300 m and 853 % with negative pixels at 700 m). */
static void sun_layer_scene(double side, double height, double k, bool outside, char *buf, size_t n)
{
    double h = height, eye[3] = {outside ? -0.8 * side : 0.0, fmin(1.7, 0.05 * h), outside ? 0.1 * side : 0.0};
    double tgt[3] = {outside ? 0.0 : side, eye[1], outside ? 0.0 : 0.3 * side};
    snprintf(buf, n,
             "{\"camera\": {\"position\": [%.9g, %.9g, %.9g], \"target\": [%.9g, %.9g, %.9g], \"fov_y\": 100,"
             " \"near\": %.9g, \"far\": %.9g},"
             " \"image\": {\"width\": 16, \"height\": 10},"
             " \"medium\": {\"extinction\": %.9g, \"albedo\": 0.9, \"phase\": {\"type\": \"henyey-greenstein\", \"g\": 0.6},"
             "  \"bounds\": {\"min\": [%.9g, %.9g, %.9g], \"max\": [%.9g, %.9g, %.9g]}},"
             " \"lights\": [{\"type\": \"directional\", \"direction\": [-0.5, -0.7, -0.3], \"intensity\": 3}],"
             " \"materials\": [{\"name\": \"matte\", \"diffuse\": 0.5}, {\"name\": \"grey\", \"diffuse\": 0.4, \"specular\": 0.2,"
             "  \"shininess\": 16}],"
             " \"objects\": [{\"type\": \"plane\", \"size\": %.9g, \"material\": \"matte\"},"
             "  {\"type\": \"box\", \"min\": [%.9g, 0, %.9g], \"max\": [%.9g, %.9g, %.9g], \"material\": \"grey\"}]}",
             eye[0], eye[1], eye[2], tgt[0], tgt[1], tgt[2], fmin(1e-3, 1e-4 * fmin(side, h)), 40 * fmax(side, h), k, -side / 2, -0.01 * h,
             -side / 2, side / 2, h, side / 2, 4 * side, 0.1 * side, 0.05 * side, 0.2 * side, 0.4 * h, 0.25 * side);
}

/* the generated scene (sun_layer_scene), parsed */
static void sun_layer_load(double side, double height, double k, bool outside, tyn_scene *s)
{
    char json[2048];
    tyn_error err;
    sun_layer_scene(side, height, k, outside, json, sizeof json);
    if (!tyn_scene_parse_json(json, strlen(json), "sun-layer", s, &err)) fail_msg("%s", err.msg);
}

/* the renderer's frame into out (no GL error) */
static void draw_read(tyn_renderer *r, tyn_image *out)
{
    tyn_error err;
    if (!tyn_renderer_draw(r, &err) || !tyn_renderer_read(r, out, &err)) fail_msg("%s", err.msg);
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
}

/* A light's reach (docs/light-reach.md): with radiance_cutoff E, what each point or spot
 * light drops at a pixel is at most E, so the image is within N E of the exact one at
 * every pixel and channel (N the positional lights; plus 2e-4 of the value for the
 * in-scattering tables read at other angles), and (must_cut) not the exact one: something
 * was cut. E is frac times the exact image's mean radiance. */
static void reach_case_turned(const char *name, tyn_render_mode mode, bool iss, tyn_shadow_method shadows, double frac,
                              bool must_cut, bool look_back)
{
    tyn_scene s;
    tyn_error err;
    tyn_test_load_scene(name, &s);
    tyn_renderer_desc rd = {.mode = mode, .no_iss = !iss, .width = 160, .height = 90, .shadows = shadows};
    tyn_renderer *r = tyn_renderer_create(&s, &rd, &err);
    if (!r) fail_msg("%s", err.msg);
    tyn_image exact, cut;
    tyn_renderer_set_time(r, 0);
    if (look_back) { /* the camera turned round: lights behind it, out of sight */
        tyn_camera cam = *tyn_renderer_camera(r);
        for (int i = 0; i < 3; i++) cam.target[i] = 2 * cam.position[i] - cam.target[i];
        if (!tyn_renderer_set_camera(r, &cam, &err)) fail_msg("%s", err.msg);
    }
    draw_read(r, &exact);
    size_t n = (size_t)3 * exact.width * exact.height;
    double mean = 0;
    for (size_t i = 0; i < n; i++) mean += exact.data[i] / (double)n;
    float E = (float)(frac * mean);
    if (!tyn_renderer_set_radiance_cutoff(r, E, &err)) fail_msg("%s", err.msg);
    draw_read(r, &cut);
    int positional = 0;
    for (int i = 0; i < s.num_lights; i++) positional += s.lights[i].type != TYN_LIGHT_DIRECTIONAL;
    double worst = 0, l1 = 0, sum = 0;
    for (size_t i = 0; i < n; i++) {
        double d = fabs((double)cut.data[i] - exact.data[i]), allowed = positional * (double)E + 2e-4 * fabs(exact.data[i]);
        if (!(d <= allowed)) fail_msg("%s: pixel %zu channel %zu off by %.4g, more than %d lights x cutoff %.4g", name,
                                      i / 3, i % 3, d, positional, (double)E);
        if (d / (positional * (double)E) > worst) worst = d / (positional * (double)E);
        l1 += d;
        sum += fabs(exact.data[i]);
    }
    print_message("%s %s: cutoff %.3g (%.0e of the mean), relative L1 %.3g from the exact image, worst pixel %.3g of "
                  "the bound, %d of %d lights unseen\n", name, tyn_render_mode_name(mode), (double)E, frac, l1 / sum,
                  worst, tyn_renderer_timing(r).lights_unseen, s.num_lights);
    if (look_back && tyn_renderer_timing(r).lights_unseen == 0)
        fail_msg("%s turned round: no light out of sight, the test would not see them skipped", name);
    if (must_cut && !(l1 > 0)) fail_msg("%s: the cutoff %.3g cut nothing: the test would hold for no reach at all", name, (double)E);
    /* and off again: the exact image back */
    if (!tyn_renderer_set_radiance_cutoff(r, 0, &err)) fail_msg("%s", err.msg);
    tyn_image again;
    draw_read(r, &again);
    assert_memory_equal(again.data, exact.data, sizeof(float) * n);
    tyn_image_release(&again);
    tyn_image_release(&exact);
    tyn_image_release(&cut);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

static void reach_case(const char *name, tyn_render_mode mode, bool iss, tyn_shadow_method shadows, double frac,
                       bool must_cut)
{
    reach_case_turned(name, mode, iss, shadows, frac, must_cut, false);
}

static void a_lights_reach_drops_at_most_the_cutoff(void **state)
{
    (void)state;
    reach_case("street-16", TYN_MODE_FULL, false, TYN_SHADOWS_EXACT, 1e-2, true); /* point lamps, poles, cars */
    reach_case("street-16", TYN_MODE_FULL, false, TYN_SHADOWS_SORTED, 1e-2, true);
    reach_case("gl-sixteen-lights", TYN_MODE_FULL, true, TYN_SHADOWS_EXACT, 0.3, true);
    reach_case("ref-eye-in-shadow", TYN_MODE_FULL, true, TYN_SHADOWS_EXACT, 1.0, true); /* the count at the eye */
    reach_case("gl-spot-overlap", TYN_MODE_FULL, true, TYN_SHADOWS_EXACT, 0.3, true);     /* spots and a point light */
    reach_case("ref-bounds-point", TYN_MODE_FULL, true, TYN_SHADOWS_EXACT, 10.0, true);   /* a medium that ends: k counts as 0 */
    reach_case("ref-sun-mixed", TYN_MODE_FULL, false, TYN_SHADOWS_EXACT, 1e-2, false);     /* suns have no reach */
    reach_case("fig1", TYN_MODE_SCATTER, true, TYN_SHADOWS_EXACT, 0.3, true);
    reach_case("street-16", TYN_MODE_CLASSIC, false, TYN_SHADOWS_EXACT, 1.0, true);      /* the stencil's count */
    /* lamps behind the eye whose reach it does not see: skipped, the image as exact */
    reach_case_turned("street-64", TYN_MODE_FULL, false, TYN_SHADOWS_EXACT, 1e-2, false, true);
}

/* GL full (ISS on) against the reference's unoccluded ISS for one generated scene: every
 * pixel finite and within 1 % relative L1 wherever the reference is not black, and (if
 * hold) with at most 1 % of pixels over 5 % */
static bool sun_layer_matches(double side, double height, double k, bool outside, int W, int H, bool hold)
{
    char label[96];
    tyn_scene s;
    tyn_error err;
    sun_layer_load(side, height, k, outside, &s);
    tyn_renderer *r = tyn_renderer_create(&s, &(tyn_renderer_desc){.mode = TYN_MODE_FULL, .width = W, .height = H}, &err);
    if (!r) fail_msg("%s", err.msg);
    tyn_image a, b;
    draw_read(r, &a);
    tyn_renderer_destroy(r);
    tyn_ref_desc d = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_UNOCCLUDED, .width = W, .height = H};
    if (!tyn_ref_render(&s, &d, &b, NULL, &err)) fail_msg("%s", err.msg);
    double sum = 0;
    for (size_t i = 0; i < 3 * (size_t)W * H; i++) sum += fabs(b.data[i]);
    snprintf(label, sizeof label, "sun layer %g x %g m k %g eye %s", side, height, k, outside ? "outside" : "inside");
    bool ok = tyn_test_expect_image(label, &a, &b, sum > 0 ? 0.01 : -1, sum > 0 && hold ? 0.01 : -1, NULL);
    tyn_image_release(&a);
    tyn_image_release(&b);
    tyn_scene_release(&s);
    return ok;
}

static void full_sun_iss_in_a_deep_haze_layer(void **state)
{
    (void)state;
    const double heights[] = {100, 300, 700};
    int bad = 0;
    for (size_t i = 0; i < 3; i++) bad += !sun_layer_matches(4000, heights[i], 0.02, false, 48, 27, true);
    assert_int_equal(bad, 0);
}

/* The sun's closed form and ISS over extinction 1e-4 to 1e3 per metre and boxes 1e-2 to
 * 1e5 m wide (half as tall), the eye inside and outside, looking up and down (a 100
 * degree field of view across the horizon): every pixel finite and not negative (dense
 * haze gave NaN pixels from 0 * inf in the closed form: 2,068 of 160x90 on `window` at
 * extinction 50; a box of +-1000 m 43 %). Against the reference: the next test. */
static void full_sun_over_extreme_media_is_finite(void **state)
{
    (void)state;
    const double ks[] = {1e-4, 1.0, 50.0, 1e3}, sides[] = {1e-2, 100.0, 2000.0, 1e5};
    int bad = 0;
    for (size_t a = 0; a < sizeof ks / sizeof *ks; a++)
        for (size_t b = 0; b < sizeof sides / sizeof *sides; b++)
            for (int outside = 0; outside < 2; outside++) {
                tyn_scene s;
                tyn_error err;
                sun_layer_load(sides[b], sides[b] / 2, ks[a], outside, &s);
                tyn_renderer *r =
                    tyn_renderer_create(&s, &(tyn_renderer_desc){.mode = TYN_MODE_FULL, .width = 16, .height = 10}, &err);
                if (!r) fail_msg("%s", err.msg);
                for (int iss = 1; iss >= 0; iss--) {
                    tyn_renderer_set_mode(r, TYN_MODE_FULL, !iss);
                    tyn_image img;
                    draw_read(r, &img);
                    int n = 0;
                    for (size_t i = 0; i < 3 * (size_t)img.width * img.height; i++) n += !(img.data[i] >= 0 && isfinite(img.data[i]));
                    if (n) print_message("  k %g side %g eye %s iss %d: %d values not finite or negative\n", ks[a], sides[b],
                                         outside ? "outside" : "inside", iss, n);
                    bad += n > 0;
                    tyn_image_release(&img);
                }
                tyn_renderer_destroy(r);
                tyn_scene_release(&s);
            }
    assert_int_equal(bad, 0);
}

/* The same sweep against the reference's unoccluded ISS (32x20): within 1 % relative L1
 * wherever the reference is not black, and 1 % of pixels over 5 %. The ground outside a
 * dense box that shades it is lit only by the box's glow, from a skin about 1 / k thick
 * along the edges with the faces the sunlight enters through: GL integrates those bands
 * over their area (sun_bands), the reference over the faces P sees with cells graded
 * towards those edges (face_breakpoints); both of them had missed it, the hemisphere's
 * directions in GL and the directions' cells in the reference (k 1 on 2000 m: GL 1.58,
 * the reference 20 times too dark). Not held to the pixels over 5 % (docs/lights.md, the
 * sun's ISS): the box of k 1 on 100 m with the eye inside, 1.8e-3 relative L1 but 13 % of
 * pixels over 5 %, on the grey box's Phong lobe at radiances of 1e-25. Before the
 * grid's layers (one per sunlit face, each over its own e^{-k d}) the 1e5 m box of k 1e-4
 * was 4.3e-2 off with the eye inside and that 100 m box 2.6e-2; before the slab's weight
 * (sun_slab_weight in sun.c) the 1 cm boxes put 1500 times the glow into the shade. */
static void full_sun_over_extreme_media_matches_the_reference(void **state)
{
    (void)state;
    const double ks[] = {1e-4, 1.0, 50.0, 1e3}, sides[] = {1e-2, 100.0, 2000.0, 1e5};
    const struct { double k, side; int outside; } open[] = {{1, 100, 0}};
    int bad = 0, held = 0;
    for (size_t a = 0; a < sizeof ks / sizeof *ks; a++)
        for (size_t b = 0; b < sizeof sides / sizeof *sides; b++)
            for (int outside = 0; outside < 2; outside++) {
                bool hold = true;
                for (size_t i = 0; i < sizeof open / sizeof *open; i++)
                    if (open[i].k == ks[a] && open[i].side == sides[b] && open[i].outside == outside) hold = false;
                if (!hold) print_message("  not held to the pixels over 5 %%:\n");
                bool ok = sun_layer_matches(sides[b], sides[b] / 2, ks[a], outside, 32, 20, hold);
                bad += !ok;
                held += hold;
            }
    print_message("sun sweep: %d scenes, %d held to the pixels over 5 %% too, %d outside their limits\n",
                  held + (int)(sizeof open / sizeof *open), held, bad);
    assert_int_equal(bad, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(glow_with_iss_matches_the_reference),
        cmocka_unit_test(full_occluded_iss_matches_the_occluded_reference),
        cmocka_unit_test(occluded_iss_is_the_paper_s_where_nothing_occludes),
        cmocka_unit_test(occluded_iss_without_shadow_casters),
        cmocka_unit_test(a_flat_instance_occludes_the_iss),
        cmocka_unit_test(occluded_iss_with_map_shadows),
        cmocka_unit_test(glow_without_iss_matches_the_reference),
        cmocka_unit_test(rgb_medium_three_lights_light_behind_the_eye_match),
        cmocka_unit_test(classic_matches_the_reference_without_medium),
        cmocka_unit_test(full_two_overlapping_volumes),
        cmocka_unit_test(full_eye_inside_a_shadow_volume),
        cmocka_unit_test(full_light_behind_the_eye_open_mesh_rgb),
        cmocka_unit_test(full_light_inside_a_closed_box),
        cmocka_unit_test(classic_light_inside_a_closed_box),
        cmocka_unit_test(full_light_under_a_one_sided_plane),
        cmocka_unit_test(full_light_in_view),
        cmocka_unit_test(full_occluder_crossing_the_near_plane),
        cmocka_unit_test(full_near_plane_of_1e_7),
        cmocka_unit_test(classic_near_plane_of_1e_7),
        cmocka_unit_test(full_with_iss_matches_iss_unoccluded),
        cmocka_unit_test(classic_with_surface_shadows),
        cmocka_unit_test(classic_eye_inside_a_shadow_volume),
        cmocka_unit_test(classic_occluder_crossing_the_near_plane),
        cmocka_unit_test(classic_paper_1),
        cmocka_unit_test(a_pixel_crossed_by_180_faces_is_right),
        cmocka_unit_test(a_pixel_crossed_by_360_faces_is_right),
        cmocka_unit_test(shadow_edges_on_surfaces_are_where_the_reference_has_them),
        cmocka_unit_test(classic_lit_surfaces_do_not_shadow_themselves),
        cmocka_unit_test(a_downsampled_medium_is_the_full_one_at_the_blocks_middles),
        cmocka_unit_test(a_downsampled_medium_keeps_the_occluded_iss),
        cmocka_unit_test(a_lights_glow_between_the_low_texels_is_refined),
        cmocka_unit_test(full_sixteen_lights),
        cmocka_unit_test(a_lights_reach_drops_at_most_the_cutoff),
        cmocka_unit_test(full_fig1),
        cmocka_unit_test(full_paper_1),
        cmocka_unit_test(full_spot_seen_from_outside_its_cone),
        cmocka_unit_test(full_spot_seen_from_outside_exact_kernel),
        cmocka_unit_test(full_eye_inside_a_spot_cone),
        cmocka_unit_test(full_spot_cone_crossing_the_near_plane),
        cmocka_unit_test(full_spot_overlapping_volumes_and_a_point_light),
        cmocka_unit_test(full_spot_nearly_hard_edge_forward_phase),
        cmocka_unit_test(scatter_spot_wide_shell_looking_at_the_light),
        cmocka_unit_test(classic_spot_surface_falloff_and_shadows),
        cmocka_unit_test(full_street),
        cmocka_unit_test(full_window),
        cmocka_unit_test(full_bounded_medium_light_inside_eye_outside),
        cmocka_unit_test(full_bounded_medium_light_outside),
        cmocka_unit_test(full_sunlight_through_a_window_eye_inside),
        cmocka_unit_test(full_sunlight_through_a_window_eye_outside),
        cmocka_unit_test(full_sun_grazing_the_box),
        cmocka_unit_test(full_sun_iss_eye_inside),
        cmocka_unit_test(full_sun_iss_eye_outside_ground_outside_the_box),
        cmocka_unit_test(full_sun_iss_grazing),
        cmocka_unit_test(full_sun_iss_in_a_deep_haze_layer),
        cmocka_unit_test(full_sun_over_extreme_media_is_finite),
        cmocka_unit_test(full_sun_over_extreme_media_matches_the_reference),
        cmocka_unit_test(full_bounded_iss_light_inside),
        cmocka_unit_test(full_bounded_iss_light_outside),
        cmocka_unit_test(full_two_suns_a_spot_and_a_point_light),
        cmocka_unit_test(classic_sunlight_surface_shadows),
        cmocka_unit_test(full_spot_iss_matches_the_reference),
        cmocka_unit_test(sorted_shadows_are_measured_where_volumes_overlap),
        cmocka_unit_test(map_shadows_match_the_reference),
        cmocka_unit_test(full_each_phase_function),
        cmocka_unit_test(animation_every_frame_matches),
        cmocka_unit_test(the_inscattering_table_matches_the_exact_kernel),
    };
    tyn_test_filter_from_env();
    return cmocka_run_group_tests(tests, tyn_test_gl_setup, tyn_test_gl_teardown);
}
