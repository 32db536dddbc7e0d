/* tyndall bench's parts (docs/bench.md): the methods, one result per method and size, the
 * options; the runner (cmd_bench.c), the reference images and their cache
 * (bench_cache.c), the reporters: crops, JSON, Markdown, plots (bench_report.c). */
#ifndef TYNDALL_BENCH_H
#define TYNDALL_BENCH_H

#include <stdbool.h>
#include <stdio.h>

#include "tyndall/gl.h"
#include "tyndall/image.h"
#include "tyndall/ref.h"

#define BENCH_PI 3.14159265358979323846

typedef struct method {
    const char *name;
    tyn_render_mode mode;
    bool no_iss;
    int steps, fx[3];
    bool effect;                    /* an engine's frame (classic) + tyn_renderer_composite_view */
    int downsample;                 /* effect: tyn_view.downsample; FULL: medium_downsample */
    float refine;                   /* FULL, downsampled: medium_refine */
    const char *twin;               /* downsampled: the method at every pixel that its image is
                                     * compared with (the upsampling's own error) */
    double cutoff;                  /* > 0: radiance_cutoff, this fraction of the reference's mean
                                     * radiance (docs/light-reach.md) */
    int tile;                       /* FROXEL: froxel_tile (0: the grid fx) */
    int march_downsample;           /* RAYMARCH: march_downsample (0: every pixel) */
    bool temporal;                  /* FROXEL: froxel_temporal (a method with history) */
    tyn_shadow_method shadows;      /* FULL: exact volumes, or the cube maps' (--shadow-map's size) */
    tyn_iss_method iss;             /* FULL: the paper's ISS, or the occluded one */
} method;

enum { NMETHODS = 24, MAX_LIST = 16 };

typedef struct result {
    const char *scene;
    int method, width, height, frames;
    double ms_median, ms_min, ms_max;
    double gpu_surface, gpu_shadow, gpu_light, cpu_volumes; /* medians */
    tyn_image_metrics err;
    double cutoff;                  /* the radiance_cutoff it ran with (0: none) */
    int ref_stride;                 /* the reference's sample (ref_sample): 1 pixel per ref_stride^2
                                     * block but the bright ones (1: every pixel) */
    double ref_share;               /* the share of the pixels it rendered */
    bool has_moving;                /* a method with history: a frame inside the moving-light
                                     * sequence against the frame converged at its light positions */
    tyn_image_metrics moving;
    bool has_vs_twin;
    tyn_image_metrics vs_twin;      /* a downsampled method against its twin's image: the
                                     * upsampling's own error */
} result;

typedef struct options {
    const char *scenes[MAX_LIST];
    int nscenes;
    int sizes[MAX_LIST][2];
    int nsizes;
    bool use[NMETHODS];
    int frames, warmup, shadow_map, threads;
    tyn_ref_iss reference;
    long ref_pixels;                /* the reference's most pixels per image (0: every pixel) */
    const char *cache, *out, *json;
    bool plot, quick;
} options;

/* the methods, in the order the bench runs and reports them (cmd_bench.c) */
extern const method METHODS[NMETHODS];

/* bench_cache.c: the reference's mode by name; a scene's label for file names; the
 * reference image of s at w x h, from o->cache when its key matches, else rendered (and
 * cached) */
const char *ref_name(tyn_ref_iss m);
void label_of(const char *scene, char *out, size_t n);
/* The pixels a reference renders at w x h (docs/bench.md): all of them where they number at
 * most o->ref_pixels (or it is 0: mask and weight NULL); else every pixel of the blocks of
 * stride x stride where the pilot (the paper's method's image at t = 0) is bright, and one
 * pixel, at a place drawn per block, of each other block, standing for the block (its
 * weight: the block's pixel count) */
typedef struct ref_sample {
    int width, height, stride;
    unsigned char *mask;            /* w x h, rows from the top: rendered */
    float *weight;                  /* w x h: the pixels each rendered one stands for (0: none) */
    long pixels, dense_pixels;      /* rendered, of which in the bright blocks */
} ref_sample;
/* whether w x h needs a sample (more pixels than o->ref_pixels) */
bool ref_sample_needed(const options *o, int w, int h);
/* pilot: the image at w x h that picks the bright blocks, read only where one is needed */
bool ref_sample_make(const options *o, int w, int h, const tyn_image *pilot, ref_sample *out);
void ref_sample_release(ref_sample *s);
bool reference_image(const options *o, const tyn_scene *s, const char *label, const ref_sample *sample, tyn_image *out);

/* bench_report.c: qsort's order of doubles (the medians, the crops' percentiles); the crops (every method beside the reference, error maps under them),
 * bench.json, bench.md, the plot of error against time per scene */
int cmp_double(const void *a, const void *b);
bool write_crops(const char *path, const tyn_image *ref, const ref_sample *sample, tyn_image *imgs, const result *res,
                 int n, const tyn_scene *s, int w, int h);
bool write_json(const char *path, const options *o, const char *device, const result *res, int n);
void write_markdown(FILE *f, const options *o, const char *device, const result *res, int n);
bool write_plot(const options *o, const char *scene, const char *label, const result *res, int n);

#endif
