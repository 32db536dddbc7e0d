/* The reference renderer's own parts (tyn__ref_ prefix, not installed): the context,
 * the rays' geometry, and what its files call of each other. ref.c: the context and the
 * image loop; scene.c: Embree's scenes, visibility and the lit intervals; direct.c: the
 * light a view ray receives (radiance); iss.c: the indirect single scattering. The
 * only files that include Embree. */
#ifndef TYN_REF_INTERNAL_H
#define TYN_REF_INTERNAL_H

#include "tyndall/ref.h"

#include <embree3/rtcore.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdbool.h>

#include "model/internal.h"

#define ISS_N_MU 256
#define ISS_MU0 1e-3
#define LOBE_N_PHI 1024 /* Phong azimuthal kernels tabulated over phi_R in [0, pi], cubic */
#define ISS_PIXEL_TOL 2e-3  /* occluded ISS: error target relative to the pixel, all lights together */
#define ISS_VIS_SAMPLES 32   /* visibility samples along a secondary ray, each of angle and distance */
#define ISS_BRUTE_STEPS 1500 /* brute force: uniform steps along each secondary ray */

typedef struct iss_table {
    double k;                       /* extinction this table is for */
    double mu_max, scale;           /* row = asinh(mu / MU0) * scale */
    double *e;                      /* [ISS_N_MU][n_psi]: E(mu, psi) e^{mu} */
} iss_table;

struct tyn_ref_context {
    const tyn_scene *scene;
    tyn_ref_desc desc;
    int width, height;
    RTCDevice device;
    RTCScene rtc;                   /* everything: what camera rays see */
    RTCScene shadow;                /* the objects that cast shadows: what shadow rays test */
    RTCScene *wedges;               /* per light: its casters' edges, each extruded away from it
                                     * into a quad (NULL: none, or too many: visibility sampled) */
    double wedge_mid[3], wedge_radius;  /* the geometry's middle; how far the wedges reach */
    double wedge_reach;             /* the span and the eye's and the lights' distances from it */
    float **normals;                /* per object: 9 per triangle, world space */
    tyn_light *lights;
    tyn_medium medium;
    double span;                    /* diagonal of the geometry's bounds */
    int n_psi;
    const double *psi, *psi_w;
    iss_table iss[3];
    int iss_of_channel[3];
    double **lobe;                  /* per material with a specular lobe: [n_psi][LOBE_N_PHI] */
    double iss_tol;                 /* occluded ISS: target error relative to the unoccluded value */
    int iss_budget;                 /* occluded ISS: integrand evaluations per surface point and light */
    atomic_long iss_evals;
    atomic_long shadow_rays, intervals, unconverged;
    double max_rel_error;
    pthread_mutex_t lock;
    tyn_ref_cache *cache;           /* desc.cache, or its own (own_cache) */
    bool own_cache;
};

typedef struct ray_geom { double o[3], u[3], t, h; } ray_geom;

/* the casters' edges in world space, each once per mesh (its vertices welded by place):
 * 12 floats an edge (its ends a and b, the third vertices of its first two triangles)
 * and how many triangles it has (1: an open mesh's border; 3: three or more) */
typedef struct ref_edges { float *v; unsigned char *tris; size_t n, cap; } ref_edges;
/* appends a placed mesh's edges (world-space vertices, its triangles' indices) */
void tyn__ref_add_edges(ref_edges *e, const float *world, const unsigned *indices, int num_triangles);
/* every light's wedges (c->wedges), extruded to c->wedge_radius; false: Embree failed */
bool tyn__ref_build_wedges(tyn_ref_context *c, const ref_edges *e);

/* A spot light's cone (made once per light and ray) and its falloff at a point; NULL
 * stands for a point light (falloff 1) */
typedef struct spot_ray { double o[3], u[3], s[3], a[3], ci, co; } spot_ray;

/* the kernel's weight for a light outside the medium's box: e^{-k l} for its light's path
 * l inside the box instead of the kernel's e^{-k r}, times a spot's falloff */
typedef struct box_light { spot_ray *spot; const tyn_medium *m; const float *s; const ray_geom *g; double k; } box_light;

static inline double tyn__ref_dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

int tyn__ref_cmp_d(const void *a, const void *b);
/* the length inside the box of the ray p + s w (w unit, s >= 0), to the distance l */
double tyn__ref_in_box(const tyn_medium *m, const double p[3], const double w[3], double l);
/* the length inside the box of the segment from a to the light at b */
double tyn__ref_in_box_to(const tyn_medium *m, const double a[3], const float b[3]);
/* the lit intervals of [0, D] along g for lt, one of c->lights (docs/reference-renderer.md) */
int tyn__ref_lit_intervals(tyn_ref_context *c, const ray_geom *g, const tyn_light *lt, double D, int V, double tol, double *iv, int cap);
/* a normal through the normal matrix nm (tyn__normal_matrix), renormalised */
void tyn__ref_mat_normal(const float nm[9], const float n[3], float o[3]);
/* ---------------------------------------------------------------------------------- */
void tyn__ref_mat_point(const float m[16], const float p[3], float o[3]);
void tyn__ref_point_on(const ray_geom *g, double x, double p[3]);
/* The sun's in-scattering integral along the ray g over its part [b0, xe] in the box,
 * per channel, without sigma_s E p (constant along the ray): the lit stretches (Embree
 * visibility towards the sun when occluded, the whole part otherwise) each in closed
 * form by tyn_sun_stretch, attenuated from b0 (V visibility samples, edges to tol of the
 * length); brute force (brute_steps > 0): uniform steps with the path and (occluded) a
 * visibility query at each. w: unit, towards the sun. */
void tyn__ref_sun_inscatter(tyn_ref_context *c, const ray_geom *g, const tyn_light *lt, const double w[3], double b0, double xe, bool occluded, int V, double tol, int brute_steps, double S[3]);
/* the first hit of scene sc along o + t u in [tnear, tfar], or infinity */
double tyn__ref_first_hit(RTCScene sc, const double o[3], const double u[3], float tnear, float tfar);
/* nothing of the shadow scene on x + t w, t in [tnear, tfar] (w unit) */
bool tyn__ref_unoccluded(tyn_ref_context *c, const double x[3], const double w[3], double tnear, double tfar);
bool tyn__ref_visible(tyn_ref_context *c, const double x[3], const float s[3], double eps);
/* the point x sees the sun: nothing along the unit w (towards the sun) to infinity */
bool tyn__ref_visible_dir(tyn_ref_context *c, const double x[3], const double w[3], double eps);
double tyn__ref_box_weight(double x, void *v);
void tyn__ref_build_iss(tyn_ref_context *c, iss_table *t, double k, double lmax);
double *tyn__ref_build_lobe(const tyn_ref_context *c, double r);
double tyn__ref_falloff_at(const spot_ray *sr, const double p[3]);
void tyn__ref_iss_cache_release(tyn_ref_cache *cache, const double *e);
/* Subtracts from surf what occlusion (if occluded) removes from one light's ISS at P, and
 * for a spot what its falloff over the in-scattering rays changes from fall_p times the
 * point light's (d: distance from the eye; v: the point light's unoccluded ISS there,
 * from the table); returns the error estimate, in radiance at the eye. */
double tyn__ref_iss_deficit(tyn_ref_context *c, const double P[3], const double ng[3], const double n[3], const double R[3], const tyn_material *mat, const tyn_light *lt, const double ld[3], const double v[3], bool brute, bool occluded, double fall_p, double tol_abs, double surf[3], double d);
/* Adds to surf the ISS of the sun at P: no table (the paper's tables are a point
 * light's), the cubature over the directions (around the sun's direction, where the
 * phase function peaks) of the BRDF times sun_arriving, to iss_tol of its value or
 * tol_abs at the eye; returns the error estimate, in radiance at the eye. */
double tyn__ref_iss_sun(tyn_ref_context *c, const double P[3], const double ng[3], const double n[3], const double R[3], const tyn_material *mat, const tyn_light *lt, bool brute, bool occluded, double tol_abs, double surf[3], double d);
/* the unoccluded ISS of one light at a surface point, per channel, from the E table */
void tyn__ref_iss_unoccluded(const tyn_ref_context *c, int mi, const tyn_light *lt, double l, double ndl, double rdl, double v[3]);
/* both the light and the surface point are in the medium's box (always, unbounded): the
 * surface tables' attenuation is then the true one, the box only cuts rays short */
bool tyn__ref_light_and_point_in_box(const tyn_medium *m, const tyn_light *lt, const double P[3]);
void tyn__ref_spot_of(const tyn_light *lt, const ray_geom *g, spot_ray *sr);
/* the single scattering of a spot over a lit stretch [x0, x1] per channel, added to K:
 * clipped to the outer cone exactly; inside the inner cone the point light's kernel, in
 * the shell between them the kernel weighted by the falloff (relative tolerance tol); *qerr
 * gets the error estimates weighted by err_w per channel */
void tyn__ref_spot_stretch(tyn_ref_context *c, const ray_geom *g, spot_ray *sr, double x0, double x1, double tol, const double err_w[3], double K[3], double *qerr);
int tyn__ref_thread_count(const tyn_ref_desc *d);
/* radiance along one ray; *err_out (if not NULL) gets the quadratures' summed error estimate */
void tyn__ref_radiance(tyn_ref_context *c, const float of[3], const float df[3], int brute_steps, double out[3], double *err_out);

#endif
