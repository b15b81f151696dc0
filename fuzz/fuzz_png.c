/* libFuzzer: PNG textures (ins_io_png_decode, libpng's simplified API). */
#include "ins_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ins_io_image8 image;
    if (ins_io_png_decode(data, size, &image) == INS_IO_STATUS_OK) {
        if (image.width < 1 || image.height < 1 || (image.num_channels != 3 && image.num_channels != 4))
            __builtin_trap();
        volatile uint8_t sink = image.pixels[(size_t)image.width * image.height * image.num_channels - 1];
        (void)sink;
        ins_io_image8_free(&image);
    }
    return 0;
}
