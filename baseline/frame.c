/* Per-frame extraction in deformed space, and canonical points through the roots. */
#include "ins_baseline.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ins_mesher.h"

#define BASELINE_REFINE_STEPS 4
/* A logit well below the level, for the samples on the box's faces (closes the mesh). */
#define BASELINE_OUTSIDE_LOGIT (-20.0f)

static void joints_box(const ins_model *m, const ins_pose *pose, float *lo, float *hi)
{
    const float *j = ins_model_rest_joints(m);
    int J = ins_model_config(m)->n_bones;
    for (int b = 0; b < J; b++) {
        float p[3];
        for (int a = 0; a < 3; a++) {
            p[a] = j[3 * b + a];
            if (pose) {
                const ins_real *B = pose->bones[b] + 4 * a;
                p[a] = (float)(B[0] * j[3 * b] + B[1] * j[3 * b + 1] + B[2] * j[3 * b + 2] + B[3]);
            }
        }
        for (int a = 0; a < 3; a++) {
            lo[a] = b ? fminf(lo[a], p[a]) : p[a];
            hi[a] = b ? fmaxf(hi[a], p[a]) : p[a];
        }
    }
}

void ins_baseline_posed_box(const ins_model *m, const ins_pose *pose, const float canon_lo[3],
                            const float canon_hi[3], float lo[3], float hi[3])
{
    assert(m && pose && canon_lo && canon_hi && lo && hi);
    float rlo[3], rhi[3];
    joints_box(m, NULL, rlo, rhi);
    float margin = 0;
    for (int a = 0; a < 3; a++)
        margin = fmaxf(margin, fmaxf(rlo[a] - canon_lo[a], canon_hi[a] - rhi[a]));
    joints_box(m, pose, lo, hi);
    for (int a = 0; a < 3; a++)
        lo[a] -= margin, hi[a] += margin;
}

void ins_baseline_rest_box(const float *points, int n, float lo[3], float hi[3])
{
    assert(points && n >= 1 && lo && hi);
    for (int a = 0; a < 3; a++) lo[a] = hi[a] = points[a];
    for (int i = 1; i < n; i++)
        for (int a = 0; a < 3; a++)
            lo[a] = fminf(lo[a], points[3 * i + a]), hi[a] = fmaxf(hi[a], points[3 * i + a]);
    for (int a = 0; a < 3; a++) {
        float g = 0.05f * (hi[a] - lo[a]) + 1e-3f;
        lo[a] -= g, hi[a] += g;
    }
}

void ins_baseline_skeleton_box(const ins_model *m, float lo[3], float hi[3])
{
    assert(m && lo && hi);
    joints_box(m, NULL, lo, hi);
    double d = 0;
    for (int a = 0; a < 3; a++)
        d += (double)(hi[a] - lo[a]) * (hi[a] - lo[a]);
    /* The occupancy is trained near the body only (a SIREN's field away from it is noise):
     * where the body's reach is known, the box is the skeleton's grown by a quarter more
     * than that; otherwise a generous guess. */
    float reach = ins_model_reach(m);
    float grow = reach > 0 ? (float)(1.25 * reach + 0.02 * sqrt(d)) : (float)(0.5 * sqrt(d) + 0.2);
    for (int a = 0; a < 3; a++)
        lo[a] -= grow, hi[a] += grow;
}

typedef struct {
    const ins_model *m;
    const ins_pose *pose;
    float lo[3], hi[3];
    ins_real *xd, *logit;
    int cap;
    ins_status status;
    int64_t evals;
} field_ctx;

static int query_field(void *p, const float *points, int n, float *values)
{
    field_ctx *c = p;
    if (n > c->cap) {
        free(c->xd);
        free(c->logit);
        c->xd = malloc(sizeof(ins_real) * 3 * (size_t)n);
        c->logit = malloc(sizeof(ins_real) * (size_t)n);
        c->cap = c->xd && c->logit ? n : 0;
        if (!c->cap) {
            c->status = ins_fail(INS_ERR_NOMEM, "out of memory (query batch of %d points)", n);
            return 1;
        }
    }
    for (int i = 0; i < 3 * n; i++)
        c->xd[i] = points[i];
    ins_query_out o = {.logit = c->logit};
    ins_status s = ins_query(c->m, c->pose, c->xd, n, NULL, &o, NULL);
    if (s) {
        c->status = s;
        return 1;
    }
    c->evals += n;
    for (int i = 0; i < n; i++) {
        const float *q = points + 3 * i;
        int face = 0;
        for (int a = 0; a < 3; a++)
            face |= q[a] <= c->lo[a] || q[a] >= c->hi[a];
        values[i] = face ? BASELINE_OUTSIDE_LOGIT : (float)c->logit[i];
    }
    return 0;
}

/* Points per ins_query call when finding canonical points (bounds the K-fold scratch). */
#define CANON_BATCH 8192

ins_status ins_baseline_canonical(const ins_model *m, const ins_pose *pose, const float *points,
                                  size_t n, float *canonical, unsigned char *found)
{
    assert(m && pose && (points || n == 0) && (canonical || n == 0));
    int K; /* candidates per point: one per skinning joint (ins_query's default inits) */
    ins_model_skin_joints(m, &K);
    size_t cap = n < CANON_BATCH ? n : CANON_BATCH;
    if (cap == 0)
        return INS_OK;
    ins_real *xd = malloc(sizeof(ins_real) * 3 * cap);
    ins_real *cxc = malloc(sizeof(ins_real) * 3 * cap * (size_t)K);
    ins_real *cl = malloc(sizeof(ins_real) * cap * (size_t)K);
    unsigned char *valid = malloc(cap * (size_t)K);
    ins_status s = xd && cxc && cl && valid ? INS_OK : ins_fail(INS_ERR_NOMEM, "out of memory");
    for (size_t start = 0; !s && start < n; start += cap) {
        int b = (int)(n - start < cap ? n - start : cap);
        for (size_t i = 0; i < 3 * (size_t)b; i++)
            xd[i] = points[3 * start + i];
        ins_query_out o = {.cand_xc = cxc, .cand_logit = cl, .cand_valid = valid};
        if ((s = ins_query(m, pose, xd, b, NULL, &o, NULL)))
            break;
        for (int i = 0; i < b; i++) {
            int best = -1;
            for (int k = 0; k < K; k++)
                if (valid[(size_t)i * K + k] &&
                    (best < 0 || cl[(size_t)i * K + k] > cl[(size_t)i * K + best]))
                    best = k;
            for (int a = 0; a < 3; a++)
                canonical[3 * (start + i) + a] =
                    best >= 0 ? (float)cxc[3 * ((size_t)i * K + best) + a] : points[3 * (start + i) + a];
            if (found)
                found[start + i] = best >= 0;
        }
    }
    free(xd), free(cxc), free(cl), free(valid);
    return s;
}

void ins_baseline_frame_free(ins_baseline_frame *f)
{
    if (!f)
        return;
    free(f->positions);
    free(f->canonical);
    free(f->faces);
    memset(f, 0, sizeof *f);
}

ins_status ins_baseline_extract_frame(ins_baseline_frame *out, const ins_model *m,
                                      const ins_pose *pose, const float lo[3],
                                      const float hi[3], int res,
                                      const ins_baseline_options *options)
{
    assert(out && m && pose && lo && hi);
    memset(out, 0, sizeof *out);
    ins_baseline_options o = options ? *options : (ins_baseline_options){0};
    if (res < 8 || res > 2048)
        return ins_fail(INS_ERR_INVALID, "resolution %d is not in 8..2048", res);
    for (int a = 0; a < 3; a++)
        if (!isfinite(lo[a]) || !isfinite(hi[a]) || !(hi[a] > lo[a]))
            return ins_fail(INS_ERR_INVALID, "the frame's box is empty or not finite");
    float side = fmaxf(hi[0] - lo[0], fmaxf(hi[1] - lo[1], hi[2] - lo[2])), h = side / (float)res;
    ins_mc_grid g;
    field_ctx c = {.m = m, .pose = pose};
    for (int a = 0; a < 3; a++) {
        g.dims[a] = (int)ceilf((hi[a] - lo[a]) / h) + 1;
        g.origin[a] = lo[a];
        g.spacing[a] = h;
        c.lo[a] = g.origin[a];
        c.hi[a] = g.origin[a] + g.spacing[a] * (float)(g.dims[a] - 1);
    }
    ins_mc_options mo = {.refine_steps = o.refine_steps < 0 ? 0
                                         : o.refine_steps ? o.refine_steps
                                                          : BASELINE_REFINE_STEPS,
                         .full_grid = o.full_grid};
    ins_mc_mesh mesh = {0};
    ins_mc_status ms = ins_mc_mesh_field(&mesh, query_field, &c, &g, &mo, NULL);
    free(c.xd);
    free(c.logit);
    if (ms) {
        if (c.status)
            return c.status;
        return ins_fail(ms == INS_MC_ERR_NOMEM ? INS_ERR_NOMEM : INS_ERR_NUMERIC,
                        "marching cubes: %s", ins_mc_last_error());
    }
    out->positions = mesh.vertices;
    out->faces = mesh.triangles;
    out->num_vertices = mesh.n_vertices;
    out->num_faces = mesh.n_triangles;
    out->field_evaluations = c.evals + (int64_t)mesh.n_vertices;
    if (mesh.n_vertices == 0)
        return INS_OK;
    out->canonical = malloc(sizeof(float) * 3 * mesh.n_vertices);
    unsigned char *found = malloc(mesh.n_vertices);
    ins_status s = out->canonical && found ? INS_OK : ins_fail(INS_ERR_NOMEM, "out of memory");
    if (!s)
        s = ins_baseline_canonical(m, pose, out->positions, out->num_vertices, out->canonical, found);
    for (size_t i = 0; !s && i < out->num_vertices; i++)
        out->no_root_vertices += !found[i];
    free(found);
    if (s)
        ins_baseline_frame_free(out);
    return s;
}
