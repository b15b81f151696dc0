/* Status names, the per-thread last error message, and the contract-check abort. */
#include "ins_io_impl.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Per thread, so concurrent calls cannot overwrite each other's message. */
static _Thread_local char last_error[512];

const char *ins_io_status_str(ins_io_status status)
{
    switch (status) {
    case INS_IO_STATUS_OK: return "ok";
    case INS_IO_STATUS_IO_ERROR: return "I/O error";
    case INS_IO_STATUS_BAD_FILE: return "bad file";
    case INS_IO_STATUS_BAD_INPUT: return "bad input";
    case INS_IO_STATUS_UNSUPPORTED: return "unsupported";
    case INS_IO_STATUS_NO_MEMORY: return "out of memory";
    case INS_IO_STATUS_INTERNAL: return "internal error";
    }
    return "unknown status";
}

const char *ins_io_last_error(void)
{
    return last_error;
}

ins_io_status ins_io_fail(ins_io_status status, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vsnprintf(last_error, sizeof last_error, format, args);
    va_end(args);
    /* One line: a library message with a newline in it must not break that. */
    for (char *c = last_error; *c; c++) {
        if (*c == '\n' || *c == '\r') {
            *c = ' ';
        }
    }
    size_t n = strlen(last_error);
    while (n > 0 && last_error[n - 1] == ' ') {
        last_error[--n] = '\0';
    }
    return status;
}

void ins_io_assert_fail(const char *expr, const char *file, int line)
{
    fprintf(stderr, "%s:%d: ins_io: contract violated: %s\n", file, line, expr);
    abort();
}
