/* Datasets, frame lists and the training loop: bad input refused in one line; a resumed
 * run ends with the same bits as one that never stopped. */
#define _XOPEN_SOURCE 700 /* rand_r */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "ins_test.h"
#include "ins_train.h"

#define J 3
#define FRAMES 4

/* A rotation about z by angle a for bone 2 (the "arm"); bones 0 and 1 stay put. */
static void frame_bones(float *b, int frame)
{
    memset(b, 0, sizeof(float) * J * 12);
    for (int k = 0; k < J; k++) b[k * 12] = b[k * 12 + 5] = b[k * 12 + 10] = 1;
    double a = 0.2 * frame, c = cos(a), s = sin(a);
    float *r = b + 2 * 12;
    r[0] = (float)c, r[1] = (float)-s, r[4] = (float)s, r[5] = (float)c;
}

static void write_text(const char *path, const char *text)
{
    ins_test_write_file(path, text, strlen(text));
}

static const char *good_json =
    "{\"format\": \"ins-dataset-1\", \"units\": \"m\", \"frames\": 4, \"fps\": 30,"
    " \"skeleton\": {\"joints\": [\"root\", \"spine\", \"arm\"], \"parents\": [-1, 0, 1],"
    " \"rest\": [[0, 0, 0], [0, 0.2, 0], [0.2, 0.2, 0]]}, \"correspondence\": false}";

static void write_poses(const char *dir, int frames, int joints, float poison)
{
    float *b = calloc((size_t)frames * joints * 12, sizeof(float));
    for (int f = 0; f < frames; f++) {
        float one[J * 12];
        frame_bones(one, f);
        memcpy(b + (size_t)f * joints * 12, one, sizeof(float) * 12 * (joints < J ? joints : J));
    }
    b[5] += poison;
    ins_st_entry e = {"bones", "F32", 4, {frames, joints, 3, 4}, b, sizeof(float) * frames * joints * 12};
    char *p = ins_test_path_join(dir, "poses.safetensors");
    ck_assert_int_eq(ins_st_write(p, &e, 1, NULL, 0), INS_OK);
    free(p);
    free(b);
}

static char *make_dataset(const char *json, int frames, int joints, float poison)
{
    char *dir = ins_test_temp_dir_make();
    char *p = ins_test_path_join(dir, "dataset.json");
    write_text(p, json);
    free(p);
    write_poses(dir, frames, joints, poison);
    return dir;
}

START_TEST(dataset_reads)
{
    char *dir = make_dataset(good_json, FRAMES, J, 0);
    ins_dataset *d;
    ck_assert_msg(ins_dataset_open(&d, dir) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(ins_dataset_num_frames(d), FRAMES);
    ck_assert_int_eq(ins_dataset_num_bones(d), J);
    ck_assert_str_eq(ins_dataset_joint_name(d, 2), "arm");
    ck_assert_int_eq(ins_dataset_parents(d)[2], 1);
    ck_assert(ins_dataset_rest_joints(d)[6] == 0.2f);
    float b[J * 12];
    frame_bones(b, 3);
    ck_assert(memcmp(ins_dataset_bones(d, 3), b, sizeof b) == 0);
    ins_dataset_free(d);
    ins_test_temp_dir_remove(dir);
}
END_TEST

static void expect_bad(const char *json, int frames, int joints, float poison, const char *needle)
{
    char *dir = make_dataset(json, frames, joints, poison);
    ins_dataset *d = (ins_dataset *)1;
    ins_status s = ins_dataset_open(&d, dir);
    ck_assert_msg(s != INS_OK, "accepted a bad dataset (%s)", needle);
    ck_assert_ptr_null(d);
    ck_assert_msg(strstr(ins_last_error(), needle), "'%s' does not mention '%s'", ins_last_error(), needle);
    ck_assert_ptr_null(strchr(ins_last_error(), '\n'));
    ins_test_temp_dir_remove(dir);
}

START_TEST(dataset_refuses_bad_input)
{
    expect_bad("{\"format\": \"ins-dataset-1\", \"frames\": ", FRAMES, J, 0, "dataset.json:");
    expect_bad("{\"format\": \"other\", \"frames\": 4}", FRAMES, J, 0, "format");
    expect_bad(good_json, FRAMES, J + 1, 0, "joints");           /* poses of another skeleton */
    expect_bad(good_json, FRAMES + 1, J, 0, "frames");
    expect_bad(good_json, FRAMES, J, NAN, "not finite");
    char cyc[1024];
    snprintf(cyc, sizeof cyc, "%s", good_json);
    memcpy(strstr(cyc, "[-1, 0, 1]"), "[-1, 2, 1]", 10);         /* a parent after its child */
    expect_bad(cyc, FRAMES, J, 0, "parent");
    ins_dataset *d;
    ck_assert_int_eq(ins_dataset_open(&d, "/nonexistent-ins-dataset"), INS_ERR_IO);
}
END_TEST

START_TEST(frame_lists)
{
    int *f, n;
    ck_assert_int_eq(ins_frames_parse("0-3,7,5-6", 10, &f, &n), INS_OK);
    int want[] = {0, 1, 2, 3, 5, 6, 7};
    ck_assert_int_eq(n, 7);
    ck_assert(memcmp(f, want, sizeof want) == 0);
    free(f);
    ck_assert_int_eq(ins_frames_parse("2,2,1", 3, &f, &n), INS_OK);
    ck_assert_int_eq(n, 2);
    free(f);
    const char *bad[] = {"", "a", "3-1", "0-10", "1,", "-2", "1;2"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++)
        ck_assert_msg(ins_frames_parse(bad[i], 10, &f, &n) == INS_ERR_INVALID, "'%s' accepted", bad[i]);
}
END_TEST

/* Labelled points: inside a ball of radius 0.25 about (0.1, 0.1, 0), moved by frame. */
typedef struct {
    float pts[3 * 4096], labels[4096];
} sphere_samples;

static ins_status sphere_frame(void *ctx, int frame, const float **P, const float **L, int *n,
                               int *n_surface)
{
    sphere_samples *s = ctx;
    unsigned seed = (unsigned)frame + 1;
    for (int i = 0; i < 4096; i++) {
        float *p = s->pts + 3 * i;
        for (int a = 0; a < 3; a++) p[a] = (float)(0.8 * rand_r(&seed) / RAND_MAX - 0.4);
        double dx = p[0] - 0.1 - 0.02 * frame, dy = p[1] - 0.1, dz = p[2];
        s->labels[i] = dx * dx + dy * dy + dz * dz < 0.25 * 0.25;
    }
    *P = s->pts, *L = s->labels, *n = 4096, *n_surface = 0;
    return INS_OK;
}

static ins_model *fresh_model(const ins_dataset *d)
{
    ins_config cfg;
    ck_assert_int_eq(ins_config_preset(&cfg, INS_PRESET_TINY, INS_VARIANT_INS, J), INS_OK);
    cfg.points_per_batch = 256;
    ins_model *m;
    ck_assert_int_eq(ins_model_create(&m, &cfg, 7, ins_dataset_rest_joints(d), ins_dataset_parents(d)), INS_OK);
    return m;
}

START_TEST(resume_is_bit_exact)
{
    char *dir = make_dataset(good_json, FRAMES, J, 0);
    ins_dataset *d;
    ck_assert_int_eq(ins_dataset_open(&d, dir), INS_OK);
    sphere_samples *ss = malloc(sizeof *ss);
    char *a = ins_test_path_join(dir, "a.safetensors"), *b = ins_test_path_join(dir, "b.safetensors");
    /* one run of 12 steps */
    ins_model *m = fresh_model(d);
    ins_train_opts o = {.out = a, .steps = 12, .seed = 3, .checkpoint_every = 4};
    ins_train_report rep;
    ck_assert_msg(ins_train_run(m, d, sphere_frame, ss, &o, &rep) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(rep.steps_done, 12);
    /* 7 steps, stop, load the checkpoint into a new process-like fresh start, then 5 more */
    ins_model *m2 = fresh_model(d);
    o.out = b;
    o.steps = 7;
    ck_assert_int_eq(ins_train_run(m2, d, sphere_frame, ss, &o, NULL), INS_OK);
    ins_model_free(m2);
    ck_assert_int_eq(ins_checkpoint_load(&m2, b), INS_OK);
    ck_assert_int_eq(ins_model_step(m2), 7);
    o.steps = 12;
    ck_assert_int_eq(ins_train_run(m2, d, sphere_frame, ss, &o, &rep), INS_OK);
    ck_assert_int_eq(rep.steps_done, 5);
    size_t n = ins_model_num_params(m);
    ck_assert(memcmp(ins_model_params(m), ins_model_params(m2), n * sizeof(ins_real)) == 0);
    ck_assert(memcmp(ins_model_adam_m(m), ins_model_adam_m(m2), n * sizeof(ins_real)) == 0);
    ck_assert(memcmp(ins_model_adam_v(m), ins_model_adam_v(m2), n * sizeof(ins_real)) == 0);
    /* the log of the resumed run has every step once */
    char *csv = ins_test_path_join(dir, "b.csv");
    FILE *f = fopen(csv, "r");
    ck_assert_ptr_nonnull(f);
    char line[512];
    long expect = 1, rows = 0;
    ck_assert_ptr_nonnull(fgets(line, sizeof line, f)); /* header */
    while (fgets(line, sizeof line, f)) {
        ck_assert_int_eq(atol(line), expect++);
        rows++;
    }
    fclose(f);
    ck_assert_int_eq(rows, 12);
    struct stat st;
    char *png = ins_test_path_join(dir, "b.png");
    ck_assert_int_eq(stat(png, &st), 0);
    ck_assert(st.st_size > 100);
    free(csv), free(png), free(a), free(b), free(ss);
    ins_model_free(m);
    ins_model_free(m2);
    ins_dataset_free(d);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(training_lowers_the_loss)
{
    char *dir = make_dataset(good_json, FRAMES, J, 0);
    ins_dataset *d;
    ck_assert_int_eq(ins_dataset_open(&d, dir), INS_OK);
    sphere_samples *ss = malloc(sizeof *ss);
    char *out = ins_test_path_join(dir, "m.safetensors");
    ins_model *m = fresh_model(d);
    ins_train_opts o = {.out = out, .steps = 1, .seed = 1, .log_csv = "", .loss_png = ""};
    ins_train_report r1, r2;
    ck_assert_int_eq(ins_train_run(m, d, sphere_frame, ss, &o, &r1), INS_OK);
    o.steps = 150;
    ck_assert_int_eq(ins_train_run(m, d, sphere_frame, ss, &o, &r2), INS_OK);
    ck_assert_msg(r2.last_loss < 0.6 * r1.last_loss, "loss %g -> %g", r1.last_loss, r2.last_loss);
    free(out), free(ss);
    ins_model_free(m);
    ins_dataset_free(d);
    ins_test_temp_dir_remove(dir);
}
END_TEST

/* Root-finding inits in training come from the skinning joints only, as many as there are
 * when fewer than the preset's. */
START_TEST(init_bones_are_skinning_joints)
{
    /* a chain with a long helper off the root (the longest reach, were it a skinning joint) */
    static const float joints[3 * 6] = {0, 0, 0, 0, .3f, 0, 0, .6f, 0, 0, .9f, 0, 3, 0, 0, 3, 1, 0};
    static const int parents[6] = {-1, 0, 1, 2, 0, 4};
    static const int skin[4] = {0, 1, 2, 3};
    ins_config cfg;
    ck_assert_int_eq(ins_config_preset(&cfg, INS_PRESET_SMALL, INS_VARIANT_INS, 6), INS_OK);
    ck_assert_int_eq(cfg.train_init_bones, 6);
    ins_model *all, *sub;
    ck_assert_int_eq(ins_model_create(&all, &cfg, 1, joints, parents), INS_OK);
    ck_assert_int_eq(ins_model_create_skin(&sub, &cfg, 1, joints, parents, skin, 4), INS_OK);
    int init[INS_MAX_BONES];
    ck_assert_int_eq(ins_train_init_bones(all, init), 6);
    ck_assert_int_eq(init[0], 0);
    ck_assert_int_eq(init[1], 4); /* the helper's segment, 3 long */
    ck_assert_int_eq(ins_train_init_bones(sub, init), 4);
    int seen[4] = {0};
    for (int k = 0; k < 4; k++) {
        ck_assert_msg(init[k] >= 0 && init[k] < 4, "init %d is joint %d, not a skinning joint", k, init[k]);
        seen[init[k]]++;
    }
    for (int k = 0; k < 4; k++) ck_assert_int_eq(seen[k], 1);
    ins_model_free(all);
    ins_model_free(sub);
}
END_TEST

/* --skin-joints / --drop-joints by name; auto without skin weights keeps every joint. */
START_TEST(skin_joints_by_name)
{
    char *dir = make_dataset(good_json, FRAMES, J, 0);
    ins_dataset *d;
    ck_assert_msg(ins_dataset_open(&d, dir) == INS_OK, "%s", ins_last_error());
    int skin[INS_MAX_BONES], n;
    ck_assert_int_eq(ins_dataset_skin_joints(d, NULL, NULL, skin, &n), INS_OK);
    ck_assert_int_eq(n, 3);
    ck_assert_int_eq(ins_dataset_skin_joints(d, "auto", NULL, skin, &n), INS_OK);
    ck_assert_int_eq(n, 3);
    ck_assert_int_eq(ins_dataset_skin_joints(d, "all", "arm", skin, &n), INS_OK);
    ck_assert_int_eq(n, 2);
    ck_assert(skin[0] == 0 && skin[1] == 1);
    ck_assert_int_eq(ins_dataset_skin_joints(d, "arm,root", NULL, skin, &n), INS_OK);
    ck_assert(n == 2 && skin[0] == 0 && skin[1] == 2);
    ck_assert_int_eq(ins_dataset_skin_joints(d, NULL, "spine,arm", skin, &n), INS_OK);
    ck_assert(n == 1 && skin[0] == 0);
    ck_assert_int_eq(ins_dataset_skin_joints(d, NULL, "Arm", skin, &n), INS_ERR_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_last_error(), "'Arm' is not a joint"));
    ck_assert_int_eq(ins_dataset_skin_joints(d, "spine", NULL, skin, &n), INS_ERR_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_last_error(), "'root' is a root"));
    ck_assert_int_eq(ins_dataset_skin_joints(d, "root,", NULL, skin, &n), INS_ERR_INVALID);
    ck_assert_int_eq(ins_dataset_skin_joints(d, "root", "root", skin, &n), INS_ERR_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_last_error(), "no skinning joint"));
    ins_dataset_free(d);
    ins_test_temp_dir_remove(dir);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("train");
    TCase *tc = tcase_create("datasets and the loop");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, dataset_reads);
    tcase_add_test(tc, dataset_refuses_bad_input);
    tcase_add_test(tc, frame_lists);
    tcase_add_test(tc, resume_is_bit_exact);
    tcase_add_test(tc, training_lowers_the_loss);
    tcase_add_test(tc, init_bones_are_skinning_joints);
    tcase_add_test(tc, skin_joints_by_name);
    suite_add_tcase(s, tc);
    return ins_test_run_suite(s);
}
