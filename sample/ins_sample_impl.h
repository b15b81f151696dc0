/* Private to ins_sample: the tree layout, resolved options, random streams, errors. */
#ifndef INS_SAMPLE_IMPL_H
#define INS_SAMPLE_IMPL_H

#include "ins_sample.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define INS_SAMPLE_ASSERT(c)                                                                       \
    do {                                                                                           \
        if (!(c)) {                                                                                \
            fprintf(stderr, "%s:%d: internal error: assertion '%s' failed\n", __FILE__, __LINE__,  \
                    #c);                                                                           \
            abort();                                                                               \
        }                                                                                          \
    } while (0)

/* Sets the thread's message; returns `status` so callers can `return ins_sample_fail(...)`. */
ins_sample_status ins_sample_fail(ins_sample_status status, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* ---- options with defaults filled in ------------------------------------------------ */

typedef struct sample_params {
    size_t num_points;
    uint64_t seed;
    double sigma; /* as given: 0 means automatic */
    double box_scale;
    int candidate_ratio;
    double winding_beta;
    int num_threads; /* > 0 */
} sample_params;

/* Fills defaults and checks ranges (INVALID with a message naming the option). */
ins_sample_status sample_params_resolve(sample_params *p, const ins_sample_options *options);

/* Bumped whenever the same options would give other points (the cache checks it). */
#define SAMPLE_ALGORITHM_VERSION 1

/* ---- random streams ---------------------------------------------------------------- */

/* SplitMix64: tiny state, a fixed sequence on every platform. Each (seed, purpose,
 * chunk) gets its own stream, so work can be split over threads in any way. */
typedef struct sample_rng {
    uint64_t s;
} sample_rng;

enum sample_stream {
    SAMPLE_STREAM_CANDIDATES = 1, /* uniform area samples for Poisson-disk elimination */
    SAMPLE_STREAM_NOISE = 2,      /* Gaussian offsets of the surface half */
    SAMPLE_STREAM_UNIFORM = 3,    /* points of the uniform half */
};

static inline uint64_t sample_mix64(uint64_t z)
{
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static inline sample_rng sample_rng_stream(uint64_t seed, uint64_t purpose, uint64_t chunk)
{
    sample_rng r;
    uint64_t p = sample_mix64(purpose * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull);
    r.s = sample_mix64(seed ^ p) ^ sample_mix64(chunk + 0xD1B54A32D192ED03ull);
    return r;
}

static inline uint64_t sample_rng_next(sample_rng *r)
{
    return sample_mix64(r->s += 0x9E3779B97F4A7C15ull);
}

/* Uniform in [0, 1). */
static inline double sample_rng_uniform(sample_rng *r)
{
    return (double)(sample_rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

/* Two independent standard normals (Box-Muller). */
static inline void sample_rng_gauss2(sample_rng *r, double *a, double *b)
{
    double u1 = 1.0 - sample_rng_uniform(r); /* (0, 1]: log is finite */
    double u2 = sample_rng_uniform(r);
    double m = sqrt(-2.0 * log(u1));
    *a = m * cos(6.283185307179586 * u2);
    *b = m * sin(6.283185307179586 * u2);
}

/* ---- chunks ------------------------------------------------------------------------- */

/* Chunk c of n items is [c * INS_SAMPLE_CHUNK, sample_chunk_end(c, n)). */
static inline size_t sample_chunk_count(size_t n)
{
    return (n + INS_SAMPLE_CHUNK - 1) / INS_SAMPLE_CHUNK;
}

static inline size_t sample_chunk_end(long c, size_t n)
{
    size_t end = (size_t)(c + 1) * INS_SAMPLE_CHUNK;
    return end < n ? end : n;
}

/* ---- mesh -------------------------------------------------------------------------- */

/* Indices in range, no face repeating a vertex, finite vertices, V > 0, F > 0. */
/* Area of the triangle a, b, c (double arithmetic; poisson.c). */
double sample_triangle_area(const float *a, const float *b, const float *c);

ins_sample_status sample_mesh_validate(const float *vertices, size_t num_vertices,
                                       const uint32_t *faces, size_t num_faces);

/* ---- tree -------------------------------------------------------------------------- */

#define SAMPLE_LEAF_SIZE 4

typedef struct sample_node {
    float box_min[3], box_max[3];
    uint32_t first; /* leaf: first triangle (in tree order); inner: index of left child */
    uint32_t count; /* leaf: number of triangles (> 0); inner: 0, right child = first + 1 */
    /* Far field for winding numbers: the dipole `normal` (sum of the triangles' area
     * vectors) at `centre` (their area-weighted centroid); radius = the farthest vertex
     * from the centre. */
    double centre[3];
    double normal[3];
    double radius;
} sample_node;

struct ins_sample_tree {
    sample_node *nodes; /* [num_nodes], root at 0; children stored next to each other */
    size_t num_nodes;
    float *triangles; /* [num_faces, 3, 3] corner positions, in tree (leaf) order */
    size_t num_faces;
    double area;
    float box_min[3], box_max[3];
};

#endif /* INS_SAMPLE_IMPL_H */
