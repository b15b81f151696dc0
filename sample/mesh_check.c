/* Mesh validation and the watertightness check (each edge in exactly two faces, which
 * traverse it in opposite directions). */
#include "ins_sample_impl.h"

#include <string.h>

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

/* One directed edge of a face: the undirected key (lo << 32 | hi) and whether the face
 * goes lo -> hi (forward = 1) or hi -> lo. */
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

ins_sample_status ins_sample_mesh_check(const float *vertices, size_t num_vertices,
                                        const uint32_t *faces, size_t num_faces)
{
    ins_sample_status s = sample_mesh_validate(vertices, num_vertices, faces, num_faces);
    if (s != INS_SAMPLE_STATUS_OK) {
        return s;
    }
    size_t n = 3 * num_faces;
    edge_use *e = malloc(n * sizeof *e);
    if (!e) {
        return ins_sample_fail(INS_SAMPLE_STATUS_NO_MEMORY, "mesh check: out of memory (%zu faces)",
                               num_faces);
    }
    for (size_t f = 0; f < num_faces; f++) {
        for (int k = 0; k < 3; k++) {
            uint32_t a = faces[3 * f + k], b = faces[3 * f + (k + 1) % 3];
            uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
            e[3 * f + k] = (edge_use){((uint64_t)lo << 32) | hi, (uint32_t)f, a < b};
        }
    }
    qsort(e, n, sizeof *e, edge_use_cmp);

    size_t holes = 0, nonmanifold = 0, flipped = 0;
    char first[200] = "";
    for (size_t i = 0; i < n;) {
        size_t j = i + 1;
        while (j < n && e[j].key == e[i].key) j++;
        unsigned lo = (unsigned)(e[i].key >> 32), hi = (unsigned)(e[i].key & 0xffffffffu);
        const char *what = NULL;
        if (j - i == 1) {
            holes++;
            what = "is in 1 face (a hole or open boundary)";
        } else if (j - i > 2) {
            nonmanifold++;
            what = "is in 3 or more faces (non-manifold)";
        } else if (e[i].forward == e[i + 1].forward) {
            flipped++;
            what = "is traversed the same way by both its faces (a flipped face)";
        }
        if (what && !first[0]) {
            snprintf(first, sizeof first, "edge (%u, %u) of face %u %s", lo, hi, e[i].face, what);
        }
        i = j;
    }
    free(e);
    if (holes || nonmanifold || flipped) {
        return ins_sample_fail(INS_SAMPLE_STATUS_NOT_WATERTIGHT,
                               "mesh is not watertight: %zu boundary, %zu non-manifold, %zu "
                               "inconsistently oriented edges; first: %s",
                               holes, nonmanifold, flipped, first);
    }
    return INS_SAMPLE_STATUS_OK;
}
