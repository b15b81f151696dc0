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

/* ---- UV atlas (atlas.c, charts.c, lscm.c, pack.c) --------------------------------- */

/* All zero means defaults. */
typedef struct ins_atlas_options {
    int texture_size;         /* texels per side the packing is made for; 0 = 1024 */
    int padding;              /* texels between charts (half of it to the border); 0 = 4 */
    float max_normal_degrees; /* every face normal of a chart within this angle of the
                                 chart's axis, in (0, 90); 0 = 60 */
    float max_stretch;        /* a chart whose L2 stretch norm exceeds this is split;
                                 0 = 1.2 (1 is isometric) */
    int lloyd_iterations;     /* re-seeding rounds of the chart segmentation; 0 = 4, < 0: none */
} ins_atlas_options;

typedef struct ins_atlas_stats {
    int num_charts;
    int num_splits;         /* charts split after segmentation (not a disc, flips, stretch) */
    double used_fraction;   /* area of all uv triangles / area of the unit square */
    /* Sander et al.'s L2 stretch of the uv -> surface map, normalised by the atlas's
     * global scale so that 1 means isometric at one texel density everywhere: */
    double stretch_l2;      /* its area-weighted RMS norm over the mesh */
    double stretch_l2_max;  /* its largest value on one face */
    double conformal_mean;  /* sigma_max / sigma_min of the surface -> uv map, area-weighted */
    double conformal_max;
    size_t flipped_faces;   /* faces of non-zero area with uv area <= 0 (0 expected) */
    double texels_per_unit; /* texels per unit of 3D length at texture_size */
    double seconds;         /* wall time of ins_atlas_build */
} ins_atlas_stats;

/* A mesh with one UV per vertex: the input cut along chart seams. Face f is input face
 * f; output vertex i is input vertex source_vertex[i] (same position), so per-vertex
 * data of the input (e.g. posed positions) moves to the output by that map. */
typedef struct ins_atlas {
    float *positions;         /* [num_vertices, 3] */
    float *uvs;               /* [num_vertices, 2] in [0, 1], v down (image rows) */
    uint32_t *faces;          /* [num_faces, 3] */
    uint32_t *source_vertex;  /* [num_vertices] input vertex */
    uint32_t *face_chart;     /* [num_faces] chart of each face */
    size_t num_vertices;
    size_t num_faces;
    int texture_size;         /* the size the charts were packed for (padding in texels) */
    int padding;
    ins_atlas_stats stats;
} ins_atlas;

/* Builds the atlas of faces [num_faces, 3] over positions [num_vertices, 3] (meant for
 * closed canonical meshes of about 10K-100K faces; open or non-manifold meshes work too,
 * cut wherever an edge is not shared by exactly two faces) into *out (overwritten).
 * Steps: charts grown on face normals with a compactness term (every chart within
 * max_normal_degrees of its axis), Lloyd re-seeding; a chart that is not a topological
 * disc is split; each chart flattened by LSCM (or its projection along the axis when
 * that is better); charts with flipped faces or stretch above max_stretch split again;
 * then packed. Errors: INS_ERR_INVALID (no faces, bad index, non-finite position, bad
 * option, more charts than the texture can hold), INS_ERR_NOMEM. */
ins_status ins_atlas_build(ins_atlas *out, const float *positions, size_t num_vertices,
                           const uint32_t *faces, size_t num_faces,
                           const ins_atlas_options *options);

/* Releases the atlas's arrays and zeroes it. */
void ins_atlas_free(ins_atlas *atlas);

/* ---- texture bakes into an atlas (bake.c, bake_checker.c, bake_transfer.c) ---------- */

/* Coverage values of a bake's optional coverage map [size, size]. */
enum {
    INS_ATLAS_TEXEL_EMPTY = 0,   /* outside every chart and beyond the dilation */
    INS_ATLAS_TEXEL_DILATED = 1, /* filled by dilation */
    INS_ATLAS_TEXEL_INSIDE = 2   /* its centre lies in a uv triangle (baked directly) */
};

/* All zero means defaults. */
typedef struct ins_atlas_bake_options {
    int size;          /* texels per side; 0 = the atlas's texture_size */
    int dilate_passes; /* rings of texels filled past chart borders; 0 = 8, < 0: none */
} ins_atlas_bake_options;

typedef struct ins_atlas_checker_options {
    ins_atlas_bake_options bake;
    int cells;     /* patches along the longest side of the mesh's bounding box; 0 = 6 */
    int squares;   /* checker squares along a patch's side; 0 = 4 */
    int no_labels; /* nonzero: no patch numbers */
} ins_atlas_checker_options;

/* A labelled checker: the surface is cut into patches by a 3D grid of cubic cells (cells
 * along the longest side of the bounding box), numbered 0, 1, ... in order of their
 * (x, y, z) cell index; each patch gets its own hue (golden-ratio steps), a lighter and
 * darker checker of `squares` per side, and its number drawn in its largest piece (in
 * one chart), clipped to the patch. The colour of a texel is a function of its 3D point,
 * so patches can be followed across frames of a reposed mesh. Writes an RGB image
 * (sRGB) into *out (overwritten; free with ins_io_image8_free), and coverage [size,
 * size] (INS_ATLAS_TEXEL_*) when not NULL. Empty texels are black. INS_ERR_INVALID for
 * bad options, INS_ERR_NOMEM. */
ins_status ins_atlas_bake_checker(ins_io_image8 *out, uint8_t *coverage, const ins_atlas *atlas,
                                  const ins_atlas_checker_options *options);

/* A textured source mesh in the same space as the atlas's mesh (e.g. a character's
 * rest mesh and the canonical mesh extracted from it). */
typedef struct ins_atlas_source {
    const float *positions;       /* [num_vertices, 3] */
    const float *uvs;             /* [num_vertices, 2], v down (glTF) */
    const uint32_t *faces;        /* [num_faces, 3] */
    size_t num_vertices;
    size_t num_faces;
    const ins_io_image8 *texture; /* sRGB, 3 or 4 channels (alpha ignored) */
} ins_atlas_source;

/* Transfers the source's texture into the atlas: each texel's 3D point goes to the
 * closest point of the source surface (ins_atlas_surface), whose interpolated uv is
 * sampled bilinearly (in linear light, wrapping) from the source texture. Output and
 * coverage as ins_atlas_bake_checker. INS_ERR_INVALID for a bad source (no faces, bad
 * index, no uvs or texture, non-finite data), INS_ERR_NOMEM. */
ins_status ins_atlas_bake_transfer(ins_io_image8 *out, uint8_t *coverage, const ins_atlas *atlas,
                                   const ins_atlas_source *source,
                                   const ins_atlas_bake_options *options);

/* The texels of a size x size image whose centres lie in a uv triangle of the atlas:
 * face [size * size] (the face, or -1) and bary [size * size, 3] (barycentrics of the
 * centre on it), row 0 at v = 0. A centre on an edge shared by two faces goes to one of
 * them. Overwrites both. */
void ins_atlas_rasterize(const ins_atlas *atlas, int size, int32_t *face, float *bary);

/* Pushes colours outward `passes` times: each pass gives every texel with coverage 0 and
 * a covered texel among its 8 neighbours the mean of those neighbours' colours and
 * coverage INS_ATLAS_TEXEL_DILATED. image: 3 or 4 channels; coverage [width * height]. */
void ins_atlas_dilate(ins_io_image8 *image, uint8_t *coverage, int passes);

/* The same image in linear light as float RGB (sRGB decoded; alpha dropped), for EXR.
 * *out is overwritten (free with ins_io_image_free). INS_ERR_NOMEM. */
ins_status ins_atlas_image_linear(ins_io_image *out, const ins_io_image8 *image);

#ifdef __cplusplus
}
#endif

#endif /* INS_ATLAS_H */
