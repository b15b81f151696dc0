/* A pose for one frame: the bone transforms checked and inverted, and the pose code z from
 * the bone encoder (a per-bone MLP with shared weights, concatenated, then a linear map). */
#include "ins_impl.h"

#include <string.h>

typedef struct {
    ins_arena ar;
    ins_real *feat_in;  /* [J, 9] encoder input */
    ins_mlp_acts bone, out;
} encoder_state;

/* A bone's transform as the encoder sees it: the first two rotation columns, then t. */
static void bone_features(ins_real *f, const ins_real *b)
{
    f[0] = b[0], f[1] = b[4], f[2] = b[8];
    f[3] = b[1], f[4] = b[5], f[5] = b[9];
    f[6] = b[3], f[7] = b[7], f[8] = b[11];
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
    st->feat_in = ins_arena_alloc(&st->ar, (size_t)J * 9);
    for (int b = 0; b < J; b++) bone_features(st->feat_in + 9 * b, pose->bones[b]);
    const ins_real *feat = ins_mlp_forward(&st->bone, &st->ar, m->params, &m->bone_mlp,
                                           st->feat_in, NULL, J);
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
    const ins_real *feat = st->bone.post[m->bone_mlp.n_layers - 1];
    ins_real *dfeat = ins_arena_zalloc(&st->ar, (size_t)J * m->cfg.bone_feat);
    ins_mlp_backward(dfeat, G, NULL, dz, &st->out, &st->ar, m->params, &m->bone_out, feat, NULL, 1);
    ins_mlp_backward(NULL, G, NULL, dfeat, &st->bone, &st->ar, m->params, &m->bone_mlp,
                     st->feat_in, NULL, J);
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
