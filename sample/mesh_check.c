/* Mesh validation, and what the winding number sees of a mesh's holes.
 *
 * Edges are keyed by vertex position (vertices at the same coordinates count as one), so a
 * seam of duplicated vertices is not a hole. Each undirected edge gets its number of face
 * uses and its net direction (uses lo -> hi minus uses hi -> lo). An edge whose net
 * direction is not 0 is on the boundary of the surface as a chain: a hole's border (1 use),
 * a flipped face's edges (2 uses the same way) or an unpaired use of a non-manifold edge.
 * Those edges, and only those, make the winding number fractional: for a mesh with none
 * (a closed one, also closed pieces touching along an edge) it is an integer off the
 * surface. Their connected pieces (loops) each span a vector area
 * A = 1/2 sum over the loop of x_a x x_b, the same for every surface bounded by the loop,
 * so |A| is the area of the flattest patch that would close it and a lower bound of the
 * area missing. The summed |A| over the loops, as a share of the surface closed by those
 * patches (mesh area + summed |A|), is what the refusal bound compares (sample/README.md,
 * "Open meshes", has the measurements behind it). */
#include "ins_sample_impl.h"

#include <string.h>
#include "union_find.h"

ins_sample_status sample_mesh_validate(const float *vertices, size_t num_vertices,
                                       const uint32_t *faces, size_t num_faces)
{
    INS_SAMPLE_ASSERT(vertices || num_vertices == 0);
    INS_SAMPLE_ASSERT(faces || num_faces == 0);
    if (num_vertices == 0 || num_faces == 0) {
        return ins_sample_fail(INS_SAMPLE_STATUS_INVALID, "empty mesh: %zu vertices, %zu faces",
                               num_vertices, num_faces);
    }
    if (num_faces > UINT32_MAX / 4) {
        return ins_sample_fail(INS_SAMPLE_STATUS_INVALID, "mesh has %zu faces; at most %u",
                               num_faces, UINT32_MAX / 4);
    }
    if (num_vertices > UINT32_MAX) {
        return ins_sample_fail(INS_SAMPLE_STATUS_INVALID, "mesh has %zu vertices; at most %u",
                               num_vertices, UINT32_MAX);
    }
    for (size_t v = 0; v < 3 * num_vertices; v++) {
        if (!isfinite(vertices[v])) {
            return ins_sample_fail(INS_SAMPLE_STATUS_INVALID,
                                   "vertex %zu has a non-finite coordinate", v / 3);
        }
    }
    for (size_t f = 0; f < num_faces; f++) {
        const uint32_t *t = faces + 3 * f;
        for (int k = 0; k < 3; k++) {
            if (t[k] >= num_vertices) {
                return ins_sample_fail(INS_SAMPLE_STATUS_INVALID,
                                       "face %zu uses vertex %u; the mesh has %zu vertices", f,
                                       t[k], num_vertices);
            }
        }
        if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) {
            return ins_sample_fail(INS_SAMPLE_STATUS_INVALID,
                                   "face %zu repeats a vertex (%u, %u, %u)", f, t[0], t[1], t[2]);
        }
    }
    return INS_SAMPLE_STATUS_OK;
}

/* One directed edge of a face: the undirected key (lo << 32 | hi) of the position-welded
 * vertices and whether the face goes lo -> hi (forward = 1) or hi -> lo. */
typedef struct edge_use {
    uint64_t key;
    uint32_t face;
    uint32_t forward;
} edge_use;

static int edge_use_cmp(const void *pa, const void *pb)
{
    const edge_use *a = pa, *b = pb;
    if (a->key != b->key) return a->key < b->key ? -1 : 1;
    if (a->forward != b->forward) return a->forward < b->forward ? -1 : 1;
    return a->face < b->face ? -1 : (a->face > b->face);
}

/* A vertex's position and index, sorted to find vertices at the same coordinates. */
typedef struct keyed_vertex {
    float x[3];
    uint32_t index;
} keyed_vertex;

static int keyed_vertex_cmp(const void *pa, const void *pb)
{
    const keyed_vertex *a = pa, *b = pb;
    for (int k = 0; k < 3; k++) {
        if (a->x[k] != b->x[k]) return a->x[k] < b->x[k] ? -1 : 1;
    }
    return a->index < b->index ? -1 : (a->index > b->index);
}

/* canon[v] = the lowest index of the vertices at v's coordinates (-0 and 0 are the same). */
static int weld_by_position(uint32_t *canon, const float *vertices, size_t nv)
{
    keyed_vertex *kv = malloc(nv * sizeof *kv);
    if (!kv) return 0;
    for (size_t v = 0; v < nv; v++) {
        memcpy(kv[v].x, vertices + 3 * v, sizeof kv[v].x);
        kv[v].index = (uint32_t)v;
    }
    qsort(kv, nv, sizeof *kv, keyed_vertex_cmp);
    for (size_t i = 0; i < nv;) {
        size_t j = i + 1;
        while (j < nv && kv[j].x[0] == kv[i].x[0] && kv[j].x[1] == kv[i].x[1] &&
               kv[j].x[2] == kv[i].x[2])
            j++;
        for (size_t k = i; k < j; k++) canon[kv[k].index] = kv[i].index; /* lowest: ties by index */
        i = j;
    }
    free(kv);
    return 1;
}

/* An edge of the surface's boundary: welded endpoints lo < hi and net direction (uses
 * lo -> hi minus uses hi -> lo, not 0). */
typedef struct open_edge {
    uint32_t lo, hi;
    int32_t net;
} open_edge;

/* Loops, length and vector areas of the open edges oe[n]: fills those fields of r.
 * Returns 0 when out of memory. */
static int measure_boundary(ins_sample_mesh_report *r, const open_edge *oe, size_t n,
                            const float *vertices, size_t nv)
{
    if (n == 0) return 1;
    uint32_t *parent = malloc(nv * sizeof *parent);
    uint32_t *slot = malloc(nv * sizeof *slot); /* per root: its loop's index, or UINT32_MAX */
    double *acc = calloc(3 * n, sizeof *acc);   /* per loop: the summed net * x_a x x_b */
    if (!parent || !slot || !acc) {
        free(parent);
        free(slot);
        free(acc);
        return 0;
    }
    for (size_t v = 0; v < nv; v++) {
        parent[v] = (uint32_t)v;
        slot[v] = UINT32_MAX;
    }
    for (size_t i = 0; i < n; i++) ins_uf_union(parent, oe[i].lo, oe[i].hi);
    size_t loops = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t root = ins_uf_find(parent, oe[i].lo);
        if (slot[root] == UINT32_MAX) slot[root] = (uint32_t)loops++;
        double *x = acc + 3 * (size_t)slot[root];
        /* Relative to a vertex of the loop: a loop is a closed chain, so its vector area
         * does not depend on the origin, and near the loop it rounds less. */
        const float *o = vertices + 3 * (size_t)root, *pa = vertices + 3 * (size_t)oe[i].lo,
                    *pb = vertices + 3 * (size_t)oe[i].hi;
        double a[3], b[3], m = oe[i].net;
        for (int k = 0; k < 3; k++) {
            a[k] = (double)pa[k] - o[k];
            b[k] = (double)pb[k] - o[k];
        }
        x[0] += m * (a[1] * b[2] - a[2] * b[1]);
        x[1] += m * (a[2] * b[0] - a[0] * b[2]);
        x[2] += m * (a[0] * b[1] - a[1] * b[0]);
        double d[3] = {(double)pb[0] - pa[0], (double)pb[1] - pa[1], (double)pb[2] - pa[2]};
        r->boundary_length += fabs(m) * sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }
    for (size_t l = 0; l < loops; l++) {
        const double *x = acc + 3 * l;
        r->hole_area += 0.5 * sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    }
    r->loops = loops;
    free(parent);
    free(slot);
    free(acc);
    return 1;
}

ins_sample_status ins_sample_mesh_inspect(ins_sample_mesh_report *report, const float *vertices,
                                          size_t num_vertices, const uint32_t *faces,
                                          size_t num_faces)
{
    INS_SAMPLE_ASSERT(report);
    memset(report, 0, sizeof *report);
    ins_sample_status s = sample_mesh_validate(vertices, num_vertices, faces, num_faces);
    if (s != INS_SAMPLE_STATUS_OK) return s;
    ins_sample_mesh_report *r = report;
    size_t n = 3 * num_faces;
    uint32_t *canon = malloc(num_vertices * sizeof *canon);
    edge_use *e = malloc(n * sizeof *e);
    open_edge *oe = NULL;
    if (!canon || !e || !weld_by_position(canon, vertices, num_vertices)) goto no_memory;
    size_t m = 0;
    for (size_t f = 0; f < num_faces; f++) {
        const uint32_t *t = faces + 3 * f;
        r->area += sample_triangle_area(vertices + 3 * (size_t)t[0], vertices + 3 * (size_t)t[1],
                                 vertices + 3 * (size_t)t[2]);
        for (int k = 0; k < 3; k++) {
            uint32_t a = canon[t[k]], b = canon[t[(k + 1) % 3]];
            if (a == b) continue; /* two corners at one position: an edge of length 0 */
            uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
            e[m++] = (edge_use){((uint64_t)lo << 32) | hi, (uint32_t)f, a < b};
        }
    }
    qsort(e, m, sizeof *e, edge_use_cmp);

    size_t num_open = 0, cap_open = 0;
    for (size_t i = 0; i < m;) {
        size_t j = i + 1;
        int32_t net = e[i].forward ? 1 : -1;
        while (j < m && e[j].key == e[i].key) net += e[j++].forward ? 1 : -1;
        uint32_t lo = (uint32_t)(e[i].key >> 32), hi = (uint32_t)(e[i].key & 0xffffffffu);
        uint32_t face = e[i].face;
        const char *what = NULL;
        if (j - i == 1) {
            r->boundary_edges++;
            what = "is in 1 face (a hole or open boundary)";
        } else if (j - i > 2) {
            r->nonmanifold_edges++;
            what = "is in 3 or more faces (non-manifold)";
        } else if (net != 0) {
            r->flipped_edges++;
            what = "is traversed the same way by both its faces (a flipped face)";
        }
        if (what && !r->first[0]) {
            snprintf(r->first, sizeof r->first, "edge (%u, %u) of face %u %s", lo, hi, face, what);
        }
        if (net != 0) {
            if (num_open == cap_open) {
                cap_open = cap_open ? 2 * cap_open : 64;
                open_edge *grown = realloc(oe, cap_open * sizeof *oe);
                if (!grown) goto no_memory;
                oe = grown;
            }
            oe[num_open++] = (open_edge){lo, hi, net};
        }
        i = j;
    }
    r->open_edges = num_open;
    r->watertight = !r->boundary_edges && !r->nonmanifold_edges && !r->flipped_edges;
    if (!measure_boundary(r, oe, num_open, vertices, num_vertices)) goto no_memory;
    /* Of the surface closed: the mesh plus the patches that would close its holes. */
    double closed = r->area + r->hole_area;
    r->hole_fraction = closed > 0 ? r->hole_area / closed : 0;
    free(canon);
    free(e);
    free(oe);
    return INS_SAMPLE_STATUS_OK;

no_memory:
    free(canon);
    free(e);
    free(oe);
    memset(report, 0, sizeof *report);
    return ins_sample_fail(INS_SAMPLE_STATUS_NO_MEMORY, "mesh check: out of memory (%zu faces)",
                           num_faces);
}

ins_sample_status ins_sample_mesh_check(ins_sample_mesh_report *report, const float *vertices,
                                        size_t num_vertices, const uint32_t *faces,
                                        size_t num_faces)
{
    ins_sample_mesh_report local;
    ins_sample_mesh_report *r = report ? report : &local;
    ins_sample_status s = ins_sample_mesh_inspect(r, vertices, num_vertices, faces, num_faces);
    if (s != INS_SAMPLE_STATUS_OK) return s;
    if (r->hole_fraction > INS_SAMPLE_MAX_HOLE_FRACTION) {
        return ins_sample_fail(INS_SAMPLE_STATUS_TOO_OPEN,
                               "mesh has holes too large to label by winding number: %zu boundary, "
                               "%zu non-manifold, %zu inconsistently oriented edges in %zu loop%s "
                               "span %.3g%% of its surface area (at most %g%%); first: %s",
                               r->boundary_edges, r->nonmanifold_edges, r->flipped_edges, r->loops,
                               r->loops == 1 ? "" : "s", 100 * r->hole_fraction,
                               100 * INS_SAMPLE_MAX_HOLE_FRACTION, r->first);
    }
    return INS_SAMPLE_STATUS_OK;
}
