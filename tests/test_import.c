/* Real files no one here wrote: the models of Debian's assimp-testmodels load with the
 * triangle counts and bounds that an independent reading of the files gives, KHR lights
 * come in as lights, and the malformed files among them are refused cleanly. glTF files
 * written here with values no renderer should trust (an intensity or a translation of
 * 1e39, a camera node of scale 0, an OBJ vertex at 3e38, node chains deeper than
 * TYN_SCENE_MAX_NODE_DEPTH) are refused naming the file; a chain at the limit loads, even
 * from a thread with a 256 KiB stack. */
#include "testutil.h"

#include <math.h>
#include <pthread.h>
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
    /* 8 cd (and 2 in blue) of the file in W/sr at 683 lm/W */
    assert_float_equal(s.lights[0].intensity[0], 8.0f / 683.0f, 1e-8f);
    assert_float_equal(s.lights[0].intensity[2], 2.0f / 683.0f, 1e-8f);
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
        assert_float_equal(a->intensity[c], b->intensity[c], 1e-7f);
    }
    assert_true(fabsf(a->inner_cone_deg - b->inner_cone_deg) < 1e-3f);
    assert_true(fabsf(a->outer_cone_deg - b->outer_cone_deg) < 1e-3f);
    assert_int_equal(tyn_scene_triangle_count(&g), tyn_scene_triangle_count(&j));
    tyn_scene_release(&g);
    tyn_scene_release(&j);
}

/* a KHR_lights_punctual directional light on a rotated node: the light its JSON
 * equivalent gives, and the fog that the import adds ends (sunlight in an unbounded
 * medium never arrives) in a layer over the ground that the sun reaches through */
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
        assert_float_equal(a->intensity[c], b->intensity[c], 1e-7f);
    }
    /* the file's sun is its only light: no default point light beside it */
    assert_int_equal(g.num_lights, 1);
    /* the fog: a haze layer over the ground the model stands on, holding the model and
     * the camera, far wider than the model, and thin enough along the sunlight for the
     * sun to light the model (optical depth at most 1 from the layer's face to its centre) */
    assert_true(g.has_medium && g.medium.bounded);
    float lo[3], hi[3], size = 0;
    tyn_scene_bounds(&g, lo, hi);
    for (int c = 0; c < 3; c++) size = fmaxf(size, hi[c] - lo[c]);
    for (int c = 0; c < 3; c++) {
        assert_true(g.medium.bounds_min[c] <= lo[c] && g.medium.bounds_max[c] > hi[c]);
        assert_true(g.medium.bounds_min[c] < g.camera.position[c] && g.medium.bounds_max[c] > g.camera.position[c]);
    }
    assert_float_equal(g.medium.bounds_min[1], lo[1], 1e-6f);
    assert_true(g.medium.bounds_max[0] - g.medium.bounds_min[0] >= 50 * size);
    assert_true(g.medium.bounds_max[2] - g.medium.bounds_min[2] >= 50 * size);
    float path = INFINITY;
    for (int c = 0; c < 3; c++)
        if (a->direction[c] != 0) {
            float mid = 0.5f * (lo[c] + hi[c]), face = a->direction[c] < 0 ? g.medium.bounds_max[c] : g.medium.bounds_min[c];
            path = fminf(path, (face - mid) / -a->direction[c]);
        }
    assert_true(g.medium.extinction[1] * path <= 1.0f + 1e-5f);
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

/* A one-triangle glTF with a KHR point light ("bulb"): the light's intensity and the
 * bulb node's translation as given; a camera (yfov 0.7 rad, aspect 1.5) at (0, 1, 5) on a
 * node of the given scale if camera_scale is not NULL (raw JSON after "scale": it may add
 * more of the node's fields); the mesh at the end of a chain of `depth` nodes (1: the mesh node alone).
 * binary: a .glb holding the same JSON. */
static void write_gltf(const char *path, const char *intensity, const char *translation, const char *camera_scale,
                       int depth, bool binary)
{
    size_t cap = 4096 + 32 * (size_t)depth, n = 0;
    char *j = malloc(cap);
    assert_non_null(j);
#define PUT(...) (n += (size_t)snprintf(j + n, cap - n, __VA_ARGS__), assert_true(n < cap))
    PUT("{\"asset\":{\"version\":\"2.0\"},\"extensionsUsed\":[\"KHR_lights_punctual\"],"
        "\"extensions\":{\"KHR_lights_punctual\":{\"lights\":[{\"type\":\"point\",\"color\":[1,1,1],"
        "\"intensity\":%s,\"name\":\"bulb\"}]}},", intensity);
    if (camera_scale)
        PUT("\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.7,\"znear\":0.1,\"zfar\":100,"
            "\"aspectRatio\":1.5}}],");
    PUT("\"scene\":0,\"scenes\":[{\"nodes\":[0,1%s]}],\"nodes\":[", camera_scale ? ",2" : "");
    PUT("{\"name\":\"bulb\",\"translation\":%s,\"extensions\":{\"KHR_lights_punctual\":{\"light\":0}}},",
        translation);
    PUT("{\"children\":[%d]}", camera_scale ? 3 : 2); /* node 1: the chain's top */
    if (camera_scale) PUT(",{\"name\":\"cam\",\"camera\":0,\"translation\":[0,1,5],\"scale\":%s}", camera_scale);
    int top = camera_scale ? 3 : 2;
    for (int i = 0; i < depth - 2; i++) PUT(",{\"children\":[%d]}", top + i + 1);
    PUT(",{\"mesh\":0}],");
    PUT("\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0}}]}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\","
        "\"min\":[0,0,-1],\"max\":[1,0,0]}],\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":36}],"
        "\"buffers\":[{\"byteLength\":36,\"uri\":\"data:application/octet-stream;base64,"
        "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAAAAAAIC/\"}]}");
#undef PUT
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    if (binary) {
        while (n % 4) j[n++] = ' ';
        uint32_t h[5] = {0x46546C67u, 2, (uint32_t)(20 + n), (uint32_t)n, 0x4E4F534Au}; /* "glTF", "JSON", little-endian */
        assert_int_equal(fwrite(h, sizeof h, 1, f), 1);
    }
    assert_int_equal(fwrite(j, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
    free(j);
}

static void expect_refused(const char *path, const char *text)
{
    tyn_scene s;
    tyn_error err = {{0}};
    if (tyn_scene_load(path, &s, &err)) {
        tyn_scene_release(&s);
        fail_msg("%s: accepted", path);
    }
    print_message("refused: %s\n", err.msg);
    if (strncmp(err.msg, path, strlen(path)) != 0) fail_msg("the message does not name the file: %s", err.msg);
    if (!strstr(err.msg, text)) fail_msg("the message does not say '%s': %s", text, err.msg);
}

static const char *out_dir(void)
{
    const char *d = getenv("TYN_TEST_OUT");
    return d && d[0] ? d : "/tmp";
}

typedef struct load_job { const char *path; bool ok; tyn_error err; int lights; } load_job;

static void *load_thread(void *p)
{
    load_job *j = p;
    tyn_scene s;
    j->ok = tyn_scene_load(j->path, &s, &j->err);
    if (j->ok) {
        j->lights = s.num_lights;
        tyn_scene_release(&s);
    }
    return NULL;
}

static void values_no_renderer_should_trust_are_refused(void **state)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/import-intensity-1e39.gltf", out_dir());
    write_gltf(path, "1e39", "[0,2,0]", NULL, 1, false);
    expect_refused(path, "lights[0].intensity[0]: expected a number in [0, 1e+20]");
    snprintf(path, sizeof path, "%s/import-translation-1e39.gltf", out_dir());
    write_gltf(path, "8", "[1e39,2,0]", NULL, 1, false);
    expect_refused(path, "lights[0].position[0]: expected a finite coordinate within +-1e+15 m");
    snprintf(path, sizeof path, "%s/import-camera-scale-0.gltf", out_dir());
    write_gltf(path, "8", "[0,2,0]", "[0,0,0]", 1, false);
    expect_refused(path, "camera 'cam': expected a node transform that keeps its view and up directions");
    expect_refused(SRC "/tests/scenes-bad/data/vertex-3e38.obj", "vertex 2: expected coordinates within +-1e+15 m");
    /* the same file with sane values loads: the refusals are the values' */
    snprintf(path, sizeof path, "%s/import-sane.gltf", out_dir());
    write_gltf(path, "8", "[0,2,0]", "[1,1,1]", 1, false);
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_load(path, &s, &err)) fail_msg("%s", err.msg);
    tyn_scene_release(&s);
}

/* The Duck's camera: under a scale of 0.01, turned. Its vertical field of view is the
 * file's yfov (assimp 5.2 hands over yfov x aspect), its aspect the image's, its view
 * direction the node's -Z, and its target lies in the scene's depth (not 1 cm ahead). */
static void gltf_cameras_keep_their_field_of_view_and_look_into_the_scene(void **state)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/import-camera.gltf", out_dir());
    /* a turn of 30 degrees about y (left), then 10 down about the turned x */
    double yaw = 30 * M_PI / 180, pitch = -10 * M_PI / 180;
    double qy[4] = {0, sin(yaw / 2), 0, cos(yaw / 2)}, qx[4] = {sin(pitch / 2), 0, 0, cos(pitch / 2)}, q[4];
    q[0] = qy[3] * qx[0] + qy[0] * qx[3] + qy[1] * qx[2] - qy[2] * qx[1];
    q[1] = qy[3] * qx[1] - qy[0] * qx[2] + qy[1] * qx[3] + qy[2] * qx[0];
    q[2] = qy[3] * qx[2] + qy[0] * qx[1] - qy[1] * qx[0] + qy[2] * qx[3];
    q[3] = qy[3] * qx[3] - qy[0] * qx[0] - qy[1] * qx[1] - qy[2] * qx[2];
    char scale[256];
    snprintf(scale, sizeof scale, "[0.01,0.01,0.01],\"rotation\":[%.9f,%.9f,%.9f,%.9f]", q[0], q[1], q[2], q[3]);
    write_gltf(path, "8", "[0,2,0]", scale, 1, false);
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_load(path, &s, &err)) fail_msg("%s", err.msg);
    print_message("camera: position (%g, %g, %g) target (%g, %g, %g) fov_y %g, image %dx%d\n", s.camera.position[0],
                  s.camera.position[1], s.camera.position[2], s.camera.target[0], s.camera.target[1], s.camera.target[2],
                  s.camera.fov_y, s.width, s.height);
    assert_float_equal(s.camera.fov_y, 0.7 * 180 / M_PI, 0.1);
    /* at its node's translation, once (assimp 5.2 also puts it in mPosition) */
    assert_float_equal(s.camera.position[0], 0, 1e-5);
    assert_float_equal(s.camera.position[1], 1, 1e-5);
    assert_float_equal(s.camera.position[2], 5, 1e-5);
    assert_int_equal(s.height, 427); /* 640 / 1.5 */
    double want[3] = {-sin(yaw) * cos(pitch), sin(pitch), -cos(yaw) * cos(pitch)}, got[3], len = 0, dot = 0;
    for (int c = 0; c < 3; c++) {
        got[c] = s.camera.target[c] - s.camera.position[c];
        len += got[c] * got[c];
    }
    len = sqrt(len);
    for (int c = 0; c < 3; c++) dot += got[c] / len * want[c];
    double angle = acos(fmin(1.0, dot)) * 180 / M_PI;
    print_message("view direction %.4f degrees from the node's -Z; target %.3f m ahead\n", angle, len);
    assert_true(angle < 0.1);
    /* the target as far as the scene's bounds lie: between their nearest and farthest corner */
    float lo[3], hi[3];
    tyn_scene_bounds(&s, lo, hi);
    double dmin = INFINITY, dmax = 0;
    for (int k = 0; k < 8; k++) {
        double d2 = 0;
        for (int c = 0; c < 3; c++) {
            double v = (k >> c & 1 ? hi[c] : lo[c]) - s.camera.position[c];
            d2 += v * v;
        }
        dmin = fmin(dmin, sqrt(d2));
        dmax = fmax(dmax, sqrt(d2));
    }
    assert_true(len >= 0.5 * dmin && len <= dmax);
    tyn_scene_release(&s);
}

static void node_chains_deeper_than_the_limit_are_refused(void **state)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/import-depth-over.gltf", out_dir());
    write_gltf(path, "8", "[0,2,0]", NULL, TYN_SCENE_MAX_NODE_DEPTH + 1, false);
    expect_refused(path, "nodes: expected a node hierarchy at most 10000 levels deep, got 10001");
    snprintf(path, sizeof path, "%s/import-depth-over.glb", out_dir());
    write_gltf(path, "8", "[0,2,0]", NULL, 2 * TYN_SCENE_MAX_NODE_DEPTH, true);
    expect_refused(path, "got 20000");
    /* at the limit it loads, from a thread whose stack would not hold assimp's recursion */
    snprintf(path, sizeof path, "%s/import-depth-limit.gltf", out_dir());
    write_gltf(path, "8", "[0,2,0]", NULL, TYN_SCENE_MAX_NODE_DEPTH, false);
    load_job job = {.path = path};
    pthread_attr_t attr;
    pthread_t t;
    assert_int_equal(pthread_attr_init(&attr), 0);
    assert_int_equal(pthread_attr_setstacksize(&attr, 256 << 10), 0);
    assert_int_equal(pthread_create(&t, &attr, load_thread, &job), 0);
    pthread_attr_destroy(&attr);
    assert_int_equal(pthread_join(t, NULL), 0);
    if (!job.ok) fail_msg("%s", job.err.msg);
    assert_int_equal(job.lights, 1);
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
        cmocka_unit_test(values_no_renderer_should_trust_are_refused),
        cmocka_unit_test(node_chains_deeper_than_the_limit_are_refused),
        cmocka_unit_test(gltf_cameras_keep_their_field_of_view_and_look_into_the_scene),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
