/* The timers of libins/profile.h: the same bits with them on as off, nothing counted while
 * they are off, and sums that add up (tiles, nested parts, products) while they are on. */
#include <check.h>
#include <omp.h>
#include <string.h>

#include "ins_test.h"
#include "profile.h"
#include "testmodel.h"

#define F 2
#define N (2 * INS_TILE + INS_TILE / 3) /* three tiles a frame, the last partial */
#define TILES_PER_FRAME 3

typedef struct {
    ins_real bones[F][TEST_BONES][12];
    ins_real pts[F * N * 3], labels[F * N];
} batch;

static void make_batch(batch *b, uint64_t seed)
{
    ins_rng r = {seed};
    for (int f = 0; f < F; f++) test_random_pose(b->bones[f], TEST_BONES, &r, 0.3, 0.05);
    test_uniform(b->pts, F * N * 3, -.6, .6, &r);
    for (int i = 0; i < F * N; i++) b->labels[i] = ins_rng_uniform(&r) < 0.5;
}

/* Gradients, loss, query logits and reposed points of one model and batch. */
typedef struct {
    ins_real *grads, logit[N], reposed[3 * N];
    double loss;
} outputs;

static void run_all(ins_model *m, const batch *b, outputs *o)
{
    size_t np = ins_model_num_params(m);
    ins_model_zero_grad(m);
    ins_query_opts qo = {.combine = INS_COMBINE_BLEND};
    ck_assert_int_eq(ins_loss_backward(m, F, &b->bones[0][0][0], b->pts, b->labels, N, &qo, &o->loss, NULL), INS_OK);
    o->grads = malloc(sizeof(ins_real) * np);
    memcpy(o->grads, ins_model_grads(m), sizeof(ins_real) * np);
    ins_pose pose;
    ck_assert_int_eq(ins_pose_prepare(&pose, m, &b->bones[0][0][0]), INS_OK);
    ck_assert_int_eq(ins_query(m, &pose, b->pts, N, NULL, &(ins_query_out){.logit = o->logit}, NULL), INS_OK);
    ck_assert_int_eq(ins_repose(m, &pose, b->pts, N, o->reposed), INS_OK);
    ins_pose_free(&pose);
}

START_TEST(same_bits_on_and_off)
{
    ins_model *m = test_model(INS_PRESET_SMALL, INS_VARIANT_INS, 51, 1);
    batch *b = malloc(sizeof *b);
    make_batch(b, 52);
    omp_set_num_threads(2);
    outputs off, on;
    ins_prof_enable(0);
    run_all(m, b, &off);
    ins_prof_enable(1);
    run_all(m, b, &on);
    ins_prof_enable(0);
    ck_assert(off.loss == on.loss);
    ck_assert(memcmp(off.grads, on.grads, sizeof(ins_real) * ins_model_num_params(m)) == 0);
    ck_assert(memcmp(off.logit, on.logit, sizeof off.logit) == 0);
    ck_assert(memcmp(off.reposed, on.reposed, sizeof off.reposed) == 0);
    free(off.grads), free(on.grads), free(b);
    ins_model_free(m);
}
END_TEST

START_TEST(nothing_counted_when_off)
{
    ins_model *m = test_model(INS_PRESET_TINY, INS_VARIANT_INS, 61, 1);
    batch *b = malloc(sizeof *b);
    make_batch(b, 62);
    ins_prof_enable(0);
    ins_prof_reset();
    outputs o;
    run_all(m, b, &o);
    ins_prof_entry e[INS_PROF_PARTS];
    ins_prof_read(e);
    for (int p = 0; p < INS_PROF_PARTS; p++)
        ck_assert_msg(e[p].calls == 0 && e[p].seconds == 0 && e[p].macs == 0, "part '%s' counted while off",
                      ins_prof_part_name((ins_prof_part)p));
    free(o.grads), free(b);
    ins_model_free(m);
}
END_TEST

/* The multiply-adds of an MLP's products over n rows of its own inputs (no pose code). */
static double mlp_macs(const ins_mlp *mlp, long n)
{
    double s = 0;
    for (int i = 0; i < mlp->n_layers; i++)
        s += (double)n * (mlp->lin[i].in - (i == mlp->cond_layer ? mlp->cond_dim : 0)) * mlp->lin[i].out;
    return s;
}

START_TEST(sums_add_up)
{
    ins_model *m = test_model(INS_PRESET_SMALL, INS_VARIANT_INS, 71, 1);
    batch *b = malloc(sizeof *b);
    make_batch(b, 72);
    omp_set_num_threads(2);
    ins_prof_enable(1);
    ins_prof_reset();
    ins_model_zero_grad(m);
    ins_query_opts qo = {.combine = INS_COMBINE_BLEND};
    ins_query_stats st = {0};
    double loss;
    ck_assert_int_eq(ins_loss_backward(m, F, &b->bones[0][0][0], b->pts, b->labels, N, &qo, &loss, &st), INS_OK);
    ins_prof_enable(0);
    ins_prof_entry e[INS_PROF_PARTS];
    ins_prof_read(e);
    /* every tile once, with its points */
    ck_assert_int_eq(e[INS_PROF_TILE].calls, F * TILES_PER_FRAME);
    ck_assert_int_eq(e[INS_PROF_TILE].rows, F * N);
    ck_assert_int_eq(e[INS_PROF_PARALLEL].calls, 1);
    ck_assert_int_eq(e[INS_PROF_PIN_D_FWD].rows, F * N);
    /* one LBS evaluation to start each tile's roots and one a Broyden iteration: the
       candidates evaluated are the candidates plus their iterations */
    ck_assert_int_eq(e[INS_PROF_LBS_EVAL].rows, st.candidates + st.iterations);
    ck_assert_int_eq(e[INS_PROF_OCC_FWD].rows, st.distinct);
    /* the occupancy network's products over the distinct roots, counted exactly */
    ck_assert(st.distinct > 0 && st.distinct <= st.valid);
    ck_assert_msg(e[INS_PROF_OCC_FWD].macs == mlp_macs(&m->occ, st.distinct), "occupancy multiply-adds %g, expected %g",
                  e[INS_PROF_OCC_FWD].macs, mlp_macs(&m->occ, st.distinct));
    for (int p = 0; p < INS_PROF_PARTS; p++) {
        const ins_prof_entry *x = &e[p];
        double leaves = x->kind_seconds[INS_PROF_GEMM] + x->kind_seconds[INS_PROF_ACT];
        ck_assert_msg(x->self <= x->seconds + 1e-9 && x->self + leaves <= x->seconds + 1e-9,
                      "part '%s': own time above its total", ins_prof_part_name((ins_prof_part)p));
    }
    /* nested parts: the evaluations lie inside the roots, the tiles inside the region */
    ck_assert(e[INS_PROF_LBS_EVAL].seconds <= e[INS_PROF_ROOTS].seconds);
    ck_assert(e[INS_PROF_ROOTS].self <= e[INS_PROF_ROOTS].seconds - e[INS_PROF_LBS_EVAL].seconds + 1e-9);
    ck_assert(e[INS_PROF_TILE].seconds <= 2 * e[INS_PROF_PARALLEL].seconds + 1e-9);
    ck_assert(e[INS_PROF_LBS_EVAL].kind_seconds[INS_PROF_GEMM] > 0);
    free(b);
    ins_model_free(m);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("profile");
    TCase *tc = tcase_create("timers");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, same_bits_on_and_off);
    tcase_add_test(tc, nothing_counted_when_off);
    tcase_add_test(tc, sums_add_up);
    suite_add_tcase(s, tc);
    return ins_test_run_suite(s);
}
