/* gemm_bench: libins's small products (libins/small_gemm.c) against OpenBLAS's sgemm at the
 * shapes of the presets' layers, on one thread: the forward product out = bias + in w^T
 * (for OpenBLAS the bias rows copied, then sgemm adds the product, as ins_linear_forward
 * does) and both backward products (din += dout w, dw += dout^T in). Prints the machine and
 * a Markdown table: shape, product, ns a call for each (the best of R batches, each batch
 * at least 20 us of calls, the two alternating), their ratio, and the largest difference
 * between the two results (relative to the largest magnitude). Which of the two a layer
 * uses is use_small_gemm's rule in libins/layers.c. Usage: --help. */
#include <cblas.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_machine.h"
#include "ins_impl.h" /* INS_TILE */
#include "small_gemm.h"

static const char *usage =
    "usage: gemm_bench [--repeats R] [--rows N] [--shape N,IX,O[,LDW]]\n"
    "Times libins's small products against OpenBLAS sgemm on one thread at the presets'\n"
    "layer shapes (docs/DESIGN.md, \"The networks\") and prints a Markdown table.\n"
    "  --repeats R  timed batches a product, the best kept (default 200)\n"
    "  --rows N     only the shapes with N rows (default: all)\n"
    "  --shape ...  this shape instead of the presets' (N rows, IX inputs, O outputs, weight\n"
    "               rows LDW long, default IX)\n";

typedef struct {
    const char *layer;
    int n, ix, o, ldw;
} shape;

/* n rows (a tile's, INS_TILE, or a Broyden call's candidates), ix inputs, o outputs, the
 * weights' row length (the inputs and a per-call vector) */
static const shape shapes[] = {
    {"paper PIN map, first layer", INS_TILE, 120, 50, 240},
    {"paper PIN map, hidden", INS_TILE, 50, 50, 50},
    {"paper LBS first", INS_TILE, 3, 128, 3},
    {"paper LBS hidden", INS_TILE, 128, 128, 128},
    {"paper LBS last", INS_TILE, 128, 24, 128},
    {"paper LBS hidden, Broyden", 1024, 128, 128, 128},
    {"paper LBS hidden, Broyden", 3000, 128, 128, 128},
    {"paper occupancy first", INS_TILE, 3, 256, 3},
    {"paper occupancy hidden", INS_TILE, 256, 256, 256},
    {"paper bone encoder", 24, 120, 256, 120},
    {"small PIN map", INS_TILE, 32, 32, 64},
    {"small LBS first", INS_TILE, 3, 64, 3},
    {"small LBS hidden", INS_TILE, 64, 64, 64},
    {"small LBS last", INS_TILE, 64, 24, 64},
    {"small LBS hidden, Broyden", 645, 64, 64, 64},
    {"small occupancy hidden", INS_TILE, 128, 128, 128},
    {"odd widths", 130, 77, 45, 81},
    {"rows below a block", 5, 64, 64, 64},
    {"larger than libins's", 512, 512, 512, 512},
};

enum { FORWARD, BACKWARD_IN, BACKWARD_W, PRODUCTS };
static const char *product_names[PRODUCTS] = {"out = b + in w^T", "din += dout w",
                                              "dw += dout^T in"};

static float *random_array(size_t len, unsigned *seed)
{
    float *a = malloc(sizeof(float) * (len ? len : 1));
    if (!a) {
        fputs("gemm_bench: out of memory\n", stderr);
        exit(1);
    }
    for (size_t i = 0; i < len; i++) {
        *seed = *seed * 1103515245u + 12345u;
        a[i] = (float)((*seed >> 8) & 0xffff) / 32768.0f - 1;
    }
    return a;
}

typedef struct {
    const shape *s;
    const float *in, *w, *dout, *bias;
    float *c;
} operands;

static void run_blas(const operands *p, int product)
{
    const shape *s = p->s;
    if (product == FORWARD) { /* as ins_linear_forward did: the bias rows, then the product */
        for (int r = 0; r < s->n; r++)
            memcpy(p->c + (size_t)r * s->o, p->bias, sizeof(float) * s->o);
        cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, s->n, s->o, s->ix, 1, p->in, s->ix,
                    p->w, s->ldw, 1, p->c, s->o);
    } else if (product == BACKWARD_IN)
        cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, s->n, s->ix, s->o, 1, p->dout,
                    s->o, p->w, s->ldw, 1, p->c, s->ix);
    else
        cblas_sgemm(CblasRowMajor, CblasTrans, CblasNoTrans, s->o, s->ix, s->n, 1, p->dout, s->o,
                    p->in, s->ix, 1, p->c, s->ldw);
}

static void run_small(const operands *p, int product)
{
    const shape *s = p->s;
    if (product == FORWARD)
        ins_small_gemm_forward(p->c, p->in, p->w, p->bias, s->ldw, s->n, s->ix, s->o);
    else if (product == BACKWARD_IN)
        ins_small_gemm_backward_in(p->c, p->dout, p->w, s->ldw, s->n, s->ix, s->o);
    else ins_small_gemm_backward_w(p->c, p->dout, p->in, s->ldw, s->n, s->ix, s->o);
}

static size_t output_len(const shape *s, int product)
{
    return product == FORWARD ? (size_t)s->n * s->o
           : product == BACKWARD_IN ? (size_t)s->n * s->ix
                                    : (size_t)s->o * s->ldw;
}

/* Calls of `run` that take at least 20 us, found once. */
static int batch_calls(void (*run)(const operands *, int), const operands *p, int product)
{
    double t0 = bench_now();
    int calls = 0;
    do run(p, product), calls++;
    while (bench_now() - t0 < 20e-6);
    return calls;
}

/* ns a call of one batch; the output is zeroed first (its values grow over a batch, which
 * costs nothing: these operands make no denormals) */
static double time_batch(void (*run)(const operands *, int), const operands *p, int product,
                         int calls)
{
    memset(p->c, 0, sizeof(float) * output_len(p->s, product));
    double t = bench_now();
    for (int i = 0; i < calls; i++) run(p, product);
    return 1e9 * (bench_now() - t) / calls;
}

/* A quarter of a second of products first, so that the first row is not timed while the
 * core's clock is still rising. */
static void warm_up(void)
{
    shape s = {"warm-up", 128, 128, 128, 128};
    float *a = calloc(128 * 128, sizeof(float)), *b = calloc(128 * 128, sizeof(float));
    float *c = calloc(128 * 128, sizeof(float));
    if (!a || !b || !c) {
        fputs("gemm_bench: out of memory\n", stderr);
        exit(1);
    }
    operands p = {&s, a, b, a, b, c};
    for (double t0 = bench_now(); bench_now() - t0 < 0.25;)
        run_blas(&p, BACKWARD_IN), run_small(&p, BACKWARD_IN);
    free(a), free(b), free(c);
}

int main(int argc, char **argv)
{
    int repeats = 200, only_rows = 0;
    shape custom = {"given", 0, 0, 0, 0};
    static const struct option opts[] = {{"repeats", required_argument, NULL, 'r'},
                                         {"rows", required_argument, NULL, 'n'},
                                         {"shape", required_argument, NULL, 's'},
                                         {"help", no_argument, NULL, 'h'},
                                         {NULL, 0, NULL, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        char *end = NULL;
        switch (c) {
        case 'r': repeats = (int)strtol(optarg, &end, 10); break;
        case 'n': only_rows = (int)strtol(optarg, &end, 10); break;
        case 's': {
            int got = sscanf(optarg, "%d,%d,%d,%d", &custom.n, &custom.ix, &custom.o, &custom.ldw);
            if (got == 3) custom.ldw = custom.ix;
            if (got < 3 || custom.n < 1 || custom.ix < 1 || custom.o < 1 ||
                custom.ldw < custom.ix) {
                fprintf(stderr, "gemm_bench: --shape wants N,IX,O[,LDW] (positive, LDW >= IX), "
                                "not '%s'\n", optarg);
                return 1;
            }
            continue;
        }
        case 'h': fputs(usage, stdout); return 0;
        default: fputs(usage, stderr); return 1;
        }
        if (!end || *end || (c == 'r' && repeats < 1) || (c == 'n' && only_rows < 1)) {
            fprintf(stderr, "gemm_bench: --%s wants a positive integer, not '%s'\n",
                    c == 'r' ? "repeats" : "rows", optarg);
            return 1;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "gemm_bench: unexpected argument '%s' (--help for usage)\n", argv[optind]);
        return 1;
    }
    openblas_set_num_threads(1);
    const char *ct = getenv("OPENBLAS_CORETYPE");
    printf("- OPENBLAS_CORETYPE: %s; OpenBLAS: %s\n", ct && *ct ? ct : "unset",
           openblas_get_config());
    printf("- CPU AVX-512 (libins's x86-64-v4 clone): %s; AVX2+FMA (x86-64-v3): %s\n",
           __builtin_cpu_supports("avx512f") ? "yes" : "no",
           __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? "yes" : "no");
    printf("- one thread, best of %d batches of at least 20 us\n\n", repeats);
    printf("| layer | n x ix -> o (ldw) | product | OpenBLAS ns | small_gemm ns | OpenBLAS / "
           "small_gemm | GFLOP/s small_gemm | max rel. difference |\n");
    printf("|---|---|---|---:|---:|---:|---:|---:|\n");
    unsigned seed = 1;
    warm_up();
    size_t count = custom.n ? 1 : sizeof shapes / sizeof *shapes;
    for (size_t i = 0; i < count; i++) {
        const shape *s = custom.n ? &custom : &shapes[i];
        if (only_rows && s->n != only_rows) continue;
        float *in = random_array((size_t)s->n * s->ix, &seed);
        float *w = random_array((size_t)s->o * s->ldw, &seed);
        float *dout = random_array((size_t)s->n * s->o, &seed), *bias = random_array(s->o, &seed);
        size_t big = (size_t)s->n * s->o + (size_t)s->n * s->ix + (size_t)s->o * s->ldw;
        float *c1 = malloc(sizeof(float) * big), *c2 = malloc(sizeof(float) * big);
        if (!c1 || !c2) {
            fputs("gemm_bench: out of memory\n", stderr);
            return 1;
        }
        for (int p = 0; p < PRODUCTS; p++) {
            operands ob = {s, in, w, dout, bias, c1}, os = {s, in, w, dout, bias, c2};
            size_t len = output_len(s, p);
            memset(c1, 0, sizeof(float) * len), memset(c2, 0, sizeof(float) * len);
            run_blas(&ob, p), run_small(&os, p);
            double diff = 0, mag = 0;
            for (size_t k = 0; k < len; k++) {
                diff = fmax(diff, fabs((double)c1[k] - c2[k]));
                mag = fmax(mag, fabs((double)c1[k]));
            }
            /* batches of the two alternate, so that a change in the machine's load
               falls on both */
            int nb = batch_calls(run_blas, &ob, p), ns = batch_calls(run_small, &os, p);
            double tb = 1e30, ts = 1e30;
            for (int r = 0; r < repeats; r++) {
                tb = fmin(tb, time_batch(run_blas, &ob, p, nb));
                ts = fmin(ts, time_batch(run_small, &os, p, ns));
            }
            printf("| %s | %d x %d -> %d (%d) | %s | %.0f | %.0f | %.2f | %.1f | %.1e |\n",
                   s->layer, s->n, s->ix, s->o, s->ldw, product_names[p], tb, ts, tb / ts,
                   2.0 * s->n * s->ix * s->o / ts, mag > 0 ? diff / mag : diff);
            fflush(stdout);
        }
        free(in), free(w), free(dout), free(bias), free(c1), free(c2);
    }
    return 0;
}
