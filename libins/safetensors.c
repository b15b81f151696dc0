/* safetensors files: an 8-byte little-endian header length, a JSON header naming every
 * tensor (dtype, shape, byte range in the data), then the data. The reader checks the
 * whole structure once, so users of a tensor can trust its shape and bounds. */
#include "ins_impl.h"

#include <errno.h>
#include <jansson.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#if __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "safetensors data is little-endian and read in place"
#endif

#define HEADER_MAX (64u << 20)

struct ins_st_file {
    unsigned char *buf;
    size_t len;
    json_t *header;
    const unsigned char *data;
    size_t data_len;
};

static size_t dtype_size(const char *d)
{
    if (!d) return 0;
    if (!strcmp(d, "F64") || !strcmp(d, "I64")) return 8;
    if (!strcmp(d, "F32") || !strcmp(d, "I32")) return 4;
    if (!strcmp(d, "U8") || !strcmp(d, "I8")) return 1;
    return 0;
}

static ins_status slurp(unsigned char **buf, size_t *len, const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return ins_fail(INS_ERR_IO, "cannot open %s: %s", path, strerror(errno));
    ins_status s = INS_OK;
    long n = -1;
    if (fseek(f, 0, SEEK_END) == 0) n = ftell(f);
    if (n < 0 || fseek(f, 0, SEEK_SET) != 0) s = ins_fail(INS_ERR_IO, "cannot read %s", path);
    *buf = s ? NULL : malloc(n ? (size_t)n : 1);
    if (!s && !*buf) s = ins_fail(INS_ERR_NOMEM, "out of memory reading %s", path);
    if (!s && fread(*buf, 1, (size_t)n, f) != (size_t)n) s = ins_fail(INS_ERR_IO, "cannot read %s", path);
    fclose(f);
    if (s) {
        free(*buf);
        *buf = NULL;
    }
    *len = (size_t)(n > 0 ? n : 0);
    return s;
}

/* Every entry well-formed and inside the data. */
static ins_status check_header(json_t *h, size_t data_len, const char *path)
{
    const char *name;
    json_t *t;
    json_object_foreach(h, name, t) {
        if (!strcmp(name, "__metadata__")) {
            const char *k;
            json_t *v;
            if (!json_is_object(t)) return ins_fail(INS_ERR_FORMAT, "%s: __metadata__ is not an object", path);
            json_object_foreach(t, k, v) if (!json_is_string(v))
                return ins_fail(INS_ERR_FORMAT, "%s: metadata '%s' is not a string", path, k);
            continue;
        }
        json_t *shape = json_object_get(t, "shape"), *offs = json_object_get(t, "data_offsets");
        size_t es = dtype_size(json_string_value(json_object_get(t, "dtype")));
        if (!json_is_object(t) || !es || !json_is_array(shape) || json_array_size(shape) > 4 ||
            !json_is_array(offs) || json_array_size(offs) != 2)
            return ins_fail(INS_ERR_FORMAT, "%s: tensor '%s' has a bad header entry", path, name);
        size_t count = 1;
        for (size_t d = 0; d < json_array_size(shape); d++) {
            json_int_t v = json_integer_value(json_array_get(shape, d));
            if (!json_is_integer(json_array_get(shape, d)) || v < 0 || v > (1ll << 40) ||
                (v && count > ((size_t)1 << 40) / (size_t)v))
                return ins_fail(INS_ERR_FORMAT, "%s: tensor '%s' has a bad shape", path, name);
            count *= (size_t)v;
        }
        json_int_t a = json_integer_value(json_array_get(offs, 0)), b = json_integer_value(json_array_get(offs, 1));
        if (a < 0 || b < a || (size_t)b > data_len || (size_t)(b - a) != count * es)
            return ins_fail(INS_ERR_FORMAT, "%s: tensor '%s' has bad data offsets (truncated file?)", path, name);
    }
    return INS_OK;
}

ins_status ins_st_read(ins_st_file **out, const char *path)
{
    *out = NULL;
    ins_st_file *f = calloc(1, sizeof *f);
    if (!f) return ins_fail(INS_ERR_NOMEM, "out of memory");
    ins_status s = slurp(&f->buf, &f->len, path);
    uint64_t hl = 0;
    if (!s && f->len < 8) s = ins_fail(INS_ERR_FORMAT, "%s is not a safetensors file (too short)", path);
    if (!s) {
        memcpy(&hl, f->buf, 8);
        if (hl < 2 || hl > HEADER_MAX || hl > f->len - 8)
            s = ins_fail(INS_ERR_FORMAT, "%s is not a safetensors file (bad header length)", path);
    }
    if (!s) {
        json_error_t err;
        f->header = json_loadb((const char *)f->buf + 8, (size_t)hl, 0, &err);
        if (!json_is_object(f->header))
            s = ins_fail(INS_ERR_FORMAT, "%s: safetensors header is not valid JSON", path);
    }
    if (!s) {
        f->data = f->buf + 8 + hl;
        f->data_len = f->len - 8 - hl;
        s = check_header(f->header, f->data_len, path);
    }
    if (s) ins_st_free(f);
    else *out = f;
    return s;
}

int ins_st_get(const ins_st_file *f, const char *name, ins_st_tensor *out)
{
    json_t *t = strcmp(name, "__metadata__") ? json_object_get(f->header, name) : NULL;
    if (!t) return 0;
    json_t *shape = json_object_get(t, "shape");
    memset(out, 0, sizeof *out);
    snprintf(out->dtype, sizeof out->dtype, "%s", json_string_value(json_object_get(t, "dtype")));
    out->ndim = (int)json_array_size(shape);
    for (int d = 0; d < out->ndim; d++) out->shape[d] = json_integer_value(json_array_get(shape, d));
    json_t *offs = json_object_get(t, "data_offsets");
    size_t a = (size_t)json_integer_value(json_array_get(offs, 0));
    out->bytes = (size_t)json_integer_value(json_array_get(offs, 1)) - a;
    out->data = f->data + a;
    return 1;
}

int ins_st_num_tensors(const ins_st_file *f)
{
    int n = (int)json_object_size(f->header);
    return json_object_get(f->header, "__metadata__") ? n - 1 : n;
}

size_t ins_st_data_bytes(const ins_st_file *f)
{
    return f->data_len;
}

const char *ins_st_meta(const ins_st_file *f, const char *key)
{
    return json_string_value(json_object_get(json_object_get(f->header, "__metadata__"), key));
}

void ins_st_free(ins_st_file *f)
{
    if (!f) return;
    json_decref(f->header);
    free(f->buf);
    free(f);
}

static ins_status put(FILE *f, const void *p, size_t n, const char *path)
{
    if (n && fwrite(p, 1, n, f) != n) return ins_fail(INS_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    return INS_OK;
}

ins_status ins_st_write(const char *path, const ins_st_entry *e, int n, const char *const *meta,
                        int n_meta)
{
    json_t *h = json_object();
    size_t off = 0;
    for (int i = 0; i < n; i++) {
        json_t *t = json_object(), *shape = json_array();
        for (int d = 0; d < e[i].ndim; d++) json_array_append_new(shape, json_integer(e[i].shape[d]));
        json_object_set_new(t, "dtype", json_string(e[i].dtype));
        json_object_set_new(t, "shape", shape);
        json_object_set_new(t, "data_offsets", json_pack("[II]", (json_int_t)off, (json_int_t)(off + e[i].bytes)));
        json_object_set_new(h, e[i].name, t);
        off += e[i].bytes;
    }
    if (n_meta > 0) {
        json_t *m = json_object();
        for (int i = 0; i < n_meta; i++) json_object_set_new(m, meta[2 * i], json_string(meta[2 * i + 1]));
        json_object_set_new(h, "__metadata__", m);
    }
    char *text = json_dumps(h, JSON_COMPACT | JSON_PRESERVE_ORDER);
    json_decref(h);
    if (!text) return ins_fail(INS_ERR_NOMEM, "out of memory");
    size_t hl = strlen(text), padded = (hl + 7) & ~(size_t)7; /* data 8-byte aligned */

    size_t plen = strlen(path) + 16;
    char *tmp = malloc(plen);
    if (!tmp) {
        free(text);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    snprintf(tmp, plen, "%s.tmp.XXXXXX", path);
    int fd = mkstemp(tmp);
    if (fd >= 0) {
        /* mkstemp makes the file 0600; give it the mode fopen would (0666 less the umask) */
        mode_t mask = umask(0);
        umask(mask);
        fchmod(fd, 0666 & ~mask); /* on failure the file just stays 0600 */
    }
    FILE *f = fd >= 0 ? fdopen(fd, "wb") : NULL;
    ins_status s = f ? INS_OK : ins_fail(INS_ERR_IO, "cannot create %s: %s", path, strerror(errno));
    if (!s) {
        uint64_t len = padded;
        s = put(f, &len, 8, path);
        if (!s) s = put(f, text, hl, path);
        for (size_t i = hl; !s && i < padded; i++) s = put(f, " ", 1, path);
        for (int i = 0; !s && i < n; i++) s = put(f, e[i].data, e[i].bytes, path);
        if (!s && (fflush(f) != 0 || fsync(fileno(f)) != 0))
            s = ins_fail(INS_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    }
    if (f && fclose(f) != 0 && !s) s = ins_fail(INS_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    if (!f && fd >= 0) close(fd);
    if (!s && rename(tmp, path) != 0) s = ins_fail(INS_ERR_IO, "cannot rename onto %s: %s", path, strerror(errno));
    if (s && fd >= 0) unlink(tmp);
    free(tmp);
    free(text);
    return s;
}
