/* What the kernel tests (test_kernels, test_small_gemm) share: a seeded generator, random
 * arrays, a float sum's tolerance, and failures counted per case and reported once at its
 * end (Check writes a message to its parent for every assertion, too slow for one an
 * element). Each test sets rng_state in main. */
#ifndef INS_KERNEL_CHECK_H
#define INS_KERNEL_CHECK_H

#include <check.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

static uint64_t rng_state;

static double uniform(double lo, double hi)
{
    rng_state = rng_state * 6364136223846793005ULL + 1442695040888963407ULL;
    return lo + (hi - lo) * (double)(rng_state >> 11) / 9007199254740992.0;
}

static int uniform_int(int lo, int hi)
{
    int v = lo + (int)uniform(0, hi - lo + 1);
    return v > hi ? hi : v;
}

static float *random_array(size_t len)
{
    float *a = malloc(sizeof(float) * (len ? len : 1));
    ck_assert_ptr_nonnull(a);
    for (size_t i = 0; i < len; i++) a[i] = (float)uniform(-1, 1);
    return a;
}

static char first_failure[256];
static long failures;

static void fail_once(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void fail_once(const char *fmt, ...)
{
    if (failures++ == 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(first_failure, sizeof first_failure, fmt, ap);
        va_end(ap);
    }
}

static void assert_no_failures(void)
{
    ck_assert_msg(failures == 0, "%ld mismatches, the first: %s", failures, first_failure);
}

/* The reference of one element of a product: start + the sum over t < terms of
 * a[t * as] b[t * bs] in long double, each operand through `round` first where it is given;
 * *magnitude is the sum of the terms' magnitudes, the start's included (sum_tolerance's). */
static long double ref_dot(long double start, const float *a, ptrdiff_t as, const float *b,
                           ptrdiff_t bs, int terms, float (*round)(float), long double *magnitude)
{
    long double s = start, m = fabsl(start);
    for (int t = 0; t < terms; t++) {
        float x = a[t * as], y = b[t * bs];
        long double p = round ? (long double)round(x) * round(y) : (long double)x * y;
        s += p, m += fabsl(p);
    }
    *magnitude = m;
    return s;
}

/* What float sums of `terms` products can lose: (terms + 2) roundings of the sum of the
 * products' magnitudes, plus the start value's rounding. */
static long double sum_tolerance(long double magnitude, int terms)
{
    return (terms + 2) * (long double)FLT_EPSILON * magnitude + 1e-30L;
}

#endif
