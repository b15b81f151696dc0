/* metrics/ on hand-made inputs with known answers. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ins_metrics.h"
#include "ins_sample.h"
#include "ins_test.h"

enum { S = INS_SAMPLE_KIND_SURFACE, U = INS_SAMPLE_KIND_UNIFORM };

START_TEST(frame_iou_known)
{
    /* uniform: g 1,1,0,0 h 1,0,1,0 -> 1/3; surface: g 1,1 h 1,1 -> 1 */
    const uint8_t truth[6] = {1, 1, 0, 0, 1, 1}, kinds[6] = {U, U, U, U, S, S};
    const float prob[6] = {0.9f, 0.2f, 0.7f, 0.1f, 0.6f, 0.99f};
    double b, s;
    ins_metrics_frame_iou(&b, &s, truth, prob, kinds, 6);
    ck_assert_double_eq_tol(b, 1.0 / 3, 1e-12);
    ck_assert_double_eq_tol(s, 1.0, 1e-12);
    /* the lost 2/3 of the uniform union: one false inside (0.7), one false outside (0.2) */
    double miss[4];
    ins_metrics_frame_misses(miss, truth, prob, kinds, 6);
    ck_assert_double_eq_tol(miss[0], 1.0 / 3, 1e-12);
    ck_assert_double_eq_tol(miss[1], 1.0 / 3, 1e-12);
    ck_assert_double_eq_tol(1 - miss[0] - miss[1], b, 1e-12);
    ck_assert_double_eq(miss[2], 0);
    ck_assert_double_eq(miss[3], 0);
}
END_TEST

START_TEST(empty_union_scores_one)
{
    /* nothing inside and nothing predicted inside: full agreement, IoU 1 (defined) */
    const uint8_t truth[4] = {0, 0, 0, 0}, kinds[4] = {U, U, S, S};
    const float prob[4] = {0.1f, 0.5f, 0.0f, 0.2f};
    double b = -1, s = -1;
    ins_metrics_frame_iou(&b, &s, truth, prob, kinds, 4);
    ck_assert_double_eq(b, 1.0);
    ck_assert_double_eq(s, 1.0);
    /* no point of a kind at all: the same */
    const uint8_t only_u[2] = {U, U}, t2[2] = {1, 0};
    const float p2[2] = {0.9f, 0.9f};
    ins_metrics_frame_iou(&b, &s, t2, p2, only_u, 2);
    ck_assert_double_eq_tol(b, 0.5, 1e-12);
    ck_assert_double_eq(s, 1.0);
}
END_TEST

START_TEST(mean_over_frames_not_pooled)
{
    /* frame A: 1 point, hit (IoU 1); frame B: 3 points, all wrong (IoU 0). Pooled over
     * points that is 1/4; SNARF's per-frame mean is 1/2. */
    const uint8_t ta[1] = {1}, ka[1] = {U}, tb[3] = {1, 1, 0}, kb[3] = {U, U, U};
    const float pa[1] = {1}, pb[3] = {0, 0, 1};
    double iou[3], s;
    ins_metrics_frame_iou(&iou[0], &s, ta, pa, ka, 1);
    ins_metrics_frame_iou(&iou[1], &s, tb, pb, kb, 3);
    ck_assert_double_eq(iou[0], 1.0);
    ck_assert_double_eq(iou[1], 0.0);
    ck_assert_double_eq_tol(ins_metrics_mean(iou, 2), 0.5, 1e-12);
    /* an empty-union frame counts as 1 in the mean */
    const uint8_t tc[1] = {0};
    const float pc[1] = {0};
    ins_metrics_frame_iou(&iou[2], &s, tc, pc, ka, 1);
    ck_assert_double_eq_tol(ins_metrics_mean(iou, 3), 2.0 / 3, 1e-12);
    ck_assert(isnan(ins_metrics_mean(iou, 0)));
}
END_TEST

START_TEST(skin_agreement_known)
{
    /* J = 3; rows 0, 1 agree, row 2 disagrees, row 3 ties (first index wins: 0 vs 0). */
    const float truth[12] = {0.7f, 0.2f, 0.1f, 0.1f, 0.8f, 0.1f, 0.0f, 0.4f, 0.6f, 0.5f, 0.5f, 0.0f};
    const ins_real learned[12] = {0.5f, 0.3f, 0.2f, 0.2f, 0.5f, 0.3f, 0.0f, 0.9f, 0.1f, 0.4f, 0.3f, 0.3f};
    ck_assert_double_eq_tol(ins_metrics_skin_agreement(truth, learned, 4, 3), 0.75, 1e-12);
    ck_assert_double_eq(ins_metrics_skin_agreement(truth, learned, 2, 3), 1.0);
    ck_assert(isnan(ins_metrics_skin_agreement(truth, learned, 0, 3)));
}
END_TEST

/* One triangle in canonical space z = 0 and its frame-t copy moved by (1, 2, 3). */
static const float canon[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
static const float posed[9] = {1, 2, 3, 2, 2, 3, 1, 3, 3};
static const uint32_t tri[3] = {0, 1, 2};

static ins_metrics_frame_mesh triangle(void)
{
    ins_metrics_frame_mesh fm = {.posed = posed, .canonical = canon, .faces = tri, .num_vertices = 3, .num_faces = 1};
    return fm;
}

START_TEST(corr_error_known)
{
    /* identities on the canonical triangle (the last one above it: its closest canonical
     * point is (0.25, 0.25, 0)); truths 0.5 above where the method places them. */
    const float id[9] = {0.2f, 0.2f, 0, 0.5f, 0.1f, 0, 0.25f, 0.25f, 7};
    const float truth[9] = {1.2f, 2.2f, 3.5f, 1.5f, 2.1f, 3.5f, 1.25f, 2.25f, 2.5f};
    const unsigned char found[3] = {1, 1, 1};
    ins_metrics_frame_mesh fm = triangle();
    ins_metrics_corr acc = {0};
    double fe;
    ck_assert_int_eq(ins_metrics_corr_frame(&acc, &fe, &fm, id, found, truth, 3), INS_OK);
    ck_assert_double_eq_tol(fe, 0.5, 1e-6);
    ck_assert_int_eq(acc.placed, 3);
    ck_assert_int_eq(acc.unplaced, 0);
    ck_assert_double_eq_tol(ins_metrics_corr_mean(&acc), 0.5, 1e-6);
}
END_TEST

START_TEST(corr_unplaced_counted)
{
    const float id[6] = {0.2f, 0.2f, 0, 0.5f, 0.1f, 0};
    const float truth[6] = {1.2f, 2.2f, 4.0f, 9, 9, 9};
    const unsigned char found[2] = {1, 0}; /* the second has no valid root */
    ins_metrics_frame_mesh fm = triangle(), empty = {0};
    ins_metrics_corr acc = {0};
    double fe;
    ck_assert_int_eq(ins_metrics_corr_frame(&acc, &fe, &fm, id, found, truth, 2), INS_OK);
    ck_assert_double_eq_tol(fe, 1.0, 1e-6); /* only the placed one, not diluted */
    ck_assert_int_eq(acc.placed, 1);
    ck_assert_int_eq(acc.unplaced, 1);
    /* a frame without surface: both unplaced, the frame has no error, the mean is unchanged */
    ck_assert_int_eq(ins_metrics_corr_frame(&acc, &fe, &empty, id, found, truth, 2), INS_OK);
    ck_assert(isnan(fe));
    ck_assert_int_eq(acc.placed, 1);
    ck_assert_int_eq(acc.unplaced, 3);
    ck_assert_double_eq_tol(ins_metrics_corr_mean(&acc), 1.0, 1e-6);
    ins_metrics_corr none = {0};
    ck_assert(isnan(ins_metrics_corr_mean(&none)));
}
END_TEST

START_TEST(jitter_known)
{
    /* The same posed triangle in three frames; its canonical coordinates slide by 0.1 in x
     * from the first to the second and stay in the third: jitter (0.1 + 0) / 2. */
    float c2[9];
    memcpy(c2, canon, sizeof c2);
    for (int v = 0; v < 3; v++) c2[3 * v] += 0.1f;
    ins_metrics_frame_mesh a = triangle(), b = triangle(), empty = {0};
    b.canonical = c2;
    const float truth[3] = {1.25f, 2.25f, 3.0f};
    ins_metrics_jitter j;
    ck_assert_int_eq(ins_metrics_jitter_init(&j, 1), INS_OK);
    ck_assert(isnan(ins_metrics_jitter_mean(&j)));
    ck_assert_int_eq(ins_metrics_jitter_frame(&j, &a, truth), INS_OK);
    ck_assert_int_eq(ins_metrics_jitter_frame(&j, &b, truth), INS_OK);
    ck_assert_int_eq(ins_metrics_jitter_frame(&j, &b, truth), INS_OK);
    ck_assert_double_eq_tol(ins_metrics_jitter_mean(&j), 0.05, 1e-6);
    /* an empty frame: counted, and the chain restarts (no pair across it) */
    ck_assert_int_eq(ins_metrics_jitter_frame(&j, &empty, truth), INS_OK);
    ck_assert_int_eq(ins_metrics_jitter_frame(&j, &a, truth), INS_OK);
    ck_assert_int_eq(j.unplaced, 1);
    ck_assert_int_eq(j.count, 2);
    ins_metrics_jitter_free(&j);
}
END_TEST

START_TEST(jitter_halves_are_the_whole)
{
    /* frames measured apart (on other ranks) and added in order: the same sums, bit for bit */
    float c2[9];
    memcpy(c2, canon, sizeof c2);
    for (int v = 0; v < 3; v++) c2[3 * v] += 0.1f, c2[3 * v + 1] -= 0.03f;
    ins_metrics_frame_mesh a = triangle(), b = triangle(), empty = {0};
    b.canonical = c2;
    const ins_metrics_frame_mesh *seq[5] = {&a, &b, &empty, &b, &a};
    const float truth[6] = {1.25f, 2.25f, 3.0f, 1.1f, 2.4f, 3.0f};
    ins_metrics_jitter whole, halves;
    ck_assert_int_eq(ins_metrics_jitter_init(&whole, 2), INS_OK);
    ck_assert_int_eq(ins_metrics_jitter_init(&halves, 2), INS_OK);
    float k[5][6];
    for (int f = 4; f >= 0; f--) /* lookups in any order */
        if (seq[f]->num_faces) ck_assert_int_eq(ins_metrics_jitter_lookup(k[f], seq[f], truth, 2), INS_OK);
    for (int f = 0; f < 5; f++) {
        ck_assert_int_eq(ins_metrics_jitter_frame(&whole, seq[f], truth), INS_OK);
        ins_metrics_jitter_add(&halves, seq[f]->num_faces ? k[f] : NULL);
    }
    ck_assert(whole.count == 4 && whole.unplaced == 2 && whole.sum > 0);
    ck_assert(halves.count == whole.count && halves.unplaced == whole.unplaced);
    ck_assert(memcmp(&halves.sum, &whole.sum, sizeof whole.sum) == 0);
    ins_metrics_jitter_free(&whole);
    ins_metrics_jitter_free(&halves);
}
END_TEST

static Suite *metrics_suite(void)
{
    Suite *s = suite_create("metrics");
    TCase *tc = tcase_create("measures");
    tcase_add_test(tc, frame_iou_known);
    tcase_add_test(tc, empty_union_scores_one);
    tcase_add_test(tc, mean_over_frames_not_pooled);
    tcase_add_test(tc, skin_agreement_known);
    tcase_add_test(tc, corr_error_known);
    tcase_add_test(tc, corr_unplaced_counted);
    tcase_add_test(tc, jitter_known);
    tcase_add_test(tc, jitter_halves_are_the_whole);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(metrics_suite());
}
