/* Writing a synthetic dataset directory (docs/DATASET.md). */
#include "synth_impl.h"

#include <dirent.h>
#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <string.h>
#include <sys/stat.h>

/* mkdir -p: the directories above dir, then dir. */
static int make_dirs(const char *dir)
{
    char path[4096];
    snprintf(path, sizeof path, "%s", dir);
    for (char *p = path + 1; *p; p++)
        if (*p == '/') {
            *p = 0;
            if (mkdir(path, 0777) != 0 && errno != EEXIST) return -1;
            *p = '/';
        }
    /* EEXIST: "DIR/" with a trailing slash, made by the loop (the caller saw no DIR). */
    return mkdir(path, 0777) == 0 || errno == EEXIST ? 0 : -1;
}

/* Creates `dir` (and its parents) when absent; refuses a non-directory or a directory
 * with entries. */
static ins_status prepare_dir(const char *dir)
{
    struct stat st;
    if (stat(dir, &st) == 0) {
        if (!S_ISDIR(st.st_mode)) return ins_fail(INS_ERR_INVALID, "%s exists and is not a directory", dir);
        DIR *d = opendir(dir);
        if (!d) return ins_fail(INS_ERR_IO, "cannot read directory %s: %s", dir, strerror(errno));
        struct dirent *e;
        int entries = 0;
        while ((e = readdir(d)))
            if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) entries++;
        closedir(d);
        if (entries)
            return ins_fail(INS_ERR_INVALID, "%s is not empty: give a new or empty directory for the dataset", dir);
        return INS_OK;
    }
    if (make_dirs(dir) != 0) return ins_fail(INS_ERR_IO, "cannot create directory %s: %s", dir, strerror(errno));
    return INS_OK;
}

static ins_status make_subdir(const char *dir, const char *name)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    if (mkdir(path, 0777) != 0 && errno != EEXIST)
        return ins_fail(INS_ERR_IO, "cannot create directory %s: %s", path, strerror(errno));
    return INS_OK;
}

static ins_status write_json(const char *dir, const ins_synth_character *c, const ins_io_motion *m,
                             const ins_synth_dataset_options *o)
{
    const ins_io_skeleton *sk = &c->skeleton;
    json_t *names = json_array(), *parents = json_array(), *rest = json_array();
    for (int j = 0; j < sk->num_joints; j++) {
        json_array_append_new(names, json_string(sk->names[j]));
        json_array_append_new(parents, json_integer(sk->parents[j]));
        json_array_append_new(rest, json_pack("[fff]", (double)sk->rest_joints[3 * j],
                                              (double)sk->rest_joints[3 * j + 1],
                                              (double)sk->rest_joints[3 * j + 2]));
    }
    json_t *source = json_pack("{sssssssssI}", "character", o->character_name ? o->character_name : "procedural",
                               "motion", o->motion_name ? o->motion_name : "", "deform",
                               o->deform == INS_SYNTH_DEFORM_DQS ? "dqs" : "lbs", "cloth",
                               o->cloth_name ? o->cloth_name : "none", "seed", (json_int_t)o->seed);
    json_t *root = json_pack("{sssssIsfs{sososo}sbso}", "format", "ins-dataset-1", "units", "m", "frames",
                             (json_int_t)m->num_frames, "fps", m->fps > 0 ? m->fps : 30.0, "skeleton",
                             "joints", names, "parents", parents, "rest", rest, "correspondence", 1,
                             "source", source);
    if (!root) return ins_fail(INS_ERR_NOMEM, "out of memory");
    char *text = json_dumps(root, JSON_PRESERVE_ORDER | JSON_INDENT(2) | JSON_REAL_PRECISION(9));
    json_decref(root);
    if (!text) return ins_fail(INS_ERR_NOMEM, "out of memory");
    size_t n = strlen(text);
    char path[4096];
    snprintf(path, sizeof path, "%s/dataset.json", dir);
    text[n] = '\0';
    ins_io_status s = ins_io_atomic_write(path, text, n);
    free(text);
    return s ? synth_io_fail(s) : INS_OK;
}

ins_status ins_synth_dataset_write(const char *dir, const ins_synth_character *c,
                                   const ins_io_motion *motion,
                                   const ins_synth_dataset_options *opt)
{
    SYNTH_ASSERT(dir && c && motion);
    SYNTH_ASSERT(motion->num_joints == c->skeleton.num_joints && motion->num_frames >= 1);
    ins_synth_dataset_options o = {0};
    if (opt) o = *opt;
    int J = c->skeleton.num_joints, F = motion->num_frames;
    size_t V = c->mesh.num_vertices;
    ins_status s = prepare_dir(dir);
    if (!s) s = make_subdir(dir, "frames");
    if (!s) s = make_subdir(dir, "rest");
    if (s) return s;

    char path[4096];
    float *bones = malloc((size_t)F * J * 12 * sizeof *bones);
    float *dense = malloc(V * J * sizeof *dense);
    float *posed = malloc(V * 3 * sizeof *posed);
    if (!bones || !dense || !posed) {
        s = ins_fail(INS_ERR_NOMEM, "out of memory");
        goto done;
    }
    /* Rest pose: mesh and skin weights. */
    snprintf(path, sizeof path, "%s/rest/mesh.ply", dir);
    ins_io_mesh rest = c->mesh;
    rest.uvs = NULL;
    ins_io_status is = ins_io_mesh_write(path, &rest);
    if (is) {
        s = synth_io_fail(is);
        goto done;
    }
    ins_synth_weights_dense(dense, c);
    ins_st_entry skin[2] = {{"weights", "F32", 2, {(int64_t)V, J}, dense, V * J * sizeof *dense}};
    int n_skin = 1;
    if (c->mesh.uvs)
        skin[n_skin++] = (ins_st_entry){"uv", "F32", 2, {(int64_t)V, 2}, c->mesh.uvs, V * 2 * sizeof(float)};
    snprintf(path, sizeof path, "%s/rest/skin.safetensors", dir);
    if ((s = ins_st_write(path, skin, n_skin, NULL, 0))) goto done;
    if (c->texture.pixels) {
        snprintf(path, sizeof path, "%s/rest/texture.png", dir);
        if ((is = ins_io_png_write(path, &c->texture))) {
            s = synth_io_fail(is);
            goto done;
        }
    }

    /* Bone transforms of every frame, then the posed meshes. */
    for (int f = 0; f < F; f++) {
        is = ins_io_motion_bones(&c->skeleton, motion, f, bones + (size_t)f * J * 12);
        if (is) {
            s = ins_fail(INS_ERR_NUMERIC, "frame %d: %s", f, ins_io_last_error());
            goto done;
        }
    }
    ins_st_entry poses = {"bones", "F32", 4, {F, J, 3, 4}, bones, (size_t)F * J * 12 * sizeof *bones};
    snprintf(path, sizeof path, "%s/poses.safetensors", dir);
    if ((s = ins_st_write(path, &poses, 1, NULL, 0))) goto done;

    for (int f = 0; f < F; f++) {
        ins_synth_pose(posed, c, bones + (size_t)f * J * 12, o.deform);
        for (size_t i = 0; i < 3 * V; i++)
            if (!isfinite(posed[i])) {
                s = ins_fail(INS_ERR_NUMERIC, "frame %d: a posed vertex is not finite", f);
                goto done;
            }
        ins_io_mesh frame = {posed, NULL, c->mesh.faces, V, c->mesh.num_faces};
        snprintf(path, sizeof path, "%s/frames/%06d.ply", dir, f);
        if ((is = ins_io_mesh_write(path, &frame))) {
            s = synth_io_fail(is);
            goto done;
        }
        if (o.progress) fprintf(stderr, "\rsynth: frame %d/%d", f + 1, F);
    }
    if (o.progress) fputc('\n', stderr);
    /* Last, so that an interrupted run does not look like a dataset. */
    s = write_json(dir, c, motion, &o);
done:
    free(bones);
    free(dense);
    free(posed);
    return s;
}
