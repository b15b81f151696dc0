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
const char *ins_dataset_dir(const ins_dataset *d);
const float *ins_dataset_bones(const ins_dataset *d, int frame); /* [J,3,4] */
void ins_dataset_frame_path(const ins_dataset *d, int frame, char *buf, size_t size);

/* The rest mesh's vertices [n,3] and their skin weights [n,J] (rest/mesh.ply and
 * rest/skin.safetensors), malloc'd; an error when the dataset has none. */
ins_status ins_dataset_rest_skin(const ins_dataset *d, float **points, float **weights, int *n);

/* "0-7,12,20-30" -> sorted distinct frame indices, each < n_frames. *out is malloc'd. */
ins_status ins_frames_parse(const char *list, int n_frames, int **out, int *count);

/* ---- training ------------------------------------------------------------------------- */

/* Labelled points of one frame: points [n,3] and labels [n] in {0,1}, valid until the next
 * call for any frame. */
typedef ins_status (*ins_samples_fn)(void *ctx, int frame, const float **points,
                                     const float **labels, int *n);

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
} ins_train_opts;

typedef struct {
    long steps_done;           /* steps run by this call */
    double last_loss;
    double seconds;
    double no_root_fraction;   /* over the last logged step */
} ins_train_report;

/* The K root-finding inits used in training: farthest-point sampling of the rest joints
 * from the root, so they spread over the body. init [cfg.train_init_bones]. */
void ins_train_init_bones(const ins_model *m, int *init);

/* Runs Adam steps from ins_model_step(m) to opts->steps, checkpointing atomically every
 * checkpoint_every steps and at the end, with the CSV log and the loss plot written next
 * to it (atomically too, always consistent with the checkpoint). Batch b of step s is a
 * function of (seed, s) only, so a run resumed from a checkpoint ends with the same bits
 * as one that never stopped. */
ins_status ins_train_run(ins_model *m, const ins_dataset *d, ins_samples_fn samples, void *ctx,
                         const ins_train_opts *opts, ins_train_report *report);

#endif
