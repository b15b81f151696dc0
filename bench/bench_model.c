/* The benches' model and inputs (bench_model.h). */
#include "bench_model.h"

void bench_random_pose(ins_real (*b)[12], ins_rng *r)
{
    for (int k = 0; k < BENCH_BONES; k++) {
        double ax[3], n = 0;
        for (int i = 0; i < 3; i++) ax[i] = 2 * ins_rng_uniform(r) - 1, n += ax[i] * ax[i];
        n = sqrt(n);
        double kx = ax[0] / n, ky = ax[1] / n, kz = ax[2] / n;
        double a = 0.5 * (2 * ins_rng_uniform(r) - 1), s = sin(a), c = cos(a), v = 1 - c;
        double R[9] = {kx * kx * v + c, kx * ky * v - kz * s, kx * kz * v + ky * s,
                       ky * kx * v + kz * s, ky * ky * v + c, ky * kz * v - kx * s,
                       kz * kx * v - ky * s, kz * ky * v + kx * s, kz * kz * v + c};
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) b[k][i * 4 + j] = (ins_real)R[i * 3 + j];
            b[k][i * 4 + 3] = (ins_real)(0.1 * (2 * ins_rng_uniform(r) - 1));
        }
    }
}

/* A rest skeleton: a chain up the y axis with side branches, 24 joints. */
void bench_skeleton(float *joints, int *parents)
{
    for (int j = 0; j < BENCH_BONES; j++) {
        parents[j] = j == 0 ? -1 : (j < 8 ? j - 1 : (j % 8));
        joints[3 * j] = (float)(j < 8 ? 0 : 0.08 * ((j / 8) * 2 - 3));
        joints[3 * j + 1] = (float)(0.1 * (j % 8) - 0.4);
        joints[3 * j + 2] = 0;
    }
}
