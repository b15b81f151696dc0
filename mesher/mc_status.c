/* Status strings, the per-thread error message, argument checks, option defaults. */
#include "mc_impl.h"

#include <math.h>
#include <stdarg.h>

static _Thread_local char last_error[256];

const char *ins_mc_status_str(ins_mc_status s)
{
    switch (s) {
    case INS_MC_OK: return "ok";
    case INS_MC_ERR_INVALID: return "invalid argument";
    case INS_MC_ERR_EVAL: return "field evaluation failed";
    case INS_MC_ERR_NUMERIC: return "non-finite field value";
    case INS_MC_ERR_NOMEM: return "out of memory";
    case INS_MC_ERR_TOO_LARGE: return "mesh too large";
    }
    return "unknown status";
}

const char *ins_mc_last_error(void) { return last_error; }

ins_mc_status mc_fail(ins_mc_status s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(last_error, sizeof last_error, fmt, ap);
    va_end(ap);
    return s;
}

/* Per axis at most 2^20 samples: sample and block indices then fit int and int64. */
#define MC_MAX_DIM (1 << 20)

ins_mc_status mc_check_grid(const ins_mc_grid *g)
{
    for (int a = 0; a < 3; a++) {
        if (g->dims[a] < 2 || g->dims[a] > MC_MAX_DIM)
            return mc_fail(INS_MC_ERR_INVALID,
                           "grid dims %d x %d x %d: each must be in [2, %d] (one cell at least)",
                           g->dims[0], g->dims[1], g->dims[2], MC_MAX_DIM);
        if (!(g->spacing[a] > 0) || !isfinite(g->spacing[a]) || !isfinite(g->origin[a]))
            return mc_fail(INS_MC_ERR_INVALID,
                           "grid spacing must be finite and > 0 and origin finite "
                           "(axis %d: spacing %g, origin %g)",
                           a, (double)g->spacing[a], (double)g->origin[a]);
    }
    return INS_MC_OK;
}

ins_mc_options mc_options_resolve(const ins_mc_options *opt)
{
    ins_mc_options o = {0};
    if (opt)
        o = *opt;
    if (o.coarse_cells == 0)
        o.coarse_cells = 16;
    if (o.margin == 0)
        o.margin = 1;
    if (o.batch == 0)
        o.batch = 65536;
    return o;
}

void ins_mc_mesh_free(ins_mc_mesh *mesh)
{
    if (!mesh)
        return;
    free(mesh->vertices);
    free(mesh->triangles);
    mesh->vertices = NULL;
    mesh->triangles = NULL;
    mesh->n_vertices = mesh->n_triangles = 0;
}
