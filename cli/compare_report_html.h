/* ins compare's report.html: report.md as HTML, and a side-by-side three.js player of the
 * ground truth and each method over the compared frames (tools/viewer/compare.html).
 *
 * The player's files are written frame by frame, by whoever computes the frame
 * (compare_player_frame, from the per-frame callback), into OUT/player/COLUMN/FRAME.glb;
 * compare_player_finish then lists what is on disk, so it does not matter which process
 * wrote which frame. */
#ifndef INS_COMPARE_REPORT_HTML_H
#define INS_COMPARE_REPORT_HTML_H

#include <stddef.h>
#include <stdint.h>

#include "ins.h"

typedef struct compare_player compare_player;

/* A player in folder out_dir (the output being built): makes out_dir/player/ and one folder
 * per column (column 0 the ground truth, column 1 + i method i, named method_names[i]),
 * over dataset frames [nf] (copied) shown at fps (0: 10). Folders that already exist are
 * fine (every process may make the player). */
ins_status compare_player_create(compare_player **out, const char *out_dir, const char *const *method_names, int nm,
                                 const int *frames, int nf, double fps);
void compare_player_free(compare_player *p);

/* One column's mesh of a dataset frame into its file (Draco glb with vertex colours):
 * positions [V, 3], colors [V, 3] linear RGB, faces [F, 3]; V, F >= 1. */
ins_status compare_player_frame(const compare_player *p, int column, int frame, const float *positions,
                                const float *colors, size_t num_vertices, const uint32_t *faces, size_t num_faces);

/* After every frame is written: copies three.js from three_dir into out_dir/three/ and
 * lists the frames' files for the page (a frame without a file shows nothing in its
 * column: the method found no surface). *bytes = the player's size on disk (its meshes and
 * three/). */
ins_status compare_player_finish(compare_player *p, const char *three_dir, uint64_t *bytes);

/* The list (frames, fps, columns with their names and files, null where none) as JSON
 * text safe inside a <script> ('/' escaped, so no "</script>"), or NULL before
 * compare_player_finish or out of memory. Free with free(). */
char *compare_player_manifest_json(const compare_player *p);

/* report.html at path (atomically): report_md (report.md's text) as HTML (cmark-gfm, with
 * tables), under the player when p is not NULL (finished), alone otherwise. */
ins_status compare_report_html_write(const char *path, const char *report_md, const compare_player *p);

#endif
