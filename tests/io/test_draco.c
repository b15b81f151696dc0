/* Draco bitstreams (io/draco_mesh.cpp). */
#include "ins_io.h"
#include "ins_test.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A bumpy N x N grid of vertices, 2 (N-1)^2 triangles, with UVs; positions span
 * [0, 2] in x and y, so the quantisation range is 2. */
typedef struct grid {
    ins_io_mesh mesh;
    float extent;
} grid;

static grid make_grid(int n)
{
    grid g = {.extent = 2.0f};
    size_t nv = (size_t)n * n, nf = 2 * (size_t)(n - 1) * (n - 1);
    g.mesh.positions = malloc(nv * 3 * sizeof(float));
    g.mesh.uvs = malloc(nv * 2 * sizeof(float));
    g.mesh.faces = malloc(nf * 3 * sizeof(uint32_t));
    ck_assert(g.mesh.positions && g.mesh.uvs && g.mesh.faces);
    for (int j = 0; j < n; j++) {
        for (int i = 0; i < n; i++) {
            size_t v = (size_t)j * n + i;
            float x = 2.0f * i / (n - 1), y = 2.0f * j / (n - 1);
            g.mesh.positions[3 * v + 0] = x;
            g.mesh.positions[3 * v + 1] = y;
            g.mesh.positions[3 * v + 2] = 0.3f * sinf(3 * x) * cosf(2 * y);
            g.mesh.uvs[2 * v + 0] = x / 2;
            g.mesh.uvs[2 * v + 1] = y / 2;
        }
    }
    size_t f = 0;
    for (int j = 0; j + 1 < n; j++) {
        for (int i = 0; i + 1 < n; i++) {
            uint32_t a = j * n + i, b = a + 1, c = a + n, d = c + 1;
            uint32_t *t = g.mesh.faces + 3 * f;
            t[0] = a, t[1] = b, t[2] = d, t[3] = a, t[4] = d, t[5] = c;
            f += 2;
        }
    }
    g.mesh.num_vertices = nv;
    g.mesh.num_faces = nf;
    return g;
}

static void free_grid(grid *g)
{
    free(g->mesh.positions);
    free(g->mesh.uvs);
    free(g->mesh.faces);
}

/* Largest |a - b| over n floats. */
static float max_error(const float *a, const float *b, size_t n)
{
    float worst = 0;
    for (size_t i = 0; i < n; i++) {
        worst = fmaxf(worst, fabsf(a[i] - b[i]));
    }
    return worst;
}

START_TEST(sequential_keeps_order_within_quantisation_step)
{
    grid g = make_grid(20);
    ins_io_draco_options opt = {.method = INS_IO_DRACO_METHOD_SEQUENTIAL, .position_bits = 11,
                                .uv_bits = 10};
    ins_io_buffer bits;
    ck_assert_msg(ins_io_draco_encode(&bits, &g.mesh, &opt) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    ck_assert_uint_gt(bits.size, 0);
    /* Smaller than the raw arrays, or the codec is doing nothing. */
    ck_assert_uint_lt(bits.size, g.mesh.num_vertices * 20 + g.mesh.num_faces * 12);

    ins_io_mesh out;
    ck_assert_msg(ins_io_draco_decode(&out, bits.data, bits.size) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    ck_assert_uint_eq(out.num_vertices, g.mesh.num_vertices);
    ck_assert_uint_eq(out.num_faces, g.mesh.num_faces);
    ck_assert_mem_eq(out.faces, g.mesh.faces, g.mesh.num_faces * 3 * sizeof(uint32_t));
    /* Rounding to 2^bits - 1 steps over the range errs by at most half a step;
     * vertex i must still be vertex i for this to hold. */
    float step = g.extent / ((1 << 11) - 1);
    ck_assert_float_le(max_error(out.positions, g.mesh.positions, 3 * out.num_vertices),
                       0.5f * step * 1.001f);
    ck_assert_ptr_nonnull(out.uvs);
    float uv_step = 1.0f / ((1 << 10) - 1);
    ck_assert_float_le(max_error(out.uvs, g.mesh.uvs, 2 * out.num_vertices),
                       0.5f * uv_step * 1.001f);
    ins_io_mesh_free(&out);
    ins_io_buffer_free(&bits);
    free_grid(&g);
}
END_TEST

START_TEST(more_bits_give_smaller_error)
{
    grid g = make_grid(12);
    g.mesh.uvs = (free(g.mesh.uvs), NULL);
    float errors[2];
    int bits[2] = {8, 16};
    for (int k = 0; k < 2; k++) {
        ins_io_draco_options opt = {.position_bits = bits[k]};
        ins_io_buffer b;
        ins_io_mesh out;
        ck_assert_int_eq(ins_io_draco_encode(&b, &g.mesh, &opt), INS_IO_STATUS_OK);
        ck_assert_int_eq(ins_io_draco_decode(&out, b.data, b.size), INS_IO_STATUS_OK);
        ck_assert_ptr_null(out.uvs);
        errors[k] = max_error(out.positions, g.mesh.positions, 3 * out.num_vertices);
        ck_assert_float_le(errors[k], 0.5f * g.extent / ((1 << bits[k]) - 1) * 1.001f);
        ins_io_mesh_free(&out);
        ins_io_buffer_free(&b);
    }
    ck_assert_float_lt(errors[1], errors[0]);
    free_grid(&g);
}
END_TEST

START_TEST(edgebreaker_keeps_counts)
{
    grid g = make_grid(16);
    ins_io_draco_options opt = {.method = INS_IO_DRACO_METHOD_EDGEBREAKER};
    ins_io_buffer b;
    ins_io_mesh out;
    ck_assert_int_eq(ins_io_draco_encode(&b, &g.mesh, &opt), INS_IO_STATUS_OK);
    ck_assert_int_eq(ins_io_draco_decode(&out, b.data, b.size), INS_IO_STATUS_OK);
    ck_assert_uint_eq(out.num_vertices, g.mesh.num_vertices);
    ck_assert_uint_eq(out.num_faces, g.mesh.num_faces);
    ins_io_mesh_free(&out);
    ins_io_buffer_free(&b);
    free_grid(&g);
}
END_TEST

START_TEST(file_round_trip_is_atomic)
{
    grid g = make_grid(6);
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "m.drc");
    ck_assert_msg(ins_io_draco_write(path, &g.mesh, NULL) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    ck_assert_int_eq(ins_test_count_entries(dir), 1);
    ins_io_mesh out;
    ck_assert_int_eq(ins_io_draco_read(path, &out), INS_IO_STATUS_OK);
    ck_assert_uint_eq(out.num_vertices, g.mesh.num_vertices);
    ck_assert_mem_eq(out.faces, g.mesh.faces, g.mesh.num_faces * 3 * sizeof(uint32_t));
    float step = g.extent / ((1 << 14) - 1); /* the default */
    ck_assert_float_le(max_error(out.positions, g.mesh.positions, 3 * out.num_vertices),
                       0.5f * step * 1.001f);
    ins_io_mesh_free(&out);
    free(path);
    ins_test_temp_dir_remove(dir);
    free_grid(&g);
}
END_TEST

START_TEST(bad_options_and_meshes_are_bad_input)
{
    grid g = make_grid(3);
    ins_io_buffer b;
    ins_io_draco_options opt = {.position_bits = 31};
    ck_assert_int_eq(ins_io_draco_encode(&b, &g.mesh, &opt), INS_IO_STATUS_BAD_INPUT);
    ck_assert_ptr_null(b.data);
    g.mesh.faces[4] = 99;
    ck_assert_int_eq(ins_io_draco_encode(&b, &g.mesh, NULL), INS_IO_STATUS_BAD_INPUT);
    ck_assert_int_eq(ins_io_draco_write("unused.drc", &g.mesh, NULL), INS_IO_STATUS_BAD_INPUT);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "unused.drc"));
    free_grid(&g);
}
END_TEST

START_TEST(corrupt_bitstreams_give_errors)
{
    ins_io_mesh out;
    ck_assert_int_eq(ins_io_draco_decode(&out, NULL, 0), INS_IO_STATUS_BAD_FILE);
    const uint8_t junk[] = "definitely not draco";
    ck_assert_int_eq(ins_io_draco_decode(&out, junk, sizeof junk), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_null(out.positions);

    grid g = make_grid(10);
    ins_io_buffer b;
    ck_assert_int_eq(ins_io_draco_encode(&b, &g.mesh, NULL), INS_IO_STATUS_OK);
    /* Every truncation of a valid stream must fail cleanly, never crash. */
    for (size_t n = 0; n < b.size; n += 7) {
        ins_io_status st = ins_io_draco_decode(&out, b.data, n);
        ck_assert_msg(st == INS_IO_STATUS_BAD_FILE, "truncated to %zu of %zu bytes: status %d",
                      n, b.size, (int)st);
    }
    ck_assert_int_eq(ins_io_draco_read("/nonexistent/m.drc", &out), INS_IO_STATUS_IO_ERROR);
    ins_io_buffer_free(&b);
    free_grid(&g);
}
END_TEST

static Suite *draco_suite(void)
{
    Suite *s = suite_create("io_draco");
    TCase *tc = tcase_create("draco");
    tcase_add_test(tc, sequential_keeps_order_within_quantisation_step);
    tcase_add_test(tc, more_bits_give_smaller_error);
    tcase_add_test(tc, edgebreaker_keeps_counts);
    tcase_add_test(tc, file_round_trip_is_atomic);
    tcase_add_test(tc, bad_options_and_meshes_are_bad_input);
    tcase_add_test(tc, corrupt_bitstreams_give_errors);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(draco_suite());
}
