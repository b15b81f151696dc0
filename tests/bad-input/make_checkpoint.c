/* make_checkpoint OUT.safetensors [J]: a freshly initialised tiny INS model (seed 1, step 0)
 * on the toy dataset's skeleton (tests/train/make_toy_dataset.py: "root" at (0,-0.2,0),
 * "top" at (0,0.2,0)), or on a chain of J joints; the valid file the bad-input cases are
 * made from, written without the minutes of training a real one takes. */
#include <stdio.h>
#include <stdlib.h>

#include "ins.h"

int main(int argc, char **argv)
{
    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: make_checkpoint OUT.safetensors [JOINTS]\n");
        return 2;
    }
    int J = argc == 3 ? atoi(argv[2]) : 2;
    if (J < 1 || J > INS_MAX_BONES) {
        fprintf(stderr, "make_checkpoint: JOINTS must be 1..%d\n", INS_MAX_BONES);
        return 2;
    }
    int parents[INS_MAX_BONES];
    float rest[3 * INS_MAX_BONES];
    for (int j = 0; j < J; j++) {
        parents[j] = j - 1;
        rest[3 * j] = 0;
        rest[3 * j + 1] = J == 2 ? (j ? 0.2f : -0.2f) : -0.2f + 0.4f * (float)j / (float)(J - 1 ? J - 1 : 1);
        rest[3 * j + 2] = 0;
    }
    ins_config cfg;
    ins_model *m;
    ins_status s = ins_config_preset(&cfg, INS_PRESET_TINY, INS_VARIANT_INS, J);
    if (!s) s = ins_model_create(&m, &cfg, 1, rest, parents);
    if (!s) {
        s = ins_checkpoint_save(m, argv[1]);
        ins_model_free(m);
    }
    if (s) {
        fprintf(stderr, "make_checkpoint: %s\n", ins_last_error());
        return 1;
    }
    return 0;
}
