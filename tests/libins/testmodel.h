/* Models, skeletons and poses shared by the libins tests. */
#ifndef INS_TESTMODEL_H
#define INS_TESTMODEL_H

#include "ins_impl.h"

#define TEST_BONES 5

static const float test_joints[3 * TEST_BONES] = {0, 0, 0, 0, .3f, 0, 0, .6f, 0, .2f, .5f, 0, -.2f, .5f, 0};
static const int test_parents[TEST_BONES] = {-1, 0, 1, 1, 1};

static inline ins_model *test_model(ins_preset p, ins_variant v, uint64_t seed, ins_real randomize)
{
    ins_config cfg;
    if (ins_config_preset(&cfg, p, v, TEST_BONES)) abort();
    ins_model *m;
    if (ins_model_create(&m, &cfg, seed, test_joints, test_parents)) abort();
    if (randomize > 0) ins_model_randomize(m, seed + 1, randomize);
    return m;
}

/* A random rigid transform per bone: rotation about a random axis by up to max_angle,
 * translation up to max_shift. bones: [J][12]. */
static inline void test_random_pose(ins_real (*bones)[12], int J, ins_rng *r, double max_angle,
                                    double max_shift)
{
    for (int k = 0; k < J; k++) {
        double ax[3], n = 0;
        for (int i = 0; i < 3; i++) ax[i] = 2 * ins_rng_uniform(r) - 1, n += ax[i] * ax[i];
        n = sqrt(n);
        double kx = ax[0] / n, ky = ax[1] / n, kz = ax[2] / n;
        double a = max_angle * (2 * ins_rng_uniform(r) - 1), s = sin(a), c = cos(a), v = 1 - c;
        double R[9] = {kx * kx * v + c, kx * ky * v - kz * s, kx * kz * v + ky * s,
                       ky * kx * v + kz * s, ky * ky * v + c, ky * kz * v - kx * s,
                       kz * kx * v - ky * s, kz * ky * v + kx * s, kz * kz * v + c};
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) bones[k][i * 4 + j] = (ins_real)R[i * 3 + j];
            bones[k][i * 4 + 3] = (ins_real)(max_shift * (2 * ins_rng_uniform(r) - 1));
        }
    }
}

static inline void test_uniform(ins_real *x, size_t n, double lo, double hi, ins_rng *r)
{
    for (size_t i = 0; i < n; i++) x[i] = (ins_real)(lo + (hi - lo) * ins_rng_uniform(r));
}

#endif
