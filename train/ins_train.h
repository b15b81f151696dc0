/* Training data and the training loop (docs/DATASET.md, SPEC 4). Prefix ins_. Functions a
 * user's files or options can make fail return an ins_status with ins_last_error(). */
#ifndef INS_TRAIN_H
#define INS_TRAIN_H

#include <stddef.h>

#include "ins.h"

/* ---- datasets ------------------------------------------------------------------------- */
typedef struct ins_dataset ins_dataset;

ins_status ins_dataset_open(ins_dataset **out, const char *dir);
void ins_dataset_free(ins_dataset *d);
int ins_dataset_num_frames(const ins_dataset *d);
int ins_dataset_num_bones(const ins_dataset *d);
double ins_dataset_fps(const ins_dataset *d);
int ins_dataset_has_correspondence(const ins_dataset *d);
const float *ins_dataset_rest_joints(const ins_dataset *d); /* [J,3] */
const int *ins_dataset_parents(const ins_dataset *d);       /* [J] */
const char *ins_dataset_joint_name(const ins_dataset *d, int j);
/* 1 when dataset.json's skeleton lists joint j as "weightless" (its source's skin gives it
 * no weight: docs/DATASET.md) */
int ins_dataset_joint_weightless(const ins_dataset *d, int j);
const char *ins_dataset_dir(const ins_dataset *d);
const float *ins_dataset_bones(const ins_dataset *d, int frame); /* [J,3,4] */
void ins_dataset_frame_path(const ins_dataset *d, int frame, char *buf, size_t size);

/* The rest mesh's vertices [n,3] and their skin weights [n,J] (rest/mesh.ply and
 * rest/skin.safetensors), malloc'd; an error when the dataset has none. */
ins_status ins_dataset_rest_skin(const ins_dataset *d, float **points, float **weights, int *n);

/* The rest mesh's vertices [n,3] alone (rest/mesh.ply; skin weights are optional),
 * malloc'd; an error when the dataset has no rest mesh. */
ins_status ins_dataset_rest_points(const ins_dataset *d, float **points, int *n);

/* The model coordinates a dataset trains in (ins_model_set_normalization): centred on the
 * root's rest position and scaled so the body is INS_BODY_SIZE across, the size SNARF's
 * networks and initialisation were made for (SMPL in metres). */
#define INS_BODY_SIZE 1.7
ins_status ins_dataset_normalize_model(ins_model *m, const ins_dataset *d);
/* It also sets the model's reach (ins_model_set_reach): the largest distance of a vertex
 * of the same mesh from its nearest bone segment, the skeleton in that mesh's pose. */


/* The skinning joints (ins_model_create_skin) of `ins train --skin-joints SPEC` and
 * `--drop-joints NAMES`: SPEC all (NULL: the same), auto (all but the non-root joints to which
 * no vertex of rest/skin.safetensors gives weight; all when the dataset has no skin weights)
 * or comma-separated joint names; then the joints NAMES (NULL: none) lists are left out.
 * skin [J]: ascending joint indices, *n_skin of them. INS_ERR_INVALID (one line) for a name
 * not in the skeleton, an empty set, or a root left out. */
ins_status ins_dataset_skin_joints(const ins_dataset *d, const char *spec, const char *drop, int *skin,
                                   int *n_skin);

/* "0-7,12,20-30" -> sorted distinct frame indices, each < n_frames. *out is malloc'd. */
ins_status ins_frames_parse(const char *list, int n_frames, int **out, int *count);

/* ---- training ------------------------------------------------------------------------- */

/* Labelled points of one frame: points [n,3] and labels [n] in {0,1}, valid until the next
 * call for any frame; the first *n_surface of them are the near-surface points, the rest
 * the box's (*n_surface = 0: no such split, every point is drawn alike). */
typedef ins_status (*ins_samples_fn)(void *ctx, int frame, const float **points,
                                     const float **labels, int *n, int *n_surface);

/* Measures a model during training for its learning curve: mean IoUs over unseen frames. */
typedef ins_status (*ins_eval_fn)(void *ctx, const ins_model *m, double *iou_bbox,
                                  double *iou_surface);

typedef struct {               /* all zero: defaults */
    const char *out;           /* checkpoint path (required) */
    long steps;                /* total steps to reach (resume continues to it) */
    uint64_t seed;             /* batch choice; the model's initialisation has its own */
    const int *frames;         /* training frames; NULL: all */
    int n_frames;
    int checkpoint_every;      /* 0: 100 */
    int progress;              /* progress bar on standard error */
    const char *log_csv;       /* NULL: OUT with .csv; "" for none */
    const char *loss_png;      /* NULL: OUT with .png; "" for none */
    double time_limit;         /* > 0: stop (with a checkpoint) once training has run this
                                  many wall-clock seconds in all, earlier calls of a resumed
                                  run included (the log's seconds column) */
    int bootstrap;             /* -1: none; otherwise the model's bootstrap_steps */
    ins_eval_fn eval;          /* NULL: no learning curve */
    void *eval_ctx;
    int eval_every;            /* steps between evaluations (and at the first and last step) */
    const char *eval_csv;      /* NULL: OUT with .eval.csv */
} ins_train_opts;

typedef struct {
    long steps_done;           /* steps run by this call */
    double train_seconds;      /* training wall-clock seconds, evaluations excluded, over
                                  the whole run (resumed runs continue the earlier count) */
    double last_loss;
    double seconds;
    double no_root_fraction;   /* over the last logged step */
} ins_train_report;

/* The K root-finding inits used in training: the root, then the K - 1 bones of longest
 * reach (a joint's distance to the centroid of its children's joints: the length of the
 * segment the bone moves rigidly; 0 for leaves), ties to the lower index. On SMPL's
 * skeleton with K = 9 this is SNARF's hand-picked set (pelvis, hips, knees, shoulders,
 * elbows). Only skinning joints (ins_model_skin_joints), with their skinning skeleton's
 * children. init [cfg.train_init_bones] joint indices; returns K, cfg.train_init_bones or
 * the number of skinning joints where that is smaller. */
int ins_train_init_bones(const ins_model *m, int *init);

/* Runs Adam steps from ins_model_step(m) to opts->steps, checkpointing atomically every
 * checkpoint_every steps and at the end, with the CSV log and the loss plot written next
 * to it (atomically too, always consistent with the checkpoint). Batch b of step s is a
 * function of (seed, s) only, so a run resumed from a checkpoint ends with the same bits
 * as one that never stopped. */
ins_status ins_train_run(ins_model *m, const ins_dataset *d, ins_samples_fn samples, void *ctx,
                         const ins_train_opts *opts, ins_train_report *report);

#endif
