/* Extraction over blocks of cells, Flying Edges style: classify and count (pass 1, each
 * block on its own), prefix-sum over blocks in block order, emit (pass 2, each block
 * writing only its own output range). No locks, and the output is the same for any
 * number of threads.
 *
 * Shared vertices without a hash map: a vertex belongs to the grid edge it lies on, and
 * the edge to the block that owns the edge's low sample. Pass 1 records, per block and per
 * axis, which owned edges carry a vertex (the block's edge cache, a bitset over local
 * samples with a popcount prefix per 64-bit word); a vertex's index is then the owner
 * block's first vertex plus the rank of its bit. A cell finds the vertex of any of its
 * twelve edges in O(1), whichever block owns it. */
#include "mc_impl.h"
#include "mc_tables.h"

#include <math.h>
#include <omp.h>
#include <string.h>

typedef struct {
    uint64_t edges[MC_EDGE_WORDS];   /* bit ((a * S + lz) * S + ly) * S + lx */
    uint16_t prefix[MC_EDGE_WORDS];  /* set bits in the words before */
    uint32_t n_vertices, n_triangles;
} block_cache;

/* Geometry of one block: its first cell, its cell counts and whether it is the last on
 * each axis (then it also owns the grid's last sample plane). */
typedef struct {
    int b[3];        /* block coordinates */
    int c0[3];       /* first cell (= first sample) */
    int nc[3];       /* cells in the block on each axis (1..MC_B) */
    int last[3];
} block_geom;

typedef struct {
    const mc_extract_in *in;
    int n[3];        /* samples per axis */
    int nb[3];       /* blocks per axis */
    int64_t nb_total;
    int64_t n_list;
    int64_t *map;    /* block linear index -> list position (NULL: identity) */
    block_cache *cache;
} extractor;

static block_geom block_at(const extractor *x, int64_t lin)
{
    block_geom g;
    g.b[0] = (int)(lin % x->nb[0]);
    g.b[1] = (int)((lin / x->nb[0]) % x->nb[1]);
    g.b[2] = (int)(lin / ((int64_t)x->nb[0] * x->nb[1]));
    for (int a = 0; a < 3; a++) {
        g.c0[a] = g.b[a] * MC_B;
        int cells = x->n[a] - 1 - g.c0[a];
        g.nc[a] = cells < MC_B ? cells : MC_B;
        g.last[a] = g.b[a] == x->nb[a] - 1;
    }
    return g;
}

static int64_t list_block(const extractor *x, int64_t pos)
{
    return x->in->blocks ? x->in->blocks[pos] : pos;
}

/* Copies the block's samples minus iso into d[MC_S^3] (local x fastest); samples the store
 * lacks become NaN (no listed cell reads them). Returns 0 when a dense sample is not
 * finite (its global index in *bad). */
static int gather(const extractor *x, const block_geom *g, float *d, int64_t *bad)
{
    const float iso = x->in->iso;
    const int nx = x->n[0], ny = x->n[1];
    for (int lz = 0; lz <= g->nc[2]; lz++)
        for (int ly = 0; ly <= g->nc[1]; ly++) {
            int gz = g->c0[2] + lz, gy = g->c0[1] + ly;
            float *row = d + (lz * MC_S + ly) * MC_S;
            if (x->in->dense) {
                const float *src = x->in->dense + ((int64_t)gz * ny + gy) * nx + g->c0[0];
                for (int lx = 0; lx <= g->nc[0]; lx++) {
                    if (!isfinite(src[lx])) {
                        *bad = ((int64_t)gz * ny + gy) * nx + g->c0[0] + lx;
                        return 0;
                    }
                    row[lx] = src[lx] - iso;
                }
            } else {
                const mc_store *s = x->in->store;
                for (int lx = 0; lx <= g->nc[0]; lx++) {
                    int gx = g->c0[0] + lx;
                    const mc_brick *br = s->bricks[mc_brick_index(s, gx, gy, gz)];
                    int slot = mc_brick_slot(gx, gy, gz);
                    row[lx] = (br && ((br->have[slot >> 6] >> (slot & 63)) & 1))
                                  ? br->v[slot] - iso
                                  : NAN;
                }
            }
        }
    return 1;
}

static inline int cell_listed(const uint64_t *cells, int lx, int ly, int lz)
{
    if (!cells)
        return 1;
    int bit = (lz * MC_B + ly) * MC_B + lx;
    return (cells[bit >> 6] >> (bit & 63)) & 1;
}

/* Does ambiguous face f of the cube with iso-shifted corner values v connect its two
 * inside corners? Asymptotic decider: the bilinear interpolant's saddle is inside iff
 * the product of the inside diagonal exceeds that of the outside one. Computed from the
 * face's own samples, in the face's own frame, so both cubes that share it agree. */
static inline int face_connects(const float v[8], int f)
{
    int a = f >> 1, u = (a + 1) % 3, w = (a + 2) % 3;
    int c00 = (f & 1) << a, c10 = c00 | (1 << u), c01 = c00 | (1 << w), c11 = c10 | (1 << w);
    float p_main = v[c00] * v[c11], p_anti = v[c10] * v[c01];
    return v[c00] > 0 ? p_main > p_anti : p_anti > p_main;
}

/* Table entry of the cell whose corner 0 is d[base], or -1 when it has no surface. */
static inline int cell_entry(const float *d, int base)
{
    float v[8];
    int cs = 0;
    for (int c = 0; c < 8; c++) {
        v[c] = d[base + (c & 1) + ((c >> 1) & 1) * MC_S + ((c >> 2) & 1) * MC_S * MC_S];
        cs |= (v[c] > 0) << c;
    }
    if (cs == 0 || cs == 255)
        return -1;
    int entry = mc_case_first[cs], amb = mc_case_ambiguous[cs];
    for (int f = 0, bit = 0; amb; f++, amb >>= 1)
        if (amb & 1)
            entry += face_connects(v, f) << bit++;
    return entry;
}

static const int axis_step[3] = {1, MC_S, MC_S * MC_S};

/* Pass 1: edge cache and counts of one block. Returns 0 on a non-finite sample. */
static int block_count(const extractor *x, int64_t pos, float *d, int64_t *bad)
{
    block_cache *bc = &x->cache[pos];
    memset(bc, 0, sizeof *bc);
    block_geom g = block_at(x, list_block(x, pos));
    if (!gather(x, &g, d, bad))
        return 0;
    const uint64_t *cells = x->in->cells ? x->in->cells[pos] : NULL;
    if (x->in->dense) { /* nothing to do where every sample is on one side */
        int n_in = 0, total = (g.nc[0] + 1) * (g.nc[1] + 1) * (g.nc[2] + 1);
        for (int lz = 0; lz <= g.nc[2]; lz++)
            for (int ly = 0; ly <= g.nc[1]; ly++)
                for (int lx = 0; lx <= g.nc[0]; lx++)
                    n_in += d[(lz * MC_S + ly) * MC_S + lx] > 0;
        if (n_in == 0 || n_in == total)
            return 1;
    }
    /* Owned samples: the block's cell range, plus the last sample plane on last blocks. */
    int own[3];
    for (int a = 0; a < 3; a++)
        own[a] = g.nc[a] + (g.last[a] ? 1 : 0);
    for (int lz = 0; lz < own[2]; lz++)
        for (int ly = 0; ly < own[1]; ly++)
            for (int lx = 0; lx < own[0]; lx++) {
                int l[3] = {lx, ly, lz}, idx = (lz * MC_S + ly) * MC_S + lx;
                int inside0 = d[idx] > 0;
                for (int a = 0; a < 3; a++) {
                    if (l[a] >= g.nc[a]) /* the edge would leave the grid */
                        continue;
                    if (cells) { /* a cell holding the edge, in this block */
                        int r[3];
                        for (int b = 0; b < 3; b++)
                            r[b] = (b != a && l[b] >= g.nc[b]) ? g.nc[b] - 1 : l[b];
                        if (!cell_listed(cells, r[0], r[1], r[2]))
                            continue;
                    }
                    if (inside0 != (d[idx + axis_step[a]] > 0)) {
                        int bit = a * MC_S * MC_S * MC_S + idx;
                        bc->edges[bit >> 6] |= 1ull << (bit & 63);
                    }
                }
            }
    uint32_t nv = 0;
    for (int w = 0; w < MC_EDGE_WORDS; w++) {
        bc->prefix[w] = (uint16_t)nv;
        nv += (uint32_t)__builtin_popcountll(bc->edges[w]);
    }
    bc->n_vertices = nv;
    uint32_t nt = 0;
    for (int lz = 0; lz < g.nc[2]; lz++)
        for (int ly = 0; ly < g.nc[1]; ly++)
            for (int lx = 0; lx < g.nc[0]; lx++) {
                if (!cell_listed(cells, lx, ly, lz))
                    continue;
                int e = cell_entry(d, (lz * MC_S + ly) * MC_S + lx);
                if (e >= 0)
                    nt += mc_entry_n_triangles[e];
            }
    bc->n_triangles = nt;
    return 1;
}

/* Index of the vertex on edge e of the cell at global cell coordinates c. */
static inline uint32_t edge_vertex(const extractor *x, const uint64_t *vbase, const int c[3],
                                   int e)
{
    int a = mc_edge_axis(e), c0 = mc_edge_corner0(e), p[3], ob[3], l[3];
    for (int b = 0; b < 3; b++) {
        p[b] = c[b] + ((c0 >> b) & 1);
        ob[b] = p[b] / MC_B;
        if (ob[b] >= x->nb[b])
            ob[b] = x->nb[b] - 1;
        l[b] = p[b] - ob[b] * MC_B;
    }
    int64_t lin = ((int64_t)ob[2] * x->nb[1] + ob[1]) * x->nb[0] + ob[0];
    int64_t pos = x->map ? x->map[lin] : lin;
    INS_MC_ASSERT(pos >= 0);
    const block_cache *bc = &x->cache[pos];
    int bit = ((a * MC_S + l[2]) * MC_S + l[1]) * MC_S + l[0];
    uint64_t word = bc->edges[bit >> 6], below = (1ull << (bit & 63)) - 1;
    INS_MC_ASSERT((word >> (bit & 63)) & 1);
    return (uint32_t)(vbase[pos] + bc->prefix[bit >> 6] +
                      (uint64_t)__builtin_popcountll(word & below));
}

/* Pass 2: vertices and triangles of one block. */
static void block_emit(const extractor *x, int64_t pos, float *d, const uint64_t *vbase,
                       const uint64_t *tbase, ins_mc_mesh *mesh, mc_vertex_edge *edges)
{
    const block_cache *bc = &x->cache[pos];
    if (bc->n_vertices == 0 && bc->n_triangles == 0)
        return;
    block_geom g = block_at(x, list_block(x, pos));
    int64_t bad;
    gather(x, &g, d, &bad);
    const ins_mc_grid *grid = x->in->grid;

    uint64_t v = vbase[pos];
    for (int w = 0; w < MC_EDGE_WORDS; w++)
        for (uint64_t word = bc->edges[w]; word; word &= word - 1) {
            int bit = w * 64 + __builtin_ctzll(word);
            int idx = bit % (MC_S * MC_S * MC_S), a = bit / (MC_S * MC_S * MC_S);
            int l[3] = {idx % MC_S, (idx / MC_S) % MC_S, idx / (MC_S * MC_S)};
            float d0 = d[idx], d1 = d[idx + axis_step[a]];
            float t = d0 / (d0 - d1);
            t = t < MC_T_MIN ? MC_T_MIN : t > 1 - MC_T_MIN ? 1 - MC_T_MIN : t;
            float *out = mesh->vertices + 3 * v;
            for (int b = 0; b < 3; b++) {
                int pb = g.c0[b] + l[b];
                out[b] = (b == a) ? (float)((double)grid->origin[b] +
                                            (double)grid->spacing[b] * ((double)pb + t))
                                  : mc_grid_coord(grid, b, pb);
            }
            if (edges) {
                mc_vertex_edge *ve = &edges[v];
                for (int b = 0; b < 3; b++)
                    ve->p[b] = g.c0[b] + l[b];
                ve->axis = a;
                ve->d0 = d0;
                ve->d1 = d1;
            }
            v++;
        }
    INS_MC_ASSERT(v == vbase[pos] + bc->n_vertices);

    const uint64_t *cells = x->in->cells ? x->in->cells[pos] : NULL;
    uint32_t *tri = mesh->triangles + 3 * tbase[pos];
    for (int lz = 0; lz < g.nc[2]; lz++)
        for (int ly = 0; ly < g.nc[1]; ly++)
            for (int lx = 0; lx < g.nc[0]; lx++) {
                if (!cell_listed(cells, lx, ly, lz))
                    continue;
                int e = cell_entry(d, (lz * MC_S + ly) * MC_S + lx);
                if (e < 0)
                    continue;
                int c[3] = {g.c0[0] + lx, g.c0[1] + ly, g.c0[2] + lz};
                const uint8_t *te = mc_entry_triangles[e];
                for (int k = 0; k < 3 * mc_entry_n_triangles[e]; k++)
                    *tri++ = edge_vertex(x, vbase, c, te[k]);
            }
    INS_MC_ASSERT(tri == mesh->triangles + 3 * (tbase[pos] + bc->n_triangles));
}

/* The output arrays for nv vertices and ntri triangles (and each vertex's edge record when
 * edges is not NULL); both paths emit into them after their prefix sums. */
ins_mc_status mc_alloc_mesh(ins_mc_mesh *mesh, mc_vertex_edge **edges, uint64_t nv, uint64_t ntri)
{
    if (nv > UINT32_MAX || ntri > UINT32_MAX)
        return mc_fail(INS_MC_ERR_TOO_LARGE, "%llu vertices, %llu triangles: more than 2^32 - 1",
                       (unsigned long long)nv, (unsigned long long)ntri);
    mesh->n_vertices = (size_t)nv;
    mesh->n_triangles = (size_t)ntri;
    mesh->vertices = malloc(sizeof(float) * 3 * (nv ? nv : 1));
    mesh->triangles = malloc(sizeof(uint32_t) * 3 * (ntri ? ntri : 1));
    if (edges) *edges = malloc(sizeof(mc_vertex_edge) * (nv ? nv : 1));
    if (!mesh->vertices || !mesh->triangles || (edges && !*edges))
        return mc_fail(INS_MC_ERR_NOMEM, "out of memory for %llu vertices, %llu triangles",
                       (unsigned long long)nv, (unsigned long long)ntri);
    return INS_MC_OK;
}

ins_mc_status mc_extract(ins_mc_mesh *mesh, mc_vertex_edge **edges_out, const mc_extract_in *in,
                         int64_t *n_cells)
{
    if (in->dense && !in->blocks && !in->cells && !in->block_path) {
        int not_finite = 0;
        ins_mc_status st = mc_extract_dense(mesh, edges_out, in, n_cells, &not_finite);
        if (!not_finite)
            return st;
    }
    memset(mesh, 0, sizeof *mesh);
    if (edges_out)
        *edges_out = NULL;
    extractor x = {.in = in};
    for (int a = 0; a < 3; a++) {
        x.n[a] = in->grid->dims[a];
        x.nb[a] = mc_blocks_along(x.n[a]);
    }
    x.nb_total = (int64_t)x.nb[0] * x.nb[1] * x.nb[2];
    x.n_list = in->blocks ? in->n_blocks : x.nb_total;
    int nt = in->n_threads > 0 ? in->n_threads : omp_get_max_threads();

    ins_mc_status st = INS_MC_OK;
    uint64_t *vbase = NULL, *tbase = NULL;
    int64_t *bad = NULL;
    x.cache = malloc(sizeof(block_cache) * (size_t)(x.n_list > 0 ? x.n_list : 1));
    vbase = malloc(sizeof(uint64_t) * (size_t)(x.n_list + 1));
    tbase = malloc(sizeof(uint64_t) * (size_t)(x.n_list + 1));
    bad = malloc(sizeof(int64_t) * (size_t)(x.n_list > 0 ? x.n_list : 1));
    if (in->blocks)
        x.map = malloc(sizeof(int64_t) * (size_t)x.nb_total);
    if (!x.cache || !vbase || !tbase || !bad || (in->blocks && !x.map)) {
        st = mc_fail(INS_MC_ERR_NOMEM, "out of memory for %lld blocks", (long long)x.n_list);
        goto done;
    }
    if (x.map) {
        for (int64_t i = 0; i < x.nb_total; i++)
            x.map[i] = -1;
        for (int64_t i = 0; i < x.n_list; i++)
            x.map[in->blocks[i]] = i;
    }

    /* Pass 1: classify and count. */
#pragma omp parallel num_threads(nt)
    {
        float d[MC_S * MC_S * MC_S];
#pragma omp for schedule(dynamic, 8)
        for (int64_t i = 0; i < x.n_list; i++) {
            int64_t where = -1;
            bad[i] = block_count(&x, i, d, &where) ? -1 : where;
        }
    }
    for (int64_t i = 0; i < x.n_list; i++)
        if (bad[i] >= 0) {
            int64_t s = bad[i], gx = s % x.n[0], gy = (s / x.n[0]) % x.n[1];
            int64_t gz = s / ((int64_t)x.n[0] * x.n[1]);
            st = mc_fail(INS_MC_ERR_NUMERIC, "sample (%lld, %lld, %lld) is not finite",
                         (long long)gx, (long long)gy, (long long)gz);
            goto done;
        }

    /* Prefix sums, in block order. */
    vbase[0] = tbase[0] = 0;
    for (int64_t i = 0; i < x.n_list; i++) {
        vbase[i + 1] = vbase[i] + x.cache[i].n_vertices;
        tbase[i + 1] = tbase[i] + x.cache[i].n_triangles;
    }
    uint64_t nv = vbase[x.n_list], ntri = tbase[x.n_list];
    if ((st = mc_alloc_mesh(mesh, edges_out, nv, ntri))) goto done;
    mc_vertex_edge *edges = edges_out ? *edges_out : NULL;

    /* Pass 2: emit. */
#pragma omp parallel num_threads(nt)
    {
        float d[MC_S * MC_S * MC_S];
#pragma omp for schedule(dynamic, 8)
        for (int64_t i = 0; i < x.n_list; i++)
            block_emit(&x, i, d, vbase, tbase, mesh, edges);
    }
    if (n_cells) {
        int64_t cells = 0;
        if (in->cells) {
            for (int64_t i = 0; i < x.n_list; i++)
                for (int w = 0; w < MC_CELL_WORDS; w++)
                    cells += __builtin_popcountll(in->cells[i][w]);
        } else {
            cells = (int64_t)(x.n[0] - 1) * (x.n[1] - 1) * (x.n[2] - 1);
        }
        *n_cells = cells;
    }

done:
    if (st != INS_MC_OK) {
        ins_mc_mesh_free(mesh);
        if (edges_out) {
            free(*edges_out);
            *edges_out = NULL;
        }
    }
    free(x.cache);
    free(x.map);
    free(vbase);
    free(tbase);
    free(bad);
    return st;
}
