/* libFuzzer: JPEG textures (ins_io_jpeg_decode, libjpeg), as the glTF readers decode them. */
#include "ins_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ins_io_image8 image;
    if (ins_io_jpeg_decode(data, size, &image) == INS_IO_STATUS_OK) {
        if (image.width < 1 || image.height < 1 || image.num_channels != 3) __builtin_trap();
        volatile uint8_t sink = image.pixels[(size_t)image.width * image.height * 3 - 1];
        (void)sink;
        ins_io_image8_free(&image);
    }
    return 0;
}
