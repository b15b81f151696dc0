/* 8-bit PNG images through libpng.
 *
 * Writing uses libpng's classic API (so the sRGB chunk, filter and compression level
 * are ours to choose) into a growing memory buffer; the file writer then stores those
 * bytes atomically. Reading uses libpng's simplified API, which converts any PNG
 * (palette, grey, 16-bit, tRNS) to 8-bit RGB or RGBA, so callers see one layout.
 * libpng reports errors by longjmp; the handler keeps the message for ours.
 */
#include "ins_io_impl.h"

#include <png.h>

#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void ins_io_image8_free(ins_io_image8 *image)
{
    INS_IO_ASSERT(image);
    free(image->pixels);
    memset(image, 0, sizeof *image);
}

/* ---------------------------------------------------------------- encode */

typedef struct png_sink {
    ins_io_buffer buffer;
    size_t capacity;
    int out_of_memory;
    char message[256];
} png_sink;

static void sink_write(png_structp png, png_bytep data, size_t size)
{
    png_sink *sink = png_get_io_ptr(png);
    if (sink->buffer.size + size > sink->capacity) {
        size_t capacity = sink->capacity ? sink->capacity : 4096;
        while (capacity < sink->buffer.size + size) {
            capacity *= 2;
        }
        uint8_t *grown = realloc(sink->buffer.data, capacity);
        if (!grown) {
            sink->out_of_memory = 1;
            png_error(png, "out of memory");
        }
        sink->buffer.data = grown;
        sink->capacity = capacity;
    }
    memcpy(sink->buffer.data + sink->buffer.size, data, size);
    sink->buffer.size += size;
}

static void sink_flush(png_structp png)
{
    (void)png;
}

static void on_png_error(png_structp png, png_const_charp message)
{
    png_sink *sink = png_get_error_ptr(png);
    snprintf(sink->message, sizeof sink->message, "%s", message ? message : "libpng error");
    png_longjmp(png, 1);
}

static void on_png_warning(png_structp png, png_const_charp message)
{
    (void)png;
    (void)message; /* warnings (e.g. an unknown chunk) do not stop the write */
}

static ins_io_status check_image(const ins_io_image8 *image, const char *what)
{
    if (!image->pixels || image->width < 1 || image->height < 1) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: empty image (%d x %d)", what,
                           image->width, image->height);
    }
    if (image->num_channels != 1 && image->num_channels != 3 && image->num_channels != 4) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: %d channels (PNG takes 1, 3 or 4)", what,
                           image->num_channels);
    }
    if (image->width > 0x7fffffff / 4 / image->num_channels) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: image %d pixels wide is too wide", what,
                           image->width);
    }
    return INS_IO_STATUS_OK;
}

/* The libpng part, kept apart so nothing set before setjmp changes after it. */
static int encode_rows(png_sink *sink, const ins_io_image8 *image)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, sink, on_png_error,
                                              on_png_warning);
    if (!png) {
        snprintf(sink->message, sizeof sink->message, "cannot start libpng");
        return 0;
    }
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_write_struct(&png, NULL);
        snprintf(sink->message, sizeof sink->message, "cannot start libpng");
        return 0;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return 0;
    }
    static const int color_types[5] = {0, PNG_COLOR_TYPE_GRAY, 0, PNG_COLOR_TYPE_RGB,
                                       PNG_COLOR_TYPE_RGB_ALPHA};
    png_set_write_fn(png, sink, sink_write, sink_flush);
    png_set_IHDR(png, info, (png_uint_32)image->width, (png_uint_32)image->height, 8,
                 color_types[image->num_channels], PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    /* sRGB plus the matching gAMA/cHRM for readers that ignore sRGB. */
    png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_set_compression_level(png, 6);
    png_write_info(png, info);
    const size_t stride = (size_t)image->width * (size_t)image->num_channels;
    for (int y = 0; y < image->height; y++) {
        png_write_row(png, image->pixels + (size_t)y * stride);
    }
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return 1;
}

ins_io_status ins_io_png_encode(ins_io_buffer *out, const ins_io_image8 *image)
{
    INS_IO_ASSERT(out && image);
    memset(out, 0, sizeof *out);
    ins_io_status status = check_image(image, "PNG");
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    png_sink *sink = calloc(1, sizeof *sink);
    if (!sink) {
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "PNG: out of memory");
    }
    int ok = encode_rows(sink, image);
    if (!ok) {
        status = sink->out_of_memory
                     ? ins_io_fail(INS_IO_STATUS_NO_MEMORY, "PNG: out of memory encoding %d x %d",
                                   image->width, image->height)
                     : ins_io_fail(INS_IO_STATUS_INTERNAL, "PNG: cannot encode: %s", sink->message);
        ins_io_buffer_free(&sink->buffer);
    } else {
        *out = sink->buffer;
    }
    free(sink);
    return status;
}

ins_io_status ins_io_png_write(const char *path, const ins_io_image8 *image)
{
    INS_IO_ASSERT(path && image);
    ins_io_status status = check_image(image, path);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    ins_io_buffer bytes;
    status = ins_io_png_encode(&bytes, image);
    if (status == INS_IO_STATUS_OK) {
        status = ins_io_atomic_write(path, bytes.data, bytes.size);
    }
    ins_io_buffer_free(&bytes);
    return status;
}

/* ---------------------------------------------------------------- decode */

static ins_io_status decode_named(const uint8_t *data, size_t size, ins_io_image8 *out,
                                  const char *what)
{
    memset(out, 0, sizeof *out);
    static const uint8_t magic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (size < 8 || memcmp(data, magic, 8) != 0) {
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: not a PNG file (no PNG signature)", what);
    }
    png_image image;
    memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_memory(&image, data, size)) {
        ins_io_status status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: unreadable PNG header: %s",
                                           what, image.message);
        png_image_free(&image);
        return status;
    }
    const int alpha = (image.format & PNG_FORMAT_FLAG_ALPHA) != 0;
    image.format = alpha ? PNG_FORMAT_RGBA : PNG_FORMAT_RGB;
    const int channels = alpha ? 4 : 3;
    /* A 67-byte file may claim a million by a million pixels: refuse sizes no texture
     * here needs (2^28 pixels, 16384 x 16384) before allocating for them. */
    if (image.width < 1 || image.height < 1 || image.width > 0x7fffffff / 4 ||
        image.height > 0x7fffffff || (uint64_t)image.width * image.height > (1u << 28)) {
        png_image_free(&image);
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: PNG size %u x %u is out of range", what,
                           (unsigned)image.width, (unsigned)image.height);
    }
    uint8_t *pixels = calloc((size_t)image.width * image.height, (size_t)channels);
    if (!pixels) {
        png_image_free(&image);
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: cannot hold a %u x %u image", what,
                           (unsigned)image.width, (unsigned)image.height);
    }
    /* No background colour: alpha is kept, not composited. */
    if (!png_image_finish_read(&image, NULL, pixels, 0, NULL)) {
        ins_io_status status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: corrupt PNG data: %s",
                                           what, image.message);
        png_image_free(&image);
        free(pixels);
        return status;
    }
    out->pixels = pixels;
    out->width = (int)image.width;
    out->height = (int)image.height;
    out->num_channels = channels;
    png_image_free(&image);
    return INS_IO_STATUS_OK;
}

ins_io_status ins_io_png_decode(const uint8_t *data, size_t size, ins_io_image8 *out)
{
    INS_IO_ASSERT(out && (data || size == 0));
    return decode_named(data, size, out, "PNG");
}

ins_io_status ins_io_png_read(const char *path, ins_io_image8 *out)
{
    INS_IO_ASSERT(path && out);
    memset(out, 0, sizeof *out);
    ins_io_buffer bytes;
    ins_io_status status = ins_io_file_read(&bytes, path);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    status = decode_named(bytes.data, bytes.size, out, path);
    ins_io_buffer_free(&bytes);
    return status;
}
