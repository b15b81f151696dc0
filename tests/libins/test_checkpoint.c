/* Checkpoints: a bit-exact round trip, and every kind of damage refused with a message. */
#define _GNU_SOURCE /* memmem */
#include <check.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "ins_test.h"
#include "testmodel.h"

static char dir[256];

static void setup(void)
{
    snprintf(dir, sizeof dir, "/tmp/ins_ckpt_XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(dir));
}

static void path_in(char *out, const char *name)
{
    snprintf(out, 300, "%s/%s", dir, name);
}

static unsigned char *slurp(const char *path, long *len)
{
    FILE *f = fopen(path, "rb");
    ck_assert_ptr_nonnull(f);
    fseek(f, 0, SEEK_END);
    *len = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *b = malloc(*len);
    ck_assert_int_eq(fread(b, 1, *len, f), *len);
    fclose(f);
    return b;
}

static void spit(const char *path, const unsigned char *b, long len)
{
    FILE *f = fopen(path, "wb");
    ck_assert_ptr_nonnull(f);
    ck_assert_int_eq(fwrite(b, 1, len, f), len);
    fclose(f);
}

START_TEST(round_trip_bit_exact)
{
    for (int v = 0; v < INS_VARIANT_COUNT; v++) {
        ins_model *m = test_model(INS_PRESET_SMALL, (ins_variant)v, 11 + v, 1);
        ins_rng r = {3};
        size_t n = ins_model_num_params(m);
        test_uniform(ins_model_adam_m(m), n, -1, 1, &r);
        test_uniform(ins_model_adam_v(m), n, 0, 1, &r);
        m->step = 1234 + v;
        ck_assert_int_eq(ins_model_set_reach(m, 0.25f + 0.01f * v), INS_OK);
        char p[300];
        path_in(p, "m.safetensors");
        ck_assert_int_eq(ins_checkpoint_save(m, p), INS_OK);
        ins_model *l;
        ck_assert_msg(ins_checkpoint_load(&l, p) == INS_OK, "%s", ins_last_error());
        ck_assert_int_eq(ins_model_num_params(l), n);
        ck_assert(memcmp(ins_model_params(l), ins_model_params(m), n * sizeof(ins_real)) == 0);
        ck_assert(memcmp(ins_model_adam_m(l), ins_model_adam_m(m), n * sizeof(ins_real)) == 0);
        ck_assert(memcmp(ins_model_adam_v(l), ins_model_adam_v(m), n * sizeof(ins_real)) == 0);
        ck_assert(memcmp(ins_model_config(l), ins_model_config(m), sizeof(ins_config)) == 0);
        ck_assert(memcmp(ins_model_rest_joints(l), test_joints, sizeof test_joints) == 0);
        ck_assert(memcmp(ins_model_parents(l), test_parents, sizeof test_parents) == 0);
        ck_assert_int_eq(ins_model_step(l), 1234 + v);
        ck_assert(ins_model_reach(l) == 0.25f + 0.01f * v);
        /* saving the loaded model gives the same bytes */
        char p2[300];
        path_in(p2, "m2.safetensors");
        ck_assert_int_eq(ins_checkpoint_save(l, p2), INS_OK);
        long a, b;
        unsigned char *ba = slurp(p, &a), *bb = slurp(p2, &b);
        ck_assert(a == b && memcmp(ba, bb, a) == 0);
        free(ba), free(bb);
        ins_model_free(l);
        ins_model_free(m);
    }
}
END_TEST

/* Rigs with fingers and face joints have more than 64 (a typical auto-rigged humanoid 65):
 * a 100-joint chain builds, poses, queries, and round-trips. */
START_TEST(many_joints)
{
    enum { NJ = 100 };
    float joints[3 * NJ];
    int parents[NJ];
    for (int j = 0; j < NJ; j++) {
        joints[3 * j] = 0.01f * (j % 7), joints[3 * j + 1] = 0.02f * j, joints[3 * j + 2] = 0;
        parents[j] = j - 1;
    }
    ins_config cfg;
    ck_assert_int_eq(ins_config_preset(&cfg, INS_PRESET_TINY, INS_VARIANT_INS, NJ), INS_OK);
    ins_model *m;
    ck_assert_msg(ins_model_create(&m, &cfg, 5, joints, parents) == INS_OK, "%s", ins_last_error());
    ins_real bones[NJ * 12] = {0}, x[3 * 8], logit[8];
    for (int j = 0; j < NJ; j++) bones[12 * j] = bones[12 * j + 5] = bones[12 * j + 10] = 1;
    for (int i = 0; i < 3 * 8; i++) x[i] = (ins_real)(0.05 * (i % 5));
    ins_pose pose;
    ck_assert_int_eq(ins_pose_prepare(&pose, m, bones), INS_OK);
    ins_query_out out = {.logit = logit};
    ck_assert_msg(ins_query(m, &pose, x, 8, NULL, &out, NULL) == INS_OK, "%s", ins_last_error());
    for (int i = 0; i < 8; i++) ck_assert(isfinite(logit[i]));
    ins_pose_free(&pose);
    char p[300];
    path_in(p, "many.safetensors");
    ck_assert_int_eq(ins_checkpoint_save(m, p), INS_OK);
    ins_model *l;
    ck_assert_msg(ins_checkpoint_load(&l, p) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(ins_model_config(l)->n_bones, NJ);
    ck_assert(memcmp(ins_model_parents(l), parents, sizeof parents) == 0);
    ins_model_free(l);
    ins_model_free(m);
    ck_assert_int_eq(ins_config_preset(&cfg, INS_PRESET_TINY, INS_VARIANT_INS, INS_MAX_BONES + 1), INS_ERR_INVALID);
}
END_TEST

/* Damage a valid file in one way and expect a refusal naming the problem. */
static void expect_refused(const unsigned char *good, long len, long cut, long flip_at,
                           const char *needle)
{
    char p[300];
    path_in(p, "bad.safetensors");
    unsigned char *b = malloc(len);
    memcpy(b, good, len);
    if (flip_at >= 0) b[flip_at] ^= 0x5a;
    spit(p, b, cut >= 0 ? cut : len);
    ins_model *m = (ins_model *)1;
    ins_status s = ins_checkpoint_load(&m, p);
    ck_assert_msg(s != INS_OK, "damaged checkpoint (cut %ld, flip %ld) was accepted", cut, flip_at);
    ck_assert_ptr_null(m);
    ck_assert_msg(strstr(ins_last_error(), needle), "message '%s' lacks '%s'", ins_last_error(), needle);
    ck_assert_ptr_null(strchr(ins_last_error(), '\n'));
    free(b);
}

START_TEST(damage_refused)
{
    ins_model *m = test_model(INS_PRESET_TINY, INS_VARIANT_INS, 5, 1);
    char p[300];
    path_in(p, "good.safetensors");
    ck_assert_int_eq(ins_checkpoint_save(m, p), INS_OK);
    long len;
    unsigned char *g = slurp(p, &len);
    uint64_t hl;
    memcpy(&hl, g, 8);
    expect_refused(g, len, 0, -1, "too short");
    expect_refused(g, len, 5, -1, "too short");
    expect_refused(g, len, 100, -1, "header length");        /* truncated header */
    expect_refused(g, len, len - 1, -1, "offsets");          /* truncated data */
    expect_refused(g, len, len / 2 + (long)hl / 2, -1, "offsets");
    expect_refused(g, len, -1, 3, "header length");           /* absurd header length */
    expect_refused(g, len, -1, 8 + 1, "JSON");               /* broken JSON */
    expect_refused(g, len, -1, len - 5, "checksum");         /* a flipped weight */
    expect_refused(g, len, -1, 8 + (long)hl + 3, "checksum");
    /* a config that cannot be built (the CRC covers the data, not the header) */
    const char *key = "n_bones\\\":5";
    unsigned char *hit = memmem(g, len, key, strlen(key));
    ck_assert_ptr_nonnull(hit);
    hit[strlen(key) - 1] = '0';
    expect_refused(g, len, -1, -1, "n_bones");
    free(g);
    char missing[300];
    path_in(missing, "does-not-exist.safetensors");
    ins_model *l;
    ck_assert_int_eq(ins_checkpoint_load(&l, missing), INS_ERR_IO);
    ins_model_free(m);
}
END_TEST

START_TEST(save_is_atomic)
{
    ins_model *m = test_model(INS_PRESET_TINY, INS_VARIANT_INS, 5, 1);
    char p[300];
    path_in(p, "keep.safetensors");
    ck_assert_int_eq(ins_checkpoint_save(m, p), INS_OK);
    long len;
    unsigned char *before = slurp(p, &len);
    /* a directory that cannot be written: the old file must stay as it was */
    char ro[300];
    path_in(ro, "sub");
    ck_assert_int_eq(mkdir(ro, 0500), 0);
    char inside[400];
    snprintf(inside, sizeof inside, "%s/x.safetensors", ro);
    if (geteuid() != 0) ck_assert_int_eq(ins_checkpoint_save(m, inside), INS_ERR_IO);
    ck_assert_int_eq(ins_checkpoint_save(m, "/nonexistent-dir/x.safetensors"), INS_ERR_IO);
    long len2;
    unsigned char *after = slurp(p, &len2);
    ck_assert(len == len2 && memcmp(before, after, len) == 0);
    free(before), free(after);
    ins_model_free(m);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("checkpoint");
    TCase *tc = tcase_create("safetensors");
    tcase_add_checked_fixture(tc, setup, NULL);
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, round_trip_bit_exact);
    tcase_add_test(tc, many_joints);
    tcase_add_test(tc, damage_refused);
    tcase_add_test(tc, save_is_atomic);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
