/* tyndall/ref.h: the CPU reference renderer (Embree): exact single scattering with
 * exact volumetric shadows, the ground truth of every image test. docs/reference-renderer.md
 * says how. Radiance in W/(m^2 sr), linear; the image's rows run top to bottom. */
#ifndef TYNDALL_REF_H
#define TYNDALL_REF_H

#include "tyndall/image.h"
#include "tyndall/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tyn_ref_iss {
    TYN_REF_ISS_OCCLUDED = 0,       /* in-scattering rays stopped by surfaces and shadowed (exact) */
    TYN_REF_ISS_UNOCCLUDED,         /* exactly what the surface tables approximate */
    TYN_REF_ISS_OFF
} tyn_ref_iss;

/* The ISS's E tables (per extinction and phase function, seconds each to build), kept for
 * the contexts given the cache: tools and tests that render one medium many times build
 * them once. Thread-safe; destroy it after the last context that uses it. */
typedef struct tyn_ref_cache tyn_ref_cache;
tyn_ref_cache *tyn_ref_cache_create(void);
void tyn_ref_cache_destroy(tyn_ref_cache *cache);

typedef struct tyn_ref_desc {
    int spp;                        /* N: N x N stratified samples per pixel; 0 = 1 */
    tyn_ref_iss iss;
    int threads;                    /* 0 = every core */
    int width, height;              /* 0 = the scene's */
    float time;                     /* animation time, seconds */
    int visibility_samples;         /* where a light's lit intervals cannot come from its wedges
                                       (docs/reference-renderer.md: past 4 M silhouette edges in
                                       all, or a ray from past their reach), its visibility
                                       samples per ray, each of angle and distance; 0 = 512 */
    bool progress;                  /* a progress bar with ETA on stderr (when it is a terminal) */
    int iss_directions;             /* occluded ISS: most directions per surface point and light; 0 = 512,
                                       else >= TYN_REF_ISS_DIRECTIONS_MIN (fewer is refused) */
    float pixel_offset[2];          /* every sample moved by this many pixels (x right, y down):
                                       the image of a projection jittered by (dx, dy) in NDC
                                       (y up) is the one offset by (-dx W / 2, dy H / 2) */
    tyn_ref_cache *cache;           /* the E tables shared with other contexts; NULL: the
                                       context's own, released with it */
    const unsigned char *pixel_mask; /* NULL: every pixel. Else width x height bytes, rows from
                                       the top: only the pixels whose byte is nonzero are
                                       rendered, the others are NaN (a sample of a large
                                       image, on which its error is estimated at a small
                                       one's cost: tyndall bench's --reference-pixels) */
} tyn_ref_desc;

#define TYN_REF_ISS_DIRECTIONS_MIN 160  /* the occluded ISS cubature's first level */

typedef struct tyn_ref_stats {
    double seconds;
    long shadow_rays;               /* Embree occlusion queries */
    long intervals;                 /* lit intervals integrated */
    double max_rel_error;           /* largest quadrature error estimate relative to its pixel */
    long unconverged;               /* quadratures that hit their interval budget */
    long iss_directions;            /* occluded ISS: secondary rays traced */
} tyn_ref_stats;

bool tyn_ref_render(const tyn_scene *scene, const tyn_ref_desc *desc, tyn_image *out, tyn_ref_stats *stats,
                    tyn_error *err);

/* One camera ray's radiance (for tests): pixel centre (px, py) in pixel units. */
typedef struct tyn_ref_context tyn_ref_context;
tyn_ref_context *tyn_ref_create(const tyn_scene *scene, const tyn_ref_desc *desc, tyn_error *err);
void tyn_ref_destroy(tyn_ref_context *ctx);
void tyn_ref_trace(tyn_ref_context *ctx, const float origin[3], const float dir[3], double rgb[3]);
/* The same ray by brute force: uniform steps of the DSS integrand with an occlusion query
 * per step (n steps over the segment; a ray to infinity is cut at the renderer's x_max). */
void tyn_ref_trace_brute(tyn_ref_context *ctx, const float origin[3], const float dir[3], int steps, double rgb[3]);
void tyn_ref_camera_ray(const tyn_scene *scene, int width, int height, double px, double py, float origin[3], float dir[3]);

#ifdef __cplusplus
}
#endif
#endif
