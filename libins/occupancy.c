/* The occupancy network alone, at canonical points: what the canonical mesh is extracted
 * from (SPEC 7). */
#include "ins_impl.h"

#include <cblas.h>
#include <omp.h>
#include <string.h>

ins_status ins_occupancy(const ins_model *m, const ins_pose *pose, const ins_real *xc, int n,
                         ins_real *logit)
{
    for (long i = 0; i < 3L * n; i++)
        if (!isfinite(xc[i])) return ins_fail(INS_ERR_INVALID, "canonical point %ld is not finite", i / 3);
    ins_pose rest = {0};
    if (!pose && m->cfg.occ_pose_cond) { /* a pose-conditioned occupancy: at the rest pose */
        ins_real bones[INS_MAX_BONES * 12] = {0};
        for (int b = 0; b < m->cfg.n_bones; b++) bones[12 * b] = bones[12 * b + 5] = bones[12 * b + 10] = 1;
        ins_status s = ins_pose_prepare(&rest, m, bones);
        if (s) return s;
        pose = &rest;
    }
    const ins_real *z = pose ? pose->z : NULL;
    openblas_set_num_threads(1);
    int n_tiles = (n + INS_TILE - 1) / INS_TILE;
#pragma omp parallel
    {
        ins_arena *ar = ins_thread_arena();
#pragma omp for schedule(dynamic, 1)
        for (int t = 0; t < n_tiles; t++) {
            long start = (long)t * INS_TILE;
            int len = n - start < INS_TILE ? (int)(n - start) : INS_TILE;
            ins_arena_reset(ar);
            ins_mlp_acts acts;
            const ins_real *s = ins_mlp_forward(&acts, ar, m->params, &m->occ, xc + 3 * start, z, len);
            memcpy(logit + start, s, sizeof(ins_real) * len);
        }
    }
    if (pose == &rest) ins_pose_free(&rest);
    return INS_OK;
}
