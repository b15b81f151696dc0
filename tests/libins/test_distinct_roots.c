/* Candidates that converge to the same root are evaluated once, weighted by their count:
 * the query and its gradients are the same function as with every candidate on its own. */
#include <check.h>
#include <string.h>

#include "ins_test.h"
#include "testmodel.h"

#define F 2
#define N 300

typedef struct {
    ins_real bones[F][TEST_BONES][12];
    ins_real pts[F * N * 3], labels[F * N];
} batch;

/* The limb folded: bone 1 and the bones after it turned by `angle` about z around joint 1
 * (0, 0.3, 0), so the folded part lies over bone 0 and points there have a root on each. */
static void folded_pose(ins_real (*bones)[12], double angle)
{
    double c = cos(angle), s = sin(angle), jy = test_joints[4];
    for (int k = 0; k < TEST_BONES; k++) {
        ins_real *B = bones[k];
        memset(B, 0, sizeof(ins_real) * 12);
        B[0] = B[5] = B[10] = 1;
        if (k == 0) continue;
        B[0] = (ins_real)c, B[1] = (ins_real)-s, B[4] = (ins_real)s, B[5] = (ins_real)c;
        B[3] = (ins_real)(s * jy);       /* x -> R (x - j) + j, j = (0, jy, 0) */
        B[7] = (ins_real)(jy - c * jy);
    }
}

/* folded: the folded pose (else random poses), points in a box of half-side `half` */
static void make_batch(batch *b, uint64_t seed, int folded, double half)
{
    ins_rng r = {seed};
    for (int f = 0; f < F; f++) {
        if (folded) folded_pose(b->bones[f], 2.4 + 0.3 * f);
        else test_random_pose(b->bones[f], TEST_BONES, &r, 0.8, 0.05);
    }
    test_uniform(b->pts, F * N * 3, -half, half, &r);
    for (int i = 0; i < F * N; i++) {
        const ins_real *p = b->pts + 3 * i;
        b->labels[i] = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < .35 * .35;
    }
}

static double max_abs_diff(const ins_real *a, const ins_real *b, size_t n, double *scale)
{
    double d = 0, s = 0;
    for (size_t i = 0; i < n; i++) {
        d = fmax(d, fabs((double)a[i] - b[i]));
        s = fmax(s, fabs((double)b[i]));
    }
    if (scale) *scale = s;
    return d;
}

/* Logits of frame 0 and the batch's gradient, with roots merged at merge_dist. */
static void run(ins_model *m, const batch *b, const int *init, int K, ins_combine combine,
                ins_real merge_dist, ins_real *logit, ins_real *grads, ins_query_stats *qs)
{
    ins_query_opts o = {.init_bones = init, .n_init = K, .combine = combine, .merge_dist = merge_dist};
    ins_pose pose;
    ck_assert_int_eq(ins_pose_prepare(&pose, m, &b->bones[0][0][0]), INS_OK);
    ins_query_out out = {.logit = logit};
    memset(qs, 0, sizeof *qs);
    ck_assert_int_eq(ins_query(m, &pose, b->pts, N, &o, &out, qs), INS_OK);
    ins_pose_free(&pose);
    ins_model_zero_grad(m);
    double loss;
    ck_assert_int_eq(ins_loss_backward(m, F, &b->bones[0][0][0], b->pts, b->labels, N, &o, &loss, NULL), INS_OK);
    memcpy(grads, ins_model_grads(m), sizeof(ins_real) * ins_model_num_params(m));
}

/* Rigid skinning of the folded limb: a point has a root on bone 0 (found from init 0) and
 * one on the folded part (from inits 1-4, which all move alike), so with the inits below
 * its two distinct roots stand for 2 and 7 candidates, and the blend must weigh them so. */
static void check_repeated_inits(ins_combine combine)
{
    ins_model *m = test_model(INS_PRESET_SMALL, INS_VARIANT_NO_LBSNET, 31, 1);
    batch *b = malloc(sizeof *b);
    make_batch(b, 32, 1, .4);
    int init[] = {0, 0, 1, 1, 2, 2, 3, 4, 4};
    int K = (int)(sizeof init / sizeof *init);
    size_t np = ins_model_num_params(m);
    ins_real l_merged[N], l_apart[N], *g_merged = malloc(sizeof(ins_real) * np), *g_apart = malloc(sizeof(ins_real) * np);
    ins_query_stats merged, apart;
    run(m, b, init, K, combine, 0, l_merged, g_merged, &merged);
    run(m, b, init, K, combine, -1, l_apart, g_apart, &apart);
    ck_assert_int_eq(merged.valid, apart.valid);
    ck_assert_int_eq(apart.distinct, apart.valid);
    ck_assert_msg(merged.distinct > N && merged.distinct < apart.valid / 2, "%ld distinct roots of %ld valid candidates",
                  merged.distinct, merged.valid);
    /* float32 products round differently with a row's place in the batch, and the batches
       are smaller merged: a few ulp of the largest value, no more */
    double lscale, scale;
    double dl = max_abs_diff(l_merged, l_apart, N, &lscale);
    double dg = max_abs_diff(g_merged, g_apart, np, &scale);
    ck_assert_msg(dl <= 1e-5 * lscale, "logits differ by %g (largest %g)", dl, lscale);
    ck_assert_msg(dg <= 1e-5 * scale, "gradients differ by %g (largest %g)", dg, scale);
    free(g_merged), free(g_apart), free(b);
    ins_model_free(m);
}

START_TEST(repeated_inits_blend) { check_repeated_inits(INS_COMBINE_BLEND); }
END_TEST
START_TEST(repeated_inits_max) { check_repeated_inits(INS_COMBINE_MAX); }
END_TEST

/* Every bone as an init, as the query runs: different inits reach the same roots only to
 * Broyden's tolerance, so the merged query and gradients agree with the unmerged ones to
 * what that tolerance moves the networks' outputs. */
START_TEST(all_inits_close_to_apart)
{
    ins_model *m = test_model(INS_PRESET_SMALL, INS_VARIANT_INS, 41, 1);
    batch *b = malloc(sizeof *b);
    make_batch(b, 42, 0, .6);
    int init[TEST_BONES] = {0, 1, 2, 3, 4};
    size_t np = ins_model_num_params(m);
    ins_real l_merged[N], l_apart[N], *g_merged = malloc(sizeof(ins_real) * np), *g_apart = malloc(sizeof(ins_real) * np);
    ins_query_stats merged, apart;
    run(m, b, init, TEST_BONES, INS_COMBINE_BLEND, 0, l_merged, g_merged, &merged);
    run(m, b, init, TEST_BONES, INS_COMBINE_BLEND, -1, l_apart, g_apart, &apart);
    ck_assert_msg(merged.distinct < merged.valid, "no candidates merged (%ld valid)", merged.valid);
    double scale, dl = max_abs_diff(l_merged, l_apart, N, NULL);
    double dg = max_abs_diff(g_merged, g_apart, np, &scale);
    ck_assert_msg(dl <= 1e-3, "logits differ by %g", dl);
    ck_assert_msg(dg <= 1e-3 * scale, "gradients differ by %g (largest %g)", dg, scale);
    free(g_merged), free(g_apart), free(b);
    ins_model_free(m);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("distinct_roots");
    TCase *tc = tcase_create("merged against apart");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, repeated_inits_blend);
    tcase_add_test(tc, repeated_inits_max);
    tcase_add_test(tc, all_inits_close_to_apart);
    suite_add_tcase(s, tc);
    return ins_test_run_suite(s);
}
