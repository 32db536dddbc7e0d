/* Claim: the renderer's per-frame API does what it says. Lights added, moved and removed,
 * camera, object transforms, medium and phase set through it give the image of a
 * renderer made from a scene that says the same (the phase change rebuilds the tables);
 * lights add up; removing restores; tyn_renderer_present puts the float target into a
 * caller's framebuffer; tyn_renderer_composite blends the medium over the caller's image
 * with the exact transmittance; shadow volumes are rebuilt only for what moved. The
 * caller's debug callback and GL state survive every call, and tyndall's own state is
 * not disturbed by the caller's; GL errors are counted per renderer and per call; a
 * baseline program that fails to link leaks nothing and is not linked again.
 * llvmpipe headless; no GL error. */
#include "testutil.h"

#include <epoxy/gl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl/internal.h"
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
static void the_callers_debug_callback_is_kept(void **state)
{
    caller_log log = {0};
    glEnable(GL_DEBUG_OUTPUT);
    glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
    glDebugMessageCallback(caller_callback, &log);
    tyn_scene s;
    load("gl-api", &s);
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
    load("gl-api", &s);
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

/* the state a hostile caller leaves, and the queries that read it back */
static GLuint hostile_buffer;
static void set_hostile_state(void)
{
    glDepthMask(GL_FALSE);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    glDepthRange(0.2, 0.7);
    glClipControl(GL_UPPER_LEFT, GL_ZERO_TO_ONE);
    glColorMask(GL_FALSE, GL_TRUE, GL_FALSE, GL_FALSE);
    glColorMaski(3, GL_TRUE, GL_FALSE, GL_TRUE, GL_FALSE);
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_DST_ALPHA, GL_ZERO);
    glBlendEquationSeparate(GL_MAX, GL_FUNC_REVERSE_SUBTRACT);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_FRONT);
    glFrontFace(GL_CW);
    glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
    glEnable(GL_SCISSOR_TEST);
    glScissor(1, 2, 3, 4);
    glEnable(GL_STENCIL_TEST);
    glStencilMaskSeparate(GL_FRONT, 0x0f);
    glStencilMaskSeparate(GL_BACK, 0x30);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glEnable(GL_CLIP_DISTANCE0);
    glEnable(GL_RASTERIZER_DISCARD);
    glEnable(GL_SAMPLE_ALPHA_TO_COVERAGE);
    glEnable(GL_FRAMEBUFFER_SRGB);
    glEnable(GL_COLOR_LOGIC_OP);
    glPixelStorei(GL_PACK_ROW_LENGTH, 7);
    glPixelStorei(GL_PACK_ALIGNMENT, 8);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 5);
    glPixelStorei(GL_UNPACK_SKIP_ROWS, 2);
    glCreateBuffers(1, &hostile_buffer);
    glNamedBufferData(hostile_buffer, 64, NULL, GL_STATIC_DRAW);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, hostile_buffer);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, hostile_buffer);
    glViewport(3, 4, 5, 6);
}

static void assert_hostile_state(const char *after)
{
    GLint i[4];
    GLboolean b[4];
    GLfloat f[2];
    print_message("  the caller's state after %s\n", after);
    glGetBooleanv(GL_DEPTH_WRITEMASK, b);
    assert_false(b[0]);
    assert_true(glIsEnabled(GL_DEPTH_TEST));
    glGetIntegerv(GL_DEPTH_FUNC, i);
    assert_int_equal(i[0], GL_GREATER);
    glGetFloatv(GL_DEPTH_RANGE, f);
    assert_true(fabsf(f[0] - 0.2f) < 1e-6f && fabsf(f[1] - 0.7f) < 1e-6f);
    glGetIntegerv(GL_CLIP_ORIGIN, i);
    assert_int_equal(i[0], GL_UPPER_LEFT);
    glGetIntegerv(GL_CLIP_DEPTH_MODE, i);
    assert_int_equal(i[0], GL_ZERO_TO_ONE);
    glGetBooleani_v(GL_COLOR_WRITEMASK, 0, b);
    assert_true(!b[0] && b[1] && !b[2] && !b[3]);
    glGetBooleani_v(GL_COLOR_WRITEMASK, 3, b);
    assert_true(b[0] && !b[1] && b[2] && !b[3]);
    assert_true(glIsEnabled(GL_BLEND));
    glGetIntegerv(GL_BLEND_SRC_RGB, i);
    glGetIntegerv(GL_BLEND_DST_RGB, i + 1);
    glGetIntegerv(GL_BLEND_SRC_ALPHA, i + 2);
    glGetIntegerv(GL_BLEND_DST_ALPHA, i + 3);
    assert_true(i[0] == GL_SRC_ALPHA && i[1] == GL_ONE_MINUS_SRC_ALPHA && i[2] == GL_DST_ALPHA && i[3] == GL_ZERO);
    glGetIntegerv(GL_BLEND_EQUATION_RGB, i);
    glGetIntegerv(GL_BLEND_EQUATION_ALPHA, i + 1);
    assert_true(i[0] == GL_MAX && i[1] == GL_FUNC_REVERSE_SUBTRACT);
    assert_true(glIsEnabled(GL_CULL_FACE));
    glGetIntegerv(GL_CULL_FACE_MODE, i);
    assert_int_equal(i[0], GL_FRONT);
    glGetIntegerv(GL_FRONT_FACE, i);
    assert_int_equal(i[0], GL_CW);
    glGetIntegerv(GL_POLYGON_MODE, i);
    assert_int_equal(i[0], GL_LINE);
    assert_true(glIsEnabled(GL_SCISSOR_TEST));
    glGetIntegerv(GL_SCISSOR_BOX, i);
    assert_true(i[0] == 1 && i[1] == 2 && i[2] == 3 && i[3] == 4);
    glGetIntegerv(GL_VIEWPORT, i);
    assert_true(i[0] == 3 && i[1] == 4 && i[2] == 5 && i[3] == 6);
    assert_true(glIsEnabled(GL_STENCIL_TEST));
    glGetIntegerv(GL_STENCIL_WRITEMASK, i);
    glGetIntegerv(GL_STENCIL_BACK_WRITEMASK, i + 1);
    assert_true(i[0] == 0x0f && i[1] == 0x30);
    GLenum caps[] = {GL_POLYGON_OFFSET_FILL, GL_CLIP_DISTANCE0, GL_RASTERIZER_DISCARD, GL_SAMPLE_ALPHA_TO_COVERAGE,
                     GL_FRAMEBUFFER_SRGB, GL_COLOR_LOGIC_OP};
    for (int k = 0; k < 6; k++) assert_true(glIsEnabled(caps[k]));
    glGetIntegerv(GL_PACK_ROW_LENGTH, i);
    glGetIntegerv(GL_PACK_ALIGNMENT, i + 1);
    glGetIntegerv(GL_UNPACK_ROW_LENGTH, i + 2);
    glGetIntegerv(GL_UNPACK_SKIP_ROWS, i + 3);
    assert_true(i[0] == 7 && i[1] == 8 && i[2] == 5 && i[3] == 2);
    glGetIntegerv(GL_PIXEL_UNPACK_BUFFER_BINDING, i);
    glGetIntegerv(GL_PIXEL_PACK_BUFFER_BINDING, i + 1);
    assert_true(i[0] == (GLint)hostile_buffer && i[1] == (GLint)hostile_buffer);
}

static void clear_hostile_state(void)
{
    glDepthMask(GL_TRUE);
    glDepthFunc(GL_LESS);
    glDepthRange(0, 1);
    glClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glBlendFunc(GL_ONE, GL_ZERO);
    glBlendEquation(GL_FUNC_ADD);
    glCullFace(GL_BACK);
    glFrontFace(GL_CCW);
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    glStencilMask(~0u);
    GLenum caps[] = {GL_DEPTH_TEST, GL_BLEND, GL_CULL_FACE, GL_SCISSOR_TEST, GL_STENCIL_TEST, GL_POLYGON_OFFSET_FILL,
                     GL_CLIP_DISTANCE0, GL_RASTERIZER_DISCARD, GL_SAMPLE_ALPHA_TO_COVERAGE, GL_FRAMEBUFFER_SRGB,
                     GL_COLOR_LOGIC_OP};
    for (int k = 0; k < 11; k++) glDisable(caps[k]);
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    glPixelStorei(GL_UNPACK_SKIP_ROWS, 0);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    glDeleteBuffers(1, &hostile_buffer);
}

/* Depth writes off, GL_GREATER, a zero-to-one clip range, masked colour, wireframe, a
 * scissor box, pixel buffers bound...: the same image as from a clean context, from
 * create, set_phase, draw and read, and every piece of that state back after each call,
 * present and composite included */
static void a_hostile_callers_state_changes_nothing_and_comes_back(void **state)
{
    tyn_scene s;
    load("gl-api", &s);
    tyn_renderer *clean = make(&s);
    tyn_image want;
    draw(clean, &want);
    tyn_renderer_destroy(clean);
    tyn_error err;
    int W = want.width, H = want.height;
    GLuint tex, fbo = caller_target(W, H, 0.25f, &tex);
    set_hostile_state();
    tyn_renderer *r = make(&s);
    assert_hostile_state("create");
    tyn_phase_desc ph = {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.3};
    assert_true(tyn_renderer_set_phase(r, &ph, &err));
    assert_hostile_state("set_phase");
    assert_true(tyn_renderer_draw(r, &err));
    assert_hostile_state("draw");
    tyn_image got;
    assert_true(tyn_renderer_read(r, &got, &err));
    assert_hostile_state("read");
    assert_true(tyn_renderer_present(r, fbo, 0, 0, W, H, 1.0f, false, &err));
    assert_hostile_state("present");
    clear_hostile_state();
    double e = diff(&got, &want);
    print_message("under a hostile caller's state vs a clean context: %.2e\n", e);
    assert_true(e < 1e-6);
    /* what present wrote went through tyndall's state, not the caller's masks and blend */
    float *p = read_target(tex, W, H);
    double worst = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            for (int c = 0; c < 3; c++)
                worst = fmax(worst, fabs(p[4 * ((size_t)(H - 1 - y) * W + x) + c] - want.data[3 * ((size_t)y * W + x) + c]));
    free(p);
    print_message("present under a hostile caller's state: largest difference %.2e\n", worst);
    assert_true(worst < 1e-6);
    set_hostile_state();
    assert_true(tyn_renderer_composite(r, fbo, 0, 0, W, H, &err));
    assert_hostile_state("composite");
    clear_hostile_state();
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    glDeleteFramebuffers(1, &fbo);
    glDeleteTextures(1, &tex);
    tyn_image_release(&got);
    tyn_image_release(&want);
    tyn_renderer_destroy(r);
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
    load("gl-api", &s);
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
    assert_int_equal(tyn__gl_programs_linked - linked, 4); /* the four before it, once */
    tyn__gl_fail_shader = NULL;
    tyn_renderer_destroy(r);
    assert_int_equal(live_programs(), before);
    drain_gl_errors();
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
        cmocka_unit_test(the_callers_debug_callback_is_kept),
        cmocka_unit_test(gl_errors_are_counted_per_renderer_and_per_call),
        cmocka_unit_test(a_hostile_callers_state_changes_nothing_and_comes_back),
        cmocka_unit_test(a_baseline_link_failure_leaks_nothing_and_is_not_retried),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
