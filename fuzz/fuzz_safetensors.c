/* libFuzzer: safetensors files (ins_st_read: header JSON, dtypes, shapes, byte ranges) and
 * checkpoints (ins_checkpoint_load: config, tensors, CRC, skeleton). */
#include <string.h>

#include "fuzz_common.h"
#include "ins.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_write_file("model.safetensors", data, size);
    ins_st_file *f;
    if (ins_st_read(&f, path) == INS_OK) {
        /* Touch every byte a caller could be given, as readers copy tensors whole. */
        static const char *names[] = {"bones", "weights", "uv", "skeleton.parents", "skeleton.rest_joints"};
        volatile uint8_t sink = 0;
        for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
            ins_st_tensor t;
            if (!ins_st_get(f, names[i], &t)) continue;
            const uint8_t *b = t.data;
            for (size_t k = 0; k < t.bytes; k++) sink ^= b[k];
        }
        (void)ins_st_meta(f, "format");
        (void)sink;
        ins_st_free(f);
    }
    ins_model *m;
    if (ins_checkpoint_load(&m, path) == INS_OK) ins_model_free(m);
    return 0;
}
