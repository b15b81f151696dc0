/* Broyden's method for the roots of LBS(q) - x' = 0 (SPEC 1, step 2), run for all
 * candidates of a tile in lockstep so each iteration evaluates the LBS network once, over
 * the candidates still active, as one batch. */
#include "ins_impl.h"
#include "profile.h"

#include <string.h>

/* Candidates far outside any body are diverging: stop them early. */
#define BROYDEN_DIVERGED 1e4

static ins_real norm3(const ins_real *v)
{
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

/* g[m,3] = LBS(q) - target for the listed rows; A[m,9] the blended rotation if wanted. */
static void residuals(ins_real *g, ins_real *A, ins_arena *ar, const ins_real *P,
                      const ins_lbs *l, const ins_real (*bones)[12], const ins_real *q,
                      const ins_real *target, int m)
{
    ins_arena_mark mk = ins_arena_save(ar);
    INS_PROF_BEGIN(INS_PROF_LBS_EVAL, m);
    ins_lbs_acts acts;
    const ins_real *w = ins_lbs_weights(&acts, ar, P, l, q, m);
    ins_lbs_blend(g, A, w, q, bones, l->joint, m, l->n_bones);
    for (int i = 0; i < 3 * m; i++) g[i] -= target[i];
    INS_PROF_END(INS_PROF_LBS_EVAL);
    ins_arena_restore(ar, mk);
}

static int near3(const ins_real *a, const ins_real *b, ins_real d)
{
    return r_fabs(a[0] - b[0]) < d && r_fabs(a[1] - b[1]) < d && r_fabs(a[2] - b[2]) < d;
}

/* Candidates that would only find a root another candidate of their point finds anyway
 * (docs/DESIGN.md, "Distinct roots"): one that starts where an earlier one starts follows
 * it (follow[c] = that one, iterated no further), and one whose iterate comes within
 * merge_dist of a root already converged takes that root. Either way its root ends up
 * merged with the other's after the solve, so iterating it on would buy nothing. */
static void follow_same_starts(int *follow, unsigned char *alive, const ins_real *q, int n, int k, ins_real d)
{
    for (int c = 0; c < n * k; c++) follow[c] = -1;
    if (!(d > 0)) return;
    for (int r = 0; r < n; r++)
        for (int j = 1; j < k; j++) {
            int c = r * k + j;
            for (int i = 0; i < j && follow[c] < 0; i++) {
                int e = r * k + i;
                if (follow[e] < 0 && alive[e] && near3(q + 3 * c, q + 3 * e, d)) {
                    follow[c] = e;
                    alive[c] = 0;
                }
            }
        }
}

static void join_converged(ins_real *q, ins_real *g, const unsigned char *alive, const int *active, int na,
                           int k, ins_real tol, ins_real d)
{
    if (!(d > 0)) return;
    for (int i = 0; i < na; i++) {
        int c = active[i], r = c / k;
        if (!alive[c] || norm3(g + 3 * c) < tol) continue;
        for (int e = r * k; e < (r + 1) * k; e++)
            if (e != c && alive[e] && norm3(g + 3 * e) < tol && near3(q + 3 * c, q + 3 * e, d)) {
                memcpy(q + 3 * c, q + 3 * e, sizeof(ins_real) * 3);
                memcpy(g + 3 * c, g + 3 * e, sizeof(ins_real) * 3);
                break;
            }
    }
}

void ins_broyden_solve(ins_real *q, unsigned char *valid, long *iters, ins_arena *ar,
                       const ins_real *P, const ins_lbs *l, const ins_real (*bones)[12],
                       const ins_real (*bones_inv)[12], const ins_real *xp, int n,
                       const int *init, int k, const ins_broyden_opts *o)
{
    int m = n * k;
    ins_real *target = ins_arena_alloc(ar, (size_t)m * 3);
    ins_real *g = ins_arena_alloc(ar, (size_t)m * 3);
    ins_real *Jinv = ins_arena_alloc(ar, (size_t)m * 9);
    ins_real *A = ins_arena_alloc(ar, (size_t)m * 9);
    ins_real *qa = ins_arena_alloc(ar, (size_t)m * 3);
    ins_real *ta = ins_arena_alloc(ar, (size_t)m * 3);
    ins_real *ga = ins_arena_alloc(ar, (size_t)m * 3);
    int *active = (int *)ins_arena_alloc(ar, (size_t)m);      /* sizeof(int) <= sizeof(real) */
    unsigned char *alive = (unsigned char *)ins_arena_alloc(ar, (size_t)m);
    int *follow = (int *)ins_arena_alloc(ar, (size_t)m);
    for (int r = 0; r < n; r++)
        for (int j = 0; j < k; j++) {
            int c = r * k + j;
            memcpy(target + 3 * c, xp + 3 * r, sizeof(ins_real) * 3);
            ins_rigid_apply(q + 3 * c, bones_inv[init[j]], xp + 3 * r);
        }
    residuals(g, A, ar, P, l, bones, q, target, m);
    for (int c = 0; c < m; c++) {
        /* initial inverse Jacobian: the blended rotation's inverse (weights' change ignored) */
        alive[c] = ins_mat3_inverse(Jinv + 9 * c, A + 9 * c) && isfinite(norm3(g + 3 * c));
    }
    follow_same_starts(follow, alive, q, n, k, o->merge_dist);
    for (int it = 0; it < o->max_iter; it++) {
        int na = 0;
        for (int c = 0; c < m; c++)
            if (alive[c] && norm3(g + 3 * c) >= o->tol) active[na++] = c;
        if (na == 0) break;
        for (int i = 0; i < na; i++) {
            int c = active[i];
            const ins_real *Ji = Jinv + 9 * c, *gc = g + 3 * c;
            for (int a = 0; a < 3; a++)
                qa[3 * i + a] = q[3 * c + a] -
                                (Ji[a * 3] * gc[0] + Ji[a * 3 + 1] * gc[1] + Ji[a * 3 + 2] * gc[2]);
            memcpy(ta + 3 * i, target + 3 * c, sizeof(ins_real) * 3);
        }
        residuals(ga, NULL, ar, P, l, bones, qa, ta, na);
        for (int i = 0; i < na; i++) {
            int c = active[i];
            ins_real *Ji = Jinv + 9 * c;
            ins_real dq[3], dg[3], Jdg[3], vT[3];
            for (int a = 0; a < 3; a++) {
                dq[a] = qa[3 * i + a] - q[3 * c + a];
                dg[a] = ga[3 * i + a] - g[3 * c + a];
            }
            /* good Broyden update of the inverse: Ji += (dq - Ji dg) dq^T Ji / (dq^T Ji dg) */
            for (int a = 0; a < 3; a++) {
                Jdg[a] = Ji[a * 3] * dg[0] + Ji[a * 3 + 1] * dg[1] + Ji[a * 3 + 2] * dg[2];
                vT[a] = dq[0] * Ji[a] + dq[1] * Ji[3 + a] + dq[2] * Ji[6 + a];
            }
            ins_real den = dq[0] * Jdg[0] + dq[1] * Jdg[1] + dq[2] * Jdg[2];
            den += den >= 0 ? 1e-12 : -1e-12;
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) Ji[a * 3 + b] += (dq[a] - Jdg[a]) * vT[b] / den;
            memcpy(q + 3 * c, qa + 3 * i, sizeof(ins_real) * 3);
            memcpy(g + 3 * c, ga + 3 * i, sizeof(ins_real) * 3);
            ins_real nq = norm3(q + 3 * c), ng = norm3(g + 3 * c);
            if (!isfinite(nq) || !isfinite(ng) || nq > BROYDEN_DIVERGED) alive[c] = 0;
        }
        *iters += na;
        join_converged(q, g, alive, active, na, k, o->tol, o->merge_dist);
    }
    for (int c = 0; c < m; c++) {
        int e = follow[c] >= 0 ? follow[c] : c;
        if (e != c) memcpy(q + 3 * c, q + 3 * e, sizeof(ins_real) * 3);
        valid[c] = alive[e] && norm3(g + 3 * e) < o->tol;
    }
}
