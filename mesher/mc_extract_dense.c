/* The dense fast path of mc_extract (a full sample array, every cell listed): the same
 * blocks, edge caches, vertex order and triangle order as the block path in mc_extract.c,
 * so the mesh is the same bits, but the grid is read once, in order, into a sign bitmap
 * (one bit per sample: value - iso > 0), and everything that decides which cells and
 * edges carry surface works on that bitmap, a 9-bit row of a block at a time. Floats are
 * read again only where they are needed, while they are still in cache: at the two ends
 * of each crossing edge (its t) and at the corners of a cell whose case has an ambiguous
 * face (the decider).
 *
 *   passes 0 and 1, per slab of blocks (MC_B planes of samples), slabs in parallel:
 *     the slab's sign planes (also checking that samples are finite), then per row of
 *     blocks, the blocks whose samples are all on one side (from the OR and AND of its
 *     bitmap rows, 64 samples at a time), and per other block, from its 9 x 9 sign rows:
 *     owned crossing edges (the edge cache), their popcount prefix, their t, and the
 *     triangle count of its cells with surface (found 8 cells at a time: a cell has
 *     surface unless its 8 corners agree);
 *   prefix sums over blocks in block order;
 *   pass 2, per block: vertices of its owned edges (cache bit order, from their t), a
 *     local table from each edge the block's cells use to its vertex index (the edges on
 *     the block's high faces belong to neighbours and are looked up in their caches),
 *     then the triangles, cell by cell, through that table. */
#include "mc_impl.h"
#include "mc_tables.h"

#include <math.h>
#include <omp.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#define S3 (MC_S * MC_S * MC_S)

typedef struct {
    uint64_t edges[MC_EDGE_WORDS];  /* bit (a * S3 + (lz * S + ly) * S + lx) */
    uint16_t prefix[MC_EDGE_WORDS]; /* set bits in the words before */
    uint32_t n_vertices, n_triangles;
    int mixed; /* 0: every sample on one side; edges and prefix are then not set */
    int t_list;     /* the t of its vertices, in cache bit order: lists[t_list].t + t_off */
    uint32_t t_off;
} dense_block;

/* The t values that one thread's pass 1 computed, block after block. */
typedef struct {
    float *t;
    size_t n, cap;
    int failed; /* out of memory, or more than 2^32 - 1 */
} t_list;

typedef struct {
    const mc_extract_in *in;
    const float *v;
    int n[3], nb[3];
    int64_t nb_total;
    int64_t step[3];   /* sample index step along each axis */
    int words;         /* bitmap words per row of x */
    uint64_t *sign;    /* [n[2] * n[1] * words]: bit x of row (y, z): sample - iso > 0 */
    dense_block *blk;  /* [nb_total] */
    int edge_off[12];  /* cache bit of cell edge e, relative to the cell's corner 0 */
    t_list *lists;     /* [threads] */
} dense_x;

/* Where pass 1 reads sign rows: the bitmap, but plane z_top (the next slab's first, which
 * another thread may be writing) from a private copy `top` (NULL: none). */
typedef struct {
    const uint64_t *top;
    int z_top;
} sign_view;

typedef struct {
    int c0[3], nc[3], own[3], last[3];
} geom;

/* Without -mpopcnt, __builtin_popcountll is a library call; this is inline. */
static inline int pop64(uint64_t w)
{
    w = w - ((w >> 1) & 0x5555555555555555ull);
    w = (w & 0x3333333333333333ull) + ((w >> 2) & 0x3333333333333333ull);
    w = (w + (w >> 4)) & 0x0f0f0f0f0f0f0f0full;
    return (int)((w * 0x0101010101010101ull) >> 56);
}

static geom geom_of(const dense_x *x, int64_t lin)
{
    geom g;
    int b[3] = {(int)(lin % x->nb[0]), (int)((lin / x->nb[0]) % x->nb[1]),
                (int)(lin / ((int64_t)x->nb[0] * x->nb[1]))};
    for (int a = 0; a < 3; a++) {
        g.c0[a] = b[a] * MC_B;
        int cells = x->n[a] - 1 - g.c0[a];
        g.nc[a] = cells < MC_B ? cells : MC_B;
        g.last[a] = b[a] == x->nb[a] - 1;
        g.own[a] = g.nc[a] + g.last[a];
    }
    return g;
}

/* Sign bits of one row of x; 0 if a sample is not finite. */
static int sign_row(const float *src, int nx, float iso, uint64_t *out, int words)
{
    int finite = 1;
    for (int w = 0; w < words; w++) {
        const float *p = src + 64 * w;
        int m = nx - 64 * w < 64 ? nx - 64 * w : 64, i = 0;
        uint64_t bits = 0;
#if defined(__SSE2__)
        const __m128 viso = _mm_set1_ps(iso), zero = _mm_setzero_ps();
        __m128 acc = zero; /* stays 0 unless a sample is infinite or NaN (x * 0 is NaN) */
        for (; i + 4 <= m; i += 4) {
            __m128 s = _mm_loadu_ps(p + i);
            bits |= (uint64_t)_mm_movemask_ps(_mm_cmpgt_ps(_mm_sub_ps(s, viso), zero)) << i;
            acc = _mm_add_ps(acc, _mm_mul_ps(s, zero));
        }
        if (_mm_movemask_ps(_mm_cmpunord_ps(acc, acc)))
            finite = 0;
#endif
        for (; i < m; i++) {
            finite &= isfinite(p[i]) != 0;
            bits |= (uint64_t)(p[i] - iso > 0) << i;
        }
        out[w] = bits;
    }
    return finite;
}

/* Bits x0 .. x0 + width - 1 (width <= 9) of a row of bitmap words. */
static inline uint32_t word_bits(const uint64_t *w, int x0, int width)
{
    int s = x0 & 63;
    uint64_t b = w[x0 >> 6] >> s;
    if (s + width > 64)
        b |= w[(x0 >> 6) + 1] << (64 - s);
    return (uint32_t)b & ((1u << width) - 1);
}

static inline const uint64_t *sign_row_at(const dense_x *x, const sign_view *sv, int y, int z)
{
    if (sv && sv->top && z == sv->z_top)
        return sv->top + (int64_t)y * x->words;
    return x->sign + ((int64_t)z * x->n[1] + y) * x->words;
}

/* The block's sign rows, rows[lz][ly] (bit lx). Returns 0 if all samples are on one side. */
static int load_rows(const dense_x *x, const sign_view *sv, const geom *g,
                     uint32_t rows[MC_S][MC_S])
{
    const int width = g->nc[0] + 1;
    const uint32_t full = (1u << width) - 1;
    uint32_t any = 0, all = full;
    for (int lz = 0; lz <= g->nc[2]; lz++)
        for (int ly = 0; ly <= g->nc[1]; ly++) {
            const uint64_t *s = sign_row_at(x, sv, g->c0[1] + ly, g->c0[2] + lz);
            uint32_t r = word_bits(s, g->c0[0], width);
            rows[lz][ly] = r;
            any |= r;
            all &= r;
        }
    return any != 0 && all != full;
}

static inline void put_bits(uint64_t *w, int bit, uint32_t bits)
{
    int s = bit & 63;
    w[bit >> 6] |= (uint64_t)bits << s;
    if (s > 64 - MC_S)
        w[(bit >> 6) + 1] |= (uint64_t)bits >> (64 - s);
}

/* Bit lx of the result: cell (lx, ly, lz) has corners on both sides. */
static inline uint32_t cells_with_surface(uint32_t rows[MC_S][MC_S], int ly, int lz, uint32_t mask)
{
    uint32_t a = rows[lz][ly], b = rows[lz][ly + 1], c = rows[lz + 1][ly], d = rows[lz + 1][ly + 1];
    uint32_t any = a | b | c | d, all = a & b & c & d;
    return (any | (any >> 1)) & ~(all & (all >> 1)) & mask;
}

static inline int cell_case(uint32_t rows[MC_S][MC_S], int lx, int ly, int lz)
{
    return (int)(((rows[lz][ly] >> lx) & 3) | (((rows[lz][ly + 1] >> lx) & 3) << 2) |
                 (((rows[lz + 1][ly] >> lx) & 3) << 4) |
                 (((rows[lz + 1][ly + 1] >> lx) & 3) << 6));
}

/* As face_connects in mc_extract.c (the same arithmetic, so the same decisions). */
static inline int face_connects(const float v[8], int f)
{
    int a = f >> 1, u = (a + 1) % 3, w = (a + 2) % 3;
    int c00 = (f & 1) << a, c10 = c00 | (1 << u), c01 = c00 | (1 << w), c11 = c10 | (1 << w);
    float p_main = v[c00] * v[c11], p_anti = v[c10] * v[c01];
    return v[c00] > 0 ? p_main > p_anti : p_anti > p_main;
}

/* Table entry of case cs for the cell at global (gx, gy, gz); the samples are read only
 * when the case has an ambiguous face. */
static inline int cell_entry(const dense_x *x, int cs, int gx, int gy, int gz)
{
    int entry = mc_case_first[cs], amb = mc_case_ambiguous[cs];
    if (amb) {
        const float *p = x->v + (gz * x->step[2] + gy * x->step[1] + gx);
        const float iso = x->in->iso;
        float v[8];
        for (int c = 0; c < 8; c++)
            v[c] = p[(c & 1) + ((c >> 1) & 1) * x->step[1] + ((c >> 2) & 1) * x->step[2]] - iso;
        for (int f = 0, bit = 0; amb; f++, amb >>= 1)
            if (amb & 1)
                entry += face_connects(v, f) << bit++;
    }
    return entry;
}

/* Room for cap values (the list keeps its values when this fails). */
static int t_list_reserve(t_list *l, size_t cap)
{
    float *t = cap <= UINT32_MAX ? realloc(l->t, sizeof(float) * cap) : NULL;
    if (!t) {
        l->failed = 1;
        return 0;
    }
    l->t = t;
    l->cap = cap;
    return 1;
}

/* The t of each owned vertex of the block, in cache bit order, onto list `id`, while the
 * slab's samples are still in cache (pass 2 would miss on them). */
static void block_t(const dense_x *x, dense_block *bc, const geom *g, int id)
{
    t_list *l = &x->lists[id];
    bc->t_list = id;
    bc->t_off = (uint32_t)l->n;
    if (l->failed || (l->n + bc->n_vertices > l->cap &&
                      !t_list_reserve(l, 2 * (l->n + bc->n_vertices))))
        return;
    const float iso = x->in->iso;
    float *out = l->t + l->n;
    for (int w = 0; w < MC_EDGE_WORDS; w++)
        for (uint64_t word = bc->edges[w]; word; word &= word - 1) {
            int bit = w * 64 + __builtin_ctzll(word);
            int idx = bit % S3, a = bit / S3;
            int l3[3] = {idx % MC_S, (idx / MC_S) % MC_S, idx / (MC_S * MC_S)};
            const float *s = x->v + ((g->c0[2] + l3[2]) * x->step[2] +
                                     (g->c0[1] + l3[1]) * x->step[1] + g->c0[0] + l3[0]);
            float d0 = s[0] - iso, d1 = s[x->step[a]] - iso;
            float t = d0 / (d0 - d1);
            *out++ = t < MC_T_MIN ? MC_T_MIN : t > 1 - MC_T_MIN ? 1 - MC_T_MIN : t;
        }
    l->n += bc->n_vertices;
}

/* Pass 1 for one block. */
static void block_count(const dense_x *x, const sign_view *sv, int64_t lin, int list_id)
{
    dense_block *bc = &x->blk[lin];
    geom g = geom_of(x, lin);
    uint32_t rows[MC_S][MC_S];
    bc->n_vertices = bc->n_triangles = 0;
    bc->mixed = load_rows(x, sv, &g, rows);
    if (!bc->mixed)
        return;
    memset(bc->edges, 0, sizeof bc->edges);
    const uint32_t cell_mask = (1u << g.nc[0]) - 1, own_mask = (1u << g.own[0]) - 1;
    for (int lz = 0; lz < g.own[2]; lz++)
        for (int ly = 0; ly < g.own[1]; ly++) {
            uint32_t r = rows[lz][ly];
            int base = (lz * MC_S + ly) * MC_S;
            put_bits(bc->edges, base, (r ^ (r >> 1)) & cell_mask);
            if (ly < g.nc[1])
                put_bits(bc->edges, S3 + base, (r ^ rows[lz][ly + 1]) & own_mask);
            if (lz < g.nc[2])
                put_bits(bc->edges, 2 * S3 + base, (r ^ rows[lz + 1][ly]) & own_mask);
        }
    uint32_t nv = 0;
    for (int w = 0; w < MC_EDGE_WORDS; w++) {
        bc->prefix[w] = (uint16_t)nv;
        nv += (uint32_t)pop64(bc->edges[w]);
    }
    bc->n_vertices = nv;
    block_t(x, bc, &g, list_id);
    uint32_t nt = 0;
    for (int lz = 0; lz < g.nc[2]; lz++)
        for (int ly = 0; ly < g.nc[1]; ly++)
            for (uint32_t act = cells_with_surface(rows, ly, lz, cell_mask); act; act &= act - 1) {
                int lx = __builtin_ctz(act);
                int e = cell_entry(x, cell_case(rows, lx, ly, lz), g.c0[0] + lx, g.c0[1] + ly,
                                   g.c0[2] + lz);
                nt += mc_entry_n_triangles[e];
            }
    bc->n_triangles = nt;
}

/* Pass 1 for the row of blocks (by, bz). Most blocks have all samples on one side; the OR
 * and AND of the 9 x 9 bitmap rows that the row of blocks spans tell them apart 64 samples
 * at a time, so only the others load their rows. scratch: 2 * words. */
static void block_row_count(const dense_x *x, const sign_view *sv, int by, int bz,
                            uint64_t *scratch, int list_id)
{
    const int W = x->words;
    const int64_t lin0 = ((int64_t)bz * x->nb[1] + by) * x->nb[0];
    const geom g = geom_of(x, lin0);
    uint64_t *any = scratch, *all = scratch + W;
    for (int w = 0; w < W; w++) {
        any[w] = 0;
        all[w] = ~0ull;
    }
    for (int lz = 0; lz <= g.nc[2]; lz++)
        for (int ly = 0; ly <= g.nc[1]; ly++) {
            const uint64_t *s = sign_row_at(x, sv, g.c0[1] + ly, g.c0[2] + lz);
            for (int w = 0; w < W; w++) {
                any[w] |= s[w];
                all[w] &= s[w];
            }
        }
    for (int bx = 0; bx < x->nb[0]; bx++) {
        int x0 = bx * MC_B, cells = x->n[0] - 1 - x0, width = (cells < MC_B ? cells : MC_B) + 1;
        if (word_bits(any, x0, width) == 0 || word_bits(all, x0, width) == (1u << width) - 1) {
            dense_block *bc = &x->blk[lin0 + bx];
            bc->n_vertices = bc->n_triangles = 0;
            bc->mixed = 0;
        } else {
            block_count(x, sv, lin0 + bx, list_id);
        }
    }
}

/* Index of the vertex on the edge from global sample p along axis a, in its owner's cache. */
static uint32_t vertex_at(const dense_x *x, const uint64_t *vbase, const int p[3], int a)
{
    int ob[3], l[3];
    for (int b = 0; b < 3; b++) {
        ob[b] = p[b] / MC_B;
        if (ob[b] >= x->nb[b])
            ob[b] = x->nb[b] - 1;
        l[b] = p[b] - ob[b] * MC_B;
    }
    int64_t lin = ((int64_t)ob[2] * x->nb[1] + ob[1]) * x->nb[0] + ob[0];
    const dense_block *bc = &x->blk[lin];
    INS_MC_ASSERT(bc->mixed);
    int bit = a * S3 + (l[2] * MC_S + l[1]) * MC_S + l[0];
    uint64_t word = bc->edges[bit >> 6];
    INS_MC_ASSERT((word >> (bit & 63)) & 1);
    return (uint32_t)(vbase[lin] + bc->prefix[bit >> 6] +
                      (uint64_t)pop64(word & ((1ull << (bit & 63)) - 1)));
}

/* Fills local[] for the crossing edges in `bits` (bit lx) of row (ly, lz) on axis a, which
 * neighbouring blocks own. Those with lx < own[0] have one owner, the one at lx = MC_B
 * another; each owner holds its share as consecutive bits of one cache row, so one rank
 * per owner gives all their indices. */
static void halo_row(const dense_x *x, const geom *g, const uint64_t *vbase, uint32_t *local,
                     int a, int ly, int lz, uint32_t bits)
{
    const uint32_t own_mask = (1u << g->own[0]) - 1;
    for (int part = 0; part < 2; part++) {
        uint32_t b = part ? bits & ~own_mask : bits & own_mask;
        if (!b)
            continue;
        int p[3] = {g->c0[0] + __builtin_ctz(b), g->c0[1] + ly, g->c0[2] + lz};
        uint32_t v = vertex_at(x, vbase, p, a);
        for (; b; b &= b - 1)
            local[a * S3 + (lz * MC_S + ly) * MC_S + __builtin_ctz(b)] = v++;
    }
}

/* Pass 2 for one block; local[] is scratch of MC_EDGE_BITS entries. */
static void block_emit(const dense_x *x, int64_t lin, const uint64_t *vbase, const uint64_t *tbase,
                       ins_mc_mesh *mesh, mc_vertex_edge *edges, uint32_t *local)
{
    const dense_block *bc = &x->blk[lin];
    if (bc->n_vertices == 0 && bc->n_triangles == 0)
        return;
    geom g = geom_of(x, lin);
    uint32_t rows[MC_S][MC_S];
    load_rows(x, NULL, &g, rows);
    const ins_mc_grid *grid = x->in->grid;
    const float *tv = x->lists[bc->t_list].t + bc->t_off;
    const float iso = x->in->iso;

    /* Owned vertices, in cache bit order. */
    uint64_t v = vbase[lin];
    for (int w = 0; w < MC_EDGE_WORDS; w++)
        for (uint64_t word = bc->edges[w]; word; word &= word - 1) {
            int bit = w * 64 + __builtin_ctzll(word);
            int idx = bit % S3, a = bit / S3;
            int l[3] = {idx % MC_S, (idx / MC_S) % MC_S, idx / (MC_S * MC_S)}, p[3];
            for (int b = 0; b < 3; b++)
                p[b] = g.c0[b] + l[b];
            float t = *tv++;
            float *out = mesh->vertices + 3 * v;
            for (int b = 0; b < 3; b++)
                out[b] = (b == a) ? (float)((double)grid->origin[b] +
                                            (double)grid->spacing[b] * ((double)p[b] + t))
                                  : mc_grid_coord(grid, b, p[b]);
            if (edges) {
                const float *s = x->v + (p[2] * x->step[2] + p[1] * x->step[1] + p[0]);
                mc_vertex_edge *ve = &edges[v];
                for (int b = 0; b < 3; b++)
                    ve->p[b] = p[b];
                ve->axis = a;
                ve->d0 = s[0] - iso;
                ve->d1 = s[x->step[a]] - iso;
            }
            local[bit] = (uint32_t)v++;
        }
    INS_MC_ASSERT(v == vbase[lin] + bc->n_vertices);

    /* Crossing edges on the block's high faces that its cells use and neighbours own. */
    const uint32_t cell_mask = (1u << g.nc[0]) - 1, full = (1u << (g.nc[0] + 1)) - 1;
    const uint32_t own_mask = (1u << g.own[0]) - 1;
    for (int lz = 0; lz <= g.nc[2]; lz++)
        for (int ly = 0; ly <= g.nc[1]; ly++) {
            uint32_t r = rows[lz][ly];
            int owned_yz = ly < g.own[1] && lz < g.own[2];
            if (!owned_yz)
                halo_row(x, &g, vbase, local, 0, ly, lz, (r ^ (r >> 1)) & cell_mask);
            if (ly < g.nc[1])
                halo_row(x, &g, vbase, local, 1, ly, lz,
                         (r ^ rows[lz][ly + 1]) & (lz < g.own[2] ? full & ~own_mask : full));
            if (lz < g.nc[2])
                halo_row(x, &g, vbase, local, 2, ly, lz,
                         (r ^ rows[lz + 1][ly]) & (ly < g.own[1] ? full & ~own_mask : full));
        }

    uint32_t *tri = mesh->triangles + 3 * tbase[lin];
    for (int lz = 0; lz < g.nc[2]; lz++)
        for (int ly = 0; ly < g.nc[1]; ly++)
            for (uint32_t act = cells_with_surface(rows, ly, lz, cell_mask); act; act &= act - 1) {
                int lx = __builtin_ctz(act);
                int e = cell_entry(x, cell_case(rows, lx, ly, lz), g.c0[0] + lx, g.c0[1] + ly,
                                   g.c0[2] + lz);
                const uint32_t *cl = local + (lz * MC_S + ly) * MC_S + lx;
                const uint8_t *te = mc_entry_triangles[e];
                for (int k = 0; k < 3 * mc_entry_n_triangles[e]; k++)
                    *tri++ = cl[x->edge_off[te[k]]];
            }
    INS_MC_ASSERT(tri == mesh->triangles + 3 * (tbase[lin] + bc->n_triangles));
}

ins_mc_status mc_extract_dense(ins_mc_mesh *mesh, mc_vertex_edge **edges_out,
                               const mc_extract_in *in, int64_t *n_cells, int *not_finite)
{
    memset(mesh, 0, sizeof *mesh);
    if (edges_out)
        *edges_out = NULL;
    *not_finite = 0;
    dense_x x = {.in = in, .v = in->dense};
    for (int a = 0; a < 3; a++) {
        x.n[a] = in->grid->dims[a];
        x.nb[a] = mc_blocks_along(x.n[a]);
    }
    x.step[0] = 1;
    x.step[1] = x.n[0];
    x.step[2] = (int64_t)x.n[0] * x.n[1];
    x.nb_total = (int64_t)x.nb[0] * x.nb[1] * x.nb[2];
    x.words = (x.n[0] + 63) / 64;
    for (int e = 0; e < 12; e++) {
        int c = mc_edge_corner0(e);
        x.edge_off[e] = mc_edge_axis(e) * S3 + (c & 1) + ((c >> 1) & 1) * MC_S +
                        ((c >> 2) & 1) * MC_S * MC_S;
    }
    const int64_t n_rows = (int64_t)x.n[1] * x.n[2];
    int nt = in->n_threads > 0 ? in->n_threads : omp_get_max_threads();

    ins_mc_status st = INS_MC_OK;
    uint64_t *vbase = malloc(sizeof(uint64_t) * (size_t)(x.nb_total + 1));
    uint64_t *tbase = malloc(sizeof(uint64_t) * (size_t)(x.nb_total + 1));
    x.sign = malloc(sizeof(uint64_t) * (size_t)(n_rows * x.words));
    x.blk = malloc(sizeof(dense_block) * (size_t)x.nb_total);
    x.lists = calloc((size_t)nt, sizeof(t_list));
    if (!vbase || !tbase || !x.sign || !x.blk || !x.lists) {
        st = mc_fail(INS_MC_ERR_NOMEM, "out of memory for %lld blocks", (long long)x.nb_total);
        goto done;
    }

    /* Passes 0 and 1, one slab of blocks (MC_B planes) at a time, so that pass 1 finds
     * the slab's samples still in cache: the slab's sign planes (its first plane above,
     * the next slab's, as a private copy), then its rows of blocks. */
    int finite = 1, nomem = 0;
#pragma omp parallel num_threads(nt) reduction(& : finite) reduction(| : nomem)
    {
        const int id = omp_get_thread_num(), ny = x.n[1], nz = x.n[2];
        uint64_t *scratch = malloc(sizeof(uint64_t) * (size_t)x.words * (size_t)(ny + 2));
        nomem = !scratch || !t_list_reserve(&x.lists[id], 4096);
#pragma omp for schedule(dynamic, 1)
        for (int bz = 0; bz < x.nb[2]; bz++) {
            if (nomem)
                continue;
            int z0 = bz * MC_B, z1 = bz == x.nb[2] - 1 ? nz : z0 + MC_B;
            for (int64_t r = (int64_t)z0 * ny; r < (int64_t)z1 * ny; r++)
                finite &= sign_row(x.v + r * x.n[0], x.n[0], in->iso, x.sign + r * x.words,
                                   x.words);
            sign_view sv = {NULL, -1};
            if (z1 < nz) { /* the plane's own slab checks it */
                uint64_t *top = scratch + 2 * x.words;
                for (int y = 0; y < ny; y++)
                    sign_row(x.v + ((int64_t)z1 * ny + y) * x.n[0], x.n[0], in->iso,
                             top + (int64_t)y * x.words, x.words);
                sv.top = top;
                sv.z_top = z1;
            }
            for (int by = 0; by < x.nb[1]; by++)
                block_row_count(&x, &sv, by, bz, scratch, id);
        }
        nomem |= x.lists[id].failed;
        free(scratch);
    }
    if (nomem) {
        st = mc_fail(INS_MC_ERR_NOMEM, "out of memory for a slab of blocks");
        goto done;
    }
    if (!finite) { /* the block path names the first such sample */
        *not_finite = 1;
        goto done;
    }

    vbase[0] = tbase[0] = 0;
    for (int64_t i = 0; i < x.nb_total; i++) {
        vbase[i + 1] = vbase[i] + x.blk[i].n_vertices;
        tbase[i + 1] = tbase[i] + x.blk[i].n_triangles;
    }
    uint64_t nv = vbase[x.nb_total], ntri = tbase[x.nb_total];
    if ((st = mc_alloc_mesh(mesh, edges_out, nv, ntri))) goto done;
    mc_vertex_edge *edges = edges_out ? *edges_out : NULL;

    /* Pass 2: emit. */
#pragma omp parallel num_threads(nt) reduction(| : nomem)
    {
        uint32_t *local = malloc(sizeof(uint32_t) * MC_EDGE_BITS);
        nomem = local == NULL;
#pragma omp for schedule(dynamic, 16)
        for (int64_t i = 0; i < x.nb_total; i++)
            if (local)
                block_emit(&x, i, vbase, tbase, mesh, edges, local);
        free(local);
    }
    if (nomem) {
        st = mc_fail(INS_MC_ERR_NOMEM, "out of memory for an edge table");
        goto done;
    }
    if (n_cells)
        *n_cells = (int64_t)(x.n[0] - 1) * (x.n[1] - 1) * (x.n[2] - 1);

done:
    if (st != INS_MC_OK || *not_finite) {
        ins_mc_mesh_free(mesh);
        if (edges_out) {
            free(*edges_out);
            *edges_out = NULL;
        }
    }
    free(vbase);
    free(tbase);
    free(x.sign);
    free(x.blk);
    if (x.lists)
        for (int k = 0; k < nt; k++)
            free(x.lists[k].t);
    free(x.lists);
    return st;
}
