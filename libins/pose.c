/* A pose for one frame: the bone transforms checked and inverted, taken into model
 * coordinates, and the pose code z from the bone encoder: the pose feature (each bone's
 * rotation relative to its parent), through a per-bone MLP with shared weights (INS) or
 * not (SNARF), concatenated, then a linear map. */
#include "ins_impl.h"

#include <string.h>

typedef struct {
    ins_arena ar;
    ins_real *feat_in;  /* [J, 6] encoder input: the pose feature */
    ins_mlp_acts bone, out;
} encoder_state;

void ins_pose_feature(ins_real *feat, const ins_real *bones, const int *parents, int J)
{
    for (int b = 0; b < J; b++) {
        ins_real *f = feat + 6 * b;
        int p = parents[b];
        if (p < 0) {
            for (int i = 0; i < 6; i++) f[i] = 0;
            continue;
        }
        const ins_real *Rp = bones + 12 * p, *Rb = bones + 12 * b;
        for (int c = 0; c < 2; c++) /* column c of Rp^T Rb, minus the identity's */
            for (int i = 0; i < 3; i++) {
                ins_real s = 0;
                for (int k = 0; k < 3; k++) s += Rp[k * 4 + i] * Rb[k * 4 + c];
                f[3 * c + i] = s - (i == c);
            }
    }
}

/* to_model = S B_0^-1 and the bones S B_0^-1 B_b S^-1, with S(x) = k (x - c). */
static void model_frame(ins_pose *pose, const ins_model *m)
{
    int J = m->cfg.n_bones;
    const ins_real *B0 = pose->bones[0];
    ins_real k = m->norm[3], c[3] = {m->norm[0], m->norm[1], m->norm[2]};
    ins_real inv0[12];
    ins_rigid_inverse(inv0, B0);
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            pose->to_model[i * 4 + j] = k * inv0[i * 4 + j];
            pose->to_world[i * 4 + j] = B0[i * 4 + j] / k;
        }
        pose->to_model[i * 4 + 3] = k * (inv0[i * 4 + 3] - c[i]);
        pose->to_world[i * 4 + 3] = B0[i * 4] * c[0] + B0[i * 4 + 1] * c[1] + B0[i * 4 + 2] * c[2] + B0[i * 4 + 3];
    }
    for (int b = 0; b < J; b++) {
        ins_real M[12], *out = pose->model_bones[b];
        const ins_real *Bb = pose->bones[b];
        for (int i = 0; i < 3; i++) { /* M = B_0^-1 B_b */
            for (int j = 0; j < 4; j++) {
                ins_real s = 0;
                for (int q = 0; q < 3; q++) s += inv0[i * 4 + q] * Bb[q * 4 + j];
                M[i * 4 + j] = s;
            }
            M[i * 4 + 3] += inv0[i * 4 + 3];
        }
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) out[i * 4 + j] = M[i * 4 + j];
            ins_real rc = M[i * 4] * c[0] + M[i * 4 + 1] * c[1] + M[i * 4 + 2] * c[2];
            out[i * 4 + 3] = k * (rc + M[i * 4 + 3] - c[i]);
        }
        ins_rigid_inverse(pose->model_bones_inv[b], out);
    }
}

/* Rigid within float noise: R^T R = I and det R = +1. */
static int is_rigid(const ins_real *b)
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double d = 0;
            for (int k = 0; k < 3; k++) d += (double)b[k * 4 + i] * b[k * 4 + j];
            if (fabs(d - (i == j)) > 1e-3) return 0;
        }
    return 1;
}

ins_status ins_pose_prepare(ins_pose *pose, const ins_model *m, const ins_real *bones)
{
    memset(pose, 0, sizeof *pose);
    int J = m->cfg.n_bones;
    for (int b = 0; b < J; b++) {
        const ins_real *B = bones + 12 * b;
        for (int i = 0; i < 12; i++)
            if (!isfinite(B[i]))
                return ins_fail(INS_ERR_INVALID, "bone %d of the pose is not finite (NaN or Inf)", b);
        if (!is_rigid(B))
            return ins_fail(INS_ERR_INVALID, "bone %d of the pose is not a rigid transform", b);
    }
    pose->n_bones = J;
    for (int b = 0; b < J; b++) {
        memcpy(pose->bones[b], bones + 12 * b, sizeof(ins_real) * 12);
        ins_rigid_inverse(pose->bones_inv[b], pose->bones[b]);
    }
    model_frame(pose, m);
    int P = m->cfg.pose_dim;
    pose->z = calloc(P > 0 ? P : 1, sizeof(ins_real));
    encoder_state *st = calloc(1, sizeof *st);
    if (!pose->z || !st) {
        free(st);
        ins_pose_free(pose);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    pose->enc = st;
    if (!ins_model_uses_pose_code(m)) return INS_OK;
    st->feat_in = ins_arena_alloc(&st->ar, (size_t)J * 6);
    ins_pose_feature(st->feat_in, bones, m->parents, J);
    const ins_real *feat = st->feat_in;
    if (m->cfg.bone_layers > 0)
        feat = ins_mlp_forward(&st->bone, &st->ar, m->params, &m->bone_mlp, st->feat_in, NULL, J);
    const ins_real *z = ins_mlp_forward(&st->out, &st->ar, m->params, &m->bone_out, feat, NULL, 1);
    memcpy(pose->z, z, sizeof(ins_real) * P);
    return INS_OK;
}

void ins_bone_encoder_backward(ins_real *G, const ins_real *dz, const ins_pose *pose,
                               const ins_model *m)
{
    if (!ins_model_uses_pose_code(m)) return;
    encoder_state *st = pose->enc;
    int J = m->cfg.n_bones;
    ins_arena_mark mk = ins_arena_save(&st->ar);
    if (m->cfg.bone_layers == 0) { /* the feature goes straight into the linear map */
        ins_mlp_backward(NULL, G, NULL, dz, &st->out, &st->ar, m->params, &m->bone_out, st->feat_in, NULL, 1);
    } else {
        const ins_real *feat = st->bone.post[m->bone_mlp.n_layers - 1];
        ins_real *dfeat = ins_arena_zalloc(&st->ar, (size_t)J * m->cfg.bone_feat);
        ins_mlp_backward(dfeat, G, NULL, dz, &st->out, &st->ar, m->params, &m->bone_out, feat, NULL, 1);
        ins_mlp_backward(NULL, G, NULL, dfeat, &st->bone, &st->ar, m->params, &m->bone_mlp,
                         st->feat_in, NULL, J);
    }
    ins_arena_restore(&st->ar, mk);
}

void ins_pose_free(ins_pose *pose)
{
    encoder_state *st = pose->enc;
    if (st) {
        ins_arena_free(&st->ar);
        free(st);
    }
    free(pose->z);
    pose->z = NULL;
    pose->enc = NULL;
}

ins_status ins_rest_pose_prepare(ins_pose *pose, const ins_model *m)
{
    ins_real bones[INS_MAX_BONES * 12] = {0};
    for (int b = 0; b < m->cfg.n_bones; b++) bones[12 * b] = bones[12 * b + 5] = bones[12 * b + 10] = 1;
    return ins_pose_prepare(pose, m, bones);
}
