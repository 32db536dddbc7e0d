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

/* Colour map for heat maps: v in [0, 1] to RGB in [0, 1] (dark blue .. yellow .. white). */
void tyn_heat_color(float v, float rgb[3]);

#ifdef __cplusplus
}
#endif
#endif
