/* Where each frame's bones come from: a dataset's poses, a procedural or BVH motion
 * (synth) on the model's skeleton, or an animation of the dataset's glTF character. */
#include "texprop_impl.h"

#include "ins_io.h"
#include "ins_synth.h"
#include "ins_train.h"

#include <jansson.h>
#include <math.h>
#include <string.h>
#include <strings.h>

/* Frames of a procedural motion when none are asked for: four one-second cycles. */
#define DEFAULT_PROCEDURAL_FRAMES 120
/* The built-in character's joints may sit this far (metres) from the model's. */
#define REST_TOLERANCE 1e-3

struct ins_texprop_motion {
    int J, F;
    double fps;
    ins_dataset *data;        /* "data": bones from here */
    ins_io_skeleton skeleton; /* otherwise: this skeleton ... */
    ins_io_motion motion;     /* ... driven by this motion */
};

void ins_texprop_motion_free(ins_texprop_motion *mo)
{
    if (!mo) return;
    ins_dataset_free(mo->data);
    ins_io_skeleton_free(&mo->skeleton);
    ins_io_motion_free(&mo->motion);
    free(mo);
}

int ins_texprop_motion_num_frames(const ins_texprop_motion *mo) { TEXPROP_ASSERT(mo); return mo->F; }
double ins_texprop_motion_fps(const ins_texprop_motion *mo) { TEXPROP_ASSERT(mo); return mo->fps; }
int ins_texprop_motion_num_bones(const ins_texprop_motion *mo) { TEXPROP_ASSERT(mo); return mo->J; }

ins_status ins_texprop_motion_bones(const ins_texprop_motion *mo, int frame, float *bones)
{
    TEXPROP_ASSERT(mo && bones && frame >= 0 && frame < mo->F);
    if (mo->data) {
        memcpy(bones, ins_dataset_bones(mo->data, frame), sizeof *bones * 12 * mo->J);
    } else {
        ins_io_status is = ins_io_motion_bones(&mo->skeleton, &mo->motion, frame, bones);
        if (is) return ins_fail(INS_ERR_INVALID, "frame %d: %s", frame, ins_io_last_error());
    }
    for (int i = 0; i < 12 * mo->J; i++)
        if (!isfinite(bones[i]))
            return ins_fail(INS_ERR_INVALID, "frame %d: the transform of bone %d is not finite (NaN or Inf in the pose)",
                            frame, i / 12);
    return INS_OK;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

static ins_status check_parents(const ins_model *m, int J, const int *parents, const char *what)
{
    int MJ = ins_model_config(m)->n_bones;
    if (J != MJ) return ins_fail(INS_ERR_MISMATCH, "%s has %d joints, the model %d", what, J, MJ);
    for (int j = 0; j < J; j++)
        if (parents[j] != ins_model_parents(m)[j])
            return ins_fail(INS_ERR_MISMATCH, "%s: joint %d has parent %d, in the model %d", what, j, parents[j],
                            ins_model_parents(m)[j]);
    return INS_OK;
}

/* The skeleton of the model's checkpoint, named: rest_local = [I | joint - parent joint],
 * which is how the built-in character and datasets without rotations in the rest pose are
 * built. Names from `names` (J strings). */
static ins_status skeleton_from_model(ins_io_skeleton *sk, const ins_model *m, const char *const *names)
{
    int J = ins_model_config(m)->n_bones;
    const float *rj = ins_model_rest_joints(m);
    const int *par = ins_model_parents(m);
    memset(sk, 0, sizeof *sk);
    sk->num_joints = J;
    sk->names = calloc(J, sizeof *sk->names);
    sk->parents = malloc(sizeof *sk->parents * J);
    sk->rest_local = calloc(12 * (size_t)J, sizeof(float));
    sk->rest_global = calloc(12 * (size_t)J, sizeof(float));
    sk->rest_joints = malloc(sizeof(float) * 3 * J);
    if (!sk->names || !sk->parents || !sk->rest_local || !sk->rest_global || !sk->rest_joints) goto nomem;
    for (int j = 0; j < J; j++) {
        if (!(sk->names[j] = strdup(names[j]))) goto nomem;
        sk->parents[j] = par[j];
        float *L = sk->rest_local + 12 * j;
        L[0] = L[5] = L[10] = 1;
        for (int a = 0; a < 3; a++) L[4 * a + 3] = rj[3 * j + a] - (par[j] >= 0 ? rj[3 * par[j] + a] : 0);
    }
    if (ins_io_skeleton_globals(sk, sk->rest_local, sk->rest_global)) goto nomem;
    for (int j = 0; j < J; j++)
        for (int a = 0; a < 3; a++) sk->rest_joints[3 * j + a] = sk->rest_global[12 * j + 4 * a + 3];
    return INS_OK;
nomem:
    ins_io_skeleton_free(sk);
    return ins_fail(INS_ERR_NOMEM, "out of memory");
}

/* Names of the model's joints when no dataset gives them: those of the built-in
 * character, if the model's skeleton is its skeleton. */
static ins_status builtin_names(ins_io_skeleton *sk, const ins_model *m)
{
    int J = ins_model_config(m)->n_bones;
    if (J != INS_SYNTH_PROCEDURAL_JOINTS)
        return ins_fail(INS_ERR_INVALID, "the model's skeleton (%d joints) is not the built-in character's: give --data DIR "
                        "(the dataset it was trained on) for its joint names", J);
    ins_synth_character ch;
    ins_synth_procedural_options po = {.cells = 24};
    ins_status s = ins_synth_character_procedural(&ch, &po);
    if (s) return s;
    s = check_parents(m, ch.skeleton.num_joints, ch.skeleton.parents, "the built-in character");
    for (int j = 0; !s && j < J; j++)
        for (int a = 0; a < 3; a++)
            if (fabs(ch.skeleton.rest_joints[3 * j + a] - ins_model_rest_joints(m)[3 * j + a]) > REST_TOLERANCE) {
                s = ins_fail(INS_ERR_INVALID, "the model's rest skeleton is not the built-in character's (joint '%s' "
                             "differs): give --data DIR for its joint names", ch.skeleton.names[j]);
                break;
            }
    if (!s) s = skeleton_from_model(sk, m, (const char *const *)ch.skeleton.names);
    ins_synth_character_free(&ch);
    return s;
}

/* dataset.json's source.character when it names a glTF file, else NULL (malloc'd). */
static char *dataset_character(const char *dir)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/dataset.json", dir);
    json_error_t err;
    json_t *root = json_load_file(path, 0, &err);
    const char *c = json_string_value(json_object_get(json_object_get(root, "source"), "character"));
    char *out = c && (ends_with(c, ".glb") || ends_with(c, ".gltf")) ? strdup(c) : NULL;
    json_decref(root);
    return out;
}

static ins_status open_data(ins_texprop_motion *mo, const ins_model *m, const char *dir, int F)
{
    ins_status s = ins_dataset_open(&mo->data, dir);
    if (s) return s;
    if ((s = check_parents(m, ins_dataset_num_bones(mo->data), ins_dataset_parents(mo->data), dir))) return s;
    int n = ins_dataset_num_frames(mo->data);
    if (F > n) return ins_fail(INS_ERR_INVALID, "%s has %d frames, %d asked for", dir, n, F);
    mo->F = F ? F : n;
    mo->fps = ins_dataset_fps(mo->data);
    return INS_OK;
}

static ins_status open_gltf_anim(ins_texprop_motion *mo, const ins_model *m, const char *dir, const char *anim, int F)
{
    if (!dir) return ins_fail(INS_ERR_INVALID, "--motion anim:%s needs --data DIR of a dataset made from a glTF character", anim);
    char *file = dataset_character(dir);
    if (!file) return ins_fail(INS_ERR_INVALID, "%s/dataset.json names no glTF character: anim:%s needs one", dir, anim);
    ins_status s = INS_OK;
    if (!F) { /* the whole animation, as synth would sample it at 30 fps */
        ins_io_gltf_options go = {.skip_texture = 1};
        int digits = *anim != '\0';
        for (const char *p = anim; *p; p++) digits &= *p >= '0' && *p <= '9';
        if (digits) go.animation_index = atoi(anim);
        else go.animation_name = anim;
        ins_io_gltf_character g;
        ins_io_status is = ins_io_gltf_character_read(file, &go, &g);
        if (is) s = ins_fail(is == INS_IO_STATUS_NO_MEMORY ? INS_ERR_NOMEM : INS_ERR_INVALID, "%s", ins_io_last_error());
        else F = g.motion.num_frames > 0 ? g.motion.num_frames : 1;
        if (!is) ins_io_gltf_character_free(&g);
    }
    ins_synth_character ch;
    if (!s) s = ins_synth_character_gltf(&ch, &mo->motion, file, anim, F);
    if (!s) {
        s = check_parents(m, ch.skeleton.num_joints, ch.skeleton.parents, file);
        mo->skeleton = ch.skeleton;
        memset(&ch.skeleton, 0, sizeof ch.skeleton);
        ins_synth_character_free(&ch);
    }
    free(file);
    if (!s) mo->F = mo->motion.num_frames, mo->fps = mo->motion.fps;
    return s;
}

static ins_status open_synth(ins_texprop_motion *mo, const ins_model *m, const char *spec, const char *dir, int F,
                             uint64_t seed)
{
    ins_status s = INS_OK;
    char *file = dir ? dataset_character(dir) : NULL;
    if (file) { /* the character's own skeleton, with its rest rotations */
        ins_synth_character ch;
        s = ins_synth_character_gltf(&ch, NULL, file, NULL, 0);
        if (!s) {
            mo->skeleton = ch.skeleton;
            memset(&ch.skeleton, 0, sizeof ch.skeleton);
            ins_synth_character_free(&ch);
        }
        free(file);
    } else if (dir) {
        ins_dataset *d;
        if (!(s = ins_dataset_open(&d, dir))) {
            int J = ins_dataset_num_bones(d);
            const char *names[INS_MAX_BONES];
            for (int j = 0; j < J; j++) names[j] = ins_dataset_joint_name(d, j);
            s = check_parents(m, J, ins_dataset_parents(d), dir);
            if (!s) s = skeleton_from_model(&mo->skeleton, m, names);
            ins_dataset_free(d);
        }
    } else {
        s = builtin_names(&mo->skeleton, m);
    }
    if (!s) s = check_parents(m, mo->skeleton.num_joints, mo->skeleton.parents, "the motion's skeleton");
    if (!s && !F && ends_with(spec, ".bvh")) { /* the clip's own frame count */
        ins_io_skeleton bs;
        ins_io_motion bm;
        ins_io_status is = ins_io_bvh_read(spec, NULL, &bs, &bm);
        if (is) s = ins_fail(is == INS_IO_STATUS_NO_MEMORY ? INS_ERR_NOMEM : INS_ERR_FORMAT, "%s", ins_io_last_error());
        else F = bm.num_frames > 0 ? bm.num_frames : 1;
        if (!is) ins_io_skeleton_free(&bs), ins_io_motion_free(&bm);
    }
    if (!s) s = ins_synth_motion(&mo->motion, &mo->skeleton, spec, F ? F : DEFAULT_PROCEDURAL_FRAMES, seed);
    if (!s) mo->F = mo->motion.num_frames, mo->fps = mo->motion.fps;
    return s;
}

ins_status ins_texprop_motion_open(ins_texprop_motion **out, const ins_model *m, const char *spec,
                                   const ins_texprop_motion_options *opt)
{
    TEXPROP_ASSERT(out && m && spec);
    static const ins_texprop_motion_options defaults = {0};
    if (!opt) opt = &defaults;
    *out = NULL;
    if (opt->num_frames < 0) return ins_fail(INS_ERR_INVALID, "the number of frames must be positive, not %d", opt->num_frames);
    ins_texprop_motion *mo = calloc(1, sizeof *mo);
    if (!mo) return ins_fail(INS_ERR_NOMEM, "out of memory");
    mo->J = ins_model_config(m)->n_bones;
    ins_status s;
    if (!strcmp(spec, "data")) {
        s = opt->data_dir ? open_data(mo, m, opt->data_dir, opt->num_frames)
                          : ins_fail(INS_ERR_INVALID, "--motion data needs --data DIR");
    } else if (!strncmp(spec, "anim:", 5)) {
        s = open_gltf_anim(mo, m, opt->data_dir, spec + 5, opt->num_frames);
    } else {
        s = open_synth(mo, m, spec, opt->data_dir, opt->num_frames, opt->seed);
    }
    if (!s && mo->F < 1) s = ins_fail(INS_ERR_INVALID, "the motion '%s' has no frames", spec);
    if (s) {
        ins_texprop_motion_free(mo);
        return s;
    }
    *out = mo;
    return INS_OK;
}

const char *ins_texprop_motion_joint_name(const ins_texprop_motion *mo, int j)
{
    TEXPROP_ASSERT(mo && j >= 0 && j < mo->J);
    if (mo->data) return ins_dataset_joint_name(mo->data, j);
    return mo->skeleton.names && j < mo->skeleton.num_joints ? mo->skeleton.names[j] : NULL;
}
