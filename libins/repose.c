/* The repose pass (SPEC 1): canonical point -> H_c^-1 -> LBS -> H_d^-1 -> deformed point.
 * Closed form, no root finding, so every canonical vertex keeps its identity in every frame. */
#include "ins_impl.h"

#include <cblas.h>
#include <omp.h>

ins_status ins_repose(const ins_model *m, const ins_pose *pose, const ins_real *xc, int n,
                      ins_real *xd)
{
    for (long i = 0; i < 3L * n; i++)
        if (!isfinite(xc[i]))
            return ins_fail(INS_ERR_INVALID, "canonical point %ld is not finite", i / 3);
    openblas_set_num_threads(1);
    const ins_real *P = m->params;
    const ins_real(*bones)[12] = (const ins_real(*)[12])pose->bones;
    int n_tiles = (n + INS_TILE - 1) / INS_TILE;
#pragma omp parallel
    {
        ins_arena *ar = ins_thread_arena();
#pragma omp for schedule(dynamic, 1)
        for (int t = 0; t < n_tiles; t++) {
            long start = (long)t * INS_TILE;
            int len = n - start < INS_TILE ? (int)(n - start) : INS_TILE;
            ins_arena_reset(ar);
            ins_real *q = ins_arena_alloc(ar, (size_t)len * 3);
            ins_pin_inverse(q, ar, P, &m->pin_c, pose->z, xc + start * 3, len);
            ins_lbs_acts acts;
            const ins_real *w = ins_lbs_weights(&acts, ar, P, &m->lbs, q, len);
            ins_real *xp = ins_arena_alloc(ar, (size_t)len * 3);
            ins_lbs_blend(xp, NULL, w, q, bones, len, m->cfg.n_bones);
            ins_pin_inverse(xd + start * 3, ar, P, &m->pin_d, pose->z, xp, len);
        }
    }
    return INS_OK;
}
