/* dump_query OUT_DIR: the C side of the PyTorch cross-check (ins_reference.py).
 *
 * For the tiny and the small preset of variant ins, and the tiny preset of variant snarf
 * (5 bones each), it builds a model with non-identity PINs and bones owning distinct
 * regions, gives it a normalisation with a centre away from the origin and a scale other
 * than 1, saves it as OUT_DIR/model_<name>.safetensors, makes a fixed batch of two frames
 * (the root bone moved far, the others mildly posed relative to it) and writes
 * OUT_DIR/batch_<name>.safetensors holding the batch; what ins_query returns for it
 * (combine MAX, every bone as an init, with the candidates; and the logits of combine
 * BLEND); what ins_repose returns for some canonical points; and the loss and every
 * parameter gradient of ins_loss_backward (combine BLEND, every bone as an init).
 * ins_reference.py recomputes all of it independently and compares. */
#include "ins_impl.h"
#include "testmodel.h"

#include <stdint.h>
#include <string.h>

#define N_BONES 5
#define N_FRAMES 2
/* Points per frame: reposed canonical points in [-0.4,0.4]^3 (so roots exist), points
 * anywhere in a box, and points picked from a pool for having several distinct roots. */
#define N_REPOSED 160
#define N_RANDOM 16
#define N_PICKED 24
#define N_POINTS (N_REPOSED + N_RANDOM + N_PICKED)
#define POOL 4096
/* Broyden residual threshold of both passes. Tighter than the library's default 1e-5,
 * which leaves the roots (and so every logit and gradient) a few 1e-5 away from the
 * exact ones: that, not the arithmetic, would then dominate the comparison. Float32
 * Broyden reaches 1e-6 for these points. */
#define ROOT_TOL 1e-6
#define ROOT_ITERS 50
/* Sharpness of the skinning-weight regions (see test_skeleton_like_lbs in tests/libins/testmodel.h). */
#define LBS_SHARPNESS 1.5
/* Points whose candidates' LBS Jacobians have a singular value below this are left out
 * (see classify). */
#define MIN_SIGMA 0.4
/* Canonical points per frame given to ins_repose. */
#define N_REPOSE 64
/* The model's normalisation: x_model = NORM_SCALE (x - NORM_CENTER). Not the defaults (the
 * root's rest joint, here the origin, and 1), so that the reference has to get the frame
 * changes right. The canonical points are drawn so that they fill the same part of model
 * space as with the defaults. */
static const float NORM_CENTER[3] = {0.12f, -0.21f, 0.07f};
#define NORM_SCALE 1.3f

/* ---- the batch file: safetensors entries gathered, then written in one go ---------- */

#define MAX_ENTRIES (INS_MAX_TENSORS + 16)

typedef struct {
    char name[96];
    const char *dtype;
    int ndim;
    long shape[4];
    const void *data;
    size_t bytes;
} st_entry;

typedef struct {
    int n;
    st_entry e[MAX_ENTRIES];
} st_file;

static void st_add(st_file *f, const char *name, const char *dtype, const void *data,
                   size_t elem_bytes, int ndim, long d0, long d1, long d2, long d3)
{
    INS_ASSERT(f->n < MAX_ENTRIES && ndim >= 1 && ndim <= 4);
    st_entry *e = &f->e[f->n++];
    snprintf(e->name, sizeof e->name, "%s", name);
    e->dtype = dtype;
    e->ndim = ndim;
    long d[4] = {d0, d1, d2, d3};
    size_t count = 1;
    for (int i = 0; i < ndim; i++) {
        e->shape[i] = d[i];
        count *= (size_t)d[i];
    }
    e->data = data;
    e->bytes = count * elem_bytes;
}

/* metadata: a NULL-terminated list of key, value string pairs; written by libins's own
 * safetensors writer. */
static int st_write(const st_file *f, const char *const *meta, const char *path)
{
    static ins_st_entry e[MAX_ENTRIES];
    for (int i = 0; i < f->n; i++) {
        e[i] = (ins_st_entry){f->e[i].name, f->e[i].dtype, f->e[i].ndim, {0}, f->e[i].data, f->e[i].bytes};
        for (int d = 0; d < f->e[i].ndim; d++) e[i].shape[d] = f->e[i].shape[d];
    }
    int n_meta = 0;
    while (meta[2 * n_meta]) n_meta++;
    return ins_st_write(path, e, f->n, meta, n_meta) == INS_OK ? 0 : -1;
}

/* ---- the model and the batch ------------------------------------------------------- */

static double uniform(ins_rng *r, double lo, double hi)
{
    return lo + (hi - lo) * ins_rng_uniform(r);
}

/* A rigid transform [R | t] (double, row-major 3x4): a rotation by an angle in
 * [min_angle, max_angle] of either sign about a random axis, a translation in [-shift, shift]^3. */
static void random_rigid(double *b, ins_rng *r, double min_angle, double max_angle, double shift)
{
    double ax[3], len = 0;
    do {
        len = 0;
        for (int i = 0; i < 3; i++) ax[i] = uniform(r, -1, 1), len += ax[i] * ax[i];
    } while (len < 1e-4);
    len = sqrt(len);
    double x = ax[0] / len, y = ax[1] / len, z = ax[2] / len;
    double a = uniform(r, min_angle, max_angle) * (ins_rng_uniform(r) < 0.5 ? -1 : 1);
    double s = sin(a), c = cos(a), v = 1 - c;
    double R[9] = {x * x * v + c,     x * y * v - z * s, x * z * v + y * s,
                   y * x * v + z * s, y * y * v + c,     y * z * v - x * s,
                   z * x * v - y * s, z * y * v + x * s, z * z * v + c};
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) b[i * 4 + j] = R[i * 3 + j];
        b[i * 4 + 3] = uniform(r, -shift, shift);
    }
}

/* Bone transforms: the root moved far (a turn of 1 to 2.5 rad, up to 1 m away), every other
 * bone the root's transform times a mild one of its own (up to max_angle, 0.1 m). The
 * model works in the root's frame, so only the mild parts should matter to it. */
static void random_bones(ins_real (*b)[12], ins_rng *r, double max_angle)
{
    double G[12];
    random_rigid(G, r, 1.0, 2.5, 1.0);
    for (int k = 0; k < N_BONES; k++) {
        double L[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
        if (k > 0) random_rigid(L, r, 0, max_angle, 0.1);
        for (int i = 0; i < 3; i++) /* G L */
            for (int j = 0; j < 4; j++) {
                double v = j == 3 ? G[i * 4 + 3] : 0;
                for (int q = 0; q < 3; q++) v += G[i * 4 + q] * L[q * 4 + j];
                b[k][i * 4 + j] = (ins_real)v;
            }
    }
}

/* Canonical points (user coordinates) filling the box [-h, h]^3 of model coordinates. */
static void canonical_points(ins_real *xc, int n, double h, ins_rng *rng)
{
    for (int i = 0; i < n; i++)
        for (int a = 0; a < 3; a++)
            xc[3 * i + a] = (ins_real)(NORM_CENTER[a] + uniform(rng, -h, h) / NORM_SCALE);
}

static int fail(const char *what)
{
    fprintf(stderr, "dump_query: %s: %s\n", what, ins_last_error());
    return 1;
}

/* Reposed canonical points (filling [-0.4,0.4]^3 of model space) into xd [n,3]. */
static int reposed_points(ins_real *xd, int n, const ins_model *m, const ins_pose *pose,
                          ins_rng *rng)
{
    ins_real *xc = malloc(sizeof(ins_real) * 3 * (size_t)n);
    INS_ASSERT(xc);
    canonical_points(xc, n, 0.4, rng);
    ins_status s = ins_repose(m, pose, xc, n, xd);
    free(xc);
    return s ? fail("repose") : 0;
}

/* Per point of pts [n,3]: ok[i] = 1 when the LBS Jacobian of every valid candidate is well
 * conditioned (smallest singular value at least MIN_SIGMA, bounded below by 1/|J^-1|_F),
 * multi[i] = 1 when two valid candidates are distinct roots. Near a fold of the map the
 * implicit gradient J^-1 is so sensitive that float32 rounding alone moves it by percents:
 * such points test the conditioning of the problem, not the code. */
static int classify(unsigned char *ok, unsigned char *multi, const ins_model *m,
                    const ins_pose *pose, const ins_real *pts, int n, const ins_query_opts *opts)
{
    enum { K = N_BONES };
    ins_real *q = malloc(sizeof(ins_real) * 3 * K * (size_t)n);
    unsigned char *valid = malloc((size_t)K * n);
    INS_ASSERT(q && valid);
    ins_query_out o = {0};
    o.cand_q = q;
    o.cand_valid = valid;
    if (ins_query(m, pose, pts, n, opts, &o, NULL)) {
        free(q);
        free(valid);
        return fail("query (pool)");
    }
    /* the roots come back in the user's canonical coordinates; the skinning works in the
       model's, with the bones in the root's frame */
    float c[3], k;
    ins_model_normalization(m, c, &k);
    ins_real *qm = malloc(sizeof(ins_real) * 3 * K * (size_t)n);
    INS_ASSERT(qm);
    for (long i = 0; i < 3L * K * n; i++) qm[i] = k * (q[i] - c[i % 3]);
    ins_arena ar = {0};
    ins_lbs_acts acts;
    ins_lbs_weights(&acts, &ar, m->params, &m->lbs, qm, n * K);
    ins_real *Jac = ins_arena_alloc(&ar, (size_t)9 * n * K);
    ins_lbs_jacobian(Jac, &acts, &ar, m->params, &m->lbs, qm,
                     (const ins_real(*)[12])pose->model_bones, n * K);
    for (int i = 0; i < n; i++) {
        ok[i] = 1;
        double spread = 0;
        for (int a = 0; a < K; a++) {
            if (!valid[i * K + a]) continue;
            ins_real inv[9];
            double f2 = 0;
            if (!ins_mat3_inverse(inv, Jac + 9 * (i * K + a))) f2 = INFINITY;
            else
                for (int e = 0; e < 9; e++) f2 += (double)inv[e] * inv[e];
            if (!(1 / sqrt(f2) >= MIN_SIGMA)) ok[i] = 0;
            for (int b = a + 1; b < K; b++) {
                if (!valid[i * K + b]) continue;
                double d2 = 0;
                for (int c = 0; c < 3; c++) {
                    double d = q[(i * K + a) * 3 + c] - q[(i * K + b) * 3 + c];
                    d2 += d * d;
                }
                spread = d2 > spread ? d2 : spread;
            }
        }
        multi[i] = sqrt(spread) > 1e-2;
    }
    ins_arena_free(&ar);
    free(qm);
    free(q);
    free(valid);
    return 0;
}

/* Fill out [want,3] with pool points that are ok (and multi, if need_multi); returns how
 * many were found, the rest of out left alone. */
static int take(ins_real *out, int want, const ins_real *pool, const unsigned char *ok,
                const unsigned char *multi, int n, int need_multi, unsigned char *used)
{
    int k = 0;
    for (int i = 0; i < n && k < want; i++)
        if (ok[i] && !used[i] && (!need_multi || multi[i])) {
            memcpy(out + 3 * k++, pool + 3 * i, sizeof(ins_real) * 3);
            used[i] = 1;
        }
    return k;
}

/* One frame's points: N_PICKED with several roots, N_REPOSED reposed, N_RANDOM in a box,
 * all well conditioned. Returns the number picked with several roots (the rest of those
 * slots get ordinary reposed points), or -1. */
static int frame_points(ins_real (*pts)[3], const ins_model *m, const ins_pose *pose,
                        const ins_query_opts *opts, ins_rng *rng)
{
    static ins_real pool[POOL][3];
    static unsigned char ok[POOL], multi[POOL], used[POOL];
    if (reposed_points(&pool[0][0], POOL, m, pose, rng)) return -1;
    if (classify(ok, multi, m, pose, &pool[0][0], POOL, opts)) return -1;
    memset(used, 0, sizeof used);
    ins_real(*pick)[3] = pts + N_REPOSED + N_RANDOM;
    int picked = take(&pick[0][0], N_PICKED, &pool[0][0], ok, multi, POOL, 1, used);
    int more = take(&pts[0][0], N_REPOSED, &pool[0][0], ok, multi, POOL, 0, used);
    more += take(&pick[picked][0], N_PICKED - picked, &pool[0][0], ok, multi, POOL, 0, used);
    if (more != N_REPOSED + N_PICKED - picked) {
        fprintf(stderr, "dump_query: too few well-conditioned points in the pool\n");
        return -1;
    }
    const int n_random = POOL / 16; /* the box [-0.7,0.7]^3 of model space, in the world */
    for (int i = 0; i < n_random; i++) {
        ins_real xm[3];
        for (int a = 0; a < 3; a++) xm[a] = (ins_real)uniform(rng, -0.7, 0.7);
        ins_rigid_apply(pool[i], pose->to_world, xm);
    }
    if (classify(ok, multi, m, pose, &pool[0][0], n_random, opts)) return -1;
    memset(used, 0, sizeof used);
    int got = take(&pts[N_REPOSED][0], N_RANDOM, &pool[0][0], ok, multi, n_random, 0, used);
    if (got != N_RANDOM) {
        fprintf(stderr, "dump_query: too few well-conditioned random points\n");
        return -1;
    }
    return picked;
}

/* SNARF's occupancy starts as a ball around the root, logits about 0 to 0.85 here: no
 * blend of candidates comes near the clamp of its probability. The snarf model's last
 * occupancy layer is made to give SHARPEN (s - SHIFT) instead, so that some points' blends
 * clamp (no gradient there) and others do not. */
#define SHARPEN 60
#define SHIFT 0.62

static void sharpen_occupancy(ins_model *m)
{
    char name[64];
    int L = ins_model_config(m)->occ_layers;
    snprintf(name, sizeof name, "occupancy.%d.weight_g", L);
    ins_real *g = test_tensor(m, name);
    snprintf(name, sizeof name, "occupancy.%d.bias", L);
    ins_real *b = test_tensor(m, name);
    g[0] *= SHARPEN;
    b[0] = (ins_real)(SHARPEN * (b[0] - SHIFT));
}

/* name: the files' suffix (model_<name>, batch_<name>). */
static int dump_preset(ins_preset preset, ins_variant variant, const char *name, uint64_t seed,
                       const char *dir)
{
    const char *pname = name;
    ins_config cfg;
    if (ins_config_preset(&cfg, preset, variant, N_BONES)) return fail("config");
    /* a small chain with a fork: root, spine, neck, two arms */
    const float joints[3 * N_BONES] = {0, 0, 0, 0, .3f, 0, 0, .6f, 0, .2f, .5f, 0, -.2f, .5f, 0};
    const int parents[N_BONES] = {-1, 0, 1, 1, 1};
    ins_model *m = NULL;
    if (ins_model_create(&m, &cfg, seed, joints, parents)) return fail("model");
    ins_model_randomize(m, seed + 1, 0.5); /* PINs no longer the identity */
    test_skeleton_like_lbs(m, LBS_SHARPNESS);
    if (ins_model_set_normalization(m, NORM_CENTER, NORM_SCALE)) return fail("normalisation");
    if (variant == INS_VARIANT_SNARF) sharpen_occupancy(m);

    char path[4096];
    snprintf(path, sizeof path, "%s/model_%s.safetensors", dir, pname);
    if (ins_checkpoint_save(m, path)) {
        ins_model_free(m);
        return fail("save model");
    }

    enum { F = N_FRAMES, N = N_POINTS, K = N_BONES };
    static ins_real bones[F][N_BONES][12], points[F][N][3], labels[F][N], logits[F][N];
    static ins_real cand_q[F][N][K][3], cand_xc[F][N][K][3], cand_logit[F][N][K];
    static ins_real repose_xc[F][N_REPOSE][3], repose_xd[F][N_REPOSE][3], logits_blend[F][N];
    static unsigned char cand_valid[F][N][K];
    ins_rng rng = {seed + 2};
    ins_query_opts qopts = {0}; /* all bones as inits */
    qopts.combine = INS_COMBINE_MAX;
    qopts.tol = (ins_real)ROOT_TOL;
    qopts.max_iter = ROOT_ITERS;
    ins_query_stats qst = {0};
    int picked = 0;
    for (int f = 0; f < F; f++) {
        random_bones(bones[f], &rng, 0.4);
        ins_pose pose;
        if (ins_pose_prepare(&pose, m, &bones[f][0][0])) return fail("pose");
        int found = frame_points(points[f], m, &pose, &qopts, &rng);
        if (found < 0) return 1;
        picked += found;
        for (int i = 0; i < N; i++) labels[f][i] = ins_rng_uniform(&rng) < 0.5 ? 1 : 0;
        ins_query_out out = {&logits[f][0], &cand_q[f][0][0][0], &cand_xc[f][0][0][0],
                             &cand_logit[f][0][0], &cand_valid[f][0][0]};
        if (ins_query(m, &pose, &points[f][0][0], N, &qopts, &out, &qst)) return fail("query");
        ins_query_opts bopts = qopts; /* the training-time blend of the same candidates */
        bopts.combine = INS_COMBINE_BLEND;
        ins_query_out bout = {&logits_blend[f][0], NULL, NULL, NULL, NULL};
        if (ins_query(m, &pose, &points[f][0][0], N, &bopts, &bout, NULL)) return fail("query (blend)");
        canonical_points(&repose_xc[f][0][0], N_REPOSE, 0.5, &rng);
        if (ins_repose(m, &pose, &repose_xc[f][0][0], N_REPOSE, &repose_xd[f][0][0]))
            return fail("repose");
        ins_pose_free(&pose);
    }

    ins_query_opts lopts = {0};
    lopts.combine = INS_COMBINE_BLEND;
    lopts.tol = (ins_real)ROOT_TOL;
    lopts.max_iter = ROOT_ITERS;
    ins_query_stats lst = {0};
    double loss = 0;
    ins_model_zero_grad(m);
    if (ins_loss_backward(m, F, &bones[0][0][0], &points[0][0][0], &labels[0][0], N, &lopts, &loss,
                          &lst))
        return fail("loss");

    st_file *sf = calloc(1, sizeof *sf);
    INS_ASSERT(sf);
    const size_t R = sizeof(ins_real);
    st_add(sf, "bones", "F32", bones, R, 4, F, N_BONES, 3, 4);
    st_add(sf, "points", "F32", points, R, 3, F, N, 3, 0);
    st_add(sf, "labels", "F32", labels, R, 2, F, N, 0, 0);
    st_add(sf, "logits", "F32", logits, R, 2, F, N, 0, 0);
    st_add(sf, "logits_blend", "F32", logits_blend, R, 2, F, N, 0, 0);
    st_add(sf, "cand_valid", "U8", cand_valid, 1, 3, F, N, K, 0);
    st_add(sf, "cand_q", "F32", cand_q, R, 4, F, N, K, 3);
    st_add(sf, "cand_xc", "F32", cand_xc, R, 4, F, N, K, 3);
    st_add(sf, "cand_logit", "F32", cand_logit, R, 3, F, N, K, 0);
    st_add(sf, "repose_xc", "F32", repose_xc, R, 3, F, N_REPOSE, 3, 0);
    st_add(sf, "repose_xd", "F32", repose_xd, R, 3, F, N_REPOSE, 3, 0);
    st_add(sf, "loss", "F64", &loss, sizeof loss, 1, 1, 0, 0, 0);
    static char names[INS_MAX_TENSORS][80];
    const ins_real *G = ins_model_grads(m);
    for (int i = 0; i < ins_model_num_tensors(m); i++) {
        const ins_tensor_info *t = ins_model_tensor(m, i);
        snprintf(names[i], sizeof names[i], "grad.%s", t->name);
        st_add(sf, names[i], "F32", G + t->offset, R, t->ndim, t->shape[0], t->shape[1], 0, 0);
    }
    char tol[32], iters[32], npicked[32], qvalid[32], qnoroot[32], lvalid[32], lnoroot[32];
    char lcapped[32];
    snprintf(lcapped, sizeof lcapped, "%ld", lst.capped);
    snprintf(tol, sizeof tol, "%.9g", (double)(ins_real)ROOT_TOL);
    snprintf(iters, sizeof iters, "%d", ROOT_ITERS);
    snprintf(npicked, sizeof npicked, "%d", picked);
    snprintf(qvalid, sizeof qvalid, "%ld", qst.valid);
    snprintf(qnoroot, sizeof qnoroot, "%ld", qst.no_root);
    snprintf(lvalid, sizeof lvalid, "%ld", lst.valid);
    snprintf(lnoroot, sizeof lnoroot, "%ld", lst.no_root);
    const char *meta[] = {"preset", pname, "tol", tol, "max_iter", iters, "multi_root_picked",
                          npicked, "query_valid", qvalid, "query_no_root", qnoroot,
                          "loss_valid", lvalid, "loss_no_root", lnoroot, "loss_capped",
                          lcapped, NULL};
    snprintf(path, sizeof path, "%s/batch_%s.safetensors", dir, pname);
    int rc = st_write(sf, meta, path);
    if (rc) fprintf(stderr, "dump_query: cannot write %s\n", path);
    else
        printf("dump_query: %s: %zu parameters, %d tensors, %d x %d points (%d picked with "
               "several roots), %ld/%ld candidates valid, %ld points without a root, loss %.9g, "
               "%ld implicit gradients capped\n",
               pname, ins_model_num_params(m), ins_model_num_tensors(m), F, N, picked, qst.valid,
               qst.candidates, qst.no_root, loss, lst.capped);
    free(sf);
    ins_model_free(m);
    return rc ? 1 : 0;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: dump_query OUT_DIR\n");
        return 2;
    }
    if (dump_preset(INS_PRESET_TINY, INS_VARIANT_INS, "tiny", 1000, argv[1])) return 1;
    if (dump_preset(INS_PRESET_SMALL, INS_VARIANT_INS, "small", 2000, argv[1])) return 1;
    if (dump_preset(INS_PRESET_TINY, INS_VARIANT_SNARF, "snarf-tiny", 3000, argv[1])) return 1;
    return 0;
}
