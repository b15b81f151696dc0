/* The per-frame cache file (format in ins_sample.h) and the hash of a mesh file. */
#include "ins_sample_impl.h"

#include "ins_io.h"

#include <errno.h>
#include <string.h>
#include <sys/stat.h>

#define HEADER_SIZE 128
static const char MAGIC[8] = {'I', 'N', 'S', 'S', 'M', 'P', 'L', '1'};

/* ---- hash ------------------------------------------------------------------------------ */

/* A 64-bit hash over 8-byte little-endian words, each folded in through SplitMix64's
 * finaliser (a bijection with full avalanche); the tail and the length close it. Not
 * cryptographic: it tells an edited mesh file from the one the cache was made from. */
typedef struct hasher {
    uint64_t h;
    uint64_t length;
    uint8_t tail[8];
    size_t num_tail;
} hasher;

static void hasher_word(hasher *s, const uint8_t *b)
{
    uint64_t w = 0;
    for (int k = 7; k >= 0; k--) w = (w << 8) | b[k];
    s->h = sample_mix64(s->h ^ (w * 0x9E3779B97F4A7C15ull)) + 0x632BE59BD9B4E019ull;
}

static void hasher_update(hasher *s, const uint8_t *data, size_t size)
{
    s->length += size;
    while (size > 0 && s->num_tail > 0) {
        s->tail[s->num_tail++] = *data++;
        size--;
        if (s->num_tail == 8) {
            hasher_word(s, s->tail);
            s->num_tail = 0;
        }
    }
    for (; size >= 8; data += 8, size -= 8) hasher_word(s, data);
    memcpy(s->tail, data, size);
    s->num_tail = size;
}

static uint64_t hasher_final(hasher *s)
{
    uint8_t last[8] = {0};
    memcpy(last, s->tail, s->num_tail);
    last[7] ^= (uint8_t)(0x80 | s->num_tail); /* tails of different lengths differ */
    hasher_word(s, last);
    return sample_mix64(s->h ^ s->length);
}

static uint64_t hash_bytes(const uint8_t *data, size_t size)
{
    hasher s = {.h = 0x1234567887654321ull};
    hasher_update(&s, data, size);
    return hasher_final(&s);
}

ins_sample_status ins_sample_file_hash(const char *path, uint64_t *hash, uint64_t *size)
{
    INS_SAMPLE_ASSERT(path);
    FILE *f = fopen(path, "rb");
    if (!f) {
        return ins_sample_fail(INS_SAMPLE_STATUS_IO_ERROR, "%s: cannot open: %s", path,
                               strerror(errno));
    }
    hasher s = {.h = 0x1234567887654321ull};
    uint8_t buf[1 << 16];
    size_t got;
    while ((got = fread(buf, 1, sizeof buf, f)) > 0) hasher_update(&s, buf, got);
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        return ins_sample_fail(INS_SAMPLE_STATUS_IO_ERROR, "%s: read error", path);
    }
    if (size) *size = s.length;
    uint64_t h = hasher_final(&s);
    if (hash) *hash = h;
    return INS_SAMPLE_STATUS_OK;
}

ins_sample_status ins_sample_cache_path(char *dst, size_t dst_size, const char *dataset_dir,
                                        uint64_t seed, size_t frame)
{
    INS_SAMPLE_ASSERT(dst && dataset_dir);
    int len = snprintf(dst, dst_size, "%s/cache/%06zu-s%llu.samples", dataset_dir, frame,
                       (unsigned long long)seed);
    if (len < 0 || (size_t)len >= dst_size) {
        if (dst_size) dst[0] = '\0';
        return ins_sample_fail(INS_SAMPLE_STATUS_INVALID,
                               "cache path of frame %zu in %s is too long", frame, dataset_dir);
    }
    return INS_SAMPLE_STATUS_OK;
}

/* ---- little-endian fields ---------------------------------------------------------------- */

static void put_u32(uint8_t *p, uint32_t v)
{
    for (int k = 0; k < 4; k++) p[k] = (uint8_t)(v >> (8 * k));
}

static void put_u64(uint8_t *p, uint64_t v)
{
    for (int k = 0; k < 8; k++) p[k] = (uint8_t)(v >> (8 * k));
}

static void put_f32(uint8_t *p, float v)
{
    uint32_t u;
    memcpy(&u, &v, 4);
    put_u32(p, u);
}

static void put_f64(uint8_t *p, double v)
{
    uint64_t u;
    memcpy(&u, &v, 8);
    put_u64(p, u);
}

static uint32_t get_u32(const uint8_t *p)
{
    uint32_t v = 0;
    for (int k = 3; k >= 0; k--) v = (v << 8) | p[k];
    return v;
}

static uint64_t get_u64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int k = 7; k >= 0; k--) v = (v << 8) | p[k];
    return v;
}

static float get_f32(const uint8_t *p)
{
    uint32_t u = get_u32(p);
    float v;
    memcpy(&v, &u, 4);
    return v;
}

static double get_f64(const uint8_t *p)
{
    uint64_t u = get_u64(p);
    double v;
    memcpy(&v, &u, 8);
    return v;
}

/* ---- header ------------------------------------------------------------------------------ */

/* The header fields that say what a file was made from, in file order. */
static void put_header(uint8_t *h, uint64_t mesh_hash, uint64_t mesh_size, const sample_params *p,
                       const ins_sample_set *set)
{
    memset(h, 0, HEADER_SIZE);
    memcpy(h, MAGIC, 8);
    put_u32(h + 8, HEADER_SIZE);
    put_u32(h + 12, SAMPLE_ALGORITHM_VERSION);
    put_u64(h + 16, mesh_hash);
    put_u64(h + 24, mesh_size);
    put_u64(h + 32, set->num_points);
    put_u64(h + 40, set->num_surface);
    put_u64(h + 48, p->seed);
    put_f64(h + 56, p->sigma);
    put_f64(h + 64, p->box_scale);
    put_f64(h + 72, p->winding_beta);
    put_u32(h + 80, (uint32_t)p->candidate_ratio);
    put_f32(h + 84, set->sigma);
    for (int k = 0; k < 3; k++) {
        put_f32(h + 88 + 4 * k, set->box_min[k]);
        put_f32(h + 100 + 4 * k, set->box_max[k]);
    }
}

ins_sample_status ins_sample_cache_write(const char *path, const ins_sample_set *set,
                                         uint64_t mesh_hash, uint64_t mesh_size,
                                         const ins_sample_options *options)
{
    INS_SAMPLE_ASSERT(path && set && set->points && set->labels && set->kinds);
    INS_SAMPLE_ASSERT(set->num_surface <= set->num_points);
    sample_params p;
    ins_sample_status s = sample_params_resolve(&p, options);
    if (s != INS_SAMPLE_STATUS_OK) return s;
    size_t n = set->num_points;
    size_t size = HEADER_SIZE + 14 * n;
    uint8_t *buf = malloc(size);
    if (!buf) {
        return ins_sample_fail(INS_SAMPLE_STATUS_NO_MEMORY, "%s: out of memory (%zu bytes)", path,
                               size);
    }
    put_header(buf, mesh_hash, mesh_size, &p, set);
    uint8_t *data = buf + HEADER_SIZE;
    for (size_t i = 0; i < 3 * n; i++) put_f32(data + 4 * i, set->points[i]);
    memcpy(data + 12 * n, set->labels, n);
    memcpy(data + 13 * n, set->kinds, n);
    put_u64(buf + 112, hash_bytes(data, 14 * n));
    ins_io_status io = ins_io_atomic_write(path, buf, size);
    free(buf);
    if (io != INS_IO_STATUS_OK) {
        return ins_sample_fail(INS_SAMPLE_STATUS_IO_ERROR, "cache: %s", ins_io_last_error());
    }
    return INS_SAMPLE_STATUS_OK;
}

/* STALE with a message naming the first field that differs, or OK. */
static ins_sample_status compare_header(const char *path, const uint8_t *h, uint64_t mesh_hash,
                                        uint64_t mesh_size, const sample_params *p)
{
    if (get_u32(h + 12) != SAMPLE_ALGORITHM_VERSION) {
        return ins_sample_fail(INS_SAMPLE_STATUS_STALE, "%s: made by sampling version %u, not %u",
                               path, get_u32(h + 12), SAMPLE_ALGORITHM_VERSION);
    }
    if (get_u64(h + 16) != mesh_hash || get_u64(h + 24) != mesh_size) {
        return ins_sample_fail(INS_SAMPLE_STATUS_STALE, "%s: made from another mesh file", path);
    }
    struct {
        const char *name;
        int same;
    } fields[] = {
        {"num_points", get_u64(h + 32) == p->num_points},
        {"seed", get_u64(h + 48) == p->seed},
        {"sigma", get_u64(h + 56) == ((union {
                                         double d;
                                         uint64_t u;
                                     }){.d = p->sigma})
                                         .u},
        {"box_scale", get_f64(h + 64) == p->box_scale},
        {"winding_beta", get_f64(h + 72) == p->winding_beta},
        {"candidate_ratio", get_u32(h + 80) == (uint32_t)p->candidate_ratio},
    };
    for (size_t k = 0; k < sizeof fields / sizeof fields[0]; k++) {
        if (!fields[k].same) {
            return ins_sample_fail(INS_SAMPLE_STATUS_STALE, "%s: made with another %s", path,
                                   fields[k].name);
        }
    }
    return INS_SAMPLE_STATUS_OK;
}

ins_sample_status ins_sample_cache_read(ins_sample_set *out, const char *path, uint64_t mesh_hash,
                                        uint64_t mesh_size, const ins_sample_options *options)
{
    INS_SAMPLE_ASSERT(out && path);
    memset(out, 0, sizeof *out);
    sample_params p;
    ins_sample_status s = sample_params_resolve(&p, options);
    if (s != INS_SAMPLE_STATUS_OK) return s;

    FILE *f = fopen(path, "rb");
    if (!f) {
        if (errno == ENOENT) {
            return ins_sample_fail(INS_SAMPLE_STATUS_STALE, "%s: no cache file yet", path);
        }
        return ins_sample_fail(INS_SAMPLE_STATUS_IO_ERROR, "%s: cannot open: %s", path,
                               strerror(errno));
    }
    uint8_t h[HEADER_SIZE];
    uint8_t *data = NULL;
    if (fread(h, 1, HEADER_SIZE, f) != HEADER_SIZE) {
        s = ferror(f) ? ins_sample_fail(INS_SAMPLE_STATUS_IO_ERROR, "%s: read error", path)
                      : ins_sample_fail(INS_SAMPLE_STATUS_BAD_FILE, "%s: truncated header", path);
        goto done;
    }
    if (memcmp(h, MAGIC, 8) != 0 || get_u32(h + 8) != HEADER_SIZE) {
        s = ins_sample_fail(INS_SAMPLE_STATUS_BAD_FILE, "%s: not an ins sample cache file", path);
        goto done;
    }
    s = compare_header(path, h, mesh_hash, mesh_size, &p);
    if (s != INS_SAMPLE_STATUS_OK) goto done;
    uint64_t n = get_u64(h + 32), ns = get_u64(h + 40);
    if (ns > n) {
        s = ins_sample_fail(INS_SAMPLE_STATUS_BAD_FILE, "%s: %llu surface points of %llu", path,
                            (unsigned long long)ns, (unsigned long long)n);
        goto done;
    }
    struct stat st;
    if (fstat(fileno(f), &st) != 0) {
        s = ins_sample_fail(INS_SAMPLE_STATUS_IO_ERROR, "%s: cannot stat: %s", path,
                            strerror(errno));
        goto done;
    }
    /* The size first, so a corrupt count cannot ask for an absurd allocation. */
    uint64_t data_size = (uint64_t)st.st_size - HEADER_SIZE;
    if (n > data_size / 14 || data_size != 14 * n) {
        s = ins_sample_fail(INS_SAMPLE_STATUS_BAD_FILE,
                            "%s: %llu data bytes, expected %llu (truncated?)", path,
                            (unsigned long long)data_size, (unsigned long long)(14 * n));
        goto done;
    }
    data = malloc(14 * n);
    out->points = malloc(12 * n);
    out->labels = malloc(n);
    out->kinds = malloc(n);
    if (!data || !out->points || !out->labels || !out->kinds) {
        s = ins_sample_fail(INS_SAMPLE_STATUS_NO_MEMORY, "%s: out of memory (%llu points)", path,
                            (unsigned long long)n);
        goto done;
    }
    if (fread(data, 1, 14 * n, f) != 14 * n) {
        s = ferror(f) ? ins_sample_fail(INS_SAMPLE_STATUS_IO_ERROR, "%s: read error", path)
                      : ins_sample_fail(INS_SAMPLE_STATUS_BAD_FILE, "%s: truncated", path);
        goto done;
    }
    if (hash_bytes(data, 14 * n) != get_u64(h + 112)) {
        s = ins_sample_fail(INS_SAMPLE_STATUS_BAD_FILE,
                            "%s: data does not match its hash (corrupt)", path);
        goto done;
    }
    for (size_t i = 0; i < 3 * n; i++) out->points[i] = get_f32(data + 4 * i);
    memcpy(out->labels, data + 12 * n, n);
    memcpy(out->kinds, data + 13 * n, n);
    for (size_t i = 0; i < n; i++) {
        uint8_t want = i < ns ? INS_SAMPLE_KIND_SURFACE : INS_SAMPLE_KIND_UNIFORM;
        if (out->labels[i] > 1 || out->kinds[i] != want) {
            s = ins_sample_fail(INS_SAMPLE_STATUS_BAD_FILE, "%s: bad label or kind at point %zu",
                                path, i);
            goto done;
        }
    }
    out->num_points = n;
    out->num_surface = ns;
    out->sigma = get_f32(h + 84);
    for (int k = 0; k < 3; k++) {
        out->box_min[k] = get_f32(h + 88 + 4 * k);
        out->box_max[k] = get_f32(h + 100 + 4 * k);
    }
    s = INS_SAMPLE_STATUS_OK;

done:
    fclose(f);
    free(data);
    if (s != INS_SAMPLE_STATUS_OK) ins_sample_set_free(out);
    return s;
}

/* Makes the directory that holds `path` if it is missing (one level, like mkdir). */
static ins_sample_status make_parent_dir(const char *path)
{
    const char *slash = strrchr(path, '/');
    if (!slash || slash == path) return INS_SAMPLE_STATUS_OK;
    size_t len = (size_t)(slash - path);
    char *dir = malloc(len + 1);
    if (!dir) return ins_sample_fail(INS_SAMPLE_STATUS_NO_MEMORY, "%s: out of memory", path);
    memcpy(dir, path, len);
    dir[len] = '\0';
    ins_sample_status s = INS_SAMPLE_STATUS_OK;
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        s = ins_sample_fail(INS_SAMPLE_STATUS_IO_ERROR, "%s: cannot make the directory: %s", dir,
                            strerror(errno));
    }
    free(dir);
    return s;
}

ins_sample_status ins_sample_cache_frame(ins_sample_set *out, const char *cache_path,
                                         const char *mesh_path, const float *vertices,
                                         size_t num_vertices, const uint32_t *faces,
                                         size_t num_faces, const ins_sample_options *options,
                                         int *regenerated, ins_sample_mesh_report *report)
{
    INS_SAMPLE_ASSERT(out && cache_path && mesh_path);
    memset(out, 0, sizeof *out);
    if (regenerated) *regenerated = 0;
    uint64_t hash, size;
    ins_sample_status s = ins_sample_mesh_check(report, vertices, num_vertices, faces, num_faces);
    if (s != INS_SAMPLE_STATUS_OK) return s;
    s = ins_sample_file_hash(mesh_path, &hash, &size);
    if (s != INS_SAMPLE_STATUS_OK) return s;
    s = ins_sample_cache_read(out, cache_path, hash, size, options);
    if (s == INS_SAMPLE_STATUS_OK) return s;
    if (s != INS_SAMPLE_STATUS_STALE && s != INS_SAMPLE_STATUS_BAD_FILE) return s;

    s = ins_sample_frame(out, vertices, num_vertices, faces, num_faces, options);
    if (s != INS_SAMPLE_STATUS_OK) return s;
    s = make_parent_dir(cache_path);
    if (s == INS_SAMPLE_STATUS_OK) s = ins_sample_cache_write(cache_path, out, hash, size, options);
    if (s != INS_SAMPLE_STATUS_OK) {
        ins_sample_set_free(out);
        return s;
    }
    if (regenerated) *regenerated = 1;
    return INS_SAMPLE_STATUS_OK;
}
