/* The effect: the renderer's core (effect.c, docs/gl-passes.md), which knows no scene.
 * It holds the medium, the phase function's tables, the lights, the materials, the
 * meshes and their instances, the camera and the per-size state, and draws them through
 * the passes. The scene layer (renderer.c) is built on it: it makes an effect from a
 * scene and places the scene's objects as instances of their own meshes; the API's
 * mesh and instance ids then count from after those (base). */
#ifndef TYNDALL_GL_EFFECT_H
#define TYNDALL_GL_EFFECT_H

#include "gl/internal.h"

typedef struct tyn__effect_mesh {
    tyn_mesh mesh;
    bool owned;                     /* released with the renderer (add_mesh); false: a scene's */
} tyn__effect_mesh;

typedef struct tyn__effect_instance {
    int mesh, material;
    bool casts_shadows, drawn, live;
    int object;                     /* live: its place among the frame's objects and models */
} tyn__effect_instance;

struct tyn_renderer {
    tyn_renderer_desc desc;
    tyn__gl_debug debug;
    tyn__gl_frame frame;
    tyn__gl_surface_pass surface;
    tyn__gl_shadow_pass shadow;
    tyn__gl_light_pass light;
    tyn__gl_map_pass map;           /* --shadows map, and the occluded ISS's visibility */
    tyn__gl_occluded occluded;      /* the occluded ISS's hierarchy and probes */
    tyn__gl_present_pass present;
    tyn__gl_baselines baselines;
    /* the per-frame state, set by the caller (or by the scene layer's animation) */
    tyn_camera camera;
    tyn_light *lights;
    int num_lights, lights_cap;
    tyn_light_shadow_map *light_maps; /* per light: an engine's cube map (texture 0: none) */
    tyn_medium medium;
    bool has_medium;
    tyn_material *materials;        /* a copy; the frame's */
    int num_materials;
    tyn_frame_timing timing;
    tyn__effect_mesh *meshes;       /* [i]'s vertex buffer is the frame's meshes[i] */
    int num_meshes, meshes_cap;
    tyn__effect_instance *instances;
    int num_instances, instances_cap;
    int base;                       /* meshes and instances [0, base): the scene layer's */
    /* the live instances packed in id order, what the passes see (frame.objects), and
     * their model matrices (frame.models) */
    tyn__gl_object *objects;
    float *models;
    int num_objects;
    int size[2];                    /* its own size (create's, resize's): draw and composite render
                                     * at it; a view at its own (the frame's current size) */
    /* the per-size state of other sizes that views used, kept for their next turn */
    tyn__gl_size_state sizes[TYN__VIEW_SIZES - 1];
    unsigned long size_clock;
    GLuint fbo_own;                 /* medium_downsample: the own size's colour and depth-stencil,
                                     * composited into (the distance, which it reads, not attached) */
    bool refine_grew;               /* the last DRAW_REFINE's crossings overflowed the nodes */
    /* the scene layer's (renderer.c): NULL for an effect made from a desc */
    const tyn_scene *scene;
    tyn_transform *transforms;      /* set_time's: the scene's objects' and lights at the time, */
    tyn_light *scene_lights;        /* before they are placed and set */
};

/* What an effect is made of; lights and materials are copied, the phase's tables made
 * from phase (not kept). */
typedef struct tyn__effect_init {
    tyn_renderer_desc desc;         /* width and height: the first size (checked) */
    const tyn_medium *medium;       /* NULL: clear air */
    const tyn_phase *phase;
    const tyn_light *lights;
    int num_lights;
    const tyn_material *materials;
    int num_materials;
    tyn_camera camera;
} tyn__effect_init;
/* Checks the desc's baseline, the size, the medium, the lights; NULL with err on failure. */
tyn_renderer *tyn__effect_create(const tyn__effect_init *in, tyn_error *err);
void tyn__effect_destroy(tyn_renderer *r);

/* The caller's GL state around a call (tyn__gl_enter / tyn__gl_leave on r's debug scope) */
void tyn__effect_enter(tyn_renderer *r, tyn__gl_caller_state *saved);
bool tyn__effect_leave(tyn_renderer *r, const tyn__gl_caller_state *saved, const char *what, tyn_error *err);

/* Inside a GL scope: a mesh (owned: released with r) and its vertex buffer; its index */
int tyn__effect_add_mesh(tyn_renderer *r, const tyn_mesh *m, bool owned);
/* An instance of mesh (an index of tyn__effect_add_mesh) at model (checked by the caller);
 * its index. The passes see it after tyn__effect_objects_changed. */
int tyn__effect_add_instance(tyn_renderer *r, int mesh, const float model[16], int material, bool casts_shadows,
                             bool drawn);
/* the passes' objects remade from the live instances (every light's volumes built again) */
void tyn__effect_objects_changed(tyn_renderer *r);
/* a live instance's model matrix (its volumes rebuilt at the next draw if it moved) */
void tyn__effect_place(tyn_renderer *r, int instance, const float model[16]);
/* the lights replaced by n lights (their directions made unit) */
void tyn__effect_set_lights(tyn_renderer *r, const tyn_light *lights, int n);

#endif
