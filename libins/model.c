/* The model: the parameter layout (one flat buffer, a named tensor table pointing into it,
 * the modules holding offsets) and the weight initialisation. */
#include "ins_impl.h"

#include <omp.h>
#include <string.h>

typedef enum { INIT_DEFAULT, INIT_SIREN_FIRST, INIT_SIREN_HIDDEN, INIT_ZERO } init_kind;

typedef struct {
    ins_model *m;
    size_t n;  /* parameters laid out so far */
    init_kind init[INS_MAX_TENSORS];
    float omega[INS_MAX_TENSORS];
} layout;

static size_t add_tensor(layout *L, const char *name, int rows, int cols, ins_part part,
                         init_kind init, float omega)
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
    m->n_tensors++;
    L->n += t->size;
    m->part_params[part] += t->size;
    return t->offset;
}

/* An MLP of `layers` linear maps in -> hidden ... -> out named prefix.i.{weight,bias}. */
static void add_mlp(layout *L, ins_mlp *mlp, const char *prefix, int in, int hidden,
                    int layers, int out, ins_part part, ins_act act, ins_act last_act,
                    int siren, float omega, int zero_last)
{
    memset(mlp, 0, sizeof *mlp);
    INS_ASSERT(layers >= 1 && layers <= INS_MAX_MLP_LAYERS);
    mlp->n_layers = layers;
    mlp->act = act;
    mlp->last_act = last_act;
    mlp->beta = 1;
    mlp->omega = omega;
    for (int i = 0; i < layers; i++) {
        int li = i == 0 ? in : hidden, lo = i == layers - 1 ? out : hidden;
        init_kind k = INIT_DEFAULT;
        if (siren) k = i == 0 ? INIT_SIREN_FIRST : INIT_SIREN_HIDDEN;
        if (zero_last && i == layers - 1) k = INIT_ZERO;
        char name[64];
        snprintf(name, sizeof name, "%s.%d.weight", prefix, i);
        mlp->lin[i].w = add_tensor(L, name, lo, li, part, k, omega);
        snprintf(name, sizeof name, "%s.%d.bias", prefix, i);
        mlp->lin[i].b = add_tensor(L, name, lo, 0, part, k == INIT_ZERO ? INIT_ZERO : INIT_DEFAULT,
                                   omega);
        mlp->lin[i].in = li;
        mlp->lin[i].out = lo;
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
        add_mlp(L, &k->embed, name, cond_in, c->embed_dim, 1, c->embed_dim, part, INS_ACT_SINE,
                INS_ACT_SINE, 1, c->embed_omega, 0);
        int map_in = c->embed_dim + c->pose_dim;
        if (k->kind == INS_COUPLING_2D) {
            snprintf(name, sizeof name, "%s.%d.map_r", prefix, l);
            add_mlp(L, &k->map_r, name, map_in, c->map_hidden, c->map_layers + 1, 1, part,
                    INS_ACT_SOFTPLUS, INS_ACT_NONE, 0, 1, 1);
            k->map_r.cond_dim = c->pose_dim;
        }
        snprintf(name, sizeof name, "%s.%d.map_t", prefix, l);
        add_mlp(L, &k->map_t, name, map_in, c->map_hidden, c->map_layers + 1,
                k->kind == INS_COUPLING_2D ? 2 : 1, part, INS_ACT_SOFTPLUS, INS_ACT_NONE, 0, 1, 1);
        k->map_t.cond_dim = c->pose_dim;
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

static void build_layout(layout *L, const ins_config *c)
{
    ins_model *m = L->m;
    int J = c->n_bones;
    if (uses_pose_code(c)) {
        add_mlp(L, &m->bone_mlp, "bone_encoder.bone", 9, c->bone_hidden, c->bone_layers,
                c->bone_feat, INS_PART_BONE_ENCODER, INS_ACT_SOFTPLUS, INS_ACT_SOFTPLUS, 0, 1, 0);
        add_mlp(L, &m->bone_out, "bone_encoder.out", J * c->bone_feat, 0, 1, c->pose_dim,
                INS_PART_BONE_ENCODER, INS_ACT_NONE, INS_ACT_NONE, 0, 1, 0);
    }
    add_pin(L, &m->pin_c, "pin_c", INS_PART_PIN_C, c);
    add_pin(L, &m->pin_d, "pin_d", INS_PART_PIN_D, c);
    m->lbs.n_bones = J;
    m->lbs.scale = c->lbs_softmax_scale;
    m->lbs.rigid = c->lbs_hidden == 0;
    m->lbs.rest_joints = m->rest_joints;
    m->lbs.parents = m->parents;
    if (!m->lbs.rigid) {
        add_mlp(L, &m->lbs.net, "lbs", 3, c->lbs_hidden, c->lbs_layers + 1, J, INS_PART_LBS,
                INS_ACT_SOFTPLUS, INS_ACT_NONE, 0, 1, 0);
        m->lbs.net.beta = 100;
    }
    int occ_in = 3 + (c->occ_pose_cond ? c->pose_dim : 0);
    add_mlp(L, &m->occ, "occupancy", occ_in, c->occ_hidden, c->occ_layers + 1, 1,
            INS_PART_OCCUPANCY, c->occ_siren ? INS_ACT_SINE : INS_ACT_SOFTPLUS, INS_ACT_NONE,
            c->occ_siren, c->occ_omega, 0);
    m->occ.cond_dim = c->occ_pose_cond ? c->pose_dim : 0;
    if (!c->occ_siren) m->occ.beta = 100;
    m->n_params = L->n;
}

static void init_tensor(ins_real *p, const ins_tensor_info *t, init_kind k, float omega,
                        ins_rng *r)
{
    int fan_in = t->shape[1]; /* for a bias, the caller puts its weight's fan-in here */
    double bound;
    switch (k) {
    case INIT_ZERO: bound = 0; break;
    case INIT_SIREN_FIRST: bound = 1.0 / fan_in; break;
    case INIT_SIREN_HIDDEN: bound = sqrt(6.0 / fan_in) / omega; break;
    default: bound = 1.0 / sqrt((double)fan_in); break;
    }
    for (size_t i = 0; i < t->size; i++) p[i] = (ins_real)((2 * ins_rng_uniform(r) - 1) * bound);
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
        (s = check_range("bone_layers", c->bone_layers, 1, INS_MAX_MLP_LAYERS)) ||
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
        (s = check_range("train_init_bones", c->train_init_bones, 1, c->n_bones)) ||
        (s = check_range("batch_frames", c->batch_frames, 1, 1 << 16)) ||
        (s = check_range("points_per_batch", c->points_per_batch, 1, 1 << 24)))
        return s;
    if (!(c->embed_omega > 0 && c->occ_omega > 0 && c->lbs_softmax_scale > 0 && c->lr_pin >= 0 &&
          c->lr_rest >= 0 && c->warmup_factor >= 0 && c->warmup_factor <= 1 && c->clip_norm >= 0))
        return ins_fail(INS_ERR_INVALID, "config has a frequency, scale or learning rate out of range");
    if ((long)c->bone_feat * c->n_bones > MAX_WIDTH * 16)
        return ins_fail(INS_ERR_INVALID, "config bone_feat * n_bones is too large");
    return INS_OK;
}

ins_status ins_model_create(ins_model **out, const ins_config *cfg, uint64_t seed,
                            const float *rest_joints, const int *parents)
{
    *out = NULL;
    ins_status cs = config_check(cfg);
    if (cs) return cs;
    int J = cfg->n_bones;
    if (parents) {
        ins_status s = ins_skeleton_check(parents, J);
        if (s) return s;
    }
    ins_model *m = calloc(1, sizeof *m);
    if (!m) return ins_fail(INS_ERR_NOMEM, "out of memory");
    m->cfg = *cfg;
    for (int j = 0; j < J; j++) {
        m->parents[j] = parents ? parents[j] : (j == 0 ? -1 : 0);
        for (int i = 0; i < 3; i++) m->rest_joints[3 * j + i] = rest_joints ? rest_joints[3 * j + i] : 0;
    }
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
    for (int i = 0; i < m->n_tensors; i++) {
        ins_tensor_info t = m->tensors[i];
        if (t.ndim == 1) t.shape[1] = m->tensors[i - 1].shape[1]; /* bias: its weight's fan-in */
        init_tensor(m->params + t.offset, &t, Lp->init[i], Lp->omega[i], &r);
    }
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
const int *ins_model_parents(const ins_model *m) { return m->parents; }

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
        int fan_in = t->ndim == 2 ? t->shape[1] : m->tensors[i - 1].shape[1];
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
