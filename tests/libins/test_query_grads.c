/* The gradient of the BCE loss of the whole query pass, through the implicit root-finding
 * path, against central finite differences for every parameter tensor (double precision). */
#include <check.h>
#include <string.h>

#include "gradcheck.h"

#define N_POINTS 24
#define J 5
#define ENTRIES_PER_TENSOR 12
/* The root is only as exact as Broyden leaves it (1e-13 here), which bounds the agreement. */
#define TOL 1e-5

typedef struct {
    ins_model *m;
    ins_real bones[2][J][12];
    ins_real pts[2 * N_POINTS * 3], labels[2 * N_POINTS];
    ins_query_opts opts;
} loss_ctx;

static double loss_only(void *p)
{
    loss_ctx *c = p;
    ins_real *saved = malloc(sizeof(ins_real) * c->m->n_params);
    memcpy(saved, c->m->grads, sizeof(ins_real) * c->m->n_params);
    double loss;
    ck_assert_int_eq(ins_loss_backward(c->m, 2, &c->bones[0][0][0], c->pts, c->labels, N_POINTS,
                                       &c->opts, &loss, NULL), INS_OK);
    memcpy(c->m->grads, saved, sizeof(ins_real) * c->m->n_params);
    free(saved);
    return loss;
}

/* Mild random rotations about random axes, and translations. */
static void pose_bones(ins_real (*b)[12], ins_rng *r, double amount)
{
    for (int k = 0; k < J; k++) {
        double ax[3], n = 0;
        for (int i = 0; i < 3; i++) ax[i] = 2 * ins_rng_uniform(r) - 1, n += ax[i] * ax[i];
        n = sqrt(n);
        double kx = ax[0] / n, ky = ax[1] / n, kz = ax[2] / n;
        double ang = amount * (2 * ins_rng_uniform(r) - 1), s = sin(ang), c = cos(ang), v = 1 - c;
        double R[9] = {kx * kx * v + c, kx * ky * v - kz * s, kx * kz * v + ky * s,
                       ky * kx * v + kz * s, ky * ky * v + c, ky * kz * v - kx * s,
                       kz * kx * v - ky * s, kz * ky * v + kx * s, kz * kz * v + c};
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) b[k][i * 4 + j] = R[i * 3 + j];
            b[k][i * 4 + 3] = 0.1 * (2 * ins_rng_uniform(r) - 1);
        }
    }
}

static void check_variant(ins_variant v, ins_combine combine)
{
    ins_config cfg;
    ck_assert_int_eq(ins_config_preset(&cfg, INS_PRESET_TINY, v, J), INS_OK);
    float joints[3 * J] = {0, 0, 0, 0, .3f, 0, 0, .6f, 0, .2f, .5f, 0, -.2f, .5f, 0};
    int parents[J] = {-1, 0, 1, 1, 1};
    loss_ctx c = {0};
    ck_assert_int_eq(ins_model_create(&c.m, &cfg, 100 + v, joints, parents), INS_OK);
    ins_model_randomize(c.m, 200 + v, 0.5);
    ins_rng rng = {300 + v};
    /* deformed points made by reposing canonical ones, so that roots exist */
    for (int f = 0; f < 2; f++) {
        pose_bones(c.bones[f], &rng, 0.4);
        ins_pose pose;
        ck_assert_int_eq(ins_pose_prepare(&pose, c.m, &c.bones[f][0][0]), INS_OK);
        ins_real xc[N_POINTS * 3];
        fill_uniform(xc, N_POINTS * 3, -.4, .4, &rng);
        ck_assert_int_eq(ins_repose(c.m, &pose, xc, N_POINTS, c.pts + f * N_POINTS * 3), INS_OK);
        ins_pose_free(&pose);
        for (int i = 0; i < N_POINTS; i++) c.labels[f * N_POINTS + i] = ins_rng_uniform(&rng) < .5;
    }
    c.opts.combine = combine;
    c.opts.tol = 1e-13;
    c.opts.max_iter = 100;
    ins_model_zero_grad(c.m);
    double loss;
    ins_query_stats st = {0};
    ck_assert_int_eq(ins_loss_backward(c.m, 2, &c.bones[0][0][0], c.pts, c.labels, N_POINTS, &c.opts,
                                       &loss, &st), INS_OK);
    ck_assert_msg(st.no_root == 0, "%ld points without a root", st.no_root);
    ck_assert(isfinite(loss) && loss > 0);
    int checked = 0;
    for (int i = 0; i < c.m->n_tensors; i++) {
        const ins_tensor_info *t = &c.m->tensors[i];
        /* a random sample of each tensor's entries keeps the test quick */
        size_t idx[ENTRIES_PER_TENSOR], n = t->size < ENTRIES_PER_TENSOR ? t->size : ENTRIES_PER_TENSOR;
        for (size_t k = 0; k < n; k++)
            idx[k] = n == t->size ? k : (size_t)(ins_rng_uniform(&rng) * t->size);
        double e = gradcheck(c.m->params + t->offset, n, idx, c.m->grads + t->offset, loss_only, &c, 1e-5);
        ck_assert_msg(e < TOL, "%s: %s gradient error %g", ins_variant_name(v), t->name, e);
        checked++;
    }
    ck_assert_int_eq(checked, c.m->n_tensors);
    ins_model_free(c.m);
}

START_TEST(ins_blend) { check_variant(INS_VARIANT_INS, INS_COMBINE_BLEND); }
END_TEST
START_TEST(ins_max) { check_variant(INS_VARIANT_INS, INS_COMBINE_MAX); }
END_TEST
START_TEST(snarf_blend) { check_variant(INS_VARIANT_SNARF, INS_COMBINE_BLEND); }
END_TEST
START_TEST(no_siren_blend) { check_variant(INS_VARIANT_NO_SIREN, INS_COMBINE_BLEND); }
END_TEST

int main(void)
{
    Suite *s = suite_create("query-pass gradients (double precision)");
    TCase *tc = tcase_create("finite differences, every tensor");
    tcase_set_timeout(tc, 600);
    tcase_add_test(tc, ins_blend);
    tcase_add_test(tc, ins_max);
    tcase_add_test(tc, snarf_blend);
    tcase_add_test(tc, no_siren_blend);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
