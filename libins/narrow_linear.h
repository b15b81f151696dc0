/* Products with at most INS_NARROW inputs or outputs, as plain loops (narrow_linear.c).
 * Private to libins; ins_linear_forward/backward (layers.c) route such shapes here. */
#ifndef INS_NARROW_LINEAR_H
#define INS_NARROW_LINEAR_H

#include "ins.h"

#define INS_NARROW 2

static inline int ins_is_narrow(int ix, int o)
{
    return ix > 0 && o > 0 && (ix <= INS_NARROW || o <= INS_NARROW);
}

/* The shapes are ins_linear_forward/backward's: in [n, ix], w [o, ldw] (its first ix
 * columns), dout and out [n, o]. Each adds its product into its output:
 * out += in w^T; din += dout w; dw += dout^T in. */
void ins_narrow_forward(ins_real *out, const ins_real *in, const ins_real *w, int ldw, int n,
                        int ix, int o);
void ins_narrow_backward_in(ins_real *din, const ins_real *dout, const ins_real *w, int ldw,
                            int n, int ix, int o);
void ins_narrow_backward_w(ins_real *dw, const ins_real *dout, const ins_real *in, int ldw,
                           int n, int ix, int o);

#endif
