/* libFuzzer: a dataset directory's metadata (train/dataset.c): the input is dataset.json,
 * the separator FUZZ_SEPARATOR, then poses.safetensors. */
#include "fuzz_common.h"
#include "ins_train.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const uint8_t *json, *poses;
    size_t n_json, n_poses;
    fuzz_split(data, size, &json, &n_json, &poses, &n_poses);
    fuzz_write_file("dataset.json", json, n_json);
    fuzz_write_file("poses.safetensors", poses, n_poses);
    ins_dataset *d;
    if (ins_dataset_open(&d, fuzz_dir()) == INS_OK) {
        int F = ins_dataset_num_frames(d), J = ins_dataset_num_bones(d);
        volatile float sink = 0;
        for (int f = 0; f < F; f += F > 1 ? F - 1 : 1) {
            const float *b = ins_dataset_bones(d, f);
            for (int i = 0; i < 12 * J; i++) sink += b[i];
        }
        for (int j = 0; j < J; j++) sink += (float)ins_dataset_joint_name(d, j)[0] + ins_dataset_rest_joints(d)[3 * j];
        (void)sink;
        ins_dataset_free(d);
    }
    return 0;
}
