/* tyndall: single scattering in participating media, in real time (Biri's method).
 * One command with subcommands; each is a thin client of the library. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sys/stat.h>
#include <time.h>

#include "cli.h"
#include "tyndall/image.h"
#include "tyndall/model.h"
#include "tyndall/scene.h"

typedef struct command {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} command;

static const command commands[] = {
    {"bench", tyn_cmd_bench, "time the paper's method (Table I) and the engines' baselines, with their error"},
    {"compare", tyn_cmd_compare, "error metrics of a float image against a reference, and an error map"},
    {"info", tyn_cmd_info, "summarise a scene: objects, triangles, open edges, lights, medium, camera, bounds"},
    {"reference", tyn_cmd_reference, "render a scene with the CPU reference renderer (exact, slow): the ground truth"},
    {"render", tyn_cmd_render, "render a scene with the OpenGL renderer (headless), the paper's method"},
    {"tables", tyn_cmd_tables, "build the model's tables, write them as heat maps, report size, time and error"},
    {"view", tyn_cmd_view, "the interactive viewer: a window, move the camera and the lights, change the fog"},
};

static void usage(FILE *f)
{
    fprintf(f,
            "usage: tyndall [--help] [--version] COMMAND [OPTIONS]\n"
            "\n"
            "Single scattering in participating media (glows, light shafts, volumetric\n"
            "shadows) rendered with Biri's analytic method.\n"
            "\n"
            "commands:\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(f, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fprintf(f, "\n'tyndall COMMAND --help' describes a command's options.\n");
}

bool tyn_cli_make_dirs(const char *dir)
{
    char buf[4096];
    size_t n = strlen(dir);
    if (n == 0) return true;
    if (n >= sizeof buf) { errno = ENAMETOOLONG; return false; }
    memcpy(buf, dir, n + 1);
    for (size_t i = 1; i <= n; i++)
        if (buf[i] == '/' || buf[i] == '\0') {
            char c = buf[i];
            buf[i] = '\0';
            if (mkdir(buf, 0777) != 0 && errno != EEXIST) return false;
            buf[i] = c;
        }
    struct stat st;
    if (stat(dir, &st) != 0) return false;
    if (!S_ISDIR(st.st_mode)) { errno = ENOTDIR; return false; }
    return true;
}

bool tyn_cli_make_parent_dirs(const char *path)
{
    const char *slash = strrchr(path, '/');
    if (!slash || slash == path) return true;
    char buf[4096];
    size_t n = (size_t)(slash - path);
    if (n >= sizeof buf) { errno = ENAMETOOLONG; return false; }
    memcpy(buf, path, n);
    buf[n] = '\0';
    return tyn_cli_make_dirs(buf);
}

bool tyn_cli_write_image(const char *sub, const tyn_image *img, const char *path, float exposure)
{
    if (!tyn_cli_make_parent_dirs(path)) {
        fprintf(stderr, "tyndall %s: %s: cannot create its folder: %s\n", sub, path, strerror(errno));
        return false;
    }
    tyn_error err;
    if (!tyn_image_write(img, path, exposure, &err)) {
        fprintf(stderr, "tyndall %s: %s\n", sub, err.msg);
        return false;
    }
    return true;
}

double tyn_cli_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

bool tyn_cli_output_image(const char *sub, const char *opt, const char *text, const char **out)
{
    if (!text) {
        fprintf(stderr, "tyndall %s: %s: expected an image file name (.png, .pfm or .hdr)\n", sub, opt);
        return false;
    }
    if (!tyn_image_format_known(text)) {
        fprintf(stderr, "tyndall %s: %s: '%s': unknown image format (expected .png, .pfm or .hdr)\n", sub, opt, text);
        return false;
    }
    *out = text;
    return true;
}

bool tyn_cli_parse_shadows(const char *sub, const char *opt, const char *text, tyn_shadow_method *out)
{
    static const char *const names[] = {"exact", "sorted", "map"};
    for (int i = 0; i < 3; i++)
        if (text && !strcmp(text, names[i])) {
            *out = (tyn_shadow_method)i;
            return true;
        }
    fprintf(stderr, "tyndall %s: %s: expected exact, sorted or map, got '%s'\n", sub, opt, text ? text : "(nothing)");
    return false;
}

bool tyn_cli_parse_cutoff(const char *sub, const char *opt, const char *text, float *out)
{
    double v;
    if (!tyn_cli_parse_double(sub, opt, text, &v)) return false;
    if (!(v >= 0)) {
        fprintf(stderr, "tyndall %s: %s: expected a radiance >= 0 (W/(m^2 sr)), got '%s'\n", sub, opt, text);
        return false;
    }
    *out = (float)v;
    return true;
}

bool tyn_cli_parse_double(const char *sub, const char *opt, const char *text, double *out)
{
    char *end = NULL;
    errno = 0;
    double v = text ? strtod(text, &end) : 0.0;
    if (!text || end == text || *end != '\0' || errno == ERANGE || !isfinite(v)) {
        fprintf(stderr, "tyndall %s: %s: expected a finite number, got '%s'\n", sub, opt, text ? text : "(nothing)");
        return false;
    }
    *out = v;
    return true;
}

bool tyn_cli_parse_exposure(const char *sub, const char *opt, const char *text, double *out)
{
    if (text && !strcmp(text, "auto")) {
        *out = 0;
        return true;
    }
    char *end = NULL;
    errno = 0;
    double v = text ? strtod(text, &end) : 0.0;
    if (!text || end == text || *end != '\0' || errno == ERANGE || !(v > 0) || !isfinite(v)) {
        fprintf(stderr, "tyndall %s: %s: expected a number > 0 or 'auto', got '%s'\n", sub, opt, text ? text : "(nothing)");
        return false;
    }
    *out = v;
    return true;
}

float tyn_cli_exposure(const struct tyn_image *img, double fixed, float *adapted, float dt)
{
    if (fixed > 0) return (float)fixed;
    float e = tyn_exposure_adapt(*adapted, tyn_image_auto_exposure(img, 0), dt);
    *adapted = e;
    return e;
}

bool tyn_cli_parse_int(const char *sub, const char *opt, const char *text, int lo, int hi, int *out)
{
    char *end = NULL;
    errno = 0;
    long v = text ? strtol(text, &end, 10) : 0;
    if (!text || end == text || *end != '\0' || errno == ERANGE || v < lo || v > hi) {
        fprintf(stderr, "tyndall %s: %s: expected an integer in [%d, %d], got '%s'\n", sub, opt, lo, hi,
                text ? text : "(nothing)");
        return false;
    }
    *out = (int)v;
    return true;
}

bool tyn_cli_parse_grid(const char *sub, const char *opt, const char *text, int out[3])
{
    int v[3], n = -1;
    if (text && sscanf(text, "%dx%dx%d%n", &v[0], &v[1], &v[2], &n) == 3 && n == (int)strlen(text) && v[0] >= 1 &&
        v[0] <= 1024 && v[1] >= 1 && v[1] <= 1024 && v[2] >= 1 && v[2] <= 512) {
        memcpy(out, v, sizeof v);
        return true;
    }
    fprintf(stderr, "tyndall %s: %s: expected a grid WxHxD (W, H in [1, 1024], D in [1, 512]), got '%s'\n", sub, opt,
            text ? text : "(nothing)");
    return false;
}

bool tyn_cli_override_medium(const char *sub, tyn_scene *s, double extinction, double albedo, double g)
{
    tyn_error err;
    if (!isnan(extinction) || !isnan(albedo) || !isnan(g)) {
        if (!s->has_medium) {
            fprintf(stderr, "tyndall %s: --extinction/--albedo/--phase-g: the scene has no medium\n", sub);
            return false;
        }
    }
    for (int c = 0; c < 3; c++) {
        if (!isnan(extinction)) s->medium.extinction[c] = extinction;
        if (!isnan(albedo)) s->medium.albedo[c] = albedo;
    }
    /* an override holds for the whole animation: its keys stop counting (freed with the scene) */
    if (!isnan(extinction)) s->medium_anim.extinction.count = 0;
    if (!isnan(albedo)) s->medium_anim.albedo.count = 0;
    if (s->has_medium && !tyn_medium_validate(&s->medium, &err)) {
        fprintf(stderr, "tyndall %s: --extinction/--albedo: %s\n", sub, err.msg);
        return false;
    }
    if (!isnan(g)) {
        tyn_phase ph;
        if (!tyn_phase_init(&(tyn_phase_desc){.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = g}, &ph, &err)) {
            fprintf(stderr, "tyndall %s: --phase-g: %s\n", sub, err.msg);
            return false;
        }
        tyn_phase_release(&s->phase);
        s->phase = ph;
    }
    return true;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return TYN_EXIT_USAGE;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return TYN_EXIT_OK;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("tyndall %s\n", TYN_VERSION_STRING);
        return TYN_EXIT_OK;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name)) return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "tyndall: unknown command '%s' (try 'tyndall --help')\n", argv[1]);
    return TYN_EXIT_USAGE;
}
