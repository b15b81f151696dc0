/* Status names, the per-thread message of the last failure, and option defaults. */
#include "ins_sample_impl.h"

#include <omp.h>
#include <stdarg.h>

static _Thread_local char last_error[512];

const char *ins_sample_status_str(ins_sample_status status)
{
    switch (status) {
    case INS_SAMPLE_STATUS_OK: return "ok";
    case INS_SAMPLE_STATUS_INVALID: return "invalid input";
    case INS_SAMPLE_STATUS_TOO_OPEN: return "mesh has holes too large to label";
    case INS_SAMPLE_STATUS_IO_ERROR: return "input/output error";
    case INS_SAMPLE_STATUS_BAD_FILE: return "bad cache file";
    case INS_SAMPLE_STATUS_STALE: return "cache is stale";
    case INS_SAMPLE_STATUS_NO_MEMORY: return "out of memory";
    }
    return "unknown status";
}

const char *ins_sample_last_error(void)
{
    return last_error;
}

ins_sample_status ins_sample_fail(ins_sample_status status, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(last_error, sizeof last_error, fmt, ap);
    va_end(ap);
    return status;
}

ins_sample_status sample_params_resolve(sample_params *p, const ins_sample_options *options)
{
    static const ins_sample_options zero;
    const ins_sample_options *o = options ? options : &zero;
    p->num_points = o->num_points ? o->num_points : INS_SAMPLE_DEFAULT_POINTS;
    p->seed = o->seed;
    p->sigma = o->sigma;
    p->box_scale = o->box_scale != 0 ? o->box_scale : INS_SAMPLE_DEFAULT_BOX_SCALE;
    p->candidate_ratio =
        o->candidate_ratio ? o->candidate_ratio : INS_SAMPLE_DEFAULT_CANDIDATE_RATIO;
    p->winding_beta = o->winding_beta != 0 ? o->winding_beta : INS_SAMPLE_DEFAULT_WINDING_BETA;
    p->num_threads = o->num_threads > 0 ? o->num_threads : omp_get_max_threads();

    if (p->num_points < 2 || p->num_points > ((size_t)1 << 32)) {
        return ins_sample_fail(INS_SAMPLE_STATUS_INVALID,
                               "num_points %zu: need 2 .. 2^32 (one of each kind at least)",
                               p->num_points);
    }
    if (!(p->sigma >= 0) || !isfinite(p->sigma)) {
        return ins_sample_fail(INS_SAMPLE_STATUS_INVALID,
                               "sigma %g: need a finite value >= 0 (0: automatic)", p->sigma);
    }
    if (!(p->box_scale > 0) || !isfinite(p->box_scale)) {
        return ins_sample_fail(INS_SAMPLE_STATUS_INVALID, "box_scale %g: need a finite value > 0",
                               p->box_scale);
    }
    if (p->candidate_ratio < 2 || p->candidate_ratio > 64) {
        return ins_sample_fail(INS_SAMPLE_STATUS_INVALID, "candidate_ratio %d: need 2 .. 64",
                               p->candidate_ratio);
    }
    if (!(p->winding_beta >= 1)) { /* INFINITY is allowed: the exact sum */
        return ins_sample_fail(INS_SAMPLE_STATUS_INVALID, "winding_beta %g: need >= 1",
                               p->winding_beta);
    }
    return INS_SAMPLE_STATUS_OK;
}
