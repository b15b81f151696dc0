/* SPEC 5 IoU per frame, and the mean over frames that SNARF reports (its test step scores
 * one frame at a time, batch size 1, and the epoch end averages those scores). */
#include <math.h>

#include "ins_metrics.h"
#include "ins_sample.h"

void ins_metrics_frame_iou(double *iou_bbox, double *iou_surface, const uint8_t *truth,
                           const float *prob, const uint8_t *kinds, size_t n)
{
    /* The formula itself is sample/'s (tested there), so there is one IoU in the tree. */
    *iou_bbox = ins_sample_iou(truth, prob, kinds, n, INS_SAMPLE_KIND_UNIFORM);
    *iou_surface = ins_sample_iou(truth, prob, kinds, n, INS_SAMPLE_KIND_SURFACE);
}

void ins_metrics_frame_misses(double miss[4], const uint8_t *truth, const float *prob,
                              const uint8_t *kinds, size_t n)
{
    const int kind[2] = {INS_SAMPLE_KIND_UNIFORM, INS_SAMPLE_KIND_SURFACE};
    for (int k = 0; k < 2; k++) {
        size_t fin = 0, fout = 0, either = 0;
        for (size_t i = 0; i < n; i++) {
            if (kinds[i] != kind[k]) continue;
            int g = truth[i] != 0, h = prob[i] > 0.5f; /* as ins_sample_iou: NaN is outside */
            fin += !g && h;
            fout += g && !h;
            either += g || h;
        }
        miss[2 * k] = either ? (double)fin / (double)either : 0;
        miss[2 * k + 1] = either ? (double)fout / (double)either : 0;
    }
}

double ins_metrics_mean(const double *values, int n)
{
    if (n <= 0) return NAN;
    double s = 0;
    for (int i = 0; i < n; i++) s += values[i];
    return s / n;
}
