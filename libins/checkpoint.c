/* Checkpoints are safetensors files (safetensors.c): numpy and PyTorch users read them with
 * a few lines. The metadata carries the config, the step and a CRC-32 of the data, so a
 * corrupt file is refused instead of loaded. */
#include "ins_impl.h"

#include <jansson.h>
#include <string.h>
#include <zlib.h>

#define FORMAT_NAME "ins-checkpoint-2"

#ifdef INS_DOUBLE
#define REAL_DTYPE "F64"
#else
#define REAL_DTYPE "F32"
#endif

typedef enum { FIELD_INT, FIELD_FLOAT } field_kind;
typedef struct {
    const char *name;
    size_t offset;
    field_kind kind;
} config_field;

#define FI(f) {#f, offsetof(ins_config, f), FIELD_INT}
#define FF(f) {#f, offsetof(ins_config, f), FIELD_FLOAT}
static const config_field fields[] = {
    FI(n_bones),     FI(pose_dim),      FI(bone_hidden),   FI(bone_layers),  FI(bone_feat),
    FI(pin_layers),  FI(embed_dim),     FI(map_hidden),    FI(map_layers),   FI(lbs_hidden),
    FI(lbs_layers),  FI(occ_hidden),    FI(occ_layers),    FI(occ_siren),    FI(occ_pose_cond),
    FF(embed_omega), FF(occ_omega),     FF(lbs_softmax_scale), FF(lr_pin),   FF(lr_rest),
    FF(warmup_factor), FI(warmup_steps), FF(clip_norm),    FI(batch_frames), FI(points_per_batch),
    FI(train_init_bones), FI(occ_cond_layer), FI(occ_skip_layer), FI(occ_weight_norm),
    FI(occ_geometric), FI(lbs_weight_norm), FI(bootstrap_steps), FF(surface_fraction),
    FI(bootstrap_nearest), FF(lr_final),
};
/* Fields added after ins-checkpoint-2 was first written: absent means the old behaviour (0). */
static int optional_field(const char *name)
{
    return !strcmp(name, "bootstrap_nearest") || !strcmp(name, "lr_final");
}

static char *config_to_json(const ins_config *c)
{
    json_t *o = json_object();
    json_object_set_new(o, "preset", json_string(ins_preset_name(c->preset)));
    json_object_set_new(o, "variant", json_string(ins_variant_name(c->variant)));
    for (size_t i = 0; i < sizeof fields / sizeof *fields; i++) {
        const char *p = (const char *)c + fields[i].offset;
        json_object_set_new(o, fields[i].name, fields[i].kind == FIELD_INT
                                                   ? json_integer(*(const int *)p)
                                                   : json_real(*(const float *)p));
    }
    char *s = json_dumps(o, JSON_COMPACT | JSON_SORT_KEYS);
    json_decref(o);
    return s;
}

static ins_status config_from_json(ins_config *c, const char *text)
{
    json_error_t err;
    json_t *o = json_loads(text, 0, &err);
    if (!o || !json_is_object(o)) {
        json_decref(o);
        return ins_fail(INS_ERR_FORMAT, "checkpoint config is not valid JSON");
    }
    memset(c, 0, sizeof *c);
    ins_status s = INS_OK;
    if (ins_preset_parse(json_string_value(json_object_get(o, "preset")), &c->preset) ||
        ins_variant_parse(json_string_value(json_object_get(o, "variant")), &c->variant))
        s = ins_fail(INS_ERR_FORMAT, "checkpoint config has no valid preset/variant");
    for (size_t i = 0; !s && i < sizeof fields / sizeof *fields; i++) {
        json_t *v = json_object_get(o, fields[i].name);
        char *p = (char *)c + fields[i].offset;
        if (!v && optional_field(fields[i].name)) continue;
        if (!json_is_number(v)) s = ins_fail(INS_ERR_FORMAT, "checkpoint config lacks '%s'", fields[i].name);
        else if (fields[i].kind == FIELD_INT) {
            json_int_t x = json_is_integer(v) ? json_integer_value(v) : -1;
            if (x < 0 || x > 1 << 24) s = ins_fail(INS_ERR_FORMAT, "checkpoint config '%s' is out of range", fields[i].name);
            *(int *)p = (int)x;
        } else {
            double x = json_number_value(v);
            if (!isfinite(x)) s = ins_fail(INS_ERR_FORMAT, "checkpoint config '%s' is not finite", fields[i].name);
            *(float *)p = (float)x;
        }
    }
    json_decref(o);
    return s;
}

/* A checkpoint tensor: where it comes from when saving, where it goes when loading. */
typedef struct {
    ins_st_entry st;
    void *dst;
} entry;

/* The skinning joints (ins_model_create_skin) came after ins-checkpoint-2 was first
 * written: a checkpoint without this tensor has all joints (and one with all joints is
 * written without it). */
#define SKIN_JOINTS "skeleton.skin_joints"

/* Every tensor of a checkpoint, in file order. *n entries into a caller array; with_skin:
 * the skinning joints' tensor too. */
static int list_entries(entry *e, ins_model *m, char (*names)[80], int with_skin)
{
    int k = 0;
    const char *prefix[3] = {"", "adam_m.", "adam_v."};
    ins_real *buf[3] = {m->params, m->adam_m, m->adam_v};
    for (int g = 0; g < 3; g++)
        for (int i = 0; i < m->n_tensors; i++, k++) {
            const ins_tensor_info *t = &m->tensors[i];
            snprintf(names[k], 80, "%s%s", prefix[g], t->name);
            e[k] = (entry){{names[k], REAL_DTYPE, t->ndim, {t->shape[0], t->shape[1]},
                            buf[g] + t->offset, t->size * sizeof(ins_real)},
                           buf[g] + t->offset};
        }
    int J = m->cfg.n_bones;
    e[k++] = (entry){{"skeleton.rest_joints", "F32", 2, {J, 3}, m->rest_joints, sizeof(float) * 3 * J},
                     m->rest_joints};
    e[k++] = (entry){{"skeleton.parents", "I32", 1, {J}, m->parents, sizeof(int) * J}, m->parents};
    e[k++] = (entry){{"skeleton.normalization", "F32", 1, {4}, m->norm, sizeof m->norm}, m->norm};
    if (with_skin)
        e[k++] = (entry){{SKIN_JOINTS, "I32", 1, {m->n_skin}, m->skin_joint, sizeof(int) * m->n_skin},
                         m->skin_joint};
    return k;
}

ins_status ins_checkpoint_save(const ins_model *mc, const char *path)
{
    ins_model *m = (ins_model *)mc; /* entries point into it; nothing is written to it */
    int cap = 3 * m->n_tensors + 4;
    entry *e = calloc(cap, sizeof *e);
    char(*names)[80] = calloc(cap, sizeof *names);
    ins_st_entry *st = calloc(cap, sizeof *st);
    if (!e || !names || !st) {
        free(e), free(names), free(st);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    /* all joints: no tensor, so the file is the one earlier versions write and read */
    int n = list_entries(e, m, names, m->n_skin < m->cfg.n_bones);
    uLong crc = crc32(0, Z_NULL, 0);
    for (int i = 0; i < n; i++) {
        st[i] = e[i].st;
        crc = crc32(crc, st[i].data, (uInt)st[i].bytes);
    }
    char *cfg = config_to_json(&m->cfg), step[32], crcs[16], reach[32];
    snprintf(step, sizeof step, "%ld", m->step);
    snprintf(crcs, sizeof crcs, "%08lx", (unsigned long)crc);
    snprintf(reach, sizeof reach, "%.9g", m->reach);
    /* "reach" came after ins-checkpoint-2 was first written: optional when reading */
    const char *meta[] = {"format", FORMAT_NAME, "config", cfg, "step", step, "crc32", crcs, "reach", reach};
    ins_status s = cfg ? ins_st_write(path, st, n, meta, 5) : ins_fail(INS_ERR_NOMEM, "out of memory");
    free(cfg);
    free(e), free(names), free(st);
    return s;
}

/* One tensor of the file against what the model expects. */
static ins_status check_entry(const entry *e, const ins_st_file *f, const char *path)
{
    ins_st_tensor t;
    if (!ins_st_get(f, e->st.name, &t)) return ins_fail(INS_ERR_MISMATCH, "%s: tensor '%s' is missing", path, e->st.name);
    if (strcmp(t.dtype, e->st.dtype) != 0)
        return ins_fail(INS_ERR_MISMATCH, "%s: tensor '%s' has dtype %s, expected %s", path, e->st.name,
                        t.dtype, e->st.dtype);
    int same = t.ndim == e->st.ndim;
    for (int d = 0; same && d < t.ndim; d++) same = t.shape[d] == e->st.shape[d];
    if (!same) return ins_fail(INS_ERR_MISMATCH, "%s: tensor '%s' has the wrong shape", path, e->st.name);
    memcpy(e->dst, t.data, e->st.bytes);
    return INS_OK;
}

static ins_status parse(ins_model **out, const ins_st_file *f, const char *path)
{
    const char *fmt = ins_st_meta(f, "format"), *cfgs = ins_st_meta(f, "config");
    const char *steps = ins_st_meta(f, "step"), *crcs = ins_st_meta(f, "crc32");
    if (fmt && strncmp(fmt, "ins-checkpoint-", 15) == 0 && strcmp(fmt, FORMAT_NAME) != 0)
        return ins_fail(INS_ERR_MISMATCH, "%s was written by another version of ins (%s, this one reads %s): train it again",
                        path, fmt, FORMAT_NAME);
    if (!fmt || strcmp(fmt, FORMAT_NAME) != 0 || !cfgs || !steps || !crcs)
        return ins_fail(INS_ERR_FORMAT, "%s is a safetensors file but not an ins checkpoint", path);
    ins_config cfg;
    ins_status s = config_from_json(&cfg, cfgs);
    if (s) return s;
    /* the skinning joints' count sizes the LBS network: the model is made with that many
       placeholders (the first K joints), their file values are read with the other tensors,
       under the checksum, and checked after it */
    ins_st_tensor sk;
    int with_skin = ins_st_get(f, SKIN_JOINTS, &sk), n_skin = 0, first[INS_MAX_BONES];
    /* (a config that cannot be built is refused as such below) */
    if (with_skin && cfg.n_bones >= 1 && cfg.n_bones <= INS_MAX_BONES) {
        if (strcmp(sk.dtype, "I32") || sk.ndim != 1 || sk.shape[0] < 1 || sk.shape[0] > cfg.n_bones)
            return ins_fail(INS_ERR_FORMAT, "%s: tensor '%s' has the wrong dtype or shape", path, SKIN_JOINTS);
        n_skin = (int)sk.shape[0];
        for (int k = 0; k < n_skin; k++) first[k] = k;
    }
    ins_model *m;
    if ((s = ins_model_create_skin(&m, &cfg, 0, NULL, NULL, n_skin ? first : NULL, n_skin)))
        return ins_fail(INS_ERR_FORMAT, "%s: checkpoint config is unusable: %s", path, ins_last_error());
    int cap = 3 * m->n_tensors + 4;
    entry *e = calloc(cap, sizeof *e);
    char(*names)[80] = calloc(cap, sizeof *names);
    if (!e || !names) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    int n = s ? 0 : list_entries(e, m, names, with_skin);
    size_t total = 0;
    uLong crc = crc32(0, Z_NULL, 0);
    for (int i = 0; !s && i < n; i++) {
        s = check_entry(&e[i], f, path);
        crc = crc32(crc, e[i].dst, (uInt)e[i].st.bytes);
        total += e[i].st.bytes;
    }
    if (!s && ins_st_num_tensors(f) != n)
        s = ins_fail(INS_ERR_MISMATCH, "%s: checkpoint has tensors this model does not know", path);
    if (!s && total != ins_st_data_bytes(f))
        s = ins_fail(INS_ERR_FORMAT, "%s: checkpoint data has %zu bytes, expected %zu", path,
                     ins_st_data_bytes(f), total);
    char want[16];
    snprintf(want, sizeof want, "%08lx", (unsigned long)crc);
    if (!s && strcmp(want, crcs) != 0)
        s = ins_fail(INS_ERR_FORMAT, "%s: checkpoint data is corrupt (checksum mismatch)", path);
    char *end = NULL;
    long step = strtol(steps, &end, 10);
    if (!s && (*end || end == steps || step < 0)) s = ins_fail(INS_ERR_FORMAT, "%s: bad step in checkpoint", path);
    /* The CRC only says the bytes are the ones written: a file made elsewhere (or by a run
     * that diverged) can still hold NaN or Inf, which would make every query silently NaN. */
    const ins_real *bufs[3] = {m->params, m->adam_m, m->adam_v};
    for (int g = 0; !s && g < 3; g++)
        for (size_t i = 0; i < m->n_params; i++)
            if (!isfinite(bufs[g][i])) {
                s = ins_fail(INS_ERR_FORMAT, "%s: checkpoint %s value %zu is not finite (NaN or Inf)", path,
                             g == 0 ? "parameter" : "optimizer-moment", i);
                break;
            }
    for (int j = 0; !s && j < 3 * m->cfg.n_bones; j++)
        if (!isfinite(m->rest_joints[j]))
            s = ins_fail(INS_ERR_FORMAT, "%s: checkpoint rest joint %d is not finite (NaN or Inf)", path, j / 3);
    if (!s && (ins_skeleton_check(m->parents, m->cfg.n_bones) || ins_model_skin_derive(m)))
        s = ins_fail(INS_ERR_FORMAT, "%s: checkpoint skeleton is broken: %s", path, ins_last_error());
    const char *reach = ins_st_meta(f, "reach");
    if (!s && reach) {
        double r = strtod(reach, &end);
        if (*end || end == reach || ins_model_set_reach(m, (float)r))
            s = ins_fail(INS_ERR_FORMAT, "%s: bad reach in checkpoint", path);
    }
    if (!s && ins_model_set_normalization(m, m->norm, m->norm[3]))
        s = ins_fail(INS_ERR_FORMAT, "%s: checkpoint normalisation is broken: %s", path, ins_last_error());
    free(e);
    free(names);
    if (s) {
        ins_model_free(m);
        return s;
    }
    m->step = step;
    *out = m;
    return INS_OK;
}

ins_status ins_checkpoint_load(ins_model **out, const char *path)
{
    *out = NULL;
    ins_st_file *f;
    ins_status s = ins_st_read(&f, path);
    if (s) return s;
    s = parse(out, f, path);
    ins_st_free(f);
    return s;
}
