/* A multilayer perceptron over rows, with three options SNARF's networks need:
 * - a per-call vector (the pose code) entering one layer as its last inputs; it is the same
 *   for every row of a call, so its part of that layer is folded into the bias once per call
 *   instead of once per row;
 * - a skip connection: one layer's input is [previous output, the MLP's input] / sqrt 2;
 * - weight normalisation: a layer's weight is W = g v / |v| per output row, with v and g
 *   the parameters (PyTorch's weight_norm, dim 0). W is formed once per call. */
#include "ins_impl.h"
#include "profile.h"
#include "vector_kernel.h"

#include <string.h>

int ins_mlp_out(const ins_mlp *m)
{
    return m->lin[m->n_layers - 1].out;
}

static ins_act layer_act(const ins_mlp *m, int i)
{
    return i == m->n_layers - 1 ? m->last_act : m->act;
}

static void act_forward(ins_real *out, const ins_real *pre, const ins_mlp *m, ins_act a,
                        size_t n)
{
    INS_PROF_LEAF_BEGIN(t0);
    if (a == INS_ACT_SOFTPLUS) ins_softplus_forward(out, pre, m->beta, n);
    else if (a == INS_ACT_SINE) ins_sine_forward(out, pre, m->omega, n);
    INS_PROF_LEAF_END(t0, INS_PROF_ACT, 0);
}

/* Inputs of layer i that come per row (the rest are the per-call vector). */
static int row_inputs(const ins_mlp *m, int i)
{
    return m->lin[i].in - (i == m->cond_layer ? m->cond_dim : 0);
}

/* The MLP's own input width (without the per-call vector). */
static int mlp_inputs(const ins_mlp *m)
{
    return row_inputs(m, 0);
}

/* 1/sqrt 2 on everything entering the skip layer (as SNARF's network), 1 elsewhere. */
static ins_real input_scale(const ins_mlp *m, int i)
{
    return m->skip_layer > 0 && i == m->skip_layer ? (ins_real)0.70710678118654752440 : 1;
}

/* The sums below run once per call, not per row, but in a serial chain they cost as much
 * as a narrow layer's product: in vector lanes (a fixed order, whatever the threads). */
VECTOR_KERNEL
static double dot_double(const ins_real *a, const ins_real *b, int n)
{
    double s = 0;
#pragma omp simd reduction(+ : s)
    for (int j = 0; j < n; j++) s += (double)a[j] * b[j];
    return s;
}

VECTOR_KERNEL
static ins_real dot(const ins_real *a, const ins_real *b, int n)
{
    ins_real s = 0;
#pragma omp simd reduction(+ : s)
    for (int j = 0; j < n; j++) s += a[j] * b[j];
    return s;
}

static const ins_real *layer_weights(ins_arena *ar, const ins_real *P, const ins_linear *L)
{
    if (!L->wn) return P + L->w;
    ins_real *w = ins_arena_alloc(ar, (size_t)L->out * L->in);
    for (int o = 0; o < L->out; o++) {
        const ins_real *v = P + L->w + (size_t)o * L->in;
        double s = dot_double(v, v, L->in);
        ins_real k = s > 0 ? (ins_real)(P[L->g + o] / sqrt(s)) : 0;
        for (int j = 0; j < L->in; j++) w[(size_t)o * L->in + j] = k * v[j];
    }
    return w;
}

/* bias + scale W[:, ix:] cond: layer i's bias for this call. */
static const ins_real *layer_bias(ins_arena *ar, const ins_real *P, const ins_mlp *m, int i,
                                  const ins_real *W, const ins_real *cond)
{
    const ins_linear *L = &m->lin[i];
    if (m->cond_dim == 0 || i != m->cond_layer) return P + L->b;
    int ix = row_inputs(m, i);
    ins_real sc = input_scale(m, i);
    ins_real *b = ins_arena_alloc(ar, L->out);
    for (int o = 0; o < L->out; o++)
        b[o] = P[L->b + o] + sc * dot(W + (size_t)o * L->in + ix, cond, m->cond_dim);
    return b;
}

const ins_real *ins_mlp_forward(ins_mlp_acts *acts, ins_arena *ar, const ins_real *P,
                                const ins_mlp *m, const ins_real *in, const ins_real *cond,
                                int n)
{
    const ins_real *x = in;
    int d_in = mlp_inputs(m);
    for (int i = 0; i < m->n_layers; i++) {
        const ins_linear *L = &m->lin[i];
        int ix = row_inputs(m, i);
        const ins_real *W = layer_weights(ar, P, L);
        if (m->skip_layer > 0 && i == m->skip_layer) {
            ins_real *cat = ins_arena_alloc(ar, (size_t)n * ix), sc = input_scale(m, i);
            int np = ix - d_in;
            for (int r = 0; r < n; r++) {
                for (int j = 0; j < np; j++) cat[(size_t)r * ix + j] = sc * x[(size_t)r * np + j];
                for (int j = 0; j < d_in; j++) cat[(size_t)r * ix + np + j] = sc * in[(size_t)r * d_in + j];
            }
            x = cat;
        }
        ins_real *pre = ins_arena_alloc(ar, (size_t)n * L->out);
        ins_linear_forward(pre, x, W, L->in, layer_bias(ar, P, m, i, W, cond), n, ix, L->out);
        ins_act a = layer_act(m, i);
        ins_real *post = pre;
        if (a != INS_ACT_NONE) {
            post = ins_arena_alloc(ar, (size_t)n * L->out);
            act_forward(post, pre, m, a, (size_t)n * L->out);
        }
        acts->in[i] = x;
        acts->w[i] = W;
        acts->pre[i] = pre;
        acts->post[i] = post;
        x = post;
    }
    return x;
}

/* The per-call vector's columns of a layer (its weights wc, rows ld apart): their weight
 * gradient dwc (or NULL) and the vector's gradient dcond (or NULL) from dpre's column sums.
 * In lanes across the vector, each element's operations those of the plain loop. */
VECTOR_KERNEL
static void cond_columns_backward(ins_real *dwc, ins_real *dcond, const ins_real *wc,
                                  const ins_real *colsum, const ins_real *cond, ins_real sc,
                                  int out, int ld, int cond_dim)
{
    for (int o = 0; o < out; o++) {
        const ins_real *w = wc + (size_t)o * ld;
        ins_real *dw = dwc ? dwc + (size_t)o * ld : NULL;
        if (dw) {
#pragma omp simd
            for (int j = 0; j < cond_dim; j++) dw[j] += sc * colsum[o] * cond[j];
        }
        if (dcond) {
#pragma omp simd
            for (int j = 0; j < cond_dim; j++) dcond[j] += sc * w[j] * colsum[o];
        }
    }
}

/* dW (the effective weight's gradient) into the gradients of v and g. */
static void weight_norm_backward(ins_real *G, const ins_real *P, const ins_linear *L,
                                 const ins_real *dW)
{
    for (int o = 0; o < L->out; o++) {
        const ins_real *v = P + L->w + (size_t)o * L->in, *d = dW + (size_t)o * L->in;
        double s = dot_double(v, v, L->in), dv = dot_double(d, v, L->in);
        if (s <= 0) continue;
        double nv = sqrt(s), g = P[L->g + o], u = dv / nv; /* dL/dg = dW . v/|v| */
        G[L->g + o] += (ins_real)u;
        for (int j = 0; j < L->in; j++)
            G[L->w + (size_t)o * L->in + j] += (ins_real)(g / nv * (d[j] - u * v[j] / nv));
    }
}

void ins_mlp_backward(ins_real *din, ins_real *G, ins_real *dcond, const ins_real *dout,
                      const ins_mlp_acts *acts, ins_arena *ar, const ins_real *P,
                      const ins_mlp *m, const ins_real *in, const ins_real *cond, int n)
{
    (void)in; /* the forward saved every layer's input, the first included */
    const ins_real *dpost = dout;
    int d_in = mlp_inputs(m);
    for (int i = m->n_layers - 1; i >= 0; i--) {
        const ins_linear *L = &m->lin[i];
        size_t len = (size_t)n * L->out;
        ins_act a = layer_act(m, i);
        const ins_real *dpre = dpost;
        if (a != INS_ACT_NONE) {
            ins_real *d = ins_arena_alloc(ar, len);
            INS_PROF_LEAF_BEGIN(t0);
            if (a == INS_ACT_SOFTPLUS) ins_softplus_backward(d, dpost, acts->pre[i], m->beta, len);
            else ins_sine_backward(d, dpost, acts->pre[i], m->omega, len);
            INS_PROF_LEAF_END(t0, INS_PROF_ACT, 0);
            dpre = d;
        }
        int ix = row_inputs(m, i), skip = m->skip_layer > 0 && i == m->skip_layer;
        const ins_real *W = acts->w[i];
        ins_real *dW = NULL;
        if (G) dW = L->wn ? ins_arena_zalloc(ar, (size_t)L->out * L->in) : G + L->w;
        ins_real *dx = i == 0 && !skip ? din : ins_arena_zalloc(ar, (size_t)n * ix);
        ins_linear_backward(dx, dW, G ? G + L->b : NULL, dpre, acts->in[i], W, L->in, n, ix, L->out);
        if (i == m->cond_layer && m->cond_dim > 0 && (G || dcond)) {
            /* the per-call vector's columns see the column sums of dpre */
            ins_real *colsum = ins_arena_zalloc(ar, L->out);
            ins_add_column_sums(colsum, dpre, n, L->out);
            cond_columns_backward(dW ? dW + ix : NULL, dcond, W + ix, colsum, cond,
                                  input_scale(m, i), L->out, L->in, m->cond_dim);
        }
        if (G && L->wn) weight_norm_backward(G, P, L, dW);
        if (skip) { /* split the concatenated input's gradient */
            ins_real sc = input_scale(m, i);
            int np = ix - d_in;
            ins_real *dprev = ins_arena_alloc(ar, (size_t)n * np);
            for (int r = 0; r < n; r++) {
                for (int j = 0; j < np; j++) dprev[(size_t)r * np + j] = sc * dx[(size_t)r * ix + j];
                if (din)
                    for (int j = 0; j < d_in; j++) din[(size_t)r * d_in + j] += sc * dx[(size_t)r * ix + np + j];
            }
            dx = dprev;
        }
        dpost = dx;
    }
}
