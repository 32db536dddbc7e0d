/* tyndall/image.h: float images in and out.
 *
 * Images are linear float RGB, rows stored top to bottom, pixel (x, y) at
 * data[3 * (y * width + x)]. Writers convert to each format's own convention
 * (PFM is bottom-to-top on disk). Functions return false and fill `err` on failure. */
#ifndef TYNDALL_IMAGE_H
#define TYNDALL_IMAGE_H

#include "tyndall/error.h"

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
/* whether it writes PNG there (.png, any case): the one format an exposure changes */
bool tyn_image_format_is_png(const char *path);

/* Automatic exposure, as engines' eye adaptation does it: the exposure that maps the
 * image's log-average luminance (Rec. 709 weights: 0.2126 R + 0.7152 G + 0.0722 B) to
 * middle grey `key` (TYN_EXPOSURE_KEY, 0.18, when key <= 0), but no brighter than puts
 * the brightest TYN_EXPOSURE_CLIP (1 %) of the pixels at white: fog at night is mostly
 * dark, and its log-average alone would wash the glow of every light out. Pixels that are
 * not finite, and pixels darker than TYN_EXPOSURE_RANGE (2^-16) times the brightest, are
 * left out of the average, so that scaling every radiance by s scales the exposure by
 * 1/s (to 1/64 stop, the percentile's bins) and the written PNG stays the same. 1 for an
 * image with no pixel left (all black). */
#define TYN_EXPOSURE_KEY 0.18f
#define TYN_EXPOSURE_CLIP 0.01f
#define TYN_EXPOSURE_RANGE 1.52587890625e-5f
float tyn_image_auto_exposure(const tyn_image *img, float key);
/* One step of eye adaptation: from `current` toward `target` over dt seconds, in log2
 * space, with time constant TYN_EXPOSURE_ADAPT_S (0.4 s); current <= 0 (none yet) jumps
 * to target. The viewer does this every frame, `render --frames` every frame at 1/fps. */
#define TYN_EXPOSURE_ADAPT_S 0.4f
float tyn_exposure_adapt(float current, float target, float dt);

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
/* The same, each pixel counted w[i] times (w: width x height weights, rows as the
 * images'; a pixel of weight 0 is left out, its values unread): estimates of the whole
 * image's metrics from a weighted sample of its pixels (a pixel of weight k standing for
 * k); the 99th percentile is the first error, in order, whose weight and the smaller
 * ones' reach 99 % of the total. NULL: tyn_image_compare. */
bool tyn_image_compare_weighted(const tyn_image *a, const tyn_image *b, const float *w, tyn_image_metrics *out,
                                tyn_error *err);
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
