/* Adam with the two learning-rate groups of Table 1 (PINs / rest), a linear warm-up from
 * warmup_factor * lr to lr, and clipping of the whole gradient's L2 norm. */
#include "ins_impl.h"

#include <stdlib.h>

#define ADAM_BETA1 0.9
#define ADAM_BETA2 0.999
#define ADAM_EPS 1e-8

/* Blocks of a fixed size, their sums added in block order: the same bits for any thread
 * count. */
#define NORM_BLOCK 16384

static double squared_norm(const ins_real *g, size_t n)
{
    long nb = (long)((n + NORM_BLOCK - 1) / NORM_BLOCK);
    double part[64], *parts = nb <= 64 ? part : malloc(sizeof(double) * (size_t)nb), ss = 0;
    if (!parts) { /* out of memory: the same sums, one thread */
        for (long b = 0; b < nb; b++) {
            double s = 0;
            for (size_t i = (size_t)b * NORM_BLOCK; i < n && i < (size_t)(b + 1) * NORM_BLOCK; i++) s += (double)g[i] * g[i];
            ss += s;
        }
        return ss;
    }
#pragma omp parallel for schedule(static)
    for (long b = 0; b < nb; b++) {
        double s = 0;
        for (size_t i = (size_t)b * NORM_BLOCK; i < n && i < (size_t)(b + 1) * NORM_BLOCK; i++) s += (double)g[i] * g[i];
        parts[b] = s;
    }
    for (long b = 0; b < nb; b++) ss += parts[b];
    if (parts != part) free(parts);
    return ss;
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
    /* elementwise, so any split over threads gives the same bits */
#pragma omp parallel
    for (int k = 0; k < m->n_tensors; k++) {
        const ins_tensor_info *ti = &m->tensors[k];
        int pin = ti->part == INS_PART_PIN_C || ti->part == INS_PART_PIN_D;
        double lr = (pin ? c->lr_pin : c->lr_rest) * warm;
        ins_real *p = m->params, *mo = m->adam_m, *vo = m->adam_v;
        const ins_real *gr = m->grads;
#pragma omp for simd schedule(static) nowait
        for (size_t i = ti->offset; i < ti->offset + ti->size; i++) {
            double g = gr[i] * clip;
            double mm = ADAM_BETA1 * mo[i] + (1 - ADAM_BETA1) * g;
            double vv = ADAM_BETA2 * vo[i] + (1 - ADAM_BETA2) * g * g;
            mo[i] = (ins_real)mm;
            vo[i] = (ins_real)vv;
            p[i] -= (ins_real)(lr * (mm / bc1) / (sqrt(vv / bc2) + ADAM_EPS));
        }
    }
    m->step = t;
    return INS_OK;
}
