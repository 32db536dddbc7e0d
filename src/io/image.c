/* Images: PFM and PNG writers (stb_image_write from Debian's libstb). */
#include "tyndall/image.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <stb_image_write.h>

#include "base/base.h"

static bool isspace_ascii(int c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }

static void set_err(tyn_error *err, const char *fmt, const char *a, const char *b)
{
    if (err) snprintf(err->msg, sizeof err->msg, fmt, a, b);
}

bool tyn_image_alloc(tyn_image *img, int width, int height, tyn_error *err)
{
    memset(img, 0, sizeof *img);
    if (width <= 0 || height <= 0 || width > 65536 || height > 65536) {
        if (err) snprintf(err->msg, sizeof err->msg, "image: size %dx%d is outside 1..65536", width, height);
        return false;
    }
    img->data = calloc((size_t)width * height * 3, sizeof(float));
    if (!img->data) {
        if (err) snprintf(err->msg, sizeof err->msg, "image: out of memory for %dx%d", width, height);
        return false;
    }
    img->width = width;
    img->height = height;
    return true;
}

void tyn_image_release(tyn_image *img)
{
    if (!img) return;
    free(img->data);
    memset(img, 0, sizeof *img);
}

bool tyn_image_write_pfm(const tyn_image *img, const char *path, tyn_error *err)
{
    FILE *f = fopen(path, "wb");
    if (!f) { set_err(err, "%s: cannot open for writing: %s", path, strerror(errno)); return false; }
    fprintf(f, "PF\n%d %d\n-1.0\n", img->width, img->height);
    bool ok = true;
    for (int y = img->height - 1; y >= 0 && ok; y--) /* PFM rows run bottom to top */
        ok = fwrite(img->data + (size_t)y * img->width * 3, sizeof(float), (size_t)img->width * 3, f) ==
             (size_t)img->width * 3;
    if (fclose(f) != 0) ok = false;
    if (!ok) set_err(err, "%s: write failed: %s", path, strerror(errno));
    return ok;
}

static uint8_t to_srgb8(float v)
{
    if (!(v > 0.0f)) return 0;
    if (v >= 1.0f) return 255;
    float s = v <= 0.0031308f ? 12.92f * v : 1.055f * powf(v, 1.0f / 2.4f) - 0.055f;
    return (uint8_t)lrintf(s * 255.0f);
}

/* stb writes through this into a file we opened, so that a failure has its errno */
typedef struct file_sink { FILE *f; bool failed; int error; } file_sink;
static void to_file(void *ctx, void *data, int size)
{
    file_sink *s = ctx;
    if (!s->failed && fwrite(data, 1, (size_t)size, s->f) != (size_t)size) {
        s->failed = true;
        s->error = errno;
    }
}

static bool sink_open(file_sink *s, const char *path, const char *kind, tyn_error *err)
{
    s->failed = false;
    s->f = fopen(path, "wb");
    if (!s->f) {
        if (err) snprintf(err->msg, sizeof err->msg, "%s: cannot write %s: %s", path, kind, strerror(errno));
        return false;
    }
    return true;
}

static bool sink_close(file_sink *s, int stb_ok, const char *path, const char *kind, tyn_error *err)
{
    if (fclose(s->f) != 0 && !s->failed) { s->failed = true; s->error = errno; }
    if (s->failed || !stb_ok) {
        if (err)
            snprintf(err->msg, sizeof err->msg, "%s: cannot write %s: %s", path, kind,
                     s->failed ? strerror(s->error) : "the encoder failed");
        return false;
    }
    return true;
}

bool tyn_image_write_png(const tyn_image *img, const char *path, float exposure, tyn_error *err)
{
    size_t n = (size_t)img->width * img->height * 3;
    uint8_t *px = malloc(n);
    if (!px) { set_err(err, "%s: out of memory%s", path, ""); return false; }
    for (size_t i = 0; i < n; i++) px[i] = to_srgb8(img->data[i] * exposure);
    file_sink s;
    if (!sink_open(&s, path, "PNG", err)) { free(px); return false; }
    int ok = stbi_write_png_to_func(to_file, &s, img->width, img->height, 3, px, img->width * 3);
    free(px);
    return sink_close(&s, ok, path, "PNG", err);
}

void tyn_heat_color(float v, float rgb[3])
{
    static const float stops[5][3] = {{0.02f, 0.02f, 0.15f}, {0.35f, 0.05f, 0.55f}, {0.85f, 0.25f, 0.25f},
                                      {0.98f, 0.75f, 0.15f}, {1.0f, 1.0f, 0.9f}};
    if (!(v > 0.0f)) v = 0.0f;
    if (v > 1.0f) v = 1.0f;
    float s = v * 4.0f;
    int i = (int)s;
    if (i > 3) i = 3;
    float w = s - (float)i;
    for (int c = 0; c < 3; c++) rgb[c] = stops[i][c] + (stops[i + 1][c] - stops[i][c]) * w;
}

bool tyn_image_write_hdr(const tyn_image *img, const char *path, tyn_error *err)
{
    file_sink s;
    if (!sink_open(&s, path, "Radiance HDR", err)) return false;
    int ok = stbi_write_hdr_to_func(to_file, &s, img->width, img->height, 3, img->data);
    return sink_close(&s, ok, path, "Radiance HDR", err);
}

bool tyn_image_format_known(const char *path)
{
    return path && (tyn__has_suffix(path, ".png") || tyn__has_suffix(path, ".pfm") || tyn__has_suffix(path, ".hdr"));
}

bool tyn_image_format_is_png(const char *path) { return path && tyn__has_suffix(path, ".png"); }

bool tyn_image_write(const tyn_image *img, const char *path, float exposure, tyn_error *err)
{
    if (tyn__has_suffix(path, ".png")) return tyn_image_write_png(img, path, exposure, err);
    if (tyn__has_suffix(path, ".pfm")) return tyn_image_write_pfm(img, path, err);
    if (tyn__has_suffix(path, ".hdr")) return tyn_image_write_hdr(img, path, err);
    set_err(err, "%s: unknown image format (expected .png, .pfm or .hdr)%s", path, "");
    return false;
}

/* Rec. 709's weights */
static double luminance(const float *rgb) { return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]; }

float tyn_image_auto_exposure(const tyn_image *img, float key)
{
    if (!img || !img->data || img->width <= 0 || img->height <= 0) return 1.0f;
    if (!(key > 0)) key = TYN_EXPOSURE_KEY;
    size_t n = (size_t)img->width * (size_t)img->height;
    double top = 0;
    for (size_t i = 0; i < n; i++) {
        double y = luminance(img->data + 3 * i);
        if (isfinite(y) && y > top) top = y;
    }
    if (!(top > 0) || !isfinite(top)) return 1.0f;
    /* the log-average, and a histogram of log2(y / top) in 1/64 stops down to the range's
     * floor for the percentile (pixels below the floor, black and non-finite ones count in
     * the percentile's total) */
    enum { BINS_PER_STOP = 64, STOPS = 16, BINS = BINS_PER_STOP * STOPS };
    static const double ln2 = 0.69314718055994530942;
    size_t hist[BINS] = {0}, used = 0;
    double floor_y = top * TYN_EXPOSURE_RANGE, sum = 0, log_top = log(top);
    for (size_t i = 0; i < n; i++) {
        double y = luminance(img->data + 3 * i);
        if (!(isfinite(y) && y > 0 && y >= floor_y)) continue;
        double l = log(y);
        sum += l;
        used++;
        int b = (int)floor((l - log_top) / ln2 * BINS_PER_STOP) + BINS; /* 0 .. BINS: BINS is the top itself */
        hist[b < 0 ? 0 : b >= BINS ? BINS - 1 : b]++;
    }
    double e = key / exp(sum / (double)used);
    size_t over = 0, allowed = (size_t)(TYN_EXPOSURE_CLIP * (double)n);
    for (int b = BINS - 1; b >= 0; b--) {
        over += hist[b];
        if (over > allowed) { /* this bin holds the percentile: its upper edge to white */
            double y = top * exp2((double)(b + 1 - BINS) / BINS_PER_STOP);
            if (1.0 / y < e) e = 1.0 / y;
            break;
        }
    }
    return isfinite(e) && e > 0 && e < 3.0e38 ? (float)e : 1.0f;
}

float tyn_exposure_adapt(float current, float target, float dt)
{
    if (!(current > 0) || !isfinite(current)) return target;
    if (!(target > 0) || !isfinite(target)) return current;
    double a = 1.0 - exp(-fmax(dt, 0.0f) / TYN_EXPOSURE_ADAPT_S);
    return (float)exp2(log2(current) + a * (log2(target) - log2(current)));
}

bool tyn_image_read_pfm(const char *path, tyn_image *out, tyn_error *err)
{
    memset(out, 0, sizeof *out);
    FILE *f = fopen(path, "rb");
    if (!f) { set_err(err, "%s: cannot open: %s", path, strerror(errno)); return false; }
    char kind[3] = {0};
    int w = 0, h = 0;
    double scale = 0;
    int c = 0;
    bool ok = fscanf(f, "%2s", kind) == 1 && (!strcmp(kind, "PF") || !strcmp(kind, "Pf")) &&
              fscanf(f, "%d %d %lf", &w, &h, &scale) == 3 && (c = fgetc(f)) != EOF && isspace_ascii(c) && w > 0 &&
              h > 0 && w <= 65536 && h <= 65536 && scale != 0.0 && isfinite(scale);
    if (!ok) {
        fclose(f);
        set_err(err, "%s: not a PFM file (expected 'PF' or 'Pf', width, height, scale)%s", path, "");
        return false;
    }
    int nc = kind[1] == 'F' ? 3 : 1;
    if (!tyn_image_alloc(out, w, h, err)) { fclose(f); return false; }
    size_t row = (size_t)w * nc;
    float *buf = malloc(sizeof(float) * row);
    bool little = scale < 0;
    for (int y = 0; y < h && ok; y++) {
        if (!buf || fread(buf, sizeof(float), row, f) != row) { ok = false; break; }
        for (size_t i = 0; i < row; i++) {
            uint32_t u;
            memcpy(&u, &buf[i], 4);
            uint16_t probe = 1;
            bool host_little = *(uint8_t *)&probe == 1;
            if (little != host_little) u = (u >> 24) | ((u >> 8) & 0xff00) | ((u << 8) & 0xff0000) | (u << 24);
            memcpy(&buf[i], &u, 4);
        }
        float *dst = out->data + (size_t)(h - 1 - y) * w * 3; /* bottom-to-top on disk */
        for (int x = 0; x < w; x++)
            for (int k = 0; k < 3; k++) dst[3 * x + k] = buf[(size_t)x * nc + (nc == 3 ? k : 0)];
    }
    free(buf);
    fclose(f);
    if (!ok) {
        tyn_image_release(out);
        set_err(err, "%s: truncated PFM file%s", path, "");
    }
    return ok;
}

static int cmp_float(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}

/* every pixel's relative error; w (NULL: every pixel once) weighs the mean of the finite
 * pixels that sets the floor, and a pixel of weight 0 is left out (its error 0) */
static float *pixel_rel_errors(const tyn_image *a, const tyn_image *b, const float *w)
{
    size_t n = (size_t)a->width * a->height;
    double mean = 0, sw = 0;
    for (size_t i = 0; i < n; i++) {
        double wi = w ? w[i] : 1;
        double v = fabs(b->data[3 * i]) + fabs(b->data[3 * i + 1]) + fabs(b->data[3 * i + 2]);
        if (!(wi > 0) || !isfinite(v)) continue; /* (a non-finite pixel is reported, not averaged) */
        mean += wi * v;
        sw += wi;
    }
    mean = sw > 0 ? mean / sw : 0;
    double floor_v = mean > 0 ? 1e-3 * mean : 1e-30;
    float *e = malloc(sizeof(float) * n);
    if (!e) return NULL;
    for (size_t i = 0; i < n; i++) {
        if (w && !(w[i] > 0)) {
            e[i] = 0;
            continue;
        }
        double num = 0, den = 0;
        for (int c = 0; c < 3; c++) {
            num += fabs((double)a->data[3 * i + c] - b->data[3 * i + c]);
            den += fabs(b->data[3 * i + c]);
        }
        double r = num / (den > floor_v ? den : floor_v);
        e[i] = isfinite(r) ? (float)r : 1e30f;
    }
    return e;
}

typedef struct weighted_error { float e, w; } weighted_error;

static int cmp_weighted(const void *a, const void *b) { return cmp_float(&((const weighted_error *)a)->e, &((const weighted_error *)b)->e); }

bool tyn_image_compare_weighted(const tyn_image *a, const tyn_image *b, const float *w, tyn_image_metrics *m,
                                tyn_error *err)
{
    memset(m, 0, sizeof *m);
    if (a->width != b->width || a->height != b->height) {
        if (err) snprintf(err->msg, sizeof err->msg, "images differ in size: %dx%d and %dx%d", a->width, a->height, b->width, b->height);
        return false;
    }
    size_t n = (size_t)a->width * a->height, counted = 0;
    double sd = 0, sb = 0, sq = 0, sw = 0;
    for (size_t p = 0; p < n; p++) {
        double wp = w ? w[p] : 1;
        if (!(wp > 0)) continue;
        sw += wp;
        counted++;
        for (int c = 0; c < 3; c++) {
            double x = a->data[3 * p + c], y = b->data[3 * p + c];
            /* either image (a NaN in the reference would otherwise read as no error at all) */
            if (!isfinite(x) || !isfinite(y)) { m->nan_or_inf++; continue; }
            double d = fabs(x - y);
            sd += wp * d;
            sb += wp * fabs(y);
            sq += wp * d * d;
            if (d > m->max_abs) m->max_abs = d;
        }
    }
    m->rel_l1 = sb > 0 ? sd / sb : (sd > 0 ? INFINITY : 0.0);
    m->rmse = sw > 0 ? sqrt(sq / (3.0 * sw)) : 0;
    float *e = pixel_rel_errors(a, b, w);
    weighted_error *we = w ? malloc(sizeof *we * (counted ? counted : 1)) : NULL;
    if (!e || (w && !we)) {
        free(e);
        if (err) snprintf(err->msg, sizeof err->msg, "out of memory");
        return false;
    }
    double over = 0;
    for (size_t i = 0, k = 0; i < n; i++) {
        double wi = w ? w[i] : 1;
        if (!(wi > 0)) continue;
        over += e[i] > 0.05f ? wi : 0;
        if (we) we[k++] = (weighted_error){e[i], (float)wi};
    }
    m->frac_over_5 = sw > 0 ? over / sw : 0;
    if (!w) { /* the 99th percentile: the pixel at 0.99 (n - 1) in order */
        qsort(e, n, sizeof *e, cmp_float);
        m->p99_rel = e[(size_t)(0.99 * (double)(n - 1))];
    } else if (counted) { /* the first whose weight with the smaller ones' reaches 99 % */
        qsort(we, counted, sizeof *we, cmp_weighted);
        double cum = 0;
        size_t k = 0;
        while (k + 1 < counted && (cum += we[k].w) < 0.99 * sw) k++;
        m->p99_rel = we[k].e;
    }
    free(we);
    free(e);
    return true;
}

bool tyn_image_compare(const tyn_image *a, const tyn_image *b, tyn_image_metrics *m, tyn_error *err)
{
    return tyn_image_compare_weighted(a, b, NULL, m, err);
}

bool tyn_image_display_diff(const tyn_image *a, const tyn_image *b, float exposure, double *mean_abs,
                            double *frac_over_2pct, tyn_error *err)
{
    if (a->width != b->width || a->height != b->height) {
        if (err)
            snprintf(err->msg, sizeof err->msg, "images differ in size: %dx%d and %dx%d", a->width, a->height, b->width,
                     b->height);
        return false;
    }
    size_t n = (size_t)a->width * a->height;
    double sum = 0;
    size_t over = 0;
    for (size_t i = 0; i < n; i++) {
        int worst = 0;
        for (int c = 0; c < 3; c++) {
            int d = abs((int)to_srgb8(a->data[3 * i + c] * exposure) - (int)to_srgb8(b->data[3 * i + c] * exposure));
            sum += d;
            if (d > worst) worst = d;
        }
        over += worst > 0.02 * 255;
    }
    *mean_abs = sum / (3.0 * (double)n * 255.0);
    *frac_over_2pct = (double)over / (double)n;
    return true;
}

bool tyn_image_error_map(const tyn_image *a, const tyn_image *b, float full_scale, tyn_image *out, tyn_error *err)
{
    if (a->width != b->width || a->height != b->height) {
        if (err) snprintf(err->msg, sizeof err->msg, "images differ in size");
        return false;
    }
    if (!tyn_image_alloc(out, a->width, a->height, err)) return false;
    float *e = pixel_rel_errors(a, b, NULL);
    if (!e) { tyn_image_release(out); return false; }
    for (size_t i = 0; i < (size_t)a->width * a->height; i++) tyn_heat_color(e[i] / full_scale, out->data + 3 * i);
    free(e);
    return true;
}
