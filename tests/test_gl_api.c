/* Claim: the renderer's per-frame API does what it says. Lights added, moved and removed,
 * camera, object transforms, medium and phase set through it give the image of a
 * renderer made from a scene that says the same (the phase change rebuilds the tables);
 * lights add up; removing restores; tyn_renderer_present puts the float target into a
 * caller's framebuffer; tyn_renderer_composite blends the medium over the caller's image
 * with the exact transmittance; shadow volumes are rebuilt only for what moved.
 * llvmpipe headless; no GL error. */
#include "testutil.h"

#include <epoxy/gl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tyndall/gl.h"

#define SRC TYN_TEST_SOURCE_DIR

static tyn_gl_headless *gl;

static int setup(void **state)
{
    tyn_error err;
    gl = tyn_gl_headless_create(&err);
    if (!gl) { fprintf(stderr, "test_gl_api: %s\n", err.msg); return -1; }
    return 0;
}

static int teardown(void **state)
{
    tyn_gl_headless_destroy(gl);
    return 0;
}

static void load(const char *name, tyn_scene *s)
{
    char path[1024];
    tyn_error err;
    snprintf(path, sizeof path, "%s/tests/scenes/%s.json", SRC, name);
    if (!tyn_scene_load(path, s, &err)) fail_msg("%s", err.msg);
}

static tyn_renderer *make(const tyn_scene *s)
{
    tyn_error err;
    tyn_renderer_desc d = {0};
    tyn_renderer *r = tyn_renderer_create(s, &d, &err);
    if (!r) fail_msg("%s", err.msg);
    return r;
}

static void draw(tyn_renderer *r, tyn_image *img)
{
    tyn_error err;
    if (!tyn_renderer_draw(r, &err) || !tyn_renderer_read(r, img, &err)) fail_msg("%s", err.msg);
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
}

/* largest |a - b| relative to the largest value of b */
static double diff(const tyn_image *a, const tyn_image *b)
{
    double worst = 0, top = 0;
    size_t n = 3 * (size_t)a->width * a->height;
    for (size_t i = 0; i < n; i++) {
        worst = fmax(worst, fabs((double)a->data[i] - b->data[i]));
        top = fmax(top, fabs((double)b->data[i]));
    }
    return worst / fmax(top, 1e-30);
}

static void lights_add_up_and_removing_restores(void **state)
{
    tyn_scene s;
    load("gl-api", &s);
    tyn_renderer *r = make(&s);
    tyn_error err;
    tyn_image both, one, two, none, again;
    draw(r, &both);
    tyn_light l0 = *tyn_renderer_light(r, 0), l1 = *tyn_renderer_light(r, 1);
    assert_true(tyn_renderer_remove_light(r, 1, &err));
    draw(r, &one);
    assert_true(tyn_renderer_remove_light(r, 0, &err));
    assert_int_equal(tyn_renderer_num_lights(r), 0);
    draw(r, &none);
    assert_int_equal(tyn_renderer_add_light(r, &l1, &err), 0);
    draw(r, &two);
    assert_int_equal(tyn_renderer_add_light(r, &l0, &err), 1);
    assert_false(tyn_renderer_remove_light(r, 2, &err));
    assert_non_null(strstr(err.msg, "no such light"));
    tyn_light bad = l0;
    bad.intensity[1] = -1;
    assert_int_equal(tyn_renderer_add_light(r, &bad, &err), -1);
    draw(r, &again); /* the same lights in the other order: the same sum */
    tyn_image sum;
    assert_true(tyn_image_alloc(&sum, both.width, both.height, &err));
    for (size_t i = 0; i < 3 * (size_t)both.width * both.height; i++) sum.data[i] = one.data[i] + two.data[i] - none.data[i];
    double add = diff(&sum, &both), order = diff(&again, &both);
    print_message("two lights = one + the other - none: %.2e; reordered %.2e\n", add, order);
    assert_true(add < 1e-5);
    assert_true(order < 1e-5);
    /* a moved light is that light */
    l0.position[0] += 0.7f;
    assert_true(tyn_renderer_set_light(r, 1, &l0, &err));
    tyn_image moved, want;
    draw(r, &moved);
    s.lights[0].position[0] += 0.7f;
    tyn_renderer *q = make(&s);
    draw(q, &want);
    assert_true(diff(&moved, &want) < 1e-5);
    tyn_renderer_destroy(q);
    tyn_image *imgs[] = {&both, &one, &two, &none, &again, &sum, &moved, &want};
    for (int i = 0; i < 8; i++) tyn_image_release(imgs[i]);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* camera, transform, medium and phase through the API vs a renderer made from the edited scene */
static void setters_match_a_scene_that_says_the_same(void **state)
{
    tyn_scene s;
    load("gl-api", &s);
    tyn_renderer *r = make(&s);
    tyn_error err;
    tyn_camera cam = s.camera;
    cam.position[0] = 1.5f;
    cam.fov_y = 60;
    tyn_transform t = {{0.3f, 0, -0.2f}, {0, 25, 0}, {1, 1.5f, 1}};
    tyn_medium m = s.medium;
    m.extinction[0] = 0.35; m.extinction[1] = 0.25; m.extinction[2] = 0.1;
    m.albedo[2] = 0.5;
    m.ambient[0] = 0.01;
    tyn_phase_desc ph = {.type = TYN_PHASE_SCHLICK, .k = 0.6};
    tyn_renderer_set_camera(r, &cam);
    assert_true(tyn_renderer_set_transform(r, 1, &t, &err));
    assert_true(tyn_renderer_set_medium(r, &m, &err));
    assert_true(tyn_renderer_set_phase(r, &ph, &err));
    tyn_image got, want;
    draw(r, &got);
    s.camera = cam;
    s.objects[1].transform = t;
    s.medium = m;
    tyn_phase_release(&s.phase);
    assert_true(tyn_phase_init(&ph, &s.phase, &err));
    tyn_renderer *q = make(&s);
    draw(q, &want);
    double e = diff(&got, &want);
    print_message("camera, transform, medium, phase set per frame vs a scene that says so: %.2e\n", e);
    assert_true(e < 1e-6);
    /* refusals leave the state as it was */
    tyn_medium badm = m;
    badm.albedo[0] = 1.5;
    assert_false(tyn_renderer_set_medium(r, &badm, &err));
    assert_non_null(strstr(err.msg, "albedo"));
    tyn_phase_desc badp = {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 1.0};
    assert_false(tyn_renderer_set_phase(r, &badp, &err));
    assert_false(tyn_renderer_set_transform(r, 7, &t, &err));
    tyn_image still;
    draw(r, &still);
    assert_true(diff(&still, &want) < 1e-6);
    /* clear air through the API is the scene without medium */
    assert_true(tyn_renderer_set_medium(r, NULL, &err));
    assert_null(tyn_renderer_medium(r));
    tyn_image clear, clear_want;
    draw(r, &clear);
    tyn_renderer_destroy(q);
    s.has_medium = false;
    q = make(&s);
    draw(q, &clear_want);
    assert_true(diff(&clear, &clear_want) < 1e-6);
    tyn_image *imgs[] = {&got, &want, &still, &clear, &clear_want};
    for (int i = 0; i < 5; i++) tyn_image_release(imgs[i]);
    tyn_renderer_destroy(q);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* a caller's float framebuffer, cleared to c */
static GLuint caller_target(int w, int h, float c, GLuint *tex)
{
    GLuint fbo;
    glCreateTextures(GL_TEXTURE_2D, 1, tex);
    glTextureStorage2D(*tex, 1, GL_RGBA32F, w, h);
    glCreateFramebuffers(1, &fbo);
    glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT0, *tex, 0);
    const float v[4] = {c, c, c, 1};
    glClearNamedFramebufferfv(fbo, GL_COLOR, 0, v);
    return fbo;
}

static float *read_target(GLuint tex, int w, int h)
{
    float *p = malloc(sizeof(float) * 4 * (size_t)w * h);
    glGetTextureImage(tex, 0, GL_RGBA, GL_FLOAT, (GLsizei)(sizeof(float) * 4 * (size_t)w * h), p);
    return p;
}

static void present_puts_the_image_into_the_callers_framebuffer(void **state)
{
    tyn_scene s;
    load("gl-api", &s);
    tyn_renderer *r = make(&s);
    tyn_error err;
    tyn_image img;
    draw(r, &img);
    int W = img.width, H = img.height;
    GLuint tex, fbo = caller_target(W, H, 0.5f, &tex);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo); /* the caller's binding, which must survive */
    assert_true(tyn_renderer_present(r, fbo, 0, 0, W, H, 2.0f, false, &err));
    GLint bound = 0;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &bound);
    assert_int_equal(bound, (GLint)fbo);
    float *p = read_target(tex, W, H);
    double worst = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            for (int c = 0; c < 3; c++) /* GL rows bottom to top */
                worst = fmax(worst, fabs(p[4 * ((size_t)(H - 1 - y) * W + x) + c] - 2.0 * img.data[3 * ((size_t)y * W + x) + c]));
    print_message("present x2 vs read back x2: largest difference %.2e\n", worst);
    assert_true(worst < 1e-6);
    assert_false(tyn_renderer_present(r, fbo, 0, 0, 0, H, 1.0f, false, &err));
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    free(p);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteFramebuffers(1, &fbo);
    glDeleteTextures(1, &tex);
    tyn_image_release(&img);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* A black wall 5 m ahead: over a caller's image of 0 the composite is the full render
 * (nothing of the surface to keep), and over 1 it adds exactly e^{-k d}, d = 5 sqrt(1 + x^2 + y^2) */
static void composite_blends_the_medium_over_the_callers_image(void **state)
{
    tyn_scene s;
    load("gl-wall", &s);
    tyn_renderer *r = make(&s);
    tyn_error err;
    tyn_image full;
    draw(r, &full);
    int W = full.width, H = full.height;
    GLuint t0, t1, f0 = caller_target(W, H, 0.0f, &t0), f1 = caller_target(W, H, 1.0f, &t1);
    assert_true(tyn_renderer_composite(r, f0, 0, 0, W, H, &err));
    assert_true(tyn_renderer_composite(r, f1, 0, 0, W, H, &err));
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    float *a = read_target(t0, W, H), *b = read_target(t1, W, H);
    double worst_m = 0, worst_t = 0, top = 0, th = tan(20.0 * M_PI / 180);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            size_t g = 4 * ((size_t)(H - 1 - y) * W + x);
            double px = ((x + 0.5) / W * 2 - 1) * th * W / H, py = (1 - (y + 0.5) / H * 2) * th;
            double T = exp(-0.3 * 5 * sqrt(1 + px * px + py * py));
            for (int c = 0; c < 3; c++) {
                double f = full.data[3 * ((size_t)y * W + x) + c];
                top = fmax(top, f);
                worst_m = fmax(worst_m, fabs(a[g + c] - f));
                worst_t = fmax(worst_t, fabs((b[g + c] - a[g + c]) - T));
            }
        }
    print_message("composite: medium vs the full render %.2e (of the largest), transmittance vs exact %.2e\n",
                  worst_m / top, worst_t);
    assert_true(worst_m / top < 1e-5);
    assert_true(worst_t < 1e-5);
    free(a);
    free(b);
    glDeleteFramebuffers(1, &f0);
    glDeleteFramebuffers(1, &f1);
    glDeleteTextures(1, &t0);
    glDeleteTextures(1, &t1);
    tyn_image_release(&full);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* Steps 1 and 4 run again only for what moved, and the kept volumes give the same image */
static void shadow_volumes_are_rebuilt_only_when_something_moves(void **state)
{
    tyn_scene s;
    load("gl-api", &s);
    tyn_renderer *r = make(&s);
    tyn_error err;
    tyn_image a, b, c, want;
    draw(r, &a);
    tyn_frame_timing t = tyn_renderer_timing(r);
    assert_int_equal(t.volumes_rebuilt, 2);
    draw(r, &b);
    t = tyn_renderer_timing(r);
    assert_int_equal(t.volumes_rebuilt, 0);
    assert_int_equal(t.volumes_reused, 2);
    assert_memory_equal(a.data, b.data, sizeof(float) * 3 * (size_t)a.width * a.height);
    tyn_light l = *tyn_renderer_light(r, 1);
    l.position[1] += 0.5f;
    assert_true(tyn_renderer_set_light(r, 1, &l, &err));
    draw(r, &c);
    t = tyn_renderer_timing(r);
    assert_int_equal(t.volumes_rebuilt, 1);
    assert_int_equal(t.volumes_reused, 1);
    tyn_transform moved = s.objects[1].transform;
    moved.translate[0] += 0.4f;
    assert_true(tyn_renderer_set_transform(r, 1, &moved, &err));
    tyn_image_release(&c);
    draw(r, &c);
    t = tyn_renderer_timing(r);
    assert_int_equal(t.volumes_rebuilt, 2);
    s.lights[1].position[1] += 0.5f;
    s.objects[1].transform = moved;
    tyn_renderer *q = make(&s);
    draw(q, &want);
    assert_true(diff(&c, &want) < 1e-6);
    tyn_renderer_destroy(q);
    tyn_image *imgs[] = {&a, &b, &c, &want};
    for (int i = 0; i < 4; i++) tyn_image_release(imgs[i]);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(lights_add_up_and_removing_restores),
        cmocka_unit_test(setters_match_a_scene_that_says_the_same),
        cmocka_unit_test(present_puts_the_image_into_the_callers_framebuffer),
        cmocka_unit_test(composite_blends_the_medium_over_the_callers_image),
        cmocka_unit_test(shadow_volumes_are_rebuilt_only_when_something_moves),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
