/* The canonical mesh moved into one frame: repose pass (libins) + area-weighted normals. */
#include "texprop_impl.h"

#include <math.h>
#include <string.h>

struct ins_texprop {
    const ins_model *m;
    size_t nv, nf;
    uint32_t *faces;     /* [F, 3] */
    ins_real *xc;        /* [V, 3] canonical positions */
    ins_real *xd;        /* [V, 3] scratch: the repose pass's output */
    float *last;         /* [V, 3] each vertex's last good position */
    uint32_t *adj_start; /* [V + 1] CSR: faces around each vertex */
    uint32_t *adj;       /* [3F] */
};

void ins_texprop_free(ins_texprop *t)
{
    if (!t) return;
    free(t->faces), free(t->xc), free(t->xd), free(t->last), free(t->adj_start), free(t->adj);
    free(t);
}

size_t ins_texprop_num_vertices(const ins_texprop *t)
{
    TEXPROP_ASSERT(t);
    return t->nv;
}

ins_status ins_texprop_create(ins_texprop **out, const ins_model *m, const float *positions,
                              size_t nv, const uint32_t *faces, size_t nf)
{
    TEXPROP_ASSERT(out && m && positions && faces);
    *out = NULL;
    if (nv < 1 || nf < 1) return ins_fail(INS_ERR_INVALID, "the canonical mesh is empty (%zu vertices, %zu faces)", nv, nf);
    if (nv > (size_t)INT32_MAX / 4 || nf > (size_t)UINT32_MAX / 3)
        return ins_fail(INS_ERR_INVALID, "the canonical mesh is too large (%zu vertices, %zu faces)", nv, nf);
    for (size_t i = 0; i < 3 * nv; i++)
        if (!isfinite(positions[i])) return ins_fail(INS_ERR_INVALID, "canonical vertex %zu is not finite", i / 3);
    for (size_t i = 0; i < 3 * nf; i++)
        if (faces[i] >= nv)
            return ins_fail(INS_ERR_INVALID, "face %zu uses vertex %u of %zu", i / 3, (unsigned)faces[i], nv);
    ins_texprop *t = calloc(1, sizeof *t);
    if (!t) return ins_fail(INS_ERR_NOMEM, "out of memory");
    t->m = m, t->nv = nv, t->nf = nf;
    t->faces = malloc(sizeof *t->faces * 3 * nf);
    t->xc = malloc(sizeof *t->xc * 3 * nv);
    t->xd = malloc(sizeof *t->xd * 3 * nv);
    t->last = malloc(sizeof *t->last * 3 * nv);
    t->adj_start = calloc(nv + 1, sizeof *t->adj_start);
    t->adj = malloc(sizeof *t->adj * 3 * nf);
    if (!t->faces || !t->xc || !t->xd || !t->last || !t->adj_start || !t->adj) {
        ins_texprop_free(t);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    memcpy(t->faces, faces, sizeof *t->faces * 3 * nf);
    memcpy(t->last, positions, sizeof *t->last * 3 * nv);
    for (size_t i = 0; i < 3 * nv; i++) t->xc[i] = positions[i];
    /* vertex -> faces, in face order (so the normal sums have a fixed order) */
    for (size_t i = 0; i < 3 * nf; i++) t->adj_start[faces[i] + 1]++;
    for (size_t v = 0; v < nv; v++) t->adj_start[v + 1] += t->adj_start[v];
    uint32_t *fill = malloc(sizeof *fill * nv);
    if (!fill) {
        ins_texprop_free(t);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    memcpy(fill, t->adj_start, sizeof *fill * nv);
    for (size_t f = 0; f < nf; f++)
        for (int k = 0; k < 3; k++) t->adj[fill[faces[3 * f + k]]++] = (uint32_t)f;
    free(fill);
    *out = t;
    return INS_OK;
}

static void face_cross(double n[3], const float *p, const uint32_t *tri)
{
    const float *a = p + 3 * (size_t)tri[0], *b = p + 3 * (size_t)tri[1], *c = p + 3 * (size_t)tri[2];
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    n[0] = u[1] * w[2] - u[2] * w[1];
    n[1] = u[2] * w[0] - u[0] * w[2];
    n[2] = u[0] * w[1] - u[1] * w[0];
}

static void normalise_into(float *out, const double s[3])
{
    double len = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    if (!(len > 1e-30) || !isfinite(len)) {
        out[0] = 0, out[1] = 0, out[2] = 1;
        return;
    }
    for (int a = 0; a < 3; a++) out[a] = (float)(s[a] / len);
}

/* Per vertex over its faces (CSR), so no two threads write the same vertex. */
static void normals_csr(float *normals, const float *p, size_t nv, const uint32_t *faces,
                        const uint32_t *start, const uint32_t *adj)
{
#pragma omp parallel for schedule(static)
    for (long v = 0; v < (long)nv; v++) {
        double s[3] = {0, 0, 0}, n[3];
        for (uint32_t k = start[v]; k < start[v + 1]; k++) {
            face_cross(n, p, faces + 3 * (size_t)adj[k]);
            s[0] += n[0], s[1] += n[1], s[2] += n[2];
        }
        normalise_into(normals + 3 * v, s);
    }
}

ins_status ins_texprop_frame(ins_texprop *t, const float *bones, float *positions, float *normals,
                             size_t *failed)
{
    TEXPROP_ASSERT(t && bones && positions);
    const ins_config *cfg = ins_model_config(t->m);
    ins_real b[INS_MAX_BONES * 12];
    for (int i = 0; i < 12 * cfg->n_bones; i++) b[i] = bones[i];
    ins_pose pose;
    ins_status s = ins_pose_prepare(&pose, t->m, b);
    if (s) return s;
    s = ins_repose(t->m, &pose, t->xc, (int)t->nv, t->xd);
    ins_pose_free(&pose);
    if (s) return s;
    size_t bad = 0;
    for (size_t v = 0; v < t->nv; v++) {
        const ins_real *x = t->xd + 3 * v;
        if (isfinite(x[0]) && isfinite(x[1]) && isfinite(x[2]) && fabs(x[0]) < 1e30 &&
            fabs(x[1]) < 1e30 && fabs(x[2]) < 1e30) {
            for (int a = 0; a < 3; a++) t->last[3 * v + a] = (float)x[a];
        } else {
            bad++;
        }
    }
    memcpy(positions, t->last, sizeof *positions * 3 * t->nv);
    if (normals) normals_csr(normals, positions, t->nv, t->faces, t->adj_start, t->adj);
    if (failed) *failed = bad;
    return INS_OK;
}

void ins_texprop_set_last(ins_texprop *t, const float *positions)
{
    TEXPROP_ASSERT(t && positions);
    memcpy(t->last, positions, sizeof *t->last * 3 * t->nv);
}
