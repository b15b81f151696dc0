/* Analytic fields and mesh checks shared by the mesher's Check suites. */
#ifndef MC_TEST_UTIL_H
#define MC_TEST_UTIL_H

#include "ins_mesher.h"

typedef enum { MCT_SPHERE, MCT_TORUS, MCT_GYROID_BALL, MCT_SIGMOID_SPHERE } mct_kind;

/* A closed shape as a field that is positive inside. */
typedef struct {
    mct_kind kind;
    double center[3];
    double radius;      /* sphere radius; torus tube radius; ball radius (gyroid) */
    double major;       /* torus: distance from the center to the tube's axis */
    double period;      /* gyroid period */
    double steepness;   /* sigmoid sphere: 1 / (1 + exp(-steepness * (radius - |p|))) */
    int nan_above_x;    /* nonzero: the field is NaN where x > 0.5 (bad-input tests) */
    int fail;           /* nonzero: the callback returns this */
} mct_shape;

double mct_value(const mct_shape *s, const double p[3]);
/* Exact distance to the surface (sphere, torus, sigmoid sphere); NAN for the gyroid. */
double mct_distance(const mct_shape *s, const double p[3]);
/* Exact enclosed volume (for the gyroid ball: half the ball, by g(-p) = -g(p)). */
double mct_volume(const mct_shape *s);

/* ins_mc_eval_fn over a mct_shape (thread-safe). */
int mct_eval(void *ctx, const float *points, int n, float *values);

/* n^3 samples over [-half, half]^3. */
ins_mc_grid mct_cube_grid(int n, float half);

/* The shape sampled at the grid's points, as the library computes them ([nz][ny][nx]);
 * the caller frees. */
float *mct_sample(const mct_shape *s, const ins_mc_grid *g);

/* Pairs of vertices at the same position. */
long mct_duplicate_vertices(const ins_mc_mesh *m);

/* An upper bound on the largest distance from a vertex to the true surface: the least
 * distance to points known to lie on it, the true crossing (bisection of the exact field)
 * on the vertex's grid edge and, for the gyroid ball, projections onto its two parts. */
double mct_max_edge_crossing_distance(const mct_shape *s, const ins_mc_grid *g,
                                      const ins_mc_mesh *m);

/* Largest exact distance to the surface of vertices and triangle centroids. */
double mct_max_surface_distance(const mct_shape *s, const ins_mc_mesh *m);

/* Vertices whose triangles do not form a single closed fan (for a closed mesh). */
long mct_nonmanifold_vertices(const ins_mc_mesh *m);

/* Fails the test unless every edge has exactly two triangles, in opposite directions, and
 * the triangles around every vertex form one fan (a closed 2-manifold). */
void mct_assert_watertight(const ins_mc_mesh *m);

int64_t mct_euler(const ins_mc_mesh *m);
int64_t mct_components(const ins_mc_mesh *m);

/* 1 iff the two meshes are the same bits. */
int mct_same_mesh(const ins_mc_mesh *a, const ins_mc_mesh *b);

#endif /* MC_TEST_UTIL_H */
