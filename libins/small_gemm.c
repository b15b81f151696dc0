/* Small products C = S + A B for the float build's layers (small_gemm.h), written for the
 * shapes libins has: a tile of 256 rows (Broyden's calls up to a few thousand), widths
 * 3-256. OpenBLAS packs both operands on every call; here a panel of B (KC rows x NR
 * columns, 16 KB on the stack) is packed only where it is read often or strided, and A
 * only where its elements are a row apart (dw's dout^T); the micro-kernel broadcasts MR
 * elements of A against a row of the panel while MR x NR sums stay in registers.
 *
 * Every element of C is its products summed one at a time in the order of the summed index
 * (fused multiply-adds where the CPU has them), from the bias in the forward, from zero and
 * then added to C in the backward, KC at a time: the same operations for any row or column
 * of C, any edge, any number of rows, so the bits depend on the element's own operands
 * alone, never on threads or tiles. */
#include "small_gemm.h"
#include "vector_kernel.h"

#include <stddef.h>

#define MR 6   /* rows of a block 16 wide: 6 x 2 vectors + 2 of B + a broadcast fit AVX2's 16 */
#define MR1 12 /* rows of a block at most 8 wide: 12 sums in flight hide the FMA's latency */
#define NR 16  /* columns of C in registers: two vectors of 8 floats */
#define KC 256 /* rows of B packed at a time */
/* B's panel read in place (its rows contiguous) for at most DIRECT_ROWS rows of C and rows
 * under DIRECT_STRIDE floats apart; past either the panel is read often enough, or its rows
 * fall into few enough cache sets, that packing it pays (gemm_bench: din at 128 x 256 ->
 * 256 0.75x OpenBLAS in place, 0.88-1.01x packed). */
#define DIRECT_ROWS 128
#define DIRECT_STRIDE 256

typedef float v8 __attribute__((vector_size(32)));
typedef float v8u __attribute__((vector_size(32), aligned(4))); /* any alignment */

/* A strided matrix: element (i, k) at p[i * rs + k * cs]. */
typedef struct {
    const float *p;
    ptrdiff_t rs, cs;
} operand;

static inline int min_int(int a, int b)
{
    return a < b ? a : b;
}

/* The first w (< 8) floats at p into *x, zero past them, and back: lane by lane in
 * registers (a vector load of floats just stored one at a time would wait for them). */
static inline __attribute__((always_inline)) void load_part(v8 *x, const float *p, int w)
{
    v8 v = {0, 0, 0, 0, 0, 0, 0, 0};
#pragma GCC unroll 8
    for (int j = 0; j < 7; j++)
        if (j < w) v[j] = p[j];
    *x = v;
}

static inline __attribute__((always_inline)) void store_part(float *p, const v8 *x, int w)
{
    v8 v = *x;
#pragma GCC unroll 8
    for (int j = 0; j < 7; j++)
        if (j < w) p[j] = v[j];
}

/* r[i] = row i of an 8 x 8 block in, r[k] = its column k out (shuffles GCC 12 and clang
 * both have). */
static inline __attribute__((always_inline)) void transpose8(v8 r[8])
{
    v8 t[8], u[8];
    for (int i = 0; i < 8; i += 2) {
        t[i] = __builtin_shufflevector(r[i], r[i + 1], 0, 8, 1, 9, 4, 12, 5, 13);
        t[i + 1] = __builtin_shufflevector(r[i], r[i + 1], 2, 10, 3, 11, 6, 14, 7, 15);
    }
    for (int i = 0; i < 8; i += 4) { /* u[i + c]: columns c and c + 4 of rows i .. i + 3 */
        u[i] = __builtin_shufflevector(t[i], t[i + 2], 0, 1, 8, 9, 4, 5, 12, 13);
        u[i + 1] = __builtin_shufflevector(t[i], t[i + 2], 2, 3, 10, 11, 6, 7, 14, 15);
        u[i + 2] = __builtin_shufflevector(t[i + 1], t[i + 3], 0, 1, 8, 9, 4, 5, 12, 13);
        u[i + 3] = __builtin_shufflevector(t[i + 1], t[i + 3], 2, 3, 10, 11, 6, 7, 14, 15);
    }
    for (int c = 0; c < 4; c++) {
        r[c] = __builtin_shufflevector(u[c], u[c + 4], 0, 1, 2, 3, 8, 9, 10, 11);
        r[c + 4] = __builtin_shufflevector(u[c], u[c + 4], 4, 5, 6, 7, 12, 13, 14, 15);
    }
}

/* Rows k0 .. k0 + kc - 1, columns j0 .. j0 + w - 1 of B as bp[k][NR], zero past w. */
static inline __attribute__((always_inline)) void pack_panel(float *restrict bp, operand b,
                                                             int k0, int kc, int j0, int w)
{
    if (b.cs == 1) { /* B's rows contiguous: a vector and a part, or a part and zeros */
        for (int k = 0; k < kc; k++) {
            const float *src = b.p + (k0 + k) * b.rs + j0;
            v8 lo, hi = {0, 0, 0, 0, 0, 0, 0, 0};
            if (w >= 8) {
                lo = *(const v8u *)src;
                if (w == NR) hi = *(const v8u *)(src + 8);
                else load_part(&hi, src + 8, w - 8);
            } else load_part(&lo, src, w);
            *(v8 *)(bp + k * NR) = lo, *(v8 *)(bp + k * NR + 8) = hi;
        }
        return;
    }
    int j = 0, k8 = b.rs == 1 ? kc & ~7 : 0;
    for (; j + 8 <= w; j += 8) { /* B's columns contiguous (the weight rows): 8 x 8 blocks */
        const float *src = b.p + (j0 + j) * b.cs + k0;
        for (int k = 0; k < k8; k += 8) {
            v8 r[8];
            for (int i = 0; i < 8; i++) r[i] = *(const v8u *)(src + i * b.cs + k);
            transpose8(r);
            for (int i = 0; i < 8; i++) *(v8 *)(bp + (k + i) * NR + j) = r[i];
        }
        for (int i = 0; i < 8; i++)
            for (int k = k8; k < kc; k++) bp[k * NR + j + i] = src[i * b.cs + k * b.rs];
    }
    for (; j < w; j++) {
        const float *src = b.p + (j0 + j) * b.cs + k0 * b.rs;
        for (int k = 0; k < kc; k++) bp[k * NR + j] = src[k * b.rs];
    }
    for (; j < NR; j++)
        for (int k = 0; k < kc; k++) bp[k * NR + j] = 0;
}

/* Rows 0 .. mr - 1 of A (elements of a column next to each other: rs 1), columns
 * 0 .. kc - 1, as ap[k][MR1]. */
static inline __attribute__((always_inline)) void pack_rows(float *restrict ap, operand a,
                                                            int mr, int kc)
{
    const float *src = a.p;
    if (mr == MR1) /* two overlapping vectors a column */
        for (int k = 0; k < kc; k++, src += a.cs) {
            v8 lo = *(const v8u *)src, hi = *(const v8u *)(src + MR1 - 8);
            *(v8u *)(ap + k * MR1) = lo;
            *(v8u *)(ap + k * MR1 + MR1 - 8) = hi;
        }
    else
        for (int k = 0; k < kc; k++, src += a.cs)
            for (int i = 0; i < mr; i++) ap[k * MR1 + i] = src[i];
}

/* C[mr x w] = S + A[mr x kc] B[kc x w], w = 8 nv or (edge) less, the columns past w neither
 * read nor written: S's row i at s + i * lds (lds 0: one row for all, a bias), B's row k at
 * b + k * ldb (8 nv columns, zero past w); mr, nv and edge are constants where it is
 * inlined. Where S is C itself (lds not 0), often cold (a gradient slot), the products are
 * summed from zero and S added last, as BLAS adds C, so that its loads overlap the sums
 * instead of holding up the first of them (the paper step's H_c backward, ins_profile, one
 * thread: 3.83-4.09 ms a call with the sums started from S, 3.26-3.29 with S last,
 * 3.27-3.32 with OpenBLAS); a bias (in cache) starts the sums, which saves the adds where
 * they are short (gemm_bench, 128 x 3 -> 128: 0.87-0.89x OpenBLAS with the bias added
 * last). */
static inline __attribute__((always_inline)) void micro_kernel(int mr, int nv, int edge, int w,
                                                               float *c, ptrdiff_t ldc,
                                                               const float *s, ptrdiff_t lds,
                                                               operand a, const float *b,
                                                               ptrdiff_t ldb, int kc)
{
    v8 acc[MR1][2];
    int wl = edge ? w - 8 * (nv - 1) : 8, late = lds != 0; /* wl: columns in the last vector */
#pragma GCC unroll 12
    for (int i = 0; i < mr; i++) {
        if (late) {
            __builtin_prefetch(s + i * lds);
            __builtin_prefetch(s + i * lds + 8 * nv - 1);
            acc[i][0] = acc[i][1] = (v8){0, 0, 0, 0, 0, 0, 0, 0};
            continue;
        }
        if (nv == 2) acc[i][0] = *(const v8u *)s;
        if (edge) load_part(&acc[i][nv - 1], s + 8 * (nv - 1), wl);
        else acc[i][nv - 1] = *(const v8u *)(s + 8 * (nv - 1));
    }
    const float *ak = a.p;
    for (int k = 0; k < kc; k++, ak += a.cs, b += ldb) {
        v8 b0 = *(const v8u *)b, b1 = nv == 2 ? *(const v8u *)(b + 8) : b0;
#pragma GCC unroll 12
        for (int i = 0; i < mr; i++) {
            float x = ak[i * a.rs];
            acc[i][0] += x * b0;
            if (nv == 2) acc[i][1] += x * b1;
        }
    }
#pragma GCC unroll 12
    for (int i = 0; i < mr; i++) {
        v8 last = acc[i][nv - 1];
        if (late) {
            v8 start;
            if (edge) load_part(&start, s + i * lds + 8 * (nv - 1), wl);
            else start = *(const v8u *)(s + i * lds + 8 * (nv - 1));
            if (nv == 2) acc[i][0] += *(const v8u *)(s + i * lds);
            last += start;
        }
        if (nv == 2) *(v8u *)(c + i * ldc) = acc[i][0];
        if (edge) store_part(c + i * ldc + 8 * (nv - 1), &last, wl);
        else *(v8u *)(c + i * ldc + 8 * (nv - 1)) = last;
    }
}

#define MICRO(mr, nv) micro_kernel(mr, nv, edge, w, c, ldc, s, lds, a, b, ldb, kc)

/* mr rows (at most MR for nv 2, MR1 for nv 1) as kernels of 12, 8, 4, 2 and 1 rows (6, 4,
 * 2 and 1 for nv 2), each a constant; an element's operations are the same in any. */
static inline __attribute__((always_inline)) void micro_rows(int mr, int nv, int edge, int w,
                                                             float *c, ptrdiff_t ldc,
                                                             const float *s, ptrdiff_t lds,
                                                             operand a, const float *b,
                                                             ptrdiff_t ldb, int kc)
{
    while (mr > 0) {
        int p;
        if (nv == 2) {
            if (mr >= MR) p = MR, MICRO(MR, 2);
            else if (mr >= 4) p = 4, MICRO(4, 2);
            else if (mr >= 2) p = 2, MICRO(2, 2);
            else p = 1, MICRO(1, 2);
        } else {
            if (mr >= MR1) p = MR1, MICRO(MR1, 1);
            else if (mr >= 8) p = 8, MICRO(8, 1);
            else if (mr >= 4) p = 4, MICRO(4, 1);
            else if (mr >= 2) p = 2, MICRO(2, 1);
            else p = 1, MICRO(1, 1);
        }
        mr -= p, c += p * ldc, s += p * lds, a.p += p * a.rs;
    }
}

/* One block of C, mr rows and w columns (at most NR), from the start S (as
 * micro_kernel's). */
static inline __attribute__((always_inline)) void block(float *c, ptrdiff_t ldc,
                                                        const float *s, ptrdiff_t lds,
                                                        operand a, const float *b,
                                                        ptrdiff_t ldb, int kc, int mr, int w)
{
    int nv = w > 8 ? 2 : 1;
    if (w == 8 * nv) micro_rows(mr, nv, 0, w, c, ldc, s, lds, a, b, ldb, kc);
    else micro_rows(mr, nv, 1, w, c, ldc, s, lds, a, b, ldb, kc);
}

static const float zeros[NR];

/* C[m x nc] (row stride ldc) = S + A[m x kd] B[kd x nc]: S is C itself where start is NULL,
 * else start[j * start_cs] in every row (a bias, or zeros with start_cs 0). One panel of NR
 * columns of B at a time, KC of its rows, against every MR (MR1 at an edge 8 wide or less)
 * rows of A. Built for AVX-512 (x86-64-v4, twice the registers), AVX2 + FMA (x86-64-v3) and
 * the baseline, picked at load time as vector_kernel.h's loops are. */
VECTOR_KERNEL
static void small_gemm(float *c, ptrdiff_t ldc, const float *start, int start_cs, operand a,
                       operand b, int m, int nc, int kd)
{
    float bp[KC * NR] __attribute__((aligned(32)));
    int direct_b = b.cs == 1 && m <= DIRECT_ROWS && b.rs < DIRECT_STRIDE;
    for (int j0 = 0; j0 < nc; j0 += NR) {
        int w = min_int(nc - j0, NR), rows = w > 8 ? MR : MR1;
        int k0 = 0;
        do { /* once at least, so that kd = 0 still writes the start */
            int kc = min_int(kd - k0, KC);
            const float *bk = bp;
            ptrdiff_t ldb = NR;
            if (direct_b && w == NR) bk = b.p + k0 * b.rs + j0, ldb = b.rs;
            else pack_panel(bp, b, k0, kc, j0, w);
            for (int i0 = 0; i0 < m; i0 += rows) {
                int mr = min_int(m - i0, rows);
                operand ai = {a.p + i0 * a.rs + k0 * a.cs, a.rs, a.cs};
                float *ci = c + i0 * ldc + j0;
                const float *s = ci;
                ptrdiff_t lds = ldc;
                if (k0 == 0 && start) s = start + j0 * start_cs, lds = 0;
                block(ci, ldc, s, lds, ai, bk, ldb, kc, mr, w);
            }
            k0 += KC;
        } while (k0 < kd);
    }
}

/* small_gemm for an A whose elements are a row apart along k (dw's dout^T), with S = C:
 * MR1 rows of A at a time packed once (ap[k][MR1]), then every panel of B against them,
 * B's full panels in place (its rows contiguous), the last one packed once if narrower. */
VECTOR_KERNEL
static void small_gemm_rows(float *c, ptrdiff_t ldc, operand a, operand b, int m, int nc,
                            int kd)
{
    float bp[KC * NR] __attribute__((aligned(32)));
    float ap[KC * MR1] __attribute__((aligned(32)));
    int j_edge = nc / NR * NR; /* the narrow last panel's first column */
    for (int k0 = 0; k0 < kd; k0 += KC) {
        int kc = min_int(kd - k0, KC);
        if (j_edge < nc) pack_panel(bp, b, k0, kc, j_edge, nc - j_edge);
        for (int i0 = 0; i0 < m; i0 += MR1) {
            int mr = min_int(m - i0, MR1);
            operand ai = {a.p + i0 * a.rs + k0 * a.cs, a.rs, a.cs};
            pack_rows(ap, ai, mr, kc);
            for (int j0 = 0; j0 < nc; j0 += NR) {
                int w = min_int(nc - j0, NR);
                const float *bk = bp;
                ptrdiff_t ldb = NR;
                if (w == NR) bk = b.p + k0 * b.rs + j0 * b.cs, ldb = b.rs;
                float *ci = c + i0 * ldc + j0;
                if (w <= 8) {
                    block(ci, ldc, ci, ldc, (operand){ap, 1, MR1}, bk, ldb, kc, mr, w);
                    continue;
                }
                for (int i = 0; i < mr; i += MR) /* two blocks of MR rows */
                    block(ci + i * ldc, ldc, ci + i * ldc, ldc, (operand){ap + i, 1, MR1}, bk,
                          ldb, kc, min_int(mr - i, MR), w);
            }
        }
    }
}

void ins_small_gemm_forward(float *out, const float *in, const float *w, const float *bias,
                            int ldw, int n, int ix, int o)
{
    operand a = {in, ix, 1}, b = {w, 1, ldw}; /* B(k, j) = w[j][k] */
    small_gemm(out, o, bias ? bias : zeros, bias != NULL, a, b, n, o, ix);
}

void ins_small_gemm_backward_in(float *din, const float *dout, const float *w, int ldw, int n,
                                int ix, int o)
{
    operand a = {dout, o, 1}, b = {w, ldw, 1};
    small_gemm(din, ix, NULL, 0, a, b, n, ix, o);
}

void ins_small_gemm_backward_w(float *dw, const float *dout, const float *in, int ldw, int n,
                               int ix, int o)
{
    operand a = {dout, 1, o}, b = {in, ix, 1}; /* A(j, r) = dout[r][j] */
    small_gemm_rows(dw, ldw, a, b, o, ix, n);
}
