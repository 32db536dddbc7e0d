/* Meshes: welding, adjacency, open / non-manifold / degenerate geometry flagged (never
 * rejected), and the procedural shapes closed and facing outwards. */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "scene/internal.h"
#include "tyndall/geom.h"

static double signed_volume(const tyn_mesh *m)
{
    double v = 0;
    for (int t = 0; t < m->num_triangles; t++) {
        const float *a = m->positions + 3 * m->indices[3 * t], *b = m->positions + 3 * m->indices[3 * t + 1],
                    *c = m->positions + 3 * m->indices[3 * t + 2];
        v += (a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) - a[1] * ((double)b[0] * c[2] - (double)b[2] * c[0]) +
              a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0])) / 6.0;
    }
    return v;
}

static void coincident_vertices_are_welded_and_linked(void **state)
{
    /* two triangles of a quad given as a soup: 6 vertices, 2 of them repeated */
    float p[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 0, 0, 1, 0};
    tyn_mesh m;
    tyn_error err;
    assert_true(tyn_mesh_build(&(tyn_mesh_desc){.positions = p, .num_vertices = 6, .num_triangles = 2}, &m, &err));
    assert_int_equal(m.num_vertices, 4);
    assert_int_equal(m.num_welded, 2);
    assert_int_equal(m.num_open_edges, 4);
    assert_false(tyn_mesh_is_closed(&m));
    int linked = 0;
    for (int i = 0; i < 6; i++) linked += m.neighbors[i] >= 0;
    assert_int_equal(linked, 2); /* the diagonal, seen from both sides */
    assert_true(m.normals[2] > 0.99f); /* flat normal +z from the counter-clockwise winding */
    tyn_mesh_release(&m);
}

static void near_coincident_vertices_weld_within_epsilon(void **state)
{
    float p[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1e-8f, 0, 0, 0, -1, 0, 1, 0, 0};
    tyn_mesh m;
    assert_true(tyn_mesh_build(&(tyn_mesh_desc){.positions = p, .num_vertices = 6, .num_triangles = 2}, &m, NULL));
    assert_int_equal(m.num_vertices, 4);
    tyn_mesh_release(&m);
}

static void nonmanifold_and_degenerate_geometry_is_flagged_not_rejected(void **state)
{
    /* three triangles sharing the edge (0,1), plus a zero-area sliver and a collapsed one */
    float p[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 2, 0, 0};
    uint32_t idx[] = {0, 1, 2, 1, 0, 3, 0, 1, 4, 0, 1, 5, 2, 2, 3};
    tyn_mesh m;
    tyn_error err;
    assert_true(tyn_mesh_build(&(tyn_mesh_desc){.positions = p, .num_vertices = 6, .indices = idx, .num_triangles = 5}, &m, &err));
    assert_int_equal(m.num_triangles, 4); /* the collapsed one is dropped */
    assert_int_equal(m.num_collapsed, 1);
    assert_int_equal(m.num_degenerate, 1); /* (0, 1, 5) is colinear */
    assert_true(m.num_nonmanifold_edges >= 1);
    int flagged = 0;
    for (int i = 0; i < 3 * m.num_triangles; i++) flagged += m.neighbors[i] == TYN_EDGE_NONMANIFOLD;
    assert_int_equal(flagged, 4);
    for (int i = 0; i < 9 * m.num_triangles; i++) assert_true(isfinite(m.normals[i]));
    tyn_mesh_release(&m);
}

static void bad_meshes_are_refused_with_a_reason(void **state)
{
    float p[] = {0, 0, 0, 1, 0, 0, 0, 1, 0}, bad[] = {0, 0, 0, NAN, 0, 0, 0, 1, 0};
    uint32_t idx[] = {0, 1, 7};
    tyn_mesh m;
    tyn_error err;
    assert_false(tyn_mesh_build(&(tyn_mesh_desc){.positions = p, .num_vertices = 3, .indices = idx, .num_triangles = 1, .name = "m"}, &m, &err));
    assert_string_equal(err.msg, "m: triangle 0 uses vertex 7, but there are only 3 vertices");
    assert_false(tyn_mesh_build(&(tyn_mesh_desc){.positions = bad, .num_vertices = 3, .num_triangles = 1, .name = "m"}, &m, &err));
    assert_string_equal(err.msg, "m: vertex 1 has a non-finite coordinate");
    float same[] = {1, 1, 1, 1, 1, 1, 1, 1, 1};
    assert_false(tyn_mesh_build(&(tyn_mesh_desc){.positions = same, .num_vertices = 3, .num_triangles = 1, .name = "m"}, &m, &err));
    assert_string_equal(err.msg, "m: no triangles left after welding coincident vertices");
}

static void check_closed_outward(const char *name, tyn__soup *s, double volume, double tol)
{
    tyn_mesh m;
    tyn_error err;
    assert_true(tyn__soup_to_mesh(s, name, &m, &err));
    if (!tyn_mesh_is_closed(&m) || m.num_flipped_edges)
        fail_msg("%s: %d open, %d non-manifold, %d flipped edges", name, m.num_open_edges, m.num_nonmanifold_edges,
                 m.num_flipped_edges);
    double v = signed_volume(&m);
    if (!(fabs(v - volume) <= tol * volume)) fail_msg("%s: signed volume %g, expected %g", name, v, volume);
    tyn_mesh_release(&m);
}

static void procedural_solids_are_closed_and_face_outwards(void **state)
{
    const float o[3] = {0.5f, -0.25f, 2.0f}, lo[3] = {-1, 0, 2}, hi[3] = {1, 3, 2.5f};
    tyn__soup s = {0};
    tyn__gen_box(&s, lo, hi);
    check_closed_outward("box", &s, 2.0 * 3.0 * 0.5, 1e-6);
    tyn__gen_sphere(&s, o, 1.5f, 4);
    check_closed_outward("sphere", &s, 4.0 / 3.0 * M_PI * 1.5 * 1.5 * 1.5, 0.01);
    tyn__gen_cylinder(&s, o, 0.5f, 2.0f, 64, true);
    check_closed_outward("cylinder", &s, M_PI * 0.25 * 2.0, 0.01);
    tyn__gen_cone(&s, o, 0.5f, 2.0f, 64, true);
    check_closed_outward("cone", &s, M_PI * 0.25 * 2.0 / 3.0, 0.01);
    tyn__gen_torus(&s, o, 2.0f, 0.5f, 96, 48);
    check_closed_outward("torus", &s, 2.0 * M_PI * M_PI * 2.0 * 0.25, 0.01);
}

static void procedural_surfaces_are_open_and_face_up(void **state)
{
    tyn__soup s = {0};
    const float c[3] = {0, 0, 0}, up[3] = {0, 1, 0}, size[2] = {4, 6};
    tyn__gen_plane(&s, c, up, 10.0f, 4);
    tyn_mesh m;
    assert_true(tyn__soup_to_mesh(&s, "plane", &m, NULL));
    assert_int_equal(m.num_triangles, 32);
    assert_int_equal(m.num_open_edges, 16);
    for (int t = 0; t < m.num_triangles; t++) assert_true(m.normals[9 * t + 1] > 0.99f);
    tyn_mesh_release(&m);
    tyn__gen_heightfield(&s, c, size, 5, 7, NULL, 1.0f, 3);
    assert_true(tyn__soup_to_mesh(&s, "heightfield", &m, NULL));
    assert_int_equal(m.num_triangles, 2 * 4 * 6);
    assert_int_equal(m.num_open_edges, 2 * (4 + 6));
    assert_int_equal(m.num_flipped_edges, 0);
    for (int t = 0; t < m.num_triangles; t++) assert_true(m.normals[9 * t + 1] > 0.0f);
    tyn_mesh_release(&m);
}

/* The count of volumes containing a point, from the near caps the segment light -> point
 * crosses, is what the volumes mean: 0 in front of a box, 1 behind it, 2 behind two
 * boxes in a row, 3 behind the open triangle below them too, 0 beside everything, 1
 * behind the first box only; on a diagonal edge of a box's top (a tie) it still counts
 * once */
/* two boxes one above the other and an open triangle below them, facing up */
static void three_casters(tyn_mesh *box1, tyn_mesh *box2, tyn_mesh *tri)
{
    tyn__soup s = {0};
    tyn_error err;
    tyn__gen_box(&s, (const float[]){-1, 3, -1}, (const float[]){1, 3.5f, 1});
    assert_true(tyn__soup_to_mesh(&s, "box1", box1, &err));
    tyn__gen_box(&s, (const float[]){-0.5f, 1.5f, -0.5f}, (const float[]){0.5f, 2, 0.5f});
    assert_true(tyn__soup_to_mesh(&s, "box2", box2, &err));
    float tp[9] = {-2, 0.5f, -2, 0, 0.5f, 3, 2, 0.5f, -2};
    assert_true(tyn_mesh_build(&(tyn_mesh_desc){.positions = tp, .num_vertices = 3, .num_triangles = 1}, tri, &err));
}

static void the_count_of_volumes_at_a_point_is_right_and_the_parts_make_the_volume(void **state)
{
    const float light[3] = {0, 5, 0}, id[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    tyn_mesh box1, box2, tri;
    three_casters(&box1, &box2, &tri);
    const tyn_mesh *meshes[3] = {&box1, &box2, &tri};
    size_t cap = 0;
    for (int i = 0; i < 3; i++) cap += tyn_shadow_volume_max_vertices(meshes[i]);
    float *vol = malloc(sizeof(float) * 4 * cap), world[3 * 64];
    bool facing[64];
    size_t nv = 0;
    for (int i = 0; i < 3; i++) nv += tyn_shadow_volume(meshes[i], id, light, vol + 4 * nv, facing, world);
    const struct { float p[3]; int want; } cases[] = {
        {{0, 4, 0}, 0},      /* between the light and the first box */
        {{0, 2.5f, 0}, 1},   /* behind the first box */
        {{0, 1, 0}, 2},      /* behind both boxes */
        {{0, -1, 0}, 3},     /* behind the triangle too */
        {{5, 1, 5}, 0},      /* off to the side */
        {{0.8f, 1, 0}, 1},   /* behind the first box only */
    };
    for (int k = 0; k < 6; k++) {
        int got = tyn_shadow_volume_count_at(vol, nv, light, cases[k].p);
        if (got != cases[k].want)
            fail_msg("point (%g, %g, %g): %d volumes, expected %d", cases[k].p[0], cases[k].p[1], cases[k].p[2], got,
                     cases[k].want);
    }
    /* the two parts: the closed volume less its far caps, in the same order, and the caps
     * alone count the same */
    float *sides = malloc(sizeof(float) * 4 * cap), *caps = malloc(sizeof(float) * 4 * cap);
    size_t ns = 0, nc = 0;
    for (int i = 0; i < 3; i++) {
        size_t c = 0;
        assert_true(tyn_shadow_volume_sides_max_vertices(meshes[i]) >= 18 * (size_t)meshes[i]->num_triangles);
        ns += tyn_shadow_volume_sides(meshes[i], id, light, sides + 4 * ns, caps + 4 * nc, &c, facing, world);
        nc += c;
    }
    assert_int_equal(nv, ns + 2 * nc);
    size_t is = 0, ic = 0;
    for (size_t t = 0; t < nv; t += 3) {
        const float *v = vol + 4 * t;
        int finite = (v[3] != 0) + (v[7] != 0) + (v[11] != 0);
        if (finite == 0) continue; /* a far cap */
        float *dst = finite == 3 ? caps + 4 * ic : sides + 4 * is;
        assert_true(finite == 3 ? ic + 3 <= nc : is + 3 <= ns);
        assert_memory_equal(v, dst, sizeof(float) * 12);
        *(finite == 3 ? &ic : &is) += 3;
    }
    assert_int_equal(is, ns);
    assert_int_equal(ic, nc);
    for (int k = 0; k < 6; k++) assert_int_equal(tyn_shadow_volume_count_at(caps, nc, light, cases[k].p), cases[k].want);
    /* and from each mesh's facing triangles, without the volume (the bounds test first:
     * box1's misses the segments off to the side) */
    bool face[3][64];
    for (int i = 0; i < 3; i++) {
        size_t c;
        tyn_shadow_volume_sides(meshes[i], id, light, sides, NULL, &c, face[i], world);
    }
    for (int k = 0; k < 6; k++) {
        int got = 0;
        for (int i = 0; i < 3; i++) got += tyn_shadow_count_mesh(meshes[i], id, face[i], light, cases[k].p);
        assert_int_equal(got, cases[k].want);
    }
    /* placed by a model matrix: box2 moved 3 m along x, a point behind it in its new place */
    const float moved[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 3, 0, 0, 1}, behind[3] = {4.2f, 0.2f, 0}, lm[3] = {3, 5, 0};
    tyn_shadow_volume_sides(&box2, moved, lm, sides, NULL, &nc, face[1], world);
    assert_int_equal(tyn_shadow_count_mesh(&box2, moved, face[1], lm, (const float[]){3.0f, 1.0f, 0.0f}), 1);
    assert_int_equal(tyn_shadow_count_mesh(&box2, moved, face[1], lm, behind), 0);
    assert_int_equal(tyn_shadow_count_mesh(&box2, id, face[1], lm, (const float[]){3.0f, 1.0f, 0.0f}), 0);
    free(sides);
    free(caps);
    free(vol);
    tyn_mesh_release(&box1);
    tyn_mesh_release(&box2);
    tyn_mesh_release(&tri);
}

/* A directional light ((-direction, 0)): the same boxes and triangle as above under a sun
 * straight above, tilted a little: the counts behind them as for a light above; the
 * sides parallel (every far vertex is the direction of travel); facing in object space
 * (a rotated, scaled model) as in world space; the count along a tilted direction
 * follows the tilt (a point displaced sideways under box2's shadow). */
static void a_directional_lights_volumes_are_parallel_and_count_right(void **state)
{
    const float id[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    const float sun[4] = {0.02f, 1, 0.01f, 0}; /* towards the sun: nearly straight up */
    tyn_mesh box1, box2, tri;
    three_casters(&box1, &box2, &tri);
    const tyn_mesh *meshes[3] = {&box1, &box2, &tri};
    float *sides = malloc(sizeof(float) * 4 * 18 * 64), world[3 * 64];
    bool face[3][64];
    for (int i = 0; i < 3; i++) {
        size_t c;
        size_t n = tyn_shadow_volume_sides4(meshes[i], id, sun, sides, NULL, &c, face[i], world);
        assert_true(n > 0);
        for (size_t v = 0; v < n; v++) { /* a vertex at infinity is the direction of travel */
            const float *q = sides + 4 * v;
            if (q[3] == 0) assert_true(q[0] == -sun[0] && q[1] == -sun[1] && q[2] == -sun[2]);
        }
    }
    const struct { float p[3]; int want; } cases[] = {
        {{0, 4, 0}, 0}, {{0, 2.5f, 0}, 1}, {{0, 1, 0}, 2}, {{0, -1, 0}, 3}, {{5, 1, 5}, 0}, {{0.8f, 1, 0}, 1},
        {{-0.515f, 1, 0}, 2}, /* outside box2 seen from straight above, in its shadow leaning with the sun */
    };
    for (size_t k = 0; k < sizeof cases / sizeof *cases; k++) {
        int got = 0;
        for (int i = 0; i < 3; i++) got += tyn_shadow_count_mesh4(meshes[i], id, face[i], sun, cases[k].p);
        if (got != cases[k].want)
            fail_msg("point (%g, %g, %g): %d volumes, expected %d", cases[k].p[0], cases[k].p[1], cases[k].p[2], got,
                     cases[k].want);
    }
    /* casting faces in object space (rotated, scaled) as in world space */
    const float c = 0.8f, sn = 0.6f, M[16] = {2 * c, 0, -2 * sn, 0, 0, 1, 0, 0, sn, 0, c, 0, 1, 2, 3, 1};
    const float tilted[4] = {0.7f, 0.5f, -0.3f, 0};
    bool fo[64];
    size_t cc;
    tyn_shadow_volume_sides4(&box1, M, tilted, sides, NULL, &cc, fo, world);
    for (int t = 0; t < box1.num_triangles; t++) {
        float a[3], b[3], d[3];
        const float *pa = box1.positions + 3 * box1.indices[3 * t], *pb = box1.positions + 3 * box1.indices[3 * t + 1],
                    *pd = box1.positions + 3 * box1.indices[3 * t + 2];
        for (int i = 0; i < 3; i++) {
            a[i] = M[i] * pa[0] + M[4 + i] * pa[1] + M[8 + i] * pa[2] + M[12 + i];
            b[i] = M[i] * pb[0] + M[4 + i] * pb[1] + M[8 + i] * pb[2] + M[12 + i];
            d[i] = M[i] * pd[0] + M[4 + i] * pd[1] + M[8 + i] * pd[2] + M[12 + i];
        }
        double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
        double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        /* a closed mesh casts through its faces turned away from the light */
        assert_int_equal(fo[t], n[0] * tilted[0] + n[1] * tilted[1] + n[2] * tilted[2] < 0);
    }
    free(sides);
    tyn_mesh_release(&box1);
    tyn_mesh_release(&box2);
    tyn_mesh_release(&tri);
}

/* The casting faces decided in the mesh's own space (its planes, the light moved by the
 * inverse of the model matrix) are those of the world-space normal against the light
 * (for a closed mesh, the faces turned away from it), for rotations,
 * non-uniform scales and mirrors, but for triangles within 1e-5 of edge-on; a singular
 * model (a box squashed flat) falls back to world space and still casts from its top. */
static void facing_in_object_space_is_facing_in_world_space(void **state)
{
    tyn__soup s = {0};
    tyn_mesh sph, box;
    tyn_error err;
    tyn__gen_sphere(&s, (const float[]){0.3f, -0.2f, 0.1f}, 1.0f, 3);
    assert_true(tyn__soup_to_mesh(&s, "sphere", &sph, &err));
    assert_non_null(sph.planes);
    tyn_rng g = {77};
    bool *facing = malloc((size_t)sph.num_triangles);
    float *world = malloc(sizeof(float) * 3 * (size_t)sph.num_vertices);
    float *sides = malloc(sizeof(float) * 4 * tyn_shadow_volume_sides_max_vertices(&sph));
    int compared = 0;
    for (int round = 0; round < 20; round++) {
        double ax = tyn_rng_range(&g, 0, 6.3), ay = tyn_rng_range(&g, 0, 6.3);
        float sc[3] = {(float)tyn_rng_range(&g, 0.2, 3), (float)tyn_rng_range(&g, 0.2, 3), (float)tyn_rng_range(&g, 0.2, 3)};
        if (round % 2) sc[0] = -sc[0]; /* a mirror */
        float cx = (float)cos(ax), sx = (float)sin(ax), cy = (float)cos(ay), sy = (float)sin(ay);
        /* column-major: R = Ry * Rx, then the scale, then a translation */
        float R[9] = {cy, 0, -sy, sy * sx, cx, cy * sx, sy * cx, -sx, cy * cx};
        float M[16] = {0};
        for (int c = 0; c < 3; c++)
            for (int r = 0; r < 3; r++) M[4 * c + r] = R[3 * c + r] * sc[c];
        M[12] = 1.5f; M[13] = -0.5f; M[14] = 2.0f; M[15] = 1.0f;
        float light[3] = {(float)tyn_rng_range(&g, -6, 6), (float)tyn_rng_range(&g, -6, 6), (float)tyn_rng_range(&g, -6, 6)};
        size_t nc;
        tyn_shadow_volume_sides(&sph, M, light, sides, NULL, &nc, facing, world);
        for (int t = 0; t < sph.num_triangles; t++) {
            float w[3][3];
            for (int k = 0; k < 3; k++) {
                const float *p = sph.positions + 3 * (size_t)sph.indices[3 * t + k];
                for (int c = 0; c < 3; c++) w[k][c] = M[c] * p[0] + M[4 + c] * p[1] + M[8 + c] * p[2] + M[12 + c];
            }
            double e1[3], e2[3], n[3], l[3];
            for (int c = 0; c < 3; c++) { e1[c] = w[1][c] - w[0][c]; e2[c] = w[2][c] - w[0][c]; l[c] = light[c] - w[0][c]; }
            n[0] = e1[1] * e2[2] - e1[2] * e2[1]; n[1] = e1[2] * e2[0] - e1[0] * e2[2]; n[2] = e1[0] * e2[1] - e1[1] * e2[0];
            double nn = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), ll = sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
            double side = (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]) / (nn * ll);
            if (fabs(side) < 1e-5) continue;
            compared++;
            /* the sphere is closed: it casts through its faces turned away from the light */
            if (facing[t] != (side < 0)) fail_msg("round %d triangle %d: casts %d, world-space side %g", round, t, facing[t], side);
        }
    }
    assert_true(compared > 20 * sph.num_triangles * 9 / 10);
    /* squashed flat: no inverse; the top still faces a light above and casts */
    tyn__gen_box(&s, (const float[]){-1, 0, -1}, (const float[]){1, 1, 1});
    assert_true(tyn__soup_to_mesh(&s, "box", &box, &err));
    const float flat[16] = {1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 2, 0, 1}, above[3] = {0.2f, 5, 0.1f};
    bool bf[64];
    float bw[3 * 64], bs[4 * 24 * 12];
    size_t nc;
    size_t nv = tyn_shadow_volume_sides(&box, flat, above, bs, NULL, &nc, bf, bw);
    assert_true(nv > 0);
    assert_int_equal(tyn_shadow_count_mesh(&box, flat, bf, above, (const float[]){0.2f, 0.0f, 0.1f}), 1);
    assert_int_equal(tyn_shadow_count_mesh(&box, flat, bf, above, (const float[]){0.2f, 3.0f, 0.1f}), 0);
    free(facing);
    free(world);
    free(sides);
    tyn_mesh_release(&sph);
    tyn_mesh_release(&box);
    tyn__soup_free(&s);
}

/* a small LCG for reproducible random geometry */
static float bvh_rand(unsigned *s)
{
    *s = *s * 1664525u + 1013904223u;
    return (float)(*s >> 8) * (1.0f / 16777216.0f);
}

/* the nearest hit by every triangle in turn: what the hierarchy must find */
static float brute_hit(const float *corners, int n, const float o[3], const float d[3], float t_max, int *tri)
{
    float best = t_max;
    *tri = -1;
    for (int t = 0; t < n; t++) {
        const float *c = corners + 9 * t;
        float h = tyn_triangle_hit(c, c + 3, c + 6, o, d);
        if (h >= 0.0f && h < best) { best = h; *tri = t; }
    }
    return *tri >= 0 ? best : INFINITY;
}

static void the_bvh_finds_the_nearest_hit_that_brute_force_finds(void **state)
{
    /* soups of 1 to 3000 triangles: random slivers, a dense cluster, zero-area and
     * coincident triangles, one non-finite, a grid of copies of one triangle (every
     * centroid alike per cell), rays from outside, inside and along axes */
    unsigned seed = 12345u;
    const int sizes[] = {1, 2, 5, 40, 700, 3000};
    int rays_hit = 0, rays = 0;
    for (int si = 0; si < 6; si++) {
        int n = sizes[si];
        float *c = malloc(sizeof(float) * 9 * (size_t)n);
        for (int t = 0; t < n; t++) {
            float cx = 10.0f * bvh_rand(&seed) - 5.0f, cy = 10.0f * bvh_rand(&seed) - 5.0f, cz = 10.0f * bvh_rand(&seed) - 5.0f;
            if (t % 7 == 3) { cx *= 0.01f; cy *= 0.01f; cz *= 0.01f; } /* a dense cluster at the origin */
            float size = t % 5 == 0 ? 3.0f : 0.4f;
            for (int v = 0; v < 3; v++)
                for (int a = 0; a < 3; a++) c[9 * t + 3 * v + a] = (a == 0 ? cx : a == 1 ? cy : cz) + size * (bvh_rand(&seed) - 0.5f);
            if (t % 11 == 4) memcpy(c + 9 * t + 6, c + 9 * t + 3, sizeof(float) * 3); /* zero area */
            if (t % 13 == 6 && t > 0) memcpy(c + 9 * t, c + 9 * (t - 1), sizeof(float) * 9); /* coincident */
        }
        if (n >= 40) c[9 * 17 + 4] = NAN;
        tyn_bvh bvh;
        tyn_error err;
        assert_true(tyn_bvh_build(c, n, &bvh, &err));
        assert_int_equal(bvh.num_triangles + bvh.num_skipped, n);
        assert_int_equal(bvh.num_skipped, n >= 40 ? 1 : 0);
        if (n >= 40) c[9 * 17 + 4] = INFINITY; /* brute force: the skipped triangle cannot be hit either */
        for (int r = 0; r < 4000; r++) {
            float o[3], d[3];
            for (int a = 0; a < 3; a++) {
                o[a] = (r % 3 == 0 ? 30.0f : 8.0f) * (bvh_rand(&seed) - 0.5f);
                d[a] = bvh_rand(&seed) - 0.5f;
            }
            if (r % 17 == 0) { d[0] = d[1] = 0.0f; d[2] = 1.0f; } /* along an axis: zero components */
            /* half the rays towards a triangle's corner region, so that many hit */
            if (r % 2 == 0) {
                int t = (int)(bvh_rand(&seed) * (float)n) % n;
                for (int a = 0; a < 3; a++) d[a] = (c[9 * t + a] + c[9 * t + 3 + a] + c[9 * t + 6 + a]) / 3.0f - o[a];
            }
            float t_max = r % 5 == 0 ? 4.0f : INFINITY;
            int bt, ht;
            float want = brute_hit(c, n, o, d, t_max, &bt);
            float got = tyn_bvh_hit(&bvh, o, d, 0.0f, t_max, &ht);
            rays++;
            rays_hit += isfinite(want);
            if (!(got == want || (isinf(got) && isinf(want))))
                fail_msg("o %g %g %g d %g %g %g: %d triangles, ray %d: the hierarchy's hit %g (triangle %d), brute force %g (triangle %d)", o[0], o[1], o[2], d[0], d[1], d[2], n, r, got, ht,
                         want, bt);
            if (isfinite(want) && ht != bt) /* coincident triangles: the same t either way */
                assert_true(tyn_triangle_hit(c + 9 * ht, c + 9 * ht + 3, c + 9 * ht + 6, o, d) == want);
        }
        tyn_bvh_release(&bvh);
        free(c);
    }
    assert_true(rays_hit > rays / 3); /* the test exercises hits, not only misses */
    /* no triangle: a hierarchy that nothing hits */
    tyn_bvh none;
    assert_true(tyn_bvh_build(NULL, 0, &none, NULL));
    assert_true(isinf(tyn_bvh_hit(&none, (const float[]){0, 0, 0}, (const float[]){0, 0, 1}, 0.0f, INFINITY, NULL)));
    tyn_bvh_release(&none);
}

static void the_bvh_is_shallow_and_its_leaves_hold_every_triangle_once(void **state)
{
    /* a 64 x 64 grid of quads (8192 triangles), the shape of a floor */
    enum { G = 64 };
    float *c = malloc(sizeof(float) * 9 * 2 * G * G);
    for (int i = 0; i < G; i++)
        for (int j = 0; j < G; j++) {
            float x0 = (float)i, x1 = x0 + 1, z0 = (float)j, z1 = z0 + 1, *q = c + 18 * (i * G + j);
            const float v[18] = {x0, 0, z0, x1, 0, z0, x1, 0, z1, x0, 0, z0, x1, 0, z1, x0, 0, z1};
            memcpy(q, v, sizeof v);
        }
    tyn_bvh bvh;
    assert_true(tyn_bvh_build(c, 2 * G * G, &bvh, NULL));
    int *seen = calloc(2 * G * G, sizeof(int)), max_depth = 0, leaves = 0;
    int stack[128], depth[128], top = 0;
    stack[top] = 0;
    depth[top++] = 0;
    while (top > 0) {
        int i = stack[--top], dp = depth[top];
        const float *nd = bvh.nodes + 8 * i;
        int32_t index, count;
        memcpy(&index, nd + 3, sizeof index);
        memcpy(&count, nd + 7, sizeof count);
        if (dp > max_depth) max_depth = dp;
        if (count > 0) {
            leaves++;
            assert_true(count <= 4);
            for (int k = index; k < index + count; k++) {
                seen[bvh.source[k]]++;
                for (int v = 0; v < 3; v++) /* inside its leaf's box */
                    for (int a = 0; a < 3; a++)
                        assert_true(bvh.triangles[12 * k + 4 * v + a] >= nd[a] && bvh.triangles[12 * k + 4 * v + a] <= nd[4 + a]);
            }
            continue;
        }
        assert_true(index > i && index + 1 < bvh.num_nodes);
        stack[top] = index;
        depth[top++] = dp + 1;
        stack[top] = index + 1;
        depth[top++] = dp + 1;
    }
    for (int t = 0; t < 2 * G * G; t++) assert_int_equal(seen[t], 1);
    /* log2(8192 / 4) = 11: a balanced tree; 24 leaves room for the SAH's uneven cuts */
    if (max_depth > 24) fail_msg("depth %d over 8192 triangles", max_depth);
    tyn_bvh_release(&bvh);
    free(seen);
    free(c);
}

/* the top level over boxes: every box in exactly one leaf, inside every box above it
 * (so that a walk that enters only the boxes a ray meets reaches every box it meets),
 * a non-finite box left out */
static void the_bvh_over_boxes_holds_each_box_once_inside_its_ancestors(void **state)
{
    enum { N = 500 };
    unsigned seed = 99u;
    float b[6 * N];
    for (int i = 0; i < N; i++)
        for (int a = 0; a < 3; a++) {
            float c = 40.0f * bvh_rand(&seed) - 20.0f, e = (i % 9 == 0 ? 10.0f : 0.5f) * bvh_rand(&seed);
            b[6 * i + a] = c - e;
            b[6 * i + 3 + a] = c + e;
        }
    b[6 * 7 + 4] = NAN;
    tyn_bvh bvh;
    assert_true(tyn_bvh_build_boxes(b, N, &bvh, NULL));
    assert_null(bvh.triangles);
    assert_int_equal(bvh.num_triangles, N - 1);
    assert_int_equal(bvh.num_skipped, 1);
    int seen[N] = {0}, parent[4 * N];
    for (int i = 0; i < bvh.num_nodes; i++) parent[i] = -1;
    for (int i = 0; i < bvh.num_nodes; i++) {
        const float *nd = bvh.nodes + 8 * i;
        int32_t index, count;
        memcpy(&index, nd + 3, sizeof index);
        memcpy(&count, nd + 7, sizeof count);
        if (count == 0) { parent[index] = parent[index + 1] = i; continue; }
        for (int k = index; k < index + count; k++) {
            int item = bvh.source[k];
            seen[item]++;
            for (int up = i; up >= 0; up = parent[up]) /* inside this leaf's box and every box above it */
                for (int a = 0; a < 3; a++)
                    if (!(b[6 * item + a] >= bvh.nodes[8 * up + a] && b[6 * item + 3 + a] <= bvh.nodes[8 * up + 4 + a]))
                        fail_msg("box %d outside node %d on axis %d", item, up, a);
        }
    }
    for (int i = 0; i < N; i++) assert_int_equal(seen[i], i == 7 ? 0 : 1);
    tyn_bvh_release(&bvh);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(coincident_vertices_are_welded_and_linked),
        cmocka_unit_test(near_coincident_vertices_weld_within_epsilon),
        cmocka_unit_test(nonmanifold_and_degenerate_geometry_is_flagged_not_rejected),
        cmocka_unit_test(bad_meshes_are_refused_with_a_reason),
        cmocka_unit_test(procedural_solids_are_closed_and_face_outwards),
        cmocka_unit_test(procedural_surfaces_are_open_and_face_up),
        cmocka_unit_test(the_count_of_volumes_at_a_point_is_right_and_the_parts_make_the_volume),
        cmocka_unit_test(facing_in_object_space_is_facing_in_world_space),
        cmocka_unit_test(a_directional_lights_volumes_are_parallel_and_count_right),
        cmocka_unit_test(the_bvh_finds_the_nearest_hit_that_brute_force_finds),
        cmocka_unit_test(the_bvh_is_shallow_and_its_leaves_hold_every_triangle_once),
        cmocka_unit_test(the_bvh_over_boxes_holds_each_box_once_inside_its_ancestors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
