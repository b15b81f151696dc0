/* Checks on any triangle mesh: watertightness, components, Euler characteristic, volume. */
#include "mc_impl.h"

#include <math.h>
#include <string.h>
#include "union_find.h"

/* A directed edge as its undirected key (low index * n_vertices + high index) and whether
 * it runs from low to high. Sorted by key with an LSD radix sort (16-bit digits, as many
 * as the largest key needs). */
typedef struct {
    uint64_t key;
    uint32_t forward;
} half_edge;

static int radix_sort(half_edge *a, size_t n, uint64_t max_key)
{
    int passes = 0;
    for (uint64_t k = max_key; k; k >>= 16)
        passes++;
    half_edge *tmp = malloc(sizeof(half_edge) * (n ? n : 1));
    size_t *count = malloc(sizeof(size_t) * 65536);
    if (!tmp || !count) {
        free(tmp);
        free(count);
        return 0;
    }
    for (int pass = 0; pass < passes; pass++) {
        int shift = 16 * pass;
        memset(count, 0, sizeof(size_t) * 65536);
        for (size_t i = 0; i < n; i++)
            count[(a[i].key >> shift) & 0xffff]++;
        size_t sum = 0;
        for (int d = 0; d < 65536; d++) {
            size_t c = count[d];
            count[d] = sum;
            sum += c;
        }
        for (size_t i = 0; i < n; i++)
            tmp[count[(a[i].key >> shift) & 0xffff]++] = a[i];
        memcpy(a, tmp, sizeof(half_edge) * n);
    }
    free(tmp);
    free(count);
    return 1;
}

/* Edge statistics; also counts distinct edges and used vertices for the Euler number. */
static ins_mc_status edge_stats(ins_mc_edge_report *r, int64_t *n_used, const uint32_t *tri,
                                size_t nt, size_t nv)
{
    memset(r, 0, sizeof *r);
    INS_MC_ASSERT(tri || nt == 0);
    half_edge *he = malloc(sizeof(half_edge) * (nt ? 3 * nt : 1));
    uint8_t *used = calloc(nv ? nv : 1, 1);
    if (!he || !used) {
        free(he);
        free(used);
        return mc_fail(INS_MC_ERR_NOMEM, "out of memory for %zu triangles", nt);
    }
    /* Indices are uint32: span <= 2^32, and span * span - 1 wraps to the right maximum. */
    uint64_t span = nv > 0xffffffffull ? (1ull << 32) : (uint64_t)nv;
    size_t n = 0;
    for (size_t t = 0; t < nt; t++) {
        const uint32_t *v = tri + 3 * t;
        if (v[0] >= nv || v[1] >= nv || v[2] >= nv) {
            free(he);
            free(used);
            return mc_fail(INS_MC_ERR_INVALID, "triangle %zu indexes past %zu vertices", t, nv);
        }
        used[v[0]] = used[v[1]] = used[v[2]] = 1;
        if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0]) {
            r->n_degenerate_triangles++;
            continue;
        }
        for (int k = 0; k < 3; k++) {
            uint32_t a = v[k], b = v[(k + 1) % 3];
            he[n].key = a < b ? (uint64_t)a * span + b : (uint64_t)b * span + a;
            he[n++].forward = a < b;
        }
    }
    if (!radix_sort(he, n, span * span - 1)) {
        free(he);
        free(used);
        return mc_fail(INS_MC_ERR_NOMEM, "out of memory for %zu edges", n);
    }
    for (size_t i = 0; i < n;) {
        size_t j = i, fwd = 0;
        for (; j < n && he[j].key == he[i].key; j++)
            fwd += he[j].forward;
        size_t c = j - i;
        r->n_edges++;
        if (c == 1)
            r->n_boundary_edges++;
        else if (c > 2)
            r->n_nonmanifold_edges++;
        else if (fwd != 1)
            r->n_misoriented_edges++;
        i = j;
    }
    r->watertight = r->n_boundary_edges == 0 && r->n_nonmanifold_edges == 0 &&
                    r->n_misoriented_edges == 0 && r->n_degenerate_triangles == 0;
    int64_t u = 0;
    for (size_t i = 0; i < nv; i++)
        u += used[i];
    *n_used = u;
    free(he);
    free(used);
    return INS_MC_OK;
}

ins_mc_status ins_mc_check_watertight(ins_mc_edge_report *report, const uint32_t *triangles,
                                      size_t n_triangles, size_t n_vertices)
{
    INS_MC_ASSERT(report);
    int64_t used;
    return edge_stats(report, &used, triangles, n_triangles, n_vertices);
}

ins_mc_status ins_mc_euler_characteristic(int64_t *chi, const uint32_t *triangles,
                                          size_t n_triangles, size_t n_vertices)
{
    INS_MC_ASSERT(chi);
    ins_mc_edge_report r;
    int64_t used;
    ins_mc_status st = edge_stats(&r, &used, triangles, n_triangles, n_vertices);
    if (st == INS_MC_OK)
        *chi = used - r.n_edges + (int64_t)n_triangles;
    return st;
}

ins_mc_status ins_mc_count_components(int64_t *n_components, const uint32_t *triangles,
                                      size_t n_triangles, size_t n_vertices)
{
    INS_MC_ASSERT(n_components && (triangles || n_triangles == 0));
    uint32_t *parent = malloc(sizeof(uint32_t) * (n_vertices ? n_vertices : 1));
    uint8_t *used = calloc(n_vertices ? n_vertices : 1, 1);
    if (!parent || !used) {
        free(parent);
        free(used);
        return mc_fail(INS_MC_ERR_NOMEM, "out of memory for %zu vertices", n_vertices);
    }
    for (size_t i = 0; i < n_vertices; i++)
        parent[i] = (uint32_t)i;
    for (size_t t = 0; t < n_triangles; t++) {
        const uint32_t *v = triangles + 3 * t;
        if (v[0] >= n_vertices || v[1] >= n_vertices || v[2] >= n_vertices) {
            free(parent);
            free(used);
            return mc_fail(INS_MC_ERR_INVALID, "triangle %zu indexes past %zu vertices", t,
                           n_vertices);
        }
        used[v[0]] = used[v[1]] = used[v[2]] = 1;
        for (int k = 1; k < 3; k++) {
            ins_uf_union(parent, v[0], v[k]);
        }
    }
    int64_t n = 0;
    for (size_t i = 0; i < n_vertices; i++)
        n += used[i] && ins_uf_find(parent, (uint32_t)i) == i;
    *n_components = n;
    free(parent);
    free(used);
    return INS_MC_OK;
}

double ins_mc_enclosed_volume(const float *vertices, size_t n_vertices, const uint32_t *triangles,
                              size_t n_triangles)
{
    INS_MC_ASSERT((vertices || n_vertices == 0) && (triangles || n_triangles == 0));
    if (n_triangles == 0)
        return 0;
    for (size_t i = 0; i < 3 * n_triangles; i++)
        if (triangles[i] >= n_vertices)
            return NAN;
    /* Relative to the first vertex: the sum is the same, with less cancellation. */
    const float *o = vertices + 3 * (size_t)triangles[0];
    double vol = 0;
    for (size_t t = 0; t < n_triangles; t++) {
        double p[3][3];
        for (int k = 0; k < 3; k++) {
            uint32_t v = triangles[3 * t + k];
            for (int b = 0; b < 3; b++)
                p[k][b] = (double)vertices[3 * (size_t)v + b] - (double)o[b];
        }
        vol += p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) -
               p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
               p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0]);
    }
    return vol / 6.0;
}
