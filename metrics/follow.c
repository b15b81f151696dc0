/* The ground-truth vertices correspondence and jitter follow: a fixed subsample, so every
 * method is scored on the same material points and the cost stays bounded. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ins_io.h"
#include "ins_metrics.h"

static ins_status read_frame(ins_io_mesh *mesh, const ins_dataset *d, int frame)
{
    char path[4200];
    ins_dataset_frame_path(d, frame, path, sizeof path);
    if (ins_io_mesh_read(path, mesh)) return ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    return INS_OK;
}

ins_status ins_metrics_follow_init(ins_metrics_follow *f, const ins_dataset *d)
{
    memset(f, 0, sizeof *f);
    if (!ins_dataset_has_correspondence(d))
        return ins_fail(INS_ERR_INVALID, "%s is not in correspondence (every frame the same vertices)", ins_dataset_dir(d));
    ins_io_mesh ref = {0};
    ins_status s = read_frame(&ref, d, 0);
    if (s) return s;
    size_t V = ref.num_vertices, n = V < INS_METRICS_FOLLOW ? V : INS_METRICS_FOLLOW, stride = n ? V / n : 1;
    f->index = malloc(sizeof(size_t) * (n ? n : 1));
    f->reference = malloc(sizeof(float) * 3 * (n ? n : 1));
    if (!f->index || !f->reference) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    for (size_t i = 0; !s && i < n; i++) {
        f->index[i] = i * stride;
        memcpy(f->reference + 3 * i, ref.positions + 3 * f->index[i], sizeof(float) * 3);
    }
    f->n = n, f->frame_vertices = V;
    ins_io_mesh_free(&ref);
    if (s) ins_metrics_follow_free(f);
    return s;
}

ins_status ins_metrics_follow_frame(const ins_metrics_follow *f, const ins_dataset *d, int frame, float *positions)
{
    ins_io_mesh m = {0};
    ins_status s = read_frame(&m, d, frame);
    if (s) return s;
    if (m.num_vertices != f->frame_vertices)
        s = ins_fail(INS_ERR_MISMATCH, "frame %d has %zu vertices, frame 0 %zu: not in correspondence", frame,
                     m.num_vertices, f->frame_vertices);
    for (size_t i = 0; !s && i < f->n; i++) memcpy(positions + 3 * i, m.positions + 3 * f->index[i], sizeof(float) * 3);
    ins_io_mesh_free(&m);
    return s;
}

void ins_metrics_follow_free(ins_metrics_follow *f)
{
    free(f->index), free(f->reference);
    memset(f, 0, sizeof *f);
}
