/* tyndall/model.h: the single-scattering model (phase functions, tables, integrals).
 *
 * Pure C17 and libm. Nothing here touches GL. This header is the manual of the model
 * layer; docs/model-tables.md explains the table design and why it is so.
 *
 * Conventions
 *   - Lengths in metres, extinction in 1/m, intensity in W/sr, radiance in W/(m^2 sr).
 *   - Scattering angle theta: between the light's direction of travel and the direction
 *     towards the eye; cos(theta) = 1 is forward scattering.
 *   - A phase function p is normalised over the sphere (isotropic: 1/(4 pi));
 *     p~ = 4 pi p is what the tables use (isotropic: 1).
 *   - Functions that can fail return false and, when `err` is not NULL, write a message
 *     into it. Nothing is clamped silently: invalid input is refused.
 *   - Ownership: every init and build function copies what its desc points to and has a matching
 *     *_release; nothing keeps pointers into caller memory.
 */
#ifndef TYNDALL_MODEL_H
#define TYNDALL_MODEL_H

#include <stdbool.h>
#include <stddef.h>

#include "tyndall/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TYN_VERSION_STRING "0.1.0"


/* ---------------------------------------------------------------------------------- */
/* Phase functions                                                                      */
/* ---------------------------------------------------------------------------------- */

typedef enum tyn_phase_type {
    TYN_PHASE_ISOTROPIC = 0,        /* 1/(4 pi) */
    TYN_PHASE_HENYEY_GREENSTEIN,    /* (1-g^2) / (4 pi (1+g^2-2g cos)^1.5), g in (-1,1) */
    TYN_PHASE_SCHLICK,              /* (1-k^2) / (4 pi (1-k cos)^2), k in (-1,1) */
    TYN_PHASE_RAYLEIGH,             /* 3/(16 pi) (1+cos^2) */
    TYN_PHASE_MIE_HAZY,             /* (1 + 9 ((1+cos)/2)^8) / (8 pi) */
    TYN_PHASE_MIE_MURKY,            /* (1 + 50 ((1+cos)/2)^32) * 33 / (332 pi) */
    TYN_PHASE_LOBES,                /* sum of w_i p_i / sum of w_i, 1..4 analytic lobes */
    TYN_PHASE_TABULATED,            /* user samples of p(theta), theta uniform on [0, pi] */
    TYN_PHASE_TYPE_COUNT
} tyn_phase_type;

#define TYN_PHASE_MAX_LOBES 4
#define TYN_PHASE_MAX_SAMPLES 65536

typedef struct tyn_phase_lobe {
    tyn_phase_type type;            /* any type but LOBES and TABULATED */
    double param;                   /* g for Henyey-Greenstein, k for Schlick, unused else */
    double weight;                  /* > 0; weights are normalised by their sum */
} tyn_phase_lobe;

typedef struct tyn_phase_desc {
    tyn_phase_type type;
    double g;                       /* HENYEY_GREENSTEIN: asymmetry in (-1, 1) */
    double k;                       /* SCHLICK: in (-1, 1) */
    int num_lobes;                  /* LOBES: 1..4 */
    tyn_phase_lobe lobes[TYN_PHASE_MAX_LOBES];
    int num_samples;                /* TABULATED: >= 2 samples of p at theta_i = pi i/(n-1) */
    const double *samples;          /* >= 0, finite, not all 0; any scale (normalised here) */
} tyn_phase_desc;

typedef struct tyn_phase {          /* a validated, normalised phase function */
    tyn_phase_type type;
    double g, k;
    int num_lobes;
    tyn_phase_lobe lobes[TYN_PHASE_MAX_LOBES];   /* weights normalised to sum 1 */
    int num_samples;
    double *samples;                /* TABULATED: owned copy, scaled so p integrates to 1 */
} tyn_phase;

bool tyn_phase_init(const tyn_phase_desc *desc, tyn_phase *out, tyn_error *err); /* validate + copy */
void tyn_phase_release(tyn_phase *phase);                                         /* frees TABULATED samples */
double tyn_phase_eval(const tyn_phase *phase, double theta);   /* p(theta) in 1/sr, theta in [0, pi] */
double tyn_phase_eval_cos(const tyn_phase *phase, double cos_theta);             /* p from cos(theta) */
const char *tyn_phase_type_name(tyn_phase_type type);          /* "henyey-greenstein", ... */
bool tyn_phase_type_from_name(const char *name, tyn_phase_type *out);            /* inverse of the above */

/* ---------------------------------------------------------------------------------- */
/* Medium                                                                               */
/* ---------------------------------------------------------------------------------- */

/* The limits every entry point holds scenes to (tyn_medium_validate, tyn_scene_validate,
 * the renderer's setters): what float arithmetic and the reference's ray tracer (Embree:
 * coordinates beyond about 1.8e18 abort it) hold with room to spare. */
#define TYN_COORD_MAX 1e15          /* |x| of any position, vertex, target or box bound, m */
#define TYN_EXTINCTION_MAX 1e6      /* k_t per channel, 1/m (1 um of it halves the light) */
#define TYN_INTENSITY_MAX 1e20      /* a light's W/sr (or a sun's W/m^2) per channel */

typedef struct tyn_medium {
    double extinction[3];           /* k_t per RGB channel, in [0, TYN_EXTINCTION_MAX], 1/m */
    double albedo[3];               /* Omega in [0, 1]; k_s = Omega k_t */
    double ambient[3];              /* L_a >= 0, W/(m^2 sr): emission + multiple scattering */
    bool bounded;                   /* the medium fills only the box [bounds_min, bounds_max] */
    double bounds_min[3], bounds_max[3]; /* (clear air outside; docs/lights.md) */
} tyn_medium;

bool tyn_medium_validate(const tyn_medium *m, tyn_error *err); /* NULL refused; limits above */
bool tyn_medium_contains(const tyn_medium *m, const float p[3]); /* in its box (always, unbounded) */
/* [*t0, *t1] of the ray o + x u (x >= 0, u any length) inside the medium's box: the slab
 * test, [0, inf) unbounded; *t1 < *t0 when the ray misses it (the library's one ray-box
 * span; frame.glsl's ray_box_span is its GLSL twin) */
void tyn_medium_span(const tyn_medium *m, const double o[3], const double u[3], double *t0, double *t1);
double tyn_transmittance(double extinction, double distance);  /* e^{-k d}; d = INFINITY gives 0 */
double tyn_ambient_fog(double ambient, double extinction, double distance); /* L_a (1 - e^{-k d}) */

/* ---------------------------------------------------------------------------------- */
/* The Gamma tables (direct single scattering along a view ray)                        */
/* ---------------------------------------------------------------------------------- */
/*
 * model.md's Gamma(lambda, gamma) is stored as two scaled, bounded 2D tables, chosen so
 * that no value overflows float32 and every lookup is smooth (docs/model-tables.md):
 *
 *   head  H(lambda, delta) = int_0^delta      p~(th) exp(-lambda tan(th/2)) dth,
 *         delta in (0, pi/2]: the part of the line before the foot H of the light;
 *   tail  T(lambda, eps)   = int_0^eps p~(pi-e) exp(-lambda (cot(e/2) - cot(eps/2))) de,
 *         eps in (0, pi/2]: the part after the foot, normalised by its own start.
 *
 * Stored: Hs = H (1 + lambda delta/2) / delta,  Ts = T (1 + lambda f' eps) / eps,
 * f' = (1 + cot^2(eps/2)) / 2. Both tend to p~ at the ends of their ranges.
 *
 * Layout: data[layer][i][j], layer 0 = head, 1 = tail; row i (texture y) is lambda,
 * column j (texture x) is the angle; float32, ready for a GL_R32F 2D array texture of
 * width TYN_GAMMA_N_ANGLE, height TYN_GAMMA_N_LAMBDA, 2 layers.
 *   lambda_i = TYN_GAMMA_LAMBDA0 sinh(i/(N_LAMBDA-1) asinh(LAMBDA_MAX/LAMBDA0))
 *   angle_j solves ln(angle_j/ANGLE_MIN) + KAPPA angle_j = j/(N_ANGLE-1) (ln(pi/2/ANGLE_MIN) + KAPPA pi/2):
 *   logarithmic near 0 (where the tables vary on the scale of the angle itself),
 *   nearly uniform towards pi/2
 * Outside the ranges: lambda > LAMBDA_MAX uses the last row (the tables converge to p~
 * there, error O(1/lambda)); an angle below ANGLE_MIN moves along the diagonal on which
 * the scaled value is constant to first order (head: lambda delta fixed, tail:
 * lambda/eps fixed), which is exact up to O(ANGLE_MIN^2).
 * Lookups are manual bicubic (Catmull-Rom along both axes, 4 x 4 texelFetch values)
 * filtering in float32, identical in the shaders and in tyn_dss_kernel below (GPU
 * texture filtering has 8-bit weights and is only bilinear).
 *
 * A 1D table of p~(theta), TYN_PHASE_TABLE_N samples uniform on [0, pi], linear in theta,
 * serves the short-segment quadrature (below) in shaders and here.
 */
#define TYN_GAMMA_N_LAMBDA 256
#define TYN_GAMMA_N_ANGLE 256
#define TYN_GAMMA_LAMBDA0 1e-5
#define TYN_GAMMA_LAMBDA_MAX 1e4
#define TYN_GAMMA_ANGLE_MIN 1e-5
#define TYN_GAMMA_ANGLE_KAPPA 4.0
#define TYN_PHASE_TABLE_N 2048

typedef struct tyn_gamma_table {
    int n_lambda, n_angle;          /* TYN_GAMMA_N_LAMBDA, TYN_GAMMA_N_ANGLE */
    float lambda_scale;             /* row = asinh(lambda / LAMBDA0) * lambda_scale */
    float angle_scale;              /* column = (ln(angle / ANGLE_MIN) + KAPPA angle) * angle_scale */
    float *data;                    /* 2 * n_lambda * n_angle floats, layout above */
    int n_phase;                    /* TYN_PHASE_TABLE_N */
    float *phase;                   /* p~(theta_j), theta_j = pi j/(n_phase-1) */
    double build_seconds;           /* wall time of the last build */
} tyn_gamma_table;

bool tyn_gamma_build(const tyn_phase *phase, tyn_gamma_table *out, tyn_error *err);
void tyn_gamma_release(tyn_gamma_table *tab);
size_t tyn_gamma_bytes(const tyn_gamma_table *tab);              /* memory of data + phase */

/* Bicubic (Catmull-Rom) lookups exactly as the shaders do them (float32). */
float tyn_gamma_head(const tyn_gamma_table *tab, float lambda, float delta); /* Hs */
float tyn_gamma_tail(const tyn_gamma_table *tab, float lambda, float eps);   /* Ts */
float tyn_phase_table_eval(const tyn_gamma_table *tab, float theta);          /* p~(theta) */

/* The single-scattering kernel along a ray, float32, exactly what the shaders compute:
 *
 *   K = int_{x0}^{x1} p~(theta(x)) e^{-k (x + r(x))} / r(x)^2 dx
 *
 * for a light at distance h from the ray's line whose foot is at signed distance t,
 * r(x) = sqrt(h^2 + (x - t)^2), 0 <= x0 <= x1 (x1 = INFINITY for a ray that hits
 * nothing). L_dss = k_s I / (4 pi) K. The segment is split at the foot; each part is the
 * difference of two table terms, unless that difference is ill-conditioned (it cancels
 * to less than TYN_DSS_COND_TAU of the larger term), in which case the part is
 * integrated directly by 8-point Gauss-Legendre quadrature in the angle (or in
 * e^{-k(x + r)} where that decays fast) with the 1D phase table. Always finite. */
#define TYN_DSS_COND_TAU 0.0625f
#define TYN_DSS_H_FLOOR 1e-30f  /* a light exactly on the line: the integral diverges; kept finite */
float tyn_dss_kernel(const tyn_gamma_table *tab, float k, float t, float h, float x0, float x1);

/* The same kernel multiplied by e^{k (x0 + r(x0))}: no underflow for large k. */
float tyn_dss_kernel_scaled(const tyn_gamma_table *tab, float k, float t, float h, float x0, float x1);

typedef struct tyn_dss_ray {
    float origin[3];                /* eye O */
    float dir[3];                   /* unit direction u */
    float x0, x1;                   /* segment along the ray, 0 <= x0 <= x1 (INFINITY ok) */
} tyn_dss_ray;

/* L_dss (RGB, W/(m^2 sr)) for one point light and one ray segment, RGB medium. */
void tyn_dss_segment(const tyn_gamma_table *tab, const float extinction[3], const float scattering[3],
                     const float light_pos[3], const float intensity[3], const tyn_dss_ray *ray,
                     float out_rgb[3]);

/* ---------------------------------------------------------------------------------- */
/* Surface tables (indirect single scattering onto surfaces)                           */
/* ---------------------------------------------------------------------------------- */
/*
 * For a surface point P at distance l from the light, mu = k_t l:
 *   Lambert:  L_iss = (rho_d / pi) k_s I / (4 pi l) G_d(mu, phi),
 *             phi = angle between the normal and the direction to the light;
 *   Phong:    L_iss = rho_s k_s I / (4 pi l) G_r(mu, phi_R),
 *             phi_R = angle between the mirror direction of the view and the light,
 *             with the normalised lobe (r+1)/(2 pi) cos^r around the mirror direction
 *             (the specular BRDF as a filter of incident radiance; the lobe is not
 *             clipped by the surface's hemisphere: that is the table's approximation).
 * The in-scattered radiance ignores occlusion (model.md).
 *
 * Stored: Gs = G e^{mu} (1 + mu). Layout data[layer][i][j]: layer 0 Lambert, layers
 * 1..TYN_PHONG_COUNT the Phong exponents r = 2^(e/2), e = 0..16 (1, 1.41, 2, ..., 256);
 * row i is mu, column j the
 * angle: mu_i = MU0 sinh(i/(N_MU-1) asinh(MU_MAX/MU0)), phi_j = pi (j/(N_PHI-1))^2.
 * mu > MU_MAX gives 0 (e^{-mu} underflows float32). Between exponents the lookup is
 * cubic (Catmull-Rom) in log2(r) across four layers; r is clamped to [1, 256].
 * Lookups are bicubic (Catmull-Rom) in (mu, phi), like the Gamma tables.
 */
#define TYN_SURF_N_MU 48
#define TYN_SURF_N_PHI 128
#define TYN_SURF_MU0 1e-2
#define TYN_SURF_MU_MAX 100.0
#define TYN_PHONG_COUNT 17
#define TYN_SURF_LAYERS (1 + TYN_PHONG_COUNT)

typedef struct tyn_surface_tables {
    int n_mu, n_phi, n_layers;
    float mu_scale;                 /* row = asinh(mu / MU0) * mu_scale */
    float *data;                    /* n_layers * n_mu * n_phi floats */
    double build_seconds;
} tyn_surface_tables;

bool tyn_surface_build(const tyn_gamma_table *gamma, tyn_surface_tables *out, tyn_error *err);
void tyn_surface_release(tyn_surface_tables *tab);
size_t tyn_surface_bytes(const tyn_surface_tables *tab);

float tyn_surface_lambert(const tyn_surface_tables *tab, float mu, float phi);              /* G_d */
float tyn_surface_phong(const tyn_surface_tables *tab, float exponent, float mu, float phi_r); /* G_r */

/* One Phong exponent's layer: the four exponent layers tyn_surface_phong combines for it
 * (the same weights, its ghost layers folded in) combined once, texel by texel, into
 * `out` (n_mu * n_phi floats, row mu, column angle). tyn_surface_phong_at, one bicubic
 * lookup in it, equals tyn_surface_phong (four) up to rounding, except that the latter
 * clamps each layer's lookup at 0 before combining them: a renderer builds one such
 * layer per material (the GL light pass does). */
void tyn_surface_phong_layer(const tyn_surface_tables *tab, float exponent, float *out);
float tyn_surface_phong_at(const tyn_surface_tables *tab, const float *layer, float mu, float phi_r);

/* A layer resampled TYN_SURF_FINE times finer in both directions, each fine texel the
 * bicubic lookup at its place (tyn_surface_resample: TYN_SURF_FINE_ROWS x _COLS floats
 * from n_mu x n_phi), so that one bilinear lookup (tyn_surface_resampled_at; a GL_LINEAR
 * fetch on the GPU) stands for a bicubic one: the GL light pass reads its indirect
 * single scattering this way. Held to the same 1 % of quadrature as the tables. */
#define TYN_SURF_FINE 4
#define TYN_SURF_FINE_ROWS(tab) (((tab)->n_mu - 1) * TYN_SURF_FINE + 1)
#define TYN_SURF_FINE_COLS(tab) (((tab)->n_phi - 1) * TYN_SURF_FINE + 1)
void tyn_surface_resample(const tyn_surface_tables *tab, const float *layer, float *out);
float tyn_surface_resampled_at(const tyn_surface_tables *tab, const float *fine, float mu, float phi);

/* Spot lights (KHR_lights_punctual; docs/lights.md). tyn_spot_falloff: s^2 with
 * s = clamp((cos_angle - cos_outer) / (cos_inner - cos_outer), 0, 1) (cos_inner > cos_outer;
 * equal cones: a hard edge). tyn_cone_intervals: the parts of x in [x0, x1] (x1 may be
 * +inf) of the ray o + x u (u unit) inside the closed cone with apex `apex`, unit `axis`
 * and half-angle acos(cos_half), 0 <= cos_half < 1 (its forward nappe only): at most two
 * intervals, increasing, into out[0..3]; returns how many. */
double tyn_spot_falloff(double cos_angle, double cos_inner, double cos_outer);
int tyn_cone_intervals(const double o[3], const double u[3], const double apex[3], const double axis[3],
                       double cos_half, double x0, double x1, double out[4]);

/* A spot light's ISS factor F (docs/lights.md): the mean of the falloff s^2 over the
 * directions leaving the light, each weighted by the single scattering it sends to a
 * point at distance l from the light (mu = k l) and at angle chi from the axis through a
 * lobe max(0, cos)^r around the lobe's axis (r = 1: the Lambert cosine around the normal,
 * over its hemisphere; r > 1: a Phong lobe around the mirror direction, not clipped by
 * the surface, as the surface tables' Phong), that axis at nu from the direction to the
 * light and the spot's axis at azimuth dphi from it around the line from the light to the
 * point (the angle between their parts across it), occlusion left out:
 *   F = int s^2(v) W(v) dv / int W(v) dv,
 * W(v) what the ray from the light along v scatters to the point through the lobe. The GL
 * renderer multiplies a point light's ISS from the surface tables by it: exact for a
 * Lambertian surface or one Phong exponent in a medium without bounds (up to the
 * harmonics kept), an approximation between exponents and where the medium ends.
 * F = sum_m C_m(chi, mu, nu) cos(m dphi), m < TYN_SPOT_ISS_N_M.
 * The basis (tyn_spot_iss_basis_init, then _fill by disjoint parts: b nodes first, first
 * + step, ..., or _build for both) holds what depends on the phase function and the lobe
 * alone; the table (tyn_spot_iss_fill by columns, or _build) one cone's coefficients C_m,
 * data[m / 4][nu][mu][chi][m % 4] (two RGBA texels per node for the GPU):
 * nu_n = pi n / (N_NRM - 1), mu_i = TYN_SURF_MU0 sinh(i / mu_scale) up to TYN_SURF_MU_MAX,
 * chi_j = pi j / (N_CHI - 1); tyn_spot_iss_factor interpolates linearly in all three, as
 * the shader's GL_LINEAR fetch, and sums the harmonics (cos_dphi = cos(dphi); any value
 * where chi or nu is 0 or pi, where only C_0 is not zero), clamped to [0, 1]. The GL
 * renderer keeps one table per spot for the exponents 2^k, k < TYN_SPOT_ISS_BINS, that
 * its materials use, linear in log2 r between them. */
#define TYN_SPOT_ISS_N_CHI 128
#define TYN_SPOT_ISS_N_MU 32
#define TYN_SPOT_ISS_N_NRM 19
#define TYN_SPOT_ISS_N_M 8
#define TYN_SPOT_ISS_BINS 9
#define TYN_SPOT_ISS_N_B 256 /* the basis's polar angles: tyn_spot_iss_basis_fill's parts */
typedef struct tyn_spot_iss_basis {
    float mu_scale, exponent;
    float *w;      /* [mu][nu][b][m]: the harmonics of W over the polar angles b around the point */
    double *lobe;  /* the lobe's harmonics by angle (tabulated at init) */
} tyn_spot_iss_basis;
void tyn_spot_iss_basis_init(tyn_spot_iss_basis *out, float exponent);
void tyn_spot_iss_basis_fill(const tyn_gamma_table *tab, tyn_spot_iss_basis *out, int first, int step);
void tyn_spot_iss_basis_build(const tyn_gamma_table *tab, float exponent, tyn_spot_iss_basis *out);
void tyn_spot_iss_basis_release(tyn_spot_iss_basis *b);
typedef struct tyn_spot_iss_table {
    float mu_scale;
    float data[TYN_SPOT_ISS_N_M / 4][TYN_SPOT_ISS_N_NRM][TYN_SPOT_ISS_N_MU][TYN_SPOT_ISS_N_CHI][4];
} tyn_spot_iss_table;
void tyn_spot_iss_fill(const tyn_spot_iss_basis *basis, double cos_inner, double cos_outer, tyn_spot_iss_table *out,
                       int first, int step);
void tyn_spot_iss_build(const tyn_spot_iss_basis *basis, double cos_inner, double cos_outer, tyn_spot_iss_table *out);
float tyn_spot_iss_factor(const tyn_spot_iss_table *t, float chi, float mu, float nu, float cos_dphi);

/* The sun's ISS over a slab (docs/lights.md): a Lambertian surface at depth l below the
 * face through which the sunlight enters a medium that goes on beyond it, its normal at
 * chi from the direction towards the sun, receives
 *   ISS = rho sigma_s E e^{-k l} / k  T(k l, chi),
 *   T(mu, chi) = int_sphere p(psi) G(mu, cos psi) max(0, cos n.w) / pi dw,
 * psi the angle between w and the direction towards the sun, G = tyn_sun_slab_g: along
 * the backward ray the light's path is l - s cos psi, so its integral is e^{-k l} G / k.
 * The GL renderer corrects it for the box's other faces by a few directions per pixel.
 * Built from the phase table of tab (the azimuth in closed form, psi by Gauss-Legendre
 * dense towards the sun); row i: mu_i = TYN_SURF_MU0 sinh(i / mu_scale),
 * column j: chi_j = pi j / (TYN_SUN_ISS_N_CHI - 1); bilinear (tyn_sun_iss_value). */
#define TYN_SUN_ISS_N_CHI 64
#define TYN_SUN_ISS_N_MU 64
typedef struct tyn_sun_iss_table {
    float mu_scale;
    float data[TYN_SUN_ISS_N_MU * TYN_SUN_ISS_N_CHI];
} tyn_sun_iss_table;
double tyn_sun_slab_g(double mu, double cos_psi);
void tyn_sun_iss_build(const tyn_gamma_table *tab, tyn_sun_iss_table *out);
float tyn_sun_iss_value(const tyn_sun_iss_table *t, float chi, float mu);

/* int_{x0}^{x1} e^{-k (x - b0)} e^{-k l(x)} dx in closed form, l(x) the path from the point
 * x of the ray o + x u (u unit) to the box's boundary towards the sun (unit w), [x0, x1]
 * inside the box (docs/lights.md: the least of three affine functions, so at most three
 * exponential pieces) */
double tyn_sun_stretch(const tyn_medium *m, const double o[3], const double u[3], const double w[3], double k, double b0,
                       double x0, double x1);

/* The box's correction to the slab (docs/lights.md): on a grid over the medium's box
 * (node-centred, dense towards the faces, 8 to TYN_SUN_GRID_MAX nodes per axis,
 * proportional to the box's extent), per channel, for the six axis normals (faces 0-5:
 * +x, -x, +y, -y, +z, -z)
 *   C(n) = e^{k D} int_{H(n)} cos / pi p(psi) (S_box - S_slab) dw
 * (per unit sigma_s E; S: the in-scattering integral along the backward ray, through the
 * box in closed form, and the slab's e^{-k l} G / k times min(1, 2 k L), L the box's
 * largest extent; e^{-k D} = sum_a e^{-k d_a}, d_a the node's distance to the face the
 * sunlight enters through on axis a, so that C changes slowly however deep the box); in
 * a dense box (tyn_sun_iss_grid_layers) in TYN_SUN_GRID_LAYERS layers instead, one per
 * axis a, C_a over e^{-k d_a} alone of S_box's stretches whose light entered by that
 * axis's face and (for the face the node's light entered by) the slab's; and
 * (faces 6-8) the coefficients Q_ab of n_x n_y, n_y n_z, n_z n_x in C's spherical harmonics of degree 2 (C is the
 * clamped cosine's convolution of the radiance, whose degree 2 part is a quarter of the
 * radiance's: Q_ab = 1.092548^2 / 4 int n_a n_b (S_box - S_slab) p dw / pi... in the units
 * above), by 1024 directions over the sphere. data: RGBA floats (A unused), layer- and
 * face-major: [layer][face][z][y][x], as a 3D texture of depth layers TYN_ISS_GRID_FACES
 * n[2] (a point light's grid: one layer). At a point (tyn_sun_iss_at, as light.frag: the
 * slab's table, weighted, plus the layer times e^{-k D} or the layers each times
 * e^{-k d_a}, at least 0), trilinear per face and, for a unit normal n,
 *   C(n) = sum_a n_a^2 (C_a+ + C_a-) / 2 + n_a (C_a+ - C_a-) / 2 + sum_{a<b} n_a n_b Q_ab:
 * exact for axis normals at the nodes, for tilted ones up to C's harmonics of degree 4
 * and beyond. */
#define TYN_ISS_GRID_FACES 9
#define TYN_SUN_GRID_MAX 24
typedef struct tyn_iss_grid {
    int n[3];
    int layers; /* a sun's in a dense box (tyn_sun_iss_grid_layers): 3, one per axis (its
                 * correction through the face the sunlight enters by on that axis, over that
                 * face's own e^{-k d}); otherwise 1 */
    float *data;
} tyn_iss_grid;
void tyn_sun_iss_grid_build(const tyn_medium *m, const double w[3], const tyn_gamma_table *tab, tyn_iss_grid *g);
void tyn_iss_grid_release(tyn_iss_grid *g);
/* the unoccluded ISS per unit sigma_s E of a Lambertian surface (BRDF 1 / pi) at p, normal n
 * (unit), w towards the sun, per channel */
void tyn_sun_iss_at(const tyn_sun_iss_table *t, const tyn_iss_grid *g, const tyn_medium *m, const double w[3],
                    const double p[3], const double n[3], double out[3]);

/* A point light's (or a spot's) ISS in a medium that ends, the light inside the box: the
 * unbounded surface tables count the in-scattering along each backward ray beyond where
 * it leaves the box, which the box does not hold; the grid (as the sun's: six axis
 * normals per node, 8 to TYN_POINT_GRID_MAX nodes per axis, TYN_POINT_GRID_DIRS
 * directions around the light) holds
 *   C = int_{H(n)} cos / pi K(b1, inf) dw,
 * K the DSS kernel (tyn_dss_kernel, with p~) of the backward ray beyond its exit b1, so
 * that the ISS is the table's minus rho_d sigma_s I / (4 pi) C (the GL renderer's light
 * pass; tyn_point_iss_correction_at interpolates as it does). Built again when the light
 * moves. */
#define TYN_POINT_GRID_DIRS 256
#define TYN_POINT_GRID_MAX 16   /* nodes per axis at most: rebuilt whenever the light moves */
void tyn_point_iss_grid_build(const tyn_medium *m, const float light[3], const tyn_gamma_table *tab, tyn_iss_grid *g);
void tyn_point_iss_correction_at(const tyn_iss_grid *g, const tyn_medium *m, const double p[3], const double n[3],
                                 double out[3]);
/* The same in parts, for threads: tyn_iss_grid_alloc sizes and zeroes g for the medium's
 * box (max_nodes: TYN_SUN_GRID_MAX or TYN_POINT_GRID_MAX; layers: TYN_SUN_GRID_LAYERS or
 * 1), then each fill computes the z-slices first, first + step, ... (disjoint between
 * callers; the build functions are alloc + fill(0, 1)). */
#define TYN_SUN_GRID_LAYERS 3
void tyn_iss_grid_alloc(const tyn_medium *m, int max_nodes, int layers, tyn_iss_grid *g);
/* A sun's grid in a box that is dense for its ISS, where a skin of TYN_SUN_SKIN / k (k the
 * least extinction) is at most half the box's largest extent: TYN_SUN_GRID_LAYERS layers
 * (each over its own face's e^{-k d}: where the parts that come through different faces
 * decay with different factors); elsewhere one, over e^{-k D} = sum_a e^{-k d_a}, which
 * is as exact there and costs GL a third of the fetches. GL's light pass then also
 * integrates the glow's bands seen from outside the box (docs/lights.md). */
#define TYN_SUN_SKIN 8
int tyn_sun_iss_grid_layers(const tyn_medium *m);
void tyn_sun_iss_grid_fill(const tyn_medium *m, const double w[3], const tyn_gamma_table *tab, tyn_iss_grid *g,
                           int first, int step);
void tyn_point_iss_grid_fill(const tyn_medium *m, const float light[3], const tyn_gamma_table *tab, tyn_iss_grid *g,
                             int first, int step);

/* A point or spot light's reach (docs/light-reach.md): the radius R of a sphere around it
 * outside which all it adds to any pixel is at most a stated radiance eps. Per channel,
 * what lies beyond R is at most e^{-k max(R, D)} (a / R + b / R^2), D the eye's distance
 * to the light: a = sigma_s I ([R < ray_within] C + [ISS] f 2 pi^2 P), b = f I, f the
 * largest BRDF value of the surfaces, C and P the phase function's constants
 * (tyn_reach_phase_of: P the integral of p over theta in [0, pi], C the most a view ray's
 * parts outside the sphere can hold, per sigma_s I / R); in a medium that ends k = 0
 * (clear air around it) and ray_within its box's farthest corner from the light (a
 * sphere that holds the box leaves no view ray anything to drop), else INFINITY. */
typedef struct tyn_reach_phase { double ray, total; } tyn_reach_phase; /* C, P (with a 5 % margin) */
tyn_reach_phase tyn_reach_phase_of(const tyn_phase *phase);
typedef struct tyn_reach {
    double k[3];
    double ray[3], iss[3], surface[3];  /* a's two parts, b */
    double ray_within;
} tyn_reach;
/* m NULL: clear air (only the surfaces' direct light); iss: the surfaces' ISS counted */
tyn_reach tyn_reach_of(const tyn_reach_phase *ph, const tyn_medium *m, bool iss, double brdf_max,
                       const float position[3], const float intensity[3]);
double tyn_reach_bound(const tyn_reach *r, double radius, double eye_distance); /* the largest channel's */
/* the smallest R whose bound is at most eps (within 1e-7 relative); INFINITY when no R
 * up to 1e9 m is, or eps is not positive and finite */
double tyn_reach_radius(const tyn_reach *r, double eye_distance, double eps);

/* ---------------------------------------------------------------------------------- */
/* Double-precision references, straight from the definitions (adaptive Gauss-Kronrod) */
/* ---------------------------------------------------------------------------------- */

typedef struct tyn_quad_result {
    double value;
    double error;                   /* estimated absolute error */
    int evaluations;
    bool converged;
} tyn_quad_result;

/* K of tyn_dss_kernel by direct quadrature of p~ e^{-k(x+r)}/r^2 over [x0, x1]. */
tyn_quad_result tyn_ref_dss_kernel(const tyn_phase *phase, double k, double t, double h,
                                   double x0, double x1, double rel_tol);
/* The same with the integrand times weight(x) (a spot light's falloff along the ray);
 * weight NULL is tyn_ref_dss_kernel. */
typedef double (*tyn_ref_weight)(double x, void *ctx);
tyn_quad_result tyn_ref_dss_kernel_weighted(const tyn_phase *phase, double k, double t, double h, double x0, double x1,
                                            tyn_ref_weight weight, void *weight_ctx, double rel_tol);

/* G_d (exponent <= 0) or G_r (exponent >= 1) from the hemisphere (lobe) integral of the
 * in-scattered radiance, each ray integral done directly along the ray. */
tyn_quad_result tyn_ref_surface(const tyn_phase *phase, double exponent, double mu, double phi,
                                double rel_tol);

#ifdef __cplusplus
}
#endif
#endif
