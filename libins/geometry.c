/* 3x3 and rigid-transform helpers. A rigid transform is [R | t] as a row-major 3x4. */
#include "ins_impl.h"

int ins_mat3_inverse(ins_real *inv, const ins_real *a)
{
    ins_real c00 = a[4] * a[8] - a[5] * a[7], c01 = a[5] * a[6] - a[3] * a[8],
             c02 = a[3] * a[7] - a[4] * a[6];
    ins_real det = a[0] * c00 + a[1] * c01 + a[2] * c02;
    if (!(fabs(det) > 1e-12) || !isfinite(det)) return 0;
    ins_real id = 1 / det;
    inv[0] = c00 * id;
    inv[1] = (a[2] * a[7] - a[1] * a[8]) * id;
    inv[2] = (a[1] * a[5] - a[2] * a[4]) * id;
    inv[3] = c01 * id;
    inv[4] = (a[0] * a[8] - a[2] * a[6]) * id;
    inv[5] = (a[2] * a[3] - a[0] * a[5]) * id;
    inv[6] = c02 * id;
    inv[7] = (a[1] * a[6] - a[0] * a[7]) * id;
    inv[8] = (a[0] * a[4] - a[1] * a[3]) * id;
    return 1;
}

void ins_rigid_inverse(ins_real *inv, const ins_real *b)
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) inv[i * 4 + j] = b[j * 4 + i];
    for (int i = 0; i < 3; i++)
        inv[i * 4 + 3] = -(inv[i * 4] * b[3] + inv[i * 4 + 1] * b[7] + inv[i * 4 + 2] * b[11]);
}

void ins_rigid_apply(ins_real *out, const ins_real *b, const ins_real *p)
{
    ins_real x = p[0], y = p[1], z = p[2];
    for (int i = 0; i < 3; i++)
        out[i] = b[i * 4] * x + b[i * 4 + 1] * y + b[i * 4 + 2] * z + b[i * 4 + 3];
}
