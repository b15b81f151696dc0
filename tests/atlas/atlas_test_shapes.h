/* Closed test meshes from the mesher for the atlas suites. */
#ifndef ATLAS_TEST_SHAPES_H
#define ATLAS_TEST_SHAPES_H

#include "ins_io.h"

typedef enum { SHAPE_SPHERE, SHAPE_TORUS, SHAPE_BOX } atlas_test_shape;

/* Marching cubes of the shape on an n^3 grid over [-1.2, 1.2]^3 (the test fails if the
 * mesher does). Free with ins_io_mesh_free. */
ins_io_mesh atlas_test_mesh(atlas_test_shape shape, int n);

#endif
