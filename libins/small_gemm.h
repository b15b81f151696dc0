/* Register-blocked products for the float build's small layers (small_gemm.c), which
 * OpenBLAS spends much of its time packing and dispatching. Private to libins;
 * ins_linear_forward/backward (layers.c) route the shapes where they win here. */
#ifndef INS_SMALL_GEMM_H
#define INS_SMALL_GEMM_H

/* The shapes are ins_linear_forward/backward's: in [n, ix], w [o, ldw] (its first ix
 * columns), bias [o] or NULL (zero), dout and out [n, o], dw [o, ldw] (its first ix columns;
 * the rest untouched). out = bias + in w^T (overwritten); din += dout w; dw += dout^T in.
 * Each element's products are summed one at a time in the order of the summed index (from
 * the bias in the forward; from zero, 256 at a time, each sum then added to the output in
 * the backward), so its bits depend on its own operands alone (not on its place in the
 * matrix, the other sides of the shape, or the thread or tile that computed it).
 * Thread-safe (stack buffers only). */
void ins_small_gemm_forward(float *out, const float *in, const float *w, const float *bias,
                            int ldw, int n, int ix, int o);
void ins_small_gemm_backward_in(float *din, const float *dout, const float *w, int ldw, int n,
                                int ix, int o);
void ins_small_gemm_backward_w(float *dw, const float *dout, const float *in, int ldw, int n,
                               int ix, int o);

#endif
