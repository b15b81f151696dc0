/* Linear blend and dual-quaternion skinning, and bone transforms from local poses. */
#include "synth_impl.h"

#include <math.h>
#include <string.h>

ins_status ins_synth_deform_parse(const char *name, ins_synth_deform *out)
{
    SYNTH_ASSERT(name && out);
    if (!strcmp(name, "lbs")) *out = INS_SYNTH_DEFORM_LBS;
    else if (!strcmp(name, "dqs")) *out = INS_SYNTH_DEFORM_DQS;
    else return ins_fail(INS_ERR_INVALID, "unknown deformation '%s' (lbs or dqs)", name);
    return INS_OK;
}

/* Unit quaternion (w, x, y, z) of a rotation matrix (rows of a [3, 4]), Shepperd's method. */
static void quat_from_matrix(double q[4], const float *m)
{
    double r00 = m[0], r01 = m[1], r02 = m[2], r10 = m[4], r11 = m[5], r12 = m[6];
    double r20 = m[8], r21 = m[9], r22 = m[10];
    double tr = r00 + r11 + r22;
    if (tr > 0) {
        double s = 2 * sqrt(tr + 1);
        q[0] = s / 4;
        q[1] = (r21 - r12) / s;
        q[2] = (r02 - r20) / s;
        q[3] = (r10 - r01) / s;
    } else if (r00 > r11 && r00 > r22) {
        double s = 2 * sqrt(1 + r00 - r11 - r22);
        q[0] = (r21 - r12) / s;
        q[1] = s / 4;
        q[2] = (r01 + r10) / s;
        q[3] = (r02 + r20) / s;
    } else if (r11 > r22) {
        double s = 2 * sqrt(1 + r11 - r00 - r22);
        q[0] = (r02 - r20) / s;
        q[1] = (r01 + r10) / s;
        q[2] = s / 4;
        q[3] = (r12 + r21) / s;
    } else {
        double s = 2 * sqrt(1 + r22 - r00 - r11);
        q[0] = (r10 - r01) / s;
        q[1] = (r02 + r20) / s;
        q[2] = (r12 + r21) / s;
        q[3] = s / 4;
    }
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++) q[i] /= n;
}

static void quat_mul(double out[4], const double a[4], const double b[4])
{
    double r[4] = {
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    };
    memcpy(out, r, sizeof r);
}

/* A bone as a unit dual quaternion: real part q0 (rotation), dual qe = (0, t) q0 / 2. */
static void dualquat_from_bone(double q0[4], double qe[4], const float *b)
{
    quat_from_matrix(q0, b);
    double t[4] = {0, b[3], b[7], b[11]};
    quat_mul(qe, t, q0);
    for (int i = 0; i < 4; i++) qe[i] *= 0.5;
}

static void skin_dqs_vertex(float *out, const float *p, const uint16_t *jt, const float *wt,
                            const double (*q0s)[4], const double (*qes)[4])
{
    double q0[4] = {0}, qe[4] = {0};
    int pivot = 0;
    for (int k = 1; k < INS_SYNTH_MAX_INFLUENCES; k++)
        if (wt[k] > wt[pivot]) pivot = k;
    const double *ref = q0s[jt[pivot]];
    for (int k = 0; k < INS_SYNTH_MAX_INFLUENCES; k++) {
        if (wt[k] == 0) continue;
        const double *a = q0s[jt[k]], *e = qes[jt[k]];
        double w = wt[k];
        if (a[0] * ref[0] + a[1] * ref[1] + a[2] * ref[2] + a[3] * ref[3] < 0) w = -w;
        for (int i = 0; i < 4; i++) {
            q0[i] += w * a[i];
            qe[i] += w * e[i];
        }
    }
    double n = sqrt(q0[0] * q0[0] + q0[1] * q0[1] + q0[2] * q0[2] + q0[3] * q0[3]);
    for (int i = 0; i < 4; i++) {
        q0[i] /= n;
        qe[i] /= n;
    }
    /* Rotation of the unit real part; translation 2 (w0 ve - we v0 + v0 x ve). */
    double w = q0[0], x = q0[1], y = q0[2], z = q0[3];
    double R[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                   2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                   2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
    double t[3] = {
        2 * (w * qe[1] - qe[0] * x + (y * qe[3] - z * qe[2])),
        2 * (w * qe[2] - qe[0] * y + (z * qe[1] - x * qe[3])),
        2 * (w * qe[3] - qe[0] * z + (x * qe[2] - y * qe[1])),
    };
    for (int i = 0; i < 3; i++)
        out[i] = (float)(R[3 * i] * p[0] + R[3 * i + 1] * p[1] + R[3 * i + 2] * p[2] + t[i]);
}

void ins_synth_skin(float *out, const float *positions, const uint16_t *joints,
                    const float *weights, size_t num_vertices, const float *bones,
                    int num_joints, ins_synth_deform deform)
{
    SYNTH_ASSERT(out && positions && joints && weights && bones && num_joints > 0);
    SYNTH_ASSERT(num_joints <= INS_MAX_BONES);
    for (size_t v = 0; v < num_vertices * INS_SYNTH_MAX_INFLUENCES; v++)
        SYNTH_ASSERT(joints[v] < num_joints || weights[v] == 0);
    if (deform == INS_SYNTH_DEFORM_LBS) {
        for (size_t v = 0; v < num_vertices; v++) {
            const float *p = positions + 3 * v;
            double acc[3] = {0, 0, 0};
            for (int k = 0; k < INS_SYNTH_MAX_INFLUENCES; k++) {
                double w = weights[4 * v + k];
                if (w == 0) continue;
                const float *b = bones + 12 * joints[4 * v + k];
                for (int i = 0; i < 3; i++)
                    acc[i] += w * ((double)b[4 * i] * p[0] + (double)b[4 * i + 1] * p[1] +
                                   (double)b[4 * i + 2] * p[2] + b[4 * i + 3]);
            }
            for (int i = 0; i < 3; i++) out[3 * v + i] = (float)acc[i];
        }
        return;
    }
    double q0s[INS_MAX_BONES][4], qes[INS_MAX_BONES][4];
    for (int j = 0; j < num_joints; j++) dualquat_from_bone(q0s[j], qes[j], bones + 12 * j);
    for (size_t v = 0; v < num_vertices; v++)
        skin_dqs_vertex(out + 3 * v, positions + 3 * v, joints + 4 * v, weights + 4 * v,
                        (const double(*)[4])q0s, (const double(*)[4])qes);
}

ins_status ins_synth_bones_from_local(float *bones, const ins_io_skeleton *skeleton,
                                      const float *local)
{
    SYNTH_ASSERT(bones && skeleton && local);
    ins_io_motion one = {.num_frames = 1, .num_joints = skeleton->num_joints, .fps = 0,
                         .local = (float *)local};
    ins_io_status s = ins_io_motion_bones(skeleton, &one, 0, bones);
    if (s) return ins_fail(INS_ERR_NUMERIC, "%s", ins_io_last_error());
    return INS_OK;
}
