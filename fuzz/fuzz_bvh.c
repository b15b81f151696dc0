/* libFuzzer: BVH motion capture (ins_io_bvh_read), then what synth does with a clip: bone
 * transforms of the first and last frames. */
#include <stdlib.h>

#include "fuzz_common.h"
#include "ins_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_write_file("clip.bvh", data, size);
    ins_io_skeleton sk;
    ins_io_motion mo;
    /* The second pass scales to a height, as synth does for CMU clips. */
    ins_io_bvh_options opts[2] = {{0}, {.height = 1.7, .ignore_extra_frames = 1}};
    for (int pass = 0; pass < 2; pass++) {
        if (ins_io_bvh_read(path, &opts[pass], &sk, &mo) != INS_IO_STATUS_OK) continue;
        float *bones = malloc(sizeof(float) * 12 * (size_t)sk.num_joints);
        if (!bones) abort();
        for (int f = 0; f < mo.num_frames; f += mo.num_frames > 1 ? mo.num_frames - 1 : 1)
            (void)ins_io_motion_bones(&sk, &mo, f, bones);
        free(bones);
        ins_io_skeleton_free(&sk);
        ins_io_motion_free(&mo);
    }
    return 0;
}
