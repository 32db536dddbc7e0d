/* Soak: the GL renderer for many frames of a changing scene must not grow.
 *
 * Claim: over N frames (default 10,000) of tests/scenes/gl-orbit.json at 48x32, with the
 * animation running, a caster moving and turning, the medium's extinction and albedo
 * changing, 0 to 3 extra lights added and removed, every mode in turn (full, scatter,
 * classic, and every 16th frame ray marching or froxels; ISS on and off; the first
 * 96 frames through every combination, so that every light-pass variant, linked on
 * first use, is there by frame 100), the phase function rebuilt
 * every 100 frames, composite and present into a caller's framebuffer every 10th, and the
 * renderer resized between 48x32 and 40x26 every 10th (1,000 resizes in 10,000 frames),
 * a caster from a vertex array moved every frame (tyn_renderer_set_instance: 10,000
 * instance updates) and removed and added again every 25th:
 * - no GL error is reported and every call succeeds;
 * - no pixel is NaN or infinite;
 * - after the first 100 frames the number of live GL objects (buffers, textures,
 *   framebuffers, renderbuffers, vertex arrays, programs, shaders, queries) never
 *   exceeds its count at frame 100, and resident memory over the second half of the run
 *   stays within SLACK_KIB of its highest value over the first half (from frame 100):
 *   allocators and llvmpipe settle within a few MiB early and then stay there, while a
 *   leak grows with the frames (one 48x32 float image per frame would be 90 MiB by the
 *   end of the second half; 1 KiB per frame, 5 MiB). Memory is judged in runs of
 *   MEMORY_FRAMES frames or more (the short run in make test only reports it).
 * Prints the figures. usage: soak [FRAMES]  (make soak runs 10,000; ctest runs 300) */
#include <epoxy/gl.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "tyndall/gl.h"

enum { W = 48, H = 32, SETTLE = 100, SLACK_KIB = 2048, MEMORY_FRAMES = 2000, MAX_NAME = 4096 };

static long rss_kib(void)
{
    FILE *f = fopen("/proc/self/statm", "r");
    long pages = 0, resident = 0;
    if (f) {
        if (fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
        fclose(f);
    }
    return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

typedef struct gl_counts { int n[8]; } gl_counts;
static const char *const kinds[8] = {"buffers", "textures", "framebuffers", "renderbuffers", "vertex arrays",
                                     "programs", "shaders", "queries"};

static gl_counts count_objects(void)
{
    gl_counts c = {{0}};
    for (GLuint i = 1; i < MAX_NAME; i++) {
        c.n[0] += glIsBuffer(i) == GL_TRUE;
        c.n[1] += glIsTexture(i) == GL_TRUE;
        c.n[2] += glIsFramebuffer(i) == GL_TRUE;
        c.n[3] += glIsRenderbuffer(i) == GL_TRUE;
        c.n[4] += glIsVertexArray(i) == GL_TRUE;
        c.n[5] += glIsProgram(i) == GL_TRUE;
        c.n[6] += glIsShader(i) == GL_TRUE;
        c.n[7] += glIsQuery(i) == GL_TRUE;
    }
    return c;
}

static int total(const gl_counts *c)
{
    int t = 0;
    for (int i = 0; i < 8; i++) t += c->n[i];
    return t;
}

static int fail(const char *what, int frame, const char *msg)
{
    fprintf(stderr, "soak: FAIL at frame %d: %s%s%s\n", frame, what, msg ? ": " : "", msg ? msg : "");
    return 1;
}

int main(int argc, char **argv)
{
    int frames = argc > 1 ? atoi(argv[1]) : 10000;
    if (frames <= SETTLE) {
        fprintf(stderr, "usage: soak [FRAMES > %d]\n", SETTLE);
        return 2;
    }
    tyn_error err;
    tyn_gl_headless *gl = tyn_gl_headless_create(&err);
    if (!gl) { fprintf(stderr, "soak: %s\n", err.msg); return 1; }
    tyn_scene s;
    if (!tyn_scene_load(TYN_TEST_SOURCE_DIR "/tests/scenes/gl-orbit.json", &s, &err)) {
        fprintf(stderr, "soak: %s\n", err.msg);
        return 1;
    }
    tyn_renderer_desc d = {.width = W, .height = H, .baseline = {.march_steps = 8, .froxels = {12, 8, 8}, .shadow_map_size = 32}};
    tyn_renderer *r = tyn_renderer_create(&s, &d, &err);
    if (!r) { fprintf(stderr, "soak: %s\n", err.msg); return 1; }
    /* a caster from the caller's vertex array: a tetrahedron, interleaved with a colour */
    static const float tet[4][6] = {{0, 1.2f, 0, 1, 0, 0}, {-0.3f, 0.6f, -0.3f, 0, 1, 0}, {0.3f, 0.6f, -0.3f, 0, 0, 1},
                                    {0, 0.6f, 0.35f, 1, 1, 1}};
    static const uint16_t tet_idx[12] = {0, 1, 2, 0, 2, 3, 0, 3, 1, 1, 3, 2};
    int tet_mesh = tyn_renderer_add_mesh(r, &(tyn_mesh_data){.positions = tet, .stride = sizeof tet[0], .num_vertices = 4,
                                                              .indices = tet_idx, .index_size = 2, .num_indices = 12}, &err);
    float model[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.8f, 0, 0, 1};
    int tet_inst = tet_mesh < 0 ? -1 : tyn_renderer_add_instance(r, tet_mesh, model, &err);
    if (tet_inst < 0) { fprintf(stderr, "soak: %s\n", err.msg); return 1; }
    /* the caller's framebuffer for present and composite */
    GLuint tex, fbo;
    glCreateTextures(GL_TEXTURE_2D, 1, &tex);
    glTextureStorage2D(tex, 1, GL_RGBA32F, W, H);
    glCreateFramebuffers(1, &fbo);
    glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT0, tex, 0);

    static const tyn_render_mode modes[3] = {TYN_MODE_FULL, TYN_MODE_SCATTER, TYN_MODE_CLASSIC};
    tyn_image img = {0};
    gl_counts at_settle = {{0}}, worst = {{0}};
    long rss_settle = 0, rss_first_half = 0, rss_second_half = 0, non_finite = 0;
    double t_start = 0;
    int rc = 0;
    for (int f = 0; f < frames && !rc; f++) {
        float t = 0.02f * (float)f;
        tyn_renderer_set_time(r, t);
        tyn_render_mode mode = modes[f % 3];
        if (f % 16 == 5) mode = (f / 16) % 2 ? TYN_MODE_RAYMARCH : TYN_MODE_FROXEL;
        /* the first 96 frames go through every mode x ISS x composite once or more, so
         * that every light-pass variant (programs linked on first use) exists by frame
         * 100; then a pattern that mixes them differently */
        bool settling = f < 96, no_iss = settling ? (f / 3) % 2 : f % 7 == 0;
        bool composite = settling ? (f / 6) % 2 : f % 10 == 3;
        tyn_renderer_set_mode(r, mode, no_iss);
        tyn_transform tr = {{0.3f * sinf(t), 0, 0.2f * cosf(0.7f * t)}, {0, 40.0f * t, 0}, {1, 1 + 0.3f * sinf(t), 1}};
        if (!tyn_renderer_set_transform(r, 1, &tr, &err)) { rc = fail("set_transform", f, err.msg); break; }
        tyn_medium m = s.medium;
        for (int c = 0; c < 3; c++) {
            m.extinction[c] = 0.05 + 0.3 * (0.5 + 0.5 * sin(0.37 * t + c));
            m.albedo[c] = 0.5 + 0.45 * sin(0.23 * t + 2 * c) * sin(0.23 * t + 2 * c);
        }
        if (!tyn_renderer_set_medium(r, f % 97 == 13 ? NULL : &m, &err)) { rc = fail("set_medium", f, err.msg); break; }
        int extra = (f / 5) % 4; /* every variation comes round within the first 100 frames */
        for (int k = 0; k < extra; k++) {
            tyn_light l = {.type = TYN_LIGHT_POINT,
                           .position = {1.5f * cosf(t + k), 1.0f + 0.5f * k, 1.5f * sinf(t + k)},
                           .intensity = {5.0f + k, 8, 10}};
            if (tyn_renderer_add_light(r, &l, &err) < 0) { rc = fail("add_light", f, err.msg); break; }
        }
        if (extra > 1 && !tyn_renderer_remove_light(r, 1, &err)) { rc = fail("remove_light", f, err.msg); break; }
        if (f % 100 == 50) {
            tyn_phase_desc ph = (f / 100) % 2 ? (tyn_phase_desc){.type = TYN_PHASE_MIE_HAZY}
                                              : (tyn_phase_desc){.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.5};
            if (!tyn_renderer_set_phase(r, &ph, &err)) { rc = fail("set_phase", f, err.msg); break; }
        }
        model[12] = 0.8f * cosf(1.3f * t);
        model[14] = 0.8f * sinf(1.3f * t);
        if (!tyn_renderer_set_instance(r, tet_inst, model, &err)) { rc = fail("set_instance", f, err.msg); break; }
        if (f % 25 == 11) {
            if (!tyn_renderer_remove_instance(r, tet_inst, &err) || (tet_inst = tyn_renderer_add_instance(r, tet_mesh, model, &err)) < 0) {
                rc = fail("instance remove/add", f, err.msg);
                break;
            }
        }
        if (f % 10 == 7) {
            bool small = tyn_renderer_width(r) == W;
            if (!tyn_renderer_resize(r, small ? W - 8 : W, small ? H - 6 : H, &err)) { rc = fail("resize", f, err.msg); break; }
        }
        if (!tyn_renderer_draw(r, &err)) { rc = fail("draw", f, err.msg); break; }
        if (composite) {
            if (!tyn_renderer_present(r, fbo, 0, 0, W, H, 1.0f, true, &err)) { rc = fail("present", f, err.msg); break; }
            if (!tyn_renderer_composite(r, fbo, 0, 0, W, H, &err)) { rc = fail("composite", f, err.msg); break; }
        }
        if (!tyn_renderer_read(r, &img, &err)) { rc = fail("read", f, err.msg); break; }
        for (size_t i = 0; i < 3 * (size_t)img.width * img.height; i++) non_finite += !isfinite(img.data[i]);
        tyn_image_release(&img);
        if (non_finite) { rc = fail("non-finite pixels", f, NULL); break; }
        if (f == SETTLE) {
            at_settle = worst = count_objects();
            rss_settle = rss_first_half = rss_kib();
            t_start = (double)clock() / CLOCKS_PER_SEC;
        } else if (f > SETTLE && (f % 50 == 0 || f == frames - 1)) {
            gl_counts c = count_objects();
            long rss = rss_kib();
            long *half = 2 * f <= frames ? &rss_first_half : &rss_second_half;
            if (rss > *half) *half = rss;
            for (int i = 0; i < 8; i++) {
                if (c.n[i] > worst.n[i]) worst.n[i] = c.n[i];
                if (c.n[i] > at_settle.n[i]) {
                    char msg[128];
                    snprintf(msg, sizeof msg, "%d %s, %d at frame %d", c.n[i], kinds[i], at_settle.n[i], SETTLE);
                    rc = fail("GL objects grew", f, msg);
                }
            }
            if (f % 1000 == 0) printf("soak: frame %5d: %d GL objects, resident %ld KiB\n", f, total(&c), rss);
        }
    }
    long rss_end = rss_kib();
    double cpu = (double)clock() / CLOCKS_PER_SEC - t_start;
    printf("soak: %d frames at %dx%d on %s; GL objects at frame %d: %d (", frames, W, H, tyn_gl_renderer_string(), SETTLE,
           total(&at_settle));
    for (int i = 0; i < 8; i++) printf("%s%d %s", i ? ", " : "", at_settle.n[i], kinds[i]);
    printf("), at most %d after it; resident memory at frame %d %ld KiB, highest %ld in the first half, %ld in the "
           "second (%+ld), at the end %ld (%+ld since frame %d); non-finite pixels %ld; CPU %.1f s after frame %d\n",
           total(&worst), SETTLE, rss_settle, rss_first_half, rss_second_half, rss_second_half - rss_first_half, rss_end,
           rss_end - rss_settle, SETTLE, non_finite, cpu, SETTLE);
    if (frames < MEMORY_FRAMES)
        printf("soak: resident memory not judged: under %d frames it is still settling\n", MEMORY_FRAMES);
    else if (!rc && rss_second_half - rss_first_half > SLACK_KIB) {
        char msg[128];
        snprintf(msg, sizeof msg, "%+ld KiB from the first half's highest to the second's (slack %d KiB)",
                 rss_second_half - rss_first_half, SLACK_KIB);
        rc = fail("resident memory grew", frames - 1, msg);
    }
    glDeleteFramebuffers(1, &fbo);
    glDeleteTextures(1, &tex);
    tyn_renderer_destroy(r);
    tyn_scene_release(&s);
    tyn_gl_headless_destroy(gl);
    if (!rc) printf("soak: passed\n");
    return rc;
}
