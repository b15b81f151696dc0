/* Linear blend skinning with learned weights: w(q) = softmax(scale * MLP(q)) over the bones,
 * LBS(q) = sum_b w_b(q) B_b q. The bones are the skinning joints (all joints unless chosen),
 * each moving with its skeleton joint's transform. The rigid variant (no LBS network) gives
 * each point wholly to the nearest bone of the rest skinning skeleton. */
#include "ins_impl.h"
#include "vector_kernel.h"

#include <string.h>

static ins_real seg_dist2(const ins_real *p, const float *a, const float *b)
{
    ins_real ab[3], ap[3], t = 0, len2 = 0;
    for (int i = 0; i < 3; i++) {
        ab[i] = b[i] - a[i];
        ap[i] = p[i] - a[i];
        t += ab[i] * ap[i];
        len2 += ab[i] * ab[i];
    }
    t = len2 > 0 ? t / len2 : 0;
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    ins_real d2 = 0;
    for (int i = 0; i < 3; i++) {
        ins_real d = ap[i] - t * ab[i];
        d2 += d * d;
    }
    return d2;
}

/* Where q projects onto the segment a-b, unclamped (1 at b). */
static ins_real seg_param(const ins_real *p, const float *a, const float *b)
{
    ins_real t = 0, len2 = 0;
    for (int i = 0; i < 3; i++) {
        t += (b[i] - a[i]) * (p[i] - a[i]);
        len2 += (b[i] - a[i]) * (b[i] - a[i]);
    }
    return len2 > 0 ? t / len2 : 0;
}

/* Bone b moves its joint and the segments to its children rigidly. Past a child's joint a
 * segment's nearest point is that joint, which the child bone owns: the segment does not
 * count there, so the two are not an exact tie decided by rounding. */
int ins_nearest_bone(const float *joints, const int *parents, int J, const ins_real *q)
{
    int best = 0;
    ins_real bestd = INFINITY;
    for (int b = 0; b < J; b++) {
        const float *jb = joints + 3 * b;
        ins_real d = seg_dist2(q, jb, jb);
        for (int c = 0; c < J; c++)
            if (parents[c] == b && seg_param(q, jb, joints + 3 * c) < 1) {
                ins_real dc = seg_dist2(q, jb, joints + 3 * c);
                d = dc < d ? dc : d;
            }
        if (d < bestd) {
            bestd = d;
            best = b;
        }
    }
    return best;
}

const ins_real *ins_lbs_weights(ins_lbs_acts *acts, ins_arena *ar, const ins_real *P,
                                const ins_lbs *l, const ins_real *q, int n)
{
    int J = l->n_bones;
    ins_real *w;
    if (l->rigid) {
        w = ins_arena_zalloc(ar, (size_t)n * J);
        for (int r = 0; r < n; r++) w[(size_t)r * J + ins_nearest_bone(l->rest_joints, l->parents, J, q + 3 * r)] = 1;
    } else {
        const ins_real *logits = ins_mlp_forward(&acts->net, ar, P, &l->net, q, NULL, n);
        w = ins_arena_alloc(ar, (size_t)n * J);
        ins_softmax_forward(w, logits, l->scale, n, J);
    }
    acts->w = w;
    return w;
}

VECTOR_KERNEL
void ins_lbs_blend(ins_real *xp, ins_real *A, const ins_real *w, const ins_real *q,
                   const ins_real (*bones)[12], const int *joint, int n, int K)
{
    for (int r = 0; r < n; r++) {
        ins_real M[12] = {0};
        const ins_real *wr = w + (size_t)r * K;
        for (int b = 0; b < K; b++) {
            if (wr[b] == 0) continue;
            const ins_real wb = wr[b], *B = bones[joint[b]];
#pragma omp simd
            for (int i = 0; i < 12; i++) M[i] += wb * B[i];
        }
        ins_rigid_apply(xp + 3 * r, M, q + 3 * r);
        if (A)
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) A[r * 9 + i * 3 + j] = M[i * 4 + j];
    }
}

/* v[n, K, 3]: every bone's transform of q. */
static ins_real *bone_points(ins_arena *ar, const ins_real *q, const ins_real (*bones)[12],
                             const int *joint, int n, int K)
{
    ins_real *v = ins_arena_alloc(ar, (size_t)n * K * 3);
    for (int r = 0; r < n; r++)
        for (int b = 0; b < K; b++) ins_rigid_apply(v + ((size_t)r * K + b) * 3, bones[joint[b]], q + 3 * r);
    return v;
}

void ins_lbs_jacobian(ins_real *Jac, const ins_lbs_acts *acts, ins_arena *ar,
                      const ins_real *P, const ins_lbs *l, const ins_real *q,
                      const ins_real (*bones)[12], int n)
{
    int J = l->n_bones;
    ins_real *xp = ins_arena_alloc(ar, (size_t)n * 3);
    ins_lbs_blend(xp, Jac, acts->w, q, bones, l->joint, n, J);
    if (l->rigid) return; /* piecewise constant weights */
    ins_real *v = bone_points(ar, q, bones, l->joint, n, J);
    ins_real *g = ins_arena_alloc(ar, (size_t)n * J);
    ins_real *dl = ins_arena_alloc(ar, (size_t)n * J);
    ins_real *row = ins_arena_alloc(ar, (size_t)n * 3);
    for (int i = 0; i < 3; i++) {
        /* row i of sum_b v_b (dw_b/dq)^T: backpropagate v_b[i] through the weights */
        for (size_t k = 0; k < (size_t)n * J; k++) g[k] = v[k * 3 + i];
        ins_softmax_backward(dl, g, acts->w, l->scale, n, J);
        memset(row, 0, sizeof(ins_real) * 3 * (size_t)n);
        ins_mlp_backward(row, NULL, NULL, dl, &acts->net, ar, P, &l->net, q, NULL, n);
        for (int r = 0; r < n; r++)
            for (int j = 0; j < 3; j++) Jac[r * 9 + i * 3 + j] += row[r * 3 + j];
    }
}

void ins_lbs_backward_params(ins_real *G, const ins_real *dxp, const ins_lbs_acts *acts,
                             ins_arena *ar, const ins_real *P, const ins_lbs *l,
                             const ins_real *q, const ins_real (*bones)[12], int n)
{
    if (l->rigid) return;
    int J = l->n_bones;
    ins_real *v = bone_points(ar, q, bones, l->joint, n, J);
    ins_real *g = ins_arena_alloc(ar, (size_t)n * J);
    for (int r = 0; r < n; r++)
        for (int b = 0; b < J; b++) {
            const ins_real *vb = v + ((size_t)r * J + b) * 3;
            const ins_real *d = dxp + 3 * r;
            g[(size_t)r * J + b] = d[0] * vb[0] + d[1] * vb[1] + d[2] * vb[2];
        }
    ins_real *dl = ins_arena_alloc(ar, (size_t)n * J);
    ins_softmax_backward(dl, g, acts->w, l->scale, n, J);
    ins_mlp_backward(NULL, G, NULL, dl, &acts->net, ar, P, &l->net, q, NULL, n);
}
