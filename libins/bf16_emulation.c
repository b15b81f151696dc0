/* bf16 operands for the products, emulated (bf16_emulation.h). */
#include "bf16_emulation.h"

#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static atomic_int on = -1; /* -1: not read yet */

void ins_bf16_emulation_force(int v) { atomic_store(&on, v != 0); }

int ins_bf16_emulated(void)
{
#ifdef INS_DOUBLE
    return 0;
#else
    int v = atomic_load(&on);
    if (v < 0) atomic_store(&on, v = getenv("INS_EMULATE_BF16") != NULL);
    return v;
#endif
}

static ins_real to_bf16(ins_real v)
{
    float f = (float)v;
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    if ((u & 0x7f800000u) != 0x7f800000u) /* infinities and NaN as they are */
        u = (u + 0x7fffu + ((u >> 16) & 1u)) & 0xffff0000u;
    memcpy(&f, &u, sizeof f);
    return f;
}

const ins_real *ins_bf16_rounded(const ins_real *a, int rows, int cols, int ld, ins_real **keep)
{
    *keep = malloc(sizeof(ins_real) * ((size_t)rows * ld + 1));
    if (!*keep) return a;
    for (int r = 0; r < rows; r++)
        for (int j = 0; j < cols; j++) (*keep)[(size_t)r * ld + j] = to_bf16(a[(size_t)r * ld + j]);
    return *keep;
}
