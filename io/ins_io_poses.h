/* ins_io poses: a motion given as per-frame joint rotations in JSON ("POSES.json",
 * docs/DATASET.md "Building a dataset from your meshes"), for users whose motion comes
 * from neither BVH nor glTF (SMPL fits, their own solvers).
 *
 * {"format": "ins-poses-1", "units": "m", "fps": 30, "rotation": "quaternion",
 *  "skeleton": {"joints": [...], "parents": [-1, 0, ...], "rest": [[x, y, z], ...]},
 *  "frames": [{"name": "scan_0001", "root": [x, y, z], "rotations": [[x, y, z, w], ...]}]}
 *
 * skeleton is dataset.json's (parents first, only joint 0 a root; rest = joint positions
 * in the rest pose, whose joint frames are the skeleton's axes). Per frame, rotations[j]
 * is joint j's rotation relative to its parent (a quaternion x, y, z, w as glTF writes
 * it, or with "rotation": "axis-angle" a vector whose length is the angle in radians, as
 * SMPL's pose parameters) and root the root joint's position (default: its rest
 * position). units, fps and name are optional; format, when present, must be as above.
 * Errors as elsewhere in ins_io: INS_IO_STATUS_BAD_FILE with "PATH: problem". */
#ifndef INS_IO_POSES_H
#define INS_IO_POSES_H

#include "ins_io.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ins_io_poses {
    ins_io_skeleton skeleton; /* rest_local = [I | rest_j - rest_parent] */
    ins_io_motion motion;     /* local transforms [R_j | offset_j], the root's t = root */
    char **frame_names;       /* [F] each frame's "name", "" where it has none */
    char units[8];            /* the file's "units" ("m", "cm", "mm") or "" */
} ins_io_poses;

/* Reads `path` into `out` (overwritten; zeroed on failure). A quaternion is normalised
 * (a zero one is an error). Between 1 and INS_IO_BVH_MAX_JOINTS joints, >= 1 frame. */
ins_io_status ins_io_poses_read(const char *path, ins_io_poses *out);

/* Releases everything and zeroes `poses` (no-op when zeroed). */
void ins_io_poses_free(ins_io_poses *poses);

#ifdef __cplusplus
}
#endif

#endif /* INS_IO_POSES_H */
