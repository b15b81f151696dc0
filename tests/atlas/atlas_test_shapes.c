#include "atlas_test_shapes.h"

#include "ins_mesher.h"
#include "ins_test.h"

#include <math.h>
#include <stdlib.h>

static float field(atlas_test_shape shape, float x, float y, float z)
{
    switch (shape) {
    case SHAPE_SPHERE:
        return 1.0f - sqrtf(x * x + y * y + z * z);
    case SHAPE_TORUS: {
        float q = sqrtf(x * x + y * y) - 0.75f;
        return 0.3f - sqrtf(q * q + z * z);
    }
    case SHAPE_BOX:
        return fminf(fminf(0.9f - fabsf(x), 0.6f - fabsf(y)), 0.75f - fabsf(z));
    }
    return 0;
}

ins_io_mesh atlas_test_mesh(atlas_test_shape shape, int n)
{
    float h = 2.4f / (float)(n - 1);
    ins_mc_grid grid = {.dims = {n, n, n}, .origin = {-1.2f, -1.2f, -1.2f}, .spacing = {h, h, h}};
    float *values = malloc(sizeof(float) * (size_t)n * n * n);
    ck_assert_ptr_nonnull(values);
    for (int k = 0; k < n; k++) {
        for (int j = 0; j < n; j++) {
            for (int i = 0; i < n; i++) {
                /* A slight offset keeps samples off the iso level (no coincident vertices). */
                values[((size_t)k * n + j) * n + i] =
                    field(shape, -1.2f + h * i + 0.0123f, -1.2f + h * j - 0.0071f, -1.2f + h * k + 0.0037f);
            }
        }
    }
    ins_mc_mesh mc;
    ck_assert_int_eq(ins_mc_mesh_grid(&mc, values, &grid, NULL, NULL), INS_MC_OK);
    free(values);
    ins_io_mesh m = {.positions = mc.vertices, .faces = mc.triangles, .num_vertices = mc.n_vertices,
                     .num_faces = mc.n_triangles};
    return m;
}
