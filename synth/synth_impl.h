/* Private helpers shared by the files of ins_synth. */
#ifndef INS_SYNTH_IMPL_H
#define INS_SYNTH_IMPL_H

#include "ins_synth.h"

#include <stdio.h>
#include <stdlib.h>

#define SYNTH_ASSERT(c)                                                                     \
    do {                                                                                    \
        if (!(c)) {                                                                         \
            fprintf(stderr, "%s:%d: assertion failed: %s\n", __FILE__, __LINE__, #c);      \
            abort();                                                                        \
        }                                                                                   \
    } while (0)

/* The CMU joints, in 01_01.bvh's order. */
enum {
    J_HIPS, J_LHIPJOINT, J_LEFTUPLEG, J_LEFTLEG, J_LEFTFOOT, J_LEFTTOEBASE,
    J_RHIPJOINT, J_RIGHTUPLEG, J_RIGHTLEG, J_RIGHTFOOT, J_RIGHTTOEBASE,
    J_LOWERBACK, J_SPINE, J_SPINE1, J_NECK, J_NECK1, J_HEAD,
    J_LEFTSHOULDER, J_LEFTARM, J_LEFTFOREARM, J_LEFTHAND, J_LEFTFINGERBASE, J_LFINGERS, J_LTHUMB,
    J_RIGHTSHOULDER, J_RIGHTARM, J_RIGHTFOREARM, J_RIGHTHAND, J_RIGHTFINGERBASE, J_RFINGERS,
    J_RTHUMB,
    J_COUNT
};

extern const char *const synth_cmu_names[J_COUNT];

/* 3x4 helpers (row-major [R | t]), in double. */
void synth_mat_from_float(double m[12], const float *f);
void synth_mat_mul(double out[12], const double a[12], const double b[12]);
/* Rigid inverse (R^T, -R^T t). */
void synth_mat_inverse_rigid(double out[12], const double m[12]);
/* R = Rz(z) Ry(y) Rx(x), angles in degrees, t = 0. */
void synth_mat_euler(double out[12], double x_deg, double y_deg, double z_deg);

/* The labelled tile texture (texture.c): cols x rows square tiles of tile_px pixels, tile k
 * (row-major from the top left) with its own colour, a checker pattern and labels[k] over
 * k's number in ins_draw's font; tiles from num_tiles on are grey. `out` overwritten (RGB). */
ins_status synth_texture_paint(ins_io_image8 *out, int cols, int rows, int tile_px,
                               const char *const *labels, int num_tiles);

/* ------------------------------------------------------------ bodies (character.c) */

/* A body part: a signed-distance primitive whose skin weight goes to one joint. */
typedef enum { SYNTH_PRIM_CONE, SYNTH_PRIM_ELLIPSOID, SYNTH_PRIM_SKIRT } synth_prim_kind;

typedef struct {
    synth_prim_kind kind;
    int joint;         /* the joint whose skin weight this part carries */
    double a[3], b[3]; /* cone: axis ends; ellipsoid: a = centre; skirt: a = waist centre */
    double ra, rb;     /* cone radii at a and b */
    double r[3];       /* ellipsoid radii */
    double top[2], hem[2], y_hem; /* skirt: x/z radii at the waist (y = a[1]) and the hem */
} synth_prim;

#define SYNTH_MAX_PRIMS 40

/* Parts joined by a polynomial smooth minimum of radius `blend` (metres). */
typedef struct {
    synth_prim p[SYNTH_MAX_PRIMS];
    int n;
    double blend;
} synth_body;

/* A round cone (a capsule whose radius goes from ra at a to rb at b) owned by `joint`. */
void synth_body_cone(synth_body *bd, int joint, const float *a, const float *b, double ra, double rb);
/* An axis-aligned ellipsoid owned by `joint`. */
void synth_body_ellipsoid(synth_body *bd, int joint, const double c[3], double rx, double ry, double rz);

/* A skeleton of J joints (parents first) with identity rest rotations: names, parents and
 * offsets from the parent (metres). `sk` is overwritten (zeroed on failure). */
ins_status synth_skeleton_make(ins_io_skeleton *sk, int J, const char *const *names, const int *parents,
                               const double (*offsets)[3]);

/* `o` = *opt (zeroed when opt is NULL) with the defaults filled in (cells default_cells,
 * blend 3 cm, falloff 1.5 cm) and checked: INS_ERR_INVALID, naming `what`, when out of
 * range. The cloth is left for the caller to check. */
ins_status synth_options_resolve(ins_synth_procedural_options *o, const ins_synth_procedural_options *opt,
                                 int default_cells, const char *what);

/* How synth_character_from_body meshes and textures a body. */
typedef struct {
    const char *what;               /* the character, for messages ("limb character") */
    int cells;                      /* marching-cubes cells over the body's Y extent */
    double falloff;                 /* skin-weight falloff length (metres) */
    int n_threads;                  /* mesher threads, 0: OpenMP's default */
    const char *const *part_labels; /* per joint: the label of its parts' texture tiles */
    int tile_cols, tile_rows;       /* texture tiles, one per part (at least bd->n) */
} synth_body_options;

/* Meshes `bd` (the field's zero set, marching cubes with 4 bisection steps), refuses a mesh
 * that is not one watertight piece (INS_ERR_NUMERIC), and fills out's mesh, skin weights
 * (the 4 nearest joints' parts, exp falloff), UVs, labelled texture and height.
 * out->skeleton must already be set; the rest of `out` is overwritten. On failure the
 * whole of `out` is freed. */
ins_status synth_character_from_body(ins_synth_character *out, const synth_body *bd,
                                     const synth_body_options *o);

/* 0 below 0, 1 above 1, 3t^2 - 2t^3 between. */
static inline double synth_smoothstep01(double t)
{
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    return t * t * (3 - 2 * t);
}

/* Status from an ins_io failure, keeping its message. */
ins_status synth_io_fail(ins_io_status s);

#endif
