/* tyndall/gl.h: the real-time renderer (OpenGL 4.5 core, through libepoxy).
 *
 * The paper's five steps per light with exact volumetric shadows (docs/gl-renderer.md).
 * Modes: `full` (everything), `scatter` (the medium without volumetric shadows),
 * `classic` (no medium; surface shadows). The renderer draws on the GL context current
 * when it is created (the caller's, to embed it in an engine, or tyn_gl_headless's),
 * into its own float target, which can be read back (linear float RGB, rows top to
 * bottom, W/(m^2 sr)), drawn into the caller's framebuffer (tyn_renderer_present), or
 * used to add only the medium to an image the caller drew itself (tyn_renderer_composite).
 * Every call that touches GL (create, set_phase, draw, present, composite, read) works
 * whatever state the caller left and puts it back: framebuffers, viewport, scissor box,
 * program, vertex array, pixel pack/unpack and draw-indirect buffers, pixel storage parameters, blend
 * function and equation, depth function, mask and range, clip control, colour and
 * stencil write masks, stencil functions and operations (both faces), polygon mode, front face, provoking vertex, and the enables
 * (depth, blend, cull, stencil, scissor, depth clamp, polygon offsets, rasterizer
 * discard, primitive restart, sample coverage and shading, logic op, framebuffer sRGB,
 * clip distances 0-7, debug output). Blending is saved as for draw buffer 0 (a caller's
 * per-buffer glBlendFunci comes back as buffer 0's), and uniform-buffer binding 7 (its
 * frame constants). Texture units 0-21, image units 0-5 and storage-buffer bindings 1-12
 * are left as tyndall used them.
 * GL errors: during each such call tyndall installs its own debug callback (the
 * caller's is put back afterwards, and receives every message of the call too if the
 * caller had debug output on); tyn_renderer_gl_errors counts that call's errors, and a
 * call that caused any fails. */
#ifndef TYNDALL_GL_H
#define TYNDALL_GL_H

#include "tyndall/image.h"
#include "tyndall/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A headless context: EGL_PLATFORM_SURFACELESS_MESA (llvmpipe), else EGL_EXT_platform_device. */
typedef struct tyn_gl_headless tyn_gl_headless;
tyn_gl_headless *tyn_gl_headless_create(tyn_error *err); /* made current on this thread */
void tyn_gl_headless_destroy(tyn_gl_headless *ctx);
const char *tyn_gl_renderer_string(void); /* GL_RENDERER of the current context, or "no current OpenGL context" */

/* FULL, CLASSIC, SCATTER: the paper's method and its reductions. RAYMARCH and FROXEL are
 * the baselines engines use instead (docs/bench.md), in the same renderer: cube shadow
 * maps, and the medium by N jittered steps per pixel or by a froxel grid; no indirect
 * single scattering. */
typedef enum tyn_render_mode {
    TYN_MODE_FULL = 0, TYN_MODE_CLASSIC, TYN_MODE_SCATTER, TYN_MODE_RAYMARCH, TYN_MODE_FROXEL
} tyn_render_mode;
enum { TYN_MODE_COUNT = TYN_MODE_FROXEL + 1 };
/* The modes' names, as the command line spells them: "full", "classic", "scatter",
 * "raymarch", "froxel"; NULL for a value outside the enum. */
const char *tyn_render_mode_name(tyn_render_mode mode);
/* The mode a name stands for; false (out untouched) for any other string or NULL. */
bool tyn_render_mode_parse(const char *name, tyn_render_mode *out);

/* The baselines' parameters; 0 = the default. */
typedef struct tyn_baseline_desc {
    int march_steps;                /* RAYMARCH: steps per pixel (64), at most 4096 */
    int froxels[3];                 /* FROXEL: grid width, height, depth slices (160 x 90 x 64) */
    int shadow_map_size;            /* texels per cube face side (1024), also --shadows map's (TYN_SHADOWS_MAP)
                                     * and TYN_ISS_OCCLUDED's (256 where only it reads them);
                                     * memory 24 B x size^2 per light */
    /* FROXEL as engines ship it (Godot 4, UE, HDRP; docs/bench.md): froxel_tile > 0 sizes
     * the grid's width and height from the image, one froxel per tile x tile pixels
     * (engines: 8; froxels[0..1] then unused, froxels[2] still the slices); temporal:
     * each frame's injection at a jittered point of every froxel, blended with the last
     * frames' reprojected into it (a 10 % exponential history), in half-float volumes. */
    int froxel_tile;                /* 0, or 2..64 pixels */
    bool froxel_temporal;
    /* RAYMARCH as engines ship it: 2..4 marches at one pixel per march_downsample x
     * march_downsample block (march_steps dithered steps per light, clipped to a spot's
     * cone), blurs that by depth and brings it to every pixel by a bilateral upsampling;
     * 0 or 1: every pixel, all lights' steps together (docs/bench.md) */
    int march_downsample;
} tyn_baseline_desc;

/* How the lit stretches of a ray are found (docs/gl-renderer.md). EXACT: each pixel's
 * shadow-volume crossings in their own order of distance. SORTED: in the paper's single
 * global back-to-front order of the volume faces (by centroid), which is wrong where
 * faces overlap in depth differently at different pixels: kept to measure that error.
 * MAP: from each light's shadow map (baseline.shadow_map_size texels per side; a point or
 * spot light's cube map, a sun's orthographic map over the medium's box; docs/shadow-map-
 * volumes.md): the walls of its lit region add the in-scattering up to them, no
 * silhouettes, lists or sort, a texel's staircase at the shadows' edges; the surfaces'
 * shadows from the same map; without a medium a sun's stay EXACT. */
typedef enum tyn_shadow_method { TYN_SHADOWS_EXACT = 0, TYN_SHADOWS_SORTED, TYN_SHADOWS_MAP } tyn_shadow_method;
/* How the light pass integrates a lit stretch of a view ray: TABLE, from a table of the
 * light's in-scattering built for the frame (a compute pass, 512 x 256, one bilinear
 * fetch per end; docs/gl-passes.md); EXACT, the robust segment kernel per pixel
 * (tyn_dss_kernel's float32 mirror: two bicubic Gamma lookups and quadrature fallbacks). */
typedef enum tyn_dss_method { TYN_DSS_TABLE = 0, TYN_DSS_EXACT } tyn_dss_method;
/* The indirect single scattering on surfaces (with a medium, unless no_iss), per light:
 * UNOCCLUDED, the paper's tables, whose backward rays run to infinity through walls and
 * shadows; OCCLUDED, that less what the scene's geometry and the light's volumetric
 * shadows remove, from probes of a few backward rays each at a quarter of the resolution
 * in each direction, walking a hierarchy of the scene's triangles, with each light's
 * shadow map for the shadows (docs/occluded-iss.md); under tyn_renderer_composite_view
 * on the caller's surfaces too (its normals and albedo given), the scene's objects the
 * occluders. */
typedef enum tyn_iss_method { TYN_ISS_UNOCCLUDED = 0, TYN_ISS_OCCLUDED } tyn_iss_method;

typedef struct tyn_renderer_desc {
    int width, height;              /* 0 = the scene's */
    tyn_render_mode mode;
    bool no_iss;                    /* indirect single scattering off */
    tyn_iss_method iss;             /* how it sees occluders (FULL mode; others: UNOCCLUDED) */
    tyn_shadow_method shadows;
    tyn_dss_method dss;
    tyn_baseline_desc baseline;
    /* > 0: each point and spot light reaches, every frame, only as far as it adds more than
     * this radiance (W/(m^2 sr)) to any pixel: what it adds outside that sphere is at most
     * radiance_cutoff per light and pixel, and a light costs only the pixels and shadow
     * casters inside it (docs/light-reach.md). 0: every light everywhere (exact). */
    float radiance_cutoff;
    /* 0 or 1: the medium at every pixel. 2, 3 or 4 (full and scatter modes, shadow
     * volumes): tyn_renderer_draw computes the medium's terms (the
     * in-scattering with its volumetric shadows, the ambient fog) at one pixel per n x n
     * block, from the frame's own depth at each block's middle pixel, and brings them to
     * every pixel by depth-aware upsampling, as composite_view does (tyn_view.downsample),
     * while the surfaces, their shadows (in the stencil buffer) and their ISS, and the
     * transmittance towards the eye, stay exact at every pixel: the engines' lever
     * (docs/downsampled-medium.md gives its cost and error). Not composite or
     * composite_view, whose view says its own downsample. */
    int medium_downsample;
    /* with medium_downsample: > 0: a pixel whose low texels disagree with its depth, or
     * whose low texels' medium differs by more than this fraction of their mean, gets its
     * in-scattering at full resolution (the crossings and the light pass at those pixels
     * alone); 0: the upsampling everywhere */
    float medium_refine;
} tyn_renderer_desc;

/* An engine's own cube shadow map of a point or spot light, for TYN_SHADOWS_MAP
 * (tyn_renderer_set_light_shadow_map, docs/shadow-map-volumes.md): a GL_TEXTURE_CUBE_MAP
 * centred on the light, in GL's faces and their orientation (as a samplerCube reads it),
 * of a depth or one-channel float format, any size; resampled (nearest) into tyndall's
 * maps of baseline.shadow_map_size texels per side when its version changes. */
typedef enum tyn_cube_map_encoding {
    TYN_CUBE_DISTANCE = 0,          /* the radial distance from the light, times scale; >= far_plane: no caster */
    TYN_CUBE_DEPTH,                 /* the window depth of each face's 90-degree perspective projection
                                     * with near_plane and far_plane, as GL's default clip space makes it
                                     * (z_ndc = 2 d - 1; 0 near, 1 far); 1: no caster */
    TYN_CUBE_DEPTH_ZERO_TO_ONE,     /* the same with glClipControl's GL_ZERO_TO_ONE (d = z_ndc) */
    TYN_CUBE_DEPTH_REVERSED         /* GL_ZERO_TO_ONE with reversed Z: 1 near, 0 far; 0: no caster */
} tyn_cube_map_encoding;
typedef struct tyn_light_shadow_map {
    unsigned texture;               /* the GL_TEXTURE_CUBE_MAP (0: tyndall draws its own) */
    tyn_cube_map_encoding encoding;
    float near_plane, far_plane;    /* DEPTH: the faces' projection's; DISTANCE: far_plane only */
    float scale;                    /* DISTANCE: world units per unit of the texels' value (0: 1) */
    unsigned version;               /* the engine changes it whenever it redraws the map: tyndall
                                     * reads it again (and rebuilds the light's walls) only then */
} tyn_light_shadow_map;

typedef struct tyn_renderer tyn_renderer;
/* Builds the tables for the scene's phase function, uploads meshes and tables. The scene
 * must outlive the renderer. */
tyn_renderer *tyn_renderer_create(const tyn_scene *scene, const tyn_renderer_desc *desc, tyn_error *err);
/* The effect alone, for an engine that holds its world itself (docs/embedding.md): no
 * scene to build or keep, only the medium, its phase function and the lights, which the
 * renderer copies; the shadow casters come from tyn_renderer_add_mesh / _add_instance and
 * the frames from tyn_renderer_composite_view; the setters (set_light, add_light,
 * set_medium, set_phase, resize) work as on any renderer. */
typedef struct tyn_effect_desc {
    int width, height;              /* the first view's size (views of other sizes take turns) */
    const tyn_medium *medium;       /* required (checked as the loader does) */
    tyn_phase_desc phase;           /* the medium's phase function ({0}: isotropic) */
    const tyn_light *lights;        /* num_lights lights, copied (checked as the loader does) */
    int num_lights;
    tyn_renderer_desc options;      /* mode, ISS, shadows, dss, baselines; its width and height unused */
} tyn_effect_desc;
tyn_renderer *tyn_renderer_create_effect(const tyn_effect_desc *desc, tyn_error *err);
/* The per-frame state, which tyn_renderer_draw uses. tyn_renderer_set_time sets all of it
 * from the scene's animation at `time` (camera, lights, medium, object transforms; on an
 * effect from a desc, which has no scene, it does nothing); the setters below change one
 * part, for engines that drive the scene themselves. Moving the camera costs nothing
 * beyond the frame; a light that moves (or whose cone turns) has its
 * shadow volumes rebuilt on the CPU at the next draw, and with ISS in a bounded medium its
 * ISS grid too (tyn_renderer_timing says how many lights were rebuilt); the tables are
 * only rebuilt by tyn_renderer_set_phase. */
void tyn_renderer_set_time(tyn_renderer *r, float time);
bool tyn_renderer_set_camera(tyn_renderer *r, const tyn_camera *camera, tyn_error *err); /* checked as the loader does */
void tyn_renderer_set_mode(tyn_renderer *r, tyn_render_mode mode, bool no_iss); /* per frame, free */
void tyn_renderer_set_iss(tyn_renderer *r, tyn_iss_method iss); /* per frame, free (its programs on first use) */
/* The baselines' parameters (checked: positive, grid at most 1024 x 1024 x 512, shadow
 * maps 16 to 8192); textures are remade at the next draw that needs them. */
bool tyn_renderer_set_baseline(tyn_renderer *r, const tyn_baseline_desc *b, tyn_error *err);
/* Under TYN_SHADOWS_MAP, light index's shadows from the engine's cube map instead of the
 * one tyndall draws of its casters (checked: a point or spot light, a cube-map texture,
 * square, of a depth or R16F / R32F format, 0 < near_plane < far_plane, scale >= 0);
 * map NULL or map->texture 0: tyndall's own again. The texture must stay valid while it is
 * set; the setting follows the light's index (remove_light moves later ones down). */
bool tyn_renderer_set_light_shadow_map(tyn_renderer *r, int index, const tyn_light_shadow_map *map, tyn_error *err);
/* tyn_renderer_desc.shadows for the next frames: EXACT and MAP in turn (free; a MAP frame
 * draws the maps it lacks); SORTED only on a renderer made with it (its shadow pass
 * ranks faces), and from it only to itself (checked). */
bool tyn_renderer_set_shadows(tyn_renderer *r, tyn_shadow_method shadows, tyn_error *err);
/* tyn_renderer_desc.medium_downsample and medium_refine for the next frames (checked: n
 * 0 to 4, 2 to 4 with the renderer's mode, shadows and ISS as they are now, refine finite
 * and >= 0: a later set_mode, set_shadows or set_iss that no longer allows it makes
 * tyn_renderer_draw fail and say why) */
bool tyn_renderer_set_medium_downsample(tyn_renderer *r, int n, float refine, tyn_error *err);
/* tyn_renderer_desc.radiance_cutoff for the next frames (checked: finite, >= 0). */
bool tyn_renderer_set_radiance_cutoff(tyn_renderer *r, float radiance, tyn_error *err);
/* A new size: remakes only the per-size targets (the float target, G-buffer, depth and
 * the shadow volumes' per-pixel lists), not the tables, meshes or programs, and releases
 * those kept for views of other sizes (composite_view). On error (a size beyond
 * GL_MAX_TEXTURE_SIZE, out of memory) the old size stays. */
bool tyn_renderer_resize(tyn_renderer *r, int width, int height, tyn_error *err);
/* the float target's size now (what read and texture give): the renderer's own (create's,
 * resize's; draw and composite render at it) or, after composite_view, that view's (its
 * low size if downsampled) */
int tyn_renderer_width(const tyn_renderer *r);
int tyn_renderer_height(const tyn_renderer *r);
const tyn_camera *tyn_renderer_camera(const tyn_renderer *r);
int tyn_renderer_num_lights(const tyn_renderer *r);
const tyn_light *tyn_renderer_light(const tyn_renderer *r, int index);   /* NULL if out of range */
/* Lights are checked as the loader checks them, and a directional light against the
 * medium (sunlight needs medium.bounds), when they are set: a draw does not check again. */
int tyn_renderer_add_light(tyn_renderer *r, const tyn_light *light, tyn_error *err); /* its index, -1 on error */
bool tyn_renderer_set_light(tyn_renderer *r, int index, const tyn_light *light, tyn_error *err);
bool tyn_renderer_remove_light(tyn_renderer *r, int index, tyn_error *err); /* later lights move down one */
bool tyn_renderer_set_transform(tyn_renderer *r, int object, const tyn_transform *t, tyn_error *err);

/* Shadow casters from the caller's own vertex arrays (docs/embedding.md): a mesh from
 * positions at any stride (interleaved vertices need no repacking) and 16- or 32-bit
 * indices, copied, welded and linked (tyn_mesh_build); instances of it with a model
 * matrix each (column-major, affine: rigid, uniformly or non-uniformly scaled), set per
 * frame. Instances cast volumetric shadows only: tyndall's own surface pass does not
 * draw them (the caller does; with tyn_renderer_composite_view they hide what is behind
 * them through the caller's depth). Adding or removing an instance remakes the objects'
 * meshes and volumes; moving one rebuilds the volumes at the next draw, as moving a
 * scene object does. */
typedef struct tyn_mesh_data {
    const void *positions;          /* the first vertex's x, y, z (floats) */
    size_t stride;                  /* bytes from one vertex to the next, >= 12 */
    int num_vertices;
    const void *indices;            /* NULL: the vertices are consecutive triangles */
    int index_size;                 /* 2 (uint16) or 4 (uint32) */
    int num_indices;                /* a multiple of 3 */
} tyn_mesh_data;
int tyn_renderer_add_mesh(tyn_renderer *r, const tyn_mesh_data *mesh, tyn_error *err); /* its index, -1 on error */
int tyn_renderer_add_instance(tyn_renderer *r, int mesh, const float model[16], tyn_error *err); /* its id, -1 */
bool tyn_renderer_set_instance(tyn_renderer *r, int instance, const float model[16], tyn_error *err);
/* the ids of the others stay; a later add_instance may give this id again */
bool tyn_renderer_remove_instance(tyn_renderer *r, int instance, tyn_error *err);
/* NULL: clear air. Albedo and ambient change per frame at no cost, and so does the
 * extinction, except with ISS in a bounded medium (medium.bounds), where a new extinction
 * or box rebuilds each light's ISS grid on the CPU at the next draw. */
bool tyn_renderer_set_medium(tyn_renderer *r, const tyn_medium *medium, tyn_error *err);
const tyn_medium *tyn_renderer_medium(const tyn_renderer *r);          /* NULL: clear air */
/* A new phase function rebuilds the Gamma and surface tables (tens of ms) and uploads
 * them; on error the old ones stay. */
bool tyn_renderer_set_phase(tyn_renderer *r, const tyn_phase_desc *phase, tyn_error *err);

bool tyn_renderer_draw(tyn_renderer *r, tyn_error *err);                   /* the state as set, into its float target */
bool tyn_renderer_render(tyn_renderer *r, float time, tyn_error *err);      /* set_time + draw */
unsigned tyn_renderer_texture(const tyn_renderer *r);  /* the float target: a GL_RGBA32F GL_TEXTURE_2D name */
/* The float target into the caller's framebuffer (0: the default one) at the viewport
 * (x, y, w, h), nearest-sampled: radiance x exposure, then the sRGB curve if srgb (for
 * an 8-bit target that is not GL_FRAMEBUFFER_SRGB). */
bool tyn_renderer_present(tyn_renderer *r, unsigned framebuffer, int x, int y, int w, int h, float exposure, bool srgb,
                          tyn_error *err);
/* For engines that shade their own surfaces: draws the medium only (the single
 * scattering with volumetric shadows of every light, the ambient fog) and blends it over
 * what the caller's framebuffer holds, colour = medium + colour x T per channel, T the
 * transmittance e^{-k l} of the pixel's ray inside the medium (its box if bounded) up to
 * the renderer's own depth of the scene's geometry (so the caller's camera and geometry
 * must match the renderer's; tyn_renderer_composite_view takes the caller's instead).
 * Linear colour; uses dual-source blending. */
bool tyn_renderer_composite(tyn_renderer *r, unsigned framebuffer, int x, int y, int w, int h, tyn_error *err);

/* A frame the caller drew with its own camera and depth (docs/embedding.md). */
typedef struct tyn_view {
    int viewport[4];                /* x, y, w, h in framebuffer, any size: the renderer keeps the
                                     * per-size state of up to 4 sizes, so views of different
                                     * sizes take turns; read and texture give the last one's */
    float view[16];                 /* column-major, rigid (rotation + translation) */
    float proj[16];                 /* column-major OpenGL perspective: last row (0, 0, -1, 0) up
                                     * to scale; standard or reversed Z, finite or infinite far
                                     * plane, off-centre or jittered */
    bool depth_zero_to_one;         /* the caller draws with glClipControl(.., GL_ZERO_TO_ONE) */
    unsigned depth_texture;         /* GL_TEXTURE_2D: GL_DEPTH_COMPONENT24 / 32F, GL_DEPTH24_STENCIL8 or
                                     * GL_DEPTH32F_STENCIL8, single-sampled, covering the viewport */
    unsigned framebuffer;           /* the caller's linear colour target (0: the default one) */
    float max_fog_distance;         /* > 0: every view ray ends there at the latest; 0: none (the
                                     * sky's rays run to infinity) */
    /* Optional: the caller's surfaces, for the light that the fog sends onto them. Both 0
     * (none), or both GL_TEXTURE_2D single-sampled colour textures covering the viewport:
     * normal_texture the world-space unit normal in RGB, signed (a float or snorm format)
     * or, with normal_unsigned, as n * 0.5 + 0.5 (an unorm format); albedo_texture the
     * linear diffuse reflectance rho_d in RGB. Then tyndall adds, attenuated towards the
     * eye, rho_d L_a (the ambient fog's light on them) and, in full mode with ISS, their
     * indirect single scattering from every light (Lambert's; a caller's specular lobe
     * gets none): colour = medium + (colour + fog's light on the surface) x T. */
    unsigned normal_texture, albedo_texture;
    bool normal_unsigned;
    /* 0 or 1: the medium at every pixel of the viewport. 2, 3 or 4: computed at one pixel
     * in downsample x downsample (the viewport's size divided, rounded up), the caller's
     * depth read at each block's middle pixel, then brought to every pixel by depth-aware
     * upsampling (bilinear where the four nearest blocks' depths agree with the pixel's,
     * else the block of the nearest depth) while the transmittance of the caller's colour
     * is exact per pixel: about 1/downsample^2 of the shadow and light passes' cost, the
     * price engines pay for volumetric fog (docs/embedding.md gives the errors) */
    int downsample;
} tyn_view;
/* The medium over the caller's frame: like tyn_renderer_composite, but the view rays and
 * the shadow volumes use the caller's matrices and end at the caller's depth, so what
 * the caller drew and tyndall's scene does not hold still hides the fog behind it. The
 * scene's objects are the shadow casters; its camera is not used. Writes only the
 * viewport's colour (colour = medium + colour x T, plus the fog's light on the caller's
 * surfaces when it gives their normals and albedo); on error nothing is drawn. */
bool tyn_renderer_composite_view(tyn_renderer *r, const tyn_view *view, tyn_error *err);
bool tyn_renderer_read(tyn_renderer *r, tyn_image *out, tyn_error *err);    /* linear float RGB */
long tyn_renderer_gl_errors(const tyn_renderer *r);  /* GL errors of the last call that touched GL */

/* Wall times of the last draw, glFinish included: the whole frame, and the CPU's steps 1
 * and 4 (shadow volumes from the silhouettes) of the volumes that were rebuilt: a light's
 * volumes are kept until it moves; a shadow caster (a scene object or an instance) that
 * moves rebuilds only its own volumes. */
typedef struct tyn_frame_timing {
    double frame_ms, cpu_volumes_ms;
    int volumes_rebuilt, volumes_reused;     /* lights */
    int caster_volumes_rebuilt;              /* (light, caster) volumes built: a caster that moved
                                              * rebuilds its own of every light, the others are kept */
    int lights_unseen;                       /* with radiance_cutoff: lights whose reach no pixel
                                              * sees, which cost nothing */
    int tables_built, tables_kept;           /* lights' in-scattering tables (TYN_DSS_TABLE)
                                              * computed, and kept from an earlier pass or
                                              * frame of the same light and eye positions,
                                              * medium and phase function */
    /* GPU time (timestamp queries) of the surface pass (step 2), of all lights' shadow-
     * volume passes (step 5) and of all lights' light passes (step 3 and the surface
     * terms); the rest of frame_ms is the CPU and the GPU waiting for it */
    double gpu_surface_ms, gpu_shadow_ms, gpu_light_ms;
} tyn_frame_timing;
tyn_frame_timing tyn_renderer_timing(const tyn_renderer *r);
void tyn_renderer_destroy(tyn_renderer *r);

#ifdef __cplusplus
}
#endif
#endif
