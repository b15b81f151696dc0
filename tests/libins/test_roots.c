/* Broyden recovers known roots, and the query and repose passes agree. */
#include <check.h>
#include <string.h>

#include "testmodel.h"

/* Known roots: q at random, x' = LBS(q), solve from every bone. */
START_TEST(broyden_recovers_roots)
{
    ins_model *m = test_model(INS_PRESET_SMALL, INS_VARIANT_INS, 5, 1);
    ins_rng r = {6};
    ins_real bones[INS_MAX_BONES][12], inv[INS_MAX_BONES][12];
    int J = TEST_BONES, init[TEST_BONES] = {0, 1, 2, 3, 4};
    int cases = 0, recovered = 0, n = INS_TILE;
    ins_arena ar = {0};
    ins_broyden_opts o = {1e-5f, 50, 0};
    for (int rep = 0; rep < 40; rep++) {
        test_random_pose(bones, J, &r, 0.8, 0.2);
        for (int b = 0; b < J; b++) ins_rigid_inverse(inv[b], bones[b]);
        ins_real q[3 * INS_TILE], xp[3 * INS_TILE], sol[3 * INS_TILE * TEST_BONES];
        unsigned char valid[INS_TILE * TEST_BONES];
        test_uniform(q, 3 * n, -.6, .6, &r);
        ins_arena_reset(&ar);
        ins_lbs_acts acts;
        const ins_real *w = ins_lbs_weights(&acts, &ar, m->params, &m->lbs, q, n);
        ins_lbs_blend(xp, NULL, w, q, (const ins_real(*)[12])bones, m->lbs.joint, n, J);
        long iters = 0;
        ins_broyden_solve(sol, valid, &iters, &ar, m->params, &m->lbs, (const ins_real(*)[12])bones,
                          (const ins_real(*)[12])inv, xp, n, init, J, &o);
        for (int p = 0; p < n; p++) {
            cases++;
            for (int k = 0; k < J; k++) {
                const ins_real *s = sol + 3 * (p * J + k);
                double d = fabs(s[0] - q[3 * p]) + fabs(s[1] - q[3 * p + 1]) + fabs(s[2] - q[3 * p + 2]);
                if (valid[p * J + k] && d < 1e-3) {
                    recovered++;
                    break;
                }
            }
        }
    }
    ins_arena_free(&ar);
    double rate = (double)recovered / cases;
    ck_assert_msg(rate >= 0.99, "recovered %d of %d known roots (%.2f%%)", recovered, cases, 100 * rate);
    ins_model_free(m);
}
END_TEST

/* Valid roots really have a residual below the threshold. */
START_TEST(valid_means_converged)
{
    ins_model *m = test_model(INS_PRESET_SMALL, INS_VARIANT_INS, 7, 1);
    ins_rng r = {8};
    ins_real bones[TEST_BONES][12];
    test_random_pose(bones, TEST_BONES, &r, 0.8, 0.2);
    ins_pose pose;
    ck_assert_int_eq(ins_pose_prepare(&pose, m, &bones[0][0]), INS_OK);
    int n = 1000, K = TEST_BONES;
    ins_real *x = malloc(sizeof(ins_real) * 3 * n), *q = malloc(sizeof(ins_real) * 3 * n * K);
    unsigned char *valid = malloc((size_t)n * K);
    test_uniform(x, 3 * n, -.8, .8, &r);
    ins_query_out out = {.cand_q = q, .cand_valid = valid};
    ck_assert_int_eq(ins_query(m, &pose, x, n, NULL, &out, NULL), INS_OK);
    /* recompute x' = H_d(x) and the residual of each valid candidate */
    ins_arena ar = {0};
    ins_real *xp = malloc(sizeof(ins_real) * 3 * n);
    int nvalid = 0;
    for (int s = 0; s < n; s += INS_TILE) {
        int len = n - s < INS_TILE ? n - s : INS_TILE;
        ins_arena_reset(&ar);
        ins_real xm[3 * INS_TILE]; /* the pass works in model coordinates */
        ins_affine_apply_n(xm, pose.to_model, x + 3 * s, len);
        ins_pin_forward(xp + 3 * s, NULL, &ar, m->params, &m->pin_d, pose.z, xm, len);
    }
    for (int c = 0; c < n * K; c++) {
        if (!valid[c]) continue;
        nvalid++;
        ins_arena_reset(&ar);
        ins_lbs_acts acts;
        const ins_real *w = ins_lbs_weights(&acts, &ar, m->params, &m->lbs, q + 3 * c, 1);
        ins_real y[3];
        ins_lbs_blend(y, NULL, w, q + 3 * c, (const ins_real(*)[12])pose.model_bones, m->lbs.joint, 1, K);
        const ins_real *t = xp + 3 * (c / K);
        double res = sqrt((y[0] - t[0]) * (y[0] - t[0]) + (y[1] - t[1]) * (y[1] - t[1]) + (y[2] - t[2]) * (y[2] - t[2]));
        ck_assert_msg(res < 2e-5, "valid candidate %d has residual %g", c, res);
    }
    ck_assert_msg(nvalid > n / 2, "only %d valid candidates", nvalid);
    ins_arena_free(&ar);
    free(x), free(q), free(valid), free(xp);
    ins_pose_free(&pose);
    ins_model_free(m);
}
END_TEST

/* repose(x_c) = x_d, then the query pass at x_d has a candidate whose canonical point is x_c. */
static void check_passes_agree(ins_variant v)
{
    ins_model *m = test_model(INS_PRESET_SMALL, v, 9, 1);
    ins_rng r = {10};
    ins_real bones[TEST_BONES][12];
    test_random_pose(bones, TEST_BONES, &r, 0.7, 0.2);
    ins_pose pose;
    ck_assert_int_eq(ins_pose_prepare(&pose, m, &bones[0][0]), INS_OK);
    int n = 2000, K = TEST_BONES;
    ins_real *xc = malloc(sizeof(ins_real) * 3 * n), *xd = malloc(sizeof(ins_real) * 3 * n);
    ins_real *cand = malloc(sizeof(ins_real) * 3 * n * K);
    unsigned char *valid = malloc((size_t)n * K);
    test_uniform(xc, 3 * n, -.6, .6, &r);
    ck_assert_int_eq(ins_repose(m, &pose, xc, n, xd), INS_OK);
    ins_query_out out = {.cand_xc = cand, .cand_valid = valid};
    ck_assert_int_eq(ins_query(m, &pose, xd, n, NULL, &out, NULL), INS_OK);
    int agree = 0;
    double moved = 0;
    for (int p = 0; p < n; p++) {
        double best = INFINITY;
        for (int k = 0; k < K; k++) {
            if (!valid[p * K + k]) continue;
            const ins_real *c = cand + 3 * (p * K + k);
            double d = fmax(fabs(c[0] - xc[3 * p]), fmax(fabs(c[1] - xc[3 * p + 1]), fabs(c[2] - xc[3 * p + 2])));
            best = fmin(best, d);
        }
        agree += best < 1e-4;
        moved = fmax(moved, fabs(xd[3 * p] - xc[3 * p]));
    }
    ck_assert_msg(moved > 0.05, "the pose barely moves points");
    ck_assert_msg(agree >= n * 0.99, "%s: only %d of %d points found their canonical point again",
                  ins_variant_name(v), agree, n);
    free(xc), free(xd), free(cand), free(valid);
    ins_pose_free(&pose);
    ins_model_free(m);
}

START_TEST(passes_agree_ins) { check_passes_agree(INS_VARIANT_INS); }
END_TEST
START_TEST(passes_agree_no_lbsnet) { check_passes_agree(INS_VARIANT_NO_LBSNET); }
END_TEST

START_TEST(bad_pose_rejected)
{
    ins_model *m = test_model(INS_PRESET_TINY, INS_VARIANT_INS, 1, 0);
    ins_real bones[TEST_BONES][12] = {{0}};
    for (int b = 0; b < TEST_BONES; b++) bones[b][0] = bones[b][5] = bones[b][10] = 1;
    ins_pose pose;
    bones[2][3] = NAN;
    ck_assert_int_eq(ins_pose_prepare(&pose, m, &bones[0][0]), INS_ERR_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_last_error(), "bone 2"));
    bones[2][3] = 0;
    bones[1][0] = 2; /* a scale is not rigid */
    ck_assert_int_eq(ins_pose_prepare(&pose, m, &bones[0][0]), INS_ERR_INVALID);
    bones[1][0] = 1;
    ck_assert_int_eq(ins_pose_prepare(&pose, m, &bones[0][0]), INS_OK);
    ins_real x[3] = {0, INFINITY, 0}, logit;
    ins_query_out out = {.logit = &logit};
    ck_assert_int_eq(ins_query(m, &pose, x, 1, NULL, &out, NULL), INS_ERR_INVALID);
    ins_pose_free(&pose);
    ins_model_free(m);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("roots and passes");
    TCase *tc = tcase_create("broyden");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, broyden_recovers_roots);
    tcase_add_test(tc, valid_means_converged);
    tcase_add_test(tc, passes_agree_ins);
    tcase_add_test(tc, passes_agree_no_lbsnet);
    tcase_add_test(tc, bad_pose_rejected);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
