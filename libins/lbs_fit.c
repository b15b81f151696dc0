/* Initialising the LBS network from known skin weights: fit softmax(scale * MLP(q)) to the
 * weights at rest-pose points by cross-entropy, with an Adam of its own, before training. */
#include "ins_impl.h"

#include <cblas.h>
#include <string.h>

#define FIT_BETA1 0.9
#define FIT_BETA2 0.999
#define FIT_EPS 1e-8

ins_status ins_lbs_fit(ins_model *m, const ins_real *points, const ins_real *weights, int n,
                       int steps, ins_real lr, double *loss)
{
    const ins_lbs *l = &m->lbs;
    int J = m->cfg.n_bones, K = l->n_bones; /* weights by skeleton joint, the network's by bone */
    if (l->rigid) return ins_fail(INS_ERR_INVALID, "the %s variant has no LBS network to initialise",
                                  ins_variant_name(m->cfg.variant));
    if (n < 1 || steps < 1) return ins_fail(INS_ERR_INVALID, "nothing to fit the skin weights to");
    for (long i = 0; i < (long)n * J; i++)
        if (!(weights[i] >= 0) || !isfinite(weights[i]))
            return ins_fail(INS_ERR_INVALID, "skin weight %ld of vertex %ld is not a finite non-negative number",
                            i % J, i / J);
    for (long i = 0; i < 3L * n; i++)
        if (!isfinite(points[i])) return ins_fail(INS_ERR_INVALID, "rest vertex %ld is not finite", i / 3);
    openblas_set_num_threads(1);
    size_t np = m->n_params;
    ins_real *G = calloc(np, sizeof *G), *M1 = calloc(np, sizeof *M1), *M2 = calloc(np, sizeof *M2);
    ins_real *target = calloc((size_t)n * K, sizeof(ins_real));
    if (!G || !M1 || !M2 || !target) {
        free(G), free(M1), free(M2), free(target);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    for (int r = 0; r < n; r++) { /* rows normalised: weights of a vertex sum to one */
        double sum = 0;
        for (int b = 0; b < J; b++) sum += weights[(size_t)r * J + b];
        /* a joint outside the skinning joints gives its weight to its skinning ancestor;
         * a vertex with no weight at all: uniform over the skinning joints */
        for (int b = 0; sum > 0 && b < J; b++)
            target[(size_t)r * K + m->skin_of[b]] += weights[(size_t)r * J + b] / sum;
        for (int k = 0; sum <= 0 && k < K; k++) target[(size_t)r * K + k] = (ins_real)1 / K;
    }
    ins_arena ar = {0}, keep = {0};
    points = ins_canonical_to_model(&keep, m, points, n);
    double ce = 0;
    for (int t = 1; t <= steps; t++) {
        ins_arena_reset(&ar);
        memset(G, 0, sizeof *G * np);
        ins_lbs_acts acts;
        const ins_real *w = ins_lbs_weights(&acts, &ar, m->params, l, points, n);
        ins_real *dlog = ins_arena_alloc(&ar, (size_t)n * K);
        ce = 0;
        for (size_t i = 0; i < (size_t)n * K; i++) {
            /* d CE / d logit = scale (w - target) for softmax(scale * logit) */
            ce -= target[i] > 0 ? target[i] * log(fmax(w[i], 1e-30)) : 0;
            dlog[i] = l->scale * (w[i] - target[i]) / n;
        }
        ce /= n;
        ins_mlp_backward(NULL, G, NULL, dlog, &acts.net, &ar, m->params, &l->net, points, NULL, n);
        double bc1 = 1 - pow(FIT_BETA1, t), bc2 = 1 - pow(FIT_BETA2, t);
        for (int k = 0; k < m->n_tensors; k++) {
            const ins_tensor_info *ti = &m->tensors[k];
            if (ti->part != INS_PART_LBS) continue;
            for (size_t i = ti->offset; i < ti->offset + ti->size; i++) {
                double g = G[i];
                M1[i] = (ins_real)(FIT_BETA1 * M1[i] + (1 - FIT_BETA1) * g);
                M2[i] = (ins_real)(FIT_BETA2 * M2[i] + (1 - FIT_BETA2) * g * g);
                m->params[i] -= (ins_real)(lr * (M1[i] / bc1) / (sqrt(M2[i] / bc2) + FIT_EPS));
            }
        }
    }
    ins_arena_free(&ar);
    ins_arena_free(&keep);
    free(G), free(M1), free(M2), free(target);
    if (loss) *loss = ce;
    return isfinite(ce) ? INS_OK : ins_fail(INS_ERR_NUMERIC, "fitting the skin weights diverged");
}
