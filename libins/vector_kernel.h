/* VECTOR_KERNEL: how libins builds its elementwise and narrow-product loops. Private to
 * libins. */
#ifndef INS_VECTOR_KERNEL_H
#define INS_VECTOR_KERNEL_H

#include <math.h>

#if defined(INS_DOUBLE)
#define VECTOR_KERNEL
#elif defined(__GNUC__) && !defined(__clang__)
/* These loops are most of the time outside the big products: clones for AVX-512
 * (x86-64-v4) and AVX2 + FMA (x86-64-v3) picked at load time from what the CPU reports.
 * Their exp, sin and cos are vector_math.h's inline ones, not libmvec calls. */
#define VECTOR_KERNEL \
    __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
/* clang (the fuzzers' build): no libmvec declarations, and its target_clones resolvers do
 * not link into the command line's static libraries; plain scalar kernels. */
#define VECTOR_KERNEL
#endif

#endif
