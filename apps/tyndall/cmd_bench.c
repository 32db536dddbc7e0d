/* tyndall bench: the paper's Table I and the methods engines use instead, timed on one
 * machine in one run, each with its error against the reference renderer (docs/bench.md).
 * This file: the methods, the options, the runner; the reference images in
 * bench_cache.c, the reports in bench_report.c (bench.h). */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "bench.h"
#include "bench_engine.h"
#include "cli.h"
#include "tyndall/gl.h"
#include "tyndall/ref.h"

/* the +reach methods' radiance_cutoff: 1 % of the reference image's mean radiance, per
 * light and pixel at most (docs/light-reach.md) */
#define BENCH_CUTOFF 0.01
/* a method with history: still frames drawn before its error frame, and after the moving
 * ones for the frame they are compared with (its 10 % history then averages the jittered
 * points of 16 frames, the first one's weight down to 0.9^16 = 19 %) */
#define BENCH_CONVERGE 16
/* the reference's most pixels per image by default: a 640x360 image's; larger sizes are
 * measured on a sample (ref_sample_make: one pixel per block, every pixel of the bright
 * blocks) */
#define BENCH_REF_PIXELS (640L * 360)

const method METHODS[] = {
    {.name = "classic", .mode = TYN_MODE_CLASSIC, .no_iss = true},
    {.name = "full-no-iss", .mode = TYN_MODE_FULL, .no_iss = true},
    {.name = "full", .mode = TYN_MODE_FULL},
    {.name = "full-no-iss+reach", .mode = TYN_MODE_FULL, .no_iss = true, .cutoff = BENCH_CUTOFF},
    {.name = "full+reach", .mode = TYN_MODE_FULL, .cutoff = BENCH_CUTOFF},
    /* the ISS that sees the walls and the volumetric shadows (docs/occluded-iss.md) */
    {.name = "full+occluded", .mode = TYN_MODE_FULL, .iss = TYN_ISS_OCCLUDED},
    /* volumetric shadows from the lights' cube maps (docs/shadow-map-volumes.md) */
    {.name = "full-no-iss+map", .mode = TYN_MODE_FULL, .no_iss = true, .shadows = TYN_SHADOWS_MAP},
    {.name = "raymarch-16", .mode = TYN_MODE_RAYMARCH, .no_iss = true, .steps = 16},
    {.name = "raymarch-32", .mode = TYN_MODE_RAYMARCH, .no_iss = true, .steps = 32},
    {.name = "raymarch-64", .mode = TYN_MODE_RAYMARCH, .no_iss = true, .steps = 64},
    {.name = "raymarch-128", .mode = TYN_MODE_RAYMARCH, .no_iss = true, .steps = 128},
    /* as engines ship it: half resolution, 16 dithered steps per light (a spot's inside its
     * cone), a depth-aware blur, a bilateral upsampling */
    {.name = "raymarch-half", .mode = TYN_MODE_RAYMARCH, .no_iss = true, .steps = 16, .march_downsample = 2},
    {.name = "froxel-160x90x64", .mode = TYN_MODE_FROXEL, .no_iss = true, .fx = {160, 90, 64}},
    {.name = "froxel-240x135x64", .mode = TYN_MODE_FROXEL, .no_iss = true, .fx = {240, 135, 64}},
    /* as Godot 4, UE and HDRP ship it: 8 px tiles, 64 slices, jittered and reprojected, half floats */
    {.name = "froxel-engine", .mode = TYN_MODE_FROXEL, .no_iss = true, .fx = {0, 0, 64}, .tile = 8, .temporal = true},
    {.name = "classic+effect", .mode = TYN_MODE_CLASSIC, .no_iss = true, .effect = true, .downsample = 1},
    {.name = "classic+effect/2", .mode = TYN_MODE_CLASSIC, .no_iss = true, .effect = true, .downsample = 2,
     .twin = "classic+effect"},
    {.name = "classic+effect/4", .mode = TYN_MODE_CLASSIC, .no_iss = true, .effect = true, .downsample = 4,
     .twin = "classic+effect"},
    /* the paper's method with the engines' lever: the medium at one pixel per 2 x 2 or 4 x 4,
     * the surfaces, their shadows and ISS at every pixel (medium_downsample) */
    {.name = "full-no-iss/2", .mode = TYN_MODE_FULL, .no_iss = true, .downsample = 2, .twin = "full-no-iss"},
    {.name = "full-no-iss/4", .mode = TYN_MODE_FULL, .no_iss = true, .downsample = 4, .twin = "full-no-iss"},
    {.name = "full/2", .mode = TYN_MODE_FULL, .downsample = 2, .twin = "full"},
    /* and the pixels the upsampling cannot be trusted at drawn again at every pixel
     * (medium_refine: their low texels disagree with their depth or differ by > 10 %) */
    {.name = "full-no-iss/2+refine", .mode = TYN_MODE_FULL, .no_iss = true, .downsample = 2, .refine = 0.1f,
     .twin = "full-no-iss"},
    {.name = "full-no-iss/4+refine", .mode = TYN_MODE_FULL, .no_iss = true, .downsample = 4, .refine = 0.1f,
     .twin = "full-no-iss"},
    /* and each light's reach: every pass of each light inside its rectangle */
    {.name = "full-no-iss/4+refine+reach", .mode = TYN_MODE_FULL, .no_iss = true, .downsample = 4, .refine = 0.1f,
     .cutoff = BENCH_CUTOFF, .twin = "full-no-iss+reach"},
};
_Static_assert(sizeof METHODS / sizeof METHODS[0] == NMETHODS, "NMETHODS counts METHODS (bench.h)");

static void help(FILE *f)
{
    fprintf(f,
            "usage: tyndall bench [--quick] [--scenes A,B,..] [--sizes WxH,..] [--methods M,..]\n"
            "                     [--frames N] [--warmup N] [--reference unoccluded|occluded|no-iss]\n"
            "                     [--out DIR] [--json FILE] [--cache DIR] [--shadow-map N]\n"
            "                     [--reference-pixels N] [--threads N] [--no-plot]\n"
            "\n"
            "Times the paper's method (its Table I: classic, full without ISS, full) and the\n"
            "methods engines use instead (shadow-mapped ray marching, froxel fog) in the same\n"
            "renderer on the same scenes, and measures each one's error against the CPU\n"
            "reference renderer at the same resolution (docs/bench.md); past 640x360 the error\n"
            "is measured on a stratified sample of the pixels (--reference-pixels).\n"
            "\n"
            "Per scene, size and method: a warm-up, then N frames with every light moving on a\n"
            "0.5 m circle (volumes, silhouettes and shadow maps are redone every frame), each\n"
            "frame finished (glFinish): median, min and max wall time, the GPU passes (timer\n"
            "queries) and the CPU's steps 1 and 4. The error frame is drawn at t = 0, where\n"
            "the reference is: relative L1 and the 99th percentile of the pixels' relative\n"
            "errors (as `tyndall compare`).\n"
            "\n"
            "  --scenes A,B,..    built-in scenes or scene files (default paper-1,paper-2,paper-3,\n"
            "                     street,window,street-16; street-64 too is built in)\n"
            "  --sizes WxH,..     resolutions (default 640x360,1280x720,1920x1080)\n"
            "  --methods M,..     any of classic, full-no-iss, full, full-no-iss+reach, full+reach\n"
            "                     (each light only as far as it adds more than 1 %% of the\n"
            "                     reference's mean radiance to a pixel: radiance_cutoff),\n"
            "                     full+occluded (the ISS that sees the walls and the volumetric\n"
            "                     shadows: docs/occluded-iss.md; compare it with --reference occluded),\n"
            "                     full-no-iss+map (volumetric shadows from the lights' cube maps of\n"
            "                     --shadow-map texels per side: docs/shadow-map-volumes.md),\n"
            "                     raymarch-16, raymarch-32,\n"
            "                     raymarch-64, raymarch-128, raymarch-half (half resolution, 16\n"
            "                     dithered steps per light clipped to a spot's cone, a depth-aware\n"
            "                     blur, a bilateral upsampling: as engines ship it),\n"
            "                     froxel-160x90x64, froxel-240x135x64,\n"
            "                     froxel-engine (one froxel per 8 x 8 pixels, 64 slices, jittered\n"
            "                     injection with reprojected history, half floats: as engines ship\n"
            "                     it; its error after 16 still frames, and a moving frame against\n"
            "                     the still frames at its light positions: its ghosting),\n"
            "                     classic+effect (an engine's frame: the classic image and its own\n"
            "                     depth pass, then tyn_renderer_composite_view), classic+effect/2,\n"
            "                     classic+effect/4 (the same, the medium downsampled 2 or 4 times\n"
            "                     in each direction: tyn_view.downsample), full-no-iss/2,\n"
            "                     full-no-iss/4, full/2 (the medium's terms downsampled 2 or 4\n"
            "                     times, the surfaces, their shadows and ISS at every pixel:\n"
            "                     medium_downsample), full-no-iss/2+refine, full-no-iss/4+refine\n"
            "                     (and the pixels whose low texels disagree with their depth or\n"
            "                     differ by over 10 %% drawn again at every pixel: medium_refine),\n"
            "                     full-no-iss/4+refine+reach (and each light's reach)\n"
            "                     (default all)\n"
            );
    fprintf(f,
            "  --frames N         timed frames per method (default 30), --warmup N before (5)\n"
            "  --reference MODE   what the reference renders: unoccluded (default: indirect single\n"
            "                     scattering without occlusion of its in-scattering rays, what the\n"
            "                     surface tables approximate), occluded (the exact model; about\n"
            "                     30 min per 320x240 image on 2 cores) or no-iss\n"
            "  --reference-pixels N  the reference's most pixels per image (default 230400, a\n"
            "                     640x360 image's): past it the reference renders a sample, one\n"
            "                     pixel per s x s block (the smallest s that fits, at a place\n"
            "                     drawn per block) and every pixel of the blocks the paper's\n"
            "                     method shows bright, and the errors are estimated on it, each\n"
            "                     pixel weighted by the pixels it stands for (docs/bench.md);\n"
            "                     0: every pixel of every size\n"
            "  --cache DIR        reference images, reused when scene, size and mode match\n"
            "                     (default out/bench/cache)\n"
            "  --out DIR          bench.json, bench.md, plot-SCENE.png, crops-SCENE-WxH.png\n"
            "                     (default out/bench)\n"
            "  --json FILE        the JSON somewhere else\n"
            "  --shadow-map N     the baselines' and full-no-iss+map's cube shadow-map face size\n"
            "                     (default 1024)\n"
            "  --threads N        the reference renderer's threads (default all cores)\n"
            "  --no-plot          no gnuplot plot (it needs gnuplot on PATH)\n"
            "  --quick            smoke test: paper-1..3 at 160x90, 1 frame, no warm-up, --reference no-iss,\n"
            "                     --shadow-map 512\n"
            "                     (about a minute on two cores; its figures are not the benchmark's)\n");
}

static int fail_usage(const char *opt, const char *what, const char *got)
{
    fprintf(stderr, "tyndall bench: %s: expected %s, got '%s'\n", opt, what, got ? got : "(nothing)");
    return TYN_EXIT_USAGE;
}

/* splits a comma-separated list in place */
static int split(char *text, char **items, int max)
{
    int n = 0;
    for (char *p = strtok(text, ","); p; p = strtok(NULL, ",")) {
        if (n == max) return -1;
        items[n++] = p;
    }
    return n;
}

static int parse(int argc, char **argv, options *o, char *lists[3])
{
    static const char *const scenes[] = {"paper-1", "paper-2", "paper-3", "street", "window", "street-16"};
    o->nscenes = (int)(sizeof scenes / sizeof *scenes);
    for (int i = 0; i < o->nscenes; i++) o->scenes[i] = scenes[i];
    o->sizes[0][0] = 640, o->sizes[0][1] = 360, o->sizes[1][0] = 1280, o->sizes[1][1] = 720;
    o->sizes[2][0] = 1920, o->sizes[2][1] = 1080;
    o->nsizes = 3;
    for (int m = 0; m < NMETHODS; m++) o->use[m] = true;
    o->frames = 30;
    o->warmup = 5;
    o->reference = TYN_REF_ISS_UNOCCLUDED;
    o->cache = "out/bench/cache";
    o->ref_pixels = BENCH_REF_PIXELS;
    o->out = "out/bench";
    o->plot = true;
    bool frames_set = false, warmup_set = false, ref_set = false, sizes_set = false, scenes_set = false;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { help(stdout); return -1; }
        if (!strcmp(a, "--quick")) { o->quick = true; continue; }
        if (!strcmp(a, "--no-plot")) { o->plot = false; continue; }
        if (a[0] != '-' || !a[1]) {
            fprintf(stderr, "tyndall bench: unexpected argument '%s' (try 'tyndall bench --help')\n", a);
            return TYN_EXIT_USAGE;
        }
        i++;
        if (!strcmp(a, "--scenes")) {
            if (!v || !*v) return fail_usage(a, "a comma-separated list of scenes", v);
            lists[0] = strdup(v);
            char *items[MAX_LIST];
            int n = split(lists[0], items, MAX_LIST);
            if (n <= 0) return fail_usage(a, "1 to 16 scenes, comma-separated", v);
            for (int k = 0; k < n; k++) o->scenes[k] = items[k];
            o->nscenes = n;
            scenes_set = true;
        } else if (!strcmp(a, "--sizes")) {
            if (!v || !*v) return fail_usage(a, "sizes WxH, comma-separated", v);
            lists[1] = strdup(v);
            char *items[MAX_LIST];
            int n = split(lists[1], items, MAX_LIST);
            if (n <= 0) return fail_usage(a, "1 to 16 sizes WxH, comma-separated", v);
            for (int k = 0; k < n; k++) {
                int w, h, used = -1;
                if (sscanf(items[k], "%dx%d%n", &w, &h, &used) != 2 || used != (int)strlen(items[k]) || w < 8 ||
                    h < 8 || w > 8192 || h > 8192)
                    return fail_usage(a, "sizes WxH with W and H in [8, 8192]", items[k]);
                o->sizes[k][0] = w;
                o->sizes[k][1] = h;
            }
            o->nsizes = n;
            sizes_set = true;
        } else if (!strcmp(a, "--methods")) {
            if (!v || !*v) return fail_usage(a, "a comma-separated list of methods", v);
            lists[2] = strdup(v);
            char *items[NMETHODS];
            int n = split(lists[2], items, NMETHODS);
            if (n <= 0) return fail_usage(a, "1 to 24 methods, comma-separated", v);
            for (int m = 0; m < NMETHODS; m++) o->use[m] = false;
            for (int k = 0; k < n; k++) {
                int m = 0;
                while (m < NMETHODS && strcmp(METHODS[m].name, items[k])) m++;
                if (m == NMETHODS)
                    return fail_usage(a, "methods among classic, full-no-iss, full, full-no-iss+reach, full+reach, "
                                         "full+occluded, full-no-iss+map, "
                                         "raymarch-16/32/64/128, raymarch-half, "
                                         "froxel-160x90x64, froxel-240x135x64, froxel-engine, classic+effect, classic+effect/2, "
                                         "classic+effect/4, full-no-iss/2, full-no-iss/4, full/2, full-no-iss/2+refine, "
                                         "full-no-iss/4+refine, full-no-iss/4+refine+reach", items[k]);
                o->use[m] = true;
            }
        } else if (!strcmp(a, "--frames")) {
            if (!tyn_cli_parse_int("bench", a, v, 1, 100000, &o->frames)) return TYN_EXIT_USAGE;
            frames_set = true;
        } else if (!strcmp(a, "--warmup")) {
            if (!tyn_cli_parse_int("bench", a, v, 0, 100000, &o->warmup)) return TYN_EXIT_USAGE;
            warmup_set = true;
        } else if (!strcmp(a, "--shadow-map")) {
            if (!tyn_cli_parse_int("bench", a, v, 16, 8192, &o->shadow_map)) return TYN_EXIT_USAGE;
        } else if (!strcmp(a, "--reference-pixels")) {
            int px;
            if (!tyn_cli_parse_int("bench", a, v, 0, 1 << 30, &px)) return TYN_EXIT_USAGE;
            o->ref_pixels = px;
        } else if (!strcmp(a, "--threads")) {
            if (!tyn_cli_parse_int("bench", a, v, 1, 4096, &o->threads)) return TYN_EXIT_USAGE;
        } else if (!strcmp(a, "--reference")) {
            if (v && !strcmp(v, "unoccluded")) o->reference = TYN_REF_ISS_UNOCCLUDED;
            else if (v && !strcmp(v, "occluded")) o->reference = TYN_REF_ISS_OCCLUDED;
            else if (v && !strcmp(v, "no-iss")) o->reference = TYN_REF_ISS_OFF;
            else return fail_usage(a, "unoccluded, occluded or no-iss", v);
            ref_set = true;
        } else if (!strcmp(a, "--cache") || !strcmp(a, "--out") || !strcmp(a, "--json")) {
            if (!v || !*v) return fail_usage(a, a[2] == 'j' ? "a file name" : "a directory", v);
            if (a[2] == 'c') o->cache = v;
            else if (a[2] == 'o') o->out = v;
            else o->json = v;
        } else {
            fprintf(stderr, "tyndall bench: unknown option '%s' (try 'tyndall bench --help')\n", a);
            return TYN_EXIT_USAGE;
        }
    }
    if (o->quick) {
        if (!sizes_set) { o->sizes[0][0] = 160; o->sizes[0][1] = 90; o->nsizes = 1; }
        if (!scenes_set) o->nscenes = 3; /* paper-1..3 */
        if (!frames_set) o->frames = 1;
        if (!warmup_set) o->warmup = 0;
        if (!o->shadow_map) o->shadow_map = 512;
        if (!ref_set) o->reference = TYN_REF_ISS_OFF;
    }
    return 0;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* one method on one renderer: the error frame at t = 0, then warm-up and timed frames */
static bool run_method(tyn_renderer *r, const tyn_scene *s, const options *o, int mi, const tyn_image *ref,
                       const ref_sample *sample, tyn_image *img, result *res)
{
    const method *m = &METHODS[mi];
    tyn_error err;
    tyn_bench_engine eng;
    if (m->effect) {
        tyn_renderer_set_time(r, 0.0f);
        if (!tyn_bench_engine_create(&eng, s, res->width, res->height, tyn_renderer_camera(r))) {
            fprintf(stderr, "tyndall bench: %s: the engine's own targets or program failed\n", m->name);
            tyn_bench_engine_destroy(&eng);
            return false;
        }
        eng.view.downsample = m->downsample;
    }
    tyn_baseline_desc b = {.march_steps = m->steps, .froxels = {m->fx[0], m->fx[1], m->fx[2]},
                           .shadow_map_size = o->shadow_map, .froxel_tile = m->tile, .froxel_temporal = m->temporal,
                           .march_downsample = m->march_downsample};
    tyn_renderer_set_mode(r, m->mode, m->no_iss);
    tyn_renderer_set_iss(r, m->iss);
    if (!tyn_renderer_set_baseline(r, &b, &err) || !tyn_renderer_set_shadows(r, m->shadows, &err) ||
        !tyn_renderer_set_medium_downsample(r, m->effect ? 0 : m->downsample, m->refine, &err))
        goto fail;
    double mean = 0; /* of the reference's pixels (its sample's) */
    size_t nmean = 0;
    for (size_t i = 0; m->cutoff > 0 && i < (size_t)3 * ref->width * ref->height; i++)
        if (isfinite(ref->data[i])) mean += ref->data[i], nmean++;
    res->cutoff = nmean ? m->cutoff * mean / (double)nmean : 0;
    if (!tyn_renderer_set_radiance_cutoff(r, (float)res->cutoff, &err)) goto fail;
    /* a method with history: its still frame converged first */
    for (int k = 0; m->temporal && k < BENCH_CONVERGE; k++)
        if (!tyn_renderer_render(r, 0.0f, &err)) goto fail;
    if (m->effect ? !tyn_bench_engine_frame(&eng, r, &err) || !tyn_bench_engine_read(&eng, img, &err)
                  : !tyn_renderer_render(r, 0.0f, &err) || !tyn_renderer_read(r, img, &err))
        goto fail;
    if (!tyn_image_compare_weighted(img, ref, sample->weight, &res->err, &err)) goto fail; /* its sample's pixels */
    res->ref_stride = sample->stride;
    res->ref_share = (double)sample->pixels / ((double)sample->width * sample->height);
    int n = o->frames, nl = tyn_renderer_num_lights(r);
    double *v = malloc(sizeof(double) * 5 * (size_t)n);
    tyn_light base[64];
    if (nl > 64) nl = 64;
    for (int li = 0; li < nl; li++) base[li] = *tyn_renderer_light(r, li);
    for (int f = -o->warmup; f < n; f++) {
        for (int li = 0; li < nl; li++) {
            tyn_light l = base[li];
            double a = 2 * BENCH_PI * ((double)(f + o->warmup) / (n + o->warmup) + (double)li / nl);
            l.position[0] += 0.5f * (float)cos(a);
            l.position[2] += 0.5f * (float)sin(a);
            if (!tyn_renderer_set_light(r, li, &l, &err)) { free(v); goto fail; }
        }
        double t0 = tyn_cli_seconds();
        if (m->effect ? !tyn_bench_engine_frame(&eng, r, &err) : !tyn_renderer_draw(r, &err)) { free(v); goto fail; }
        if (f < 0) continue;
        tyn_frame_timing t = tyn_renderer_timing(r);
        v[f] = m->effect ? 1e3 * (tyn_cli_seconds() - t0) : t.frame_ms; /* effect: the whole engine frame */
        v[n + f] = t.gpu_surface_ms;
        v[2 * n + f] = t.gpu_shadow_ms;
        v[3 * n + f] = t.gpu_light_ms;
        v[4 * n + f] = t.cpu_volumes_ms;
    }
    if (m->temporal) { /* the last moving frame against still frames at its light positions */
        tyn_image moving, still;
        if (!tyn_renderer_read(r, &moving, &err)) { free(v); goto fail; }
        for (int k = 0; k < BENCH_CONVERGE; k++)
            if (!tyn_renderer_draw(r, &err)) { free(v); tyn_image_release(&moving); goto fail; }
        bool ok = tyn_renderer_read(r, &still, &err) && tyn_image_compare(&moving, &still, &res->moving, &err);
        tyn_image_release(&moving);
        tyn_image_release(&still);
        if (!ok) { free(v); goto fail; }
        res->has_moving = true;
    }
    for (int li = 0; li < nl; li++) tyn_renderer_set_light(r, li, &base[li], NULL);
    tyn_renderer_set_radiance_cutoff(r, 0, NULL);
    res->method = mi;
    res->frames = n;
    res->ms_min = res->ms_max = v[0];
    for (int f = 0; f < n; f++) {
        res->ms_min = fmin(res->ms_min, v[f]);
        res->ms_max = fmax(res->ms_max, v[f]);
    }
    res->ms_median = median(v, n);
    res->gpu_surface = median(v + n, n);
    res->gpu_shadow = median(v + 2 * n, n);
    res->gpu_light = median(v + 3 * n, n);
    res->cpu_volumes = median(v + 4 * n, n);
    free(v);
    if (m->effect) tyn_bench_engine_destroy(&eng);
    return true;
fail:
    fprintf(stderr, "tyndall bench: %s: %s\n", m->name, err.msg);
    if (m->effect) tyn_bench_engine_destroy(&eng);
    return false;
}

int tyn_cmd_bench(int argc, char **argv)
{
    options o;
    memset(&o, 0, sizeof o);
    char *lists[3] = {NULL, NULL, NULL};
    int rc = parse(argc, argv, &o, lists);
    if (rc) {
        for (int i = 0; i < 3; i++) free(lists[i]);
        return rc < 0 ? TYN_EXIT_OK : rc;
    }
    rc = TYN_EXIT_OK;
    if (!tyn_cli_make_dirs(o.out)) {
        fprintf(stderr, "tyndall bench: --out %s: cannot create the directory (%s)\n", o.out, strerror(errno));
        for (int i = 0; i < 3; i++) free(lists[i]);
        return TYN_EXIT_FAIL;
    }
    /* every scene loads before anything runs: a bad one fails fast */
    tyn_scene *scenes = calloc((size_t)o.nscenes, sizeof *scenes);
    tyn_error err;
    int loaded = 0;
    for (; loaded < o.nscenes; loaded++) {
        if (!tyn_scene_open(o.scenes[loaded], &scenes[loaded], &err)) {
            fprintf(stderr, "tyndall bench: %s\n", err.msg);
            rc = TYN_EXIT_USAGE;
            break;
        }
    }
    tyn_gl_headless *gl = NULL;
    if (rc == TYN_EXIT_OK && !(gl = tyn_gl_headless_create(&err))) {
        fprintf(stderr, "tyndall bench: %s\n", err.msg);
        rc = TYN_EXIT_FAIL;
    }
    char device[256] = "";
    if (gl) snprintf(device, sizeof device, "%s", tyn_gl_renderer_string());
    int cap = o.nscenes * o.nsizes * NMETHODS, n = 0;
    result *res = calloc((size_t)cap, sizeof *res);
    tyn_image *imgs = calloc(NMETHODS, sizeof *imgs);
    for (int si = 0; rc == TYN_EXIT_OK && si < o.nscenes; si++) {
        char label[128];
        label_of(o.scenes[si], label, sizeof label);
        for (int zi = 0; rc == TYN_EXIT_OK && zi < o.nsizes; zi++) {
            int w = o.sizes[zi][0], h = o.sizes[zi][1], first = n;
            /* created with ISS only when a method renders it (a scene whose ISS the GL
             * renderer refuses still benches its other methods) */
            bool iss = false;
            for (int mi = 0; mi < NMETHODS; mi++) iss |= o.use[mi] && METHODS[mi].mode == TYN_MODE_FULL && !METHODS[mi].no_iss;
            tyn_renderer_desc d = {.width = w, .height = h, .mode = TYN_MODE_FULL, .no_iss = !iss};
            tyn_renderer *r = tyn_renderer_create(&scenes[si], &d, &err);
            if (!r) {
                fprintf(stderr, "tyndall bench: %s: %s\n", label, err.msg);
                rc = TYN_EXIT_FAIL;
                break;
            }
            /* the reference's pixels, from the paper's method's image at t = 0 where they
             * are too many (docs/bench.md) */
            tyn_image ref = {0}, pilot = {0};
            ref_sample sample = {0};
            bool need = ref_sample_needed(&o, w, h);
            if (need) tyn_renderer_set_mode(r, TYN_MODE_FULL, true);
            if (need && (!tyn_renderer_render(r, 0.0f, &err) || !tyn_renderer_read(r, &pilot, &err))) {
                fprintf(stderr, "tyndall bench: %s: the reference's pilot image: %s\n", label, err.msg);
                rc = TYN_EXIT_FAIL;
            }
            if (rc == TYN_EXIT_OK && !ref_sample_make(&o, w, h, &pilot, &sample)) {
                fprintf(stderr, "tyndall bench: %s: out of memory for the reference's sample\n", label);
                rc = TYN_EXIT_FAIL;
            }
            if (pilot.data) tyn_image_release(&pilot);
            if (rc != TYN_EXIT_OK || !reference_image(&o, &scenes[si], label, &sample, &ref)) {
                ref_sample_release(&sample);
                tyn_renderer_destroy(r);
                rc = TYN_EXIT_FAIL;
                break;
            }
            for (int mi = 0; mi < NMETHODS && rc == TYN_EXIT_OK; mi++) {
                if (!o.use[mi]) continue;
                result *x = &res[n];
                x->scene = o.scenes[si];
                x->width = w;
                x->height = h;
                if (!run_method(r, &scenes[si], &o, mi, &ref, &sample, &imgs[n - first], x)) { rc = TYN_EXIT_FAIL; break; }
                fprintf(stderr, "tyndall bench: %-10s %dx%d %-18s %9.2f ms (%.2f-%.2f)  rel L1 %.3e  p99 %.3e\n", label, w,
                        h, METHODS[mi].name, x->ms_median, x->ms_min, x->ms_max, x->err.rel_l1, x->err.p99_rel);
                n++;
            }
            tyn_renderer_destroy(r);
            for (int k = first; k < n && rc == TYN_EXIT_OK; k++) { /* the downsampled against their twins */
                const char *twin = METHODS[res[k].method].twin;
                int t = -1;
                for (int j = first; j < n && twin; j++)
                    if (!strcmp(METHODS[res[j].method].name, twin)) t = j - first;
                if (t < 0) continue;
                if (!tyn_image_compare(&imgs[k - first], &imgs[t], &res[k].vs_twin, &err)) {
                    fprintf(stderr, "tyndall bench: %s\n", err.msg);
                    rc = TYN_EXIT_FAIL;
                    break;
                }
                res[k].has_vs_twin = true;
                fprintf(stderr, "tyndall bench: %-10s %dx%d %-18s against %s: rel L1 %.3e  p99 %.3e\n", label, w, h,
                        METHODS[res[k].method].name, twin, res[k].vs_twin.rel_l1, res[k].vs_twin.p99_rel);
            }
            if (rc == TYN_EXIT_OK) {
                char path[2048];
                snprintf(path, sizeof path, "%s/crops-%s-%dx%d.png", o.out, label, w, h);
                if (!write_crops(path, &ref, &sample, imgs, res + first, n - first, &scenes[si], w, h)) rc = TYN_EXIT_FAIL;
            }
            for (int k = 0; k < n - first; k++) tyn_image_release(&imgs[k]);
            tyn_image_release(&ref);
            ref_sample_release(&sample);
        }
    }
    if (rc == TYN_EXIT_OK) {
        char path[2048];
        snprintf(path, sizeof path, "%s/bench.json", o.out);
        if (!write_json(o.json ? o.json : path, &o, device, res, n)) rc = TYN_EXIT_FAIL;
        snprintf(path, sizeof path, "%s/bench.md", o.out);
        FILE *f = fopen(path, "w");
        if (f) {
            write_markdown(f, &o, device, res, n);
            fclose(f);
            write_markdown(stdout, &o, device, res, n);
        } else {
            fprintf(stderr, "tyndall bench: %s: %s\n", path, strerror(errno));
            rc = TYN_EXIT_FAIL;
        }
        for (int si = 0; o.plot && si < o.nscenes; si++) {
            char label[128];
            label_of(o.scenes[si], label, sizeof label);
            write_plot(&o, o.scenes[si], label, res, n);
        }
        printf("\n%s/: bench.json, bench.md, crops-*.png%s\n", o.out, o.plot ? ", plot-*.png" : "");
    }
    free(imgs);
    free(res);
    if (gl) tyn_gl_headless_destroy(gl);
    for (int i = 0; i < loaded; i++) tyn_scene_release(&scenes[i]);
    free(scenes);
    for (int i = 0; i < 3; i++) free(lists[i]);
    return rc;
}
