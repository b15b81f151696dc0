/* The two entry points: a sampled array, and a callback field meshed coarse to fine
 * (sparse sample store, per-level cell sets, closure along the surface, refinement). */
#include "mc_impl.h"

#include <math.h>
#include <omp.h>
#include <string.h>

/* ---- growable list of int64 ------------------------------------------------------------ */

typedef struct {
    int64_t *v;
    size_t n, cap;
} i64vec;

static int vec_push(i64vec *a, int64_t x)
{
    if (a->n == a->cap) {
        size_t cap = a->cap ? 2 * a->cap : 4096;
        int64_t *v = realloc(a->v, sizeof(int64_t) * cap);
        if (!v)
            return 0;
        a->v = v;
        a->cap = cap;
    }
    a->v[a->n++] = x;
    return 1;
}

/* ---- sets of cells on one level: blocks of MC_B^3 bits, allocated when first set ------ */

typedef struct {
    int dim[3];      /* cells per axis on this level */
    int nb[3];       /* blocks per axis */
    int64_t nb_total;
    uint64_t **blk;  /* [nb_total], each NULL or MC_CELL_WORDS words */
} cellset;

static int cellset_init(cellset *s, const int dim[3])
{
    memset(s, 0, sizeof *s);
    for (int a = 0; a < 3; a++) {
        s->dim[a] = dim[a];
        s->nb[a] = (dim[a] + MC_B - 1) / MC_B;
    }
    s->nb_total = (int64_t)s->nb[0] * s->nb[1] * s->nb[2];
    s->blk = calloc((size_t)s->nb_total, sizeof(uint64_t *));
    return s->blk != NULL;
}

static void cellset_free(cellset *s)
{
    if (s->blk)
        for (int64_t i = 0; i < s->nb_total; i++)
            free(s->blk[i]);
    free(s->blk);
    memset(s, 0, sizeof *s);
}

static inline int64_t cellset_block(const cellset *s, int i, int j, int k)
{
    return ((int64_t)(k / MC_B) * s->nb[1] + j / MC_B) * s->nb[0] + i / MC_B;
}

static inline int cellset_bit(int i, int j, int k)
{
    return ((k % MC_B) * MC_B + j % MC_B) * MC_B + i % MC_B;
}

/* 1: newly set, 0: was set, -1: out of memory. */
static int cellset_set(cellset *s, int i, int j, int k)
{
    int64_t b = cellset_block(s, i, j, k);
    if (!s->blk[b] && !(s->blk[b] = calloc(MC_CELL_WORDS, sizeof(uint64_t))))
        return -1;
    int bit = cellset_bit(i, j, k);
    uint64_t m = 1ull << (bit & 63), *w = &s->blk[b][bit >> 6];
    if (*w & m)
        return 0;
    *w |= m;
    return 1;
}

/* Iterates the set's cells in block order:
 *     for (cellset_iter it = cellset_begin(s); cellset_next(&it, c);) { use c[0..2] } */
typedef struct {
    const cellset *s;
    int64_t b;
    uint64_t word;
    int w;
} cellset_iter;

static int cellset_next(cellset_iter *it, int c[3])
{
    const cellset *s = it->s;
    for (;;) {
        if (it->word) {
            int bit = it->w * 64 + __builtin_ctzll(it->word);
            it->word &= it->word - 1;
            int bx = (int)(it->b % s->nb[0]), by = (int)((it->b / s->nb[0]) % s->nb[1]);
            int bz = (int)(it->b / ((int64_t)s->nb[0] * s->nb[1]));
            c[0] = bx * MC_B + bit % MC_B;
            c[1] = by * MC_B + (bit / MC_B) % MC_B;
            c[2] = bz * MC_B + bit / (MC_B * MC_B);
            return 1;
        }
        if (it->b >= s->nb_total)
            return 0;
        if (s->blk[it->b] && it->w + 1 < MC_CELL_WORDS) {
            it->word = s->blk[it->b][++it->w];
            continue;
        }
        it->b++;
        it->w = 0;
        it->word = (it->b < s->nb_total && s->blk[it->b]) ? s->blk[it->b][0] : 0;
    }
}

static cellset_iter cellset_begin(const cellset *s)
{
    cellset_iter it = {s, 0, (s->nb_total > 0 && s->blk[0]) ? s->blk[0][0] : 0, 0};
    return it;
}

/* ---- the field: callback, sample store, batched evaluation ---------------------------- */

typedef struct {
    ins_mc_eval_fn eval;
    void *ctx;
    const ins_mc_grid *grid;
    ins_mc_options opt;
    int nt;
    int C[3];           /* cells per axis */
    mc_store store;
    i64vec pending;     /* sample linear indices marked in the store, not yet evaluated */
    int64_t n_evals, n_refine_evals;
} field;

/* Writes points [m, 3] for items first .. first + m - 1. */
typedef void (*fill_fn)(const void *ctx, int64_t first, int m, float *pts);

static void sample_point(const ins_mc_grid *g, int64_t s, float *p)
{
    int64_t nx = g->dims[0], ny = g->dims[1];
    p[0] = mc_grid_coord(g, 0, (int)(s % nx));
    p[1] = mc_grid_coord(g, 1, (int)((s / nx) % ny));
    p[2] = mc_grid_coord(g, 2, (int)(s / (nx * ny)));
}

/* Evaluates n points in batches of opt.batch into out[n]. Reports the first failing batch
 * (in batch order, so the message does not depend on threads). */
static ins_mc_status eval_batches(field *f, int64_t n, fill_fn fill, const void *fctx, float *out)
{
    if (n == 0)
        return INS_MC_OK;
    const int batch = f->opt.batch;
    const int64_t n_batches = (n + batch - 1) / batch;
    int *code = calloc((size_t)n_batches, sizeof(int));
    int64_t *where = calloc((size_t)n_batches, sizeof(int64_t));
    if (!code || !where) {
        free(code);
        free(where);
        return mc_fail(INS_MC_ERR_NOMEM, "out of memory for %lld evaluation batches",
                       (long long)n_batches);
    }
    int nt = f->opt.eval_concurrent ? f->nt : 1, nomem = 0;
#pragma omp parallel num_threads(nt) reduction(| : nomem)
    {
        float *pts = malloc(sizeof(float) * 3 * (size_t)batch);
        nomem = pts == NULL;
#pragma omp for schedule(dynamic, 1)
        for (int64_t b = 0; b < n_batches; b++) {
            if (!pts)
                continue;
            int64_t first = b * batch;
            int m = (int)(n - first < batch ? n - first : batch);
            fill(fctx, first, m, pts);
            float *v = out + first;
            int rc = f->eval(f->ctx, pts, m, v);
            if (rc != 0) {
                code[b] = 1;
                where[b] = rc;
                continue;
            }
            for (int q = 0; q < m; q++)
                if (!isfinite(v[q])) {
                    code[b] = 2;
                    where[b] = first + q;
                    break;
                }
        }
        free(pts);
    }
    ins_mc_status st = INS_MC_OK;
    if (nomem)
        st = mc_fail(INS_MC_ERR_NOMEM, "out of memory for a batch of %d points", batch);
    for (int64_t b = 0; b < n_batches && st == INS_MC_OK; b++) {
        if (code[b] == 1) {
            st = mc_fail(INS_MC_ERR_EVAL, "field callback returned %lld (batch of points %lld..)",
                         (long long)where[b], (long long)(b * batch));
        } else if (code[b] == 2) {
            float p[3];
            fill(fctx, where[b], 1, p);
            st = mc_fail(INS_MC_ERR_NUMERIC, "field value %g at (%g, %g, %g) is not finite",
                         (double)out[where[b]], (double)p[0], (double)p[1], (double)p[2]);
        }
    }
    free(code);
    free(where);
    return st;
}

static void fill_samples(const void *ctx, int64_t first, int m, float *pts)
{
    const field *f = ctx;
    for (int q = 0; q < m; q++)
        sample_point(f->grid, f->pending.v[first + q], pts + 3 * q);
}

static void fill_all_samples(const void *ctx, int64_t first, int m, float *pts)
{
    const field *f = ctx;
    for (int q = 0; q < m; q++)
        sample_point(f->grid, first + q, pts + 3 * q);
}

/* Marks sample (i, j, k) for evaluation unless it has been. 0: out of memory. */
static int want_sample(field *f, int i, int j, int k)
{
    mc_store *s = &f->store;
    int64_t b = mc_brick_index(s, i, j, k);
    if (!s->bricks[b] && !(s->bricks[b] = calloc(1, sizeof(mc_brick))))
        return 0;
    int slot = mc_brick_slot(i, j, k);
    uint64_t m = 1ull << (slot & 63), *w = &s->bricks[b]->have[slot >> 6];
    if (*w & m)
        return 1;
    *w |= m;
    return vec_push(&f->pending, ((int64_t)k * f->grid->dims[1] + j) * f->grid->dims[0] + i);
}

static ins_mc_status flush_pending(field *f)
{
    int64_t n = (int64_t)f->pending.n;
    if (n == 0)
        return INS_MC_OK;
    float *vals = malloc(sizeof(float) * (size_t)n);
    if (!vals)
        return mc_fail(INS_MC_ERR_NOMEM, "out of memory for %lld samples", (long long)n);
    ins_mc_status st = eval_batches(f, n, fill_samples, f, vals);
    if (st == INS_MC_OK) {
        int64_t nx = f->grid->dims[0], ny = f->grid->dims[1];
        for (int64_t q = 0; q < n; q++) {
            int64_t s = f->pending.v[q];
            int i = (int)(s % nx), j = (int)((s / nx) % ny), k = (int)(s / (nx * ny));
            f->store.bricks[mc_brick_index(&f->store, i, j, k)]->v[mc_brick_slot(i, j, k)] =
                vals[q];
        }
        f->n_evals += n;
    }
    free(vals);
    f->pending.n = 0;
    return st;
}

static float sample_value(const field *f, int i, int j, int k)
{
    const mc_brick *b = f->store.bricks[mc_brick_index(&f->store, i, j, k)];
    return b->v[mc_brick_slot(i, j, k)];
}

/* Corner c of cell (I, J, K) on the level of spacing s, in samples (clamped to the grid). */
static void cell_corner(const field *f, const int cell[3], int s, int c, int p[3])
{
    for (int a = 0; a < 3; a++) {
        int64_t v = (int64_t)(cell[a] + ((c >> a) & 1)) * s;
        p[a] = v > f->C[a] ? f->C[a] : (int)v;
    }
}

static int want_corners(field *f, const int cell[3], int s)
{
    for (int c = 0; c < 8; c++) {
        int p[3];
        cell_corner(f, cell, s, c, p);
        if (!want_sample(f, p[0], p[1], p[2]))
            return 0;
    }
    return 1;
}

/* Inside bits of the cell's corners (bit c: corner c is above iso). */
static int cell_case(const field *f, const int cell[3], int s)
{
    int cs = 0;
    for (int c = 0; c < 8; c++) {
        int p[3];
        cell_corner(f, cell, s, c, p);
        cs |= (sample_value(f, p[0], p[1], p[2]) > f->opt.iso) << c;
    }
    return cs;
}

#define NOMEM_RETURN(what) return mc_fail(INS_MC_ERR_NOMEM, "out of memory (%s)", what)

/* Finest level: adds every cell that shares a crossing edge with a cell of the set, until
 * none is missing, so that each surface component the set touches is whole. */
static ins_mc_status close_along_surface(field *f, cellset *set)
{
    i64vec wave = {0}, next = {0};
    ins_mc_status st = INS_MC_OK;
    int c[3];
    for (cellset_iter it = cellset_begin(set); cellset_next(&it, c);)
        if (!vec_push(&wave, ((int64_t)c[2] * f->C[1] + c[1]) * f->C[0] + c[0])) {
            st = mc_fail(INS_MC_ERR_NOMEM, "out of memory (surface closure)");
            goto done;
        }
    while (wave.n > 0) {
        next.n = 0;
        for (size_t q = 0; q < wave.n; q++) {
            int64_t lin = wave.v[q];
            int cell[3] = {(int)(lin % f->C[0]), (int)((lin / f->C[0]) % f->C[1]),
                           (int)(lin / ((int64_t)f->C[0] * f->C[1]))};
            int cs = cell_case(f, cell, 1);
            if (cs == 0 || cs == 255)
                continue;
            for (int e = 0; e < 12; e++) {
                int a = mc_edge_axis(e), c0 = mc_edge_corner0(e), c1 = c0 | (1 << a);
                if (((cs >> c0) & 1) == ((cs >> c1) & 1))
                    continue;
                int u = (a + 1) % 3, w = (a + 2) % 3;
                for (int du = 0; du < 2; du++)
                    for (int dw = 0; dw < 2; dw++) {
                        int n[3];
                        n[a] = cell[a];
                        n[u] = cell[u] + ((c0 >> u) & 1) - du;
                        n[w] = cell[w] + ((c0 >> w) & 1) - dw;
                        if (n[u] < 0 || n[w] < 0 || n[u] >= f->C[u] || n[w] >= f->C[w])
                            continue;
                        int r = cellset_set(set, n[0], n[1], n[2]);
                        if (r < 0 || (r > 0 && (!want_corners(f, n, 1) ||
                                                !vec_push(&next, ((int64_t)n[2] * f->C[1] + n[1]) *
                                                                         f->C[0] + n[0])))) {
                            st = mc_fail(INS_MC_ERR_NOMEM, "out of memory (surface closure)");
                            goto done;
                        }
                    }
            }
        }
        if ((st = flush_pending(f)) != INS_MC_OK)
            goto done;
        i64vec t = wave;
        wave = next;
        next = t;
    }
done:
    free(wave.v);
    free(next.v);
    return st;
}

/* Coarse to fine: the finest-level set of cells to mesh, closed along the surface. */
static ins_mc_status search(field *f, cellset *fine, int *n_levels)
{
    int cmin = f->C[0] < f->C[1] ? f->C[0] : f->C[1];
    cmin = cmin < f->C[2] ? cmin : f->C[2];
    int s = 1, levels = 1;
    while ((int64_t)s * 2 * f->opt.coarse_cells <= cmin) {
        s *= 2;
        levels++;
    }
    *n_levels = levels;

    cellset cand = {0}, straddle = {0}, grown = {0};
    ins_mc_status st = INS_MC_OK;
    int dim[3], c[3];
    for (int a = 0; a < 3; a++)
        dim[a] = (f->C[a] + s - 1) / s;
    if (!cellset_init(&cand, dim))
        NOMEM_RETURN("cell set");
    for (c[2] = 0; c[2] < dim[2]; c[2]++)
        for (c[1] = 0; c[1] < dim[1]; c[1]++)
            for (c[0] = 0; c[0] < dim[0]; c[0]++)
                if (cellset_set(&cand, c[0], c[1], c[2]) < 0) {
                    st = mc_fail(INS_MC_ERR_NOMEM, "out of memory (coarse level)");
                    goto done;
                }
    for (;;) {
        /* Evaluate the candidates' corners; keep those that straddle the level. */
        for (cellset_iter it = cellset_begin(&cand); cellset_next(&it, c);)
            if (!want_corners(f, c, s)) {
                st = mc_fail(INS_MC_ERR_NOMEM, "out of memory (samples)");
                goto done;
            }
        if ((st = flush_pending(f)) != INS_MC_OK)
            goto done;
        if (!cellset_init(&straddle, cand.dim)) {
            st = mc_fail(INS_MC_ERR_NOMEM, "out of memory (cell set)");
            goto done;
        }
        for (cellset_iter it = cellset_begin(&cand); cellset_next(&it, c);) {
            int cs = cell_case(f, c, s);
            if (cs != 0 && cs != 255 && cellset_set(&straddle, c[0], c[1], c[2]) < 0) {
                st = mc_fail(INS_MC_ERR_NOMEM, "out of memory (cell set)");
                goto done;
            }
        }
        cellset_free(&cand);
        if (s == 1)
            break;
        /* Widen by the margin (not on the last step: the closure follows the surface
         * there), then subdivide. */
        const cellset *refine = &straddle;
        if (s > 2 && f->opt.margin > 0) {
            if (!cellset_init(&grown, straddle.dim)) {
                st = mc_fail(INS_MC_ERR_NOMEM, "out of memory (cell set)");
                goto done;
            }
            int m = f->opt.margin;
            for (cellset_iter it = cellset_begin(&straddle); cellset_next(&it, c);)
                for (int dz = -m; dz <= m; dz++)
                    for (int dy = -m; dy <= m; dy++)
                        for (int dx = -m; dx <= m; dx++) {
                            int n[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
                            if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= grown.dim[0] ||
                                n[1] >= grown.dim[1] || n[2] >= grown.dim[2])
                                continue;
                            if (cellset_set(&grown, n[0], n[1], n[2]) < 0) {
                                st = mc_fail(INS_MC_ERR_NOMEM, "out of memory (cell set)");
                                goto done;
                            }
                        }
            refine = &grown;
        }
        s /= 2;
        for (int a = 0; a < 3; a++)
            dim[a] = (f->C[a] + s - 1) / s;
        if (!cellset_init(&cand, dim)) {
            st = mc_fail(INS_MC_ERR_NOMEM, "out of memory (cell set)");
            goto done;
        }
        for (cellset_iter it = cellset_begin(refine); cellset_next(&it, c);)
            for (int k = 0; k < 8; k++) {
                int n[3] = {2 * c[0] + (k & 1), 2 * c[1] + ((k >> 1) & 1), 2 * c[2] + (k >> 2)};
                if (n[0] >= dim[0] || n[1] >= dim[1] || n[2] >= dim[2])
                    continue;
                if (cellset_set(&cand, n[0], n[1], n[2]) < 0) {
                    st = mc_fail(INS_MC_ERR_NOMEM, "out of memory (cell set)");
                    goto done;
                }
            }
        cellset_free(&straddle);
        cellset_free(&grown);
    }
    st = close_along_surface(f, &straddle);
    if (st == INS_MC_OK) {
        *fine = straddle;
        memset(&straddle, 0, sizeof straddle);
    }
done:
    cellset_free(&cand);
    cellset_free(&straddle);
    cellset_free(&grown);
    return st;
}

/* ---- refinement: bisection along each vertex's edge ----------------------------------- */

typedef struct {
    const ins_mc_grid *grid;
    const mc_vertex_edge *edges;
    const float *t;
} refine_points;

static void edge_point(const ins_mc_grid *g, const mc_vertex_edge *e, float t, float *p)
{
    for (int b = 0; b < 3; b++)
        p[b] = (b == e->axis) ? (float)((double)g->origin[b] +
                                        (double)g->spacing[b] * ((double)e->p[b] + t))
                              : mc_grid_coord(g, b, e->p[b]);
}

static void fill_refine(const void *ctx, int64_t first, int m, float *pts)
{
    const refine_points *r = ctx;
    for (int q = 0; q < m; q++)
        edge_point(r->grid, &r->edges[first + q], r->t[first + q], pts + 3 * q);
}

static ins_mc_status refine(field *f, ins_mc_mesh *mesh, const mc_vertex_edge *edges)
{
    size_t n = mesh->n_vertices;
    if (n == 0 || f->opt.refine_steps == 0)
        return INS_MC_OK;
    /* Per vertex: bracket [lo, hi] of t with iso-shifted values dlo, dhi of opposite sides. */
    float *buf = malloc(sizeof(float) * 6 * n);
    if (!buf)
        NOMEM_RETURN("refinement");
    float *lo = buf, *hi = buf + n, *dlo = buf + 2 * n, *dhi = buf + 3 * n, *mid = buf + 4 * n,
          *val = buf + 5 * n;
    for (size_t v = 0; v < n; v++) {
        lo[v] = 0;
        hi[v] = 1;
        dlo[v] = edges[v].d0;
        dhi[v] = edges[v].d1;
    }
    refine_points rp = {f->grid, edges, mid};
    ins_mc_status st = INS_MC_OK;
    for (int step = 0; step < f->opt.refine_steps && st == INS_MC_OK; step++) {
        for (size_t v = 0; v < n; v++)
            mid[v] = 0.5f * (lo[v] + hi[v]);
        if ((st = eval_batches(f, (int64_t)n, fill_refine, &rp, val)) != INS_MC_OK)
            break;
        f->n_refine_evals += (int64_t)n;
        for (size_t v = 0; v < n; v++) {
            float dm = val[v] - f->opt.iso;
            if ((dm > 0) == (dlo[v] > 0)) {
                lo[v] = mid[v];
                dlo[v] = dm;
            } else {
                hi[v] = mid[v];
                dhi[v] = dm;
            }
        }
    }
    if (st == INS_MC_OK)
        for (size_t v = 0; v < n; v++) {
            float t = lo[v] + (hi[v] - lo[v]) * (dlo[v] / (dlo[v] - dhi[v]));
            t = t < MC_T_MIN ? MC_T_MIN : t > 1 - MC_T_MIN ? 1 - MC_T_MIN : t;
            edge_point(f->grid, &edges[v], t, mesh->vertices + 3 * v);
        }
    free(buf);
    return st;
}

/* ---- entry points ---------------------------------------------------------------------- */

static ins_mc_status check_options(const ins_mc_options *o)
{
    if (o->n_threads < 0 || o->refine_steps < 0 || o->refine_steps > 32 || o->coarse_cells < 0 ||
        o->margin < 0 || o->batch < 0)
        return mc_fail(INS_MC_ERR_INVALID,
                       "bad options: n_threads %d, refine_steps %d (0..32), coarse_cells %d, "
                       "margin %d, batch %d (none may be negative)",
                       o->n_threads, o->refine_steps, o->coarse_cells, o->margin, o->batch);
    if (!isfinite(o->iso))
        return mc_fail(INS_MC_ERR_INVALID, "iso level %g is not finite", (double)o->iso);
    return INS_MC_OK;
}

ins_mc_status ins_mc_mesh_grid(ins_mc_mesh *mesh, const float *values, const ins_mc_grid *grid,
                               const ins_mc_options *opt, ins_mc_stats *stats)
{
    INS_MC_ASSERT(mesh && values && grid);
    memset(mesh, 0, sizeof *mesh);
    if (stats)
        memset(stats, 0, sizeof *stats);
    ins_mc_options o = mc_options_resolve(opt);
    ins_mc_status st = mc_check_grid(grid);
    if (st == INS_MC_OK)
        st = check_options(&o);
    if (st == INS_MC_OK && o.refine_steps != 0)
        st = mc_fail(INS_MC_ERR_INVALID, "refine_steps needs a field callback (ins_mc_mesh_field)");
    if (st != INS_MC_OK)
        return st;
    mc_extract_in in = {.grid = grid, .iso = o.iso, .n_threads = o.n_threads, .dense = values};
    int64_t n_cells = 0;
    st = mc_extract(mesh, NULL, &in, &n_cells);
    if (st == INS_MC_OK && stats) {
        stats->n_samples = (int64_t)grid->dims[0] * grid->dims[1] * grid->dims[2];
        stats->n_evals = stats->n_samples;
        stats->n_cells = n_cells;
        stats->n_levels = 1;
    }
    return st;
}

ins_mc_status ins_mc_mesh_field(ins_mc_mesh *mesh, ins_mc_eval_fn eval, void *ctx,
                                const ins_mc_grid *grid, const ins_mc_options *opt,
                                ins_mc_stats *stats)
{
    INS_MC_ASSERT(mesh && eval && grid);
    memset(mesh, 0, sizeof *mesh);
    if (stats)
        memset(stats, 0, sizeof *stats);
    field f = {.eval = eval, .ctx = ctx, .grid = grid, .opt = mc_options_resolve(opt)};
    ins_mc_status st = mc_check_grid(grid);
    if (st == INS_MC_OK)
        st = check_options(&f.opt);
    if (st != INS_MC_OK)
        return st;
    f.nt = f.opt.n_threads > 0 ? f.opt.n_threads : omp_get_max_threads();
    int64_t n_samples = 1;
    for (int a = 0; a < 3; a++) {
        f.C[a] = grid->dims[a] - 1;
        n_samples *= grid->dims[a];
    }
    int keep = f.opt.refine_steps > 0, n_levels = 1;
    int64_t n_cells = 0;
    mc_vertex_edge *edges = NULL;
    float *dense = NULL;
    cellset fine = {0};
    int64_t *blocks = NULL;
    const uint64_t **cells = NULL;
    mc_extract_in in = {.grid = grid, .iso = f.opt.iso, .n_threads = f.opt.n_threads,
                        .keep_edges = keep};

    if (f.opt.full_grid) {
        if ((uint64_t)n_samples > SIZE_MAX / sizeof(float) ||
            !(dense = malloc(sizeof(float) * (size_t)n_samples))) {
            st = mc_fail(INS_MC_ERR_NOMEM, "out of memory for %lld samples", (long long)n_samples);
            goto done;
        }
        if ((st = eval_batches(&f, n_samples, fill_all_samples, &f, dense)) != INS_MC_OK)
            goto done;
        f.n_evals = n_samples;
        in.dense = dense;
    } else {
        for (int a = 0; a < 3; a++)
            f.store.nb[a] = (grid->dims[a] + MC_B - 1) / MC_B;
        int64_t n_bricks = (int64_t)f.store.nb[0] * f.store.nb[1] * f.store.nb[2];
        if (!(f.store.bricks = calloc((size_t)n_bricks, sizeof(mc_brick *)))) {
            st = mc_fail(INS_MC_ERR_NOMEM, "out of memory for %lld bricks", (long long)n_bricks);
            goto done;
        }
        if ((st = search(&f, &fine, &n_levels)) != INS_MC_OK)
            goto done;
        int64_t n_list = 0;
        for (int64_t b = 0; b < fine.nb_total; b++)
            n_list += fine.blk[b] != NULL;
        blocks = malloc(sizeof(int64_t) * (size_t)(n_list ? n_list : 1));
        cells = malloc(sizeof(uint64_t *) * (size_t)(n_list ? n_list : 1));
        if (!blocks || !cells) {
            st = mc_fail(INS_MC_ERR_NOMEM, "out of memory for %lld blocks", (long long)n_list);
            goto done;
        }
        n_list = 0;
        for (int64_t b = 0; b < fine.nb_total; b++)
            if (fine.blk[b]) {
                blocks[n_list] = b;
                cells[n_list++] = fine.blk[b];
            }
        in.store = &f.store;
        in.n_blocks = n_list;
        in.blocks = blocks;
        in.cells = cells;
    }
    if ((st = mc_extract(mesh, keep ? &edges : NULL, &in, &n_cells)) != INS_MC_OK)
        goto done;
    if ((st = refine(&f, mesh, edges)) != INS_MC_OK)
        goto done;
    if (stats) {
        stats->n_samples = n_samples;
        stats->n_evals = f.n_evals;
        stats->n_refine_evals = f.n_refine_evals;
        stats->n_cells = n_cells;
        stats->n_levels = f.opt.full_grid ? 1 : n_levels;
    }
done:
    if (st != INS_MC_OK)
        ins_mc_mesh_free(mesh);
    free(edges);
    free(dense);
    free(blocks);
    free(cells);
    cellset_free(&fine);
    if (f.store.bricks) {
        int64_t n_bricks = (int64_t)f.store.nb[0] * f.store.nb[1] * f.store.nb[2];
        for (int64_t b = 0; b < n_bricks; b++)
            free(f.store.bricks[b]);
        free(f.store.bricks);
    }
    free(f.pending.v);
    return st;
}
