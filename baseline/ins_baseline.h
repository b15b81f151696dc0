/* ins_baseline: the SNARF-style per-frame baseline (SPEC 6) and what comparing methods
 * needs: a posed frame's surface extracted in deformed space by the query pass (root
 * finding from every bone) on a coarse-to-fine grid and marching cubes, each vertex
 * mapped back to canonical through its winning root, and colours read from a canonical
 * textured mesh at those canonical points (see README.md here).
 *
 * Works for every model variant (snarf, snarf-nc, ins, ...): only ins_query is used.
 *
 * Errors: functions a user's data can make fail return an ins_status (libins) with a
 * one-line message in ins_last_error(); NULL where a pointer is required aborts. Nothing
 * here calls exit(). Memory: the library allocates what it returns; the matching *_free
 * releases it (NULL or a zeroed struct is a no-op). Threads: the work runs on libins's
 * and the mesher's OpenMP threads; results do not depend on their number.
 */
#ifndef INS_BASELINE_H
#define INS_BASELINE_H

#include <stddef.h>
#include <stdint.h>

#include "ins.h"
#include "ins_mesher.h"
#include "ins_io.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The box to search a posed frame in: the posed skeleton's joints (bone j applied to rest
 * joint j) grown on every side by the largest margin by which the canonical box
 * [canon_lo, canon_hi] exceeds the rest skeleton's box. lo, hi [3] are overwritten. */
void ins_baseline_posed_box(const ins_model *m, const ins_pose *pose, const float canon_lo[3],
                            const float canon_hi[3], float lo[3], float hi[3]);

/* The canonical box a model's surface is searched in when nothing better is known (as ins
 * extract does): the rest skeleton's box grown by 1.25 times the body's reach
 * (ins_model_reach) plus 2% of its diagonal, or, for a model without a reach, by half its
 * diagonal plus 0.2 units. */
void ins_baseline_skeleton_box(const ins_model *m, float lo[3], float hi[3]);

/* The canonical box of a rest mesh: the box of points [n, 3] (n >= 1) grown by 5% of its
 * size plus 1e-3 on every side (ins extract --data, ins snarf-extract, ins compare). */
void ins_baseline_rest_box(const float *points, int n, float lo[3], float hi[3]);

/* The canonical mesh, once (SPEC 7; canonical.c): marching cubes at level 0 of the
 * occupancy logit over the box [lo, hi] with `res` cells along its longest side, coarse to
 * fine, 4 bisection steps per vertex on the network; samples on the box's faces count as
 * outside, so the mesh is closed. *out is overwritten (free with ins_mc_mesh_free);
 * stats and dims (the grid's sample counts per axis) may be NULL. An empty surface is not
 * an error. Errors: INS_ERR_INVALID (bad box or res, the occupancy pass's own errors),
 * INS_ERR_NOMEM, INS_ERR_NUMERIC (the mesher failed). */
ins_status ins_baseline_extract_canonical(ins_mc_mesh *out, ins_mc_stats *stats, int dims[3],
                                          const ins_model *m, const float lo[3], const float hi[3], int res);

/* All zero: defaults. */
typedef struct ins_baseline_options {
    int refine_steps;   /* bisection steps on each vertex's edge (0: 4; negative: none) */
    int full_grid;      /* nonzero: evaluate every grid sample (no coarse-to-fine) */
} ins_baseline_options;

/* One extracted frame. */
typedef struct ins_baseline_frame {
    float *positions;          /* [V, 3] posed (deformed-space) vertices */
    float *canonical;          /* [V, 3] canonical point of each vertex's winning root */
    uint32_t *faces;           /* [F, 3] outward (counter-clockwise) */
    size_t num_vertices, num_faces;
    size_t no_root_vertices;   /* vertices without a valid root (canonical = posed there) */
    int64_t field_evaluations; /* points given to the query pass (grid, refinement, roots) */
} ins_baseline_frame;

/* Extracts the surface {logit > 0} of the query pass of model m at pose in the box
 * [lo, hi] (res cells along its longest side, 8..2048) by coarse-to-fine marching cubes;
 * the box's faces count as outside, so the mesh is closed (watertight). Then one more
 * query at the vertices gives each its canonical point: the valid candidate root with the
 * largest logit. *out is overwritten (zeroed on failure). INS_ERR_INVALID for a bad box
 * or res, INS_ERR_NOMEM, or the query's own errors. An empty surface is not an error
 * (V = F = 0). options may be NULL. */
ins_status ins_baseline_extract_frame(ins_baseline_frame *out, const ins_model *m,
                                      const ins_pose *pose, const float lo[3],
                                      const float hi[3], int res,
                                      const ins_baseline_options *options);
void ins_baseline_frame_free(ins_baseline_frame *frame);

/* Canonical points of deformed points [n, 3] at pose: the valid candidate root with the
 * largest logit (ins_query from every bone); canonical [n, 3] is overwritten; found [n]
 * (may be NULL) gets 1 where a valid root exists, else 0 and the canonical point is the
 * deformed point itself. */
ins_status ins_baseline_canonical(const ins_model *m, const ins_pose *pose, const float *points,
                                  size_t n, float *canonical, unsigned char *found);

/* ---- colour from a canonical textured mesh ----------------------------------------- */

typedef struct ins_baseline_texture ins_baseline_texture;

/* A colour source: the closest point on mesh (copied; uvs [V, 2] used when present) and its
 * texture (an sRGB image, copied; NULL or no uvs: colours by position in the mesh's box
 * instead, see below). INS_ERR_INVALID for an empty mesh, NOMEM. */
ins_status ins_baseline_texture_create(ins_baseline_texture **out, const ins_io_mesh *mesh,
                                       const ins_io_image8 *texture);
void ins_baseline_texture_free(ins_baseline_texture *t);
/* 1 when colours come from a texture. */
int ins_baseline_texture_has_image(const ins_baseline_texture *t);

/* colors [n, 3] (overwritten, linear RGB in [0, 1]) of canonical points [n, 3]: the
 * texture's bilinear sample at the UV of each point's closest point on the mesh; without
 * a texture, the closest point's position mapped from the mesh's box to [0.15, 0.95]^3. */
void ins_baseline_texture_colors(const ins_baseline_texture *t, const float *canonical,
                                 size_t n, float *colors);

/* Colours by canonical position alone: (p - lo) / (hi - lo) mapped to [0.15, 0.95]^3. */
void ins_baseline_position_colors(const float *canonical, size_t n, const float lo[3],
                                  const float hi[3], float *colors);

/* The colour source of a dataset: its rest mesh (rest/mesh.ply) with the UVs of
 * rest/skin.safetensors ("uv") and rest/texture.png, when it has them (else colours by
 * position over the rest mesh). INS_ERR_IO / INS_ERR_FORMAT for a dataset without a rest
 * mesh or with unreadable files. */
ins_status ins_baseline_texture_from_dataset(ins_baseline_texture **out, const char *dataset_dir);

/* The colour source of a canonical mesh file: a .glb (its first mesh, UVs and PNG
 * base-colour texture, as ins extract writes it), or a .ply / .obj (no texture: colours by
 * position). */
ins_status ins_baseline_texture_from_file(ins_baseline_texture **out, const char *path);

/* ---- output folders, atomically ----------------------------------------------------- */

/* A folder built beside its final path and renamed into place at the end. */
typedef struct ins_baseline_folder {
    char *path;      /* the final path */
    char *temp_path; /* PATH.tmp-XXXXXX, where files go first */
} ins_baseline_folder;

/* Creates PATH.tmp-XXXXXX. Refuses (INS_ERR_INVALID) when path exists and is not a folder
 * holding only files whose names start with one of the prefixes in `allowed` (n_allowed
 * strings; a previous output, which commit then replaces), or folders so named holding
 * only files and folders (no links). */
ins_status ins_baseline_folder_begin(ins_baseline_folder *f, const char *path,
                                     const char *const *allowed, int n_allowed);
/* "TEMP/name" in buf (size bytes); 0 when it does not fit. */
int ins_baseline_folder_file(const ins_baseline_folder *f, const char *name, char *buf, size_t size);
/* Renames the temporary folder to path (replacing the earlier output) and frees f. */
ins_status ins_baseline_folder_commit(ins_baseline_folder *f);
/* Removes the temporary folder with everything in it and frees f; a zeroed f is a no-op. */
void ins_baseline_folder_abort(ins_baseline_folder *f);
/* Several ranks (ins_get_comm()): rank 0 began f; the others learn its temporary folder, so
 * a file made on any rank can go there. Every rank calls it. */
ins_status ins_baseline_folder_share(ins_baseline_folder *f, const char *path);
/* A rank other than 0 lets go of a shared folder: rank 0 alone commits or aborts it. */
void ins_baseline_folder_release(ins_baseline_folder *f);

#ifdef __cplusplus
}
#endif

#endif /* INS_BASELINE_H */
