/* Private helpers shared by the files of ins_texprop. */
#ifndef INS_TEXPROP_IMPL_H
#define INS_TEXPROP_IMPL_H

#include "ins_texprop.h"
#include "ins_io.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#define TEXPROP_ASSERT(c)                                                                   \
    do {                                                                                    \
        if (!(c)) {                                                                         \
            fprintf(stderr, "%s:%d: assertion failed: %s\n", __FILE__, __LINE__, #c);      \
            abort();                                                                        \
        }                                                                                   \
    } while (0)

/* io's status and message as ins's (export.c). */
ins_status ins_texprop_io_fail(ins_io_status s);
/* A monotonic clock in seconds (export.c). */
double ins_texprop_now_seconds(void);
/* A file's size in bytes, 0 when it cannot be read (export.c). */
uint64_t ins_texprop_file_size(const char *path);

/* Each vertex's 4 influences for the rig (rig_weights.c): of the network's 8 largest
 * weights full [V, J] at the vertex, the 4 joints and weights (>= 0, sum 1) whose linear
 * blend skinning of positions [V, 3] best reproduces the network's J-joint skinning over
 * the P poses' bones [P, J, 12] (least squares); joints, weights [V, 4] come in as the 4
 * largest renormalised and are replaced where the fit does better. Slots largest first. */
ins_status ins_texprop_rig_fit_weights(const float *positions, size_t num_vertices, const ins_real *full, int J,
                                       const float *bones, int P, uint8_t *joints, float *weights);

#endif
