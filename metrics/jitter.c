/* Texture jitter: a material point has one canonical coordinate, so any change from frame
 * to frame in the coordinate a method shows under it is texture sliding over the body. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "metrics_impl.h"

ins_status ins_metrics_jitter_init(ins_metrics_jitter *j, size_t n)
{
    memset(j, 0, sizeof *j);
    j->prev = malloc(sizeof(float) * 3 * (n ? n : 1));
    if (!j->prev) return ins_fail(INS_ERR_NOMEM, "out of memory");
    j->n = n;
    return INS_OK;
}

ins_status ins_metrics_jitter_lookup(float *k, const ins_metrics_frame_mesh *fm, const float *truth, size_t n)
{
    return ins_metrics_closest_values(k, fm->posed, fm->canonical, fm->num_vertices, fm->faces, fm->num_faces, truth, n);
}

void ins_metrics_jitter_add(ins_metrics_jitter *j, const float *k)
{
    if (!k) { /* nothing under the points this frame: the chain breaks */
        j->unplaced += (long)j->n;
        j->have_prev = 0;
        return;
    }
    for (size_t i = 0; j->have_prev && i < j->n; i++) {
        j->sum += ins_metrics_dist3(k + 3 * i, j->prev + 3 * i);
        j->count++;
    }
    memcpy(j->prev, k, sizeof(float) * 3 * j->n);
    j->have_prev = 1;
}

ins_status ins_metrics_jitter_frame(ins_metrics_jitter *j, const ins_metrics_frame_mesh *fm, const float *truth)
{
    if (fm->num_faces == 0) {
        ins_metrics_jitter_add(j, NULL);
        return INS_OK;
    }
    float *k = malloc(sizeof(float) * 3 * (j->n ? j->n : 1));
    if (!k) return ins_fail(INS_ERR_NOMEM, "out of memory");
    ins_status s = ins_metrics_jitter_lookup(k, fm, truth, j->n);
    if (!s) ins_metrics_jitter_add(j, k);
    free(k);
    return s;
}

double ins_metrics_jitter_mean(const ins_metrics_jitter *j)
{
    return j->count ? j->sum / (double)j->count : NAN;
}

void ins_metrics_jitter_free(ins_metrics_jitter *j)
{
    free(j->prev);
    memset(j, 0, sizeof *j);
}
