/* Claim: the renderer's per-frame API does what it says. Lights added, moved and removed,
 * camera, object transforms, medium and phase set through it give the image of a
 * renderer made from a scene that says the same (the phase change rebuilds the tables);
 * lights add up; removing restores; a sun set into a medium without bounds is refused
 * when it is set; tyn_renderer_present puts the float target into a
 * caller's framebuffer; tyn_renderer_composite blends the medium over the caller's image
 * with the exact transmittance; shadow volumes are rebuilt only for what moved. The
 * caller's debug callback and GL state survive every call, and tyndall's own state is
 * not disturbed by the caller's; GL errors are counted per renderer and per call; a
 * baseline program that fails to link leaks nothing and is not linked again. Creating a
 * renderer with no current context, or targets larger than the driver can hold, says so.
 * llvmpipe headless; no GL error. */
#include "testutil_gl.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl/effect.h"
#include "gl/internal.h"
#include "tyndall/gl.h"


/* a mode's renderer; TYN_MODE_FULL_DOWNSAMPLED: full, its medium downsampled 2 x 2 and
 * refined; TYN_MODE_FULL_OCCLUDED: full with the occluded ISS */
#define TYN_MODE_FULL_DOWNSAMPLED ((tyn_render_mode)100)
#define TYN_MODE_FULL_OCCLUDED ((tyn_render_mode)101)
static tyn_renderer *make_mode(const tyn_scene *s, tyn_render_mode mode)
{
    tyn_error err;
    tyn_renderer_desc d = {.mode = mode};
    if (mode == TYN_MODE_FULL_DOWNSAMPLED) d = (tyn_renderer_desc){.mode = TYN_MODE_FULL, .medium_downsample = 2, .medium_refine = 0.1f};
    if (mode == TYN_MODE_FULL_OCCLUDED) d = (tyn_renderer_desc){.mode = TYN_MODE_FULL, .iss = TYN_ISS_OCCLUDED};
    tyn_renderer *r = tyn_renderer_create(s, &d, &err);
    if (!r) fail_msg("%s", err.msg);
    return r;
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

/* draws r into *img; the frame's timing */
static tyn_frame_timing draw_timed(tyn_renderer *r, tyn_image *img)
{
    draw(r, img);
    return tyn_renderer_timing(r);
}

/* light i of r raised by dy; the light as set */
static tyn_light raise_light(tyn_renderer *r, int i, float dy)
{
    tyn_error err;
    tyn_light l = *tyn_renderer_light(r, i);
    l.position[1] += dy;
    if (!tyn_renderer_set_light(r, i, &l, &err)) fail_msg("%s", err.msg);
    return l;
}

static void lights_add_up_and_removing_restores(void **state)
{
    tyn_scene s;
    tyn_test_load_scene("gl-api", &s);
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
    /* sunlight needs a medium that ends (this one has no bounds): refused when it is set,
     * not at the next draw, which then draws what was there */
    tyn_light sun = {.type = TYN_LIGHT_DIRECTIONAL, .direction = {0, -1, 0}, .intensity = {1, 1, 1}};
    assert_int_equal(tyn_renderer_add_light(r, &sun, &err), -1);
    assert_non_null(strstr(err.msg, "light 2 is directional and the medium has no bounds"));
    assert_false(tyn_renderer_set_light(r, 0, &sun, &err));
    assert_non_null(strstr(err.msg, "light 0 is directional and the medium has no bounds"));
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

/* A spot's ISS factor tables (tyn_spot_iss_build, per cone, shared by spots with the same
 * cone) follow its cone through tyn_renderer_set_light and tyn_renderer_add_light: each
 * image equals that of a renderer made from a scene that says the same, and the cone
 * changes the image */
static void a_spots_iss_follows_its_cone(void **state)
{
    tyn_scene s;
    tyn_test_load_scene("ref-spot", &s);
    tyn_renderer *r = make(&s);
    tyn_error err;
    tyn_image before, img[3], want[3];
    draw(r, &before);
    tyn_light narrow = *tyn_renderer_light(r, 0), wide = narrow, other;
    narrow.inner_cone_deg = 5;
    narrow.outer_cone_deg = 20;
    other = narrow;
    other.position[0] += 1.0f;
    assert_true(tyn_renderer_set_light(r, 0, &narrow, &err));
    draw(r, &img[0]);
    assert_int_equal(tyn_renderer_add_light(r, &other, &err), 1); /* the same cone: a copy of light 0's tables */
    draw(r, &img[1]);
    wide.position[0] = other.position[0]; /* light 1 with light 0's first cone */
    assert_true(tyn_renderer_set_light(r, 1, &wide, &err));
    draw(r, &img[2]);
    tyn_light lights[2] = {narrow, other}, *saved = s.lights;
    s.lights = lights;
    for (int k = 0; k < 3; k++) {
        s.num_lights = k == 0 ? 1 : 2;
        if (k == 2) lights[1] = wide;
        tyn_renderer *q = make(&s);
        draw(q, &want[k]);
        tyn_renderer_destroy(q);
        double e = diff(&img[k], &want[k]);
        print_message("spot cone through the API, step %d: %.2e from a renderer made so\n", k, e);
        assert_true(e < 1e-6);
    }
    s.lights = saved;
    s.num_lights = 1;
    double change = diff(&before, &img[0]);
    print_message("the narrower cone changes the image by %.2e\n", change);
    assert_true(change > 1e-2);
    tyn_image_release(&before);
    for (int k = 0; k < 3; k++) {
        tyn_image_release(&img[k]);
        tyn_image_release(&want[k]);
    }
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* camera, transform, medium and phase through the API vs a renderer made from the edited scene */
static void setters_match_a_scene_that_says_the_same(void **state)
{
    tyn_scene s;
    tyn_test_load_scene("gl-api", &s);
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
    assert_true(tyn_renderer_set_camera(r, &cam, &err));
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
    tyn_test_load_scene("gl-api", &s);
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
    tyn_test_load_scene("gl-wall", &s);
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
    tyn_test_load_scene("gl-api", &s);
    tyn_renderer *r = make(&s);
    tyn_error err;
    tyn_image a, b, c, want;
    tyn_frame_timing t = draw_timed(r, &a);
    assert_int_equal(t.volumes_rebuilt, 2);
    t = draw_timed(r, &b);
    assert_int_equal(t.volumes_rebuilt, 0);
    assert_int_equal(t.volumes_reused, 2);
    assert_memory_equal(a.data, b.data, sizeof(float) * 3 * (size_t)a.width * a.height);
    raise_light(r, 1, 0.5f);
    t = draw_timed(r, &c);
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

/* ---------------------------------------------------------------------------------- */
/* Living inside a caller's GL context                                                  */

typedef struct caller_log { int errors, messages; } caller_log;

static void GLAPIENTRY caller_callback(GLenum source, GLenum type, GLuint id, GLenum severity, GLsizei length,
                                       const GLchar *message, const void *user)
{
    caller_log *log = (caller_log *)user;
    log->messages++;
    if (type == GL_DEBUG_TYPE_ERROR) log->errors++;
}

/* the installed callback is caller_callback (GL returns it as a data pointer) */
static bool is_caller_callback(void *fn)
{
    GLDEBUGPROC want = caller_callback;
    return memcmp(&fn, &want, sizeof fn) == 0;
}

static void drain_gl_errors(void)
{
    while (glGetError() != GL_NO_ERROR) {}
}

/* an engine's callback stays installed through create, draw and destroy, receives
 * tyndall's messages while tyndall runs, and its own errors afterwards */
/* A light's in-scattering table is computed for what it depends on (the light's and the
 * eye's positions, the extinction, the phase function) and kept for the frame's later
 * passes and for later frames; a kept table gives the image a new one gives */
static void in_scattering_tables_are_built_only_for_what_changed(void **state)
{
    tyn_scene s;
    tyn_test_load_scene("gl-api", &s);
    tyn_error err;
    /* downsampled and refined: each light's medium drawn twice a frame (low, refinement) */
    tyn_renderer *r = make_mode(&s, TYN_MODE_FULL_DOWNSAMPLED);
    tyn_image a, b, c, want;
    tyn_frame_timing t = draw_timed(r, &a);
    assert_int_equal(t.tables_built, 2);
    assert_int_equal(t.tables_kept, 2);
    t = draw_timed(r, &b);
    assert_int_equal(t.tables_built, 0);
    assert_int_equal(t.tables_kept, 4);
    assert_memory_equal(a.data, b.data, sizeof(float) * 3 * (size_t)a.width * a.height);
    s.lights[1] = raise_light(r, 1, 0.5f);
    t = draw_timed(r, &c);
    assert_int_equal(t.tables_built, 1);
    assert_int_equal(t.tables_kept, 3);
    tyn_renderer *q = make_mode(&s, TYN_MODE_FULL_DOWNSAMPLED);
    draw(q, &want);
    assert_memory_equal(c.data, want.data, sizeof(float) * 3 * (size_t)c.width * c.height);
    tyn_renderer_destroy(q);
    /* the extinction, the phase function and the eye each make every light's anew */
    tyn_medium m = s.medium;
    m.extinction[1] *= 1.5;
    assert_true(tyn_renderer_set_medium(r, &m, &err));
    tyn_image_release(&c);
    draw(r, &c);
    assert_int_equal(tyn_renderer_timing(r).tables_built, 2);
    tyn_phase_desc ph = {.type = TYN_PHASE_SCHLICK, .k = 0.4};
    assert_true(tyn_renderer_set_phase(r, &ph, &err));
    tyn_image_release(&c);
    draw(r, &c);
    assert_int_equal(tyn_renderer_timing(r).tables_built, 2);
    tyn_camera cam = s.camera;
    cam.position[0] += 0.25f;
    assert_true(tyn_renderer_set_camera(r, &cam, &err));
    tyn_image_release(&c);
    draw(r, &c);
    assert_int_equal(tyn_renderer_timing(r).tables_built, 2);
    assert_int_equal(tyn_renderer_timing(r).tables_kept, 2);
    tyn_image *imgs[] = {&a, &b, &c, &want};
    for (int i = 0; i < 4; i++) tyn_image_release(imgs[i]);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* A point or spot light's ISS correction grid in a medium that ends, built by the compute
 * pass (what a GPU does) or by the C code (what llvmpipe does): the same image */
static void the_iss_grids_compute_pass_is_the_c_codes(void **state)
{
    tyn_scene s;
    tyn_test_load_scene("ref-bounds-point", &s);
    s.medium.extinction[1] = s.medium.extinction[2] = 0.3; /* per channel, two alike */
    tyn_error err;
    tyn_light spot = {.type = TYN_LIGHT_SPOT, .position = {-1, 2.5f, 1}, .direction = {0.3f, -0.9f, -0.3f},
                      .intensity = {20, 15, 10}, .inner_cone_deg = 20, .outer_cone_deg = 35};
    float n = sqrtf(spot.direction[0] * spot.direction[0] + spot.direction[1] * spot.direction[1] +
                    spot.direction[2] * spot.direction[2]);
    for (int i = 0; i < 3; i++) spot.direction[i] /= n;
    tyn_image img[2];
    for (int gpu = 0; gpu < 2; gpu++) {
        tyn_renderer *r = make(&s);
        assert_true(tyn_renderer_add_light(r, &spot, &err) == 1);
        r->light.grids_on_gpu = gpu;
        draw(r, &img[gpu]);
        assert_int_equal(r->light.point_grid.id != 0, gpu); /* the path asked for was the one taken */
        tyn_renderer_destroy(r);
    }
    /* (the grid 1 % off: 1.2e-5; the float sums against the C code's double ones: 2.5e-10) */
    assert_true(tyn_test_expect_image("iss-grid-compute", &img[1], &img[0], 1e-6, 0, NULL));
    for (int i = 0; i < 2; i++) tyn_image_release(&img[i]);
    tyn_scene_release(&s);
}

/* The occluded ISS's probes at one size, another, and the first again: the probe textures
 * are kept (made for the largest), and the image is the first one's */
static void occluded_iss_probes_are_kept_across_sizes(void **state)
{
    tyn_scene s;
    tyn_test_load_scene("gl-api", &s);
    tyn_error err;
    tyn_renderer_desc d = {.mode = TYN_MODE_FULL, .iss = TYN_ISS_OCCLUDED};
    tyn_renderer *r = tyn_renderer_create(&s, &d, &err);
    if (!r) fail_msg("%s", err.msg);
    tyn_image a, b, c;
    draw(r, &a);
    GLuint probes = r->occluded.tex[0];
    assert_true(tyn_renderer_resize(r, 40, 30, &err));
    draw(r, &c);
    assert_true(tyn_renderer_resize(r, s.width, s.height, &err));
    draw(r, &b);
    assert_true(r->occluded.tex[0] == probes); /* a smaller view used the same textures */
    assert_memory_equal(a.data, b.data, sizeof(float) * 3 * (size_t)a.width * a.height);
    /* the small view's own image: as a renderer made at that size draws it */
    tyn_renderer_desc d2 = d;
    d2.width = 40;
    d2.height = 30;
    tyn_renderer *q = tyn_renderer_create(&s, &d2, &err);
    if (!q) fail_msg("%s", err.msg);
    tyn_image want;
    draw(q, &want);
    assert_memory_equal(c.data, want.data, sizeof(float) * 3 * (size_t)c.width * c.height);
    tyn_renderer_destroy(q);
    tyn_image *imgs[] = {&a, &b, &c, &want};
    for (int i = 0; i < 4; i++) tyn_image_release(imgs[i]);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* the volume sun li lights in the box, from the renderer's lit lengths (their mean over
 * the map, its side's texels squared, a texel's area from the map's inverse) */
static double lit_volume(const tyn_renderer *r, int li)
{
    const tyn__gl_map_pass *mp = &r->map;
    int top = 0;
    while ((1 << top) < mp->lit_side) top++;
    float *mean = test_malloc(sizeof(float) * (size_t)mp->lit_layers);
    glGetTextureImage(mp->tex_lit, top, GL_RED, GL_FLOAT, (GLsizei)(sizeof(float) * (size_t)mp->lit_layers), mean);
    const float *inv = mp->suns[li].inv;
    double n = mp->sun_size, ex[3], ey[3];
    for (int a = 0; a < 3; a++) {
        ex[a] = 2.0 * inv[a] / n;
        ey[a] = 2.0 * inv[4 + a] / n;
    }
    double cx = ex[1] * ey[2] - ex[2] * ey[1], cy = ex[2] * ey[0] - ex[0] * ey[2], cz = ex[0] * ey[1] - ex[1] * ey[0];
    double v = mean[li] * (double)mp->lit_side * mp->lit_side * sqrt(cx * cx + cy * cy + cz * cz);
    test_free(mean);
    return v;
}

/* r's first light's lit volume within 0.5 % of want m^3 */
static void expect_lit_volume(const tyn_renderer *r, double want, const char *when)
{
    double v = lit_volume(r, 0);
    print_message("sun's lit volume, %s: %.4f m^3 (%g exactly)\n", when, v, want);
    assert_true(fabs(v - want) < 0.005 * want);
}

/* r's light 0, a sun, turned straight down, and a frame drawn */
static void sun_down_and_draw(tyn_renderer *r)
{
    tyn_error err;
    tyn_light l = *tyn_renderer_light(r, 0);
    l.direction[0] = 0.0f;
    l.direction[1] = -1.0f;
    if (!tyn_renderer_set_light(r, 0, &l, &err)) fail_msg("%s", err.msg);
    tyn_image img;
    draw(r, &img);
    tyn_image_release(&img);
}

/* Claim: the occluded ISS's points for a sun are drawn over the volume it lights inside
 * the box, the box less the shadow of a slab above it: its lit lengths add up to that
 * volume within 0.5 %, slanting (22.6 m^3) and again once the sun has turned straight
 * down (16 m^3: the slab shades the half x < 0) */
static void a_suns_lit_volume_is_what_it_lights_of_the_box(void **state)
{
    tyn_scene s;
    tyn_test_load_scene("gl-sun-lit-volume", &s);
    tyn_renderer *r = make_mode(&s, TYN_MODE_FULL_OCCLUDED);
    tyn_image img;
    draw(r, &img);
    tyn_image_release(&img);
    /* lit where x > -0.75 (2.1 - y): 4 * int_0^2 (2 + 0.75 (2.1 - y)) dy */
    expect_lit_volume(r, 22.6, "slanting");
    sun_down_and_draw(r);
    expect_lit_volume(r, 16.0, "straight down");
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* Claim: the lit volume follows its sun's map even where the map was drawn anew while
 * nothing read the volume: with --shadows map the maps are drawn whatever the ISS, so a
 * sun that turned straight down while the ISS was the paper's has, once it is occluded
 * again, the volume of its new direction (16 m^3), not the old one's (22.6) */
static void a_suns_lit_volume_follows_a_turn_made_while_unread(void **state)
{
    tyn_scene s;
    tyn_test_load_scene("gl-sun-lit-volume", &s);
    tyn_error err;
    tyn_renderer_desc d = {.mode = TYN_MODE_FULL, .iss = TYN_ISS_OCCLUDED, .shadows = TYN_SHADOWS_MAP};
    tyn_renderer *r = tyn_renderer_create(&s, &d, &err);
    if (!r) fail_msg("%s", err.msg);
    tyn_image img;
    draw(r, &img);
    tyn_image_release(&img);
    tyn_renderer_set_iss(r, TYN_ISS_UNOCCLUDED);
    sun_down_and_draw(r); /* the map drawn for the new direction, the volume not read */
    tyn_renderer_set_iss(r, TYN_ISS_OCCLUDED);
    draw(r, &img);
    tyn_image_release(&img);
    expect_lit_volume(r, 16.0, "after a turn made while unread");
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

static void the_callers_debug_callback_is_kept(void **state)
{
    caller_log log = {0};
    glEnable(GL_DEBUG_OUTPUT);
    glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
    glDebugMessageCallback(caller_callback, &log);
    tyn_scene s;
    tyn_test_load_scene("gl-api", &s);
    tyn_renderer *r = make(&s);
    tyn_image img;
    draw(r, &img);
    void *fn = NULL, *user = NULL;
    glGetPointerv(GL_DEBUG_CALLBACK_FUNCTION, &fn);
    glGetPointerv(GL_DEBUG_CALLBACK_USER_PARAM, &user);
    assert_true(is_caller_callback(fn));
    assert_ptr_equal(user, &log);
    /* an error inside a tyndall call reaches the caller too: an incomplete framebuffer */
    GLuint empty;
    glCreateFramebuffers(1, &empty);
    tyn_error err;
    assert_false(tyn_renderer_present(r, empty, 0, 0, img.width, img.height, 1.0f, false, &err));
    assert_true(log.errors > 0);
    tyn_renderer_destroy(r);
    glGetPointerv(GL_DEBUG_CALLBACK_FUNCTION, &fn);
    assert_true(is_caller_callback(fn));
    int before = log.errors;
    glBindFramebuffer(GL_FRAMEBUFFER, 987654); /* never generated: GL_INVALID_OPERATION */
    assert_int_equal(log.errors, before + 1);
    drain_gl_errors();
    glDeleteFramebuffers(1, &empty);
    glDebugMessageCallback(NULL, NULL);
    glDisable(GL_DEBUG_OUTPUT);
    tyn_image_release(&img);
    tyn_scene_release(&s);
}

/* A renderer counts the errors of its own calls whatever other renderers did (the
 * viewer makes the new one before destroying the old), the count starts again at each
 * call, and a caller's error between calls is not tyndall's */
static void gl_errors_are_counted_per_renderer_and_per_call(void **state)
{
    tyn_scene s;
    tyn_test_load_scene("gl-api", &s);
    tyn_renderer *r = make(&s), *other = make(&s);
    tyn_renderer_destroy(other);
    tyn_error err;
    tyn_image img;
    draw(r, &img);
    GLuint empty;
    glCreateFramebuffers(1, &empty);
    err.msg[0] = 0;
    assert_false(tyn_renderer_present(r, empty, 0, 0, img.width, img.height, 1.0f, false, &err));
    print_message("present into an incomplete framebuffer: %s\n", err.msg);
    assert_non_null(strstr(err.msg, "GL error"));
    assert_true(tyn_renderer_gl_errors(r) > 0);
    glBindFramebuffer(GL_FRAMEBUFFER, 987654); /* the caller's own error */
    tyn_image again;
    draw(r, &again); /* succeeds, no error counted */
    assert_memory_equal(img.data, again.data, sizeof(float) * 3 * (size_t)img.width * img.height);
    drain_gl_errors();
    glDeleteFramebuffers(1, &empty);
    tyn_image_release(&img);
    tyn_image_release(&again);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* ---------------------------------------------------------------------------------- */
/* A caller's GL state: set, read back, compared                                        */

enum { N_CAPS = 21, N_PIXEL = 8 };
static const GLenum caps[N_CAPS] = {
    GL_DEPTH_TEST, GL_BLEND, GL_CULL_FACE, GL_SCISSOR_TEST, GL_STENCIL_TEST, GL_DEPTH_CLAMP, GL_POLYGON_OFFSET_FILL,
    GL_POLYGON_OFFSET_LINE, GL_POLYGON_OFFSET_POINT, GL_CLIP_DISTANCE0, GL_CLIP_DISTANCE5, GL_RASTERIZER_DISCARD,
    GL_SAMPLE_ALPHA_TO_COVERAGE, GL_SAMPLE_COVERAGE, GL_SAMPLE_MASK, GL_FRAMEBUFFER_SRGB, GL_COLOR_LOGIC_OP,
    GL_PRIMITIVE_RESTART, GL_PRIMITIVE_RESTART_FIXED_INDEX, GL_DEBUG_OUTPUT, GL_DEBUG_OUTPUT_SYNCHRONOUS};
static const GLenum pixel_names[N_PIXEL] = {GL_PACK_ROW_LENGTH,   GL_PACK_ALIGNMENT,   GL_PACK_SKIP_ROWS,
                                            GL_PACK_SKIP_PIXELS,  GL_UNPACK_ROW_LENGTH, GL_UNPACK_ALIGNMENT,
                                            GL_UNPACK_SKIP_ROWS,  GL_UNPACK_SKIP_PIXELS};

typedef struct caller_state {
    GLboolean cap[N_CAPS], depth_mask, color_mask[8][4];
    GLint depth_func, clip_origin, clip_depth, blend[4], blend_eq[2], cull_mode, front_face, polygon_mode, provoking;
    GLint scissor[4], viewport[4], stencil_mask[2], pixel[N_PIXEL];
    GLint stencil_func[2][3], stencil_op[2][3]; /* front, back: func ref mask; fail zfail zpass */
    GLint draw_fbo, read_fbo, program, vao, pack_buffer, unpack_buffer, indirect_buffer, ubo; /* names, 0 for none */
    GLfloat depth_range[2];
} caller_state;

/* the caller's own objects to leave bound */
static GLuint own_fbo, own_tex, own_program, own_vao, own_buffer;
static GLuint stencil_fbo, stencil_rb; /* read_state's: where the stencil references read unclamped */
static void make_own_objects(void)
{
    glCreateRenderbuffers(1, &stencil_rb);
    glNamedRenderbufferStorage(stencil_rb, GL_DEPTH24_STENCIL8, 8, 8);
    glCreateFramebuffers(1, &stencil_fbo);
    glNamedFramebufferRenderbuffer(stencil_fbo, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, stencil_rb);
    own_fbo = caller_target(8, 8, 0.0f, &own_tex);
    own_program = glCreateProgram();
    GLuint vs = glCreateShader(GL_VERTEX_SHADER);
    const char *src = "#version 450 core\nvoid main() { gl_Position = vec4(0.0); }\n";
    glShaderSource(vs, 1, &src, NULL);
    glCompileShader(vs);
    glAttachShader(own_program, vs);
    glLinkProgram(own_program);
    glDeleteShader(vs);
    glCreateVertexArrays(1, &own_vao);
    glCreateBuffers(1, &own_buffer);
    glNamedBufferData(own_buffer, 1024, NULL, GL_STATIC_DRAW);
}

static void delete_own_objects(void)
{
    glDeleteFramebuffers(1, &stencil_fbo);
    glDeleteRenderbuffers(1, &stencil_rb);
    glDeleteFramebuffers(1, &own_fbo);
    glDeleteTextures(1, &own_tex);
    glDeleteProgram(own_program);
    glDeleteVertexArrays(1, &own_vao);
    glDeleteBuffers(1, &own_buffer);
}

/* GL's defaults */
static caller_state neutral_state(void)
{
    caller_state c;
    memset(&c, 0, sizeof c);
    c.depth_mask = GL_TRUE;
    for (int i = 0; i < 8; i++)
        for (int k = 0; k < 4; k++) c.color_mask[i][k] = GL_TRUE;
    c.depth_func = GL_LESS;
    c.clip_origin = GL_LOWER_LEFT;
    c.clip_depth = GL_NEGATIVE_ONE_TO_ONE;
    c.blend[0] = c.blend[2] = GL_ONE;
    c.blend[1] = c.blend[3] = GL_ZERO;
    c.blend_eq[0] = c.blend_eq[1] = GL_FUNC_ADD;
    c.cull_mode = GL_BACK;
    c.front_face = GL_CCW;
    c.polygon_mode = GL_FILL;
    c.provoking = GL_LAST_VERTEX_CONVENTION;
    c.scissor[2] = c.scissor[3] = c.viewport[2] = c.viewport[3] = 64;
    c.stencil_mask[0] = c.stencil_mask[1] = 0xff;
    for (int i = 0; i < 2; i++) {
        c.stencil_func[i][0] = GL_ALWAYS;
        c.stencil_func[i][2] = 0xff;
        for (int k = 0; k < 3; k++) c.stencil_op[i][k] = GL_KEEP;
    }
    c.pixel[1] = c.pixel[5] = 4; /* the alignments */
    c.depth_range[1] = 1.0f;
    return c;
}

/* depth writes off, GL_GREATER, a zero-to-one clip range, masked colour, wireframe, CW,
 * a scissor box, rasterizer discard, pixel buffers and a program bound... */
static caller_state hostile_state(void)
{
    caller_state c = neutral_state();
    for (int i = 0; i < N_CAPS; i++) c.cap[i] = caps[i] != GL_DEBUG_OUTPUT && caps[i] != GL_DEBUG_OUTPUT_SYNCHRONOUS;
    c.depth_mask = GL_FALSE;
    c.depth_func = GL_GREATER;
    c.depth_range[0] = 0.2f;
    c.depth_range[1] = 0.7f;
    c.clip_origin = GL_UPPER_LEFT;
    c.clip_depth = GL_ZERO_TO_ONE;
    const GLboolean m0[4] = {GL_FALSE, GL_TRUE, GL_FALSE, GL_FALSE}, m3[4] = {GL_TRUE, GL_FALSE, GL_TRUE, GL_FALSE};
    memcpy(c.color_mask[0], m0, 4);
    memcpy(c.color_mask[3], m3, 4);
    const GLint blend[4] = {GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_DST_ALPHA, GL_ZERO};
    memcpy(c.blend, blend, sizeof blend);
    c.blend_eq[0] = GL_MAX;
    c.blend_eq[1] = GL_FUNC_REVERSE_SUBTRACT;
    c.cull_mode = GL_FRONT;
    c.front_face = GL_CW;
    c.polygon_mode = GL_LINE;
    c.provoking = GL_FIRST_VERTEX_CONVENTION;
    const GLint sc[4] = {1, 2, 3, 4}, vp[4] = {3, 4, 5, 6}, px[N_PIXEL] = {7, 8, 1, 2, 5, 1, 2, 3};
    memcpy(c.scissor, sc, sizeof sc);
    memcpy(c.viewport, vp, sizeof vp);
    memcpy(c.pixel, px, sizeof px);
    c.stencil_mask[0] = 0x0f;
    c.stencil_mask[1] = 0x30;
    const GLint sf[2][3] = {{GL_NOTEQUAL, 3, 0x7f}, {GL_GREATER, 200, 0x0f}};
    const GLint so[2][3] = {{GL_INVERT, GL_INCR, GL_ZERO}, {GL_REPLACE, GL_DECR_WRAP, GL_INCR_WRAP}};
    memcpy(c.stencil_func, sf, sizeof sf);
    memcpy(c.stencil_op, so, sizeof so);
    c.draw_fbo = c.read_fbo = (GLint)own_fbo;
    c.program = (GLint)own_program;
    c.vao = (GLint)own_vao;
    c.pack_buffer = c.unpack_buffer = c.indirect_buffer = c.ubo = (GLint)own_buffer;
    return c;
}

static GLint pick(tyn_rng *g, const GLint *v, int n) { return v[(int)(tyn_rng_uniform(g) * n) % n]; }

static caller_state random_state(tyn_rng *g)
{
    caller_state c = neutral_state();
    for (int i = 0; i < N_CAPS; i++) c.cap[i] = tyn_rng_uniform(g) < 0.5;
    c.depth_mask = tyn_rng_uniform(g) < 0.5;
    for (int i = 0; i < 8; i++)
        for (int k = 0; k < 4; k++) c.color_mask[i][k] = tyn_rng_uniform(g) < 0.5;
    static const GLint funcs[] = {GL_NEVER, GL_LESS, GL_EQUAL, GL_LEQUAL, GL_GREATER, GL_NOTEQUAL, GL_GEQUAL, GL_ALWAYS};
    static const GLint blends[] = {GL_ZERO, GL_ONE, GL_SRC_COLOR, GL_DST_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_CONSTANT_COLOR};
    static const GLint eqs[] = {GL_FUNC_ADD, GL_FUNC_SUBTRACT, GL_FUNC_REVERSE_SUBTRACT, GL_MIN, GL_MAX};
    static const GLint culls[] = {GL_FRONT, GL_BACK, GL_FRONT_AND_BACK}, faces[] = {GL_CW, GL_CCW};
    static const GLint modes[] = {GL_FILL, GL_LINE, GL_POINT}, aligns[] = {1, 2, 4, 8};
    static const GLint origins[] = {GL_LOWER_LEFT, GL_UPPER_LEFT}, depths[] = {GL_NEGATIVE_ONE_TO_ONE, GL_ZERO_TO_ONE};
    static const GLint provoking[] = {GL_FIRST_VERTEX_CONVENTION, GL_LAST_VERTEX_CONVENTION};
    c.depth_func = pick(g, funcs, 8);
    c.depth_range[0] = (float)tyn_rng_range(g, 0, 0.5);
    c.depth_range[1] = (float)tyn_rng_range(g, 0.5, 1);
    c.clip_origin = pick(g, origins, 2);
    c.clip_depth = pick(g, depths, 2);
    for (int i = 0; i < 4; i++) c.blend[i] = pick(g, blends, 6);
    for (int i = 0; i < 2; i++) c.blend_eq[i] = pick(g, eqs, 5);
    c.cull_mode = pick(g, culls, 3);
    c.front_face = pick(g, faces, 2);
    c.polygon_mode = pick(g, modes, 3);
    c.provoking = pick(g, provoking, 2);
    for (int i = 0; i < 4; i++) {
        c.scissor[i] = (GLint)tyn_rng_range(g, 0, 40);
        c.viewport[i] = (GLint)tyn_rng_range(g, 0, 40);
    }
    for (int i = 0; i < 2; i++) c.stencil_mask[i] = (GLint)tyn_rng_range(g, 0, 255);
    static const GLint sops[] = {GL_KEEP, GL_ZERO, GL_REPLACE, GL_INCR, GL_INCR_WRAP, GL_DECR, GL_DECR_WRAP, GL_INVERT};
    for (int i = 0; i < 2; i++) {
        c.stencil_func[i][0] = pick(g, funcs, 8);
        c.stencil_func[i][1] = (GLint)tyn_rng_range(g, 0, 255);
        c.stencil_func[i][2] = (GLint)tyn_rng_range(g, 0, 255);
        for (int k = 0; k < 3; k++) c.stencil_op[i][k] = pick(g, sops, 8);
    }
    for (int i = 0; i < N_PIXEL; i++)
        c.pixel[i] = pixel_names[i] == GL_PACK_ALIGNMENT || pixel_names[i] == GL_UNPACK_ALIGNMENT ? pick(g, aligns, 4)
                                                                                                 : (GLint)tyn_rng_range(g, 0, 9);
    GLint own = (GLint)own_buffer;
    c.draw_fbo = tyn_rng_uniform(g) < 0.5 ? (GLint)own_fbo : 0;
    c.read_fbo = tyn_rng_uniform(g) < 0.5 ? (GLint)own_fbo : 0;
    c.program = tyn_rng_uniform(g) < 0.5 ? (GLint)own_program : 0;
    c.vao = tyn_rng_uniform(g) < 0.5 ? (GLint)own_vao : 0;
    c.pack_buffer = tyn_rng_uniform(g) < 0.5 ? own : 0;
    c.unpack_buffer = tyn_rng_uniform(g) < 0.5 ? own : 0;
    c.indirect_buffer = tyn_rng_uniform(g) < 0.5 ? own : 0;
    c.ubo = tyn_rng_uniform(g) < 0.5 ? own : 0;
    return c;
}

static void apply_state(const caller_state *c)
{
    for (int i = 0; i < N_CAPS; i++) {
        if (c->cap[i]) glEnable(caps[i]);
        else glDisable(caps[i]);
    }
    glDepthMask(c->depth_mask);
    for (int i = 0; i < 8; i++)
        glColorMaski((GLuint)i, c->color_mask[i][0], c->color_mask[i][1], c->color_mask[i][2], c->color_mask[i][3]);
    glDepthFunc((GLenum)c->depth_func);
    glDepthRange(c->depth_range[0], c->depth_range[1]);
    glClipControl((GLenum)c->clip_origin, (GLenum)c->clip_depth);
    glBlendFuncSeparate((GLenum)c->blend[0], (GLenum)c->blend[1], (GLenum)c->blend[2], (GLenum)c->blend[3]);
    glBlendEquationSeparate((GLenum)c->blend_eq[0], (GLenum)c->blend_eq[1]);
    glCullFace((GLenum)c->cull_mode);
    glFrontFace((GLenum)c->front_face);
    glPolygonMode(GL_FRONT_AND_BACK, (GLenum)c->polygon_mode);
    glProvokingVertex((GLenum)c->provoking);
    glScissor(c->scissor[0], c->scissor[1], c->scissor[2], c->scissor[3]);
    glViewport(c->viewport[0], c->viewport[1], c->viewport[2], c->viewport[3]);
    glStencilMaskSeparate(GL_FRONT, (GLuint)c->stencil_mask[0]);
    glStencilMaskSeparate(GL_BACK, (GLuint)c->stencil_mask[1]);
    for (int i = 0; i < 2; i++) {
        GLenum face = i ? GL_BACK : GL_FRONT;
        glStencilFuncSeparate(face, (GLenum)c->stencil_func[i][0], c->stencil_func[i][1], (GLuint)c->stencil_func[i][2]);
        glStencilOpSeparate(face, (GLenum)c->stencil_op[i][0], (GLenum)c->stencil_op[i][1], (GLenum)c->stencil_op[i][2]);
    }
    for (int i = 0; i < N_PIXEL; i++) glPixelStorei(pixel_names[i], c->pixel[i]);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, (GLuint)c->draw_fbo);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, (GLuint)c->read_fbo);
    glUseProgram((GLuint)c->program);
    glBindVertexArray((GLuint)c->vao);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, (GLuint)c->pack_buffer);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, (GLuint)c->unpack_buffer);
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, (GLuint)c->indirect_buffer);
    if (c->ubo) glBindBufferRange(GL_UNIFORM_BUFFER, TYN__FRAME_BINDING, (GLuint)c->ubo, 256, 512);
    else glBindBufferBase(GL_UNIFORM_BUFFER, TYN__FRAME_BINDING, 0);
}

static caller_state read_state(void)
{
    caller_state c;
    memset(&c, 0, sizeof c);
    for (int i = 0; i < N_CAPS; i++) c.cap[i] = glIsEnabled(caps[i]);
    glGetBooleanv(GL_DEPTH_WRITEMASK, &c.depth_mask);
    for (int i = 0; i < 8; i++) glGetBooleani_v(GL_COLOR_WRITEMASK, (GLuint)i, c.color_mask[i]);
    glGetIntegerv(GL_DEPTH_FUNC, &c.depth_func);
    glGetFloatv(GL_DEPTH_RANGE, c.depth_range);
    glGetIntegerv(GL_CLIP_ORIGIN, &c.clip_origin);
    glGetIntegerv(GL_CLIP_DEPTH_MODE, &c.clip_depth);
    static const GLenum blend[4] = {GL_BLEND_SRC_RGB, GL_BLEND_DST_RGB, GL_BLEND_SRC_ALPHA, GL_BLEND_DST_ALPHA};
    for (int i = 0; i < 4; i++) glGetIntegerv(blend[i], &c.blend[i]);
    glGetIntegerv(GL_BLEND_EQUATION_RGB, &c.blend_eq[0]);
    glGetIntegerv(GL_BLEND_EQUATION_ALPHA, &c.blend_eq[1]);
    glGetIntegerv(GL_CULL_FACE_MODE, &c.cull_mode);
    glGetIntegerv(GL_FRONT_FACE, &c.front_face);
    GLint pm[2];
    glGetIntegerv(GL_POLYGON_MODE, pm);
    c.polygon_mode = pm[0];
    glGetIntegerv(GL_PROVOKING_VERTEX, &c.provoking);
    glGetIntegerv(GL_SCISSOR_BOX, c.scissor);
    glGetIntegerv(GL_VIEWPORT, c.viewport);
    glGetIntegerv(GL_STENCIL_WRITEMASK, &c.stencil_mask[0]);
    glGetIntegerv(GL_STENCIL_BACK_WRITEMASK, &c.stencil_mask[1]);
    for (int i = 0; i < 2; i++) c.stencil_mask[i] &= 0xff; /* an 8-bit stencil buffer */
    static const GLenum sq[2][6] = {
        {GL_STENCIL_FUNC, GL_STENCIL_REF, GL_STENCIL_VALUE_MASK, GL_STENCIL_FAIL, GL_STENCIL_PASS_DEPTH_FAIL,
         GL_STENCIL_PASS_DEPTH_PASS},
        {GL_STENCIL_BACK_FUNC, GL_STENCIL_BACK_REF, GL_STENCIL_BACK_VALUE_MASK, GL_STENCIL_BACK_FAIL,
         GL_STENCIL_BACK_PASS_DEPTH_FAIL, GL_STENCIL_BACK_PASS_DEPTH_PASS}};
    /* the references read clamped to the draw framebuffer's stencil bits: read them with
     * an 8-bit stencil bound */
    GLint bound;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &bound);
    if (stencil_fbo) glBindFramebuffer(GL_DRAW_FRAMEBUFFER, stencil_fbo);
    for (int i = 0; i < 2; i++)
        for (int k = 0; k < 3; k++) {
            glGetIntegerv(sq[i][k], &c.stencil_func[i][k]);
            glGetIntegerv(sq[i][3 + k], &c.stencil_op[i][k]);
        }
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, (GLuint)bound);
    for (int i = 0; i < 2; i++) c.stencil_func[i][2] &= 0xff;
    for (int i = 0; i < N_PIXEL; i++) glGetIntegerv(pixel_names[i], &c.pixel[i]);
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &c.draw_fbo);
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &c.read_fbo);
    glGetIntegerv(GL_CURRENT_PROGRAM, &c.program);
    glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &c.vao);
    glGetIntegerv(GL_PIXEL_PACK_BUFFER_BINDING, &c.pack_buffer);
    glGetIntegerv(GL_PIXEL_UNPACK_BUFFER_BINDING, &c.unpack_buffer);
    glGetIntegerv(GL_DRAW_INDIRECT_BUFFER_BINDING, &c.indirect_buffer);
    glGetIntegeri_v(GL_UNIFORM_BUFFER_BINDING, TYN__FRAME_BINDING, &c.ubo);
    return c;
}

/* every piece of want is what GL reports, else the test fails naming it */
static void expect_state(const caller_state *want, const char *after)
{
    caller_state got = read_state();
    caller_state w = *want;
    for (int i = 0; i < 2; i++) w.stencil_mask[i] &= 0xff;
    for (int i = 0; i < 2; i++) w.stencil_func[i][2] &= 0xff;
    for (int i = 0; i < N_CAPS; i++)
        if (got.cap[i] != w.cap[i]) fail_msg("after %s: enable 0x%x is %d, the caller left %d", after, caps[i], got.cap[i], w.cap[i]);
#define SAME(field) \
    if (memcmp(&got.field, &w.field, sizeof got.field)) fail_msg("after %s: %s is not what the caller left", after, #field)
    SAME(depth_mask); SAME(color_mask); SAME(depth_func); SAME(clip_origin); SAME(clip_depth); SAME(blend);
    SAME(blend_eq); SAME(cull_mode); SAME(front_face); SAME(polygon_mode); SAME(provoking); SAME(scissor);
    SAME(viewport); SAME(stencil_mask); SAME(stencil_func); SAME(stencil_op); SAME(pixel); SAME(draw_fbo); SAME(read_fbo); SAME(program); SAME(vao);
    SAME(pack_buffer); SAME(unpack_buffer); SAME(indirect_buffer); SAME(ubo);
#undef SAME
    for (int i = 0; i < 2; i++)
        if (fabsf(got.depth_range[i] - w.depth_range[i]) > 1e-6f) fail_msg("after %s: the depth range changed", after);
}

/* the float target of a caller's framebuffer against an image (rows top to bottom) */
static double target_vs(GLuint tex, const tyn_image *img)
{
    int W = img->width, H = img->height;
    float *p = read_target(tex, W, H);
    double worst = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            for (int c = 0; c < 3; c++)
                worst = fmax(worst, fabs(p[4 * ((size_t)(H - 1 - y) * W + x) + c] - img->data[3 * ((size_t)y * W + x) + c]));
    free(p);
    return worst;
}

/* Under the given caller state: create, set_phase, draw, read, present and composite
 * give the clean image bit for bit and leave every piece of that state as it was. */
static void under_caller_state(const caller_state *cs, const tyn_scene *s, tyn_render_mode mode, const tyn_image *want)
{
    tyn_error err;
    int W = want->width, H = want->height;
    GLuint tex, fbo = caller_target(W, H, 0.25f, &tex);
    caller_state neutral = neutral_state();
    apply_state(cs);
    tyn_renderer *r = make_mode(s, mode);
    expect_state(cs, "create");
    tyn_phase_desc ph = {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.3};
    assert_true(tyn_renderer_set_phase(r, &ph, &err));
    expect_state(cs, "set_phase");
    assert_true(tyn_renderer_draw(r, &err));
    expect_state(cs, "draw");
    tyn_image got;
    assert_true(tyn_renderer_read(r, &got, &err));
    expect_state(cs, "read");
    assert_true(tyn_renderer_present(r, fbo, 0, 0, W, H, 1.0f, false, &err));
    expect_state(cs, "present");
    apply_state(&neutral);
    double e = diff(&got, want), ep = target_vs(tex, want);
    assert_true(e < 1e-6);
    assert_true(ep < 1e-6); /* present went through tyndall's state, not the caller's masks and blend */
    apply_state(cs);
    assert_true(tyn_renderer_composite(r, fbo, 0, 0, W, H, &err));
    expect_state(cs, "composite");
    apply_state(&neutral);
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    glDeleteFramebuffers(1, &fbo);
    glDeleteTextures(1, &tex);
    tyn_image_release(&got);
    tyn_renderer_destroy(r);
}

/* Depth writes off and GL_GREATER (and the rest of hostile_state), then 12 randomised
 * caller states: the same image as from a clean context and the state back, every call;
 * full (per-pixel lists), classic (the stencil count) and full with its medium downsampled
 * and refined (both, the upsampling's composite and its stencil marks) */
static void a_callers_state_changes_nothing_and_comes_back(void **state)
{
    tyn_scene s;
    tyn_test_load_scene("gl-api", &s);
    static const tyn_render_mode modes[3] = {TYN_MODE_FULL, TYN_MODE_CLASSIC, TYN_MODE_FULL_DOWNSAMPLED};
    tyn_image want[3];
    for (int m = 0; m < 3; m++) {
        tyn_renderer *clean = make_mode(&s, modes[m]);
        draw(clean, &want[m]);
        tyn_renderer_destroy(clean);
    }
    make_own_objects();
    caller_state hostile = hostile_state();
    for (int m = 0; m < 3; m++) under_caller_state(&hostile, &s, modes[m], &want[m]);
    print_message("a hostile caller's state: the same image, the state back after every call\n");
    tyn_rng g = {12345};
    for (int round = 0; round < 12; round++) {
        caller_state cs = random_state(&g);
        under_caller_state(&cs, &s, modes[round % 3], &want[round % 3]);
    }
    print_message("12 randomised caller states: the same image, the state back after every call\n");
    delete_own_objects();
    for (int m = 0; m < 3; m++) tyn_image_release(&want[m]);
    tyn_scene_release(&s);
}

static int live_programs(void)
{
    int n = 0;
    for (GLuint i = 1; i < 4096; i++) n += glIsProgram(i) == GL_TRUE;
    return n;
}

/* A baseline program that does not link: the error names it, the programs linked before
 * it are deleted, and later frames give the same error without linking anything again */
static void a_baseline_link_failure_leaks_nothing_and_is_not_retried(void **state)
{
    tyn_scene s;
    tyn_test_load_scene("gl-api", &s);
    int before = live_programs();
    tyn_error err;
    tyn_renderer *r = tyn_renderer_create(&s, &(tyn_renderer_desc){.mode = TYN_MODE_RAYMARCH}, &err);
    assert_non_null(r);
    int with_renderer = live_programs();
    tyn__gl_fail_shader = "froxel_apply.frag";
    long linked = tyn__gl_programs_linked;
    for (int k = 0; k < 3; k++) {
        err.msg[0] = 0;
        assert_false(tyn_renderer_draw(r, &err));
        assert_non_null(strstr(err.msg, "froxel_apply.frag"));
        assert_int_equal(live_programs(), with_renderer);
    }
    print_message("a failed baseline link: '%.80s...', %ld programs linked over 3 frames\n", err.msg,
                  tyn__gl_programs_linked - linked);
    assert_int_equal(tyn__gl_programs_linked - linked, 4); /* the four before it, once (the cube maps' own
                                                            * program is linked when they are drawn, after) */
    tyn__gl_fail_shader = NULL;
    tyn_renderer_destroy(r);
    assert_int_equal(live_programs(), before);
    drain_gl_errors();
    tyn_scene_release(&s);
}

/* The uniform table: a program must have exactly the plain uniforms its desc lists, so a
 * uniform the shader lacks (misspelt or unused) and one the desc forgot are both link
 * errors naming the uniform, not a silent location -1 */
static void a_programs_uniforms_are_checked_at_link(void **state)
{
    int before = live_programs();
    tyn__gl_program p;
    tyn_error err;
    const tyn__uniform ok[] = {TYN__U_MODE, TYN__U_EXPOSURE, TYN__U_ORIGIN, TYN__U_SCALE};
    assert_true(tyn__gl_program_link(&(tyn__gl_program_desc){"fullscreen.vert", "present.frag", NULL, NULL, ok, 4}, &p, &err));
    assert_true(tyn__gl_loc(&p, TYN__U_EXPOSURE) >= 0);
    assert_int_equal(p.loc[TYN__U_LIGHT_POS], -1);
    tyn__gl_program_release(&p);
    const tyn__uniform extra[] = {TYN__U_MODE, TYN__U_EXPOSURE, TYN__U_ORIGIN, TYN__U_SCALE, TYN__U_LIGHT_POS};
    err.msg[0] = 0;
    assert_false(tyn__gl_program_link(&(tyn__gl_program_desc){"fullscreen.vert", "present.frag", NULL, NULL, extra, 5}, &p, &err));
    print_message("a uniform the program lacks: %s\n", err.msg);
    assert_non_null(strstr(err.msg, "uLightPos"));
    const tyn__uniform missing[] = {TYN__U_MODE, TYN__U_ORIGIN, TYN__U_SCALE};
    err.msg[0] = 0;
    assert_false(tyn__gl_program_link(&(tyn__gl_program_desc){"fullscreen.vert", "present.frag", NULL, NULL, missing, 3}, &p, &err));
    print_message("a uniform the desc forgot: %s\n", err.msg);
    assert_non_null(strstr(err.msg, "uExposure"));
    assert_int_equal(live_programs(), before); /* the refused programs were deleted */
    drain_gl_errors();
}

/* At the public boundary a NULL is an error with a message, not a crash, and every
 * setter runs the checks the loader runs (tyn_light_validate, tyn_camera_validate,
 * tyn_medium_validate): a NaN cone, inner >= outer, outer 150, light type 7, a camera
 * looking at its own position, up along the view, NaN, near > far, an extinction beyond
 * float range were all taken (dark lights, garbage images up to 1e29). A refused call
 * changes nothing: the image after them is the one before. */
#define REFUSED(call)                                                                                            \
    do {                                                                                                         \
        err.msg[0] = '\0';                                                                                       \
        if (call) fail_msg("accepted: %s", #call);                                                               \
        if (!err.msg[0]) fail_msg("no message: %s", #call);                                                      \
        print_message("  %-62s %s\n", #call, err.msg);                                                           \
    } while (0)

static void the_api_refuses_null_and_what_the_loader_refuses(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_error err;
    tyn_test_load_scene("gl-api", &s);
    REFUSED(tyn_renderer_create(NULL, &(tyn_renderer_desc){.width = 8, .height = 6}, &err));
    REFUSED(tyn_renderer_create(&s, NULL, &err));
    REFUSED(tyn_renderer_draw(NULL, &err));
    REFUSED(tyn_renderer_render(NULL, 0.0f, &err));
    tyn_image img;
    REFUSED(tyn_renderer_read(NULL, &img, &err));
    REFUSED(tyn_renderer_set_light(NULL, 0, &s.lights[0], &err));
    REFUSED(tyn_renderer_add_light(NULL, &s.lights[0], &err) >= 0);
    REFUSED(tyn_renderer_set_camera(NULL, &s.camera, &err));
    REFUSED(tyn_renderer_set_medium(NULL, &s.medium, &err));
    REFUSED(tyn_scene_load(NULL, &s, &err));
    REFUSED(tyn_scene_open(NULL, &s, &err));
    REFUSED(tyn_scene_parse_json(NULL, 0, "x.json", &s, &err));
    REFUSED(tyn_medium_validate(NULL, &err));
    tyn_renderer_set_time(NULL, 0.0f);
    tyn_renderer_set_mode(NULL, TYN_MODE_FULL, false);
    tyn_renderer_destroy(NULL);

    tyn_renderer *r = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = 40, .height = 30}, &err);
    if (!r) fail_msg("%s", err.msg);
    REFUSED(tyn_renderer_read(r, NULL, &err));
    REFUSED(tyn_renderer_set_light(r, 0, NULL, &err));
    REFUSED(tyn_renderer_set_camera(r, NULL, &err));
    tyn_image before, after;
    draw(r, &before);
    tyn_light spot = {.type = TYN_LIGHT_SPOT, .position = {0, 2, 0}, .direction = {0, -1, 0}, .intensity = {1, 1, 1},
                      .inner_cone_deg = 10, .outer_cone_deg = 30}, l;
    l = spot; l.outer_cone_deg = NAN;
    REFUSED(tyn_renderer_set_light(r, 0, &l, &err));
    l = spot; l.inner_cone_deg = 30;
    REFUSED(tyn_renderer_set_light(r, 0, &l, &err));
    l = spot; l.outer_cone_deg = 150;
    REFUSED(tyn_renderer_set_light(r, 0, &l, &err));
    l = spot; l.type = (tyn_light_type)7;
    REFUSED(tyn_renderer_set_light(r, 0, &l, &err));
    l = spot; l.intensity[1] = 1e38f;
    REFUSED(tyn_renderer_add_light(r, &l, &err) >= 0);
    l = spot; l.position[2] = 2e18f;
    REFUSED(tyn_renderer_add_light(r, &l, &err) >= 0);
    tyn_camera c0 = *tyn_renderer_camera(r), c;
    c = c0; memcpy(c.target, c.position, sizeof c.target);
    REFUSED(tyn_renderer_set_camera(r, &c, &err));
    c = c0; for (int i = 0; i < 3; i++) c.up[i] = c.target[i] - c.position[i];
    REFUSED(tyn_renderer_set_camera(r, &c, &err));
    c = c0; c.position[1] = NAN;
    REFUSED(tyn_renderer_set_camera(r, &c, &err));
    c = c0; c.near_plane = 2 * c.far_plane;
    REFUSED(tyn_renderer_set_camera(r, &c, &err));
    c = c0; c.fov_y = 0;
    REFUSED(tyn_renderer_set_camera(r, &c, &err));
    tyn_medium m = *tyn_renderer_medium(r);
    m.extinction[0] = 1e300;
    REFUSED(tyn_renderer_set_medium(r, &m, &err));
    m = *tyn_renderer_medium(r); m.ambient[2] = 1e300;
    REFUSED(tyn_renderer_set_medium(r, &m, &err));
    m = *tyn_renderer_medium(r); m.bounded = true;
    m.bounds_min[0] = -1e300; m.bounds_max[0] = 1; m.bounds_min[1] = m.bounds_min[2] = -1; m.bounds_max[1] = m.bounds_max[2] = 1;
    REFUSED(tyn_renderer_set_medium(r, &m, &err));
    /* a downsampled medium: 0 to 4, with tyndall's medium and shadow volumes */
    REFUSED(tyn_renderer_set_medium_downsample(r, 5, 0, &err));
    assert_non_null(strstr(err.msg, "medium_downsample"));
    REFUSED(tyn_renderer_set_medium_downsample(r, -1, 0, &err));
    REFUSED(tyn_renderer_create(&s, &(tyn_renderer_desc){.width = 40, .height = 30, .mode = TYN_MODE_CLASSIC,
                                                        .medium_downsample = 2}, &err));
    REFUSED(tyn_renderer_create(&s, &(tyn_renderer_desc){.width = 40, .height = 30, .shadows = TYN_SHADOWS_MAP,
                                                        .medium_downsample = 2}, &err));
    /* allowed, then a mode that has no medium of tyndall's: the draw says why it fails */
    REFUSED(tyn_renderer_set_medium_downsample(r, 2, NAN, &err));
    REFUSED(tyn_renderer_set_medium_downsample(r, 2, -0.1f, &err));
    assert_true(tyn_renderer_set_medium_downsample(r, 2, 0.1f, &err));
    tyn_renderer_set_mode(r, TYN_MODE_RAYMARCH, true);
    REFUSED(tyn_renderer_draw(r, &err));
    assert_non_null(strstr(err.msg, "medium_downsample"));
    tyn_renderer_set_mode(r, TYN_MODE_FULL, false);
    assert_true(tyn_renderer_set_medium_downsample(r, 0, 0, &err));
    draw(r, &after);
    assert_memory_equal(before.data, after.data, sizeof(float) * 3 * (size_t)before.width * before.height);
    assert_int_equal(tyn_renderer_num_lights(r), s.num_lights);
    tyn_image_release(&before);
    tyn_image_release(&after);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* Without a current context the message said "(null)"; targets the driver refuses
 * (GL_OUT_OF_MEMORY, llvmpipe's "texture too large" for 4 GiB) were "not supported". */
static void no_context_and_no_memory_are_named(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_error err;
    tyn_test_load_scene("gl-api", &s);
    EGLDisplay dpy = eglGetCurrentDisplay();
    EGLContext ctx = eglGetCurrentContext();
    assert_true(ctx != EGL_NO_CONTEXT);
    assert_true(eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT));
    tyn_renderer *r = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = 8, .height = 6}, &err);
    assert_true(eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx));
    if (r) fail_msg("a renderer was created with no current context");
    print_message("  no context: %s\n", err.msg);
    assert_non_null(strstr(err.msg, "no OpenGL context is current"));

    GLint max = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max);
    r = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = max, .height = max}, &err);
    if (r) {
        print_message("  %dx%d targets fit on %s: nothing to check\n", max, max, tyn_gl_renderer_string());
        tyn_renderer_destroy(r);
    } else {
        print_message("  %dx%d: %s\n", max, max, err.msg);
        assert_non_null(strstr(err.msg, "out of memory"));
    }
    tyn_scene_release(&s);
}

/* every mode's name parses back to it; other strings and NULL are refused */
static void mode_names_parse_back(void **state)
{
    (void)state;
    for (int m = 0; m < TYN_MODE_COUNT; m++) {
        const char *n = tyn_render_mode_name((tyn_render_mode)m);
        assert_non_null(n);
        tyn_render_mode back = (tyn_render_mode)-1;
        assert_true(tyn_render_mode_parse(n, &back));
        assert_int_equal(back, m);
    }
    assert_null(tyn_render_mode_name((tyn_render_mode)TYN_MODE_COUNT));
    assert_null(tyn_render_mode_name((tyn_render_mode)-1));
    tyn_render_mode keep = TYN_MODE_SCATTER;
    assert_false(tyn_render_mode_parse("fancy", &keep));
    assert_false(tyn_render_mode_parse("Full", &keep));
    assert_false(tyn_render_mode_parse(NULL, &keep));
    assert_int_equal(keep, TYN_MODE_SCATTER);
    assert_string_equal(tyn_render_mode_name(TYN_MODE_FULL), "full");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(mode_names_parse_back),
        cmocka_unit_test(lights_add_up_and_removing_restores),
        cmocka_unit_test(the_api_refuses_null_and_what_the_loader_refuses),
        cmocka_unit_test(no_context_and_no_memory_are_named),
        cmocka_unit_test(setters_match_a_scene_that_says_the_same),
        cmocka_unit_test(a_spots_iss_follows_its_cone),
        cmocka_unit_test(present_puts_the_image_into_the_callers_framebuffer),
        cmocka_unit_test(composite_blends_the_medium_over_the_callers_image),
        cmocka_unit_test(shadow_volumes_are_rebuilt_only_when_something_moves),
        cmocka_unit_test(in_scattering_tables_are_built_only_for_what_changed),
        cmocka_unit_test(the_iss_grids_compute_pass_is_the_c_codes),
        cmocka_unit_test(occluded_iss_probes_are_kept_across_sizes),
        cmocka_unit_test(a_suns_lit_volume_is_what_it_lights_of_the_box),
        cmocka_unit_test(a_suns_lit_volume_follows_a_turn_made_while_unread),
        cmocka_unit_test(the_callers_debug_callback_is_kept),
        cmocka_unit_test(gl_errors_are_counted_per_renderer_and_per_call),
        cmocka_unit_test(a_callers_state_changes_nothing_and_comes_back),
        cmocka_unit_test(a_baseline_link_failure_leaks_nothing_and_is_not_retried),
        cmocka_unit_test(a_programs_uniforms_are_checked_at_link),
    };
    tyn_test_filter_from_env();
    return cmocka_run_group_tests(tests, tyn_test_gl_setup, tyn_test_gl_teardown);
}
