/* Frame lists as users write them: "0-7,12,20-30". */
#include "ins_train.h"

#include <stdlib.h>
#include <string.h>

ins_status ins_frames_parse(const char *list, int n_frames, int **out, int *count)
{
    *out = NULL;
    *count = 0;
    unsigned char *mark = calloc(n_frames > 0 ? n_frames : 1, 1);
    if (!mark) return ins_fail(INS_ERR_NOMEM, "out of memory");
    const char *p = list;
    ins_status s = INS_OK;
    while (!s && *p) {
        char *end;
        long a = strtol(p, &end, 10), b = a;
        if (end == p || a < 0) s = ins_fail(INS_ERR_INVALID, "bad frame list '%s' (expected e.g. 0-7,12)", list);
        else if (*end == '-') {
            p = end + 1;
            b = strtol(p, &end, 10);
            if (end == p || b < a) s = ins_fail(INS_ERR_INVALID, "bad frame range in '%s'", list);
        }
        if (!s && (a >= n_frames || b >= n_frames))
            s = ins_fail(INS_ERR_INVALID, "frame %ld is past the last frame (%d)", b, n_frames - 1);
        for (long f = a; !s && f <= b; f++) mark[f] = 1;
        if (!s && *end == ',' && end[1]) end++;
        else if (!s && *end) s = ins_fail(INS_ERR_INVALID, "bad frame list '%s' (expected e.g. 0-7,12)", list);
        p = end;
    }
    int n = 0;
    for (int f = 0; f < n_frames; f++) n += mark[f];
    if (!s && n == 0) s = ins_fail(INS_ERR_INVALID, "the frame list '%s' names no frame", list);
    int *v = s ? NULL : malloc(sizeof(int) * n);
    if (!s && !v) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    for (int f = 0, k = 0; !s && f < n_frames; f++)
        if (mark[f]) v[k++] = f;
    free(mark);
    if (s) return s;
    *out = v;
    *count = n;
    return INS_OK;
}
