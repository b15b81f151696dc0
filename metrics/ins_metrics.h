/* ins_metrics: every measure of how well a method reproduces a dataset (SPEC 5 and this
 * project's own; README.md here): IoU per frame and its mean over frames, the inside test
 * of a method, correspondence error, texture jitter, skin-weight agreement, and one
 * evaluation loop over a dataset's frames that `ins eval`, `ins compare`, the trainer's
 * learning curves and the tests all call.
 *
 * A method is what produces, for a dataset frame t, an inside probability at any point
 * and (where it can) a mesh M_t: posed vertices P_t, faces, and a canonical coordinate
 * C_t at every vertex. Three kinds: INS (the canonical mesh, extracted once, reposed per
 * frame), per-frame (snarf / snarf-nc checkpoints: each frame meshed in deformed space,
 * ins_baseline_extract_frame) and LBS (the dataset's rest mesh skinned by its own skin
 * weights).
 *
 * Errors: functions a user's data can make fail return an ins_status with a one-line
 * message in ins_last_error(); NULL where a pointer is required aborts. Memory: what the
 * library allocates, the matching *_free releases (NULL or a zeroed struct: no-op).
 * Threads: the work runs on libins's, the mesher's and atlas's OpenMP threads; results do
 * not depend on their number.
 */
#ifndef INS_METRICS_H
#define INS_METRICS_H

#include <stddef.h>
#include <stdint.h>

#include "ins.h"
#include "ins_sample.h"
#include "ins_train.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- IoU (iou.c) ---------------------------------------------------------------------- */

/* SPEC 5 IoU of one frame: |{g = 1 and h > 0.5}| / |{g = 1 or h > 0.5}| (ins_sample_iou),
 * over the uniform points (*iou_bbox) and over the near-surface points (*iou_surface) of
 * a frame's point set: truth [n] 0/1, prob [n] the method's inside probability h, kinds
 * [n] INS_SAMPLE_KIND_*. A kind whose union is empty (nothing inside, nothing predicted
 * inside, or no point of that kind) scores 1: the prediction agrees with the truth. */
void ins_metrics_frame_iou(double *iou_bbox, double *iou_surface, const uint8_t *truth,
                           const float *prob, const uint8_t *kinds, size_t n);

/* Where one frame's IoU is lost, as shares of the same union |{g = 1 or h > 0.5}|:
 * miss[0] = |{g = 0, h > 0.5}| (false inside) and miss[1] = |{g = 1, h <= 0.5}| (false
 * outside) over the uniform points, miss[2], miss[3] the same over the near-surface ones;
 * iou = 1 - false inside - false outside. An empty union gives 0 and 0. */
void ins_metrics_frame_misses(double miss[4], const uint8_t *truth, const float *prob,
                              const uint8_t *kinds, size_t n);

/* The mean of values [n] (SNARF's report: IoU per test frame, then the mean over frames;
 * every frame counts once, whatever its number of points). NaN for n = 0. */
double ins_metrics_mean(const double *values, int n);

/* ---- skin-weight agreement (skin.c) ----------------------------------------------------- */

/* The fraction of rows i < n whose argmax over J columns agrees between truth [n, J] and
 * learned [n, J] (ties: the lowest index). NaN for n = 0. */
double ins_metrics_skin_agreement(const float *truth, const ins_real *learned, size_t n, int J);

/* The same for a model on a dataset: the dataset's rest-mesh vertices (rest/mesh.ply) with
 * their weights (rest/skin.safetensors), against the model's learned weights at those
 * points in the rest pose (ins_skin_weights, pose NULL). A dataset without
 * rest/skin.safetensors (it is optional) gives NaN and INS_OK; one whose rest skin is
 * unusable, ins_dataset_rest_skin's errors (INS_ERR_IO / FORMAT / MISMATCH). */
ins_status ins_metrics_model_skin_agreement(double *agreement, const ins_model *m,
                                            const ins_dataset *d);

/* ---- methods (method.c) --------------------------------------------------------------- */

typedef enum {
    INS_METRICS_METHOD_INS = 0,    /* canonical mesh once, reposed per frame */
    INS_METRICS_METHOD_PER_FRAME,  /* snarf, snarf-nc: a mesh per frame in deformed space */
    INS_METRICS_METHOD_LBS         /* the dataset's rest mesh, LBS by its skin weights */
} ins_metrics_method_kind;

typedef struct ins_metrics_method ins_metrics_method;

/* A checkpoint as a method: per-frame for variants snarf and snarf-nc, INS for every other.
 * The model is borrowed (it must outlive the method). res: marching-cubes cells along the
 * canonical box's longest side for the meshes (INS: the canonical mesh, extracted now,
 * largest component kept; per-frame: every frame's mesh); 0: no meshes (IoU only). The
 * canonical box is the dataset's rest mesh grown by 5% where it has one, else the rest
 * skeleton's (ins_baseline_*_box). A model without surface in the box is not an error
 * (an INS method then has an empty canonical mesh). Errors: the extraction's. */
ins_status ins_metrics_method_model(ins_metrics_method **out, const ins_model *m,
                                    const ins_dataset *d, int res);
/* The same as a collective of every rank of the job (ins_get_comm()), each with the same
 * checkpoint and arguments: rank 0 alone extracts INS's canonical mesh and every rank gets
 * its bits and rank 0's extract_seconds (the other ranks would only wait as long, and
 * every rank reposes the very same mesh). A failure on any rank is every rank's, with its
 * message (ins_dist_agree). With one rank, ins_metrics_method_model. */
ins_status ins_metrics_method_model_shared(ins_metrics_method **out, const ins_model *m,
                                           const ins_dataset *d, int res);
/* The dataset's rest mesh skinned by LBS with its rest skin weights and each frame's bones.
 * Errors: ins_dataset_rest_skin's, INS_ERR_IO for an unreadable rest/mesh.ply. */
ins_status ins_metrics_method_lbs(ins_metrics_method **out, const ins_dataset *d);
void ins_metrics_method_free(ins_metrics_method *me);

typedef struct {
    ins_metrics_method_kind kind;
    int has_meshes;           /* 0: a model method made with res 0 */
    size_t canonical_vertices; /* INS: the canonical mesh's; LBS: the rest mesh's; else 0 */
    double extract_seconds;   /* INS: the one canonical extraction; else 0 */
} ins_metrics_method_info;
ins_metrics_method_info ins_metrics_method_get_info(const ins_metrics_method *me);

/* The model-inside test: prob [n] (overwritten) = the method's inside probability h at
 * dataset points [n, 3] of frame `frame`. Models: sigmoid of the query pass's logit (root
 * finding from every bone, MAX combination); *no_root (may be NULL) counts the points
 * without a valid root (they get INS_NO_ROOT_LOGIT: outside). LBS: 1 or 0 by the
 * generalized winding number of the skinned rest mesh; *no_root = 0. */
ins_status ins_metrics_method_inside(const ins_metrics_method *me, const ins_dataset *d,
                                     int frame, const float *points, size_t n, float *prob,
                                     long *no_root);

/* One frame's mesh of a method: P_t, C_t, faces. May be empty (V = F = 0: a per-frame
 * method found no surface, an INS model had none). */
typedef struct {
    const float *posed;      /* [V, 3] */
    const float *canonical;  /* [V, 3] */
    const uint32_t *faces;   /* [F, 3] */
    size_t num_vertices, num_faces;
    size_t no_root_vertices; /* per-frame: vertices whose canonical point had no valid root
                                (C_t = P_t there) */
    void *owned_;            /* what frame_free releases */
} ins_metrics_frame_mesh;

/* *out (overwritten) = the method's mesh of dataset frame `frame`; INS_ERR_INVALID for a
 * method without meshes. Free with ins_metrics_frame_free. */
ins_status ins_metrics_method_frame(ins_metrics_frame_mesh *out, const ins_metrics_method *me,
                                    const ins_dataset *d, int frame);
void ins_metrics_frame_free(ins_metrics_frame_mesh *fm);

/* ---- followed ground-truth vertices (follow.c) ----------------------------------------- */

/* Correspondence and jitter follow a subsample of the dataset's vertices (every
 * floor(V / N)-th of the first frame's V, N = min(V, INS_METRICS_FOLLOW)), which needs a
 * dataset in correspondence (every frame the same vertices in the same order). */
#define INS_METRICS_FOLLOW 2000

typedef struct {
    size_t n;          /* followed vertices */
    size_t *index;     /* [n] their vertex index in every frame */
    float *reference;  /* [n, 3] their position in frame 0 */
    size_t frame_vertices; /* V of every frame */
} ins_metrics_follow;

/* INS_ERR_INVALID for a dataset not in correspondence; the mesh reader's errors. */
ins_status ins_metrics_follow_init(ins_metrics_follow *f, const ins_dataset *d);
/* positions [n, 3] (overwritten) of the followed vertices in frame `frame`;
 * INS_ERR_MISMATCH when that frame has another vertex count. */
ins_status ins_metrics_follow_frame(const ins_metrics_follow *f, const ins_dataset *d, int frame,
                                    float *positions);
void ins_metrics_follow_free(ins_metrics_follow *f);

/* ---- correspondence error (corr.c) ----------------------------------------------------- */

/* One definition for every method. Ground-truth vertex i has true positions y_i(t). Its
 * identity for a method is the canonical coordinate c_i the method gives it at frame 0:
 * models, the valid root of y_i(0) with the largest logit (ins_baseline_canonical, the
 * same query for INS and per-frame models); LBS, its rest vertex. In frame t the method
 * places it at x_i(t): the point of its mesh M_t whose canonical coordinate is closest to
 * c_i (the closest point to c_i on the mesh (C_t, faces), its barycentrics applied to
 * P_t). corr_error = mean |x_i(t) - y_i(t)| over the placed pairs (i, t).
 * A pair is unplaced, counted and never silently dropped, when y_i(0) has no valid root
 * (every frame) or M_t is empty. */

/* identity [n, 3] and found [n] (1: c_i exists) of the followed vertices for a method. */
ins_status ins_metrics_corr_identity(float *identity, unsigned char *found,
                                     const ins_metrics_method *me, const ins_dataset *d,
                                     const ins_metrics_follow *f);

typedef struct {
    double sum;      /* of distances over placed pairs */
    long placed, unplaced;
} ins_metrics_corr;

/* Adds frame t's pairs to *acc; *frame_error (may be NULL) gets this frame's mean over
 * its placed pairs (NaN when none). truth [n, 3] = y_i(t). */
ins_status ins_metrics_corr_frame(ins_metrics_corr *acc, double *frame_error,
                                  const ins_metrics_frame_mesh *fm, const float *identity,
                                  const unsigned char *found, const float *truth, size_t n);
/* sum / placed; NaN when nothing was placed. */
double ins_metrics_corr_mean(const ins_metrics_corr *acc);

/* ---- texture jitter (jitter.c) --------------------------------------------------------- */

/* Let k_i(t) be the canonical coordinate (C_t interpolated) at the closest point of M_t to
 * y_i(t). jitter = mean over i and consecutive listed frames of |k_i(t_{j+1}) - k_i(t_j)|
 * (canonical units): how far the texture under a fixed material point slides. A frame
 * whose mesh is empty has no k: its n points count as unplaced and the next frame starts
 * a new chain. */
typedef struct {
    size_t n;
    float *prev;     /* [n, 3] k of the previous frame */
    int have_prev;
    double sum;
    long count, unplaced;
} ins_metrics_jitter;

ins_status ins_metrics_jitter_init(ins_metrics_jitter *j, size_t n);
ins_status ins_metrics_jitter_frame(ins_metrics_jitter *j, const ins_metrics_frame_mesh *fm,
                                    const float *truth);
/* ins_metrics_jitter_frame in two halves, for frames measured apart (on other ranks) and
 * added in frame order, with the same sums: the lookup k [n, 3] (overwritten) of the
 * frame's truth [n, 3] on its mesh (F >= 1), then the add of each listed frame in turn, k
 * NULL for a frame whose mesh is empty. */
ins_status ins_metrics_jitter_lookup(float *k, const ins_metrics_frame_mesh *fm,
                                     const float *truth, size_t n);
void ins_metrics_jitter_add(ins_metrics_jitter *j, const float *k);
double ins_metrics_jitter_mean(const ins_metrics_jitter *j); /* NaN without a pair */
void ins_metrics_jitter_free(ins_metrics_jitter *j);

/* ---- surface lookups (surface.c) ------------------------------------------------------- */

/* out [n, 3] (overwritten): values [V, 3] interpolated at the closest points on the mesh
 * (positions [V, 3], faces [F, 3], F >= 1) of points [n, 3]. */
ins_status ins_metrics_closest_values(float *out, const float *positions, const float *values,
                                      size_t V, const uint32_t *faces, size_t F,
                                      const float *points, size_t n);

/* ---- the evaluation of a method on dataset frames (eval.c) ----------------------------- */

/* The seed of the evaluation points: not training's, so evaluation never reuses them. */
#define INS_METRICS_SAMPLE_SEED 2

/* Called with each listed frame's mesh (ins compare's contact sheet), in a split
 * evaluation on the rank that made it. */
typedef ins_status (*ins_metrics_frame_fn)(void *ctx, int frame, const ins_metrics_frame_mesh *fm);

typedef struct {               /* all zero: defaults */
    size_t points;             /* evaluation points per frame; 0: 200000 */
    int skip_meshes;           /* nonzero: IoU only, even where the method has meshes */
    int progress;              /* one line per frame on standard error */
    ins_metrics_frame_fn on_frame; /* may be NULL */
    void *on_frame_ctx;
    /* nonzero: the frames split over the ranks of the job (ins_get_comm()), a collective
     * every rank calls with the same method, frames and options: frame fl[i] is measured on
     * rank i % ranks (its samples, its mesh, on_frame, its correspondence and jitter
     * lookups), then every rank gets every frame's values and adds them up in frame order,
     * so every rank returns the one-process result (bit for bit, but for the measured
     * seconds), and any rank's failure as every rank's (the first failing frame's). The
     * frames must be distinct (each frame's sample cache has one writer). Progress is rank
     * 0's. With one rank it changes nothing. */
    int split_ranks;
} ins_metrics_eval_opts;

typedef struct {
    int n_frames;
    int *frames;               /* [n_frames] the frames evaluated */
    /* per frame [n_frames] */
    double *iou_bbox, *iou_surface, *no_root_fraction;
    double (*misses)[4];       /* ins_metrics_frame_misses */
    double *corr_error;        /* NaN where nothing of the frame was placed or not measured */
    long *corr_unplaced;
    double *seconds, *vertices; /* producing M_t (NaN without meshes) and its vertex count */
    /* over frames: means of the per-frame values */
    double mean_iou_bbox, mean_iou_surface, mean_no_root_fraction, mean_misses[4];
    double mean_seconds, mean_vertices;
    /* over all placed pairs (ins_metrics_corr_mean) and consecutive frame pairs (jitter) */
    double mean_corr_error, mean_jitter;
    long total_corr_placed, total_corr_unplaced, total_jitter_unplaced;
    size_t corr_vertices;      /* followed vertices per frame */
    /* NULL where corr_error (and jitter) were measured, else why not (a static string) */
    const char *corr_missing;
    size_t empty_frames;       /* frames whose mesh was empty */
    /* dataset frames evaluated whose mesh is not watertight (accepted: small holes,
     * labelled by winding number), the first of them and its mesh's report; the caller
     * warns (this library prints no warning) */
    int open_frames, first_open_frame;
    ins_sample_mesh_report first_open;
} ins_metrics_eval_result;

/* Evaluates method me on dataset frames fl [nf] (nf >= 1): per frame, SPEC 5's IoUs on
 * freshly drawn points (seed INS_METRICS_SAMPLE_SEED, opts->points per frame; cached in the
 * dataset's cache/ as training's are) and the no-root fraction; where the method has meshes
 * (and not skip_meshes) its mesh M_t, timed, then correspondence error and jitter, which
 * need a dataset in correspondence (else corr_missing says so, and their means are NaN).
 * *out is overwritten; free with ins_metrics_eval_result_free. */
ins_status ins_metrics_eval(ins_metrics_eval_result *out, const ins_metrics_method *me,
                            const ins_dataset *d, const int *fl, int nf,
                            const ins_metrics_eval_opts *opts);

/* What `ins eval` reports, for a model (the trainer's learning curves): the model as a
 * method (ins_metrics_method_model at res; 0: IoU and no_root only, corr_missing "not
 * requested") evaluated on frames fl [nf]. */
ins_status ins_metrics_eval_model(ins_metrics_eval_result *out, const ins_model *m,
                                  const ins_dataset *d, const int *fl, int nf, int res,
                                  const ins_metrics_eval_opts *opts);
void ins_metrics_eval_result_free(ins_metrics_eval_result *r);

#ifdef __cplusplus
}
#endif

#endif /* INS_METRICS_H */
