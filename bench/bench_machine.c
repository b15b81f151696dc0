/* The machine's own rates (bench_machine.h). */
#include "bench_machine.h"

#include <cblas.h>
#include <stdlib.h>
#include <time.h>

double bench_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

double bench_sgemm_rate(int threads, int min_calls, double seconds)
{
    const int N = 1024;
    openblas_set_num_threads(threads);
    float *a = malloc(sizeof(float) * N * N), *b = malloc(sizeof(float) * N * N);
    float *c = malloc(sizeof(float) * N * N);
    if (!a || !b || !c) abort();
    for (int i = 0; i < N * N; i++) a[i] = (float)(i % 7) * 0.1f, b[i] = (float)(i % 5) * 0.1f;
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, N, N, N, 1, a, N, b, N, 0, c, N);
    double best = 0, t_end = bench_now() + seconds;
    for (int calls = 0; calls < min_calls || bench_now() < t_end; calls++) {
        double t0 = bench_now();
        cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, N, N, N, 1, a, N, b, N, 0, c, N);
        double g = 2e-9 * N * N * (double)N / (bench_now() - t0);
        if (g > best) best = g;
    }
    free(a), free(b), free(c);
    return best;
}
