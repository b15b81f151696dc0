/* Float32 images as OpenEXR files, through OpenEXR 3's C API (OpenEXRCore).
 *
 * Scanline storage, ZIP compression (lossless, 16 rows per chunk). OpenEXR keeps
 * channels sorted by name, so both directions look channels up by name and never
 * rely on their order in the file.
 */
#include "ins_io_impl.h"

#include <openexr.h>

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* OpenEXR reports details through a callback on the failing thread; keep the last
 * one so our message can say more than the bare result code. */
static _Thread_local char exr_message[256];

static void on_exr_error(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    (void)ctxt;
    snprintf(exr_message, sizeof exr_message, "%s", msg ? msg : exr_get_default_error_message(code));
}

static const char *exr_why(exr_result_t rv)
{
    return exr_message[0] ? exr_message : exr_get_default_error_message(rv);
}

/* pwrite-like sink into the atomic file's stream (OpenEXR writes its chunk table
 * last, at an earlier offset, so writes are not strictly sequential). */
static int64_t write_to_stream(exr_const_context_t ctxt, void *user, const void *buffer,
                               uint64_t size, uint64_t offset, exr_stream_error_func_ptr_t error_cb)
{
    FILE *stream = user;
    if (fseeko(stream, (off_t)offset, SEEK_SET) != 0 || fwrite(buffer, 1, size, stream) != size) {
        error_cb(ctxt, EXR_ERR_WRITE_IO, "write failed");
        return -1;
    }
    return (int64_t)size;
}

static int find_channel(const char *const *names, int n, const char *name)
{
    for (int c = 0; c < n; c++) {
        if (strcmp(names[c], name) == 0) {
            return c;
        }
    }
    return -1;
}

static ins_io_status check_names(const char *path, const char *const *names, int n)
{
    if (n < 1 || n > INS_IO_IMAGE_MAX_CHANNELS) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: %d channels (want 1 to %d)", path, n,
                           INS_IO_IMAGE_MAX_CHANNELS);
    }
    for (int c = 0; c < n; c++) {
        INS_IO_ASSERT(names[c]);
        if (names[c][0] == '\0' || find_channel(names, c, names[c]) >= 0) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: channel name \"%s\" is empty or repeated",
                               path, names[c]);
        }
    }
    return INS_IO_STATUS_OK;
}

/* Writes every chunk of part 0 from `image`. */
static exr_result_t encode_chunks(exr_context_t ctx, const ins_io_image *image,
                                  const char *const *names)
{
    int32_t lines_per_chunk = 0;
    exr_result_t rv = exr_get_scanlines_per_chunk(ctx, 0, &lines_per_chunk);
    const int32_t pixel_stride = image->num_channels * (int32_t)sizeof(float);
    const int32_t line_stride = image->width * pixel_stride;
    for (int y = 0; rv == EXR_ERR_SUCCESS && y < image->height; y += lines_per_chunk) {
        exr_chunk_info_t chunk;
        exr_encode_pipeline_t encoder = EXR_ENCODE_PIPELINE_INITIALIZER;
        rv = exr_write_scanline_chunk_info(ctx, 0, y, &chunk);
        if (rv == EXR_ERR_SUCCESS) {
            rv = exr_encoding_initialize(ctx, 0, &chunk, &encoder);
        }
        if (rv != EXR_ERR_SUCCESS) {
            return rv;
        }
        const uint8_t *row = (const uint8_t *)(image->pixels + (size_t)y * image->width * image->num_channels);
        for (int i = 0; i < encoder.channel_count; i++) {
            exr_coding_channel_info_t *ch = &encoder.channels[i];
            int c = find_channel(names, image->num_channels, ch->channel_name);
            ch->user_pixel_stride = pixel_stride;
            ch->user_line_stride = line_stride;
            ch->user_bytes_per_element = sizeof(float);
            ch->user_data_type = EXR_PIXEL_FLOAT;
            ch->encode_from_ptr = row + (size_t)c * sizeof(float);
        }
        rv = exr_encoding_choose_default_routines(ctx, 0, &encoder);
        if (rv == EXR_ERR_SUCCESS) {
            rv = exr_encoding_run(ctx, 0, &encoder);
        }
        exr_result_t destroyed = exr_encoding_destroy(ctx, &encoder);
        if (rv == EXR_ERR_SUCCESS) {
            rv = destroyed;
        }
    }
    return rv;
}

ins_io_status ins_io_exr_write(const char *path, const ins_io_image *image,
                               const char *const *channel_names)
{
    INS_IO_ASSERT(path && image && channel_names);
    ins_io_status status = check_names(path, channel_names, image->num_channels);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    if (image->width < 1 || image->height < 1 || !image->pixels) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: empty image (%d x %d)", path,
                           image->width, image->height);
    }

    ins_io_atomic_file file;
    status = ins_io_atomic_open(&file, path);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = on_exr_error;
    init.user_data = file.stream;
    init.write_fn = write_to_stream;
    exr_message[0] = '\0';

    exr_context_t ctx = NULL;
    int part = 0;
    exr_result_t rv = exr_start_write(&ctx, path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv == EXR_ERR_SUCCESS) {
        rv = exr_add_part(ctx, "image", EXR_STORAGE_SCANLINE, &part);
    }
    if (rv == EXR_ERR_SUCCESS) {
        rv = exr_initialize_required_attr_simple(ctx, part, image->width, image->height,
                                                 EXR_COMPRESSION_ZIP);
    }
    for (int c = 0; rv == EXR_ERR_SUCCESS && c < image->num_channels; c++) {
        /* LINEAR: these are data (positions, colours), not perceptual values. */
        rv = exr_add_channel(ctx, part, channel_names[c], EXR_PIXEL_FLOAT, EXR_PERCEPTUALLY_LINEAR,
                             1, 1);
    }
    if (rv == EXR_ERR_SUCCESS) {
        rv = exr_write_header(ctx);
    }
    if (rv == EXR_ERR_SUCCESS) {
        rv = encode_chunks(ctx, image, channel_names);
    }
    /* exr_finish writes the chunk offset table, so its result matters too. */
    exr_result_t finished = ctx ? exr_finish(&ctx) : EXR_ERR_SUCCESS;
    if (rv == EXR_ERR_SUCCESS) {
        rv = finished;
    }
    if (rv != EXR_ERR_SUCCESS) {
        ins_io_atomic_abort(&file);
        return ins_io_fail(INS_IO_STATUS_IO_ERROR, "%s: cannot write OpenEXR: %s", path, exr_why(rv));
    }
    return ins_io_atomic_commit(&file);
}

/* Reads every chunk of part 0 into `out`, channels in the caller's order. */
static exr_result_t decode_chunks(exr_context_t ctx, const exr_attr_box2i_t *window,
                                  const char *const *names, ins_io_image *out)
{
    int32_t lines_per_chunk = 0;
    exr_result_t rv = exr_get_scanlines_per_chunk(ctx, 0, &lines_per_chunk);
    const int32_t pixel_stride = out->num_channels * (int32_t)sizeof(float);
    const int32_t line_stride = out->width * pixel_stride;
    for (int y = window->min.y; rv == EXR_ERR_SUCCESS && y <= window->max.y; y += lines_per_chunk) {
        exr_chunk_info_t chunk;
        exr_decode_pipeline_t decoder = EXR_DECODE_PIPELINE_INITIALIZER;
        rv = exr_read_scanline_chunk_info(ctx, 0, y, &chunk);
        if (rv == EXR_ERR_SUCCESS) {
            rv = exr_decoding_initialize(ctx, 0, &chunk, &decoder);
        }
        if (rv != EXR_ERR_SUCCESS) {
            return rv;
        }
        uint8_t *row = (uint8_t *)(out->pixels + (size_t)(chunk.start_y - window->min.y) *
                                                      out->width * out->num_channels);
        for (int i = 0; i < decoder.channel_count; i++) {
            exr_coding_channel_info_t *ch = &decoder.channels[i];
            int c = find_channel(names, out->num_channels, ch->channel_name);
            /* A channel nobody asked for stays NULL: OpenEXR then skips it. */
            ch->decode_to_ptr = c < 0 ? NULL : row + (size_t)c * sizeof(float);
            ch->user_pixel_stride = pixel_stride;
            ch->user_line_stride = line_stride;
            ch->user_bytes_per_element = sizeof(float);
            ch->user_data_type = EXR_PIXEL_FLOAT;
        }
        rv = exr_decoding_choose_default_routines(ctx, 0, &decoder);
        if (rv == EXR_ERR_SUCCESS) {
            rv = exr_decoding_run(ctx, 0, &decoder);
        }
        exr_result_t destroyed = exr_decoding_destroy(ctx, &decoder);
        if (rv == EXR_ERR_SUCCESS) {
            rv = destroyed;
        }
    }
    return rv;
}

/* Checks part 0 is a scanline image holding every wanted channel at full resolution. */
static ins_io_status check_layout(exr_context_t ctx, const char *path, const char *const *names,
                                  int num_channels)
{
    exr_storage_t storage;
    const exr_attr_chlist_t *channels = NULL;
    if (exr_get_storage(ctx, 0, &storage) != EXR_ERR_SUCCESS ||
        exr_get_channels(ctx, 0, &channels) != EXR_ERR_SUCCESS) {
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: OpenEXR header lacks storage or channels",
                           path);
    }
    if (storage != EXR_STORAGE_SCANLINE) {
        return ins_io_fail(INS_IO_STATUS_UNSUPPORTED, "%s: only scanline OpenEXR images are read",
                           path);
    }
    for (int c = 0; c < num_channels; c++) {
        int found = 0;
        for (int i = 0; i < channels->num_channels; i++) {
            const exr_attr_chlist_entry_t *e = &channels->entries[i];
            if (strcmp(e->name.str, names[c]) == 0) {
                found = 1;
                if (e->x_sampling != 1 || e->y_sampling != 1) {
                    return ins_io_fail(INS_IO_STATUS_UNSUPPORTED,
                                       "%s: channel \"%s\" is subsampled", path, names[c]);
                }
            }
        }
        if (!found) {
            return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: no channel named \"%s\"", path,
                               names[c]);
        }
    }
    return INS_IO_STATUS_OK;
}

/* 2^28 pixels: 16384 x 16384, or a vertex-animation texture of 100000 vertices x 2684 frames. */
#define INS_IO_EXR_MAX_PIXELS (1 << 28)

ins_io_status ins_io_exr_read(const char *path, const char *const *channel_names,
                              int num_channels, ins_io_image *out)
{
    INS_IO_ASSERT(path && channel_names && out);
    memset(out, 0, sizeof *out);
    ins_io_status status = check_names(path, channel_names, num_channels);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    FILE *probe = fopen(path, "rb"); /* a clear message for a missing file */
    if (!probe) {
        return ins_io_fail(INS_IO_STATUS_IO_ERROR, "%s: cannot open it", path);
    }
    fclose(probe);

    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = on_exr_error;
    exr_message[0] = '\0';
    exr_context_t ctx = NULL;
    exr_result_t rv = exr_start_read(&ctx, path, &init);
    if (rv != EXR_ERR_SUCCESS) {
        if (ctx) {
            exr_finish(&ctx);
        }
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: not a readable OpenEXR file: %s", path,
                           exr_why(rv));
    }
    status = check_layout(ctx, path, channel_names, num_channels);
    exr_attr_box2i_t window;
    if (status == INS_IO_STATUS_OK) {
        if (exr_get_data_window(ctx, 0, &window) != EXR_ERR_SUCCESS) {
            status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: no data window", path);
        }
    }
    if (status == INS_IO_STATUS_OK) {
        /* A header may claim any size: a few hundred bytes asking for gigabytes (found by
         * fuzz/fuzz_exr). Every chunk has an 8-byte entry in the offset table, which must
         * fit in the file, and no image here needs more than INS_IO_EXR_MAX_PIXELS. */
        int64_t w = (int64_t)window.max.x - window.min.x + 1;
        int64_t h = (int64_t)window.max.y - window.min.y + 1;
        int32_t chunks = 0;
        struct stat st;
        if (stat(path, &st) != 0 || exr_get_chunk_count(ctx, 0, &chunks) != EXR_ERR_SUCCESS ||
            chunks < 0 || (int64_t)chunks * 8 > (int64_t)st.st_size) {
            status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: OpenEXR header claims %lld chunks, "
                                 "more than the file holds (truncated or corrupt)", path,
                                 (long long)chunks);
        } else if (w > 0 && h > 0 && w * h > INS_IO_EXR_MAX_PIXELS) {
            status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: OpenEXR image of %lld x %lld pixels "
                                 "is larger than the %d this reader accepts (corrupt?)", path,
                                 (long long)w, (long long)h, INS_IO_EXR_MAX_PIXELS);
        } else if (w > 0 && h > 0) {
            /* Nor may a few chunks claim a window gigabytes wide (fuzz_exr again: 354 bytes
             * asking for 3 GB). Stored pixels take at least 2 bytes per channel (half):
             * uncompressed they must fit in the file; compressed, within a ratio of 2^16,
             * beyond what zlib (about 1000:1) reaches and generous for DWA on flat images. */
            exr_compression_t comp = EXR_COMPRESSION_NONE;
            exr_get_compression(ctx, 0, &comp);
            double stored = (double)w * h * num_channels * 2;
            double room = (double)st.st_size * (comp == EXR_COMPRESSION_NONE ? 1 : 65536);
            if (stored > room) {
                status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: OpenEXR image of %lld x %lld "
                                     "pixels cannot be stored in %lld bytes (truncated or corrupt)",
                                     path, (long long)w, (long long)h, (long long)st.st_size);
            }
        }
    }
    if (status == INS_IO_STATUS_OK) {
        int64_t w = (int64_t)window.max.x - window.min.x + 1;
        int64_t h = (int64_t)window.max.y - window.min.y + 1;
        out->pixels = (w > 0 && h > 0 && w <= INT32_MAX && h <= INT32_MAX)
                          ? calloc((size_t)(w * h), (size_t)num_channels * sizeof(float))
                          : NULL;
        out->width = (int)w;
        out->height = (int)h;
        out->num_channels = num_channels;
        if (!out->pixels) {
            status = ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: cannot hold a %lld x %lld image",
                                 path, (long long)w, (long long)h);
        }
    }
    if (status == INS_IO_STATUS_OK) {
        rv = decode_chunks(ctx, &window, channel_names, out);
        if (rv != EXR_ERR_SUCCESS) {
            status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: corrupt OpenEXR data: %s", path,
                                 exr_why(rv));
        }
    }
    exr_finish(&ctx);
    if (status != INS_IO_STATUS_OK) {
        ins_io_image_free(out);
    }
    return status;
}
