/* ins_mesher: marching cubes over a scalar field on a regular grid (see mesher/README.md).
 *
 * The field is given either as an array of samples or as a batched callback. The mesh is
 * the boundary of the region where the field is ABOVE the iso level (occupancy style:
 * inside = value > iso; a sample equal to iso is outside). Triangles are oriented so that
 * their normals (right-hand rule on the vertex order) point from inside to outside, and
 * the enclosed volume of a closed result is positive.
 *
 * Guarantees, for any finite field:
 *   - vertices are shared: each vertex lies on exactly one grid edge (linear interpolation
 *     between the edge's two samples, or bisection with refine_steps) and each grid edge
 *     has at most one vertex, so no two vertices coincide;
 *   - the mesh is a 2-manifold whose boundary lies only on the grid's outer faces: every
 *     interior edge is shared by exactly two triangles, used once in each direction. If
 *     every sample on the grid's outer faces is outside, the mesh is closed (watertight).
 *     Each ambiguous cube face is decided by the asymptotic decider, computed from the
 *     face's four samples alone, so both cubes sharing the face connect it the same way;
 *   - the output is the same bits for any number of threads.
 *
 * Ownership: the library allocates the mesh (ins_mc_mesh); ins_mc_mesh_free releases it.
 * On failure the mesh is left empty (and may still be passed to ins_mc_mesh_free).
 *
 * Errors, two tiers: a programming error (NULL where a pointer is required) aborts with
 * file and line; anything the data or the options can cause returns an ins_mc_status and
 * leaves a one-line message in ins_mc_last_error() (per thread). Nothing here calls exit().
 *
 * Thread-safety: every function may be called from several threads at once on different
 * outputs. Work inside one call runs on OpenMP threads (ins_mc_options.n_threads).
 */
#ifndef INS_MESHER_H
#define INS_MESHER_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    INS_MC_OK = 0,
    INS_MC_ERR_INVALID,  /* a bad grid or option (a dimension < 2, spacing <= 0, ...) */
    INS_MC_ERR_EVAL,     /* the field callback returned nonzero */
    INS_MC_ERR_NUMERIC,  /* a sample (array or callback) is NaN or infinite */
    INS_MC_ERR_NOMEM,
    INS_MC_ERR_TOO_LARGE /* more than 2^32 - 1 vertices or triangles */
} ins_mc_status;

const char *ins_mc_status_str(ins_mc_status s);
/* Message of the last failure in this thread (one line, no newline; "" if none). */
const char *ins_mc_last_error(void);

/* A regular grid of dims[0] x dims[1] x dims[2] samples (x fastest). Sample (i, j, k) is at
 * world position (origin[0] + spacing[0] * i, origin[1] + spacing[1] * j,
 * origin[2] + spacing[2] * k), computed in float exactly like that. */
typedef struct {
    int dims[3];        /* samples per axis, each >= 2 (so at least one cell) */
    float origin[3];    /* world position of sample (0, 0, 0) */
    float spacing[3];   /* distance between neighbouring samples, each > 0 */
} ins_mc_grid;

/* A field evaluated in batches: values[i] = f(points[3 i], points[3 i + 1], points[3 i + 2])
 * for i < n (points [n, 3] in world coordinates). Return 0 on success, nonzero on failure
 * (ins_mc_mesh_field then returns INS_MC_ERR_EVAL). The field must be pointwise: a
 * point's value may not depend on which other points share its batch (results are then
 * independent of batching and threads). Called from the calling thread only, one batch at
 * a time, unless ins_mc_options.eval_concurrent is set. */
typedef int (*ins_mc_eval_fn)(void *ctx, const float *points, int n, float *values);

/* All-zero means defaults. */
typedef struct {
    float iso;            /* level: inside = value > iso (default 0: a logit's p = 0.5) */
    int n_threads;        /* OpenMP threads; 0: OpenMP's default */
    /* Callback only (ins_mc_mesh_field): */
    int refine_steps;     /* bisection steps along each vertex's edge after extraction
                             (0: none, linear interpolation only); ins_mc_mesh_grid
                             refuses a nonzero value (it has no field to refine with) */
    int full_grid;        /* nonzero: evaluate every sample (no coarse-to-fine) */
    int coarse_cells;     /* the coarsest level has at least this many cells on the
                             shortest axis, its spacing a power of two (default 16) */
    int margin;           /* cells added around each straddling cell of a coarse level
                             before subdividing (default 1); not on the step to the finest
                             level, where the closure along the surface takes over */
    int batch;            /* most points per callback call (default 65536) */
    int eval_concurrent;  /* nonzero: the callback may be called from several OpenMP
                             threads at once (on different batches) */
} ins_mc_options;

typedef struct {
    int64_t n_samples;      /* dims[0] * dims[1] * dims[2] */
    int64_t n_evals;        /* grid samples evaluated (callback) or read (array) */
    int64_t n_refine_evals; /* callback evaluations spent by refine_steps */
    int64_t n_cells;        /* cells classified on the finest level */
    int n_levels;           /* levels of the coarse-to-fine search (1: full grid) */
} ins_mc_stats;

typedef struct {
    float *vertices;        /* [n_vertices, 3], world coordinates */
    uint32_t *triangles;    /* [n_triangles, 3], indices into vertices, outward order */
    size_t n_vertices;
    size_t n_triangles;
} ins_mc_mesh;

/* Meshes a sampled field: values [dims[2]][dims[1]][dims[0]] (x fastest). Overwrites *mesh
 * (whose previous contents are not freed). opt and stats may be NULL. */
ins_mc_status ins_mc_mesh_grid(ins_mc_mesh *mesh, const float *values, const ins_mc_grid *grid,
                               const ins_mc_options *opt, ins_mc_stats *stats);

/* Meshes a field given as a callback. By default coarse to fine: the coarsest level is
 * evaluated everywhere; on each finer level (spacing halved) only the children of cells
 * whose corners straddle the iso level, widened by `margin` cells, are evaluated; on the
 * finest level the set is closed along the surface (every cell that shares a crossing edge
 * with a kept cell is kept), so each surface component that the search touches is meshed
 * whole and the mesh is the same as the full grid's wherever no component is missed. A
 * component that lies wholly inside cells whose corners do not straddle the level on the
 * coarse levels (smaller than about the coarse spacing, away from the rest) can be
 * missed; set full_grid for the exhaustive result. Overwrites *mesh. opt, stats may be NULL. */
ins_mc_status ins_mc_mesh_field(ins_mc_mesh *mesh, ins_mc_eval_fn eval, void *ctx,
                                const ins_mc_grid *grid, const ins_mc_options *opt,
                                ins_mc_stats *stats);

/* Frees what the library allocated and zeroes *mesh. NULL or an empty mesh is a no-op. */
void ins_mc_mesh_free(ins_mc_mesh *mesh);

/* ---- mesh checks on any triangle mesh ------------------------------------------------
 * triangles [n_triangles, 3] index vertices [n_vertices, 3]; an index >= n_vertices gives
 * INS_MC_ERR_INVALID (NAN from ins_mc_enclosed_volume). Each call allocates its own
 * scratch (INS_MC_ERR_NOMEM if it cannot). NULL is allowed for an empty array. */

typedef struct {
    int64_t n_edges;                /* distinct undirected edges */
    int64_t n_boundary_edges;       /* used by one triangle */
    int64_t n_nonmanifold_edges;    /* used by three or more */
    int64_t n_misoriented_edges;    /* used by two triangles in the same direction */
    int64_t n_degenerate_triangles; /* with a repeated index */
    int watertight;                 /* 1 iff all four counts above are 0 */
} ins_mc_edge_report;

/* Every edge shared by exactly two triangles, in opposite directions. */
ins_mc_status ins_mc_check_watertight(ins_mc_edge_report *report, const uint32_t *triangles,
                                      size_t n_triangles, size_t n_vertices);

/* Connected components of triangles (two triangles are connected when they share a
 * vertex); vertices that no triangle uses are not counted. */
ins_mc_status ins_mc_count_components(int64_t *n_components, const uint32_t *triangles,
                                      size_t n_triangles, size_t n_vertices);

/* V - E + F, with V the vertices that triangles use and E the distinct undirected edges
 * (2 for a sphere, 0 for a torus, 2 - 2g for a closed surface of genus g). */
ins_mc_status ins_mc_euler_characteristic(int64_t *chi, const uint32_t *triangles,
                                          size_t n_triangles, size_t n_vertices);

/* Signed volume enclosed by a closed mesh (divergence theorem, summed in double):
 * positive when the triangles face outward. */
double ins_mc_enclosed_volume(const float *vertices, size_t n_vertices,
                              const uint32_t *triangles, size_t n_triangles);

#ifdef __cplusplus
}
#endif

#endif /* INS_MESHER_H */
