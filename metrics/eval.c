/* One evaluation loop over a dataset's frames, so ins eval, ins compare, the learning
 * curves and the tests all measure with the same code: per frame the IoUs on fresh
 * points, then (with meshes) the frame's mesh, correspondence and jitter. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frame_samples.h"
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
    return INS_OK;
}

/* The IoUs and no-root fraction of one frame on its evaluation points. */
static ins_status frame_iou(ins_metrics_eval_result *r, int f, ins_frame_samples *fs, const ins_metrics_method *me,
                            const ins_dataset *d)
{
    const float *P;
    const unsigned char *L, *kinds;
    size_t n;
    ins_status s = ins_frame_samples_set(fs, r->frames[f], &P, &L, &kinds, &n);
    if (s) return s;
    float *prob = malloc(sizeof(float) * (n ? n : 1));
    long no_root = 0;
    if (!prob) return ins_fail(INS_ERR_NOMEM, "out of memory");
    s = ins_metrics_method_inside(me, d, r->frames[f], P, n, prob, &no_root);
    if (!s) {
        ins_metrics_frame_iou(&r->iou_bbox[f], &r->iou_surface[f], L, prob, kinds, n);
        ins_metrics_frame_misses(r->misses[f], L, prob, kinds, n);
        r->no_root_fraction[f] = n ? (double)no_root / (double)n : 0;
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

static ins_status tracking_init(tracking *t, const ins_metrics_method *me, const ins_dataset *d)
{
    memset(t, 0, sizeof *t);
    ins_status s = ins_metrics_follow_init(&t->follow, d);
    if (s) return s;
    size_t n = t->follow.n ? t->follow.n : 1;
    t->identity = malloc(sizeof(float) * 3 * n), t->truth = malloc(sizeof(float) * 3 * n), t->found = malloc(n);
    if (!t->identity || !t->truth || !t->found) return ins_fail(INS_ERR_NOMEM, "out of memory");
    if ((s = ins_metrics_corr_identity(t->identity, t->found, me, d, &t->follow))) return s;
    if ((s = ins_metrics_jitter_init(&t->jitter, t->follow.n))) return s;
    t->active = 1;
    return INS_OK;
}

static void tracking_free(tracking *t)
{
    ins_metrics_follow_free(&t->follow);
    ins_metrics_jitter_free(&t->jitter);
    free(t->identity), free(t->truth), free(t->found);
}

/* The mesh of one frame, timed, handed to the caller, then measured. */
static ins_status frame_mesh(ins_metrics_eval_result *r, int f, tracking *t, const ins_metrics_method *me,
                             const ins_dataset *d, const ins_metrics_eval_opts *o)
{
    ins_metrics_frame_mesh fm;
    double t0 = ins_metrics_now();
    ins_status s = ins_metrics_method_frame(&fm, me, d, r->frames[f]);
    if (s) return s;
    r->seconds[f] = ins_metrics_now() - t0;
    r->vertices[f] = (double)fm.num_vertices;
    r->empty_frames += fm.num_faces == 0;
    if (o->on_frame) s = o->on_frame(o->on_frame_ctx, r->frames[f], &fm);
    if (!s && t->active) s = ins_metrics_follow_frame(&t->follow, d, r->frames[f], t->truth);
    if (!s && t->active) {
        long before = t->corr.unplaced;
        s = ins_metrics_corr_frame(&t->corr, &r->corr_error[f], &fm, t->identity, t->found, t->truth, t->follow.n);
        r->corr_unplaced[f] = t->corr.unplaced - before;
    }
    if (!s && t->active) s = ins_metrics_jitter_frame(&t->jitter, &fm, t->truth);
    ins_metrics_frame_free(&fm);
    return s;
}

ins_status ins_metrics_eval(ins_metrics_eval_result *out, const ins_metrics_method *me, const ins_dataset *d,
                            const int *fl, int nf, const ins_metrics_eval_opts *opts)
{
    static const ins_metrics_eval_opts defaults = {0};
    const ins_metrics_eval_opts *o = opts ? opts : &defaults;
    if (nf < 1) return ins_fail(INS_ERR_INVALID, "no frames to evaluate");
    ins_status s = alloc_result(out, fl, nf);
    if (s) return s;
    int meshes = me->res > 0 && !o->skip_meshes;
    tracking t = {0};
    if (!meshes) out->corr_missing = "not requested (no meshes)";
    else if (!ins_dataset_has_correspondence(d)) out->corr_missing = "the dataset is not in correspondence";
    else s = tracking_init(&t, me, d);
    ins_frame_samples *fs = NULL;
    if (!s) s = ins_frame_samples_open(&fs, d, INS_METRICS_SAMPLE_SEED, o->points, o->progress);
    for (int f = 0; !s && f < nf; f++) {
        s = frame_iou(out, f, fs, me, d);
        if (!s && meshes) s = frame_mesh(out, f, &t, me, d, o);
        if (o->progress && !s) fprintf(stderr, "\r  evaluated frame %d (%d of %d)", fl[f], f + 1, nf);
    }
    if (o->progress && !s) fputc('\n', stderr);
    if (fs) out->open_frames = ins_frame_samples_open_meshes(fs, &out->first_open_frame, &out->first_open);
    ins_frame_samples_free(fs);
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
