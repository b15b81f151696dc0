/* Layer kernels: linear (BLAS; narrow shapes in narrow_linear.c, the float build's small
 * ones in small_gemm.c), Softplus, sine, softmax. Each forward has a backward with the same
 * argument order; backward results overwrite or accumulate as their comments say. */
#include "ins_impl.h"
#include "narrow_linear.h"
#include "profile.h"
#include "vector_kernel.h"
#include "vector_math.h"
#include "bf16_emulation.h"

#include <cblas.h>
#include <stdlib.h>
#include <string.h>

#ifdef INS_DOUBLE
#define GEMM cblas_dgemm
#else
#include "small_gemm.h"
#define GEMM cblas_sgemm

/* Which products small_gemm.c takes from OpenBLAS (the float build; the double build keeps
 * BLAS). bench/gemm_bench, one thread, operands in cache, AMD EPYC with AVX2 (the table is
 * in docs/DESIGN.md, "The networks"), has small_gemm at 1.0-1.8x OpenBLAS at most of the
 * presets' layers; BLAS keeps the forward with fewer than 32 rows (small_gemm packs the
 * weights for every call: 0.87-0.91x at 5 and 24 rows), the 256-wide layers (0.90-1.15x)
 * and anything wider (0.84-0.96x at 512^3), and the weight gradient summed over more than
 * 512 rows (0.94-0.95x at 1024 and 3000). The backward products stay with BLAS past 64
 * wide: in real passes (ins_profile, paper preset, one thread, alternating with the build
 * before) they gained nothing there (the training step 4568-4622 points/s against
 * 4587-4640, the LBS backward 5% slower), while the small preset's step, 32-64 wide,
 * gained 5-8% (ins_bench). */
enum { SMALL_FORWARD, SMALL_BACKWARD_IN, SMALL_BACKWARD_W };
#define SMALL_WIDTH_LIMIT 256 /* this wide or wider: BLAS */
#define SMALL_BACKWARD_WIDTH 64

static inline int use_small_gemm(int product, int n, int ix, int o)
{
    if (ix >= SMALL_WIDTH_LIMIT || o >= SMALL_WIDTH_LIMIT) return 0;
    switch (product) {
    case SMALL_FORWARD: return n >= 32;
    case SMALL_BACKWARD_IN: return ix <= SMALL_BACKWARD_WIDTH && o <= SMALL_BACKWARD_WIDTH;
    default: return n <= 512 && ix <= SMALL_BACKWARD_WIDTH && o <= SMALL_BACKWARD_WIDTH;
    }
}
#endif

static void linear_forward(ins_real *out, const ins_real *in, const ins_real *w, int ldw,
                           const ins_real *bias, int n, int ix, int o)
{
    if (n <= 0) return;
#ifndef INS_DOUBLE
    if (ix > 0 && !ins_is_narrow(ix, o) && use_small_gemm(SMALL_FORWARD, n, ix, o)) {
        INS_PROF_LEAF_BEGIN(t0); /* the bias is the sums' start, not a pass of its own */
        ins_small_gemm_forward(out, in, w, bias, ldw, n, ix, o);
        INS_PROF_LEAF_END(t0, INS_PROF_GEMM, (double)n * ix * o);
        return;
    }
#endif
    for (int r = 0; r < n; r++) {
        if (bias) memcpy(out + (size_t)r * o, bias, sizeof(ins_real) * o);
        else memset(out + (size_t)r * o, 0, sizeof(ins_real) * o);
    }
    if (ix == 0) return;
    INS_PROF_LEAF_BEGIN(t0);
    if (ins_is_narrow(ix, o)) ins_narrow_forward(out, in, w, ldw, n, ix, o);
    else GEMM(CblasRowMajor, CblasNoTrans, CblasTrans, n, o, ix, 1, in, ix, w, ldw, 1, out, o);
    INS_PROF_LEAF_END(t0, INS_PROF_GEMM, (double)n * ix * o);
}

static void linear_backward(ins_real *din, ins_real *dw, ins_real *db, const ins_real *dout,
                            const ins_real *in, const ins_real *w, int ldw, int n, int ix, int o)
{
    if (n <= 0) return;
    INS_PROF_LEAF_BEGIN(t0);
    int narrow = ins_is_narrow(ix, o);
    if (din && ix > 0 && narrow) ins_narrow_backward_in(din, dout, w, ldw, n, ix, o);
#ifndef INS_DOUBLE
    else if (din && ix > 0 && use_small_gemm(SMALL_BACKWARD_IN, n, ix, o))
        ins_small_gemm_backward_in(din, dout, w, ldw, n, ix, o);
#endif
    else if (din && ix > 0)
        GEMM(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, ix, o, 1, dout, o, w, ldw, 1, din,
             ix);
    if (dw && ix > 0 && narrow) ins_narrow_backward_w(dw, dout, in, ldw, n, ix, o);
#ifndef INS_DOUBLE
    else if (dw && ix > 0 && use_small_gemm(SMALL_BACKWARD_W, n, ix, o))
        ins_small_gemm_backward_w(dw, dout, in, ldw, n, ix, o);
#endif
    else if (dw && ix > 0)
        GEMM(CblasRowMajor, CblasTrans, CblasNoTrans, o, ix, n, 1, dout, o, in, ix, 1, dw, ldw);
    INS_PROF_LEAF_END(t0, INS_PROF_GEMM, (double)n * ix * o * ((din != NULL) + (dw != NULL)));
    if (db) ins_add_column_sums(db, dout, n, o);
}

/* Row by row, in lanes across the columns: each column's sum keeps its order (the bits of
 * the plain loop), which -O2 alone would leave scalar (its cost model vectorises no loop
 * that needs a remainder). */
VECTOR_KERNEL
void ins_add_column_sums(ins_real *restrict sum, const ins_real *restrict m, int n, int cols)
{
    for (int r = 0; r < n; r++) {
        const ins_real *row = m + (size_t)r * cols;
#pragma omp simd
        for (int j = 0; j < cols; j++) sum[j] += row[j];
    }
}

/* The public products: the above, with the operands rounded to bf16 first when
 * INS_EMULATE_BF16 asks (bf16_emulation.h); the bias gradient is a sum and stays float. */
void ins_linear_forward(ins_real *out, const ins_real *in, const ins_real *w, int ldw,
                        const ins_real *bias, int n, int ix, int o)
{
    if (n > 0 && ix > 0 && ins_bf16_emulated()) {
        ins_real *a, *b;
        const ins_real *in16 = ins_bf16_rounded(in, n, ix, ix, &a);
        const ins_real *w16 = ins_bf16_rounded(w, o, ix, ldw, &b);
        linear_forward(out, in16, w16, ldw, bias, n, ix, o);
        free(a), free(b);
        return;
    }
    linear_forward(out, in, w, ldw, bias, n, ix, o);
}

void ins_linear_backward(ins_real *din, ins_real *dw, ins_real *db, const ins_real *dout,
                         const ins_real *in, const ins_real *w, int ldw, int n, int ix, int o)
{
    if (n > 0 && ix > 0 && ins_bf16_emulated()) {
        ins_real *a, *b, *c;
        const ins_real *d16 = ins_bf16_rounded(dout, n, o, o, &a);
        const ins_real *in16 = ins_bf16_rounded(in, n, ix, ix, &b);
        const ins_real *w16 = ins_bf16_rounded(w, o, ix, ldw, &c);
        linear_backward(din, dw, NULL, d16, in16, w16, ldw, n, ix, o);
        free(a), free(b), free(c);
        if (db) ins_add_column_sums(db, dout, n, o);
        return;
    }
    linear_backward(din, dw, db, dout, in, w, ldw, n, ix, o);
}

/* PyTorch's Softplus: linear above beta*x > 20, so the reference agrees where it matters.
 * Below that, (max(bx, 0) + log1p(e)) / beta with e = exp(-|bx|) in [0, 1], which cannot
 * overflow. */
#define SOFTPLUS_THRESHOLD 20

#ifdef INS_DOUBLE
/* log(1 + e) to a few ulp, through log (much faster than log1p): the rounding of 1 + e is
 * divided back out. */
static inline ins_real softplus_log1p(ins_real e)
{
    ins_real u = 1 + e, d = u - 1, l = r_log(u); /* unconditional, so loops vectorise */
    return d == 0 ? e : l * (e / d);
}
#else
/* log(1 + e) for e in [0, 1] as e q(e - 1/2), q the degree-9 interpolant of log1p(e) / e at
 * Chebyshev nodes: within 2.5 ulp of log1p over [0, 1] (test_kernels checks the Softplus),
 * with no log or division; the factor e keeps the relative accuracy as e goes to 0. q is
 * two Horner chains of 5 terms side by side: the loop is bound by this chain's latency. */
static inline ins_real softplus_log1p(ins_real e)
{
    ins_real u = e - 0.5f, u2 = u * u;
    ins_real lo = 8.109301925e-01f +
                  u * (-2.885271013e-01f +
                       u * (1.326090097e-01f + u * (-6.768818945e-02f + u * 3.663523495e-02f)));
    ins_real hi = -2.056318335e-02f +
                  u * (1.157768536e-02f +
                       u * (-6.788016763e-03f + u * (5.250270478e-03f + u * -3.176057013e-03f)));
    return e * (lo + u2 * u2 * u * hi);
}
#endif

/* Both Softplus loops run in three passes over blocks of SOFTPLUS_BLOCK elements: exp's
 * reduction, exp's polynomial, then the rest. One pass's dependency chain (exp, log1p, the
 * blend: about 90 cycles an 8-lane vector) is longer than the out-of-order window can
 * overlap across iterations, so the loop ran at its latency; each third's chain overlaps
 * well. The same operations, so the same bits; Softplus forward 1.02 -> 0.66 ns an element
 * on one thread (two passes: 0.76; four: no better). */
#define SOFTPLUS_BLOCK 256

/* e[i] = exp(-|beta p[i]|) in [exp(VM_EXP_MIN), 1]; a NaN stays NaN. The clamp keeps
 * vm_exp in its range (and its value a normal float). */
static inline __attribute__((always_inline)) void softplus_exp(ins_real *restrict e,
                                                               ins_real *restrict r,
                                                               ins_real *restrict s,
                                                               const ins_real *p,
                                                               ins_real beta, size_t m)
{
#pragma omp simd
    for (size_t i = 0; i < m; i++) {
        ins_real t = -r_fabs(beta * p[i]);
        vm_exp_reduce(t < VM_EXP_MIN ? VM_EXP_MIN : t, &r[i], &s[i]);
    }
#pragma omp simd
    for (size_t i = 0; i < m; i++) e[i] = vm_exp_finish(r[i], s[i]);
}

static inline size_t block_len(size_t n, size_t s)
{
    return n - s < SOFTPLUS_BLOCK ? n - s : SOFTPLUS_BLOCK;
}

VECTOR_KERNEL
void ins_softplus_forward(ins_real *out, const ins_real *pre, ins_real beta, size_t n)
{
    ins_real inv_beta = 1 / beta, e[SOFTPLUS_BLOCK], r[SOFTPLUS_BLOCK], sc[SOFTPLUS_BLOCK];
    for (size_t s = 0; s < n; s += SOFTPLUS_BLOCK) {
        size_t m = block_len(n, s);
        const ins_real *p = pre + s;
        softplus_exp(e, r, sc, p, beta, m);
#pragma omp simd
        for (size_t i = 0; i < m; i++) {
            ins_real x = p[i], bx = beta * x;
            ins_real soft = (x > 0 ? x : 0) + softplus_log1p(e[i]) * inv_beta;
            out[s + i] = bx > SOFTPLUS_THRESHOLD ? x : soft;
        }
    }
}

/* sigmoid(bx) from the same e = exp(-|bx|) as the forward: 1 / (1 + e) or e / (1 + e). */
VECTOR_KERNEL
void ins_softplus_backward(ins_real *dpre, const ins_real *dout, const ins_real *pre,
                           ins_real beta, size_t n)
{
    ins_real e[SOFTPLUS_BLOCK], r[SOFTPLUS_BLOCK], sc[SOFTPLUS_BLOCK];
    for (size_t s = 0; s < n; s += SOFTPLUS_BLOCK) {
        size_t m = block_len(n, s);
        const ins_real *p = pre + s;
        softplus_exp(e, r, sc, p, beta, m);
#pragma omp simd
        for (size_t i = 0; i < m; i++) {
            ins_real bx = beta * p[i];
            ins_real sg = bx > SOFTPLUS_THRESHOLD ? 1 : (bx >= 0 ? 1 : e[i]) / (1 + e[i]);
            dpre[s + i] = dout[s + i] * sg;
        }
    }
}

/* Arguments past VM_TRIG_MAX (and NaN, infinities) are redone with libm after the vector
 * pass; none of the networks here produce them, so the second pass is a rarity. */
VECTOR_KERNEL
void ins_sine_forward(ins_real *out, const ins_real *pre, ins_real omega, size_t n)
{
    int wide = 0;
#pragma omp simd reduction(| : wide)
    for (size_t i = 0; i < n; i++) {
        ins_real x = omega * pre[i];
        out[i] = vm_sin(x);
        wide |= vm_trig_wide(x);
    }
    if (wide)
        for (size_t i = 0; i < n; i++)
            if (vm_trig_wide(omega * pre[i])) out[i] = r_sin(omega * pre[i]);
}

VECTOR_KERNEL
void ins_sine_backward(ins_real *dpre, const ins_real *dout, const ins_real *pre,
                       ins_real omega, size_t n)
{
    int wide = 0;
#pragma omp simd reduction(| : wide)
    for (size_t i = 0; i < n; i++) {
        ins_real x = omega * pre[i];
        dpre[i] = dout[i] * omega * vm_cos(x);
        wide |= vm_trig_wide(x);
    }
    if (wide)
        for (size_t i = 0; i < n; i++)
            if (vm_trig_wide(omega * pre[i]))
                dpre[i] = dout[i] * omega * r_cos(omega * pre[i]);
}

VECTOR_KERNEL
void ins_sincos(ins_real *c, ins_real *s, const ins_real *a, size_t n)
{
    int wide = 0;
#pragma omp simd reduction(| : wide)
    for (size_t i = 0; i < n; i++) {
        c[i] = vm_cos(a[i]);
        s[i] = vm_sin(a[i]);
        wide |= vm_trig_wide(a[i]);
    }
    if (wide)
        for (size_t i = 0; i < n; i++)
            if (vm_trig_wide(a[i])) c[i] = r_cos(a[i]), s[i] = r_sin(a[i]);
}

/* exp's argument is clamped at VM_EXP_MIN: a weight below exp(-87) of the largest is 1e-38
 * where it would be smaller still. */
VECTOR_KERNEL
void ins_softmax_forward(ins_real *out, const ins_real *logits, ins_real scale, int n, int k)
{
    for (int r = 0; r < n; r++) {
        const ins_real *l = logits + (size_t)r * k;
        ins_real *o = out + (size_t)r * k;
        ins_real mx = l[0], sum = 0;
#pragma omp simd reduction(max : mx)
        for (int j = 1; j < k; j++) mx = l[j] > mx ? l[j] : mx;
        /* the sum in the vector lanes' order: a fixed order, whatever the threads */
#pragma omp simd reduction(+ : sum)
        for (int j = 0; j < k; j++) {
            ins_real a = scale * (l[j] - mx);
            o[j] = vm_exp(a < VM_EXP_MIN ? VM_EXP_MIN : a);
            sum += o[j];
        }
        for (int j = 0; j < k; j++) o[j] /= sum;
    }
}

void ins_softmax_backward(ins_real *dlogits, const ins_real *dout, const ins_real *out,
                          ins_real scale, int n, int k)
{
    for (int r = 0; r < n; r++) {
        const ins_real *g = dout + (size_t)r * k, *o = out + (size_t)r * k;
        ins_real dot = 0;
        for (int j = 0; j < k; j++) dot += g[j] * o[j];
        for (int j = 0; j < k; j++) dlogits[(size_t)r * k + j] = scale * o[j] * (g[j] - dot);
    }
}
