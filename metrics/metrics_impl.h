/* ins_metrics internals: the method struct shared by method.c, corr.c and eval.c. */
#ifndef INS_METRICS_IMPL_H
#define INS_METRICS_IMPL_H

#include "ins_metrics.h"

struct ins_metrics_method {
    ins_metrics_method_kind kind;
    const ins_model *m;      /* borrowed; NULL for LBS */
    int res;                 /* mesh resolution; 0: no meshes */
    float clo[3], chi[3];    /* canonical box */
    int J;
    /* INS: the canonical mesh; LBS: the rest mesh and its weights [V, J] */
    float *cpos, *weights;
    uint32_t *cfaces;
    size_t cv, cf;
    double extract_seconds;
};

/* The dataset's pose of a frame, prepared for model m. */
ins_status ins_metrics_pose(ins_pose *pose, const ins_model *m, const ins_dataset *d, int frame);
/* out [V, 3] = LBS of rest points p [V, 3] by weights w [V, J] and bones [J, 3, 4]. */
void ins_metrics_lbs_pose(float *out, const float *p, const float *w, size_t V, const float *bones,
                          int J);
double ins_metrics_now(void);

#include <math.h>
/* |a - b| of two points [3], in double. */
static inline double ins_metrics_dist3(const float *a, const float *b)
{
    double d = 0;
    for (int k = 0; k < 3; k++) d += ((double)a[k] - b[k]) * ((double)a[k] - b[k]);
    return sqrt(d);
}

#endif
