/* Private layouts of ins_mesher: cube numbering, blocks, the sparse sample store. */
#ifndef INS_MC_IMPL_H
#define INS_MC_IMPL_H

#include "ins_mesher.h"

#include <stdio.h>
#include <stdlib.h>

/* Contract checks (programming errors): abort with file and line, also in Release. */
#define INS_MC_ASSERT(cond)                                                             \
    do {                                                                                \
        if (!(cond)) {                                                                  \
            fprintf(stderr, "%s:%d: ins_mesher: assertion failed: %s\n", __FILE__,      \
                    __LINE__, #cond);                                                   \
            abort();                                                                    \
        }                                                                               \
    } while (0)

/* ---- one cube ------------------------------------------------------------------------
 * Corner c (0..7) is at (c & 1, (c >> 1) & 1, (c >> 2) & 1): bit a of c is the offset
 * along axis a. Bit c of a case index is set when corner c is inside (value > iso).
 * Edge e (0..11) runs along axis a = e / 4 from the corner with bit a clear; the two other
 * axes, in increasing order, give bits 0 and 1 of e % 4 (x edges: y + 2z; y edges:
 * x + 2z; z edges: x + 2y). Face f (0..5) is the face normal to axis f / 2 on side f % 2
 * (0: low, 1: high). These are the conventions of mc_tables.h (mc_gen_tables.c). */

static inline int mc_edge_axis(int e) { return e >> 2; }

/* The corner at the low end of edge e. */
static inline int mc_edge_corner0(int e)
{
    int a = e >> 2, lo = (a == 0) ? 1 : 0, hi = (a == 2) ? 1 : 2;
    return ((e & 1) << lo) | (((e >> 1) & 1) << hi);
}

/* The edge from corner c along axis a (bit a of c is ignored). */
static inline int mc_edge_of(int c, int a)
{
    int lo = (a == 0) ? 1 : 0, hi = (a == 2) ? 1 : 2;
    return 4 * a + ((c >> lo) & 1) + 2 * ((c >> hi) & 1);
}

/* ---- blocks ---------------------------------------------------------------------------
 * The grid's cells are cut into blocks of MC_B^3 cells, the unit of parallel work, of
 * memory and of output order. A block owns the samples in its cell range (the last block
 * on an axis also owns the grid's last sample plane) and the grid edges that start at
 * them; its edge cache is a bitset over MC_S^3 local samples times 3 axes. */
#define MC_B 8
#define MC_S (MC_B + 1)
#define MC_EDGE_BITS (3 * MC_S * MC_S * MC_S)
#define MC_EDGE_WORDS ((MC_EDGE_BITS + 63) / 64)
#define MC_CELL_WORDS (MC_B * MC_B * MC_B / 64)

/* Vertices are kept at least this far (in edge lengths) from the samples, so that two
 * vertices never coincide even where samples equal the iso level. */
#define MC_T_MIN 1e-3f

/* Per-vertex record kept for refinement: the edge's low sample and axis, and the
 * iso-shifted values at both ends. */
typedef struct {
    int32_t p[3];
    int32_t axis;
    float d0, d1;
} mc_vertex_edge;

/* Sparse samples: bricks of MC_B^3 samples, allocated when first touched. */
typedef struct {
    float v[MC_B * MC_B * MC_B];
    uint64_t have[MC_CELL_WORDS]; /* evaluated (or queued for evaluation) */
} mc_brick;

typedef struct {
    int nb[3];       /* bricks per axis: ceil(samples / MC_B) */
    mc_brick **bricks;
} mc_store;

static inline int64_t mc_brick_index(const mc_store *s, int i, int j, int k)
{
    return ((int64_t)(k / MC_B) * s->nb[1] + j / MC_B) * s->nb[0] + i / MC_B;
}

static inline int mc_brick_slot(int i, int j, int k)
{
    return ((k % MC_B) * MC_B + j % MC_B) * MC_B + i % MC_B;
}

/* What mc_extract meshes: a list of blocks (ascending linear block index) with the cells
 * to classify in each, and where the samples come from. */
typedef struct {
    const ins_mc_grid *grid;
    float iso;
    int n_threads;
    const float *dense;           /* [nz][ny][nx] samples, or NULL to read `store` */
    const mc_store *store;
    int64_t n_blocks;             /* listed blocks */
    const int64_t *blocks;        /* [n_blocks] linear block indices; NULL: every block */
    const uint64_t *const *cells; /* [n_blocks] masks of MC_CELL_WORDS words of cells to
                                     classify (local x fastest); NULL: all cells */
    int keep_edges;               /* fill *edges ([n_vertices]) for refinement */
    int block_path;               /* nonzero: the block path even for a dense grid (the
                                     reference the tests hold the fast path to) */
} mc_extract_in;

/* Classify, count, prefix-sum, emit. Fills *mesh (library-allocated); with keep_edges
 * also *edges (malloc'd, caller frees). Requires, for the sparse case, that every cell
 * sharing a crossing edge with a listed cell is listed (mc_field.c closes the set). */
ins_mc_status mc_extract(ins_mc_mesh *mesh, mc_vertex_edge **edges, const mc_extract_in *in,
                         int64_t *n_cells);

/* mc_extract's path for a dense grid with every cell listed (mc_extract_dense.c): the
 * same mesh, bit for bit. Sets *not_finite (and returns INS_MC_OK, mesh empty) when a
 * sample is not finite, so that the block path can name the first one. */
/* Checks the counts fit 32-bit indices and allocates the mesh's arrays (and edge records). */
ins_mc_status mc_alloc_mesh(ins_mc_mesh *mesh, mc_vertex_edge **edges, uint64_t nv, uint64_t ntri);
ins_mc_status mc_extract_dense(ins_mc_mesh *mesh, mc_vertex_edge **edges,
                               const mc_extract_in *in, int64_t *n_cells, int *not_finite);

/* Blocks per axis for a grid: ceil(cells / MC_B). */
static inline int mc_blocks_along(int samples) { return (samples - 1 + MC_B - 1) / MC_B; }

/* Sets the thread's message and returns s. */
ins_mc_status mc_fail(ins_mc_status s, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Checks a grid (user error if bad). */
ins_mc_status mc_check_grid(const ins_mc_grid *grid);

/* The options with defaults filled in (opt may be NULL). */
ins_mc_options mc_options_resolve(const ins_mc_options *opt);

static inline float mc_grid_coord(const ins_mc_grid *g, int axis, int i)
{
    return g->origin[axis] + g->spacing[axis] * (float)i;
}

#endif /* INS_MC_IMPL_H */
