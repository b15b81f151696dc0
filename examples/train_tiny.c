/* train_tiny: train a small INS model through libins alone, on a dataset made in code.
 *
 * Shows: a skeleton with its poses as [J,3,4] bone transforms, batches of labelled points
 * in posed space, and the step that `ins train` runs: ins_loss_backward, plus
 * ins_bootstrap_backward for the first cfg.bootstrap_steps steps, then ins_adam_step;
 * at the end the checkpoint that extract_mesh and repose_glb read.
 *
 * Run:  ./example_train_tiny tiny.safetensors
 * It takes a few seconds, prints the loss every 50 steps, and exits 1 if the loss did not
 * fall (so ctest notices a regression).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "ins.h"

/* The body: a limb of three bones up +y, a capsule of radius RADIUS around them. Joint 3 is
 * the tip: a bone is the segment from a joint to its child, so the last segment needs one. */
#define J 4
static const float rest[J][3] = {{0, 0, 0}, {0, 0.5f, 0}, {0, 1.0f, 0}, {0, 1.4f, 0}};
static const int parents[J] = {-1, 0, 1, 2};
#define RADIUS 0.12f
/* The training poses: bend angles (radians, about z) of each joint. */
static const float poses[][J] = {{0, 0, 0, 0},      {0, 0.7f, 0, 0},     {0, -0.7f, 0.5f, 0},
                                 {0, 0.4f, -0.9f, 0}, {0, 1.0f, 1.0f, 0}, {0, -0.5f, -0.5f, 0}};
#define N_POSES (int)(sizeof poses / sizeof poses[0])
#define STEPS 300

static uint64_t rng = 0x9E3779B97F4A7C15ull; /* xorshift64: uniform in [0, 1); Box-Muller */
static float uniform(void)
{
    rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
    return (float)(rng >> 40) / 16777216.0f;
}
static float normal(void) { return sqrtf(-2 * logf(1 - uniform())) * cosf(6.2831853f * uniform()); }

/* Forward kinematics: bone j = parent's bone * (rotate by angle[j] about z at rest[j]). */
static void bend(const float *angle, ins_real *bones)
{
    static const ins_real identity[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
    for (int j = 0; j < J; j++) {
        float c = cosf(angle[j]), s = sinf(angle[j]), x = rest[j][0], y = rest[j][1];
        ins_real l[12] = {c, -s, 0, x - c * x + s * y, s, c, 0, y - s * x - c * y, 0, 0, 1, 0};
        ins_real *g = bones + 12 * j; /* parents come first: theirs are done */
        const ins_real *p = parents[j] < 0 ? identity : bones + 12 * parents[j];
        for (int r = 0; r < 3; r++)
            for (int k = 0; k < 4; k++)
                g[4 * r + k] = p[4 * r] * l[k] + p[4 * r + 1] * l[4 + k] + p[4 * r + 2] * l[8 + k] +
                               (k == 3 ? p[4 * r + 3] : 0);
    }
}

/* Distance from x to the posed skeleton (the nearest of its bone segments a..b). */
static float skeleton_distance(const float joint[J][3], const float *x)
{
    float best = INFINITY;
    for (int j = 0; j < J; j++) {
        if (parents[j] < 0) continue;
        const float *a = joint[parents[j]], *b = joint[j];
        float ab[3], ax[3], t = 0, len2 = 0, d2 = 0;
        for (int k = 0; k < 3; k++)
            ab[k] = b[k] - a[k], ax[k] = x[k] - a[k], t += ab[k] * ax[k], len2 += ab[k] * ab[k];
        t = fminf(fmaxf(t / len2, 0), 1); /* the nearest point of the segment */
        for (int k = 0; k < 3; k++) d2 += (ax[k] - t * ab[k]) * (ax[k] - t * ab[k]);
        best = fminf(best, sqrtf(d2));
    }
    return best;
}

/* One frame's points and labels: half near the surface (where the boundary is learnt),
 * half anywhere in a box around the body (so empty space is learnt empty). */
static void sample_frame(const ins_real *bones, ins_real *pts, ins_real *labels, int n)
{
    float joint[J][3], lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int j = 0; j < J; j++) /* the posed joints: each rest joint moved by its bone */
        for (int r = 0; r < 3; r++) {
            const ins_real *g = bones + 12 * j + 4 * r;
            joint[j][r] = g[0] * rest[j][0] + g[1] * rest[j][1] + g[2] * rest[j][2] + g[3];
            lo[r] = fminf(lo[r], joint[j][r] - 2 * RADIUS);
            hi[r] = fmaxf(hi[r], joint[j][r] + 2 * RADIUS);
        }
    for (int i = 0; i < n; i++) {
        float *x = pts + 3 * i;
        if (i < n / 2) { /* RADIUS (jittered) from a point of a bone, any way: on or in the skin */
            int b = 1 + (int)(uniform() * (J - 1));
            float t = uniform(), d[3] = {normal(), normal(), normal()}, off = RADIUS + 0.03f * normal();
            float len = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) + 1e-12f;
            for (int k = 0; k < 3; k++)
                x[k] = joint[parents[b]][k] + t * (joint[b][k] - joint[parents[b]][k]) + off * d[k] / len;
        } else
            for (int k = 0; k < 3; k++) x[k] = lo[k] + uniform() * (hi[k] - lo[k]);
        labels[i] = skeleton_distance(joint, x) < RADIUS;
    }
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s OUT.safetensors\n", argv[0]);
        return 2;
    }
    ins_config cfg;
    ins_model *m = NULL;
    ins_status s = ins_config_preset(&cfg, INS_PRESET_TINY, INS_VARIANT_INS, J);
    cfg.bootstrap_steps = STEPS / 3;  /* the preset's 500 are meant for longer runs */
    cfg.points_per_batch = 1024;      /* a light batch, so the example takes seconds */
    if (!s) s = ins_model_create(&m, &cfg, /*seed*/ 1, &rest[0][0], parents);
    /* As the trainer does: model units make the body 1.7 tall around the root joint, and
     * the reach (how far the surface is from the bones) bounds the box tools search. */
    if (!s) s = ins_model_set_normalization(m, rest[0], 1.7f / (rest[J - 1][1] + 2 * RADIUS));
    if (!s) s = ins_model_set_reach(m, RADIUS);
    if (s) {
        fprintf(stderr, "model: %s\n", ins_last_error());
        ins_model_free(m);
        return 1;
    }
    printf("tiny model, %d bones, %zu parameters\n", J, ins_model_num_params(m));

    /* Each step: cfg.batch_frames frames of cfg.points_per_batch / frames points each. */
    int B = cfg.batch_frames, N = cfg.points_per_batch / B;
    ins_real *bones = malloc(sizeof(ins_real) * B * J * 12), *pts = malloc(sizeof(ins_real) * B * N * 3),
             *labels = malloc(sizeof(ins_real) * B * N);
    if (!bones || !pts || !labels) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    /* Root finding starts from every bone (the trainer takes cfg.train_init_bones of them,
     * here all four); training combines the candidates by SNARF's softmax (BLEND). */
    ins_query_opts qo = {.combine = INS_COMBINE_BLEND};
    double first = 0, last = 0;
    for (int step = 1; step <= STEPS && !s; step++) {
        for (int f = 0; f < B; f++) {
            bend(poses[(int)(uniform() * N_POSES)], bones + f * J * 12);
            sample_frame(bones + f * J * 12, pts + f * N * 3, labels + f * N, N);
        }
        double loss, boot_occ = 0, boot_w = 0, grad_norm;
        ins_model_zero_grad(m); /* the backward passes add to the gradient */
        s = ins_loss_backward(m, B, bones, pts, labels, N, &qo, &loss, NULL);
        if (!s && step <= cfg.bootstrap_steps) /* SNARF's bootstrap: a body along the bones */
            s = ins_bootstrap_backward(m, B, bones, (uint64_t)step, &boot_occ, &boot_w);
        if (!s) s = ins_adam_step(m, &grad_norm);
        if (s) break;
        if (step <= 20) first += loss / 20;
        if (step > STEPS - 20) last += loss / 20;
        if (step % 50 == 0 || step == 1)
            printf("step %3d  loss %.4f  grad norm %6.3f  bootstrap %.4f\n", step, loss, grad_norm,
                   INS_BOOTSTRAP_OCC_WEIGHT * boot_occ + INS_BOOTSTRAP_SKIN_WEIGHT * boot_w);
    }
    if (!s) s = ins_checkpoint_save(m, argv[1]);
    ins_model_free(m);
    free(bones), free(pts), free(labels);
    if (s) {
        fprintf(stderr, "training: %s\n", ins_last_error());
        return 1;
    }
    printf("mean loss of the first 20 steps %.4f, of the last 20 %.4f; saved %s\n", first, last, argv[1]);
    if (last < 0.7 * first) return 0;
    fprintf(stderr, "the loss did not fall enough (wanted below 70%% of the start)\n");
    return 1;
}
