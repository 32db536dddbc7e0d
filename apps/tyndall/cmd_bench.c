/* tyndall bench: the paper's Table I and the methods engines use instead, timed on one
 * machine in one run, each with its error against the reference renderer (docs/bench.md). */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wshadow"
#include <stb_easy_font.h>
#pragma GCC diagnostic pop

#include "bench_engine.h"
#include "cli.h"
#include "tyndall/gl.h"
#include "tyndall/ref.h"

#define BENCH_PI 3.14159265358979323846

typedef struct method {
    const char *name;
    tyn_render_mode mode;
    bool no_iss;
    int steps, fx[3];
    bool effect;                    /* an engine's frame (classic) + tyn_renderer_composite_view */
    int downsample;                 /* effect: tyn_view.downsample */
} method;

static const method METHODS[] = {
    {"classic", TYN_MODE_CLASSIC, true, 0, {0, 0, 0}, false, 0},
    {"full-no-iss", TYN_MODE_FULL, true, 0, {0, 0, 0}, false, 0},
    {"full", TYN_MODE_FULL, false, 0, {0, 0, 0}, false, 0},
    {"raymarch-16", TYN_MODE_RAYMARCH, true, 16, {0, 0, 0}, false, 0},
    {"raymarch-32", TYN_MODE_RAYMARCH, true, 32, {0, 0, 0}, false, 0},
    {"raymarch-64", TYN_MODE_RAYMARCH, true, 64, {0, 0, 0}, false, 0},
    {"raymarch-128", TYN_MODE_RAYMARCH, true, 128, {0, 0, 0}, false, 0},
    {"froxel-160x90x64", TYN_MODE_FROXEL, true, 0, {160, 90, 64}, false, 0},
    {"froxel-240x135x64", TYN_MODE_FROXEL, true, 0, {240, 135, 64}, false, 0},
    {"classic+effect", TYN_MODE_CLASSIC, true, 0, {0, 0, 0}, true, 1},
    {"classic+effect/2", TYN_MODE_CLASSIC, true, 0, {0, 0, 0}, true, 2},
    {"classic+effect/4", TYN_MODE_CLASSIC, true, 0, {0, 0, 0}, true, 4},
};
enum { NMETHODS = sizeof METHODS / sizeof METHODS[0], MAX_LIST = 16 };

typedef struct result {
    const char *scene;
    int method, width, height, frames;
    double ms_median, ms_min, ms_max;
    double gpu_surface, gpu_shadow, gpu_light, cpu_volumes; /* medians */
    tyn_image_metrics err;
    bool has_vs_effect;
    tyn_image_metrics vs_effect;    /* a downsampled effect against classic+effect's image: the
                                     * upsampling's own error */
} result;

typedef struct options {
    const char *scenes[MAX_LIST];
    int nscenes;
    int sizes[MAX_LIST][2];
    int nsizes;
    bool use[NMETHODS];
    int frames, warmup, shadow_map, threads;
    tyn_ref_iss reference;
    const char *cache, *out, *json;
    bool plot, quick;
} options;

static void help(FILE *f)
{
    fprintf(f,
            "usage: tyndall bench [--quick] [--scenes A,B,..] [--sizes WxH,..] [--methods M,..]\n"
            "                     [--frames N] [--warmup N] [--reference unoccluded|occluded|no-iss]\n"
            "                     [--out DIR] [--json FILE] [--cache DIR] [--shadow-map N]\n"
            "                     [--threads N] [--no-plot]\n"
            "\n"
            "Times the paper's method (its Table I: classic, full without ISS, full) and the\n"
            "methods engines use instead (shadow-mapped ray marching, froxel fog) in the same\n"
            "renderer on the same scenes, and measures each one's error against the CPU\n"
            "reference renderer at the same resolution (docs/bench.md).\n"
            "\n"
            "Per scene, size and method: a warm-up, then N frames with every light moving on a\n"
            "0.5 m circle (volumes, silhouettes and shadow maps are redone every frame), each\n"
            "frame finished (glFinish): median, min and max wall time, the GPU passes (timer\n"
            "queries) and the CPU's steps 1 and 4. The error frame is drawn at t = 0, where\n"
            "the reference is: relative L1 and the 99th percentile of the pixels' relative\n"
            "errors (as `tyndall compare`).\n"
            "\n"
            "  --scenes A,B,..    built-in scenes or scene files (default paper-1,paper-2,paper-3)\n"
            "  --sizes WxH,..     resolutions (default 640x360,1280x720)\n"
            "  --methods M,..     any of classic, full-no-iss, full, raymarch-16, raymarch-32,\n"
            "                     raymarch-64, raymarch-128, froxel-160x90x64, froxel-240x135x64,\n"
            "                     classic+effect (an engine's frame: the classic image and its own\n"
            "                     depth pass, then tyn_renderer_composite_view), classic+effect/2,\n"
            "                     classic+effect/4 (the same, the medium downsampled 2 or 4 times\n"
            "                     in each direction: tyn_view.downsample) (default all)\n"
            "  --frames N         timed frames per method (default 30), --warmup N before (5)\n"
            "  --reference MODE   what the reference renders: unoccluded (default: indirect single\n"
            "                     scattering without occlusion of its in-scattering rays, what the\n"
            "                     surface tables approximate), occluded (the exact model; about\n"
            "                     30 min per 320x240 image on 2 cores) or no-iss\n"
            "  --cache DIR        reference images, reused when scene, size and mode match\n"
            "                     (default out/bench/cache)\n"
            "  --out DIR          bench.json, bench.md, plot-SCENE.png, crops-SCENE-WxH.png\n"
            "                     (default out/bench)\n"
            "  --json FILE        the JSON somewhere else\n"
            "  --shadow-map N     the baselines' cube shadow-map face size (default 1024)\n"
            "  --threads N        the reference renderer's threads (default all cores)\n"
            "  --no-plot          no gnuplot plot (it needs gnuplot on PATH)\n"
            "  --quick            smoke test: 160x90, 1 frame, no warm-up, --reference no-iss,\n"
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
    o->scenes[0] = "paper-1";
    o->scenes[1] = "paper-2";
    o->scenes[2] = "paper-3";
    o->nscenes = 3;
    o->sizes[0][0] = 640, o->sizes[0][1] = 360, o->sizes[1][0] = 1280, o->sizes[1][1] = 720;
    o->nsizes = 2;
    for (int m = 0; m < NMETHODS; m++) o->use[m] = true;
    o->frames = 30;
    o->warmup = 5;
    o->reference = TYN_REF_ISS_UNOCCLUDED;
    o->cache = "out/bench/cache";
    o->out = "out/bench";
    o->plot = true;
    bool frames_set = false, warmup_set = false, ref_set = false, sizes_set = false;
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
            char *items[MAX_LIST];
            int n = split(lists[2], items, MAX_LIST);
            if (n <= 0) return fail_usage(a, "1 to 16 methods, comma-separated", v);
            for (int m = 0; m < NMETHODS; m++) o->use[m] = false;
            for (int k = 0; k < n; k++) {
                int m = 0;
                while (m < NMETHODS && strcmp(METHODS[m].name, items[k])) m++;
                if (m == NMETHODS)
                    return fail_usage(a, "methods among classic, full-no-iss, full, raymarch-16/32/64/128, "
                                         "froxel-160x90x64, froxel-240x135x64, classic+effect, classic+effect/2, "
                                         "classic+effect/4", items[k]);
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
        if (!frames_set) o->frames = 1;
        if (!warmup_set) o->warmup = 0;
        if (!o->shadow_map) o->shadow_map = 512;
        if (!ref_set) o->reference = TYN_REF_ISS_OFF;
    }
    return 0;
}

static const char *ref_name(tyn_ref_iss m)
{
    return m == TYN_REF_ISS_OCCLUDED ? "occluded" : m == TYN_REF_ISS_UNOCCLUDED ? "unoccluded" : "no-iss";
}

/* FNV-1a over everything that decides the reference image, field by field (a canonical
 * serialisation: numbers as doubles, never a struct's raw bytes, whose padding and the
 * bytes after a name's end are whatever memory held) */
static uint64_t fnv(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < n; i++) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

static uint64_t fnv_num(uint64_t h, double v)
{
    if (v == 0) v = 0; /* -0 and 0 alike */
    return fnv(h, &v, sizeof v);
}

static uint64_t fnv_nums(uint64_t h, const float *v, size_t n)
{
    for (size_t i = 0; i < n; i++) h = fnv_num(h, v[i]);
    return h;
}

static uint64_t fnv_dnums(uint64_t h, const double *v, size_t n)
{
    for (size_t i = 0; i < n; i++) h = fnv_num(h, v[i]);
    return h;
}

static uint64_t scene_key(const tyn_scene *s, int w, int h, tyn_ref_iss mode)
{
    uint64_t k = 1469598103934665603ull;
    k = fnv_num(k, 2); /* the key's version */
    k = fnv_num(k, w);
    k = fnv_num(k, h);
    k = fnv_num(k, (double)mode);
    const tyn_camera *cam = &s->camera;
    k = fnv_nums(k, cam->position, 3);
    k = fnv_nums(k, cam->target, 3);
    k = fnv_nums(k, cam->up, 3);
    k = fnv_num(fnv_num(fnv_num(k, cam->fov_y), cam->near_plane), cam->far_plane);
    const tyn_medium *me = &s->medium;
    k = fnv_num(k, s->has_medium);
    k = fnv_dnums(k, me->extinction, 3);
    k = fnv_dnums(k, me->albedo, 3);
    k = fnv_dnums(k, me->ambient, 3);
    k = fnv_num(k, me->bounded);
    k = fnv_dnums(k, me->bounds_min, 3);
    k = fnv_dnums(k, me->bounds_max, 3);
    for (int i = 0; i <= 64; i++) k = fnv_num(k, tyn_phase_eval(&s->phase, BENCH_PI * i / 64));
    /* the lights and transforms at time 0 (what the reference renders) */
    tyn_light *lights = malloc(sizeof *lights * (size_t)(s->num_lights + 1));
    tyn_transform *tr = malloc(sizeof *tr * (size_t)(s->num_objects + 1));
    tyn_medium m;
    tyn_scene_at_time(s, 0.0f, lights, &m, tr);
    for (int i = 0; i < s->num_lights; i++) {
        const tyn_light *l = &lights[i];
        k = fnv_num(k, (double)l->type);
        k = fnv_nums(k, l->position, 3);
        k = fnv_nums(k, l->direction, 3);
        k = fnv_nums(k, l->intensity, 3);
        k = fnv_num(fnv_num(k, l->inner_cone_deg), l->outer_cone_deg);
    }
    for (int i = 0; i < s->num_materials; i++) {
        const tyn_material *mt = &s->materials[i];
        k = fnv_num(fnv_nums(fnv_nums(k, mt->diffuse, 3), mt->specular, 3), mt->shininess);
    }
    for (int i = 0; i < s->num_objects; i++) {
        const tyn_object *o = &s->objects[i];
        k = fnv_nums(fnv_nums(fnv_nums(k, tr[i].translate, 3), tr[i].rotate_deg, 3), tr[i].scale, 3);
        k = fnv_num(fnv_num(k, o->material), o->casts_shadows);
        k = fnv(k, o->mesh.positions, sizeof(float) * 3 * (size_t)o->mesh.num_vertices);
        k = fnv(k, o->mesh.indices, sizeof *o->mesh.indices * 3 * (size_t)o->mesh.num_triangles);
        k = fnv(k, o->mesh.normals, sizeof(float) * 9 * (size_t)o->mesh.num_triangles);
    }
    free(lights);
    free(tr);
    return k;
}

static void label_of(const char *scene, char *out, size_t n)
{
    const char *b = strrchr(scene, '/');
    b = b ? b + 1 : scene;
    snprintf(out, n, "%s", b);
    char *dot = strrchr(out, '.');
    if (dot && dot != out) *dot = 0;
    for (char *p = out; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') || *p == '-' || *p == '_'))
            *p = '_';
}

static bool reference_image(const options *o, const tyn_scene *s, const char *label, int w, int h, tyn_image *out)
{
    char path[2048], tmp[2100];
    uint64_t key = scene_key(s, w, h, o->reference);
    snprintf(path, sizeof path, "%s/ref-%s-%dx%d-%s-%016llx.pfm", o->cache, label, w, h, ref_name(o->reference),
             (unsigned long long)key);
    tyn_error err;
    FILE *probe = fopen(path, "rb");
    if (probe) {
        fclose(probe);
        if (tyn_image_read_pfm(path, out, &err) && out->width == w && out->height == h) {
            fprintf(stderr, "tyndall bench: reference %s %dx%d (%s): %s\n", label, w, h, ref_name(o->reference), path);
            return true;
        }
        if (out->data) tyn_image_release(out);
        fprintf(stderr, "tyndall bench: %s: unreadable cached reference, rendering it again\n", path);
    }
    if (!tyn_cli_make_dirs(o->cache)) {
        fprintf(stderr, "tyndall bench: --cache %s: cannot create the directory (%s)\n", o->cache, strerror(errno));
        return false;
    }
    fprintf(stderr, "tyndall bench: reference %s %dx%d (%s) ...\n", label, w, h, ref_name(o->reference));
    tyn_ref_desc d = {.iss = o->reference, .width = w, .height = h, .threads = o->threads, .progress = true};
    tyn_ref_stats st;
    if (!tyn_ref_render(s, &d, out, &st, &err)) {
        fprintf(stderr, "tyndall bench: reference of %s: %s\n", label, err.msg);
        return false;
    }
    fprintf(stderr, "tyndall bench: reference %s %dx%d: %.1f s, largest error estimate %.2g of its pixel\n", label, w, h,
            st.seconds, st.max_rel_error);
    snprintf(tmp, sizeof tmp, "%s.tmp%ld", path, (long)getpid());
    if (!tyn_image_write_pfm(out, tmp, &err) || rename(tmp, path)) {
        fprintf(stderr, "tyndall bench: cannot write the cached reference %s: %s\n", path, err.msg);
        remove(tmp);
    }
    return true;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* one method on one renderer: the error frame at t = 0, then warm-up and timed frames */
static bool run_method(tyn_renderer *r, const tyn_scene *s, const options *o, int mi, const tyn_image *ref, tyn_image *img,
                       result *res)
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
                           .shadow_map_size = o->shadow_map};
    tyn_renderer_set_mode(r, m->mode, m->no_iss);
    if (!tyn_renderer_set_baseline(r, &b, &err)) goto fail;
    if (m->effect ? !tyn_bench_engine_frame(&eng, r, &err) || !tyn_bench_engine_read(&eng, img, &err)
                  : !tyn_renderer_render(r, 0.0f, &err) || !tyn_renderer_read(r, img, &err))
        goto fail;
    if (!tyn_image_compare(img, ref, &res->err, &err)) goto fail;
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
    for (int li = 0; li < nl; li++) tyn_renderer_set_light(r, li, &base[li], NULL);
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

/* ---- crops: every method beside the reference, error maps under them, labelled ---- */

static void draw_text(tyn_image *img, int x, int y, const char *text)
{
    static char buf[60000];
    char t[128];
    snprintf(t, sizeof t, "%s", text);
    int quads = stb_easy_font_print(0, 0, t, NULL, buf, sizeof buf);
    for (int q = 0; q < quads; q++) {
        const float *v0 = (const float *)(buf + 64 * q), *v2 = (const float *)(buf + 64 * q + 32);
        for (int py = (int)v0[1]; py < (int)v2[1]; py++)
            for (int px = (int)v0[0]; px < (int)v2[0]; px++) {
                int X = x + px, Y = y + py;
                if (X < 0 || Y < 0 || X >= img->width || Y >= img->height) continue;
                float *p = img->data + 3 * ((size_t)Y * img->width + X);
                p[0] = p[1] = p[2] = 1.0f;
            }
    }
}

static void blit(tyn_image *dst, int dx, int dy, const tyn_image *src, int sx, int sy, int w, int h, float scale)
{
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            const float *s = src->data + 3 * ((size_t)(sy + y) * src->width + sx + x);
            float *d = dst->data + 3 * ((size_t)(dy + y) * dst->width + dx + x);
            for (int c = 0; c < 3; c++) d[c] = s[c] * scale;
        }
}

static bool write_crops(const char *path, const tyn_image *ref, tyn_image *imgs, const result *res, int n,
                        const tyn_scene *s, int w, int h)
{
    /* the crop: a third of the image each way, centred on the first light in view; small images whole */
    int cw = w > 320 ? w / 3 : w, ch = w > 320 ? h / 3 : h;
    double F[3], R[3], U[3];
    tyn_camera_basis(&s->camera, F, R, U);
    double cx = 0.5 * w, cy = 0.5 * h, th = tan(0.5 * s->camera.fov_y * BENCH_PI / 180);
    for (int li = 0; li < s->num_lights; li++) {
        double d[3], z = 0, x = 0, yv = 0;
        for (int i = 0; i < 3; i++) d[i] = s->lights[li].position[i] - s->camera.position[i];
        for (int i = 0; i < 3; i++) { z += d[i] * F[i]; x += d[i] * R[i]; yv += d[i] * U[i]; }
        if (z <= 0) continue;
        double px = (x / (z * th * w / h) + 1) * 0.5 * w, py = (1 - yv / (z * th)) * 0.5 * h;
        if (px >= 0 && px < w && py >= 0 && py < h) { cx = px; cy = py; break; }
    }
    int x0 = (int)cx - cw / 2, y0 = (int)cy - ch / 2;
    x0 = x0 < 0 ? 0 : (x0 + cw > w ? w - cw : x0);
    y0 = y0 < 0 ? 0 : (y0 + ch > h ? h - ch : y0);
    /* exposure: the reference crop's 95th percentile of the mean channel to 0.8 */
    double *lum = malloc(sizeof(double) * (size_t)cw * ch);
    for (int y = 0; y < ch; y++)
        for (int x = 0; x < cw; x++) {
            const float *p = ref->data + 3 * ((size_t)(y0 + y) * w + x0 + x);
            lum[(size_t)y * cw + x] = (p[0] + p[1] + p[2]) / 3.0;
        }
    qsort(lum, (size_t)cw * ch, sizeof *lum, cmp_double);
    double p95 = lum[(size_t)(0.95 * (cw * ch - 1))];
    free(lum);
    float exposure = p95 > 0 ? (float)(0.8 / p95) : 1.0f;
    const int label = 14, cols = n + 1 < 5 ? n + 1 : 5, rows = (n + 1 + cols - 1) / cols;
    int tw = cw + 4, th_ = label + 2 * ch + 6;
    tyn_image out;
    tyn_error err;
    if (!tyn_image_alloc(&out, cols * tw, rows * th_, &err)) return false;
    for (int k = 0; k <= n; k++) {
        int tx = (k % cols) * tw + 2, ty = (k / cols) * th_;
        const tyn_image *img = k == 0 ? ref : &imgs[k - 1];
        char text[128];
        if (k == 0) snprintf(text, sizeof text, "reference x%.3g", exposure);
        else snprintf(text, sizeof text, "%s  L1 %.3g", METHODS[res[k - 1].method].name, res[k - 1].err.rel_l1);
        draw_text(&out, tx + 2, ty + 3, text);
        blit(&out, tx, ty + label, img, x0, y0, cw, ch, exposure);
        tyn_image e;
        if (tyn_image_error_map(img, ref, 0.05f, &e, &err)) {
            blit(&out, tx, ty + label + ch + 2, &e, x0, y0, cw, ch, 1.0f);
            tyn_image_release(&e);
        }
    }
    bool ok = tyn_image_write_png(&out, path, 1.0f, &err);
    if (!ok) fprintf(stderr, "tyndall bench: %s\n", err.msg);
    tyn_image_release(&out);
    return ok;
}

/* ---- outputs ---- */

static void json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') fprintf(f, "\\%c", c);
        else if (c < 0x20) fprintf(f, "\\u%04x", c);
        else fputc(c, f);
    }
    fputc('"', f);
}

static void json_number(FILE *f, double x)
{
    if (isfinite(x)) fprintf(f, "%.6g", x);
    else fprintf(f, "null");
}

static bool write_json(const char *path, const options *o, const char *device, const result *res, int n)
{
    FILE *f = fopen(path, "w");
    if (!f) { fprintf(stderr, "tyndall bench: --json %s: %s\n", path, strerror(errno)); return false; }
    fprintf(f, "{\n  \"tool\": \"tyndall bench\",\n  \"device\": ");
    json_string(f, device);
    fprintf(f, ",\n  \"reference\": \"%s\",\n  \"frames\": %d,\n  \"warmup\": %d,\n  \"shadow_map_size\": %d,\n"
               "  \"quick\": %s,\n  \"results\": [\n",
            ref_name(o->reference), o->frames, o->warmup, o->shadow_map ? o->shadow_map : 1024, o->quick ? "true" : "false");
    for (int i = 0; i < n; i++) {
        const result *r = &res[i];
        fprintf(f, "    {\"scene\": ");
        json_string(f, r->scene);
        fprintf(f, ", \"method\": \"%s\", \"width\": %d, \"height\": %d, \"frames\": %d,\n    ",
                METHODS[r->method].name, r->width, r->height, r->frames);
        const struct { const char *key; double value; } fields[] = {
            {"frame_ms_median", r->ms_median}, {"frame_ms_min", r->ms_min}, {"frame_ms_max", r->ms_max},
            {"gpu_surface_ms", r->gpu_surface}, {"gpu_shadow_ms", r->gpu_shadow}, {"gpu_light_ms", r->gpu_light},
            {"cpu_volumes_ms", r->cpu_volumes}, {"rel_l1", r->err.rel_l1}, {"p99_rel_error", r->err.p99_rel},
            {"frac_over_5pct", r->err.frac_over_5}};
        for (size_t k = 0; k < sizeof fields / sizeof fields[0]; k++) {
            fprintf(f, "%s \"%s\": ", k == 0 ? "" : k % 3 == 0 ? ",\n    " : ",", fields[k].key);
            json_number(f, fields[k].value);
        }
        if (r->has_vs_effect) {
            fprintf(f, ", \"vs_effect_rel_l1\": ");
            json_number(f, r->vs_effect.rel_l1);
            fprintf(f, ", \"vs_effect_p99_rel_error\": ");
            json_number(f, r->vs_effect.p99_rel);
        }
        fprintf(f, ", \"non_finite\": %ld, \"reference\": \"%s\", \"device\": ", r->err.nan_or_inf, ref_name(o->reference));
        json_string(f, device);
        fprintf(f, "}%s\n", i + 1 < n ? "," : "");
    }
    fprintf(f, "  ]\n}\n");
    return fclose(f) == 0;
}

static const result *find(const result *res, int n, const char *scene, int w, int h, const char *name)
{
    for (int i = 0; i < n; i++)
        if (res[i].scene == scene && res[i].width == w && res[i].height == h && !strcmp(METHODS[res[i].method].name, name))
            return &res[i];
    return NULL;
}

static void write_markdown(FILE *f, const options *o, const char *device, const result *res, int n)
{
    fprintf(f, "# tyndall bench\n\nDevice: %s. Reference: %s. Median of %d frames after %d warm-up, every light moving.\n\n",
            device, ref_name(o->reference), o->frames, o->warmup);
    fprintf(f, "## Table I\n\n| scene | size | classic ms | full-no-iss ms | full ms | full / classic |\n|---|---|---|---|---|---|\n");
    for (int si = 0; si < o->nscenes; si++)
        for (int zi = 0; zi < o->nsizes; zi++) {
            int w = o->sizes[zi][0], h = o->sizes[zi][1];
            const result *c = NULL, *fn = NULL, *fu = NULL;
            for (int i = 0; i < n; i++)
                if (!strcmp(res[i].scene, o->scenes[si]) && res[i].width == w && res[i].height == h) {
                    const char *mn = METHODS[res[i].method].name;
                    if (!strcmp(mn, "classic")) c = &res[i];
                    if (!strcmp(mn, "full-no-iss")) fn = &res[i];
                    if (!strcmp(mn, "full")) fu = &res[i];
                }
            if (!c && !fn && !fu) continue;
            fprintf(f, "| %s | %dx%d | ", o->scenes[si], w, h);
            if (c) fprintf(f, "%.2f", c->ms_median);
            fprintf(f, " | ");
            if (fn) fprintf(f, "%.2f", fn->ms_median);
            fprintf(f, " | ");
            if (fu) fprintf(f, "%.2f", fu->ms_median);
            fprintf(f, " | ");
            if (c && fu) fprintf(f, "%.2f", fu->ms_median / c->ms_median);
            fprintf(f, " |\n");
        }
    for (int si = 0; si < o->nscenes; si++)
        for (int zi = 0; zi < o->nsizes; zi++) {
            int w = o->sizes[zi][0], h = o->sizes[zi][1];
            bool any = false;
            for (int i = 0; i < n; i++) any |= !strcmp(res[i].scene, o->scenes[si]) && res[i].width == w && res[i].height == h;
            if (!any) continue;
            fprintf(f, "\n## %s, %dx%d\n\n| method | frame ms median (min-max) | GPU surface | GPU shadows | GPU light/medium | "
                       "CPU steps 1+4 | rel L1 | p99 rel | pixels > 5%% |\n|---|---|---|---|---|---|---|---|---|\n",
                    o->scenes[si], w, h);
            for (int i = 0; i < n; i++) {
                const result *r = &res[i];
                if (strcmp(r->scene, o->scenes[si]) || r->width != w || r->height != h) continue;
                fprintf(f, "| %s | %.2f (%.2f-%.2f) | %.2f | %.2f | %.2f | %.2f | %.3g | %.3g | %.2f%% |\n",
                        METHODS[r->method].name, r->ms_median, r->ms_min, r->ms_max, r->gpu_surface, r->gpu_shadow,
                        r->gpu_light, r->cpu_volumes, r->err.rel_l1, r->err.p99_rel, 100 * r->err.frac_over_5);
            }
            for (int i = 0; i < n; i++) {
                const result *r = &res[i];
                if (strcmp(r->scene, o->scenes[si]) || r->width != w || r->height != h || !r->has_vs_effect) continue;
                fprintf(f, "\n%s against classic+effect (the upsampling's own error): rel L1 %.3g, p99 rel %.3g, "
                           "pixels > 5%% %.2f%%\n", METHODS[r->method].name, r->vs_effect.rel_l1, r->vs_effect.p99_rel,
                        100 * r->vs_effect.frac_over_5);
            }
            /* ours: full, or full-no-iss where the reference has no ISS either */
            const char *ours = o->reference == TYN_REF_ISS_OFF ? "full-no-iss" : "full";
            const result *fu = find(res, n, o->scenes[si], w, h, ours);
            if (!fu) continue;
            fprintf(f, "\n%s against each baseline: speed-up (their ms / ours), error ratio (their rel L1 / ours):", ours);
            for (int i = 0; i < n; i++) {
                const result *r = &res[i];
                if (strcmp(r->scene, o->scenes[si]) || r->width != w || r->height != h) continue;
                if (METHODS[r->method].mode != TYN_MODE_RAYMARCH && METHODS[r->method].mode != TYN_MODE_FROXEL) continue;
                fprintf(f, " %s %.2fx / %.2fx;", METHODS[r->method].name, r->ms_median / fu->ms_median,
                        r->err.rel_l1 / fu->err.rel_l1);
            }
            fprintf(f, "\n");
        }
}

static bool write_plot(const options *o, const char *scene, const char *label, const result *res, int n)
{
    char dat[2048], gp[2048], png[2048];
    snprintf(dat, sizeof dat, "%s/plot-%s.dat", o->out, label);
    snprintf(gp, sizeof gp, "%s/plot-%s.gp", o->out, label);
    snprintf(png, sizeof png, "%s/plot-%s.png", o->out, label);
    FILE *f = fopen(dat, "w");
    if (!f) return false;
    int blocks = 0;
    for (int zi = 0; zi < o->nsizes; zi++) {
        fprintf(f, "# %dx%d: method rel_l1 frame_ms_median\n", o->sizes[zi][0], o->sizes[zi][1]);
        for (int i = 0; i < n; i++)
            if (res[i].scene == scene && res[i].width == o->sizes[zi][0] && res[i].height == o->sizes[zi][1] &&
                res[i].err.rel_l1 > 0)
                fprintf(f, "%s %.6g %.6g\n", METHODS[res[i].method].name, res[i].err.rel_l1, res[i].ms_median);
        fprintf(f, "\n\n");
        blocks++;
    }
    fclose(f);
    f = fopen(gp, "w");
    if (!f) return false;
    fprintf(f, "set terminal pngcairo size 960,640 noenhanced\nset output '%s'\nset logscale xy\nset grid\n"
               "set title '%s: frame time against error (reference: %s)'\n"
               "set xlabel 'relative L1 error against the reference'\nset ylabel 'frame time, median (ms)'\n"
               "set format x '%%.0e'\nset key top right box opaque\nplot ",
            png, scene, ref_name(o->reference));
    for (int b = 0; b < blocks; b++)
        fprintf(f, "%s'%s' index %d using 2:3 with points pt 7 ps 1.5 title '%dx%d', '%s' index %d using 2:3:1 with labels "
                   "offset 0.8,0.6 left font ',9' notitle",
                b ? ", " : "", dat, b, o->sizes[b][0], o->sizes[b][1], dat, b);
    fprintf(f, "\n");
    fclose(f);
    char cmd[4200];
    snprintf(cmd, sizeof cmd, "gnuplot '%s'", gp);
    if (system(cmd) != 0) {
        fprintf(stderr, "tyndall bench: gnuplot failed or is missing (apt-get install gnuplot-nox; or --no-plot): "
                        "%s not made (data in %s)\n", png, dat);
        return false;
    }
    return true;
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
            tyn_image ref = {0};
            if (!reference_image(&o, &scenes[si], label, w, h, &ref)) { rc = TYN_EXIT_FAIL; break; }
            /* created with ISS only when a method renders it (a scene whose ISS the GL
             * renderer refuses still benches its other methods) */
            bool iss = false;
            for (int mi = 0; mi < NMETHODS; mi++) iss |= o.use[mi] && METHODS[mi].mode == TYN_MODE_FULL && !METHODS[mi].no_iss;
            tyn_renderer_desc d = {.width = w, .height = h, .mode = TYN_MODE_FULL, .no_iss = !iss};
            tyn_renderer *r = tyn_renderer_create(&scenes[si], &d, &err);
            if (!r) {
                fprintf(stderr, "tyndall bench: %s: %s\n", label, err.msg);
                tyn_image_release(&ref);
                rc = TYN_EXIT_FAIL;
                break;
            }
            for (int mi = 0; mi < NMETHODS && rc == TYN_EXIT_OK; mi++) {
                if (!o.use[mi]) continue;
                result *x = &res[n];
                x->scene = o.scenes[si];
                x->width = w;
                x->height = h;
                if (!run_method(r, &scenes[si], &o, mi, &ref, &imgs[n - first], x)) { rc = TYN_EXIT_FAIL; break; }
                fprintf(stderr, "tyndall bench: %-10s %dx%d %-18s %9.2f ms (%.2f-%.2f)  rel L1 %.3e  p99 %.3e\n", label, w,
                        h, METHODS[mi].name, x->ms_median, x->ms_min, x->ms_max, x->err.rel_l1, x->err.p99_rel);
                n++;
            }
            tyn_renderer_destroy(r);
            int full_effect = -1; /* classic+effect's image, for the downsampled ones */
            for (int k = first; k < n; k++)
                if (METHODS[res[k].method].effect && METHODS[res[k].method].downsample == 1) full_effect = k - first;
            for (int k = first; k < n && full_effect >= 0 && rc == TYN_EXIT_OK; k++) {
                if (METHODS[res[k].method].downsample <= 1) continue;
                if (!tyn_image_compare(&imgs[k - first], &imgs[full_effect], &res[k].vs_effect, &err)) {
                    fprintf(stderr, "tyndall bench: %s\n", err.msg);
                    rc = TYN_EXIT_FAIL;
                    break;
                }
                res[k].has_vs_effect = true;
                fprintf(stderr, "tyndall bench: %-10s %dx%d %-18s against classic+effect: rel L1 %.3e  p99 %.3e\n", label,
                        w, h, METHODS[res[k].method].name, res[k].vs_effect.rel_l1, res[k].vs_effect.p99_rel);
            }
            if (rc == TYN_EXIT_OK) {
                char path[2048];
                snprintf(path, sizeof path, "%s/crops-%s-%dx%d.png", o.out, label, w, h);
                if (!write_crops(path, &ref, imgs, res + first, n - first, &scenes[si], w, h)) rc = TYN_EXIT_FAIL;
            }
            for (int k = 0; k < n - first; k++) tyn_image_release(&imgs[k]);
            tyn_image_release(&ref);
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
