/* tyndall tables: build the model's tables for one phase function, write them as heat
 * maps, and report their size, build time and error against direct quadrature. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "tyndall/image.h"
#include "tyndall/model.h"

static void help(FILE *f)
{
    fprintf(f,
            "usage: tyndall tables [-o DIR] [--phase TYPE] [--g G] [--k K] [--rays N] [--surface-points N]\n"
            "\n"
            "Builds the Gamma tables (direct single scattering) and the surface tables\n"
            "(indirect single scattering, Lambert and Phong r = 1, 1.41, 2, ..., 256) for one\n"
            "phase function, writes them as heat maps (log scale) and prints their size,\n"
            "build time and the error of the float32 table path against double-precision\n"
            "quadrature.\n"
            "\n"
            "  -o, --output DIR      where the PNG files go (default out/tables)\n"
            "  --phase TYPE          isotropic, henyey-greenstein (default), schlick, rayleigh,\n"
            "                        mie-hazy, mie-murky\n"
            "  --g G                 Henyey-Greenstein asymmetry in (-1, 1) (default 0.3)\n"
            "  --k K                 Schlick parameter in (-1, 1) (default 0.3)\n"
            "  --rays N              random rays for the error figure (default 20000)\n"
            "  --surface-points N    surface table points checked per layer (default 6)\n"
            "\n"
            "Files: DIR/gamma.png (head | tail; rows lambda, columns angle),\n"
            "       DIR/surface.png (Lambert, then Phong r = 2^(e/2), e = 0..16; rows mu,\n"
            "       columns angle).\n");
}

/* paints a rows x cols float layer into img at (x0, y0), log scale, scaled up by `zoom` */
static void paint_layer(tyn_image *img, int x0, int y0, const float *v, int rows, int cols, int zoom)
{
    float lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < rows * cols; i++)
        if (v[i] > 0.0f) { lo = fminf(lo, log10f(v[i])); hi = fmaxf(hi, log10f(v[i])); }
    if (!(hi > lo)) hi = lo + 1.0f;
    for (int r = 0; r < rows * zoom; r++)
        for (int c = 0; c < cols * zoom; c++) {
            float x = v[(size_t)(rows - 1 - r / zoom) * cols + c / zoom]; /* lambda/mu grows upwards */
            float rgb[3];
            tyn_heat_color(x > 0.0f ? (log10f(x) - lo) / (hi - lo) : 0.0f, rgb);
            float *px = img->data + 3 * ((size_t)(y0 + r) * img->width + x0 + c);
            memcpy(px, rgb, sizeof rgb);
        }
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double urand(unsigned long long *s)
{
    *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(*s >> 11) * (1.0 / 9007199254740992.0);
}

int tyn_cmd_tables(int argc, char **argv)
{
    const char *outdir = "out/tables";
    const char *phase_name = "henyey-greenstein";
    double g = 0.3, k = 0.3;
    int nrays = 20000, npoints = 6;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { help(stdout); return TYN_EXIT_OK; }
        if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
            if (!val) { fprintf(stderr, "tyndall tables: %s: expected a directory\n", a); return TYN_EXIT_USAGE; }
            outdir = val;
        } else if (!strcmp(a, "--phase")) {
            if (!val) { fprintf(stderr, "tyndall tables: --phase: expected a phase function type\n"); return TYN_EXIT_USAGE; }
            phase_name = val;
        } else if (!strcmp(a, "--g")) {
            if (!tyn_cli_parse_double("tables", a, val, &g)) return TYN_EXIT_USAGE;
        } else if (!strcmp(a, "--k")) {
            if (!tyn_cli_parse_double("tables", a, val, &k)) return TYN_EXIT_USAGE;
        } else if (!strcmp(a, "--rays")) {
            if (!tyn_cli_parse_int("tables", a, val, 1, 10000000, &nrays)) return TYN_EXIT_USAGE;
        } else if (!strcmp(a, "--surface-points")) {
            if (!tyn_cli_parse_int("tables", a, val, 0, 1000, &npoints)) return TYN_EXIT_USAGE;
        } else {
            fprintf(stderr, "tyndall tables: unknown option '%s' (try 'tyndall tables --help')\n", a);
            return TYN_EXIT_USAGE;
        }
        i++;
    }
    tyn_phase_desc desc = {.g = g, .k = k};
    if (!tyn_phase_type_from_name(phase_name, &desc.type) || desc.type == TYN_PHASE_LOBES ||
        desc.type == TYN_PHASE_TABULATED) {
        fprintf(stderr, "tyndall tables: --phase: expected isotropic, henyey-greenstein, schlick, rayleigh, mie-hazy "
                        "or mie-murky, got '%s'\n", phase_name);
        return TYN_EXIT_USAGE;
    }
    tyn_error err;
    tyn_phase ph;
    if (!tyn_phase_init(&desc, &ph, &err)) {
        fprintf(stderr, "tyndall tables: %s\n", err.msg);
        return TYN_EXIT_USAGE;
    }
    tyn_gamma_table gt;
    tyn_surface_tables st;
    if (!tyn_gamma_build(&ph, &gt, &err) || !tyn_surface_build(&gt, &st, &err)) {
        fprintf(stderr, "tyndall tables: %s\n", err.msg);
        return TYN_EXIT_FAIL;
    }
    if (!tyn_cli_make_dirs(outdir)) {
        fprintf(stderr, "tyndall tables: %s: cannot create directory: %s\n", outdir, strerror(errno));
        return TYN_EXIT_FAIL;
    }

    /* heat maps */
    int rc = TYN_EXIT_OK;
    char path[4200];
    tyn_image img;
    if (tyn_image_alloc(&img, 2 * gt.n_angle + 8, gt.n_lambda, &err)) {
        paint_layer(&img, 0, 0, gt.data, gt.n_lambda, gt.n_angle, 1);
        paint_layer(&img, gt.n_angle + 8, 0, gt.data + (size_t)gt.n_lambda * gt.n_angle, gt.n_lambda, gt.n_angle, 1);
        snprintf(path, sizeof path, "%s/gamma.png", outdir);
        if (!tyn_cli_write_image("tables", &img, path, 1.0f)) rc = TYN_EXIT_FAIL;
        tyn_image_release(&img);
    }
    const int zoom = 3, cell = st.n_phi * zoom + 4;
    if (tyn_image_alloc(&img, 6 * cell, 3 * (st.n_mu * zoom + 4), &err)) {
        for (int l = 0; l < st.n_layers; l++)
            paint_layer(&img, (l % 6) * cell, (l / 6) * (st.n_mu * zoom + 4), st.data + (size_t)l * st.n_mu * st.n_phi,
                        st.n_mu, st.n_phi, zoom);
        snprintf(path, sizeof path, "%s/surface.png", outdir);
        if (!tyn_cli_write_image("tables", &img, path, 1.0f)) rc = TYN_EXIT_FAIL;
        tyn_image_release(&img);
    }

    printf("phase function      %s", tyn_phase_type_name(ph.type));
    if (ph.type == TYN_PHASE_HENYEY_GREENSTEIN) printf(" (g = %g)", ph.g);
    if (ph.type == TYN_PHASE_SCHLICK) printf(" (k = %g)", ph.k);
    printf("\ngamma tables        2 x %d x %d float32 + %d phase samples = %.1f KiB, built in %.1f ms\n", gt.n_lambda,
           gt.n_angle, gt.n_phase, tyn_gamma_bytes(&gt) / 1024.0, gt.build_seconds * 1e3);
    printf("surface tables      %d x %d x %d float32 = %.1f KiB, built in %.1f ms\n", st.n_layers, st.n_mu, st.n_phi,
           tyn_surface_bytes(&st) / 1024.0, st.build_seconds * 1e3);
    printf("all tables          %.1f KiB\n", (tyn_gamma_bytes(&gt) + tyn_surface_bytes(&st)) / 1024.0);

    /* DSS error: random whole rays, lambda 1e-4..100, light before/beside/behind the eye.
     * Relative error where the value is at least 1e-6 of the largest, absolute error as
     * a fraction of the largest elsewhere (as the test suite measures it). */
    double *ref = malloc(sizeof(double) * (size_t)nrays), *got = malloc(sizeof(double) * (size_t)nrays);
    double *rel = malloc(sizeof(double) * (size_t)nrays);
    unsigned long long seed = 0x7ab1e5ULL;
    double largest = 0.0;
    for (int i = 0; i < nrays && ref && got && rel; i++) {
        double lam = exp(log(1e-4) + urand(&seed) * log(1e6)), h = exp(log(1e-3) + urand(&seed) * log(1e4));
        double t = h * (urand(&seed) * 200.0 - 100.0);
        double x1 = urand(&seed) < 0.3 ? INFINITY : h * exp(log(1e-2) + urand(&seed) * log(1e4));
        float kf = (float)(lam / h), tf = (float)t, hf = (float)h, x1f = (float)x1;
        ref[i] = tyn_ref_dss_kernel(&ph, kf, tf, hf, 0.0, x1f, 1e-9).value;
        got[i] = tyn_dss_kernel(&gt, kf, tf, hf, 0.0f, x1f);
        largest = fmax(largest, ref[i]);
    }
    int n = 0;
    double small_abs = 0.0;
    for (int i = 0; i < nrays && ref && got && rel; i++) {
        if (ref[i] >= 1e-6 * largest) rel[n++] = fabs(got[i] - ref[i]) / ref[i];
        else small_abs = fmax(small_abs, fabs(got[i] - ref[i]) / largest);
    }
    if (n > 0) {
        qsort(rel, (size_t)n, sizeof *rel, cmp_d);
        printf("L_dss error         %d rays vs quadrature: max %.3e, 99th percentile %.3e, median %.3e\n"
               "                    (%d rays below 1e-6 of the largest value: abs error <= %.2e of it)\n",
               n, rel[n - 1], rel[(size_t)(0.99 * (n - 1))], rel[n / 2], nrays - n, small_abs);
    }
    free(ref);
    free(got);
    free(rel);

    /* surface error at a few points per layer */
    for (int l = 0; l < st.n_layers && npoints > 0; l++) {
        double worst = 0.0;
        for (int p = 0; p < npoints; p++) {
            double mu = 0.05 + 4.0 * p / npoints, phi = 0.1 + 2.9 * (p + 0.5) / npoints;
            double r = l == 0 ? 0.0 : pow(2.0, 0.5 * (l - 1));
            double sref = tyn_ref_surface(&ph, r, mu, phi, 1e-6).value;
            double sgot = l == 0 ? tyn_surface_lambert(&st, (float)mu, (float)phi)
                                : tyn_surface_phong(&st, (float)r, (float)mu, (float)phi);
            if (sref > 1e-12) worst = fmax(worst, fabs(sgot - sref) / sref);
        }
        if (l == 0) printf("surface error       Lambert max %.3e\n                    Phong", worst);
        else printf("%s r=%g %.2e", (l - 1) % 6 == 5 ? "\n                         " : "", pow(2.0, 0.5 * (l - 1)), worst);
    }
    if (npoints > 0) printf("  (%d points each)\n", npoints);
    printf("heat maps           %s/gamma.png, %s/surface.png\n", outdir, outdir);
    tyn_surface_release(&st);
    tyn_gamma_release(&gt);
    tyn_phase_release(&ph);
    return rc;
}
