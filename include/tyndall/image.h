/* tyndall/image.h: float images in and out.
 *
 * Images are linear float RGB, rows stored top to bottom, pixel (x, y) at
 * data[3 * (y * width + x)]. Writers convert to each format's own convention
 * (PFM is bottom-to-top on disk). Functions return false and fill `err` on failure. */
#ifndef TYNDALL_IMAGE_H
#define TYNDALL_IMAGE_H

#include "tyndall/model.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tyn_image {
    int width, height;
    float *data;                    /* 3 * width * height floats, owned */
} tyn_image;

bool tyn_image_alloc(tyn_image *img, int width, int height, tyn_error *err); /* zeroed */
void tyn_image_release(tyn_image *img);

bool tyn_image_write_pfm(const tyn_image *img, const char *path, tyn_error *err);   /* linear float */
bool tyn_image_write_png(const tyn_image *img, const char *path, float exposure, tyn_error *err); /* sRGB 8-bit */

bool tyn_image_read_pfm(const char *path, tyn_image *out, tyn_error *err);           /* RGB or grey PFM */
bool tyn_image_write_hdr(const tyn_image *img, const char *path, tyn_error *err);   /* Radiance RGBE */
/* By extension: .png (sRGB 8-bit after exposure), .pfm, .hdr (linear). */
bool tyn_image_write(const tyn_image *img, const char *path, float exposure, tyn_error *err);
/* whether tyn_image_write knows the path's format: .png, .pfm or .hdr (any case) */
bool tyn_image_format_known(const char *path);

/* Error metrics of a against the reference b (same size):
 *   rel_l1       = sum |a - b| / sum |b| over all pixels and channels
 *   rmse         = sqrt(mean over pixels and channels of (a - b)^2)
 *   frac_over_5  = fraction of pixels whose relative error exceeds 5%
 *   p99_rel      = 99th percentile of the pixels' relative errors
 *   max_abs      = largest |a - b| of any channel
 * A pixel's relative error is sum_c |a - b| / max(sum_c |b|, floor), floor = 1e-3 of the
 * mean of sum_c |b| over the image (so black pixels do not divide by zero). */
typedef struct tyn_image_metrics {
    double rel_l1, rmse, frac_over_5, p99_rel, max_abs;
    long nan_or_inf;                /* non-finite values in a or b (left out of the metrics) */
} tyn_image_metrics;

bool tyn_image_compare(const tyn_image *a, const tyn_image *b, tyn_image_metrics *out, tyn_error *err);
/* The difference as displayed: both images x exposure through the sRGB curve to 8 bits
 * (as tyn_image_write_png does); mean_abs: the mean |a8 - b8| / 255 over pixels and
 * channels; frac_over_2pct: the fraction of pixels with a channel differing by more than
 * 2 % of the 8-bit range. */
bool tyn_image_display_diff(const tyn_image *a, const tyn_image *b, float exposure, double *mean_abs,
                            double *frac_over_2pct, tyn_error *err);
/* The pixels' relative errors as a heat map: 0 black, `full_scale` (e.g. 0.05) and above white. */
bool tyn_image_error_map(const tyn_image *a, const tyn_image *b, float full_scale, tyn_image *out, tyn_error *err);

/* Colour map for heat maps: v in [0, 1] to RGB in [0, 1] (dark blue .. yellow .. white). */
void tyn_heat_color(float v, float rgb[3]);

#ifdef __cplusplus
}
#endif
#endif
