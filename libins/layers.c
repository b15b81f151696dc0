/* Layer kernels: linear (BLAS), Softplus, sine, softmax. Each forward has a backward with
 * the same argument order; backward results overwrite or accumulate as their comments say. */
#include "ins_impl.h"
#include "profile.h"

#include <cblas.h>
#include <string.h>

#ifdef INS_DOUBLE
#define GEMM cblas_dgemm
#define VECTOR_KERNEL
#elif defined(__GNUC__) && !defined(__clang__)
#define GEMM cblas_sgemm
/* Elementwise kernels are most of the time outside the products: let the compiler call
 * glibc's vector math (libmvec) in them, with an AVX2 clone picked at load time. */
float expf(float) __attribute__((simd("notinbranch")));
float logf(float) __attribute__((simd("notinbranch")));
float sinf(float) __attribute__((simd("notinbranch")));
float cosf(float) __attribute__((simd("notinbranch")));
#define VECTOR_KERNEL __attribute__((target_clones("avx2", "default")))
#else
/* clang (the fuzzers' build): no libmvec declarations, and its target_clones resolvers do
 * not link into the command line's static libraries; plain scalar kernels. */
#define GEMM cblas_sgemm
#define VECTOR_KERNEL
#endif

/* log(1 + t) for t >= 0 to a few ulp, through log (much faster than log1p): the rounding
 * of 1 + t is divided back out. */
static inline ins_real log1p_pos(ins_real t)
{
    ins_real u = 1 + t, d = u - 1, l = r_log(u); /* unconditional, so loops vectorise */
    return d == 0 ? t : l * (t / d);
}

void ins_linear_forward(ins_real *out, const ins_real *in, const ins_real *w, int ldw,
                        const ins_real *bias, int n, int ix, int o)
{
    if (n <= 0) return;
    for (int r = 0; r < n; r++) {
        if (bias) memcpy(out + (size_t)r * o, bias, sizeof(ins_real) * o);
        else memset(out + (size_t)r * o, 0, sizeof(ins_real) * o);
    }
    if (ix == 0) return;
    INS_PROF_LEAF_BEGIN(t0);
    GEMM(CblasRowMajor, CblasNoTrans, CblasTrans, n, o, ix, 1, in, ix, w, ldw, 1, out, o);
    INS_PROF_LEAF_END(t0, INS_PROF_GEMM, (double)n * ix * o);
}

void ins_linear_backward(ins_real *din, ins_real *dw, ins_real *db, const ins_real *dout,
                         const ins_real *in, const ins_real *w, int ldw, int n, int ix, int o)
{
    if (n <= 0) return;
    INS_PROF_LEAF_BEGIN(t0);
    if (din && ix > 0)
        GEMM(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, ix, o, 1, dout, o, w, ldw, 1, din,
             ix);
    if (dw && ix > 0)
        GEMM(CblasRowMajor, CblasTrans, CblasNoTrans, o, ix, n, 1, dout, o, in, ix, 1, dw, ldw);
    INS_PROF_LEAF_END(t0, INS_PROF_GEMM, (double)n * ix * o * ((din != NULL) + (dw != NULL)));
    if (db)
        for (int r = 0; r < n; r++)
            for (int j = 0; j < o; j++) db[j] += dout[(size_t)r * o + j];
}

/* PyTorch's Softplus: linear above beta*x > 20, so the reference agrees where it matters.
 * Below that, max(bx, 0) + log1p(exp(-|bx|)), which cannot overflow. */
#define SOFTPLUS_THRESHOLD 20

VECTOR_KERNEL
void ins_softplus_forward(ins_real *out, const ins_real *pre, ins_real beta, size_t n)
{
#pragma omp simd
    for (size_t i = 0; i < n; i++) {
        ins_real bx = beta * pre[i];
        ins_real soft = ((bx > 0 ? bx : 0) + log1p_pos(r_exp(-r_fabs(bx)))) / beta;
        out[i] = bx > SOFTPLUS_THRESHOLD ? pre[i] : soft;
    }
}

VECTOR_KERNEL
void ins_softplus_backward(ins_real *dpre, const ins_real *dout, const ins_real *pre,
                           ins_real beta, size_t n)
{
#pragma omp simd
    for (size_t i = 0; i < n; i++) {
        ins_real bx = beta * pre[i];
        ins_real s = bx > SOFTPLUS_THRESHOLD ? 1 : 1 / (1 + r_exp(-bx));
        dpre[i] = dout[i] * s;
    }
}

VECTOR_KERNEL
void ins_sine_forward(ins_real *out, const ins_real *pre, ins_real omega, size_t n)
{
#pragma omp simd
    for (size_t i = 0; i < n; i++) out[i] = r_sin(omega * pre[i]);
}

VECTOR_KERNEL
void ins_sine_backward(ins_real *dpre, const ins_real *dout, const ins_real *pre,
                       ins_real omega, size_t n)
{
#pragma omp simd
    for (size_t i = 0; i < n; i++) dpre[i] = dout[i] * omega * r_cos(omega * pre[i]);
}

void ins_softmax_forward(ins_real *out, const ins_real *logits, ins_real scale, int n, int k)
{
    for (int r = 0; r < n; r++) {
        const ins_real *l = logits + (size_t)r * k;
        ins_real *o = out + (size_t)r * k;
        ins_real mx = l[0];
        for (int j = 1; j < k; j++) mx = l[j] > mx ? l[j] : mx;
        ins_real sum = 0;
        for (int j = 0; j < k; j++) {
            o[j] = r_exp(scale * (l[j] - mx));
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
