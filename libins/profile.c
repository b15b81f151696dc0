/* Optional timers of the passes (profile.h): a stack of open parts per thread, so a part's
 * own time excludes what is timed inside it, and one row of sums per OpenMP thread, so
 * threads never share a counter. They assume libins is driven from one application thread
 * (as ins and the benches drive it; enable before the work starts): two application
 * threads outside an OpenMP team would both count into row 0 (the timers race, not the
 * results). */
#include "profile.h"

#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MAX_THREADS 64
#define MAX_DEPTH 16

int ins_prof_enabled;

typedef struct {
    int part; /* -1: nothing (too deep) */
    double t0, cpu0, child;
} frame;

static _Thread_local struct {
    int depth;
    frame f[MAX_DEPTH];
} stack;

/* one cache-aligned row per thread */
static struct {
    _Alignas(64) ins_prof_entry e[INS_PROF_PARTS];
} rows[MAX_THREADS];

static const char *const names[] = {
    "parallel region", "tile",          "H_d forward",   "Broyden updates", "LBS evaluation",
    "H_c forward",     "occupancy fwd", "combine",       "occupancy bwd",   "H_c backward",
    "implicit J^-T",   "LBS net bwd",   "H_d backward",  "H_c inverse",     "LBS weights+blend",
    "H_d inverse",     "pose code",     "slot reduce",   "Adam",            "bootstrap",
    "batch drawing"};
_Static_assert(sizeof names / sizeof *names == INS_PROF_PARTS, "a name for every part");

static double wall(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static double thread_cpu(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static ins_prof_entry *entry(int part)
{
    int t = omp_get_thread_num();
    return t < MAX_THREADS ? &rows[t].e[part] : NULL;
}

/* the per-thread CPU clock is a system call: only on the coarse parts */
static int wants_cpu(int part)
{
    return part == INS_PROF_PARALLEL || part == INS_PROF_TILE;
}

void ins_prof_begin_(ins_prof_part p, long n)
{
    if (stack.depth >= MAX_DEPTH) {
        stack.depth++;
        return;
    }
    frame *f = &stack.f[stack.depth++];
    f->part = p;
    f->child = 0;
    f->t0 = wall();
    /* inside the wall window: a thread descheduled in this system call is off the CPU in
       the part, not missing between parts */
    f->cpu0 = wants_cpu(p) ? thread_cpu() : 0;
    ins_prof_entry *e = entry(p);
    if (e) e->calls++, e->rows += n;
}

void ins_prof_end_(ins_prof_part p)
{
    double cpu1 = wants_cpu(p) && stack.depth > 0 ? thread_cpu() : 0, t1 = wall();
    if (stack.depth <= 0) return; /* enabled between a begin and its end */
    if (stack.depth-- > MAX_DEPTH) return;
    frame *f = &stack.f[stack.depth];
    if (f->part != (int)p) { /* switched on or off inside a part: start afresh */
        stack.depth = 0;
        return;
    }
    double dt = t1 - f->t0;
    ins_prof_entry *e = entry(p);
    if (e) {
        e->seconds += dt;
        e->self += dt - f->child;
        if (wants_cpu(p)) e->cpu += cpu1 - f->cpu0;
    }
    if (stack.depth > 0 && stack.depth <= MAX_DEPTH) stack.f[stack.depth - 1].child += dt;
}

double ins_prof_leaf_begin_(void)
{
    return wall();
}

void ins_prof_leaf_end_(ins_prof_kind k, double t0, double macs)
{
    if (t0 == 0 || stack.depth <= 0 || stack.depth > MAX_DEPTH) return; /* outside every part */
    double dt = wall() - t0;
    frame *f = &stack.f[stack.depth - 1];
    f->child += dt;
    ins_prof_entry *e = entry(f->part);
    if (e) e->kind_seconds[k] += dt, e->macs += macs;
}

void ins_prof_enable(int on)
{
    ins_prof_enabled = on;
}

void ins_prof_reset(void)
{
    memset(rows, 0, sizeof rows);
}

void ins_prof_read(ins_prof_entry *out)
{
    memset(out, 0, sizeof(ins_prof_entry) * INS_PROF_PARTS);
    for (int t = 0; t < MAX_THREADS; t++)
        for (int p = 0; p < INS_PROF_PARTS; p++) {
            const ins_prof_entry *e = &rows[t].e[p];
            ins_prof_entry *o = &out[p];
            o->seconds += e->seconds, o->self += e->self, o->cpu += e->cpu, o->macs += e->macs;
            o->calls += e->calls, o->rows += e->rows;
            for (int k = 0; k < INS_PROF_KINDS; k++) o->kind_seconds[k] += e->kind_seconds[k];
        }
}

const char *ins_prof_part_name(ins_prof_part p)
{
    return p >= 0 && p < INS_PROF_PARTS ? names[p] : "?";
}

/* INS_PROFILE=1 on any program: the sums on standard error at exit. */
static void print_at_exit(void)
{
    ins_prof_entry e[INS_PROF_PARTS];
    ins_prof_read(e);
    fprintf(stderr, "ins profile (INS_PROFILE): part, calls, seconds, own seconds, BLAS s, activations s, GFLOP/s in BLAS\n");
    for (int p = 0; p < INS_PROF_PARTS; p++)
        if (e[p].calls)
            fprintf(stderr, "  %-18s %9ld %9.3f %9.3f %9.3f %9.3f %7.1f\n", names[p], e[p].calls, e[p].seconds,
                    e[p].self, e[p].kind_seconds[INS_PROF_GEMM], e[p].kind_seconds[INS_PROF_ACT],
                    e[p].kind_seconds[INS_PROF_GEMM] > 0 ? 2e-9 * e[p].macs / e[p].kind_seconds[INS_PROF_GEMM] : 0);
}

__attribute__((constructor)) static void enable_from_environment(void)
{
    const char *v = getenv("INS_PROFILE");
    if (v && *v && strcmp(v, "0")) {
        ins_prof_enabled = 1;
        atexit(print_at_exit);
    }
}
