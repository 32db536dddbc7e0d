/* tyndall reference SCENE -o OUT.pfm: the CPU reference renderer (ground truth). */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "tyndall/ref.h"

static void help(FILE *f)
{
    fprintf(f,
            "usage: tyndall reference SCENE -o OUT.{pfm,hdr,png} [--spp N] [--no-iss | --iss-unoccluded]\n"
            "                         [--width W --height H] [--time T] [--threads N] [--visibility-samples V]\n"
            "                         [--iss-directions N]\n"
            "\n"
            "Renders SCENE (a scene file, a mesh file or a built-in scene) with the CPU reference\n"
            "renderer: exact lit intervals along every ray, adaptive quadrature of the single-\n"
            "scattering integral (docs/reference-renderer.md). Linear radiance, W/(m^2 sr).\n"
            "\n"
            "  -o, --output FILE        .pfm or .hdr (linear) or .png (sRGB, --exposure)\n"
            "  --spp N                  N x N stratified samples per pixel (default 1: the pixel centre)\n"
            "  (default)                indirect single scattering with its in-scattering rays\n"
            "                           stopped by surfaces and shadowed by the scene (exact)\n"
            "  --iss-unoccluded         without that occlusion: what the surface tables approximate\n"
            "  --no-iss                 no indirect single scattering\n"
            "  --iss-directions N       default mode: most secondary rays per surface point and light\n"
            "                           (512; adaptive, fewer where the error target is met)\n"
            "  --width W, --height H    image size (default the scene's)\n"
            "  --time T                 animation time in seconds (default 0)\n"
            "  --threads N              worker threads (default all cores); the image is the same\n"
            "  --visibility-samples V   where a light's shadow edges are too many for its exact lit\n"
            "                           intervals (past 4 million silhouette edges in all), its\n"
            "                           visibility samples per ray, in angle and in distance (512)\n"
            "  --exposure E|auto        PNG only: multiply by E before the sRGB curve; auto (default):\n"
            "                           the log-average luminance to middle grey, the top 1 %% at most\n"
            "                           clipping (as `tyndall render`)\n");
}

int tyn_cmd_reference(int argc, char **argv)
{
    const char *scene_name = NULL, *out = NULL;
    tyn_ref_desc d = {.spp = 1, .iss = TYN_REF_ISS_OCCLUDED, .progress = true};
    double t = 0, exposure = 0; /* 0: automatic */
    float adapted = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { help(stdout); return TYN_EXIT_OK; }
        if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
            if (!tyn_cli_output_image("reference", a, v, &out)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--spp")) {
            if (!tyn_cli_parse_int("reference", a, v, 1, 64, &d.spp)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--width")) {
            if (!tyn_cli_parse_int("reference", a, v, 1, 16384, &d.width)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--height")) {
            if (!tyn_cli_parse_int("reference", a, v, 1, 16384, &d.height)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--threads")) {
            if (!tyn_cli_parse_int("reference", a, v, 1, 64, &d.threads)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--visibility-samples")) {
            if (!tyn_cli_parse_int("reference", a, v, 2, 1 << 20, &d.visibility_samples)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--time")) {
            if (!tyn_cli_parse_double("reference", a, v, &t)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--exposure")) {
            if (!tyn_cli_parse_exposure("reference", a, v, &exposure)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--iss-directions")) {
            if (!tyn_cli_parse_int("reference", a, v, TYN_REF_ISS_DIRECTIONS_MIN, 1 << 22, &d.iss_directions)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--no-iss")) {
            d.iss = TYN_REF_ISS_OFF;
        } else if (!strcmp(a, "--iss-unoccluded")) {
            d.iss = TYN_REF_ISS_UNOCCLUDED;
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "tyndall reference: unknown option '%s' (try 'tyndall reference --help')\n", a);
            return TYN_EXIT_USAGE;
        } else if (!scene_name) {
            scene_name = a;
        } else {
            fprintf(stderr, "tyndall reference: expected one scene, got '%s' and '%s'\n", scene_name, a);
            return TYN_EXIT_USAGE;
        }
    }
    if (!scene_name || !out) {
        fprintf(stderr, "tyndall reference: expected a scene and -o OUT (try 'tyndall reference --help')\n");
        return TYN_EXIT_USAGE;
    }
    d.time = (float)t;
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_open(scene_name, &s, &err)) {
        fprintf(stderr, "tyndall reference: %s\n", err.msg);
        return TYN_EXIT_USAGE;
    }
    tyn_image img;
    tyn_ref_stats st;
    int rc = TYN_EXIT_OK;
    if (!tyn_ref_render(&s, &d, &img, &st, &err)) {
        fprintf(stderr, "tyndall reference: %s\n", err.msg);
        rc = TYN_EXIT_USAGE;
    } else {
        float e = tyn_image_format_is_png(out) ? tyn_cli_exposure(&img, exposure, &adapted, 0.0f) : 1.0f;
        if (!tyn_cli_write_image("reference", &img, out, e)) {
            rc = TYN_EXIT_FAIL;
        } else {
            printf("%s: %dx%d, %d spp, %.2f s, %ld shadow rays, %ld lit intervals, %ld ISS secondary rays, "
                   "largest quadrature error estimate %.2e of its pixel%s",
                   out, img.width, img.height, d.spp * d.spp, st.seconds, st.shadow_rays, st.intervals,
                   st.iss_directions, st.max_rel_error, st.unconverged ? " (some quadratures hit their budget)" : "");
            if (tyn_image_format_is_png(out)) printf("; exposure %.3g%s", e, exposure > 0 ? "" : " (automatic)");
            printf("\n");
        }
        tyn_image_release(&img);
    }
    tyn_scene_release(&s);
    return rc;
}
