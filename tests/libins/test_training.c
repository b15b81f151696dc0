/* Training mechanics: the same bits for any thread count, Adam's groups, warm-up and
 * clipping, and a loss that falls when it is optimised. */
#include <check.h>
#include <omp.h>
#include <string.h>

#include "ins_test.h"
#include "testmodel.h"

#define F 2
#define N 300 /* several tiles per frame, a partial last tile */

typedef struct {
    ins_real bones[F][TEST_BONES][12];
    ins_real pts[F * N * 3], labels[F * N];
} batch;

/* Points inside a sphere of radius 0.35 around the origin are labelled inside. */
static void make_batch(batch *b, uint64_t seed)
{
    ins_rng r = {seed};
    for (int f = 0; f < F; f++) test_random_pose(b->bones[f], TEST_BONES, &r, 0.3, 0.05);
    test_uniform(b->pts, F * N * 3, -.6, .6, &r);
    for (int i = 0; i < F * N; i++) {
        const ins_real *p = b->pts + 3 * i;
        b->labels[i] = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < .35 * .35;
    }
}

static void grads_with_threads(ins_model *m, const batch *b, int threads, ins_real *out, double *loss)
{
    omp_set_num_threads(threads);
    ins_model_zero_grad(m);
    ins_query_opts o = {.combine = INS_COMBINE_BLEND};
    ck_assert_int_eq(ins_loss_backward(m, F, &b->bones[0][0][0], b->pts, b->labels, N, &o, loss, NULL), INS_OK);
    memcpy(out, ins_model_grads(m), sizeof(ins_real) * ins_model_num_params(m));
}

START_TEST(same_bits_any_thread_count)
{
    ins_model *m = test_model(INS_PRESET_SMALL, INS_VARIANT_INS, 21, 1);
    batch *b = malloc(sizeof *b);
    make_batch(b, 22);
    size_t n = ins_model_num_params(m);
    ins_real *g1 = malloc(sizeof(ins_real) * n), *g2 = malloc(sizeof(ins_real) * n), *g3 = malloc(sizeof(ins_real) * n);
    double l1, l2, l3;
    grads_with_threads(m, b, 1, g1, &l1);
    grads_with_threads(m, b, 2, g2, &l2);
    grads_with_threads(m, b, 3, g3, &l3);
    ck_assert(l1 == l2 && l1 == l3);
    ck_assert(memcmp(g1, g2, sizeof(ins_real) * n) == 0);
    ck_assert(memcmp(g1, g3, sizeof(ins_real) * n) == 0);
    double norm = 0;
    for (size_t i = 0; i < n; i++) norm += g1[i] * g1[i];
    ck_assert(norm > 0);
    /* and the query pass */
    ins_pose pose;
    ck_assert_int_eq(ins_pose_prepare(&pose, m, &b->bones[0][0][0]), INS_OK);
    ins_real *o1 = malloc(sizeof(ins_real) * N), *o2 = malloc(sizeof(ins_real) * N);
    ins_real *r1 = malloc(sizeof(ins_real) * 3 * N), *r2 = malloc(sizeof(ins_real) * 3 * N);
    omp_set_num_threads(1);
    ck_assert_int_eq(ins_query(m, &pose, b->pts, N, NULL, &(ins_query_out){.logit = o1}, NULL), INS_OK);
    ck_assert_int_eq(ins_repose(m, &pose, b->pts, N, r1), INS_OK);
    omp_set_num_threads(2);
    ck_assert_int_eq(ins_query(m, &pose, b->pts, N, NULL, &(ins_query_out){.logit = o2}, NULL), INS_OK);
    ck_assert_int_eq(ins_repose(m, &pose, b->pts, N, r2), INS_OK);
    ck_assert(memcmp(o1, o2, sizeof(ins_real) * N) == 0);
    ck_assert(memcmp(r1, r2, sizeof(ins_real) * 3 * N) == 0);
    ins_pose_free(&pose);
    free(o1), free(o2), free(r1), free(r2), free(g1), free(g2), free(g3), free(b);
    ins_model_free(m);
}
END_TEST

/* One Adam step by hand for a PIN weight and an occupancy weight, with clipping on. */
START_TEST(adam_groups_warmup_clip)
{
    ins_model *m = test_model(INS_PRESET_TINY, INS_VARIANT_INS, 31, 1);
    size_t n = ins_model_num_params(m);
    ins_real *p0 = malloc(sizeof(ins_real) * n);
    memcpy(p0, m->params, sizeof(ins_real) * n);
    ins_rng r = {32};
    test_uniform(m->grads, n, -1, 1, &r); /* norm far above clip_norm = 4 */
    double gn = 0;
    for (size_t i = 0; i < n; i++) gn += (double)m->grads[i] * m->grads[i];
    gn = sqrt(gn);
    ck_assert(gn > m->cfg.clip_norm);
    size_t i_pin = m->tensors[0].offset, i_occ = 0;
    for (int t = 0; t < m->n_tensors; t++) {
        if (m->tensors[t].part == INS_PART_PIN_C && i_pin == m->tensors[0].offset) i_pin = m->tensors[t].offset;
        if (m->tensors[t].part == INS_PART_OCCUPANCY) i_occ = m->tensors[t].offset;
    }
    ins_real g_pin = m->grads[i_pin], g_occ = m->grads[i_occ];
    double norm;
    ck_assert_int_eq(ins_adam_step(m, &norm), INS_OK);
    ck_assert(fabs(norm - gn) < 1e-3 * gn);
    double warm = m->cfg.warmup_factor + (1 - m->cfg.warmup_factor) / m->cfg.warmup_steps;
    /* first Adam step moves each weight by lr * g/|g| (bias-corrected) */
    double clip = m->cfg.clip_norm / gn, eps = 1e-8;
    double want_pin = p0[i_pin] - m->cfg.lr_pin * warm * (g_pin * clip) / (fabs(g_pin * clip) + eps);
    double want_occ = p0[i_occ] - m->cfg.lr_rest * warm * (g_occ * clip) / (fabs(g_occ * clip) + eps);
    ck_assert_msg(fabs(m->params[i_pin] - want_pin) < 1e-7, "PIN weight %g, expected %g", m->params[i_pin], want_pin);
    ck_assert_msg(fabs(m->params[i_occ] - want_occ) < 1e-7, "occupancy weight %g, expected %g", m->params[i_occ], want_occ);
    ck_assert_int_eq(ins_model_step(m), 1);
    /* a NaN gradient is refused and changes nothing */
    memcpy(p0, m->params, sizeof(ins_real) * n);
    m->grads[3] = NAN;
    ck_assert_int_eq(ins_adam_step(m, NULL), INS_ERR_NUMERIC);
    ck_assert(memcmp(p0, m->params, sizeof(ins_real) * n) == 0);
    ck_assert_int_eq(ins_model_step(m), 1);
    /* the cosine decay (--lr-decay): half-way through, the first step moves a weight by
     * lr * warm * (F + (1 - F) / 2) */
    m->grads[3] = 0;
    ins_model_free(m);
    m = test_model(INS_PRESET_TINY, INS_VARIANT_INS, 31, 1);
    m->cfg.lr_final = 0.1f;
    ins_model_set_progress(m, 0.5);
    memcpy(p0, m->params, sizeof(ins_real) * n);
    test_uniform(m->grads, n, -1, 1, &r);
    g_occ = m->grads[i_occ];
    ck_assert_int_eq(ins_adam_step(m, &norm), INS_OK);
    clip = m->cfg.clip_norm / norm;
    want_occ = p0[i_occ] - m->cfg.lr_rest * warm * (0.1 + 0.9 * 0.5) * (g_occ * clip) / (fabs(g_occ * clip) + eps);
    ck_assert_msg(fabs(m->params[i_occ] - want_occ) < 1e-7, "decayed weight %g, expected %g", m->params[i_occ], want_occ);
    free(p0);
    ins_model_free(m);
}
END_TEST

START_TEST(loss_falls)
{
    ins_model *m = test_model(INS_PRESET_TINY, INS_VARIANT_INS, 41, 0);
    batch *b = malloc(sizeof *b);
    make_batch(b, 42);
    ins_query_opts o = {.combine = INS_COMBINE_BLEND};
    double first = 0, last = 0;
    const int steps = ins_test_repeats(100, 8);
    for (int step = 0; step < steps; step++) {
        ins_model_zero_grad(m);
        double loss;
        ck_assert_int_eq(ins_loss_backward(m, F, &b->bones[0][0][0], b->pts, b->labels, N, &o, &loss, NULL), INS_OK);
        ck_assert_int_eq(ins_adam_step(m, NULL), INS_OK);
        if (step == 0) first = loss;
        last = loss;
    }
    ck_assert_msg(last < (ins_test_light() ? 1 : 0.7) * first, "loss went from %g to %g", first, last);
    free(b);
    ins_model_free(m);
}
END_TEST

/* Skin weights that fall off with the distance to each joint: the LBS network learns them. */
START_TEST(lbs_fits_skin_weights)
{
    ins_model *m = test_model(INS_PRESET_SMALL, INS_VARIANT_INS, 51, 0);
    ins_rng r = {52};
    int n = ins_test_repeats(2000, 300), J = TEST_BONES;
    ins_real *p = malloc(sizeof(ins_real) * 3 * n), *w = malloc(sizeof(ins_real) * n * J);
    test_uniform(p, 3 * n, -.4, .8, &r);
    for (int i = 0; i < n; i++)
        for (int b = 0; b < J; b++) {
            double d2 = 0;
            for (int a = 0; a < 3; a++) d2 += pow(p[3 * i + a] - test_joints[3 * b + a], 2);
            w[i * J + b] = (ins_real)exp(-d2 / 0.01);
        }
    double before, after;
    ck_assert_int_eq(ins_lbs_fit(m, p, w, n, 1, 0, &before), INS_OK); /* lr 0: just the loss */
    ck_assert_int_eq(ins_lbs_fit(m, p, w, n, ins_test_repeats(300, 10), 3e-3f, &after), INS_OK);
    ck_assert_msg(after < (ins_test_light() ? 1 : 0.5) * before, "cross-entropy %g -> %g", before, after);
    /* the dominant bone agrees almost everywhere */
    ins_arena ar = {0};
    ins_lbs_acts acts;
    const ins_real *got = ins_lbs_weights(&acts, &ar, m->params, &m->lbs, p, n);
    int agree = 0;
    for (int i = 0; i < n; i++) {
        int a = 0, b = 0;
        for (int k = 1; k < J; k++) {
            if (got[i * J + k] > got[i * J + a]) a = k;
            if (w[i * J + k] > w[i * J + b]) b = k;
        }
        agree += a == b;
    }
    ck_assert_msg(ins_test_light() || agree > 0.9 * n, "dominant bone agrees at %d of %d points", agree, n);
    ins_real bad = NAN;
    w[7] = bad;
    ck_assert_int_eq(ins_lbs_fit(m, p, w, n, 1, 1e-3f, NULL), INS_ERR_INVALID);
    ins_arena_free(&ar);
    free(p), free(w);
    ins_model_free(m);
    m = test_model(INS_PRESET_TINY, INS_VARIANT_NO_LBSNET, 1, 0);
    ins_real q[3] = {0}, ww[TEST_BONES] = {1};
    ck_assert_int_eq(ins_lbs_fit(m, q, ww, 1, 1, 1e-3f, NULL), INS_ERR_INVALID);
    ins_model_free(m);
}
END_TEST

/* The bootstrap's nearest-bone rule gives every bone the space around it from the skeleton
 * alone. (On this simple skeleton SNARF's joint targets alone come close too; where they do
 * not, with the occupancy loss beside them on a real character, is in docs/RESULTS.md.)
 * A skeleton of long bones: */
static const float long_joints[3 * TEST_BONES] = {0, 0, 0, 0, .8f, 0, 0, 1.6f, 0, .7f, 1.2f, 0, -.7f, 1.2f, 0};
#define test_joints long_joints

static double nearest_agreement_after_bootstrap(int nearest, int steps)
{
    ins_config cfg;
    ck_assert_int_eq(ins_config_preset(&cfg, INS_PRESET_SMALL, INS_VARIANT_INS, TEST_BONES), INS_OK);
    cfg.bootstrap_nearest = nearest;
    ins_model *m;
    ck_assert_int_eq(ins_model_create(&m, &cfg, 61, test_joints, test_parents), INS_OK);
    ins_real bones[TEST_BONES][12] = {{0}};
    for (int b = 0; b < TEST_BONES; b++) bones[b][0] = bones[b][5] = bones[b][10] = 1;
    double lo, lw;
    for (int k = 0; k < steps; k++) {
        ins_model_zero_grad(m);
        ck_assert_int_eq(ins_bootstrap_backward(m, 1, &bones[0][0], 100 + (uint64_t)k, &lo, &lw), INS_OK);
        ck_assert_int_eq(ins_adam_step(m, NULL), INS_OK);
    }
    /* points around the bones, as a body would be: within 0.08 of a segment */
    ins_rng r = {62};
    int n = 2000, agree = 0;
    ins_real *q = malloc(sizeof(ins_real) * 3 * n);
    for (int i = 0; i < n; i++) {
        int b = 1 + (int)(ins_rng_uniform(&r) * (TEST_BONES - 1)), p = test_parents[b];
        double t = ins_rng_uniform(&r);
        for (int a = 0; a < 3; a++)
            q[3 * i + a] = (ins_real)(test_joints[3 * p + a] + t * (test_joints[3 * b + a] - test_joints[3 * p + a]) +
                                      0.08 * (2 * ins_rng_uniform(&r) - 1));
    }
    ins_arena ar = {0};
    ins_lbs_acts acts;
    const ins_real *w = ins_lbs_weights(&acts, &ar, m->params, &m->lbs, q, n);
    for (int i = 0; i < n; i++) {
        int best = 0;
        for (int k = 1; k < TEST_BONES; k++)
            if (w[i * TEST_BONES + k] > w[i * TEST_BONES + best]) best = k;
        agree += best == ins_nearest_bone(test_joints, test_parents, TEST_BONES, q + 3 * i);
    }
    ins_arena_free(&ar);
    free(q);
    ins_model_free(m);
    return (double)agree / n;
}
#undef test_joints

START_TEST(bootstrap_nearest_bone)
{
    int steps = ins_test_repeats(300, 40);
    double with = nearest_agreement_after_bootstrap(1, steps), without = nearest_agreement_after_bootstrap(0, steps);
    printf("bootstrap %d steps: nearest bone at %.3f of the points with the rule, %.3f without\n", steps, with, without);
    if (ins_test_light()) return;
    ck_assert_msg(with >= 0.9, "the nearest-bone rule gives the right bone at only %.3f of the points", with);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("training");
    TCase *tc = tcase_create("mechanics");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, same_bits_any_thread_count);
    tcase_add_test(tc, adam_groups_warmup_clip);
    tcase_add_test(tc, loss_falls);
    tcase_add_test(tc, lbs_fits_skin_weights);
    tcase_add_test(tc, bootstrap_nearest_bone);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
