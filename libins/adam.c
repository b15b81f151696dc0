/* Adam with the two learning-rate groups of Table 1 (PINs / rest), a linear warm-up from
 * warmup_factor * lr to lr, and clipping of the whole gradient's L2 norm. */
#include "ins_impl.h"
#include "vector_kernel.h"

#define ADAM_BETA1 0.9
#define ADAM_BETA2 0.999
#define ADAM_EPS 1e-8

/* The sum of squares in at most NORM_BLOCKS blocks, whose size depends only on n, their
 * sums added in block order: the same bits for any thread count. */
#define NORM_BLOCKS 1024

static double squared_norm(const ins_real *g, size_t n)
{
    size_t len = (n + NORM_BLOCKS - 1) / NORM_BLOCKS;
    len = len < 16384 ? 16384 : len;
    long nb = (long)((n + len - 1) / len);
    double part[NORM_BLOCKS], ss = 0;
#pragma omp parallel for schedule(static)
    for (long b = 0; b < nb; b++) {
        double s = 0;
        for (size_t i = (size_t)b * len; i < n && i < (size_t)(b + 1) * len; i++) s += (double)g[i] * g[i];
        part[b] = s;
    }
    for (long b = 0; b < nb; b++) ss += part[b];
    return ss;
}

#define ADAM_CHUNK 4096

/* One chunk's update, in the build's precision (float in the product, as PyTorch's Adam on
 * float tensors): vector square roots and divisions, where double's took 8 ms a step for
 * the paper preset's 1.8M parameters on one thread. */
VECTOR_KERNEL
static void adam_update(ins_real *restrict p, ins_real *restrict mo, ins_real *restrict vo,
                        const ins_real *restrict g, size_t n, ins_real clip, ins_real lr,
                        ins_real bc1, ins_real bc2)
{
    const ins_real b1 = (ins_real)ADAM_BETA1, b2 = (ins_real)ADAM_BETA2, eps = (ins_real)ADAM_EPS;
#pragma omp simd
    for (size_t i = 0; i < n; i++) {
        ins_real gi = g[i] * clip;
        ins_real mm = b1 * mo[i] + (1 - b1) * gi;
        ins_real vv = b2 * vo[i] + (1 - b2) * gi * gi;
        mo[i] = mm;
        vo[i] = vv;
        p[i] -= lr * (mm / bc1) / (r_sqrt(vv / bc2) + eps);
    }
}

void ins_model_set_progress(ins_model *m, double progress) { m->progress = progress; }

ins_status ins_adam_step(ins_model *m, double *grad_norm)
{
    const ins_config *c = &m->cfg;
    double norm = sqrt(squared_norm(m->grads, m->n_params));
    if (grad_norm) *grad_norm = norm;
    if (!isfinite(norm))
        return ins_fail(INS_ERR_NUMERIC, "the gradient is not finite at step %ld", m->step);
    double clip = c->clip_norm > 0 && norm > c->clip_norm ? c->clip_norm / norm : 1;
    long t = m->step + 1;
    double warm = c->warmup_steps > 0 && t < c->warmup_steps
                      ? c->warmup_factor + (1 - c->warmup_factor) * (double)t / c->warmup_steps
                      : 1;
    if (c->lr_final > 0) { /* cosine from 1 to lr_final over the run */
        double p = m->progress < 0 ? 0 : (m->progress > 1 ? 1 : m->progress);
        warm *= c->lr_final + (1 - c->lr_final) * 0.5 * (1 + cos(M_PI * p));
    }
    double bc1 = 1 - pow(ADAM_BETA1, (double)t), bc2 = 1 - pow(ADAM_BETA2, (double)t);
    /* elementwise in fixed chunks of each tensor: the same bits for any thread count */
    ins_real ck = (ins_real)clip, b1 = (ins_real)bc1, b2 = (ins_real)bc2;
#pragma omp parallel
    for (int k = 0; k < m->n_tensors; k++) {
        const ins_tensor_info *ti = &m->tensors[k];
        int pin = ti->part == INS_PART_PIN_C || ti->part == INS_PART_PIN_D;
        ins_real lr = (ins_real)((pin ? c->lr_pin : c->lr_rest) * warm);
        long chunks = (long)((ti->size + ADAM_CHUNK - 1) / ADAM_CHUNK);
#pragma omp for schedule(static) nowait
        for (long j = 0; j < chunks; j++) {
            size_t i = ti->offset + (size_t)j * ADAM_CHUNK, left = ti->offset + ti->size - i;
            adam_update(m->params + i, m->adam_m + i, m->adam_v + i, m->grads + i,
                        left < ADAM_CHUNK ? left : ADAM_CHUNK, ck, lr, b1, b2);
        }
    }
    m->step = t;
    return INS_OK;
}
