/* The occupancy network alone, at canonical points: what the canonical mesh is extracted
 * from (SPEC 7). */
#include "ins_impl.h"

#include <string.h>

typedef struct {
    const ins_model *m;
    const ins_real *z, *xc;
    ins_real *logit;
} occupancy_job;

static void occupancy_tile(void *p, ins_arena *ar, long tile, long start, int len)
{
    (void)tile;
    const occupancy_job *j = p;
    ins_mlp_acts acts;
    const ins_real *xm = ins_canonical_to_model(ar, j->m, j->xc + 3 * start, len);
    const ins_real *s = ins_mlp_forward(&acts, ar, j->m->params, &j->m->occ, xm, j->z, len);
    memcpy(j->logit + start, s, sizeof(ins_real) * len);
}

ins_status ins_occupancy(const ins_model *m, const ins_pose *pose, const ins_real *xc, int n,
                         ins_real *logit)
{
    for (long i = 0; i < 3L * n; i++)
        if (!isfinite(xc[i])) return ins_fail(INS_ERR_INVALID, "canonical point %ld is not finite", i / 3);
    ins_pose rest = {0};
    if (!pose && m->cfg.occ_pose_cond) { /* a pose-conditioned occupancy: at the rest pose */
        ins_status s = ins_rest_pose_prepare(&rest, m);
        if (s) return s;
        pose = &rest;
    }
    occupancy_job j = {m, pose ? pose->z : NULL, xc, logit};
    ins_for_each_tile(n, occupancy_tile, &j);
    if (pose == &rest) ins_pose_free(&rest);
    return INS_OK;
}
