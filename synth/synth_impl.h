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

/* Status from an ins_io failure, keeping its message. */
ins_status synth_io_fail(ins_io_status s);

#endif
