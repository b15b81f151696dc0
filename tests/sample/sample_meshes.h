/* Closed test meshes made in code (no files): an icosphere, a subdivided box, a torus; and
 * ways to open them (a face, a cap, a round hole). */
#ifndef SAMPLE_MESHES_H
#define SAMPLE_MESHES_H

#include <stddef.h>
#include <stdint.h>

typedef struct test_mesh {
    float *vertices; /* [num_vertices, 3] */
    uint32_t *faces; /* [num_faces, 3], counter-clockwise seen from outside */
    size_t num_vertices;
    size_t num_faces;
} test_mesh;

/* The icosahedron subdivided `level` times (20 * 4^level faces), vertices on the sphere of
 * `radius` about the origin. */
test_mesh test_mesh_icosphere(int level, float radius);

/* The box [lo, hi], each side cut into k x k squares of two triangles (12 k^2 faces),
 * vertices shared. */
test_mesh test_mesh_box(const float lo[3], const float hi[3], int k);

/* A torus about the y axis: tube radius r around a circle of radius R, nu x nv quads. */
test_mesh test_mesh_torus(float R, float r, int nu, int nv);

void test_mesh_free(test_mesh *m);

/* Drops face f (making a hole). */
void test_mesh_remove_face(test_mesh *m, size_t f);

/* Drops every face whose centroid c has c . dir > above (a cap, for a unit dir); returns
 * how many were dropped. */
size_t test_mesh_cut(test_mesh *m, const float dir[3], float above);

/* Drops every face with a corner within `radius` of c [3] (a round hole where c is on the
 * surface); returns how many were dropped. */
size_t test_mesh_cut_ball(test_mesh *m, const float c[3], float radius);

/* Reverses the corner order of face f, or of every face when f == SIZE_MAX. */
void test_mesh_flip(test_mesh *m, size_t f);

/* Distance of p [3] from the surface of the box [lo, hi] (analytic). */
double test_box_distance(const float lo[3], const float hi[3], const float *p);

#endif /* SAMPLE_MESHES_H */
