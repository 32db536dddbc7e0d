/* Claim: tyn_renderer_composite_view adds the medium to a frame the caller drew with its
 * own shaders, matrices and depth texture (docs/embedding.md). Over the caller's depth of
 * the same geometry it equals tyndall's own composite (which uses its own depth) for
 * every depth format and convention: standard and reversed Z, finite and infinite far
 * planes; an object that only the caller draws hides the glow behind it, as the reference
 * renderer says with that object present but casting no shadow; a jittered projection is
 * the reference offset by the same sub-pixel amount; the maximum fog distance ends every
 * ray there; bad views are refused with a message and leave the caller's target as it
 * was; a renderer resized renders what one made at that size renders, and a size it
 * cannot take leaves the old one; casters handed over from interleaved vertex arrays
 * (16- and 32-bit indices) as instances with model matrices cast the shadows of the same
 * objects read from JSON, bit for bit, moved and removed alike; two views side by side
 * in one framebuffer (split screen, two eyes) are each the view alone, the fog added once;
 * the caller's own lighting plus what composite_view adds from the caller's normals and
 * albedo (the ISS and ambient fog on its surfaces) is the reference's full image; a
 * downsampled view is the reference's at its blocks' middle pixels and within stated
 * bounds elsewhere. llvmpipe headless; no GL error. */
#include "testutil_gl.h"

#include <epoxy/gl.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tyndall/gl.h"
#include "tyndall/ref.h"

enum { W = 64, H = 48 };

/* The caller: its own colour and depth textures, its own program, the triangles it draws
 * (world space). */
typedef struct caller {
    GLuint fbo, color, depth, prog, vao, vbo;
    int n;
} caller;

static const char *vs_src = "#version 450 core\n"
                            "layout(location = 0) in vec3 aPos; uniform mat4 uViewProj;\n"
                            "void main() { gl_Position = uViewProj * vec4(aPos, 1.0); }\n";
static const char *fs_src = "#version 450 core\n"
                            "uniform vec3 uColor; out vec4 oColor;\n"
                            "void main() { oColor = vec4(uColor, 1.0); }\n";

static GLuint shader(GLenum type, const char *src)
{
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, NULL);
    glCompileShader(s);
    GLint ok;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    assert_true(ok);
    return s;
}

/* a program of the two shaders' sources */
static GLuint program(const char *vs, const char *fs)
{
    GLuint a = shader(GL_VERTEX_SHADER, vs), b = shader(GL_FRAGMENT_SHADER, fs), p = glCreateProgram();
    glAttachShader(p, a);
    glAttachShader(p, b);
    glLinkProgram(p);
    glDeleteShader(a);
    glDeleteShader(b);
    return p;
}

/* the scene's objects as world-space triangles, plus extra (9 floats per triangle) */
static void caller_create(caller *c, const tyn_scene *s, GLenum depth_format, const float *extra, int extra_tris)
{
    memset(c, 0, sizeof *c);
    long nt = extra_tris;
    for (int i = 0; i < s->num_objects; i++) nt += s->objects[i].mesh.num_triangles;
    float *v = malloc(sizeof(float) * 9 * (size_t)nt);
    assert_non_null(v);
    for (int i = 0; i < s->num_objects; i++) {
        const tyn_mesh *m = &s->objects[i].mesh;
        float M[16];
        tyn_transform_matrix(&s->objects[i].transform, M);
        for (int t = 0; t < m->num_triangles; t++, c->n++)
            for (int k = 0; k < 3; k++) {
                const float *p = m->positions + 3 * (size_t)m->indices[3 * (size_t)t + k];
                for (int r = 0; r < 3; r++)
                    v[9 * (size_t)c->n + 3 * k + r] = M[r] * p[0] + M[4 + r] * p[1] + M[8 + r] * p[2] + M[12 + r];
            }
    }
    if (extra_tris) memcpy(v + 9 * (size_t)c->n, extra, sizeof(float) * 9 * (size_t)extra_tris);
    c->n += extra_tris;
    glCreateBuffers(1, &c->vbo);
    glNamedBufferStorage(c->vbo, sizeof(float) * 9 * (size_t)c->n, v, 0);
    free(v);
    glCreateVertexArrays(1, &c->vao);
    glVertexArrayVertexBuffer(c->vao, 0, c->vbo, 0, 3 * sizeof(float));
    glEnableVertexArrayAttrib(c->vao, 0);
    glVertexArrayAttribFormat(c->vao, 0, 3, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribBinding(c->vao, 0, 0);
    c->prog = program(vs_src, fs_src);
    glCreateTextures(GL_TEXTURE_2D, 1, &c->color);
    glTextureStorage2D(c->color, 1, GL_RGBA32F, W, H);
    glCreateTextures(GL_TEXTURE_2D, 1, &c->depth);
    glTextureStorage2D(c->depth, 1, depth_format, W, H);
    glCreateFramebuffers(1, &c->fbo);
    glNamedFramebufferTexture(c->fbo, GL_COLOR_ATTACHMENT0, c->color, 0);
    bool stencil = depth_format == GL_DEPTH24_STENCIL8 || depth_format == GL_DEPTH32F_STENCIL8;
    glNamedFramebufferTexture(c->fbo, stencil ? GL_DEPTH_STENCIL_ATTACHMENT : GL_DEPTH_ATTACHMENT, c->depth, 0);
    assert_int_equal(glCheckNamedFramebufferStatus(c->fbo, GL_FRAMEBUFFER), GL_FRAMEBUFFER_COMPLETE);
}

static void caller_destroy(caller *c)
{
    glDeleteFramebuffers(1, &c->fbo);
    glDeleteTextures(1, &c->color);
    glDeleteTextures(1, &c->depth);
    glDeleteProgram(c->prog);
    glDeleteVertexArrays(1, &c->vao);
    glDeleteBuffers(1, &c->vbo);
}

/* the caller's triangles through vp in one colour, into what is bound */
static void caller_geometry(caller *c, const float vp[16], const float colour[3])
{
    glUseProgram(c->prog);
    glUniformMatrix4fv(glGetUniformLocation(c->prog, "uViewProj"), 1, GL_FALSE, vp);
    glUniform3fv(glGetUniformLocation(c->prog, "uColor"), 1, colour);
    glBindVertexArray(c->vao);
    glDrawArrays(GL_TRIANGLES, 0, 3 * c->n);
    glBindVertexArray(0);
    glUseProgram(0);
}

/* the caller's frame: background and surfaces in their colours, depth as its convention says */
static void caller_draw(caller *c, const float vp[16], bool zero_to_one, bool reversed, const float bg[3],
                        const float surface[3])
{
    glBindFramebuffer(GL_FRAMEBUFFER, c->fbo);
    glViewport(0, 0, W, H);
    glClipControl(GL_LOWER_LEFT, zero_to_one ? GL_ZERO_TO_ONE : GL_NEGATIVE_ONE_TO_ONE);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(reversed ? GL_GREATER : GL_LESS);
    glDepthMask(GL_TRUE);
    glClearColor(bg[0], bg[1], bg[2], 1);
    glClearDepth(reversed ? 0.0 : 1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
    caller_geometry(c, vp, surface);
    glDisable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

static void mul(const float a[16], const float b[16], float out[16])
{
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            float s = 0;
            for (int k = 0; k < 4; k++) s += a[k * 4 + j] * b[i * 4 + k];
            out[i * 4 + j] = s;
        }
}

/* the camera's view matrix, and a projection: standard (-1..1) or reversed (zero to one),
 * finite or infinite far plane, shifted by (jx, jy) in NDC */
static void camera_view(const tyn_camera *cam, float V[16])
{
    double f[3], r[3], u[3];
    tyn_camera_basis(cam, f, r, u);
    const float *p = cam->position;
    float m[16] = {(float)r[0], (float)u[0], (float)-f[0], 0, (float)r[1], (float)u[1], (float)-f[1], 0,
                   (float)r[2], (float)u[2], (float)-f[2], 0,
                   (float)-(r[0] * p[0] + r[1] * p[1] + r[2] * p[2]), (float)-(u[0] * p[0] + u[1] * p[1] + u[2] * p[2]),
                   (float)(f[0] * p[0] + f[1] * p[1] + f[2] * p[2]), 1};
    memcpy(V, m, sizeof m);
}

static void camera_proj(const tyn_camera *cam, bool reversed, bool infinite, float jx, float jy, float P[16])
{
    float th = tanf(0.5f * cam->fov_y * (float)M_PI / 180.0f), n = cam->near_plane, fa = cam->far_plane;
    float A, B;
    if (reversed) { A = infinite ? 0.0f : n / (fa - n); B = infinite ? n : fa * n / (fa - n); }
    else { A = infinite ? -1.0f : -(fa + n) / (fa - n); B = infinite ? -2.0f * n : -2.0f * fa * n / (fa - n); }
    float m[16] = {1 / (th * W / H), 0, 0, 0, 0, 1 / th, 0, 0, -jx, -jy, A, -1, 0, 0, B, 0};
    memcpy(P, m, sizeof m);
}

/* the view of cam as the caller gives it (reversed Z, infinite far plane, jittered by
 * (jx, jy) in NDC) after drawing its frame with it: background and surfaces coloured */
static tyn_view caller_frame(caller *c, const tyn_camera *cam, float jx, float jy, const float bgc[3], const float surfc[3])
{
    tyn_view v = {.viewport = {0, 0, W, H}, .depth_zero_to_one = true, .depth_texture = c->depth, .framebuffer = c->fbo};
    camera_view(cam, v.view);
    camera_proj(cam, true, true, jx, jy, v.proj);
    float VP[16];
    mul(v.proj, v.view, VP);
    caller_draw(c, VP, true, true, bgc, surfc);
    return v;
}

static float *read_color(GLuint tex)
{
    float *p = malloc(sizeof(float) * 4 * W * H);
    glGetTextureImage(tex, 0, GL_RGBA, GL_FLOAT, (GLsizei)(sizeof(float) * 4 * W * H), p);
    return p;
}

/* relative L1 of a against b over RGB */
static double rel_l1(const float *a, const float *b)
{
    double num = 0, den = 0;
    for (int i = 0; i < W * H; i++)
        for (int c = 0; c < 3; c++) {
            num += fabs(a[4 * i + c] - b[4 * i + c]);
            den += fabs(b[4 * i + c]);
        }
    return num / den;
}

/* the caller's RGBA (rows bottom to top) as a tyn_image (rows top to bottom) */
static void to_image(const float *rgba, tyn_image *img)
{
    tyn_error err;
    assert_true(tyn_image_alloc(img, W, H, &err));
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            for (int c = 0; c < 3; c++) img->data[3 * ((size_t)y * W + x) + c] = rgba[4 * ((size_t)(H - 1 - y) * W + x) + c];
}

static const float bg[3] = {0.1f, 0.2f, 0.3f}, surf[3] = {0.6f, 0.4f, 0.2f}, black[3] = {0, 0, 0};

static void the_callers_depth_gives_tyndalls_composite(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_error err;
    tyn_test_load_scene("gl-api", &s);
    tyn_renderer *r = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = W, .height = H}, &err);
    if (!r) fail_msg("%s", err.msg);
    /* tyndall's own composite over the caller's colour (its depth unused) */
    caller own;
    caller_create(&own, &s, GL_DEPTH_COMPONENT24, NULL, 0);
    float V[16], P[16], VP[16];
    camera_view(&s.camera, V);
    camera_proj(&s.camera, false, false, 0, 0, P);
    mul(P, V, VP);
    caller_draw(&own, VP, false, false, bg, surf);
    if (!tyn_renderer_composite(r, own.fbo, 0, 0, W, H, &err)) fail_msg("%s", err.msg);
    float *want = read_color(own.color);
    static const struct { GLenum format; bool zero_to_one, reversed, infinite; const char *what; } cases[] = {
        {GL_DEPTH_COMPONENT24, false, false, false, "24-bit, standard, finite far"},
        {GL_DEPTH24_STENCIL8, false, false, true, "24-bit + stencil, standard, infinite far"},
        {GL_DEPTH_COMPONENT32F, true, true, false, "32F, reversed Z, finite far"},
        {GL_DEPTH32F_STENCIL8, true, true, true, "32F + stencil, reversed Z, infinite far"},
        {GL_DEPTH_COMPONENT32F, true, false, false, "32F, zero-to-one, standard order"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        caller c;
        caller_create(&c, &s, cases[i].format, NULL, 0);
        tyn_view v = {.viewport = {0, 0, W, H}, .depth_zero_to_one = cases[i].zero_to_one, .depth_texture = c.depth,
                      .framebuffer = c.fbo};
        camera_view(&s.camera, v.view);
        camera_proj(&s.camera, cases[i].reversed, cases[i].infinite, 0, 0, v.proj);
        if (cases[i].zero_to_one && !cases[i].reversed) { /* standard order into 0..1: z_clip = (A' z + B') */
            float n = s.camera.near_plane, fa = s.camera.far_plane;
            v.proj[10] = -fa / (fa - n);
            v.proj[14] = -fa * n / (fa - n);
        }
        mul(v.proj, v.view, VP);
        caller_draw(&c, VP, cases[i].zero_to_one, cases[i].reversed, bg, surf);
        if (!tyn_renderer_composite_view(r, &v, &err)) fail_msg("%s: %s", cases[i].what, err.msg);
        assert_int_equal(tyn_renderer_gl_errors(r), 0);
        float *got = read_color(c.color);
        double e = rel_l1(got, want);
        print_message("  %-44s rel L1 %.2e against tyndall's own composite\n", cases[i].what, e);
        if (!(e <= 1e-4)) {
            tyn_image a, b;
            to_image(got, &a);
            to_image(want, &b);
            tyn_test_expect_image(cases[i].what, &a, &b, 1e-4, 1.0, NULL);
            tyn_image_release(&a);
            tyn_image_release(&b);
            fail_msg("%s: %.2e", cases[i].what, e);
        }
        free(got);
        caller_destroy(&c);
    }
    free(want);
    caller_destroy(&own);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* gl-api's scene with black surfaces (the reference's radiance is then the medium's
 * alone, what composite adds over black), and optionally a wall the caller draws between
 * the eye and light 0, casting no shadow */
static const char *scene_json =
    "{\"camera\": {\"position\": [0, 2, 6], \"target\": [0, 0.5, 0], \"fov_y\": 50},"
    " \"image\": {\"width\": 64, \"height\": 48},"
    " \"medium\": {\"extinction\": 0.2, \"albedo\": 0.8, \"phase\": {\"type\": \"henyey-greenstein\", \"g\": 0.3},"
    " \"ambient\": 0.003},"
    " \"lights\": [{\"position\": [-1, 2.5, 0], \"intensity\": [20, 15, 10]},"
    "  {\"position\": [1.5, 1.5, -1], \"intensity\": [5, 10, 20]}],"
    " \"materials\": [{\"name\": \"black\", \"diffuse\": 0, \"specular\": 0}],"
    " \"objects\": [{\"type\": \"plane\", \"size\": 20, \"material\": \"black\"},"
    "  {\"type\": \"box\", \"min\": [-0.5, 0, -0.5], \"max\": [0.5, 1, 0.5], \"material\": \"black\"}%s]}";
static const char *wall_json = ", {\"type\": \"box\", \"min\": [-1.6, 1.6, 2.5], \"max\": [-0.43, 2.8, 2.6], "
                               "\"material\": \"black\", \"casts_shadows\": false}";
/* the same wall as the caller's triangles: the box's 12 */
static const float wall_lo[3] = {-1.6f, 1.6f, 2.5f}, wall_hi[3] = {-0.43f, 2.8f, 2.6f};
static float wall_tris[12 * 9];
static const float *wall(void)
{
    int n = 0;
    for (int axis = 0; axis < 3; axis++)
        for (int side = 0; side < 2; side++) {
            int a = (axis + 1) % 3, b = (axis + 2) % 3;
            float q[4][3];
            for (int k = 0; k < 4; k++) {
                q[k][axis] = side ? wall_hi[axis] : wall_lo[axis];
                q[k][a] = (k == 1 || k == 2) ? wall_hi[a] : wall_lo[a];
                q[k][b] = k >= 2 ? wall_hi[b] : wall_lo[b];
            }
            static const int tri[6] = {0, 1, 2, 0, 2, 3};
            for (int i = 0; i < 6; i++, n++) memcpy(wall_tris + 3 * n, q[tri[i]], sizeof q[0]);
        }
    return wall_tris;
}

static void parse(const char *extra, tyn_scene *s)
{
    char json[4096];
    tyn_error err;
    snprintf(json, sizeof json, scene_json, extra);
    if (!tyn_scene_parse_json(json, strlen(json), "embed.json", s, &err)) fail_msg("%s", err.msg);
}

/* composite_view over a black frame the caller drew (with the wall if given, jittered by
 * (jx, jy) in NDC, downsampled by tyn_view.downsample), against the reference of
 * ref_scene offset as the jitter says; within tol relative L1 and tol_over of the pixels over 5 % */
static double against_reference(const float *wall, float jx, float jy, int downsample, double tol, double tol_over,
                                const tyn_scene *ref_scene, float *out_rgba)
{
    tyn_scene s;
    tyn_error err;
    parse("", &s); /* tyndall's scene: no wall */
    tyn_renderer *r = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = W, .height = H, .no_iss = true}, &err);
    if (!r) fail_msg("%s", err.msg);
    caller c;
    caller_create(&c, &s, GL_DEPTH_COMPONENT32F, wall, wall ? 12 : 0);
    tyn_view v = caller_frame(&c, &s.camera, jx, jy, black, black);
    v.downsample = downsample;
    if (!tyn_renderer_composite_view(r, &v, &err)) fail_msg("%s", err.msg);
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    float *got = read_color(c.color);
    tyn_image a, b;
    to_image(got, &a);
    tyn_ref_desc d = {.iss = TYN_REF_ISS_OFF, .width = W, .height = H, .pixel_offset = {-jx * W / 2, jy * H / 2}};
    if (!tyn_ref_render(ref_scene, &d, &b, NULL, &err)) fail_msg("%s", err.msg);
    double num = 0, den = 0;
    for (size_t i = 0; i < 3 * (size_t)W * H; i++) {
        num += fabs(a.data[i] - b.data[i]);
        den += fabs(b.data[i]);
    }
    char label[64];
    snprintf(label, sizeof label, "embed %s jitter %g %g downsample %d", wall ? "wall" : "no wall", (double)jx, (double)jy,
             downsample);
    bool ok = tyn_test_expect_image(label, &a, &b, tol, tol_over, NULL);
    if (out_rgba) memcpy(out_rgba, got, sizeof(float) * 4 * W * H);
    free(got);
    tyn_image_release(&a);
    tyn_image_release(&b);
    caller_destroy(&c);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
    if (!ok) fail_msg("%s: outside %g relative L1 / %g of pixels over 5%% (images in TYN_TEST_OUT)", label, tol, tol_over);
    return num / den;
}

static void an_object_only_the_caller_draws_hides_the_glow(void **state)
{
    (void)state;
    tyn_scene with_wall, without;
    parse(wall_json, &with_wall);
    parse("", &without);
    float *hidden = malloc(sizeof(float) * 4 * W * H), *open = malloc(sizeof(float) * 4 * W * H);
    double e = against_reference(wall(), 0, 0, 1, 0.01, 0.01, &with_wall, hidden);
    double e0 = against_reference(NULL, 0, 0, 1, 0.01, 0.01, &without, open);
    double change = rel_l1(hidden, open);
    print_message("  with the caller's wall %.2e, without %.2e relative L1 against the reference; the wall changes "
                  "the image by %.2e\n", e, e0, change);
    assert_true(e < 1e-3 && e0 < 1e-3);
    assert_true(change > 0.05); /* the wall matters: tyndall's own depth would paint the glow over it */
    free(hidden);
    free(open);
    tyn_scene_release(&with_wall);
    tyn_scene_release(&without);
}

/* A downsampled view (tyn_view.downsample 2, 3, 4): the medium at one pixel per block,
 * upsampled by depth, against the reference at every pixel, with the caller's wall in
 * front of the glow. At each block's middle pixel (x = n i + n / 2, in GL's rows too) it
 * is the reference's within 1e-4 relative L1 (the low grid's rays go through those
 * pixels); elsewhere upsampling errs where the fog changes within a block: at 64 x 48
 * each block is 1/32 to 1/16 of the image, so the bounds here are loose (the bench gives
 * the errors at 640 x 360); the wall still hides the glow. */
static void a_downsampled_view_is_the_reference_within_its_bounds(void **state)
{
    (void)state;
    tyn_scene with_wall, without;
    tyn_error err;
    parse(wall_json, &with_wall);
    parse("", &without);
    tyn_image ref;
    if (!tyn_ref_render(&with_wall, &(tyn_ref_desc){.iss = TYN_REF_ISS_OFF, .width = W, .height = H}, &ref, NULL, &err))
        fail_msg("%s", err.msg);
    float *low = malloc(sizeof(float) * 4 * W * H), *open = malloc(sizeof(float) * 4 * W * H);
    /* rel L1, fraction of pixels over 5 %: the measured 0.040, 0.18; 0.072, 0.40; 0.10, 0.50 */
    static const struct { int n; double tol, over; } cases[] = {{2, 0.05, 0.22}, {3, 0.09, 0.5}, {4, 0.125, 0.6}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        int n = cases[i].n;
        double e = against_reference(wall(), 0, 0, n, cases[i].tol, cases[i].over, &with_wall, low);
        against_reference(NULL, 0, 0, n, 2 * cases[i].tol, 2 * cases[i].over, &without, open);
        double num = 0, den = 0; /* the middle pixels' error */
        for (int y = n / 2; y < H; y += n)
            for (int x = n / 2; x < W; x += n)
                for (int c = 0; c < 3; c++) {
                    double want = ref.data[3 * ((size_t)(H - 1 - y) * W + x) + c]; /* ref rows top to bottom */
                    num += fabs(low[4 * (y * W + x) + c] - want);
                    den += fabs(want);
                }
        double change = rel_l1(low, open);
        print_message("  downsample %d: %.2e relative L1 against the reference with the caller's wall, %.2e at the "
                      "blocks' middle pixels; the wall changes the image by %.2e\n", n, e, num / den, change);
        assert_true(num / den < 1e-4);
        assert_true(change > 0.05);
    }
    free(low);
    free(open);
    tyn_image_release(&ref);
    tyn_scene_release(&with_wall);
    tyn_scene_release(&without);
}

static void a_jittered_projection_is_the_reference_offset(void **state)
{
    (void)state;
    tyn_scene s;
    parse(wall_json, &s);
    float *a = malloc(sizeof(float) * 4 * W * H), *b = malloc(sizeof(float) * 4 * W * H);
    const float jx = 0.37f * 2.0f / W, jy = -0.23f * 2.0f / H; /* 0.37 and -0.23 pixels */
    double e = against_reference(wall(), jx, jy, 1, 0.01, 0.01, &s, a);
    against_reference(wall(), 0, 0, 1, 0.01, 0.01, &s, b);
    double shift = rel_l1(a, b);
    print_message("  jittered by (0.37, -0.23) px: %.2e relative L1 against the reference offset alike; the jitter "
                  "moves the image by %.2e\n", e, shift);
    assert_true(e < 1e-3);
    assert_true(shift > 100 * e); /* the jitter is seen, and followed */
    free(a);
    free(b);
    tyn_scene_release(&s);
}

/* every ray ends at the maximum fog distance: over a frame of 1 the transmittance is
 * e^{-k min(d, D)}; here the sky's pixels (d infinite) keep e^{-k D} of the background */
static void the_maximum_fog_distance_ends_the_rays(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_error err;
    parse("", &s);
    s.num_lights = 0; /* the medium's attenuation and ambient fog alone */
    tyn_renderer *r = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = W, .height = H}, &err);
    if (!r) fail_msg("%s", err.msg);
    caller c;
    caller_create(&c, &s, GL_DEPTH_COMPONENT32F, NULL, 0);
    const float D = 3.0f, one[3] = {1, 1, 1};
    tyn_view v = caller_frame(&c, &s.camera, 0, 0, one, one);
    v.max_fog_distance = D;
    if (!tyn_renderer_composite_view(r, &v, &err)) fail_msg("%s", err.msg);
    float *got = read_color(c.color);
    /* the top row sees sky: colour = L_a (1 - T) + 1 T with T = e^{-k D} */
    double T = exp(-0.2 * D), want = 0.003 * (1 - T) + T, worst = 0;
    for (int x = 0; x < W; x++) worst = fmax(worst, fabs(got[4 * ((size_t)(H - 1) * W + x)] - want));
    print_message("  sky pixels with max_fog_distance %g: |colour - (L_a (1 - T) + T)| <= %.2e\n", (double)D, worst);
    assert_true(worst < 1e-5);
    free(got);
    caller_destroy(&c);
    tyn_renderer_destroy(r);
    s.num_lights = 2;
    tyn_scene_release(&s);
}

static void bad_views_are_refused_and_draw_nothing(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_error err;
    parse("", &s);
    tyn_renderer *r = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = W, .height = H}, &err);
    if (!r) fail_msg("%s", err.msg);
    caller c;
    caller_create(&c, &s, GL_DEPTH_COMPONENT32F, NULL, 0);
    tyn_view good = caller_frame(&c, &s.camera, 0, 0, bg, surf);
    float *before = read_color(c.color);
    GLuint wrong;
    glCreateTextures(GL_TEXTURE_2D, 1, &wrong);
    glTextureStorage2D(wrong, 1, GL_R32F, W, H);
    GLuint small;
    glCreateTextures(GL_TEXTURE_2D, 1, &small);
    glTextureStorage2D(small, 1, GL_DEPTH_COMPONENT32F, W / 2, H);
    tyn_view v;
    int refused = 0;
#define REFUSE(edit, text)                                                                                         \
    do {                                                                                                           \
        v = good;                                                                                                  \
        edit;                                                                                                      \
        err.msg[0] = 0;                                                                                            \
        if (tyn_renderer_composite_view(r, &v, &err)) fail_msg("accepted: %s", #edit);                            \
        print_message("  %-34s %s\n", #edit, err.msg);                                                             \
        if (!strstr(err.msg, text)) fail_msg("%s: expected '%s' in the message", #edit, text);                    \
        refused++;                                                                                                 \
    } while (0)
    REFUSE(v.view[5] = NAN, "view[5] is not finite");
    REFUSE(v.proj[0] = INFINITY, "proj[0] is not finite");
    REFUSE(v.view[0] = 2, "rigid view matrix");
    REFUSE(v.proj[14] = 0, "singular");
    REFUSE((v.proj[11] = 0, v.proj[15] = 1), "orthographic projections are not supported");
    REFUSE(v.depth_texture = wrong, "expected GL_DEPTH_COMPONENT24");
    REFUSE(v.depth_texture = small, "does not cover the viewport");
    REFUSE(v.depth_texture = 987654, "is not a texture name");
    REFUSE(v.viewport[2] = 0, "width and height must be 1..");
    REFUSE(v.viewport[0] = -1, "expected x, y >= 0");
    REFUSE(v.max_fog_distance = -1, "max_fog_distance");
    REFUSE(v.downsample = 5, "downsample: expected 0 or 1 (every pixel), 2, 3 or 4, got 5");
    REFUSE(v.downsample = -1, "downsample: expected");
    /* the caller's surfaces: both textures or neither, colour textures covering the viewport */
    GLuint rgba, small_rgba;
    glCreateTextures(GL_TEXTURE_2D, 1, &rgba);
    glTextureStorage2D(rgba, 1, GL_RGBA8, W, H);
    glCreateTextures(GL_TEXTURE_2D, 1, &small_rgba);
    glTextureStorage2D(small_rgba, 1, GL_RGBA8, W, H / 2);
    REFUSE(v.normal_texture = rgba, "expected both (the caller's surfaces) or neither");
    REFUSE((v.normal_texture = rgba, v.albedo_texture = wrong), "albedo_texture: expected a colour texture with red, green and blue");
    REFUSE((v.normal_texture = small, v.albedo_texture = rgba), "normal_texture: expected a colour texture");
    REFUSE((v.normal_texture = rgba, v.albedo_texture = small_rgba), "albedo_texture: 64x24 does not cover the viewport");
    REFUSE((v.normal_texture = 987654, v.albedo_texture = rgba), "normal_texture: 987654 is not a texture name");
    glDeleteTextures(1, &rgba);
    glDeleteTextures(1, &small_rgba);
    tyn_renderer_set_mode(r, TYN_MODE_CLASSIC, false);
    REFUSE((void)0, "mode is classic");
    tyn_renderer_set_mode(r, TYN_MODE_FULL, false);
#undef REFUSE
    assert_false(tyn_renderer_composite_view(r, NULL, &err));
    float *after = read_color(c.color);
    assert_memory_equal(before, after, sizeof(float) * 4 * W * H);
    print_message("  %d bad views refused; the caller's target unchanged\n", refused);
    free(before);
    free(after);
    glDeleteTextures(1, &wrong);
    glDeleteTextures(1, &small);
    caller_destroy(&c);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

static void a_resized_renderer_is_one_made_at_that_size(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_error err;
    tyn_test_load_scene("gl-api", &s);
    tyn_renderer *r = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = W, .height = H}, &err);
    if (!r) fail_msg("%s", err.msg);
    static const int sizes[][2] = {{40, 30}, {97, 13}, {W, H}, {1, 1}, {40, 30}};
    for (size_t i = 0; i < sizeof sizes / sizeof *sizes; i++) {
        int w = sizes[i][0], h = sizes[i][1];
        if (!tyn_renderer_resize(r, w, h, &err)) fail_msg("%s", err.msg);
        tyn_renderer *fresh = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = w, .height = h}, &err);
        if (!fresh) fail_msg("%s", err.msg);
        tyn_image a, b;
        if (!tyn_renderer_draw(r, &err) || !tyn_renderer_read(r, &a, &err)) fail_msg("%s", err.msg);
        if (!tyn_renderer_draw(fresh, &err) || !tyn_renderer_read(fresh, &b, &err)) fail_msg("%s", err.msg);
        assert_int_equal(a.width, w);
        assert_int_equal(a.height, h);
        assert_memory_equal(a.data, b.data, sizeof(float) * 3 * (size_t)w * h);
        assert_int_equal(tyn_renderer_gl_errors(r), 0);
        print_message("  resized to %dx%d: the image of a renderer made at that size, bit for bit\n", w, h);
        tyn_image_release(&a);
        tyn_image_release(&b);
        tyn_renderer_destroy(fresh);
    }
    assert_false(tyn_renderer_resize(r, 0, 10, &err));
    print_message("  0x10: %s\n", err.msg);
    assert_false(tyn_renderer_resize(r, 1 << 20, 10, &err));
    GLint max = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max);
    if (tyn_renderer_resize(r, max, max, &err)) { /* a driver that holds it: back to 40x30 */
        print_message("  %dx%d fits on %s\n", max, max, tyn_gl_renderer_string());
        assert_true(tyn_renderer_resize(r, 40, 30, &err));
    } else {
        print_message("  %dx%d: %s (the old size stays)\n", max, max, err.msg);
    }
    tyn_image after;
    assert_int_equal(tyn_renderer_width(r), 40);
    assert_int_equal(tyn_renderer_height(r), 30);
    if (!tyn_renderer_draw(r, &err) || !tyn_renderer_read(r, &after, &err)) fail_msg("%s", err.msg);
    assert_int_equal(after.width, 40);
    tyn_image_release(&after);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* gl-api's floor and a box (with a transform), or the floor alone */
static const char *caster_json =
    "{\"camera\": {\"position\": [0, 2, 6], \"target\": [0, 0.5, 0], \"fov_y\": 50},"
    " \"medium\": {\"extinction\": 0.2, \"albedo\": 0.8, \"phase\": {\"type\": \"henyey-greenstein\", \"g\": 0.3}},"
    " \"lights\": [{\"position\": [-1, 2.5, 0], \"intensity\": [20, 15, 10]},"
    "  {\"position\": [1.5, 1.5, -1], \"intensity\": [5, 10, 20]}],"
    " \"objects\": [{\"type\": \"plane\", \"size\": 20}%s]}";
static const char *box_json = ", {\"type\": \"box\", \"min\": [-0.5, 0, -0.5], \"max\": [0.5, 1, 0.5],"
                              " \"translate\": [0.2, 0, 0.3], \"rotate_deg\": [0, 30, 0], \"scale\": [1, 1.4, 0.7]}";

static void parse_casters(bool box, tyn_scene *s)
{
    char json[2048];
    tyn_error err;
    snprintf(json, sizeof json, caster_json, box ? box_json : "");
    if (!tyn_scene_parse_json(json, strlen(json), "casters.json", s, &err)) fail_msg("%s", err.msg);
}

/* composite_view of r over the caller's black frame of the geometry c holds */
static float *over_caller(tyn_renderer *r, const tyn_scene *s, caller *c)
{
    tyn_error err;
    tyn_view v = caller_frame(c, &s->camera, 0, 0, black, black);
    if (!tyn_renderer_composite_view(r, &v, &err)) fail_msg("%s", err.msg);
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    return read_color(c->color);
}

static void casters_from_vertex_arrays_are_the_scenes_objects(void **state)
{
    (void)state;
    tyn_scene with, floor_only;
    tyn_error err;
    parse_casters(true, &with);
    parse_casters(false, &floor_only);
    const tyn_object *box = &with.objects[1];
    /* the box as an engine holds it: position, normal, uv interleaved (32 bytes), 16- and
     * 32-bit indices */
    int nv = box->mesh.num_vertices, ni = 3 * box->mesh.num_triangles;
    float *vtx = calloc(8 * (size_t)nv, sizeof(float));
    uint16_t *i16 = malloc(sizeof(uint16_t) * (size_t)ni);
    uint32_t *i32 = malloc(sizeof(uint32_t) * (size_t)ni);
    for (int i = 0; i < nv; i++) memcpy(vtx + 8 * i, box->mesh.positions + 3 * i, 3 * sizeof(float));
    for (int i = 0; i < ni; i++) i16[i] = (uint16_t)(i32[i] = box->mesh.indices[i]);
    float model[16];
    tyn_transform_matrix(&box->transform, model);
    tyn_renderer_desc rd = {.width = W, .height = H};
    tyn_renderer *a = tyn_renderer_create(&with, &rd, &err), *b = tyn_renderer_create(&floor_only, &rd, &err);
    if (!a || !b) fail_msg("%s", err.msg);
    caller cw, cf;
    caller_create(&cw, &with, GL_DEPTH_COMPONENT32F, NULL, 0);
    caller_create(&cf, &floor_only, GL_DEPTH_COMPONENT32F, NULL, 0);
    float *want = over_caller(a, &with, &cw), *open = over_caller(b, &floor_only, &cw);
    int m16 = tyn_renderer_add_mesh(b, &(tyn_mesh_data){.positions = vtx, .stride = 32, .num_vertices = nv,
                                                         .indices = i16, .index_size = 2, .num_indices = ni}, &err);
    int m32 = tyn_renderer_add_mesh(b, &(tyn_mesh_data){.positions = vtx, .stride = 32, .num_vertices = nv,
                                                         .indices = i32, .index_size = 4, .num_indices = ni}, &err);
    if (m16 < 0 || m32 < 0) fail_msg("%s", err.msg);
    for (int pass = 0; pass < 2; pass++) {
        int inst = tyn_renderer_add_instance(b, pass ? m32 : m16, model, &err);
        if (inst < 0) fail_msg("%s", err.msg);
        float *got = over_caller(b, &floor_only, &cw);
        print_message("  the box from %d-bit indices at stride 32: %s the JSON box's image (without it: rel L1 %.2e)\n",
                      pass ? 32 : 16, memcmp(got, want, sizeof(float) * 4 * W * H) ? "NOT" : "bit for bit",
                      rel_l1(open, want));
        assert_memory_equal(got, want, sizeof(float) * 4 * W * H);
        free(got);
        /* moved: as the scene's object moved by set_transform */
        tyn_transform t = box->transform;
        t.translate[0] -= 0.6f;
        t.rotate_deg[1] += 25;
        float moved[16];
        tyn_transform_matrix(&t, moved);
        if (!tyn_renderer_set_instance(b, inst, moved, &err) || !tyn_renderer_set_transform(a, 1, &t, &err))
            fail_msg("%s", err.msg);
        tyn_scene moved_scene = with;
        tyn_object moved_objects[2] = {with.objects[0], with.objects[1]};
        moved_objects[1].transform = t;
        moved_scene.objects = moved_objects;
        caller cm;
        caller_create(&cm, &moved_scene, GL_DEPTH_COMPONENT32F, NULL, 0);
        float *wm = over_caller(a, &with, &cm), *gm = over_caller(b, &floor_only, &cm);
        assert_memory_equal(gm, wm, sizeof(float) * 4 * W * H);
        free(wm);
        free(gm);
        caller_destroy(&cm);
        if (!tyn_renderer_set_transform(a, 1, &box->transform, &err)) fail_msg("%s", err.msg);
        /* removed: the floor alone again */
        if (!tyn_renderer_remove_instance(b, inst, &err)) fail_msg("%s", err.msg);
        float *gone = over_caller(b, &floor_only, &cw);
        assert_memory_equal(gone, open, sizeof(float) * 4 * W * H);
        free(gone);
        assert_false(tyn_renderer_set_instance(b, inst, model, &err));
    }
    print_message("  moved (set_instance) and removed: bit for bit the scene's object moved and the floor alone\n");
    /* bad input */
    float bad[16];
    memcpy(bad, model, sizeof bad);
    bad[5] = NAN;
    assert_true(tyn_renderer_add_instance(b, m16, bad, &err) < 0);
    print_message("  NaN model: %s\n", err.msg);
    assert_true(tyn_renderer_add_instance(b, 7, model, &err) < 0);
    assert_true(tyn_renderer_add_mesh(b, &(tyn_mesh_data){.positions = vtx, .stride = 8, .num_vertices = nv}, &err) < 0);
    print_message("  stride 8: %s\n", err.msg);
    i32[4] = (uint32_t)nv + 3;
    assert_true(tyn_renderer_add_mesh(b, &(tyn_mesh_data){.positions = vtx, .stride = 32, .num_vertices = nv,
                                                           .indices = i32, .index_size = 4, .num_indices = ni}, &err) < 0);
    print_message("  index out of range: %s\n", err.msg);
    vtx[8 * 2 + 1] = NAN;
    assert_true(tyn_renderer_add_mesh(b, &(tyn_mesh_data){.positions = vtx, .stride = 32, .num_vertices = nv,
                                                           .indices = i16, .index_size = 2, .num_indices = ni}, &err) < 0);
    print_message("  NaN vertex: %s\n", err.msg);
    free(want);
    free(open);
    free(vtx);
    free(i16);
    free(i32);
    caller_destroy(&cw);
    caller_destroy(&cf);
    tyn_renderer_destroy(a);
    tyn_renderer_destroy(b);
    tyn_scene_release(&with);
    tyn_scene_release(&floor_only);
}

/* --shadows map with the engine's own cube maps (tyn_renderer_set_light_shadow_map): the
 * test's maps of the casters' radial distance, found by casting a ray through every
 * texel's centre (GL's cube-map faces, as the GL spec's table gives them) against the
 * scene's triangles on the CPU, as R32F distances and as a depth texture of each face's
 * perspective, give within 1e-4 relative L1 of the image from tyndall's own maps of the
 * same size (the floor alone's image is more than 10 times further); a map that is not a
 * cube map is refused by name, and NULL gives tyndall's own maps back. */
static float ray_triangle(const float o[3], const float d[3], const float *v0, const float *v1, const float *v2)
{
    float e1[3], e2[3], p[3], q[3], tv[3];
    for (int i = 0; i < 3; i++) { e1[i] = v1[i] - v0[i]; e2[i] = v2[i] - v0[i]; tv[i] = o[i] - v0[i]; }
    p[0] = d[1] * e2[2] - d[2] * e2[1]; p[1] = d[2] * e2[0] - d[0] * e2[2]; p[2] = d[0] * e2[1] - d[1] * e2[0];
    float det = e1[0] * p[0] + e1[1] * p[1] + e1[2] * p[2];
    if (fabsf(det) < 1e-12f) return INFINITY;
    float u = (tv[0] * p[0] + tv[1] * p[1] + tv[2] * p[2]) / det;
    q[0] = tv[1] * e1[2] - tv[2] * e1[1]; q[1] = tv[2] * e1[0] - tv[0] * e1[2]; q[2] = tv[0] * e1[1] - tv[1] * e1[0];
    float v = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) / det, t = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) / det;
    return u >= 0 && v >= 0 && u + v <= 1 && t > 0 ? t : INFINITY;
}

/* a cube map of light L's radial distance to s's objects, N texels per side: as R32F
 * distances, or (depth) as the window depth of a 90-degree perspective with near n, far f */
static GLuint engine_cube_map(const tyn_scene *s, const float L[3], int N, bool depth, float n, float f)
{
    int nt = 0;
    for (int o = 0; o < s->num_objects; o++) nt += s->objects[o].mesh.num_triangles;
    float *tri = malloc(sizeof(float) * 9 * (size_t)nt), *texels = malloc(sizeof(float) * (size_t)N * N);
    int k = 0;
    for (int o = 0; o < s->num_objects; o++) {
        const tyn_mesh *m = &s->objects[o].mesh;
        float M[16];
        tyn_transform_matrix(&s->objects[o].transform, M);
        for (int t = 0; t < 3 * m->num_triangles; t++, k++) {
            const float *p = m->positions + 3 * m->indices[t];
            for (int i = 0; i < 3; i++) tri[3 * k + i] = M[i] * p[0] + M[4 + i] * p[1] + M[8 + i] * p[2] + M[12 + i];
        }
    }
    GLuint tex;
    glCreateTextures(GL_TEXTURE_CUBE_MAP, 1, &tex);
    glTextureStorage2D(tex, 1, depth ? GL_DEPTH_COMPONENT32F : GL_R32F, N, N);
    for (int face = 0; face < 6; face++) {
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                float sc = 2 * (i + 0.5f) / N - 1, tc = 2 * (j + 0.5f) / N - 1, d[3];
                switch (face) { /* the GL spec's major axis and (sc, tc) per face, inverted */
                case 0: d[0] = 1; d[1] = -tc; d[2] = -sc; break;
                case 1: d[0] = -1; d[1] = -tc; d[2] = sc; break;
                case 2: d[0] = sc; d[1] = 1; d[2] = tc; break;
                case 3: d[0] = sc; d[1] = -1; d[2] = -tc; break;
                case 4: d[0] = sc; d[1] = -tc; d[2] = 1; break;
                default: d[0] = -sc; d[1] = -tc; d[2] = -1;
                }
                float len = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), u[3] = {d[0] / len, d[1] / len, d[2] / len};
                float r = INFINITY;
                for (int t = 0; t < nt; t++) r = fminf(r, ray_triangle(L, u, tri + 9 * t, tri + 9 * t + 3, tri + 9 * t + 6));
                float z = r / len; /* along the face's axis */
                texels[j * N + i] = !depth ? (isinf(r) ? 1e30f : r)
                                  : isinf(r) || z >= f ? 1.0f
                                                       : 0.5f * ((f + n) / (f - n) - 2 * f * n / ((f - n) * z)) + 0.5f;
            }
        glTextureSubImage3D(tex, 0, 0, 0, face, N, N, 1, depth ? GL_DEPTH_COMPONENT : GL_RED, GL_FLOAT, texels);
    }
    free(tri);
    free(texels);
    return tex;
}

static float *map_image(const tyn_scene *s, const GLuint *maps, bool depth)
{
    tyn_error err;
    tyn_renderer_desc rd = {.width = W, .height = H, .no_iss = true, .shadows = TYN_SHADOWS_MAP,
                            .baseline = {.shadow_map_size = 128}};
    tyn_renderer *r = tyn_renderer_create(s, &rd, &err);
    if (!r) fail_msg("%s", err.msg);
    for (int li = 0; maps && li < s->num_lights; li++) {
        tyn_light_shadow_map m = {.texture = maps[li], .encoding = depth ? TYN_CUBE_DEPTH : TYN_CUBE_DISTANCE,
                                  .near_plane = 0.05f, .far_plane = depth ? 100.0f : 1e29f, .version = 1};
        if (!tyn_renderer_set_light_shadow_map(r, li, &m, &err)) fail_msg("%s", err.msg);
    }
    tyn_image img;
    if (!tyn_renderer_draw(r, &err) || !tyn_renderer_read(r, &img, &err)) fail_msg("%s", err.msg);
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    tyn_renderer_destroy(r);
    float *out = malloc(sizeof(float) * 4 * W * H);
    for (int i = 0; i < W * H; i++) {
        memcpy(out + 4 * i, img.data + 3 * i, 3 * sizeof(float));
        out[4 * i + 3] = 1;
    }
    tyn_image_release(&img);
    return out;
}

static void an_engines_cube_maps_cast_the_shadows(void **state)
{
    (void)state;
    tyn_scene with, floor_only;
    tyn_error err;
    parse_casters(true, &with);
    parse_casters(false, &floor_only);
    float *own = map_image(&with, NULL, false), *open = map_image(&floor_only, NULL, false);
    double far_off = rel_l1(open, own);
    for (int depth = 0; depth < 2; depth++) {
        GLuint maps[2];
        for (int li = 0; li < 2; li++) maps[li] = engine_cube_map(&with, with.lights[li].position, 128, depth, 0.05f, 100.0f);
        float *got = map_image(&with, maps, depth);
        double e = rel_l1(got, own);
        print_message("  the engine's %s maps: rel L1 %.2e from tyndall's own (the floor alone's: %.2e)\n",
                      depth ? "depth" : "distance", e, far_off);
        assert_true(e <= 1e-4 && far_off > 10 * e);
        free(got);
        glDeleteTextures(2, maps);
    }
    /* refused: a 2D texture; NULL: tyndall's own maps again */
    tyn_renderer_desc rd = {.width = W, .height = H, .no_iss = true, .shadows = TYN_SHADOWS_MAP};
    tyn_renderer *r = tyn_renderer_create(&with, &rd, &err);
    if (!r) fail_msg("%s", err.msg);
    GLuint flat;
    glCreateTextures(GL_TEXTURE_2D, 1, &flat);
    glTextureStorage2D(flat, 1, GL_R32F, 8, 8);
    tyn_light_shadow_map m = {.texture = flat, .far_plane = 10};
    assert_false(tyn_renderer_set_light_shadow_map(r, 0, &m, &err));
    print_message("  a 2D texture: %s\n", err.msg);
    assert_non_null(strstr(err.msg, "GL_TEXTURE_CUBE_MAP"));
    assert_false(tyn_renderer_set_light_shadow_map(r, 5, &m, &err));
    assert_true(tyn_renderer_set_light_shadow_map(r, 0, NULL, &err));
    glDeleteTextures(1, &flat);
    tyn_renderer_destroy(r);
    free(own);
    free(open);
    tyn_scene_release(&with);
    tyn_scene_release(&floor_only);
}

/* A caster that moves (an instance, or a scene object) has only its own volumes built
 * again, for every light, and the image is bit for bit that of a renderer that built them
 * all; a light that moves rebuilds its own volumes of every caster. */
static void a_moving_caster_rebuilds_only_its_own_volumes(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_error err;
    parse_casters(true, &s); /* the floor and a box; two lights */
    const tyn_object *box = &s.objects[1];
    float model[16], moved[16];
    tyn_transform t = box->transform;
    t.translate[0] += 1.2f;
    tyn_transform_matrix(&t, model);
    t.translate[2] -= 0.7f;
    t.rotate_deg[1] -= 40;
    tyn_transform_matrix(&t, moved);
    tyn_mesh_data md = {.positions = box->mesh.positions, .stride = 12, .num_vertices = box->mesh.num_vertices,
                        .indices = box->mesh.indices, .index_size = 4, .num_indices = 3 * box->mesh.num_triangles};
    tyn_renderer_desc rd = {.width = W, .height = H};
    tyn_renderer *r = tyn_renderer_create(&s, &rd, &err);
    if (!r) fail_msg("%s", err.msg);
    int mesh = tyn_renderer_add_mesh(r, &md, &err), inst = tyn_renderer_add_instance(r, mesh, model, &err);
    if (mesh < 0 || inst < 0) fail_msg("%s", err.msg);
    tyn_image img, fresh_img;
    int built[5];
    /* 0: the first draw; 1: nothing moved; 2: the instance moved; 3: the scene's box moved; 4: light 0 moved */
    for (int step = 0; step < 5; step++) {
        if (step == 2 && !tyn_renderer_set_instance(r, inst, moved, &err)) fail_msg("%s", err.msg);
        tyn_transform bt = box->transform;
        bt.translate[1] += 0.2f;
        if (step == 3 && !tyn_renderer_set_transform(r, 1, &bt, &err)) fail_msg("%s", err.msg);
        if (step == 4) {
            tyn_light l = *tyn_renderer_light(r, 0);
            l.position[0] += 0.3f;
            if (!tyn_renderer_set_light(r, 0, &l, &err)) fail_msg("%s", err.msg);
        }
        if (!tyn_renderer_draw(r, &err)) fail_msg("%s", err.msg);
        built[step] = tyn_renderer_timing(r).caster_volumes_rebuilt;
        if (step == 2) { /* against a renderer that builds every volume at this state */
            if (!tyn_renderer_read(r, &img, &err)) fail_msg("%s", err.msg);
            tyn_renderer *fresh = tyn_renderer_create(&s, &rd, &err);
            if (!fresh) fail_msg("%s", err.msg);
            int m2 = tyn_renderer_add_mesh(fresh, &md, &err);
            if (m2 < 0 || tyn_renderer_add_instance(fresh, m2, moved, &err) < 0) fail_msg("%s", err.msg);
            if (!tyn_renderer_draw(fresh, &err) || !tyn_renderer_read(fresh, &fresh_img, &err)) fail_msg("%s", err.msg);
            assert_int_equal(tyn_renderer_timing(fresh).caster_volumes_rebuilt, 6);
            assert_memory_equal(img.data, fresh_img.data, sizeof(float) * 3 * W * H);
            tyn_image_release(&img);
            tyn_image_release(&fresh_img);
            tyn_renderer_destroy(fresh);
        }
    }
    print_message("  (light, caster) volumes built: first draw %d, nothing moved %d, the instance moved %d (bit for bit "
                  "a full rebuild), the scene's box moved %d, light 0 moved %d\n", built[0], built[1], built[2], built[3],
                  built[4]);
    assert_int_equal(built[0], 6); /* 2 lights x 3 casters */
    assert_int_equal(built[1], 0);
    assert_int_equal(built[2], 2); /* the instance's, of each light */
    assert_int_equal(built[3], 2);
    assert_int_equal(built[4], 3); /* light 0's, of each caster */
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* the caller's split framebuffer: colour and depth 2W x H side by side, and the views
 * drawn into it */
typedef struct split_fb { GLuint color, depth, fbo; tyn_view v[2]; } split_fb;

static void split_fb_create(split_fb *sp)
{
    memset(sp, 0, sizeof *sp);
    glCreateTextures(GL_TEXTURE_2D, 1, &sp->color);
    glTextureStorage2D(sp->color, 1, GL_RGBA32F, 2 * W, H);
    glCreateTextures(GL_TEXTURE_2D, 1, &sp->depth);
    glTextureStorage2D(sp->depth, 1, GL_DEPTH_COMPONENT32F, 2 * W, H);
    glCreateFramebuffers(1, &sp->fbo);
    glNamedFramebufferTexture(sp->fbo, GL_COLOR_ATTACHMENT0, sp->color, 0);
    glNamedFramebufferTexture(sp->fbo, GL_DEPTH_ATTACHMENT, sp->depth, 0);
}

static void split_fb_destroy(split_fb *sp)
{
    glDeleteFramebuffers(1, &sp->fbo);
    glDeleteTextures(1, &sp->color);
    glDeleteTextures(1, &sp->depth);
}

static float *split_read(const split_fb *sp)
{
    float *p = malloc(sizeof(float) * 4 * 2 * W * H);
    glGetTextureImage(sp->color, 0, GL_RGBA, GL_FLOAT, (GLsizei)(sizeof(float) * 4 * 2 * W * H), p);
    return p;
}

/* two eyes 0.3 m apart, side by side in one 2W x H framebuffer with one depth texture:
 * each half is the image of its view alone (nothing doubled, nothing leaking across) */
static void two_views_side_by_side_are_each_the_view_alone(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_error err;
    parse(wall_json, &s);
    tyn_renderer *r = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = W, .height = H}, &err);
    if (!r) fail_msg("%s", err.msg);
    split_fb sp;
    split_fb_create(&sp);
    GLuint depth = sp.depth, fbo = sp.fbo;
    caller c;
    caller_create(&c, &s, GL_DEPTH_COMPONENT32F, wall(), 12);
    float *alone[2];
    tyn_view eyes[2];
    for (int e = 0; e < 2; e++) {
        tyn_camera cam = s.camera;
        cam.position[0] += e ? 0.15f : -0.15f;
        cam.target[0] += e ? 0.15f : -0.15f;
        tyn_view v = {.viewport = {0, 0, W, H}, .depth_zero_to_one = true, .depth_texture = c.depth, .framebuffer = c.fbo};
        camera_view(&cam, v.view);
        camera_proj(&cam, true, true, 0, 0, v.proj);
        float VP[16];
        mul(v.proj, v.view, VP);
        caller_draw(&c, VP, true, true, bg, surf);
        if (!tyn_renderer_composite_view(r, &v, &err)) fail_msg("%s", err.msg);
        alone[e] = read_color(c.color);
        /* the same eye into its half of the split framebuffer */
        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        glViewport(e * W, 0, W, H);
        glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
        glEnable(GL_DEPTH_TEST);
        glEnable(GL_SCISSOR_TEST);
        glScissor(e * W, 0, W, H);
        glDepthFunc(GL_GREATER);
        glClearColor(bg[0], bg[1], bg[2], 1);
        glClearDepth(0.0);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        caller_geometry(&c, VP, surf);
        glDisable(GL_SCISSOR_TEST);
        glDisable(GL_DEPTH_TEST);
        glDepthFunc(GL_LESS);
        glClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        eyes[e] = v;
        eyes[e].viewport[0] = e * W;
        eyes[e].depth_texture = depth;
        eyes[e].framebuffer = fbo;
    }
    for (int e = 0; e < 2; e++)
        if (!tyn_renderer_composite_view(r, &eyes[e], &err)) fail_msg("%s", err.msg);
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    float *split = split_read(&sp);
    double worst = 0;
    for (int e = 0; e < 2; e++)
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++)
                for (int ch = 0; ch < 3; ch++)
                    worst = fmax(worst, fabs(split[4 * ((size_t)y * 2 * W + e * W + x) + ch] - alone[e][4 * ((size_t)y * W + x) + ch]));
    double eyes_differ = rel_l1(alone[0], alone[1]);
    print_message("  split screen: each half within %.2e of its view alone (the eyes differ by %.2e)\n", worst, eyes_differ);
    assert_true(worst < 1e-6);
    assert_true(eyes_differ > 1e-3);
    free(split);
    free(alone[0]);
    free(alone[1]);
    caller_destroy(&c);
    split_fb_destroy(&sp);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* ---- the caller's surfaces: its own lighting, normals and albedo ---- */

/* A floor and a back wall (planes, nothing between them and the lights, so no surface
 * is shadowed) of albedo 0.6 in gl-api's medium and lights: the caller lights them itself
 * (Lambert, e^{-k l} to each light, which is the whole direct light here) into its
 * colour, and writes their normals and albedo into two more targets */
static const char *lit_json =
    "{\"camera\": {\"position\": [0, 2, 6], \"target\": [0, 0.5, 0], \"fov_y\": 50},"
    " \"image\": {\"width\": 64, \"height\": 48},"
    " \"medium\": {\"extinction\": 0.2, \"albedo\": 0.8, \"phase\": {\"type\": \"henyey-greenstein\", \"g\": 0.3},"
    " \"ambient\": 0.003},"
    " \"lights\": [{\"position\": [-1, 2.5, 0], \"intensity\": [20, 15, 10]},"
    "  {\"position\": [1.5, 1.5, -1], \"intensity\": [5, 10, 20]}],"
    " \"materials\": [{\"name\": \"matte\", \"diffuse\": 0.6, \"specular\": 0}],"
    " \"objects\": [{\"type\": \"plane\", \"size\": 20, \"material\": \"matte\"},"
    "  {\"type\": \"plane\", \"size\": 20, \"material\": \"matte\", \"rotate_deg\": [90, 0, 0], \"translate\": [0, 0, -3]}]}";

static const char *lit_vs = "#version 450 core\n"
                            "layout(location = 0) in vec3 aPos; uniform mat4 uViewProj; out vec3 vPos;\n"
                            "void main() { vPos = aPos; gl_Position = uViewProj * vec4(aPos, 1.0); }\n";
static const char *lit_fs =
    "#version 450 core\n"
    "in vec3 vPos; uniform vec3 uEye, uL[2], uI[2]; uniform float uK, uRho; uniform bool uUnsigned;\n"
    "layout(location = 0) out vec4 oColor; layout(location = 1) out vec4 oNormal; layout(location = 2) out vec4 oAlbedo;\n"
    "void main() {\n"
    "    vec3 n = normalize(cross(dFdx(vPos), dFdy(vPos)));\n"
    "    n = abs(n.y) > abs(n.z) ? vec3(0.0, sign(n.y), 0.0) : vec3(0.0, 0.0, sign(n.z));\n" /* the planes' exact normals */
    "    if (dot(n, uEye - vPos) < 0.0) n = -n;\n"
    "    vec3 c = vec3(0.0);\n"
    "    for (int i = 0; i < 2; i++) {\n"
    "        vec3 d = uL[i] - vPos; float l = length(d);\n"
    "        c += uRho / 3.14159265 * max(dot(n, d / l), 0.0) * uI[i] / (l * l) * exp(-uK * l);\n"
    "    }\n"
    "    oColor = vec4(c, 1.0);\n"
    "    oNormal = vec4(uUnsigned ? 0.5 * n + 0.5 : n, 0.0);\n"
    "    oAlbedo = vec4(vec3(uRho), 1.0);\n"
    "}\n";

/* the caller's lit frame of s (reversed Z, infinite far plane) and the view that hands
 * over its depth, normals (RGBA32F signed, or RGBA8 as n * 0.5 + 0.5) and albedo */
static tyn_view lit_caller_frame(caller *c, const tyn_scene *s, bool unsigned_normals, GLuint *normal, GLuint *albedo)
{
    caller_create(c, s, GL_DEPTH_COMPONENT32F, NULL, 0);
    glDeleteProgram(c->prog);
    c->prog = program(lit_vs, lit_fs);
    glCreateTextures(GL_TEXTURE_2D, 1, normal);
    glTextureStorage2D(*normal, 1, unsigned_normals ? GL_RGBA8 : GL_RGBA32F, W, H);
    glCreateTextures(GL_TEXTURE_2D, 1, albedo);
    glTextureStorage2D(*albedo, 1, GL_RGBA8, W, H);
    glNamedFramebufferTexture(c->fbo, GL_COLOR_ATTACHMENT1, *normal, 0);
    glNamedFramebufferTexture(c->fbo, GL_COLOR_ATTACHMENT2, *albedo, 0);
    static const GLenum bufs[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
    glNamedFramebufferDrawBuffers(c->fbo, 3, bufs);
    tyn_view v = {.viewport = {0, 0, W, H}, .depth_zero_to_one = true, .depth_texture = c->depth, .framebuffer = c->fbo,
                  .normal_texture = *normal, .albedo_texture = *albedo, .normal_unsigned = unsigned_normals};
    camera_view(&s->camera, v.view);
    camera_proj(&s->camera, true, true, 0, 0, v.proj);
    float VP[16];
    mul(v.proj, v.view, VP);
    glUseProgram(c->prog);
    glUniform3fv(glGetUniformLocation(c->prog, "uEye"), 1, s->camera.position);
    float L[6], I[6];
    for (int i = 0; i < 2; i++)
        for (int k = 0; k < 3; k++) {
            L[3 * i + k] = s->lights[i].position[k];
            I[3 * i + k] = s->lights[i].intensity[k];
        }
    glUniform3fv(glGetUniformLocation(c->prog, "uL"), 2, L);
    glUniform3fv(glGetUniformLocation(c->prog, "uI"), 2, I);
    glUniform1f(glGetUniformLocation(c->prog, "uK"), s->medium.extinction[0]);
    glUniform1f(glGetUniformLocation(c->prog, "uRho"), s->materials[s->objects[0].material].diffuse[0]);
    glUniform1i(glGetUniformLocation(c->prog, "uUnsigned"), unsigned_normals);
    caller_draw(c, VP, true, true, black, black); /* black: the clear colour; the program ignores uColor */
    return v;
}

/* The ISS on the caller's surfaces: the caller's own direct light, plus what
 * composite_view adds over it from the caller's depth, normals and albedo (the medium,
 * the ambient fog on the surfaces and their indirect single scattering), is the full
 * image: the reference's (unoccluded ISS, the paper's, which the GL renderer computes)
 * within 1e-3, and tyndall's own full render of the scene within 1e-4; with 8-bit
 * normals (n * 0.5 + 0.5) within 1e-2 of it. Without the normals and albedo the ISS is
 * missing (the surfaces' glow is a visible part of the image here). */
static void the_callers_surfaces_get_their_iss(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_parse_json(lit_json, strlen(lit_json), "embed-lit.json", &s, &err)) fail_msg("%s", err.msg);
    tyn_renderer *r = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = W, .height = H}, &err);
    if (!r) fail_msg("%s", err.msg);
    /* tyndall's own full render of the scene, and the reference's */
    tyn_image own, ref, got;
    if (!tyn_renderer_draw(r, &err) || !tyn_renderer_read(r, &own, &err)) fail_msg("%s", err.msg);
    tyn_ref_desc d = {.cache = tyn_test_ref_cache(), .iss = TYN_REF_ISS_UNOCCLUDED, .width = W, .height = H};
    if (!tyn_ref_render(&s, &d, &ref, NULL, &err)) fail_msg("%s", err.msg);
    /* u 0: signed RGBA32F normals; 1: RGBA8 normals as n * 0.5 + 0.5; 2: the same frame
     * without the surfaces' textures */
    double e_own[2] = {0, 0}, e_ref = 0, e_none = 0;
    for (int u = 0; u < 3; u++) {
        caller c;
        GLuint normal, albedo;
        tyn_view v = lit_caller_frame(&c, &s, u == 1, &normal, &albedo);
        if (u == 2) v.normal_texture = v.albedo_texture = 0;
        if (!tyn_renderer_composite_view(r, &v, &err)) fail_msg("%s", err.msg);
        float *rgba = read_color(c.color);
        to_image(rgba, &got);
        free(rgba);
        tyn_image_metrics m;
        if (!tyn_image_compare(&got, u == 2 ? &ref : &own, &m, &err)) fail_msg("%s", err.msg);
        if (u < 2) e_own[u] = m.rel_l1;
        else e_none = m.rel_l1;
        if (u == 0) {
            bool ok = tyn_test_expect_image("embed caller surfaces", &got, &ref, 1e-3, 0.01, &m);
            e_ref = m.rel_l1;
            if (!ok) fail_msg("the caller's surfaces with tyndall's ISS: %.3g relative L1 against the reference", e_ref);
        }
        tyn_image_release(&got);
        glDeleteTextures(1, &normal);
        glDeleteTextures(1, &albedo);
        caller_destroy(&c);
    }
    print_message("caller's surfaces: %.3g against the reference, %.3g / %.3g (8-bit normals) against tyndall's own; "
                  "without them %.3g\n", e_ref, e_own[0], e_own[1], e_none);
    assert_true(e_own[0] <= 1e-4);
    assert_true(e_own[1] <= 1e-2);
    assert_true(e_none > 10 * e_ref && e_none > 1e-3); /* the ISS is a part of this image worth testing */
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    tyn_image_release(&own);
    tyn_image_release(&ref);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
}

/* The occluded ISS on the caller's surfaces (tyn_renderer_desc.iss = TYN_ISS_OCCLUDED:
 * the probes read the caller's depth, normals and albedo from the G-buffer as they read
 * tyndall's own): the caller's lit frame plus composite_view is tyndall's own full
 * occluded render within 1e-4 (the wall hides the fog behind it from the floor's
 * backward rays: the unoccluded image is about 1e-3 from it, more than 100 times the
 * composite's difference) */
static void the_callers_surfaces_get_the_occluded_iss(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_parse_json(lit_json, strlen(lit_json), "embed-lit.json", &s, &err)) fail_msg("%s", err.msg);
    tyn_image own, got[2];
    for (int k = 0; k < 2; k++) { /* k 0: occluded, 1: the paper's unoccluded */
        tyn_renderer_desc rd = {.width = W, .height = H, .iss = k == 0 ? TYN_ISS_OCCLUDED : TYN_ISS_UNOCCLUDED};
        tyn_renderer *r = tyn_renderer_create(&s, &rd, &err);
        if (!r) fail_msg("%s", err.msg);
        if (k == 0 && (!tyn_renderer_draw(r, &err) || !tyn_renderer_read(r, &own, &err))) fail_msg("%s", err.msg);
        caller c;
        GLuint normal, albedo;
        tyn_view v = lit_caller_frame(&c, &s, false, &normal, &albedo);
        if (!tyn_renderer_composite_view(r, &v, &err)) fail_msg("%s", err.msg);
        float *rgba = read_color(c.color);
        to_image(rgba, &got[k]);
        free(rgba);
        assert_int_equal(tyn_renderer_gl_errors(r), 0);
        glDeleteTextures(1, &normal);
        glDeleteTextures(1, &albedo);
        caller_destroy(&c);
        tyn_renderer_destroy(r);
    }
    tyn_image_metrics m;
    bool ok = tyn_test_expect_image("embed caller surfaces, iss occluded", &got[0], &own, 1e-4, 0.001, &m);
    double e_own = m.rel_l1;
    if (!tyn_image_compare(&got[1], &own, &m, &err)) fail_msg("%s", err.msg);
    print_message("caller's surfaces, occluded ISS: %.3g against tyndall's own; the unoccluded %.3g from it\n", e_own,
                  m.rel_l1);
    assert_true(ok);
    assert_true(m.rel_l1 > 100 * e_own && m.rel_l1 > 5e-4);
    for (int k = 0; k < 2; k++) tyn_image_release(&got[k]);
    tyn_image_release(&own);
    tyn_scene_release(&s);
}

/* the caller's frame of two views of different sizes into sp: A at (0, 0, W x H), B at
 * (W, 0, W/2 x H/2), each drawn with its own matrices */
static void split_draw(split_fb *sp, caller *c, const tyn_scene *s)
{
    glBindFramebuffer(GL_FRAMEBUFFER, sp->fbo);
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glClearColor(bg[0], bg[1], bg[2], 1);
    glClearDepth(0.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    for (int e = 0; e < 2; e++) {
        tyn_camera cam = s->camera;
        cam.position[0] += e ? 0.6f : -0.2f;
        tyn_view *v = &sp->v[e];
        *v = (tyn_view){.viewport = {e * W, 0, e ? W / 2 : W, e ? H / 2 : H}, .depth_zero_to_one = true,
                        .depth_texture = sp->depth, .framebuffer = sp->fbo};
        camera_view(&cam, v->view);
        camera_proj(&cam, true, true, 0, 0, v->proj); /* the aspect W / H: both views have it */
        float VP[16];
        mul(v->proj, v->view, VP);
        glViewport(v->viewport[0], v->viewport[1], v->viewport[2], v->viewport[3]);
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_GREATER);
        caller_geometry(c, VP, surf);
        glDisable(GL_DEPTH_TEST);
        glDepthFunc(GL_LESS);
    }
    glClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}


/* Views of different sizes take turns in one renderer: each size's state is kept for its
 * next turn (the float target's name stays), the frames repeat bit for bit, and each
 * view is what a renderer made at its size gives. */
static void views_of_different_sizes_take_turns(void **state)
{
    (void)state;
    tyn_scene s;
    tyn_error err;
    parse(wall_json, &s);
    tyn_renderer *r = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = W, .height = H}, &err);
    tyn_renderer *ra = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = W, .height = H}, &err);
    tyn_renderer *rb = tyn_renderer_create(&s, &(tyn_renderer_desc){.width = W / 2, .height = H / 2}, &err);
    if (!r || !ra || !rb) fail_msg("%s", err.msg);
    split_fb sp;
    split_fb_create(&sp);
    caller c;
    caller_create(&c, &s, GL_DEPTH_COMPONENT32F, wall(), 12);
    float *frame[3];
    unsigned target[2][2];
    for (int k = 0; k < 3; k++) { /* frames 0 and 1 by r; 2 by one renderer per size */
        split_draw(&sp, &c, &s);
        for (int e = 0; e < 2; e++) {
            tyn_renderer *x = k < 2 ? r : e ? rb : ra;
            if (!tyn_renderer_composite_view(x, &sp.v[e], &err)) fail_msg("%s", err.msg);
            if (k < 2) target[k][e] = tyn_renderer_texture(r);
        }
        frame[k] = split_read(&sp);
    }
    double vs_own = 0, views_differ = 0;
    for (size_t i = 0; i < 4 * 2 * (size_t)W * H; i++) vs_own = fmax(vs_own, fabs(frame[0][i] - frame[2][i]));
    for (int y = 0; y < H / 2; y++)
        for (int x = 0; x < W / 2; x++)
            views_differ += fabs(frame[0][4 * ((size_t)y * 2 * W + x)] - frame[0][4 * ((size_t)y * 2 * W + W + x)]);
    print_message("  views %dx%d and %dx%d in one renderer: the second frame %s the first, each view within %.2e of a "
                  "renderer of its size; the float target kept per size (%s)\n", W, H, W / 2, H / 2,
                  memcmp(frame[0], frame[1], sizeof(float) * 4 * 2 * W * H) ? "DIFFERS from" : "bit for bit", vs_own,
                  target[0][0] == target[1][0] && target[0][1] == target[1][1] && target[0][0] != target[0][1] ? "yes" : "NO");
    assert_memory_equal(frame[0], frame[1], sizeof(float) * 4 * 2 * W * H);
    assert_true(vs_own < 1e-6);
    assert_true(views_differ > 0);
    assert_true(target[0][0] == target[1][0] && target[0][1] == target[1][1] && target[0][0] != target[0][1]);
    /* a resize releases the kept sizes; the renderer then draws at its new size alone */
    if (!tyn_renderer_resize(r, W, H, &err)) fail_msg("%s", err.msg);
    assert_int_equal(tyn_renderer_gl_errors(r), 0);
    for (int k = 0; k < 3; k++) free(frame[k]);
    caller_destroy(&c);
    split_fb_destroy(&sp);
    tyn_renderer_destroy(r);
    tyn_renderer_destroy(ra);
    tyn_renderer_destroy(rb);
    tyn_scene_release(&s);
}

/* The effect alone (tyn_renderer_create_effect): the medium, the phase and the lights in
 * a desc, the casters as instances, no scene to keep: bit for bit the renderer of the
 * same JSON scene over the same caller frame; bad descs are refused with a message. */
static void an_effect_without_a_scene_is_the_scenes_renderer(void **state)
{
    (void)state;
    tyn_scene with;
    tyn_error err;
    parse_casters(true, &with); /* the floor and a box; two lights; HG 0.3 */
    tyn_renderer_desc rd = {.width = W, .height = H};
    tyn_renderer *a = tyn_renderer_create(&with, &rd, &err);
    if (!a) fail_msg("%s", err.msg);
    tyn_effect_desc ed = {.width = W, .height = H, .medium = &with.medium,
                          .phase = {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.3},
                          .lights = with.lights, .num_lights = with.num_lights};
    tyn_renderer *e = tyn_renderer_create_effect(&ed, &err);
    if (!e) fail_msg("%s", err.msg);
    for (int i = 0; i < with.num_objects; i++) { /* the scene's objects as the engine's casters */
        const tyn_mesh *m = &with.objects[i].mesh;
        float model[16];
        tyn_transform_matrix(&with.objects[i].transform, model);
        int mesh = tyn_renderer_add_mesh(e, &(tyn_mesh_data){.positions = m->positions, .stride = 12,
                                                              .num_vertices = m->num_vertices, .indices = m->indices,
                                                              .index_size = 4, .num_indices = 3 * m->num_triangles}, &err);
        if (mesh < 0 || tyn_renderer_add_instance(e, mesh, model, &err) < 0) fail_msg("%s", err.msg);
    }
    caller c;
    caller_create(&c, &with, GL_DEPTH_COMPONENT32F, NULL, 0);
    float *want = over_caller(a, &with, &c), *got = over_caller(e, &with, &c);
    print_message("  the effect from a desc: %s the scene's renderer (rel L1 %.2e)\n",
                  memcmp(got, want, sizeof(float) * 4 * W * H) ? "NOT" : "bit for bit", rel_l1(got, want));
    assert_memory_equal(got, want, sizeof(float) * 4 * W * H);
    /* each light's reach over the caller's frame (docs/light-reach.md): every pixel within
     * lights x cutoff of the exact effect, and not the same image */
    double mean = 0;
    for (int i = 0; i < W * H; i++)
        for (int k = 0; k < 3; k++) mean += got[4 * i + k] / (3.0 * W * H);
    float cutoff = (float)(3 * mean);
    if (!tyn_renderer_set_radiance_cutoff(e, cutoff, &err)) fail_msg("%s", err.msg);
    float *cut = over_caller(e, &with, &c);
    double most = 0, l1 = 0;
    for (int i = 0; i < W * H; i++)
        for (int k = 0; k < 3; k++) {
            double dv = fabs((double)cut[4 * i + k] - got[4 * i + k]);
            most = fmax(most, dv);
            l1 += dv;
        }
    print_message("  the effect with a cutoff %.3g: at most %.3g off at a pixel (%d lights), %.3g in all\n", (double)cutoff,
                  most, with.num_lights, l1);
    assert_true(most <= with.num_lights * (double)cutoff + 1e-6 && l1 > 0);
    assert_false(tyn_renderer_set_radiance_cutoff(e, -1, &err));
    assert_non_null(strstr(err.msg, "radiance_cutoff"));
    assert_false(tyn_renderer_set_radiance_cutoff(e, NAN, &err));
    free(cut);
    free(want);
    free(got);
    /* bad descs */
    tyn_light bad_light = with.lights[0];
    bad_light.position[1] = NAN;
    tyn_medium bad_medium = with.medium;
    bad_medium.extinction[0] = -1;
    struct { tyn_effect_desc d; const char *text; } bad[] = {
        {{.width = W, .height = H}, "effect: medium"},
        {{.width = W, .height = H, .medium = &with.medium, .num_lights = 2}, "effect: lights: expected"},
        {{.width = W, .height = H, .medium = &with.medium, .lights = &bad_light, .num_lights = 1}, "position"},
        {{.width = W, .height = H, .medium = &bad_medium}, "extinction"},
        {{.width = 0, .height = H, .medium = &with.medium}, "width"},
        {{.width = W, .height = H, .medium = &with.medium, .phase = {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 2}}, "g"},
        {{.width = W, .height = H, .medium = &with.medium, .options = {.radiance_cutoff = -1}}, "radiance_cutoff"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        err.msg[0] = 0;
        tyn_renderer *x = tyn_renderer_create_effect(&bad[i].d, &err);
        if (x) fail_msg("bad effect desc %zu accepted", i);
        print_message("  refused: %s\n", err.msg);
        if (!strstr(err.msg, bad[i].text)) fail_msg("expected '%s' in '%s'", bad[i].text, err.msg);
    }
    assert_null(tyn_renderer_create_effect(NULL, &err));
    caller_destroy(&c);
    tyn_renderer_destroy(a);
    tyn_renderer_destroy(e);
    tyn_scene_release(&with);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_callers_depth_gives_tyndalls_composite),
        cmocka_unit_test(a_downsampled_view_is_the_reference_within_its_bounds),
        cmocka_unit_test(an_object_only_the_caller_draws_hides_the_glow),
        cmocka_unit_test(a_jittered_projection_is_the_reference_offset),
        cmocka_unit_test(the_maximum_fog_distance_ends_the_rays),
        cmocka_unit_test(bad_views_are_refused_and_draw_nothing),
        cmocka_unit_test(a_resized_renderer_is_one_made_at_that_size),
        cmocka_unit_test(casters_from_vertex_arrays_are_the_scenes_objects),
        cmocka_unit_test(two_views_side_by_side_are_each_the_view_alone),
        cmocka_unit_test(the_callers_surfaces_get_their_iss),
        cmocka_unit_test(the_callers_surfaces_get_the_occluded_iss),
        cmocka_unit_test(a_moving_caster_rebuilds_only_its_own_volumes),
        cmocka_unit_test(an_engines_cube_maps_cast_the_shadows),
        cmocka_unit_test(views_of_different_sizes_take_turns),
        cmocka_unit_test(an_effect_without_a_scene_is_the_scenes_renderer),
    };
    tyn_test_filter_from_env();
    return cmocka_run_group_tests(tests, tyn_test_gl_setup, tyn_test_gl_teardown);
}
