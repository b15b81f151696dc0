/* ins_texprop: the canonical mesh, extracted once, moved into every frame by the repose pass
 * (SPEC 1) with its UVs and texture kept (SPEC 7, texture propagation), and streamed frame
 * by frame to a file format (anim-glb, glb-seq, vat, ply). See README.md here.
 *
 * Conventions: arrays row-major, shapes written [N, 3]; bone transforms are [J, 3, 4] rows
 * of [R | t] mapping the rest pose to the frame, as in libins/ins.h and io/ins_io.h.
 *
 * Errors, two tiers: NULL where a pointer is required aborts (assert); anything a user can
 * cause (an unknown motion, NaN in a pose, a file that cannot be written) returns an
 * ins_status with a one-line message in ins_last_error(). Nothing here calls exit().
 *
 * Ownership: *_create / *_open allocate; the matching *_free releases everything (NULL is
 * a no-op). Inputs are copied or only read during the call, never kept, unless said.
 *
 * Threads: one object is used by one thread at a time; the repose inside uses libins'
 * parallel tiles (ins_set_threads), and the normals pass is parallel over vertices with a
 * result that does not depend on the thread count.
 */
#ifndef INS_TEXPROP_H
#define INS_TEXPROP_H

#include <stddef.h>
#include <stdint.h>

#include "ins.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- reposing one mesh ----------------------------------------------------------------- */

typedef struct ins_texprop ins_texprop;

/* A reposer for one canonical mesh under model m: positions [V, 3] (finite, else
 * INS_ERR_INVALID), faces [F, 3] (indices < V, else INS_ERR_INVALID), both copied. The
 * model is borrowed: it must outlive the reposer. V >= 1, F >= 1. */
ins_status ins_texprop_create(ins_texprop **out, const ins_model *m, const float *positions,
                              size_t num_vertices, const uint32_t *faces, size_t num_faces);
void ins_texprop_free(ins_texprop *t);

size_t ins_texprop_num_vertices(const ins_texprop *t);

/* Moves every canonical vertex into the frame given by bones [J, 3, 4] (J = the model's
 * bones): positions [V, 3] and, unless NULL, area-weighted unit vertex normals [V, 3], both
 * overwritten. The repose pass is closed form (no root finding), so a vertex can only fail
 * by coming out non-finite (a PIN overflowing far outside its training range); such a
 * vertex keeps its position from the last frame it succeeded in (its canonical position
 * before any), and is counted in *failed (may be NULL). A pose with NaN/Inf or a non-rigid
 * rotation gives INS_ERR_INVALID and leaves the outputs unspecified. The normals are those
 * of ins_io_mesh_normals (area-weighted, (0, 0, 1) where no face of non-zero area meets),
 * computed per vertex in parallel. */
ins_status ins_texprop_frame(ins_texprop *t, const float *bones, float *positions, float *normals,
                             size_t *failed);
/* Sets every vertex's last good position (what a failed vertex keeps) to positions [V, 3]:
 * a frame-parallel export gives each rank the frame before the one it reposes. */
void ins_texprop_set_last(ins_texprop *t, const float *positions);

/* ---- where the bones of each frame come from ------------------------------------------- */

typedef struct ins_texprop_motion ins_texprop_motion;

/* All zero means defaults (num_frames: the motion's own length, or 120 for a procedural
 * motion; fps: the motion's own). */
typedef struct ins_texprop_motion_options {
    const char *data_dir; /* a dataset (docs/DATASET.md), or NULL */
    int num_frames;       /* frames wanted, 0: default */
    uint64_t seed;        /* the random motion's seed */
} ins_texprop_motion_options;

/* The bones of every frame of `spec` for model m's skeleton (the rest joints and parents
 * stored in its checkpoint). The rule, also in `ins export --help`:
 *  - "data": the dataset's poses.safetensors (needs data_dir), its first num_frames frames
 *    (all by default), at its fps.
 *  - "walk", "squat", "arms", "twist", "kick", "random": a procedural motion (synth) of the
 *    CMU skeleton; joint names come from data_dir's dataset.json when given, else the
 *    model's skeleton must be the built-in character's (31 joints, its parents).
 *  - FILE.bvh: retargeted by joint name as `ins synth` does (names as above).
 *  - anim:NAME_OR_INDEX: an animation of the glTF character the dataset was made from
 *    (data_dir's dataset.json source.character, a .glb path), sampled at num_frames.
 * The skeleton (joint count, parents) must equal the model's: INS_ERR_MISMATCH otherwise.
 * Frames are computed on request, so only the motion's joint transforms are held. */
ins_status ins_texprop_motion_open(ins_texprop_motion **out, const ins_model *m, const char *spec,
                                   const ins_texprop_motion_options *opt);
void ins_texprop_motion_free(ins_texprop_motion *mo);
int ins_texprop_motion_num_frames(const ins_texprop_motion *mo);
double ins_texprop_motion_fps(const ins_texprop_motion *mo); /* 0 when unknown */
int ins_texprop_motion_num_bones(const ins_texprop_motion *mo);
/* Joint j's name in the motion's skeleton (the dataset's or the retargeting skeleton's), or
 * NULL where the motion has none. */
const char *ins_texprop_motion_joint_name(const ins_texprop_motion *mo, int j);
/* bones [J, 3, 4] (overwritten) of frame 0 <= frame < num_frames (contract). A non-finite
 * transform gives INS_ERR_INVALID naming the frame and bone. */
ins_status ins_texprop_motion_bones(const ins_texprop_motion *mo, int frame, float *bones);

/* ---- export: every frame to a file format ---------------------------------------------- */

typedef enum ins_texprop_format {
    INS_TEXPROP_FORMAT_ANIM_GLB = 0, /* one .glb: a morph target per frame, weights animated */
    INS_TEXPROP_FORMAT_GLB_SEQ,      /* folder of frame_000000.glb ... (optionally Draco) */
    INS_TEXPROP_FORMAT_VAT,          /* folder: positions.exr, normals.exr, vat.glb */
    INS_TEXPROP_FORMAT_PLY,          /* folder of frame_000000.ply ... */
    INS_TEXPROP_FORMAT_COUNT
} ins_texprop_format;

/* "anim-glb", "glb-seq", "vat", "ply"; INS_ERR_INVALID otherwise. */
ins_status ins_texprop_format_parse(const char *name, ins_texprop_format *out);
const char *ins_texprop_format_name(ins_texprop_format f);
/* 1 when the format writes a folder, 0 for a single file. */
int ins_texprop_format_is_folder(ins_texprop_format f);

/* Draco quantisation of glb-seq --draco (see README.md for why). */
#define INS_TEXPROP_DRACO_POSITION_BITS 14
#define INS_TEXPROP_DRACO_NORMAL_BITS 10

/* The canonical mesh as exported. uvs and texture are optional (NULL). */
typedef struct ins_texprop_canonical {
    const float *positions;     /* [V, 3] */
    const float *uvs;           /* [V, 2] glTF convention (v down), or NULL */
    const uint32_t *faces;      /* [F, 3] */
    size_t num_vertices, num_faces;
    const uint8_t *texture_png; /* encoded PNG base colour, or NULL */
    size_t texture_png_size;
} ins_texprop_canonical;

typedef struct ins_texprop_export_options { /* all zero: defaults */
    ins_texprop_format format;
    int draco;           /* glb-seq only: KHR_draco_mesh_compression */
    float fps;           /* playback rate; 0: the motion's, else 30 */
    int linear;          /* anim-glb: LINEAR weights interpolation instead of STEP */
    int embed_texture;   /* glb-seq: the texture in every frame, not once in texture.png */
    /* Not NULL: also write the browser viewer (ins_texprop_viewer_write) with three.js
     * from this folder: beside the .glb (anim-glb) or in the folder (glb-seq, vat); not
     * for ply (INS_ERR_INVALID). */
    const char *viewer_three_dir;
    /* Called after each frame is written (may be NULL). */
    void (*progress)(void *ctx, int done, int total);
    void *progress_ctx;
} ins_texprop_export_options;

typedef struct ins_texprop_export_report {
    int frames;
    size_t vertices;
    double seconds;          /* wall time of repose + write, all frames */
    double repose_seconds;   /* of which the repose and normals */
    uint64_t bytes;          /* size of the export (the viewer not counted) */
    uint64_t viewer_bytes;   /* size of the viewer and its copy of three.js, or 0 */
    size_t failed_vertices;  /* summed over frames (see ins_texprop_frame) */
    int failed_frames;       /* frames with at least one failed vertex */
} ins_texprop_export_report;

/* Writes every frame of `motion` (its bones through model m) to `path` in opt->format:
 *  - anim-glb: one .glb (ins_io_anim_glb_*): the clip lasts frames / fps, the default
 *    pose is frame 0;
 *  - glb-seq: frame_000000.glb ... (Draco with opt->draco), each frame's image the URI
 *    texture.png written once beside them (unless opt->embed_texture), and sequence.json
 *    {"format": "glb-seq", "frames", "fps", "texture": "texture.png" or null, "draco",
 *    "files": [...]};
 *  - vat: positions.exr, normals.exr (channels R, G, B = x, y, z, in the 2-D layout of
 *    ins_io_vat_layout_make: INS_ERR_INVALID before any frame when it does not fit) and
 *    vat.glb (ins_io_vat_glb_write);
 *  - ply: frame_000000.ply ...
 * texprop/README.md describes each format's files.
 * Atomic: a single file through a temporary file and rename; a folder is built in
 * PATH.tmp-XXXXXX beside it and renamed to PATH at the end, replacing an earlier export
 * there (a folder holding only files this function writes) and refusing anything else
 * (INS_ERR_INVALID). Interrupted or failed, it leaves PATH as it was. Memory holds one
 * frame, except vat, whose two images hold [frames, V, 3] floats each. */
ins_status ins_texprop_export(const char *path, const ins_model *m, const ins_texprop_canonical *mesh,
                              const ins_texprop_motion *motion, const ins_texprop_export_options *opt,
                              ins_texprop_export_report *report);

/* ---- the learned character as a skinned rig (rig.c) ------------------------------------ */

/* Skin weights for a rig: the learned LBS network's w(q) at q = H_c^-1(x_c; z_rest), the
 * rest pose's code (the pose the canonical mesh is in; DESIGN.md "rig-glb"), the 4 largest
 * per vertex, renormalised to sum 1 (in float, as the file stores them). joints [V, 4],
 * weights [V, 4], overwritten; slots are sorted by weight, largest first. */
ins_status ins_texprop_rig_weights(const ins_model *m, const float *positions, size_t num_vertices,
                                   uint8_t *joints, float *weights);

/* What the rig of a model does to canonical positions [V, 3] under bones [J, 3, 4]: linear
 * blend skinning with 4 weights per vertex, of positions plus deltas [V, 3] (bind-pose
 * morph offsets, or NULL), into out [V, 3] (computed in double). */
void ins_texprop_rig_skin(float *out, const float *positions, const float *deltas, const uint8_t *joints,
                          const float *weights, size_t num_vertices, const float *bones);

typedef struct ins_texprop_rig_options { /* all zero: defaults */
    float fps;               /* 0: the motion's, else 30 */
    int max_targets;         /* correctives: at most this many morph targets; 0: none */
    double target_bound;     /* the RMS vertex error (model units) the targets must reach on
                                the fit poses; the fewest targets that do are kept; 0: 5e-4 */
    /* Poses the skin weights and correctives are fitted on besides the exported motion's
     * (training and random poses), and held-out poses the errors are also measured on;
     * NULL: none. */
    const ins_texprop_motion *const *fit;
    int num_fit;
    const ins_texprop_motion *unseen;
    int max_fit_poses;       /* the fit set is subsampled evenly to at most this; 0: 256 */
    int plain_weights;       /* nonzero: the top-4 weights only renormalised, not fitted */
    const char *viewer_three_dir; /* not NULL: also the viewer beside the .glb */
    void (*progress)(void *ctx, int done, int total);
    void *progress_ctx;
} ins_texprop_rig_options;

/* Per-frame vertex distance between the rig and the INS repose (model units). */
typedef struct ins_texprop_rig_errors {
    int frames;
    double *mean, *max;           /* [frames] the rig's skinning alone */
    double *mean_corr, *max_corr; /* [frames] with the correctives (NULL without) */
} ins_texprop_rig_errors;

typedef struct ins_texprop_rig_report {
    int frames;                 /* exported (0 without a motion) */
    size_t vertices;
    int joints;
    int targets;                /* correctives kept */
    int fit_poses;              /* poses they were fitted on */
    double fit_rms, fit_rms_corr; /* RMS bind-space residual over the fit poses, without/with */
    double seconds;
    uint64_t bytes, viewer_bytes;
    ins_texprop_rig_errors motion; /* on the exported frames */
    ins_texprop_rig_errors unseen; /* on opt->unseen's frames (0 frames without) */
} ins_texprop_rig_report;

void ins_texprop_rig_report_free(ins_texprop_rig_report *r);

/* Writes the canonical mesh as a skinned glTF rig to the .glb `path` (ins_io_rig_glb_write):
 * joints the model's rest skeleton, named from `motion` when it has names, skin weights
 * per vertex the 4 of the network's 8 largest, and their weights (least squares, sum 1,
 * >= 0), whose 4-joint skinning best reproduces the full network's over up to 64 of the
 * motion's frames and 64 of the fit poses (unless opt->plain_weights or there are no
 * poses: then ins_texprop_rig_weights'), and with a motion (may be NULL) its frames as joint rotations
 * (and the root's translation, and any joint's whose offset changes) plus the correctives'
 * per-frame weights. Correctives (opt->max_targets > 0): bind-space residuals of the INS
 * repose minus the rig's skinning over the fit poses, their leading principal directions
 * (uncentred) as morph targets; a frame's weights are its residual's projection on them.
 * Atomic. report (may be NULL) gets the errors; free it with ins_texprop_rig_report_free. */
ins_status ins_texprop_rig_export(const char *path, const ins_model *m, const ins_texprop_canonical *mesh,
                                  const ins_texprop_motion *motion, const ins_texprop_rig_options *opt,
                                  ins_texprop_rig_report *report);

/* ---- the browser viewer --------------------------------------------------------------- */

/* Writes viewer.html beside `glb_path` and copies the three.js modules it imports (with
 * the Draco decoder) from three_dir (the npm package's folder) into three/ beside it,
 * each file atomically. glb_path names what the page plays: an animated .glb (its first
 * animation), a vat.glb (its extras.ins_vat textures, by the shader in the page), or a
 * glb-seq folder's sequence.json. The page has orbit controls, play/pause and a time
 * slider; the URL hash #t=F, 0 <= F <= 1, shows that fraction of the clip, paused; the
 * document's title becomes "ins viewer: ready" once a frame with everything loaded is
 * drawn ("ins viewer: error: ..." on failure). Adds the bytes written to *bytes (may be
 * NULL). */
ins_status ins_texprop_viewer_write(const char *glb_path, const char *three_dir, uint64_t *bytes);

/* Copies the three.js modules the viewer pages import (those of ins_texprop_viewer_write,
 * with the Draco decoder) from three_dir into DIR/three/, each file atomically (folders
 * made as needed): for another page that imports ./three/ too (ins compare's report.html).
 * Adds the bytes written to *bytes (may be NULL). */
ins_status ins_texprop_viewer_three_write(const char *dir, const char *three_dir, uint64_t *bytes);

/* $INS_THREE_DIR when set, else this source tree's tools/viewer/node_modules/three (a
 * build-time path; it may not exist), or NULL. */
const char *ins_texprop_viewer_three_dir(void);

#ifdef __cplusplus
}
#endif

#endif /* INS_TEXPROP_H */
