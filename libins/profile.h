/* Optional timers inside the libins passes, for bench/ins_profile (docs/PERFORMANCE.md,
 * "Where the time goes"). Off unless ins_prof_enable(1) or the environment has
 * INS_PROFILE=1; when off each hook is one load and a branch. They only read clocks, so
 * results are the same bits either way. Private to libins and its benches. */
#ifndef INS_PROFILE_H
#define INS_PROFILE_H

/* Parts of a pass. A part's own time excludes the parts and leaves timed inside it. */
typedef enum {
    INS_PROF_PARALLEL = 0, /* a pass's parallel region, timed on the calling thread */
    INS_PROF_TILE,         /* one tile of points, on the thread that ran it */
    INS_PROF_PIN_D_FWD,    /* query: x' = H_d(x_d) */
    INS_PROF_ROOTS,        /* Broyden's own work: initial guesses, updates, active lists */
    INS_PROF_LBS_EVAL,     /* one Broyden evaluation: LBS network, softmax, blend */
    INS_PROF_PIN_C_FWD,    /* H_c at the valid candidates */
    INS_PROF_OCC_FWD,      /* occupancy network at the valid candidates */
    INS_PROF_COMBINE,      /* candidates to one logit per point, outputs */
    INS_PROF_OCC_BWD,
    INS_PROF_PIN_C_BWD,
    INS_PROF_IMPLICIT,     /* LBS weights again, their Jacobian, J^-T per candidate */
    INS_PROF_LBS_BWD,      /* LBS network parameters at fixed roots */
    INS_PROF_PIN_D_BWD,
    INS_PROF_REPOSE_PIN_C_INV, /* repose: H_c^-1 */
    INS_PROF_REPOSE_LBS,       /* repose: weights and blend */
    INS_PROF_REPOSE_PIN_D_INV, /* repose: H_d^-1 */
    INS_PROF_POSE,         /* training: the pose code of every frame */
    INS_PROF_REDUCE,       /* training: gradient slots summed, bone encoder backward */
    INS_PROF_ADAM,         /* timed by the caller of ins_adam_step */
    INS_PROF_BOOTSTRAP,    /* timed by the caller of ins_bootstrap_backward */
    INS_PROF_BATCH,        /* timed by the caller: drawing a step's points */
    INS_PROF_PARTS
} ins_prof_part;

/* Leaves: time inside a part spent in BLAS products or elementwise activations. */
typedef enum { INS_PROF_GEMM = 0, INS_PROF_ACT, INS_PROF_KINDS } ins_prof_kind;

typedef struct {
    double seconds;                     /* wall time inside, every thread's summed */
    double self;                        /* less the parts and leaves inside */
    double cpu;                         /* thread CPU time (PARALLEL and TILE only) */
    double kind_seconds[INS_PROF_KINDS];/* leaves whose innermost part this is */
    double macs;                        /* multiply-adds of those products */
    long calls, rows;
} ins_prof_entry;

extern int ins_prof_enabled;
void ins_prof_enable(int on);
void ins_prof_reset(void);
/* Every thread's entries summed into out[INS_PROF_PARTS]. */
void ins_prof_read(ins_prof_entry *out);
const char *ins_prof_part_name(ins_prof_part p);

void ins_prof_begin_(ins_prof_part p, long rows);
void ins_prof_end_(ins_prof_part p);
double ins_prof_leaf_begin_(void);
void ins_prof_leaf_end_(ins_prof_kind k, double t0, double macs);

#define INS_PROF_BEGIN(p, rows) do { if (ins_prof_enabled) ins_prof_begin_(p, rows); } while (0)
#define INS_PROF_END(p) do { if (ins_prof_enabled) ins_prof_end_(p); } while (0)
/* A leaf: INS_PROF_LEAF_BEGIN(t); ...; INS_PROF_LEAF_END(t, kind, macs); */
#define INS_PROF_LEAF_BEGIN(t) double t = ins_prof_enabled ? ins_prof_leaf_begin_() : 0
#define INS_PROF_LEAF_END(t, k, macs) do { if (ins_prof_enabled) ins_prof_leaf_end_(k, t, macs); } while (0)

#endif
