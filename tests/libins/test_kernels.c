/* The float build's layer kernels against references computed in long double: the linear
 * layer's three products at random narrow and near-narrow shapes (which narrow_linear.c
 * takes instead of BLAS), Softplus and its derivative over a wide range of inputs, across
 * its thresholds, to a few ulp, and the sine, its derivative and the softmax, whose exp, sin
 * and cos are libins's own inline ones (vector_math.h). */
#include <check.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "bf16_emulation.h"
#include "ins_impl.h"
#include "ins_test.h"
#include "kernel_check.h"

/* |got - want| within sum_tolerance. */
static void check_sum(float got, long double want, long double magnitude, int terms,
                      const char *what, int i)
{
    long double tol = sum_tolerance(magnitude, terms);
    if (!(fabsl((long double)got - want) <= tol))
        fail_once("%s[%d]: %.9g, want %.9Lg (tol %.3Lg)", what, i, got, want, tol);
}

/* One shape: out = bias + in w^T, din += dout w, dw += dout^T in, db += column sums. */
static void check_linear_shape(int n, int ix, int o, int ldw)
{
    float *in = random_array((size_t)n * ix), *w = random_array((size_t)o * ldw);
    float *b = random_array(o), *out = random_array((size_t)n * o);
    float *dout = random_array((size_t)n * o), *din = random_array((size_t)n * ix);
    float *dw = random_array((size_t)o * ldw), *db = random_array(o);
    float *din0 = malloc(sizeof(float) * ((size_t)n * ix + 1));
    float *dw0 = malloc(sizeof(float) * ((size_t)o * ldw + 1));
    float *db0 = malloc(sizeof(float) * (o + 1));
    memcpy(din0, din, sizeof(float) * n * ix);
    memcpy(dw0, dw, sizeof(float) * o * ldw);
    memcpy(db0, db, sizeof(float) * o);

    ins_linear_forward(out, in, w, ldw, b, n, ix, o);
    ins_linear_backward(din, dw, db, dout, in, w, ldw, n, ix, o);

    long double s, m;
    for (int r = 0; r < n; r++)
        for (int j = 0; j < o; j++) {
            s = ref_dot(b[j], in + r * ix, 1, w + j * ldw, 1, ix, NULL, &m);
            check_sum(out[r * o + j], s, m, ix, "out", r * o + j);
        }
    for (int r = 0; r < n; r++)
        for (int k = 0; k < ix; k++) {
            s = ref_dot(din0[r * ix + k], dout + r * o, 1, w + k, ldw, o, NULL, &m);
            check_sum(din[r * ix + k], s, m, o, "din", r * ix + k);
        }
    for (int j = 0; j < o; j++) {
        for (int k = 0; k < ldw; k++) {
            if (k >= ix) { /* the columns past ix (a per-call vector's) are not the product's */
                if (dw[j * ldw + k] != dw0[j * ldw + k])
                    fail_once("dw[%d] past ix changed", j * ldw + k);
                continue;
            }
            s = ref_dot(dw0[j * ldw + k], dout + j, o, in + k, ix, n, NULL, &m);
            check_sum(dw[j * ldw + k], s, m, n, "dw", j * ldw + k);
        }
        s = db0[j], m = fabsl(s);
        for (int r = 0; r < n; r++) s += dout[r * o + j], m += fabsl((long double)dout[r * o + j]);
        check_sum(db[j], s, m, n, "db", j);
    }
    free(in), free(w), free(b), free(out), free(dout), free(din), free(dw), free(db);
    free(din0), free(dw0), free(db0);
}

/* 1-3 inputs or outputs (3 is past the narrow kernels: BLAS), the other side 1-256 wide,
 * 1-300 rows (more than a tile, and the blocks of 256), weights with spare columns. */
START_TEST(linear_narrow_shapes)
{
    int cases = ins_test_repeats(300, 40);
    for (int c = 0; c < cases; c++) {
        int thin = uniform_int(1, 3), wide = uniform_int(1, 256);
        int n = uniform_int(1, 300), ix = c % 2 ? thin : wide, o = c % 2 ? wide : thin;
        int ldw = ix + (c % 3 == 0 ? uniform_int(1, 9) : 0);
        check_linear_shape(n, ix, o, ldw);
    }
    /* the widths past one block of 256 on the wide side */
    check_linear_shape(5, 1, 700, 1);
    check_linear_shape(5, 2, 513, 4);
    check_linear_shape(7, 600, 2, 605);
    check_linear_shape(7, 300, 1, 300);
    assert_no_failures();
}
END_TEST

/* Whether PyTorch's float Softplus takes x itself: beta x, rounded to float, above 20. */
static int above_threshold(float x, float beta)
{
    volatile float bx = beta * x;
    return bx > 20;
}

/* softplus_beta(x) = log(1 + exp(beta x)) / beta, or x above the threshold. */
static long double softplus_exact(float x, float beta)
{
    long double bx = (long double)beta * x;
    if (above_threshold(x, beta)) return x;
    return (bx > 0 ? bx + log1pl(expl(-bx)) : log1pl(expl(bx))) / beta;
}

static long double sigmoid_exact(float x, float beta)
{
    long double bx = (long double)beta * x;
    if (above_threshold(x, beta)) return 1;
    return 1 / (1 + expl(-bx));
}

static long double ulp_of(long double v)
{
    v = fabsl(v);
    return v < FLT_MIN ? FLT_MIN * FLT_EPSILON : ldexpl(1, ilogbl(v) - 23);
}

/* Inputs across the range: beta x from -200 to 200 on a log scale both ways, 0, the
 * subnormals, and a few ulp either side of beta x = 0, 20 and -87. */
static size_t softplus_inputs(float *x, size_t cap, float beta)
{
    size_t n = 0;
    for (int i = 0; i < 4000 && n < cap; i++) {
        double mag = pow(10, -40 + 42.3 * i / 3999.0);
        x[n++] = (float)(mag / beta);
        x[n++] = (float)(-mag / beta);
    }
    for (int i = 0; i < 4000 && n < cap; i++) x[n++] = (float)(uniform(-30, 30) / beta);
    x[n++] = 0, x[n++] = -0.0f, x[n++] = FLT_TRUE_MIN, x[n++] = -FLT_TRUE_MIN;
    const float edges[] = {20, -20, 87, -87, 88, -88};
    for (size_t e = 0; e < sizeof edges / sizeof *edges; e++) {
        float at = edges[e] / beta;
        for (int s = 0; s < 8; s++) x[n++] = at, at = nextafterf(at, 0);
        at = edges[e] / beta;
        for (int s = 0; s < 8; s++) at = nextafterf(at, 2 * at), x[n++] = at;
    }
    ck_assert(n <= cap);
    return n;
}

#define SOFTPLUS_ULPS 4
#define SOFTPLUS_CAP 20000

/* Within SOFTPLUS_ULPS ulp of the exact function of the float input, plus what rounding
 * beta x to float moves it (|beta x| FLT_EPSILON / 2 times the slope); 0 or within
 * exp(-87) / beta of 0 where exp(beta x) is below exp(-87) (libins flushes e there). */
static void check_softplus(float beta)
{
    float *x = malloc(sizeof(float) * SOFTPLUS_CAP), *y = malloc(sizeof(float) * SOFTPLUS_CAP);
    float *g = malloc(sizeof(float) * SOFTPLUS_CAP), *d = malloc(sizeof(float) * SOFTPLUS_CAP);
    size_t n = softplus_inputs(x, SOFTPLUS_CAP, beta);
    for (size_t i = 0; i < n; i++) g[i] = (float)uniform(0.5, 2);
    ins_softplus_forward(y, x, beta, n);
    ins_softplus_backward(d, g, x, beta, n);
    long double flush = expl(-87) / beta;
    for (size_t i = 0; i < n; i++) {
        long double bx = (long double)beta * x[i], s = sigmoid_exact(x[i], beta);
        long double want = softplus_exact(x[i], beta);
        long double tol = SOFTPLUS_ULPS * ulp_of(want) + fabsl(bx) * FLT_EPSILON / 2 * s / beta;
        if (bx < -86.9L) tol += flush;
        if (!(fabsl(y[i] - want) <= tol))
            fail_once("softplus(%a), beta %g: %a, want %La", x[i], beta, y[i], want);
        if (above_threshold(x[i], beta) && y[i] != x[i])
            fail_once("softplus(%a), beta %g, above the threshold: %a", x[i], beta, y[i]);

        long double dwant = g[i] * s;
        long double dtol = SOFTPLUS_ULPS * ulp_of(dwant) +
                           g[i] * fabsl(bx) * FLT_EPSILON / 2 * s * (1 - s);
        if (bx < -86.9L) dtol += g[i] * expl(-86.9L);
        if (!(fabsl(d[i] - dwant) <= dtol))
            fail_once("softplus'(%a), beta %g: %a, want %La", x[i], beta, d[i] / g[i], s);
    }
    float nan = NAN, one = 1, ynan, dnan;
    ins_softplus_forward(&ynan, &nan, beta, 1);
    ins_softplus_backward(&dnan, &one, &nan, beta, 1);
    if (!isnan(ynan) || !isnan(dnan)) fail_once("softplus(NaN) %g, derivative %g", ynan, dnan);
    free(x), free(y), free(g), free(d);
    assert_no_failures();
}

START_TEST(softplus_beta_1) { check_softplus(1); }
END_TEST

START_TEST(softplus_beta_100) { check_softplus(100); }
END_TEST

/* Vector body and scalar tail agree: each element's value is the same whatever its place. */
START_TEST(softplus_position_free)
{
    float x[37], y[37], one;
    for (int i = 0; i < 37; i++) x[i] = (float)uniform(-0.3, 0.3);
    ins_softplus_forward(y, x, 100, 37);
    for (int i = 0; i < 37; i++) {
        ins_softplus_forward(&one, &x[i], 100, 1);
        ck_assert_msg(fabsf(one - y[i]) <= 2 * FLT_EPSILON * fabsf(y[i]) + FLT_MIN,
                      "softplus element %d: %a alone, %a in an array", i, one, y[i]);
    }
}
END_TEST


#define TRIG_CAP 40000
#define TRIG_ULPS 3
#define TRIG_ABS 2e-7L

/* sin(omega x) and omega cos(omega x) g within TRIG_ULPS ulp or TRIG_ABS of the exact
 * function of the float omega x (the layer rounds the product first), up to the vector
 * path's limit and past it (where libm takes over), NaN and infinities included. */
START_TEST(sine_and_derivative)
{
    float *x = malloc(sizeof(float) * TRIG_CAP), *y = malloc(sizeof(float) * TRIG_CAP);
    float *g = malloc(sizeof(float) * TRIG_CAP), *d = malloc(sizeof(float) * TRIG_CAP);
    const float omegas[] = {1, 5, 30};
    for (int w = 0; w < 3; w++) {
        float omega = omegas[w];
        size_t n = 0;
        for (int i = 0; i < 12000; i++) x[n++] = (float)(uniform(-8192, 8192) / omega);
        for (int i = 0; i < 12000; i++) x[n++] = (float)(uniform(-4, 4) / omega);
        for (int i = 0; i < 4000; i++) x[n++] = (float)(pow(10, -30 + 35.0 * i / 3999) / omega);
        const float wide[] = {8192.5f, -9000, 1e5f, -3e7f, 1e30f, INFINITY, -INFINITY, NAN};
        for (size_t i = 0; i < sizeof wide / sizeof *wide; i++) x[n++] = wide[i] / omega;
        x[n++] = 0, x[n++] = -0.0f;
        for (size_t i = 0; i < n; i++) g[i] = (float)uniform(0.5, 2);
        ins_sine_forward(y, x, omega, n);
        ins_sine_backward(d, g, x, omega, n);
        for (size_t i = 0; i < n; i++) {
            float a = omega * x[i];
            if (!isfinite(a)) {
                if (!isnan(y[i]) || !isnan(d[i])) fail_once("sin(%a): %a, derivative %a", a, y[i], d[i]);
                continue;
            }
            long double s = sinl(a), c = cosl(a), dwant = (long double)g[i] * omega * c;
            if (!(fabsl(y[i] - s) <= TRIG_ULPS * ulp_of(s) || fabsl(y[i] - s) <= TRIG_ABS))
                fail_once("sin(%a): %a, want %La", a, y[i], s);
            long double dtol = g[i] * omega * TRIG_ABS + 2 * ulp_of(dwant);
            if (!(fabsl(d[i] - dwant) <= TRIG_ULPS * ulp_of(dwant) || fabsl(d[i] - dwant) <= dtol))
                fail_once("%g cos(%a) %g: %a, want %La", omega, a, g[i], d[i], dwant);
        }
    }
    free(x), free(y), free(g), free(d);
    assert_no_failures();
}
END_TEST

/* The coupling layers' cos and sin of an angle: TRIG_ULPS ulp or TRIG_ABS, past the vector
 * limit too. */
START_TEST(sincos_angles)
{
    enum { N = 20000 };
    float *a = malloc(sizeof(float) * N), *c = malloc(sizeof(float) * N), *s = malloc(sizeof(float) * N);
    for (int i = 0; i < N; i++) a[i] = (float)(i % 2 ? uniform(-10, 10) : uniform(-8192, 8192));
    a[0] = 1e6f, a[1] = -8193, a[2] = 0, a[3] = NAN, a[4] = -3e7f, a[5] = 1e30f, a[6] = INFINITY;
    ins_sincos(c, s, a, N);
    for (int i = 0; i < N; i++) {
        if (!isfinite(a[i])) {
            if (!isnan(c[i]) || !isnan(s[i])) fail_once("sincos(%a): %a %a", a[i], c[i], s[i]);
            continue;
        }
        long double wc = cosl(a[i]), ws = sinl(a[i]);
        if (!(fabsl(c[i] - wc) <= TRIG_ULPS * ulp_of(wc) || fabsl(c[i] - wc) <= TRIG_ABS))
            fail_once("cos(%a): %a, want %La", a[i], c[i], wc);
        if (!(fabsl(s[i] - ws) <= TRIG_ULPS * ulp_of(ws) || fabsl(s[i] - ws) <= TRIG_ABS))
            fail_once("sin(%a): %a, want %La", a[i], s[i], ws);
    }
    free(a), free(c), free(s);
    assert_no_failures();
}
END_TEST

/* Rows of 1-24 logits spread up to 200 / scale apart: each weight within 4 + k ulp (the
 * float sum of k terms) of the exact softmax of the float arguments scale (l - max) the
 * kernel forms, or below 1e-37 where the exact one is below exp(-87). */
START_TEST(softmax_rows)
{
    enum { ROWS = 2000, K = 24 };
    float *l = malloc(sizeof(float) * ROWS * K), *o = malloc(sizeof(float) * ROWS * K);
    const float scale = 20;
    for (int k = 1; k <= K; k++) {
        for (int i = 0; i < ROWS * k; i++) l[i] = (float)uniform(-1, 1) * (float)uniform(0, 10);
        ins_softmax_forward(o, l, scale, ROWS, k);
        for (int r = 0; r < ROWS; r++) {
            const float *lr = l + r * k;
            float mx = lr[0];
            for (int j = 1; j < k; j++) mx = lr[j] > mx ? lr[j] : mx;
            long double sum = 0;
            for (int j = 0; j < k; j++) sum += expl(scale * (lr[j] - mx));
            for (int j = 0; j < k; j++) {
                long double want = expl(scale * (lr[j] - mx)) / sum;
                float got = o[r * k + j];
                int tiny = want < expl(-87) && got >= 0 && got < 1e-37f;
                if (!(fabsl(got - want) <= (4 + k) * ulp_of(want)) && !tiny)
                    fail_once("softmax row of %d, weight %d: %a, want %La", k, j, got, want);
            }
        }
    }
    free(l), free(o);
    assert_no_failures();
}
END_TEST

/* bf16 with 8 significant bits, nearest, ties to even, by frexp (the library rounds by
 * bits): what INS_EMULATE_BF16 multiplies. */
static float bf16(float x)
{
    if (x == 0 || !isfinite(x)) return x;
    int e;
    float m = frexpf(x, &e);
    return ldexpf(nearbyintf(m * 256) / 256, e);
}

/* With the emulation on, the products are those of the bf16-rounded operands (within float
 * summation), and differ from the float ones; the bias gradient stays the float sum. */
START_TEST(bf16_emulated_products)
{
    enum { N = 37, IX = 50, O = 20, LDW = 53 };
    float *in = random_array(N * IX), *w = random_array(O * LDW), *b = random_array(O);
    float *dout = random_array(N * O), out[N * O], ref_out[N * O], din[N * IX], dw[O * LDW], db[O];
    ins_linear_forward(ref_out, in, w, LDW, b, N, IX, O);
    ins_bf16_emulation_force(1);
    ins_linear_forward(out, in, w, LDW, b, N, IX, O);
    memset(din, 0, sizeof din), memset(dw, 0, sizeof dw), memset(db, 0, sizeof db);
    ins_linear_backward(din, dw, db, dout, in, w, LDW, N, IX, O);
    ins_bf16_emulation_force(0);
    int differs = 0;
    long double s, m;
    for (int r = 0; r < N; r++)
        for (int j = 0; j < O; j++) {
            s = ref_dot(b[j], in + r * IX, 1, w + j * LDW, 1, IX, bf16, &m);
            check_sum(out[r * O + j], s, m, IX, "bf16 out", r * O + j);
            differs += fabsf(out[r * O + j] - ref_out[r * O + j]) > 1e-4f;
        }
    for (int r = 0; r < N; r++)
        for (int k = 0; k < IX; k++) {
            s = ref_dot(0, dout + r * O, 1, w + k, LDW, O, bf16, &m);
            check_sum(din[r * IX + k], s, m, O, "bf16 din", r * IX + k);
        }
    for (int j = 0; j < O; j++) {
        for (int k = 0; k < IX; k++) {
            s = ref_dot(0, dout + j, O, in + k, IX, N, bf16, &m);
            check_sum(dw[j * LDW + k], s, m, N, "bf16 dw", j * LDW + k);
        }
        s = 0, m = 0;
        for (int r = 0; r < N; r++) s += dout[r * O + j], m += fabsl((long double)dout[r * O + j]);
        check_sum(db[j], s, m, N, "bf16 db", j);
    }
    ck_assert_msg(differs > N * O / 2, "only %d of %d outputs moved with bf16 operands", differs, N * O);
    free(in), free(w), free(b), free(dout);
    assert_no_failures();
}
END_TEST

int main(void)
{
    rng_state = 12345;
    Suite *s = suite_create("kernels");
    TCase *tc = tcase_create("float");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, linear_narrow_shapes);
    tcase_add_test(tc, softplus_beta_1);
    tcase_add_test(tc, softplus_beta_100);
    tcase_add_test(tc, softplus_position_free);
    tcase_add_test(tc, sine_and_derivative);
    tcase_add_test(tc, sincos_angles);
    tcase_add_test(tc, softmax_rows);
    tcase_add_test(tc, bf16_emulated_products);
    suite_add_tcase(s, tc);
    return ins_test_run_suite(s);
}
