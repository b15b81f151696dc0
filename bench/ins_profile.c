/* Where each pass's time goes: the query pass, the repose pass and a training step of the
 * default recipe (`ins train`: the preset's frames and points per step, its training
 * inits, the candidate blend, the bootstrap losses of the first steps, Adam), for presets
 * and thread counts, through the timers compiled into libins (libins/profile.h). Prints
 * the machine, the sgemm rate, and per pass a Markdown table: ms per call and share of the
 * pass for every part, multiply-adds per point and achieved GFLOP/s, repeated to show the
 * spread. Usage: see --help. */
#include <cblas.h>
#include <getopt.h>
#include <omp.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "bench_machine.h"
#include "bench_model.h"
#include "ins_train.h"
#include "profile.h"

#define MAX_REPEATS 32
#define SAMPLE_POOL 200000 /* cached labelled points per frame, as `ins train` keeps */

static const char *usage =
    "usage: ins_profile [--preset tiny|small|paper] [--threads 1|2] [--repeats R] [--paper-points N]\n"
    "                   [--full]\n"
    "Profiles the query pass, the repose pass and a training step of the default recipe\n"
    "with the timers in libins (docs/PERFORMANCE.md, \"Where the time goes\").\n"
    "  --preset P        only this preset (default: small, then paper)\n"
    "  --threads T       only this thread count (default: 1, then 2)\n"
    "  --repeats R       measurements of each pass, for the spread (default 3, at most 32)\n"
    "  --paper-points N  points of a paper training step (default 4096: the preset's 8 frames\n"
    "                    of 512; per-point costs do not depend on it, Adam's share does)\n"
    "  --full            the paper step at the preset's full 60000 points (about a minute a\n"
    "                    step on one core)\n";

static void load_average(char *buf, size_t size)
{
    FILE *f = fopen("/proc/loadavg", "r");
    double a = 0, b = 0, c = 0;
    if (f && fscanf(f, "%lf %lf %lf", &a, &b, &c) == 3) snprintf(buf, size, "%.2f %.2f %.2f", a, b, c);
    else snprintf(buf, size, "unknown");
    if (f) fclose(f);
}

/* The CPU's name and the vector extensions it reports now (the machines change). */
static void print_machine(void)
{
    char model[256] = "unknown", flags[8200] = "", line[8192];
    FILE *f = fopen("/proc/cpuinfo", "r");
    while (f && fgets(line, sizeof line, f)) {
        if (!strncmp(line, "model name", 10) && strchr(line, ':') && !strcmp(model, "unknown"))
            snprintf(model, sizeof model, "%s", strchr(line, ':') + 2);
        if (!strncmp(line, "flags", 5) && !*flags) snprintf(flags, sizeof flags, "%s ", line);
    }
    if (f) fclose(f);
    model[strcspn(model, "\n")] = 0;
    printf("- CPU: %s, %d logical CPUs\n- vector extensions reported:", model, omp_get_num_procs());
    const char *want[] = {"avx2", "fma", "avx512f", "avx512_bf16", "amx_tile", "amx_bf16"};
    for (size_t i = 0; i < sizeof want / sizeof *want; i++) {
        char key[32];
        snprintf(key, sizeof key, " %s ", want[i]);
        printf(" %s %s%s", want[i], strstr(flags, key) ? "yes" : "no", i + 1 < sizeof want / sizeof *want ? "," : "\n");
    }
    const char *ct = getenv("OPENBLAS_CORETYPE");
    printf("- OPENBLAS_CORETYPE: %s; OpenBLAS: %s\n", ct && *ct ? ct : "unset", openblas_get_config());
}

/* sgemm 1024^3 on `threads` threads: best of 3, GFLOP/s; OpenBLAS back on one thread. */
static double sgemm_rate(int threads)
{
    double g = bench_sgemm_rate(threads, 3, 0);
    openblas_set_num_threads(1);
    return g;
}

/* Best of 30 calls of one kernel over 768 x 64 elements (a tile of 6 candidates a point at
 * width 64), in ns an element. */
static double kernel_ns(int which, ins_real *out, const ins_real *in, const ins_real *ones, const ins_real *w)
{
    const int rows = 768, width = 64;
    size_t n = (size_t)rows * width;
    double best = 1e30;
    for (int r = 0; r < 30; r++) {
        double t0 = bench_now();
        if (which == 0) ins_softplus_forward(out, in, 100, n);
        else if (which == 1) ins_softplus_backward(out, ones, in, 100, n);
        else if (which == 2) ins_sine_forward(out, in, 30, n);
        else ins_linear_forward(out, in, w, width, NULL, rows, width, width);
        double t = bench_now() - t0;
        best = t < best ? t : best;
    }
    return 1e9 * best / n;
}

/* What an element of each activation costs against a product of the same width. */
static void print_kernels(void)
{
    size_t n = 768 * 64;
    ins_real *in = malloc(sizeof(ins_real) * n), *out = malloc(sizeof(ins_real) * n);
    ins_real *ones = malloc(sizeof(ins_real) * n), *w = malloc(sizeof(ins_real) * 64 * 64);
    for (size_t i = 0; i < n; i++) in[i] = (ins_real)(0.6 * ((double)(i % 997) / 997 * 2 - 1)), ones[i] = 1;
    for (int i = 0; i < 64 * 64; i++) w[i] = (ins_real)(0.01 * (i % 13));
    double sp = kernel_ns(0, out, in, ones, w), spb = kernel_ns(1, out, in, ones, w), sn = kernel_ns(2, out, in, ones, w),
           mm = kernel_ns(3, out, in, ones, w);
    for (size_t i = 0; i < n; i++) in[i] = (ins_real)(i % 2 ? 2 : -2); /* |100 x| > 87: libmvec's slow lanes */
    double sps = kernel_ns(0, out, in, ones, w);
    printf("- kernels on 768 x 64 elements, one thread, ns an element (best of 30): Softplus (beta 100) forward %.2f "
           "(%.2f when every |beta x| > 87), backward %.2f; sine forward %.2f; the 768 x 64 x 64 product %.2f an "
           "output element\n", sp, sps, spb, sn, mm);
    free(in), free(out), free(ones), free(w);
}

typedef enum { PASS_QUERY, PASS_REPOSE, PASS_TRAIN, PASS_COUNT } pass_kind;
static const char *pass_names[PASS_COUNT] = {"query", "repose", "training step"};

/* One measurement of a pass: its wall time and the timers' sums. */
typedef struct {
    double wall;
    ins_prof_entry e[INS_PROF_PARTS];
} sample;

typedef struct {
    ins_preset preset;
    ins_config cfg;
    ins_model *m;
    int n_query, n_repose, frames, per_frame, init[INS_MAX_BONES], n_init;
    ins_real (*bones)[BENCH_BONES][12]; /* [frames] */
    ins_pose pose;
    ins_real *xq, *xc, *xd_out, *logit;
    float *pool, *pool_labels;      /* a frame's cached samples */
    ins_real *pts, *labels;         /* a step's batch */
    long step;
    ins_query_stats qstats;
} workload;

static void workload_init(workload *w, ins_preset p, int paper_points)
{
    memset(w, 0, sizeof *w);
    w->preset = p;
    ins_config_preset(&w->cfg, p, INS_VARIANT_INS, BENCH_BONES);
    float joints[3 * BENCH_BONES];
    int parents[BENCH_BONES];
    bench_skeleton(joints, parents);
    if (ins_model_create(&w->m, &w->cfg, 1, joints, parents)) abort();
    ins_model_randomize(w->m, 2, 0.3); /* PINs away from the identity, as trained ones are */
    w->n_init = ins_train_init_bones(w->m, w->init);
    w->frames = w->cfg.batch_frames;
    int points = p == INS_PRESET_PAPER && paper_points > 0 ? paper_points : w->cfg.points_per_batch;
    w->per_frame = points / w->frames;
    w->n_query = p == INS_PRESET_PAPER ? 512 : 2048;
    w->n_repose = 8 * w->n_query;
    ins_rng r = {3};
    w->bones = malloc(sizeof *w->bones * w->frames);
    for (int f = 0; f < w->frames; f++) bench_random_pose(w->bones[f], &r);
    if (ins_pose_prepare(&w->pose, w->m, &w->bones[0][0][0])) abort();
    int nr = w->n_repose;
    w->xc = malloc(sizeof(ins_real) * 3 * nr), w->xd_out = malloc(sizeof(ins_real) * 3 * nr);
    w->xq = malloc(sizeof(ins_real) * 3 * w->n_query), w->logit = malloc(sizeof(ins_real) * w->n_query);
    for (int i = 0; i < 3 * nr; i++) w->xc[i] = (ins_real)(ins_rng_uniform(&r) - 0.5);
    /* query and training points: half on the body (reposed canonical points), half anywhere */
    int nq = w->n_query;
    ins_repose(w->m, &w->pose, w->xc, nq / 2, w->xq);
    for (int i = 3 * (nq / 2); i < 3 * nq; i++) w->xq[i] = (ins_real)(ins_rng_uniform(&r) - 0.5);
    ins_real *on_body = malloc(sizeof(ins_real) * 3 * (SAMPLE_POOL / 2));
    for (int i = 0; i < 3 * (SAMPLE_POOL / 2); i++) on_body[i] = w->xc[i % (3 * nr)] + (ins_real)(0.01 * ins_rng_normal(&r));
    ins_real *posed = malloc(sizeof(ins_real) * 3 * (SAMPLE_POOL / 2));
    ins_repose(w->m, &w->pose, on_body, SAMPLE_POOL / 2, posed);
    w->pool = malloc(sizeof(float) * 3 * SAMPLE_POOL), w->pool_labels = malloc(sizeof(float) * SAMPLE_POOL);
    for (int i = 0; i < SAMPLE_POOL; i++) {
        for (int a = 0; a < 3; a++)
            w->pool[3 * i + a] = i < SAMPLE_POOL / 2 ? (float)posed[3 * i + a] : (float)(ins_rng_uniform(&r) - 0.5);
        w->pool_labels[i] = ins_rng_uniform(&r) < 0.5;
    }
    free(on_body), free(posed);
    size_t nb = (size_t)w->frames * w->per_frame;
    w->pts = malloc(sizeof(ins_real) * 3 * nb), w->labels = malloc(sizeof(ins_real) * nb);
}

static void workload_free(workload *w)
{
    ins_pose_free(&w->pose);
    ins_model_free(w->m);
    free(w->bones), free(w->xq), free(w->xc), free(w->xd_out), free(w->logit);
    free(w->pool), free(w->pool_labels), free(w->pts), free(w->labels);
}

static uint64_t splitmix(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* A step's batch drawn from the frames' cached samples the way the trainer draws it (one
 * random index and a copy per point, surface and box halves); one pool stands in for
 * every frame's cache. */
static void draw_batch(workload *w)
{
    uint64_t s = (uint64_t)w->step * 0x8CB92BA72F3D8DD7ull;
    int half = w->per_frame / 2;
    for (int f = 0; f < w->frames; f++)
        for (int i = 0; i < w->per_frame; i++) {
            uint64_t k = i < half ? splitmix(&s) % (SAMPLE_POOL / 2) : SAMPLE_POOL / 2 + splitmix(&s) % (SAMPLE_POOL / 2);
            size_t o = (size_t)f * w->per_frame + i;
            for (int a = 0; a < 3; a++) w->pts[3 * o + a] = w->pool[3 * k + a];
            w->labels[o] = w->pool_labels[k];
        }
}

/* One call of the pass; the training step is the trainer's: batch, loss and backward, the
 * bootstrap losses (the first bootstrap_steps steps of a default run), Adam. */
static void run_pass(workload *w, pass_kind k)
{
    if (k == PASS_QUERY) {
        ins_query_out o = {.logit = w->logit};
        ins_query(w->m, &w->pose, w->xq, w->n_query, NULL, &o, &w->qstats);
    } else if (k == PASS_REPOSE) {
        ins_repose(w->m, &w->pose, w->xc, w->n_repose, w->xd_out);
    } else {
        w->step++;
        INS_PROF_BEGIN(INS_PROF_BATCH, (long)w->frames * w->per_frame);
        draw_batch(w);
        INS_PROF_END(INS_PROF_BATCH);
        ins_query_opts to = {.init_bones = w->init, .n_init = w->n_init, .combine = INS_COMBINE_BLEND};
        ins_model_zero_grad(w->m);
        double loss, lo, lw, gn;
        if (ins_loss_backward(w->m, w->frames, &w->bones[0][0][0], w->pts, w->labels, w->per_frame, &to, &loss, NULL))
            abort();
        INS_PROF_BEGIN(INS_PROF_BOOTSTRAP, w->frames);
        if (ins_bootstrap_backward(w->m, w->frames, &w->bones[0][0][0], (uint64_t)w->step, &lo, &lw)) abort();
        INS_PROF_END(INS_PROF_BOOTSTRAP);
        INS_PROF_BEGIN(INS_PROF_ADAM, (long)ins_model_num_params(w->m));
        if (ins_adam_step(w->m, &gn)) abort();
        INS_PROF_END(INS_PROF_ADAM);
    }
}

/* Valid roots a point and distinct ones among them (closer than 1e-3 in canonical space are
 * one), from the inits given (NULL: every bone): what deduplicating candidates would save. */
static void count_roots(const workload *w, const int *init, int K, double *valid, double *distinct)
{
    int n = w->n_query, KK = init ? K : BENCH_BONES;
    ins_real *q = malloc(sizeof(ins_real) * 3 * n * KK);
    unsigned char *ok = malloc((size_t)n * KK);
    ins_query_opts o = {.init_bones = init, .n_init = init ? K : 0};
    ins_query_out out = {.cand_q = q, .cand_valid = ok};
    ins_query(w->m, &w->pose, w->xq, n, &o, &out, NULL);
    long nv = 0, nd = 0;
    for (int i = 0; i < n; i++)
        for (int a = 0; a < KK; a++) {
            const ins_real *qa = q + 3 * ((size_t)i * KK + a);
            int dup = 0;
            if (!ok[i * KK + a]) continue;
            for (int b = 0; b < a && !dup; b++) {
                const ins_real *qb = q + 3 * ((size_t)i * KK + b);
                double d2 = 0;
                for (int c = 0; c < 3; c++) d2 += (double)(qa[c] - qb[c]) * (qa[c] - qb[c]);
                dup = ok[i * KK + b] && d2 < 1e-6;
            }
            nv++, nd += !dup;
        }
    *valid = (double)nv / n, *distinct = (double)nd / n;
    free(q), free(ok);
}

static long pass_points(const workload *w, pass_kind k)
{
    return k == PASS_QUERY ? w->n_query : k == PASS_REPOSE ? w->n_repose : (long)w->frames * w->per_frame;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* median, min and max of v[n] */
static void spread(double *v, int n, double *med, double *lo, double *hi)
{
    qsort(v, n, sizeof *v, cmp_double);
    *lo = v[0], *hi = v[n - 1];
    *med = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* A part's time with its products and activations, less the parts timed inside it. */
static double own(const ins_prof_entry *e)
{
    return e->self + e->kind_seconds[INS_PROF_GEMM] + e->kind_seconds[INS_PROF_ACT];
}

static int is_serial(int p)
{
    return p == INS_PROF_BATCH || p == INS_PROF_POSE || p == INS_PROF_REDUCE || p == INS_PROF_ADAM ||
           p == INS_PROF_BOOTSTRAP;
}

/* Rows of the table: parts, then pseudo-parts computed from them. */
enum { ROW_IDLE = INS_PROF_PARTS, ROW_REST, ROW_COUNT };

/* Thread-seconds of a row in one sample; a serial part (the calling thread alone) counts
 * its wall time on every thread, since the others wait. */
static double row_seconds(const sample *s, int row, int threads)
{
    const ins_prof_entry *e = s->e;
    if (row == ROW_IDLE) return e[INS_PROF_PARALLEL].seconds * threads - e[INS_PROF_TILE].seconds;
    if (row == ROW_REST) {
        double used = e[INS_PROF_PARALLEL].seconds * threads;
        for (int p = 0; p < INS_PROF_PARTS; p++)
            if (is_serial(p)) used += own(&e[p]) * threads;
        return s->wall * threads - used;
    }
    return own(&e[row]) * (is_serial(row) ? threads : 1);
}

static const int query_rows[] = {INS_PROF_PIN_D_FWD, INS_PROF_ROOTS, INS_PROF_LBS_EVAL, INS_PROF_PIN_C_FWD,
                                 INS_PROF_OCC_FWD, INS_PROF_COMBINE, INS_PROF_TILE, ROW_IDLE, ROW_REST, -1};
static const int repose_rows[] = {INS_PROF_REPOSE_PIN_C_INV, INS_PROF_REPOSE_LBS, INS_PROF_REPOSE_PIN_D_INV,
                                  INS_PROF_TILE, ROW_IDLE, ROW_REST, -1};
static const int train_rows[] = {INS_PROF_BATCH,    INS_PROF_POSE,      INS_PROF_PIN_D_FWD, INS_PROF_ROOTS,
                                 INS_PROF_LBS_EVAL, INS_PROF_PIN_C_FWD, INS_PROF_OCC_FWD,   INS_PROF_COMBINE,
                                 INS_PROF_OCC_BWD,  INS_PROF_PIN_C_BWD, INS_PROF_IMPLICIT,  INS_PROF_LBS_BWD,
                                 INS_PROF_PIN_D_BWD, INS_PROF_TILE,     ROW_IDLE,           INS_PROF_REDUCE,
                                 INS_PROF_BOOTSTRAP, INS_PROF_ADAM,     ROW_REST,           -1};

static const char *row_name(int row)
{
    if (row == ROW_IDLE) return "threads idle (imbalance, join)";
    if (row == ROW_REST) return "untimed rest";
    if (row == INS_PROF_TILE) return "tile glue (gathers, copies)";
    return ins_prof_part_name((ins_prof_part)row);
}

static void print_table(const workload *w, pass_kind k, int threads, sample *s, int R, double sgemm1,
                        double sgemmT, double off_wall, const char *load0, const char *load1)
{
    long pts = pass_points(w, k);
    double v[MAX_REPEATS], med, lo, hi, total_macs = 0;
    for (int i = 0; i < R; i++) v[i] = s[i].wall;
    spread(v, R, &med, &lo, &hi);
    for (int p = 0; p < INS_PROF_PARTS; p++) total_macs += s[0].e[p].macs;
    printf("\n**%s, %s, %d thread%s** (%ld points a call; load average %s before, %s after)\n\n",
           ins_preset_name(w->preset), pass_names[k], threads, threads > 1 ? "s" : "", pts, load0, load1);
    printf("| part | calls | rows a call | ms a call (median, min-max) | share of the pass | in BLAS | in activations | "
           "multiply-adds a point | GFLOP/s a core |\n|---|---:|---:|---|---:|---:|---:|---:|---:|\n");
    const int *rows = k == PASS_QUERY ? query_rows : k == PASS_REPOSE ? repose_rows : train_rows;
    for (int i = 0; rows[i] >= 0; i++) {
        int row = rows[i];
        double share[MAX_REPEATS], ms[MAX_REPEATS], sm, sl, sh, mm, ml, mh;
        for (int r = 0; r < R; r++) {
            double t = row_seconds(&s[r], row, threads);
            share[r] = 100 * t / (s[r].wall * threads);
            long calls = row < INS_PROF_PARTS ? s[r].e[row].calls : 0;
            ms[r] = calls ? 1e3 * t / (is_serial(row) ? threads : 1) / calls : 0;
        }
        spread(share, R, &sm, &sl, &sh);
        spread(ms, R, &mm, &ml, &mh);
        if (row >= INS_PROF_PARTS) {
            printf("| %s | | | | %.1f%% (%.1f-%.1f) | | | | |\n", row_name(row), sm, sl, sh);
            continue;
        }
        const ins_prof_entry *e = &s[0].e[row];
        if (!e->calls) continue;
        double t = own(e);
        printf("| %s | %ld | %.0f | %.4f (%.4f-%.4f) | %.1f%% (%.1f-%.1f) | %.0f%% | %.0f%% | %.0f | %.1f |\n",
               row_name(row), e->calls, (double)e->rows / e->calls, mm, ml, mh, sm, sl, sh,
               t > 0 ? 100 * e->kind_seconds[INS_PROF_GEMM] / t : 0, t > 0 ? 100 * e->kind_seconds[INS_PROF_ACT] / t : 0,
               e->macs / pts, t > 0 ? 2e-9 * e->macs / t : 0);
    }
    double gflops = 2e-9 * total_macs / med;
    printf("| **whole pass** | 1 | %ld | %.2f (%.2f-%.2f) | 100%% | | | %.0f | %.1f |\n", pts, 1e3 * med, 1e3 * lo,
           1e3 * hi, total_macs / pts, gflops / threads);
    double pre = 0;
    for (int r = 0; r < R; r++) v[r] = s[r].e[INS_PROF_TILE].seconds - s[r].e[INS_PROF_TILE].cpu;
    spread(v, R, &pre, &lo, &hi);
    printf("\n%.0f points/s (%.0f with the timers off: they cost %.1f%%); %.2f GFLOP/s achieved, %.1f%% of this "
           "run's sgemm on %d thread%s (%.1f GFLOP/s; %.1f on one). Tiles' threads were off the CPU for %.1f%% of the "
           "pass (other work on the machine).",
           pts / med, pts / off_wall, 100 * (med / off_wall - 1), gflops, 100 * gflops / sgemmT, threads,
           threads > 1 ? "s" : "", sgemmT, sgemm1, 100 * pre / (med * threads));
    if (k == PASS_QUERY && w->qstats.candidates)
        printf(" Broyden: %.2f iterations a candidate, %.1f%% of candidates valid (all %d bones as inits).",
               (double)w->qstats.iterations / w->qstats.candidates, 100.0 * w->qstats.valid / w->qstats.candidates,
               BENCH_BONES);
    double nv, nd;
    if (k == PASS_QUERY) {
        count_roots(w, NULL, 0, &nv, &nd);
        printf(" Roots a point: %.2f valid, %.2f distinct.", nv, nd);
    }
    if (k == PASS_TRAIN) {
        count_roots(w, w->init, w->n_init, &nv, &nd);
        printf(" Step: %d frames x %d points, %d inits (%.2f valid roots a point, %.2f distinct), blend; the "
               "bootstrap losses run in the first %d steps of a default run.",
               w->frames, w->per_frame, w->n_init, nv, nd, w->cfg.bootstrap_steps);
    }
    printf("\n");
    fflush(stdout);
}

static void profile_pass(workload *w, pass_kind k, int threads, int R, double sgemm1, double sgemmT)
{
    omp_set_num_threads(threads);
    ins_prof_enable(0);
    run_pass(w, k); /* warm: scratch memory, OpenMP's threads */
    double off[MAX_REPEATS], om, ol, oh;
    char load0[64], load1[64];
    load_average(load0, sizeof load0);
    sample s[MAX_REPEATS];
    for (int r = 0; r < R; r++) { /* off and on in turn, so both see the same load */
        ins_prof_enable(0);
        double t0 = bench_now();
        run_pass(w, k);
        off[r] = bench_now() - t0;
        ins_prof_enable(1);
        ins_prof_reset();
        memset(&w->qstats, 0, sizeof w->qstats);
        t0 = bench_now();
        run_pass(w, k);
        s[r].wall = bench_now() - t0;
        ins_prof_enable(0);
        ins_prof_read(s[r].e);
    }
    spread(off, R, &om, &ol, &oh);
    load_average(load1, sizeof load1);
    print_table(w, k, threads, s, R, sgemm1, sgemmT, om, load0, load1);
}

/* A positive integer, or -1. */
static int whole_number(const char *s)
{
    char *end;
    long v = strtol(s, &end, 10);
    return *s && !*end && v > 0 && v < 100000000 ? (int)v : -1;
}

int main(int argc, char **argv)
{
    int only_preset = -1, only_threads = 0, R = 3, paper_points = 4096, full = 0;
    static struct option opts[] = {{"preset", required_argument, 0, 'p'},   {"threads", required_argument, 0, 't'},
                                   {"repeats", required_argument, 0, 'r'},  {"paper-points", required_argument, 0, 'n'},
                                   {"full", no_argument, 0, 'f'},           {"help", no_argument, 0, 'h'},
                                   {0, 0, 0, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        ins_preset p;
        switch (c) {
        case 'p':
            if (ins_preset_parse(optarg, &p)) {
                fprintf(stderr, "ins_profile: %s\n", ins_last_error());
                return 1;
            }
            only_preset = p;
            break;
        case 't': only_threads = whole_number(optarg); break;
        case 'r': R = whole_number(optarg); break;
        case 'n': paper_points = whole_number(optarg); break;
        case 'f': full = 1; break;
        case 'h': fputs(usage, stdout); return 0;
        default: fputs(usage, stderr); return 1;
        }
    }
    if (optind < argc || R < 1 || R > MAX_REPEATS || only_threads < 0 || only_threads > 2 || paper_points < 8) {
        fprintf(stderr, "ins_profile: --threads takes 1 or 2, --repeats 1 to %d, --paper-points 8 or more "
                        "(--help for usage)\n", MAX_REPEATS);
        return 1;
    }
    if (full) paper_points = 0;
    char load[64];
    load_average(load, sizeof load);
    time_t t = time(NULL);
    char date[64];
    strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", gmtime(&t));
    printf("# ins_profile, %s (load average %s at the start)\n\n", date, load);
    print_machine();
    double sg[3] = {0, sgemm_rate(1), sgemm_rate(2)};
    printf("- sgemm 1024^3 through OpenBLAS: %.1f GFLOP/s on 1 thread, %.1f on 2 (best of 3)\n", sg[1], sg[2]);
    print_kernels();
    printf("- %d repeats of each pass after a warm-up call; shares are of the pass's thread-seconds (wall time x "
           "threads); a part's time excludes the parts timed inside it\n",
           R);
    ins_preset presets[3] = {INS_PRESET_TINY, INS_PRESET_SMALL, INS_PRESET_PAPER};
    for (int pi = 0; pi < 3; pi++) {
        if (only_preset >= 0 ? (int)presets[pi] != only_preset : presets[pi] == INS_PRESET_TINY) continue;
        workload w;
        workload_init(&w, presets[pi], paper_points);
        for (int th = 1; th <= 2; th++) {
            if (only_threads && th != only_threads) continue;
            for (int k = 0; k < PASS_COUNT; k++) profile_pass(&w, (pass_kind)k, th, R, sg[1], sg[th]);
        }
        workload_free(&w);
    }
    return 0;
}
