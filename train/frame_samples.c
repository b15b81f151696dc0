/* Per-frame sample points: read the frame's mesh, take the cached samples when they match
 * it, else sample and cache them (sample/), and keep them in memory. */
#include "frame_samples.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ins_io.h"
#include "ins_sample.h"

typedef struct {
    ins_sample_set set;
    float *labels; /* as the trainer wants them */
    int loaded;
} frame_entry;

struct ins_frame_samples {
    const ins_dataset *d;
    ins_sample_options opts;
    int progress;
    frame_entry *frames;
    ins_open_mesh_fn on_open;
    void *on_open_ctx;
    int open_frames, first_open;
    ins_sample_mesh_report first_report;
};

ins_status ins_frame_samples_open(ins_frame_samples **out, const ins_dataset *d, uint64_t seed,
                                  size_t points, int progress)
{
    *out = NULL;
    ins_frame_samples *fs = calloc(1, sizeof *fs);
    if (!fs || !(fs->frames = calloc(ins_dataset_num_frames(d), sizeof *fs->frames))) {
        free(fs);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    fs->d = d;
    fs->opts.seed = seed;
    fs->opts.num_points = points;
    fs->progress = progress;
    fs->first_open = -1;
    *out = fs;
    return INS_OK;
}

static ins_status load(ins_frame_samples *fs, int frame)
{
    frame_entry *e = &fs->frames[frame];
    if (e->loaded) return INS_OK;
    char mesh_path[4096], cache_path[4096];
    ins_dataset_frame_path(fs->d, frame, mesh_path, sizeof mesh_path);
    if (ins_sample_cache_path(cache_path, sizeof cache_path, ins_dataset_dir(fs->d), fs->opts.seed, (size_t)frame))
        return ins_fail(INS_ERR_INVALID, "dataset path too long: %s", ins_dataset_dir(fs->d));
    ins_io_mesh mesh = {0};
    if (ins_io_mesh_read(mesh_path, &mesh))
        return ins_fail(INS_ERR_IO, "frame %d: %s", frame, ins_io_last_error());
    int regenerated = 0;
    ins_sample_mesh_report report;
    ins_sample_status ss = ins_sample_cache_frame(&e->set, cache_path, mesh_path, mesh.positions,
                                                  mesh.num_vertices, mesh.faces, mesh.num_faces,
                                                  &fs->opts, &regenerated, &report);
    ins_io_mesh_free(&mesh);
    if (ss == INS_SAMPLE_STATUS_NO_MEMORY) return ins_fail(INS_ERR_NOMEM, "out of memory sampling frame %d", frame);
    if (ss == INS_SAMPLE_STATUS_IO_ERROR) return ins_fail(INS_ERR_IO, "frame %d: %s", frame, ins_sample_last_error());
    if (ss) return ins_fail(INS_ERR_INVALID, "%s: %s", mesh_path, ins_sample_last_error());
    e->labels = malloc(sizeof(float) * (e->set.num_points ? e->set.num_points : 1));
    if (!e->labels) return ins_fail(INS_ERR_NOMEM, "out of memory");
    for (size_t i = 0; i < e->set.num_points; i++) e->labels[i] = e->set.labels[i] ? 1.0f : 0.0f;
    e->loaded = 1;
    if (!report.watertight && fs->open_frames++ == 0) {
        fs->first_open = frame;
        fs->first_report = report;
        if (fs->on_open) fs->on_open(fs->on_open_ctx, frame, mesh_path, &report);
    }
    if (fs->progress && regenerated) fprintf(stderr, "  sampled frame %d (%zu points)\n", frame, e->set.num_points);
    return INS_OK;
}

ins_status ins_frame_samples_get(void *ctx, int frame, const float **points,
                                 const float **labels, int *n, int *n_surface)
{
    ins_frame_samples *fs = ctx;
    ins_status s = load(fs, frame);
    if (s) return s;
    *points = fs->frames[frame].set.points;
    *labels = fs->frames[frame].labels;
    *n = (int)fs->frames[frame].set.num_points;
    *n_surface = (int)fs->frames[frame].set.num_surface;
    return INS_OK;
}

ins_status ins_frame_samples_set(ins_frame_samples *fs, int frame, const float **points,
                                 const unsigned char **labels, const unsigned char **kinds,
                                 size_t *n)
{
    ins_status s = load(fs, frame);
    if (s) return s;
    const ins_sample_set *set = &fs->frames[frame].set;
    *points = set->points, *labels = set->labels, *kinds = set->kinds, *n = set->num_points;
    return INS_OK;
}

ins_status ins_frame_samples_prepare(ins_frame_samples *fs, const int *frames, int n)
{
    const ins_comm *c = ins_get_comm();
    if (c->size < 2) return INS_OK;
    if (!frames) n = ins_dataset_num_frames(fs->d);
    for (int i = c->rank; i < n; i += c->size) {
        ins_status s = load(fs, frames ? frames[i] : i);
        if (s) return s; /* the job ends on it: the others wait in the barrier below */
    }
    ins_comm_barrier();
    return INS_OK;
}

void ins_frame_samples_on_open_mesh(ins_frame_samples *fs, ins_open_mesh_fn fn, void *ctx)
{
    fs->on_open = fn;
    fs->on_open_ctx = ctx;
}

int ins_frame_samples_open_meshes(const ins_frame_samples *fs, int *first,
                                  ins_sample_mesh_report *report)
{
    if (first) *first = fs->first_open;
    if (report) {
        if (fs->open_frames) *report = fs->first_report;
        else memset(report, 0, sizeof *report);
    }
    return fs->open_frames;
}

void ins_frame_samples_free(ins_frame_samples *fs)
{
    if (!fs) return;
    for (int f = 0; f < ins_dataset_num_frames(fs->d); f++) {
        ins_sample_set_free(&fs->frames[f].set);
        free(fs->frames[f].labels);
    }
    free(fs->frames);
    free(fs);
}
