/* The query pass (SPEC 1): deformed point -> H_d -> roots of LBS by Broyden -> H_c ->
 * occupancy, for a tile of points of one frame; and its backward with the implicit
 * differentiation of SPEC 3 (never through the Broyden iterations). */
#include "ins_impl.h"
#include "profile.h"

#include <cblas.h>
#include <omp.h>
#include <string.h>

#define BLEND_WEIGHT 5 /* softmax weight of the training-time candidate blend (SNARF's) */
#define BLEND_EPS 1.1920929e-7 /* PyTorch's clamp of a probability (float epsilon) */
/* The implicit gradient u = J^-T g of a candidate grows as 1/sigma_min(J) near a fold of
 * the skinning field; it is capped at this multiple of |g| (what a rigid J gives), so one
 * candidate at a fold cannot dominate a step (docs/DESIGN.md, "Gradients"). */
#define IMPLICIT_GAIN_CAP 10
/* Roots of one point closer than this (model units: 1 mm on a body 1.7 m tall) are one
 * root: a hundred times Broyden's residual tolerance. On a trained model a point's roots
 * are either within 1e-4 of each other or far apart (docs/DESIGN.md, "Distinct roots"). */
#define INS_MERGE_DIST 1e-3

typedef struct {
    const ins_model *m;
    const ins_pose *pose;
    const int *init;
    int K;
    ins_combine combine;
    ins_broyden_opts bro;
    ins_real merge_dist; /* < 0: every valid candidate is its own root */
    /* training only: labels and where gradients go */
    const ins_real *labels;
    ins_real inv_total;
    ins_real *G;
    ins_real *dz;
    double loss;
} tile_job;

static ins_real sigmoid(ins_real x)
{
    return 1 / (1 + r_exp(-x));
}

/* Binary cross-entropy of a logit, computed stably. */
static double bce(double logit, double label)
{
    return fmax(logit, 0) - logit * label + log1p(exp(-fabs(logit)));
}

/* Solve J^T u = g for a 3x3 J; u = 0 where J is singular (then no gradient flows), and |u|
 * capped at IMPLICIT_GAIN_CAP |g|. Returns 1 when it capped. */
static int solve_transposed(ins_real *u, const ins_real *J, const ins_real *g)
{
    ins_real Jt[9], inv[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) Jt[i * 3 + j] = J[j * 3 + i];
    if (!ins_mat3_inverse(inv, Jt)) {
        u[0] = u[1] = u[2] = 0;
        return 1;
    }
    for (int i = 0; i < 3; i++) u[i] = inv[i * 3] * g[0] + inv[i * 3 + 1] * g[1] + inv[i * 3 + 2] * g[2];
    double nu = sqrt((double)u[0] * u[0] + (double)u[1] * u[1] + (double)u[2] * u[2]);
    double ng = sqrt((double)g[0] * g[0] + (double)g[1] * g[1] + (double)g[2] * g[2]);
    if (!(nu > IMPLICIT_GAIN_CAP * ng)) return 0;
    ins_real k = (ins_real)(IMPLICIT_GAIN_CAP * ng / nu);
    for (int i = 0; i < 3; i++) u[i] *= k;
    return 1;
}

/* The valid candidates of each point, in candidate order, with those whose roots agree to
 * within merge_dist (largest coordinate difference) merged into the first of them: vidx[i]
 * is distinct root i's candidate, mult[i] how many candidates it stands for, rep[c] the
 * distinct root of candidate c (-1 if invalid). Roots that agree this closely are the same
 * root found from different inits (Broyden stops within its tolerance, 1e-5, of it), so the
 * blend weighs it by its count and the result is the same function (docs/DESIGN.md,
 * "Distinct roots"). Returns the number of distinct roots. */
static int gather_distinct_roots(int *vidx, ins_real *mult, int *rep, const ins_real *q,
                                 const unsigned char *valid, int n, int K, ins_real merge_dist)
{
    int nv = 0;
    for (int r = 0; r < n; r++) {
        int first = nv; /* this point's distinct roots are vidx[first..nv) */
        for (int k = 0; k < K; k++) {
            int c = r * K + k;
            rep[c] = -1;
            if (!valid[c]) continue;
            const ins_real *qc = q + 3 * c;
            for (int i = first; i < nv && rep[c] < 0; i++) {
                const ins_real *qi = q + 3 * vidx[i];
                if (r_fabs(qc[0] - qi[0]) < merge_dist && r_fabs(qc[1] - qi[1]) < merge_dist &&
                    r_fabs(qc[2] - qi[2]) < merge_dist) {
                    mult[i] += 1;
                    rep[c] = i;
                }
            }
            if (rep[c] >= 0) continue;
            vidx[nv] = c;
            mult[nv] = 1;
            rep[c] = nv++;
        }
    }
    return nv;
}

static void tile_run(tile_job *job, ins_arena *ar, const ins_real *xd, int n, ins_query_out *out,
                     ins_query_stats *st)
{
    const ins_model *m = job->m;
    const ins_real *P = m->params;
    const ins_real *z = job->pose->z;
    const ins_real(*bones)[12] = (const ins_real(*)[12])job->pose->model_bones;
    const ins_real(*bones_inv)[12] = (const ins_real(*)[12])job->pose->model_bones_inv;
    int K = job->K, train = job->G != NULL;

    /* 1. x' = H_d(x_d), in model coordinates */
    ins_pin_acts acts_d, acts_c;
    ins_real *xm = ins_arena_alloc(ar, (size_t)n * 3);
    ins_affine_apply_n(xm, job->pose->to_model, xd, n);
    xd = xm;
    ins_real *xp = ins_arena_alloc(ar, (size_t)n * 3);
    INS_PROF_BEGIN(INS_PROF_PIN_D_FWD, n);
    ins_pin_forward(xp, train ? &acts_d : NULL, ar, P, &m->pin_d, z, xd, n);
    INS_PROF_END(INS_PROF_PIN_D_FWD);

    /* 2. roots q*_k of LBS(q) = x' from every init bone */
    ins_real *q = ins_arena_alloc(ar, (size_t)n * K * 3);
    unsigned char *valid = (unsigned char *)ins_arena_alloc(ar, (size_t)n * K);
    long iters = 0;
    INS_PROF_BEGIN(INS_PROF_ROOTS, (long)n * K);
    ins_broyden_solve(q, valid, &iters, ar, P, &m->lbs, bones, bones_inv, xp, n, job->init, K,
                      &job->bro);
    INS_PROF_END(INS_PROF_ROOTS);

    /* 3. the distinct roots of each point, gathered: candidates from different inits often
       converge to the same root, and everything after this runs once per distinct root */
    int *vidx = (int *)ins_arena_alloc(ar, (size_t)n * K);
    ins_real *mult = ins_arena_alloc(ar, (size_t)n * K); /* candidates merged into each */
    int *rep = (int *)ins_arena_alloc(ar, (size_t)n * K); /* candidate -> its distinct root */
    int nv = gather_distinct_roots(vidx, mult, rep, q, valid, n, K, job->merge_dist);
    ins_real *qv = ins_arena_alloc(ar, (size_t)nv * 3 + 3);
    for (int i = 0; i < nv; i++) memcpy(qv + 3 * i, q + 3 * vidx[i], sizeof(ins_real) * 3);
    ins_real *xc = ins_arena_alloc(ar, (size_t)nv * 3 + 3);
    INS_PROF_BEGIN(INS_PROF_PIN_C_FWD, nv);
    ins_pin_forward(xc, train ? &acts_c : NULL, ar, P, &m->pin_c, z, qv, nv);
    INS_PROF_END(INS_PROF_PIN_C_FWD);
    ins_mlp_acts occ_acts;
    INS_PROF_BEGIN(INS_PROF_OCC_FWD, nv);
    const ins_real *s = ins_mlp_forward(&occ_acts, ar, P, &m->occ, xc, z, nv);
    INS_PROF_END(INS_PROF_OCC_FWD);

    /* 4. combine the candidates of each point */
    INS_PROF_BEGIN(INS_PROF_COMBINE, n);
    ins_real *logit = ins_arena_alloc(ar, (size_t)n);
    ins_real *blend_w = ins_arena_zalloc(ar, (size_t)nv + 1); /* d logit / d s per candidate */
    int i0 = 0;
    long no_root = 0;
    for (int r = 0; r < n; r++) {
        int i1 = i0;
        while (i1 < nv && vidx[i1] / K == r) i1++;
        if (i1 == i0) {
            logit[r] = INS_NO_ROOT_LOGIT;
            no_root++;
        } else if (job->combine == INS_COMBINE_MAX) {
            int best = i0;
            for (int i = i0 + 1; i < i1; i++)
                if (s[i] > s[best]) best = i;
            logit[r] = s[best];
            blend_w[best] = 1;
        } else {
            /* SNARF's blend (lib/model/helpers.py, masked_softmax): probabilities p_k =
               sigmoid(s_k) weighted by softmax(5 p), p = sum a_k p_k, back to a logit.
               d logit / d s_k = a_k (1 + 5 (p_k - p)) p_k (1 - p_k) / (p (1 - p)), and 0
               where p is clamped. */
            double mx = 0, sum = 0, p = 0, a[INS_MAX_BONES], pk[INS_MAX_BONES]; /* double: 1 - p_k
                                                                                  keeps its digits */
            for (int i = i0; i < i1; i++) {
                pk[i - i0] = 1 / (1 + exp(-(double)s[i]));
                mx = pk[i - i0] > mx ? pk[i - i0] : mx;
            }
            for (int i = i0; i < i1; i++) sum += a[i - i0] = mult[i] * exp(BLEND_WEIGHT * (pk[i - i0] - mx));
            for (int i = i0; i < i1; i++) p += a[i - i0] / sum * pk[i - i0];
            int clamped = p < BLEND_EPS || p > 1 - BLEND_EPS;
            p = p < BLEND_EPS ? BLEND_EPS : (p > 1 - BLEND_EPS ? 1 - BLEND_EPS : p);
            logit[r] = (ins_real)log(p / (1 - p));
            for (int i = i0; i < i1; i++) {
                double q = pk[i - i0], ak = a[i - i0] / sum;
                blend_w[i] = clamped ? 0 : (ins_real)(ak * (1 + BLEND_WEIGHT * (q - p)) * q * (1 - q) / (p * (1 - p)));
            }
        }
        i0 = i1;
    }

    if (out->logit) memcpy(out->logit, logit, sizeof(ins_real) * n);
    if (out->cand_valid) memcpy(out->cand_valid, valid, (size_t)n * K);
    if (out->cand_q) {
        memcpy(out->cand_q, q, sizeof(ins_real) * 3 * n * K);
        ins_canonical_to_user(out->cand_q, m, n * K);
    }
    if (out->cand_xc || out->cand_logit) {
        if (out->cand_xc) memset(out->cand_xc, 0, sizeof(ins_real) * 3 * n * K);
        for (int c = 0; out->cand_logit && c < n * K; c++) out->cand_logit[c] = INS_NO_ROOT_LOGIT;
        for (int c = 0; c < n * K; c++) {
            int i = rep[c];
            if (i < 0) continue;
            if (out->cand_xc) {
                memcpy(out->cand_xc + 3 * c, xc + 3 * i, sizeof(ins_real) * 3);
                ins_canonical_to_user(out->cand_xc + 3 * c, m, 1);
            }
            if (out->cand_logit) out->cand_logit[c] = s[i];
        }
    }
    st->points += n;
    st->no_root += no_root;
    st->candidates += (long)n * K;
    for (int i = 0; i < nv; i++) st->valid += (long)mult[i];
    st->distinct += nv;
    st->iterations += iters;
    INS_PROF_END(INS_PROF_COMBINE);
    if (!train) return;

    /* 5. loss and backward */
    ins_real *ds = ins_arena_alloc(ar, (size_t)nv + 1);
    i0 = 0;
    for (int r = 0; r < n; r++) {
        job->loss += bce(logit[r], job->labels[r]);
        ins_real dl = (sigmoid(logit[r]) - job->labels[r]) * job->inv_total;
        while (i0 < nv && vidx[i0] / K == r) {
            ds[i0] = blend_w[i0] * dl;
            i0++;
        }
    }
    ins_real *dxc = ins_arena_zalloc(ar, (size_t)nv * 3 + 3);
    INS_PROF_BEGIN(INS_PROF_OCC_BWD, nv);
    ins_mlp_backward(dxc, job->G, job->dz, ds, &occ_acts, ar, P, &m->occ, xc, z, nv);
    INS_PROF_END(INS_PROF_OCC_BWD);
    ins_real *dq = ins_arena_alloc(ar, (size_t)nv * 3 + 3);
    INS_PROF_BEGIN(INS_PROF_PIN_C_BWD, nv);
    ins_pin_backward(dq, job->G, job->dz, dxc, &acts_c, ar, P, &m->pin_c, z, nv);
    INS_PROF_END(INS_PROF_PIN_C_BWD);

    /* implicit differentiation: J^T u = dL/dq*; dL/dx' = u; LBS weights see -u at fixed q* */
    ins_lbs_acts lacts;
    INS_PROF_BEGIN(INS_PROF_IMPLICIT, nv);
    ins_lbs_weights(&lacts, ar, P, &m->lbs, qv, nv);
    ins_real *Jac = ins_arena_alloc(ar, (size_t)nv * 9 + 9);
    ins_lbs_jacobian(Jac, &lacts, ar, P, &m->lbs, qv, bones, nv);
    ins_real *u = ins_arena_alloc(ar, (size_t)nv * 3 + 3);
    ins_real *dxp = ins_arena_zalloc(ar, (size_t)n * 3);
    for (int i = 0; i < nv; i++) {
        st->capped += solve_transposed(u + 3 * i, Jac + 9 * i, dq + 3 * i);
        for (int a = 0; a < 3; a++) {
            dxp[3 * (vidx[i] / K) + a] += u[3 * i + a];
            u[3 * i + a] = -u[3 * i + a];
        }
    }
    INS_PROF_END(INS_PROF_IMPLICIT);
    INS_PROF_BEGIN(INS_PROF_LBS_BWD, nv);
    ins_lbs_backward_params(job->G, u, &lacts, ar, P, &m->lbs, qv, bones, nv);
    INS_PROF_END(INS_PROF_LBS_BWD);
    INS_PROF_BEGIN(INS_PROF_PIN_D_BWD, n);
    ins_pin_backward(dxp, job->G, job->dz, dxp, &acts_d, ar, P, &m->pin_d, z, n);
    INS_PROF_END(INS_PROF_PIN_D_BWD);
}

static ins_status check_opts(const ins_model *m, const ins_query_opts *o, const int **init,
                             int *K, int *all)
{
    int J = m->cfg.n_bones, S = m->n_skin;
    if (o && o->init_bones) {
        if (o->n_init < 1 || o->n_init > INS_MAX_BONES) /* a bone may be listed twice */
            return ins_fail(INS_ERR_INVALID, "%d initial bones: expected 1 to %d", o->n_init, INS_MAX_BONES);
        for (int i = 0; i < o->n_init; i++) {
            int j = o->init_bones[i];
            if (j < 0 || j >= J)
                return ins_fail(INS_ERR_INVALID, "initial bone %d is not a bone (0..%d)", j, J - 1);
            if (m->skin_joint[m->skin_of[j]] != j)
                return ins_fail(INS_ERR_INVALID, "initial bone %d is not a skinning joint", j);
        }
        *init = o->init_bones;
        *K = o->n_init;
    } else { /* every skinning joint (a joint outside the set moves no skin) */
        for (int b = 0; b < S; b++) all[b] = m->skin_joint[b];
        *init = all;
        *K = S;
    }
    return INS_OK;
}

static tile_job make_job(const ins_model *m, const ins_pose *pose, const ins_query_opts *o,
                         const int *init, int K)
{
    tile_job j = {0};
    j.m = m;
    j.pose = pose;
    j.init = init;
    j.K = K;
    j.combine = o ? o->combine : INS_COMBINE_MAX;
    j.bro.tol = o && o->tol > 0 ? o->tol : (ins_real)1e-5;
    j.bro.max_iter = o && o->max_iter > 0 ? o->max_iter : 50;
    j.merge_dist = o && o->merge_dist != 0 ? o->merge_dist : (ins_real)INS_MERGE_DIST;
    j.bro.merge_dist = j.merge_dist;
    return j;
}

static ins_status check_points(const ins_real *x, long n)
{
    for (long i = 0; i < 3 * n; i++)
        if (!isfinite(x[i]))
            return ins_fail(INS_ERR_INVALID, "point %ld is not finite (NaN or Inf)", i / 3);
    return INS_OK;
}

static void add_stats(ins_query_stats *a, const ins_query_stats *b)
{
    a->points += b->points;
    a->no_root += b->no_root;
    a->candidates += b->candidates;
    a->valid += b->valid;
    a->distinct += b->distinct;
    a->iterations += b->iterations;
    a->capped += b->capped;
}

static ins_query_out tile_out(const ins_query_out *o, long start, int K)
{
    ins_query_out t = {0};
    if (!o) return t;
    if (o->logit) t.logit = o->logit + start;
    if (o->cand_q) t.cand_q = o->cand_q + start * K * 3;
    if (o->cand_xc) t.cand_xc = o->cand_xc + start * K * 3;
    if (o->cand_logit) t.cand_logit = o->cand_logit + start * K;
    if (o->cand_valid) t.cand_valid = o->cand_valid + start * K;
    return t;
}

typedef struct {
    const tile_job *job;
    const ins_real *xd;
    const ins_query_out *out;
    ins_query_stats *stats; /* one per tile, summed in tile order afterwards */
} query_job;

static void query_tile(void *p, ins_arena *ar, long tile, long start, int len)
{
    const query_job *q = p;
    ins_query_out o = tile_out(q->out, start, q->job->K);
    tile_job j = *q->job;
    tile_run(&j, ar, q->xd + start * 3, len, &o, &q->stats[tile]);
}

ins_status ins_query(const ins_model *m, const ins_pose *pose, const ins_real *xd, int n,
                     const ins_query_opts *opts, ins_query_out *out, ins_query_stats *stats)
{
    int all[INS_MAX_BONES], K;
    const int *init;
    ins_status s = check_opts(m, opts, &init, &K, all);
    if (s || (s = check_points(xd, n))) return s;
    tile_job job = make_job(m, pose, opts, init, K);
    long n_tiles = (n + INS_TILE - 1) / INS_TILE;
    ins_query_stats *per_tile = calloc(n_tiles ? n_tiles : 1, sizeof *per_tile);
    if (!per_tile) return ins_fail(INS_ERR_NOMEM, "out of memory");
    query_job q = {&job, xd, out, per_tile};
    ins_for_each_tile(n, query_tile, &q);
    for (long t = 0; stats && t < n_tiles; t++) add_stats(stats, &per_tile[t]);
    free(per_tile);
    return INS_OK;
}

/* Slot sl's gradients, pose-code gradients, loss and stats, packed into or out of one
 * block of a byte buffer (the unit ranks exchange). */
typedef struct {
    size_t np, nz, bytes; /* reals of each kind, and the block's size */
} slot_block;

static slot_block slot_block_for(size_t np, size_t nz)
{
    slot_block b = {np, nz, 0};
    size_t reals = sizeof(ins_real) * (np + nz);
    b.bytes = (reals + 7) / 8 * 8 + sizeof(double) + sizeof(ins_query_stats);
    return b;
}

static void slot_pack(unsigned char *dst, const slot_block *b, const ins_real *g, const ins_real *dz,
                      double loss, const ins_query_stats *st)
{
    size_t off = sizeof(ins_real) * b->np;
    memcpy(dst, g, off);
    memcpy(dst + off, dz, sizeof(ins_real) * b->nz);
    off = (off + sizeof(ins_real) * b->nz + 7) / 8 * 8;
    memcpy(dst + off, &loss, sizeof loss);
    memcpy(dst + off + sizeof loss, st, sizeof *st);
}

static void slot_unpack(const unsigned char *src, const slot_block *b, ins_real *g, ins_real *dz,
                        double *loss, ins_query_stats *st)
{
    size_t off = sizeof(ins_real) * b->np;
    memcpy(g, src, off);
    memcpy(dz, src + off, sizeof(ins_real) * b->nz);
    off = (off + sizeof(ins_real) * b->nz + 7) / 8 * 8;
    memcpy(loss, src + off, sizeof *loss);
    memcpy(st, src + off + sizeof *loss, sizeof *st);
}

/* Every rank's slots to every rank. Rank r owns the slots s with s % size == r; they lie
 * together in the buffer (rank after rank, each rank's in slot order), as an allgather
 * wants them. Returns 0, or -1 when out of memory. */
static int exchange_slots(const ins_comm *c, int S, size_t np, int F, int Pd, ins_real *slot_g, ins_real *slot_dz,
                          double *slot_loss, ins_query_stats *slot_stats)
{
    slot_block b = slot_block_for(np, (size_t)F * Pd);
    unsigned char *buf = malloc(b.bytes * (size_t)S);
    size_t *counts = calloc((size_t)c->size, sizeof *counts), *offsets = calloc((size_t)c->size, sizeof *offsets);
    int at[INS_GRAD_SLOTS], k = 0;
    if (!buf || !counts || !offsets) {
        free(buf), free(counts), free(offsets);
        return -1;
    }
    for (int r = 0; r < c->size; r++) {
        offsets[r] = b.bytes * (size_t)k;
        for (int sl = r; sl < S; sl += c->size) at[sl] = k++;
        counts[r] = b.bytes * (size_t)k - offsets[r];
    }
    for (int sl = c->rank; sl < S; sl += c->size)
        slot_pack(buf + b.bytes * at[sl], &b, slot_g + (size_t)sl * np, slot_dz + (size_t)sl * b.nz, slot_loss[sl],
                  &slot_stats[sl]);
    c->allgather(c->ctx, buf, counts, offsets);
    for (int sl = 0; sl < S; sl++)
        if (sl % c->size != c->rank)
            slot_unpack(buf + b.bytes * at[sl], &b, slot_g + (size_t)sl * np, slot_dz + (size_t)sl * b.nz,
                        &slot_loss[sl], &slot_stats[sl]);
    free(buf), free(counts), free(offsets);
    return 0;
}

ins_status ins_loss_backward(ins_model *m, int F, const ins_real *bones, const ins_real *points,
                             const ins_real *labels, int n, const ins_query_opts *opts,
                             double *loss, ins_query_stats *stats)
{
    int all[INS_MAX_BONES], K;
    const int *init;
    ins_status s = check_opts(m, opts, &init, &K, all);
    if (s || (s = check_points(points, (long)F * n))) return s;
    if (F < 1 || n < 1) return ins_fail(INS_ERR_INVALID, "no points to train on");
    for (long i = 0; i < (long)F * n; i++)
        if (labels[i] != 0 && labels[i] != 1)
            return ins_fail(INS_ERR_INVALID, "label %ld is not 0 or 1", i);
    int J = m->cfg.n_bones, Pd = m->cfg.pose_dim;
    ins_pose *poses = calloc(F, sizeof *poses);
    if (!poses) return ins_fail(INS_ERR_NOMEM, "out of memory");
    INS_PROF_BEGIN(INS_PROF_POSE, F);
    for (int f = 0; f < F; f++)
        if ((s = ins_pose_prepare(&poses[f], m, bones + (size_t)f * J * 12))) {
            for (int g = 0; g < f; g++) ins_pose_free(&poses[g]);
            free(poses);
            INS_PROF_END(INS_PROF_POSE);
            return s;
        }
    INS_PROF_END(INS_PROF_POSE);
    openblas_set_num_threads(1);
    int tiles_per_frame = (n + INS_TILE - 1) / INS_TILE, n_tiles = F * tiles_per_frame;
    int S = n_tiles < INS_GRAD_SLOTS ? n_tiles : INS_GRAD_SLOTS; /* slots in use */
    size_t np = m->n_params;
    if (m->slot_cap < S) {
        ins_real *grown = realloc(m->slot_grads, sizeof(ins_real) * ((size_t)S * np + 1));
        if (grown) m->slot_grads = grown, m->slot_cap = S;
    }
    ins_real *slot_g = m->slot_cap >= S ? m->slot_grads : NULL;
    ins_real *slot_dz = calloc((size_t)S * F * Pd + 1, sizeof(ins_real));
    double slot_loss[INS_GRAD_SLOTS] = {0};
    ins_query_stats slot_stats[INS_GRAD_SLOTS] = {{0}};
    if (!slot_g || !slot_dz) {
        free(slot_dz);
        for (int f = 0; f < F; f++) ins_pose_free(&poses[f]);
        free(poses);
        return ins_fail(INS_ERR_NOMEM, "out of memory for gradient buffers");
    }
    ins_real inv_total = (ins_real)(1.0 / ((double)F * n));
    const ins_comm *comm = ins_get_comm();
    INS_PROF_BEGIN(INS_PROF_PARALLEL, (long)F * n);
#pragma omp parallel for schedule(dynamic, 1)
    for (int sl = 0; sl < S; sl++) {
        if (sl % comm->size != comm->rank) continue; /* another rank's slot */
        ins_arena *ar = ins_thread_arena();
        memset(slot_g + (size_t)sl * np, 0, sizeof(ins_real) * np);
        for (int t = sl; t < n_tiles; t += S) {
            int f = t / tiles_per_frame;
            long start = (long)(t % tiles_per_frame) * INS_TILE;
            int len = n - start < INS_TILE ? (int)(n - start) : INS_TILE;
            tile_job j = make_job(m, &poses[f], opts, init, K);
            j.labels = labels + (size_t)f * n + start;
            j.inv_total = inv_total;
            j.G = slot_g + (size_t)sl * np;
            j.dz = slot_dz + ((size_t)sl * F + f) * Pd;
            ins_query_out o = {0};
            ins_arena_reset(ar);
            INS_PROF_BEGIN(INS_PROF_TILE, len);
            tile_run(&j, ar, points + ((size_t)f * n + start) * 3, len, &o, &slot_stats[sl]);
            INS_PROF_END(INS_PROF_TILE);
            slot_loss[sl] += j.loss;
        }
    }
    INS_PROF_END(INS_PROF_PARALLEL);
    if (comm->size > 1 && exchange_slots(comm, S, np, F, Pd, slot_g, slot_dz, slot_loss, slot_stats)) {
        free(slot_dz);
        for (int f = 0; f < F; f++) ins_pose_free(&poses[f]);
        free(poses);
        return ins_fail(INS_ERR_NOMEM, "out of memory for the gradient exchange");
    }
    /* reduce the slots in a fixed order: the same bits for any thread or rank count */
    INS_PROF_BEGIN(INS_PROF_REDUCE, (long)np);
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < np; i++) {
        ins_real acc = 0;
        for (int sl = 0; sl < S; sl++) acc += slot_g[(size_t)sl * np + i];
        m->grads[i] += acc;
    }
    double total = 0;
    ins_real *dz = calloc(Pd > 0 ? Pd : 1, sizeof(ins_real));
    for (int f = 0; f < F; f++) {
        for (int k = 0; k < Pd; k++) {
            ins_real acc = 0;
            for (int sl = 0; sl < S; sl++) acc += slot_dz[((size_t)sl * F + f) * Pd + k];
            dz[k] = acc;
        }
        ins_bone_encoder_backward(m->grads, dz, &poses[f], m);
    }
    INS_PROF_END(INS_PROF_REDUCE);
    for (int sl = 0; sl < S; sl++) {
        total += slot_loss[sl];
        if (stats) add_stats(stats, &slot_stats[sl]);
    }
    if (loss) *loss = total / ((double)F * n);
    free(dz);
    free(slot_dz);
    for (int f = 0; f < F; f++) ins_pose_free(&poses[f]);
    free(poses);
    return INS_OK;
}
