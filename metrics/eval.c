/* One evaluation loop over a dataset's frames, so ins eval, ins compare, the learning
 * curves and the tests all measure with the same code: per frame the IoUs on fresh
 * points, then (with meshes) the frame's mesh, correspondence and jitter. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frame_samples.h"
#include "ins_dist_gather.h"
#include "metrics_impl.h"

static ins_status alloc_result(ins_metrics_eval_result *r, const int *fl, int nf)
{
    memset(r, 0, sizeof *r);
    size_t n = (size_t)nf;
    r->frames = malloc(sizeof(int) * n);
    r->iou_bbox = malloc(sizeof(double) * n), r->iou_surface = malloc(sizeof(double) * n);
    r->no_root_fraction = malloc(sizeof(double) * n), r->corr_error = malloc(sizeof(double) * n);
    r->seconds = malloc(sizeof(double) * n), r->vertices = malloc(sizeof(double) * n);
    r->corr_unplaced = calloc(n, sizeof(long));
    r->misses = calloc(n, sizeof *r->misses);
    if (!r->misses || !r->frames || !r->iou_bbox || !r->iou_surface || !r->no_root_fraction || !r->corr_error || !r->seconds ||
        !r->vertices || !r->corr_unplaced) {
        ins_metrics_eval_result_free(r);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    r->n_frames = nf;
    for (int f = 0; f < nf; f++) {
        r->frames[f] = fl[f];
        r->corr_error[f] = r->seconds[f] = r->vertices[f] = NAN;
    }
    r->mean_jitter = r->mean_corr_error = NAN;
    r->first_open_frame = -1;
    return INS_OK;
}

/* What one frame adds to the result: measured on the frame's rank, then added in frame
 * order (add_frame) on every rank, so the sums are made in one process's order. With
 * correspondence the frame's jitter lookups [n, 3] follow it (record_jitter). */
typedef struct {
    int32_t status;  /* INS_OK, or the frame's failure (message) */
    int32_t empty;   /* its mesh has no faces */
    int32_t open;    /* its dataset mesh is not watertight (first loaded here) */
    int32_t pad;
    double iou_bbox, iou_surface, no_root_fraction, misses[4];
    double seconds, vertices, corr_error;
    ins_metrics_corr corr; /* the frame's pairs alone */
    ins_sample_mesh_report open_report; /* where open: the report, if its rank's first open frame */
    char message[512];
} frame_record;

static float *record_jitter(frame_record *rec)
{
    return (float *)(rec + 1);
}

/* The IoUs and no-root fraction of one frame on its evaluation points. */
static ins_status frame_iou(frame_record *rec, int frame, ins_frame_samples *fs, const ins_metrics_method *me,
                            const ins_dataset *d)
{
    const float *P;
    const unsigned char *L, *kinds;
    size_t n;
    int open_before = ins_frame_samples_open_meshes(fs, NULL, NULL);
    ins_status s = ins_frame_samples_set(fs, frame, &P, &L, &kinds, &n);
    if (s) return s;
    int open_now = ins_frame_samples_open_meshes(fs, NULL, &rec->open_report);
    rec->open = open_now > open_before;
    if (open_now != 1 || !rec->open) memset(&rec->open_report, 0, sizeof rec->open_report);
    float *prob = malloc(sizeof(float) * (n ? n : 1));
    long no_root = 0;
    if (!prob) return ins_fail(INS_ERR_NOMEM, "out of memory");
    s = ins_metrics_method_inside(me, d, frame, P, n, prob, &no_root);
    if (!s) {
        ins_metrics_frame_iou(&rec->iou_bbox, &rec->iou_surface, L, prob, kinds, n);
        ins_metrics_frame_misses(rec->misses, L, prob, kinds, n);
        rec->no_root_fraction = n ? (double)no_root / (double)n : 0;
    }
    free(prob);
    return s;
}

typedef struct {
    int active;                  /* correspondence and jitter are measured */
    ins_metrics_follow follow;
    float *identity, *truth;
    unsigned char *found;
    ins_metrics_corr corr;
    ins_metrics_jitter jitter;
} tracking;

/* Everything but the identities, which ins_metrics_corr_identity then fills. */
static ins_status tracking_alloc(tracking *t, const ins_dataset *d)
{
    memset(t, 0, sizeof *t);
    ins_status s = ins_metrics_follow_init(&t->follow, d);
    if (s) return s;
    size_t n = t->follow.n ? t->follow.n : 1;
    t->identity = malloc(sizeof(float) * 3 * n), t->truth = malloc(sizeof(float) * 3 * n), t->found = malloc(n);
    if (!t->identity || !t->truth || !t->found) return ins_fail(INS_ERR_NOMEM, "out of memory");
    return ins_metrics_jitter_init(&t->jitter, t->follow.n);
}

static void tracking_free(tracking *t)
{
    ins_metrics_follow_free(&t->follow);
    ins_metrics_jitter_free(&t->jitter);
    free(t->identity), free(t->truth), free(t->found);
}

/* The mesh of one frame, timed, handed to the caller, then measured. */
static ins_status frame_mesh(frame_record *rec, int frame, tracking *t, const ins_metrics_method *me,
                             const ins_dataset *d, const ins_metrics_eval_opts *o)
{
    ins_metrics_frame_mesh fm;
    double t0 = ins_metrics_now();
    ins_status s = ins_metrics_method_frame(&fm, me, d, frame);
    if (s) return s;
    rec->seconds = ins_metrics_now() - t0;
    rec->vertices = (double)fm.num_vertices;
    rec->empty = fm.num_faces == 0;
    if (o->on_frame) s = o->on_frame(o->on_frame_ctx, frame, &fm);
    if (!s && t->active) s = ins_metrics_follow_frame(&t->follow, d, frame, t->truth);
    if (!s && t->active)
        s = ins_metrics_corr_frame(&rec->corr, &rec->corr_error, &fm, t->identity, t->found, t->truth, t->follow.n);
    if (!s && t->active && !rec->empty) s = ins_metrics_jitter_lookup(record_jitter(rec), &fm, t->truth, t->follow.n);
    ins_metrics_frame_free(&fm);
    return s;
}

/* Frame f of the list measured into rec; rec->status is the outcome. */
static void measure_frame(frame_record *rec, int f, ins_frame_samples *fs, tracking *t, const ins_metrics_method *me,
                          const ins_dataset *d, const int *fl, int meshes, const ins_metrics_eval_opts *o)
{
    memset(rec, 0, sizeof *rec);
    rec->corr_error = rec->seconds = rec->vertices = NAN;
    ins_status s = frame_iou(rec, fl[f], fs, me, d);
    if (!s && meshes) s = frame_mesh(rec, fl[f], t, me, d, o);
    rec->status = (int32_t)s;
    if (s) snprintf(rec->message, sizeof rec->message, "%s", ins_last_error());
}

/* Adds frame f's record to the result and to the running sums, in frame order. */
static void add_frame(ins_metrics_eval_result *r, int f, frame_record *rec, tracking *t)
{
    r->iou_bbox[f] = rec->iou_bbox, r->iou_surface[f] = rec->iou_surface;
    r->no_root_fraction[f] = rec->no_root_fraction;
    memcpy(r->misses[f], rec->misses, sizeof rec->misses);
    r->seconds[f] = rec->seconds, r->vertices[f] = rec->vertices;
    r->corr_error[f] = rec->corr_error, r->corr_unplaced[f] = rec->corr.unplaced;
    r->empty_frames += (size_t)rec->empty;
    if (rec->open && r->open_frames++ == 0) r->first_open_frame = r->frames[f], r->first_open = rec->open_report;
    if (!t->active) return;
    t->corr.sum += rec->corr.sum, t->corr.placed += rec->corr.placed, t->corr.unplaced += rec->corr.unplaced;
    ins_metrics_jitter_add(&t->jitter, rec->empty ? NULL : record_jitter(rec));
}

/* One process: each frame measured and added at once. */
static ins_status frames_alone(ins_metrics_eval_result *out, frame_record *rec, ins_frame_samples *fs, tracking *t,
                               const ins_metrics_method *me, const ins_dataset *d, const int *fl, int nf, int meshes,
                               const ins_metrics_eval_opts *o)
{
    ins_status s = t->active ? ins_metrics_corr_identity(t->identity, t->found, me, d, &t->follow) : INS_OK;
    for (int f = 0; !s && f < nf; f++) {
        measure_frame(rec, f, fs, t, me, d, fl, meshes, o);
        if (rec->status) return (ins_status)rec->status; /* its message is still the last error */
        add_frame(out, f, rec, t);
        if (o->progress) fprintf(stderr, "\r  evaluated frame %d (%d of %d)", fl[f], f + 1, nf);
    }
    return s;
}

/* Several ranks: list position f on rank f % size (frame samples, mesh, lookups), then
 * every frame's record on every rank, added in frame order. Rank 0 finds the identities
 * (root finding at frame 0) and hands them out, so every rank follows the same points. */
static ins_status frames_on_ranks(ins_metrics_eval_result *out, unsigned char *items, size_t item,
                                  ins_frame_samples *fs, tracking *t, const ins_metrics_method *me,
                                  const ins_dataset *d, const int *fl, int nf, int meshes,
                                  const ins_metrics_eval_opts *o, int progress)
{
    const ins_comm *c = ins_get_comm();
    ins_status s = INS_OK;
    if (t->active) {
        if (c->rank == 0) s = ins_metrics_corr_identity(t->identity, t->found, me, d, &t->follow);
        if ((s = ins_dist_agree(s))) return s;
        ins_comm_from_root(t->identity, sizeof(float) * 3 * t->follow.n);
        ins_comm_from_root(t->found, t->follow.n);
    }
    for (int f = c->rank; f < nf; f += c->size) {
        frame_record *rec = (frame_record *)(items + item * (size_t)f);
        measure_frame(rec, f, fs, t, me, d, fl, meshes, o);
        if (rec->status) break; /* its later frames stay unmeasured: the first failure comes before them */
        if (progress) fprintf(stderr, "\r  evaluated frame %d (%d of %d)", fl[f], f + 1, nf);
    }
    ins_dist_gather_round_robin(items, item, nf);
    for (int f = 0; f < nf; f++) {
        frame_record *rec = (frame_record *)(items + item * (size_t)f);
        if (rec->status) return ins_fail((ins_status)rec->status, "%s", rec->message);
        add_frame(out, f, rec, t);
    }
    return INS_OK;
}

ins_status ins_metrics_eval(ins_metrics_eval_result *out, const ins_metrics_method *me, const ins_dataset *d,
                            const int *fl, int nf, const ins_metrics_eval_opts *opts)
{
    static const ins_metrics_eval_opts defaults = {0};
    const ins_metrics_eval_opts *o = opts ? opts : &defaults;
    if (nf < 1) return ins_fail(INS_ERR_INVALID, "no frames to evaluate");
    const ins_comm *c = ins_get_comm();
    int split = o->split_ranks && c->size > 1, progress = o->progress && (!split || c->rank == 0);
    /* what every rank does alone comes first; a split evaluation then agrees on it, so
     * that every rank makes the same exchanges */
    ins_status s = alloc_result(out, fl, nf);
    int meshes = me->res > 0 && !o->skip_meshes;
    tracking t = {0};
    if (!s && !meshes) out->corr_missing = "not requested (no meshes)";
    else if (!s && !ins_dataset_has_correspondence(d)) out->corr_missing = "the dataset is not in correspondence";
    else if (!s && !(s = tracking_alloc(&t, d))) t.active = 1;
    ins_frame_samples *fs = NULL;
    if (!s) s = ins_frame_samples_open(&fs, d, INS_METRICS_SAMPLE_SEED, o->points, progress);
    /* a frame's record and its jitter lookups, whole doubles apart */
    size_t item = (sizeof(frame_record) + (t.active ? sizeof(float) * 3 * t.follow.n : 0) + 7) / 8 * 8;
    unsigned char *items = s ? NULL : calloc(split ? (size_t)nf : 1, item);
    if (!s && !items) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    if (split) s = ins_dist_agree(s);
    if (!s && split) s = frames_on_ranks(out, items, item, fs, &t, me, d, fl, nf, meshes, o, progress);
    else if (!s) s = frames_alone(out, (frame_record *)items, fs, &t, me, d, fl, nf, meshes, o);
    if (progress && !s) fputc('\n', stderr);
    ins_frame_samples_free(fs);
    free(items);
    if (!s) {
        out->mean_iou_bbox = ins_metrics_mean(out->iou_bbox, nf);
        out->mean_iou_surface = ins_metrics_mean(out->iou_surface, nf);
        out->mean_no_root_fraction = ins_metrics_mean(out->no_root_fraction, nf);
        for (int k = 0; k < 4; k++) {
            double sum = 0;
            for (int f = 0; f < nf; f++) sum += out->misses[f][k];
            out->mean_misses[k] = sum / nf;
        }
        out->mean_seconds = meshes ? ins_metrics_mean(out->seconds, nf) : NAN;
        out->mean_vertices = meshes ? ins_metrics_mean(out->vertices, nf) : NAN;
        out->mean_corr_error = ins_metrics_corr_mean(&t.corr);
        out->mean_jitter = t.active ? ins_metrics_jitter_mean(&t.jitter) : NAN;
        out->total_corr_placed = t.corr.placed, out->total_corr_unplaced = t.corr.unplaced;
        out->total_jitter_unplaced = t.jitter.unplaced;
        out->corr_vertices = t.follow.n;
        if (t.active && !t.corr.placed)
            out->corr_missing = "no followed vertex could be placed (no valid root at frame 0, or no surface)";
    }
    tracking_free(&t);
    if (s) ins_metrics_eval_result_free(out);
    return s;
}

ins_status ins_metrics_eval_model(ins_metrics_eval_result *out, const ins_model *m, const ins_dataset *d,
                                  const int *fl, int nf, int res, const ins_metrics_eval_opts *opts)
{
    ins_metrics_method *me;
    ins_status s = ins_metrics_method_model(&me, m, d, res);
    if (s) return s;
    s = ins_metrics_eval(out, me, d, fl, nf, opts);
    ins_metrics_method_free(me);
    return s;
}

void ins_metrics_eval_result_free(ins_metrics_eval_result *r)
{
    free(r->misses);
    free(r->frames), free(r->iou_bbox), free(r->iou_surface), free(r->no_root_fraction), free(r->corr_error);
    free(r->corr_unplaced), free(r->seconds), free(r->vertices);
    memset(r, 0, sizeof *r);
}
