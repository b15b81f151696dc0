/* Skin-weight agreement: does the learned LBS network pick the same dominant bone as the
 * dataset's skinning? Argmax rather than a weight distance, since weights of bones that
 * move together are interchangeable and only the dominant one shows in the motion. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "ins_metrics.h"

static int argmax_f(const float *w, int J)
{
    int b = 0;
    for (int j = 1; j < J; j++)
        if (w[j] > w[b]) b = j;
    return b;
}

static int argmax_r(const ins_real *w, int J)
{
    int b = 0;
    for (int j = 1; j < J; j++)
        if (w[j] > w[b]) b = j;
    return b;
}

double ins_metrics_skin_agreement(const float *truth, const ins_real *learned, size_t n, int J)
{
    if (n == 0) return NAN;
    size_t same = 0;
    for (size_t i = 0; i < n; i++)
        same += argmax_f(truth + i * (size_t)J, J) == argmax_r(learned + i * (size_t)J, J);
    return (double)same / (double)n;
}

ins_status ins_metrics_model_skin_agreement(double *agreement, const ins_model *m,
                                            const ins_dataset *d)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/rest/skin.safetensors", ins_dataset_dir(d));
    *agreement = NAN;
    if (access(path, F_OK) != 0) return INS_OK;
    float *rest = NULL, *w = NULL;
    int n = 0, J = ins_dataset_num_bones(d);
    ins_status s = ins_dataset_rest_skin(d, &rest, &w, &n);
    if (s) return s;
    if (ins_model_config(m)->n_bones != J)
        s = ins_fail(INS_ERR_MISMATCH, "the model has %d bones, the dataset %d", ins_model_config(m)->n_bones, J);
    ins_real *x = malloc(sizeof(ins_real) * 3 * (size_t)(n ? n : 1));
    ins_real *lw = malloc(sizeof(ins_real) * (size_t)(n ? n : 1) * (size_t)J);
    if (!s && (!x || !lw)) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    for (size_t i = 0; !s && i < 3 * (size_t)n; i++) x[i] = rest[i];
    /* The rest mesh is in the rest pose, where the model's canonical space is defined. */
    if (!s) s = ins_skin_weights(m, NULL, x, n, lw);
    if (!s) *agreement = ins_metrics_skin_agreement(w, lw, (size_t)n, J);
    free(rest), free(w), free(x), free(lw);
    return s;
}
