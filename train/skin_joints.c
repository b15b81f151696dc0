/* Which joints of a dataset's skeleton the learned skinning uses (ins_model_create_skin):
 * `ins train --skin-joints` and `--drop-joints`, and the `auto` rule (docs/DESIGN.md,
 * "Skinning joints"). */
#include "ins_train.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int joint_named(const ins_dataset *d, const char *name, size_t len)
{
    for (int j = 0; j < ins_dataset_num_bones(d); j++) {
        const char *n = ins_dataset_joint_name(d, j);
        if (n && strlen(n) == len && strncmp(n, name, len) == 0) return j;
    }
    return -1;
}

/* Marks (keep[j] = value) the joints a comma-separated list names. */
static ins_status mark_names(const ins_dataset *d, const char *list, const char *option, unsigned char *keep,
                             unsigned char value)
{
    const char *p = list;
    for (;;) {
        const char *end = strchr(p, ',');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        if (len == 0) return ins_fail(INS_ERR_INVALID, "%s has an empty joint name in '%s'", option, list);
        int j = joint_named(d, p, len);
        if (j < 0)
            return ins_fail(INS_ERR_INVALID, "%s: '%.*s' is not a joint of the dataset's skeleton", option,
                            (int)len, p);
        keep[j] = value;
        if (!end) return INS_OK;
        p = end + 1;
    }
}

/* keep[j] = 0 for the joints no vertex of rest/skin.safetensors gives weight, roots aside;
 * without that file, for those dataset.json's skeleton lists as "weightless" (the source's
 * skin said so); *dropped: how many. Nothing when neither says anything. */
static ins_status drop_weightless(const ins_dataset *d, unsigned char *keep, int *dropped)
{
    *dropped = 0;
    char path[4096];
    snprintf(path, sizeof path, "%s/rest/skin.safetensors", ins_dataset_dir(d));
    if (access(path, F_OK) != 0) {
        for (int j = 0; j < ins_dataset_num_bones(d); j++)
            if (ins_dataset_joint_weightless(d, j) && ins_dataset_parents(d)[j] >= 0 && keep[j]) {
                keep[j] = 0;
                (*dropped)++;
            }
        return INS_OK;
    }
    float *points, *weights;
    int n, J = ins_dataset_num_bones(d);
    ins_status s = ins_dataset_rest_skin(d, &points, &weights, &n);
    if (s) return s;
    const int *parents = ins_dataset_parents(d);
    for (int j = 0; j < J; j++) {
        int carries = 0;
        for (int v = 0; v < n && !carries; v++) carries = weights[(size_t)v * J + j] > 0;
        if (!carries && parents[j] >= 0 && keep[j]) {
            keep[j] = 0;
            (*dropped)++;
        }
    }
    free(points);
    free(weights);
    return INS_OK;
}

ins_status ins_dataset_skin_joints(const ins_dataset *d, const char *spec, const char *drop, int *skin,
                                   int *n_skin)
{
    int J = ins_dataset_num_bones(d), dropped = 0;
    const int *parents = ins_dataset_parents(d);
    unsigned char keep[INS_MAX_BONES];
    *n_skin = 0;
    ins_status s = INS_OK;
    int all = !spec || !strcmp(spec, "all") || !strcmp(spec, "auto");
    memset(keep, all, sizeof keep);
    if (spec && !strcmp(spec, "auto")) s = drop_weightless(d, keep, &dropped);
    else if (!all) s = mark_names(d, spec, "--skin-joints", keep, 1);
    if (!s && drop) s = mark_names(d, drop, "--drop-joints", keep, 0);
    if (s) return s;
    for (int j = 0; j < J; j++)
        if (keep[j]) skin[(*n_skin)++] = j;
    if (*n_skin == 0) return ins_fail(INS_ERR_INVALID, "--skin-joints and --drop-joints leave no skinning joint");
    for (int j = 0; j < J; j++)
        if (!keep[j] && parents[j] < 0)
            return ins_fail(INS_ERR_INVALID, "joint '%s' is a root of the skeleton and must stay a skinning joint "
                            "(a joint left out moves with its nearest skinning ancestor)",
                            ins_dataset_joint_name(d, j));
    return INS_OK;
}
