/* libins's small products (libins/small_gemm.c) against long-double references: each of
 * the three (out = bias + in w^T, din += dout w, dw += dout^T in) at shapes across its
 * blocks' edges (rows 1-130 and past a block of rows, widths 1-256 and not multiples of 8
 * or 16, sums longer than a packed panel, weights with spare columns), and each element's
 * bits the same wherever it sits in the product (what the same bits for any thread count
 * rest on). */
#include <check.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ins_test.h"
#include "kernel_check.h"
#include "small_gemm.h"

static float *copy_array(const float *a, size_t len)
{
    float *c = malloc(sizeof(float) * (len ? len : 1));
    ck_assert_ptr_nonnull(c);
    memcpy(c, a, sizeof(float) * len);
    return c;
}

/* As test_kernels: within (terms + 2) roundings of the sum of the magnitudes. */
static void check_sum(float got, long double want, long double magnitude, int terms,
                      const char *what, int n, int ix, int o, int i, int j)
{
    long double tol = sum_tolerance(magnitude, terms);
    if (!(fabsl((long double)got - want) <= tol))
        fail_once("%s[%d][%d] at n %d ix %d o %d: %.9g, want %.9Lg (tol %.3Lg)", what, i, j, n,
                  ix, o, got, want, tol);
}

/* One shape through all three products, each against its reference. */
static void check_shape(int n, int ix, int o, int ldw, int with_bias)
{
    float *in = random_array((size_t)n * ix), *w = random_array((size_t)o * ldw);
    float *bias = with_bias ? random_array(o) : NULL, *out = random_array((size_t)n * o);
    float *dout = random_array((size_t)n * o), *din = random_array((size_t)n * ix);
    float *dw = random_array((size_t)o * ldw);
    float *din0 = copy_array(din, (size_t)n * ix), *dw0 = copy_array(dw, (size_t)o * ldw);

    ins_small_gemm_forward(out, in, w, bias, ldw, n, ix, o);
    ins_small_gemm_backward_in(din, dout, w, ldw, n, ix, o);
    ins_small_gemm_backward_w(dw, dout, in, ldw, n, ix, o);

    long double s, m;
    for (int r = 0; r < n; r++)
        for (int j = 0; j < o; j++) {
            s = ref_dot(bias ? bias[j] : 0, in + (size_t)r * ix, 1, w + (size_t)j * ldw, 1, ix,
                        NULL, &m);
            check_sum(out[(size_t)r * o + j], s, m, ix, "out", n, ix, o, r, j);
        }
    for (int r = 0; r < n; r++)
        for (int k = 0; k < ix; k++) {
            s = ref_dot(din0[(size_t)r * ix + k], dout + (size_t)r * o, 1, w + k, ldw, o, NULL, &m);
            check_sum(din[(size_t)r * ix + k], s, m, o, "din", n, ix, o, r, k);
        }
    for (int j = 0; j < o; j++)
        for (int k = 0; k < ldw; k++) {
            size_t at = (size_t)j * ldw + k;
            if (k >= ix) { /* a per-call vector's columns are not the product's */
                if (dw[at] != dw0[at]) fail_once("dw[%d][%d] past ix %d changed", j, k, ix);
                continue;
            }
            s = ref_dot(dw0[at], dout + j, o, in + k, ix, n, NULL, &m);
            check_sum(dw[at], s, m, n, "dw", n, ix, o, j, k);
        }
    free(in), free(w), free(bias), free(out), free(dout), free(din), free(dw);
    free(din0), free(dw0);
}

/* Random shapes: rows 1-130, widths 1-256, a third with spare weight columns. */
START_TEST(random_shapes)
{
    int cases = ins_test_repeats(150, 25);
    for (int c = 0; c < cases; c++) {
        int n = uniform_int(1, 130), ix = uniform_int(1, 256), o = uniform_int(1, 256);
        check_shape(n, ix, o, ix + (c % 3 == 0 ? uniform_int(1, 9) : 0), c % 2);
    }
    assert_no_failures();
}
END_TEST

/* Every width 1-33 on both sides (each column and row position of a block and its edge),
 * rows 1-13, and 128 and 130 (either side of DIRECT_ROWS, where the weights stop being read
 * in place). */
START_TEST(block_edges)
{
    static const int rows[] = {1, 2, 5, 6, 7, 11, 12, 13, 128, 130};
    for (int ix = 1; ix <= 33; ix++)
        for (int o = 1; o <= 33; o++) {
            int n = rows[(ix * 7 + o) % (int)(sizeof rows / sizeof *rows)];
            check_shape(n, ix, o, ix + (o % 4 == 0), (ix + o) % 2);
        }
    assert_no_failures();
}
END_TEST

/* Sums longer than a packed panel (256), widths 255-257, and more rows than the products
 * read their weights in place for (128), so both ways of reading them run. */
START_TEST(long_sums_and_wide)
{
    check_shape(600, 70, 37, 70, 1);  /* dw sums 600 rows */
    check_shape(3, 300, 45, 301, 1);  /* out sums 300 inputs */
    check_shape(9, 17, 513, 17, 0);   /* din sums 513 outputs */
    check_shape(129, 256, 256, 256, 1);
    check_shape(300, 255, 257, 260, 0);
    check_shape(1000, 64, 24, 64, 1);
    assert_no_failures();
}
END_TEST

/* Zero-sized sides: out is the bias (or zero) with no inputs, and nothing else is touched. */
START_TEST(empty_sides)
{
    float in[4] = {1, 2, 3, 4}, w[6] = {1, 1, 1, 1, 1, 1}, bias[3] = {0.5f, -1, 2};
    float out[6] = {9, 9, 9, 9, 9, 9};
    ins_small_gemm_forward(out, in, w, bias, 2, 2, 0, 3);
    for (int i = 0; i < 6; i++) ck_assert_float_eq(out[i], bias[i % 3]);
    ins_small_gemm_forward(out, in, w, NULL, 2, 2, 0, 3);
    for (int i = 0; i < 6; i++) ck_assert_float_eq(out[i], 0);
    float din[4] = {7, 7, 7, 7}, dw[6] = {5, 5, 5, 5, 5, 5};
    ins_small_gemm_backward_in(din, out, w, 2, 2, 2, 0);
    ins_small_gemm_backward_w(dw, out, in, 2, 0, 2, 3);
    for (int i = 0; i < 4; i++) ck_assert_float_eq(din[i], 7);
    for (int i = 0; i < 6; i++) ck_assert_float_eq(dw[i], 5);
}
END_TEST

/* An element of a 130 x 77 -> 45 product (every block kind and edge) against the same
 * element computed alone (a 1 x 1 product of its own row and column): the same bits. */
START_TEST(position_free)
{
    const int n = 130, ix = 77, o = 45, ldw = 80;
    float *in = random_array((size_t)n * ix), *w = random_array((size_t)o * ldw);
    float *bias = random_array(o), *dout = random_array((size_t)n * o);
    float *out = random_array((size_t)n * o), *din = calloc((size_t)n * ix, sizeof(float));
    float *dw = calloc((size_t)o * ldw, sizeof(float));
    float *wt = malloc(sizeof(float) * o), *inc = malloc(sizeof(float) * n);
    float *doutc = malloc(sizeof(float) * n);
    ck_assert(din && dw && wt && inc && doutc);
    ins_small_gemm_forward(out, in, w, bias, ldw, n, ix, o);
    ins_small_gemm_backward_in(din, dout, w, ldw, n, ix, o);
    ins_small_gemm_backward_w(dw, dout, in, ldw, n, ix, o);
    for (int r = 0; r < n; r += 3)
        for (int j = 0; j < o; j++) {
            float one;
            ins_small_gemm_forward(&one, in + (size_t)r * ix, w + (size_t)j * ldw, bias + j, ldw,
                                   1, ix, 1);
            if (one != out[(size_t)r * o + j])
                fail_once("out[%d][%d]: %a alone, %a in the product", r, j, one,
                          out[(size_t)r * o + j]);
        }
    for (int k = 0; k < ix; k++) {
        for (int j = 0; j < o; j++) wt[j] = w[(size_t)j * ldw + k];
        for (int r = 0; r < n; r += 5) { /* din[r][k] = dout[r] . w[:, k] */
            float one = 0;
            ins_small_gemm_backward_in(&one, dout + (size_t)r * o, wt, 1, 1, 1, o);
            if (one != din[(size_t)r * ix + k])
                fail_once("din[%d][%d]: %a alone, %a in the product", r, k, one,
                          din[(size_t)r * ix + k]);
        }
        for (int r = 0; r < n; r++) inc[r] = in[(size_t)r * ix + k];
        for (int j = 0; j < o; j += 2) { /* dw[j][k] = dout[:, j] . in[:, k] */
            for (int r = 0; r < n; r++) doutc[r] = dout[(size_t)r * o + j];
            float one = 0;
            ins_small_gemm_backward_w(&one, doutc, inc, 1, n, 1, 1);
            if (one != dw[(size_t)j * ldw + k])
                fail_once("dw[%d][%d]: %a alone, %a in the product", j, k, one,
                          dw[(size_t)j * ldw + k]);
        }
    }
    free(in), free(w), free(bias), free(dout), free(out), free(din), free(dw);
    free(wt), free(inc), free(doutc);
    assert_no_failures();
}
END_TEST

int main(void)
{
    rng_state = 2718;
    Suite *s = suite_create("small_gemm");
    TCase *tc = tcase_create("float");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, random_shapes);
    tcase_add_test(tc, block_edges);
    tcase_add_test(tc, long_sums_and_wide);
    tcase_add_test(tc, empty_sides);
    tcase_add_test(tc, position_free);
    suite_add_tcase(s, tc);
    return ins_test_run_suite(s);
}
