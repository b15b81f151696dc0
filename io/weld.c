/* Welding coincident vertices: a uniform grid of cells `tolerance` wide, sorted, so
 * each vertex compares only with the vertices of its 27 neighbouring cells; a
 * union-find whose root is always the lowest index, so numbering by first
 * occurrence needs one pass. */
#include "ins_io_impl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "union_find.h"

typedef struct weld_entry {
    double cell[3]; /* floor(p / tolerance), or p itself for tolerance 0 */
    uint32_t vertex;
} weld_entry;

static int entry_compare(const void *pa, const void *pb)
{
    const weld_entry *a = pa, *b = pb;
    for (int i = 0; i < 3; i++) {
        if (a->cell[i] != b->cell[i]) {
            return a->cell[i] < b->cell[i] ? -1 : 1;
        }
    }
    return (a->vertex > b->vertex) - (a->vertex < b->vertex);
}

/* First entry whose cell is not below `cell`. */
static size_t lower_bound(const weld_entry *entries, size_t n, const double cell[3])
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        const double *c = entries[mid].cell;
        int below = c[0] < cell[0] ||
                    (c[0] == cell[0] && (c[1] < cell[1] || (c[1] == cell[1] && c[2] < cell[2])));
        if (below) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    return lo;
}

size_t ins_io_weld_positions(uint32_t *map, const float *positions, size_t num_vertices,
                             double tolerance)
{
    INS_IO_ASSERT(map && (positions || num_vertices == 0));
    INS_IO_ASSERT(tolerance >= 0.0 && isfinite(tolerance));
    INS_IO_ASSERT(num_vertices <= UINT32_MAX);
    if (num_vertices == 0) {
        return 0;
    }
    weld_entry *entries = malloc(num_vertices * sizeof *entries);
    if (!entries) {
        ins_io_fail(INS_IO_STATUS_NO_MEMORY, "out of memory welding %zu vertices", num_vertices);
        return 0;
    }
    for (size_t v = 0; v < num_vertices; v++) {
        for (int i = 0; i < 3; i++) {
            double p = positions[3 * v + i];
            INS_IO_ASSERT(isfinite(p));
            entries[v].cell[i] = tolerance > 0.0 ? floor(p / tolerance) : p;
        }
        entries[v].vertex = (uint32_t)v;
        map[v] = (uint32_t)v; /* map doubles as the union-find forest */
    }
    qsort(entries, num_vertices, sizeof *entries, entry_compare);

    int reach = tolerance > 0.0 ? 1 : 0;
    double tol2 = tolerance * tolerance;
    for (size_t e = 0; e < num_vertices; e++) {
        uint32_t v = entries[e].vertex;
        const float *p = positions + 3 * (size_t)v;
        for (int dx = -reach; dx <= reach; dx++) {
            for (int dy = -reach; dy <= reach; dy++) {
                for (int dz = -reach; dz <= reach; dz++) {
                    double cell[3] = {entries[e].cell[0] + dx, entries[e].cell[1] + dy,
                                      entries[e].cell[2] + dz};
                    for (size_t f = lower_bound(entries, num_vertices, cell);
                         f < num_vertices && entries[f].cell[0] == cell[0] &&
                         entries[f].cell[1] == cell[1] && entries[f].cell[2] == cell[2];
                         f++) {
                        uint32_t u = entries[f].vertex;
                        if (u <= v) {
                            continue; /* each pair once */
                        }
                        const float *q = positions + 3 * (size_t)u;
                        double d0 = (double)p[0] - q[0], d1 = (double)p[1] - q[1],
                               d2 = (double)p[2] - q[2];
                        if (d0 * d0 + d1 * d1 + d2 * d2 <= tol2) {
                            ins_uf_union(map, u, v);
                        }
                    }
                }
            }
        }
    }
    free(entries);

    /* Every parent link points to a lower vertex and a set's root is its lowest one,
     * so in ascending order map[map[v]] is already final: first v's root, then (once
     * roots are renumbered, in order of first occurrence) v's welded index. */
    for (size_t v = 0; v < num_vertices; v++) {
        map[v] = map[map[v]];
    }
    size_t count = 0;
    for (size_t v = 0; v < num_vertices; v++) {
        map[v] = map[v] == v ? (uint32_t)count++ : map[map[v]];
    }
    return count;
}
