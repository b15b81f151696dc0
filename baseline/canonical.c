/* The canonical mesh, once (SPEC 7): marching cubes on the occupancy network in canonical
 * space, as `ins extract` and `ins compare`'s INS methods both need it. */
#include "ins_baseline.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>

#include "ins_mesher.h"

/* Bisection steps along each vertex's edge on the network: sub-voxel vertex positions. */
#define CANONICAL_REFINE_STEPS 4
/* A logit well below the level, for the samples on the box's faces. */
#define OUTSIDE_LOGIT (-20.0f)

typedef struct {
    const ins_model *m;
    float lo[3], hi[3]; /* the grid's box: its faces count as outside, so the mesh closes */
    ins_real *xc, *logit;
    int cap;
    int failed;
} occupancy_ctx;

static int occupancy_field(void *p, const float *points, int n, float *values)
{
    occupancy_ctx *c = p;
    if (n > c->cap) {
        free(c->xc), free(c->logit);
        c->xc = malloc(sizeof(ins_real) * 3 * (size_t)n);
        c->logit = malloc(sizeof(ins_real) * (size_t)n);
        c->cap = c->xc && c->logit ? n : 0;
        if (!c->cap) return 1;
    }
    for (int i = 0; i < 3 * n; i++) c->xc[i] = points[i];
    if (ins_occupancy(c->m, NULL, c->xc, n, c->logit)) {
        c->failed = 1;
        return 1;
    }
    for (int i = 0; i < n; i++) {
        const float *q = points + 3 * i;
        int face = 0;
        for (int a = 0; a < 3; a++) face |= q[a] <= c->lo[a] || q[a] >= c->hi[a];
        values[i] = face ? OUTSIDE_LOGIT : (float)c->logit[i];
    }
    return 0;
}

ins_status ins_baseline_extract_canonical(ins_mc_mesh *out, ins_mc_stats *stats, int dims[3],
                                          const ins_model *m, const float lo[3], const float hi[3], int res)
{
    assert(out && m && lo && hi);
    *out = (ins_mc_mesh){0};
    if (res < 2) return ins_fail(INS_ERR_INVALID, "the grid needs at least 2 cells, not %d", res);
    float side = fmaxf(hi[0] - lo[0], fmaxf(hi[1] - lo[1], hi[2] - lo[2])), h = side / (float)res;
    if (!(h > 0) || !isfinite(h)) return ins_fail(INS_ERR_INVALID, "the canonical box is empty or not finite");
    ins_mc_grid g;
    occupancy_ctx c = {.m = m};
    for (int a = 0; a < 3; a++) {
        g.dims[a] = (int)ceilf((hi[a] - lo[a]) / h) + 1;
        g.origin[a] = lo[a];
        g.spacing[a] = h;
        c.lo[a] = g.origin[a];
        c.hi[a] = g.origin[a] + h * (float)(g.dims[a] - 1);
        if (dims) dims[a] = g.dims[a];
    }
    ins_mc_options mo = {.refine_steps = CANONICAL_REFINE_STEPS};
    ins_mc_status ms = ins_mc_mesh_field(out, occupancy_field, &c, &g, &mo, stats);
    free(c.xc), free(c.logit);
    if (!ms) return INS_OK;
    ins_mc_mesh_free(out);
    if (c.failed) return INS_ERR_INVALID; /* ins_occupancy's message stands */
    return ins_fail(c.cap ? INS_ERR_NUMERIC : INS_ERR_NOMEM, "marching cubes: %s", ins_mc_last_error());
}
