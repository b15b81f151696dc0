/* Throughput of the libins passes: a table of points per second for the query pass (with
 * mean Broyden iterations and the valid-root rate), the repose pass and a training step,
 * for presets and thread counts; and, in the same run, the PyTorch reference
 * (bench/torch_bench.py) on the same model and inputs.
 * Usage: ins_bench [--quick] [--no-torch] [--python PATH] [--preset small|paper]. */
#include <omp.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "bench_model.h"

#define BONES BENCH_BONES

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

typedef struct {
    double query_pps, iters, valid_rate, repose_pps, train_pps;
    int n;
} row;

/* Inputs for PyTorch: float32 bones [2,J,3,4], deformed [n,3], canonical [n,3], labels [n]. */
static void save_inputs(const char *path, ins_real (*bones)[BONES][12], const ins_real *xd,
                        const ins_real *xc, const ins_real *labels, int n)
{
    FILE *f = fopen(path, "wb");
    if (!f) abort();
    fwrite(bones, sizeof(ins_real), 2 * BONES * 12, f);
    fwrite(xd, sizeof(ins_real), 3 * (size_t)n, f);
    fwrite(xc, sizeof(ins_real), 3 * (size_t)n, f);
    fwrite(labels, sizeof(ins_real), (size_t)n, f);
    fclose(f);
}

static row measure(ins_preset p, int threads, int quick, const char *save_dir)
{
    omp_set_num_threads(threads);
    ins_config cfg;
    ins_config_preset(&cfg, p, INS_VARIANT_INS, BONES);
    float joints[3 * BONES];
    int parents[BONES];
    bench_skeleton(joints, parents);
    ins_model *m;
    if (ins_model_create(&m, &cfg, 1, joints, parents)) abort();
    ins_model_randomize(m, 2, 0.3);
    ins_rng r = {3};
    ins_real bones[2][BONES][12];
    bench_random_pose(bones[0], &r);
    bench_random_pose(bones[1], &r);
    ins_pose pose;
    if (ins_pose_prepare(&pose, m, &bones[0][0][0])) abort();
    int n = p == INS_PRESET_PAPER ? 512 : 2048;
    if (quick) n /= 4;
    ins_real *xc = malloc(sizeof(ins_real) * 3 * n), *xd = malloc(sizeof(ins_real) * 3 * n);
    ins_real *xd_out = malloc(sizeof(ins_real) * 3 * n);
    ins_real *logit = malloc(sizeof(ins_real) * n), *labels = malloc(sizeof(ins_real) * n);
    /* half the query points on the body (reposed canonical points), half anywhere */
    for (int i = 0; i < 3 * n; i++) xc[i] = (ins_real)(ins_rng_uniform(&r) - 0.5);
    ins_repose(m, &pose, xc, n / 2, xd);
    for (int i = 3 * (n / 2); i < 3 * n; i++) xd[i] = (ins_real)(ins_rng_uniform(&r) - 0.5);
    for (int i = 0; i < n; i++) labels[i] = ins_rng_uniform(&r) < 0.5;
    if (save_dir) {
        char path[512];
        snprintf(path, sizeof path, "%s/%s.safetensors", save_dir, ins_preset_name(p));
        if (ins_checkpoint_save(m, path)) abort();
        snprintf(path, sizeof path, "%s/%s.f32", save_dir, ins_preset_name(p));
        save_inputs(path, bones, xd, xc, labels, n);
    }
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
    out.n = n;
    out.iters = (double)st.iterations / st.candidates;
    out.valid_rate = (double)st.valid / st.candidates;

    reps = 0;
    t0 = now();
    do {
        ins_repose(m, &pose, xc, n, xd_out);
        reps++;
    } while (now() - t0 < min_time);
    out.repose_pps = (double)reps * n / (now() - t0);

    /* a training step: 2 frames, the training subset of init bones, then Adam */
    int init[INS_MAX_BONES];
    for (int k = 0; k < cfg.train_init_bones; k++) init[k] = k * BONES / cfg.train_init_bones;
    ins_query_opts to = {.init_bones = init, .n_init = cfg.train_init_bones, .combine = INS_COMBINE_BLEND};
    reps = 0;
    t0 = now();
    do {
        ins_model_zero_grad(m);
        double loss;
        ins_loss_backward(m, 2, &bones[0][0][0], xd, labels, n / 2, &to, &loss, NULL);
        ins_adam_step(m, NULL);
        reps++;
    } while (now() - t0 < min_time);
    out.train_pps = (double)reps * 2 * (n / 2) / (now() - t0);
    ins_pose_free(&pose);
    free(xc), free(xd), free(xd_out), free(logit), free(labels);
    ins_model_free(m);
    return out;
}

/* The PyTorch reference on the inputs saved for preset p: one CSV line, or 0 on failure. */
static int torch_row(row *out, const char *python, const char *dir, ins_preset p, int n,
                     int threads, double seconds)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "%s %s/torch_bench.py %s/%s.safetensors %s/%s.f32 %d %d %g",
             python, INS_BENCH_DIR, dir, ins_preset_name(p), dir, ins_preset_name(p), n, threads,
             seconds);
    FILE *f = popen(cmd, "r");
    if (!f) return 0;
    row r = {0};
    int ok = fscanf(f, "%lf,%lf,%lf,%lf", &r.query_pps, &r.valid_rate, &r.repose_pps, &r.train_pps) == 4;
    ok = pclose(f) == 0 && ok;
    r.iters = NAN;
    *out = r;
    return ok;
}

static void print_row(const char *impl, ins_preset p, int t, const row *r)
{
    char it[32] = "-";
    if (!isnan(r->iters)) snprintf(it, sizeof it, "%.2f", r->iters);
    printf("| %s | %s | %d | %.0f | %s | %.1f%% | %.0f | %.0f |\n", impl, ins_preset_name(p), t,
           r->query_pps, it, 100 * r->valid_rate, r->repose_pps, r->train_pps);
    fflush(stdout);
}

int main(int argc, char **argv)
{
    int quick = 0, torch = 1, only = -1;
    const char *python = "/usr/bin/python3";
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--quick")) quick = 1;
        else if (!strcmp(argv[i], "--no-torch")) torch = 0;
        else if (!strcmp(argv[i], "--python") && i + 1 < argc) python = argv[++i];
        else if (!strcmp(argv[i], "--preset") && i + 1 < argc) {
            ins_preset p;
            if (ins_preset_parse(argv[++i], &p)) {
                fprintf(stderr, "ins_bench: %s\n", ins_last_error());
                return 2;
            }
            only = p;
        }
        else {
            fprintf(stderr, "usage: ins_bench [--quick] [--no-torch] [--python PATH] [--preset small|paper]\n");
            return 2;
        }
    }
    char dir[] = "/tmp/ins_bench_XXXXXX";
    if (torch && !mkdtemp(dir)) {
        perror("ins_bench: mkdtemp");
        return 1;
    }
    ins_preset presets[2] = {INS_PRESET_SMALL, INS_PRESET_PAPER};
    printf("%d bones; points per second (query: all bones as inits; training step: 2 frames, "
           "the preset's training inits, then Adam)\n\n", BONES);
    printf("| impl | preset | threads | query pts/s | mean Broyden iters | valid roots | repose pts/s | train-step pts/s |\n");
    printf("|---|---|---|---|---|---|---|---|\n");
    for (int p = 0; p < 2; p++)
        for (int t = 1; t <= 2 && (only < 0 || (int)presets[p] == only); t++) {
            row r = measure(presets[p], t, quick, torch && t == 1 ? dir : NULL);
            print_row("C (libins)", presets[p], t, &r);
            row tr;
            if (torch) {
                if (torch_row(&tr, python, dir, presets[p], r.n, t, quick ? 0.3 : 1.0))
                    print_row("PyTorch reference", presets[p], t, &tr);
                else
                    printf("| PyTorch reference | %s | %d | failed to run (%s with torch?) |\n",
                           ins_preset_name(presets[p]), t, python);
            }
        }
    if (torch) {
        char cmd[600];
        snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
        if (system(cmd) != 0) fprintf(stderr, "ins_bench: could not remove %s\n", dir);
    }
    return 0;
}
