/* libFuzzer: OpenEXR images (ins_io_exr_read through OpenEXRCore): the first byte picks the
 * channels asked for (even: R G B A, odd: X Y Z as in vertex-animation textures). */
#include "fuzz_common.h"
#include "ins_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    static const char *const rgba[] = {"R", "G", "B", "A"}, *const xyz[] = {"X", "Y", "Z"};
    const char *path = fuzz_write_file("image.exr", data + 1, size - 1);
    ins_io_image image;
    int odd = data[0] & 1;
    if (ins_io_exr_read(path, odd ? xyz : rgba, odd ? 3 : 4, &image) == INS_IO_STATUS_OK) {
        volatile float sink = image.pixels[(size_t)image.width * image.height * image.num_channels - 1];
        (void)sink;
        ins_io_image_free(&image);
    }
    return 0;
}
