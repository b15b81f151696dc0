/* Reading a dataset directory (docs/DATASET.md): dataset.json, poses.safetensors and the
 * per-frame meshes, with every mismatch a user can make reported in one line. */
#include "ins_train.h"

#include "ins_io.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DATASET_FORMAT "ins-dataset-1"

struct ins_dataset {
    char *dir;
    int n_frames, n_bones;
    double fps;
    int correspondence;
    char (*joint_names)[64];
    int parents[INS_MAX_BONES];
    unsigned char weightless[INS_MAX_BONES]; /* the skeleton's "weightless" joints */
    float rest[INS_MAX_BONES * 3];
    float *bones; /* [F, J, 12] */
};

static ins_status fail_json(const char *path, const char *what)
{
    return ins_fail(INS_ERR_FORMAT, "%s: %s", path, what);
}

static ins_status read_skeleton(ins_dataset *d, json_t *sk, const char *path)
{
    json_t *names = json_object_get(sk, "joints"), *parents = json_object_get(sk, "parents");
    json_t *rest = json_object_get(sk, "rest");
    if (!json_is_array(names) || !json_is_array(parents) || !json_is_array(rest))
        return fail_json(path, "skeleton needs arrays 'joints', 'parents' and 'rest'");
    int J = (int)json_array_size(names);
    if (J < 1 || J > INS_MAX_BONES)
        return ins_fail(INS_ERR_FORMAT, "%s: skeleton has %d joints (1 to %d supported)", path, J, INS_MAX_BONES);
    if ((int)json_array_size(parents) != J || (int)json_array_size(rest) != J)
        return ins_fail(INS_ERR_FORMAT, "%s: skeleton has %d joints but %zu parents and %zu rest positions",
                        path, J, json_array_size(parents), json_array_size(rest));
    d->n_bones = J;
    d->joint_names = calloc(J, sizeof *d->joint_names);
    if (!d->joint_names) return ins_fail(INS_ERR_NOMEM, "out of memory");
    for (int j = 0; j < J; j++) {
        const char *nm = json_string_value(json_array_get(names, j));
        json_t *p = json_array_get(parents, j), *r = json_array_get(rest, j);
        if (!nm) return ins_fail(INS_ERR_FORMAT, "%s: joint %d has no name", path, j);
        snprintf(d->joint_names[j], 64, "%s", nm);
        if (!json_is_integer(p)) return ins_fail(INS_ERR_FORMAT, "%s: parent of joint %d is not an integer", path, j);
        d->parents[j] = (int)json_integer_value(p);
        if (d->parents[j] >= j || d->parents[j] < -1 || (j == 0) != (d->parents[j] == -1))
            return ins_fail(INS_ERR_FORMAT, "%s: joint %d ('%s') has parent %d: parents must come first and only joint 0 is a root",
                            path, j, nm, d->parents[j]);
        if (!json_is_array(r) || json_array_size(r) != 3)
            return ins_fail(INS_ERR_FORMAT, "%s: rest position of joint %d is not 3 numbers", path, j);
        for (int i = 0; i < 3; i++) {
            json_t *v = json_array_get(r, i);
            double x = json_number_value(v);
            if (!json_is_number(v) || !isfinite(x))
                return ins_fail(INS_ERR_FORMAT, "%s: rest position of joint %d is not finite", path, j);
            d->rest[3 * j + i] = (float)x;
        }
    }
    /* optional: joints the source's skin gives no weight (ins dataset from a glTF skin) */
    json_t *weightless = json_object_get(sk, "weightless");
    if (weightless && !json_is_array(weightless))
        return fail_json(path, "skeleton 'weightless' is not an array of joint names");
    for (size_t i = 0; weightless && i < json_array_size(weightless); i++) {
        const char *nm = json_string_value(json_array_get(weightless, i));
        int j = 0;
        while (nm && j < J && strcmp(d->joint_names[j], nm)) j++;
        if (!nm || j == J)
            return ins_fail(INS_ERR_FORMAT, "%s: skeleton 'weightless' names '%s', not a joint", path, nm ? nm : "?");
        d->weightless[j] = 1;
    }
    return INS_OK;
}

static ins_status read_poses(ins_dataset *d)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/poses.safetensors", d->dir);
    ins_st_file *f;
    ins_status s = ins_st_read(&f, path);
    if (s) return s;
    ins_st_tensor t;
    if (!ins_st_get(f, "bones", &t)) s = ins_fail(INS_ERR_FORMAT, "%s has no tensor 'bones'", path);
    else if (strcmp(t.dtype, "F32") || t.ndim != 4 || t.shape[2] != 3 || t.shape[3] != 4)
        s = ins_fail(INS_ERR_FORMAT, "%s: 'bones' must be F32 [frames, joints, 3, 4]", path);
    else if (t.shape[0] != d->n_frames || t.shape[1] != d->n_bones)
        s = ins_fail(INS_ERR_MISMATCH, "%s: 'bones' is for %lld frames of %lld joints, the dataset has %d frames of %d joints",
                     path, (long long)t.shape[0], (long long)t.shape[1], d->n_frames, d->n_bones);
    if (!s) {
        d->bones = malloc(t.bytes);
        if (!d->bones) s = ins_fail(INS_ERR_NOMEM, "out of memory");
        else memcpy(d->bones, t.data, t.bytes);
    }
    for (size_t i = 0; !s && i < (size_t)d->n_frames * d->n_bones * 12; i++)
        if (!isfinite(d->bones[i]))
            s = ins_fail(INS_ERR_INVALID, "%s: frame %zu, bone %zu is not finite (NaN or Inf)", path,
                         i / (12 * (size_t)d->n_bones), i / 12 % (size_t)d->n_bones);
    ins_st_free(f);
    return s;
}

ins_status ins_dataset_open(ins_dataset **out, const char *dir)
{
    *out = NULL;
    ins_dataset *d = calloc(1, sizeof *d);
    if (!d || !(d->dir = strdup(dir))) {
        free(d);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    char path[4096];
    snprintf(path, sizeof path, "%s/dataset.json", dir);
    json_error_t err;
    json_t *root = json_load_file(path, 0, &err);
    ins_status s = INS_OK;
    if (!root) {
        FILE *f = fopen(path, "r");
        s = f ? ins_fail(INS_ERR_FORMAT, "%s:%d: %s", path, err.line, err.text)
              : ins_fail(INS_ERR_IO, "%s is not a dataset (no readable dataset.json)", dir);
        if (f) fclose(f);
    }
    const char *fmt = root ? json_string_value(json_object_get(root, "format")) : NULL;
    if (!s && (!fmt || strcmp(fmt, DATASET_FORMAT)))
        s = ins_fail(INS_ERR_FORMAT, "%s: format is not '%s'", path, DATASET_FORMAT);
    json_t *frames = root ? json_object_get(root, "frames") : NULL;
    if (!s && (!json_is_integer(frames) || json_integer_value(frames) < 1 || json_integer_value(frames) > 1000000))
        s = ins_fail(INS_ERR_FORMAT, "%s: 'frames' must be a positive integer", path);
    if (!s) {
        d->n_frames = (int)json_integer_value(frames);
        json_t *fps = json_object_get(root, "fps");
        d->fps = json_is_number(fps) ? json_number_value(fps) : 30;
        d->correspondence = json_is_true(json_object_get(root, "correspondence"));
        s = read_skeleton(d, json_object_get(root, "skeleton"), path);
    }
    json_decref(root);
    if (!s) s = read_poses(d);
    if (s) ins_dataset_free(d);
    else *out = d;
    return s;
}

void ins_dataset_free(ins_dataset *d)
{
    if (!d) return;
    free(d->dir);
    free(d->joint_names);
    free(d->bones);
    free(d);
}

int ins_dataset_num_frames(const ins_dataset *d) { return d->n_frames; }
int ins_dataset_num_bones(const ins_dataset *d) { return d->n_bones; }
double ins_dataset_fps(const ins_dataset *d) { return d->fps; }
int ins_dataset_has_correspondence(const ins_dataset *d) { return d->correspondence; }
const float *ins_dataset_rest_joints(const ins_dataset *d) { return d->rest; }
const int *ins_dataset_parents(const ins_dataset *d) { return d->parents; }
const char *ins_dataset_joint_name(const ins_dataset *d, int j) { return d->joint_names[j]; }
int ins_dataset_joint_weightless(const ins_dataset *d, int j) { return d->weightless[j]; }
const char *ins_dataset_dir(const ins_dataset *d) { return d->dir; }

const float *ins_dataset_bones(const ins_dataset *d, int frame)
{
    return d->bones + (size_t)frame * d->n_bones * 12;
}

void ins_dataset_frame_path(const ins_dataset *d, int frame, char *buf, size_t size)
{
    snprintf(buf, size, "%s/frames/%06d.ply", d->dir, frame);
}

ins_status ins_dataset_rest_points(const ins_dataset *d, float **points, int *n)
{
    *points = NULL;
    *n = 0;
    char path[4096];
    snprintf(path, sizeof path, "%s/rest/mesh.ply", d->dir);
    ins_io_mesh mesh = {0};
    if (ins_io_mesh_read(path, &mesh))
        return ins_fail(INS_ERR_IO, "the dataset has no readable rest mesh: %s", ins_io_last_error());
    if (mesh.num_vertices == 0) {
        ins_io_mesh_free(&mesh);
        return ins_fail(INS_ERR_FORMAT, "%s has no vertices", path);
    }
    *points = mesh.positions; /* handed over */
    *n = (int)mesh.num_vertices;
    mesh.positions = NULL;
    ins_io_mesh_free(&mesh);
    return INS_OK;
}

ins_status ins_dataset_rest_skin(const ins_dataset *d, float **points, float **weights, int *n)
{
    *points = *weights = NULL;
    *n = 0;
    char mesh_path[4096], skin_path[4096];
    snprintf(mesh_path, sizeof mesh_path, "%s/rest/mesh.ply", d->dir);
    snprintf(skin_path, sizeof skin_path, "%s/rest/skin.safetensors", d->dir);
    ins_io_mesh mesh = {0};
    if (ins_io_mesh_read(mesh_path, &mesh))
        return ins_fail(INS_ERR_IO, "the dataset has no readable rest mesh: %s", ins_io_last_error());
    ins_st_file *f;
    ins_status s = ins_st_read(&f, skin_path);
    if (s) {
        ins_io_mesh_free(&mesh);
        return s;
    }
    ins_st_tensor t;
    if (!ins_st_get(f, "weights", &t) || strcmp(t.dtype, "F32") || t.ndim != 2)
        s = ins_fail(INS_ERR_FORMAT, "%s has no F32 [vertices, joints] tensor 'weights'", skin_path);
    else if (t.shape[0] != (int64_t)mesh.num_vertices || t.shape[1] != d->n_bones)
        s = ins_fail(INS_ERR_MISMATCH, "%s: 'weights' is [%lld, %lld], the rest mesh has %zu vertices and the skeleton %d joints",
                     skin_path, (long long)t.shape[0], (long long)t.shape[1], mesh.num_vertices, d->n_bones);
    if (!s) {
        *weights = malloc(t.bytes);
        *points = malloc(sizeof(float) * 3 * mesh.num_vertices);
        if (!*weights || !*points) s = ins_fail(INS_ERR_NOMEM, "out of memory");
        else {
            memcpy(*weights, t.data, t.bytes);
            memcpy(*points, mesh.positions, sizeof(float) * 3 * mesh.num_vertices);
            *n = (int)mesh.num_vertices;
        }
    }
    if (s) {
        free(*points), free(*weights);
        *points = *weights = NULL;
    }
    ins_st_free(f);
    ins_io_mesh_free(&mesh);
    return s;
}

/* The mesh the body's size and reach come from: the rest mesh, or for scans without one
 * the first frame, with the joints of the same pose ([J,3] into joints). */
static ins_status body_mesh(const ins_dataset *d, ins_io_mesh *mesh, float *joints, char *path, size_t cap)
{
    snprintf(path, cap, "%s/rest/mesh.ply", d->dir);
    FILE *f = fopen(path, "rb");
    const float *B = NULL;
    if (f) fclose(f);
    else ins_dataset_frame_path(d, 0, path, cap), B = ins_dataset_bones(d, 0);
    for (int j = 0; j < d->n_bones; j++)
        for (int a = 0; a < 3; a++) {
            const float *r = d->rest + 3 * j, *b = B ? B + 12 * j + 4 * a : NULL;
            joints[3 * j + a] = b ? b[0] * r[0] + b[1] * r[1] + b[2] * r[2] + b[3] : r[a];
        }
    if (ins_io_mesh_read(path, mesh)) return ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    return INS_OK;
}

static double segment_dist2(const float *p, const float *a, const float *b)
{
    double ab[3], ap[3], t = 0, len2 = 0, d2 = 0;
    for (int i = 0; i < 3; i++) ab[i] = b[i] - a[i], ap[i] = p[i] - a[i], t += ab[i] * ap[i], len2 += ab[i] * ab[i];
    t = len2 > 0 ? fmin(fmax(t / len2, 0), 1) : 0;
    for (int i = 0; i < 3; i++) d2 += (ap[i] - t * ab[i]) * (ap[i] - t * ab[i]);
    return d2;
}

/* The body's size (largest side of its box) and reach (farthest vertex from its nearest
 * bone segment), from one read of the mesh. */
static ins_status measure_body(const ins_dataset *d, double *size, double *reach)
{
    char path[4096];
    float joints[INS_MAX_BONES * 3];
    ins_io_mesh mesh = {0};
    ins_status s = body_mesh(d, &mesh, joints, path, sizeof path);
    if (s) return s;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, worst = 0;
    for (size_t i = 0; i < mesh.num_vertices; i++) {
        const float *p = mesh.positions + 3 * i;
        for (int a = 0; a < 3; a++) lo[a] = fmin(lo[a], p[a]), hi[a] = fmax(hi[a], p[a]);
        double best = INFINITY;
        for (int j = 0; j < d->n_bones; j++) {
            int q = d->parents[j] >= 0 ? d->parents[j] : j;
            best = fmin(best, segment_dist2(p, joints + 3 * q, joints + 3 * j));
        }
        worst = fmax(worst, best);
    }
    ins_io_mesh_free(&mesh);
    *size = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
    if (!(*size > 0) || !isfinite(*size)) return ins_fail(INS_ERR_FORMAT, "%s has no extent", path);
    *reach = sqrt(worst);
    if (!isfinite(*reach)) return ins_fail(INS_ERR_FORMAT, "%s: the body's reach is not finite", path);
    return INS_OK;
}

ins_status ins_dataset_normalize_model(ins_model *m, const ins_dataset *d)
{
    double size, reach;
    ins_status s = measure_body(d, &size, &reach);
    if (!s) s = ins_model_set_normalization(m, ins_dataset_rest_joints(d), (float)(INS_BODY_SIZE / size));
    if (!s) s = ins_model_set_reach(m, (float)reach);
    return s;
}
