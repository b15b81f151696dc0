/* ins_atlas: UV atlases for closed canonical meshes, texture bakes into them, and
 * closest-point queries on triangle meshes (see atlas/README.md).
 *
 *   surface   a BVH over triangles: closest face, barycentrics and distance per point;
 *   atlas     charts (topological discs of bounded normal deviation), LSCM flattening,
 *             packing into one square atlas; a seam-split output mesh with one UV per
 *             vertex and a map back to the input vertices;
 *   bake      textures in that atlas: a labelled checker, or a transfer from a textured
 *             source mesh; dilated past chart borders.
 *
 * Conventions: arrays row-major with shapes as [N, 3]; faces counter-clockwise; UVs in
 * [0, 1] with v down (row 0 of an image is v = 0), as glTF expects; a texel (x, y) of a
 * size x size image covers u in [x, x + 1) / size, v in [y, y + 1) / size.
 *
 * Errors: functions a user's data can make fail return an ins_status (libins) with a
 * one-line message in ins_last_error(); NULL where a pointer is required aborts (file and
 * line). Nothing here calls exit(). Memory: the library allocates what it returns and
 * one *_free releases it (NULL or a zeroed struct is a no-op).
 *
 * Threads: queries and bakes run on OpenMP threads; results do not depend on their
 * number. Different objects may be used from different threads at once; a built surface
 * may be queried from several threads at once.
 */
#ifndef INS_ATLAS_H
#define INS_ATLAS_H

#include <stddef.h>
#include <stdint.h>

#include "ins.h"
#include "ins_io.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- closest points on a triangle mesh (surface.c) --------------------------------- */

/* A bounding-volume hierarchy over a mesh's triangles; it keeps its own copy of the
 * positions and faces. */
typedef struct ins_atlas_surface ins_atlas_surface;

/* Builds the BVH over faces [num_faces, 3] indexing positions [num_vertices, 3] into *out
 * (NULL on failure). INS_ERR_INVALID for no faces, an index >= num_vertices or a
 * non-finite position; INS_ERR_NOMEM. Degenerate faces are allowed (their closest point
 * is still found, with finite barycentrics). */
ins_status ins_atlas_surface_build(ins_atlas_surface **out, const float *positions,
                                   size_t num_vertices, const uint32_t *faces,
                                   size_t num_faces);

/* For each query point points[i] (i < n; [n, 3]): face[i], the index of the closest face
 * (ties: the lowest index among equally close faces found first; deterministic),
 * bary[3 i .. 3 i + 2] = (u, v, w), u + v + w = 1, all >= 0, such that the closest point
 * is u * p0 + v * p1 + w * p2 of that face's vertices, and dist[i] its Euclidean distance
 * (dist may be NULL). Outputs are overwritten. Runs on OpenMP threads. */
void ins_atlas_surface_closest(const ins_atlas_surface *s, const float *points, size_t n,
                               uint32_t *face, float *bary, float *dist);

/* Number of faces the surface was built over. */
size_t ins_atlas_surface_num_faces(const ins_atlas_surface *s);

/* Releases the surface; NULL is a no-op. */
void ins_atlas_surface_free(ins_atlas_surface *s);

#ifdef __cplusplus
}
#endif

#endif /* INS_ATLAS_H */
