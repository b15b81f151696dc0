/* Private to io/: building skeletons and motions, and the double-precision affine
 * helpers the BVH and glTF readers share (skeleton.c). Affine transforms are 3x4
 * row-major, as in ins_io.h. */
#ifndef INS_IO_SKELETON_IMPL_H
#define INS_IO_SKELETON_IMPL_H

#include "ins_io_impl.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Zeroes `skeleton` and allocates its arrays for `num_joints` joints: names all
 * NULL (the caller sets them with ins_io_skeleton_set_name), parents -1, transforms
 * zero. INS_IO_STATUS_NO_MEMORY (message set) on failure, `skeleton` zeroed. */
ins_io_status ins_io_skeleton_alloc(ins_io_skeleton *skeleton, int num_joints);

/* Copies `name` (`length` bytes, not NUL-terminated) as joint j's name. */
ins_io_status ins_io_skeleton_set_name(ins_io_skeleton *skeleton, int j, const char *name,
                                       size_t length);

/* Fills rest_global (forward kinematics of rest_local) and rest_joints. */
ins_io_status ins_io_skeleton_finish_rest(ins_io_skeleton *skeleton);

/* Zeroes `motion` and allocates local[F,J,3,4] (zeroed). */
ins_io_status ins_io_motion_alloc(ins_io_motion *motion, int num_frames, int num_joints,
                                  double fps);

/* out = a b (out may alias a or b). */
void ins_io_affine_mul(double out[12], const double a[12], const double b[12]);

/* out = a^-1 (out may alias a). Returns 0, leaving out unchanged, when the linear
 * part is singular or the result is not finite. */
int ins_io_affine_invert(double out[12], const double a[12]);

void ins_io_affine_identity(double out[12]);

/* out = [R(q) diag(s) | t] for a unit quaternion q = (x, y, z, w); s may be NULL (1). */
void ins_io_affine_from_trs(double out[12], const double t[3], const double q[4],
                            const double s[3]);

/* Conversions between float and double transforms. */
void ins_io_affine_to_float(float out[12], const double a[12]);
void ins_io_affine_to_double(double out[12], const float a[12]);

#ifdef __cplusplus
}
#endif

#endif /* INS_IO_SKELETON_IMPL_H */
