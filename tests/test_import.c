/* Real files no one here wrote: the models of Debian's assimp-testmodels load with the
 * triangle counts and bounds that an independent reading of the files gives, KHR lights
 * come in as lights, and the malformed files among them are refused cleanly. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#include "tyndall/scene.h"

#define MODELS "/usr/share/assimp/models"
#define SRC TYN_TEST_SOURCE_DIR

typedef struct facts { long triangles; float lo[3], hi[3]; } facts;

/* counts triangles (polygons fanned) and the vertex bounds straight from an OBJ file */
static facts read_obj(const char *path)
{
    facts f = {0, {INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
    FILE *fp = fopen(path, "r");
    assert_non_null(fp);
    char line[4096];
    while (fgets(line, sizeof line, fp)) {
        if (line[0] == 'v' && line[1] == ' ') {
            float p[3];
            if (sscanf(line + 2, "%f %f %f", &p[0], &p[1], &p[2]) == 3)
                for (int c = 0; c < 3; c++) { f.lo[c] = fminf(f.lo[c], p[c]); f.hi[c] = fmaxf(f.hi[c], p[c]); }
        } else if (line[0] == 'f' && line[1] == ' ') {
            int n = 0;
            for (char *tok = strtok(line + 2, " \t\r\n"); tok; tok = strtok(NULL, " \t\r\n")) n++;
            if (n >= 3) f.triangles += n - 2;
        }
    }
    fclose(fp);
    return f;
}

/* the same for an ASCII PLY file */
static facts read_ply(const char *path)
{
    facts f = {0, {INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
    FILE *fp = fopen(path, "r");
    assert_non_null(fp);
    char line[4096];
    long nv = 0, nf = 0;
    while (fgets(line, sizeof line, fp) && strncmp(line, "end_header", 10)) {
        sscanf(line, "element vertex %ld", &nv);
        sscanf(line, "element face %ld", &nf);
    }
    for (long i = 0; i < nv && fgets(line, sizeof line, fp); i++) {
        float p[3];
        if (sscanf(line, "%f %f %f", &p[0], &p[1], &p[2]) == 3)
            for (int c = 0; c < 3; c++) { f.lo[c] = fminf(f.lo[c], p[c]); f.hi[c] = fmaxf(f.hi[c], p[c]); }
    }
    for (long i = 0; i < nf && fgets(line, sizeof line, fp); i++) {
        int n = 0;
        if (sscanf(line, "%d", &n) == 1 && n >= 3) f.triangles += n - 2;
    }
    fclose(fp);
    return f;
}

static void check_file(const char *rel, facts want, bool check_bounds)
{
    char path[1024];
    snprintf(path, sizeof path, MODELS "/%s", rel);
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_load(path, &s, &err)) fail_msg("%s: %s", rel, err.msg);
    float lo[3], hi[3];
    tyn_scene_bounds(&s, lo, hi);
    long n = tyn_scene_triangle_count(&s);
    print_message("%-48s %6ld triangles (file says %ld), bounds (%g %g %g)..(%g %g %g)\n", rel, n, want.triangles, lo[0],
                  lo[1], lo[2], hi[0], hi[1], hi[2]);
    /* welding may drop triangles whose corners coincide; nothing else may go missing */
    long collapsed = 0;
    for (int i = 0; i < s.num_objects; i++) collapsed += s.objects[i].mesh.num_collapsed;
    if (n + collapsed != want.triangles) fail_msg("%s: %ld triangles + %ld collapsed, expected %ld", rel, n, collapsed, want.triangles);
    if (check_bounds)
        for (int c = 0; c < 3; c++)
            if (fabsf(lo[c] - want.lo[c]) > 1e-4f * (1 + fabsf(want.lo[c])) || fabsf(hi[c] - want.hi[c]) > 1e-4f * (1 + fabsf(want.hi[c])))
                fail_msg("%s: bounds axis %d (%g, %g), expected (%g, %g)", rel, c, lo[c], hi[c], want.lo[c], want.hi[c]);
    assert_true(s.num_lights >= 1);   /* a bare file gets a default light */
    assert_true(s.has_medium);
    tyn_scene_release(&s);
}

static void obj_and_ply_models_load_with_their_counts_and_bounds(void **state)
{
    static const char *objs[] = {"OBJ/box.obj", "OBJ/spider.obj", "OBJ/WusonOBJ.obj", "OBJ/concave_polygon.obj",
                                 "OBJ/cube_usemtl.obj", "OBJ/multiple_spaces.obj"};
    for (size_t i = 0; i < sizeof objs / sizeof objs[0]; i++) {
        char path[1024];
        snprintf(path, sizeof path, MODELS "/%s", objs[i]);
        check_file(objs[i], read_obj(path), true);
    }
    static const char *plys[] = {"PLY/cube.ply"};
    for (size_t i = 0; i < sizeof plys / sizeof plys[0]; i++) {
        char path[1024];
        snprintf(path, sizeof path, MODELS "/%s", plys[i]);
        check_file(plys[i], read_ply(path), true);
    }
}

static void gltf_models_load_as_scenes(void **state)
{
    /* BoxTextured: one mesh of 36 indices, POSITION bounds +-0.5 (from its accessors) */
    facts box = {12, {-0.5f, -0.5f, -0.5f}, {0.5f, 0.5f, 0.5f}};
    check_file("glTF2/BoxTextured-glTF-Binary/BoxTextured.glb", box, true);
    check_file("glTF2/BoxTextured-glTF/BoxTextured.gltf", box, true);
    check_file("glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf", box, true);
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_load(MODELS "/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb", &s, &err)) fail_msg("%s", err.msg);
    assert_true(s.num_objects > 50 && tyn_scene_triangle_count(&s) > 50000);
    assert_true(s.num_materials >= 8); /* materials mapped: the file has 8 in use */
    tyn_scene_release(&s);
}

static void khr_lights_punctual_become_lights(void **state)
{
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_load(SRC "/tests/scenes/data/light.gltf", &s, &err)) fail_msg("%s", err.msg);
    assert_int_equal(s.num_lights, 1);
    assert_string_equal(s.lights[0].name, "bulb");
    assert_true(s.lights[0].type == TYN_LIGHT_POINT);
    assert_true(fabsf(s.lights[0].position[1] - 2.0f) < 1e-6f && fabsf(s.lights[0].position[2] + 0.5f) < 1e-6f);
    assert_true(fabsf(s.lights[0].intensity[0] - 8.0f) < 1e-5f && fabsf(s.lights[0].intensity[2] - 2.0f) < 1e-5f);
    assert_int_equal(tyn_scene_triangle_count(&s), 2);
    tyn_scene_release(&s);
}

/* a KHR spot light (node rotated to point down, cone half-angles in radians) is the
 * light its JSON equivalent gives, field for field */
static void a_gltf_spot_light_is_its_json_equivalent(void **state)
{
    tyn_scene g, j;
    tyn_error err;
    if (!tyn_scene_load(SRC "/tests/scenes/data/spot.gltf", &g, &err)) fail_msg("%s", err.msg);
    if (!tyn_scene_load(SRC "/tests/scenes/spot-gltf-equivalent.json", &j, &err)) fail_msg("%s", err.msg);
    const tyn_light *a = NULL, *b = &j.lights[0];
    for (int i = 0; i < g.num_lights; i++)
        if (g.lights[i].type == TYN_LIGHT_SPOT) a = &g.lights[i];
    assert_non_null(a);
    assert_string_equal(a->name, b->name);
    for (int c = 0; c < 3; c++) {
        assert_true(fabsf(a->position[c] - b->position[c]) < 1e-5f);
        assert_true(fabsf(a->direction[c] - b->direction[c]) < 1e-5f);
        assert_true(fabsf(a->intensity[c] - b->intensity[c]) < 1e-4f);
    }
    assert_true(fabsf(a->inner_cone_deg - b->inner_cone_deg) < 1e-3f);
    assert_true(fabsf(a->outer_cone_deg - b->outer_cone_deg) < 1e-3f);
    assert_int_equal(tyn_scene_triangle_count(&g), tyn_scene_triangle_count(&j));
    tyn_scene_release(&g);
    tyn_scene_release(&j);
}

/* a KHR_lights_punctual directional light on a rotated node: the light its JSON
 * equivalent gives, and the fog the import adds ends at the scene's bounds (sunlight in
 * an unbounded medium never arrives) */
static void a_gltf_directional_light_is_its_json_equivalent(void **state)
{
    tyn_scene g, j;
    tyn_error err;
    if (!tyn_scene_load(SRC "/tests/scenes/data/sun.gltf", &g, &err)) fail_msg("%s", err.msg);
    if (!tyn_scene_load(SRC "/tests/scenes/sun-gltf-equivalent.json", &j, &err)) fail_msg("%s", err.msg);
    const tyn_light *a = NULL, *b = &j.lights[0];
    for (int i = 0; i < g.num_lights; i++)
        if (g.lights[i].type == TYN_LIGHT_DIRECTIONAL) a = &g.lights[i];
    assert_non_null(a);
    assert_string_equal(a->name, b->name);
    for (int c = 0; c < 3; c++) {
        assert_true(fabsf(a->direction[c] - b->direction[c]) < 1e-5f);
        assert_true(fabsf(a->intensity[c] - b->intensity[c]) < 1e-4f);
    }
    assert_true(g.has_medium && g.medium.bounded);
    float lo[3], hi[3];
    tyn_scene_bounds(&g, lo, hi);
    for (int c = 0; c < 3; c++) assert_true(g.medium.bounds_min[c] < lo[c] && g.medium.bounds_max[c] > hi[c]);
    assert_int_equal(tyn_scene_triangle_count(&g), tyn_scene_triangle_count(&j));
    tyn_scene_release(&g);
    tyn_scene_release(&j);
}

static void malformed_model_files_are_refused_cleanly(void **state)
{
    static const char *bad[] = {"invalid/OutOfMemory.off", "invalid/empty.3ds", "invalid/empty.obj", "invalid/empty.ply",
                                "invalid/malformed.obj", "invalid/readme.txt", "invalid/emptyIrrMesh.xml",
                                "glTF2/IndexOutOfRange/AllIndicesOutOfRange.gltf", "glTF2/MissingBin/BoxTextured.gltf",
                                "glTF2/SchemaFailures/sceneWrongType.gltf", "glTF2/wrongTypes/badArray.gltf",
                                "glTF2/TestNoRootNode/NoScene.gltf", "glTF2/TestNoRootNode/SceneWithoutNodes.gltf",
                                "glTF2/RecursiveNodes/RecursiveNodes.gltf",
                                "glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", "OBJ/point_cloud.obj",
                                "OBJ/testline.obj", "OBJ/testpoints.obj"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char path[1024];
        snprintf(path, sizeof path, MODELS "/%s", bad[i]);
        tyn_scene s;
        tyn_error err = {{0}};
        if (tyn_scene_load(path, &s, &err)) {
            tyn_scene_release(&s);
            fail_msg("%s: accepted", bad[i]);
        }
        if (strncmp(err.msg, path, strlen(path)) != 0) fail_msg("%s: message does not name the file: %s", bad[i], err.msg);
        print_message("refused: %s\n", err.msg);
    }
}

#if defined(__SANITIZE_ADDRESS__)
#define TYN_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define TYN_TEST_ASAN 1
#endif
#endif

int main(void)
{
    /* invalid/OutOfMemory.off makes assimp ask for about 15 GiB, which it touches before
     * giving up: with 2 cores' worth of other tests beside it, the kernel's OOM killer
     * took this test once. An 8 GiB address space makes that allocation fail at once
     * (refused like any other bad file). Not under ASan, which reserves terabytes. */
#ifndef TYN_TEST_ASAN
    struct rlimit as = {8ull << 30, 8ull << 30};
    if (setrlimit(RLIMIT_AS, &as) != 0) perror("test_import: setrlimit");
#endif
    FILE *probe = fopen(MODELS "/OBJ/box.obj", "r");
    if (!probe) {
        fprintf(stderr, "test_import: %s is missing: install Debian's assimp-testmodels (make deps)\n", MODELS);
        return 1;
    }
    fclose(probe);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(obj_and_ply_models_load_with_their_counts_and_bounds),
        cmocka_unit_test(gltf_models_load_as_scenes),
        cmocka_unit_test(a_gltf_spot_light_is_its_json_equivalent),
        cmocka_unit_test(a_gltf_directional_light_is_its_json_equivalent),
        cmocka_unit_test(khr_lights_punctual_become_lights),
        cmocka_unit_test(malformed_model_files_are_refused_cleanly),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
