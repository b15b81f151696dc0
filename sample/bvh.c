/* The AABB tree: build (median splits on the longest axis of the centroids' box), the
 * per-node winding-number expansion, and closest-point queries. */
#include "ins_sample_impl.h"

#include <float.h>
#include <omp.h>
#include <string.h>

#define STACK_DEPTH 128

typedef struct keyed {
    float key;
    uint32_t face;
} keyed;

static int keyed_cmp(const void *pa, const void *pb)
{
    const keyed *a = pa, *b = pb;
    if (a->key != b->key) return a->key < b->key ? -1 : 1;
    return a->face < b->face ? -1 : (a->face > b->face);
}

typedef struct build_state {
    sample_node *nodes;
    size_t num_nodes;
    uint32_t *order; /* [F] faces in tree order */
    const float *centroids;
    keyed *scratch;     /* [F] */
    uint32_t *range_lo; /* [2F] first face (tree order) under each node */
    uint32_t *range_hi;
} build_state;

/* Splits order[lo, hi) under node `at` until leaves hold SAMPLE_LEAF_SIZE faces. Depth is
 * at most log2(F) + 1, since each split halves the range. */
static void build_node(build_state *b, size_t at, uint32_t lo, uint32_t hi)
{
    b->range_lo[at] = lo;
    b->range_hi[at] = hi;
    if (hi - lo <= SAMPLE_LEAF_SIZE) {
        b->nodes[at].first = lo;
        b->nodes[at].count = hi - lo;
        return;
    }
    float cmin[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, cmax[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
    for (uint32_t i = lo; i < hi; i++) {
        const float *c = b->centroids + 3 * (size_t)b->order[i];
        for (int k = 0; k < 3; k++) {
            cmin[k] = fminf(cmin[k], c[k]);
            cmax[k] = fmaxf(cmax[k], c[k]);
        }
    }
    int axis = 0;
    for (int k = 1; k < 3; k++) {
        if (cmax[k] - cmin[k] > cmax[axis] - cmin[axis]) axis = k;
    }
    /* Sorting by (centroid, face index) is a total order: the tree is a function of the mesh. */
    for (uint32_t i = lo; i < hi; i++) {
        b->scratch[i].key = b->centroids[3 * (size_t)b->order[i] + axis];
        b->scratch[i].face = b->order[i];
    }
    qsort(b->scratch + lo, hi - lo, sizeof *b->scratch, keyed_cmp);
    for (uint32_t i = lo; i < hi; i++) b->order[i] = b->scratch[i].face;

    uint32_t mid = lo + (hi - lo) / 2;
    size_t left = b->num_nodes;
    b->num_nodes += 2;
    b->nodes[at].first = (uint32_t)left;
    b->nodes[at].count = 0;
    build_node(b, left, lo, mid);
    build_node(b, left + 1, mid, hi);
}

/* Area vector (half the cross product) and centroid of a triangle [3, 3]. */
static void triangle_area_centroid(const float *t, double n[3], double c[3])
{
    double e1[3], e2[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = (double)t[3 + k] - t[k];
        e2[k] = (double)t[6 + k] - t[k];
        c[k] = ((double)t[k] + t[3 + k] + t[6 + k]) / 3.0;
    }
    n[0] = 0.5 * (e1[1] * e2[2] - e1[2] * e2[1]);
    n[1] = 0.5 * (e1[2] * e2[0] - e1[0] * e2[2]);
    n[2] = 0.5 * (e1[0] * e2[1] - e1[1] * e2[0]);
}

/* Fills boxes and expansions; children have larger indices than parents, so a reverse
 * pass sees children first. */
static void fill_nodes(ins_sample_tree *t, const build_state *b, double *node_area)
{
    for (size_t at = t->num_nodes; at-- > 0;) {
        sample_node *nd = &t->nodes[at];
        memset(nd->centre, 0, sizeof nd->centre);
        memset(nd->normal, 0, sizeof nd->normal);
        if (nd->count > 0) {
            double area = 0, c[3] = {0, 0, 0}, plain[3] = {0, 0, 0};
            for (uint32_t f = nd->first; f < nd->first + nd->count; f++) {
                double n[3], x[3];
                triangle_area_centroid(t->triangles + 9 * (size_t)f, n, x);
                double a = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                area += a;
                for (int k = 0; k < 3; k++) {
                    c[k] += a * x[k];
                    plain[k] += x[k];
                    nd->normal[k] += n[k];
                }
            }
            for (int k = 0; k < 3; k++) {
                nd->centre[k] = area > 0 ? c[k] / area : plain[k] / nd->count;
            }
            node_area[at] = area;
        } else {
            const sample_node *ch[2] = {&t->nodes[nd->first], &t->nodes[nd->first + 1]};
            double a0 = node_area[nd->first], a1 = node_area[nd->first + 1];
            double area = a0 + a1;
            for (int k = 0; k < 3; k++) {
                nd->centre[k] = area > 0 ? (a0 * ch[0]->centre[k] + a1 * ch[1]->centre[k]) / area
                                         : 0.5 * (ch[0]->centre[k] + ch[1]->centre[k]);
            }
            for (int i = 0; i < 3; i++) nd->normal[i] = ch[0]->normal[i] + ch[1]->normal[i];
            node_area[at] = area;
        }
        /* Box and radius from the node's faces (a contiguous range in tree order). */
        double r2 = 0;
        for (int k = 0; k < 3; k++) {
            nd->box_min[k] = FLT_MAX;
            nd->box_max[k] = -FLT_MAX;
        }
        for (uint32_t f = b->range_lo[at]; f < b->range_hi[at]; f++) {
            const float *v = t->triangles + 9 * (size_t)f;
            for (int c = 0; c < 3; c++) {
                double d2 = 0;
                for (int k = 0; k < 3; k++) {
                    nd->box_min[k] = fminf(nd->box_min[k], v[3 * c + k]);
                    nd->box_max[k] = fmaxf(nd->box_max[k], v[3 * c + k]);
                    double d = v[3 * c + k] - nd->centre[k];
                    d2 += d * d;
                }
                r2 = fmax(r2, d2);
            }
        }
        nd->radius = sqrt(r2);
    }
}

ins_sample_status ins_sample_tree_build(ins_sample_tree **out, const float *vertices,
                                        size_t num_vertices, const uint32_t *faces,
                                        size_t num_faces)
{
    INS_SAMPLE_ASSERT(out);
    *out = NULL;
    ins_sample_status s = sample_mesh_validate(vertices, num_vertices, faces, num_faces);
    if (s != INS_SAMPLE_STATUS_OK) {
        return s;
    }
    size_t max_nodes = 2 * num_faces;
    ins_sample_tree *t = calloc(1, sizeof *t);
    float *centroids = malloc(3 * num_faces * sizeof *centroids);
    build_state b = {
        .nodes = calloc(max_nodes, sizeof(sample_node)),
        .num_nodes = 1,
        .order = malloc(num_faces * sizeof(uint32_t)),
        .centroids = centroids,
        .scratch = malloc(num_faces * sizeof(keyed)),
        .range_lo = malloc(max_nodes * sizeof(uint32_t)),
        .range_hi = malloc(max_nodes * sizeof(uint32_t)),
    };
    double *node_area = malloc(max_nodes * sizeof *node_area); /* scratch of fill_nodes */
    if (t) t->triangles = malloc(9 * num_faces * sizeof(float));
    if (!t || !t->triangles || !centroids || !b.nodes || !b.order || !b.scratch || !b.range_lo ||
        !b.range_hi || !node_area) {
        if (t) free(t->triangles);
        free(t);
        free(centroids);
        free(b.nodes);
        free(b.order);
        free(b.scratch);
        free(b.range_lo);
        free(b.range_hi);
        free(node_area);
        return ins_sample_fail(INS_SAMPLE_STATUS_NO_MEMORY, "tree: out of memory (%zu faces)",
                               num_faces);
    }
    for (size_t f = 0; f < num_faces; f++) {
        b.order[f] = (uint32_t)f;
        for (int k = 0; k < 3; k++) {
            centroids[3 * f + k] = (vertices[3 * (size_t)faces[3 * f] + k] +
                                    vertices[3 * (size_t)faces[3 * f + 1] + k] +
                                    vertices[3 * (size_t)faces[3 * f + 2] + k]) /
                                   3.0f;
        }
    }
    build_node(&b, 0, 0, (uint32_t)num_faces);

    t->num_faces = num_faces;
    t->num_nodes = b.num_nodes; /* 2F - 1 at most */
    sample_node *fit = realloc(b.nodes, b.num_nodes * sizeof *fit);
    t->nodes = fit ? fit : b.nodes;
    for (size_t i = 0; i < num_faces; i++) {
        const uint32_t *tri = faces + 3 * (size_t)b.order[i];
        for (int c = 0; c < 3; c++) {
            memcpy(t->triangles + 9 * i + 3 * c, vertices + 3 * (size_t)tri[c], 3 * sizeof(float));
        }
    }
    fill_nodes(t, &b, node_area);
    t->area = 0;
    for (size_t i = 0; i < num_faces; i++) {
        double n[3], x[3];
        triangle_area_centroid(t->triangles + 9 * i, n, x);
        t->area += sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    }
    /* The vertices' box, not the faces': an unused vertex still counts, as a user expects. */
    for (int k = 0; k < 3; k++) {
        t->box_min[k] = FLT_MAX;
        t->box_max[k] = -FLT_MAX;
    }
    for (size_t v = 0; v < num_vertices; v++) {
        for (int k = 0; k < 3; k++) {
            t->box_min[k] = fminf(t->box_min[k], vertices[3 * v + k]);
            t->box_max[k] = fmaxf(t->box_max[k], vertices[3 * v + k]);
        }
    }
    free(centroids);
    free(b.order);
    free(b.scratch);
    free(b.range_lo);
    free(b.range_hi);
    free(node_area);
    *out = t;
    return INS_SAMPLE_STATUS_OK;
}

void ins_sample_tree_free(ins_sample_tree *tree)
{
    if (!tree) return;
    free(tree->nodes);
    free(tree->triangles);
    free(tree);
}

void ins_sample_tree_info(const ins_sample_tree *tree, double *area, float *box_min, float *box_max)
{
    INS_SAMPLE_ASSERT(tree);
    if (area) *area = tree->area;
    if (box_min) memcpy(box_min, tree->box_min, sizeof tree->box_min);
    if (box_max) memcpy(box_max, tree->box_max, sizeof tree->box_max);
}

/* ---- closest points ----------------------------------------------------------------- */

static double dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* The point of triangle (a, b, c) nearest to p, by the Voronoi regions of its vertices,
 * edges and face (as in Ericson, Real-Time Collision Detection, 5.1.5). */
static void closest_on_triangle(const float *t, const double p[3], double out[3])
{
    double a[3], b[3], c[3], ab[3], ac[3], ap[3];
    for (int k = 0; k < 3; k++) {
        a[k] = t[k];
        b[k] = t[3 + k];
        c[k] = t[6 + k];
        ab[k] = b[k] - a[k];
        ac[k] = c[k] - a[k];
        ap[k] = p[k] - a[k];
    }
    double d1 = dot3(ab, ap), d2 = dot3(ac, ap);
    if (d1 <= 0 && d2 <= 0) {
        memcpy(out, a, sizeof a);
        return;
    }
    double bp[3] = {p[0] - b[0], p[1] - b[1], p[2] - b[2]};
    double d3 = dot3(ab, bp), d4 = dot3(ac, bp);
    if (d3 >= 0 && d4 <= d3) {
        memcpy(out, b, sizeof b);
        return;
    }
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        double v = d1 / (d1 - d3);
        for (int k = 0; k < 3; k++) out[k] = a[k] + v * ab[k];
        return;
    }
    double cp[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
    double d5 = dot3(ab, cp), d6 = dot3(ac, cp);
    if (d6 >= 0 && d5 <= d6) {
        memcpy(out, c, sizeof c);
        return;
    }
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        double w = d2 / (d2 - d6);
        for (int k = 0; k < 3; k++) out[k] = a[k] + w * ac[k];
        return;
    }
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        for (int k = 0; k < 3; k++) out[k] = b[k] + w * (c[k] - b[k]);
        return;
    }
    double denom = va + vb + vc;
    if (!(denom > 0)) { /* a degenerate triangle: its nearest vertex is good enough */
        double da = dot3(ap, ap), db = dot3(bp, bp), dc = dot3(cp, cp);
        const double *best = da <= db && da <= dc ? a : (db <= dc ? b : c);
        memcpy(out, best, 3 * sizeof(double));
        return;
    }
    double v = vb / denom, w = vc / denom;
    for (int k = 0; k < 3; k++) out[k] = a[k] + v * ab[k] + w * ac[k];
}

static double box_dist2(const sample_node *nd, const double p[3])
{
    double d2 = 0;
    for (int k = 0; k < 3; k++) {
        double d = 0;
        if (p[k] < nd->box_min[k])
            d = nd->box_min[k] - p[k];
        else if (p[k] > nd->box_max[k])
            d = p[k] - nd->box_max[k];
        d2 += d * d;
    }
    return d2;
}

static void closest_one(const ins_sample_tree *t, const double p[3], double *dist2, double best[3])
{
    uint32_t stack[STACK_DEPTH];
    int top = 0;
    stack[top++] = 0;
    *dist2 = INFINITY;
    while (top > 0) {
        const sample_node *nd = &t->nodes[stack[--top]];
        if (box_dist2(nd, p) >= *dist2) continue;
        if (nd->count > 0) {
            for (uint32_t f = nd->first; f < nd->first + nd->count; f++) {
                double q[3];
                closest_on_triangle(t->triangles + 9 * (size_t)f, p, q);
                double d2 = (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) +
                            (q[2] - p[2]) * (q[2] - p[2]);
                if (d2 < *dist2) {
                    *dist2 = d2;
                    memcpy(best, q, sizeof q);
                }
            }
            continue;
        }
        /* Nearer child on top, so it is searched first and prunes the other. */
        uint32_t l = nd->first, r = nd->first + 1;
        double dl = box_dist2(&t->nodes[l], p), dr = box_dist2(&t->nodes[r], p);
        INS_SAMPLE_ASSERT(top + 2 <= STACK_DEPTH);
        if (dl <= dr) {
            stack[top++] = r;
            stack[top++] = l;
        } else {
            stack[top++] = l;
            stack[top++] = r;
        }
    }
}

void ins_sample_tree_closest(const ins_sample_tree *tree, float *distances, float *closest,
                             const float *points, size_t n, int num_threads)
{
    INS_SAMPLE_ASSERT(tree && distances && (points || n == 0));
    int threads = num_threads > 0 ? num_threads : omp_get_max_threads();
    long chunks = (long)sample_chunk_count(n);
#pragma omp parallel for schedule(dynamic) num_threads(threads)
    for (long c = 0; c < chunks; c++) {
        size_t end = sample_chunk_end(c, n);
        for (size_t i = (size_t)c * INS_SAMPLE_CHUNK; i < end; i++) {
            double p[3] = {points[3 * i], points[3 * i + 1], points[3 * i + 2]}, q[3], d2;
            closest_one(tree, p, &d2, q);
            distances[i] = (float)sqrt(d2);
            if (closest) {
                for (int k = 0; k < 3; k++) closest[3 * i + k] = (float)q[k];
            }
        }
    }
}
