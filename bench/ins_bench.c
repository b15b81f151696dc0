/* Throughput of the libins passes against the machine's limit and against PyTorch: one
 * markdown table of points per second for the query pass, the repose pass and a training
 * step, for presets and thread counts, each pass's GFLOP/s as a fraction of the same run's
 * sgemm rate at that thread count, and the PyTorch reference (bench/torch_bench.py, the
 * fast variant of bench/torch_fast.py) on the same checkpoint and inputs, with the C/PyTorch
 * ratio per pass and the largest differences between their outputs. At T > 1 threads
 * PyTorch runs twice, as one process of T threads and as T processes of one thread on
 * parts of the points (its threads do not scale on these layers; processes do), and the
 * ratio to the faster of the two is the one to read. The header says what
 * the CPU reports at run time, OpenBLAS's build and the load average. */
#define _DEFAULT_SOURCE /* getloadavg */
#include <cblas.h>
#include <cpuid.h>
#include <errno.h>
#include <getopt.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "bench_machine.h"
#include "bench_model.h"
#include "profile.h"

#define BONES BENCH_BONES
#define MAX_THREADS 64
#define AGREE_ABS 1e-3 /* logits, reposed points: largest absolute difference */
#define AGREE_REL 1e-3 /* loss, gradient norm: relative difference */

typedef struct {
    double query_pps, iters, valid_rate, repose_pps, train_pps;
    /* floating-point operations per point of each pass (libins's GEMM counter) */
    double query_fpp, repose_fpp, train_fpp;
    /* PyTorch only: its outputs against C's (NAN when not compared) */
    double d_logit, d_repose, d_loss, d_gnorm, validity_differs;
    int n;
} row;

typedef struct {
    int quick, torch, variants, repeats, points;
    double seconds;
    const char *python;
} bench_opts;

/* ---- the machine ---------------------------------------------------------------------- */

static void cpu_model(char *out, size_t size)
{
    snprintf(out, size, "unknown");
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (!f) return;
    char line[512];
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, "model name", 10)) {
            char *c = strchr(line, ':');
            if (c) {
                c += 1 + (c[1] == ' ');
                c[strcspn(c, "\n")] = 0;
                snprintf(out, size, "%s", c);
            }
            break;
        }
    fclose(f);
}

/* The features the CPU reports through cpuid now (not what the compiler targeted). */
static void cpu_features(char *out, size_t size)
{
    unsigned a, b, c, d, b7 = 0, c7 = 0, d7 = 0, a71 = 0;
    unsigned c1 = __get_cpuid(1, &a, &b, &c, &d) ? c : 0;
    if (__get_cpuid_count(7, 0, &a, &b, &c, &d)) b7 = b, c7 = c, d7 = d;
    if (__get_cpuid_count(7, 1, &a, &b, &c, &d)) a71 = a;
    struct { const char *name; int on; } f[] = {
        {"avx2", (b7 >> 5) & 1},         {"fma", (c1 >> 12) & 1},
        {"avx512f", (b7 >> 16) & 1},     {"avx512bw", (b7 >> 30) & 1},
        {"avx512vl", (b7 >> 31) & 1},    {"avx512_vnni", (c7 >> 11) & 1},
        {"avx512_bf16", (a71 >> 5) & 1}, {"amx_tile", (d7 >> 24) & 1},
        {"amx_bf16", (d7 >> 22) & 1},    {"amx_int8", (d7 >> 25) & 1},
    };
    size_t used = 0;
    out[0] = 0;
    for (size_t i = 0; i < sizeof f / sizeof f[0]; i++)
        used += snprintf(out + used, used < size ? size - used : 0, "%s%s%s", i ? " " : "",
                         f[i].on ? "" : "-", f[i].name);
}

static void print_load(const char *when)
{
    double l[3];
    if (getloadavg(l, 3) == 3) printf("- load average at %s: %.2f %.2f %.2f\n", when, l[0], l[1], l[2]);
}

static void print_header(void)
{
    char model[256], feats[512], date[64];
    time_t t = time(NULL);
    strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", gmtime(&t));
    cpu_model(model, sizeof model);
    cpu_features(feats, sizeof feats);
    const char *core = getenv("OPENBLAS_CORETYPE");
    printf("- date: %s\n- CPU: %s (%d logical CPUs online)\n", date, model, omp_get_num_procs());
    printf("- CPU features (cpuid at run time; '-' absent): %s\n", feats);
    printf("- OpenBLAS: %s; core %s; OPENBLAS_CORETYPE %s\n", openblas_get_config(),
           openblas_get_corename(), core ? core : "not set");
    /* OpenMP's wait policy is read once at start (libgomp), and PyTorch inherits it */
    const char *wait = getenv("OMP_WAIT_POLICY");
    printf("- OMP_WAIT_POLICY (this process and PyTorch's): %s\n", wait ? wait : "not set");
    print_load("start");
}

/* OpenBLAS sgemm on 1024^3 at the given thread count: GFLOP/s, best of a few. */
/* ---- the C passes --------------------------------------------------------------------- */

/* Inputs for PyTorch: float32 bones [2,J,3,4], deformed [n,3], canonical [n,3], labels [n]. */
static FILE *open_out(const char *path)
{
    FILE *f = fopen(path, "wb");
    if (!f) {
        fprintf(stderr, "ins_bench: cannot write %s: %s\n", path, strerror(errno));
        exit(1);
    }
    return f;
}

static void close_out(FILE *f, const char *path)
{
    if (ferror(f) | fclose(f)) {
        fprintf(stderr, "ins_bench: cannot write %s\n", path);
        exit(1);
    }
}

static void save_inputs(const char *path, ins_real (*bones)[BONES][12], const ins_real *xd,
                        const ins_real *xc, const ins_real *labels, int n)
{
    FILE *f = open_out(path);
    fwrite(bones, sizeof(ins_real), 2 * BONES * 12, f);
    fwrite(xd, sizeof(ins_real), 3 * (size_t)n, f);
    fwrite(xc, sizeof(ins_real), 3 * (size_t)n, f);
    fwrite(labels, sizeof(ins_real), (size_t)n, f);
    close_out(f, path);
}

/* C's outputs for PyTorch to compare with: logits [n], reposed [n,3], loss, gradient norm. */
static void save_outputs(const char *path, const ins_real *logit, const ins_real *xd_out, int n,
                         double loss, double gnorm)
{
    FILE *f = open_out(path);
    fwrite(logit, sizeof(ins_real), (size_t)n, f);
    fwrite(xd_out, sizeof(ins_real), 3 * (size_t)n, f);
    float tail[2] = {(float)loss, (float)gnorm};
    fwrite(tail, sizeof(float), 2, f);
    close_out(f, path);
}

/* Floating-point operations libins's GEMM counter saw in the calls since the last reset. */
static double counted_flops(void)
{
    ins_prof_entry e[INS_PROF_PARTS];
    ins_prof_read(e);
    double macs = 0;
    for (int p = 0; p < INS_PROF_PARTS; p++) macs += e[p].macs;
    return 2 * macs;
}

/* Runs body until min_time has passed, repeats times; out: calls per second of the fastest
 * call (on a shared machine the fastest call is the one least disturbed by the others). */
#define BEST_RATE(out, repeats, min_time, body)                                              \
    do {                                                                                     \
        double best_ = 1e30;                                                                 \
        for (int rep_ = 0; rep_ < (repeats); rep_++) {                                       \
            double t0_ = bench_now(), t_;                                                \
            do {                                                                             \
                double c_ = bench_now();                                                 \
                body;                                                                        \
                t_ = bench_now();                                                        \
                if (t_ - c_ < best_) best_ = t_ - c_;                                        \
            } while (t_ - t0_ < (min_time));                                                 \
        }                                                                                    \
        out = 1 / best_;                                                                     \
    } while (0)

static row measure(ins_preset p, int threads, const bench_opts *o, const char *save_dir)
{
    omp_set_num_threads(threads);
    openblas_set_num_threads(1); /* libins calls BLAS inside its own parallel tiles */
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
    /* enough points that PyTorch's per-operator costs are spread thin (its training step
       gains 1.2-1.5x from 512 -> 4096 paper and 2048 -> 8192 small, libins nothing): 8192 is
       the small recipe's batch; the paper recipe's 60000 would take a minute a PyTorch step */
    int n = o->points ? o->points : p == INS_PRESET_PAPER ? 4096 : 8192;
    if (o->quick && !o->points) n /= 4;
    ins_real *xc = malloc(sizeof(ins_real) * 3 * n), *xd = malloc(sizeof(ins_real) * 3 * n);
    ins_real *xd_out = malloc(sizeof(ins_real) * 3 * n);
    ins_real *logit = malloc(sizeof(ins_real) * n), *labels = malloc(sizeof(ins_real) * n);
    /* half the query points on the body (reposed canonical points), half anywhere */
    for (int i = 0; i < 3 * n; i++) xc[i] = (ins_real)(ins_rng_uniform(&r) - 0.5);
    ins_repose(m, &pose, xc, n / 2, xd);
    for (int i = 3 * (n / 2); i < 3 * n; i++) xd[i] = (ins_real)(ins_rng_uniform(&r) - 0.5);
    for (int i = 0; i < n; i++) labels[i] = ins_rng_uniform(&r) < 0.5;
    row out = {0};
    out.n = n;
    double min_time = o->seconds;
    int init[INS_MAX_BONES];
    for (int k = 0; k < cfg.train_init_bones; k++) init[k] = k * BONES / cfg.train_init_bones;
    ins_query_opts to = {.init_bones = init, .n_init = cfg.train_init_bones, .combine = INS_COMBINE_BLEND};

    /* one untimed call of each pass with the flop counter on (the same bits either way) */
    ins_query_stats st = {0};
    ins_query_out qo = {.logit = logit};
    ins_prof_enable(1);
    ins_prof_reset();
    ins_query(m, &pose, xd, n, NULL, &qo, &st);
    out.query_fpp = counted_flops() / n;
    ins_prof_reset();
    ins_repose(m, &pose, xc, n, xd_out);
    out.repose_fpp = counted_flops() / n;
    ins_prof_reset();
    double loss, gnorm = 0;
    ins_model_zero_grad(m);
    ins_loss_backward(m, 2, &bones[0][0][0], xd, labels, n / 2, &to, &loss, NULL);
    out.train_fpp = counted_flops() / (2 * (n / 2));
    ins_prof_enable(0);
    out.iters = (double)st.iterations / st.candidates;
    out.valid_rate = (double)st.valid / st.candidates;
    if (save_dir) {
        char path[512];
        snprintf(path, sizeof path, "%s/%s.safetensors", save_dir, ins_preset_name(p));
        if (ins_checkpoint_save(m, path)) {
            fprintf(stderr, "ins_bench: %s\n", ins_last_error());
            exit(1);
        }
        snprintf(path, sizeof path, "%s/%s.f32", save_dir, ins_preset_name(p));
        save_inputs(path, bones, xd, xc, labels, n);
        /* the first step's gradient norm before clipping, as ins_adam_step takes it */
        const ins_real *g = ins_model_grads(m);
        double ss = 0;
        for (size_t i = 0; i < ins_model_num_params(m); i++) ss += (double)g[i] * g[i];
        gnorm = sqrt(ss);
        snprintf(path, sizeof path, "%s/%s.c.f32", save_dir, ins_preset_name(p));
        save_outputs(path, logit, xd_out, n, loss, gnorm);
    }

    double calls;
    BEST_RATE(calls, o->repeats, min_time, {
        ins_query_out q = {.logit = logit};
        ins_query(m, &pose, xd, n, NULL, &q, NULL);
    });
    out.query_pps = calls * n;
    BEST_RATE(calls, o->repeats, min_time, ins_repose(m, &pose, xc, n, xd_out));
    out.repose_pps = calls * n;
    /* a training step: 2 frames, the training subset of init bones, then Adam */
    BEST_RATE(calls, o->repeats, min_time, {
        ins_model_zero_grad(m);
        ins_loss_backward(m, 2, &bones[0][0][0], xd, labels, n / 2, &to, &loss, NULL);
        ins_adam_step(m, NULL);
    });
    out.train_pps = calls * 2 * (n / 2);
    ins_pose_free(&pose);
    free(xc), free(xd), free(xd_out), free(logit), free(labels);
    ins_model_free(m);
    return out;
}

/* ---- PyTorch -------------------------------------------------------------------------- */

/* The PyTorch reference on the inputs saved for preset p (torch_bench.py's CSV line); 0 on
 * failure. Its flop counts are C's: the same functions on the same inputs. */
static int torch_row(row *out, const row *c, const bench_opts *o, const char *dir, ins_preset p,
                     int threads, int processes)
{
    char cmd[2048];
    const char *name = ins_preset_name(p);
    snprintf(cmd, sizeof cmd,
             "%s %s/torch_bench.py %s/%s.safetensors %s/%s.f32 %d %d %g --repeats %d --processes %d "
             "--check %s/%s.c.f32%s",
             o->python, INS_BENCH_DIR, dir, name, dir, name, c->n, threads, o->seconds, o->repeats,
             processes, dir, name, o->variants && processes == 1 ? " --variants 5" : "");
    fflush(stdout);
    FILE *f = popen(cmd, "r");
    if (!f) return 0;
    row r = *c;
    int ok = fscanf(f, "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &r.query_pps, &r.valid_rate,
                    &r.repose_pps, &r.train_pps, &r.iters, &r.d_logit, &r.d_repose, &r.d_loss,
                    &r.d_gnorm, &r.validity_differs) == 10;
    ok = pclose(f) == 0 && ok;
    *out = r;
    return ok;
}

/* ---- the table ------------------------------------------------------------------------ */

static void pass_cells(char *buf, size_t size, double pps, double fpp, double sgemm)
{
    double g = 1e-9 * pps * fpp;
    snprintf(buf, size, "%.0f | %.1f | %.0f%%", pps, g, 100 * g / sgemm);
}

static void print_row(const char *impl, ins_preset p, int t, const row *r, double sgemm)
{
    char q[96], rp[96], tr[96];
    pass_cells(q, sizeof q, r->query_pps, r->query_fpp, sgemm);
    pass_cells(rp, sizeof rp, r->repose_pps, r->repose_fpp, sgemm);
    pass_cells(tr, sizeof tr, r->train_pps, r->train_fpp, sgemm);
    printf("| %s | %s | %d | %.0f | %s | %s | %s | %.2f | %.1f%% |\n", impl, ins_preset_name(p),
           t, sgemm, q, rp, tr, r->iters, 100 * r->valid_rate);
    fflush(stdout);
}

static void print_ratio(const char *what, ins_preset p, int t, const row *c, const row *py)
{
    printf("| %s | %s | %d | | %.2fx | | | %.2fx | | | %.2fx | | | |\n", what, ins_preset_name(p), t,
           c->query_pps / py->query_pps, c->repose_pps / py->repose_pps,
           c->train_pps / py->train_pps);
}

/* Per pass, the faster of two PyTorch rows. */
static row fastest(const row *a, const row *b)
{
    row r = *a;
    if (b->query_pps > r.query_pps) r.query_pps = b->query_pps;
    if (b->repose_pps > r.repose_pps) r.repose_pps = b->repose_pps;
    if (b->train_pps > r.train_pps) r.train_pps = b->train_pps;
    return r;
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: ins_bench [--quick] [--no-torch] [--python PATH] [--preset small|paper]...\n"
            "                 [--threads N]... [--seconds S] [--repeats R] [--torch-variants]\n"
            "                 [--points N] [--keep DIR]\n"
            "  --quick           a quarter of the points (unless --points), 0.3 s per measurement\n"
            "  --points N        points a pass (default 8192 small, 4096 paper; a multiple of 4)\n"
            "  --no-torch        C only\n"
            "  --python PATH     the Python with torch (default /usr/bin/python3)\n"
            "  --preset P        small or paper (repeatable; default both)\n"
            "  --threads N       thread count (repeatable; default 1 and 2)\n"
            "  --seconds S       minimum time of one measurement (default 1)\n"
            "  --repeats R       measurements per pass, the best kept (default 1)\n"
            "  --torch-variants  also time every PyTorch variant (lines '# variant ...' on stderr)\n"
            "  --keep DIR        write the checkpoints, inputs and C outputs for torch_bench.py\n"
            "                    in DIR (an existing directory) and keep them\n");
}

int main(int argc, char **argv)
{
    bench_opts o = {.torch = 1, .repeats = 1, .seconds = -1, .python = "/usr/bin/python3"};
    int presets[INS_PRESET_COUNT], n_presets = 0, threads[MAX_THREADS], n_threads = 0;
    static const struct option longopts[] = {
        {"quick", no_argument, 0, 'q'},        {"no-torch", no_argument, 0, 'n'},
        {"python", required_argument, 0, 'p'}, {"preset", required_argument, 0, 'P'},
        {"threads", required_argument, 0, 't'}, {"seconds", required_argument, 0, 's'},
        {"repeats", required_argument, 0, 'r'}, {"torch-variants", no_argument, 0, 'v'},
        {"keep", required_argument, 0, 'k'},   {"points", required_argument, 0, 'N'},
        {"help", no_argument, 0, 'h'},
        {0, 0, 0, 0}};
    const char *keep = NULL;
    int ch;
    while ((ch = getopt_long(argc, argv, "", longopts, NULL)) != -1) {
        char *end;
        switch (ch) {
        case 'q': o.quick = 1; break;
        case 'n': o.torch = 0; break;
        case 'p': o.python = optarg; break;
        case 'v': o.variants = 1; break;
        case 'k': keep = optarg; break;
        case 'P': {
            ins_preset p;
            if (ins_preset_parse(optarg, &p) || p == INS_PRESET_TINY) {
                fprintf(stderr, "ins_bench: preset '%s': small or paper\n", optarg);
                return 1;
            }
            if (n_presets < INS_PRESET_COUNT) presets[n_presets++] = p;
            break;
        }
        case 't': {
            long t = strtol(optarg, &end, 10);
            if (*end || t < 1 || t > MAX_THREADS || n_threads == MAX_THREADS) {
                fprintf(stderr, "ins_bench: --threads '%s': a count from 1 to %d\n", optarg, MAX_THREADS);
                return 1;
            }
            threads[n_threads++] = (int)t;
            break;
        }
        case 's':
            o.seconds = strtod(optarg, &end);
            if (*end || !(o.seconds > 0)) {
                fprintf(stderr, "ins_bench: --seconds '%s': a positive number\n", optarg);
                return 1;
            }
            break;
        case 'N': {
            long n = strtol(optarg, &end, 10);
            if (*end || n < 4 || n > 1000000 || n % 4) {
                fprintf(stderr, "ins_bench: --points '%s': a multiple of 4 from 4 to 1000000\n", optarg);
                return 1;
            }
            o.points = (int)n;
            break;
        }
        case 'r': {
            long r = strtol(optarg, &end, 10);
            if (*end || r < 1 || r > 100) {
                fprintf(stderr, "ins_bench: --repeats '%s': a count from 1 to 100\n", optarg);
                return 1;
            }
            o.repeats = (int)r;
            break;
        }
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 1;
        }
    }
    if (optind < argc) {
        usage(stderr);
        return 1;
    }
    struct stat kst;
    if (keep && (stat(keep, &kst) || !S_ISDIR(kst.st_mode))) {
        fprintf(stderr, "ins_bench: --keep %s: not a directory\n", keep);
        return 1;
    }
    if (o.seconds < 0) o.seconds = o.quick ? 0.3 : 1.0;
    if (!n_presets) presets[n_presets++] = INS_PRESET_SMALL, presets[n_presets++] = INS_PRESET_PAPER;
    if (!n_threads) threads[n_threads++] = 1, threads[n_threads++] = 2;
    char dir[512] = "/tmp/ins_bench_XXXXXX";
    if (keep) snprintf(dir, sizeof dir, "%s", keep);
    else if (o.torch && !mkdtemp(dir)) {
        perror("ins_bench: mkdtemp");
        return 1;
    }
    print_header();
    double sgemm[MAX_THREADS];
    for (int i = 0; i < n_threads; i++) {
        omp_set_num_threads(threads[i]);
        sgemm[i] = bench_sgemm_rate(threads[i], 1, o.quick ? 0.3 : 1.0);
        printf("- sgemm 1024^3, %d thread%s: %.1f GFLOP/s\n", threads[i], threads[i] > 1 ? "s" : "",
               sgemm[i]);
    }
    printf("\n%d bones. Points per second; GFLOP/s from libins's GEMM flop count per point of each "
           "pass (the PyTorch rows' too: the same functions on the same inputs, equal roots merged "
           "alike) and its share of "
           "the sgemm rate at the row's thread count. Query: all bones as inits, maximum over "
           "candidates. Training step: 2 frames, the preset's training inits, SNARF's blend, "
           "implicit backward, Adam.\n\n", BONES);
    printf("| impl | preset | threads | sgemm GFLOP/s | query pts/s | GFLOP/s | %% sgemm | repose pts/s "
           "| GFLOP/s | %% sgemm | train pts/s | GFLOP/s | %% sgemm | Broyden iters | valid roots |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    char checks[2 * INS_PRESET_COUNT * MAX_THREADS][256];
    int n_checks = 0, disagree = 0, failed = 0;
    for (int pi = 0; pi < n_presets; pi++)
        for (int ti = 0; ti < n_threads; ti++) {
            ins_preset p = (ins_preset)presets[pi];
            int t = threads[ti];
            row r = measure(p, t, &o, (o.torch || keep) && ti == 0 ? dir : NULL);
            print_row("C (libins)", p, t, &r, sgemm[ti]);
            if (!o.torch) continue;
            /* PyTorch as one process of t threads and, where its threads do not scale, as t
               processes of one thread each on parts of the points (torch_bench.py --processes) */
            row best = {0};
            int layouts = t > 1 && r.n % (2 * t) == 0 ? 2 : 1, got = 0;
            for (int li = 0; li < layouts; li++) {
                int procs = li ? t : 1, per = li ? 1 : t;
                char impl[96], label[64];
                snprintf(label, sizeof label, li ? "%d processes" : "%d thread%s", t, t > 1 ? "s" : "");
                snprintf(impl, sizeof impl, "PyTorch (torch_fast, %s)", label);
                row tr;
                if (!torch_row(&tr, &r, &o, dir, p, per, procs)) {
                    printf("| PyTorch (%s) | %s | %d | failed to run (%s with torch?) |\n", label,
                           ins_preset_name(p), t, o.python);
                    failed++;
                    continue;
                }
                print_row(impl, p, t, &tr, sgemm[ti]);
                char what[96];
                snprintf(what, sizeof what, "C / PyTorch (%s)", label);
                print_ratio(what, p, t, &r, &tr);
                best = got++ ? fastest(&best, &tr) : tr;
                /* float32 on both sides: a few 1e-6 is rounding; 1e-3 would be another function */
                int agree = tr.d_logit < AGREE_ABS && tr.d_repose < AGREE_ABS &&
                            tr.d_loss < AGREE_REL && tr.d_gnorm < AGREE_REL &&
                            tr.validity_differs <= 0.01 * r.n;
                disagree += !agree;
                snprintf(checks[n_checks++], sizeof checks[0],
                         "| %s | %s | %.2g | %.0f | %.2g | %.2g | %.2g | %s |", ins_preset_name(p), label,
                         tr.d_logit, tr.validity_differs, tr.d_repose, tr.d_loss, tr.d_gnorm,
                         agree ? "yes" : "NO");
            }
            if (got == 2) print_ratio("**C / fastest PyTorch**", p, t, &r, &best);
        }
    if (n_checks) {
        printf("\nPyTorch's outputs against C's (query logits, points whose has-a-root differs, "
               "reposed points; first training step's loss and gradient norm before clipping):\n\n"
               "| preset | PyTorch | max abs logit diff | no-root differs | max abs repose diff "
               "| loss rel diff | grad norm rel diff | agree |\n|---|---|---|---|---|---|---|---|\n");
        for (int i = 0; i < n_checks; i++) printf("%s\n", checks[i]);
    }
    printf("\n");
    print_load("end");
    if (disagree)
        fprintf(stderr, "ins_bench: PyTorch's outputs differ from C's beyond %g (absolute) or %g "
                        "(relative) in %d rows\n", AGREE_ABS, AGREE_REL, disagree);
    if (failed) fprintf(stderr, "ins_bench: the PyTorch reference failed to run in %d rows\n", failed);
    if (o.torch && !keep) {
        char cmd[600];
        snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
        if (system(cmd) != 0) fprintf(stderr, "ins_bench: could not remove %s\n", dir);
    }
    return disagree || failed ? 1 : 0;
}
