/* The dense fast path of mc_extract (mc_extract_dense.c, what ins_mc_mesh_grid runs) gives
 * the same mesh, bit for bit, as the block path it replaced (mc_extract.c, kept for the
 * sparse store and as this reference): random fields with ambiguous faces and samples on
 * the level, surfaces cut by the grid's faces, sizes that leave partial blocks and rows of
 * more than one 64-bit bitmap word, several thread counts, the edge records refinement
 * uses, and the error for a non-finite sample. */
#include "ins_test.h"
#include "mc_impl.h"
#include "mc_test_util.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static uint64_t rng_next(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return *s;
}

/* Random samples in [-1, 1] (levels > 0: the integers around 0, `levels` of them), not
 * forced outside on the grid's faces, so surfaces reach the last sample planes. */
static float *random_field(const int d[3], uint64_t seed, int levels)
{
    size_t n = (size_t)d[0] * d[1] * d[2];
    float *v = malloc(sizeof(float) * n);
    ck_assert_ptr_nonnull(v);
    uint64_t s = seed * 0x9e3779b97f4a7c15ull + 1;
    for (size_t i = 0; i < n; i++) {
        double u = (double)(rng_next(&s) >> 11) / 9007199254740992.0;
        v[i] = levels ? (float)((int)(u * levels) - (levels - 1) / 2) : (float)(2 * u - 1);
    }
    return v;
}

static ins_mc_grid grid_of(const int d[3])
{
    ins_mc_grid g;
    for (int a = 0; a < 3; a++) {
        g.dims[a] = d[a];
        g.origin[a] = -0.5f + 0.1f * (float)a;
        g.spacing[a] = 1.0f / (float)(d[a] - 1) * (1.0f + 0.25f * (float)a);
    }
    return g;
}

/* Meshes v with both paths and fails unless meshes (and edge records) are the same bits. */
static void check_same(const float *v, const ins_mc_grid *g, float iso, int threads)
{
    ins_mc_mesh fast, ref;
    mc_vertex_edge *fast_e = NULL, *ref_e = NULL;
    int64_t fast_cells = -1, ref_cells = -2;
    mc_extract_in in = {.grid = g, .iso = iso, .n_threads = threads, .dense = v,
                        .keep_edges = 1};
    ck_assert_int_eq(mc_extract(&fast, &fast_e, &in, &fast_cells), INS_MC_OK);
    in.block_path = 1;
    ck_assert_int_eq(mc_extract(&ref, &ref_e, &in, &ref_cells), INS_MC_OK);
    ck_assert_msg(mct_same_mesh(&fast, &ref),
                  "dims %d %d %d, iso %g, %d threads: %zu/%zu vertices, %zu/%zu triangles",
                  g->dims[0], g->dims[1], g->dims[2], (double)iso, threads, fast.n_vertices,
                  ref.n_vertices, fast.n_triangles, ref.n_triangles);
    ck_assert(memcmp(fast_e, ref_e, sizeof(mc_vertex_edge) * ref.n_vertices) == 0);
    ck_assert_int_eq(fast_cells, ref_cells);
    /* And the public entry point is the fast path. */
    ins_mc_options opt = {.iso = iso, .n_threads = threads};
    ins_mc_mesh pub;
    ck_assert_int_eq(ins_mc_mesh_grid(&pub, v, g, &opt, NULL), INS_MC_OK);
    ck_assert(mct_same_mesh(&pub, &ref));
    ins_mc_mesh_free(&pub);
    ins_mc_mesh_free(&fast);
    ins_mc_mesh_free(&ref);
    free(fast_e);
    free(ref_e);
}

/* Cells with an ambiguous face (two diagonal corners inside, the other two outside). */
static long ambiguous_cells(const float *v, const int d[3], float iso)
{
    long n = 0;
    for (int k = 0; k + 1 < d[2]; k++)
        for (int j = 0; j + 1 < d[1]; j++)
            for (int i = 0; i + 1 < d[0]; i++) {
                int in[8];
                for (int c = 0; c < 8; c++)
                    in[c] = v[((size_t)(k + (c >> 2)) * d[1] + j + ((c >> 1) & 1)) * d[0] + i +
                              (c & 1)] > iso;
                static const int face[6][4] = {{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                               {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}};
                for (int f = 0; f < 6; f++) {
                    const int *q = face[f];
                    if (in[q[0]] == in[q[2]] && in[q[1]] == in[q[3]] && in[q[0]] != in[q[1]]) {
                        n++;
                        break;
                    }
                }
            }
    return n;
}

START_TEST(random_fields_same_as_block_path)
{
    /* Partial blocks on every axis, rows of 1, 2 and 3 bitmap words (x = 64 and 65 put a
     * block's 9 samples across two words), and the smallest grid. */
    static const int dims[][3] = {{2, 2, 2},   {3, 9, 2},   {9, 9, 9},   {17, 10, 12},
                                  {31, 7, 23}, {64, 12, 9}, {65, 11, 10}, {130, 9, 17},
                                  {57, 41, 3}};
    for (size_t t = 0; t < sizeof dims / sizeof dims[0]; t++) {
        ins_mc_grid g = grid_of(dims[t]);
        for (int levels = 0; levels <= 3; levels += 3)
            for (uint64_t seed = 1; seed <= 2; seed++) {
                float *v = random_field(dims[t], seed + 10 * t, levels);
                for (int threads = 1; threads <= 3; threads++)
                    check_same(v, &g, 0.0f, threads);
                check_same(v, &g, levels ? 1.0f : 0.37f, 2);
                free(v);
            }
    }
}
END_TEST

START_TEST(random_fields_have_ambiguous_faces)
{
    /* The comparison above would be weak without them. */
    const int d[3] = {17, 10, 12};
    float *v = random_field(d, 11, 0);
    ck_assert_int_gt(ambiguous_cells(v, d, 0.0f), 100);
    free(v);
}
END_TEST

START_TEST(shapes_same_as_block_path)
{
    mct_shape shapes[] = {
        {.kind = MCT_GYROID_BALL, .radius = 0.45, .period = 0.25},
        {.kind = MCT_TORUS, .radius = 0.12, .major = 0.3},
        {.kind = MCT_SPHERE, .radius = 0.6}, /* cut by the grid's faces */
    };
    for (size_t s = 0; s < sizeof shapes / sizeof shapes[0]; s++) {
        ins_mc_grid g = mct_cube_grid(45, 0.5f);
        float *v = mct_sample(&shapes[s], &g);
        check_same(v, &g, 0.0f, 2);
        free(v);
    }
}
END_TEST

START_TEST(non_finite_sample_names_the_same_sample)
{
    const int d[3] = {20, 11, 13};
    ins_mc_grid g = grid_of(d);
    float *v = random_field(d, 5, 0);
    v[(5 * 11 + 7) * 20 + 19] = INFINITY;
    v[(9 * 11 + 2) * 20 + 3] = NAN;
    char fast_msg[256], ref_msg[256];
    ins_mc_mesh m;
    mc_extract_in in = {.grid = &g, .n_threads = 2, .dense = v};
    ck_assert_int_eq(mc_extract(&m, NULL, &in, NULL), INS_MC_ERR_NUMERIC);
    ck_assert_ptr_null(m.vertices);
    snprintf(fast_msg, sizeof fast_msg, "%s", ins_mc_last_error());
    in.block_path = 1;
    ck_assert_int_eq(mc_extract(&m, NULL, &in, NULL), INS_MC_ERR_NUMERIC);
    snprintf(ref_msg, sizeof ref_msg, "%s", ins_mc_last_error());
    ck_assert_str_eq(fast_msg, ref_msg);
    ck_assert_ptr_nonnull(strstr(fast_msg, "(19, 7, 5)"));
    free(v);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("mesher_dense");
    TCase *tc = tcase_create("dense");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, random_fields_same_as_block_path);
    tcase_add_test(tc, random_fields_have_ambiguous_faces);
    tcase_add_test(tc, shapes_same_as_block_path);
    tcase_add_test(tc, non_finite_sample_names_the_same_sample);
    suite_add_tcase(s, tc);
    return s;
}

int main(void) { return ins_test_run_suite(suite()); }
