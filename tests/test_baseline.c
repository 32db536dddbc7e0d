/* Claims about the baselines (docs/bench.md), so that the bench compares against correct
 * implementations of them: shadow-mapped ray marching converges to the reference renderer
 * as its steps grow (512 steps within 0.5% relative L1 where two shadow volumes overlap,
 * and at least 3 x closer than 16 steps); froxels converge as the grid is refined; with
 * no medium, the baselines' shadow-mapped surfaces equal the paper's classic mode up to
 * shadow-map edges; they honour a spot light's cone and falloff and a medium that ends
 * (the same convergence); a froxel tile sizes the grid from the image; the engines'
 * temporal froxels converge over still frames and follow a moving light; the engines'
 * half-resolution marching converges and clips a spot's steps to its cone; kept shadow maps
 * are redrawn for what moved; bad parameters are refused with the field named. Images of a failing
 * comparison go to TYN_TEST_OUT. */
#include "testutil_gl.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tyndall/gl.h"
#include "tyndall/ref.h"

#define SRC TYN_TEST_SOURCE_DIR
enum { W = 96, H = 72 };

static tyn_scene scene;
static tyn_image reference;     /* ref-overlap without ISS */

static int setup(void **state)
{
    (void)state;
    tyn_error err;
    if (tyn_test_gl_setup(state)) return -1;
    if (!tyn_scene_load(SRC "/tests/scenes/ref-overlap.json", &scene, &err)) { fprintf(stderr, "%s\n", err.msg); return -1; }
    tyn_ref_desc d = {.iss = TYN_REF_ISS_OFF, .width = W, .height = H};
    if (!tyn_ref_render(&scene, &d, &reference, NULL, &err)) { fprintf(stderr, "%s\n", err.msg); return -1; }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    tyn_image_release(&reference);
    tyn_scene_release(&scene);
    return tyn_test_gl_teardown(state);
}

static void render(const tyn_scene *s, tyn_render_mode mode, const tyn_baseline_desc *b, tyn_image *out)
{
    tyn_error err;
    tyn_renderer_desc rd = {.mode = mode, .no_iss = true, .width = W, .height = H, .baseline = *b};
    tyn_renderer *r = tyn_renderer_create(s, &rd, &err);
    if (!r) fail_msg("%s", err.msg);
    if (!tyn_renderer_render(r, 0.0f, &err) || !tyn_renderer_read(r, out, &err)) fail_msg("%s", err.msg);
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    tyn_renderer_destroy(r);
}

static double error_of(const char *name, const tyn_image *a, const tyn_image *b, double limit)
{
    tyn_image_metrics m;
    char label[64];
    snprintf(label, sizeof label, "baseline %s", name);
    if (!tyn_test_expect_image(label, a, b, limit, -1, &m))
        fail_msg("%s: relative L1 %.3e over %.3e (images in TYN_TEST_OUT)", name, m.rel_l1, limit);
    return m.rel_l1;
}

static void raymarching_converges_to_the_reference(void **state)
{
    (void)state;
    tyn_image few, many;
    render(&scene, TYN_MODE_RAYMARCH, &(tyn_baseline_desc){.march_steps = 16, .shadow_map_size = 2048}, &few);
    render(&scene, TYN_MODE_RAYMARCH, &(tyn_baseline_desc){.march_steps = 512, .shadow_map_size = 2048}, &many);
    double e16 = error_of("raymarch-16", &few, &reference, 1.0);
    double e512 = error_of("raymarch-512", &many, &reference, 0.005);
    assert_true(e512 * 3 < e16);
    tyn_image_release(&few);
    tyn_image_release(&many);
}

static void froxels_converge_with_the_grid(void **state)
{
    (void)state;
    tyn_image coarse, fine;
    render(&scene, TYN_MODE_FROXEL, &(tyn_baseline_desc){.froxels = {12, 9, 8}, .shadow_map_size = 2048}, &coarse);
    render(&scene, TYN_MODE_FROXEL, &(tyn_baseline_desc){.froxels = {96, 72, 128}, .shadow_map_size = 2048}, &fine);
    double ec = error_of("froxel-12x9x8", &coarse, &reference, 1.0);
    double ef = error_of("froxel-96x72x128", &fine, &reference, 0.01);
    assert_true(ef * 2 < ec);
    tyn_image_release(&coarse);
    tyn_image_release(&fine);
}

/* the baselines converge to the reference on scene name as they do for point lights:
 * raymarch-512 within 0.5 %, froxel-96x72xZ within 1 % relative L1 */
static void baselines_converge_with(const char *name, const char *what, int slices)
{
    tyn_scene s;
    tyn_error err;
    tyn_test_load_scene(name, &s);
    tyn_image ref, march, frox;
    tyn_ref_desc d = {.iss = TYN_REF_ISS_OFF, .width = W, .height = H};
    if (!tyn_ref_render(&s, &d, &ref, NULL, &err)) fail_msg("%s", err.msg);
    render(&s, TYN_MODE_RAYMARCH, &(tyn_baseline_desc){.march_steps = 512, .shadow_map_size = 2048}, &march);
    render(&s, TYN_MODE_FROXEL, &(tyn_baseline_desc){.froxels = {96, 72, slices}, .shadow_map_size = 2048}, &frox);
    char label[64];
    snprintf(label, sizeof label, "raymarch-512, %s", what);
    error_of(label, &march, &ref, 0.005);
    snprintf(label, sizeof label, "froxel-96x72x%d, %s", slices, what);
    error_of(label, &frox, &ref, 0.01);
    tyn_image_release(&ref);
    tyn_image_release(&march);
    tyn_image_release(&frox);
    tyn_scene_release(&s);
}

static void baselines_converge_on(const char *name, const char *what) { baselines_converge_with(name, what, 128); }

/* a spot (its cone and falloff) beside a point light */
static void the_baselines_honour_a_spot_cone_and_falloff(void **state)
{
    (void)state;
    baselines_converge_on("gl-spot-overlap", "spot");
}

/* a medium that ends, the light outside it: the baselines integrate inside its box only,
 * the light's path attenuated over its part in the box */
static void the_baselines_honour_a_medium_that_ends(void **state)
{
    (void)state;
    baselines_converge_on("ref-bounds-light-outside", "bounds");
}

/* sunlight through a window, and two suns with a spot and a point light: the baselines'
 * orthographic shadow maps over the fog box and the sun's path in it (the window's thin
 * beam needs twice the froxel slices: 1.5e-2 with 128, 8.9e-3 with 256, 5.4e-3 with 512) */
static void the_baselines_honour_sunlight(void **state)
{
    (void)state;
    baselines_converge_with("ref-sun-window", "sun", 256);
    baselines_converge_on("ref-sun-mixed", "suns, spot, point");
}

/* no medium: both baselines are the shadow-mapped Phong surfaces, which must equal the
 * paper's classic mode (exact shadow volumes) except along shadow edges */
static void without_medium_the_baselines_are_classic_surfaces(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_test_load_scene("ref-overlap", &s);
    s.has_medium = false;
    tyn_image classic, march, frox;
    render(&s, TYN_MODE_CLASSIC, &(tyn_baseline_desc){0}, &classic);
    render(&s, TYN_MODE_RAYMARCH, &(tyn_baseline_desc){0}, &march);
    render(&s, TYN_MODE_FROXEL, &(tyn_baseline_desc){0}, &frox);
    error_of("raymarch, clear air", &march, &classic, 0.005);
    error_of("froxel, clear air", &frox, &classic, 0.005);
    tyn_image_release(&classic);
    tyn_image_release(&march);
    tyn_image_release(&frox);
    tyn_scene_release(&s);
}

/* froxel_tile T is the grid of ceil(W / T) x ceil(H / T) froxels, bit for bit */
static void a_froxel_tile_sizes_the_grid_from_the_image(void **state)
{
    (void)state;
    tyn_image tiled, grid;
    render(&scene, TYN_MODE_FROXEL, &(tyn_baseline_desc){.froxels = {0, 0, 32}, .froxel_tile = 7}, &tiled);
    render(&scene, TYN_MODE_FROXEL, &(tyn_baseline_desc){.froxels = {(W + 6) / 7, (H + 6) / 7, 32}}, &grid);
    assert_memory_equal(tiled.data, grid.data, sizeof(float) * 3 * W * H);
    tyn_image_release(&tiled);
    tyn_image_release(&grid);
}

/* froxel_temporal: the jittered injections of still frames average towards the froxels'
 * mean, so that 24 still frames of a coarse grid are closer to the reference than its
 * first one, and the history follows a light that moves: against 24 still frames drawn
 * from the start at the new position, the frame after the move (its ghost) is off by
 * more than twice what the frame 24 frames after it is, which is within 2 % (the
 * jitter's own noise: the two sequences sample different points) */
static void engine_froxels_converge_over_still_frames_and_follow_a_move(void **state)
{
    (void)state;
    tyn_error err;
    tyn_renderer_desc rd = {.mode = TYN_MODE_FROXEL, .no_iss = true, .width = W, .height = H,
                            .baseline = {.froxels = {0, 0, 64}, .froxel_tile = 8, .froxel_temporal = true}};
    tyn_renderer *r = tyn_renderer_create(&scene, &rd, &err), *fresh = NULL;
    if (!r) fail_msg("%s", err.msg);
    tyn_image first, still, moved, ref_moved;
    if (!tyn_renderer_render(r, 0, &err) || !tyn_renderer_read(r, &first, &err)) fail_msg("%s", err.msg);
    for (int k = 0; k < 24; k++)
        if (!tyn_renderer_render(r, 0, &err)) fail_msg("%s", err.msg);
    if (!tyn_renderer_read(r, &still, &err)) fail_msg("%s", err.msg);
    double e1 = error_of("froxel-engine, first frame", &first, &reference, 1.0);
    double e24 = error_of("froxel-engine, 24 still frames", &still, &reference, 1.0);
    print_message("froxel-engine 12x9x64 at %dx%d: first frame %.3g, after 24 still frames %.3g\n", W, H, e1, e24);
    assert_true(e24 < e1);
    tyn_light l = *tyn_renderer_light(r, 0);
    l.position[0] += 0.7f;
    if (!tyn_renderer_set_light(r, 0, &l, &err)) fail_msg("%s", err.msg);
    tyn_image ghost;
    if (!tyn_renderer_draw(r, &err) || !tyn_renderer_read(r, &ghost, &err)) fail_msg("%s", err.msg);
    for (int k = 1; k < 24; k++)
        if (!tyn_renderer_draw(r, &err)) fail_msg("%s", err.msg);
    if (!tyn_renderer_read(r, &moved, &err)) fail_msg("%s", err.msg);
    if (!(fresh = tyn_renderer_create(&scene, &rd, &err))) fail_msg("%s", err.msg);
    tyn_renderer_set_time(fresh, 0);
    if (!tyn_renderer_set_light(fresh, 0, &l, &err)) fail_msg("%s", err.msg);
    for (int k = 0; k < 24; k++)
        if (!tyn_renderer_draw(fresh, &err)) fail_msg("%s", err.msg);
    if (!tyn_renderer_read(fresh, &ref_moved, &err)) fail_msg("%s", err.msg);
    double eg = error_of("froxel-engine, the frame after a move", &ghost, &ref_moved, 1.0);
    double em = error_of("froxel-engine, 24 frames after a move", &moved, &ref_moved, 0.02);
    print_message("froxel-engine after a move: %.3g, 24 frames later %.3g\n", eg, em);
    assert_true(2 * em < eg);
    tyn_image_release(&ghost);
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    tyn_image_release(&first);
    tyn_image_release(&still);
    tyn_image_release(&moved);
    tyn_image_release(&ref_moved);
    tyn_renderer_destroy(r);
    tyn_renderer_destroy(fresh);
}

/* the cube shadow maps are kept for lights that did not move and redrawn for one that
 * did, or for all when a caster moved: each frame bit for bit a new renderer's */
static void kept_shadow_maps_follow_a_moving_light_and_caster(void **state)
{
    (void)state;
    tyn_error err;
    tyn_renderer_desc rd = {.mode = TYN_MODE_FROXEL, .no_iss = true, .width = W, .height = H,
                            .baseline = {.froxels = {24, 18, 32}, .shadow_map_size = 256}};
    tyn_renderer *r = tyn_renderer_create(&scene, &rd, &err);
    if (!r) fail_msg("%s", err.msg);
    tyn_image a, b;
    if (!tyn_renderer_render(r, 0, &err)) fail_msg("%s", err.msg);
    tyn_light l = *tyn_renderer_light(r, 0);
    l.position[1] += 0.3f;
    tyn_transform t = scene.objects[0].transform;
    t.translate[0] += 0.2f;
    for (int step = 0; step < 2; step++) {
        /* step 0: the first light moved; step 1: and the first object too */
        if (step == 0 && !tyn_renderer_set_light(r, 0, &l, &err)) fail_msg("%s", err.msg);
        if (step == 1 && !tyn_renderer_set_transform(r, 0, &t, &err)) fail_msg("%s", err.msg);
        if (!tyn_renderer_draw(r, &err) || !tyn_renderer_read(r, &a, &err)) fail_msg("%s", err.msg);
        tyn_renderer *fresh = tyn_renderer_create(&scene, &rd, &err);
        if (!fresh) fail_msg("%s", err.msg);
        tyn_renderer_set_time(fresh, 0);
        if (!tyn_renderer_set_light(fresh, 0, &l, &err)) fail_msg("%s", err.msg);
        if (step == 1 && !tyn_renderer_set_transform(fresh, 0, &t, &err)) fail_msg("%s", err.msg);
        if (!tyn_renderer_draw(fresh, &err) || !tyn_renderer_read(fresh, &b, &err)) fail_msg("%s", err.msg);
        if (memcmp(a.data, b.data, sizeof(float) * 3 * W * H))
            fail_msg("step %d: the kept maps' frame differs from a new renderer's (%s)", step,
                     step ? "a caster moved" : "a light moved");
        tyn_image_release(&a);
        tyn_image_release(&b);
        tyn_renderer_destroy(fresh);
    }
    tyn_renderer_destroy(r);
}

/* march_downsample 2 (raymarch-half): converges as its steps grow, to within the
 * upsampling's error (many steps: 1 %), and a spot's steps clipped to its cone make 16
 * of them closer to the reference than 16 full-resolution steps over the whole ray */
static void engine_raymarching_converges_and_clips_to_cones(void **state)
{
    (void)state;
    tyn_image few, many;
    render(&scene, TYN_MODE_RAYMARCH, &(tyn_baseline_desc){.march_steps = 8, .march_downsample = 2, .shadow_map_size = 2048},
           &few);
    render(&scene, TYN_MODE_RAYMARCH,
           &(tyn_baseline_desc){.march_steps = 256, .march_downsample = 2, .shadow_map_size = 2048}, &many);
    double e8 = error_of("raymarch-half-8", &few, &reference, 1.0);
    double e256 = error_of("raymarch-half-256", &many, &reference, 0.01);
    assert_true(e256 < e8);
    tyn_image_release(&few);
    tyn_image_release(&many);
    tyn_scene s;
    tyn_error err;
    tyn_test_load_scene("gl-spot-overlap", &s);
    tyn_image ref, half, full;
    tyn_ref_desc d = {.iss = TYN_REF_ISS_OFF, .width = W, .height = H};
    if (!tyn_ref_render(&s, &d, &ref, NULL, &err)) fail_msg("%s", err.msg);
    render(&s, TYN_MODE_RAYMARCH, &(tyn_baseline_desc){.march_steps = 16, .march_downsample = 2}, &half);
    render(&s, TYN_MODE_RAYMARCH, &(tyn_baseline_desc){.march_steps = 16}, &full);
    double eh = error_of("raymarch-half-16, spot", &half, &ref, 1.0), ef = error_of("raymarch-16, spot", &full, &ref, 1.0);
    print_message("raymarch at %dx%d: half 8 steps %.3g, 256 steps %.3g; spot: half-16 %.3g, full-16 %.3g\n", W, H, e8,
                  e256, eh, ef);
    assert_true(eh < ef);
    tyn_image_release(&ref);
    tyn_image_release(&half);
    tyn_image_release(&full);
    tyn_scene_release(&s);
}

static void bad_parameters_are_refused(void **state)
{
    (void)state;
    tyn_error err;
    tyn_renderer_desc rd = {.mode = TYN_MODE_RAYMARCH, .width = 8, .height = 8, .baseline = {.march_steps = -1}};
    assert_null(tyn_renderer_create(&scene, &rd, &err));
    assert_non_null(strstr(err.msg, "march_steps"));
    rd.baseline.march_steps = 0;
    tyn_renderer *r = tyn_renderer_create(&scene, &rd, &err);
    assert_non_null(r);
    assert_false(tyn_renderer_set_baseline(r, &(tyn_baseline_desc){.froxels = {0, 2000, 0}}, &err));
    assert_non_null(strstr(err.msg, "height"));
    assert_false(tyn_renderer_set_baseline(r, &(tyn_baseline_desc){.shadow_map_size = 8}, &err));
    assert_non_null(strstr(err.msg, "shadow_map_size"));
    assert_false(tyn_renderer_set_baseline(r, &(tyn_baseline_desc){.march_downsample = 5}, &err));
    assert_non_null(strstr(err.msg, "march_downsample"));
    assert_false(tyn_renderer_set_baseline(r, &(tyn_baseline_desc){.froxel_tile = 1}, &err));
    assert_non_null(strstr(err.msg, "froxel_tile"));
    assert_true(tyn_renderer_set_baseline(r, &(tyn_baseline_desc){.march_steps = 8, .froxels = {8, 8, 8}}, &err));
    assert_true(tyn_renderer_render(r, 0.0f, &err));
    tyn_renderer_destroy(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(raymarching_converges_to_the_reference),
        cmocka_unit_test(froxels_converge_with_the_grid),
        cmocka_unit_test(the_baselines_honour_a_spot_cone_and_falloff),
        cmocka_unit_test(the_baselines_honour_a_medium_that_ends),
        cmocka_unit_test(the_baselines_honour_sunlight),
        cmocka_unit_test(without_medium_the_baselines_are_classic_surfaces),
        cmocka_unit_test(a_froxel_tile_sizes_the_grid_from_the_image),
        cmocka_unit_test(engine_froxels_converge_over_still_frames_and_follow_a_move),
        cmocka_unit_test(kept_shadow_maps_follow_a_moving_light_and_caster),
        cmocka_unit_test(engine_raymarching_converges_and_clips_to_cones),
        cmocka_unit_test(bad_parameters_are_refused),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
