/* ins_sample: training points and their occupancy labels for one posed mesh (SPEC 4),
 * and the IoU metric over them (SPEC 5).
 *
 * Pieces, usable on their own:
 *   - ins_sample_mesh_check: can a triangle mesh be labelled? Closed meshes can, and open
 *     ones (holes, small non-manifold or flipped parts) whose holes are small enough; the
 *     report counts what is open.
 *   - ins_sample_tree: an AABB tree (BVH) over the mesh, built once, then queried from
 *     any number of threads: closest points, generalized winding numbers, labels.
 *   - ins_sample_poisson_surface: Poisson-disk points on the surface.
 *   - ins_sample_frame: SPEC 4's point set for one frame (half near the surface, half
 *     uniform in the box scaled to 110%), labelled inside = 1 / outside = 0.
 *   - ins_sample_iou: SPEC 5's IoU over one kind of point.
 *   - ins_sample_cache_*: the point set of a frame kept in a file beside the dataset
 *     (DIR/cache/000012.samples), remade when the mesh file or the options change.
 *
 * Conventions: arrays are row-major, shapes written [N, 3]; vertices are float [V, 3],
 * faces uint32 [F, 3] vertex indices, counter-clockwise seen from outside (an inside-out
 * mesh, every face reversed, is labelled the same; see ins_sample_tree_winding).
 *
 * Errors: anything a user's data can cause (a mesh with large holes, NaN vertices, a bad option, a
 * corrupt cache file) returns an ins_sample_status and leaves a one-line message in
 * ins_sample_last_error() (per thread). Passing NULL where a pointer is required is a
 * programming error and aborts with the file and line (so does a count larger than its
 * array, where it can be seen). Nothing here calls exit().
 *
 * Memory: the library allocates trees and point sets; ins_sample_tree_free and
 * ins_sample_set_free release them. Query functions write into buffers the caller owns,
 * of the size documented for each. Inputs are never kept: the tree copies the mesh.
 *
 * Threads: functions run OpenMP over fixed-size chunks of points (INS_SAMPLE_CHUNK);
 * every chunk that draws random numbers has its own stream derived from (seed, purpose,
 * chunk index), so every output is the same bits for any thread count. A built tree is
 * read-only and may be queried from several threads at once.
 */
#ifndef INS_SAMPLE_H
#define INS_SAMPLE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------- status */

typedef enum ins_sample_status {
    INS_SAMPLE_STATUS_OK = 0,
    INS_SAMPLE_STATUS_INVALID,        /* a bad value a user can cause: NaN vertex, index out
                                         of range, empty mesh, zero area, bad option */
    INS_SAMPLE_STATUS_TOO_OPEN,       /* the mesh's holes (boundary, non-manifold or
                                         flipped edges) span more than
                                         INS_SAMPLE_MAX_HOLE_FRACTION of its area */
    INS_SAMPLE_STATUS_IO_ERROR,       /* the OS refused to open, read, write or rename */
    INS_SAMPLE_STATUS_BAD_FILE,       /* a cache file that is truncated, corrupt or another
                                         format */
    INS_SAMPLE_STATUS_STALE,          /* a cache file that is absent or was made from
                                         another mesh file or other options */
    INS_SAMPLE_STATUS_NO_MEMORY,
} ins_sample_status;

/* A fixed name for a status ("mesh has holes too large to label"); never NULL. */
const char *ins_sample_status_str(ins_sample_status status);

/* The one-line message of the last failure on the calling thread ("" if none), e.g.
 * "face 12 uses vertex 900; the mesh has 642 vertices". Successful calls
 * leave it unchanged. Valid until the next failing call on that thread. */
const char *ins_sample_last_error(void);

/* --------------------------------------------------------------- options */

#define INS_SAMPLE_DEFAULT_POINTS 200000
#define INS_SAMPLE_DEFAULT_BOX_SCALE 1.1
#define INS_SAMPLE_DEFAULT_SIGMA_PER_HEIGHT (0.01 / 1.7) /* SPEC 4: 1 cm on a 1.7 m body */
#define INS_SAMPLE_DEFAULT_CANDIDATE_RATIO 4
#define INS_SAMPLE_DEFAULT_WINDING_BETA 2.0
/* Points per parallel work item and per random stream. Fixed, so results do not depend
 * on the thread count. */
#define INS_SAMPLE_CHUNK 4096

/* Sampling options. A zeroed struct (or a NULL pointer) means "all defaults". */
typedef struct ins_sample_options {
    size_t num_points;   /* N, both halves together; 0: INS_SAMPLE_DEFAULT_POINTS. The
                            surface half is N / 2 (rounded down), the uniform half the rest. */
    uint64_t seed;       /* every random choice follows from it; 0 is a seed like any other */
    double sigma;        /* noise std of the surface half, in mesh units; 0: the default
                            0.01 * H / 1.7 with H the largest side of the mesh's bounding
                            box (a standing body's height) */
    double box_scale;    /* the uniform half fills the bounding box scaled by this about its
                            centre; 0: 1.1 */
    int candidate_ratio; /* Poisson-disk sampling eliminates down from this many uniform
                            candidates per output point; 0: 4 (2 .. 64) */
    double winding_beta; /* a tree cluster whose bounding sphere (radius r) is farther than
                            beta * r from the query counts as one dipole; 0: 2.0
                            (>= 1). Larger is slower and closer to the exact sum; labels are
                            exact either way (see ins_sample_tree_label). */
    int num_threads;     /* OpenMP threads; 0: omp_get_max_threads(). Never changes results. */
} ins_sample_options;

/* ----------------------------------------------------------------- mesh */

/* Labels stay reliable on a mesh whose holes, measured as ins_sample_mesh_report's
 * hole_fraction, span at most this share of the surface; ins_sample_mesh_check refuses
 * more. Measured in sample/README.md ("Open meshes", bench/open_mesh_bench): holes cut into
 * two characters cost about 0.2 points of label agreement per percent of area removed;
 * under this bound, every trial whose holes were disk-like (area removed at most 1.5 times
 * hole_fraction) kept >= 99.85% of the closed mesh's 200K labels, and every trial that
 * removed at most 3% of the area kept >= 99.28%. */
#define INS_SAMPLE_MAX_HOLE_FRACTION 0.01

/* What ins_sample_mesh_inspect finds. Edges are keyed by vertex position, so vertices at
 * the same coordinates (a seam of duplicated vertices) count as one. */
typedef struct ins_sample_mesh_report {
    size_t boundary_edges;    /* edges in one face: holes, open borders */
    size_t nonmanifold_edges; /* edges in three or more faces */
    size_t flipped_edges;     /* edges in two faces that traverse them the same way */
    int watertight;           /* 1 iff all three counts are 0 */
    size_t open_edges;  /* edges whose faces' directions do not cancel (uses one way minus
                           uses the other not 0): the surface's boundary as the winding
                           number sees it. 0 for a watertight mesh, also for closed pieces
                           that touch along an edge (non-manifold, yet labelled exactly) */
    size_t loops;       /* connected pieces of the open edges */
    double area;        /* surface area */
    double boundary_length; /* summed length of the open edges, each times |net| */
    double hole_area;   /* the holes' area as seen from their borders: per loop |1/2 sum of
                           net x_a x x_b| (the area of its flattest spanning patch; every
                           surface bounded by the loop has at least this area), summed */
    double hole_fraction; /* hole_area / (area + hole_area): the holes' share of the surface
                             closed by those patches; 0 when closed, < 1 */
    char first[192];    /* the first offending edge ("edge (17, 42) of face 5 is in 1 face
                           (a hole or open boundary)"), "" when watertight */
} ins_sample_mesh_report;

/* Validates a mesh (every index < num_vertices, no face repeating a vertex, every vertex
 * finite, not empty: else INS_SAMPLE_STATUS_INVALID) and fills *report (overwritten; zeroed
 * on failure). Refuses nothing for being open. vertices: [num_vertices, 3]; faces:
 * [num_faces, 3]. Sorts the vertices and a list of the edges: O((V + F) log F) time, about
 * 16 V + 48 F bytes. */
ins_sample_status ins_sample_mesh_inspect(ins_sample_mesh_report *report, const float *vertices,
                                          size_t num_vertices, const uint32_t *faces,
                                          size_t num_faces);

/* ins_sample_mesh_inspect, then INS_SAMPLE_STATUS_TOO_OPEN when hole_fraction exceeds
 * INS_SAMPLE_MAX_HOLE_FRACTION, with a one-line message that counts the edges and names the
 * first. An open mesh under the bound returns OK: labels by winding number stay reliable
 * (the caller may warn with the report's counts; this library prints nothing). report may
 * be NULL. Callers use it to refuse meshes before training. */
ins_sample_status ins_sample_mesh_check(ins_sample_mesh_report *report, const float *vertices,
                                        size_t num_vertices, const uint32_t *faces,
                                        size_t num_faces);

/* ------------------------------------------------------------------ tree */

/* An AABB tree over a triangle mesh, with per-node data for winding numbers. Opaque. */
typedef struct ins_sample_tree ins_sample_tree;

/* Builds the tree (median splits on the longest axis, leaves of up to 4 triangles) over a
 * copy of the mesh. Validates indices and finiteness (INS_SAMPLE_STATUS_INVALID) but not
 * watertightness: closest points and winding numbers work on any mesh; labels are exact on
 * watertight ones and reliable on ones ins_sample_mesh_check accepts. *out is NULL on
 * failure. */
ins_sample_status ins_sample_tree_build(ins_sample_tree **out, const float *vertices,
                                        size_t num_vertices, const uint32_t *faces,
                                        size_t num_faces);

/* Releases the tree. NULL is a no-op. */
void ins_sample_tree_free(ins_sample_tree *tree);

/* Total surface area and the axis-aligned bounding box of the mesh's vertices. Any of the
 * outputs may be NULL. box_min, box_max: [3]. */
void ins_sample_tree_info(const ins_sample_tree *tree, double *area, float *box_min,
                          float *box_max);

/* For each point: the distance to the nearest point of the surface, and (when `closest`
 * is not NULL) that point. points: [n, 3]; distances: [n]; closest: [n, 3] or NULL.
 * Overwrites the outputs. num_threads 0: OpenMP's default. */
void ins_sample_tree_closest(const ins_sample_tree *tree, float *distances, float *closest,
                             const float *points, size_t n, int num_threads);

/* Generalized winding numbers w(p) = (1 / 4 pi) * sum of the signed solid angles of the
 * triangles seen from p (Jacobson et al. 2013), evaluated hierarchically (after Barill et
 * al. 2018): a cluster farther than beta times its radius counts as one dipole (its summed
 * area vectors at its area centroid), nearer triangles exactly (Van Oosterom and
 * Strackee's formula, in double). For a watertight mesh w is 1 inside and 0 outside (-1
 * inside an inside-out mesh), up to the dipoles' error: 0.06 at most at beta 2 on a sphere
 * of 20K faces (tests/sample checks < 0.1; the dipoles need no closed mesh, and on open
 * ones the error is as small). For an open mesh w is fractional near the holes, about 1/2
 * across the flattest patch that would close them. out: [n] (overwritten); points: [n, 3];
 * beta 0: INS_SAMPLE_DEFAULT_WINDING_BETA; otherwise beta >= 1 (a smaller one aborts);
 * beta = INFINITY gives the exact sum (O(F) per point). */
void ins_sample_tree_winding(const ins_sample_tree *tree, double *out, const float *points,
                             size_t n, double beta, int num_threads);

/* Inside/outside labels: labels[i] = 1 when |w(p_i)| > 1/2, else 0. A point whose
 * hierarchical w is not within 0.2 of an integer is recomputed with the exact sum, so the
 * expansion never decides a label; for a watertight mesh the label is then exact except
 * for points within rounding error (~1e-12 of the size) of the surface, which still get
 * one deterministic answer. On an open mesh a hole is closed, in effect, by the surface
 * where |w| = 1/2 (flat across a flat hole); the recomputations are more (every point near
 * a hole) and so is the time. Uses options->winding_beta and ->num_threads (NULL: defaults).
 * labels: [n] (overwritten); points: [n, 3]. Returns INS_SAMPLE_STATUS_INVALID for a bad
 * option. */
ins_sample_status ins_sample_tree_label(const ins_sample_tree *tree, uint8_t *labels,
                                        const float *points, size_t n,
                                        const ins_sample_options *options);

/* ------------------------------------------------------------ sampling */

/* Poisson-disk points on the surface of a mesh, by sample elimination (Yuksel 2015):
 * candidate_ratio * n points drawn uniformly by area (seeded streams, in parallel), then
 * the candidate with the largest summed weight (1 - d / 2r)^8 over its neighbours within
 * 2r is removed until n remain (sequentially, so the thread count does not matter), with
 * 2r = sqrt(2 A / (sqrt(3) n)) the spacing of n points in a hexagonal packing of the area
 * A: the largest minimum distance n points can have on a plane. Survivors keep the
 * candidates' order, which is random in space.
 * points: [n, 3], caller-allocated, overwritten. *spacing (may be NULL) gets 2r; the
 * minimum distance between the outputs is a large fraction of it (0.67 at the default
 * ratio on a sphere, n = 1e5; tests/sample checks >= 0.5, where n uniform points would
 * give about 0.005).
 * Uses options->seed, ->candidate_ratio, ->num_threads (not ->num_points: n is the count
 * here). The mesh needs no tree and need not be watertight. Memory: at most about 120
 * bytes per candidate. Returns INVALID for a bad mesh, zero area, n == 0 or a bad option. */
ins_sample_status ins_sample_poisson_surface(float *points, size_t n, double *spacing,
                                             const float *vertices, size_t num_vertices,
                                             const uint32_t *faces, size_t num_faces,
                                             const ins_sample_options *options);

typedef enum ins_sample_kind {
    INS_SAMPLE_KIND_SURFACE = 0, /* Poisson-disk surface point plus Gaussian noise */
    INS_SAMPLE_KIND_UNIFORM = 1, /* uniform in the scaled bounding box */
    INS_SAMPLE_KIND_ALL = 2,     /* for ins_sample_iou only: every point */
} ins_sample_kind;

/* One frame's labelled points. The first num_surface points are the surface half, the
 * rest the uniform half; kinds[] says the same per point. */
typedef struct ins_sample_set {
    float *points;   /* [num_points, 3] */
    uint8_t *labels; /* [num_points], 1 inside, 0 outside */
    uint8_t *kinds;  /* [num_points], ins_sample_kind */
    size_t num_points;
    size_t num_surface;
    float sigma;      /* the noise std used */
    float box_min[3]; /* the box of the uniform half (the mesh's, scaled) */
    float box_max[3];
} ins_sample_set;

/* Releases the arrays and zeroes the set; a zeroed set is a no-op. */
void ins_sample_set_free(ins_sample_set *set);

/* SPEC 4's points for one frame: checks the mesh (ins_sample_mesh_check: one with holes
 * past the bound is refused with INS_SAMPLE_STATUS_TOO_OPEN; call it yourself for the
 * counts of a smaller opening, which is accepted), builds a tree, takes N/2 Poisson-disk
 * surface points moved by isotropic Gaussian noise of std sigma, and N - N/2 points
 * uniform in the bounding box scaled by box_scale about its centre, and labels them all.
 * `out` is overwritten (not freed first) and zeroed on failure. Deterministic for a seed,
 * the same bits for any thread count. */
ins_sample_status ins_sample_frame(ins_sample_set *out, const float *vertices, size_t num_vertices,
                                   const uint32_t *faces, size_t num_faces,
                                   const ins_sample_options *options);

/* ---------------------------------------------------------------- metric */

/* SPEC 5: |{g = 1 and h > 0.5}| / |{g = 1 or h > 0.5}| over the points i < n whose
 * kinds[i] == kind (every point for INS_SAMPLE_KIND_ALL; kinds may then be NULL).
 * labels: [n] ground truth 0/1 (any non-zero is 1); probs: [n] predicted probabilities.
 * A NaN probability counts as outside. When the union is empty (nothing inside, nothing
 * predicted inside) the prediction is perfect and the result is 1. */
double ins_sample_iou(const uint8_t *labels, const float *probs, const uint8_t *kinds, size_t n,
                      ins_sample_kind kind);

/* ----------------------------------------------------------------- cache */

/* The cache file of one frame: a little-endian binary file.
 *   offset  size  field
 *   0       8     magic "INSSMPL1"
 *   8       4     u32 header size in bytes (128)
 *   12      4     u32 algorithm version (bumped when the same options give other points)
 *   16      8     u64 hash of the mesh file's bytes (ins_sample_file_hash)
 *   24      8     u64 size of the mesh file in bytes
 *   32      8     u64 num_points N
 *   40      8     u64 num_surface
 *   48      8     u64 seed
 *   56      8     f64 sigma option as given (0: automatic)
 *   64      8     f64 box_scale (after defaults)
 *   72      8     f64 winding_beta (after defaults)
 *   80      4     u32 candidate_ratio (after defaults)
 *   84      4     f32 sigma used
 *   88      24    f32 box_min[3], box_max[3]
 *   112     8     u64 hash of the data section
 *   120     8     zero
 *   128           data: f32 points [N, 3], u8 labels [N], u8 kinds [N]
 * num_threads is not stored: it never changes the points. */

/* A 64-bit hash of the bytes of the file at `path` and its size. Either output may be
 * NULL. IO_ERROR when the file cannot be read. */
ins_sample_status ins_sample_file_hash(const char *path, uint64_t *hash, uint64_t *size);

/* Writes "DATASET_DIR/cache/%06zu-s%llu.samples" (frame, seed) to dst (dst_size bytes with
 * the NUL); INVALID when it does not fit. One file per seed, so training's samples and
 * evaluation's fresh ones (another seed) do not replace each other. */
ins_sample_status ins_sample_cache_path(char *dst, size_t dst_size, const char *dataset_dir,
                                        uint64_t seed, size_t frame);

/* Reads the cache file at `path` into `out` (overwritten; zeroed on failure) if it was made
 * from a mesh file with this hash and size and with these options (after defaults). Returns
 * STALE when the file is absent or made otherwise (the message says which), BAD_FILE when it
 * is truncated or corrupt, IO_ERROR when it cannot be read. */
ins_sample_status ins_sample_cache_read(ins_sample_set *out, const char *path, uint64_t mesh_hash,
                                        uint64_t mesh_size, const ins_sample_options *options);

/* Writes `set` to `path` atomically (a temporary file in the same directory, fsync, rename:
 * a crash leaves the old file or the new one), recording the mesh hash and size and the
 * options. The directory must exist. */
ins_sample_status ins_sample_cache_write(const char *path, const ins_sample_set *set,
                                         uint64_t mesh_hash, uint64_t mesh_size,
                                         const ins_sample_options *options);

/* The frame's points from the cache at `cache_path` when it matches the bytes of
 * `mesh_path` and the options, else made by ins_sample_frame from the mesh given (the mesh
 * read from mesh_path by the caller) and written to the cache, creating the cache file's
 * directory when missing (one level). *regenerated (may be NULL) says which happened. The
 * mesh is checked first either way (ins_sample_mesh_check, into *report, which may be
 * NULL), so a cached frame is refused too once its mesh is past the bound. A stale or
 * corrupt cache file is remade, not reported; other failures (the mesh file or the cache
 * cannot be read or written, holes too large) are returned, and nothing is written.
 * `out` as in ins_sample_frame. */
ins_sample_status ins_sample_cache_frame(ins_sample_set *out, const char *cache_path,
                                         const char *mesh_path, const float *vertices,
                                         size_t num_vertices, const uint32_t *faces,
                                         size_t num_faces, const ins_sample_options *options,
                                         int *regenerated, ins_sample_mesh_report *report);

#ifdef __cplusplus
}
#endif

#endif /* INS_SAMPLE_H */
