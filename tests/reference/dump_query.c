/* dump_query OUT_DIR: the C side of the PyTorch cross-check (ins_reference.py).
 *
 * For the tiny and the small preset (variant ins, 5 bones) it builds a model with
 * non-identity PINs and bones owning distinct regions, saves it as
 * OUT_DIR/model_<preset>.safetensors, makes a fixed batch of two mildly posed frames and
 * writes OUT_DIR/batch_<preset>.safetensors holding the batch, what ins_query returns for
 * it (combine MAX, every bone as an init, with the candidates) and the loss and every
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

/* Bone transforms: a rotation by up to max_angle about a random axis, a small translation. */
static void random_bones(ins_real (*b)[12], ins_rng *r, double max_angle)
{
    for (int k = 0; k < N_BONES; k++) {
        double ax[3], len = 0;
        do {
            len = 0;
            for (int i = 0; i < 3; i++) ax[i] = uniform(r, -1, 1), len += ax[i] * ax[i];
        } while (len < 1e-4);
        len = sqrt(len);
        double x = ax[0] / len, y = ax[1] / len, z = ax[2] / len;
        double a = uniform(r, -max_angle, max_angle), s = sin(a), c = cos(a), v = 1 - c;
        double R[9] = {x * x * v + c,     x * y * v - z * s, x * z * v + y * s,
                       y * x * v + z * s, y * y * v + c,     y * z * v - x * s,
                       z * x * v - y * s, z * y * v + x * s, z * z * v + c};
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) b[k][i * 4 + j] = (ins_real)R[i * 3 + j];
            b[k][i * 4 + 3] = (ins_real)uniform(r, -0.1, 0.1);
        }
    }
}

static int fail(const char *what)
{
    fprintf(stderr, "dump_query: %s: %s\n", what, ins_last_error());
    return 1;
}

/* Reposed canonical points in [-0.4,0.4]^3 into xd [n,3]. */
static int reposed_points(ins_real *xd, int n, const ins_model *m, const ins_pose *pose,
                          ins_rng *rng)
{
    ins_real *xc = malloc(sizeof(ins_real) * 3 * (size_t)n);
    INS_ASSERT(xc);
    for (int i = 0; i < 3 * n; i++) xc[i] = (ins_real)uniform(rng, -0.4, 0.4);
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
    ins_arena ar = {0};
    ins_lbs_acts acts;
    ins_lbs_weights(&acts, &ar, m->params, &m->lbs, q, n * K);
    ins_real *Jac = ins_arena_alloc(&ar, (size_t)9 * n * K);
    ins_lbs_jacobian(Jac, &acts, &ar, m->params, &m->lbs, q, (const ins_real(*)[12])pose->bones,
                     n * K);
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
    const int n_random = POOL / 16;
    for (int i = 0; i < n_random; i++)
        for (int a = 0; a < 3; a++) pool[i][a] = (ins_real)uniform(rng, -0.7, 0.7);
    if (classify(ok, multi, m, pose, &pool[0][0], n_random, opts)) return -1;
    memset(used, 0, sizeof used);
    int got = take(&pts[N_REPOSED][0], N_RANDOM, &pool[0][0], ok, multi, n_random, 0, used);
    if (got != N_RANDOM) {
        fprintf(stderr, "dump_query: too few well-conditioned random points\n");
        return -1;
    }
    return picked;
}

static int dump_preset(ins_preset preset, uint64_t seed, const char *dir)
{
    const char *pname = ins_preset_name(preset);
    ins_config cfg;
    if (ins_config_preset(&cfg, preset, INS_VARIANT_INS, N_BONES)) return fail("config");
    /* a small chain with a fork: root, spine, neck, two arms */
    const float joints[3 * N_BONES] = {0, 0, 0, 0, .3f, 0, 0, .6f, 0, .2f, .5f, 0, -.2f, .5f, 0};
    const int parents[N_BONES] = {-1, 0, 1, 1, 1};
    ins_model *m = NULL;
    if (ins_model_create(&m, &cfg, seed, joints, parents)) return fail("model");
    ins_model_randomize(m, seed + 1, 0.5); /* PINs no longer the identity */
    test_skeleton_like_lbs(m, LBS_SHARPNESS);

    char path[4096];
    snprintf(path, sizeof path, "%s/model_%s.safetensors", dir, pname);
    if (ins_checkpoint_save(m, path)) {
        ins_model_free(m);
        return fail("save model");
    }

    enum { F = N_FRAMES, N = N_POINTS, K = N_BONES };
    static ins_real bones[F][N_BONES][12], points[F][N][3], labels[F][N], logits[F][N];
    static ins_real cand_q[F][N][K][3], cand_xc[F][N][K][3], cand_logit[F][N][K];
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
    st_add(sf, "cand_valid", "U8", cand_valid, 1, 3, F, N, K, 0);
    st_add(sf, "cand_q", "F32", cand_q, R, 4, F, N, K, 3);
    st_add(sf, "cand_xc", "F32", cand_xc, R, 4, F, N, K, 3);
    st_add(sf, "cand_logit", "F32", cand_logit, R, 3, F, N, K, 0);
    st_add(sf, "loss", "F64", &loss, sizeof loss, 1, 1, 0, 0, 0);
    static char names[INS_MAX_TENSORS][80];
    const ins_real *G = ins_model_grads(m);
    for (int i = 0; i < ins_model_num_tensors(m); i++) {
        const ins_tensor_info *t = ins_model_tensor(m, i);
        snprintf(names[i], sizeof names[i], "grad.%s", t->name);
        st_add(sf, names[i], "F32", G + t->offset, R, t->ndim, t->shape[0], t->shape[1], 0, 0);
    }
    char tol[32], iters[32], npicked[32], qvalid[32], qnoroot[32], lvalid[32], lnoroot[32];
    snprintf(tol, sizeof tol, "%.9g", (double)(ins_real)ROOT_TOL);
    snprintf(iters, sizeof iters, "%d", ROOT_ITERS);
    snprintf(npicked, sizeof npicked, "%d", picked);
    snprintf(qvalid, sizeof qvalid, "%ld", qst.valid);
    snprintf(qnoroot, sizeof qnoroot, "%ld", qst.no_root);
    snprintf(lvalid, sizeof lvalid, "%ld", lst.valid);
    snprintf(lnoroot, sizeof lnoroot, "%ld", lst.no_root);
    const char *meta[] = {"preset", pname, "tol", tol, "max_iter", iters, "multi_root_picked",
                          npicked, "query_valid", qvalid, "query_no_root", qnoroot,
                          "loss_valid", lvalid, "loss_no_root", lnoroot, NULL};
    snprintf(path, sizeof path, "%s/batch_%s.safetensors", dir, pname);
    int rc = st_write(sf, meta, path);
    if (rc) fprintf(stderr, "dump_query: cannot write %s\n", path);
    else
        printf("dump_query: %s: %zu parameters, %d tensors, %d x %d points (%d picked with "
               "several roots), %ld/%ld candidates valid, %ld points without a root, loss %.9g\n",
               pname, ins_model_num_params(m), ins_model_num_tensors(m), F, N, picked, qst.valid,
               qst.candidates, qst.no_root, loss);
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
    if (dump_preset(INS_PRESET_TINY, 1000, argv[1])) return 1;
    if (dump_preset(INS_PRESET_SMALL, 2000, argv[1])) return 1;
    return 0;
}
