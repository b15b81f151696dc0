/* The model and inputs ins_bench and ins_profile measure: a 24-bone (SMPL-sized) chain
 * with side branches, random rotations of up to 0.5 rad per bone. */
#ifndef BENCH_MODEL_H
#define BENCH_MODEL_H

#include "ins_impl.h"

#define BENCH_BONES 24

/* Bone transforms [BENCH_BONES][3x4]: a random rotation and a translation of up to 0.1. */
void bench_random_pose(ins_real (*b)[12], ins_rng *r);
/* A rest skeleton up the y axis: joints [BENCH_BONES,3], parents [BENCH_BONES]. */
void bench_skeleton(float *joints, int *parents);

#endif
