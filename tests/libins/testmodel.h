/* Models, skeletons and poses shared by the libins tests. */
#ifndef INS_TESTMODEL_H
#define INS_TESTMODEL_H

#include "ins_impl.h"

#include <stdio.h>
#include <string.h>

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

static inline ins_real *test_tensor(ins_model *m, const char *name)
{
    for (int i = 0; i < ins_model_num_tensors(m); i++)
        if (strcmp(ins_model_tensor(m, i)->name, name) == 0)
            return ins_model_params(m) + ins_model_tensor(m, i)->offset;
    fprintf(stderr, "test model has no tensor %s\n", name);
    abort();
}

/* A randomly initialised LBS network gives nearly one bone everywhere, so every point has
 * one root and all candidates coincide: the blend over candidates would go untested. Give
 * the network a channel carrying q + 1 through the first three hidden units of every layer
 * (exactly linear there: Softplus(100) is the identity above 0.2) and last-layer logits
 * kappa d_b . q with a different direction d_b per bone, so that the bones own different
 * regions of space, and mild poses fold the map into several roots near their borders. The
 * channel and the other hidden units do not feed each other; all other weights keep their
 * random values. */
static inline void test_skeleton_like_lbs(ins_model *m, double kappa)
{
    const ins_config *c = ins_model_config(m);
    int H = c->lbs_hidden, L = c->lbs_layers, J = c->n_bones;
    INS_ASSERT(H >= 3 && L >= 1 && J == 5);
    static const double dir[5][3] = {{0, 0, 0}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
    static const double offset[5] = {0.15, 0, 0, 0, 0}; /* the middle to bone 0 */
    char name[64];
    const char *wname = c->lbs_weight_norm ? "lbs.%d.weight_v" : "lbs.%d.weight";
    snprintf(name, sizeof name, wname, 0);
    ins_real *W = test_tensor(m, name), *b = test_tensor(m, "lbs.0.bias");
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) W[i * 3 + j] = i == j;
        b[i] = 1;
    }
    for (int l = 1; l < L; l++) {
        snprintf(name, sizeof name, wname, l);
        W = test_tensor(m, name);
        snprintf(name, sizeof name, "lbs.%d.bias", l);
        b = test_tensor(m, name);
        for (int i = 0; i < H; i++)
            for (int j = 0; j < H; j++)
                if (i < 3 || j < 3) W[i * H + j] = i == j;
        for (int i = 0; i < 3; i++) b[i] = 0;
    }
    snprintf(name, sizeof name, wname, L);
    W = test_tensor(m, name);
    snprintf(name, sizeof name, "lbs.%d.bias", L);
    b = test_tensor(m, name);
    for (int k = 0; k < J; k++) {
        double sum = 0;
        for (int j = 0; j < 3; j++) W[k * H + j] = (ins_real)(kappa * dir[k][j]), sum += dir[k][j];
        b[k] = (ins_real)(kappa * (offset[k] - sum)); /* cancels the +1 of the channel */
    }
    for (int l = 0; l <= L && c->lbs_weight_norm; l++) { /* gains: the weights as set */
        const ins_linear *lin = &m->lbs.net.lin[l];
        for (int o = 0; o < lin->out; o++) {
            double s = 0;
            for (int j = 0; j < lin->in; j++) s += pow(m->params[lin->w + (size_t)o * lin->in + j], 2);
            m->params[lin->g + o] = (ins_real)sqrt(s);
        }
    }
}

#endif
