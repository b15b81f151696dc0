/* Every layer's hand-written backward against central finite differences, in double
 * precision: normalised error below 1e-6. */
#include <check.h>
#include <string.h>

#include "gradcheck.h"

#define TOL 1e-6
#define H 1e-6

/* ---- elementwise layers and linear ---- */
typedef struct {
    int kind; /* 0 linear, 1 softplus, 2 sine, 3 softmax */
    ins_real *in, *w, *b, *r, *out;
    int n, ix, ldw, o;
    ins_real beta;
} kernel_ctx;

static void kernel_forward(kernel_ctx *c)
{
    size_t len = (size_t)c->n * c->o;
    switch (c->kind) {
    case 0: ins_linear_forward(c->out, c->in, c->w, c->ldw, c->b, c->n, c->ix, c->o); break;
    case 1: ins_softplus_forward(c->out, c->in, c->beta, len); break;
    case 2: ins_sine_forward(c->out, c->in, c->beta, len); break;
    default: ins_softmax_forward(c->out, c->in, c->beta, c->n, c->o); break;
    }
}

static double kernel_loss(void *p)
{
    kernel_ctx *c = p;
    kernel_forward(c);
    double s = 0;
    for (int i = 0; i < c->n * c->o; i++) s += c->r[i] * c->out[i];
    return s;
}

/* Linear layers are ix -> o (at most 6 -> 10, weights 6 wide); the others 7 -> 7. */
static void check_kernel_shape(int kind, ins_real beta, int ix, int o)
{
    ins_rng rng = {42 + kind};
    kernel_ctx c = {.kind = kind, .n = 5, .ix = kind == 0 ? ix : 7, .ldw = 6, .o = kind == 0 ? o : 7, .beta = beta};
    if (kind != 0) c.ix = c.o;
    ins_real in[64], w[64], b[8], r[64], out[64], din[64] = {0}, dw[64] = {0}, db[8] = {0}, dpre[64];
    c.in = in, c.w = w, c.b = b, c.r = r, c.out = out;
    fill_uniform(in, 64, -1, 1, &rng);
    fill_uniform(w, 64, -1, 1, &rng);
    fill_uniform(b, 8, -1, 1, &rng);
    fill_uniform(r, 64, -1, 1, &rng);
    kernel_forward(&c);
    size_t len = (size_t)c.n * c.o;
    switch (kind) {
    case 0: ins_linear_backward(din, dw, db, r, in, w, c.ldw, c.n, c.ix, c.o); break;
    case 1: ins_softplus_backward(din, r, in, beta, len); break;
    case 2: ins_sine_backward(din, r, in, beta, len); break;
    default: ins_softmax_backward(din, r, out, beta, c.n, c.o); break;
    }
    (void)dpre;
    double e = gradcheck(in, (size_t)c.n * c.ix, NULL, din, kernel_loss, &c, H);
    ck_assert_msg(e < TOL, "kind %d input gradient error %g", kind, e);
    if (kind == 0) {
        /* only the first ix columns of each weight row are used; the rest must stay 0 */
        size_t idx[64], k = 0;
        for (int o = 0; o < c.o; o++)
            for (int i = 0; i < c.ix; i++) idx[k++] = (size_t)o * c.ldw + i;
        e = gradcheck(w, k, idx, dw, kernel_loss, &c, H);
        ck_assert_msg(e < TOL, "linear weight gradient error %g", e);
        e = gradcheck(b, c.o, NULL, db, kernel_loss, &c, H);
        ck_assert_msg(e < TOL, "linear bias gradient error %g", e);
        for (int o = 0; o < c.o; o++)
            for (int i = c.ix; i < c.ldw; i++) ck_assert(dw[o * c.ldw + i] == 0);
    }
}

static void check_kernel(int kind, ins_real beta)
{
    check_kernel_shape(kind, beta, 4, 3);
}

START_TEST(linear_grad) { check_kernel(0, 0); }
END_TEST
/* the shapes libins computes without BLAS (narrow_linear.c) */
START_TEST(linear_narrow_grad)
{
    check_kernel_shape(0, 0, 1, 5);
    check_kernel_shape(0, 0, 2, 7);
    check_kernel_shape(0, 0, 5, 1);
    check_kernel_shape(0, 0, 6, 2);
}
END_TEST
START_TEST(softplus_grad) { check_kernel(1, 1); check_kernel(1, 100); }
END_TEST
START_TEST(sine_grad) { check_kernel(2, 30); }
END_TEST
START_TEST(softmax_grad) { check_kernel(3, 20); }
END_TEST

/* ---- modules of a real (tiny) model ---- */
static ins_model *tiny_model(ins_variant v, uint64_t seed)
{
    ins_config cfg;
    ck_assert_int_eq(ins_config_preset(&cfg, INS_PRESET_TINY, v, 5), INS_OK);
    ins_model *m;
    float joints[15] = {0, 0, 0, 0, .3f, 0, 0, .6f, 0, .2f, .5f, 0, -.2f, .5f, 0};
    int parents[5] = {-1, 0, 1, 1, 1};
    ck_assert_int_eq(ins_model_create(&m, &cfg, seed, joints, parents), INS_OK);
    ins_model_randomize(m, seed + 1, 1);
    return m;
}

typedef struct {
    ins_model *m;
    const ins_mlp *mlp;
    ins_real *in, *cond, *r;
    int n;
    ins_arena ar;
} mlp_ctx;

static double mlp_loss(void *p)
{
    mlp_ctx *c = p;
    ins_mlp_acts acts;
    ins_arena_reset(&c->ar);
    const ins_real *y = ins_mlp_forward(&acts, &c->ar, c->m->params, c->mlp, c->in, c->cond, c->n);
    double s = 0;
    for (int i = 0; i < c->n * ins_mlp_out(c->mlp); i++) s += c->r[i] * y[i];
    return s;
}

static void check_mlp(ins_model *m, const ins_mlp *mlp, const char *what)
{
    ins_rng rng = {7};
    int n = 6, ix = mlp->lin[0].in - (mlp->cond_layer == 0 ? mlp->cond_dim : 0), o = ins_mlp_out(mlp);
    ins_real *in = malloc(sizeof(ins_real) * n * ix), *r = malloc(sizeof(ins_real) * n * o);
    ins_real cond[256], dcond[256] = {0};
    ins_real *din = calloc((size_t)n * ix, sizeof(ins_real));
    fill_uniform(in, (size_t)n * ix, -1, 1, &rng);
    fill_uniform(r, (size_t)n * o, -1, 1, &rng);
    fill_uniform(cond, 256, -1, 1, &rng);
    mlp_ctx c = {m, mlp, in, mlp->cond_dim ? cond : NULL, r, n, {0}};
    ins_model_zero_grad(m);
    ins_mlp_acts acts;
    ins_mlp_forward(&acts, &c.ar, m->params, mlp, in, c.cond, n);
    ins_mlp_backward(din, m->grads, mlp->cond_dim ? dcond : NULL, r, &acts, &c.ar, m->params,
                     mlp, in, c.cond, n);
    double e = gradcheck(in, (size_t)n * ix, NULL, din, mlp_loss, &c, H);
    ck_assert_msg(e < TOL, "%s input gradient error %g", what, e);
    if (mlp->cond_dim) {
        e = gradcheck(cond, mlp->cond_dim, NULL, dcond, mlp_loss, &c, H);
        ck_assert_msg(e < TOL, "%s pose-code gradient error %g", what, e);
    }
    for (int l = 0; l < mlp->n_layers; l++) {
        const ins_linear *L = &mlp->lin[l];
        e = gradcheck(m->params + L->w, (size_t)L->in * L->out, NULL, m->grads + L->w, mlp_loss, &c, H);
        ck_assert_msg(e < TOL, "%s layer %d weight gradient error %g", what, l, e);
        e = gradcheck(m->params + L->b, L->out, NULL, m->grads + L->b, mlp_loss, &c, H);
        ck_assert_msg(e < TOL, "%s layer %d bias gradient error %g", what, l, e);
        if (L->wn) {
            e = gradcheck(m->params + L->g, L->out, NULL, m->grads + L->g, mlp_loss, &c, H);
            ck_assert_msg(e < TOL, "%s layer %d weight-norm gain gradient error %g", what, l, e);
        }
    }
    ins_arena_free(&c.ar);
    free(in), free(r), free(din);
}

START_TEST(mlp_grads)
{
    ins_model *m = tiny_model(INS_VARIANT_INS, 3);
    check_mlp(m, &m->occ, "SIREN occupancy");
    check_mlp(m, &m->lbs.net, "LBS network (Softplus 100)");
    check_mlp(m, &m->pin_c.layer[0].embed, "space embedding");
    check_mlp(m, &m->pin_c.layer[0].map_r, "rotation map (pose-conditioned)");
    check_mlp(m, &m->pin_c.layer[1].map_t, "translation map (pose-conditioned)");
    check_mlp(m, &m->bone_mlp, "per-bone encoder MLP");
    ins_model_free(m);
    m = tiny_model(INS_VARIANT_SNARF, 3);
    ck_assert(m->occ.skip_layer > 0 && m->occ.cond_layer > 0 && m->occ.lin[0].wn);
    check_mlp(m, &m->occ, "SNARF occupancy (skip, pose at mid-depth, weight norm)");
    check_mlp(m, &m->bone_out, "SNARF pose embedding (linear)");
    ins_model_free(m);
    m = tiny_model(INS_VARIANT_NO_SIREN, 3);
    check_mlp(m, &m->occ, "no-siren occupancy (skip, weight norm)");
    ins_model_free(m);
}
END_TEST

/* ---- PIN: coupling layers chained ---- */
typedef struct {
    ins_model *m;
    ins_pin pin;
    ins_real *x, *z, *r;
    int n;
    ins_arena ar;
} pin_ctx;

static double pin_loss(void *p)
{
    pin_ctx *c = p;
    ins_real y[3 * 16];
    ins_arena_reset(&c->ar);
    ins_pin_forward(y, NULL, &c->ar, c->m->params, &c->pin, c->z, c->x, c->n);
    double s = 0;
    for (int i = 0; i < 3 * c->n; i++) s += c->r[i] * y[i];
    return s;
}

static void check_pin(int n_layers)
{
    ins_model *m = tiny_model(INS_VARIANT_INS, 11);
    ins_rng rng = {5};
    pin_ctx c = {.m = m, .n = 8};
    c.pin = m->pin_c;
    c.pin.n_layers = n_layers; /* a single 2D, a single 1D (after a 2D) or the whole chain */
    ins_real x[24], r[24], z[64], dx[24], dz[64] = {0}, y[24];
    fill_uniform(x, 24, -1, 1, &rng);
    fill_uniform(r, 24, -1, 1, &rng);
    fill_uniform(z, 64, -1, 1, &rng);
    c.x = x, c.r = r, c.z = z;
    ins_model_zero_grad(m);
    ins_pin_acts acts;
    ins_pin_forward(y, &acts, &c.ar, m->params, &c.pin, z, x, c.n);
    ins_pin_backward(dx, m->grads, dz, r, &acts, &c.ar, m->params, &c.pin, z, c.n);
    double e = gradcheck(x, 24, NULL, dx, pin_loss, &c, H);
    ck_assert_msg(e < TOL, "PIN(%d) input gradient error %g", n_layers, e);
    e = gradcheck(z, m->cfg.pose_dim, NULL, dz, pin_loss, &c, H);
    ck_assert_msg(e < TOL, "PIN(%d) pose-code gradient error %g", n_layers, e);
    for (int i = 0; i < m->n_tensors; i++) {
        const ins_tensor_info *t = &m->tensors[i];
        if (t->part != INS_PART_PIN_C) continue;
        int layer = atoi(t->name + strlen("pin_c."));
        if (layer >= n_layers) continue;
        e = gradcheck(m->params + t->offset, t->size, NULL, m->grads + t->offset, pin_loss, &c, H);
        ck_assert_msg(e < TOL, "%s gradient error %g", t->name, e);
    }
    ins_arena_free(&c.ar);
    ins_model_free(m);
}

START_TEST(coupling_2d_grad) { check_pin(1); }
END_TEST
START_TEST(coupling_1d_grad) { check_pin(2); }
END_TEST
START_TEST(pin_chain_grad) { check_pin(4); }
END_TEST

/* Numerical Jacobian of the whole PIN: determinant 1 (volume preserving). */
START_TEST(pin_jacobian_determinant)
{
    ins_config cfg;
    ins_config_preset(&cfg, INS_PRESET_SMALL, INS_VARIANT_INS, 5);
    ins_model *m;
    ck_assert_int_eq(ins_model_create(&m, &cfg, 9, NULL, NULL), INS_OK);
    ins_model_randomize(m, 10, 1);
    ins_rng rng = {12};
    ins_real z[64];
    fill_uniform(z, 64, -1, 1, &rng);
    ins_arena ar = {0};
    for (int trial = 0; trial < 200; trial++) {
        ins_real x[3], xp[3], xm[3], yp[3], ym[3], Jm[9];
        fill_uniform(x, 3, -1, 1, &rng);
        for (int j = 0; j < 3; j++) {
            memcpy(xp, x, sizeof x);
            memcpy(xm, x, sizeof x);
            xp[j] += 1e-5, xm[j] -= 1e-5;
            ins_pin_forward(yp, NULL, &ar, m->params, &m->pin_c, z, xp, 1);
            ins_pin_forward(ym, NULL, &ar, m->params, &m->pin_c, z, xm, 1);
            for (int i = 0; i < 3; i++) Jm[i * 3 + j] = (yp[i] - ym[i]) / 2e-5;
            ins_arena_reset(&ar);
        }
        double det = Jm[0] * (Jm[4] * Jm[8] - Jm[5] * Jm[7]) - Jm[1] * (Jm[3] * Jm[8] - Jm[5] * Jm[6]) +
                     Jm[2] * (Jm[3] * Jm[7] - Jm[4] * Jm[6]);
        /* and the map must really move points, or the test says nothing */
        ck_assert_msg(fabs(det - 1) < 1e-4, "Jacobian determinant %g at trial %d", det, trial);
        if (trial == 0) {
            double off = 0;
            for (int i = 0; i < 9; i++) off += fabs(Jm[i] - (i % 4 == 0));
            ck_assert_msg(off > 1e-2, "randomised PIN is still the identity");
        }
    }
    ins_arena_free(&ar);
    ins_model_free(m);
}
END_TEST

/* ---- LBS: Jacobian and the parameter backward ---- */
typedef struct {
    ins_model *m;
    ins_real *q, *r;
    ins_real bones[INS_MAX_BONES][12];
    int n;
    ins_arena ar;
} lbs_ctx;

static void random_bones(ins_real (*bones)[12], int J, ins_rng *rng)
{
    for (int b = 0; b < J; b++) {
        ins_real ax[3], t[3];
        fill_uniform(ax, 3, -1, 1, rng);
        fill_uniform(t, 3, -.3, .3, rng);
        double ang = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]) + 1e-9;
        double kx = ax[0] / ang, ky = ax[1] / ang, kz = ax[2] / ang, s = sin(ang * .8), c = cos(ang * .8), v = 1 - c;
        ins_real R[9] = {kx * kx * v + c, kx * ky * v - kz * s, kx * kz * v + ky * s,
                         ky * kx * v + kz * s, ky * ky * v + c, ky * kz * v - kx * s,
                         kz * kx * v - ky * s, kz * ky * v + kx * s, kz * kz * v + c};
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) bones[b][i * 4 + j] = R[i * 3 + j];
            bones[b][i * 4 + 3] = t[i];
        }
    }
}

static double lbs_loss(void *p)
{
    lbs_ctx *c = p;
    ins_arena_reset(&c->ar);
    ins_lbs_acts acts;
    const ins_real *w = ins_lbs_weights(&acts, &c->ar, c->m->params, &c->m->lbs, c->q, c->n);
    ins_real xp[3 * 16];
    ins_lbs_blend(xp, NULL, w, c->q, (const ins_real(*)[12])c->bones, c->m->lbs.joint, c->n, c->m->lbs.n_bones);
    double s = 0;
    for (int i = 0; i < 3 * c->n; i++) s += c->r[i] * xp[i];
    return s;
}

START_TEST(lbs_grads)
{
    ins_model *m = tiny_model(INS_VARIANT_INS, 21);
    ins_rng rng = {22};
    lbs_ctx c = {.m = m, .n = 10};
    ins_real q[30], r[30], Jac[90], xp[30];
    fill_uniform(q, 30, -.5, .5, &rng);
    fill_uniform(r, 30, -1, 1, &rng);
    random_bones(c.bones, m->cfg.n_bones, &rng);
    c.q = q, c.r = r;
    const ins_real(*B)[12] = (const ins_real(*)[12])c.bones;
    ins_lbs_acts acts;
    ins_lbs_weights(&acts, &c.ar, m->params, &m->lbs, q, c.n);
    ins_lbs_jacobian(Jac, &acts, &c.ar, m->params, &m->lbs, q, B, c.n);
    ins_lbs_blend(xp, NULL, acts.w, q, B, m->lbs.joint, c.n, m->lbs.n_bones);
    /* d(r . LBS)/dq = J^T r */
    ins_real dq[30];
    for (int p = 0; p < c.n; p++)
        for (int j = 0; j < 3; j++) {
            dq[3 * p + j] = 0;
            for (int i = 0; i < 3; i++) dq[3 * p + j] += Jac[9 * p + i * 3 + j] * r[3 * p + i];
        }
    ins_model_zero_grad(m);
    ins_lbs_backward_params(m->grads, r, &acts, &c.ar, m->params, &m->lbs, q, B, c.n);
    double e = gradcheck(q, 30, NULL, dq, lbs_loss, &c, H);
    ck_assert_msg(e < TOL, "LBS Jacobian error %g", e);
    for (int l = 0; l < m->lbs.net.n_layers; l++) {
        const ins_linear *L = &m->lbs.net.lin[l];
        e = gradcheck(m->params + L->w, (size_t)L->in * L->out, NULL, m->grads + L->w, lbs_loss, &c, H);
        ck_assert_msg(e < TOL, "LBS layer %d weight gradient error %g", l, e);
        e = gradcheck(m->params + L->b, L->out, NULL, m->grads + L->b, lbs_loss, &c, H);
        ck_assert_msg(e < TOL, "LBS layer %d bias gradient error %g", l, e);
    }
    ins_arena_free(&c.ar);
    ins_model_free(m);
}
END_TEST

/* ---- bone encoder ---- */
typedef struct {
    ins_model *m;
    ins_real bones[INS_MAX_BONES][12];
    ins_real *r;
} enc_ctx;

static double enc_loss(void *p)
{
    enc_ctx *c = p;
    ins_pose pose;
    ck_assert_int_eq(ins_pose_prepare(&pose, c->m, &c->bones[0][0]), INS_OK);
    double s = 0;
    for (int i = 0; i < c->m->cfg.pose_dim; i++) s += c->r[i] * pose.z[i];
    ins_pose_free(&pose);
    return s;
}

START_TEST(bone_encoder_grad)
{
    ins_model *m = tiny_model(INS_VARIANT_INS, 31);
    ins_rng rng = {32};
    enc_ctx c = {.m = m};
    ins_real r[64];
    fill_uniform(r, 64, -1, 1, &rng);
    random_bones(c.bones, m->cfg.n_bones, &rng);
    c.r = r;
    ins_pose pose;
    ck_assert_int_eq(ins_pose_prepare(&pose, m, &c.bones[0][0]), INS_OK);
    ins_model_zero_grad(m);
    ins_bone_encoder_backward(m->grads, r, &pose, m);
    ins_pose_free(&pose);
    for (int i = 0; i < m->n_tensors; i++) {
        const ins_tensor_info *t = &m->tensors[i];
        if (t->part != INS_PART_BONE_ENCODER) continue;
        double e = gradcheck(m->params + t->offset, t->size, NULL, m->grads + t->offset, enc_loss, &c, H);
        ck_assert_msg(e < TOL, "%s gradient error %g", t->name, e);
    }
    ins_model_free(m);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("layer gradients (double precision)");
    TCase *tc = tcase_create("finite differences");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, linear_grad);
    tcase_add_test(tc, linear_narrow_grad);
    tcase_add_test(tc, softplus_grad);
    tcase_add_test(tc, sine_grad);
    tcase_add_test(tc, softmax_grad);
    tcase_add_test(tc, mlp_grads);
    tcase_add_test(tc, coupling_2d_grad);
    tcase_add_test(tc, coupling_1d_grad);
    tcase_add_test(tc, pin_chain_grad);
    tcase_add_test(tc, pin_jacobian_determinant);
    tcase_add_test(tc, lbs_grads);
    tcase_add_test(tc, bone_encoder_grad);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
