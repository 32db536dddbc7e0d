/* Images: PFM and PNG writers (stb_image_write from Debian's libstb). */
#include "tyndall/image.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <stb_image_write.h>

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

bool tyn_image_write_png(const tyn_image *img, const char *path, float exposure, tyn_error *err)
{
    size_t n = (size_t)img->width * img->height * 3;
    uint8_t *px = malloc(n);
    if (!px) { set_err(err, "%s: out of memory%s", path, ""); return false; }
    for (size_t i = 0; i < n; i++) px[i] = to_srgb8(img->data[i] * exposure);
    int ok = stbi_write_png(path, img->width, img->height, 3, px, img->width * 3);
    free(px);
    if (!ok) { set_err(err, "%s: cannot write PNG%s", path, ""); return false; }
    return true;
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
