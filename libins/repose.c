/* The repose pass (SPEC 1): canonical point -> H_c^-1 -> LBS -> H_d^-1 -> deformed point.
 * Closed form, no root finding, so every canonical vertex keeps its identity in every frame. */
#include "ins_impl.h"
#include "profile.h"

#include <string.h>


typedef struct {
    const ins_model *m;
    const ins_pose *pose;
    const ins_real *xc;
    ins_real *xd;
} repose_job;

static void repose_tile(void *p, ins_arena *ar, long tile, long start, int len)
{
    (void)tile;
    const repose_job *j = p;
    const ins_real *P = j->m->params;
    ins_real *q = ins_canonical_to_model(ar, j->m, j->xc + start * 3, len);
    INS_PROF_BEGIN(INS_PROF_REPOSE_PIN_C_INV, len);
    ins_pin_inverse(q, ar, P, &j->m->pin_c, j->pose->z, q, len);
    INS_PROF_END(INS_PROF_REPOSE_PIN_C_INV);
    INS_PROF_BEGIN(INS_PROF_REPOSE_LBS, len);
    ins_lbs_acts acts;
    const ins_real *w = ins_lbs_weights(&acts, ar, P, &j->m->lbs, q, len);
    ins_real *xp = ins_arena_alloc(ar, (size_t)len * 3);
    ins_lbs_blend(xp, NULL, w, q, (const ins_real(*)[12])j->pose->model_bones, j->m->lbs.joint, len,
                  j->m->lbs.n_bones);
    INS_PROF_END(INS_PROF_REPOSE_LBS);
    ins_real *xd = j->xd + start * 3;
    INS_PROF_BEGIN(INS_PROF_REPOSE_PIN_D_INV, len);
    ins_pin_inverse(xd, ar, P, &j->m->pin_d, j->pose->z, xp, len);
    INS_PROF_END(INS_PROF_REPOSE_PIN_D_INV);
    ins_affine_apply_n(xd, j->pose->to_world, xd, len);
}

ins_status ins_repose(const ins_model *m, const ins_pose *pose, const ins_real *xc, int n,
                      ins_real *xd)
{
    for (long i = 0; i < 3L * n; i++)
        if (!isfinite(xc[i]))
            return ins_fail(INS_ERR_INVALID, "canonical point %ld is not finite", i / 3);
    repose_job j = {m, pose, xc, xd};
    ins_for_each_tile(n, repose_tile, &j);
    return INS_OK;
}

typedef struct {
    const ins_model *m;
    const ins_pose *pose;
    const ins_real *xc;
    ins_real *w;
} weights_job;

static void weights_tile(void *p, ins_arena *ar, long tile, long start, int len)
{
    (void)tile;
    const weights_job *j = p;
    const ins_real *P = j->m->params;
    int J = j->m->cfg.n_bones, K = j->m->lbs.n_bones;
    ins_real *q = ins_canonical_to_model(ar, j->m, j->xc + start * 3, len);
    ins_pin_inverse(q, ar, P, &j->m->pin_c, j->pose->z, q, len);
    ins_lbs_acts acts;
    const ins_real *w = ins_lbs_weights(&acts, ar, P, &j->m->lbs, q, len);
    ins_real *out = j->w + (size_t)start * J; /* by skeleton joint: 0 outside the skinning joints */
    memset(out, 0, sizeof(ins_real) * (size_t)len * J);
    for (int r = 0; r < len; r++)
        for (int b = 0; b < K; b++) out[(size_t)r * J + j->m->lbs.joint[b]] = w[(size_t)r * K + b];
}

ins_status ins_skin_weights(const ins_model *m, const ins_pose *pose, const ins_real *xc, int n,
                            ins_real *w)
{
    for (long i = 0; i < 3L * n; i++)
        if (!isfinite(xc[i]))
            return ins_fail(INS_ERR_INVALID, "canonical point %ld is not finite", i / 3);
    ins_pose rest = {0};
    if (!pose) {
        ins_status s = ins_rest_pose_prepare(&rest, m);
        if (s) return s;
        pose = &rest;
    }
    weights_job j = {m, pose, xc, w};
    ins_for_each_tile(n, weights_tile, &j);
    if (pose == &rest) ins_pose_free(&rest);
    return INS_OK;
}
