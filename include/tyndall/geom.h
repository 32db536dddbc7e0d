/* tyndall/geom.h: indexed triangle meshes with welded vertices and edge adjacency.
 *
 * Pure C, libc and libm only. A mesh is what the silhouette and shadow-volume code
 * needs: welded positions, counter-clockwise triangles (front faces), the neighbour
 * across every edge, and per-corner shading normals. Open (boundary) and non-manifold
 * edges are flagged, never rejected. Right-handed coordinates, metres. */
#ifndef TYNDALL_GEOM_H
#define TYNDALL_GEOM_H

#include <stdint.h>

#include "tyndall/model.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TYN_EDGE_OPEN (-1)          /* neighbours[]: no triangle across this edge */
#define TYN_EDGE_NONMANIFOLD (-2)   /* neighbours[]: three or more triangles share it */

typedef struct tyn_mesh {
    int num_vertices, num_triangles;
    float *positions;               /* 3 per welded vertex */
    uint32_t *indices;              /* 3 per triangle, counter-clockwise seen from the front */
    float *normals;                 /* 9 per triangle: a shading normal per corner */
    int32_t *neighbors;             /* 3 per triangle: across edge (v_i, v_{i+1}), or TYN_EDGE_* */
    int num_open_edges;             /* edges with one triangle */
    int num_nonmanifold_edges;      /* edges with three or more */
    int num_flipped_edges;          /* edges whose two triangles disagree on orientation */
    int num_degenerate;             /* zero-area triangles kept (three distinct vertices) */
    int num_collapsed;              /* triangles dropped: two corners welded together */
    int num_welded;                 /* input vertices merged into another */
    float bounds_min[3], bounds_max[3];
    float *planes;                  /* 4 per triangle: unit normal n and d, n.x + d = 0 on it
                                     * (0, 0, 0, 0 for a zero-area one); NULL: none */
} tyn_mesh;

typedef struct tyn_mesh_desc {
    const float *positions;         /* 3 per input vertex */
    int num_vertices;
    const uint32_t *indices;        /* 3 per triangle; NULL: consecutive triples */
    int num_triangles;
    const float *normals;           /* optional, 3 per input vertex; NULL: flat normals */
    float weld_epsilon;             /* 0: 1e-6 of the bounding-box diagonal */
    const char *name;               /* for error messages */
} tyn_mesh_desc;

/* Copies, welds and links. Fails on an index out of range, a non-finite position, a
 * coordinate beyond +-TYN_COORD_MAX (model.h) or no triangle left; the message names
 * desc->name. */
bool tyn_mesh_build(const tyn_mesh_desc *desc, tyn_mesh *out, tyn_error *err);
void tyn_mesh_release(tyn_mesh *mesh);
/* Grows lo..hi to hold the mesh's box placed by the column-major model matrix M (its
 * eight corners transformed). */
void tyn_mesh_bounds_placed(const tyn_mesh *mesh, const float M[16], float lo[3], float hi[3]);
bool tyn_mesh_is_closed(const tyn_mesh *mesh); /* every edge has exactly two triangles */

/* Shadow volumes (step 1 of the paper) of one mesh, placed by `model` (column-major
 * 4x4), for a point light: triangles of homogeneous world-space vertices (4 floats each,
 * w = 0 at infinity), oriented outwards, closed even for open meshes. `out` holds
 * tyn_shadow_volume_max_vertices(mesh) vertices; facing_tmp one bool per triangle,
 * world_tmp 3 floats per vertex. Returns the number of vertices written. A face casts
 * whichever of its sides faces the light (as engines cast by default): a closed,
 * consistently oriented mesh through its faces turned away from the light (the light
 * strictly behind their planes), taken as if flipped, which is right with the light
 * inside it too; any other mesh through every face the light is not edge-on to, those
 * turned away flipped. Sides are decided in the mesh's own space from its planes when
 * model is invertible (four products per triangle), else from its world-space
 * vertices. */
size_t tyn_shadow_volume_max_vertices(const tyn_mesh *mesh);
size_t tyn_shadow_volume(const tyn_mesh *mesh, const float model[16], const float light[3], float *out,
                         bool *facing_tmp, float *world_tmp);
/* The same volume in the two parts a z-pass count in front of the visible surfaces uses
 * (the GL shadow pass): its side quads into `sides` (6 vertices per silhouette edge, as
 * above; at most tyn_shadow_volume_sides_max_vertices(mesh)), returned, and its near caps
 * into `caps` unless it is NULL (3 vertices per casting triangle, w = 1; at most 3 per
 * triangle), their count into *num_caps; the far caps are left out. facing_tmp is left
 * holding which triangles cast (what tyn_shadow_count_mesh takes). A view ray that ends
 * on a visible surface meets a near cap only where it ends or behind it (a cap is the
 * caster's own triangle) and a far cap never, so the sides alone change the count along it in front of the surface;
 * tyn_shadow_volume_count_at on the caps, or tyn_shadow_count_mesh, gives the count at its
 * start. */
size_t tyn_shadow_volume_sides_max_vertices(const tyn_mesh *mesh);
size_t tyn_shadow_volume_sides(const tyn_mesh *mesh, const float model[16], const float light[3], float *sides,
                               float *caps, size_t *num_caps, bool *facing_tmp, float *world_tmp);
/* How many of the volumes contain the point p: the volumes' near caps (their casting
 * triangles, every triangle with w = 1 at all three vertices) that the segment from the
 * light to p crosses (each casting triangle bounds one closed volume behind it). Ties on
 * an edge count for one side only (half-open barycentric test). */
int tyn_shadow_volume_count_at(const float *volume, size_t num_vertices, const float light[3], const float p[3]);
/* The same count for one mesh's volume without building it: its casting triangles (as
 * tyn_shadow_volume_sides left them in facing_tmp) crossed by the segment from the light
 * to p, placed by model exactly as the volumes are; the mesh's bounds first, so that a
 * caster nowhere near the segment costs eight corners. */
int tyn_shadow_count_mesh(const tyn_mesh *mesh, const float model[16], const bool *facing, const float light[3],
                          const float p[3]);
/* The two above for a light in homogeneous coordinates: a point (x, y, z, 1), or a
 * directional light (-direction, 0), the point at infinity it comes from: its volumes
 * extruded along its direction (parallel sides), in front meaning n . (-direction) > 0,
 * the count along the segment from p towards it to beyond the mesh's bounds. */
size_t tyn_shadow_volume_sides4(const tyn_mesh *mesh, const float model[16], const float light[4], float *sides,
                                float *caps, size_t *num_caps, bool *facing_tmp, float *world_tmp);
int tyn_shadow_count_mesh4(const tyn_mesh *mesh, const float model[16], const bool *facing, const float light[4],
                           const float p[3]);

/* A bounding-volume hierarchy over world-space triangles (binned SAH), laid out for a
 * shader to walk as stored (docs/occluded-iss.md). nodes: 8 floats per node, node 0 the
 * root: its box's lo (3), then as int32 bits `index`; its box's hi (3), then `count`.
 * count > 0: a leaf of triangles index .. index + count - 1; count 0: an interior node,
 * its children at index and index + 1 (index < 0: an empty leaf, only as the root of a
 * hierarchy of no triangle). triangles: 12 floats each in the leaves' order, three
 * corners of xyz and a pad (a shader's vec4); source: each one's index in the input.
 * Triangles with a non-finite corner are left out (num_skipped); zero-area ones kept
 * (no ray hits them). */
typedef struct tyn_bvh {
    int num_nodes, num_triangles, num_skipped;
    float *nodes;
    float *triangles;
    int32_t *source;
} tyn_bvh;

/* Builds over num_triangles triangles, 9 floats each (three corners). */
bool tyn_bvh_build(const float *corners, int num_triangles, tyn_bvh *out, tyn_error *err);
/* The same over boxes, 6 floats each (lo, hi): a leaf's items are source[index ..
 * index + count - 1] (num_triangles counts the boxes kept, triangles is NULL); the top
 * level over a scene's placed instances, each with a hierarchy of its own mesh. */
bool tyn_bvh_build_boxes(const float *boxes, int num_boxes, tyn_bvh *out, tyn_error *err);
void tyn_bvh_release(tyn_bvh *bvh);
/* The nearest t in [t_min, t_max) where o + t d meets a triangle, INFINITY if none;
 * *triangle (unless NULL) its input index, -1 if none. d need not be unit. */
float tyn_bvh_hit(const tyn_bvh *bvh, const float o[3], const float d[3], float t_min, float t_max, int *triangle);
/* Moller-Trumbore in float: t where o + t d meets triangle (a, b, c), edges included,
 * INFINITY where it misses, the ray is within 1e-6 rad of the triangle's plane or the
 * triangle has no area above rounding (t may be negative). */
float tyn_triangle_hit(const float a[3], const float b[3], const float c[3], const float o[3], const float d[3]);

#ifdef __cplusplus
}
#endif
#endif
