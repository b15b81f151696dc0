/* Each frame's training points (SPEC 4), made by sample/ from the frame's mesh and cached
 * in the dataset's cache/ directory, kept in memory once loaded. */
#ifndef INS_FRAME_SAMPLES_H
#define INS_FRAME_SAMPLES_H

#include "ins_sample.h"
#include "ins_train.h"

typedef struct ins_frame_samples ins_frame_samples;

/* Called once per ins_frame_samples, for the first frame loaded whose mesh is not
 * watertight but was accepted (its holes under INS_SAMPLE_MAX_HOLE_FRACTION): labelled by
 * winding number. The caller decides what to print; this library prints no warning. */
typedef void (*ins_open_mesh_fn)(void *ctx, int frame, const char *mesh_path,
                                 const ins_sample_mesh_report *report);

/* seed: the sampling seed (training uses a fixed one so caches are shared between runs;
 * evaluation another, for fresh points). points: per frame, 0 for the default 200000.
 * progress: one line per frame sampled, on standard error. */
ins_status ins_frame_samples_open(ins_frame_samples **out, const ins_dataset *d, uint64_t seed,
                                  size_t points, int progress);
/* An ins_samples_fn: ctx is the ins_frame_samples. */
ins_status ins_frame_samples_get(void *ctx, int frame, const float **points,
                                 const float **labels, int *n, int *n_surface);
/* The whole set of a frame (labels as 0/1 bytes, kinds surface/uniform), loading it. */
ins_status ins_frame_samples_set(ins_frame_samples *fs, int frame, const float **points,
                                 const unsigned char **labels, const unsigned char **kinds,
                                 size_t *n);
/* Makes sure every one of the frames (n of them; NULL: all) has its cache file, the work
 * split over the ranks of the job (ins_get_comm): frame i of the list is sampled by rank
 * i % size, which writes its cache (atomically) and keeps it loaded; then every rank waits
 * for all (a collective), so that no two ranks ever write one cache file and the others
 * read them as made. With one rank it does nothing (frames load as training draws them). */
ins_status ins_frame_samples_prepare(ins_frame_samples *fs, const int *frames, int n);
/* Sets the callback for the first open frame (NULL: none, the default). */
void ins_frame_samples_on_open_mesh(ins_frame_samples *fs, ins_open_mesh_fn fn, void *ctx);
/* How many of the frames loaded so far have a mesh that is not watertight; *first (may be
 * NULL) gets the first of them in loading order (-1 when none) and *report (may be NULL)
 * its mesh's report. */
int ins_frame_samples_open_meshes(const ins_frame_samples *fs, int *first,
                                  ins_sample_mesh_report *report);
void ins_frame_samples_free(ins_frame_samples *fs);

#endif
