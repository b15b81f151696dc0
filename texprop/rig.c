/* The learned character as a skinned glTF rig: the canonical mesh bound to the model's
 * rest skeleton with the LBS network's weights, a motion as joint rotations, and what the
 * PINs add beyond LBS as a few morph targets (pose correctives). DESIGN.md "rig-glb". */
#include "texprop_impl.h"

#include "ins_io.h"

#include <jansson.h>
#include <math.h>
#include <string.h>

/* Defaults: the fit set's size and the RMS bound (model units: 0.5 mm for metres). */
#define DEFAULT_MAX_FIT_POSES 256
#define DEFAULT_TARGET_BOUND 5e-4
/* A non-root joint's offset from its parent animated only when it moves more than this. */
#define OFFSET_TOLERANCE 1e-5
/* Poses the 4 influences are fitted over: the motion's, and the fit motions'. */
#define FIT_POSES_MOTION 64
#define FIT_POSES_OTHER 64

/* The LBS network's weights [nv, J] at the canonical vertices, at the rest pose's code (the
 * pose the canonical mesh was extracted in); *out is the caller's to free. */
static ins_status full_skin_weights(const ins_model *m, const float *positions, size_t nv, ins_real **out)
{
    int J = ins_model_config(m)->n_bones;
    *out = NULL;
    if (nv > (size_t)INT32_MAX / 4) return ins_fail(INS_ERR_INVALID, "too many vertices for a rig (%zu)", nv);
    ins_real *xc = malloc(sizeof *xc * 3 * nv), *w = malloc(sizeof *w * (size_t)J * nv);
    ins_status s = xc && w ? INS_OK : ins_fail(INS_ERR_NOMEM, "out of memory for %zu x %d skin weights", nv, J);
    for (size_t i = 0; !s && i < 3 * nv; i++) xc[i] = positions[i];
    if (!s) s = ins_skin_weights(m, NULL, xc, (int)nv, w); /* NULL: the rest pose's code */
    free(xc);
    if (s) free(w);
    else *out = w;
    return s;
}

/* The 4 largest of each vertex's weights w [nv, J], renormalised. */
static void top4_weights(const ins_real *w, int J, size_t nv, uint8_t *joints, float *weights)
{
    for (size_t v = 0; v < nv; v++) {
        const ins_real *row = w + (size_t)J * v;
        int best[4] = {0, 0, 0, 0};
        double bw[4] = {-1, -1, -1, -1}, sum = 0;
        for (int j = 0; j < J; j++) { /* insertion into the 4 largest, distinct joints */
            double x = isfinite(row[j]) && row[j] > 0 ? row[j] : 0;
            int k = 4;
            while (k > 0 && x > bw[k - 1]) k--;
            if (k == 4) continue;
            for (int i = 3; i > k; i--) bw[i] = bw[i - 1], best[i] = best[i - 1];
            bw[k] = x, best[k] = j;
        }
        for (int k = 0; k < 4; k++) {
            if (bw[k] < 0) bw[k] = 0; /* J < 4: a repeated joint 0 with no weight */
            sum += bw[k];
        }
        if (!(sum > 0)) bw[0] = 1, sum = 1; /* cannot happen for a softmax; keeps the file valid */
        float f[4], fs = 0;
        for (int k = 0; k < 4; k++) f[k] = (float)(bw[k] / sum), fs += f[k];
        f[0] += 1.0f - fs; /* the float sum exactly 1 where rounding allows */
        for (int k = 0; k < 4; k++) joints[4 * v + k] = (uint8_t)best[k], weights[4 * v + k] = f[k];
    }
}

ins_status ins_texprop_rig_weights(const ins_model *m, const float *positions, size_t nv, uint8_t *joints,
                                   float *weights)
{
    TEXPROP_ASSERT(m && positions && joints && weights);
    ins_real *w;
    ins_status s = full_skin_weights(m, positions, nv, &w);
    if (!s) top4_weights(w, ins_model_config(m)->n_bones, nv, joints, weights);
    free(w);
    return s;
}

void ins_texprop_rig_skin(float *out, const float *positions, const float *deltas, const uint8_t *joints,
                          const float *weights, size_t nv, const float *bones)
{
#pragma omp parallel for schedule(static)
    for (long v = 0; v < (long)nv; v++) {
        double p[3], o[3] = {0, 0, 0};
        for (int a = 0; a < 3; a++) p[a] = (double)positions[3 * v + a] + (deltas ? deltas[3 * v + a] : 0);
        for (int k = 0; k < 4; k++) {
            double w = weights[4 * v + k];
            if (w == 0) continue;
            const float *B = bones + 12 * joints[4 * v + k];
            for (int a = 0; a < 3; a++) o[a] += w * (B[4 * a] * p[0] + B[4 * a + 1] * p[1] + B[4 * a + 2] * p[2] + B[4 * a + 3]);
        }
        for (int a = 0; a < 3; a++) out[3 * v + a] = (float)o[a];
    }
}

/* ---- bones -> the joints' local TRS ------------------------------------------------------ */

/* Unit quaternion (x, y, z, w) of rotation R (row-major 3x3 inside a 3x4). */
static void quat_of(float q[4], const double R[9])
{
    double t = R[0] + R[4] + R[8], x, y, z, w;
    if (t > 0) {
        double s = 2 * sqrt(t + 1);
        w = s / 4, x = (R[7] - R[5]) / s, y = (R[2] - R[6]) / s, z = (R[3] - R[1]) / s;
    } else if (R[0] > R[4] && R[0] > R[8]) {
        double s = 2 * sqrt(1 + R[0] - R[4] - R[8]);
        w = (R[7] - R[5]) / s, x = s / 4, y = (R[1] + R[3]) / s, z = (R[2] + R[6]) / s;
    } else if (R[4] > R[8]) {
        double s = 2 * sqrt(1 + R[4] - R[0] - R[8]);
        w = (R[2] - R[6]) / s, x = (R[1] + R[3]) / s, y = s / 4, z = (R[5] + R[7]) / s;
    } else {
        double s = 2 * sqrt(1 + R[8] - R[0] - R[4]);
        w = (R[3] - R[1]) / s, x = (R[2] + R[6]) / s, y = (R[5] + R[7]) / s, z = s / 4;
    }
    double n = sqrt(x * x + y * y + z * z + w * w);
    q[0] = (float)(x / n), q[1] = (float)(y / n), q[2] = (float)(z / n), q[3] = (float)(w / n);
}

/* The rest pose has no rotations (node j at rest joint r_j), so the joint's global transform
 * in a frame is G_j = B_j [I | r_j] = [R_j | R_j r_j + t_j], and its local one G_p^-1 G_j. */
static void bones_to_trs(const float *bones, const float *rest, const int *parents, int J, float *rot, float *tra)
{
    double g[INS_MAX_BONES][3];
    for (int j = 0; j < J; j++) {
        const float *B = bones + 12 * j;
        for (int a = 0; a < 3; a++)
            g[j][a] = B[4 * a] * (double)rest[3 * j] + B[4 * a + 1] * (double)rest[3 * j + 1] +
                      B[4 * a + 2] * (double)rest[3 * j + 2] + B[4 * a + 3];
    }
    for (int j = 0; j < J; j++) {
        const float *B = bones + 12 * j;
        int p = parents[j];
        double R[9], d[3];
        if (p < 0) {
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) R[3 * a + b] = B[4 * a + b];
            for (int a = 0; a < 3; a++) d[a] = g[j][a];
        } else {
            const float *P = bones + 12 * p; /* R_p^T R_j and R_p^T (g_j - g_p) */
            for (int a = 0; a < 3; a++) {
                for (int b = 0; b < 3; b++) {
                    double s = 0;
                    for (int c = 0; c < 3; c++) s += (double)P[4 * c + a] * B[4 * c + b];
                    R[3 * a + b] = s;
                }
                d[a] = 0;
                for (int c = 0; c < 3; c++) d[a] += (double)P[4 * c + a] * (g[j][c] - g[p][c]);
            }
        }
        quat_of(rot + 4 * j, R);
        for (int a = 0; a < 3; a++) tra[3 * j + a] = (float)d[a];
    }
}

/* ---- residuals in the bind pose ------------------------------------------------------------ */

typedef struct {
    const ins_model *m;
    const ins_texprop_canonical *mesh;
    ins_texprop *tp;
    const uint8_t *joints;
    const float *weights;
    size_t V;
    float *ins_pos, *rig_pos; /* [V, 3] scratch */
} rig_ctx;

/* The INS repose and the rig's plain skinning of one pose into c->ins_pos, c->rig_pos; with
 * delta [V, 3] not NULL, also the residual taken back to the bind pose: A_v^-1 (ins - rig),
 * A_v = sum_k w_k R_jk (the linear part an engine applies to a morph offset). */
static ins_status pose_residual(rig_ctx *c, const float *bones, float *delta)
{
    size_t failed = 0;
    ins_status s = ins_texprop_frame(c->tp, bones, c->ins_pos, NULL, &failed);
    if (s) return s;
    ins_texprop_rig_skin(c->rig_pos, c->mesh->positions, NULL, c->joints, c->weights, c->V, bones);
    if (!delta) return INS_OK;
#pragma omp parallel for schedule(static)
    for (long v = 0; v < (long)c->V; v++) {
        double A[9] = {0}, r[3];
        for (int k = 0; k < 4; k++) {
            const float *B = bones + 12 * c->joints[4 * v + k];
            double w = c->weights[4 * v + k];
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) A[3 * a + b] += w * B[4 * a + b];
        }
        for (int a = 0; a < 3; a++) r[a] = (double)c->ins_pos[3 * v + a] - c->rig_pos[3 * v + a];
        double det = A[0] * (A[4] * A[8] - A[5] * A[7]) - A[1] * (A[3] * A[8] - A[5] * A[6]) +
                     A[2] * (A[3] * A[7] - A[4] * A[6]);
        if (!(fabs(det) > 1e-6)) { /* bones blended nearly opposite: no stable inverse */
            for (int a = 0; a < 3; a++) delta[3 * v + a] = 0;
            continue;
        }
        double inv[9] = {A[4] * A[8] - A[5] * A[7], A[2] * A[7] - A[1] * A[8], A[1] * A[5] - A[2] * A[4],
                         A[5] * A[6] - A[3] * A[8], A[0] * A[8] - A[2] * A[6], A[2] * A[3] - A[0] * A[5],
                         A[3] * A[7] - A[4] * A[6], A[1] * A[6] - A[0] * A[7], A[0] * A[4] - A[1] * A[3]};
        for (int a = 0; a < 3; a++)
            delta[3 * v + a] = (float)((inv[3 * a] * r[0] + inv[3 * a + 1] * r[1] + inv[3 * a + 2] * r[2]) / det);
    }
    return INS_OK;
}

/* Mean and max distance between [V, 3] arrays. */
static void distances(const float *a, const float *b, size_t V, double *mean, double *max)
{
    double sum = 0, mx = 0;
    for (size_t v = 0; v < V; v++) {
        double d = 0;
        for (int k = 0; k < 3; k++) d += ((double)a[3 * v + k] - b[3 * v + k]) * ((double)a[3 * v + k] - b[3 * v + k]);
        d = sqrt(d);
        sum += d, mx = d > mx ? d : mx;
    }
    *mean = sum / (double)V, *max = mx;
}

/* Eigen-decomposition of the symmetric n x n matrix A (destroyed) by cyclic Jacobi
 * rotations: eigenvalues into lambda [n] (descending), eigenvectors into the columns of
 * Q [n, n]. n is at most a few hundred poses. */
static void symmetric_eigen(double *A, int n, double *lambda, double *Q)
{
    for (int i = 0; i < n * n; i++) Q[i] = i % (n + 1) == 0;
    for (int sweep = 0; sweep < 60; sweep++) {
        double off = 0, diag = 0;
        for (int i = 0; i < n; i++) {
            diag += A[i * n + i] * A[i * n + i];
            for (int j = i + 1; j < n; j++) off += A[i * n + j] * A[i * n + j];
        }
        if (off <= 1e-30 * diag || off == 0) break;
        for (int p = 0; p < n; p++)
            for (int q = p + 1; q < n; q++) {
                double apq = A[p * n + q];
                if (fabs(apq) < 1e-300) continue;
                double theta = (A[q * n + q] - A[p * n + p]) / (2 * apq);
                double t = (theta >= 0 ? 1 : -1) / (fabs(theta) + sqrt(theta * theta + 1));
                double cs = 1 / sqrt(t * t + 1), sn = t * cs;
                for (int k = 0; k < n; k++) { /* A <- J^T A J */
                    double akp = A[k * n + p], akq = A[k * n + q];
                    A[k * n + p] = cs * akp - sn * akq, A[k * n + q] = sn * akp + cs * akq;
                }
                for (int k = 0; k < n; k++) {
                    double apk = A[p * n + k], aqk = A[q * n + k];
                    A[p * n + k] = cs * apk - sn * aqk, A[q * n + k] = sn * apk + cs * aqk;
                }
                for (int k = 0; k < n; k++) {
                    double qkp = Q[k * n + p], qkq = Q[k * n + q];
                    Q[k * n + p] = cs * qkp - sn * qkq, Q[k * n + q] = sn * qkp + cs * qkq;
                }
            }
    }
    for (int i = 0; i < n; i++) lambda[i] = A[i * n + i];
    for (int i = 0; i < n; i++) { /* selection sort, descending, columns with it */
        int b = i;
        for (int j = i + 1; j < n; j++)
            if (lambda[j] > lambda[b]) b = j;
        if (b == i) continue;
        double t = lambda[i];
        lambda[i] = lambda[b], lambda[b] = t;
        for (int k = 0; k < n; k++) t = Q[k * n + i], Q[k * n + i] = Q[k * n + b], Q[k * n + b] = t;
    }
}

/* One pose of the fit set: which motion, which frame. */
typedef struct {
    const ins_texprop_motion *mo;
    int frame;
} pose_ref;

/* At most cap poses evenly over the motion's frames and the fit motions' (malloc'd; *P
 * their number, 0 with NULL when there are none). */
static pose_ref *collect_poses(const ins_texprop_motion *motion, const ins_texprop_rig_options *opt, int cap, int *P)
{
    const ins_texprop_motion *list[33];
    int nl = 0, total = 0;
    if (motion) list[nl++] = motion;
    for (int i = 0; i < opt->num_fit; i++) list[nl++] = opt->fit[i];
    for (int i = 0; i < nl; i++) total += ins_texprop_motion_num_frames(list[i]);
    *P = total < cap ? total : cap;
    if (*P < 1) return NULL;
    pose_ref *poses = malloc(sizeof *poses * (size_t)*P);
    for (int p = 0; poses && p < *P; p++) {
        long at = (long)((double)p * total / *P);
        int i = 0;
        while (at >= ins_texprop_motion_num_frames(list[i])) at -= ins_texprop_motion_num_frames(list[i++]);
        poses[p] = (pose_ref){list[i], (int)at};
    }
    return poses;
}

/* The correctives: *basis [K, V, 3] orthonormal (malloc'd, NULL for K = 0), *K, and the
 * fit set's size and RMS residual per vertex before/after into the report. */
static ins_status fit_correctives(rig_ctx *c, const ins_texprop_motion *motion, const ins_texprop_rig_options *opt,
                                  float **basis, int *K, ins_texprop_rig_report *rep)
{
    *basis = NULL, *K = 0;
    int P;
    pose_ref *poses = collect_poses(motion, opt, opt->max_fit_poses > 0 ? opt->max_fit_poses : DEFAULT_MAX_FIT_POSES, &P);
    if (P < 1) return INS_OK;
    size_t n3 = 3 * c->V;
    float *D = malloc(sizeof *D * n3 * (size_t)P);
    double *G = malloc(sizeof *G * (size_t)P * P), *Q = malloc(sizeof *Q * (size_t)P * P), *lambda = malloc(sizeof *lambda * P);
    ins_status s = poses && D && G && Q && lambda ? INS_OK
                                                  : ins_fail(INS_ERR_NOMEM, "out of memory for %d corrective fit poses", P);
    float bones[INS_MAX_BONES * 12];
    for (int p = 0; !s && p < P; p++) {
        if (!(s = ins_texprop_motion_bones(poses[p].mo, poses[p].frame, bones)))
            s = pose_residual(c, bones, D + n3 * p);
        if (opt->progress) opt->progress(opt->progress_ctx, p + 1, P);
    }
    double energy = 0;
    for (int p = 0; !s && p < P; p++)
        for (int q = p; q < P; q++) {
            double dot = 0;
            const float *a = D + n3 * p, *b = D + n3 * q;
            for (size_t i = 0; i < n3; i++) dot += (double)a[i] * b[i];
            G[p * P + q] = G[q * P + p] = dot;
            if (p == q) energy += dot;
        }
    if (!s) {
        symmetric_eigen(G, P, lambda, Q);
        int maxK = opt->max_targets < P ? opt->max_targets : P;
        double bound = opt->target_bound > 0 ? opt->target_bound : DEFAULT_TARGET_BOUND;
        double left = energy, scale = 1.0 / ((double)P * c->V);
        int k = 0;
        while (k < maxK && sqrt(fmax(left, 0) * scale) > bound && lambda[k] > 1e-12 * energy) left -= lambda[k++];
        rep->fit_poses = P;
        rep->fit_rms = sqrt(energy * scale);
        rep->fit_rms_corr = sqrt(fmax(left, 0) * scale);
        *K = k;
        if (k) {
            float *U = calloc(n3 * (size_t)k, sizeof *U);
            if (!U) s = ins_fail(INS_ERR_NOMEM, "out of memory for %d correctives", k);
            for (int t = 0; !s && t < k; t++) { /* u_t = D^T v_t / sqrt(lambda_t) */
                double inv = 1 / sqrt(lambda[t]);
                float *u = U + n3 * t;
                for (size_t i = 0; i < n3; i++) {
                    double x = 0;
                    for (int p = 0; p < P; p++) x += Q[p * P + t] * D[n3 * p + i];
                    u[i] = (float)(x * inv);
                }
            }
            if (!s) *basis = U;
        }
    }
    free(poses), free(D), free(G), free(Q), free(lambda);
    return s;
}

/* ---- the 4 influences fitted to the full network ---------------------------------------- */

/* The poses the skin weights are fitted on: up to FIT_POSES_MOTION of the motion's frames
 * and FIT_POSES_OTHER of the fit motions' (random and training poses, so the weights hold
 * beyond the exported clip), as bones [P, J, 12] (malloc'd, *P their number). */
static ins_status weight_fit_bones(const ins_texprop_motion *motion, const ins_texprop_rig_options *opt, int J,
                                   float **out, int *P)
{
    static const ins_texprop_rig_options none = {0};
    int Pm = 0, Po = 0;
    *out = NULL, *P = 0;
    pose_ref *pm = collect_poses(motion, &none, FIT_POSES_MOTION, &Pm);
    pose_ref *po = collect_poses(NULL, opt, FIT_POSES_OTHER, &Po);
    float *bones = Pm + Po > 0 ? malloc(sizeof *bones * 12 * (size_t)J * (size_t)(Pm + Po)) : NULL;
    ins_status s = (Pm && !pm) || (Po && !po) || (Pm + Po > 0 && !bones)
                       ? ins_fail(INS_ERR_NOMEM, "out of memory for the skin weights' poses")
                       : INS_OK;
    for (int p = 0; !s && p < Pm + Po; p++) {
        const pose_ref *r = p < Pm ? &pm[p] : &po[p - Pm];
        s = ins_texprop_motion_bones(r->mo, r->frame, bones + (size_t)12 * J * p);
    }
    free(pm), free(po);
    if (s) free(bones);
    else *out = bones, *P = Pm + Po;
    return s;
}

/* ---- errors per frame ------------------------------------------------------------------ */

static ins_status errors_alloc(ins_texprop_rig_errors *e, int frames, int with_corr)
{
    e->frames = frames;
    e->mean = calloc(frames ? frames : 1, sizeof(double));
    e->max = calloc(frames ? frames : 1, sizeof(double));
    if (with_corr) {
        e->mean_corr = calloc(frames ? frames : 1, sizeof(double));
        e->max_corr = calloc(frames ? frames : 1, sizeof(double));
    }
    if (!e->mean || !e->max || (with_corr && (!e->mean_corr || !e->max_corr))) return ins_fail(INS_ERR_NOMEM, "out of memory");
    return INS_OK;
}

static void errors_free(ins_texprop_rig_errors *e)
{
    free(e->mean), free(e->max), free(e->mean_corr), free(e->max_corr);
    memset(e, 0, sizeof *e);
}

void ins_texprop_rig_report_free(ins_texprop_rig_report *r)
{
    if (!r) return;
    errors_free(&r->motion);
    errors_free(&r->unseen);
}

/* Frame f of mo: the errors without/with correctives into e, and (weights_out not NULL)
 * the frame's corrective weights [K]. delta, corr: [V, 3] scratch. */
static ins_status frame_errors(rig_ctx *c, const ins_texprop_motion *mo, int f, const float *U, int K, float *delta,
                               float *corr, ins_texprop_rig_errors *e, float *weights_out, float *bones)
{
    ins_status s = ins_texprop_motion_bones(mo, f, bones);
    if (!s) s = pose_residual(c, bones, K ? delta : NULL);
    if (s) return s;
    distances(c->ins_pos, c->rig_pos, c->V, &e->mean[f], &e->max[f]);
    if (!K) return INS_OK;
    size_t n3 = 3 * c->V;
    memset(corr, 0, sizeof *corr * n3);
    for (int t = 0; t < K; t++) {
        const float *u = U + n3 * t;
        double a = 0;
        for (size_t i = 0; i < n3; i++) a += (double)delta[i] * u[i];
        if (weights_out) weights_out[t] = (float)a;
        for (size_t i = 0; i < n3; i++) corr[i] += (float)a * u[i];
    }
    ins_texprop_rig_skin(c->rig_pos, c->mesh->positions, corr, c->joints, c->weights, c->V, bones);
    distances(c->ins_pos, c->rig_pos, c->V, &e->mean_corr[f], &e->max_corr[f]);
    return INS_OK;
}

ins_status ins_texprop_rig_export(const char *path, const ins_model *m, const ins_texprop_canonical *mesh,
                                  const ins_texprop_motion *motion, const ins_texprop_rig_options *opt,
                                  ins_texprop_rig_report *report)
{
    TEXPROP_ASSERT(path && m && mesh);
    static const ins_texprop_rig_options defaults = {0};
    if (!opt) opt = &defaults;
    ins_texprop_rig_report rep = {0};
    if (report) *report = rep;
    int J = ins_model_config(m)->n_bones;
    if (!*path) return ins_fail(INS_ERR_INVALID, "empty output path");
    if (opt->max_targets < 0 || opt->num_fit < 0 || !(opt->target_bound >= 0) || !(opt->fps >= 0) || !isfinite(opt->fps))
        return ins_fail(INS_ERR_INVALID, "bad rig options (targets %d, bound %g, fps %g)", opt->max_targets,
                        opt->target_bound, (double)opt->fps);
    if (J > INS_IO_RIG_MAX_JOINTS) return ins_fail(INS_ERR_INVALID, "a glTF rig here has at most %d joints, the model %d",
                                                   INS_IO_RIG_MAX_JOINTS, J);
    const ins_texprop_motion *all[34];
    int nm = 0;
    if (motion) all[nm++] = motion;
    if (opt->unseen) all[nm++] = opt->unseen;
    if (opt->num_fit > 32) return ins_fail(INS_ERR_INVALID, "at most 32 fit motions, not %d", opt->num_fit);
    for (int i = 0; i < opt->num_fit; i++) all[nm++] = opt->fit[i];
    for (int i = 0; i < nm; i++)
        if (ins_texprop_motion_num_bones(all[i]) != J)
            return ins_fail(INS_ERR_MISMATCH, "a motion has %d bones, the model %d", ins_texprop_motion_num_bones(all[i]), J);
    double t0 = ins_texprop_now_seconds();
    size_t V = mesh->num_vertices;
    int F = motion ? ins_texprop_motion_num_frames(motion) : 0;
    rig_ctx c = {.m = m, .mesh = mesh, .V = V};
    uint8_t *joints = malloc(4 * V), *animate = calloc(J, 1);
    float *weights = malloc(sizeof(float) * 4 * V);
    c.joints = joints, c.weights = weights;
    c.ins_pos = malloc(sizeof(float) * 3 * V), c.rig_pos = malloc(sizeof(float) * 3 * V);
    float *delta = malloc(sizeof(float) * 3 * V), *corr = malloc(sizeof(float) * 3 * V);
    float *rot = malloc(sizeof(float) * 4 * J * (F ? F : 1)), *tra = malloc(sizeof(float) * 3 * J * (F ? F : 1));
    float *U = NULL, *tw = NULL, bones[INS_MAX_BONES * 12];
    int K = 0;
    ins_status s = joints && animate && weights && c.ins_pos && c.rig_pos && delta && corr && rot && tra
                       ? INS_OK
                       : ins_fail(INS_ERR_NOMEM, "out of memory for the rig");
    if (!s) s = ins_texprop_create(&c.tp, m, mesh->positions, V, mesh->faces, mesh->num_faces);
    ins_real *full = NULL; /* the network's weights, once: the top 4 and the fit */
    if (!s) s = full_skin_weights(m, mesh->positions, V, &full);
    if (!s) top4_weights(full, J, V, joints, weights);
    if (!s && !opt->plain_weights) {
        float *fit_bones;
        int P;
        s = weight_fit_bones(motion, opt, J, &fit_bones, &P);
        if (!s && P > 0) s = ins_texprop_rig_fit_weights(mesh->positions, V, full, J, fit_bones, P, joints, weights);
        free(fit_bones);
    }
    free(full);
    for (size_t i = 0; !s && i < 4 * V; i++) /* glTF: a slot of no weight names joint 0 */
        if (weights[i] == 0) joints[i] = 0;
    if (!s && opt->max_targets > 0) s = fit_correctives(&c, motion, opt, &U, &K, &rep);
    if (!s && K && F) {
        tw = calloc((size_t)F * K, sizeof *tw);
        if (!tw) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    if (!s) s = errors_alloc(&rep.motion, F, K > 0);
    if (!s && opt->unseen) s = errors_alloc(&rep.unseen, ins_texprop_motion_num_frames(opt->unseen), K > 0);
    const float *rest = ins_model_rest_joints(m);
    const int *parents = ins_model_parents(m);
    for (int f = 0; !s && f < F; f++) {
        s = frame_errors(&c, motion, f, U, K, delta, corr, &rep.motion, tw ? tw + (size_t)f * K : NULL, bones);
        if (s) break;
        bones_to_trs(bones, rest, parents, J, rot + 4 * (size_t)J * f, tra + 3 * (size_t)J * f);
        for (int j = 0; j < J; j++) {
            const float *t = tra + 3 * ((size_t)J * f + j);
            int p = parents[j];
            for (int a = 0; a < 3 && p >= 0; a++)
                if (fabs(t[a] - (rest[3 * j + a] - rest[3 * p + a])) > OFFSET_TOLERANCE) animate[j] = 1;
            if (p < 0) animate[j] = 1;
        }
        if (opt->progress) opt->progress(opt->progress_ctx, f + 1, F);
    }
    for (int f = 0; !s && opt->unseen && f < rep.unseen.frames; f++)
        s = frame_errors(&c, opt->unseen, f, U, K, delta, corr, &rep.unseen, NULL, bones);
    const char *names[INS_MAX_BONES];
    for (int j = 0; j < J; j++) names[j] = motion ? ins_texprop_motion_joint_name(motion, j) : NULL;
    double fps = opt->fps > 0 ? opt->fps : motion && ins_texprop_motion_fps(motion) > 0 ? ins_texprop_motion_fps(motion) : 30;
    char *extras = NULL;
    if (!s) {
        json_t *o = json_pack("{s:{s:s,s:i,s:f,s:i}}", "ins_rig", "reference_pose", "rest", "correctives", K,
                              "target_bound", opt->target_bound > 0 ? opt->target_bound : DEFAULT_TARGET_BOUND,
                              "fit_poses", rep.fit_poses);
        extras = o ? json_dumps(o, JSON_COMPACT) : NULL;
        json_decref(o);
        if (!extras) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    if (!s) {
        ins_io_rig_glb r = {.mesh = {.positions = mesh->positions, .uvs = mesh->uvs, .faces = mesh->faces,
                                     .num_vertices = V, .num_faces = mesh->num_faces, .texture_png = mesh->texture_png,
                                     .texture_png_size = mesh->texture_png_size},
                            .joints = joints, .weights = weights, .num_joints = J, .parents = parents,
                            .rest_joints = rest, .joint_names = names, .num_targets = K, .target_positions = U,
                            .num_frames = F, .fps = (float)fps, .rotations = rot, .translations = tra,
                            .animate_translation = animate, .target_weights = tw, .extras_json = extras};
        ins_io_status is = ins_io_rig_glb_write(path, &r);
        if (is) s = ins_texprop_io_fail(is);
    }
    if (!s) rep.bytes = ins_texprop_file_size(path);
    if (!s && opt->viewer_three_dir) s = ins_texprop_viewer_write(path, opt->viewer_three_dir, &rep.viewer_bytes);
    free(extras);
    free(joints), free(animate), free(weights), free(c.ins_pos), free(c.rig_pos), free(delta), free(corr);
    free(rot), free(tra), free(U), free(tw);
    ins_texprop_free(c.tp);
    rep.frames = s ? 0 : F;
    rep.vertices = V, rep.joints = J, rep.targets = K;
    rep.seconds = ins_texprop_now_seconds() - t0;
    if (s || !report) ins_texprop_rig_report_free(&rep);
    if (report) *report = s ? (ins_texprop_rig_report){0} : rep;
    return s;
}
