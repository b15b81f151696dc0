/* The gradient of the BCE loss of the whole query pass, through the implicit root-finding
 * path, against central finite differences for every parameter tensor (double precision). */
#include <check.h>
#include <string.h>

#include "gradcheck.h"
#include "ins_test.h"
#include "testmodel.h"

#define N_POINTS 24
#define J TEST_BONES
#define ENTRIES_PER_TENSOR 12
/* The root is only as exact as Broyden leaves it (1e-12 here), which bounds the agreement. */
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

/* Smallest singular value of a 3x3 matrix, from the eigenvalues of A^T A (power-free:
 * the inverse's Frobenius norm bounds it from below, which is all the test needs). */
static double sigma_min_bound(const ins_real *A)
{
    ins_real inv[9];
    if (!ins_mat3_inverse(inv, A)) return 0;
    double f = 0;
    for (int i = 0; i < 9; i++) f += inv[i] * inv[i];
    return 1 / sqrt(f);
}

/* Deformed points for frame f, made by reposing canonical ones (so roots exist), kept only
 * where finite differences mean something: every valid root well away from a fold of the
 * skinning map, and no near-tie between distinct candidates. Half of them have several
 * distinct roots, so the combination of candidates is exercised. */
static void select_points(loss_ctx *c, int f, ins_rng *rng)
{
    enum { POOL = 16000 };
    ins_pose pose;
    ck_assert_int_eq(ins_pose_prepare(&pose, c->m, &c->bones[f][0][0]), INS_OK);
    ins_real *xc = malloc(sizeof(ins_real) * POOL * 3), *xd = malloc(sizeof(ins_real) * POOL * 3);
    ins_real *q = malloc(sizeof(ins_real) * POOL * J * 3), *lg = malloc(sizeof(ins_real) * POOL * J);
    unsigned char *valid = malloc(POOL * J);
    fill_uniform(xc, POOL * 3, -.4, .4, rng);
    ck_assert_int_eq(ins_repose(c->m, &pose, xc, POOL, xd), INS_OK);
    ins_query_out out = {.cand_q = q, .cand_valid = valid, .cand_logit = lg};
    ck_assert_int_eq(ins_query(c->m, &pose, xd, POOL, &c->opts, &out, NULL), INS_OK);
    int n_multi = 0, n_single = 0;
    ins_arena ar = {0};
    for (int p = 0; p < POOL && n_multi + n_single < N_POINTS; p++) {
        int ok = 1, distinct = 0, nvalid = 0;
        for (int k = 0; k < J && ok; k++) {
            int i = p * J + k;
            if (!valid[i]) continue;
            nvalid++;
            ins_lbs_acts acts;
            ins_arena_reset(&ar);
            ins_lbs_weights(&acts, &ar, c->m->params, &c->m->lbs, q + 3 * i, 1);
            ins_real Jac[9];
            ins_lbs_jacobian(Jac, &acts, &ar, c->m->params, &c->m->lbs, q + 3 * i,
                             (const ins_real(*)[12])pose.bones, 1);
            ok = sigma_min_bound(Jac) > 0.2;
            for (int k2 = 0; k2 < k && ok; k2++) {
                int i2 = p * J + k2;
                if (!valid[i2]) continue;
                double d = fabs(q[3 * i] - q[3 * i2]) + fabs(q[3 * i + 1] - q[3 * i2 + 1]) +
                           fabs(q[3 * i + 2] - q[3 * i2 + 2]);
                if (d > 1e-3) {
                    distinct = 1;
                    ok = d > 1e-2 && fabs(lg[i] - lg[i2]) > 1e-3;
                }
            }
        }
        if (!ok || nvalid == 0) continue;
        if (distinct ? n_multi >= N_POINTS / 2 : n_single >= N_POINTS / 2) continue;
        int slot = n_multi + n_single;
        memcpy(c->pts + (f * N_POINTS + slot) * 3, xd + 3 * p, sizeof(ins_real) * 3);
        c->labels[f * N_POINTS + slot] = ins_rng_uniform(rng) < .5;
        distinct ? n_multi++ : n_single++;
    }
    ck_assert_msg(n_multi == N_POINTS / 2 && n_single == N_POINTS / 2,
                  "frame %d: found %d points with several roots and %d with one", f, n_multi, n_single);
    ins_arena_free(&ar);
    free(xc), free(xd), free(q), free(lg), free(valid);
    ins_pose_free(&pose);
}

static void check_variant(ins_variant v, ins_combine combine)
{
    ins_config cfg;
    ck_assert_int_eq(ins_config_preset(&cfg, INS_PRESET_TINY, v, J), INS_OK);
    loss_ctx c = {0};
    ck_assert_int_eq(ins_model_create(&c.m, &cfg, 100 + v, test_joints, test_parents), INS_OK);
    ins_model_randomize(c.m, 200 + v, 0.5);
    /* bones owning different regions, so points have several distinct roots to combine */
    test_skeleton_like_lbs(c.m, 1.5);
    ins_rng rng = {300 + v};
    c.opts.combine = combine;
    c.opts.tol = 1e-12;
    c.opts.max_iter = 100;
    for (int f = 0; f < 2; f++) {
        test_random_pose(c.bones[f], J, &rng, 0.8, 0.1);
        select_points(&c, f, &rng);
    }
    ins_model_zero_grad(c.m);
    double loss;
    ins_query_stats st = {0};
    ck_assert_int_eq(ins_loss_backward(c.m, 2, &c.bones[0][0][0], c.pts, c.labels, N_POINTS, &c.opts,
                                       &loss, &st), INS_OK);
    ck_assert_msg(st.no_root == 0, "%ld points without a root", st.no_root);

    ck_assert(isfinite(loss) && loss > 0);
    int checked = 0, skipped = 0, entries = 0;
    for (int i = 0; i < c.m->n_tensors; i++) {
        const ins_tensor_info *t = &c.m->tensors[i];
        /* a random sample of each tensor's entries keeps the test quick */
        size_t per = (size_t)ins_test_repeats(ENTRIES_PER_TENSOR, 2);
        size_t idx[ENTRIES_PER_TENSOR], n = t->size < per ? t->size : per;
        for (size_t k = 0; k < n; k++)
            idx[k] = n == t->size ? k : (size_t)(ins_rng_uniform(&rng) * t->size);
        double e = gradcheck_piecewise(c.m->params + t->offset, n, idx, c.m->grads + t->offset,
                                       loss_only, &c, 1e-5, 1e-4, &skipped);
        ck_assert_msg(e < TOL, "%s: %s gradient error %g", ins_variant_name(v), t->name, e);
        checked++;
        entries += (int)n;
    }
    ck_assert_int_eq(checked, c.m->n_tensors);
    /* a candidate near the edge of its basin can converge elsewhere, or stop converging,
       under a perturbation: such jumps must stay rare, or the test would say little */
    ck_assert_msg(skipped * 10 < entries, "%d of %d entries straddle a jump", skipped, entries);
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
