/* The model: the parameter layout (one flat buffer, a named tensor table pointing into it,
 * the modules holding offsets) and the weight initialisation. */
#include "ins_impl.h"

#include <omp.h>
#include <string.h>

typedef enum {
    INIT_DEFAULT,      /* PyTorch's nn.Linear: uniform +-1/sqrt(fan_in) */
    INIT_SIREN_FIRST,
    INIT_SIREN_HIDDEN,
    INIT_ZERO,
    INIT_GEOMETRIC,    /* SNARF's hidden layers: N(0, sqrt(2/out)), bias 0 */
    INIT_GEOMETRIC_LAST, /* SNARF's output: N(-sqrt(pi)/sqrt(in), 1e-4), bias +1 */
    INIT_WN_GAIN       /* weight-norm gain: the norm of its weight's row (set afterwards) */
} init_kind;

typedef struct {
    ins_model *m;
    size_t n;  /* parameters laid out so far */
    init_kind init[INS_MAX_TENSORS];
    float omega[INS_MAX_TENSORS];
    int fan_in[INS_MAX_TENSORS];   /* of the layer a tensor belongs to */
    int weight_of[INS_MAX_TENSORS]; /* a gain's weight tensor */
} layout;

static size_t add_tensor(layout *L, const char *name, int rows, int cols, ins_part part,
                         init_kind init, float omega, int fan_in)
{
    ins_model *m = L->m;
    INS_ASSERT(m->n_tensors < INS_MAX_TENSORS);
    ins_tensor_info *t = &m->tensors[m->n_tensors];
    snprintf(t->name, sizeof t->name, "%s", name);
    t->ndim = cols > 0 ? 2 : 1;
    t->shape[0] = rows;
    t->shape[1] = cols > 0 ? cols : 0;
    t->size = (size_t)rows * (cols > 0 ? cols : 1);
    t->offset = L->n;
    t->part = part;
    L->init[m->n_tensors] = init;
    L->omega[m->n_tensors] = omega;
    L->fan_in[m->n_tensors] = fan_in;
    L->weight_of[m->n_tensors] = m->n_tensors - 2;
    m->n_tensors++;
    L->n += t->size;
    m->part_params[part] += t->size;
    return t->offset;
}

/* What an MLP looks like; zero fields are the plain case. */
typedef struct {
    int in, hidden, layers, out; /* in: per-row inputs (without the per-call vector) */
    ins_act act, last_act;
    int siren;          /* SIREN initialisation with frequency omega */
    float omega;
    int zero_last;      /* last layer zero (PIN maps: identity at start) */
    int cond_dim, cond_layer;
    int skip_layer;     /* > 0: input concatenated again there (the layer before gives
                           hidden - in outputs, so the width stays hidden) */
    int weight_norm;
    int geometric;      /* SNARF's geometric initialisation */
} mlp_spec;

/* An MLP named prefix.i.{weight,bias} (weight_v, bias, weight_g with weight norm). */
static void add_mlp(layout *L, ins_mlp *mlp, const char *prefix, ins_part part, mlp_spec sp)
{
    memset(mlp, 0, sizeof *mlp);
    INS_ASSERT(sp.layers >= 1 && sp.layers <= INS_MAX_MLP_LAYERS);
    INS_ASSERT(sp.skip_layer < sp.layers);
    mlp->n_layers = sp.layers;
    mlp->act = sp.act;
    mlp->last_act = sp.last_act;
    mlp->beta = 1;
    mlp->omega = sp.omega;
    mlp->cond_dim = sp.cond_dim;
    mlp->cond_layer = sp.cond_layer;
    mlp->skip_layer = sp.skip_layer;
    for (int i = 0; i < sp.layers; i++) {
        int last = i == sp.layers - 1;
        int li = i == 0 ? sp.in : sp.hidden, lo = last ? sp.out : sp.hidden;
        if (sp.skip_layer > 0 && i + 1 == sp.skip_layer) lo = sp.hidden - sp.in;
        if (i == sp.cond_layer) li += sp.cond_dim;
        init_kind k = INIT_DEFAULT;
        if (sp.siren) k = i == 0 ? INIT_SIREN_FIRST : INIT_SIREN_HIDDEN;
        if (sp.geometric) k = last ? INIT_GEOMETRIC_LAST : INIT_GEOMETRIC;
        if (sp.zero_last && last) k = INIT_ZERO;
        char name[64];
        ins_linear *lin = &mlp->lin[i];
        snprintf(name, sizeof name, sp.weight_norm ? "%s.%d.weight_v" : "%s.%d.weight", prefix, i);
        lin->w = add_tensor(L, name, lo, li, part, k, sp.omega, li);
        snprintf(name, sizeof name, "%s.%d.bias", prefix, i);
        lin->b = add_tensor(L, name, lo, 0, part, k, sp.omega, li);
        if (sp.weight_norm) {
            snprintf(name, sizeof name, "%s.%d.weight_g", prefix, i);
            lin->g = add_tensor(L, name, lo, 0, part, INIT_WN_GAIN, sp.omega, li);
            lin->wn = 1;
        }
        lin->in = li;
        lin->out = lo;
    }
}

/* Layer l is 2D for even l, 1D for odd l; each pair moves its axis on by one, so every
 * coordinate is both rotated and shifted every 6 layers. */
static void add_pin(layout *L, ins_pin *pin, const char *prefix, ins_part part,
                    const ins_config *c)
{
    pin->n_layers = c->pin_layers;
    for (int l = 0; l < c->pin_layers; l++) {
        ins_coupling *k = &pin->layer[l];
        k->kind = l % 2 == 0 ? INS_COUPLING_2D : INS_COUPLING_1D;
        k->axis = (l / 2) % 3;
        int cond_in = k->kind == INS_COUPLING_2D ? 1 : 2;
        char name[48];
        snprintf(name, sizeof name, "%s.%d.embed", prefix, l);
        add_mlp(L, &k->embed, name, part,
                (mlp_spec){.in = cond_in, .hidden = c->embed_dim, .layers = 1, .out = c->embed_dim,
                           .act = INS_ACT_SINE, .last_act = INS_ACT_SINE, .siren = 1,
                           .omega = c->embed_omega});
        mlp_spec map = {.in = c->embed_dim, .hidden = c->map_hidden, .layers = c->map_layers + 1,
                        .act = INS_ACT_SOFTPLUS, .last_act = INS_ACT_NONE, .omega = 1,
                        .zero_last = 1, .cond_dim = c->pose_dim};
        if (k->kind == INS_COUPLING_2D) {
            snprintf(name, sizeof name, "%s.%d.map_r", prefix, l);
            map.out = 1;
            add_mlp(L, &k->map_r, name, part, map);
        }
        snprintf(name, sizeof name, "%s.%d.map_t", prefix, l);
        map.out = k->kind == INS_COUPLING_2D ? 2 : 1;
        add_mlp(L, &k->map_t, name, part, map);
    }
}

static int uses_pose_code(const ins_config *c)
{
    return c->pin_layers > 0 || c->occ_pose_cond;
}

int ins_model_uses_pose_code(const ins_model *m)
{
    return uses_pose_code(&m->cfg);
}

/* Pose features per bone (pose.c): the 6-D rotation relative to the parent. */
#define BONE_FEATURES 6

static void build_layout(layout *L, const ins_config *c)
{
    ins_model *m = L->m;
    int J = c->n_bones;
    if (uses_pose_code(c)) {
        int feat = BONE_FEATURES;
        if (c->bone_layers > 0) {
            add_mlp(L, &m->bone_mlp, "bone_encoder.bone", INS_PART_BONE_ENCODER,
                    (mlp_spec){.in = BONE_FEATURES, .hidden = c->bone_hidden,
                               .layers = c->bone_layers, .out = c->bone_feat,
                               .act = INS_ACT_SOFTPLUS, .last_act = INS_ACT_SOFTPLUS, .omega = 1});
            feat = c->bone_feat;
        }
        add_mlp(L, &m->bone_out, "bone_encoder.out", INS_PART_BONE_ENCODER,
                (mlp_spec){.in = J * feat, .layers = 1, .out = c->pose_dim, .omega = 1});
    }
    add_pin(L, &m->pin_c, "pin_c", INS_PART_PIN_C, c);
    add_pin(L, &m->pin_d, "pin_d", INS_PART_PIN_D, c);
    m->lbs.n_bones = m->n_skin;
    m->lbs.scale = c->lbs_softmax_scale;
    m->lbs.rigid = c->lbs_hidden == 0;
    m->lbs.joint = m->skin_joint;
    m->lbs.rest_joints = m->skin_model_joints;
    m->lbs.parents = m->skin_parents;
    if (!m->lbs.rigid) {
        add_mlp(L, &m->lbs.net, "lbs", INS_PART_LBS,
                (mlp_spec){.in = 3, .hidden = c->lbs_hidden, .layers = c->lbs_layers + 1, .out = m->n_skin,
                           .act = INS_ACT_SOFTPLUS, .last_act = INS_ACT_NONE, .omega = 1,
                           .weight_norm = c->lbs_weight_norm});
        m->lbs.net.beta = 100;
    }
    add_mlp(L, &m->occ, "occupancy", INS_PART_OCCUPANCY,
            (mlp_spec){.in = 3, .hidden = c->occ_hidden, .layers = c->occ_layers + 1, .out = 1,
                       .act = c->occ_siren ? INS_ACT_SINE : INS_ACT_SOFTPLUS,
                       .last_act = INS_ACT_NONE, .siren = c->occ_siren, .omega = c->occ_omega,
                       .cond_dim = c->occ_pose_cond ? c->pose_dim : 0,
                       .cond_layer = c->occ_cond_layer, .skip_layer = c->occ_skip_layer,
                       .weight_norm = c->occ_weight_norm, .geometric = c->occ_geometric});
    if (!c->occ_siren) m->occ.beta = 100;
    m->n_params = L->n;
}

static void init_tensor(ins_real *p, const ins_tensor_info *t, init_kind k, float omega,
                        int fan_in, ins_rng *r)
{
    int bias = t->ndim == 1, out = t->shape[0];
    if (k == INIT_WN_GAIN) return; /* after its weight */
    if (k == INIT_GEOMETRIC || k == INIT_GEOMETRIC_LAST) {
        double mean = k == INIT_GEOMETRIC ? 0 : -sqrt(M_PI) / sqrt((double)fan_in);
        double sd = k == INIT_GEOMETRIC ? sqrt(2.0) / sqrt((double)out) : 1e-4;
        for (size_t i = 0; i < t->size; i++)
            p[i] = bias ? (k == INIT_GEOMETRIC ? 0 : 1) : (ins_real)(mean + sd * ins_rng_normal(r));
        return;
    }
    double bound;
    switch (k) {
    case INIT_ZERO: bound = 0; break;
    case INIT_SIREN_FIRST: bound = 1.0 / fan_in; break;
    case INIT_SIREN_HIDDEN: bound = sqrt(6.0 / fan_in) / omega; break;
    default: bound = 1.0 / sqrt((double)fan_in); break;
    }
    if (bias && k != INIT_ZERO) bound = 1.0 / sqrt((double)fan_in); /* nn.Linear's bias */
    for (size_t i = 0; i < t->size; i++) p[i] = (ins_real)((2 * ins_rng_uniform(r) - 1) * bound);
}

/* g = |v| per row: the effective weight starts as the initialised one. */
static void init_gain(ins_real *P, const ins_tensor_info *g, const ins_tensor_info *v)
{
    for (int o = 0; o < g->shape[0]; o++) {
        double s = 0;
        for (int j = 0; j < v->shape[1]; j++) {
            double x = P[v->offset + (size_t)o * v->shape[1] + j];
            s += x * x;
        }
        P[g->offset + o] = (ins_real)sqrt(s);
    }
}

ins_status ins_skeleton_check(const int *parents, int J)
{
    for (int j = 0; j < J; j++) {
        if (parents[j] < -1 || parents[j] >= J)
            return ins_fail(INS_ERR_INVALID, "joint %d has parent %d, outside 0..%d", j,
                            parents[j], J - 1);
        int p = parents[j], steps = 0;
        while (p >= 0 && steps <= J) p = parents[p], steps++;
        if (steps > J) return ins_fail(INS_ERR_INVALID, "the skeleton has a cycle through joint %d", j);
    }
    return INS_OK;
}

/* Sizes a config may hold: a checkpoint's config comes from a file. */
#define MAX_WIDTH 4096

static ins_status check_range(const char *what, long v, long lo, long hi)
{
    if (v < lo || v > hi)
        return ins_fail(INS_ERR_INVALID, "config %s = %ld is outside %ld..%ld", what, v, lo, hi);
    return INS_OK;
}

static ins_status config_check(const ins_config *c)
{
    ins_status s;
    if ((s = check_range("n_bones", c->n_bones, 1, INS_MAX_BONES)) ||
        (s = check_range("pose_dim", c->pose_dim, 1, MAX_WIDTH)) ||
        (s = check_range("bone_hidden", c->bone_hidden, 1, MAX_WIDTH)) ||
        (s = check_range("bone_layers", c->bone_layers, 0, INS_MAX_MLP_LAYERS)) ||
        (s = check_range("bone_feat", c->bone_feat, 1, MAX_WIDTH)) ||
        (s = check_range("pin_layers", c->pin_layers, 0, INS_MAX_PIN_LAYERS)) ||
        (s = check_range("embed_dim", c->embed_dim, 1, MAX_WIDTH)) ||
        (s = check_range("map_hidden", c->map_hidden, 1, MAX_WIDTH)) ||
        (s = check_range("map_layers", c->map_layers, 0, INS_MAX_MLP_LAYERS - 1)) ||
        (s = check_range("lbs_hidden", c->lbs_hidden, 0, MAX_WIDTH)) ||
        (s = check_range("lbs_layers", c->lbs_layers, c->lbs_hidden > 0, INS_MAX_MLP_LAYERS - 1)) ||
        (s = check_range("occ_hidden", c->occ_hidden, 1, MAX_WIDTH)) ||
        (s = check_range("occ_layers", c->occ_layers, 0, INS_MAX_MLP_LAYERS - 1)) ||
        (s = check_range("occ_siren", c->occ_siren, 0, 1)) ||
        (s = check_range("occ_pose_cond", c->occ_pose_cond, 0, 1)) ||
        (s = check_range("occ_skip_layer", c->occ_skip_layer, 0, c->occ_layers)) ||
        (s = check_range("occ_cond_layer", c->occ_cond_layer, 0, c->occ_layers)) ||
        (s = check_range("occ_weight_norm", c->occ_weight_norm, 0, 1)) ||
        (s = check_range("occ_geometric", c->occ_geometric, 0, 1)) ||
        (s = check_range("lbs_weight_norm", c->lbs_weight_norm, 0, 1)) ||
        (s = check_range("bootstrap_steps", c->bootstrap_steps, 0, 100000000)) ||
        (s = check_range("train_init_bones", c->train_init_bones, 1, c->n_bones)) ||
        (s = check_range("batch_frames", c->batch_frames, 1, 1 << 16)) ||
        (s = check_range("points_per_batch", c->points_per_batch, 1, 1 << 24)))
        return s;
    if (!(c->embed_omega > 0 && c->occ_omega > 0 && c->lbs_softmax_scale > 0 && c->lr_pin >= 0 &&
          c->lr_rest >= 0 && c->warmup_factor >= 0 && c->warmup_factor <= 1 && c->clip_norm >= 0))
        return ins_fail(INS_ERR_INVALID, "config has a frequency, scale or learning rate out of range");
    if (c->occ_skip_layer > 0 && c->occ_hidden <= 3)
        return ins_fail(INS_ERR_INVALID, "config occ_hidden = %d is too narrow for a skip connection", c->occ_hidden);
    if ((long)c->bone_feat * c->n_bones > MAX_WIDTH * 16)
        return ins_fail(INS_ERR_INVALID, "config bone_feat * n_bones is too large");
    return INS_OK;
}

ins_status ins_model_skin_derive(ins_model *m)
{
    int J = m->cfg.n_bones, K = m->n_skin;
    int bone_of[INS_MAX_BONES];
    if (K < 1 || K > J) return ins_fail(INS_ERR_INVALID, "%d skinning joints: expected 1 to %d", K, J);
    for (int k = 0; k < K; k++)
        if (m->skin_joint[k] < 0 || m->skin_joint[k] >= J || (k > 0 && m->skin_joint[k] <= m->skin_joint[k - 1]))
            return ins_fail(INS_ERR_INVALID, "skinning joint %d is not an ascending joint index below %d",
                            m->skin_joint[k], J);
    for (int j = 0; j < J; j++) bone_of[j] = -1;
    for (int k = 0; k < K; k++) bone_of[m->skin_joint[k]] = k;
    for (int j = 0; j < J; j++) {
        int a = j; /* the skeleton is acyclic (ins_skeleton_check) */
        while (a >= 0 && bone_of[a] < 0) a = m->parents[a];
        if (a < 0)
            return ins_fail(INS_ERR_INVALID, "joint %d has no skinning joint among itself and its ancestors: "
                            "its root must be a skinning joint", j);
        m->skin_of[j] = bone_of[a];
    }
    for (int k = 0; k < K; k++) {
        int p = m->parents[m->skin_joint[k]];
        m->skin_parents[k] = p < 0 ? -1 : m->skin_of[p];
    }
    return INS_OK;
}

ins_status ins_model_create(ins_model **out, const ins_config *cfg, uint64_t seed,
                            const float *rest_joints, const int *parents)
{
    return ins_model_create_skin(out, cfg, seed, rest_joints, parents, NULL, 0);
}

ins_status ins_model_create_skin(ins_model **out, const ins_config *cfg, uint64_t seed,
                                 const float *rest_joints, const int *parents, const int *skin,
                                 int n_skin)
{
    *out = NULL;
    ins_status cs = config_check(cfg);
    if (cs) return cs;
    int J = cfg->n_bones;
    if (parents) {
        ins_status s = ins_skeleton_check(parents, J);
        if (s) return s;
    }
    if (skin && (n_skin < 1 || n_skin > J))
        return ins_fail(INS_ERR_INVALID, "%d skinning joints: expected 1 to %d", n_skin, J);
    ins_model *m = calloc(1, sizeof *m);
    if (!m) return ins_fail(INS_ERR_NOMEM, "out of memory");
    m->cfg = *cfg;
    for (int j = 0; j < J; j++) {
        m->parents[j] = parents ? parents[j] : (j == 0 ? -1 : 0);
        for (int i = 0; i < 3; i++) m->rest_joints[3 * j + i] = rest_joints ? rest_joints[3 * j + i] : 0;
    }
    m->n_skin = skin ? n_skin : J;
    for (int k = 0; k < m->n_skin; k++) m->skin_joint[k] = skin ? skin[k] : k;
    ins_status ss = ins_model_skin_derive(m);
    if (ss) {
        free(m);
        return ss;
    }
    ins_model_set_normalization(m, m->rest_joints, 1); /* the root's rest position, units kept */
    layout *Lp = calloc(1, sizeof *Lp);
    if (!Lp) {
        free(m);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    Lp->m = m;
    build_layout(Lp, cfg);
    size_t n = m->n_params ? m->n_params : 1;
    m->params = calloc(n, sizeof(ins_real));
    m->grads = calloc(n, sizeof(ins_real));
    m->adam_m = calloc(n, sizeof(ins_real));
    m->adam_v = calloc(n, sizeof(ins_real));
    if (!m->params || !m->grads || !m->adam_m || !m->adam_v) {
        free(Lp);
        ins_model_free(m);
        return ins_fail(INS_ERR_NOMEM, "out of memory for %zu parameters", n);
    }
    ins_rng r = {seed};
    for (int i = 0; i < m->n_tensors; i++)
        init_tensor(m->params + m->tensors[i].offset, &m->tensors[i], Lp->init[i], Lp->omega[i],
                    Lp->fan_in[i], &r);
    for (int i = 0; i < m->n_tensors; i++)
        if (Lp->init[i] == INIT_WN_GAIN)
            init_gain(m->params, &m->tensors[i], &m->tensors[Lp->weight_of[i]]);
    free(Lp);
    *out = m;
    return INS_OK;
}

void ins_model_free(ins_model *m)
{
    if (!m) return;
    free(m->params);
    free(m->grads);
    free(m->adam_m);
    free(m->adam_v);
    free(m->slot_grads);
    free(m);
}

const ins_config *ins_model_config(const ins_model *m) { return &m->cfg; }
size_t ins_model_num_params(const ins_model *m) { return m->n_params; }
size_t ins_model_part_params(const ins_model *m, ins_part p) { return m->part_params[p]; }
ins_real *ins_model_params(ins_model *m) { return m->params; }
ins_real *ins_model_grads(ins_model *m) { return m->grads; }
ins_real *ins_model_adam_m(ins_model *m) { return m->adam_m; }
ins_real *ins_model_adam_v(ins_model *m) { return m->adam_v; }
long ins_model_step(const ins_model *m) { return m->step; }
int ins_model_num_tensors(const ins_model *m) { return m->n_tensors; }
const float *ins_model_rest_joints(const ins_model *m) { return m->rest_joints; }

ins_status ins_model_set_normalization(ins_model *m, const float *center, float scale)
{
    if (!(scale > 0) || !isfinite(scale) || !isfinite(center[0]) || !isfinite(center[1]) ||
        !isfinite(center[2]))
        return ins_fail(INS_ERR_INVALID, "normalisation needs a finite centre and a positive scale");
    float c[3] = {center[0], center[1], center[2]}; /* center may point into the model */
    memcpy(m->norm, c, sizeof c);
    m->norm[3] = scale;
    for (int j = 0; j < m->cfg.n_bones; j++)
        for (int i = 0; i < 3; i++)
            m->model_joints[3 * j + i] = scale * (m->rest_joints[3 * j + i] - c[i]);
    for (int k = 0; k < m->n_skin; k++)
        memcpy(m->skin_model_joints + 3 * k, m->model_joints + 3 * m->skin_joint[k], sizeof(float) * 3);
    return INS_OK;
}

ins_status ins_model_set_reach(ins_model *m, float reach)
{
    if (!(reach >= 0) || !isfinite(reach)) return ins_fail(INS_ERR_INVALID, "the body's reach must be finite and >= 0");
    m->reach = reach;
    return INS_OK;
}

float ins_model_reach(const ins_model *m) { return m->reach; }

void ins_model_normalization(const ins_model *m, float *center, float *scale)
{
    memcpy(center, m->norm, sizeof(float) * 3);
    *scale = m->norm[3];
}
const int *ins_model_parents(const ins_model *m) { return m->parents; }

const int *ins_model_skin_joints(const ins_model *m, int *n_skin)
{
    *n_skin = m->n_skin;
    return m->skin_joint;
}

const int *ins_model_skin_parents(const ins_model *m) { return m->skin_parents; }

const ins_tensor_info *ins_model_tensor(const ins_model *m, int i)
{
    return i >= 0 && i < m->n_tensors ? &m->tensors[i] : NULL;
}

void ins_model_zero_grad(ins_model *m)
{
    memset(m->grads, 0, sizeof(ins_real) * m->n_params);
}

void ins_model_randomize(ins_model *m, uint64_t seed, ins_real scale)
{
    ins_rng r = {seed};
    for (int i = 0; i < m->n_tensors; i++) {
        const ins_tensor_info *t = &m->tensors[i];
        int w = i; /* a bias or gain: the fan-in of the weight before it */
        while (w > 0 && m->tensors[w].ndim != 2) w--;
        int fan_in = m->tensors[w].shape[1] > 0 ? m->tensors[w].shape[1] : 1;
        double bound = scale / sqrt((double)fan_in);
        ins_real *p = m->params + t->offset;
        int zero_init = strstr(t->name, ".map_") != NULL;
        for (size_t k = 0; k < t->size; k++) {
            double u = (2 * ins_rng_uniform(&r) - 1) * bound;
            /* give the identity-initialised maps weights of their own; keep the rest near
               their initialisation so the sine layers stay in range */
            p[k] = zero_init ? (ins_real)u : p[k] + (ins_real)(0.1 * u);
        }
    }
}

void ins_set_threads(int n)
{
    if (n > 0) omp_set_num_threads(n);
}
