/* A multilayer perceptron over rows, with the pose code as an optional per-call input of
 * the first layer. Because the pose code is the same for every row of a call, its part of
 * the first layer is folded into the bias once per call instead of once per row. */
#include "ins_impl.h"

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
    if (a == INS_ACT_SOFTPLUS) ins_softplus_forward(out, pre, m->beta, n);
    else if (a == INS_ACT_SINE) ins_sine_forward(out, pre, m->omega, n);
}

/* bias + W[:, ix:] cond: the first layer's bias for this call. */
static const ins_real *first_bias(ins_arena *ar, const ins_real *P, const ins_mlp *m,
                                  const ins_real *cond)
{
    const ins_linear *L = &m->lin[0];
    if (m->cond_dim == 0) return P + L->b;
    int ix = L->in - m->cond_dim;
    ins_real *b = ins_arena_alloc(ar, L->out);
    for (int o = 0; o < L->out; o++) {
        const ins_real *w = P + L->w + (size_t)o * L->in + ix;
        ins_real s = P[L->b + o];
        for (int j = 0; j < m->cond_dim; j++) s += w[j] * cond[j];
        b[o] = s;
    }
    return b;
}

const ins_real *ins_mlp_forward(ins_mlp_acts *acts, ins_arena *ar, const ins_real *P,
                                const ins_mlp *m, const ins_real *in, const ins_real *cond,
                                int n)
{
    const ins_real *x = in;
    for (int i = 0; i < m->n_layers; i++) {
        const ins_linear *L = &m->lin[i];
        int ix = i == 0 ? L->in - m->cond_dim : L->in;
        const ins_real *bias = i == 0 ? first_bias(ar, P, m, cond) : P + L->b;
        ins_real *pre = ins_arena_alloc(ar, (size_t)n * L->out);
        ins_linear_forward(pre, x, P + L->w, L->in, bias, n, ix, L->out);
        ins_act a = layer_act(m, i);
        ins_real *post = pre;
        if (a != INS_ACT_NONE) {
            post = ins_arena_alloc(ar, (size_t)n * L->out);
            act_forward(post, pre, m, a, (size_t)n * L->out);
        }
        acts->pre[i] = pre;
        acts->post[i] = post;
        x = post;
    }
    return x;
}

void ins_mlp_backward(ins_real *din, ins_real *G, ins_real *dcond, const ins_real *dout,
                      const ins_mlp_acts *acts, ins_arena *ar, const ins_real *P,
                      const ins_mlp *m, const ins_real *in, const ins_real *cond, int n)
{
    const ins_real *dpost = dout;
    for (int i = m->n_layers - 1; i >= 0; i--) {
        const ins_linear *L = &m->lin[i];
        size_t len = (size_t)n * L->out;
        ins_act a = layer_act(m, i);
        const ins_real *dpre = dpost;
        if (a != INS_ACT_NONE) {
            ins_real *d = ins_arena_alloc(ar, len);
            if (a == INS_ACT_SOFTPLUS) ins_softplus_backward(d, dpost, acts->pre[i], m->beta, len);
            else ins_sine_backward(d, dpost, acts->pre[i], m->omega, len);
            dpre = d;
        }
        int ix = i == 0 ? L->in - m->cond_dim : L->in;
        const ins_real *x = i == 0 ? in : acts->post[i - 1];
        ins_real *dx = NULL;
        if (i > 0) dx = ins_arena_zalloc(ar, (size_t)n * ix);
        else dx = din;
        ins_linear_backward(dx, G ? G + L->w : NULL, G ? G + L->b : NULL, dpre, x, P + L->w,
                            L->in, n, ix, L->out);
        if (i == 0 && m->cond_dim > 0 && (G || dcond)) {
            /* the pose code's columns see the column sums of dpre */
            ins_real *colsum = ins_arena_zalloc(ar, L->out);
            for (int r = 0; r < n; r++)
                for (int o = 0; o < L->out; o++) colsum[o] += dpre[(size_t)r * L->out + o];
            for (int o = 0; o < L->out; o++) {
                const ins_real *w = P + L->w + (size_t)o * L->in + ix;
                for (int j = 0; j < m->cond_dim; j++) {
                    if (G) G[L->w + (size_t)o * L->in + ix + j] += colsum[o] * cond[j];
                    if (dcond) dcond[j] += w[j] * colsum[o];
                }
            }
        }
        dpost = dx;
    }
}
