/* POSES.json: a skeleton and per-frame joint rotations (ins_io_poses.h). */
#define _POSIX_C_SOURCE 200809L /* strdup */
#include "ins_io_poses.h"
#include "skeleton_impl.h"

#include <jansson.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void ins_io_poses_free(ins_io_poses *poses)
{
    INS_IO_ASSERT(poses);
    if (poses->frame_names)
        for (int f = 0; f < poses->motion.num_frames; f++) free(poses->frame_names[f]);
    free(poses->frame_names);
    ins_io_skeleton_free(&poses->skeleton);
    ins_io_motion_free(&poses->motion);
    memset(poses, 0, sizeof *poses);
}

/* n finite numbers from a JSON array of exactly n; 0 otherwise. */
static int read_numbers(double *out, const json_t *a, size_t n)
{
    if (!json_is_array(a) || json_array_size(a) != n) return 0;
    for (size_t i = 0; i < n; i++) {
        const json_t *v = json_array_get(a, i);
        if (!json_is_number(v)) return 0;
        out[i] = json_number_value(v);
        if (!isfinite(out[i]) || fabs(out[i]) > INS_IO_BVH_MAX_VALUE) return 0;
    }
    return 1;
}

static ins_io_status read_skeleton(ins_io_skeleton *sk, const json_t *j, const char *path)
{
    const json_t *names = json_object_get(j, "joints"), *parents = json_object_get(j, "parents");
    const json_t *rest = json_object_get(j, "rest");
    if (!json_is_array(names) || !json_is_array(parents) || !json_is_array(rest))
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: skeleton needs arrays 'joints', 'parents' and 'rest'", path);
    size_t n = json_array_size(names);
    if (n < 1 || n > INS_IO_BVH_MAX_JOINTS)
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: the skeleton has %zu joints (1 to %d supported)", path, n,
                           INS_IO_BVH_MAX_JOINTS);
    if (json_array_size(parents) != n || json_array_size(rest) != n)
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: the skeleton has %zu joints but %zu parents and %zu rest positions",
                           path, n, json_array_size(parents), json_array_size(rest));
    ins_io_status s = ins_io_skeleton_alloc(sk, (int)n);
    if (s) return s;
    double r[INS_IO_BVH_MAX_JOINTS][3];
    for (size_t i = 0; i < n; i++) {
        const char *name = json_string_value(json_array_get(names, i));
        const json_t *p = json_array_get(parents, i);
        if (!name || !*name) return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: joint %zu has no name", path, i);
        if (!json_is_integer(p) || json_integer_value(p) >= (json_int_t)i || json_integer_value(p) < -1 ||
            (i > 0) != (json_integer_value(p) >= 0))
            return ins_io_fail(INS_IO_STATUS_BAD_FILE,
                               "%s: joint %zu ('%s') has a bad parent: parents come first and only joint 0 is a root",
                               path, i, name);
        if (!read_numbers(r[i], json_array_get(rest, i), 3))
            return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: the rest position of joint %zu ('%s') is not 3 finite numbers",
                               path, i, name);
        if ((s = ins_io_skeleton_set_name(sk, (int)i, name, strlen(name)))) return s;
        int par = (int)json_integer_value(p);
        sk->parents[i] = par;
        float *l = sk->rest_local + 12 * i;
        for (int a = 0; a < 3; a++) {
            l[5 * a] = 1;
            l[4 * a + 3] = (float)(par < 0 ? r[i][a] : r[i][a] - r[par][a]);
        }
    }
    return ins_io_skeleton_finish_rest(sk);
}

/* q = (x, y, z, w) from a quaternion or an axis-angle vector. */
static int read_rotation(double q[4], const json_t *a, int axis_angle)
{
    if (axis_angle) {
        double v[3];
        if (!read_numbers(v, a, 3)) return 0;
        double angle = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        double k = angle > 0 ? sin(angle / 2) / angle : 0.5;
        q[0] = v[0] * k, q[1] = v[1] * k, q[2] = v[2] * k, q[3] = cos(angle / 2);
        return 1;
    }
    if (!read_numbers(q, a, 4)) return 0;
    double norm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(norm > 1e-6)) return 0;
    for (int i = 0; i < 4; i++) q[i] /= norm;
    return 1;
}

static ins_io_status read_frames(ins_io_poses *p, const json_t *frames, int axis_angle, double fps,
                                 const char *path)
{
    const ins_io_skeleton *sk = &p->skeleton;
    int J = sk->num_joints;
    size_t F = json_array_size(frames);
    if (!json_is_array(frames) || F < 1 || F > 10000000)
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: 'frames' must be a non-empty array", path);
    ins_io_status s = ins_io_motion_alloc(&p->motion, (int)F, J, fps);
    if (s) return s;
    p->frame_names = calloc(F, sizeof *p->frame_names);
    if (!p->frame_names) return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "out of memory");
    for (size_t f = 0; f < F; f++) {
        const json_t *fr = json_array_get(frames, f), *rot = json_object_get(fr, "rotations");
        const json_t *root = json_object_get(fr, "root"), *name = json_object_get(fr, "name");
        if (!json_is_object(fr) || !json_is_array(rot) || json_array_size(rot) != (size_t)J)
            return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: frame %zu needs 'rotations' for each of the %d joints", path,
                               f, J);
        if (name && !json_is_string(name))
            return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: the name of frame %zu is not a string", path, f);
        p->frame_names[f] = strdup(name ? json_string_value(name) : "");
        if (!p->frame_names[f]) return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "out of memory");
        double t0[3];
        if (root && !read_numbers(t0, root, 3))
            return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: the root of frame %zu is not 3 finite numbers", path, f);
        for (int j = 0; j < J; j++) {
            double q[4], t[3], m[12];
            if (!read_rotation(q, json_array_get(rot, (size_t)j), axis_angle))
                return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: frame %zu, joint %d ('%s'): not %s", path, f, j,
                                   sk->names[j],
                                   axis_angle ? "3 finite numbers (axis-angle)" : "a quaternion x, y, z, w");
            for (int a = 0; a < 3; a++) t[a] = j == 0 && root ? t0[a] : sk->rest_local[12 * j + 4 * a + 3];
            ins_io_affine_from_trs(m, t, q, NULL);
            ins_io_affine_to_float(p->motion.local + ((size_t)f * J + j) * 12, m);
        }
    }
    return INS_IO_STATUS_OK;
}

ins_io_status ins_io_poses_read(const char *path, ins_io_poses *out)
{
    INS_IO_ASSERT(path && out);
    memset(out, 0, sizeof *out);
    json_error_t err;
    json_t *root = json_load_file(path, 0, &err);
    if (!root) {
        FILE *f = fopen(path, "rb");
        if (!f) return ins_io_fail(INS_IO_STATUS_IO_ERROR, "cannot open %s", path);
        fclose(f);
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s:%d: %s", path, err.line, err.text);
    }
    ins_io_status s = INS_IO_STATUS_OK;
    const json_t *fmt = json_object_get(root, "format"), *units = json_object_get(root, "units");
    const json_t *fps = json_object_get(root, "fps"), *rotation = json_object_get(root, "rotation");
    const char *rot = rotation ? json_string_value(rotation) : "quaternion";
    if (!json_is_object(root)) s = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: not a JSON object", path);
    else if (fmt && (!json_is_string(fmt) || strcmp(json_string_value(fmt), "ins-poses-1")))
        s = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: format is not 'ins-poses-1'", path);
    else if (units && (!json_is_string(units) || json_string_length(units) >= sizeof out->units))
        s = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: 'units' must be \"m\", \"cm\" or \"mm\"", path);
    else if (fps && (!json_is_number(fps) || !(json_number_value(fps) > 0) || json_number_value(fps) > 1e6))
        s = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: 'fps' must be a positive number", path);
    else if (!rot || (strcmp(rot, "quaternion") && strcmp(rot, "axis-angle")))
        s = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: 'rotation' must be \"quaternion\" or \"axis-angle\"", path);
    else if (!json_is_object(json_object_get(root, "skeleton")))
        s = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: no 'skeleton' object", path);
    if (!s) s = read_skeleton(&out->skeleton, json_object_get(root, "skeleton"), path);
    if (!s) s = read_frames(out, json_object_get(root, "frames"), !strcmp(rot, "axis-angle"),
                            fps ? json_number_value(fps) : 0, path);
    if (!s && units) snprintf(out->units, sizeof out->units, "%s", json_string_value(units));
    json_decref(root);
    if (s) ins_io_poses_free(out);
    return s;
}
