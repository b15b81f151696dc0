/* Parallel work over fixed tiles of points: the one place that decides how passes are
 * threaded (OpenMP over tiles, OpenBLAS single-threaded inside each), so every pass gives
 * the same bits for any thread count. */
#include "ins_impl.h"
#include "profile.h"

#include <cblas.h>
#include <omp.h>

void ins_for_each_tile(long n, ins_tile_fn fn, void *ctx)
{
    openblas_set_num_threads(1);
    long n_tiles = (n + INS_TILE - 1) / INS_TILE;
    INS_PROF_BEGIN(INS_PROF_PARALLEL, n);
#pragma omp parallel
    {
        ins_arena *ar = ins_thread_arena();
#pragma omp for schedule(dynamic, 1)
        for (long t = 0; t < n_tiles; t++) {
            long start = t * INS_TILE;
            ins_arena_reset(ar);
            INS_PROF_BEGIN(INS_PROF_TILE, n - start < INS_TILE ? n - start : INS_TILE);
            fn(ctx, ar, t, start, n - start < INS_TILE ? (int)(n - start) : INS_TILE);
            INS_PROF_END(INS_PROF_TILE);
        }
    }
    INS_PROF_END(INS_PROF_PARALLEL);
}
