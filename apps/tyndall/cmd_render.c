/* tyndall render SCENE -o OUT: the real-time renderer, headless. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "tyndall/gl.h"

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void help(FILE *f)
{
    fprintf(f,
            "usage: tyndall render SCENE -o OUT.{png,pfm,hdr} [--mode classic|scatter|full|all|raymarch|froxel]\n"
            "                      [--no-iss] [--iss occluded|unoccluded] [--cutoff E] [--steps N] [--froxels WxHxD] [--froxel-tile N]\n"
            "                      [--temporal] [--march-downsample N] [--medium-downsample N [--medium-refine F]] [--shadow-map N]\n"
            "                      [--shadows exact|sorted|map] [--dss table|exact] [--width W --height H] [--time T]\n"
            "                      [--frames N --fps F] [--exposure E|auto]\n"
            "                      [--extinction K] [--albedo A] [--phase-g G]\n"
            "\n"
            "Renders SCENE (a scene file, a mesh file or a built-in scene) with the OpenGL renderer\n"
            "on a headless context (Mesa's llvmpipe, or a GPU driver through EGL devices).\n"
            "\n"
            "  --mode full      everything (default): single scattering along the view rays with\n"
            "                   volumetric shadows, surfaces with shadows, indirect single\n"
            "                   scattering, attenuation and ambient fog\n"
            "  --mode scatter   the medium without volumetric shadows\n"
            "  --mode classic   no medium: Phong surfaces with shadows\n"
            "  --mode all       classic | scatter | full side by side (the paper's Figure 1)\n"
            "  --mode raymarch  a baseline (docs/bench.md): cube shadow maps and --steps jittered\n"
            "                   steps per pixel through the medium (what engines usually do)\n"
            "  --mode froxel    a baseline: cube shadow maps and a --froxels grid (Wronski 2014,\n"
            "                   Hillaire 2015: inject, integrate front to back, apply)\n"
            "  --steps N        ray-marching steps per pixel (default 64)\n"
            "  --march-downsample N  ray marching as engines ship it: at one pixel per N x N block\n"
            "                   (2..4), --steps per light clipped to a spot's cone, a depth-aware\n"
            "                   blur and a bilateral upsampling (default 1: every pixel)\n"
            "  --medium-downsample N  full and scatter: the medium's in-scattering, its volumetric\n"
            "                   shadows and the ambient fog at one pixel per N x N block (2..4),\n"
            "                   upsampled by depth; the surfaces, their shadows and ISS and the\n"
            "                   attenuation stay exact at every pixel (default 1: every pixel)\n"
            "  --medium-refine F  with it: the pixels whose low texels disagree with their depth\n"
            "                   or differ by more than F of their mean (e.g. 0.1) drawn again at\n"
            "                   full resolution (default 0: none; docs/downsampled-medium.md)\n"
            "  --froxels WxHxD  froxel grid: screen tiles across, down, depth slices (default 160x90x64)\n"
            "  --froxel-tile N  one froxel per N x N pixels instead (engines: 8); the depth from --froxels\n"
            "  --temporal       froxels as engines ship them: each frame injected at a jittered point\n"
            "                   of every froxel, blended with the last frames' (reprojected), in half\n"
            "                   floats: a still image needs --frames (about 16) to converge\n"
            "  --shadow-map N   baselines, --shadows map and --iss occluded: texels per shadow-map\n"
            "                   side (default 1024; 256 for maps only --iss occluded reads)\n"
            "  --no-iss         without indirect single scattering\n"
            "  --iss unoccluded the paper's indirect single scattering (default): the surfaces' glow\n"
            "                   from the fog as if no wall or shadow hid any of it\n"
            "  --iss occluded   less what the scene's geometry and the lights' volumetric shadows\n"
            "                   hide: 16 backward rays (and 8 in a specular lobe) per probe, one\n"
            "                   probe per s x s pixels (s = width / 160, 1 to 4), gathered over\n"
            "                   4 x 4 probes (docs/occluded-iss.md); --mode full only\n"
            "  --cutoff E       each point and spot light only as far as it adds more than the\n"
            "                   radiance E (W/(m^2 sr)) to a pixel: at most E per light and pixel\n"
            "                   lost, and a light costs only the pixels and casters it reaches\n"
            "                   (docs/light-reach.md; default 0: every light everywhere)\n"
            "  --shadows exact  volumetric shadows from each pixel's own order of crossings (default)\n");
    fprintf(f,
            "  --shadows sorted the paper's one global back-to-front order of the shadow planes:\n"
            "                   wrong where planes overlap differently per pixel (for comparison)\n"
            "  --shadows map    each light's shadows from its shadow map (--shadow-map N texels per\n"
            "                   side; a cube map, a sun's over the medium's box): the walls of its\n"
            "                   lit region, no silhouettes or lists; a texel's staircase at the\n"
            "                   shadows' edges (docs/shadow-map-volumes.md)\n"
            "  --dss table      each lit stretch from a per-light table of the in-scattering (a\n"
            "                   compute pass, again only when the light, the eye, the medium or\n"
            "                   the phase function changed; one fetch per end; default)\n"
            "  --dss exact      each lit stretch by the robust segment kernel per pixel (slower)\n"
            "  --width W, --height H   image size (default the scene's)\n"
            "  --time T         animation time in seconds\n"
            "  --frames N       render N frames at times T + i/F; OUT must hold one %%d (e.g. f%%04d.png)\n"
            "  --fps F          frames per second of --frames (default 30)\n"
            "  --exposure E     PNG only: multiply by E before the sRGB curve; auto (default): the\n"
            "                   image's log-average luminance to middle grey (0.18), the brightest\n"
            "                   1 %% at most clipping; over --frames adapting as an eye does (0.4 s)\n"
            "  --extinction K, --albedo A   override the scene's medium (all channels)\n"
            "  --phase-g G      override the phase function: Henyey-Greenstein with asymmetry G\n"
            "Pixel centres are those of `tyndall reference`, so the images compare pixel for pixel.\n");
}

int tyn_cmd_render(int argc, char **argv)
{
    const char *scene_name = NULL, *out = NULL;
    tyn_renderer_desc d = {.mode = TYN_MODE_FULL};
    double t = 0, exposure = 0, fps = 30; /* exposure 0: automatic */
    float adapted = 0;
    int frames = 0;
    bool all = false;
    double ov_ext = NAN, ov_alb = NAN, ov_g = NAN; /* NaN: not given (any number given is checked) */
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { help(stdout); return TYN_EXIT_OK; }
        if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
            if (!tyn_cli_output_image("render", a, v, &out)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--mode")) {
            if (v && !strcmp(v, "all")) all = true;
            else if (!tyn_render_mode_parse(v, &d.mode)) {
                fprintf(stderr, "tyndall render: --mode: expected all");
                for (int m = 0; m < TYN_MODE_COUNT; m++) fprintf(stderr, ", %s", tyn_render_mode_name((tyn_render_mode)m));
                fprintf(stderr, "; got '%s'\n", v ? v : "(nothing)");
                return TYN_EXIT_USAGE;
            }
            i++;
        } else if (!strcmp(a, "--shadows")) {
            if (!tyn_cli_parse_shadows("render", a, v, &d.shadows)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--iss")) {
            if (v && !strcmp(v, "occluded")) d.iss = TYN_ISS_OCCLUDED;
            else if (v && !strcmp(v, "unoccluded")) d.iss = TYN_ISS_UNOCCLUDED;
            else { fprintf(stderr, "tyndall render: --iss: expected occluded or unoccluded, got '%s'\n", v ? v : "(nothing)"); return TYN_EXIT_USAGE; }
            i++;
        } else if (!strcmp(a, "--dss")) {
            if (v && !strcmp(v, "table")) d.dss = TYN_DSS_TABLE;
            else if (v && !strcmp(v, "exact")) d.dss = TYN_DSS_EXACT;
            else { fprintf(stderr, "tyndall render: --dss: expected table or exact, got '%s'\n", v ? v : "(nothing)"); return TYN_EXIT_USAGE; }
            i++;
        } else if (!strcmp(a, "--width") || !strcmp(a, "--height")) {
            if (!tyn_cli_parse_int("render", a, v, 1, 16384, a[2] == 'w' ? &d.width : &d.height)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--time")) {
            if (!tyn_cli_parse_double("render", a, v, &t)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--exposure")) {
            if (!tyn_cli_parse_exposure("render", a, v, &exposure)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--frames")) {
            if (!tyn_cli_parse_int("render", a, v, 1, 100000, &frames)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--fps")) {
            if (!tyn_cli_parse_double("render", a, v, &fps)) return TYN_EXIT_USAGE;
            if (!(fps > 0)) { fprintf(stderr, "tyndall render: --fps: expected a number > 0\n"); return TYN_EXIT_USAGE; }
            i++;
        } else if (!strcmp(a, "--extinction") || !strcmp(a, "--albedo") || !strcmp(a, "--phase-g")) {
            double x;
            if (!tyn_cli_parse_double("render", a, v, &x)) return TYN_EXIT_USAGE;
            if (a[2] == 'e') ov_ext = x;
            else if (a[2] == 'a') ov_alb = x;
            else ov_g = x;
            i++;
        } else if (!strcmp(a, "--steps")) {
            if (!tyn_cli_parse_int("render", a, v, 1, 4096, &d.baseline.march_steps)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--shadow-map")) {
            if (!tyn_cli_parse_int("render", a, v, 16, 8192, &d.baseline.shadow_map_size)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--froxels")) {
            if (!tyn_cli_parse_grid("render", a, v, d.baseline.froxels)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--march-downsample")) {
            if (!tyn_cli_parse_int("render", a, v, 1, 4, &d.baseline.march_downsample)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--medium-downsample")) {
            if (!tyn_cli_parse_int("render", a, v, 1, 4, &d.medium_downsample)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--medium-refine")) {
            double x;
            if (!tyn_cli_parse_double("render", a, v, &x)) return TYN_EXIT_USAGE;
            if (!(x >= 0) || x > 1e6) {
                fprintf(stderr, "tyndall render: --medium-refine: expected a fraction >= 0, got '%s'\n", v);
                return TYN_EXIT_USAGE;
            }
            d.medium_refine = (float)x;
            i++;
        } else if (!strcmp(a, "--froxel-tile")) {
            if (!tyn_cli_parse_int("render", a, v, 2, 64, &d.baseline.froxel_tile)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--temporal")) {
            d.baseline.froxel_temporal = true;
        } else if (!strcmp(a, "--no-iss")) {
            d.no_iss = true;
        } else if (!strcmp(a, "--cutoff")) {
            if (!tyn_cli_parse_cutoff("render", a, v, &d.radiance_cutoff)) return TYN_EXIT_USAGE;
            i++;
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
    if (frames > 0) {
        const char *pc = strchr(out, '%');
        int conv = 0;
        for (const char *q = out; *q; q++)
            if (*q == '%') conv++;
        if (conv != 1 || !pc || !strchr("0123456789d", pc[1]) || pc[strspn(pc + 1, "0123456789") + 1] != 'd') {
            fprintf(stderr, "tyndall render: --frames: -o must be a pattern with one %%d or %%04d, got '%s'\n", out);
            return TYN_EXIT_USAGE;
        }
        if (all) { fprintf(stderr, "tyndall render: --mode all takes single frames only\n"); return TYN_EXIT_USAGE; }
    }
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_open(scene_name, &s, &err)) {
        fprintf(stderr, "tyndall render: %s\n", err.msg);
        return TYN_EXIT_USAGE;
    }
    if (!tyn_cli_override_medium("render", &s, ov_ext, ov_alb, ov_g)) {
        tyn_scene_release(&s);
        return TYN_EXIT_USAGE;
    }
    int rc = TYN_EXIT_OK;
    tyn_gl_headless *gl = tyn_gl_headless_create(&err);
    if (!gl) {
        fprintf(stderr, "tyndall render: %s\n", err.msg);
        tyn_scene_release(&s);
        return TYN_EXIT_FAIL;
    }
    static const tyn_render_mode modes[3] = {TYN_MODE_CLASSIC, TYN_MODE_SCATTER, TYN_MODE_FULL};
    int nmodes = all ? 3 : 1, count = frames > 0 ? frames : 1;
    tyn_renderer *r[3] = {NULL, NULL, NULL};
    for (int k = 0; k < nmodes && rc == TYN_EXIT_OK; k++) {
        tyn_renderer_desc dk = d;
        if (all) dk.mode = modes[k];
        if (dk.mode == TYN_MODE_CLASSIC) dk.medium_downsample = 0; /* no medium to downsample */
        r[k] = tyn_renderer_create(&s, &dk, &err);
        if (!r[k]) { fprintf(stderr, "tyndall render: %s: %s\n", scene_name, err.msg); rc = TYN_EXIT_USAGE; }
    }
    double *ms = calloc((size_t)count, sizeof(double)), *cpu = calloc((size_t)count, sizeof(double));
    for (int f = 0; f < count && rc == TYN_EXIT_OK; f++) {
        tyn_image img[3] = {{0}}, joined = {0};
        for (int k = 0; k < nmodes && rc == TYN_EXIT_OK; k++) {
            if (!tyn_renderer_render(r[k], (float)(t + f / fps), &err) || !tyn_renderer_read(r[k], &img[k], &err)) {
                fprintf(stderr, "tyndall render: %s\n", err.msg);
                rc = TYN_EXIT_FAIL;
            } else if (ms && cpu) {
                ms[f] += tyn_renderer_timing(r[k]).frame_ms;
                cpu[f] += tyn_renderer_timing(r[k]).cpu_volumes_ms;
            }
        }
        const tyn_image *outimg = &img[0];
        if (rc == TYN_EXIT_OK && all && tyn_image_alloc(&joined, 3 * img[0].width, img[0].height, &err)) {
            for (int k = 0; k < 3; k++)
                for (int y = 0; y < img[k].height; y++)
                    memcpy(joined.data + 3 * ((size_t)y * joined.width + (size_t)k * img[k].width),
                           img[k].data + 3 * (size_t)y * img[k].width, sizeof(float) * 3 * (size_t)img[k].width);
            outimg = &joined;
        }
        char path[4096];
        if (frames > 0) snprintf(path, sizeof path, out, f);
        else snprintf(path, sizeof path, "%s", out);
        if (rc == TYN_EXIT_OK) {
            bool png = tyn_image_format_is_png(path);
            float e = png ? tyn_cli_exposure(outimg, exposure, &adapted, f == 0 ? 0.0f : (float)(1.0 / fps)) : 1.0f;
            char exposure_note[64] = "";
            if (png) snprintf(exposure_note, sizeof exposure_note, "; exposure %.3g%s", e, exposure > 0 ? "" : frames > 0 ? " (automatic, adapting)" : " (automatic)");
            if (!tyn_cli_write_image("render", outimg, path, e)) {
                rc = TYN_EXIT_FAIL;
            } else if (frames == 0 || f == count - 1) {
                /* the first frame compiles the shaders it uses and fills the caches: apart */
                printf("%s: %dx%d%s on %s; first frame %.1f ms (compiling its shaders)", frames > 0 ? out : path,
                       outimg->width, outimg->height, frames > 0 ? ", all frames" : "", tyn_gl_renderer_string(), ms[0]);
                if (count > 1) {
                    qsort(ms + 1, (size_t)count - 1, sizeof *ms, cmp_double);
                    qsort(cpu + 1, (size_t)count - 1, sizeof *cpu, cmp_double);
                    printf(", then %.1f ms (median of %d), of which shadow volumes on the CPU %.2f ms", ms[1 + (count - 1) / 2],
                           count - 1, cpu[1 + (count - 1) / 2]);
                } else {
                    printf(", of which shadow volumes on the CPU %.2f ms (--frames N for a frame's time)", cpu[0]);
                }
                printf("%s\n", exposure_note);
            }
        }
        for (int k = 0; k < 3; k++) tyn_image_release(&img[k]);
        tyn_image_release(&joined);
    }
    free(ms);
    free(cpu);
    for (int k = 0; k < 3; k++) tyn_renderer_destroy(r[k]);
    tyn_gl_headless_destroy(gl);
    tyn_scene_release(&s);
    return rc;
}
