/* Status codes and the per-thread message of the last failure. */
#include "ins_impl.h"

#include <stdarg.h>
#include <string.h>

static _Thread_local char last_error[512];

const char *ins_status_str(ins_status s)
{
    switch (s) {
    case INS_OK: return "ok";
    case INS_ERR_INVALID: return "invalid input";
    case INS_ERR_IO: return "input/output error";
    case INS_ERR_FORMAT: return "bad file format";
    case INS_ERR_MISMATCH: return "file does not match";
    case INS_ERR_NOMEM: return "out of memory";
    case INS_ERR_NUMERIC: return "numerical failure";
    }
    return "unknown status";
}

const char *ins_last_error(void)
{
    return last_error[0] ? last_error : "no error";
}

ins_status ins_fail(ins_status s, const char *fmt, ...)
{
    /* through a copy: the arguments may include ins_last_error() itself */
    char msg[sizeof last_error];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    memcpy(last_error, msg, sizeof msg);
    return s;
}
