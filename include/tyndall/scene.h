/* tyndall/scene.h: scenes (camera, image, medium, lights, materials, objects, animation).
 *
 * The JSON format is documented field by field in docs/scene-format.md. Conventions:
 * right-handed world, metres, fov_y the full vertical field of view in degrees,
 * intensity in W/sr per RGB channel, extinction in 1/m, diffuse the Lambertian
 * reflectance rho (BRDF rho/pi). A scene owns everything it points to; release it with
 * tyn_scene_release. Loaders fail with a message naming the file, the JSON path of the
 * field and what was expected; the CLI then exits with status 2. */
#ifndef TYNDALL_SCENE_H
#define TYNDALL_SCENE_H

#include "tyndall/geom.h"
#include "tyndall/model.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tyn_camera {
    float position[3], target[3], up[3];
    float fov_y;                    /* degrees, in (0, 180) */
    float near_plane, far_plane;    /* 0 < near < far */
} tyn_camera;

typedef enum tyn_light_type { TYN_LIGHT_POINT = 0, TYN_LIGHT_SPOT, TYN_LIGHT_DIRECTIONAL } tyn_light_type;

/* Lights are radiometric: W/sr, W/m^2. Photometric values (glTF's KHR_lights_punctual:
 * candela for point and spot lights, lux for directional ones) are divided by this, the
 * luminous efficacy of 555 nm light, as tyn_scene_load does for glTF files. */
#define TYN_LUMENS_PER_WATT 683.0f

typedef struct tyn_light {
    tyn_light_type type;            /* point, spot, directional: all three are rendered, with volumetric shadows */
    char name[64];
    float position[3];
    float direction[3];             /* spot and directional: unit direction of travel */
    float intensity[3];             /* W/sr per channel (directional: irradiance, W/m^2) */
    float inner_cone_deg, outer_cone_deg; /* spot */
} tyn_light;

typedef struct tyn_material {
    char name[64];
    float diffuse[3];               /* rho_d in [0, 1] */
    float specular[3];              /* rho_s in [0, 1] */
    float shininess;                /* Phong exponent, >= 0 */
} tyn_material;

typedef struct tyn_transform {
    float translate[3];
    float rotate_deg[3];            /* about x, then y, then z (applied in that order) */
    float scale[3];
} tyn_transform;

typedef enum tyn_object_type {
    TYN_OBJECT_PLANE = 0, TYN_OBJECT_BOX, TYN_OBJECT_SPHERE, TYN_OBJECT_CYLINDER, TYN_OBJECT_CONE,
    TYN_OBJECT_TORUS, TYN_OBJECT_HEIGHTFIELD, TYN_OBJECT_MESH, TYN_OBJECT_TYPE_COUNT
} tyn_object_type;

typedef struct tyn_object {
    tyn_object_type type;
    char name[64];
    int material;                   /* index into materials */
    bool casts_shadows;
    tyn_transform transform;        /* object to world (the mesh is in object space) */
    tyn_mesh mesh;
} tyn_object;

/* Keyframes: linear interpolation in time, held constant before the first and after
 * the last key. Each channel is optional. */
typedef struct tyn_key3 { float time; float value[3]; } tyn_key3;
typedef struct tyn_track3 { int count; tyn_key3 *keys; } tyn_track3;

typedef struct tyn_light_anim { tyn_track3 position, intensity; } tyn_light_anim;
typedef struct tyn_object_anim { tyn_track3 translate, rotate_deg, scale; } tyn_object_anim;
typedef struct tyn_medium_anim { tyn_track3 extinction, albedo, ambient; } tyn_medium_anim;

typedef struct tyn_scene {
    char name[128];
    char path[1024];                /* the file it came from ("" for built-in scenes) */
    tyn_camera camera;
    int width, height;
    bool has_medium;                /* false: clear air */
    tyn_medium medium;
    tyn_phase phase;
    int num_lights;
    tyn_light *lights;
    int num_materials;
    tyn_material *materials;
    int num_objects;
    tyn_object *objects;
    float duration;                 /* seconds; 0 when nothing is animated */
    tyn_light_anim *light_anim;     /* num_lights entries */
    tyn_object_anim *object_anim;   /* num_objects entries */
    tyn_medium_anim medium_anim;
} tyn_scene;

/* glTF files whose node hierarchy is deeper than this are refused before assimp reads
 * them (its recursion overflowed an 8 MiB stack at 20,000 levels); imports run on a
 * thread of their own with a 64 MiB stack, so the caller's stack size does not matter. */
#define TYN_SCENE_MAX_NODE_DEPTH 10000

bool tyn_scene_load(const char *path, tyn_scene *out, tyn_error *err); /* .json, or any mesh file */
bool tyn_scene_parse_json(const char *text, size_t len, const char *path, tyn_scene *out, tyn_error *err);
bool tyn_scene_builtin(const char *name, tyn_scene *out, tyn_error *err); /* fig1, paper-1, ... */
const char *const *tyn_scene_builtin_names(void);                         /* NULL-terminated */
/* A name of a built-in scene, or a file: what `tyndall render SCENE` accepts. */
bool tyn_scene_open(const char *name_or_path, tyn_scene *out, tyn_error *err);
void tyn_scene_release(tyn_scene *scene);

/* The scene's state at time t (seconds): lights, medium and object transforms. */
void tyn_scene_at_time(const tyn_scene *scene, float t, tyn_light *lights, tyn_medium *medium,
                       tyn_transform *transforms);
/* The camera's orthonormal frame: forward (towards target), right, up (right-handed:
 * right = forward x up, up = right x forward). */
void tyn_camera_basis(const tyn_camera *camera, double forward[3], double right[3], double up[3]);
/* Column-major 4x4 object-to-world matrix of a transform. */
void tyn_transform_matrix(const tyn_transform *t, float m[16]);

/* The checks every way into a scene runs (the JSON reader, the importer, the built-in
 * scenes, the renderer's setters): finite values within TYN_COORD_MAX,
 * TYN_INTENSITY_MAX and TYN_EXTINCTION_MAX (model.h), a spot's 0 <= inner < outer <= 90,
 * a camera's 0 < near < far, fov_y in (0, 180), target != position, up not parallel to
 * the view. `where` prefixes the message ("lights[2]"; NULL: "light" / "camera");
 * tyn_scene_validate's messages start with the scene's file. */
bool tyn_light_validate(const tyn_light *light, const char *where, tyn_error *err);
bool tyn_camera_validate(const tyn_camera *camera, const char *where, tyn_error *err);
bool tyn_scene_validate(const tyn_scene *scene, tyn_error *err);

long tyn_scene_triangle_count(const tyn_scene *scene);
void tyn_scene_bounds(const tyn_scene *scene, float lo[3], float hi[3]); /* geometry, world space, t = 0 */
const char *tyn_object_type_name(tyn_object_type type);
/* "point", "spot", "directional" (the scene format's names); NULL outside the enum */
const char *tyn_light_type_name(tyn_light_type type);
/* the type a name stands for; false (out untouched) for any other string or NULL */
bool tyn_light_type_parse(const char *name, tyn_light_type *out);

#ifdef __cplusplus
}
#endif
#endif
