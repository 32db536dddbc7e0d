/* tyndall bench's reports (bench.h): the crops, bench.json, bench.md and the plots. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wshadow"
#include <stb_easy_font.h>
#pragma GCC diagnostic pop

#include "bench.h"
#include "cli.h"

int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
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

/* a sampled image (the reference's, or an error map against it) shown whole: each block
 * of the sample that is not rendered whole given its one pixel's value */
static void fill_blocks(tyn_image *img, const ref_sample *sample)
{
    int w = img->width, h = img->height, n = sample->stride;
    for (int by = 0; by < h; by += n)
        for (int bx = 0; bx < w; bx += n) {
            float v[3] = {0, 0, 0};
            int rendered = 0, all = 0;
            for (int y = by; y < by + n && y < h; y++)
                for (int x = bx; x < bx + n && x < w; x++, all++)
                    if (sample->mask[(size_t)y * w + x]) {
                        memcpy(v, img->data + 3 * ((size_t)y * w + x), sizeof v);
                        rendered++;
                    }
            if (rendered == all) continue;
            for (int y = by; y < by + n && y < h; y++)
                for (int x = bx; x < bx + n && x < w; x++) memcpy(img->data + 3 * ((size_t)y * w + x), v, sizeof v);
        }
}

bool write_crops(const char *path, const tyn_image *sampled_ref, const ref_sample *sample, tyn_image *imgs,
                 const result *res, int n, const tyn_scene *s, int w, int h)
{
    tyn_image shown = {0};
    tyn_error err;
    const tyn_image *ref = sampled_ref;
    if (sample->mask) { /* the sample's blocks, for the eye and the exposure */
        if (!tyn_image_alloc(&shown, w, h, &err)) return false;
        memcpy(shown.data, sampled_ref->data, sizeof(float) * 3 * (size_t)w * h);
        fill_blocks(&shown, sample);
        ref = &shown;
    }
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
    if (!tyn_image_alloc(&out, cols * tw, rows * th_, &err)) {
        if (shown.data) tyn_image_release(&shown);
        return false;
    }
    for (int k = 0; k <= n; k++) {
        int tx = (k % cols) * tw + 2, ty = (k / cols) * th_;
        const tyn_image *img = k == 0 ? ref : &imgs[k - 1];
        char text[128];
        if (k == 0 && sample->mask)
            snprintf(text, sizeof text, "reference 1 in %d x%.3g", sample->stride * sample->stride, exposure);
        else if (k == 0) snprintf(text, sizeof text, "reference x%.3g", exposure);
        else snprintf(text, sizeof text, "%s  L1 %.3g", METHODS[res[k - 1].method].name, res[k - 1].err.rel_l1);
        draw_text(&out, tx + 2, ty + 3, text);
        blit(&out, tx, ty + label, img, x0, y0, cw, ch, exposure);
        tyn_image e;
        if (tyn_image_error_map(img, sampled_ref, 0.05f, &e, &err)) {
            if (sample->mask) fill_blocks(&e, sample);
            blit(&out, tx, ty + label + ch + 2, &e, x0, y0, cw, ch, 1.0f);
            tyn_image_release(&e);
        }
    }
    bool ok = tyn_image_write_png(&out, path, 1.0f, &err);
    if (!ok) fprintf(stderr, "tyndall bench: %s\n", err.msg);
    tyn_image_release(&out);
    if (shown.data) tyn_image_release(&shown);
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

bool write_json(const char *path, const options *o, const char *device, const result *res, int n)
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
        if (r->cutoff > 0) {
            fprintf(f, ", \"radiance_cutoff\": ");
            json_number(f, r->cutoff);
        }
        if (r->has_moving) {
            fprintf(f, ", \"moving_vs_still_rel_l1\": ");
            json_number(f, r->moving.rel_l1);
            fprintf(f, ", \"moving_vs_still_p99_rel_error\": ");
            json_number(f, r->moving.p99_rel);
        }
        if (r->has_vs_twin) {
            fprintf(f, ", \"twin\": \"%s\", \"vs_twin_rel_l1\": ", METHODS[r->method].twin);
            json_number(f, r->vs_twin.rel_l1);
            fprintf(f, ", \"vs_twin_p99_rel_error\": ");
            json_number(f, r->vs_twin.p99_rel);
        }
        fprintf(f, ", \"non_finite\": %ld, \"reference\": \"%s\", \"reference_block\": %d, \"reference_share\": ",
                r->err.nan_or_inf, ref_name(o->reference), r->ref_stride > 1 ? r->ref_stride : 1);
        json_number(f, r->ref_stride > 1 ? r->ref_share : 1.0);
        fprintf(f, ", \"device\": ");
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

void write_markdown(FILE *f, const options *o, const char *device, const result *res, int n)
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
            int stride = 1;
            double share = 1;
            for (int i = 0; i < n; i++) {
                const result *r = &res[i];
                if (strcmp(r->scene, o->scenes[si]) || r->width != w || r->height != h) continue;
                if (r->ref_stride > 1) stride = r->ref_stride, share = r->ref_share;
                fprintf(f, "| %s | %.2f (%.2f-%.2f) | %.2f | %.2f | %.2f | %.2f | %.3g | %.3g | %.2f%% |\n",
                        METHODS[r->method].name, r->ms_median, r->ms_min, r->ms_max, r->gpu_surface, r->gpu_shadow,
                        r->gpu_light, r->cpu_volumes, r->err.rel_l1, r->err.p99_rel, 100 * r->err.frac_over_5);
            }
            if (stride > 1)
                fprintf(f, "\nThe errors: on the reference's sample (--reference-pixels), %.1f %% of the pixels: one in "
                           "each %d x %d block, every pixel of the bright blocks.\n", 100 * share, stride, stride);
            for (int i = 0; i < n; i++) {
                const result *r = &res[i];
                if (strcmp(r->scene, o->scenes[si]) || r->width != w || r->height != h || !r->has_vs_twin) continue;
                fprintf(f, "\n%s against %s (the upsampling's own error): rel L1 %.3g, p99 rel %.3g, "
                           "pixels > 5%% %.2f%%\n", METHODS[r->method].name, METHODS[r->method].twin, r->vs_twin.rel_l1,
                        r->vs_twin.p99_rel, 100 * r->vs_twin.frac_over_5);
            }
            for (int i = 0; i < n; i++) {
                const result *r = &res[i];
                if (strcmp(r->scene, o->scenes[si]) || r->width != w || r->height != h || !r->has_moving) continue;
                fprintf(f, "\n%s, a frame inside the moving-light sequence against still frames at its light "
                           "positions (its ghosting): rel L1 %.3g, p99 rel %.3g, pixels > 5%% %.2f%%\n",
                        METHODS[r->method].name, r->moving.rel_l1, r->moving.p99_rel, 100 * r->moving.frac_over_5);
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

bool write_plot(const options *o, const char *scene, const char *label, const result *res, int n)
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
