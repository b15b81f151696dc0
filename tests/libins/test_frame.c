/* Model coordinates (docs/DESIGN.md, "Coordinates"): moving the whole character rigidly
 * changes neither the pose code nor what the model predicts, and the model's
 * normalisation does not change its answers in the user's coordinates. */
#include <check.h>

#include "ins_test.h"
#include "testmodel.h"

/* out = G b for rigid 3x4 transforms. */
static void compose(ins_real *out, const ins_real *G, const ins_real *b)
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 4; j++) {
            ins_real s = j == 3 ? G[i * 4 + 3] : 0;
            for (int k = 0; k < 3; k++) s += G[i * 4 + k] * b[k * 4 + j];
            out[i * 4 + j] = s;
        }
}

START_TEST(global_motion_changes_nothing)
{
    ins_model *m = test_model(INS_PRESET_SMALL, INS_VARIANT_INS, 3, 0.5);
    ins_rng r = {4};
    ins_real bones[TEST_BONES][12], moved[TEST_BONES][12], G[1][12];
    test_random_pose(bones, TEST_BONES, &r, 0.6, 0.1);
    test_random_pose(G, 1, &r, 3.0, 0); /* a large turn... */
    G[0][3] = 2.5, G[0][7] = -1, G[0][11] = 0.7; /* ...and a walk across the room */
    for (int b = 0; b < TEST_BONES; b++) compose(moved[b], G[0], bones[b]);
    ins_pose p0, p1;
    ck_assert_int_eq(ins_pose_prepare(&p0, m, &bones[0][0]), INS_OK);
    ck_assert_int_eq(ins_pose_prepare(&p1, m, &moved[0][0]), INS_OK);
    for (int k = 0; k < m->cfg.pose_dim; k++)
        ck_assert_msg(fabs(p0.z[k] - p1.z[k]) < 1e-5, "pose code %d: %g against %g", k, p0.z[k], p1.z[k]);
    enum { N = 512 };
    static ins_real xc[3 * N], xd0[3 * N], xd1[3 * N], l0[N], l1[N];
    test_uniform(xc, 3 * N, -.5, .7, &r);
    ck_assert_int_eq(ins_repose(m, &p0, xc, N, xd0), INS_OK);
    ck_assert_int_eq(ins_repose(m, &p1, xc, N, xd1), INS_OK);
    double worst = 0;
    for (int i = 0; i < N; i++) { /* the moved character's vertex is the moved vertex */
        ins_real g[3];
        ins_rigid_apply(g, G[0], xd0 + 3 * i);
        for (int a = 0; a < 3; a++) worst = fmax(worst, fabs(g[a] - xd1[3 * i + a]));
    }
    ck_assert_msg(worst < 1e-5, "repose moved differently: %g", worst);
    ins_query_out o0 = {.logit = l0}, o1 = {.logit = l1};
    ck_assert_int_eq(ins_query(m, &p0, xd0, N, NULL, &o0, NULL), INS_OK);
    ck_assert_int_eq(ins_query(m, &p1, xd1, N, NULL, &o1, NULL), INS_OK);
    int differ = 0;
    for (int i = 0; i < N; i++) differ += fabs(l0[i] - l1[i]) > 1e-3 * (1 + fabs(l0[i]));
    ck_assert_msg(differ <= N / 100, "%d of %d occupancies changed with the character's place", differ, N);
    ins_pose_free(&p0);
    ins_pose_free(&p1);
    ins_model_free(m);
}
END_TEST

START_TEST(normalisation_is_internal)
{
    /* the same weights under another normalisation, with the user's data scaled to match */
    ins_model *a = test_model(INS_PRESET_TINY, INS_VARIANT_INS, 5, 0.5);
    ins_model *b = test_model(INS_PRESET_TINY, INS_VARIANT_INS, 5, 0.5);
    const float c[3] = {0.1f, -0.2f, 0.3f}, c100[3] = {10, -20, 30};
    ck_assert_int_eq(ins_model_set_normalization(a, c, 1.3f), INS_OK);
    ck_assert_int_eq(ins_model_set_normalization(b, c100, 0.013f), INS_OK);
    float zero[3] = {0, 0, 0};
    ck_assert_int_eq(ins_model_set_normalization(b, zero, 0), INS_ERR_INVALID);
    ins_rng r = {6};
    ins_real bones[TEST_BONES][12], big[TEST_BONES][12];
    test_random_pose(bones, TEST_BONES, &r, 0.6, 0.2);
    for (int k = 0; k < TEST_BONES; k++)
        for (int i = 0; i < 12; i++) big[k][i] = bones[k][i] * ((i % 4) == 3 ? 100 : 1);
    ins_pose pa, pb;
    ck_assert_int_eq(ins_pose_prepare(&pa, a, &bones[0][0]), INS_OK);
    ck_assert_int_eq(ins_pose_prepare(&pb, b, &big[0][0]), INS_OK);
    enum { N = 256 };
    static ins_real xc[3 * N], xcb[3 * N], xa[3 * N], xb[3 * N], la[N], lb[N];
    test_uniform(xc, 3 * N, -.5, .7, &r);
    for (int i = 0; i < 3 * N; i++) xcb[i] = 100 * xc[i];
    ck_assert_int_eq(ins_repose(a, &pa, xc, N, xa), INS_OK);
    ck_assert_int_eq(ins_repose(b, &pb, xcb, N, xb), INS_OK);
    for (int i = 0; i < 3 * N; i++) ck_assert_msg(fabs(100 * xa[i] - xb[i]) < 1e-3, "repose %d", i);
    ck_assert_int_eq(ins_occupancy(a, &pa, xc, N, la), INS_OK);
    ck_assert_int_eq(ins_occupancy(b, &pb, xcb, N, lb), INS_OK);
    for (int i = 0; i < N; i++) ck_assert_msg(fabs(la[i] - lb[i]) < 1e-3 * (1 + fabs(la[i])), "occupancy %d", i);
    ins_pose_free(&pa);
    ins_pose_free(&pb);
    ins_model_free(a);
    ins_model_free(b);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("model coordinates");
    TCase *tc = tcase_create("frame and units");
    tcase_add_test(tc, global_motion_changes_nothing);
    tcase_add_test(tc, normalisation_is_internal);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
