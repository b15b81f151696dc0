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

void ins_affine_apply_n(ins_real *out, const ins_real *A, const ins_real *in, int n)
{
    for (int r = 0; r < n; r++) ins_rigid_apply(out + 3 * r, A, in + 3 * r);
}

/* Model coordinates are the user's moved to the root's rest position and scaled to a body
 * of the size the networks are initialised for (docs/DESIGN.md, "Coordinates"). */
ins_real *ins_canonical_to_model(ins_arena *ar, const ins_model *m, const ins_real *x, int n)
{
    ins_real *y = ins_arena_alloc(ar, (size_t)n * 3 + 3);
    for (int r = 0; r < n; r++)
        for (int i = 0; i < 3; i++) y[3 * r + i] = m->norm[3] * (x[3 * r + i] - m->norm[i]);
    return y;
}

void ins_canonical_to_user(ins_real *x, const ins_model *m, int n)
{
    ins_real k = 1 / (ins_real)m->norm[3];
    for (int r = 0; r < n; r++)
        for (int i = 0; i < 3; i++) x[3 * r + i] = x[3 * r + i] * k + m->norm[i];
}
