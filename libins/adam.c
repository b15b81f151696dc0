/* Adam with the two learning-rate groups of Table 1 (PINs / rest), a linear warm-up from
 * warmup_factor * lr to lr, and clipping of the whole gradient's L2 norm. */
#include "ins_impl.h"

#define ADAM_BETA1 0.9
#define ADAM_BETA2 0.999
#define ADAM_EPS 1e-8

void ins_model_set_progress(ins_model *m, double progress) { m->progress = progress; }

ins_status ins_adam_step(ins_model *m, double *grad_norm)
{
    const ins_config *c = &m->cfg;
    double ss = 0;
    for (size_t i = 0; i < m->n_params; i++) ss += (double)m->grads[i] * m->grads[i];
    double norm = sqrt(ss);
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
    for (int k = 0; k < m->n_tensors; k++) {
        const ins_tensor_info *ti = &m->tensors[k];
        int pin = ti->part == INS_PART_PIN_C || ti->part == INS_PART_PIN_D;
        double lr = (pin ? c->lr_pin : c->lr_rest) * warm;
        for (size_t i = ti->offset; i < ti->offset + ti->size; i++) {
            double g = m->grads[i] * clip;
            double mm = ADAM_BETA1 * m->adam_m[i] + (1 - ADAM_BETA1) * g;
            double vv = ADAM_BETA2 * m->adam_v[i] + (1 - ADAM_BETA2) * g * g;
            m->adam_m[i] = (ins_real)mm;
            m->adam_v[i] = (ins_real)vv;
            m->params[i] -= (ins_real)(lr * (mm / bc1) / (sqrt(vv / bc2) + ADAM_EPS));
        }
    }
    m->step = t;
    return INS_OK;
}
