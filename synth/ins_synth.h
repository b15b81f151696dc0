/* ins_synth: synthetic training data (docs/DATASET.md) from a built-in procedural character
 * or a skinned glTF character, posed by procedural motions or BVH clips (see README.md here).
 *
 * Conventions: arrays row-major, shapes written [N, 3]; transforms are affine [3, 4]
 * (rows of [R | t]) as in io/ins_io.h. Bone transforms B_j = G_j(t) G_j(rest)^-1 map
 * rest-pose points to the frame.
 *
 * Errors, two tiers: NULL where a pointer is required aborts (assert); anything a user can
 * cause (an unknown motion, a BVH whose joints do not match, a non-empty output directory)
 * returns an ins_status with a one-line message in ins_last_error(). Nothing calls exit().
 *
 * Ownership: functions that fill a struct allocate with malloc; the matching *_free()
 * releases everything and zeroes the struct (freeing a zeroed struct is a no-op).
 *
 * Threads: every function may be called from several threads on different outputs.
 */
#ifndef INS_SYNTH_H
#define INS_SYNTH_H

#include <stddef.h>
#include <stdint.h>

#include "ins.h"
#include "ins_io.h"
#include "ins_sample.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The CMU skeleton of the procedural character (01_01.bvh's joints, in its order). */
#define INS_SYNTH_PROCEDURAL_JOINTS 31
/* The limb character's joints: Root, Middle, Tip. */
#define INS_SYNTH_LIMB_JOINTS 3
#define INS_SYNTH_MAX_INFLUENCES 4

/* Clothing of the procedural character. */
typedef enum ins_synth_cloth {
    INS_SYNTH_CLOTH_NONE = 0,
    INS_SYNTH_CLOTH_SKIRT, /* a flared skirt, waist to knee, posed by the hanging-cloth rule */
} ins_synth_cloth;

/* Parses "none" / "skirt"; INS_ERR_INVALID otherwise. */
ins_status ins_synth_cloth_parse(const char *name, ins_synth_cloth *out);

/* The skirt's posing data (README.md "Skirt"): per vertex a cloth weight c and what the
 * hanging-cloth rule needs. weight NULL: no cloth, every vertex is skinned as usual. */
typedef struct ins_synth_skirt {
    float *weight;        /* [V] c in [0, 1]: 0 plain skinning (exactly), 1 on the hem */
    float *anchor;        /* [V, 3] rest-pose point at the waist that the vertex hangs from */
    float *follow;        /* [V, 3] how far its follow point goes toward the left and right
                           * thigh's motion (0: pelvis-rigid), and how far its direction
                           * turns toward hanging straight down (gravity) */
    int pelvis;           /* joint index of the pelvis (Hips) */
    int thigh[2];         /* left and right thigh joints (LeftUpLeg, RightUpLeg) */
    float leg[2][8];      /* per thigh, rest pose: hip x y z, knee x y z, radius at hip, at knee */
} ins_synth_skirt;

/* A skinned character in its rest pose. */
typedef struct ins_synth_character {
    ins_io_skeleton skeleton; /* J joints, parents first; rest_* filled */
    ins_io_mesh mesh;         /* the rest mesh: watertight and one component for the built-in
                               * characters, a glTF one's may have small holes (mesh_open);
                               * uvs [V, 2] in [0, 1] (v = 0 the texture's top row, glTF's
                               * convention) or NULL */
    uint16_t *joints;         /* [V, 4] joint indices of the influences */
    float *weights;           /* [V, 4] their weights, largest first, summing to 1 */
    double height;            /* Y extent of the rest mesh (metres) */
    ins_synth_skirt skirt;    /* cloth; skirt.weight NULL when none */
    ins_io_image8 texture;    /* base colour (sRGB, 3 or 4 channels) for mesh.uvs; pixels
                               * NULL when none */
    int mesh_open;            /* 1 when the rest mesh is not watertight (accepted: its holes
                               * under INS_SAMPLE_MAX_HOLE_FRACTION, so frames are labelled by
                               * winding number); the caller may warn with mesh_report */
    ins_sample_mesh_report mesh_report; /* ins_sample_mesh_check's, for glTF characters */
} ins_synth_character;

/* All zero means defaults. */
typedef struct ins_synth_procedural_options {
    int cells;       /* marching-cubes cells over the body's height (default 112; 16..512) */
    float blend;     /* smooth-min radius joining the body parts, metres (default 0.03) */
    float falloff;   /* skin-weight falloff length, metres (default 0.015): see README */
    int n_threads;   /* mesher threads, 0: OpenMP's default */
    ins_synth_cloth cloth; /* default none */
} ins_synth_procedural_options;

/* Builds the procedural humanoid (CMU joint names and hierarchy, T-pose matching the BVH's
 * zero pose, about 1.7 m tall, feet on y = 0, facing +Z), with a skirt when opt->cloth says
 * so, UVs (one tile of `texture` per body part, README.md "Texture") and its labelled
 * texture (7 x 4 tiles of 160 pixels: 1120 x 640). `opt` may be NULL. `out` is
 * overwritten (zeroed on failure). Fails with INS_ERR_INVALID for bad options and
 * INS_ERR_NUMERIC if the mesh came out not watertight or in several pieces (a bug). */
ins_status ins_synth_character_procedural(ins_synth_character *out,
                                          const ins_synth_procedural_options *opt);

/* Builds the limb: three bones in a straight chain along +Y, Root (at the origin), Middle
 * (0.35 m up) and Tip (0.70 m up, its bone ending at 1 m), a body of round cones with
 * radii from 0.10 m (root) to 0.06 m (the tip's end) and a bulge half-way along the middle
 * segment, joined by the procedural character's smooth union; skin weights that blend the
 * two bones at a joint by a smoothstep along the chain within 5 cm of it (1 for the
 * segment's own bone elsewhere); UVs and the labelled texture (2 x 2 tiles of 160 pixels).
 * About 2000 vertices at the default 56 cells over its length. `opt` may be NULL;
 * opt->cloth must be none. Errors as for ins_synth_character_procedural. */
ins_status ins_synth_character_limb(ins_synth_character *out, const ins_synth_procedural_options *opt);

/* A skinned glTF character (ins_io_gltf_character_read): its welded mesh, skin and
 * skeleton (the bind pose as rest). The welded mesh may be open where
 * ins_sample_mesh_check accepts it (small holes, a few non-manifold or flipped faces: then
 * mesh_open is 1 and mesh_report counts them; nothing is printed); holes past
 * INS_SAMPLE_MAX_HOLE_FRACTION give INS_ERR_INVALID.
 * When `motion` is not NULL, it gets `animation` (a name, or a 0-based index in digits)
 * sampled at num_frames evenly spaced frames (at most the animation's frame count at
 * 30 fps). Both outputs are overwritten (zeroed on failure). The connected-component count
 * is not checked: a character in several pieces is accepted. */
ins_status ins_synth_character_gltf(ins_synth_character *out, ins_io_motion *motion,
                                    const char *path, const char *animation, int num_frames);

/* Releases everything and zeroes `c`. */
void ins_synth_character_free(ins_synth_character *c);

/* Dense skin weights: out [V, J] (overwritten). */
void ins_synth_weights_dense(float *out, const ins_synth_character *c);

/* ------------------------------------------------------------------ skinning */

typedef enum ins_synth_deform {
    INS_SYNTH_DEFORM_LBS = 0, /* linear blend skinning */
    INS_SYNTH_DEFORM_DQS,     /* dual-quaternion skinning */
} ins_synth_deform;

/* Parses "lbs" / "dqs"; INS_ERR_INVALID otherwise. */
ins_status ins_synth_deform_parse(const char *name, ins_synth_deform *out);

/* Poses vertices: out [V, 3] (overwritten, must not overlap positions), positions [V, 3],
 * joints/weights [V, 4] (indices < num_joints), bones [num_joints, 3, 4] rigid. DQS blends
 * each vertex's bones' unit dual quaternions, signs aligned with the largest weight's,
 * and normalises; LBS blends the matrices. Both give B(p) exactly when a vertex has one
 * bone. Computed in double. */
void ins_synth_skin(float *out, const float *positions, const uint16_t *joints,
                    const float *weights, size_t num_vertices, const float *bones,
                    int num_joints, ins_synth_deform deform);

/* Poses the character's rest mesh for one frame: out [V, 3] (overwritten) is
 * ins_synth_skin of its vertices with `bones` [J, 3, 4]; then, when the character has a
 * skirt, each vertex with cloth weight c > 0 becomes (1 - c) skinned + c cloth, the cloth
 * position from the hanging-cloth rule (README.md "Skirt"). Vertices with c = 0 are exactly
 * the skinned ones; identity bones give the rest mesh. */
void ins_synth_pose(float *out, const ins_synth_character *c, const float *bones,
                    ins_synth_deform deform);

/* Bone transforms for one pose given as local joint transforms: bones [J, 3, 4]
 * (overwritten) = G_j(local) rest_global_j^-1. INS_ERR_NUMERIC on a non-finite result. */
ins_status ins_synth_bones_from_local(float *bones, const ins_io_skeleton *skeleton,
                                      const float *local);

/* ------------------------------------------------------------------- motions */

/* A motion for `skeleton` from SPEC: "walk", "squat", "arms", "twist", "kick" (procedural,
 * for the CMU skeleton), "random" (seeded by `seed`: within rough joint limits on the CMU
 * skeleton; on any other skeleton every non-root joint turns up to 35 degrees about each
 * axis from its rest rotation, the root stays at rest), "bend" or "bend:MIN:MAX" (degrees,
 * default 0:90; a skeleton with joints "Middle" and "Tip", the limb's: Middle turns about
 * Z and Tip about X, each frame's two angles in the range, stratified over the frames and
 * placed by `seed`, README.md "Motions"), or a path ending in
 * ".bvh" whose joints have the skeleton's names and parents (mapped by name; the BVH's
 * rotations drive the skeleton's own offsets, its root translation is rescaled to the
 * skeleton's leg length). num_frames >= 1; a BVH is sampled at num_frames evenly spaced
 * frames of its clip. `out` is overwritten (zeroed on failure); its fps is set. Errors:
 * INS_ERR_INVALID (unknown SPEC, num_frames < 1, a procedural motion on a skeleton that
 * lacks the CMU joints it moves, bend without Middle and Tip or with a bad range),
 * INS_ERR_FORMAT (a bad BVH file), INS_ERR_MISMATCH (a BVH whose joints do not match). Several SPECs joined by '+' ("walk+squat+arms") play one
 * after the other, num_frames frames each (a training set of several motions). */
ins_status ins_synth_motion(ins_io_motion *out, const ins_io_skeleton *skeleton,
                            const char *spec, int num_frames, uint64_t seed);

/* The same, where a part may also be "anim:NAME": the animation NAME (or index) of the
 * glTF character at gltf_path (whose skeleton `skeleton` is), as ins_synth_character_gltf
 * samples it ("anim:0+random": its first animation, then random poses). gltf_path NULL:
 * an anim part is INS_ERR_INVALID. */
ins_status ins_synth_motion_gltf(ins_io_motion *out, const ins_io_skeleton *skeleton, const char *spec,
                                 int num_frames, uint64_t seed, const char *gltf_path);

/* ------------------------------------------------------------------- dataset */

typedef struct ins_synth_dataset_options {
    ins_synth_deform deform;
    const char *character_name; /* provenance in dataset.json "source" (may be NULL) */
    const char *motion_name;    /* may be NULL */
    const char *cloth_name;     /* may be NULL: "none" */
    uint64_t seed;
    int progress;               /* nonzero: one updating progress line on stderr */
} ins_synth_dataset_options;

/* Writes the dataset of docs/DATASET.md to `dir`: creates it when it does not exist and
 * refuses (INS_ERR_INVALID) one that is not empty; every file is written atomically.
 * motion->num_joints must equal the character's joint count (contract). Frames are the
 * rest mesh posed by ins_synth_pose, so every frame has the rest mesh's vertices in order.
 * rest/skin.safetensors gets "uv" and rest/texture.png the texture when the character has
 * them. */
ins_status ins_synth_dataset_write(const char *dir, const ins_synth_character *c,
                                   const ins_io_motion *motion,
                                   const ins_synth_dataset_options *opt);

/* -------------------------------------------- a dataset from the user's meshes */

/* The user's per-frame meshes with the motion that poses them, matched frame by frame
 * (cli/cmd_dataset.c does the matching). All zero means defaults where it says so. */
typedef struct ins_synth_meshes_input {
    int num_frames;                  /* F >= 1 */
    const char *const *mesh_paths;   /* [F] .ply, .obj, .glb or .gltf (the first mesh, in
                                      * scene space: ins_io_glb_mesh_read) */
    const ins_io_skeleton *skeleton; /* J joints, parents first, only joint 0 a root */
    const float *bones;              /* [F, J, 3, 4] bone transforms, the motion's space */
    const unsigned char *weightless; /* [J] nonzero: the motion's file gives the joint no skin
                                      * weight (dataset.json's skeleton "weightless"); or NULL */
    double mesh_scale;               /* the meshes' unit in metres (0: 1) */
    double motion_scale;             /* the motion's unit in metres (0: 1) */
    int z_up;                        /* nonzero: the meshes are +Z up; turned to +Y up */
    int motion_z_up;                 /* nonzero: the motion is +Z up */
    const char *rest_mesh;           /* the rest pose's mesh, for rest/mesh.ply (in the
                                      * meshes' units and axes), or NULL: none */
    double fps;                      /* dataset.json "fps" (0: 30) */
    int no_check;                    /* nonzero: skip the posed-skeleton check (below) */
    int progress;                    /* nonzero: one updating progress line on stderr */
    const char *source_meshes;       /* provenance in dataset.json "source" (may be NULL) */
    const char *source_motion;
} ins_synth_meshes_input;

/* What ins_synth_dataset_from_meshes found. */
typedef struct ins_synth_meshes_report {
    int open_frames;              /* frames whose mesh is not watertight (accepted) */
    int first_open;               /* the first of them, -1 when none */
    ins_sample_mesh_report first_open_report;
    size_t vertices_min, vertices_max;
    double vertices_mean;
    int correspondence;           /* 1: dataset.json says so (below) */
    double size;                  /* frame 0's bounding-box diagonal, metres */
} ins_synth_meshes_report;

/* Writes the dataset of docs/DATASET.md to `dir` from the user's meshes: frames/NNNNNN.ply
 * (positions and faces only), poses.safetensors, dataset.json (units "m", the skeleton's
 * rest joints), and rest/mesh.ply when in->rest_mesh is given. Everything is converted to
 * metres and +Y up: a point p becomes s U p (s the input's scale, U a turn of -90 degrees
 * about X when z_up, or motion_z_up for the skeleton, so +Z up becomes +Y up) and a bone
 * B = [R | t] becomes [U R U^T | s U t], the same motion seen in the new axes.
 * correspondence is true when a rest mesh is given and every frame has its vertex count
 * and faces.
 * Each frame's mesh is checked: readable, under the hole bound (ins_sample_mesh_check; an
 * open one under it is counted in the report), and, unless no_check, near its posed
 * skeleton: the joints' extent between 1/4 and 2 times the mesh's (bounding-box
 * diagonals), and at most a quarter of the joints farther than 15% of the mesh's diagonal
 * from its surface. The first frame that fails gives INS_ERR_INVALID (a mesh) or
 * INS_ERR_MISMATCH (the check) with a message naming it and its file.
 * The dataset is built in a temporary directory beside `dir` and renamed to it at the
 * end, so a failure leaves no `dir`; an existing `dir` must be an empty directory
 * (INS_ERR_INVALID otherwise). report may be NULL. */
ins_status ins_synth_dataset_from_meshes(const char *dir, const ins_synth_meshes_input *in,
                                         ins_synth_meshes_report *report);

#ifdef __cplusplus
}
#endif

#endif /* INS_SYNTH_H */
