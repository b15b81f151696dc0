/* Marching cubes on random fields: every case and every ambiguous face decision comes up,
 * and the mesh must still be closed, oriented and free of coincident vertices. */
#include "ins_test.h"
#include "mc_test_util.h"

#include <stdint.h>
#include <stdlib.h>

static uint64_t rng_next(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return *s;
}

/* n^3 random samples in [-1, 1] (levels > 0: only the values -1, 0, 1 when 3), with the
 * grid's outer faces set to -1 so that the level set is closed. */
static float *random_field(int n, uint64_t seed, int levels)
{
    float *v = malloc(sizeof(float) * (size_t)n * n * n);
    ck_assert_ptr_nonnull(v);
    uint64_t s = seed * 0x9e3779b97f4a7c15ull + 1;
    for (int k = 0; k < n; k++)
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) {
                double u = (double)(rng_next(&s) >> 11) / 9007199254740992.0;
                float x = levels ? (float)((int)(u * levels) - (levels - 1) / 2)
                                 : (float)(2 * u - 1);
                int edge = i == 0 || j == 0 || k == 0 || i == n - 1 || j == n - 1 || k == n - 1;
                v[((size_t)k * n + j) * n + i] = edge ? -1.0f : x;
            }
    return v;
}

static void check_random_closed(int levels, float iso)
{
    const int n = 18;
    ins_mc_grid g = mct_cube_grid(n, 1.0f);
    for (uint64_t seed = 1; seed <= 40; seed++) {
        float *v = random_field(n, seed, levels);
        ins_mc_options opt = {.iso = iso};
        ins_mc_mesh m;
        ck_assert_int_eq(ins_mc_mesh_grid(&m, v, &g, &opt, NULL), INS_MC_OK);
        mct_assert_watertight(&m);
        ck_assert_int_eq(mct_duplicate_vertices(&m), 0);
        ck_assert_int_eq(mct_euler(&m) % 2, 0);
        double vol = ins_mc_enclosed_volume(m.vertices, m.n_vertices, m.triangles, m.n_triangles);
        ck_assert_msg(vol > 0, "seed %d: volume %g", (int)seed, vol);
        ins_mc_mesh_free(&m);
        free(v);
    }
}

START_TEST(random_fields_give_closed_oriented_meshes) { check_random_closed(0, 0.0f); }
END_TEST

START_TEST(random_fields_at_other_iso_give_closed_meshes) { check_random_closed(0, 0.37f); }
END_TEST

/* Samples exactly at the iso level (outside, by the > rule) everywhere. */
START_TEST(samples_on_the_iso_level_give_distinct_vertices) { check_random_closed(3, 0.0f); }
END_TEST

START_TEST(random_field_same_for_one_and_two_threads)
{
    const int n = 40;
    ins_mc_grid g = mct_cube_grid(n, 1.0f);
    float *v = random_field(n, 7, 0);
    ins_mc_mesh m1, m2;
    ins_mc_options o1 = {.n_threads = 1}, o2 = {.n_threads = 2};
    ck_assert_int_eq(ins_mc_mesh_grid(&m1, v, &g, &o1, NULL), INS_MC_OK);
    ck_assert_int_eq(ins_mc_mesh_grid(&m2, v, &g, &o2, NULL), INS_MC_OK);
    ck_assert_int_gt(m1.n_triangles, 1000);
    ck_assert(mct_same_mesh(&m1, &m2));
    ins_mc_mesh_free(&m1);
    ins_mc_mesh_free(&m2);
    free(v);
}
END_TEST

/* The callback path on a random field (nearest sample): whatever the coarse search finds
 * must still be closed, since the finest level is closed along the surface. */
typedef struct {
    const float *v;
    ins_mc_grid g;
} nearest_field;

static int nearest_eval(void *ctx, const float *p, int n, float *out)
{
    const nearest_field *f = ctx;
    for (int q = 0; q < n; q++) {
        int idx[3];
        for (int a = 0; a < 3; a++) {
            idx[a] = (int)((p[3 * q + a] - f->g.origin[a]) / f->g.spacing[a] + 0.5f);
            if (idx[a] < 0 || idx[a] >= f->g.dims[a])
                return 1; /* not a grid point: the test then fails on the status */
        }
        out[q] = f->v[((size_t)idx[2] * f->g.dims[1] + idx[1]) * f->g.dims[0] + idx[0]];
    }
    return 0;
}

START_TEST(random_field_coarse_to_fine_is_closed)
{
    const int n = 41;
    nearest_field f = {.g = mct_cube_grid(n, 1.0f)};
    for (uint64_t seed = 1; seed <= 6; seed++) {
        float *v = random_field(n, seed, 0);
        f.v = v;
        ins_mc_options opt = {.coarse_cells = 4};
        ins_mc_mesh m, full;
        ins_mc_stats st;
        ck_assert_int_eq(ins_mc_mesh_field(&m, nearest_eval, &f, &f.g, &opt, &st), INS_MC_OK);
        ck_assert_int_gt(st.n_levels, 1);
        mct_assert_watertight(&m);
        ck_assert_int_eq(mct_duplicate_vertices(&m), 0);
        /* Every component found is whole: the dense result has at least as many. */
        ck_assert_int_eq(ins_mc_mesh_grid(&full, v, &f.g, NULL, NULL), INS_MC_OK);
        ck_assert_int_le(m.n_triangles, full.n_triangles);
        ck_assert_int_le(mct_components(&m), mct_components(&full));
        ins_mc_mesh_free(&m);
        ins_mc_mesh_free(&full);
        free(v);
    }
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("mesher_random");
    TCase *tc = tcase_create("random");
    tcase_add_test(tc, random_fields_give_closed_oriented_meshes);
    tcase_add_test(tc, random_fields_at_other_iso_give_closed_meshes);
    tcase_add_test(tc, samples_on_the_iso_level_give_distinct_vertices);
    tcase_add_test(tc, random_field_same_for_one_and_two_threads);
    tcase_add_test(tc, random_field_coarse_to_fine_is_closed);
    suite_add_tcase(s, tc);
    return s;
}

int main(void) { return ins_test_run_suite(suite()); }
