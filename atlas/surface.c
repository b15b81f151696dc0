/* Closest points on a triangle mesh: a binary BVH over the faces (median split of
 * centroids along the box's longest axis, up to 4 faces a leaf) and a depth-first,
 * nearest-child-first search pruned by box distance. Closest point on one triangle by
 * the Voronoi-region tests of Ericson (Real-Time Collision Detection, 5.1.5), in double. */
#include "atlas_impl.h"

#include <float.h>
#include <string.h>

#define LEAF_SIZE 4
#define MAX_DEPTH 64

typedef struct node {
    float lo[3], hi[3];
    uint32_t first; /* leaf: first entry in order[]; inner: index of the left child */
    uint32_t count; /* leaf: number of faces (> 0); inner: 0 (right child = left + 1) */
} node;

struct ins_atlas_surface {
    float *positions;  /* [num_vertices, 3] */
    uint32_t *faces;   /* [num_faces, 3] */
    size_t num_vertices, num_faces;
    uint32_t *order;   /* [num_faces], faces grouped by leaf */
    node *nodes;
    size_t num_nodes;
};

typedef struct build_ctx {
    ins_atlas_surface *s;
    float *centroids; /* [num_faces, 3] */
    int axis;
} build_ctx;

static _Thread_local const float *sort_keys;
static _Thread_local int sort_axis;

static int by_centroid(const void *a, const void *b)
{
    uint32_t i = *(const uint32_t *)a, j = *(const uint32_t *)b;
    float x = sort_keys[3 * (size_t)i + sort_axis], y = sort_keys[3 * (size_t)j + sort_axis];
    if (x != y) {
        return x < y ? -1 : 1;
    }
    return i < j ? -1 : (i > j);
}

static void face_bounds(const ins_atlas_surface *s, uint32_t f, float *lo, float *hi)
{
    for (int k = 0; k < 3; k++) {
        const float *p = s->positions + 3 * (size_t)s->faces[3 * (size_t)f + k];
        for (int a = 0; a < 3; a++) {
            lo[a] = fminf(lo[a], p[a]);
            hi[a] = fmaxf(hi[a], p[a]);
        }
    }
}

/* Fills node `at` for order[first .. first + count). Nodes are allocated depth-first
 * with both children adjacent; *next is the next free node. */
static void build_node(build_ctx *c, size_t at, uint32_t first, uint32_t count, size_t *next)
{
    ins_atlas_surface *s = c->s;
    node *n = &s->nodes[at];
    for (int a = 0; a < 3; a++) {
        n->lo[a] = FLT_MAX;
        n->hi[a] = -FLT_MAX;
    }
    float clo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, chi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
    for (uint32_t i = first; i < first + count; i++) {
        face_bounds(s, s->order[i], n->lo, n->hi);
        const float *ct = c->centroids + 3 * (size_t)s->order[i];
        for (int a = 0; a < 3; a++) {
            clo[a] = fminf(clo[a], ct[a]);
            chi[a] = fmaxf(chi[a], ct[a]);
        }
    }
    if (count <= LEAF_SIZE) {
        n->first = first;
        n->count = count;
        return;
    }
    int axis = 0;
    for (int a = 1; a < 3; a++) {
        if (chi[a] - clo[a] > chi[axis] - clo[axis]) {
            axis = a;
        }
    }
    sort_keys = c->centroids;
    sort_axis = axis;
    qsort(s->order + first, count, sizeof *s->order, by_centroid);
    uint32_t half = count / 2;
    size_t left = *next;
    *next += 2;
    n->first = (uint32_t)left;
    n->count = 0;
    build_node(c, left, first, half, next);
    build_node(c, left + 1, first + half, count - half, next);
}

ins_status ins_atlas_surface_build(ins_atlas_surface **out, const float *positions,
                                   size_t num_vertices, const uint32_t *faces,
                                   size_t num_faces)
{
    ATLAS_ASSERT(out);
    *out = NULL;
    if (num_faces == 0 || num_vertices == 0) {
        return ins_fail(INS_ERR_INVALID, "surface: mesh has %zu vertices and %zu faces",
                        num_vertices, num_faces);
    }
    ATLAS_ASSERT(positions && faces);
    if (num_faces > UINT32_MAX / 2 || num_vertices > UINT32_MAX) {
        return ins_fail(INS_ERR_INVALID, "surface: %zu faces are too many", num_faces);
    }
    for (size_t i = 0; i < 3 * num_faces; i++) {
        if (faces[i] >= num_vertices) {
            return ins_fail(INS_ERR_INVALID, "surface: face %zu uses vertex %u of %zu", i / 3,
                            (unsigned)faces[i], num_vertices);
        }
    }
    for (size_t i = 0; i < 3 * num_vertices; i++) {
        if (!isfinite(positions[i])) {
            return ins_fail(INS_ERR_INVALID, "surface: vertex %zu is not finite", i / 3);
        }
    }
    ins_atlas_surface *s = calloc(1, sizeof *s);
    float *centroids = malloc(num_faces * 3 * sizeof *centroids);
    if (s) {
        s->positions = malloc(num_vertices * 3 * sizeof *s->positions);
        s->faces = malloc(num_faces * 3 * sizeof *s->faces);
        s->order = malloc(num_faces * sizeof *s->order);
        s->nodes = malloc(2 * num_faces * sizeof *s->nodes);
    }
    if (!s || !centroids || !s->positions || !s->faces || !s->order || !s->nodes) {
        free(centroids);
        ins_atlas_surface_free(s);
        return ins_fail(INS_ERR_NOMEM, "surface: out of memory for %zu faces", num_faces);
    }
    memcpy(s->positions, positions, num_vertices * 3 * sizeof *positions);
    memcpy(s->faces, faces, num_faces * 3 * sizeof *faces);
    s->num_vertices = num_vertices;
    s->num_faces = num_faces;
    for (size_t f = 0; f < num_faces; f++) {
        s->order[f] = (uint32_t)f;
        for (int a = 0; a < 3; a++) {
            float sum = 0;
            for (int k = 0; k < 3; k++) {
                sum += positions[3 * (size_t)faces[3 * f + k] + a];
            }
            centroids[3 * f + a] = sum / 3;
        }
    }
    build_ctx c = {.s = s, .centroids = centroids};
    size_t next = 1;
    build_node(&c, 0, 0, (uint32_t)num_faces, &next);
    s->num_nodes = next;
    free(centroids);
    *out = s;
    return INS_OK;
}

/* Closest point to p on triangle (a, b, c): barycentrics (u, v, w) and squared distance. */
static double closest_on_triangle(const float *p, const float *a, const float *b,
                                  const float *c, double *bary)
{
    double ab[3], ac[3], ap[3];
    atlas_sub3(ab, b, a);
    atlas_sub3(ac, c, a);
    atlas_sub3(ap, p, a);
    double d1 = atlas_dot3(ab, ap), d2 = atlas_dot3(ac, ap);
    double u = 1, v = 0, w = 0;
    if (d1 <= 0 && d2 <= 0) {
        goto done; /* vertex a */
    }
    double bp[3];
    atlas_sub3(bp, p, b);
    double d3 = atlas_dot3(ab, bp), d4 = atlas_dot3(ac, bp);
    if (d3 >= 0 && d4 <= d3) {
        u = 0, v = 1, w = 0; /* vertex b */
        goto done;
    }
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        double t = d1 - d3 > 0 ? d1 / (d1 - d3) : 0; /* edge ab */
        u = 1 - t, v = t, w = 0;
        goto done;
    }
    double cp[3];
    atlas_sub3(cp, p, c);
    double d5 = atlas_dot3(ab, cp), d6 = atlas_dot3(ac, cp);
    if (d6 >= 0 && d5 <= d6) {
        u = 0, v = 0, w = 1; /* vertex c */
        goto done;
    }
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        double t = d2 - d6 > 0 ? d2 / (d2 - d6) : 0; /* edge ac */
        u = 1 - t, v = 0, w = t;
        goto done;
    }
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        double den = (d4 - d3) + (d5 - d6);
        double t = den > 0 ? (d4 - d3) / den : 0; /* edge bc */
        u = 0, v = 1 - t, w = t;
        goto done;
    }
    {
        double den = va + vb + vc;
        if (den > 0) {
            v = vb / den, w = vc / den, u = 1 - v - w; /* inside the face */
        }
    }
done:
    bary[0] = u, bary[1] = v, bary[2] = w;
    double d = 0;
    for (int k = 0; k < 3; k++) {
        double q = u * a[k] + v * b[k] + w * c[k] - p[k];
        d += q * q;
    }
    return d;
}

static double box_dist2(const node *n, const float *p)
{
    double d = 0;
    for (int a = 0; a < 3; a++) {
        double e = 0;
        if (p[a] < n->lo[a]) {
            e = (double)n->lo[a] - p[a];
        } else if (p[a] > n->hi[a]) {
            e = (double)p[a] - n->hi[a];
        }
        d += e * e;
    }
    return d;
}

static void closest_one(const ins_atlas_surface *s, const float *p, uint32_t *face_out,
                        float *bary_out, float *dist_out)
{
    uint32_t stack[2 * MAX_DEPTH + 8];
    int top = 0;
    stack[top++] = 0;
    double best = INFINITY, best_bary[3] = {1, 0, 0};
    uint32_t best_face = 0;
    while (top > 0) {
        const node *n = &s->nodes[stack[--top]];
        if (box_dist2(n, p) > best) {
            continue;
        }
        if (n->count > 0) {
            for (uint32_t i = n->first; i < n->first + n->count; i++) {
                uint32_t f = s->order[i];
                const uint32_t *t = s->faces + 3 * (size_t)f;
                double b[3];
                double d = closest_on_triangle(p, s->positions + 3 * (size_t)t[0],
                                               s->positions + 3 * (size_t)t[1],
                                               s->positions + 3 * (size_t)t[2], b);
                if (d < best || (d == best && f < best_face)) {
                    best = d, best_face = f;
                    memcpy(best_bary, b, sizeof b);
                }
            }
            continue;
        }
        double dl = box_dist2(&s->nodes[n->first], p);
        double dr = box_dist2(&s->nodes[n->first + 1], p);
        /* Push the farther child first, so the nearer is searched first. */
        if (dl <= dr) {
            stack[top++] = n->first + 1;
            stack[top++] = n->first;
        } else {
            stack[top++] = n->first;
            stack[top++] = n->first + 1;
        }
    }
    *face_out = best_face;
    for (int k = 0; k < 3; k++) {
        bary_out[k] = (float)best_bary[k];
    }
    if (dist_out) {
        *dist_out = (float)sqrt(best);
    }
}

void ins_atlas_surface_closest(const ins_atlas_surface *s, const float *points, size_t n,
                               uint32_t *face, float *bary, float *dist)
{
    ATLAS_ASSERT(s && (n == 0 || (points && face && bary)));
    #pragma omp parallel for schedule(dynamic, 256)
    for (size_t i = 0; i < n; i++) {
        closest_one(s, points + 3 * i, face + i, bary + 3 * i, dist ? dist + i : NULL);
    }
}

size_t ins_atlas_surface_num_faces(const ins_atlas_surface *s)
{
    ATLAS_ASSERT(s);
    return s->num_faces;
}

void ins_atlas_surface_free(ins_atlas_surface *s)
{
    if (!s) {
        return;
    }
    free(s->positions);
    free(s->faces);
    free(s->order);
    free(s->nodes);
    free(s);
}
