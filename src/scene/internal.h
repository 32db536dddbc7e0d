/* Private declarations of the scene module (tyn__ prefix). */
#ifndef TYN_SCENE_INTERNAL_H
#define TYN_SCENE_INTERNAL_H

#include "tyndall/scene.h"

#define TYN__MAX_TRIANGLES_PER_OBJECT 20000000L

/* Knobs for the fuzz harness only: no file access from scenes, a smaller tessellation cap. */
extern bool tyn__scene_files_allowed;
extern long tyn__scene_max_triangles;

/* A growable vertex soup that procedural generators and importers fill. */
typedef struct tyn__soup {
    float *pos, *nrm;
    uint32_t *idx;
    int nv, nt, cap_v, cap_t;
} tyn__soup;

int tyn__soup_vertex(tyn__soup *s, float px, float py, float pz, float nx, float ny, float nz);
void tyn__soup_triangle(tyn__soup *s, int a, int b, int c);
bool tyn__soup_to_mesh(tyn__soup *s, const char *name, tyn_mesh *out, tyn_error *err); /* frees the soup */
void tyn__soup_free(tyn__soup *s);

/* Procedural shapes, placed in object space. Counts are validated by the caller. */
void tyn__gen_plane(tyn__soup *s, const float point[3], const float normal[3], float size, int subdivisions);
void tyn__gen_box(tyn__soup *s, const float lo[3], const float hi[3]);
void tyn__gen_sphere(tyn__soup *s, const float center[3], float radius, int subdivisions);
void tyn__gen_cylinder(tyn__soup *s, const float base[3], float radius, float height, int segments, bool caps);
void tyn__gen_cone(tyn__soup *s, const float base[3], float radius, float height, int segments, bool cap);
void tyn__gen_torus(tyn__soup *s, const float center[3], float major, float minor, int segments, int rings);
void tyn__gen_heightfield(tyn__soup *s, const float center[3], const float size[2], int nx, int nz,
                          const float *heights, float amplitude, unsigned seed);

long tyn__sphere_triangles(int subdivisions);

/* assimp import: appends objects (and materials, lights) for one file. */
typedef struct tyn__import_opts {
    const char *file;               /* resolved path */
    const char *json_path;          /* for messages, e.g. "objects[3].file" or "" */
    int material;                   /* >= 0: every mesh gets this material; < 0: import the file's */
    bool merge;                     /* one object for the whole file */
    bool import_lights, import_camera;
    tyn_transform transform;
    bool casts_shadows;
    const char *object_name;
} tyn__import_opts;
bool tyn__import(tyn_scene *scene, const tyn__import_opts *opts, tyn_error *err);

/* Appending to a scene (arrays grow by doubling; abort on out-of-memory). */
tyn_object *tyn__scene_add_object(tyn_scene *scene);
int tyn__scene_add_material(tyn_scene *scene, const tyn_material *m);
tyn_light *tyn__scene_add_light(tyn_scene *scene);
void tyn__scene_defaults(tyn_scene *scene);
void tyn__transform_identity(tyn_transform *t);
void tyn__scene_finish(tyn_scene *scene); /* animation arrays sized to lights/objects */

#endif
