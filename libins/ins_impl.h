/* Private to libins: layer kernels, module layouts and the model struct. */
#ifndef INS_IMPL_H
#define INS_IMPL_H

#include "ins.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define INS_ASSERT(c)                                                                    \
    do {                                                                                 \
        if (!(c)) {                                                                      \
            fprintf(stderr, "%s:%d: internal error: assertion '%s' failed\n", __FILE__,  \
                    __LINE__, #c);                                                       \
            abort();                                                                     \
        }                                                                                \
    } while (0)

/* Math in the precision of ins_real (the float build must not pay for double libm). */
#ifdef INS_DOUBLE
#define r_exp exp
#define r_log1p log1p
#define r_log log
#define r_fabs fabs
#define r_sin sin
#define r_cos cos
#define r_sqrt sqrt
#else
#define r_exp expf
#define r_log1p log1pf
#define r_log logf
#define r_fabs fabsf
#define r_sin sinf
#define r_cos cosf
#define r_sqrt sqrtf
#endif


/* Points per tile: the unit of parallel work. Fixed, so results do not depend on the
 * number of threads. 256 rather than 128: the small products pack a layer's weights once a
 * call, which 256 rows spread over twice the work (docs/PERFORMANCE.md, "The third day":
 * repose 4-7% and training 3-5% more points/s, the query unchanged). */
#define INS_TILE 256
/* Gradient accumulation slots: tile t adds into slot t % S, S = min(INS_GRAD_SLOTS, tiles),
 * each slot summed in tile order by one thread, slots summed in slot order. A slot is the
 * unit of parallel work in training: 16 of them keep two threads' ends of a step within a
 * tile or two of each other (8 left one thread idle for a tenth of a step). */
#define INS_GRAD_SLOTS 16

/* ---- scratch arena: chunked, so pointers stay valid while it grows ---------------------- */
typedef struct ins_chunk ins_chunk;
typedef struct {
    ins_chunk *head, *cur;
} ins_arena;
ins_real *ins_arena_alloc(ins_arena *a, size_t n);  /* uninitialised */
ins_real *ins_arena_zalloc(ins_arena *a, size_t n); /* zeroed */
void ins_arena_reset(ins_arena *a);
void ins_arena_free(ins_arena *a);
/* This thread's arena, kept between calls so the steady state allocates nothing. */
ins_arena *ins_thread_arena(void);

/* fn(ctx, arena, tile, start, len) for every tile of INS_TILE points of n, in parallel, the
 * arena (this thread's) reset for each tile. */
typedef void (*ins_tile_fn)(void *ctx, ins_arena *ar, long tile, long start, int len);
void ins_for_each_tile(long n, ins_tile_fn fn, void *ctx);
/* Free everything allocated after a mark (for loops that would otherwise grow the arena). */
typedef struct {
    ins_chunk *chunk;
    size_t used;
} ins_arena_mark;
ins_arena_mark ins_arena_save(const ins_arena *a);
void ins_arena_restore(ins_arena *a, ins_arena_mark m);

/* ---- layer kernels (layers.c): outputs first, then saved values, inputs, weights, sizes -- */

/* out[n,o] = in[n, :ix] * w[o, :ix]^T + bias[o]; w has row stride ldw >= ix. */
void ins_linear_forward(ins_real *out, const ins_real *in, const ins_real *w, int ldw,
                        const ins_real *bias, int n, int ix, int o);
/* din[n,ix] += dout * w (if din); dw[o, :ix] += dout^T in (if dw); db += sum dout (if db). */
void ins_linear_backward(ins_real *din, ins_real *dw, ins_real *db, const ins_real *dout,
                         const ins_real *in, const ins_real *w, int ldw, int n, int ix, int o);
/* sum[j] += m[r, j] over the n rows of m [n, cols], row by row. */
void ins_add_column_sums(ins_real *sum, const ins_real *m, int n, int cols);

void ins_softplus_forward(ins_real *out, const ins_real *pre, ins_real beta, size_t n);
/* dpre = dout * softplus'(pre) (overwrites) */
void ins_softplus_backward(ins_real *dpre, const ins_real *dout, const ins_real *pre,
                           ins_real beta, size_t n);
void ins_sine_forward(ins_real *out, const ins_real *pre, ins_real omega, size_t n);
void ins_sine_backward(ins_real *dpre, const ins_real *dout, const ins_real *pre,
                       ins_real omega, size_t n);
/* c[i] = cos(a[i]), s[i] = sin(a[i]): the coupling layers' rotations. */
void ins_sincos(ins_real *c, ins_real *s, const ins_real *a, size_t n);
/* Row-wise softmax of scale * logits. */
void ins_softmax_forward(ins_real *out, const ins_real *logits, ins_real scale, int n, int k);
void ins_softmax_backward(ins_real *dlogits, const ins_real *dout, const ins_real *out,
                          ins_real scale, int n, int k);

/* ---- MLP (mlp.c) ------------------------------------------------------------------------ */
typedef enum { INS_ACT_NONE = 0, INS_ACT_SOFTPLUS, INS_ACT_SINE } ins_act;

typedef struct {
    int in, out;
    size_t w, b;  /* offsets of weight [out, in] and bias [out] in the parameter buffer */
    int wn;       /* weight normalisation: w holds v, g the row gains [out]; W = g v / |v| */
    size_t g;
} ins_linear;

typedef struct {
    int n_layers;
    ins_linear lin[INS_MAX_MLP_LAYERS];
    int cond_dim;     /* the last cond_dim inputs of layer cond_layer are a per-call vector */
    int cond_layer;
    int skip_layer;   /* > 0: this layer's input is [previous output, MLP input] / sqrt 2 */
    ins_act act;      /* after every layer but the last */
    ins_act last_act; /* after the last layer */
    ins_real beta;    /* Softplus sharpness */
    ins_real omega;   /* sine frequency */
} ins_mlp;

/* Saved by the forward, per layer: its row input, effective weight, pre-activation, output. */
typedef struct {
    const ins_real *in[INS_MAX_MLP_LAYERS];
    const ins_real *w[INS_MAX_MLP_LAYERS];
    ins_real *pre[INS_MAX_MLP_LAYERS];
    ins_real *post[INS_MAX_MLP_LAYERS];
} ins_mlp_acts;

int ins_mlp_out(const ins_mlp *m);
/* in: [n, in - cond_dim]; cond: [cond_dim] or NULL when cond_dim == 0. Returns output [n,out]
 * (inside acts). Buffers come from the arena. */
const ins_real *ins_mlp_forward(ins_mlp_acts *acts, ins_arena *ar, const ins_real *P,
                                const ins_mlp *m, const ins_real *in, const ins_real *cond,
                                int n);
/* dout: [n, out]. Accumulates din [n, in-cond] (if din), parameter grads into G (if G),
 * and dcond [cond_dim] (if dcond). */
void ins_mlp_backward(ins_real *din, ins_real *G, ins_real *dcond, const ins_real *dout,
                      const ins_mlp_acts *acts, ins_arena *ar, const ins_real *P,
                      const ins_mlp *m, const ins_real *in, const ins_real *cond, int n);

/* ---- modules --------------------------------------------------------------------------- */
typedef enum { INS_COUPLING_2D = 0, INS_COUPLING_1D } ins_coupling_kind;

typedef struct {
    ins_coupling_kind kind;
    int axis;        /* 2D: conditioning coordinate c (rotates the other two);
                        1D: translated coordinate c (conditioned on the other two) */
    ins_mlp embed;   /* conditioning coordinate(s) -> embed_dim, sine */
    ins_mlp map_r;   /* 2D only: [embed, z] -> angle */
    ins_mlp map_t;   /* [embed, z] -> translation (2 for 2D, 1 for 1D) */
} ins_coupling;

typedef struct {
    int n_layers;
    ins_coupling layer[INS_MAX_PIN_LAYERS];
} ins_pin;

/* Saved values of one PIN forward over n rows. */
typedef struct {
    ins_real *x[INS_MAX_PIN_LAYERS];  /* input of each layer [n,3] */
    ins_real *cond[INS_MAX_PIN_LAYERS]; /* conditioning input [n,1|2] */
    ins_mlp_acts embed[INS_MAX_PIN_LAYERS], map_r[INS_MAX_PIN_LAYERS], map_t[INS_MAX_PIN_LAYERS];
} ins_pin_acts;

/* y = H(x); acts may be NULL when no backward follows. y may equal x. */
void ins_pin_forward(ins_real *y, ins_pin_acts *acts, ins_arena *ar, const ins_real *P,
                     const ins_pin *pin, const ins_real *z, const ins_real *x, int n);
/* x = H^-1(y). */
void ins_pin_inverse(ins_real *x, ins_arena *ar, const ins_real *P, const ins_pin *pin,
                     const ins_real *z, const ins_real *y, int n);
/* dx [n,3] = dy J (overwrite; may alias dy); parameter grads into G; dz accumulated. */
void ins_pin_backward(ins_real *dx, ins_real *G, ins_real *dz, const ins_real *dy,
                      const ins_pin_acts *acts, ins_arena *ar, const ins_real *P,
                      const ins_pin *pin, const ins_real *z, int n);

/* LBS network and skinning (lbs.c). */
/* Its bones are the skinning joints (ins_model_create_skin), K of them: bone b moves as
 * the pose's transform of skeleton joint joint[b]. */
typedef struct {
    int n_bones;            /* K */
    int rigid;              /* no network: one-hot nearest bone of the rest skeleton */
    ins_mlp net;            /* q -> K logits */
    ins_real scale;         /* softmax scale */
    const int *joint;         /* [K] the skeleton joint of each bone */
    const float *rest_joints; /* [K,3] the skinning skeleton's rest joints (rigid) */
    const int *parents;       /* [K] its parents, -1 for a root (rigid) */
} ins_lbs;

/* The bone of the skeleton (joints [J,3], parents [J]) nearest to q: bone b owns its joint
 * and the segments to its children (lbs.c). */
int ins_nearest_bone(const float *joints, const int *parents, int J, const ins_real *q);

typedef struct {
    ins_mlp_acts net;
    ins_real *w;            /* [n, K] skinning weights */
} ins_lbs_acts;

/* Skinning weights w(q) [n,K] (inside acts). */
const ins_real *ins_lbs_weights(ins_lbs_acts *acts, ins_arena *ar, const ins_real *P,
                                const ins_lbs *l, const ins_real *q, int n);
/* xp[n,3] = sum_b w_b B_joint[b] q; also A[n,9] = sum_b w_b R_joint[b] if A != NULL.
 * bones: the pose's, [J][12] by skeleton joint; w [n,K]. */
void ins_lbs_blend(ins_real *xp, ins_real *A, const ins_real *w, const ins_real *q,
                   const ins_real (*bones)[12], const int *joint, int n, int K);
/* Full Jacobian d LBS / d q [n,9] (row-major 3x3) at q, including the weights' change. */
void ins_lbs_jacobian(ins_real *Jac, const ins_lbs_acts *acts, ins_arena *ar,
                      const ins_real *P, const ins_lbs *l, const ins_real *q,
                      const ins_real (*bones)[12], int n);
/* Backward of xp = LBS(q) into the LBS network parameters with q held fixed. */
void ins_lbs_backward_params(ins_real *G, const ins_real *dxp, const ins_lbs_acts *acts,
                             ins_arena *ar, const ins_real *P, const ins_lbs *l,
                             const ins_real *q, const ins_real (*bones)[12], int n);

/* Broyden root finding of LBS(q) = xp (broyden.c). */
typedef struct {
    ins_real tol;
    int max_iter;
    ins_real merge_dist; /* > 0: a candidate that starts, or comes, this close to another of
                            its point (largest coordinate difference) takes that one's root */
} ins_broyden_opts;
/* For each of the n targets xp and each of the k init bones: q [n*k,3], valid [n*k],
 * iterations summed into *iters. */
void ins_broyden_solve(ins_real *q, unsigned char *valid, long *iters, ins_arena *ar,
                       const ins_real *P, const ins_lbs *l, const ins_real (*bones)[12],
                       const ins_real (*bones_inv)[12], const ins_real *xp, int n,
                       const int *init, int k, const ins_broyden_opts *o);

/* ---- the model ------------------------------------------------------------------------- */
#define INS_MAX_TENSORS 512

struct ins_model {
    ins_config cfg;
    size_t n_params;
    ins_real *params, *grads, *adam_m, *adam_v;
    long step;
    int n_tensors;
    ins_tensor_info tensors[INS_MAX_TENSORS];
    size_t part_params[INS_PART_COUNT];
    /* modules */
    ins_mlp bone_mlp;     /* per-bone 9 -> bone_feat */
    ins_mlp bone_out;     /* J*bone_feat -> pose_dim */
    ins_pin pin_c, pin_d;
    ins_lbs lbs;
    ins_mlp occ;
    ins_real *slot_grads; /* [slot_cap, n_params], grown on a backward that needs more */
    int slot_cap;
    float rest_joints[INS_MAX_BONES * 3];
    int parents[INS_MAX_BONES];
    /* model coordinates (canonical): x_model = norm[3] * (x - norm[0..2]) */
    float norm[4]; /* centre x, y, z and scale */
    float reach;   /* ins_model_set_reach; 0: unknown */
    double progress; /* ins_model_set_progress */
    float model_joints[INS_MAX_BONES * 3]; /* rest joints in model coordinates */
    /* the skinning joints (ins_model_create_skin): the LBS network's K bones */
    int n_skin;                          /* K */
    int skin_joint[INS_MAX_BONES];       /* [K] ascending skeleton joints */
    int skin_of[INS_MAX_BONES];          /* [J] bone of a joint's nearest skinning ancestor
                                            (itself when it is one) */
    int skin_parents[INS_MAX_BONES];     /* [K] the skinning skeleton's parent bones */
    float skin_model_joints[INS_MAX_BONES * 3]; /* [K,3] their model_joints */
};

/* Checks skin_joint (ascending joint indices) and derives skin_of and skin_parents from it
 * and the parents; INS_ERR_INVALID for a bad index or a joint with no skinning ancestor (a
 * root left out). */
ins_status ins_model_skin_derive(ins_model *m);

int ins_model_uses_pose_code(const ins_model *m);
/* The rest pose (every bone the identity), prepared: for calls whose pose is NULL. */
ins_status ins_rest_pose_prepare(ins_pose *pose, const ins_model *m);
/* Parents in -1..J-1 and no cycles. */
ins_status ins_skeleton_check(const int *parents, int J);
/* Bone encoder backward (pose.c): parameter grads from dz [pose_dim] of a prepared pose. */
void ins_bone_encoder_backward(ins_real *G, const ins_real *dz, const ins_pose *pose,
                               const ins_model *m);

/* Between the user's coordinates and the model's (geometry.c): canonical points [n,3]. */
ins_real *ins_canonical_to_model(ins_arena *ar, const ins_model *m, const ins_real *x, int n);
void ins_canonical_to_user(ins_real *x, const ins_model *m, int n);
/* out[n,3] = A in (any 3x4 affine A; out may equal in). */
void ins_affine_apply_n(ins_real *out, const ins_real *A, const ins_real *in, int n);

/* Small 3x3 / rigid helpers (geometry.c). */
int ins_mat3_inverse(ins_real *inv, const ins_real *a); /* 0 if singular */
void ins_rigid_inverse(ins_real *inv, const ins_real *b);
void ins_rigid_apply(ins_real *out, const ins_real *b, const ins_real *p);

/* Deterministic random numbers (rng.c). */
typedef struct { uint64_t s; } ins_rng;
uint64_t ins_rng_next(ins_rng *r);
double ins_rng_uniform(ins_rng *r); /* [0,1) */
double ins_rng_normal(ins_rng *r);  /* standard normal */

#endif
