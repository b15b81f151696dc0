/* The PINs' narrow products (1-2 coordinates in, a 1-2 wide angle or translation out) as
 * plain loops over a tile's rows. OpenBLAS packs both operands on every call, which costs
 * more than a product this thin; these loops read each operand once, in place, and handle
 * the two narrow columns or rows in the same pass. Rows are taken in order and each sum in
 * a fixed order, so the bits do not depend on threads. Wide operands are taken in blocks of
 * BLOCK so the gathered columns and partial sums fit on the stack. */
#include "narrow_linear.h"
#include "vector_kernel.h"

#define BLOCK 256

static inline int min_int(int a, int b)
{
    return a < b ? a : b;
}

/* Columns k = 0 .. ix - 1 of w, rows j0 .. j0 + m, made contiguous (col[k][j]). */
static inline void gather_columns(ins_real col[INS_NARROW][BLOCK], const ins_real *w, int ldw,
                                  int ix, int j0, int m)
{
    for (int k = 0; k < ix; k++)
        for (int j = 0; j < m; j++) col[k][j] = w[(size_t)(j0 + j) * ldw + k];
}

VECTOR_KERNEL
void ins_narrow_forward(ins_real *restrict out, const ins_real *restrict in,
                        const ins_real *restrict w, int ldw, int n, int ix, int o)
{
    if (o <= INS_NARROW) { /* a dot product over the inputs a row and output */
        const ins_real *w0 = w, *w1 = o == 2 ? w + ldw : w;
        for (int r = 0; r < n; r++) {
            const ins_real *x = in + (size_t)r * ix;
            ins_real s0 = 0, s1 = 0;
            if (o == 1) {
#pragma omp simd reduction(+ : s0)
                for (int k = 0; k < ix; k++) s0 += x[k] * w0[k];
            } else {
#pragma omp simd reduction(+ : s0, s1)
                for (int k = 0; k < ix; k++) s0 += x[k] * w0[k], s1 += x[k] * w1[k];
                out[(size_t)r * o + 1] += s1;
            }
            out[(size_t)r * o] += s0;
        }
        return;
    }
    /* 1-2 inputs: each row's output is a sum of ix scaled columns */
    ins_real col[INS_NARROW][BLOCK];
    for (int j0 = 0; j0 < o; j0 += BLOCK) {
        int m = min_int(o - j0, BLOCK);
        gather_columns(col, w, ldw, ix, j0, m);
        for (int r = 0; r < n; r++) {
            ins_real *y = out + (size_t)r * o + j0;
            ins_real x0 = in[(size_t)r * ix], x1 = ix == 2 ? in[(size_t)r * ix + 1] : 0;
            if (ix == 1) {
#pragma omp simd
                for (int j = 0; j < m; j++) y[j] += x0 * col[0][j];
            } else {
#pragma omp simd
                for (int j = 0; j < m; j++) y[j] += x0 * col[0][j] + x1 * col[1][j];
            }
        }
    }
}

VECTOR_KERNEL
void ins_narrow_backward_in(ins_real *restrict din, const ins_real *restrict dout,
                            const ins_real *restrict w, int ldw, int n, int ix, int o)
{
    if (o <= INS_NARROW) { /* each row's input gradient is a sum of o scaled weight rows */
        const ins_real *w1 = w + ldw;
        for (int r = 0; r < n; r++) {
            ins_real *d = din + (size_t)r * ix;
            ins_real g0 = dout[(size_t)r * o], g1 = o == 2 ? dout[(size_t)r * o + 1] : 0;
            if (o == 1) {
#pragma omp simd
                for (int k = 0; k < ix; k++) d[k] += g0 * w[k];
            } else {
#pragma omp simd
                for (int k = 0; k < ix; k++) d[k] += g0 * w[k] + g1 * w1[k];
            }
        }
        return;
    }
    /* 1-2 inputs: dot products of the row's output gradient with the weight columns */
    ins_real col[INS_NARROW][BLOCK];
    for (int j0 = 0; j0 < o; j0 += BLOCK) {
        int m = min_int(o - j0, BLOCK);
        gather_columns(col, w, ldw, ix, j0, m);
        const ins_real *c0 = col[0], *c1 = ix == 2 ? col[1] : col[0];
        for (int r = 0; r < n; r++) {
            const ins_real *g = dout + (size_t)r * o + j0;
            ins_real s0 = 0, s1 = 0;
            if (ix == 1) {
#pragma omp simd reduction(+ : s0)
                for (int j = 0; j < m; j++) s0 += g[j] * c0[j];
            } else {
#pragma omp simd reduction(+ : s0, s1)
                for (int j = 0; j < m; j++) s0 += g[j] * c0[j], s1 += g[j] * c1[j];
                din[(size_t)r * ix + 1] += s1;
            }
            din[(size_t)r * ix] += s0;
        }
    }
}

VECTOR_KERNEL
void ins_narrow_backward_w(ins_real *restrict dw, const ins_real *restrict dout,
                           const ins_real *restrict in, int ldw, int n, int ix, int o)
{
    /* sums over the rows, kept apart from dw until complete (as a product then an add) */
    ins_real acc[INS_NARROW][BLOCK];
    if (o <= INS_NARROW) { /* weight row j: the input rows summed with weights dout[:, j] */
        for (int k0 = 0; k0 < ix; k0 += BLOCK) {
            int m = min_int(ix - k0, BLOCK);
            for (int k = 0; k < m; k++) acc[0][k] = acc[1][k] = 0;
            for (int r = 0; r < n; r++) {
                const ins_real *x = in + (size_t)r * ix + k0;
                ins_real g0 = dout[(size_t)r * o], g1 = o == 2 ? dout[(size_t)r * o + 1] : 0;
                if (o == 1) {
#pragma omp simd
                    for (int k = 0; k < m; k++) acc[0][k] += g0 * x[k];
                } else {
#pragma omp simd
                    for (int k = 0; k < m; k++) acc[0][k] += g0 * x[k], acc[1][k] += g1 * x[k];
                }
            }
            for (int j = 0; j < o; j++)
                for (int k = 0; k < m; k++) dw[(size_t)j * ldw + k0 + k] += acc[j][k];
        }
        return;
    }
    /* 1-2 inputs: weight column k, the output gradient rows summed with weights in[:, k] */
    for (int j0 = 0; j0 < o; j0 += BLOCK) {
        int m = min_int(o - j0, BLOCK);
        for (int j = 0; j < m; j++) acc[0][j] = acc[1][j] = 0;
        for (int r = 0; r < n; r++) {
            const ins_real *g = dout + (size_t)r * o + j0;
            ins_real x0 = in[(size_t)r * ix], x1 = ix == 2 ? in[(size_t)r * ix + 1] : 0;
            if (ix == 1) {
#pragma omp simd
                for (int j = 0; j < m; j++) acc[0][j] += g[j] * x0;
            } else {
#pragma omp simd
                for (int j = 0; j < m; j++) acc[0][j] += g[j] * x0, acc[1][j] += g[j] * x1;
            }
        }
        for (int k = 0; k < ix; k++)
            for (int j = 0; j < m; j++) dw[(size_t)(j0 + j) * ldw + k] += acc[k][j];
    }
}
