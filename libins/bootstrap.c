/* SNARF's bootstrap losses (see ins.h): they give the canonical occupancy a body along the
 * bones and every bone the skin around its joint before the occupancy loss can tell the
 * bones apart. Without them the LBS network starts with one bone everywhere and the
 * occupancy from noise, and SNARF's official training does not converge (Fast-SNARF made
 * them mandatory). Small: a few hundred points, one thread. */
#include "ins_impl.h"

#include <cblas.h>
#include <string.h>

#define POINTS_PER_BONE 5
#define JITTER 0.1

static double clamp01(double t)
{
    return t < 0 ? 0 : (t > 1 ? 1 : t);
}

/* BCE of the canonical occupancy at jittered points along every bone of the skinning
 * skeleton, target inside: a joint outside it (an end site, a helper, a camera) may lie off
 * the body and must not pull the surface there. */
static ins_status bone_occupancy(ins_model *m, ins_arena *ar, int F, const ins_real *bones,
                                 ins_rng *r, double *loss)
{
    int J = m->cfg.n_bones, K = m->n_skin, nb = 0;
    for (int b = 0; b < K; b++) nb += m->skin_parents[b] >= 0;
    *loss = 0;
    if (nb == 0) return INS_OK; /* one joint, no bone */
    int n = nb * POINTS_PER_BONE;
    ins_real *x = ins_arena_alloc(ar, (size_t)n * 3), *ds = ins_arena_alloc(ar, n);
    ins_real *dz = ins_arena_zalloc(ar, (size_t)m->cfg.pose_dim + 1);
    const float *j = m->skin_model_joints;
    double total = 0;
    for (int f = 0; f < F; f++) {
        int k = 0;
        for (int b = 0; b < K; b++) {
            int p = m->skin_parents[b];
            if (p < 0) continue;
            for (int i = 0; i < POINTS_PER_BONE; i++, k++) {
                double t = clamp01((double)i / (POINTS_PER_BONE - 1) + JITTER * ins_rng_normal(r));
                for (int a = 0; a < 3; a++) x[3 * k + a] = (ins_real)(j[3 * p + a] + t * (j[3 * b + a] - j[3 * p + a]));
            }
        }
        ins_pose pose = {0};
        const ins_real *z = NULL;
        if (m->cfg.occ_pose_cond) {
            ins_status s = ins_pose_prepare(&pose, m, bones + (size_t)f * J * 12);
            if (s) return s;
            z = pose.z;
        }
        ins_mlp_acts acts;
        const ins_real *s = ins_mlp_forward(&acts, ar, m->params, &m->occ, x, z, n);
        for (int i = 0; i < n; i++) { /* BCE(s, 1) = softplus(-s); d/ds = sigmoid(s) - 1 */
            double si = s[i];
            total += fmax(-si, 0) + log1p(exp(-fabs(si)));
            ds[i] = (ins_real)(INS_BOOTSTRAP_OCC_WEIGHT * (1 / (1 + exp(-si)) - 1) / ((double)n * F));
        }
        if (z) memset(dz, 0, sizeof(ins_real) * m->cfg.pose_dim);
        ins_mlp_backward(NULL, m->grads, z ? dz : NULL, ds, &acts, ar, m->params, &m->occ, x, z, n);
        if (z) {
            ins_bone_encoder_backward(m->grads, dz, &pose, m);
            ins_pose_free(&pose);
        }
    }
    *loss = total / ((double)n * F);
    return INS_OK;
}

/* MSE of the LBS weights at the joints: own bone at each joint, the parent's at a child,
 * a joint outside the skinning joints counting as its nearest skinning ancestor.
 * With bootstrap_nearest also at points spread around every bone, on the nearest bone:
 * SNARF's joint targets fix the weights at 2J points only, and the occupancy loss alone
 * does not carry them to the rest of the body in a short run (docs/RESULTS.md). */
static void joint_weights(ins_model *m, ins_arena *ar, ins_rng *r, double *loss)
{
    int J = m->cfg.n_bones, K = m->n_skin, n = 0;
    *loss = 0;
    if (m->lbs.rigid) return;
    int spread = m->cfg.bootstrap_nearest ? INS_BOOTSTRAP_NEAREST_POINTS : 0;
    size_t cap = (size_t)2 * J + (size_t)K * spread;
    ins_real *q = ins_arena_alloc(ar, cap * 3);
    int *owner = (int *)ins_arena_alloc(ar, cap);
    const float *j = m->model_joints, *sj = m->skin_model_joints;
    for (int b = 0; b < J; b++, n++) {
        for (int a = 0; a < 3; a++) q[3 * n + a] = j[3 * b + a];
        owner[n] = m->skin_of[b];
    }
    for (int b = 0; b < J; b++)
        if (m->parents[b] >= 0) {
            for (int a = 0; a < 3; a++) q[3 * n + a] = j[3 * b + a];
            owner[n++] = m->skin_of[m->parents[b]];
        }
    for (int b = 0; b < K; b++) { /* along the bone from its parent (a ball for the root) */
        int p = m->skin_parents[b] >= 0 ? m->skin_parents[b] : b;
        for (int i = 0; i < spread; i++, n++) {
            double t = ins_rng_uniform(r);
            for (int a = 0; a < 3; a++)
                q[3 * n + a] = (ins_real)(sj[3 * p + a] + t * (sj[3 * b + a] - sj[3 * p + a]) +
                                          INS_BOOTSTRAP_NEAREST_SPREAD * ins_rng_normal(r));
            owner[n] = ins_nearest_bone(sj, m->skin_parents, K, q + 3 * n);
        }
    }
    ins_lbs_acts acts;
    const ins_real *w = ins_lbs_weights(&acts, ar, m->params, &m->lbs, q, n);
    ins_real *dw = ins_arena_alloc(ar, (size_t)n * K), *dl = ins_arena_alloc(ar, (size_t)n * K);
    double total = 0, count = (double)n * K;
    for (int i = 0; i < n; i++)
        for (int b = 0; b < K; b++) {
            double e = w[(size_t)i * K + b] - (b == owner[i]);
            total += e * e;
            dw[(size_t)i * K + b] = (ins_real)(INS_BOOTSTRAP_SKIN_WEIGHT * 2 * e / count);
        }
    ins_softmax_backward(dl, dw, w, m->lbs.scale, n, K);
    ins_mlp_backward(NULL, m->grads, NULL, dl, &acts.net, ar, m->params, &m->lbs.net, q, NULL, n);
    *loss = total / count;
}

ins_status ins_bootstrap_backward(ins_model *m, int F, const ins_real *bones, uint64_t seed,
                                  double *loss_occ, double *loss_weights)
{
    if (F < 1) return ins_fail(INS_ERR_INVALID, "the bootstrap needs at least one frame");
    openblas_set_num_threads(1);
    ins_arena ar = {0};
    ins_rng r = {seed};
    double lo = 0, lw = 0;
    ins_status s = bone_occupancy(m, &ar, F, bones, &r, &lo);
    if (!s) joint_weights(m, &ar, &r, &lw);
    ins_arena_free(&ar);
    if (loss_occ) *loss_occ = lo;
    if (loss_weights) *loss_weights = lw;
    return s;
}
