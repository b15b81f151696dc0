/* Private helpers shared by the files of ins_texprop. */
#ifndef INS_TEXPROP_IMPL_H
#define INS_TEXPROP_IMPL_H

#include "ins_texprop.h"
#include "ins_io.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#define TEXPROP_ASSERT(c)                                                                   \
    do {                                                                                    \
        if (!(c)) {                                                                         \
            fprintf(stderr, "%s:%d: assertion failed: %s\n", __FILE__, __LINE__, #c);      \
            abort();                                                                        \
        }                                                                                   \
    } while (0)

/* io's status and message as ins's (export.c). */
ins_status ins_texprop_io_fail(ins_io_status s);
/* A monotonic clock in seconds (export.c). */
double ins_texprop_now_seconds(void);
/* A file's size in bytes, 0 when it cannot be read (export.c). */
uint64_t ins_texprop_file_size(const char *path);

#endif
