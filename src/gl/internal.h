/* What the GL renderer's files share (src/gl): the renderer's state and helpers. */
#ifndef TYNDALL_GL_INTERNAL_H
#define TYNDALL_GL_INTERNAL_H

#include <epoxy/gl.h>

#include "model/internal.h"
#include "tyndall/gl.h"

typedef struct gpu_mesh { GLuint vao, vbo; GLsizei count; } gpu_mesh;

struct tyn_renderer {
    const tyn_scene *scene;
    tyn_renderer_desc desc;
    int width, height;
    tyn_gamma_table gamma;
    tyn_surface_tables surf;
    GLuint tex_gamma, tex_phase, tex_surface;
    GLuint fbo, tex_color, tex_dist, tex_normal, tex_diffuse, tex_specular, rb_depth;
    GLuint prog_surface, prog_shadow, prog_light, vao_empty;
    GLuint tex_heads, ssbo_nodes, vbo_volume, vao_volume, ssbo_ranks;
    float *ranks;                   /* --shadows sorted: per volume triangle, its back-to-front place */
    float *rank_key;
    int *rank_index;
    GLuint capacity;                /* nodes the crossing buffer holds */
    size_t volume_cap;              /* vertices the volume buffer holds */
    float *volume;                  /* CPU side of the shadow volumes of one light */
    bool *facing;
    float *world;
    gpu_mesh *meshes;
    long gl_errors;                 /* in the current (or last) call, through the debug scope */
    GLDEBUGPROC debug_forward;      /* the caller's callback during a call, if it had debug output on */
    const void *debug_forward_user;
    /* the per-frame state: from the scene's animation (tyn_renderer_set_time) or set by the caller */
    tyn_camera camera;
    tyn_light *lights;
    int num_lights, lights_cap;
    tyn_medium medium;
    bool has_medium;
    tyn_phase phase;                /* what the tables were built for */
    tyn_transform *transforms;
    tyn_frame_timing timing;
    GLuint prog_present;
    /* steps 1 and 4 are redone only when a light or a caster moved: per light its last
     * volumes, valid for the light position and caster transforms they were built for */
    struct volume_cache { float light[3]; size_t nv; float *v; bool valid; } *vcache;
    tyn_transform *vcache_transforms; /* the transforms every valid entry was built with */
    GLuint *queries;                /* GPU timestamps of the last draw, and what each one ends */
    int *query_tag, nq, query_cap;
    /* the baselines (baseline.c): cube shadow maps, ray marching, froxels */
    GLuint prog_smap, prog_march, prog_inject, prog_integrate, prog_apply;
    GLuint tex_smap, fbo_smap, ssbo_blights;
    int smap_lights, smap_size;     /* what tex_smap was made for */
    GLuint tex_fx_in, tex_fx_l, tex_fx_t;
    int fx_dims[3];                 /* what the froxel textures were made for */
    unsigned frame_index;           /* the ray-marching jitter's frame */
    bool baseline_failed;           /* a baseline program did not link: baseline_error says why */
    char baseline_error[sizeof(((tyn_error *)0)->msg)];
};

/* The caller's GL state, saved on entry to every call that touches GL (state.c) */
enum { TYN__GL_MAX_ENABLES = 32, TYN__GL_MAX_PIXEL = 12, TYN__GL_COLOR_MASKS = 8 };
typedef struct tyn__gl_caller_state {
    GLint draw_fbo, read_fbo, viewport[4], scissor_box[4], program, vao, pack_buffer, unpack_buffer;
    GLint blend_src, blend_dst, blend_src_a, blend_dst_a, blend_eq, blend_eq_a, depth_func, clip_origin, clip_depth;
    GLint stencil_mask, stencil_mask_back, polygon_mode[2], front_face, provoking;
    GLfloat depth_range[2];
    GLboolean depth_mask, color_mask[TYN__GL_COLOR_MASKS][4], enables[TYN__GL_MAX_ENABLES];
    GLint pixel[TYN__GL_MAX_PIXEL];
    bool has_debug;
    GLboolean debug_output, debug_sync;
    GLDEBUGPROC debug_fn;
    void *debug_user;
} tyn__gl_caller_state;

/* Saves the caller's state, installs r's debug callback (r->gl_errors counts from 0) and
 * puts the neutral state in place: every enable of state.c's list off, depth writes on
 * with GL_LESS, colour writes on, clip range -1..1, fill, CCW front faces, no pixel
 * buffers, default pixel storage, blending ONE/ZERO with ADD. */
void tyn__gl_enter(tyn_renderer *r, tyn__gl_caller_state *g);
/* Puts everything back; false (err: "what: N GL errors") if r's callback saw errors. */
bool tyn__gl_leave(tyn_renderer *r, const tyn__gl_caller_state *g, const char *what, tyn_error *err);

enum { STAMP_START, STAMP_SURFACE, STAMP_GAP, STAMP_SHADOW, STAMP_LIGHT };

/* a GPU timestamp ending a pass of that kind */
void tyn__gl_stamp(tyn_renderer *r, int tag);
GLuint tyn__gl_program(const char *vs_name, const char *main_name, const char *extra_name, tyn_error *err);
/* Fault injection for the tests: a shader file name whose compilation tyn__gl_program
 * makes fail (NULL: none), and the number of programs it has linked so far. */
extern const char *tyn__gl_fail_shader;
extern long tyn__gl_programs_linked;
void tyn__gl_set_common(GLuint p, const tyn_renderer *r, const tyn_medium *m, bool medium);
void tyn__gl_camera_frame(const tyn_camera *c, float f[3], float rt[3], float up[3]);
/* column-major view-projection of an eye with forward f, right rt, up up (orthonormal) */
void tyn__gl_view_proj(const float eye[3], const float f[3], const float rt[3], const float up[3], float tan_half,
                       float aspect, float n, float fa, float vp[16]);
/* the G-buffer (distance, normal, diffuse, specular) on texture units 3-6, as p's
 * uDist, uNormal, uDiffuseT, uSpecularT */
void tyn__gl_bind_gbuffer(const tyn_renderer *r, GLuint p);
/* the scene's objects with their current transforms, through the program p (uModel,
 * uNormalMat, the material uniforms); casters_only: those that cast shadows */
void tyn__gl_draw_objects(tyn_renderer *r, GLuint p, bool casters_only);

/* the baselines' passes after the surface pass: shadow maps, then ray marching or froxels */
bool tyn__baseline_draw(tyn_renderer *r, bool medium, bool medium_only, tyn_error *err);
void tyn__baseline_release(tyn_renderer *r);
bool tyn__baseline_check(const tyn_baseline_desc *b, tyn_error *err);

#endif
