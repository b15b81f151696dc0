/* Private to atlas/: contract checks and small geometry helpers shared by its files. */
#ifndef INS_ATLAS_IMPL_H
#define INS_ATLAS_IMPL_H

#include "ins_atlas.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define ATLAS_ASSERT(c)                                                                  \
    do {                                                                                 \
        if (!(c)) {                                                                      \
            fprintf(stderr, "%s:%d: ins_atlas: contract violated: %s\n", __FILE__,       \
                    __LINE__, #c);                                                       \
            abort();                                                                     \
        }                                                                                \
    } while (0)

static inline void atlas_sub3(double *out, const float *a, const float *b)
{
    out[0] = (double)a[0] - b[0];
    out[1] = (double)a[1] - b[1];
    out[2] = (double)a[2] - b[2];
}

static inline void atlas_cross3(double *out, const double *a, const double *b)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static inline double atlas_dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Twice the area vector of triangle (a, b, c): (b - a) x (c - a). */
static inline void atlas_face_normal2(double *out, const float *a, const float *b,
                                      const float *c)
{
    double e1[3], e2[3];
    atlas_sub3(e1, b, a);
    atlas_sub3(e2, c, a);
    atlas_cross3(out, e1, e2);
}

#endif /* INS_ATLAS_IMPL_H */
