/* Numerical faults: training on hard poses keeps every loss, gradient, weight and Adam moment
 * finite; a non-finite gradient is refused with the weights untouched; points whose roots do
 * not converge are counted and given the no-root logit, never a made-up value; NaN inputs are
 * refused. */
#include <check.h>
#include <math.h>
#include <string.h>

#include "ins_test.h"
#include "testmodel.h"

#define F 2
#define N 256

static int all_finite(const ins_real *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

/* Poses far from rest: any rotation up to a half turn per bone, shifts up to 0.5, points
 * over a box three times the body's size. */
static void hard_batch(ins_real *bones, ins_real *pts, ins_real *labels, ins_rng *r)
{
    for (int f = 0; f < F; f++) test_random_pose((ins_real(*)[12])(bones + f * TEST_BONES * 12), TEST_BONES, r, M_PI, 0.5);
    test_uniform(pts, F * N * 3, -1.5, 1.5, r);
    for (int i = 0; i < F * N; i++) {
        const ins_real *p = pts + 3 * i;
        labels[i] = p[0] * p[0] / 0.1 + p[1] * p[1] / 0.4 + p[2] * p[2] / 0.05 < 1;
    }
}

START_TEST(hard_poses_stay_finite)
{
    ins_model *m = test_model(INS_PRESET_TINY, INS_VARIANT_INS, 7, 0);
    static ins_real bones[F * TEST_BONES * 12], pts[F * N * 3], labels[F * N];
    ins_rng r = {99};
    ins_query_opts o = {.combine = INS_COMBINE_BLEND};
    long no_root = 0, points = 0;
    double first = 0, last = 0;
    const int steps = ins_test_repeats(60, 6);
    for (int step = 0; step < steps; step++) {
        hard_batch(bones, pts, labels, &r);
        ins_model_zero_grad(m);
        double loss = NAN, gn = NAN;
        ins_query_stats st = {0};
        ck_assert_int_eq(ins_loss_backward(m, F, bones, pts, labels, N, &o, &loss, &st), INS_OK);
        ck_assert_msg(isfinite(loss), "loss %g at step %d", loss, step);
        ck_assert_msg(all_finite(ins_model_grads(m), ins_model_num_params(m)), "gradient not finite at step %d", step);
        ck_assert_int_eq(ins_adam_step(m, &gn), INS_OK);
        ck_assert(isfinite(gn));
        no_root += st.no_root;
        points += st.points;
        if (step == 0) first = loss;
        last = loss;
    }
    ck_assert(all_finite(ins_model_params(m), ins_model_num_params(m)));
    ck_assert(all_finite(ins_model_adam_m(m), ins_model_num_params(m)));
    ck_assert_int_eq(points, (long)steps * F * N);
    ck_assert(no_root >= 0 && no_root <= points);
    fprintf(stderr, "hard poses: loss %.4f -> %.4f, no-root fraction %.4f over %ld points\n", first, last,
            (double)no_root / points, points);
    ins_model_free(m);
}
END_TEST

START_TEST(nonfinite_gradient_refused)
{
    ins_model *m = test_model(INS_PRESET_TINY, INS_VARIANT_INS, 8, 0);
    size_t n = ins_model_num_params(m);
    ins_real *before = malloc(sizeof(ins_real) * n);
    memcpy(before, ins_model_params(m), sizeof(ins_real) * n);
    const ins_real bad[2] = {NAN, INFINITY};
    for (int k = 0; k < 2; k++) {
        ins_model_zero_grad(m);
        ins_model_grads(m)[n / 2] = bad[k];
        double gn = 0;
        ck_assert_int_eq(ins_adam_step(m, &gn), INS_ERR_NUMERIC);
        ck_assert(!isfinite(gn));
        ck_assert_int_eq(ins_model_step(m), 0);
        ck_assert_msg(!memcmp(before, ins_model_params(m), sizeof(ins_real) * n), "weights changed");
        ck_assert(strstr(ins_last_error(), "not finite") != NULL);
    }
    free(before);
    ins_model_free(m);
}
END_TEST

START_TEST(unconverged_roots_counted)
{
    ins_model *m = test_model(INS_PRESET_TINY, INS_VARIANT_INS, 9, 0.5);
    ins_real bones[TEST_BONES][12];
    ins_rng r = {5};
    test_random_pose(bones, TEST_BONES, &r, 2.5, 0.3);
    ins_pose pose;
    ck_assert_int_eq(ins_pose_prepare(&pose, m, &bones[0][0]), INS_OK);
    enum { Q = 400 };
    static ins_real x[Q * 3], logit[Q], logit_strict[Q];
    test_uniform(x, 3 * Q, -1, 1, &r);
    /* far points too: the solver must give up on them cleanly */
    for (int i = 0; i < 3 * 20; i++) x[i] *= 1e4;
    ins_query_stats st = {0}, strict = {0};
    ins_query_out out = {.logit = logit}, out_strict = {.logit = logit_strict};
    ck_assert_int_eq(ins_query(m, &pose, x, Q, NULL, &out, &st), INS_OK);
    /* one Broyden iteration with a tolerance nothing meets: most roots do not converge */
    ins_query_opts o = {.max_iter = 1, .tol = 1e-30f};
    ck_assert_int_eq(ins_query(m, &pose, x, Q, &o, &out_strict, &strict), INS_OK);
    ck_assert_int_eq(st.points, Q);
    ck_assert_int_eq(strict.points, Q);
    ck_assert_msg(strict.no_root > st.no_root && strict.no_root > Q / 2, "no_root %ld (default %ld)",
                  strict.no_root, st.no_root);
    long at_floor = 0;
    for (int i = 0; i < Q; i++) {
        ck_assert(isfinite(logit[i]) && isfinite(logit_strict[i]));
        at_floor += logit_strict[i] == (ins_real)INS_NO_ROOT_LOGIT;
    }
    /* every point without a root, and only those (a real logit is never exactly -20) */
    ck_assert_int_eq(at_floor, strict.no_root);
    ins_pose_free(&pose);
    ins_model_free(m);
}
END_TEST

START_TEST(nonfinite_inputs_refused)
{
    ins_model *m = test_model(INS_PRESET_TINY, INS_VARIANT_INS, 10, 0);
    ins_real bones[TEST_BONES][12] = {{0}};
    for (int k = 0; k < TEST_BONES; k++) bones[k][0] = bones[k][5] = bones[k][10] = 1;
    ins_pose pose;
    ck_assert_int_eq(ins_pose_prepare(&pose, m, &bones[0][0]), INS_OK);
    ins_real x[6] = {0.1f, 0.2f, 0.0f, NAN, 0, 0}, logit[2];
    ins_query_out out = {.logit = logit};
    ck_assert_int_eq(ins_query(m, &pose, x, 2, NULL, &out, NULL), INS_ERR_INVALID);
    x[3] = INFINITY;
    ck_assert_int_eq(ins_query(m, &pose, x, 2, NULL, &out, NULL), INS_ERR_INVALID);
    ins_pose_free(&pose);
    bones[2][7] = NAN;
    ck_assert_int_eq(ins_pose_prepare(&pose, m, &bones[0][0]), INS_ERR_INVALID);
    ins_model_free(m);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("faults_numeric");
    TCase *tc = tcase_create("numeric");
    tcase_add_test(tc, hard_poses_stay_finite);
    tcase_add_test(tc, nonfinite_gradient_refused);
    tcase_add_test(tc, unconverged_roots_counted);
    tcase_add_test(tc, nonfinite_inputs_refused);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
