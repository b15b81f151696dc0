/* libins: Invertible Neural Skinning networks (see docs/DESIGN.md).
 *
 * The library is compiled twice from the same sources: `ins` with ins_real = float (the
 * product) and `ins64` with ins_real = double (define INS_DOUBLE before including this
 * header) for finite-difference gradient checks.
 *
 * Conventions: arrays are row-major, shapes written as [N, 3]; a pose is J rigid bone
 * transforms [J, 3, 4] (rotation | translation) mapping the rest pose to the posed frame.
 * Functions that a user's data can make fail return an ins_status and leave a message in
 * ins_last_error(); programming errors abort through INS_ASSERT. Nothing here calls exit().
 */
#ifndef INS_H
#define INS_H

#include <stddef.h>
#include <stdint.h>

#ifdef INS_DOUBLE
typedef double ins_real;
#else
typedef float ins_real;
#endif

#define INS_MAX_BONES 256 /* rigs with fingers and face joints; arrays sized by it are small */
#define INS_MAX_PIN_LAYERS 32
#define INS_MAX_MLP_LAYERS 12

typedef enum {
    INS_OK = 0,
    INS_ERR_INVALID,   /* a bad argument or value a user can cause (NaN pose, bad option) */
    INS_ERR_IO,        /* a file could not be read or written */
    INS_ERR_FORMAT,    /* a file is corrupt, truncated or of another kind */
    INS_ERR_MISMATCH,  /* a file is valid but does not fit (other variant, other skeleton) */
    INS_ERR_NOMEM,
    INS_ERR_NUMERIC    /* NaN/Inf appeared in a computation */
} ins_status;

const char *ins_status_str(ins_status s);
/* The message of the last failure in this thread (one line, no newline). */
const char *ins_last_error(void);
/* Sets that message and returns s (`return ins_fail(...)`); for libraries built on libins. */
ins_status ins_fail(ins_status s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* ---- configuration ---------------------------------------------------------------- */

typedef enum {
    INS_VARIANT_INS = 0,
    INS_VARIANT_SNARF,     /* no PINs, pose-conditioned occupancy */
    INS_VARIANT_SNARF_NC,  /* no PINs, occupancy not pose-conditioned */
    INS_VARIANT_NO_SIREN,  /* occupancy with Softplus(beta=100) instead of sine */
    INS_VARIANT_NO_LBSNET, /* rigid skinning by the nearest bone of the rest skeleton */
    INS_VARIANT_NO_PINS,   /* INS without the two PINs */
    INS_VARIANT_COUNT
} ins_variant;

typedef enum { INS_PRESET_TINY = 0, INS_PRESET_SMALL, INS_PRESET_PAPER, INS_PRESET_COUNT } ins_preset;

typedef struct {
    ins_preset preset;
    ins_variant variant;
    int n_bones;          /* J */
    int pose_dim;         /* size of the pose code z */
    int bone_hidden;      /* per-bone MLP width */
    int bone_layers;      /* per-bone MLP linear layers (all followed by Softplus) */
    int bone_feat;        /* per-bone feature size; J * bone_feat -> pose_dim */
    int pin_layers;       /* coupling layers per PIN (0: no PINs) */
    int embed_dim;        /* space embedding size */
    int map_hidden;       /* operation-map MLP width */
    int map_layers;       /* hidden layers of each operation map */
    int lbs_hidden;       /* LBS network width (0: rigid nearest-bone skinning) */
    int lbs_layers;       /* hidden layers of the LBS network */
    int occ_hidden;       /* occupancy width */
    int occ_layers;       /* hidden layers of the occupancy network */
    int occ_siren;        /* 1: sine activations, 0: Softplus(beta=100) */
    int occ_pose_cond;    /* 1: occupancy also takes z (SNARF) */
    int occ_cond_layer;   /* the layer z enters (SNARF: mid-depth) */
    int occ_skip_layer;   /* > 0: the input is concatenated again there (SNARF) */
    int occ_weight_norm;  /* weight normalisation of the occupancy (SNARF) */
    int occ_geometric;    /* SNARF's geometric initialisation: a ball around the root */
    int lbs_weight_norm;  /* weight normalisation of the LBS network (SNARF) */
    float embed_omega;    /* sine frequency of the PIN space embedding */
    float occ_omega;      /* SIREN frequency omega_0 of the occupancy network */
    float lbs_softmax_scale;
    /* training */
    float lr_pin, lr_rest;
    float warmup_factor;
    int warmup_steps;
    float clip_norm;
    int batch_frames;
    int points_per_batch;
    int train_init_bones; /* root-finding inits in training (<= J); all bones at test time */
    int bootstrap_steps;  /* steps with SNARF's skeleton bootstrap losses (0: none) */
    int bootstrap_nearest; /* the bootstrap also fits the LBS weights to the rest skeleton's
                              nearest-bone regions (docs/DESIGN.md, "Training loop") */
    float surface_fraction; /* share of near-surface points in a batch (rest: the box) */
    float lr_final;       /* 0: constant learning rate after the warm-up (the paper's); else
                             cosine decay to lr_final x lr at the end of the run (the trainer
                             sets the run's progress, ins_model_set_progress) */
} ins_config;

const char *ins_preset_name(ins_preset p);
const char *ins_variant_name(ins_variant v);
/* Parse a name; INS_ERR_INVALID for an unknown one. */
ins_status ins_preset_parse(const char *name, ins_preset *out);
ins_status ins_variant_parse(const char *name, ins_variant *out);
/* Fill cfg for a preset, variant and skeleton size. */
ins_status ins_config_preset(ins_config *cfg, ins_preset p, ins_variant v, int n_bones);

/* ---- model -------------------------------------------------------------------------- */

typedef enum {
    INS_PART_BONE_ENCODER = 0,
    INS_PART_PIN_C,
    INS_PART_PIN_D,
    INS_PART_LBS,
    INS_PART_OCCUPANCY,
    INS_PART_COUNT
} ins_part;

typedef struct {
    char name[64];      /* e.g. "pin_c.3.map_r.1.weight" */
    int ndim;
    int shape[2];
    size_t offset;      /* into the parameter buffer */
    size_t size;
    ins_part part;
} ins_tensor_info;

typedef struct ins_model ins_model;

/* Build a model and initialise its weights from seed (deterministic). The rest skeleton
 * (joints [J,3], parents [J], -1 for the root) is needed by the rigid no-lbsnet variant and
 * stored in checkpoints; NULL joints give all joints at the origin. */
ins_status ins_model_create(ins_model **out, const ins_config *cfg, uint64_t seed,
                            const float *rest_joints, const int *parents);
/* The same with a set of skinning joints (docs/DESIGN.md, "Skinning joints"): the joints
 * the LBS network gives weight to, skin [n_skin] ascending distinct joint indices; NULL (or
 * n_skin = J) is all of them. The LBS network has n_skin outputs (a softmax over the set),
 * LBS blends only their transforms, the bootstrap gives a joint outside the set to its
 * nearest ancestor in it, and root finding starts from them; the pose code, poses and the
 * rest skeleton stay the whole skeleton's. Every root must be in the set (a joint outside
 * needs an ancestor in it): INS_ERR_INVALID otherwise. Stored in checkpoints. */
ins_status ins_model_create_skin(ins_model **out, const ins_config *cfg, uint64_t seed,
                                 const float *rest_joints, const int *parents, const int *skin,
                                 int n_skin);
void ins_model_free(ins_model *m);

const ins_config *ins_model_config(const ins_model *m);
size_t ins_model_num_params(const ins_model *m);
size_t ins_model_part_params(const ins_model *m, ins_part part);
ins_real *ins_model_params(ins_model *m);       /* [num_params], read-write */
ins_real *ins_model_grads(ins_model *m);        /* [num_params], accumulated by backward */
int ins_model_num_tensors(const ins_model *m);
const ins_tensor_info *ins_model_tensor(const ins_model *m, int i);
const float *ins_model_rest_joints(const ins_model *m); /* [J,3] */
/* Model coordinates: x_model = scale (x - center) for canonical points (and, in the root's
 * frame, for deformed ones). ins_model_create sets center to the root joint's rest position
 * and scale 1; the trainer sets scale from the dataset's body height (docs/DESIGN.md), so
 * a dataset in centimetres trains as the same one in metres. Stored in checkpoints. */
ins_status ins_model_set_normalization(ins_model *m, const float *center, float scale);
void ins_model_normalization(const ins_model *m, float *center, float *scale);
/* How far the body reaches from its skeleton (canonical units: the largest distance of a
 * rest surface point from its nearest bone), set by the trainer from the dataset and
 * stored in checkpoints; 0 where unknown. It bounds the canonical box that tools search
 * for the surface: the occupancy is only trained near the body. */
ins_status ins_model_set_reach(ins_model *m, float reach);
float ins_model_reach(const ins_model *m);
const int *ins_model_parents(const ins_model *m);       /* [J] */
/* The skinning joints: [*n_skin] ascending joint indices (all J unless chosen). */
const int *ins_model_skin_joints(const ins_model *m, int *n_skin);
/* The skinning skeleton: [n_skin] each skinning joint's parent bone (an index into the
 * skinning joints: its nearest skinning ancestor), -1 for a root. */
const int *ins_model_skin_parents(const ins_model *m);
void ins_model_zero_grad(ins_model *m);
/* Fill every weight (including the zero-initialised last layers of the PINs) with random
 * values of the given scale: used by tests to exercise non-identity PINs. */
void ins_model_randomize(ins_model *m, uint64_t seed, ins_real scale);

/* ---- poses -------------------------------------------------------------------------- */

/* A pose prepared for a model: bone transforms, their inverses and the pose code z.
 * Inside, every pass works in model coordinates: the user's, normalised (ins_model_
 * normalization) and taken into the root bone's frame, so where the character stands and
 * faces changes neither the pose code nor what the PINs do (docs/DESIGN.md). */
typedef struct {
    int n_bones;
    ins_real bones[INS_MAX_BONES][12];     /* [R | t] row-major 3x4, as given */
    ins_real bones_inv[INS_MAX_BONES][12];
    ins_real model_bones[INS_MAX_BONES][12];     /* in model coordinates; the root's is I */
    ins_real model_bones_inv[INS_MAX_BONES][12];
    ins_real to_model[12], to_world[12];  /* affine maps between deformed space and model's */
    ins_real *z;                           /* [pose_dim] pose code, owned */
    void *enc;                             /* bone-encoder activations for backward, owned */
} ins_pose;

/* The pose feature every variant's pose code comes from: each bone's rotation relative to
 * its parent's, as the first two columns of that rotation minus the identity's (continuous,
 * zero at the rest pose, blind to the root's motion), [6 J] (the root's six are 0). */
void ins_pose_feature(ins_real *feat, const ins_real *bones, const int *parents, int J);

/* bones: [J, 3, 4]. Fails with INS_ERR_INVALID on NaN/Inf or a non-rigid rotation. */
ins_status ins_pose_prepare(ins_pose *pose, const ins_model *m, const ins_real *bones);
void ins_pose_free(ins_pose *pose);

/* ---- query pass: deformed point -> occupancy ---------------------------------------- */

typedef enum { INS_COMBINE_MAX = 0, INS_COMBINE_BLEND } ins_combine;

typedef struct {          /* all zero: defaults */
    const int *init_bones;  /* [n_init] joint indices for initial guesses, each a skinning
                               joint; NULL: all skinning joints (ins_model_skin_joints) */
    int n_init;
    ins_combine combine;    /* MAX at evaluation, BLEND (SNARF's softmax of 5 p) in training */
    ins_real tol;           /* Broyden residual threshold; 0: 1e-5 */
    int max_iter;           /* 0: 50 */
    ins_real merge_dist;    /* a point's candidates whose roots lie closer than this (largest
                               coordinate difference, model units) are one root, evaluated
                               once with their count as its weight; 0: 1e-3; < 0: never */
} ins_query_opts;

typedef struct {          /* any pointer may be NULL; K = number of inits */
    ins_real *logit;        /* [N] combined occupancy logit */
    ins_real *cand_q;       /* [N, K, 3] root q* of each candidate */
    ins_real *cand_xc;      /* [N, K, 3] canonical point H_c(q*) */
    ins_real *cand_logit;   /* [N, K] occupancy logit of each candidate */
    unsigned char *cand_valid; /* [N, K] */
} ins_query_out;

typedef struct {
    long points;            /* points queried */
    long no_root;           /* points with no valid candidate (counted as outside) */
    long candidates;        /* candidates tried */
    long valid;             /* candidates whose root converged */
    long distinct;          /* distinct roots among the valid candidates (merge_dist) */
    long iterations;        /* Broyden iterations summed over all candidates */
    long capped;            /* training: distinct roots whose implicit gradient was capped
                               (a nearly singular skinning Jacobian) */
} ins_query_stats;

/* The logit given to points with no valid root: clearly outside. */
#define INS_NO_ROOT_LOGIT (-20.0)

ins_status ins_query(const ins_model *m, const ins_pose *pose, const ins_real *xd, int n,
                     const ins_query_opts *opts, ins_query_out *out, ins_query_stats *stats);

/* ---- the canonical occupancy ---------------------------------------------------------- */
/* Occupancy logits O(x_c) at canonical points [n,3]. pose is only read by pose-conditioned
 * variants (snarf); NULL means the rest pose. */
ins_status ins_occupancy(const ins_model *m, const ins_pose *pose, const ins_real *xc, int n,
                         ins_real *logit);

/* ---- repose pass: canonical point -> deformed point (no root finding) ------------------ */
ins_status ins_repose(const ins_model *m, const ins_pose *pose, const ins_real *xc, int n,
                      ins_real *xd);

/* The learned skinning weights w(q) [n, J] at canonical points xc [n, 3], with
 * q = H_c^-1(x_c; z(pose)) (SPEC 1); pose NULL means the rest pose. Rows sum to 1; a joint
 * outside the skinning joints gets exactly 0 (columns are the whole skeleton's joints). */
ins_status ins_skin_weights(const ins_model *m, const ins_pose *pose, const ins_real *xc, int n,
                            ins_real *w);

/* ---- training ------------------------------------------------------------------------- */

/* Mean binary cross-entropy of the query pass over F frames of n points each, and its
 * gradient accumulated (+=) into ins_model_grads (implicit differentiation through the
 * roots; see SPEC 3). bones: [F, J, 3, 4], points: [F, n, 3], labels: [F, n] in {0,1}.
 * Deterministic: the same bits for any thread count, and for any number of ranks
 * (ins_set_comm): each rank computes the gradient slots s with s % size == rank, all slots
 * are exchanged and every rank sums them in slot order, as one process does; a collective
 * then, which every rank calls with the same arguments. */
ins_status ins_loss_backward(ins_model *m, int n_frames, const ins_real *bones,
                             const ins_real *points, const ins_real *labels, int n,
                             const ins_query_opts *opts, double *loss, ins_query_stats *stats);

/* SNARF's bootstrap (SPEC 4; official code lib/snarf_model.py, lib/model/sample.py), which
 * needs only the rest skeleton; its gradient accumulated (+=) into ins_model_grads:
 * - bone occupancy, weight 1: for each of the F frames, 5 points along every bone (parent
 *   joint to child joint at 0, 1/4 .. 1, each jittered by N(0, 0.1) and clamped), BCE of
 *   the canonical occupancy (conditioned on that frame's pose where it is) against inside;
 * - joint skinning weights, weight 10: every joint one-hot on its own bone and every child
 *   joint one-hot on its parent's, MSE of the LBS network's weights (none for no-lbsnet);
 *   with cfg.bootstrap_nearest, also INS_BOOTSTRAP_NEAREST_POINTS points around every bone
 *   (along it, offset by N(0, INS_BOOTSTRAP_NEAREST_SPREAD) in model units), each one-hot
 *   on the bone of the rest skeleton nearest to it (the rule of no-lbsnet), in the same MSE.
 * With skinning joints chosen (ins_model_create_skin), "bones" are those of the skinning
 * skeleton (each skinning joint's parent its nearest skinning ancestor), and a joint outside
 * the set counts as its nearest skinning ancestor in the joint targets.
 * bones: [F, J, 3, 4]; seed: the jitter. *loss_occ, *loss_weights: the two unweighted losses
 * (either may be NULL). Deterministic. */
#define INS_BOOTSTRAP_OCC_WEIGHT 1.0
#define INS_BOOTSTRAP_SKIN_WEIGHT 10.0
#define INS_BOOTSTRAP_NEAREST_POINTS 32
#define INS_BOOTSTRAP_NEAREST_SPREAD 0.1
ins_status ins_bootstrap_backward(ins_model *m, int n_frames, const ins_real *bones, uint64_t seed,
                                  double *loss_occ, double *loss_weights);

/* Adam with two learning-rate groups (PINs / rest), linear warm-up and L2 clipping of the
 * whole gradient, all from the config. Advances the step counter. Returns the gradient norm
 * before clipping in *grad_norm (may be NULL); INS_ERR_NUMERIC if it is not finite (the
 * weights are then left unchanged). */
ins_status ins_adam_step(ins_model *m, double *grad_norm);
/* How far the run is, 0..1 (its steps or its time budget, whichever is nearer its end), for
 * the learning-rate decay of cfg.lr_final; 0 until set. Not stored in checkpoints. */
void ins_model_set_progress(ins_model *m, double progress);
long ins_model_step(const ins_model *m);
ins_real *ins_model_adam_m(ins_model *m);
ins_real *ins_model_adam_v(ins_model *m);

/* Initialise the LBS network from known skin weights: fit w(q) to weights [n, J] (rows
 * normalised here; a joint outside the skinning joints adds its weight to its nearest
 * ancestor in them) at rest-pose points [n, 3] by cross-entropy, with `steps` full-batch
 * Adam steps of learning rate lr on the LBS network alone. *loss: the final mean
 * cross-entropy. Since the PINs start as the identity, rest space is q space then. */
ins_status ins_lbs_fit(ins_model *m, const ins_real *points, const ins_real *weights, int n,
                       int steps, ins_real lr, double *loss);

/* ---- checkpoints (safetensors) --------------------------------------------------------- */

/* Atomic: written to a temporary file in the same directory, then renamed. */
ins_status ins_checkpoint_save(const ins_model *m, const char *path);
/* Loads a model with its config, step and optimizer moments. */
ins_status ins_checkpoint_load(ins_model **out, const char *path);

/* ---- safetensors files (checkpoints; datasets use them too) ---------------------------- */

typedef struct ins_st_file ins_st_file;
typedef struct {
    char dtype[8];      /* "F32", "F64", "I32", "I64", "U8", "I8" */
    int ndim;           /* 0..4 */
    int64_t shape[4];
    const void *data;   /* inside the file's buffer: valid until ins_st_free */
    size_t bytes;
} ins_st_tensor;
typedef struct {
    const char *name;
    const char *dtype;
    int ndim;
    int64_t shape[4];
    const void *data;
    size_t bytes;
} ins_st_entry;

/* Reads and checks a whole file: every tensor's dtype, shape and byte range. */
ins_status ins_st_read(ins_st_file **out, const char *path);
/* 1 and the tensor if the file has it, else 0. */
int ins_st_get(const ins_st_file *f, const char *name, ins_st_tensor *out);
int ins_st_num_tensors(const ins_st_file *f);
size_t ins_st_data_bytes(const ins_st_file *f);
/* A metadata string, or NULL. */
const char *ins_st_meta(const ins_st_file *f, const char *key);
void ins_st_free(ins_st_file *f);
/* Writes entries in order, with metadata as n_meta key/value pairs meta[2i], meta[2i+1];
 * atomically (temporary file in the same directory, fsync, rename). */
ins_status ins_st_write(const char *path, const ins_st_entry *entries, int n,
                        const char *const *meta, int n_meta);

/* ---- several processes ----------------------------------------------------------------- */

/* The processes (ranks) one job runs on, and how they exchange bytes. libins has no MPI:
 * dist/ fills this in with MPI when built with it; the default is one process. */
typedef struct ins_comm {
    int rank, size; /* this process, of size (0 <= rank < size) */
    /* Collective: rank r has filled bytes [offsets[r], offsets[r] + counts[r]) of buf; on
     * return every rank's part is in buf on every rank. 0 on success; a failure ends the
     * job (the implementation does not return it). */
    int (*allgather)(void *ctx, void *buf, const size_t *counts, const size_t *offsets);
    void *ctx;
} ins_comm;

/* Sets the job's processes (NULL: this process alone), before any work; copied. */
void ins_set_comm(const ins_comm *c);
/* The job's processes (never NULL; size 1 by default). */
const ins_comm *ins_get_comm(void);
/* Every rank gets rank 0's `bytes` bytes of buf (a collective; nothing to do alone). */
void ins_comm_from_root(void *buf, size_t bytes);
/* The same from another rank. */
void ins_comm_from(int rank, void *buf, size_t bytes);
/* Waits until every rank has called it (a collective). */
void ins_comm_barrier(void);

/* Number of threads used by the parallel passes (OpenMP); 0 leaves the default. */
void ins_set_threads(int n);

#endif
