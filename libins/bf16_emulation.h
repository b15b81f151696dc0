/* bfloat16 products emulated on any CPU, to measure what a bf16 path would cost in
 * accuracy (docs/PERFORMANCE.md): with INS_EMULATE_BF16 set in the environment, the float
 * build rounds every linear layer's product operands to bf16 (8 significant bits, nearest,
 * ties to even) and multiplies them in float, as AVX512-BF16 and AMX do with float
 * accumulation. Off by default; the double build has no such mode. Private to libins. */
#ifndef INS_BF16_EMULATION_H
#define INS_BF16_EMULATION_H

#include "ins.h"

/* Whether INS_EMULATE_BF16 is set (read once), or what ins_bf16_emulation_force said. */
int ins_bf16_emulated(void);
/* For tests: on (1) or off (0) whatever the environment says. */
void ins_bf16_emulation_force(int on);

/* a [rows, cols] (row stride ld) rounded to bf16 into a new array, returned and kept in
 * *keep for the caller to free; a itself where memory runs out (the product then runs in
 * float). */
const ins_real *ins_bf16_rounded(const ins_real *a, int rows, int cols, int ld, ins_real **keep);

#endif
