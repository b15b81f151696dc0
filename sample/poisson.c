/* Poisson-disk points on a surface by sample elimination (Yuksel, "Sample Elimination for
 * Generating Poisson Disk Sample Sets", 2015).
 *
 * Why elimination and not dart throwing: it returns exactly the number of points asked
 * for (dart throwing returns however many fit a radius), has no rejection loop whose
 * length depends on luck, and its only random input is the dense uniform sample, which is
 * drawn in parallel from per-chunk streams. The elimination itself is sequential (a heap),
 * so its result does not depend on the thread count either.
 *
 * Steps: m = ratio * n candidates uniform by area; each gets the weight sum over its
 * neighbours within 2r of (1 - max(d, d_min) / 2r)^8; the candidate with the largest sum
 * is removed and its neighbours' sums lowered, until n remain. 2r is the spacing of n
 * points in a hexagonal packing of the area. d_min = 2r (1 - (n / m)^1.5) 0.65 is the
 * paper's weight limiting: pairs closer than d_min all weigh the same, so a candidate is
 * not kept merely because its neighbours happen to be very close to each other. Measured
 * on a 20K-face sphere, n = 1e5: the closest pair is 0.63 / 0.67 / 0.69 of 2r at ratio
 * 3 / 4 / 5, against 0.60 / 0.62 / 0.63 without the limit; time grows as ratio^2, hence
 * the default 4. Distances are Euclidean in 3D, which is what the minimum-distance
 * property is about.
 */
#include "ins_sample_impl.h"

#include <float.h>
#include <omp.h>
#include <string.h>

/* The candidates sorted by grid cell (cells of side >= the neighbourhood radius, so the
 * neighbours of a point are in the 27 cells around it), so that a neighbourhood is a few
 * contiguous runs of memory. Everything below works on sorted positions; `orig` maps back
 * to the order the candidates were drawn in. */
typedef struct grid {
    float *pts;      /* [m, 3] candidates in cell order */
    uint32_t *orig;  /* [m] drawing index of each sorted candidate */
    uint32_t *cell;  /* [m] cell of each sorted candidate */
    uint32_t *start; /* [cells + 1] first sorted candidate of each cell */
    size_t dims[3];
    double h;      /* cell side */
    double radius; /* neighbourhood radius 2r */
    double r_min;  /* weight limit d_min */
} grid;

static double weight(const grid *g, double d)
{
    double x = 1.0 - fmax(d, g->r_min) / g->radius;
    double x2 = x * x, x4 = x2 * x2;
    return x4 * x4; /* the paper's alpha = 8 */
}

typedef struct heap heap;
static void heap_lower(heap *h, uint32_t id, double dw);

/* Visits the candidates j != i within the neighbourhood radius of candidate i that are not
 * removed, in a fixed order (cells, then position), with their weights w(d_ij). With hp
 * NULL it returns the sum of the weights; else (candidate i is being removed) it lowers
 * each one's weight in the heap by its weight. */
static double scan_neighbours(const grid *g, uint32_t i, const uint8_t *removed, heap *hp)
{
    size_t c = g->cell[i];
    size_t cx = c % g->dims[0], cy = (c / g->dims[0]) % g->dims[1],
           cz = c / (g->dims[0] * g->dims[1]);
    /* Single precision: d2 is computed the same way from (i, j) and from (j, i), so the
     * weight subtracted when i goes is exactly the one added to j's sum. */
    const float px = g->pts[3 * (size_t)i], py = g->pts[3 * (size_t)i + 1],
                pz = g->pts[3 * (size_t)i + 2];
    const float r2 = (float)(g->radius * g->radius);
    double total = 0;
    for (size_t z = cz > 0 ? cz - 1 : 0; z <= cz + 1 && z < g->dims[2]; z++) {
        for (size_t y = cy > 0 ? cy - 1 : 0; y <= cy + 1 && y < g->dims[1]; y++) {
            /* The three cells along x are consecutive: one run. */
            size_t x0 = cx > 0 ? cx - 1 : 0, x1 = cx + 1 < g->dims[0] ? cx + 1 : g->dims[0] - 1;
            size_t row = g->dims[0] * (y + g->dims[1] * z);
            for (uint32_t j = g->start[row + x0]; j < g->start[row + x1 + 1]; j++) {
                const float *q = g->pts + 3 * (size_t)j;
                float dx = q[0] - px, dy = q[1] - py, dz = q[2] - pz;
                float d2 = dx * dx + dy * dy + dz * dz;
                if (d2 >= r2 || j == i || removed[j]) continue;
                double wij = weight(g, sqrt((double)d2));
                if (hp)
                    heap_lower(hp, j, wij);
                else
                    total += wij;
            }
        }
    }
    return total;
}

/* ---- max-heap of candidates by (weight, index) ---------------------------------------- */

/* 4-ary, the weight inside the entry: the four children of a node are one 64-byte line,
 * so a sift costs about one cache miss per level, half the levels of a binary heap. (A
 * lazy heap, re-placing stale tops, was tried: stale tops are common here, since the
 * neighbours of the heaviest candidate are heavy too, and it was slower.) */
typedef struct heap_entry {
    double w;
    uint32_t id;
} __attribute__((aligned(16))) heap_entry;

struct heap {
    heap_entry *e; /* [size] */
    uint32_t *pos; /* [m] where each candidate's entry is */
    size_t size;
};

static int heap_above(heap_entry a, heap_entry b)
{
    return a.w > b.w || (a.w == b.w && a.id > b.id);
}

static void heap_down(heap *h, size_t at)
{
    heap_entry x = h->e[at];
    for (;;) {
        size_t first = 4 * at + 1;
        if (first >= h->size) break;
        size_t last = first + 4 < h->size ? first + 4 : h->size, best = first;
        for (size_t c = first + 1; c < last; c++) {
            if (heap_above(h->e[c], h->e[best])) best = c;
        }
        if (!heap_above(h->e[best], x)) break;
        h->e[at] = h->e[best];
        h->pos[h->e[at].id] = (uint32_t)at;
        at = best;
    }
    h->e[at] = x;
    h->pos[x.id] = (uint32_t)at;
}

/* Its weight fell, so the entry can only move down. */
static void heap_lower(heap *h, uint32_t id, double dw)
{
    h->e[h->pos[id]].w -= dw;
    heap_down(h, h->pos[id]);
}

static uint32_t heap_pop(heap *h)
{
    uint32_t top = h->e[0].id;
    h->size--;
    if (h->size > 0) {
        h->e[0] = h->e[h->size];
        heap_down(h, 0);
    }
    return top;
}

/* ---- candidates ----------------------------------------------------------------------- */

static void draw_candidates(float *cand, size_t m, const double *cdf, size_t num_faces,
                            const float *vertices, const uint32_t *faces, uint64_t seed,
                            int threads)
{
    double total = cdf[num_faces - 1];
    long chunks = (long)sample_chunk_count(m);
#pragma omp parallel for schedule(static) num_threads(threads)
    for (long c = 0; c < chunks; c++) {
        sample_rng rng = sample_rng_stream(seed, SAMPLE_STREAM_CANDIDATES, (uint64_t)c);
        size_t end = sample_chunk_end(c, m);
        for (size_t i = (size_t)c * INS_SAMPLE_CHUNK; i < end; i++) {
            /* The first face whose cumulative area exceeds u: probability area / total. */
            double u = sample_rng_uniform(&rng) * total;
            size_t lo = 0, hi = num_faces - 1;
            while (lo < hi) {
                size_t mid = lo + (hi - lo) / 2;
                if (cdf[mid] > u)
                    hi = mid;
                else
                    lo = mid + 1;
            }
            const uint32_t *t = faces + 3 * lo;
            /* Uniform in the triangle: sqrt warps the first coordinate. */
            double s = sqrt(sample_rng_uniform(&rng)), v = sample_rng_uniform(&rng);
            double b0 = 1.0 - s, b1 = s * (1.0 - v), b2 = s * v;
            for (int k = 0; k < 3; k++) {
                cand[3 * i + k] = (float)(b0 * vertices[3 * (size_t)t[0] + k] +
                                          b1 * vertices[3 * (size_t)t[1] + k] +
                                          b2 * vertices[3 * (size_t)t[2] + k]);
            }
        }
    }
}

/* Cell side >= the radius, grown until there are at most about 16 cells per candidate;
 * then a stable counting sort by cell. */
static ins_sample_status grid_build(grid *g, const float *cand, size_t m)
{
    float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
    for (size_t i = 0; i < m; i++) {
        for (int k = 0; k < 3; k++) {
            lo[k] = fminf(lo[k], cand[3 * i + k]);
            hi[k] = fmaxf(hi[k], cand[3 * i + k]);
        }
    }
    double h = g->radius;
    for (;;) {
        double total = 1;
        for (int k = 0; k < 3; k++) total *= floor(((double)hi[k] - lo[k]) / h) + 1;
        if (total <= 16.0 * (double)m + 64) break;
        h *= 1.26; /* about the cube root of 2: halves the cell count */
    }
    for (int k = 0; k < 3; k++) g->dims[k] = (size_t)floor(((double)hi[k] - lo[k]) / h) + 1;
    size_t cells = g->dims[0] * g->dims[1] * g->dims[2];
    g->h = h;
    uint32_t *cell_of = malloc(m * sizeof *cell_of); /* by drawing index */
    uint32_t *fill = malloc((cells + 1) * sizeof *fill);
    g->pts = malloc(3 * m * sizeof *g->pts);
    g->orig = malloc(m * sizeof *g->orig);
    g->cell = malloc(m * sizeof *g->cell);
    g->start = calloc(cells + 1, sizeof *g->start);
    if (!cell_of || !fill || !g->pts || !g->orig || !g->cell || !g->start) {
        free(cell_of);
        free(fill);
        return ins_sample_fail(INS_SAMPLE_STATUS_NO_MEMORY, "Poisson-disk sampling: out of memory");
    }
    for (size_t i = 0; i < m; i++) {
        size_t ix[3];
        for (int k = 0; k < 3; k++) {
            double f = floor(((double)cand[3 * i + k] - lo[k]) / h);
            ix[k] = f < 0 ? 0 : ((size_t)f >= g->dims[k] ? g->dims[k] - 1 : (size_t)f);
        }
        cell_of[i] = (uint32_t)(ix[0] + g->dims[0] * (ix[1] + g->dims[1] * ix[2]));
        g->start[cell_of[i] + 1]++;
    }
    for (size_t k = 0; k < cells; k++) g->start[k + 1] += g->start[k];
    memcpy(fill, g->start, (cells + 1) * sizeof *fill);
    for (size_t i = 0; i < m; i++) {
        uint32_t at = fill[cell_of[i]]++;
        g->orig[at] = (uint32_t)i;
        g->cell[at] = cell_of[i];
        memcpy(g->pts + 3 * (size_t)at, cand + 3 * i, 3 * sizeof(float));
    }
    free(cell_of);
    free(fill);
    return INS_SAMPLE_STATUS_OK;
}

ins_sample_status ins_sample_poisson_surface(float *points, size_t n, double *spacing,
                                             const float *vertices, size_t num_vertices,
                                             const uint32_t *faces, size_t num_faces,
                                             const ins_sample_options *options)
{
    INS_SAMPLE_ASSERT(points || n == 0);
    sample_params p;
    ins_sample_options o = options ? *options : (ins_sample_options){0};
    o.num_points = 0; /* n, not the option, is the count here */
    ins_sample_status s = sample_params_resolve(&p, &o);
    if (s != INS_SAMPLE_STATUS_OK) return s;
    s = sample_mesh_validate(vertices, num_vertices, faces, num_faces);
    if (s != INS_SAMPLE_STATUS_OK) return s;
    if (n == 0) {
        return ins_sample_fail(INS_SAMPLE_STATUS_INVALID,
                               "Poisson-disk sampling: no points asked for");
    }
    size_t m = (size_t)p.candidate_ratio * n;
    if (m / (size_t)p.candidate_ratio != n || m >= ((size_t)1 << 31)) {
        return ins_sample_fail(INS_SAMPLE_STATUS_INVALID,
                               "Poisson-disk sampling: %zu points x %d candidates is too many", n,
                               p.candidate_ratio);
    }

    ins_sample_status status = INS_SAMPLE_STATUS_OK;
    grid g = {0};
    double *cdf = malloc(num_faces * sizeof *cdf);
    float *cand = malloc(3 * m * sizeof *cand);
    uint8_t *removed = calloc(m, 1);
    heap hp = {.e = malloc(m * sizeof(heap_entry)), .pos = malloc(m * sizeof(uint32_t))};
    if (!cdf || !cand || !removed || !hp.e || !hp.pos) {
        status =
            ins_sample_fail(INS_SAMPLE_STATUS_NO_MEMORY, "Poisson-disk sampling: out of memory");
        goto done;
    }

    double area = 0;
    for (size_t f = 0; f < num_faces; f++) {
        const float *a = vertices + 3 * (size_t)faces[3 * f],
                    *b = vertices + 3 * (size_t)faces[3 * f + 1],
                    *c = vertices + 3 * (size_t)faces[3 * f + 2];
        area += sample_triangle_area(a, b, c);
        cdf[f] = area;
    }
    if (!(area > 0) || !isfinite(area)) {
        status = ins_sample_fail(INS_SAMPLE_STATUS_INVALID,
                                 "Poisson-disk sampling: the mesh has area %g", area);
        goto done;
    }
    draw_candidates(cand, m, cdf, num_faces, vertices, faces, p.seed, p.num_threads);

    double r = sqrt(area / (2.0 * sqrt(3.0) * (double)n));
    if (spacing) *spacing = 2.0 * r;
    g.radius = 2.0 * r;
    g.r_min = 2.0 * r * (1.0 - pow((double)n / (double)m, 1.5)) * 0.65;
    status = grid_build(&g, cand, m);
    if (status != INS_SAMPLE_STATUS_OK) goto done;

    /* Each sum in a fixed order: the same bits for any thread count. */
    long chunks = (long)sample_chunk_count(m);
#pragma omp parallel for schedule(dynamic) num_threads(p.num_threads)
    for (long c = 0; c < chunks; c++) {
        size_t end = sample_chunk_end(c, m);
        for (size_t i = (size_t)c * INS_SAMPLE_CHUNK; i < end; i++) {
            hp.e[i] = (heap_entry){scan_neighbours(&g, (uint32_t)i, removed, NULL), (uint32_t)i};
            hp.pos[i] = (uint32_t)i;
        }
    }
    hp.size = m;
    for (size_t i = m / 4 + 1; i-- > 0;) heap_down(&hp, i);
    while (hp.size > n) {
        uint32_t i = heap_pop(&hp);
        removed[i] = 1;
        scan_neighbours(&g, i, removed, &hp);
    }
    /* The heap now holds the survivors. Output them in drawing order (random in space),
     * not in cell order. */
    uint8_t *keep = removed; /* reused: keep[drawing index] */
    memset(keep, 0, m);
    for (size_t k = 0; k < hp.size; k++) keep[g.orig[hp.e[k].id]] = 1;
    size_t out = 0;
    for (size_t i = 0; i < m; i++) {
        if (keep[i]) {
            memcpy(points + 3 * out, cand + 3 * i, 3 * sizeof(float));
            out++;
        }
    }
    INS_SAMPLE_ASSERT(out == n);

done:
    free(cdf);
    free(cand);
    free(removed);
    free(hp.e);
    free(hp.pos);
    free(g.pts);
    free(g.orig);
    free(g.cell);
    free(g.start);
    return status;
}

double sample_triangle_area(const float *a, const float *b, const float *c)
{
    double e1[3], e2[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = (double)b[k] - a[k];
        e2[k] = (double)c[k] - a[k];
    }
    double n0 = e1[1] * e2[2] - e1[2] * e2[1], n1 = e1[2] * e2[0] - e1[0] * e2[2],
           n2 = e1[0] * e2[1] - e1[1] * e2[0];
    return 0.5 * sqrt(n0 * n0 + n1 * n1 + n2 * n2);
}
