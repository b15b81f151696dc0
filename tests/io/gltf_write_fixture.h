/* Test meshes for the glTF writer tests (test_gltf_write.c, gltf_write_samples.c). */
#ifndef GLTF_WRITE_FIXTURE_H
#define GLTF_WRITE_FIXTURE_H

#include "ins_io.h"

/* A bumpy n x n grid over [0,2]^2 (z = 0.3 sin 3x cos 2y, or 0 when flat), 2 (n-1)^2
 * counter-clockwise triangles facing +z, uvs (x/2, y/2), colours (x/2, y/2, 0.25) and
 * an 8 x 8 checker PNG; `mesh` points into the fixture. */
typedef struct gltf_fixture {
    ins_io_glb_mesh mesh;
    float *positions, *uvs, *colors;
    uint32_t *faces;
    ins_io_buffer png;
} gltf_fixture;

/* 0 on success (out of memory or a PNG failure otherwise). */
int gltf_fixture_make(gltf_fixture *f, int n, int flat);
void gltf_fixture_free(gltf_fixture *f);

/* Frame k of a wave over the fixture: out [V,3] (overwritten). */
void gltf_fixture_frame(const gltf_fixture *f, int k, float *out);

#endif
