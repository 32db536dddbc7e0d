/* What the GL layer's files share (docs/gl-passes.md): programs and their uniform table,
 * the caller's state and the pass state, the frame, and each pass's objects. The effect
 * (effect.c, effect.h) owns a frame and the passes; passes and baselines see only the
 * frame and their own objects. */
#ifndef TYNDALL_GL_INTERNAL_H
#define TYNDALL_GL_INTERNAL_H

#include <epoxy/gl.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "base/base.h"
#include "tyndall/gl.h"

/* ---------------------------------------------------------------------------------- */
/* program.c: embedded shaders, linking, the uniform table                             */

typedef enum tyn__uniform {
    TYN__U_VIEW_PROJ, TYN__U_MODEL, TYN__U_NORMAL_MAT, TYN__U_DIFFUSE, TYN__U_SPECULAR, TYN__U_SHININESS, TYN__U_ISS_LAYER,
    TYN__U_SURFACE_TERMS, TYN__U_CAPACITY, TYN__U_LIGHT_POS, TYN__U_LIGHT_I, TYN__U_ISS,
    TYN__U_VOLUMETRIC, TYN__U_SHADOWS, TYN__U_SORTED_ORDER, TYN__U_MODE, TYN__U_EXPOSURE, TYN__U_ORIGIN,
    TYN__U_SCALE, TYN__U_SHADOW_FAR, TYN__U_NUM_LIGHTS, TYN__U_SHADOW_TEXEL, TYN__U_BOX_LO, TYN__U_BOX_HI,
    TYN__U_Z0, TYN__U_ZFAR, TYN__U_GRID, TYN__U_STEPS, TYN__U_FRAME, TYN__U_EYE_COUNT, TYN__U_SPOT_DIR, TYN__U_SPOT_COS, TYN__U_SPOT_LAYER, TYN__U_SPOT_BINS,
    TYN__U_DEPTH_MAP, TYN__U_OUR_DEPTH, TYN__U_DIRECT, TYN__U_CALLER_SURFACES, TYN__U_DOWNSAMPLE,
    TYN__U_REACH, TYN__U_JITTER, TYN__U_PREV_VIEW_PROJ, TYN__U_PREV_SLICES, TYN__U_LATTICE, TYN__U_MAP_LAYER, TYN__U_FACE, TYN__U_IMPORT,
    TYN__U_SUN_SPACE, TYN__U_SUN_INV, TYN__U_SUN_FOOT, TYN__U_PROBE, TYN__U_REFINE,
    TYN__U_COUNT
} tyn__uniform;

/* vs NULL: a compute program. The fragment or compute shader gets model_defines.glsl,
 * frame.glsl, model.glsl and extra (if not NULL: one embedded file, or several separated
 * by spaces, in that order) before it. uniforms: every plain uniform the program has
 * (samplers and images are bound in the GLSL), no other. */
typedef struct tyn__gl_program_desc {
    const char *vs, *main, *extra;
    const char *defines;        /* "#define ..." lines before everything else (the vertex
                                 * shader's too), or NULL */
    const tyn__uniform *uniforms;
    int num_uniforms;
} tyn__gl_program_desc;

typedef struct tyn__gl_program {
    GLuint id;
    const char *name;           /* the main shader's file name */
    GLint loc[TYN__U_COUNT];    /* -1: not one of the program's uniforms */
} tyn__gl_program;

/* Links; false (err names the file and the uniform) if a shader does not compile, the
 * program does not link, a listed uniform is missing, a plain uniform is not listed, or
 * the Frame block's layout differs from tyn__gl_frame_block. */
bool tyn__gl_program_link(const tyn__gl_program_desc *d, tyn__gl_program *out, tyn_error *err);
void tyn__gl_program_release(tyn__gl_program *p);
/* A failure kept: a set of programs linked on first use fails once, with its message,
 * and every later try gives the same error without linking again. */
typedef struct tyn__gl_link_failure { bool failed; char error[sizeof(((tyn_error *)0)->msg)]; } tyn__gl_link_failure;
/* tyn__gl_program_link unless *kept already failed; a failure is recorded in *kept */
bool tyn__gl_program_link_kept(const tyn__gl_program_desc *d, tyn__gl_program *out, tyn__gl_link_failure *kept,
                               tyn_error *err);
/* p's location of u; aborts (a broken invariant) if u is not one of p's uniforms */
GLint tyn__gl_loc(const tyn__gl_program *p, tyn__uniform u);
void tyn__gl_set_1i(const tyn__gl_program *p, tyn__uniform u, int v);
void tyn__gl_set_1ui(const tyn__gl_program *p, tyn__uniform u, unsigned v);
void tyn__gl_set_1f(const tyn__gl_program *p, tyn__uniform u, float v);
void tyn__gl_set_2f(const tyn__gl_program *p, tyn__uniform u, float a, float b);
void tyn__gl_set_3fv(const tyn__gl_program *p, tyn__uniform u, const float v[3]);
void tyn__gl_set_4fv(const tyn__gl_program *p, tyn__uniform u, const float v[4]);
void tyn__gl_set_3iv(const tyn__gl_program *p, tyn__uniform u, const int v[3]);
void tyn__gl_set_mat3(const tyn__gl_program *p, tyn__uniform u, const float m[9]);
void tyn__gl_set_mat4(const tyn__gl_program *p, tyn__uniform u, const float m[16]);

/* Fault injection for the tests: a shader file name whose compilation is made to fail
 * (NULL: none), and the number of programs linked so far. */
extern const char *tyn__gl_fail_shader;
extern long tyn__gl_programs_linked;

/* ---------------------------------------------------------------------------------- */
/* state.c: the caller's state around every call, the pass state                      */

/* What a pass declares of the fixed-function state; zero is the neutral state. */
typedef enum tyn__blend { TYN__BLEND_NONE, TYN__BLEND_ADD, TYN__BLEND_COMPOSITE } tyn__blend;
typedef enum { TYN__STENCIL_OFF, TYN__STENCIL_COUNT, TYN__STENCIL_EQUAL, TYN__STENCIL_MARK, TYN__STENCIL_NOT_EQUAL } tyn__stencil;
typedef struct tyn__gl_pass_state {
    bool depth_test;            /* with GL_LESS, or GL_LEQUAL if depth_lequal */
    bool depth_lequal;
    bool reversed_z;            /* the camera's depth: GL_ZERO_TO_ONE clip control, 1 near and
                                 * 0 far, the tests GL_GREATER / GL_GEQUAL */
    bool no_depth_write;
    bool depth_clamp;
    tyn__blend blend;           /* ADD: ONE, ONE; COMPOSITE: ONE, SRC1_COLOR (alpha ZERO, ONE) */
    tyn__stencil stencil;       /* COUNT: front faces increment, back faces decrement (wrapping)
                                 * where the depth test passes; EQUAL: only where the stencil
                                 * equals stencil_ref, unchanged; MARK: stencil_ref written
                                 * wherever a fragment is drawn */
    int stencil_ref;
    bool scissor;               /* only inside scissor_box (x, y, w, h): a light's reach */
    int scissor_box[4];
} tyn__gl_pass_state;
/* Sets what differs between *cache (the state in place) and *want; *cache = *want. */
void tyn__gl_apply(tyn__gl_pass_state *cache, const tyn__gl_pass_state *want);

/* The per-call debug scope: errors seen during the call, the caller's callback */
typedef struct tyn__gl_debug {
    long errors;
    GLDEBUGPROC forward;        /* the caller's callback during a call, if it had debug output on */
    const void *forward_user;
} tyn__gl_debug;

enum { TYN__GL_MAX_ENABLES = 32, TYN__GL_MAX_PIXEL = 12, TYN__GL_COLOR_MASKS = 8 };
typedef struct tyn__gl_caller_state {
    GLint draw_fbo, read_fbo, viewport[4], scissor_box[4], program, vao, pack_buffer, unpack_buffer, indirect_buffer;
    GLint blend_src, blend_dst, blend_src_a, blend_dst_a, blend_eq, blend_eq_a, depth_func, clip_origin, clip_depth;
    GLint stencil_mask, stencil_mask_back, polygon_mode[2], front_face, provoking;
    GLint stencil_func[2][3], stencil_op[2][3]; /* front, back: func ref mask; fail zfail zpass */
    bool stencil_saved;                         /* tyn__gl_save_stencil was called */
    GLint ubo, ubo_start, ubo_size;  /* the frame block's binding point */
    GLfloat depth_range[2];
    GLboolean depth_mask, color_mask[TYN__GL_COLOR_MASKS][4], enables[TYN__GL_MAX_ENABLES];
    GLint pixel[TYN__GL_MAX_PIXEL];
    bool has_debug;
    GLboolean debug_output, debug_sync;
    GLDEBUGPROC debug_fn;
    void *debug_user;
} tyn__gl_caller_state;

/* Saves the caller's state into g, installs the debug callback counting into d (from 0),
 * and puts the neutral state in place (docs/gl-renderer.md); *cache = the neutral
 * pass state. */
void tyn__gl_enter(tyn__gl_debug *d, tyn__gl_caller_state *g, tyn__gl_pass_state *cache);
/* before a pass turns the stencil test on: the caller's stencil functions and operations,
 * read with fbo (8 stencil bits) bound for the draw, put back by tyn__gl_leave */
void tyn__gl_save_stencil(tyn__gl_caller_state *g, GLuint fbo);
/* Puts the caller's state back; false (err: "what: N GL errors") if d saw errors. */
bool tyn__gl_leave(tyn__gl_debug *d, const tyn__gl_caller_state *g, const char *what, tyn_error *err);

/* ---------------------------------------------------------------------------------- */
/* frame.c: targets, tables, meshes, the frame constants, drawing, timing              */

/* The std140 block Frame (frame.glsl), at uniform-buffer binding TYN__FRAME_BINDING */
enum { TYN__FRAME_BINDING = 7 };
typedef struct tyn__gl_frame_block {
    float cam_pos[3], ray_sx;       /* the eye-space ray through NDC (x, y): (x sx + ox, y sy + oy, -1) */
    float cam_f[3], ray_sy;
    float cam_r[3], lambda_scale;
    float cam_u[3], angle_scale;
    float ext[3], mu_scale;         /* ext, scat: 0 without medium */
    float scat[3];
    uint32_t medium;                /* GLSL bool */
    float ambient[3], pad0;
    float size[2], ray_off[2];      /* ox, oy */
    float box_lo[3];                /* medium.bounds (bounded: 1), else unused */
    uint32_t bounded;               /* GLSL bool */
    float box_hi[3], phase_g;       /* the phase function's mean cosine (the occluded ISS's sampling) */
} tyn__gl_frame_block;
_Static_assert(sizeof(tyn__gl_frame_block) == 160, "tyn__gl_frame_block mirrors frame.glsl's std140 block");
_Static_assert(offsetof(tyn__gl_frame_block, cam_f) == 16 && offsetof(tyn__gl_frame_block, ext) == 64 &&
                   offsetof(tyn__gl_frame_block, medium) == 92 && offsetof(tyn__gl_frame_block, size) == 112,
               "tyn__gl_frame_block's offsets are frame.glsl's");
/* each member's GLSL name and offset, for the check at link */
typedef struct tyn__gl_block_member { const char *name; size_t offset; } tyn__gl_block_member;
extern const tyn__gl_block_member tyn__gl_frame_members[];
extern const int tyn__gl_frame_num_members;

typedef struct tyn__gl_mesh { GLuint vao, vbo; GLsizei count; } tyn__gl_mesh;

/* What the passes draw and what casts shadows: one object per placed instance of a mesh
 * (its model matrix at the frame's models + 16 i) */
typedef struct tyn__gl_object {
    tyn_mesh mesh;                  /* the mesh's arrays (not owned: the effect's or a scene's) */
    int gl_mesh;                    /* its vertex buffer: the frame's meshes[gl_mesh] */
    int material;                   /* index into the frame's materials (drawn objects) */
    bool casts_shadows;
    bool drawn;                     /* drawn by tyndall; false: only casts shadows (the caller
                                     * draws it: tyn_renderer_add_instance) */
} tyn__gl_object;

enum { TYN__STAMP_START, TYN__STAMP_SURFACE, TYN__STAMP_GAP, TYN__STAMP_SHADOW, TYN__STAMP_LIGHT };
enum { TYN__UNIT_GAMMA, TYN__UNIT_PHASE, TYN__UNIT_SURFACE, TYN__UNIT_DIST, TYN__UNIT_NORMAL, TYN__UNIT_DIFFUSE,
       TYN__UNIT_SPECULAR }; /* texture units, as frame.glsl and model.glsl bind them */

/* The eye of a draw: where it is, its frame, the eye-space direction through NDC (x, y),
 * (x sx + ox, y sy + oy, -1) (from a camera: sx = tan(fov/2) aspect, sy = tan(fov/2),
 * o = 0; from a projection matrix, its x and y rows), and the distances of its near and
 * far planes (far may be infinite). */
typedef struct tyn__gl_eye {
    float pos[3], f[3], r[3], u[3];
    float sx, sy, ox, oy;
    float near_plane, far_plane;
} tyn__gl_eye;

/* A view the caller describes (tyn_view, checked): its eye, and what the depth import
 * needs to turn its depth into distances: z_ndc = zero_to_one ? d : 2 d - 1, eye depth
 * b / (z_ndc + a); sky_depth: the far end's window depth (0 or 1), read as the sky. */
typedef struct tyn__gl_view {
    tyn__gl_eye eye;
    float a, b, sky_depth;
    bool zero_to_one;
    float max_fog_distance;         /* 0: none */
    unsigned depth_texture;
    unsigned normal_texture, albedo_texture; /* 0: no surfaces of the caller's (tyn_view) */
    bool normal_unsigned;
    int viewport[4];
    int downsample;                 /* 1: every pixel; n: the eye's rays are those of the low size,
                                     * one per n x n block, through its middle pixel (eye.sx, ox,
                                     * sy, oy made for that grid) */
    int low[2];                     /* the low size: the viewport's divided by n, rounded up */
} tyn__gl_view;
/* Checks a tyn_view's numbers and fills v (the GL objects are checked by the effect) */
bool tyn__gl_view_from(const tyn_view *in, tyn__gl_view *v, tyn_error *err);
/* v's low size and its eye's rays made those of the low grid, from its viewport and its
 * downsample (1 to 4) */
void tyn__gl_view_downsample(tyn__gl_view *v);

typedef struct tyn__gl_frame {
    const tyn_material *materials;  /* the effect's; objects index them */
    int num_materials;
    int width, height;
    /* the float target: radiance, distance to the visible surface, G-buffer (normal,
     * diffuse + shininess, specular), depth-stencil */
    GLuint fbo, tex_color, tex_dist, tex_normal, tex_diffuse, tex_specular, tex_depth, vao_empty, ubo;
    tyn_gamma_table gamma;          /* the phase function's tables, and their textures */
    tyn_reach_phase reach_phase;    /* its constants for the lights' reach (tyn_reach_phase_of) */
    tyn_surface_tables surf;
    GLuint tex_gamma, tex_phase, tex_surface; /* tex_surface: Lambert, then one Phong layer per
                                               * distinct exponent of the scene's materials */
    float *iss_exponent;            /* the exponents those layers were combined for */
    int *iss_layer;                 /* per material: its layer in tex_surface */
    int iss_layers;                 /* Phong layers in tex_surface */
    unsigned phase_serial;          /* counts tyn__gl_frame_set_phase's changes of the tables */
    float phase_g;                  /* its mean cosine */
    tyn__gl_mesh *meshes;           /* per mesh (tyn__gl_frame_add_mesh), expanded per corner,
                                     * object space */
    int num_meshes, meshes_cap;
    const tyn__gl_object *objects;  /* set by the effect when its instances change */
    int num_objects;
    /* this draw's inputs, set by the renderer before tyn__gl_frame_begin */
    const tyn_camera *camera;       /* the eye from a camera, unless view is set */
    const tyn__gl_view *view;       /* the eye from the caller's matrices (composite_view) */
    const tyn_light *lights;
    const tyn_light_shadow_map *light_maps; /* --shadows map: per light an engine's cube map (texture 0:
                                             * none), or NULL */
    int num_lights;
    const float *models;            /* per object its model matrix, column-major, 16 floats */
    const tyn_medium *medium;       /* NULL: clear air, or a mode without medium */
    bool surface_terms;             /* false: the medium's terms only (composite) */
    bool surfaces_alone;            /* with surface_terms: the surfaces' light as it leaves them, not
                                     * attenuated towards the eye, no in-scattering and no ambient
                                     * fog, their shadows in the stencil buffer: the full-resolution
                                     * half of a downsampled medium (tyn_renderer_desc.medium_downsample) */
    bool refine;                    /* the medium's terms only where the stencil is 1 (the
                                     * shadow and light passes): a downsampled medium's pixels the
                                     * upsampling could not be trusted at */
    bool direct_terms;              /* with surface_terms: the lights' direct light too (false: the
                                     * caller's surfaces in composite_view get the ISS alone) */
    /* filled by tyn__gl_frame_begin */
    tyn__gl_eye eye;
    float view_proj[16];            /* the eye's, with tyndall's reversed Z */
    tyn__gl_frame_block block;
    tyn__gl_pass_state state;       /* the pass state in place */
    GLuint *queries;                /* GPU timestamps of the draw, and what each one ends */
    int *query_tag, nq, query_cap;
} tyn__gl_frame;

/* materials: kept (not copied) as f->materials; the phase function's tables made */
bool tyn__gl_frame_create(tyn__gl_frame *f, const tyn_phase *phase, const tyn_material *materials, int num_materials,
                          int width, int height, tyn_error *err);
void tyn__gl_frame_destroy(tyn__gl_frame *f);
/* m's vertex buffer (its triangles' corners: positions and shading normals); its index */
int tyn__gl_frame_add_mesh(tyn__gl_frame *f, const tyn_mesh *m);
/* Remakes the per-size targets (not the tables, the meshes or the block). */
bool tyn__gl_frame_resize(tyn__gl_frame *f, int width, int height, tyn_error *err);
/* The per-size state of the frame (its targets) and of the shadow pass (its per-pixel
 * lists), held apart: a renderer keeps those of up to TYN__VIEW_SIZES - 1 other sizes, so
 * that views of different sizes take turns without remaking them (composite_view). */
enum { TYN__VIEW_SIZES = 4 };
typedef struct tyn__gl_size_state {
    int width, height;              /* 0: empty */
    GLuint fbo, tex_color, tex_dist, tex_normal, tex_diffuse, tex_specular, tex_depth;
    GLuint tex_count, tex_overflow, ssbo_slots, ssbo_slot_ranks, ssbo_nodes, capacity;
    unsigned long used;             /* when it was last the current one */
} tyn__gl_size_state;
/* exchange the frame's and the shadow pass's per-size state with s */
struct tyn__gl_shadow_pass;
void tyn__gl_size_swap(tyn__gl_frame *f, struct tyn__gl_shadow_pass *p, tyn__gl_size_state *s);
/* deletes s's GL objects (s empty afterwards) */
void tyn__gl_size_release(tyn__gl_size_state *s);
/* (Re)builds the Gamma and surface tables and uploads them; on failure the old stay. */
bool tyn__gl_frame_set_phase(tyn__gl_frame *f, const tyn_phase *phase, tyn_error *err);
/* The camera frame and view-projection, the Frame block uploaded and bound, the tables
 * bound, the timestamps restarted. */
void tyn__gl_frame_begin(tyn__gl_frame *f);
/* tex_surface's Phong layers for the materials' exponents as they are now (rebuilt when
 * one changed since the last call or the phase function did) */
void tyn__gl_frame_iss_layers(tyn__gl_frame *f);
/* binds the Frame block's buffer (present and composite, outside a draw) */
void tyn__gl_frame_bind_block(const tyn__gl_frame *f);
void tyn__gl_frame_stamp(tyn__gl_frame *f, int tag);
/* after glFinish: GPU ms of the surface, shadow and light passes */
void tyn__gl_frame_read_stamps(const tyn__gl_frame *f, double *surface_ms, double *shadow_ms, double *light_ms);
/* the G-buffer (distance, normal, diffuse, specular) on its texture units */
void tyn__gl_frame_bind_gbuffer(const tyn__gl_frame *f);
/* the frame's objects with their model matrices through p (uModel, uNormalMat and the
 * material uniforms); casters_only: those that cast shadows */
void tyn__gl_frame_draw_objects(const tyn__gl_frame *f, const tyn__gl_program *p, bool casters_only);
/* one full-screen triangle */
void tyn__gl_frame_fullscreen(const tyn__gl_frame *f);
/* column-major view-projection of an eye with forward f, right rt, up up (orthonormal),
 * standard depth (-1 near, 1 far: the baselines' shadow maps) */
void tyn__gl_view_proj(const float eye[3], const float f[3], const float rt[3], const float up[3], float tan_half,
                       float aspect, float n, float fa, float vp[16]);
/* the camera's view-projection of an eye (off-centre rays included) with reversed Z:
 * depth 1 at the near plane and 0 at the far one (which may be infinite), for
 * GL_ZERO_TO_ONE clip control: a 32-bit float depth then holds any near plane */
void tyn__gl_eye_view_proj(const tyn__gl_eye *e, float vp[16]);
/* that projection's depth row: z_clip = A Z + B, so depth = B / z - A at eye depth z
 * (n / z with an infinite far plane; 1 at the near plane, 0 at the far one) */
void tyn__gl_eye_depth_row(const tyn__gl_eye *e, float *A, float *B);

/* ---------------------------------------------------------------------------------- */
/* The passes, each with its objects, create and destroy                               */

/* pass_surface.c: step 2, the G-buffer and the ambient terms */
typedef struct tyn__gl_surface_pass {
    tyn__gl_program prog;
    tyn__gl_program sky;            /* sky.frag: a bounded medium's sky pixels */
    tyn__gl_program import;         /* depth_import.frag: the caller's depth instead */
    GLuint sampler;                 /* nearest, no comparison: the caller's depth texture */
} tyn__gl_surface_pass;
bool tyn__gl_surface_create(tyn__gl_surface_pass *p, tyn_error *err);
void tyn__gl_surface_destroy(tyn__gl_surface_pass *p);
/* step 2 from the scene's objects, or (f->view set) from the caller's depth texture */
void tyn__gl_surface_draw(tyn__gl_surface_pass *p, tyn__gl_frame *f);

/* A light's reach this frame (docs/light-reach.md): its radius (INFINITY: none) and the
 * target's pixels it can touch, x, y, w, h (the whole target without a reach) */
typedef struct tyn__gl_reach { float radius; int rect[4]; } tyn__gl_reach;
/* a pass's state limited to the reach's rectangle (no scissor without a reach) */
static inline void tyn__gl_scissor_to(tyn__gl_pass_state *st, const tyn__gl_reach *reach)
{
    st->scissor = isfinite(reach->radius);
    for (int i = 0; i < 4; i++) st->scissor_box[i] = reach->rect[i];
}

/* pass_shadow.c: steps 1 and 4 on the CPU, kept per light; step 5, the crossings */
typedef struct tyn__gl_volume_cache {
    float light[4];                 /* the light the volumes were built for (homogeneous:
                                     * a directional light is (-direction, 0)) */
    size_t nv;
    float *v;                       /* nv homogeneous vertices: the volumes' sides (drawn) */
    bool *facing;                   /* per caster triangle (tri_slab): faces the light */
    bool valid;
    /* per object: its vertices' place in v and their count, and whether they are still
     * those of its model matrix (an object that moved rebuilds only its own) */
    size_t *obj_at, *obj_n;
    bool *obj_ok;
    float reach;                    /* the reach they were built for (INFINITY: none); kept while
                                     * the frame's is between half of it and it */
    bool *obj_far;                  /* per object: beyond the reach (no volumes, not counted) */
    float eye[3];                   /* the eye eye_count was counted for */
    int eye_count;                  /* the volumes containing it */
    bool eye_valid;
} tyn__gl_volume_cache;
/* steps 1 and 4 on up to this many threads, for scenes with this many caster triangles */
enum { TYN__SHADOW_THREADS = 4, TYN__SHADOW_THREADED_TRIANGLES = 4096 };
enum { TYN__SLOTS = 8 };            /* crossings per pixel in its own slots (shadow.frag) */
extern const char tyn__gl_slots_define[]; /* "#define TYN_SLOTS 8\n" for the shaders */
typedef struct tyn__gl_shadow_pass {
    tyn__gl_program prog, prog_count; /* the crossings; the stencil count */
    tyn__gl_program prog_reach;     /* the crossings inside a light's reach (made on first use) */
    bool sorted;                    /* --shadows sorted: the paper's global order */
    /* per pixel its count of crossings and the head of its overflow list; its TYN__SLOTS
     * slots (and their ranks, sorted); the overflow nodes */
    GLuint tex_count, tex_overflow, ssbo_slots, ssbo_slot_ranks, ssbo_nodes, vbo_volume, vao_volume, ssbo_ranks;
    GLuint capacity;                /* overflow nodes the node buffer holds */
    GLuint ssbo_log;                /* per light: the overflow nodes it wanted this frame */
    int log_cap;
    size_t volume_cap;              /* vertices the volume buffer holds */
    float *volume;                  /* where steps 1 and 4 build one light's volumes (then cached) */
    float *world;
    int threads, max_vertices, caster_triangles;
    size_t *slab, *slab_count;      /* per object: where its sides start in volume, their vertices */
    size_t *tri_slab;               /* per object: where its triangles start in a facing array */
    float *ranks, *rank_key;        /* sorted: per triangle its back-to-front place */
    int *rank_index;
    tyn__gl_volume_cache *cache;    /* per light */
    int cache_cap;
    float *cache_models;            /* the model matrices every valid entry was built with */
    int rebuilt, reused;            /* lights, in this draw */
    int casters_rebuilt;            /* (light, caster) volumes built in this draw */
} tyn__gl_shadow_pass;
bool tyn__gl_shadow_create(tyn__gl_shadow_pass *p, const tyn__gl_frame *f, bool sorted, tyn_error *err);
void tyn__gl_shadow_destroy(tyn__gl_shadow_pass *p);
/* remakes the per-object state after f->objects changed (every light's volumes are
 * built again) */
void tyn__gl_shadow_objects_changed(tyn__gl_shadow_pass *p, const tyn__gl_frame *f);
/* remakes the per-pixel state for f's size (after tyn__gl_frame_resize) */
void tyn__gl_shadow_resize(tyn__gl_shadow_pass *p, const tyn__gl_frame *f);
void tyn__gl_shadow_reserve(tyn__gl_shadow_pass *p, int lights);   /* room for this many lights' volumes */
void tyn__gl_shadow_forget(tyn__gl_shadow_pass *p, int light);     /* a new light at this index */
void tyn__gl_shadow_remove(tyn__gl_shadow_pass *p, int light);     /* the lights after it move down */
/* before the lights: every cached volume dropped if a caster moved */
void tyn__gl_shadow_begin(tyn__gl_shadow_pass *p, const tyn__gl_frame *f);
/* links the crossings' program for lights with a reach; before any draw with one */
bool tyn__gl_shadow_use_reach(tyn__gl_shadow_pass *p, tyn_error *err);
/* light li's volumes (rebuilt or reused) and their crossings in front of the visible
 * surfaces into the per-pixel lists, left bound for the light pass (those behind are
 * rejected by the depth test: the count at the eye, which needed them, comes from the
 * CPU: *eye_count); returns the number of volume vertices (0: no shadows) and adds the
 * CPU seconds of steps 1 and 4 and of the eye's count to *cpu_seconds. With count_only
 * (no volumetric shadows to draw: the count at the surfaces is all the light pass needs),
 * the crossings are counted in the stencil buffer instead (Everitt and Kilgard's z-pass,
 * the count at the eye from the CPU), no list. With a reach (reach->radius finite; see
 * tyn__gl_shadow_use_reach) only the casters it touches have volumes, and the stencil or
 * the lists are cleared and drawn in reach->rect, the lists holding only the crossings
 * inside the sphere (those before it added to the count at its entry). */
size_t tyn__gl_shadow_draw(tyn__gl_shadow_pass *p, tyn__gl_frame *f, int li, bool count_only,
                           const tyn__gl_reach *reach, int *eye_count, double *cpu_seconds);
/* after a frame's lights: whether a light wanted more overflow nodes than there were (its
 * pixels then lack crossings); if so the node buffer has grown and the frame must be
 * drawn again. Reads the per-light log back: the one wait for the GPU per frame. */
bool tyn__gl_shadow_overflowed(tyn__gl_shadow_pass *p, int lights);
/* --shadows map: the per-pixel count image cleared (in reach->rect) and bound at image 0 */
void tyn__gl_shadow_count_image(tyn__gl_shadow_pass *p, const tyn__gl_reach *reach);

/* a texture's sampling: bilinear, clamped to its edges; depth_compare: a shadow map's
 * (compared with LEQUAL, 2 x 2 PCF) */
static inline void tyn__gl_texture_linear(GLuint tex, bool depth_compare)
{
    glTextureParameteri(tex, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(tex, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(tex, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(tex, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTextureParameteri(tex, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
    if (!depth_compare) return;
    glTextureParameteri(tex, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glTextureParameteri(tex, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
}

/* a sampler object that reads texels as they are: nearest, no comparison (a caller's depth,
 * a shadow map's distances) */
static inline GLuint tyn__gl_sampler_nearest(void)
{
    GLuint s;
    glCreateSamplers(1, &s);
    glSamplerParameteri(s, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glSamplerParameteri(s, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glSamplerParameteri(s, GL_TEXTURE_COMPARE_MODE, GL_NONE);
    return s;
}

/* a spot's cosines of its cone's half-angles: out[0] outer, out[1] inner */
static inline void tyn__gl_spot_cosines(const tyn_light *l, float out[2])
{
    out[0] = (float)cos(l->outer_cone_deg * (TYN__PI / 180.0));
    out[1] = (float)cos(l->inner_cone_deg * (TYN__PI / 180.0));
}

/* a Phong exponent's place among the spot ISS factors' bins (r = 2^k): log2 r, r clamped
 * to [1, 2^(BINS - 1)], snapped to a whole bin within 1e-4 (light.frag's spot_iss_lobe
 * reads the bins around it the same way) */
static inline float tyn__gl_spot_bin(float r)
{
    float k = log2f(fminf(fmaxf(r, 1.0f), (float)(1 << (TYN_SPOT_ISS_BINS - 1)))), n = roundf(k);
    return fabsf(k - n) < 1e-4f ? n : k;
}

/* pass_light.c: step 3 per light, one program per variant: light.frag's switches, one
 * bit each of the variant key. The type-free bits come from the frame and the mode; a
 * light type adds its own (tyn__gl_light_type.variant). The combinations that occur:
 * without MEDIUM, only SURFACE, SHADOWS and a type bit (classic; the composite's
 * medium-free frame draws none); VOLUMETRIC, ISS, TABLE and BOUNDED only with MEDIUM;
 * SORTED only with SHADOWS; OUTSIDE only with BOUNDED, never with SUN; TABLE never with
 * SUN; LOBE_MIX only with SPOT, ISS and SURFACE; SPOT and SUN exclusive; REACH (a light's
 * reach, docs/light-reach.md) never with SUN. MAP (--shadows map, docs/shadow-map-volumes.md:
 * the surfaces' shadows from the map; with VOLUMETRIC no in-scattering of the light
 * pass's own, the walls' instead) never with SHADOWS; MESH (the lit region's walls: the
 * medium's terms of their fragments) only with MEDIUM and VOLUMETRIC, never with SURFACE,
 * ISS, SHADOWS or MAP. */
enum {
    TYN__V_MEDIUM = 1, TYN__V_VOLUMETRIC = 2, TYN__V_ISS = 4, TYN__V_SHADOWS = 8, TYN__V_SURFACE = 16,
    TYN__V_SORTED = 32, TYN__V_TABLE = 64, TYN__V_SPOT = 128, TYN__V_BOUNDED = 256, TYN__V_OUTSIDE = 512,
    TYN__V_SUN = 1024, TYN__V_LOBE_MIX = 2048, TYN__V_REACH = 4096, TYN__V_MAP = 8192, TYN__V_MESH = 16384,
    TYN__V_DENSE = 32768, /* a sun in a box dense for its ISS (tyn_sun_iss_grid_layers) */
    TYN__V_OCCLUDED = 65536, /* the ISS scaled by the probes' ratio (docs/occluded-iss.md):
                              * only with ISS and SURFACE, never with MESH */
    TYN__V_DEFICIT = 131072, /* the probes themselves: MEDIUM with the type's bits, MAP
                              * where the light has a map, never SURFACE */
    TYN__V_MANY = 262144,    /* the light pass of the pixels with more crossings than it sorts
                              * at once (light.frag): only with SHADOWS */
    TYN__V_ALONE = 524288    /* the surfaces' light as it leaves them (frame.surfaces_alone):
                              * only with MEDIUM and SURFACE, never with VOLUMETRIC, SHADOWS,
                              * TABLE, MAP, MESH or DEFICIT */
};
typedef struct tyn__gl_light_flags {
    bool iss, volumetric, shadows, sorted, table;
    bool direct;                /* with the surfaces' terms: their direct light (false: their ISS
                                 * alone: the caller's surfaces, or a second draw of the surfaces
                                 * alone without the stencil test) */
    int index;                  /* the light's index in the frame (its per-light tables) */
    bool outside;               /* the light is outside the medium's bounds */
    bool stencil;               /* the shadows counted in the stencil buffer (no list) */
    bool in_shadow;             /* with stencil: only where the count is not 0, the surfaces
                                 * unlit (the occluded ISS's gather there: their ISS alone) */
    int eye_count;              /* the light's volumes containing the eye */
    tyn__gl_reach reach;        /* its reach this frame (docs/light-reach.md); radius INFINITY: none */
    bool map;                   /* --shadows map: its in-scattering drawn by its lit region's mesh
                                 * (tyn__gl_light_mesh_draw), its surfaces' shadows from its cube map */
    float map_range;            /* the cube maps' range and texels per side */
    int map_size;
    const float *map_sun;       /* a sun's: its map's view-projection (16 floats), then a texel in
                                 * metres and depth units per metre, then its inverse (16 floats:
                                 * struct tyn__gl_map_sun) */
    bool occluded;              /* its ISS less the deficit bound on TYN__UNIT_DEFICIT */
    int probe;                  /* the deficit's probes: one per probe x probe pixels */
    bool deficit_map;           /* the deficit's visibility from its map (map_range, map_sun) */
} tyn__gl_light_flags;
/* TYN__TABLE_SLOTS: the in-scattering tables kept at most (2 MiB each, made on first use) */
enum { TYN__TABLE_COLUMNS = 512, TYN__TABLE_ROWS = 256, TYN__TABLE_SLOTS = 32, TYN__GRID_THREADS = 8 };
typedef struct tyn__gl_light_pass {
    struct tyn__gl_light_variant { int key; tyn__gl_program *prog; } *variants; /* those linked so far */
    int num_variants, variants_cap;
    tyn__gl_program build;          /* inscatter_table.comp */
    /* the lights' G(gamma, alpha), RGBA32F, each kept with what it was built for: a table
     * depends only on the light's and the eye's positions, the extinction and the phase
     * function, so a kept one is what a build would write (pass_light.c's table_for) */
    struct tyn__gl_table_slot {
        GLuint tex;
        float light[3], eye[3], ext[3];
        unsigned phase_serial;
        unsigned long used;         /* table_clock at its last use */
    } table[TYN__TABLE_SLOTS];
    int table_slots;                /* made so far */
    unsigned long table_clock, table_frame; /* uses so far; the clock when the frame began */
    int tables_built, tables_kept;  /* this frame's (tyn_frame_timing) */
    GLuint tex_spot_iss;            /* RGBA32F 3D: the spot ISS factors (tyn_spot_iss_build), per
                                     * light, per exponent bin in use, 2 N_NRM slices (harmonics
                                     * 0-3, then 4-7) */
    tyn_spot_iss_basis spot_basis[TYN_SPOT_ISS_BINS]; /* what they share, per bin (r = 2^k) */
    unsigned spot_basis_serial[TYN_SPOT_ISS_BINS];    /* the frame's phase_serial each was built for */
    unsigned spot_bins;             /* the bins in use (bit k: r = 2^k), tex_spot_iss's layout */
    GLuint tex_sun_iss;             /* R32F: the suns' ISS over a slab (tyn_sun_iss_build) */
    unsigned sun_iss_serial;        /* the frame's phase_serial it was built for */
    bool sun_iss_built;
    /* per light index, in a medium that ends: its ISS correction grid
     * (tyn_sun_iss_grid_build, tyn_point_iss_grid_build), RGBA32F 3D, and what it was built
     * for (dir: a sun's direction, a point light's position) */
    struct tyn__gl_iss_grid {
        GLuint tex;
        int n[3], layers;
        float dir[3], ext[3];
        double lo[3], hi[3];
        unsigned phase_serial;
        bool sun;
    } *iss_grid;
    int iss_grids;
    /* a point or spot light's grid built by iss_grid_point.comp (on a GPU; on a rasteriser
     * that runs on the CPU, llvmpipe's, tyn_point_iss_grid_build's C is faster) */
    bool grids_on_gpu;
    tyn__gl_program point_grid;
    tyn__gl_link_failure point_grid_failed;
    int spot_layers;                /* lights tex_spot_iss has room for */
    struct tyn__gl_spot_key { float ci, co; unsigned phase_serial; bool built; } *spot_key;
    GLuint many_cmd;                /* the TYN__V_MANY pass's indirect draw: one instance of the
                                     * full-screen triangle where the light pass found such a pixel */
    tyn__gl_link_failure kept;
} tyn__gl_light_pass;
/* links the variants a frame of this mode uses (the others on first use) */
bool tyn__gl_light_create(tyn__gl_light_pass *p, tyn_render_mode mode, bool iss, bool sorted, bool table,
                          tyn_error *err);
void tyn__gl_light_destroy(tyn__gl_light_pass *p);
/* a frame begins (tyn_renderer_draw, composite, composite_view: all its passes): the
 * in-scattering tables it uses are kept for its later passes, its counts start at 0 */
void tyn__gl_light_frame_begin(tyn__gl_light_pass *p);
/* the per-light tables of light (flags as for its draw; shadows do not matter), made or
 * kept: before the frame's passes, so that the light pass only binds them */
void tyn__gl_light_tables(tyn__gl_light_pass *p, const tyn__gl_frame *f, const tyn_light *light,
                          tyn__gl_light_flags flags);
bool tyn__gl_light_draw(tyn__gl_light_pass *p, tyn__gl_frame *f, const tyn_light *light, tyn__gl_light_flags flags,
                        tyn_error *err);
/* --shadows map: light's lit region's walls (the buffer at binding 6 and the indirect
 * command bound, lit_walls.comp's), each fragment in front of the surfaces adding its +-F
 * into the float target and its +-1 into the count image (docs/shadow-map-volumes.md) */
bool tyn__gl_light_mesh_draw(tyn__gl_light_pass *p, tyn__gl_frame *f, const tyn_light *light,
                             tyn__gl_light_flags flags, tyn_error *err);
/* the light's occluded-ISS probes into the target bound (iss_occluded.c's four, its
 * viewport set): the hierarchies' buffers and the light's map bound */
bool tyn__gl_light_deficit_draw(tyn__gl_light_pass *p, tyn__gl_frame *f, const tyn_light *light,
                                tyn__gl_light_flags flags, tyn_error *err);

/* iss_occluded.c: the occluded ISS's probes (docs/occluded-iss.md): the scene's triangles
 * in two levels of hierarchies (src/geom/bvh.c) in shader storage buffers: one per mesh
 * in its own space, built once, and one over the placed instances, rebuilt when an object
 * moved; a probe target of one texel per `spacing` x `spacing` pixels: the width / 160
 * rounded, 1 to TYN__ISS_PROBE_MAX (the gather's 4 x 4 probes the same part of any image) */
enum { TYN__ISS_PROBE_MAX = 4, TYN__UNIT_DEFICIT = 18, TYN__BINDING_OCC_NODES = 9, TYN__BINDING_OCC_TRIS = 10,
       TYN__BINDING_OCC_TOP = 11, TYN__BINDING_MANY = 12 };
typedef struct tyn__gl_occluded {
    GLuint ssbo_nodes, ssbo_tris;   /* the meshes' hierarchies' nodes and triangles, one after another */
    GLuint ssbo_top;                /* the instances' hierarchy and the instances (light_occluded.glsl) */
    GLuint fbo, tex[4];             /* the probes: the Lambert term's integrals occluded (alpha 1 on
                                     * a surface) and not, the Phong lobe's occluded and not */
    int size[2];                    /* the probes of this frame: the viewport drawn */
    int cap[2];                     /* the probe textures' size: the largest asked for, so that
                                     * views of sizes that alternate do not make them anew */
    int spacing;                    /* pixels per probe and side */
    struct tyn__gl_occ_mesh {       /* per frame mesh (tyn__gl_object.gl_mesh) */
        const float *positions;     /* what its hierarchy was built from */
        const uint32_t *indices;
        int triangles;
        int root;                   /* its root in ssbo_nodes; -1: none (no object uses it) */
    } *meshes;
    int num_meshes;                 /* -1: none built */
    float *models;                  /* what the top level was built for */
    int models_n;                   /* -1: nothing built */
    bool baked;                     /* the last build had instances of a singular matrix, their
                                     * triangles placed in the world as one more mesh */
    int baked_root;                 /* that mesh's root in ssbo_nodes */
    float baked_box[6];             /* its box: lo, hi */
} tyn__gl_occluded;
void tyn__gl_occluded_init(tyn__gl_occluded *o);
void tyn__gl_occluded_destroy(tyn__gl_occluded *o);
/* before the lights: the hierarchy as the objects are placed now, its buffers bound, the
 * probe target of the frame's size */
void tyn__gl_occluded_begin(tyn__gl_occluded *o, tyn__gl_frame *f);
/* light's probes drawn and bound on TYN__UNIT_DEFICIT and the three next; the frame's target bound again */
bool tyn__gl_occluded_draw(tyn__gl_occluded *o, tyn__gl_light_pass *lp, tyn__gl_frame *f, const tyn_light *light,
                           tyn__gl_light_flags flags, tyn_error *err);

/* cube_maps.c: the point and spot lights' cube shadow maps of radial distance (the
 * baselines', --shadows map's): one GL_TEXTURE_CUBE_MAP_ARRAY of DEPTH_COMPONENT32F, six
 * layers per light index (GL's face order), each texel the distance to the nearest caster
 * over range (1: none nearer than range); sampled with LEQUAL comparison, bilinear (2 x 2
 * PCF), unless a sampler object says otherwise */
enum { TYN__CUBE_MAP_DEFAULT = 1024, /* texels per side, tyn_baseline_desc.shadow_map_size 0 */
       TYN__ISS_MAP_DEFAULT = 256 };  /* the same for the maps only the occluded ISS reads */
typedef struct tyn__gl_cube_maps {
    tyn__gl_program prog;           /* shadowmap.frag */
    tyn__gl_link_failure kept;
    GLuint tex, fbo;
    int lights, size;               /* what tex was made for */
    float *pos;                     /* per light: its position as drawn (NAN: not drawn) */
    float *models;                  /* the casters' model matrices they were drawn with */
    int models_n;                   /* -1: draw them all again */
    float range;
    int redrawn;                    /* lights drawn (or read from an engine's map) in the last call */
    bool redrawn_all;               /* ... all of them (a caster moved, the range or the size changed) */
    unsigned *stamp, clock;         /* per light: the clock when its map was last drawn */
    tyn__gl_program import;         /* cube_import.frag: an engine's map into one face (on first use) */
    float range_now;                /* this call's range */
    GLuint sampler;                 /* nearest, no comparison: the engine's map */
    struct tyn__gl_cube_source { unsigned texture, version; } *source; /* per light: the engine's map it
                                     * was read from (texture 0: drawn by tyndall) */
} tyn__gl_cube_maps;
/* every point and spot light's map drawn again where it moved (all of them when a caster
 * moved, or range or size changed), the frame's casters through it, or read from the
 * engine's map (f->light_maps) where its texture or version changed; leaves cm->fbo bound */
bool tyn__gl_cube_maps_draw(tyn__gl_cube_maps *cm, tyn__gl_frame *f, int size, float range, tyn_error *err);
/* the casters changed: every map drawn again at the next call */
void tyn__gl_cube_maps_forget(tyn__gl_cube_maps *cm);
void tyn__gl_cube_maps_destroy(tyn__gl_cube_maps *cm);

/* pass_shadow_map.c: --shadows map (docs/shadow-map-volumes.md), a point or spot light's
 * volumetric shadows from its cube map: its lit region's mesh */
typedef struct tyn__gl_map_pass {
    tyn__gl_cube_maps cubes;
    tyn__gl_program walls, finish;  /* lit_walls.comp: the walls appended; the draw's count and the eye */
    tyn__gl_link_failure kept;
    GLuint raw;                     /* a nearest sampler, no comparison */
    /* per light: its walls (a header, then their vertices), the vertices the buffer holds,
     * the map they were made from (its stamp; 0: none), the vertices it wanted */
    struct tyn__gl_map_walls { GLuint ssbo, capacity; unsigned stamp; } *lw;
    int lw_cap;
    GLuint log;                     /* per light: the vertices it wanted this frame */
    int size;                       /* this frame's texels per side */
    float range;                    /* the maps' range this frame */
    bool casters;                   /* this frame has shadow casters (without, no light has a map) */
    int walls_built;                /* lights whose walls were made this frame (the others kept) */
    /* the suns' orthographic maps over the medium's box (a layer per light index), drawn
     * again where a sun turned or a caster moved; per light its view-projection, inverse,
     * texel in metres and depth units per metre (tyn__gl_sun_space), and its direction */
    tyn__gl_program smap_ortho, walls_sun, finish_sun;
    GLuint tex_sun, fbo_sun;
    int sun_layers, sun_size;
    struct tyn__gl_map_sun { float vp[16], foot, zscale, inv[16], dir[3]; unsigned lit_stamp; } *suns;
    float sun_box[6];               /* the box they were drawn over */
    bool sun_maps;                  /* this frame's suns have maps (casters and a medium that ends) */
    /* with the occluded ISS, per sun the volume it lights (sun_lit.comp: per map texel the
     * length of its ray lit inside the box; R32F, a layer per light, lit_side texels per
     * side, the power of two at or above the maps', with their mips), made with the map */
    tyn__gl_program sun_lit;
    GLuint tex_lit;
    int lit_side, lit_layers;
} tyn__gl_map_pass;
enum { TYN__UNIT_SUN_LIT = 22 }; /* light_occluded.glsl's uSunLit */
/* before the lights: the maps drawn where lights or casters moved (size texels per side),
 * and with lit_volume the suns' lit volumes; bound for the light pass; the frame's target
 * bound again */
bool tyn__gl_map_begin(tyn__gl_map_pass *mp, tyn__gl_frame *f, int size, bool lit_volume, tyn_error *err);
/* whether l's shadows come from the map this frame (casters, and for a sun a medium that ends) */
bool tyn__gl_map_light(const tyn__gl_map_pass *mp, const tyn_light *l);
/* light li's sun map: its view-projection, a texel in metres, depth units per metre
 * (tyn__gl_light_flags.map_sun); NULL without sun maps this frame */
const float *tyn__gl_map_sun(const tyn__gl_map_pass *mp, int li);
/* l's walls appended and drawn: their share of its in-scattering added, their count per
 * pixel in sp's count image (cleared in flags.reach's rectangle) for the light pass */
bool tyn__gl_map_draw(tyn__gl_map_pass *mp, tyn__gl_light_pass *lp, struct tyn__gl_shadow_pass *sp, tyn__gl_frame *f,
                      const tyn_light *light, tyn__gl_light_flags flags, tyn_error *err);
/* after a frame's lights: whether a light wanted more wall vertices than there was room
 * for; if so the buffer has grown and the frame must be drawn again */
bool tyn__gl_map_overflowed(tyn__gl_map_pass *mp, int lights);
void tyn__gl_map_destroy(tyn__gl_map_pass *mp);

/* pass_present.c: the float target into the caller's framebuffer */
typedef struct tyn__gl_present_pass {
    tyn__gl_program prog;
    tyn__gl_program upsample;       /* a downsampled view's composite (present.frag with TYN_UPSAMPLE) */
    tyn__gl_program own, own_mark, own_fog; /* tyndall's own frame's (TYN_OWN): the composite, the
                                     * pixels to refine into the stencil, their ambient fog */
    GLuint sampler;                 /* nearest, no comparison: the caller's depth texture */
} tyn__gl_present_pass;
enum { TYN__PRESENT_LINEAR, TYN__PRESENT_SRGB, TYN__PRESENT_COMPOSITE };
bool tyn__gl_present_create(tyn__gl_present_pass *p, tyn_error *err);
void tyn__gl_present_destroy(tyn__gl_present_pass *p);
/* view: composite_view's (NULL otherwise); a downsampled one (downsample > 1) is composited
 * at the caller's every pixel from its depth texture, the medium upsampled */
void tyn__gl_present_draw(tyn__gl_present_pass *p, tyn__gl_frame *f, unsigned framebuffer, int x, int y, int w, int h,
                          float exposure, int mode, const tyn__gl_view *view);
/* medium_downsample (docs/downsampled-medium.md): the low size's medium (f's targets now)
 * composited over the own frame's colour in fbo (its colour and depth-stencil: the own
 * size's), upsampled by depth read from dist (the own size's distance texture); with
 * refine > 0 the pixels the upsampling cannot be trusted at are marked 1 in the stencil
 * (the others 0), and the rectangles marks (x, y, w, h: around the lights seen, whose
 * glow's peak falls between the low texels), and get only their ambient fog and T, for
 * the light pass to add their in-scattering at every pixel */
void tyn__gl_present_own(tyn__gl_present_pass *p, tyn__gl_frame *f, GLuint fbo, GLuint dist, const tyn__gl_view *view,
                         float refine, const int (*marks)[4], int num_marks);
/* the caller's depth's mapping, as depth_import.frag's and present.frag's uDepthMap,
 * uOurDepth and uDownsample read it */
void tyn__gl_view_uniforms(const tyn__gl_program *g, const tyn__gl_view *v, const tyn__gl_eye *e);

/* baseline.c, baseline_march.c, baseline_froxel.c, baseline_inputs.c: what engines use instead */
typedef struct tyn__gl_baseline_inputs {
    float lo[3], hi[3];             /* the fog box */
    float shadow_far;               /* the shadow maps' radial range */
    float z0, zfar;                 /* froxel slices */
    int smap_size;
} tyn__gl_baseline_inputs;
typedef struct tyn__gl_baselines {
    tyn__gl_program smap_ortho, march, inject, integrate, apply;
    tyn__gl_program inject_t, integrate_h; /* froxel_temporal: jittered, reprojected, half floats */
    tyn__gl_program march_half, march_blur, march_up; /* march_downsample: march, blur, upsample */
    GLuint fbo_low, fbo_blur, tex_low_scatter, tex_low_dist, tex_low_blur;
    int low_size[2];                /* what the low targets were made for */
    bool linked;
    tyn__gl_link_failure kept;
    tyn__gl_cube_maps cubes;        /* the point and spot lights' */
    GLuint fbo_smap, ssbo_lights;   /* fbo_smap: the suns' maps */
    GLuint tex_sunmap;              /* the suns' orthographic maps over the fog box, one layer per light */
    int sunmap_lights, sunmap_size; /* what tex_sunmap was made for */
    GLuint tex_fx_in, tex_fx_l, tex_fx_t;
    int fx_dims[3];                 /* what the froxel textures were made for */
    bool fx_half;                   /* ... and whether in half floats (froxel_temporal) */
    GLuint tex_fx_hist;             /* froxel_temporal: the last frame's blended injection */
    bool fx_history;                /* it holds one, seen through prev_view_proj */
    float prev_view_proj[16], prev_z0, prev_zfar;
    unsigned fx_frame;              /* the jitter's frame */
    unsigned frame_index;           /* the ray-marching jitter's frame */
} tyn__gl_baselines;
bool tyn__gl_baseline_check(const tyn_baseline_desc *b, tyn_error *err);
void tyn__gl_baselines_destroy(tyn__gl_baselines *b);
/* after the surface pass: shadow maps, then ray marching (mode RAYMARCH) or froxels */
bool tyn__gl_baseline_draw(tyn__gl_baselines *b, tyn__gl_frame *f, const tyn_baseline_desc *d, tyn_render_mode mode,
                           tyn_error *err);
/* the uniforms of baseline.glsl (lights, shadow maps, fog box, slices) on p */
void tyn__gl_baseline_uniforms(const tyn__gl_program *p, const tyn__gl_frame *f, const tyn__gl_baseline_inputs *in);
void tyn__gl_march_draw(tyn__gl_baselines *b, tyn__gl_frame *f, const tyn__gl_baseline_inputs *in, int steps);
/* march_downsample ds: the march at one pixel per ds x ds block, blurred, upsampled */
void tyn__gl_march_half_draw(tyn__gl_baselines *b, tyn__gl_frame *f, const tyn__gl_baseline_inputs *in, int steps,
                             int ds);
/* temporal: jittered injection blended with the last frame's, reprojected (froxel_temporal) */
void tyn__gl_froxel_draw(tyn__gl_baselines *b, tyn__gl_frame *f, const tyn__gl_baseline_inputs *in, const int dims[3],
                         bool temporal);

/* baseline_inputs.c: a sun's light space fitted to the fog box: x along rt, y along up,
 * z along the light's travel d (unit), each scaled so that the box's projection spans
 * [-1, 1]; out: the orthographic view-projection (column-major; its first three rows are
 * baseline.glsl's BLight.ls), *foot the world size of a texel of a size x size map,
 * *zscale the depth's units per metre */
void tyn__gl_sun_space(const float dir[3], const float lo[3], const float hi[3], int size, float vp[16], float *foot,
                       float *zscale);

/* ---------------------------------------------------------------------------------- */
/* One home per light type (light_point.c, light_spot.c, light_sun.c; docs/extending.md):
 * what the effect, the shadow pass, the light pass and the baselines need of a light,
 * which they take from its type's table instead of switching on the type. light.frag's
 * side is light_point.glsl, light_spot.glsl and light_sun.glsl. */
typedef struct tyn__gl_light_type {
    const char *name;               /* the scene format's: "point", "spot", "directional" */
    bool needs_bounds;              /* its light arrives only through a medium that ends (sunlight) */
    bool directed;                  /* it has a direction, which the effect makes unit */
    bool at_infinity;               /* it comes from the point at infinity -direction: shadow volumes
                                     * from (-direction, 0), an orthographic shadow map */
    /* light.frag's key for this type from the type-free key k */
    int (*variant)(const tyn__gl_frame *f, int k);
    /* before the frame's passes (tyn__gl_light_tables): the per-light tables that the
     * variant key reads made, or kept from an earlier frame (the CPU's share of a light) */
    void (*tables)(tyn__gl_light_pass *p, const tyn__gl_frame *f, int key, int index, const tyn_light *l);
    /* as the light pass draws with g (variant key): those tables bound, its uniforms set */
    void (*bind)(const tyn__gl_light_pass *p, const tyn__gl_program *g, int key, int index, const tyn_light *l);
    /* the baselines' record of it: baseline.glsl's BLight, 24 floats (zeroed), with the
     * fog box and shadow-map size of in */
    void (*baseline)(const tyn_light *l, const tyn__gl_baseline_inputs *in, float *o);
} tyn__gl_light_type;
extern const tyn__gl_light_type tyn__gl_light_point, tyn__gl_light_spot, tyn__gl_light_sun;
/* l's type (every light that reaches the GL layer has a valid one) */
static inline const tyn__gl_light_type *tyn__gl_type_of(const tyn_light *l)
{
    return l->type == TYN_LIGHT_SPOT ? &tyn__gl_light_spot
           : l->type == TYN_LIGHT_DIRECTIONAL ? &tyn__gl_light_sun
                                              : &tyn__gl_light_point;
}

/* a light in homogeneous coordinates: (position, 1); one at infinity (-direction, 0) */
static inline void tyn__gl_light4(const tyn_light *l, float out[4])
{
    bool inf = tyn__gl_type_of(l)->at_infinity;
    for (int i = 0; i < 3; i++) out[i] = inf ? -l->direction[i] : l->position[i];
    out[3] = inf ? 0.0f : 1.0f;
}

/* light_grid.c: what the types share. fn(ctx, first, step) on as many parts as cores
 * online (at most TYN__GRID_THREADS and items), part t doing the items t, t + n, ...:
 * disjoint parts, so that what they fill is the same for any thread count */
void tyn__gl_parallel_items(void (*fn)(void *ctx, int first, int step), void *ctx, int items);
/* light index's ISS correction grid over the box of a medium that ends (a sun's:
 * tyn_sun_iss_grid_build; a point or spot light's: tyn_point_iss_grid_build), built again
 * when the light's direction or position, the box, the extinction or the phase function
 * changed; and bound for light.frag. Only for the variants that read it (ISS on the
 * surfaces, the light inside the box); nothing otherwise. */
void tyn__gl_light_iss_grid(tyn__gl_light_pass *p, const tyn__gl_frame *f, int variant, int index, const tyn_light *l);
void tyn__gl_light_iss_grid_bind(const tyn__gl_light_pass *p, int variant, int index);
/* light.frag's texture units of the per-light tables */
enum { TYN__UNIT_TABLE = 11, TYN__IMAGE_TABLE = 4, TYN__IMAGE_GRID = 5, TYN__UNIT_SPOT_ISS = 12, TYN__UNIT_SUN_ISS = 13, TYN__UNIT_ISS_GRID = 14 };

#endif
