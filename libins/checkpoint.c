/* Checkpoints in the safetensors format: an 8-byte little-endian header length, a JSON
 * header naming every tensor (dtype, shape, byte range), then the raw little-endian data.
 * numpy and PyTorch users can read them with a few lines. The metadata carries the config,
 * the step and a CRC-32 of the data, so a corrupt file is refused instead of loaded. */
#include "ins_impl.h"

#include <errno.h>
#include <jansson.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#if __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "checkpoints are written in host byte order, which must be little-endian"
#endif

#define HEADER_MAX (64u << 20)
#define FORMAT_NAME "ins-checkpoint-1"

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
    FI(train_init_bones),
};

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

typedef struct {
    const char *name;
    const char *dtype;
    int ndim, shape[2];
    const void *data;
    void *dst;
    size_t bytes;
} entry;

/* Every tensor of a checkpoint, in file order. *n entries into a caller array. */
static int list_entries(entry *e, ins_model *m, char (*names)[80])
{
    int k = 0;
    const char *prefix[3] = {"", "adam_m.", "adam_v."};
    ins_real *buf[3] = {m->params, m->adam_m, m->adam_v};
    for (int g = 0; g < 3; g++)
        for (int i = 0; i < m->n_tensors; i++, k++) {
            const ins_tensor_info *t = &m->tensors[i];
            snprintf(names[k], 80, "%s%s", prefix[g], t->name);
            e[k] = (entry){names[k], REAL_DTYPE, t->ndim, {t->shape[0], t->shape[1]},
                           buf[g] + t->offset, buf[g] + t->offset, t->size * sizeof(ins_real)};
        }
    int J = m->cfg.n_bones;
    e[k++] = (entry){"skeleton.rest_joints", "F32", 2, {J, 3}, m->rest_joints, m->rest_joints,
                     sizeof(float) * 3 * J};
    e[k++] = (entry){"skeleton.parents", "I32", 1, {J, 0}, m->parents, m->parents,
                     sizeof(int) * J};
    return k;
}

static ins_status write_all(FILE *f, const void *p, size_t n, const char *path)
{
    if (n && fwrite(p, 1, n, f) != n)
        return ins_fail(INS_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    return INS_OK;
}

ins_status ins_checkpoint_save(const ins_model *mc, const char *path)
{
    ins_model *m = (ins_model *)mc; /* entries point into it; nothing is written to it */
    int cap = 3 * m->n_tensors + 2;
    entry *e = calloc(cap, sizeof *e);
    char(*names)[80] = calloc(cap, sizeof *names);
    if (!e || !names) {
        free(e);
        free(names);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    int n = list_entries(e, m, names);
    uLong crc = crc32(0, Z_NULL, 0);
    json_t *h = json_object();
    size_t off = 0;
    for (int i = 0; i < n; i++) {
        json_t *t = json_object(), *shape = json_array();
        for (int d = 0; d < e[i].ndim; d++) json_array_append_new(shape, json_integer(e[i].shape[d]));
        json_object_set_new(t, "dtype", json_string(e[i].dtype));
        json_object_set_new(t, "shape", shape);
        json_object_set_new(t, "data_offsets", json_pack("[II]", (json_int_t)off, (json_int_t)(off + e[i].bytes)));
        json_object_set_new(h, e[i].name, t);
        crc = crc32(crc, e[i].data, (uInt)e[i].bytes);
        off += e[i].bytes;
    }
    char *cfg = config_to_json(&m->cfg), step[32], crcs[16];
    snprintf(step, sizeof step, "%ld", m->step);
    snprintf(crcs, sizeof crcs, "%08lx", (unsigned long)crc);
    json_object_set_new(h, "__metadata__", json_pack("{ssssssss}", "format", FORMAT_NAME, "config", cfg,
                                                     "step", step, "crc32", crcs));
    free(cfg);
    char *text = json_dumps(h, JSON_COMPACT | JSON_PRESERVE_ORDER);
    json_decref(h);
    size_t hl = strlen(text), padded = (hl + 7) & ~(size_t)7; /* data 8-byte aligned */

    char *tmp = malloc(strlen(path) + 16);
    sprintf(tmp, "%s.tmp.XXXXXX", path);
    int fd = mkstemp(tmp);
    ins_status s = INS_OK;
    FILE *f = fd >= 0 ? fdopen(fd, "wb") : NULL;
    if (!f) s = ins_fail(INS_ERR_IO, "cannot create %s: %s", path, strerror(errno));
    if (!s) {
        uint64_t len = padded;
        s = write_all(f, &len, 8, path);
        if (!s) s = write_all(f, text, hl, path);
        for (size_t i = hl; !s && i < padded; i++) s = write_all(f, " ", 1, path);
        for (int i = 0; !s && i < n; i++) s = write_all(f, e[i].data, e[i].bytes, path);
        if (!s && (fflush(f) != 0 || fsync(fileno(f)) != 0))
            s = ins_fail(INS_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    }
    if (f && fclose(f) != 0 && !s) s = ins_fail(INS_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    if (!f && fd >= 0) close(fd);
    if (!s && rename(tmp, path) != 0) s = ins_fail(INS_ERR_IO, "cannot rename onto %s: %s", path, strerror(errno));
    if (s && fd >= 0) unlink(tmp);
    free(tmp);
    free(text);
    free(e);
    free(names);
    return s;
}

static ins_status read_file(unsigned char **buf, size_t *len, const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return ins_fail(INS_ERR_IO, "cannot open %s: %s", path, strerror(errno));
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    if (n < 0) {
        fclose(f);
        return ins_fail(INS_ERR_IO, "cannot read %s", path);
    }
    *buf = malloc(n ? (size_t)n : 1);
    if (!*buf) {
        fclose(f);
        return ins_fail(INS_ERR_NOMEM, "out of memory reading %s", path);
    }
    size_t got = fread(*buf, 1, (size_t)n, f);
    fclose(f);
    if (got != (size_t)n) {
        free(*buf);
        return ins_fail(INS_ERR_IO, "cannot read %s", path);
    }
    *len = (size_t)n;
    return INS_OK;
}

/* Check one header entry against what the model expects. */
static ins_status check_entry(const entry *e, json_t *t, size_t data_len, const char *path,
                              size_t *begin)
{
    if (!json_is_object(t)) return ins_fail(INS_ERR_MISMATCH, "%s: tensor '%s' is missing", path, e->name);
    const char *dt = json_string_value(json_object_get(t, "dtype"));
    json_t *shape = json_object_get(t, "shape"), *offs = json_object_get(t, "data_offsets");
    if (!dt || strcmp(dt, e->dtype) != 0)
        return ins_fail(INS_ERR_MISMATCH, "%s: tensor '%s' has dtype %s, expected %s", path, e->name,
                        dt ? dt : "?", e->dtype);
    if (!json_is_array(shape) || (int)json_array_size(shape) != e->ndim)
        return ins_fail(INS_ERR_MISMATCH, "%s: tensor '%s' has the wrong shape", path, e->name);
    for (int d = 0; d < e->ndim; d++)
        if (json_integer_value(json_array_get(shape, d)) != e->shape[d])
            return ins_fail(INS_ERR_MISMATCH, "%s: tensor '%s' has the wrong shape", path, e->name);
    json_int_t a = json_integer_value(json_array_get(offs, 0)), b = json_integer_value(json_array_get(offs, 1));
    if (!json_is_array(offs) || a < 0 || b < a || (size_t)b > data_len || (size_t)(b - a) != e->bytes)
        return ins_fail(INS_ERR_FORMAT, "%s: tensor '%s' has bad data offsets (truncated file?)", path,
                        e->name);
    *begin = (size_t)a;
    return INS_OK;
}

static ins_status parse(ins_model **out, unsigned char *buf, size_t len, const char *path)
{
    if (len < 8) return ins_fail(INS_ERR_FORMAT, "%s is not a checkpoint (too short)", path);
    uint64_t hl;
    memcpy(&hl, buf, 8);
    if (hl == 0 || hl > HEADER_MAX || hl > len - 8)
        return ins_fail(INS_ERR_FORMAT, "%s is not a checkpoint (bad header length)", path);
    json_error_t err;
    json_t *h = json_loadb((const char *)buf + 8, (size_t)hl, 0, &err);
    if (!json_is_object(h)) {
        json_decref(h);
        return ins_fail(INS_ERR_FORMAT, "%s: checkpoint header is not valid JSON", path);
    }
    json_t *meta = json_object_get(h, "__metadata__");
    const char *fmt = json_string_value(json_object_get(meta, "format"));
    const char *cfgs = json_string_value(json_object_get(meta, "config"));
    const char *steps = json_string_value(json_object_get(meta, "step"));
    const char *crcs = json_string_value(json_object_get(meta, "crc32"));
    ins_status s = INS_OK;
    ins_config cfg;
    if (!fmt || strcmp(fmt, FORMAT_NAME) != 0 || !cfgs || !steps || !crcs)
        s = ins_fail(INS_ERR_FORMAT, "%s is a safetensors file but not an ins checkpoint", path);
    if (!s) s = config_from_json(&cfg, cfgs);
    ins_model *m = NULL;
    if (!s && (s = ins_model_create(&m, &cfg, 0, NULL, NULL)))
        s = ins_fail(INS_ERR_FORMAT, "%s: checkpoint config is unusable: %s", path, ins_last_error());
    const unsigned char *data = buf + 8 + hl;
    size_t data_len = len - 8 - hl;
    if (!s) {
        int cap = 3 * m->n_tensors + 2;
        entry *e = calloc(cap, sizeof *e);
        char(*names)[80] = calloc(cap, sizeof *names);
        int n = list_entries(e, m, names);
        size_t total = 0;
        uLong crc = crc32(0, Z_NULL, 0);
        for (int i = 0; !s && i < n; i++) {
            size_t begin = 0;
            s = check_entry(&e[i], json_object_get(h, e[i].name), data_len, path, &begin);
            if (!s) {
                memcpy(e[i].dst, data + begin, e[i].bytes);
                crc = crc32(crc, data + begin, (uInt)e[i].bytes);
                total += e[i].bytes;
            }
        }
        if (!s && (size_t)json_object_size(h) != (size_t)n + 1)
            s = ins_fail(INS_ERR_MISMATCH, "%s: checkpoint has tensors this model does not know", path);
        if (!s && total != data_len)
            s = ins_fail(INS_ERR_FORMAT, "%s: checkpoint data has %zu bytes, expected %zu", path, data_len, total);
        char want[16];
        snprintf(want, sizeof want, "%08lx", (unsigned long)crc);
        if (!s && strcmp(want, crcs) != 0)
            s = ins_fail(INS_ERR_FORMAT, "%s: checkpoint data is corrupt (checksum mismatch)", path);
        char *end = NULL;
        long step = steps ? strtol(steps, &end, 10) : -1;
        if (!s && (!end || *end || step < 0)) s = ins_fail(INS_ERR_FORMAT, "%s: bad step in checkpoint", path);
        if (!s) m->step = step;
        if (!s && ins_skeleton_check(m->parents, m->cfg.n_bones))
            s = ins_fail(INS_ERR_FORMAT, "%s: checkpoint skeleton is broken: %s", path, ins_last_error());
        free(e);
        free(names);
    }
    json_decref(h);
    if (s) ins_model_free(m);
    else *out = m;
    return s;
}

ins_status ins_checkpoint_load(ins_model **out, const char *path)
{
    *out = NULL;
    unsigned char *buf = NULL;
    size_t len = 0;
    ins_status s = read_file(&buf, &len, path);
    if (s) return s;
    s = parse(out, buf, len, path);
    free(buf);
    return s;
}
