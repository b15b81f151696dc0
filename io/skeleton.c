/* Skeletons and motions: allocation, forward kinematics, bone transforms, linear
 * blend skinning, and the affine helpers the readers share. */
#include "skeleton_impl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------ affine 3x4 */

void ins_io_affine_identity(double out[12])
{
    memset(out, 0, 12 * sizeof out[0]);
    out[0] = out[5] = out[10] = 1.0;
}

void ins_io_affine_mul(double out[12], const double a[12], const double b[12])
{
    double r[12];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 4; j++) {
            double s = j == 3 ? a[4 * i + 3] : 0.0;
            for (int k = 0; k < 3; k++) {
                s += a[4 * i + k] * b[4 * k + j];
            }
            r[4 * i + j] = s;
        }
    }
    memcpy(out, r, sizeof r);
}

int ins_io_affine_invert(double out[12], const double a[12])
{
    /* Cofactors of the 3x3 part. */
    double c[9] = {
        a[5] * a[10] - a[6] * a[9], a[2] * a[9] - a[1] * a[10], a[1] * a[6] - a[2] * a[5],
        a[6] * a[8] - a[4] * a[10], a[0] * a[10] - a[2] * a[8], a[2] * a[4] - a[0] * a[6],
        a[4] * a[9] - a[5] * a[8],  a[1] * a[8] - a[0] * a[9],  a[0] * a[5] - a[1] * a[4],
    };
    double det = a[0] * c[0] + a[1] * c[3] + a[2] * c[6];
    /* Relative to the matrix's size, so a uniformly tiny (but valid) scale passes. */
    double norm = 0.0;
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 3; k++) {
            norm = fmax(norm, fabs(a[4 * i + k]));
        }
    }
    if (!(fabs(det) > 1e-12 * norm * norm * norm) || !isfinite(det)) {
        return 0;
    }
    double r[12];
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 3; k++) {
            r[4 * i + k] = c[3 * i + k] / det;
        }
        r[4 * i + 3] = -(r[4 * i] * a[3] + r[4 * i + 1] * a[7] + r[4 * i + 2] * a[11]);
    }
    for (int i = 0; i < 12; i++) {
        if (!isfinite(r[i])) {
            return 0;
        }
    }
    memcpy(out, r, sizeof r);
    return 1;
}

void ins_io_affine_from_trs(double out[12], const double t[3], const double q[4],
                            const double s[3])
{
    double x = q[0], y = q[1], z = q[2], w = q[3];
    double rot[9] = {
        1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
        2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
        2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y),
    };
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 3; k++) {
            out[4 * i + k] = rot[3 * i + k] * (s ? s[k] : 1.0);
        }
        out[4 * i + 3] = t[i];
    }
}

void ins_io_affine_to_float(float out[12], const double a[12])
{
    for (int i = 0; i < 12; i++) {
        out[i] = (float)a[i];
    }
}

void ins_io_affine_to_double(double out[12], const float a[12])
{
    for (int i = 0; i < 12; i++) {
        out[i] = a[i];
    }
}

/* --------------------------------------------------------------- skeleton */

void ins_io_skeleton_free(ins_io_skeleton *skeleton)
{
    INS_IO_ASSERT(skeleton);
    if (skeleton->names) {
        for (int j = 0; j < skeleton->num_joints; j++) {
            free(skeleton->names[j]);
        }
    }
    free(skeleton->names);
    free(skeleton->parents);
    free(skeleton->rest_local);
    free(skeleton->rest_global);
    free(skeleton->rest_joints);
    memset(skeleton, 0, sizeof *skeleton);
}

ins_io_status ins_io_skeleton_alloc(ins_io_skeleton *skeleton, int num_joints)
{
    INS_IO_ASSERT(skeleton && num_joints > 0);
    memset(skeleton, 0, sizeof *skeleton);
    size_t n = (size_t)num_joints;
    skeleton->names = calloc(n, sizeof(char *));
    skeleton->parents = malloc(n * sizeof(int));
    skeleton->rest_local = calloc(n, 12 * sizeof(float));
    skeleton->rest_global = calloc(n, 12 * sizeof(float));
    skeleton->rest_joints = calloc(n, 3 * sizeof(float));
    skeleton->num_joints = num_joints;
    if (!skeleton->names || !skeleton->parents || !skeleton->rest_local ||
        !skeleton->rest_global || !skeleton->rest_joints) {
        ins_io_skeleton_free(skeleton);
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "out of memory for a skeleton of %d joints",
                           num_joints);
    }
    for (int j = 0; j < num_joints; j++) {
        skeleton->parents[j] = -1;
    }
    return INS_IO_STATUS_OK;
}

ins_io_status ins_io_skeleton_set_name(ins_io_skeleton *skeleton, int j, const char *name,
                                       size_t length)
{
    INS_IO_ASSERT(skeleton && j >= 0 && j < skeleton->num_joints && (name || length == 0));
    char *copy = malloc(length + 1);
    if (!copy) {
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "out of memory for a joint name");
    }
    if (length) {
        memcpy(copy, name, length);
    }
    copy[length] = '\0';
    free(skeleton->names[j]);
    skeleton->names[j] = copy;
    return INS_IO_STATUS_OK;
}

/* Forward kinematics in double; parents[j] < j makes one pass enough. */
static void forward(double *global, const ins_io_skeleton *skeleton, const float *local)
{
    for (int j = 0; j < skeleton->num_joints; j++) {
        double l[12];
        ins_io_affine_to_double(l, local + 12 * j);
        int p = skeleton->parents[j];
        INS_IO_ASSERT(p < j);
        if (p >= 0) {
            ins_io_affine_mul(global + 12 * j, global + 12 * p, l);
        } else {
            memcpy(global + 12 * j, l, sizeof l);
        }
    }
}

ins_io_status ins_io_skeleton_finish_rest(ins_io_skeleton *skeleton)
{
    ins_io_status status =
        ins_io_skeleton_globals(skeleton, skeleton->rest_local, skeleton->rest_global);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    for (int j = 0; j < skeleton->num_joints; j++) {
        for (int i = 0; i < 3; i++) {
            skeleton->rest_joints[3 * j + i] = skeleton->rest_global[12 * j + 4 * i + 3];
        }
    }
    return INS_IO_STATUS_OK;
}

ins_io_status ins_io_skeleton_globals(const ins_io_skeleton *skeleton, const float *local,
                                      float *global)
{
    INS_IO_ASSERT(skeleton && local && global && skeleton->num_joints > 0);
    double *g = malloc((size_t)skeleton->num_joints * 12 * sizeof(double));
    if (!g) {
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "out of memory for forward kinematics");
    }
    forward(g, skeleton, local);
    for (int j = 0; j < skeleton->num_joints; j++) {
        ins_io_affine_to_float(global + 12 * j, g + 12 * j);
    }
    free(g);
    return INS_IO_STATUS_OK;
}

/* ----------------------------------------------------------------- motion */

void ins_io_motion_free(ins_io_motion *motion)
{
    INS_IO_ASSERT(motion);
    free(motion->local);
    memset(motion, 0, sizeof *motion);
}

ins_io_status ins_io_motion_alloc(ins_io_motion *motion, int num_frames, int num_joints,
                                  double fps)
{
    INS_IO_ASSERT(motion && num_frames >= 0 && num_joints > 0);
    memset(motion, 0, sizeof *motion);
    size_t n = (size_t)num_frames * (size_t)num_joints;
    motion->local = calloc(n ? n : 1, 12 * sizeof(float));
    if (!motion->local) {
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY,
                           "out of memory for a motion of %d frames of %d joints", num_frames,
                           num_joints);
    }
    motion->num_frames = num_frames;
    motion->num_joints = num_joints;
    motion->fps = fps;
    return INS_IO_STATUS_OK;
}

ins_io_status ins_io_motion_bones(const ins_io_skeleton *skeleton, const ins_io_motion *motion,
                                  int frame, float *bones)
{
    INS_IO_ASSERT(skeleton && motion && bones);
    INS_IO_ASSERT(motion->num_joints == skeleton->num_joints);
    INS_IO_ASSERT(frame >= 0 && frame < motion->num_frames);
    int num_joints = skeleton->num_joints;
    double *g = malloc((size_t)num_joints * 12 * sizeof(double));
    if (!g) {
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "out of memory for bone transforms");
    }
    forward(g, skeleton, motion->local + (size_t)frame * num_joints * 12);
    ins_io_status status = INS_IO_STATUS_OK;
    for (int j = 0; j < num_joints && status == INS_IO_STATUS_OK; j++) {
        double rest[12], b[12];
        ins_io_affine_to_double(rest, skeleton->rest_global + 12 * j);
        if (!ins_io_affine_invert(rest, rest)) {
            status = ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                                 "joint %d (%s): rest transform is singular", j,
                                 skeleton->names && skeleton->names[j] ? skeleton->names[j] : "?");
            break;
        }
        ins_io_affine_mul(b, g + 12 * j, rest);
        for (int i = 0; i < 12; i++) {
            if (!isfinite(b[i]) || fabs(b[i]) > 3e38) {
                status = ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                                     "frame %d, joint %d: bone transform is not finite", frame, j);
                break;
            }
        }
        ins_io_affine_to_float(bones + 12 * j, b);
    }
    free(g);
    return status;
}

/* --------------------------------------------------------------- skinning */

void ins_io_skin_positions(float *out, const float *positions, const uint16_t *joints,
                           const float *weights, size_t num_vertices, const float *bones,
                           int num_joints)
{
    INS_IO_ASSERT(out && positions && joints && weights && bones && num_joints > 0);
    INS_IO_ASSERT(out != positions);
    for (size_t v = 0; v < num_vertices; v++) {
        const float *p = positions + 3 * v;
        double acc[3] = {0, 0, 0};
        for (int k = 0; k < 4; k++) {
            double w = weights[4 * v + k];
            if (w == 0.0) {
                continue;
            }
            INS_IO_ASSERT(joints[4 * v + k] < num_joints);
            const float *b = bones + 12 * (size_t)joints[4 * v + k];
            for (int i = 0; i < 3; i++) {
                acc[i] += w * ((double)b[4 * i] * p[0] + (double)b[4 * i + 1] * p[1] +
                               (double)b[4 * i + 2] * p[2] + b[4 * i + 3]);
            }
        }
        for (int i = 0; i < 3; i++) {
            out[3 * v + i] = (float)acc[i];
        }
    }
}
