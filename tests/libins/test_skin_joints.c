/* Skinning joints (ins_model_create_skin): joints left out get no weight, and the model
 * skins, reposes and finds roots as a model built on the skinning joints' own skeleton;
 * the set round-trips through checkpoints, and a checkpoint without one has all joints. */
#include <check.h>
#include <string.h>

#include "ins_test.h"
#include "testmodel.h"

/* The test skeleton (testmodel.h) with three joints that carry no skin: a twist helper
 * between joints 1 and 3 (so joint 3's parent is not a skinning joint), an end site past
 * joint 2 and a camera far from the body. FULL_OF[k]: the full joint of test joint k. */
enum { FULL = 8 };
static const float full_joints[3 * FULL] = {0,    0,   0, 0, .3f, 0, 0, .6f, 0, .1f, .4f, 0, .2f, .5f, 0,
                                            -.2f, .5f, 0, 0, .8f, 0, 2,   2,   2};
static const int full_parents[FULL] = {-1, 0, 1, 1, 3, 1, 2, 0};
static const int skin[TEST_BONES] = {0, 1, 2, 4, 5}; /* = FULL_OF */
static const int dropped[FULL - TEST_BONES] = {3, 6, 7};

static ins_model *full_model(ins_variant v, const int *set, int n_set)
{
    ins_config cfg;
    ck_assert_int_eq(ins_config_preset(&cfg, INS_PRESET_TINY, v, FULL), INS_OK);
    ins_model *m;
    ck_assert_msg(ins_model_create_skin(&m, &cfg, 3, full_joints, full_parents, set, n_set) == INS_OK, "%s",
                  ins_last_error());
    return m;
}

/* Every tensor of `from` that `to` has with the same name and size (all but the bone
 * encoder, whose input is the skeleton's size). */
static void copy_tensors(ins_model *to, ins_model *from)
{
    for (int i = 0; i < ins_model_num_tensors(to); i++) {
        const ins_tensor_info *t = ins_model_tensor(to, i);
        for (int k = 0; k < ins_model_num_tensors(from); k++) {
            const ins_tensor_info *f = ins_model_tensor(from, k);
            if (!strcmp(t->name, f->name) && t->size == f->size)
                memcpy(ins_model_params(to) + t->offset, ins_model_params(from) + f->offset,
                       sizeof(ins_real) * t->size);
        }
    }
}

/* The full skeleton's pose: the test joints' transforms, other ones for the left-out joints. */
static void full_pose(ins_real (*full)[12], ins_real (*test)[12], ins_rng *r)
{
    test_random_pose(test, TEST_BONES, r, 0.6, 0.1);
    test_random_pose(full, FULL, r, 1.5, 0.5);
    for (int k = 0; k < TEST_BONES; k++) memcpy(full[skin[k]], test[k], sizeof test[k]);
}

#define NP 200

START_TEST(same_skinning_as_the_subset_skeleton)
{
    /* the variants without a pose code: their skinning is the whole deformation */
    static const ins_variant vs[] = {INS_VARIANT_NO_PINS, INS_VARIANT_NO_LBSNET};
    for (int vi = 0; vi < 2; vi++) {
        ins_model *ref = test_model(INS_PRESET_TINY, vs[vi], 3, 0);
        if (vs[vi] == INS_VARIANT_NO_PINS) test_skeleton_like_lbs(ref, 3); /* several bones own space */
        ins_model *sub = full_model(vs[vi], skin, TEST_BONES);
        ck_assert_int_eq(ins_model_part_params(sub, INS_PART_LBS), ins_model_part_params(ref, INS_PART_LBS));
        copy_tensors(sub, ref);
        ins_rng r = {11 + vi};
        ins_real x[3 * NP], wr[NP * TEST_BONES], ws[NP * FULL];
        test_uniform(x, 3 * NP, -0.4, 0.8, &r);
        ck_assert_int_eq(ins_skin_weights(ref, NULL, x, NP, wr), INS_OK);
        ck_assert_int_eq(ins_skin_weights(sub, NULL, x, NP, ws), INS_OK);
        for (int i = 0; i < NP; i++) {
            for (int d = 0; d < FULL - TEST_BONES; d++) ck_assert(ws[i * FULL + dropped[d]] == 0);
            for (int k = 0; k < TEST_BONES; k++)
                ck_assert_msg(fabs(ws[i * FULL + skin[k]] - wr[i * TEST_BONES + k]) < 1e-6,
                              "variant %d point %d bone %d: %g vs %g", vi, i, k, ws[i * FULL + skin[k]],
                              wr[i * TEST_BONES + k]);
        }
        ins_real bt[TEST_BONES][12], bf[FULL][12];
        full_pose(bf, bt, &r);
        ins_pose pr, ps;
        ck_assert_int_eq(ins_pose_prepare(&pr, ref, &bt[0][0]), INS_OK);
        ck_assert_int_eq(ins_pose_prepare(&ps, sub, &bf[0][0]), INS_OK);
        ins_real yr[3 * NP], ys[3 * NP];
        ck_assert_int_eq(ins_repose(ref, &pr, x, NP, yr), INS_OK);
        ck_assert_int_eq(ins_repose(sub, &ps, x, NP, ys), INS_OK);
        for (int i = 0; i < 3 * NP; i++) ck_assert_msg(fabs(yr[i] - ys[i]) < 1e-5, "repose %d: %g vs %g", i, yr[i], ys[i]);
        /* root finding from the skinning joints only, to the same roots */
        ins_real lr[NP], ls[NP];
        ins_query_out or_ = {.logit = lr}, os = {.logit = ls};
        ins_query_stats sr = {0}, ss = {0};
        ck_assert_int_eq(ins_query(ref, &pr, yr, NP, NULL, &or_, &sr), INS_OK);
        ck_assert_int_eq(ins_query(sub, &ps, yr, NP, NULL, &os, &ss), INS_OK);
        ck_assert_int_eq(ss.candidates, (long)NP * TEST_BONES);
        ck_assert_int_eq(ss.valid, sr.valid);
        for (int i = 0; i < NP; i++) ck_assert_msg(fabs(lr[i] - ls[i]) < 1e-3, "logit %d: %g vs %g", i, lr[i], ls[i]);
        /* training: the same loss and the same gradients of the LBS network and the
           occupancy (the implicit gradient goes through the skinning joints' transforms;
           the PINs' depend on the pose code, which is the whole skeleton's) */
        ins_real labels[NP];
        for (int i = 0; i < NP; i++) labels[i] = lr[i] > 0 ? 1 : (ins_real)(i % 2);
        double loss_r, loss_s;
        ins_query_opts blend = {.combine = INS_COMBINE_BLEND};
        ins_model_zero_grad(ref);
        ins_model_zero_grad(sub);
        ck_assert_int_eq(ins_loss_backward(ref, 1, &bt[0][0], yr, labels, NP, &blend, &loss_r, NULL), INS_OK);
        ck_assert_int_eq(ins_loss_backward(sub, 1, &bf[0][0], yr, labels, NP, &blend, &loss_s, NULL), INS_OK);
        ck_assert_msg(fabs(loss_r - loss_s) < 1e-6, "loss %g vs %g", loss_r, loss_s);
        for (int i = 0; i < ins_model_num_tensors(sub); i++) {
            const ins_tensor_info *t = ins_model_tensor(sub, i), *u = ins_model_tensor(ref, i);
            ck_assert_str_eq(t->name, u->name);
            if (t->part != INS_PART_LBS && t->part != INS_PART_OCCUPANCY) continue;
            double d = 0, norm = 1e-12;
            for (size_t k = 0; k < t->size; k++) {
                d = fmax(d, fabs(ins_model_grads(sub)[t->offset + k] - ins_model_grads(ref)[u->offset + k]));
                norm = fmax(norm, fabs(ins_model_grads(ref)[u->offset + k]));
            }
            ck_assert_msg(d <= 1e-4 * norm, "%s: gradients differ by %g (largest %g)", t->name, d, norm);
        }
        /* an init that is not a skinning joint is refused */
        int bad[1] = {6};
        ins_query_opts qo = {.init_bones = bad, .n_init = 1};
        ck_assert_int_eq(ins_query(sub, &ps, yr, 4, &qo, &os, NULL), INS_ERR_INVALID);
        ck_assert_ptr_nonnull(strstr(ins_last_error(), "skinning joint"));
        /* the bootstrap's bone occupancy uses the skinning skeleton: the camera and the end
           site add no points (same jitter, same loss); the weight targets add their joints */
        if (vs[vi] == INS_VARIANT_NO_PINS) {
            double or_occ, os_occ, or_w, os_w;
            ck_assert_int_eq(ins_bootstrap_backward(ref, 1, &bt[0][0], 5, &or_occ, &or_w), INS_OK);
            ck_assert_int_eq(ins_bootstrap_backward(sub, 1, &bf[0][0], 5, &os_occ, &os_w), INS_OK);
            ck_assert_msg(fabs(or_occ - os_occ) < 1e-6, "bone occupancy %g vs %g", or_occ, os_occ);
            ck_assert(isfinite(os_w) && os_w > 0);
        }
        ins_pose_free(&pr);
        ins_pose_free(&ps);
        ins_model_free(ref);
        ins_model_free(sub);
    }
}
END_TEST

START_TEST(ins_variant_gives_no_weight_to_left_out_joints)
{
    ins_model *m = full_model(INS_VARIANT_INS, skin, TEST_BONES);
    ins_model_randomize(m, 4, 1);
    int n;
    const int *s = ins_model_skin_joints(m, &n);
    ck_assert_int_eq(n, TEST_BONES);
    ck_assert(memcmp(s, skin, sizeof skin) == 0);
    ins_rng r = {5};
    ins_real x[3 * NP], w[NP * FULL], bt[TEST_BONES][12], bf[FULL][12];
    test_uniform(x, 3 * NP, -0.4, 0.8, &r);
    full_pose(bf, bt, &r);
    ins_pose pose;
    ck_assert_int_eq(ins_pose_prepare(&pose, m, &bf[0][0]), INS_OK);
    ck_assert_int_eq(ins_skin_weights(m, &pose, x, NP, w), INS_OK);
    for (int i = 0; i < NP; i++) {
        double sum = 0;
        for (int j = 0; j < FULL; j++) sum += w[i * FULL + j];
        ck_assert(fabs(sum - 1) < 1e-5);
        for (int d = 0; d < FULL - TEST_BONES; d++) ck_assert(w[i * FULL + dropped[d]] == 0);
    }
    ins_pose_free(&pose);
    ins_model_free(m);
    /* a skin-weight fit folds a left-out joint's weight into its skinning ancestor: all on
       the end site (6) is all on joint 2 (a fresh model: its PINs are the identity, so the
       rest points are q points) */
    m = full_model(INS_VARIANT_INS, skin, TEST_BONES);
    ins_real pts[3 * 4] = {0, .7f, 0, 0, .75f, 0, .05f, .7f, 0, 0, .7f, .05f}, target[4 * FULL] = {0};
    for (int i = 0; i < 4; i++) target[i * FULL + 6] = 1;
    double ce;
    ck_assert_int_eq(ins_lbs_fit(m, pts, target, 4, 200, (ins_real)1e-2, &ce), INS_OK);
    ck_assert_int_eq(ins_skin_weights(m, NULL, pts, 4, w), INS_OK);
    for (int i = 0; i < 4; i++) ck_assert_msg(w[i * FULL + 2] > 0.9, "point %d: %g on joint 2", i, w[i * FULL + 2]);
    ins_model_free(m);
}
END_TEST

START_TEST(bad_sets_refused)
{
    ins_config cfg;
    ck_assert_int_eq(ins_config_preset(&cfg, INS_PRESET_TINY, INS_VARIANT_INS, FULL), INS_OK);
    ins_model *m = (ins_model *)1;
    static const int no_root[] = {1, 2, 4, 5}, unsorted[] = {0, 2, 1}, outside[] = {0, FULL};
    ck_assert_int_eq(ins_model_create_skin(&m, &cfg, 1, full_joints, full_parents, no_root, 4), INS_ERR_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_last_error(), "root"));
    ck_assert_ptr_null(m);
    ck_assert_int_eq(ins_model_create_skin(&m, &cfg, 1, full_joints, full_parents, unsorted, 3), INS_ERR_INVALID);
    ck_assert_int_eq(ins_model_create_skin(&m, &cfg, 1, full_joints, full_parents, outside, 2), INS_ERR_INVALID);
    ck_assert_int_eq(ins_model_create_skin(&m, &cfg, 1, full_joints, full_parents, skin, 0), INS_ERR_INVALID);
    /* the root alone is a set: everything moves rigidly with it */
    static const int root[] = {0};
    ck_assert_int_eq(ins_model_create_skin(&m, &cfg, 1, full_joints, full_parents, root, 1), INS_OK);
    ins_model_free(m);
}
END_TEST

static char *dir;

static void save_path(char *p, const char *name)
{
    snprintf(p, 600, "%s/%s", dir, name);
}

START_TEST(checkpoint_keeps_the_set)
{
    dir = ins_test_temp_dir_make();
    ins_model *m = full_model(INS_VARIANT_INS, skin, TEST_BONES);
    ins_model_randomize(m, 8, 1);
    char p[600], p2[600];
    save_path(p, "sub.safetensors");
    ck_assert_int_eq(ins_checkpoint_save(m, p), INS_OK);
    ins_model *l;
    ck_assert_msg(ins_checkpoint_load(&l, p) == INS_OK, "%s", ins_last_error());
    int n;
    const int *s = ins_model_skin_joints(l, &n);
    ck_assert_int_eq(n, TEST_BONES);
    ck_assert(memcmp(s, skin, sizeof skin) == 0);
    ck_assert_int_eq(ins_model_num_params(l), ins_model_num_params(m));
    ck_assert(memcmp(ins_model_params(l), ins_model_params(m), sizeof(ins_real) * ins_model_num_params(m)) == 0);
    ins_rng r = {9};
    ins_real x[3 * NP], wm[NP * FULL], wl[NP * FULL];
    test_uniform(x, 3 * NP, -0.4, 0.8, &r);
    ck_assert_int_eq(ins_skin_weights(m, NULL, x, NP, wm), INS_OK);
    ck_assert_int_eq(ins_skin_weights(l, NULL, x, NP, wl), INS_OK);
    ck_assert(memcmp(wm, wl, sizeof wm) == 0);
    ins_model_free(l);
    /* recorded as an I32 tensor of the joint indices */
    ins_st_file *f;
    ck_assert_int_eq(ins_st_read(&f, p), INS_OK);
    ins_st_tensor t;
    ck_assert(ins_st_get(f, "skeleton.skin_joints", &t));
    ck_assert_int_eq(t.shape[0], TEST_BONES);
    ins_st_free(f);
    /* saving the loaded model gives the same bytes */
    ck_assert_msg(ins_checkpoint_load(&l, p) == INS_OK, "%s", ins_last_error());
    save_path(p2, "sub2.safetensors");
    ck_assert_int_eq(ins_checkpoint_save(l, p2), INS_OK);
    ck_assert_int_eq(ins_st_read(&f, p), INS_OK);
    ins_st_file *f2;
    ck_assert_int_eq(ins_st_read(&f2, p2), INS_OK);
    ck_assert_int_eq(ins_st_data_bytes(f), ins_st_data_bytes(f2));
    ck_assert_str_eq(ins_st_meta(f, "crc32"), ins_st_meta(f2, "crc32"));
    ins_st_free(f);
    ins_st_free(f2);
    ins_model_free(l);
    ins_model_free(m);
    ins_test_temp_dir_remove(dir);
}
END_TEST

/* A model with all joints is saved without the set's tensor, as checkpoints were before
 * it existed, and such a file loads with every joint a skinning joint. */
START_TEST(old_checkpoint_has_all_joints)
{
    dir = ins_test_temp_dir_make();
    ins_model *m = full_model(INS_VARIANT_INS, NULL, 0);
    ins_model_randomize(m, 6, 1);
    char p[600];
    save_path(p, "all.safetensors");
    ck_assert_int_eq(ins_checkpoint_save(m, p), INS_OK);
    ins_st_file *f;
    ck_assert_int_eq(ins_st_read(&f, p), INS_OK);
    ins_st_tensor t;
    ck_assert(!ins_st_get(f, "skeleton.skin_joints", &t));
    ck_assert_int_eq(ins_st_num_tensors(f), 3 * ins_model_num_tensors(m) + 3);
    ins_st_free(f);
    ins_model *l;
    ck_assert_msg(ins_checkpoint_load(&l, p) == INS_OK, "%s", ins_last_error());
    int k;
    const int *s = ins_model_skin_joints(l, &k);
    ck_assert_int_eq(k, FULL);
    for (int j = 0; j < FULL; j++) ck_assert_int_eq(s[j], j);
    ck_assert(memcmp(ins_model_params(l), ins_model_params(m), sizeof(ins_real) * ins_model_num_params(m)) == 0);
    ins_model_free(l);
    ins_model_free(m);
    ins_test_temp_dir_remove(dir);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("skin_joints");
    TCase *tc = tcase_create("skin_joints");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, same_skinning_as_the_subset_skeleton);
    tcase_add_test(tc, ins_variant_gives_no_weight_to_left_out_joints);
    tcase_add_test(tc, bad_sets_refused);
    tcase_add_test(tc, checkpoint_keeps_the_set);
    tcase_add_test(tc, old_checkpoint_has_all_joints);
    suite_add_tcase(s, tc);
    return ins_test_run_suite(s);
}
