/* The callback path: coarse to fine against the full grid, threads, refinement, errors. */
#include "ins_test.h"
#include "mc_test_util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const mct_shape sphere = {.kind = MCT_SPHERE, .center = {0.03, -0.02, 0.01}, .radius = 0.7};
static const mct_shape torus = {.kind = MCT_TORUS, .center = {0.01, 0.02, -0.03}, .radius = 0.25,
                                .major = 0.6};

static void check_coarse_to_fine_matches_full(const mct_shape *shape, int n, double max_fraction)
{
    ins_mc_grid g = mct_cube_grid(n, 1.0f);
    ins_mc_mesh sparse, full, array;
    ins_mc_stats ss, sf;
    ins_mc_options full_opt = {.full_grid = 1};
    void *ctx = (void *)shape;
    ck_assert_int_eq(ins_mc_mesh_field(&sparse, mct_eval, ctx, &g, NULL, &ss), INS_MC_OK);
    ck_assert_int_eq(ins_mc_mesh_field(&full, mct_eval, ctx, &g, &full_opt, &sf), INS_MC_OK);
    float *v = mct_sample(shape, &g);
    ck_assert_int_eq(ins_mc_mesh_grid(&array, v, &g, NULL, NULL), INS_MC_OK);
    free(v);
    printf("%d^3: coarse to fine %lld evaluations (%d levels), full grid %lld (%.1fx fewer); "
           "%zu triangles\n",
           n, (long long)ss.n_evals, ss.n_levels, (long long)sf.n_evals,
           (double)sf.n_evals / (double)ss.n_evals, sparse.n_triangles);
    ck_assert_int_eq(sf.n_evals, (int64_t)n * n * n);
    ck_assert_int_gt(ss.n_levels, 2);
    ck_assert_msg(ss.n_evals < max_fraction * sf.n_evals, "%lld evaluations of %lld",
                  (long long)ss.n_evals, (long long)sf.n_evals);
    ck_assert_int_gt(sparse.n_triangles, 10000);
    ck_assert(mct_same_mesh(&sparse, &full));
    ck_assert(mct_same_mesh(&array, &full));
    ins_mc_mesh_free(&sparse);
    ins_mc_mesh_free(&full);
    ins_mc_mesh_free(&array);
}

START_TEST(sphere_coarse_to_fine_equals_full_grid_at_128)
{
    check_coarse_to_fine_matches_full(&sphere, 128, 0.2);
}
END_TEST

START_TEST(torus_coarse_to_fine_equals_full_grid_at_96)
{
    check_coarse_to_fine_matches_full(&torus, 96, 0.3);
}
END_TEST

START_TEST(coarse_to_fine_same_for_one_and_two_threads)
{
    ins_mc_grid g = mct_cube_grid(97, 1.0f);
    ins_mc_mesh m1, m2;
    ins_mc_stats s1, s2;
    ins_mc_options o1 = {.n_threads = 1, .eval_concurrent = 1, .batch = 1000, .refine_steps = 2};
    ins_mc_options o2 = o1;
    o2.n_threads = 2;
    ck_assert_int_eq(ins_mc_mesh_field(&m1, mct_eval, (void *)&torus, &g, &o1, &s1), INS_MC_OK);
    ck_assert_int_eq(ins_mc_mesh_field(&m2, mct_eval, (void *)&torus, &g, &o2, &s2), INS_MC_OK);
    ck_assert_int_gt(m1.n_triangles, 10000);
    ck_assert(mct_same_mesh(&m1, &m2));
    ck_assert_int_eq(s1.n_evals, s2.n_evals);
    ins_mc_mesh_free(&m1);
    ins_mc_mesh_free(&m2);
}
END_TEST

/* Unequal dims and spacings, blocks cut short on every axis. */
START_TEST(anisotropic_grid_coarse_to_fine_equals_full_grid)
{
    const mct_shape ball = {.kind = MCT_SPHERE, .center = {0.1, -0.05, 0.2}, .radius = 0.55};
    ins_mc_grid g = {.dims = {83, 61, 45}, .origin = {-0.9f, -0.8f, -0.75f},
                     .spacing = {0.022f, 0.0275f, 0.0355f}};
    ins_mc_mesh sparse, full;
    ins_mc_options o = {.coarse_cells = 4}, f = {.full_grid = 1};
    ck_assert_int_eq(ins_mc_mesh_field(&sparse, mct_eval, (void *)&ball, &g, &o, NULL), INS_MC_OK);
    ck_assert_int_eq(ins_mc_mesh_field(&full, mct_eval, (void *)&ball, &g, &f, NULL), INS_MC_OK);
    mct_assert_watertight(&sparse);
    ck_assert_int_eq(mct_euler(&sparse), 2);
    ck_assert_int_eq(mct_duplicate_vertices(&sparse), 0);
    ck_assert(mct_same_mesh(&sparse, &full));
    double vol = ins_mc_enclosed_volume(sparse.vertices, sparse.n_vertices, sparse.triangles,
                                        sparse.n_triangles);
    ck_assert_double_eq_tol(vol, mct_volume(&ball), 0.01 * mct_volume(&ball));
    ins_mc_mesh_free(&sparse);
    ins_mc_mesh_free(&full);
}
END_TEST

/* No sample inside (or every one inside): no surface, no error. */
START_TEST(field_without_surface_gives_empty_mesh)
{
    const mct_shape small = {.kind = MCT_SPHERE, .center = {5, 5, 5}, .radius = 0.1};
    const mct_shape huge = {.kind = MCT_SPHERE, .radius = 10};
    ins_mc_grid g = mct_cube_grid(40, 1.0f);
    for (int k = 0; k < 2; k++) {
        ins_mc_mesh m;
        ins_mc_stats st;
        void *ctx = (void *)(k ? &huge : &small);
        ck_assert_int_eq(ins_mc_mesh_field(&m, mct_eval, ctx, &g, NULL, &st), INS_MC_OK);
        ck_assert_int_eq(m.n_triangles, 0);
        ck_assert_int_eq(m.n_vertices, 0);
        ck_assert_int_eq(st.n_cells, 0);
        ins_mc_mesh_free(&m);
    }
}
END_TEST

/* An occupancy-like field (steep sigmoid, iso 0.5): linear interpolation along an edge is
 * poor, bisection with the callback is not; the triangles stay the same. */
START_TEST(refinement_moves_vertices_onto_the_surface)
{
    const mct_shape occ = {.kind = MCT_SIGMOID_SPHERE, .radius = 0.6, .steepness = 200};
    ins_mc_grid g = mct_cube_grid(49, 1.0f);
    ins_mc_mesh plain, refined;
    ins_mc_stats st;
    ins_mc_options o0 = {.iso = 0.5f}, o8 = {.iso = 0.5f, .refine_steps = 8};
    ck_assert_int_eq(ins_mc_mesh_field(&plain, mct_eval, (void *)&occ, &g, &o0, NULL), INS_MC_OK);
    ck_assert_int_eq(ins_mc_mesh_field(&refined, mct_eval, (void *)&occ, &g, &o8, &st), INS_MC_OK);
    mct_assert_watertight(&refined);
    ck_assert_int_eq(mct_duplicate_vertices(&refined), 0);
    ck_assert_int_eq(refined.n_vertices, plain.n_vertices);
    ck_assert_int_eq(refined.n_triangles, plain.n_triangles);
    ck_assert_mem_eq(refined.triangles, plain.triangles, sizeof(uint32_t) * 3 * plain.n_triangles);
    ck_assert_int_eq(st.n_refine_evals, (int64_t)8 * refined.n_vertices);
    double h = g.spacing[0];
    double d0 = 0, d8 = 0;
    for (size_t v = 0; v < plain.n_vertices; v++) {
        double p[3] = {plain.vertices[3 * v], plain.vertices[3 * v + 1], plain.vertices[3 * v + 2]};
        double q[3] = {refined.vertices[3 * v], refined.vertices[3 * v + 1],
                       refined.vertices[3 * v + 2]};
        d0 = fmax(d0, mct_distance(&occ, p));
        d8 = fmax(d8, mct_distance(&occ, q));
    }
    printf("sigmoid sphere: max vertex distance %.4f voxels linear, %.4f refined\n", d0 / h,
           d8 / h);
    ck_assert_msg(d8 < 0.01 * h, "refined distance %g voxels", d8 / h);
    ck_assert_msg(d0 > 5 * d8, "linear %g, refined %g", d0, d8);
    ins_mc_mesh_free(&plain);
    ins_mc_mesh_free(&refined);
}
END_TEST

static void expect_failure(ins_mc_status got, ins_mc_status want, const ins_mc_mesh *m)
{
    ck_assert_int_eq(got, want);
    ck_assert_str_ne(ins_mc_last_error(), "");
    ck_assert_ptr_null(m->vertices);
    ck_assert_ptr_null(m->triangles);
    ck_assert_int_eq(m->n_vertices, 0);
    ck_assert_int_eq(m->n_triangles, 0);
}

START_TEST(nan_from_callback_is_a_numeric_error)
{
    mct_shape bad = sphere;
    bad.nan_above_x = 1;
    ins_mc_grid g = mct_cube_grid(33, 1.0f);
    ins_mc_mesh m;
    expect_failure(ins_mc_mesh_field(&m, mct_eval, &bad, &g, NULL, NULL), INS_MC_ERR_NUMERIC, &m);
    ck_assert_ptr_nonnull(strstr(ins_mc_last_error(), "not finite"));
    ins_mc_options full = {.full_grid = 1, .eval_concurrent = 1};
    expect_failure(ins_mc_mesh_field(&m, mct_eval, &bad, &g, &full, NULL), INS_MC_ERR_NUMERIC, &m);
    ins_mc_mesh_free(&m); /* an empty mesh may be freed */
}
END_TEST

START_TEST(failing_callback_is_an_eval_error)
{
    mct_shape bad = sphere;
    bad.fail = 3;
    ins_mc_grid g = mct_cube_grid(33, 1.0f);
    ins_mc_mesh m;
    expect_failure(ins_mc_mesh_field(&m, mct_eval, &bad, &g, NULL, NULL), INS_MC_ERR_EVAL, &m);
}
END_TEST

START_TEST(nan_in_array_is_a_numeric_error)
{
    ins_mc_grid g = mct_cube_grid(20, 1.0f);
    float *v = mct_sample(&sphere, &g);
    v[20 * 20 * 19 + 20 * 5 + 7] = NAN; /* on the last plane, in a block of its own */
    ins_mc_mesh m;
    expect_failure(ins_mc_mesh_grid(&m, v, &g, NULL, NULL), INS_MC_ERR_NUMERIC, &m);
    v[20 * 20 * 19 + 20 * 5 + 7] = INFINITY;
    expect_failure(ins_mc_mesh_grid(&m, v, &g, NULL, NULL), INS_MC_ERR_NUMERIC, &m);
    free(v);
}
END_TEST

START_TEST(bad_grid_or_options_are_invalid)
{
    ins_mc_grid g = mct_cube_grid(16, 1.0f);
    float *v = mct_sample(&sphere, &g);
    ins_mc_mesh m;
    ins_mc_grid zero = g;
    zero.dims[1] = 0;
    expect_failure(ins_mc_mesh_grid(&m, v, &zero, NULL, NULL), INS_MC_ERR_INVALID, &m);
    expect_failure(ins_mc_mesh_field(&m, mct_eval, (void *)&sphere, &zero, NULL, NULL),
                   INS_MC_ERR_INVALID, &m);
    ins_mc_grid one = g;
    one.dims[2] = 1;
    expect_failure(ins_mc_mesh_field(&m, mct_eval, (void *)&sphere, &one, NULL, NULL),
                   INS_MC_ERR_INVALID, &m);
    ins_mc_grid flat = g;
    flat.spacing[0] = 0;
    expect_failure(ins_mc_mesh_grid(&m, v, &flat, NULL, NULL), INS_MC_ERR_INVALID, &m);
    ins_mc_options refine = {.refine_steps = 3};
    expect_failure(ins_mc_mesh_grid(&m, v, &g, &refine, NULL), INS_MC_ERR_INVALID, &m);
    ins_mc_options negative = {.batch = -1};
    expect_failure(ins_mc_mesh_field(&m, mct_eval, (void *)&sphere, &g, &negative, NULL),
                   INS_MC_ERR_INVALID, &m);
    ins_mc_options nan_iso = {.iso = NAN};
    expect_failure(ins_mc_mesh_grid(&m, v, &g, &nan_iso, NULL), INS_MC_ERR_INVALID, &m);
    free(v);
}
END_TEST

START_TEST(status_strings_are_distinct)
{
    for (int a = INS_MC_OK; a <= INS_MC_ERR_TOO_LARGE; a++)
        for (int b = a + 1; b <= INS_MC_ERR_TOO_LARGE; b++)
            ck_assert_str_ne(ins_mc_status_str((ins_mc_status)a),
                             ins_mc_status_str((ins_mc_status)b));
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("mesher_field");
    TCase *tc = tcase_create("field");
    tcase_add_test(tc, sphere_coarse_to_fine_equals_full_grid_at_128);
    tcase_add_test(tc, torus_coarse_to_fine_equals_full_grid_at_96);
    tcase_add_test(tc, coarse_to_fine_same_for_one_and_two_threads);
    tcase_add_test(tc, anisotropic_grid_coarse_to_fine_equals_full_grid);
    tcase_add_test(tc, field_without_surface_gives_empty_mesh);
    tcase_add_test(tc, refinement_moves_vertices_onto_the_surface);
    tcase_add_test(tc, nan_from_callback_is_a_numeric_error);
    tcase_add_test(tc, failing_callback_is_an_eval_error);
    tcase_add_test(tc, nan_in_array_is_a_numeric_error);
    tcase_add_test(tc, bad_grid_or_options_are_invalid);
    tcase_add_test(tc, status_strings_are_distinct);
    suite_add_tcase(s, tc);
    return s;
}

int main(void) { return ins_test_run_suite(suite()); }
