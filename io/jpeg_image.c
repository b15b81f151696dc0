/* JPEG decoding through libjpeg (Debian's libjpeg-turbo), for glTF base-colour textures.
 *
 * libjpeg reports fatal errors through error_exit, which must not return: ours longjmps
 * back here with the message kept. Its warnings are not fatal: most are small damage real
 * files carry and decode through (extraneous bytes before a marker), but a file that ends
 * early would come back with its missing rows grey, so that one warning fails it too.
 */
#include "ins_io_impl.h"

#include <stdio.h> /* jpeglib.h needs FILE and size_t first */

#include <jerror.h>
#include <jpeglib.h>
#include <limits.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct jpeg_failure {
    struct jpeg_error_mgr base; /* first: libjpeg hands back a pointer to it */
    jmp_buf jump;
    char message[JMSG_LENGTH_MAX];
} jpeg_failure;

static void on_jpeg_error(j_common_ptr info)
{
    jpeg_failure *f = (jpeg_failure *)info->err;
    f->base.format_message(info, f->message);
    longjmp(f->jump, 1);
}

static void on_jpeg_message(j_common_ptr info, int level)
{
    if (level < 0 && info->err->msg_code == JWRN_JPEG_EOF) on_jpeg_error(info);
}

ins_io_status ins_io_jpeg_decode(const uint8_t *data, size_t size, ins_io_image8 *out)
{
    INS_IO_ASSERT(out && (data || size == 0));
    memset(out, 0, sizeof *out);
    if (size < 3 || data[0] != 0xff || data[1] != 0xd8 || data[2] != 0xff) {
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "JPEG: not a JPEG file (no SOI marker)");
    }
    if (size > ULONG_MAX) {
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "JPEG: %zu bytes is too large", size);
    }
    struct jpeg_decompress_struct info;
    jpeg_failure failure;
    /* volatile: assigned between setjmp and longjmp, read after the jump */
    uint8_t *volatile pixels = NULL;
    info.err = jpeg_std_error(&failure.base);
    failure.base.error_exit = on_jpeg_error;
    failure.base.emit_message = on_jpeg_message;
    failure.message[0] = '\0';
    if (setjmp(failure.jump)) {
        jpeg_destroy_decompress(&info);
        free(pixels);
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "JPEG: cannot decode: %s", failure.message);
    }
    jpeg_create_decompress(&info);
    jpeg_mem_src(&info, data, (unsigned long)size);
    jpeg_read_header(&info, TRUE);
    /* A few bytes may claim 65500 x 65500 pixels: refuse sizes no texture here needs
     * (2^28 pixels, as for PNG) before allocating for them. */
    if ((uint64_t)info.image_width * info.image_height > (1u << 28)) {
        unsigned w = info.image_width, h = info.image_height;
        jpeg_destroy_decompress(&info);
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "JPEG: size %u x %u is out of range", w, h);
    }
    info.out_color_space = JCS_RGB; /* grey and YCbCr become RGB; CMYK cannot (an error) */
    jpeg_start_decompress(&info);
    size_t stride = (size_t)info.output_width * 3;
    pixels = malloc(stride * info.output_height);
    if (!pixels) {
        unsigned w = info.output_width, h = info.output_height;
        jpeg_destroy_decompress(&info);
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "JPEG: cannot hold a %u x %u image", w, h);
    }
    while (info.output_scanline < info.output_height) {
        JSAMPROW row = pixels + stride * info.output_scanline;
        jpeg_read_scanlines(&info, &row, 1);
    }
    jpeg_finish_decompress(&info);
    out->pixels = pixels;
    out->width = (int)info.output_width;
    out->height = (int)info.output_height;
    out->num_channels = 3;
    jpeg_destroy_decompress(&info);
    return INS_IO_STATUS_OK;
}

/* The libjpeg part of the encoder, apart so nothing set before setjmp changes after it. */
static int encode_rows(struct jpeg_compress_struct *info, jpeg_failure *failure,
                       const ins_io_image8 *image, int quality, unsigned char **data,
                       unsigned long *size)
{
    if (setjmp(failure->jump)) return 0;
    jpeg_create_compress(info);
    jpeg_mem_dest(info, data, size);
    info->image_width = (JDIMENSION)image->width;
    info->image_height = (JDIMENSION)image->height;
    info->input_components = image->num_channels;
    info->in_color_space = image->num_channels == 1 ? JCS_GRAYSCALE : JCS_RGB;
    jpeg_set_defaults(info);
    jpeg_set_quality(info, quality, TRUE);
    jpeg_start_compress(info, TRUE);
    size_t stride = (size_t)image->width * image->num_channels;
    while (info->next_scanline < info->image_height) {
        JSAMPROW row = image->pixels + stride * info->next_scanline;
        jpeg_write_scanlines(info, &row, 1);
    }
    jpeg_finish_compress(info);
    return 1;
}

ins_io_status ins_io_jpeg_encode(ins_io_buffer *out, const ins_io_image8 *image, int quality)
{
    INS_IO_ASSERT(out && image);
    memset(out, 0, sizeof *out);
    if (!image->pixels || image->width < 1 || image->height < 1 || image->width > 65500 ||
        image->height > 65500 || (image->num_channels != 1 && image->num_channels != 3) ||
        quality < 1 || quality > 100) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                           "JPEG: cannot encode %d x %d x %d at quality %d (1 or 3 channels, "
                           "up to 65500 pixels a side, quality 1-100)",
                           image->width, image->height, image->num_channels, quality);
    }
    struct jpeg_compress_struct info;
    jpeg_failure failure;
    info.err = jpeg_std_error(&failure.base);
    failure.base.error_exit = on_jpeg_error;
    failure.message[0] = '\0';
    unsigned char *data = NULL;
    unsigned long size = 0;
    int ok = encode_rows(&info, &failure, image, quality, &data, &size);
    jpeg_destroy_compress(&info);
    if (!ok) {
        free(data);
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "JPEG: cannot encode: %s", failure.message);
    }
    out->data = data; /* jpeg_mem_dest's buffer is malloc'd: ins_io_buffer_free frees it */
    out->size = size;
    return INS_IO_STATUS_OK;
}
