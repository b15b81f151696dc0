/* Reading a whole file into memory, for formats whose decoders take a buffer. */
#include "ins_io_impl.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

ins_io_status ins_io_file_read(ins_io_buffer *out, const char *path)
{
    INS_IO_ASSERT(out && path);
    memset(out, 0, sizeof *out);
    FILE *f = fopen(path, "rb");
    if (!f) {
        return ins_io_fail(INS_IO_STATUS_IO_ERROR, "%s: %s", path, strerror(errno));
    }
    /* Grow by doubling rather than trusting a size from fseek/ftell: works on pipes
     * and on files that change while we read. */
    size_t cap = 1 << 16, size = 0;
    uint8_t *data = malloc(cap);
    while (data) {
        size += fread(data + size, 1, cap - size, f);
        if (size < cap) {
            break;
        }
        uint8_t *bigger = cap <= SIZE_MAX / 2 ? realloc(data, cap * 2) : NULL;
        if (!bigger) {
            free(data);
            data = NULL;
            break;
        }
        data = bigger;
        cap *= 2;
    }
    int failed = ferror(f);
    fclose(f);
    if (!data) {
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory reading the file", path);
    }
    if (failed) {
        free(data);
        return ins_io_fail(INS_IO_STATUS_IO_ERROR, "%s: read failed", path);
    }
    out->data = data;
    out->size = size;
    return INS_IO_STATUS_OK;
}
