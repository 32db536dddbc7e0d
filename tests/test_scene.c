/* Scenes: the format's fields land where the manual says, built-in scenes match the
 * paper's Table I, animation interpolates, and every malformed scene of the corpus is
 * refused with its exact message (file, JSON path, what was expected). */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tyndall/scene.h"

#define SRC TYN_TEST_SOURCE_DIR

static void every_malformed_scene_gives_its_exact_message(void **state)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/tests/scenes-bad/expected.txt", SRC);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char line[2048];
    int n = 0, fails = 0;
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '#' || line[0] == '\n') continue;
        line[strcspn(line, "\n")] = '\0';
        char *tab = strchr(line, '\t');
        assert_non_null(tab);
        *tab = '\0';
        char dir[1024], file[3200], want[8192], got_path[3300];
        snprintf(dir, sizeof dir, "%s/tests/scenes-bad", SRC);
        snprintf(file, sizeof file, "%.1023s/%.2000s.json", dir, line);
        /* expand {dir} */
        char *w = want;
        w += snprintf(w, sizeof want, "%s: ", file);
        for (const char *p = tab + 1; *p && w < want + sizeof want - 2100;) {
            if (!strncmp(p, "{dir}", 5)) { w += snprintf(w, 2000, "%s", dir); p += 5; }
            else *w++ = *p++;
        }
        *w = '\0';
        tyn_scene s;
        tyn_error err = {{0}};
        snprintf(got_path, sizeof got_path, "%.3200s", file);
        if (tyn_scene_load(got_path, &s, &err)) {
            print_message("FAIL %s: accepted\n", line);
            tyn_scene_release(&s);
            fails++;
        } else if (strcmp(err.msg, want) != 0) {
            print_message("FAIL %s:\n  got  '%s'\n  want '%s'\n", line, err.msg, want);
            fails++;
        }
        n++;
    }
    fclose(f);
    print_message("%d malformed scenes checked\n", n);
    assert_true(n >= 40);
    assert_int_equal(fails, 0);
}

static void fields_land_where_the_manual_says(void **state)
{
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_load(SRC "/tests/scenes/all-features.json", &s, &err)) fail_msg("%s", err.msg);
    assert_string_equal(s.name, "every field once");
    assert_int_equal(s.width, 320);
    assert_true(s.camera.fov_y == 40.0f && s.camera.near_plane == 0.1f && s.camera.far_plane == 50.0f);
    assert_true(s.has_medium);
    assert_true(s.medium.extinction[2] == (double)0.3f && s.medium.albedo[1] == (double)0.8f);
    assert_true(s.medium.bounded && s.medium.bounds_min[1] == -1.0 && s.medium.bounds_max[0] == 20.0);
    assert_int_equal(s.phase.type, TYN_PHASE_LOBES);
    assert_true(fabs(s.phase.lobes[0].weight - 0.75) < 1e-12); /* weights normalised */
    assert_int_equal(s.num_lights, 3);
    assert_int_equal(s.lights[1].type, TYN_LIGHT_SPOT);
    assert_true(s.lights[1].direction[1] == -1.0f); /* normalised */
    assert_int_equal(s.lights[2].type, TYN_LIGHT_DIRECTIONAL);
    assert_int_equal(s.num_objects, 8);
    assert_string_equal(s.materials[s.objects[1].material].name, "red");
    assert_string_equal(s.materials[s.objects[0].material].name, "default");
    assert_false(s.objects[1].casts_shadows);
    assert_int_equal(s.objects[0].mesh.num_triangles, 8);
    assert_int_equal(s.objects[2].mesh.num_triangles, 320);
    assert_int_equal(s.objects[3].mesh.num_triangles, 24);   /* no caps */
    assert_int_equal(s.objects[4].mesh.num_triangles, 20);
    assert_int_equal(s.objects[5].mesh.num_triangles, 144);
    assert_int_equal(s.objects[6].mesh.num_triangles, 4);
    assert_true(s.objects[6].mesh.bounds_max[1] == 0.0f && s.objects[6].mesh.bounds_min[1] == -1.0f);
    assert_int_equal(s.objects[7].mesh.num_triangles, 4);     /* the relative path resolved */
    assert_true(tyn_mesh_is_closed(&s.objects[7].mesh));
    assert_true(s.objects[7].transform.translate[2] == 3.0f);
    assert_true(s.objects[5].transform.scale[1] == 2.0f && s.objects[5].transform.rotate_deg[0] == 90.0f);
    assert_true(s.duration == 4.0f);
    tyn_scene_release(&s);
}

static void animation_interpolates_linearly_and_holds_at_the_ends(void **state)
{
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_load(SRC "/tests/scenes/all-features.json", &s, &err)) fail_msg("%s", err.msg);
    tyn_light L[3];
    tyn_medium m;
    tyn_transform T[8];
    tyn_scene_at_time(&s, 1.0f, L, &m, T);
    assert_true(fabsf(L[0].position[0] - 0.0f) < 1e-6f);       /* halfway from -2 to 2 */
    assert_true(L[0].intensity[0] == 5.0f);                    /* a single key holds */
    assert_true(fabs(m.extinction[1] - 0.2) < 1e-6);            /* 0.1 .. 0.5 over 4 s */
    assert_true(fabsf(T[2].translate[1] - 3.0f) < 1e-6f);
    assert_true(T[2].scale[0] == 2.0f);
    tyn_scene_at_time(&s, 10.0f, L, &m, T);
    assert_true(L[0].position[0] == 2.0f && T[2].translate[1] == 4.5f && fabs(m.extinction[0] - 0.5) < 1e-6);
    tyn_scene_at_time(&s, -1.0f, L, &m, T);
    assert_true(L[0].position[0] == -2.0f);
    /* unanimated things keep their values */
    assert_true(L[1].position[1] == 5.0f && T[0].scale[0] == 1.0f);
    tyn_scene_release(&s);
}

static void transform_matrix_scales_then_rotates_then_translates(void **state)
{
    tyn_transform t = {{1, 2, 3}, {0, 90, 0}, {2, 2, 2}};
    float m[16];
    tyn_transform_matrix(&t, m);
    /* (1, 0, 0) -> scaled (2, 0, 0) -> rotated 90 deg about y: (0, 0, -2) -> + (1, 2, 3) */
    float x = m[0] + m[12], y = m[1] + m[13], z = m[2] + m[14];
    assert_true(fabsf(x - 1.0f) < 1e-6f && fabsf(y - 2.0f) < 1e-6f && fabsf(z - 1.0f) < 1e-6f);
}

static long count_of(const char *name)
{
    tyn_scene s;
    tyn_error err;
    if (!tyn_scene_builtin(name, &s, &err)) fail_msg("%s: %s", name, err.msg);
    long n = tyn_scene_triangle_count(&s);
    tyn_scene_release(&s);
    return n;
}

static void paper_scenes_match_table_one_within_two_percent(void **state)
{
    const char *names[3] = {"paper-1", "paper-2", "paper-3"};
    const long want[3] = {14785, 110014, 136266};
    for (int i = 0; i < 3; i++) {
        long n = count_of(names[i]);
        print_message("%s: %ld triangles (Table I: %ld, %+.2f%%)\n", names[i], n, want[i], 100.0 * (n - want[i]) / want[i]);
        assert_true(labs(n - want[i]) <= want[i] / 50);
    }
}

/* is the point inside the camera's view frustum? */
static bool in_view(const tyn_scene *s, const float p[3])
{
    const tyn_camera *c = &s->camera;
    float f[3], r[3], u[3], d[3];
    for (int i = 0; i < 3; i++) { f[i] = c->target[i] - c->position[i]; d[i] = p[i] - c->position[i]; }
    float fl = sqrtf(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    for (int i = 0; i < 3; i++) f[i] /= fl;
    r[0] = f[1] * c->up[2] - f[2] * c->up[1]; r[1] = f[2] * c->up[0] - f[0] * c->up[2]; r[2] = f[0] * c->up[1] - f[1] * c->up[0];
    float rl = sqrtf(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    for (int i = 0; i < 3; i++) r[i] /= rl;
    u[0] = r[1] * f[2] - r[2] * f[1]; u[1] = r[2] * f[0] - r[0] * f[2]; u[2] = r[0] * f[1] - r[1] * f[0];
    float z = d[0] * f[0] + d[1] * f[1] + d[2] * f[2];
    if (z <= c->near_plane) return false;
    float th = tanf(0.5f * c->fov_y * 3.14159265f / 180.0f), aspect = (float)s->width / s->height;
    float x = (d[0] * r[0] + d[1] * r[1] + d[2] * r[2]) / z, y = (d[0] * u[0] + d[1] * u[1] + d[2] * u[2]) / z;
    return fabsf(y) < th && fabsf(x) < th * aspect;
}

static void builtin_scenes_have_lights_in_view_and_shadow_casters(void **state)
{
    for (const char *const *b = tyn_scene_builtin_names(); *b; b++) {
        tyn_scene s;
        tyn_error err;
        if (!tyn_scene_builtin(*b, &s, &err)) fail_msg("%s: %s", *b, err.msg);
        int visible = 0, casters = 0;
        for (int i = 0; i < s.num_lights; i++) visible += in_view(&s, s.lights[i].position);
        for (int i = 0; i < s.num_objects; i++) casters += s.objects[i].casts_shadows && tyn_mesh_is_closed(&s.objects[i].mesh);
        if (visible < 1 || s.num_lights < 2 || casters < 3 || !s.has_medium)
            fail_msg("%s: %d lights, %d in view, %d closed shadow casters", *b, s.num_lights, visible, casters);
        tyn_scene_release(&s);
    }
}

static void builtin_scenes_are_deterministic(void **state)
{
    tyn_scene a, b;
    assert_true(tyn_scene_builtin("paper-2", &a, NULL));
    assert_true(tyn_scene_builtin("paper-2", &b, NULL));
    assert_int_equal(a.num_objects, b.num_objects);
    for (int i = 0; i < a.num_objects; i++) {
        assert_int_equal(a.objects[i].mesh.num_vertices, b.objects[i].mesh.num_vertices);
        assert_memory_equal(a.objects[i].mesh.positions, b.objects[i].mesh.positions,
                            sizeof(float) * 3 * (size_t)a.objects[i].mesh.num_vertices);
    }
    tyn_scene_release(&a);
    tyn_scene_release(&b);
}

static void builtin_scene_files_are_the_embedded_ones(void **state)
{
    for (const char *const *b = tyn_scene_builtin_names(); *b; b++) {
        char path[1024];
        snprintf(path, sizeof path, "%s/scenes/%s.json", SRC, *b);
        tyn_scene f, e;
        tyn_error err;
        if (!tyn_scene_load(path, &f, &err)) fail_msg("%s", err.msg);
        assert_true(tyn_scene_builtin(*b, &e, NULL));
        assert_int_equal(tyn_scene_triangle_count(&f), tyn_scene_triangle_count(&e));
        tyn_scene_release(&f);
        tyn_scene_release(&e);
    }
    tyn_scene s;
    tyn_error err;
    assert_false(tyn_scene_open("no-such-scene", &s, &err));
}

/* every light type's name parses back to it (the scene format's, info's, the viewer's) */
static void light_type_names_parse_back(void **state)
{
    (void)state;
    for (int t = TYN_LIGHT_POINT; t <= TYN_LIGHT_DIRECTIONAL; t++) {
        tyn_light_type back = (tyn_light_type)-1;
        assert_non_null(tyn_light_type_name((tyn_light_type)t));
        assert_true(tyn_light_type_parse(tyn_light_type_name((tyn_light_type)t), &back));
        assert_int_equal(back, t);
    }
    assert_string_equal(tyn_light_type_name(TYN_LIGHT_DIRECTIONAL), "directional");
    assert_null(tyn_light_type_name((tyn_light_type)3));
    tyn_light_type keep = TYN_LIGHT_SPOT;
    assert_false(tyn_light_type_parse("sun", &keep));
    assert_false(tyn_light_type_parse(NULL, &keep));
    assert_int_equal(keep, TYN_LIGHT_SPOT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(light_type_names_parse_back),
        cmocka_unit_test(every_malformed_scene_gives_its_exact_message),
        cmocka_unit_test(fields_land_where_the_manual_says),
        cmocka_unit_test(animation_interpolates_linearly_and_holds_at_the_ends),
        cmocka_unit_test(transform_matrix_scales_then_rotates_then_translates),
        cmocka_unit_test(paper_scenes_match_table_one_within_two_percent),
        cmocka_unit_test(builtin_scenes_have_lights_in_view_and_shadow_casters),
        cmocka_unit_test(builtin_scenes_are_deterministic),
        cmocka_unit_test(builtin_scene_files_are_the_embedded_ones),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
