/* A dataset directory (docs/DATASET.md) from the user's per-frame meshes and bone
 * transforms: converted to metres and +Y up, checked frame by frame, built beside the
 * target and renamed into place. */
#define _GNU_SOURCE /* mkdtemp, nftw */
#include "synth_impl.h"

#include <dirent.h>
#include <errno.h>
#include <ftw.h>
#include <jansson.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

/* Share of the mesh's bounding-box diagonal beyond which a joint is far from the surface,
 * and the share of far joints that fails a frame: a body's joints lie inside it, within
 * a limb's radius of the surface (a few % of its size), so wrong units, a wrong up axis,
 * a shifted mesh or another frame's pose put many joints far out. */
#define FAR_JOINT 0.15
#define MAX_FAR_SHARE 0.25
/* The posed joints' extent over the mesh's: about 0.6 (the limb) to 0.9 (a humanoid). */
#define MIN_EXTENT_RATIO 0.25
#define MAX_EXTENT_RATIO 2.0

static int remove_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st, (void)flag, (void)ftw;
    remove(path);
    return 0;
}

static void remove_tree(const char *dir)
{
    nftw(dir, remove_entry, 16, FTW_DEPTH | FTW_PHYS);
}

/* mkdir -p of the directories above `path`. */
static int make_parents(const char *path)
{
    char p[4096];
    snprintf(p, sizeof p, "%s", path);
    for (char *c = p + 1; *c; c++)
        if (*c == '/') {
            *c = 0;
            if (mkdir(p, 0777) != 0 && errno != EEXIST) return -1;
            *c = '/';
        }
    return 0;
}

/* `dir` may not exist or be an empty directory. */
static ins_status check_target(const char *dir)
{
    struct stat st;
    if (stat(dir, &st) != 0) return INS_OK;
    if (!S_ISDIR(st.st_mode)) return ins_fail(INS_ERR_INVALID, "%s exists and is not a directory", dir);
    if (rmdir(dir) == 0 || errno == ENOENT) return INS_OK; /* empty: replaced by the rename */
    return ins_fail(INS_ERR_INVALID, "%s is not empty: give a new or empty directory for the dataset", dir);
}

/* Reads a mesh by its extension; `what` starts the error message ("frame 3", "the rest
 * mesh"). A glTF comes in its scene space (metres, +Y up by its spec), placed by its node
 * or posed by its skin (ins_io_glb_mesh_read), so a Blender frame under a scaled or
 * turned node needs no --units or --up. */
static ins_status read_mesh(const char *path, ins_io_mesh *mesh, const char *what)
{
    ins_io_status s;
    size_t n = strlen(path);
    int gltf = (n > 4 && !strcasecmp(path + n - 4, ".glb")) || (n > 5 && !strcasecmp(path + n - 5, ".gltf"));
    memset(mesh, 0, sizeof *mesh);
    if (gltf) {
        ins_io_glb_mesh_data d;
        s = ins_io_glb_mesh_read(path, &d);
        if (!s) {
            *mesh = d.mesh;
            memset(&d.mesh, 0, sizeof d.mesh);
            ins_io_glb_mesh_data_free(&d);
        }
    } else if ((n > 4 && !strcasecmp(path + n - 4, ".ply")) || (n > 4 && !strcasecmp(path + n - 4, ".obj"))) {
        s = ins_io_mesh_read(path, mesh);
    } else {
        return ins_fail(INS_ERR_INVALID, "%s: %s is not a mesh file (.ply, .obj, .glb or .gltf)", what, path);
    }
    if (s)
        return ins_fail(s == INS_IO_STATUS_NO_MEMORY ? INS_ERR_NOMEM : INS_ERR_INVALID, "%s: %s", what,
                        ins_io_last_error());
    free(mesh->uvs); /* frames carry positions and faces only */
    mesh->uvs = NULL;
    return INS_OK;
}

/* The turn that makes +Z up +Y up (-90 degrees about X), or the identity. */
static void up_matrix(double U[9], int z_up)
{
    static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, Z[9] = {1, 0, 0, 0, 0, 1, 0, -1, 0};
    memcpy(U, z_up ? Z : I, sizeof I);
}

static void convert_points(float *p, size_t n, const double U[9], double s)
{
    for (size_t i = 0; i < n; i++, p += 3) {
        double x = p[0], y = p[1], z = p[2];
        for (int a = 0; a < 3; a++) p[a] = (float)(s * (U[3 * a] * x + U[3 * a + 1] * y + U[3 * a + 2] * z));
    }
}

/* B = [R | t] -> [U R U^T | s U t]. */
static void convert_bone(float *out, const float *b, const double U[9], double s)
{
    double UR[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            UR[3 * i + j] = 0;
            for (int k = 0; k < 3; k++) UR[3 * i + j] += U[3 * i + k] * b[4 * k + j];
        }
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            double v = 0;
            for (int k = 0; k < 3; k++) v += UR[3 * i + k] * U[3 * j + k];
            out[4 * i + j] = (float)v;
        }
        double t = 0;
        for (int k = 0; k < 3; k++) t += U[3 * i + k] * b[4 * k + 3];
        out[4 * i + 3] = (float)(s * t);
    }
}

static double box_diagonal(const float *p, size_t n)
{
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < n; i++)
        for (int a = 0; a < 3; a++) {
            if (p[3 * i + a] < lo[a]) lo[a] = p[3 * i + a];
            if (p[3 * i + a] > hi[a]) hi[a] = p[3 * i + a];
        }
    double d = 0;
    for (int a = 0; a < 3; a++) d += (double)(hi[a] - lo[a]) * (hi[a] - lo[a]);
    return n ? sqrt(d) : 0;
}

/* The posed-skeleton check of one frame (ins_synth.h). joints: [J, 3], posed. */
static ins_status check_pose(const ins_io_mesh *m, const ins_io_skeleton *sk, const float *joints, int frame,
                             const char *path)
{
    int J = sk->num_joints;
    double mesh_size = box_diagonal(m->positions, m->num_vertices);
    double joint_size = box_diagonal(joints, (size_t)J);
    if (!(mesh_size > 0)) return ins_fail(INS_ERR_INVALID, "frame %d (%s): the mesh has no extent", frame, path);
    const char *hint = "check --units, --motion-units and --up (--no-check skips this check)";
    if (J >= 2 && joint_size > 0 &&
        (joint_size < MIN_EXTENT_RATIO * mesh_size || joint_size > MAX_EXTENT_RATIO * mesh_size))
        return ins_fail(INS_ERR_MISMATCH,
                        "frame %d (%s) does not match its posed skeleton: the joints span %.3g m, the mesh %.3g m; %s",
                        frame, path, joint_size, mesh_size, hint);
    ins_sample_tree *tree = NULL;
    if (ins_sample_tree_build(&tree, m->positions, m->num_vertices, m->faces, m->num_faces))
        return ins_fail(INS_ERR_INVALID, "frame %d (%s): %s", frame, path, ins_sample_last_error());
    float *dist = malloc((size_t)J * sizeof *dist);
    if (!dist) {
        ins_sample_tree_free(tree);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    ins_sample_tree_closest(tree, dist, NULL, joints, (size_t)J, 1);
    ins_sample_tree_free(tree);
    int far = 0, worst = 0;
    for (int j = 0; j < J; j++) {
        far += dist[j] > FAR_JOINT * mesh_size;
        if (dist[j] > dist[worst]) worst = j;
    }
    double worst_dist = dist[worst];
    free(dist);
    if (far > 0 && far > MAX_FAR_SHARE * J)
        return ins_fail(INS_ERR_MISMATCH,
                        "frame %d (%s) does not match its posed skeleton: %d of %d joints are over %.3g m (15%% of "
                        "the mesh's size) from its surface, the farthest ('%s') %.3g m; %s, and which motion frame each mesh is",
                        frame, path, far, J, FAR_JOINT * mesh_size, sk->names[worst], worst_dist, hint);
    return INS_OK;
}

static ins_status write_json(const char *dir, const ins_synth_meshes_input *in, const float *rest, int correspondence)
{
    const ins_io_skeleton *sk = in->skeleton;
    json_t *names = json_array(), *parents = json_array(), *rj = json_array();
    for (int j = 0; j < sk->num_joints; j++) {
        json_array_append_new(names, json_string(sk->names[j]));
        json_array_append_new(parents, json_integer(sk->parents[j]));
        json_array_append_new(rj, json_pack("[fff]", (double)rest[3 * j], (double)rest[3 * j + 1],
                                            (double)rest[3 * j + 2]));
    }
    json_t *source = json_pack("{ssss}", "meshes", in->source_meshes ? in->source_meshes : "", "motion",
                               in->source_motion ? in->source_motion : "");
    json_t *root = json_pack("{sssssIsfs{sososo}sbso}", "format", "ins-dataset-1", "units", "m", "frames",
                             (json_int_t)in->num_frames, "fps", in->fps > 0 ? in->fps : 30.0, "skeleton", "joints",
                             names, "parents", parents, "rest", rj, "correspondence", correspondence, "source",
                             source);
    if (!root) return ins_fail(INS_ERR_NOMEM, "out of memory");
    /* what `ins train --skin-joints auto` leaves out where the dataset has no skin weights */
    json_t *weightless = json_array();
    for (int j = 0; in->weightless && j < sk->num_joints; j++)
        if (in->weightless[j]) json_array_append_new(weightless, json_string(sk->names[j]));
    if (json_array_size(weightless)) json_object_set(json_object_get(root, "skeleton"), "weightless", weightless);
    json_decref(weightless);
    char *text = json_dumps(root, JSON_PRESERVE_ORDER | JSON_INDENT(2) | JSON_REAL_PRECISION(9));
    json_decref(root);
    if (!text) return ins_fail(INS_ERR_NOMEM, "out of memory");
    char path[4400];
    snprintf(path, sizeof path, "%s/dataset.json", dir);
    ins_io_status s = ins_io_atomic_write(path, text, strlen(text));
    free(text);
    return s ? synth_io_fail(s) : INS_OK;
}

static int same_faces(const ins_io_mesh *a, const ins_io_mesh *b)
{
    return a->num_vertices == b->num_vertices && a->num_faces == b->num_faces &&
           !memcmp(a->faces, b->faces, a->num_faces * 3 * sizeof *a->faces);
}

/* Everything but the final rename, into `tmp`. */
static ins_status build(const char *tmp, const ins_synth_meshes_input *in, ins_synth_meshes_report *r)
{
    const ins_io_skeleton *sk = in->skeleton;
    int J = sk->num_joints, F = in->num_frames;
    double U[9], K[9], ms = in->mesh_scale > 0 ? in->mesh_scale : 1, ks = in->motion_scale > 0 ? in->motion_scale : 1;
    up_matrix(U, in->z_up);
    up_matrix(K, in->motion_z_up);
    char path[4400];
    snprintf(path, sizeof path, "%s/frames", tmp);
    if (mkdir(path, 0777) != 0) return ins_fail(INS_ERR_IO, "cannot create %s: %s", path, strerror(errno));

    float *bones = malloc((size_t)F * J * 12 * sizeof *bones);
    float *rest = malloc((size_t)J * 3 * sizeof *rest), *posed = malloc((size_t)J * 3 * sizeof *posed);
    ins_io_mesh rest_mesh = {0}, mesh = {0};
    ins_status s = INS_OK;
    if (!bones || !rest || !posed) {
        s = ins_fail(INS_ERR_NOMEM, "out of memory");
        goto done;
    }
    memcpy(rest, sk->rest_joints, (size_t)J * 3 * sizeof *rest);
    convert_points(rest, (size_t)J, K, ks);
    for (size_t b = 0; b < (size_t)F * J; b++) convert_bone(bones + 12 * b, in->bones + 12 * b, K, ks);

    int correspondence = 0;
    if (in->rest_mesh) {
        if ((s = read_mesh(in->rest_mesh, &rest_mesh, "the rest mesh"))) goto done;
        convert_points(rest_mesh.positions, rest_mesh.num_vertices, U, ms);
        snprintf(path, sizeof path, "%s/rest", tmp);
        if (mkdir(path, 0777) != 0) {
            s = ins_fail(INS_ERR_IO, "cannot create %s: %s", path, strerror(errno));
            goto done;
        }
        snprintf(path, sizeof path, "%s/rest/mesh.ply", tmp);
        ins_io_status is = ins_io_mesh_write(path, &rest_mesh);
        if (is) {
            s = ins_fail(INS_ERR_INVALID, "the rest mesh %s: %s", in->rest_mesh, ins_io_last_error());
            goto done;
        }
        correspondence = 1;
    }

    r->first_open = -1;
    double vsum = 0;
    for (int f = 0; f < F; f++) {
        const char *src = in->mesh_paths[f];
        char what[32];
        snprintf(what, sizeof what, "frame %d", f);
        if ((s = read_mesh(src, &mesh, what))) goto done;
        convert_points(mesh.positions, mesh.num_vertices, U, ms);
        ins_sample_mesh_report rep;
        ins_sample_status ss = ins_sample_mesh_check(&rep, mesh.positions, mesh.num_vertices, mesh.faces,
                                                     mesh.num_faces);
        if (ss) {
            s = ins_fail(INS_ERR_INVALID, "frame %d (%s): %s", f, src, ins_sample_last_error());
            goto done;
        }
        if (!rep.watertight && r->open_frames++ == 0) r->first_open = f, r->first_open_report = rep;
        const float *B = bones + (size_t)f * J * 12;
        for (int j = 0; j < J; j++)
            for (int a = 0; a < 3; a++) {
                const float *row = B + 12 * j + 4 * a, *p = rest + 3 * j;
                posed[3 * j + a] = row[0] * p[0] + row[1] * p[1] + row[2] * p[2] + row[3];
            }
        if (f == 0) r->size = box_diagonal(mesh.positions, mesh.num_vertices);
        if (!in->no_check && (s = check_pose(&mesh, sk, posed, f, src))) goto done;
        if (correspondence && !same_faces(&mesh, &rest_mesh)) correspondence = 0;
        if (f == 0 || mesh.num_vertices < r->vertices_min) r->vertices_min = mesh.num_vertices;
        if (mesh.num_vertices > r->vertices_max) r->vertices_max = mesh.num_vertices;
        vsum += (double)mesh.num_vertices;
        snprintf(path, sizeof path, "%s/frames/%06d.ply", tmp, f);
        ins_io_status is = ins_io_mesh_write(path, &mesh);
        if (is) {
            s = ins_fail(INS_ERR_INVALID, "frame %d (%s): %s", f, src, ins_io_last_error());
            goto done;
        }
        ins_io_mesh_free(&mesh);
        if (in->progress) fprintf(stderr, "\rdataset: frame %d/%d", f + 1, F);
    }
    if (in->progress) fputc('\n', stderr);
    r->vertices_mean = vsum / F;
    r->correspondence = correspondence;

    ins_st_entry poses = {"bones", "F32", 4, {F, J, 3, 4}, bones, (size_t)F * J * 12 * sizeof *bones};
    snprintf(path, sizeof path, "%s/poses.safetensors", tmp);
    if ((s = ins_st_write(path, &poses, 1, NULL, 0))) goto done;
    s = write_json(tmp, in, rest, correspondence);
done:
    ins_io_mesh_free(&mesh);
    ins_io_mesh_free(&rest_mesh);
    free(bones);
    free(rest);
    free(posed);
    return s;
}

ins_status ins_synth_dataset_from_meshes(const char *dir, const ins_synth_meshes_input *in,
                                         ins_synth_meshes_report *report)
{
    SYNTH_ASSERT(dir && in && in->skeleton && in->bones && in->mesh_paths && in->num_frames >= 1);
    ins_synth_meshes_report r = {0};
    char target[4096], tmp[4200];
    snprintf(target, sizeof target, "%s", dir);
    for (size_t n = strlen(target); n > 1 && target[n - 1] == '/'; n--) target[n - 1] = 0;
    /* Refuse a non-empty target before the work, not after it. */
    struct stat st;
    if (stat(target, &st) == 0 && S_ISDIR(st.st_mode)) {
        DIR *d = opendir(target);
        struct dirent *e;
        int entries = 0;
        while (d && (e = readdir(d)))
            entries += strcmp(e->d_name, ".") && strcmp(e->d_name, "..");
        if (d) closedir(d);
        if (entries)
            return ins_fail(INS_ERR_INVALID, "%s is not empty: give a new or empty directory for the dataset", dir);
    } else if (stat(target, &st) == 0) {
        return ins_fail(INS_ERR_INVALID, "%s exists and is not a directory", dir);
    }
    if (make_parents(target) != 0) return ins_fail(INS_ERR_IO, "cannot create the directories above %s: %s", dir,
                                                   strerror(errno));
    snprintf(tmp, sizeof tmp, "%s.tmp.XXXXXX", target);
    if (!mkdtemp(tmp)) return ins_fail(INS_ERR_IO, "cannot create a directory beside %s: %s", dir, strerror(errno));
    chmod(tmp, 0755); /* mkdtemp's 0700 would hide the dataset from other users */
    ins_status s = build(tmp, in, &r);
    if (!s) s = check_target(target);
    if (!s && rename(tmp, target) != 0)
        s = ins_fail(INS_ERR_IO, "cannot rename %s to %s: %s", tmp, target, strerror(errno));
    if (s) remove_tree(tmp);
    else if (report) *report = r;
    return s;
}
