/* tyndall info SCENE: a summary of a scene (a JSON file, a mesh file or a built-in). */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "tyndall/scene.h"

static void help(FILE *f)
{
    fprintf(f,
            "usage: tyndall info SCENE\n"
            "\n"
            "Prints a summary of a scene: objects with their triangles, open and\n"
            "non-manifold edges, lights, medium, camera and the scene's bounds.\n"
            "SCENE is a scene file (.json), a mesh file assimp reads (.gltf, .glb, .obj,\n"
            ".ply, ...) or a built-in scene:");
    for (const char *const *b = tyn_scene_builtin_names(); *b; b++) fprintf(f, " %s", *b);
    fprintf(f, ".\nExit status 2 when the scene is invalid; the message names the file and field.\n");
}

int tyn_cmd_info(int argc, char **argv)
{
    const char *scene_name = NULL;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { help(stdout); return TYN_EXIT_OK; }
        if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "tyndall info: unknown option '%s' (try 'tyndall info --help')\n", argv[i]);
            return TYN_EXIT_USAGE;
        }
        if (scene_name) { fprintf(stderr, "tyndall info: expected one scene, got '%s' and '%s'\n", scene_name, argv[i]); return TYN_EXIT_USAGE; }
        scene_name = argv[i];
    }
    if (!scene_name) { fprintf(stderr, "tyndall info: expected a scene (try 'tyndall info --help')\n"); return TYN_EXIT_USAGE; }
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_open(scene_name, &s, &err)) {
        fprintf(stderr, "tyndall info: %s\n", err.msg);
        return TYN_EXIT_USAGE;
    }
    printf("scene      %s\n", s.name);
    printf("image      %d x %d\n", s.width, s.height);
    printf("camera     position (%g, %g, %g) target (%g, %g, %g) up (%g, %g, %g) fov_y %g near %g far %g\n",
           s.camera.position[0], s.camera.position[1], s.camera.position[2], s.camera.target[0], s.camera.target[1],
           s.camera.target[2], s.camera.up[0], s.camera.up[1], s.camera.up[2], s.camera.fov_y, s.camera.near_plane,
           s.camera.far_plane);
    if (s.has_medium)
        printf("medium     extinction (%g, %g, %g) /m, albedo (%g, %g, %g), phase %s, ambient (%g, %g, %g)\n",
               s.medium.extinction[0], s.medium.extinction[1], s.medium.extinction[2], s.medium.albedo[0],
               s.medium.albedo[1], s.medium.albedo[2], tyn_phase_type_name(s.phase.type), s.medium.ambient[0],
               s.medium.ambient[1], s.medium.ambient[2]);
    if (!s.has_medium)
        printf("medium     none (clear air)\n");
    else if (s.medium.bounded)
        printf("           inside (%g, %g, %g) .. (%g, %g, %g) only (medium.bounds; clear air outside)\n",
               s.medium.bounds_min[0], s.medium.bounds_min[1], s.medium.bounds_min[2], s.medium.bounds_max[0],
               s.medium.bounds_max[1], s.medium.bounds_max[2]);
    printf("lights     %d\n", s.num_lights);
    int name_w = 12; /* the names column as wide as the longest name (a node's name in a glTF) */
    for (int i = 0; i < s.num_lights; i++) {
        int n = (int)strlen(s.lights[i].name);
        if (n > name_w) name_w = n;
    }
    for (int i = 0; i < s.num_lights; i++) {
        const tyn_light *l = &s.lights[i];
        bool sun = l->type == TYN_LIGHT_DIRECTIONAL;
        printf("  %-*s %-11s ", name_w, l->name[0] ? l->name : "-", tyn_light_type_name(l->type));
        if (!sun) printf("position (%g, %g, %g) ", l->position[0], l->position[1], l->position[2]);
        if (l->type != TYN_LIGHT_POINT) printf("direction (%.4g, %.4g, %.4g) ", l->direction[0], l->direction[1], l->direction[2]);
        if (l->type == TYN_LIGHT_SPOT) printf("cone %g-%g deg ", l->inner_cone_deg, l->outer_cone_deg);
        printf("intensity (%g, %g, %g) %s%s\n", l->intensity[0], l->intensity[1], l->intensity[2], sun ? "W/m^2" : "W/sr",
               s.light_anim && (s.light_anim[i].position.count || s.light_anim[i].intensity.count) ? " (animated)" : "");
    }
    printf("objects    %d, %ld triangles\n", s.num_objects, tyn_scene_triangle_count(&s));
    for (int i = 0; i < s.num_objects; i++) {
        const tyn_object *o = &s.objects[i];
        printf("  %-20.20s %-11s %8d triangles, %6d open edges, %4d non-manifold, material %s%s%s\n", o->name,
               tyn_object_type_name(o->type), o->mesh.num_triangles, o->mesh.num_open_edges,
               o->mesh.num_nonmanifold_edges, s.materials[o->material].name, o->casts_shadows ? "" : ", casts no shadow",
               s.object_anim && (s.object_anim[i].translate.count || s.object_anim[i].rotate_deg.count ||
                                 s.object_anim[i].scale.count) ? " (animated)" : "");
    }
    float lo[3], hi[3];
    tyn_scene_bounds(&s, lo, hi);
    printf("bounds     (%g, %g, %g) .. (%g, %g, %g)\n", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    if (s.duration > 0) printf("animation  %g s\n", s.duration);
    tyn_scene_release(&s);
    return TYN_EXIT_OK;
}
