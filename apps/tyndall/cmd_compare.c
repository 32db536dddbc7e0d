/* tyndall compare A B: error metrics of image A against the reference B. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "tyndall/image.h"

static void help(FILE *f)
{
    fprintf(f,
            "usage: tyndall compare A.pfm B.pfm [--error-map OUT.png] [--full-scale E] [--exposure X]\n"
            "\n"
            "Compares the float image A with the reference B (same size, PFM) and prints:\n"
            "  rel_l1       sum |a - b| / sum |b| over all pixels and channels\n"
            "  rmse         root mean square of a - b\n"
            "  over_5pct    fraction of pixels whose relative error exceeds 5%%\n"
            "  p99_rel      99th percentile of the pixels' relative errors\n"
            "  max_abs      largest absolute difference of any channel\n"
            "A pixel's relative error is sum_c |a - b| / sum_c |b| (floored at 1e-3 of the\n"
            "image's mean, so that black pixels do not divide by zero).\n"
            "\n"
            "  --error-map OUT.png   write the pixels' relative errors as a heat map\n"
            "  --full-scale E        relative error shown white in the map (default 0.05)\n"
            "  --exposure X          also the difference as displayed: both images x X as 8-bit sRGB\n"
            "                        (what tyndall render --exposure X writes to PNG):\n"
            "    display_mean_abs    mean |a - b| over pixels and channels, as a fraction of 255\n"
            "    display_over_2pct   fraction of pixels with a channel differing by more than 2%% of 255\n");
}

int tyn_cmd_compare(int argc, char **argv)
{
    const char *files[2] = {NULL, NULL}, *map = NULL;
    double scale = 0.05, exposure = -1;
    int nf = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { help(stdout); return TYN_EXIT_OK; }
        if (!strcmp(a, "--error-map")) {
            if (!tyn_cli_output_image("compare", a, i + 1 < argc ? argv[i + 1] : NULL, &map)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--full-scale")) {
            if (!tyn_cli_parse_double("compare", a, i + 1 < argc ? argv[i + 1] : NULL, &scale)) return TYN_EXIT_USAGE;
            i++;
            if (!(scale > 0)) { fprintf(stderr, "tyndall compare: --full-scale: expected a number > 0\n"); return TYN_EXIT_USAGE; }
        } else if (!strcmp(a, "--exposure")) {
            if (!tyn_cli_parse_double("compare", a, i + 1 < argc ? argv[i + 1] : NULL, &exposure)) return TYN_EXIT_USAGE;
            i++;
            if (!(exposure > 0)) { fprintf(stderr, "tyndall compare: --exposure: expected a number > 0\n"); return TYN_EXIT_USAGE; }
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "tyndall compare: unknown option '%s' (try 'tyndall compare --help')\n", a);
            return TYN_EXIT_USAGE;
        } else if (nf < 2) {
            files[nf++] = a;
        } else {
            fprintf(stderr, "tyndall compare: expected two images, got a third: '%s'\n", a);
            return TYN_EXIT_USAGE;
        }
    }
    if (nf != 2) { fprintf(stderr, "tyndall compare: expected two images (try 'tyndall compare --help')\n"); return TYN_EXIT_USAGE; }
    tyn_image a, b;
    tyn_error err;
    if (!tyn_image_read_pfm(files[0], &a, &err)) { fprintf(stderr, "tyndall compare: %s\n", err.msg); return TYN_EXIT_USAGE; }
    if (!tyn_image_read_pfm(files[1], &b, &err)) {
        fprintf(stderr, "tyndall compare: %s\n", err.msg);
        tyn_image_release(&a);
        return TYN_EXIT_USAGE;
    }
    tyn_image_metrics m;
    int rc = TYN_EXIT_OK;
    if (!tyn_image_compare(&a, &b, &m, &err)) {
        fprintf(stderr, "tyndall compare: %s and %s: %s\n", files[0], files[1], err.msg);
        rc = TYN_EXIT_USAGE;
    } else {
        printf("rel_l1     %.6g\nrmse       %.6g\nover_5pct  %.6g\np99_rel    %.6g\nmax_abs    %.6g\n", m.rel_l1, m.rmse,
               m.frac_over_5, m.p99_rel, m.max_abs);
        if (m.nan_or_inf) printf("non-finite %ld values in %s or %s\n", m.nan_or_inf, files[0], files[1]);
        double dm, d2;
        if (exposure > 0 && tyn_image_display_diff(&a, &b, (float)exposure, &dm, &d2, &err))
            printf("display_mean_abs  %.6g\ndisplay_over_2pct %.6g\n", dm, d2);
        if (map) {
            tyn_image e;
            if (!tyn_image_error_map(&a, &b, (float)scale, &e, &err)) {
                fprintf(stderr, "tyndall compare: %s\n", err.msg);
                rc = TYN_EXIT_FAIL;
            } else if (!tyn_cli_write_image("compare", &e, map, 1.0f)) {
                rc = TYN_EXIT_FAIL;
            }
            tyn_image_release(&e);
        }
    }
    tyn_image_release(&a);
    tyn_image_release(&b);
    return rc;
}
