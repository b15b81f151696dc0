/* Marching cubes on analytic closed shapes (sampled arrays): topology, volume, accuracy. */
#include "ins_test.h"
#include "mc_test_util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static const mct_shape sphere = {.kind = MCT_SPHERE, .center = {0.03, -0.02, 0.01}, .radius = 0.7};
static const mct_shape torus = {.kind = MCT_TORUS, .center = {0.01, 0.02, -0.03}, .radius = 0.25,
                                .major = 0.6};
static const mct_shape gyroid = {.kind = MCT_GYROID_BALL, .radius = 0.85, .period = 0.6};

/* Meshes `shape` sampled on an n^3 grid over [-1, 1]^3. */
static ins_mc_mesh mesh_of(const mct_shape *shape, int n, ins_mc_grid *grid_out)
{
    ins_mc_grid g = mct_cube_grid(n, 1.0f);
    float *v = mct_sample(shape, &g);
    ins_mc_mesh m;
    ck_assert_int_eq(ins_mc_mesh_grid(&m, v, &g, NULL, NULL), INS_MC_OK);
    free(v);
    if (grid_out)
        *grid_out = g;
    return m;
}

static void check_closed(const mct_shape *shape, int n, int64_t chi)
{
    ins_mc_mesh m = mesh_of(shape, n, NULL);
    mct_assert_watertight(&m);
    ck_assert_int_eq(mct_duplicate_vertices(&m), 0);
    ck_assert_int_eq(mct_components(&m), 1);
    ck_assert_int_eq(mct_euler(&m), chi);
    ins_mc_mesh_free(&m);
}

static void check_volume(const mct_shape *shape, int n, double rel_tol)
{
    ins_mc_mesh m = mesh_of(shape, n, NULL);
    double vol = ins_mc_enclosed_volume(m.vertices, m.n_vertices, m.triangles, m.n_triangles);
    double ref = mct_volume(shape), err = fabs(vol - ref) / ref;
    printf("volume %d^3: %.6f, exact %.6f, relative error %.5f\n", n, vol, ref, err);
    ck_assert_msg(vol > 0, "volume %g: triangles face inward", vol);
    ck_assert_msg(err < rel_tol, "volume %g vs %g: relative error %g", vol, ref, err);
    ins_mc_mesh_free(&m);
}

static void check_distance(const mct_shape *shape, int n)
{
    ins_mc_grid g;
    ins_mc_mesh m = mesh_of(shape, n, &g);
    double d = mct_max_surface_distance(shape, &m), h = g.spacing[0];
    printf("max distance %d^3: %.3g voxels\n", n, d / h);
    ck_assert_msg(d < 0.5 * h, "max distance %g > half a voxel %g", d, 0.5 * h);
    ins_mc_mesh_free(&m);
}

START_TEST(sphere_is_closed_genus_0) { check_closed(&sphere, 64, 2); }
END_TEST

START_TEST(sphere_volume_within_half_percent) { check_volume(&sphere, 64, 0.005); }
END_TEST

START_TEST(sphere_within_half_voxel) { check_distance(&sphere, 64); }
END_TEST

START_TEST(sphere_faces_outward)
{
    ins_mc_mesh m = mesh_of(&sphere, 48, NULL);
    for (size_t t = 0; t < m.n_triangles; t++) {
        const float *p[3];
        for (int k = 0; k < 3; k++)
            p[k] = m.vertices + 3 * (size_t)m.triangles[3 * t + k];
        double e1[3], e2[3], c[3];
        for (int a = 0; a < 3; a++) {
            e1[a] = p[1][a] - p[0][a];
            e2[a] = p[2][a] - p[0][a];
            c[a] = (p[0][a] + p[1][a] + p[2][a]) / 3.0 - sphere.center[a];
        }
        double nrm[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                         e1[0] * e2[1] - e1[1] * e2[0]};
        if (!(nrm[0] * c[0] + nrm[1] * c[1] + nrm[2] * c[2] > 0))
            ck_abort_msg("triangle %zu faces inward", t);
    }
    ins_mc_mesh_free(&m);
}
END_TEST

START_TEST(torus_is_closed_genus_1) { check_closed(&torus, 64, 0); }
END_TEST

START_TEST(torus_volume_within_half_percent) { check_volume(&torus, 96, 0.005); }
END_TEST

START_TEST(torus_within_half_voxel) { check_distance(&torus, 64); }
END_TEST

START_TEST(gyroid_ball_is_closed)
{
    ins_mc_mesh m = mesh_of(&gyroid, 96, NULL);
    mct_assert_watertight(&m);
    ck_assert_int_eq(mct_duplicate_vertices(&m), 0);
    int64_t chi = mct_euler(&m);
    printf("gyroid ball: %zu vertices, %zu triangles, chi %lld, %lld components\n", m.n_vertices,
           m.n_triangles, (long long)chi, (long long)mct_components(&m));
    ck_assert_int_eq(chi % 2, 0); /* a closed orientable surface */
    ck_assert_int_lt(chi, 0);     /* a labyrinth: many handles */
    ins_mc_mesh_free(&m);
}
END_TEST

START_TEST(gyroid_ball_volume_is_half_the_ball) { check_volume(&gyroid, 96, 0.005); }
END_TEST

START_TEST(gyroid_ball_within_half_voxel)
{
    ins_mc_grid g;
    ins_mc_mesh m = mesh_of(&gyroid, 96, &g);
    double d = mct_max_edge_crossing_distance(&gyroid, &g, &m), h = g.spacing[0];
    printf("gyroid max vertex distance: %.3g voxels\n", d / h);
    ck_assert_msg(d < 0.5 * h, "max distance %g > half a voxel %g", d, 0.5 * h);
    ins_mc_mesh_free(&m);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("mesher_shapes");
    TCase *tc = tcase_create("shapes");
    tcase_add_test(tc, sphere_is_closed_genus_0);
    tcase_add_test(tc, sphere_volume_within_half_percent);
    tcase_add_test(tc, sphere_within_half_voxel);
    tcase_add_test(tc, sphere_faces_outward);
    tcase_add_test(tc, torus_is_closed_genus_1);
    tcase_add_test(tc, torus_volume_within_half_percent);
    tcase_add_test(tc, torus_within_half_voxel);
    tcase_add_test(tc, gyroid_ball_is_closed);
    tcase_add_test(tc, gyroid_ball_volume_is_half_the_ball);
    tcase_add_test(tc, gyroid_ball_within_half_voxel);
    suite_add_tcase(s, tc);
    return s;
}

int main(void) { return ins_test_run_suite(suite()); }
