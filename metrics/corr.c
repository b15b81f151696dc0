/* Correspondence error, one definition for every method (ins_metrics.h): a material
 * point's identity is the canonical coordinate the method gives it at frame 0, and the
 * method places it in frame t through its own frame-t surface. INS and the per-frame
 * methods thus differ only in how they make M_t, which is what is being compared. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ins_baseline.h"
#include "metrics_impl.h"

ins_status ins_metrics_corr_identity(float *identity, unsigned char *found, const ins_metrics_method *me,
                                     const ins_dataset *d, const ins_metrics_follow *f)
{
    if (me->kind == INS_METRICS_METHOD_LBS) {
        /* The rest vertex is the skinned mesh's own canonical coordinate of vertex i. */
        for (size_t i = 0; i < f->n; i++) {
            found[i] = f->index[i] < me->cv;
            for (int a = 0; a < 3; a++) identity[3 * i + a] = found[i] ? me->cpos[3 * f->index[i] + a] : 0;
        }
        return INS_OK;
    }
    ins_pose pose;
    ins_status s = ins_metrics_pose(&pose, me->m, d, 0);
    if (s) return s;
    s = ins_baseline_canonical(me->m, &pose, f->reference, f->n, identity, found);
    ins_pose_free(&pose);
    return s;
}

ins_status ins_metrics_corr_frame(ins_metrics_corr *acc, double *frame_error, const ins_metrics_frame_mesh *fm,
                                  const float *identity, const unsigned char *found, const float *truth, size_t n)
{
    if (frame_error) *frame_error = NAN;
    if (fm->num_faces == 0) { /* no surface to place anything on */
        acc->unplaced += (long)n;
        return INS_OK;
    }
    float *x = malloc(sizeof(float) * 3 * (n ? n : 1));
    if (!x) return ins_fail(INS_ERR_NOMEM, "out of memory");
    ins_status s = ins_metrics_closest_values(x, fm->canonical, fm->posed, fm->num_vertices, fm->faces, fm->num_faces,
                                              identity, n);
    double sum = 0;
    long placed = 0;
    for (size_t i = 0; !s && i < n; i++) {
        if (!found[i]) continue;
        sum += ins_metrics_dist3(x + 3 * i, truth + 3 * i);
        placed++;
    }
    if (!s) {
        acc->sum += sum, acc->placed += placed, acc->unplaced += (long)n - placed;
        if (frame_error && placed) *frame_error = sum / (double)placed;
    }
    free(x);
    return s;
}

double ins_metrics_corr_mean(const ins_metrics_corr *acc)
{
    return acc->placed ? acc->sum / (double)acc->placed : NAN;
}
