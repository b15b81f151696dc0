/* Throughput of the libins passes: a table of points per second for the query pass (with
 * mean Broyden iterations and the valid-root rate), the repose pass and a training step,
 * for presets and thread counts. Usage: ins_bench [--quick] [--csv]. */
#include <omp.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "ins_impl.h"

#define BONES 24 /* SMPL-sized skeleton */

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static void random_pose(ins_real (*b)[12], ins_rng *r)
{
    for (int k = 0; k < BONES; k++) {
        double ax[3], n = 0;
        for (int i = 0; i < 3; i++) ax[i] = 2 * ins_rng_uniform(r) - 1, n += ax[i] * ax[i];
        n = sqrt(n);
        double kx = ax[0] / n, ky = ax[1] / n, kz = ax[2] / n;
        double a = 0.5 * (2 * ins_rng_uniform(r) - 1), s = sin(a), c = cos(a), v = 1 - c;
        double R[9] = {kx * kx * v + c, kx * ky * v - kz * s, kx * kz * v + ky * s,
                       ky * kx * v + kz * s, ky * ky * v + c, ky * kz * v - kx * s,
                       kz * kx * v - ky * s, kz * ky * v + kx * s, kz * kz * v + c};
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) b[k][i * 4 + j] = (ins_real)R[i * 3 + j];
            b[k][i * 4 + 3] = (ins_real)(0.1 * (2 * ins_rng_uniform(r) - 1));
        }
    }
}

/* A rest skeleton: a chain up the y axis with side branches, 24 joints. */
static void skeleton(float *joints, int *parents)
{
    for (int j = 0; j < BONES; j++) {
        parents[j] = j == 0 ? -1 : (j < 8 ? j - 1 : (j % 8));
        joints[3 * j] = (float)(j < 8 ? 0 : 0.08 * ((j / 8) * 2 - 3));
        joints[3 * j + 1] = (float)(0.1 * (j % 8) - 0.4);
        joints[3 * j + 2] = 0;
    }
}

typedef struct {
    double query_pps, iters, valid_rate, repose_pps, train_pps;
} row;

static row measure(ins_preset p, int threads, int quick)
{
    omp_set_num_threads(threads);
    ins_config cfg;
    ins_config_preset(&cfg, p, INS_VARIANT_INS, BONES);
    float joints[3 * BONES];
    int parents[BONES];
    skeleton(joints, parents);
    ins_model *m;
    if (ins_model_create(&m, &cfg, 1, joints, parents)) abort();
    ins_model_randomize(m, 2, 0.3);
    ins_rng r = {3};
    ins_real bones[2][BONES][12];
    random_pose(bones[0], &r);
    random_pose(bones[1], &r);
    ins_pose pose;
    if (ins_pose_prepare(&pose, m, &bones[0][0][0])) abort();
    int n = p == INS_PRESET_PAPER ? 512 : 2048;
    if (quick) n /= 4;
    ins_real *xc = malloc(sizeof(ins_real) * 3 * n * 2), *xd = malloc(sizeof(ins_real) * 3 * n * 2);
    ins_real *logit = malloc(sizeof(ins_real) * n), *labels = malloc(sizeof(ins_real) * n * 2);
    /* half the query points on the body (reposed canonical points), half anywhere */
    for (int i = 0; i < 3 * n * 2; i++) xc[i] = (ins_real)(ins_rng_uniform(&r) - 0.5);
    ins_repose(m, &pose, xc, n / 2, xd);
    memcpy(xd + 3 * (n / 2), xc + 3 * (n / 2), sizeof(ins_real) * 3 * (2 * n - n / 2));
    for (int i = 0; i < 2 * n; i++) labels[i] = ins_rng_uniform(&r) < 0.5;
    row out = {0};
    double min_time = quick ? 0.3 : 1.0;

    ins_query_stats st = {0};
    int reps = 0;
    double t0 = now();
    do {
        ins_query_out o = {.logit = logit};
        ins_query(m, &pose, xd, n, NULL, &o, &st);
        reps++;
    } while (now() - t0 < min_time);
    out.query_pps = (double)reps * n / (now() - t0);
    out.iters = (double)st.iterations / st.candidates;
    out.valid_rate = (double)st.valid / st.candidates;

    reps = 0;
    t0 = now();
    do {
        ins_repose(m, &pose, xc, n, xd + 3 * n);
        reps++;
    } while (now() - t0 < min_time);
    out.repose_pps = (double)reps * n / (now() - t0);

    /* a training step: 2 frames, the training subset of init bones, then Adam */
    int init[INS_MAX_BONES];
    for (int k = 0; k < cfg.train_init_bones; k++) init[k] = k * BONES / cfg.train_init_bones;
    ins_query_opts to = {.init_bones = init, .n_init = cfg.train_init_bones, .combine = INS_COMBINE_BLEND};
    int half = n / 2;
    reps = 0;
    t0 = now();
    do {
        ins_model_zero_grad(m);
        double loss;
        ins_loss_backward(m, 2, &bones[0][0][0], xd, labels, half, &to, &loss, NULL);
        ins_adam_step(m, NULL);
        reps++;
    } while (now() - t0 < min_time);
    out.train_pps = (double)reps * 2 * half / (now() - t0);
    ins_pose_free(&pose);
    free(xc), free(xd), free(logit), free(labels);
    ins_model_free(m);
    return out;
}

int main(int argc, char **argv)
{
    int quick = 0, csv = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--quick")) quick = 1;
        else if (!strcmp(argv[i], "--csv")) csv = 1;
        else {
            fprintf(stderr, "usage: ins_bench [--quick] [--csv]\n");
            return 2;
        }
    }
    ins_preset presets[2] = {INS_PRESET_SMALL, INS_PRESET_PAPER};
    if (csv) printf("impl,preset,threads,query_pts_s,broyden_iters,valid_rate,repose_pts_s,train_pts_s\n");
    else {
        printf("libins (C), %d bones; points per second\n", BONES);
        printf("| preset | threads | query pts/s | mean Broyden iters | valid roots | repose pts/s | train-step pts/s |\n");
        printf("|---|---|---|---|---|---|---|\n");
    }
    for (int p = 0; p < 2; p++)
        for (int t = 1; t <= 2; t++) {
            row r = measure(presets[p], t, quick);
            if (csv)
                printf("c,%s,%d,%.0f,%.2f,%.3f,%.0f,%.0f\n", ins_preset_name(presets[p]), t, r.query_pps,
                       r.iters, r.valid_rate, r.repose_pps, r.train_pps);
            else
                printf("| %s | %d | %.0f | %.2f | %.1f%% | %.0f | %.0f |\n", ins_preset_name(presets[p]), t,
                       r.query_pps, r.iters, 100 * r.valid_rate, r.repose_pps, r.train_pps);
            fflush(stdout);
        }
    return 0;
}
