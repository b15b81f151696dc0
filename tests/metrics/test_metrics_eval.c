/* metrics/'s evaluation loop on a small synthesised dataset (the procedural character,
 * two frames of walking): the LBS method reproduces an LBS dataset exactly, and an
 * untrained model's every followed pair is either placed or counted as unplaced. */
#include <math.h>
#include <stdlib.h>

#include "ins_metrics.h"
#include "ins_synth.h"
#include "ins_test.h"

static char *dir;
static ins_dataset *data;

static void make_dataset(void)
{
    dir = ins_test_temp_dir_make();
    ins_synth_character c;
    ins_synth_procedural_options po = {.cells = 40};
    ck_assert_msg(ins_synth_character_procedural(&c, &po) == INS_OK, "%s", ins_last_error());
    ins_io_motion m;
    ck_assert_msg(ins_synth_motion(&m, &c.skeleton, "walk", 2, 1) == INS_OK, "%s", ins_last_error());
    char *d = ins_test_path_join(dir, "data");
    ck_assert_msg(ins_synth_dataset_write(d, &c, &m, NULL) == INS_OK, "%s", ins_last_error());
    ck_assert_msg(ins_dataset_open(&data, d) == INS_OK, "%s", ins_last_error());
    free(d);
    ins_io_motion_free(&m);
    ins_synth_character_free(&c);
}

static void drop_dataset(void)
{
    ins_dataset_free(data);
    ins_test_temp_dir_remove(dir);
}

static const int frames[2] = {0, 1};

START_TEST(lbs_method_is_exact)
{
    ins_metrics_method *me;
    ck_assert_msg(ins_metrics_method_lbs(&me, data) == INS_OK, "%s", ins_last_error());
    ins_metrics_eval_result r;
    ins_metrics_eval_opts o = {.points = 6000};
    ck_assert_msg(ins_metrics_eval(&r, me, data, frames, 2, &o) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(r.n_frames, 2);
    ck_assert_ptr_null(r.corr_missing);
    ck_assert_int_eq(r.total_corr_unplaced, 0);
    ck_assert_int_eq(r.total_corr_placed, (long)(2 * r.corr_vertices));
    ck_assert_double_lt(r.mean_corr_error, 1e-4);
    ck_assert_double_lt(r.mean_jitter, 1e-4);
    for (int f = 0; f < 2; f++) {
        ck_assert_double_gt(r.iou_surface[f], 0.95);
        ck_assert_double_lt(r.corr_error[f], 1e-4);
        ck_assert_double_eq(r.no_root_fraction[f], 0);
    }
    /* the headline is the mean of the per-frame values */
    ck_assert_double_eq_tol(r.mean_iou_bbox, (r.iou_bbox[0] + r.iou_bbox[1]) / 2, 1e-12);
    ins_metrics_eval_result_free(&r);
    ins_metrics_method_free(me);
}
END_TEST

START_TEST(untrained_model_drops_nothing)
{
    ins_config cfg;
    ck_assert_int_eq(ins_config_preset(&cfg, INS_PRESET_TINY, INS_VARIANT_INS, ins_dataset_num_bones(data)), INS_OK);
    ins_model *m;
    ck_assert_int_eq(ins_model_create(&m, &cfg, 3, ins_dataset_rest_joints(data), ins_dataset_parents(data)), INS_OK);
    ins_metrics_eval_result r;
    ins_metrics_eval_opts o = {.points = 2000};
    ck_assert_msg(ins_metrics_eval_model(&r, m, data, frames, 2, 16, &o) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(r.total_corr_placed + r.total_corr_unplaced, (long)(2 * r.corr_vertices));
    ck_assert_int_eq(r.corr_unplaced[0] + r.corr_unplaced[1], r.total_corr_unplaced);
    if (r.total_corr_placed == 0) ck_assert_ptr_nonnull(r.corr_missing);
    else ck_assert(isfinite(r.mean_corr_error));
    ins_metrics_eval_result_free(&r);
    /* without meshes: IoU only, and corr says why it is missing */
    ck_assert_msg(ins_metrics_eval_model(&r, m, data, frames, 1, 0, &o) == INS_OK, "%s", ins_last_error());
    ck_assert_ptr_nonnull(r.corr_missing);
    ck_assert(isnan(r.mean_corr_error));
    ck_assert(r.mean_iou_bbox >= 0 && r.mean_iou_bbox <= 1);
    /* skin agreement is a fraction where the dataset has weights */
    double a = -1;
    ck_assert_msg(ins_metrics_model_skin_agreement(&a, m, data) == INS_OK, "%s", ins_last_error());
    ck_assert(a >= 0 && a <= 1);
    ins_metrics_eval_result_free(&r);
    ins_model_free(m);
}
END_TEST

static Suite *eval_suite(void)
{
    Suite *s = suite_create("metrics_eval");
    TCase *tc = tcase_create("eval");
    /* checked: built in each forked case, since OpenMP threads do not survive a fork */
    tcase_add_checked_fixture(tc, make_dataset, drop_dataset);
    tcase_add_test(tc, lbs_method_is_exact);
    tcase_add_test(tc, untrained_model_drops_nothing);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(eval_suite());
}
