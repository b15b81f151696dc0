/* Closed test meshes made in code. Aborts on out-of-memory: these are test fixtures. */
#include "sample_meshes.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void *must(void *p)
{
    if (!p) {
        fprintf(stderr, "sample_meshes: out of memory\n");
        abort();
    }
    return p;
}

void test_mesh_free(test_mesh *m)
{
    free(m->vertices);
    free(m->faces);
    memset(m, 0, sizeof *m);
}

/* Midpoint vertex of edge (a, b), made once: an open-addressing table keyed by the edge. */
typedef struct midpoints {
    uint64_t *keys; /* 0: empty; else (lo << 32 | hi) + 1 */
    uint32_t *value;
    size_t size;
} midpoints;

static uint32_t midpoint(midpoints *t, test_mesh *m, uint32_t a, uint32_t b, float radius)
{
    uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
    uint64_t key = (((uint64_t)lo << 32) | hi) + 1;
    size_t at = (size_t)((key * 0x9E3779B97F4A7C15ull) >> 20) % t->size;
    while (t->keys[at] && t->keys[at] != key) at = (at + 1) % t->size;
    if (t->keys[at] == key) return t->value[at];
    float *va = m->vertices + 3 * (size_t)a, *vb = m->vertices + 3 * (size_t)b;
    float *out = m->vertices + 3 * m->num_vertices;
    double x = va[0] + vb[0], y = va[1] + vb[1], z = va[2] + vb[2], n = sqrt(x * x + y * y + z * z);
    out[0] = (float)(radius * x / n);
    out[1] = (float)(radius * y / n);
    out[2] = (float)(radius * z / n);
    t->keys[at] = key;
    t->value[at] = (uint32_t)m->num_vertices;
    return (uint32_t)m->num_vertices++;
}

test_mesh test_mesh_icosphere(int level, float radius)
{
    const double g = (1.0 + sqrt(5.0)) / 2.0;
    const double base[12][3] = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0},
                                {0, -1, g}, {0, 1, g}, {0, -1, -g}, {0, 1, -g},
                                {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
    static const uint32_t tris[20][3] = {
        {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
        {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
        {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    size_t final_faces = 20;
    for (int l = 0; l < level; l++) final_faces *= 4;
    size_t final_vertices = final_faces / 2 + 2; /* Euler: V - E + F = 2, E = 3F/2 */
    test_mesh m = {must(malloc(3 * final_vertices * sizeof(float))),
                   must(malloc(3 * final_faces * sizeof(uint32_t))), 12, 20};
    for (int v = 0; v < 12; v++) {
        double n =
            sqrt(base[v][0] * base[v][0] + base[v][1] * base[v][1] + base[v][2] * base[v][2]);
        for (int k = 0; k < 3; k++) m.vertices[3 * v + k] = (float)(radius * base[v][k] / n);
    }
    memcpy(m.faces, tris, sizeof tris);
    for (int l = 0; l < level; l++) {
        midpoints t = {0};
        t.size = 4 * 3 * m.num_faces;
        t.keys = must(calloc(t.size, sizeof *t.keys));
        t.value = must(malloc(t.size * sizeof *t.value));
        uint32_t *next = must(malloc(3 * 4 * m.num_faces * sizeof *next));
        for (size_t f = 0; f < m.num_faces; f++) {
            uint32_t a = m.faces[3 * f], b = m.faces[3 * f + 1], c = m.faces[3 * f + 2];
            uint32_t ab = midpoint(&t, &m, a, b, radius), bc = midpoint(&t, &m, b, c, radius),
                     ca = midpoint(&t, &m, c, a, radius);
            uint32_t q[4][3] = {{a, ab, ca}, {b, bc, ab}, {c, ca, bc}, {ab, bc, ca}};
            memcpy(next + 12 * f, q, sizeof q);
        }
        free(m.faces);
        m.faces = next;
        m.num_faces *= 4;
        free(t.keys);
        free(t.value);
    }
    return m;
}

test_mesh test_mesh_box(const float lo[3], const float hi[3], int k)
{
    /* Vertices on the lattice (k+1)^3 that lie on the surface, indexed through a dense map. */
    size_t side = (size_t)k + 1;
    uint32_t *index = must(malloc(side * side * side * sizeof *index));
    test_mesh m = {must(malloc(3 * side * side * side * sizeof(float))),
                   must(malloc(3 * 12 * (size_t)k * k * sizeof(uint32_t))), 0, 0};
    for (size_t z = 0; z < side; z++) {
        for (size_t y = 0; y < side; y++) {
            for (size_t x = 0; x < side; x++) {
                size_t at = x + side * (y + side * z);
                int surface = x == 0 || y == 0 || z == 0 || x == (size_t)k || y == (size_t)k ||
                              z == (size_t)k;
                index[at] = UINT32_MAX;
                if (!surface) continue;
                size_t ijk[3] = {x, y, z};
                for (int a = 0; a < 3; a++) {
                    m.vertices[3 * m.num_vertices + a] =
                        ijk[a] == (size_t)k ? hi[a]
                                            : (float)(lo[a] + (hi[a] - lo[a]) * (double)ijk[a] / k);
                }
                index[at] = (uint32_t)m.num_vertices++;
            }
        }
    }
    /* Each side: axis a fixed at 0 or k; (u, v) the other two axes, ordered so the quad is
     * counter-clockwise seen from outside. */
    for (int a = 0; a < 3; a++) {
        for (int end = 0; end < 2; end++) {
            int u = (a + 1) % 3, v = (a + 2) % 3;
            if (!end) {
                int t = u;
                u = v;
                v = t;
            }
            for (int i = 0; i < k; i++) {
                for (int j = 0; j < k; j++) {
                    uint32_t c[4];
                    int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
                    for (int q = 0; q < 4; q++) {
                        size_t ijk[3];
                        ijk[a] = end ? (size_t)k : 0;
                        ijk[u] = (size_t)(i + du[q]);
                        ijk[v] = (size_t)(j + dv[q]);
                        c[q] = index[ijk[0] + side * (ijk[1] + side * ijk[2])];
                    }
                    uint32_t t[6] = {c[0], c[1], c[2], c[0], c[2], c[3]};
                    memcpy(m.faces + 3 * m.num_faces, t, sizeof t);
                    m.num_faces += 2;
                }
            }
        }
    }
    free(index);
    return m;
}

test_mesh test_mesh_torus(float R, float r, int nu, int nv)
{
    test_mesh m = {must(malloc(3 * (size_t)nu * nv * sizeof(float))),
                   must(malloc(6 * (size_t)nu * nv * sizeof(uint32_t))), (size_t)nu * nv,
                   2 * (size_t)nu * nv};
    for (int i = 0; i < nu; i++) {
        double u = 2 * M_PI * i / nu;
        for (int j = 0; j < nv; j++) {
            double v = 2 * M_PI * j / nv;
            float *p = m.vertices + 3 * ((size_t)i * nv + j);
            p[0] = (float)((R + r * cos(v)) * cos(u));
            p[1] = (float)(r * sin(v));
            p[2] = (float)((R + r * cos(v)) * sin(u));
        }
    }
    for (int i = 0; i < nu; i++) {
        for (int j = 0; j < nv; j++) {
            uint32_t a = (uint32_t)(i * nv + j), b = (uint32_t)(((i + 1) % nu) * nv + j),
                     c = (uint32_t)(((i + 1) % nu) * nv + (j + 1) % nv),
                     d = (uint32_t)(i * nv + (j + 1) % nv);
            uint32_t t[6] = {a, d, c, a, c, b};
            memcpy(m.faces + 6 * ((size_t)i * nv + j), t, sizeof t);
        }
    }
    return m;
}

void test_mesh_remove_face(test_mesh *m, size_t f)
{
    memmove(m->faces + 3 * f, m->faces + 3 * (f + 1),
            3 * (m->num_faces - f - 1) * sizeof(uint32_t));
    m->num_faces--;
}

size_t test_mesh_cut(test_mesh *m, const float dir[3], float above)
{
    size_t kept = 0;
    for (size_t f = 0; f < m->num_faces; f++) {
        const uint32_t *t = m->faces + 3 * f;
        double c = 0;
        for (int k = 0; k < 3; k++) {
            for (int j = 0; j < 3; j++) c += (double)dir[j] * m->vertices[3 * (size_t)t[k] + j];
        }
        if (c / 3 > above) continue;
        memmove(m->faces + 3 * kept, t, 3 * sizeof *t);
        kept++;
    }
    size_t dropped = m->num_faces - kept;
    m->num_faces = kept;
    return dropped;
}

size_t test_mesh_cut_ball(test_mesh *m, const float c[3], float radius)
{
    size_t kept = 0;
    for (size_t f = 0; f < m->num_faces; f++) {
        const uint32_t *t = m->faces + 3 * f;
        int near = 0;
        for (int k = 0; k < 3 && !near; k++) {
            const float *p = m->vertices + 3 * (size_t)t[k];
            double d2 = 0;
            for (int j = 0; j < 3; j++) d2 += ((double)p[j] - c[j]) * ((double)p[j] - c[j]);
            near = d2 < (double)radius * radius;
        }
        if (near) continue;
        memmove(m->faces + 3 * kept, t, 3 * sizeof *t);
        kept++;
    }
    size_t dropped = m->num_faces - kept;
    m->num_faces = kept;
    return dropped;
}

void test_mesh_flip(test_mesh *m, size_t f)
{
    for (size_t i = 0; i < m->num_faces; i++) {
        if (f != SIZE_MAX && i != f) continue;
        uint32_t t = m->faces[3 * i + 1];
        m->faces[3 * i + 1] = m->faces[3 * i + 2];
        m->faces[3 * i + 2] = t;
    }
}

double test_box_distance(const float lo[3], const float hi[3], const float *p)
{
    double out2 = 0, in = INFINITY;
    int inside = 1;
    for (int k = 0; k < 3; k++) {
        double d = 0;
        if (p[k] < lo[k])
            d = lo[k] - p[k], inside = 0;
        else if (p[k] > hi[k])
            d = p[k] - hi[k], inside = 0;
        out2 += d * d;
        in = fmin(in, fmin((double)p[k] - lo[k], (double)hi[k] - p[k]));
    }
    return inside ? in : sqrt(out2);
}
