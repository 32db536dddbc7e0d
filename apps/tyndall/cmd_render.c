/* tyndall render SCENE -o OUT: the real-time renderer, headless. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "tyndall/gl.h"

static void help(FILE *f)
{
    fprintf(f,
            "usage: tyndall render SCENE -o OUT.{png,pfm,hdr} [--mode classic|scatter|full] [--no-iss]\n"
            "                      [--width W --height H] [--time T] [--exposure E]\n"
            "\n"
            "Renders SCENE (a scene file, a mesh file or a built-in scene) with the OpenGL renderer\n"
            "on a headless context (Mesa's llvmpipe, or a GPU driver through EGL devices).\n"
            "\n"
            "  --mode classic   no medium: Phong surfaces\n"
            "  --mode scatter   the medium: direct single scattering along the view rays, indirect\n"
            "                   single scattering on surfaces, attenuation and ambient fog\n"
            "  --mode full      scatter plus volumetric and surface shadows (not built yet)\n"
            "  --no-iss         without indirect single scattering\n"
            "  --width W, --height H   image size (default the scene's)\n"
            "  --time T         animation time in seconds\n"
            "  --exposure E     PNG only: multiply before the sRGB curve (default 1)\n"
            "Pixel centres are those of `tyndall reference`, so the images compare pixel for pixel.\n");
}

int tyn_cmd_render(int argc, char **argv)
{
    const char *scene_name = NULL, *out = NULL;
    tyn_renderer_desc d = {.mode = TYN_MODE_FULL};
    double t = 0, exposure = 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { help(stdout); return TYN_EXIT_OK; }
        if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
            if (!v) { fprintf(stderr, "tyndall render: %s: expected a file name\n", a); return TYN_EXIT_USAGE; }
            out = v;
            i++;
        } else if (!strcmp(a, "--mode")) {
            if (v && !strcmp(v, "classic")) d.mode = TYN_MODE_CLASSIC;
            else if (v && !strcmp(v, "scatter")) d.mode = TYN_MODE_SCATTER;
            else if (v && !strcmp(v, "full")) d.mode = TYN_MODE_FULL;
            else { fprintf(stderr, "tyndall render: --mode: expected classic, scatter or full, got '%s'\n", v ? v : "(nothing)"); return TYN_EXIT_USAGE; }
            i++;
        } else if (!strcmp(a, "--width") || !strcmp(a, "--height")) {
            if (!tyn_cli_parse_int("render", a, v, 1, 16384, a[2] == 'w' ? &d.width : &d.height)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--time") || !strcmp(a, "--exposure")) {
            if (!tyn_cli_parse_double("render", a, v, a[2] == 't' ? &t : &exposure)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--no-iss")) {
            d.no_iss = true;
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "tyndall render: unknown option '%s' (try 'tyndall render --help')\n", a);
            return TYN_EXIT_USAGE;
        } else if (!scene_name) {
            scene_name = a;
        } else {
            fprintf(stderr, "tyndall render: expected one scene, got '%s' and '%s'\n", scene_name, a);
            return TYN_EXIT_USAGE;
        }
    }
    if (!scene_name || !out) {
        fprintf(stderr, "tyndall render: expected a scene and -o OUT (try 'tyndall render --help')\n");
        return TYN_EXIT_USAGE;
    }
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_open(scene_name, &s, &err)) {
        fprintf(stderr, "tyndall render: %s\n", err.msg);
        return TYN_EXIT_USAGE;
    }
    int rc = TYN_EXIT_OK;
    tyn_gl_headless *gl = tyn_gl_headless_create(&err);
    tyn_renderer *r = gl ? tyn_renderer_create(&s, &d, &err) : NULL;
    tyn_image img = {0};
    if (!gl) {
        fprintf(stderr, "tyndall render: %s\n", err.msg);
        rc = TYN_EXIT_FAIL;
    } else if (!r) {
        fprintf(stderr, "tyndall render: %s\n", err.msg);
        rc = TYN_EXIT_USAGE;
    } else if (!tyn_renderer_render(r, (float)t, &err) || !tyn_renderer_read(r, &img, &err) ||
               !tyn_image_write(&img, out, (float)exposure, &err)) {
        fprintf(stderr, "tyndall render: %s\n", err.msg);
        rc = TYN_EXIT_FAIL;
    } else {
        printf("%s: %dx%d on %s\n", out, img.width, img.height, tyn_gl_renderer_string());
    }
    tyn_image_release(&img);
    tyn_renderer_destroy(r);
    tyn_gl_headless_destroy(gl);
    tyn_scene_release(&s);
    return rc;
}
