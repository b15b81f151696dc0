/* Every frame of a motion, reposed, streamed to one of four formats; folders built beside
 * the target and renamed into place at the end. */
#define _GNU_SOURCE /* mkdtemp, DT_* in strict C11; renameat2 */
#include "texprop_impl.h"

#include "ins_io.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <jansson.h>
#include <math.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/* A glb-seq folder's index (frame files, frame rate) and the texture its frames share. */
#define SEQUENCE_INDEX "sequence.json"
#define SEQUENCE_TEXTURE "texture.png"

static const char *const format_names[INS_TEXPROP_FORMAT_COUNT] = {"anim-glb", "glb-seq", "vat", "ply"};

ins_status ins_texprop_format_parse(const char *name, ins_texprop_format *out)
{
    TEXPROP_ASSERT(name && out);
    for (int f = 0; f < INS_TEXPROP_FORMAT_COUNT; f++)
        if (!strcmp(name, format_names[f])) {
            *out = (ins_texprop_format)f;
            return INS_OK;
        }
    return ins_fail(INS_ERR_INVALID, "unknown format '%s' (anim-glb, glb-seq, vat or ply)", name);
}

const char *ins_texprop_format_name(ins_texprop_format f)
{
    TEXPROP_ASSERT(f >= 0 && f < INS_TEXPROP_FORMAT_COUNT);
    return format_names[f];
}

int ins_texprop_format_is_folder(ins_texprop_format f) { return f != INS_TEXPROP_FORMAT_ANIM_GLB; }

ins_status ins_texprop_io_fail(ins_io_status s)
{
    ins_status r = s == INS_IO_STATUS_NO_MEMORY ? INS_ERR_NOMEM
                   : s == INS_IO_STATUS_BAD_INPUT || s == INS_IO_STATUS_UNSUPPORTED ? INS_ERR_INVALID
                   : s == INS_IO_STATUS_BAD_FILE ? INS_ERR_FORMAT
                                                 : INS_ERR_IO;
    return ins_fail(r, "%s", ins_io_last_error());
}

double ins_texprop_now_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

uint64_t ins_texprop_file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (uint64_t)st.st_size : 0;
}

/* ---- folders: built beside PATH, renamed into place ------------------------------------ */

/* A name this module writes into a folder: frame_NNNNNN.ply/.glb, a VAT file, a
 * sequence's index and shared texture, or the viewer (viewer.html, the folder three/). */
static int is_export_file(const char *name)
{
    static const char *const fixed[] = {"positions.exr", "normals.exr", "vat.glb", SEQUENCE_INDEX,
                                        SEQUENCE_TEXTURE, "viewer.html", "three"};
    for (size_t i = 0; i < sizeof fixed / sizeof *fixed; i++)
        if (!strcmp(name, fixed[i])) return 1;
    if (strncmp(name, "frame_", 6)) return 0;
    const char *p = name + 6;
    int digits = 0;
    while (*p >= '0' && *p <= '9') p++, digits++;
    return digits >= 6 && (!strcmp(p, ".ply") || !strcmp(p, ".glb"));
}

/* 1 when dir holds only files is_export_file accepts (an earlier export, or empty). */
static int is_export_folder(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return 0;
    int ok = 1;
    struct dirent *e;
    while (ok && (e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) ok = is_export_file(e->d_name);
    closedir(d);
    return ok;
}

static int remove_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st, (void)ftw;
    return (flag == FTW_DP ? rmdir(path) : unlink(path)), 0;
}

/* Removes a folder this module made: its export files, the viewer's three/ tree, then
 * itself (best effort; no symbolic link is followed). */
static void remove_export_folder(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    char path[4200];
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
            snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
            if (!strcmp(e->d_name, "three")) nftw(path, remove_entry, 16, FTW_DEPTH | FTW_PHYS);
            else unlink(path);
        }
    closedir(d);
    rmdir(dir);
}

/* May `path` be written (replaced)? A missing path, a file for a file format, or an
 * earlier export folder for a folder format. */
static ins_status check_target(const char *path, int folder)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        if (errno == ENOENT) return INS_OK;
        return ins_fail(INS_ERR_IO, "%s: %s", path, strerror(errno));
    }
    if (!folder && S_ISDIR(st.st_mode)) return ins_fail(INS_ERR_INVALID, "%s is a directory; this format writes one file", path);
    if (folder && !S_ISDIR(st.st_mode)) return ins_fail(INS_ERR_INVALID, "%s exists and is not a directory; this format writes a folder", path);
    if (folder && !is_export_folder(path))
        return ins_fail(INS_ERR_INVALID, "%s exists and holds files an export does not write: not replacing it", path);
    return INS_OK;
}

static void fsync_dir(const char *dir)
{
    int fd = open(dir, O_RDONLY | O_DIRECTORY);
    if (fd >= 0) fsync(fd), close(fd);
}

static void parent_dir(char *out, size_t size, const char *path)
{
    snprintf(out, size, "%s", path);
    char *slash = strrchr(out, '/');
    if (!slash) snprintf(out, size, ".");
    else if (slash == out) out[1] = '\0';
    else *slash = '\0';
}

/* Moves the finished folder `tmp` to `path`. An earlier export there is swapped with it in
 * one step (renameat2 RENAME_EXCHANGE), so a kill at any moment leaves PATH either the old
 * export or the new one; the old one, now at `tmp`, is removed after. Where the file system
 * cannot exchange, the old folder is moved aside to PATH.old-XXXXXX first (rename may only
 * replace an empty directory): a kill between the two renames leaves it there. */
static ins_status commit_folder(const char *tmp, const char *path)
{
    ins_status s = check_target(path, 1);
    if (s) return s;
    fsync_dir(tmp);
    char parent[4200];
    parent_dir(parent, sizeof parent, path);
    struct stat st;
    int exists = stat(path, &st) == 0;
    if (exists && renameat2(AT_FDCWD, tmp, AT_FDCWD, path, RENAME_EXCHANGE) == 0) {
        fsync_dir(parent);
        remove_export_folder(tmp);
        return INS_OK;
    }
    if (exists && errno != EINVAL && errno != ENOSYS && errno != EOPNOTSUPP)
        return ins_fail(INS_ERR_IO, "cannot swap %s with the earlier %s: %s", tmp, path, strerror(errno));
    char old[4200];
    if (exists) {
        snprintf(old, sizeof old, "%s.old-XXXXXX", path);
        if (!mkdtemp(old)) return ins_fail(INS_ERR_IO, "cannot create a folder beside %s: %s", path, strerror(errno));
        if (rename(path, old) != 0) {
            int e = errno;
            rmdir(old);
            return ins_fail(INS_ERR_IO, "cannot move the earlier %s aside: %s", path, strerror(e));
        }
    }
    if (rename(tmp, path) != 0) {
        int e = errno;
        if (exists) rename(old, path);
        return ins_fail(INS_ERR_IO, "cannot rename %s to %s: %s", tmp, path, strerror(e));
    }
    fsync_dir(parent);
    if (exists) remove_export_folder(old);
    return INS_OK;
}

/* ---- the frame loop -------------------------------------------------------------------- */

typedef struct {
    const ins_texprop_canonical *mesh;
    const ins_texprop_export_options *opt;
    const char *path; /* the file (anim-glb) or the temporary folder */
    int F;
    float fps;
    size_t V;
    uint64_t bytes;
    float *vat_pos, *vat_nrm; /* vat: [F * rows_per_frame, width, 3] (ins_io_vat_layout) */
    ins_io_vat_layout vat;
    ins_io_anim_glb *anim;
    const char *texture_uri; /* glb-seq: the shared texture's name, or NULL: embedded */
} sink;

static ins_io_glb_mesh glb_mesh(const sink *k, const float *positions, const float *normals)
{
    ins_io_glb_mesh g = {.positions = positions, .normals = normals, .uvs = k->mesh->uvs,
                         .faces = k->mesh->faces, .num_vertices = k->V, .num_faces = k->mesh->num_faces,
                         .texture_png = k->mesh->texture_png, .texture_png_size = k->mesh->texture_png_size,
                         .texture_uri = k->texture_uri};
    return g;
}

/* UV bits for Draco: half a texel of the texture (its PNG header's width and height),
 * at least 12. */
static int draco_uv_bits(const ins_texprop_canonical *m)
{
    uint32_t w = 0, h = 0;
    const uint8_t *p = m->texture_png;
    if (p && m->texture_png_size >= 24 && !memcmp(p + 12, "IHDR", 4)) {
        w = (uint32_t)p[16] << 24 | (uint32_t)p[17] << 16 | (uint32_t)p[18] << 8 | p[19];
        h = (uint32_t)p[20] << 24 | (uint32_t)p[21] << 16 | (uint32_t)p[22] << 8 | p[23];
    }
    uint32_t side = w > h ? w : h;
    int bits = 1;
    while (bits < 20 && (1u << bits) < 2 * side) bits++;
    return bits < 12 ? 12 : bits;
}

/* The canonical mesh's normals [V, 3], malloc'd (NULL with the failure set). */
static float *canonical_normals(const sink *k, ins_status *s)
{
    float *n = malloc(sizeof(float) * 3 * k->V);
    ins_io_mesh m = {(float *)k->mesh->positions, NULL, (uint32_t *)k->mesh->faces, k->V, k->mesh->num_faces};
    ins_io_status is = n ? ins_io_mesh_normals(n, &m) : INS_IO_STATUS_NO_MEMORY;
    if (is) {
        free(n);
        *s = is == INS_IO_STATUS_NO_MEMORY ? ins_fail(INS_ERR_NOMEM, "out of memory") : ins_texprop_io_fail(is);
        return NULL;
    }
    return n;
}

/* glb-seq frames refer to one texture.png beside them unless told to embed it. */
static int shares_texture(const sink *k)
{
    return k->opt->format == INS_TEXPROP_FORMAT_GLB_SEQ && k->mesh->texture_png && !k->opt->embed_texture;
}

static ins_status sink_open(sink *k)
{
    ins_texprop_format f = k->opt->format;
    if (f == INS_TEXPROP_FORMAT_VAT) {
        ins_io_status is = ins_io_vat_layout_make(&k->vat, k->V, k->F);
        if (is) return ins_texprop_io_fail(is);
        /* zeroed: the texels past the last vertex of each frame's rows */
        size_t n = (size_t)k->vat.height * k->vat.width * 3;
        k->vat_pos = calloc(n, sizeof(float));
        k->vat_nrm = calloc(n, sizeof(float));
        if (!k->vat_pos || !k->vat_nrm) return ins_fail(INS_ERR_NOMEM, "out of memory for the %d x %d vertex-animation textures", k->vat.width, k->vat.height);
    }
    if (shares_texture(k)) {
        char file[4200];
        snprintf(file, sizeof file, "%s/" SEQUENCE_TEXTURE, k->path);
        ins_io_status is = ins_io_atomic_write(file, k->mesh->texture_png, k->mesh->texture_png_size);
        if (is) return ins_texprop_io_fail(is);
        k->bytes += k->mesh->texture_png_size;
        k->texture_uri = SEQUENCE_TEXTURE;
    }
    if (f == INS_TEXPROP_FORMAT_ANIM_GLB) {
        ins_status s = INS_OK;
        float *n0 = canonical_normals(k, &s);
        if (!n0) return s;
        ins_io_glb_mesh g = glb_mesh(k, k->mesh->positions, n0);
        ins_io_anim_glb_options ao = {k->fps, k->opt->linear};
        ins_io_status is = ins_io_anim_glb_open(&k->anim, k->path, &g, k->F, &ao);
        free(n0);
        if (is) return ins_texprop_io_fail(is);
    }
    return INS_OK;
}

static ins_status sink_frame(sink *k, int frame, const float *positions, const float *normals)
{
    char file[4200];
    ins_io_status is = INS_IO_STATUS_OK;
    switch (k->opt->format) {
    case INS_TEXPROP_FORMAT_PLY: {
        snprintf(file, sizeof file, "%s/frame_%06d.ply", k->path, frame);
        ins_io_mesh om = {(float *)positions, (float *)k->mesh->uvs, (uint32_t *)k->mesh->faces, k->V, k->mesh->num_faces};
        is = ins_io_mesh_write(file, &om);
        break;
    }
    case INS_TEXPROP_FORMAT_VAT: {
        /* a frame's rows hold its vertices in order, so one copy places them all */
        size_t at = (size_t)frame * k->vat.rows_per_frame * k->vat.width * 3;
        memcpy(k->vat_pos + at, positions, sizeof(float) * 3 * k->V);
        memcpy(k->vat_nrm + at, normals, sizeof(float) * 3 * k->V);
        return INS_OK;
    }
    case INS_TEXPROP_FORMAT_GLB_SEQ: {
        snprintf(file, sizeof file, "%s/frame_%06d.glb", k->path, frame);
        ins_io_glb_mesh g = glb_mesh(k, positions, normals);
        if (k->opt->draco) {
            ins_io_draco_options d = {.method = INS_IO_DRACO_METHOD_SEQUENTIAL,
                                      .position_bits = INS_TEXPROP_DRACO_POSITION_BITS,
                                      .uv_bits = draco_uv_bits(k->mesh),
                                      .normal_bits = INS_TEXPROP_DRACO_NORMAL_BITS};
            is = ins_io_glb_draco_write(file, &g, &d);
        } else {
            is = ins_io_glb_write(file, &g);
        }
        break;
    }
    case INS_TEXPROP_FORMAT_ANIM_GLB:
        is = ins_io_anim_glb_add_frame(k->anim, positions, normals);
        return is ? ins_texprop_io_fail(is) : INS_OK;
    default: TEXPROP_ASSERT(0);
    }
    if (is) return ins_texprop_io_fail(is);
    k->bytes += ins_texprop_file_size(file);
    return INS_OK;
}

/* sequence.json: what a player needs that the frames do not say (their rate, order and
 * the texture they share). */
static ins_status write_sequence_index(sink *k)
{
    json_t *files = json_array();
    char name[64], file[4200];
    for (int f = 0; files && f < k->F; f++) {
        snprintf(name, sizeof name, "frame_%06d.glb", f);
        if (json_array_append_new(files, json_string(name))) json_decref(files), files = NULL;
    }
    json_t *o = files ? json_pack("{s:s,s:i,s:f,s:o,s:b,s:o}", "format", "glb-seq", "frames", k->F, "fps", (double)k->fps,
                                  "texture", k->texture_uri ? json_string(k->texture_uri) : json_null(),
                                  "draco", k->opt->draco, "files", files)
                      : NULL;
    char *text = o ? json_dumps(o, JSON_INDENT(1) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(9)) : NULL;
    json_decref(o);
    if (!text) return ins_fail(INS_ERR_NOMEM, "out of memory");
    snprintf(file, sizeof file, "%s/" SEQUENCE_INDEX, k->path);
    size_t n = strlen(text);
    ins_io_status is = ins_io_atomic_write(file, text, n);
    free(text);
    if (is) return ins_texprop_io_fail(is);
    k->bytes += n;
    return INS_OK;
}

static ins_status sink_close(sink *k)
{
    ins_io_status is = INS_IO_STATUS_OK;
    char file[4200];
    if (k->opt->format == INS_TEXPROP_FORMAT_VAT) {
        /* R, G, B = x, y, z: what Blender and three.js's EXRLoader read as a colour image
         * (X, Y, Z came out as one grey channel) */
        static const char *const xyz[3] = {"R", "G", "B"};
        ins_io_image img = {k->vat_pos, k->vat.width, k->vat.height, 3};
        snprintf(file, sizeof file, "%s/positions.exr", k->path);
        if (!(is = ins_io_exr_write(file, &img, xyz))) {
            k->bytes += ins_texprop_file_size(file);
            img.pixels = k->vat_nrm;
            snprintf(file, sizeof file, "%s/normals.exr", k->path);
            is = ins_io_exr_write(file, &img, xyz);
        }
        if (!is) {
            k->bytes += ins_texprop_file_size(file);
            ins_status s = INS_OK;
            float *n0 = canonical_normals(k, &s);
            if (!n0) return s;
            ins_io_glb_mesh g = glb_mesh(k, k->mesh->positions, n0);
            snprintf(file, sizeof file, "%s/vat.glb", k->path);
            is = ins_io_vat_glb_write(file, &g, k->F, k->fps, "positions.exr", "normals.exr");
            free(n0);
        }
    }
    if (k->opt->format == INS_TEXPROP_FORMAT_ANIM_GLB) {
        is = ins_io_anim_glb_commit(k->anim);
        k->anim = NULL;
        if (!is) k->bytes += ins_texprop_file_size(k->path);
        return is ? ins_texprop_io_fail(is) : INS_OK;
    }
    if (is) return ins_texprop_io_fail(is);
    if (k->opt->format == INS_TEXPROP_FORMAT_VAT) k->bytes += ins_texprop_file_size(file);
    if (k->opt->format == INS_TEXPROP_FORMAT_GLB_SEQ) return write_sequence_index(k);
    return INS_OK;
}

static void sink_free(sink *k)
{
    ins_io_anim_glb_abort(k->anim);
    k->anim = NULL;
    free(k->vat_pos), free(k->vat_nrm);
    k->vat_pos = k->vat_nrm = NULL;
}

/* ---- the frame loop on several ranks ---------------------------------------------------- */

/* Every rank's status; the first failing one (in rank order) becomes every rank's, so all
 * stop together. A rank that did not fail gets a message naming the one that did. */
static ins_status agree(const ins_comm *c, ins_status mine, const char *what)
{
    int32_t *all = calloc((size_t)c->size, sizeof *all);
    size_t *counts = malloc(sizeof(size_t) * (size_t)c->size), *offsets = malloc(sizeof(size_t) * (size_t)c->size);
    TEXPROP_ASSERT(all && counts && offsets);
    for (int r = 0; r < c->size; r++) counts[r] = sizeof *all, offsets[r] = sizeof *all * (size_t)r;
    all[c->rank] = (int32_t)mine;
    c->allgather(c->ctx, all, counts, offsets);
    ins_status s = INS_OK;
    for (int r = 0; r < c->size && !s; r++)
        if (all[r]) s = r == c->rank ? mine : ins_fail((ins_status)all[r], "%s failed on rank %d", what, r);
    free(all), free(counts), free(offsets);
    return s;
}

/* What each rank tells the others about its frame of a round; its positions and normals
 * [V, 3] each follow it in the exchange. */
typedef struct {
    int32_t status;
    int32_t has_frame;
    uint64_t failed;
    double repose_seconds;
} frame_head;

typedef struct {
    unsigned char *buf; /* [size] blocks */
    size_t block;
    size_t *counts, *offsets;
} round_buf;

static frame_head *round_head(const round_buf *b, int r)
{
    return (frame_head *)(b->buf + b->block * (size_t)r);
}

static float *round_positions(const round_buf *b, int r)
{
    return (float *)(round_head(b, r) + 1);
}

/* Frames in rounds of `size`: rank r reposes frame round * size + r, the frames are
 * exchanged, and written in frame order: each per-frame file by the rank that made it, a
 * one-file format (anim-glb, vat) by rank 0. A vertex whose repose fails keeps its
 * position in the frame before, as in one process: the rank of such a frame reposes it
 * again from the previous frame's positions, in frame order. The same files as one
 * process, byte for byte. */
static ins_status frames_on_ranks(sink *k, ins_texprop *tp, const ins_texprop_motion *motion,
                                  ins_texprop_export_report *rep)
{
    const ins_comm *c = ins_get_comm();
    int P = c->size, me = c->rank, gathered = !ins_texprop_format_is_folder(k->opt->format) ||
                                             k->opt->format == INS_TEXPROP_FORMAT_VAT;
    size_t V = k->V;
    round_buf b = {NULL, sizeof(frame_head) + sizeof(float) * 6 * V, NULL, NULL};
    b.buf = malloc(b.block * (size_t)P);
    b.counts = malloc(sizeof(size_t) * (size_t)P);
    b.offsets = malloc(sizeof(size_t) * (size_t)P);
    ins_status s = b.buf && b.counts && b.offsets ? INS_OK : ins_fail(INS_ERR_NOMEM, "out of memory");
    s = agree(c, s, "memory for the frame exchange");
    for (int r = 0; !s && r < P; r++) b.counts[r] = b.block, b.offsets[r] = b.block * (size_t)r;
    float bones[INS_MAX_BONES * 12];
    for (int f0 = 0; !s && f0 < k->F; f0 += P) {
        int f = f0 + me, n = k->F - f0 < P ? k->F - f0 : P;
        frame_head *h = round_head(&b, me);
        float *mp = round_positions(&b, me);
        memset(h, 0, sizeof *h);
        size_t failed = 0;
        if (f < k->F) {
            double r0 = ins_texprop_now_seconds();
            h->has_frame = 1;
            if ((s = ins_texprop_motion_bones(motion, f, bones)) || (s = ins_texprop_frame(tp, bones, mp, mp + 3 * V, &failed)))
                s = ins_fail(s, "frame %d: %s", f, ins_last_error());
            h->status = (int32_t)s;
            h->failed = failed;
            h->repose_seconds = ins_texprop_now_seconds() - r0;
        }
        c->allgather(c->ctx, b.buf, b.counts, b.offsets);
        for (int r = 0; !s && r < n; r++)
            if (round_head(&b, r)->status) s = ins_fail((ins_status)round_head(&b, r)->status, "frame %d failed on rank %d", f0 + r, r);
        if (s) break;
        /* failed vertices of a frame but the round's first keep the previous frame's positions */
        for (int r = 1; r < n; r++) {
            if (!round_head(&b, r)->failed) continue;
            if (r == me) {
                ins_texprop_set_last(tp, round_positions(&b, r - 1));
                ins_texprop_motion_bones(motion, f, bones); /* it succeeded a moment ago */
                s = ins_texprop_frame(tp, bones, mp, mp + 3 * V, &failed);
            }
            ins_comm_from(r, round_head(&b, r), b.block);
        }
        s = agree(c, s, "a repeated repose");
        ins_status w = INS_OK;
        for (int r = 0; !s && r < n; r++) {
            if (gathered ? me == 0 : r == me) {
                if ((w = sink_frame(k, f0 + r, round_positions(&b, r), round_positions(&b, r) + 3 * V))) break;
            }
            rep->failed_vertices += round_head(&b, r)->failed;
            rep->failed_frames += round_head(&b, r)->failed > 0;
            rep->repose_seconds += round_head(&b, r)->repose_seconds;
        }
        if (!s && (s = agree(c, w, "writing a frame"))) break;
        ins_texprop_set_last(tp, round_positions(&b, n - 1));
        rep->frames = f0 + n;
        if (me == 0 && k->opt->progress) k->opt->progress(k->opt->progress_ctx, f0 + n, k->F);
    }
    /* bytes of the per-frame files, each counted by its writer: rank 0 reports their sum */
    if (!s && !gathered) {
        uint64_t *bytes = calloc((size_t)P, sizeof *bytes);
        TEXPROP_ASSERT(bytes);
        for (int r = 0; r < P; r++) b.counts[r] = sizeof *bytes, b.offsets[r] = sizeof *bytes * (size_t)r;
        bytes[me] = k->bytes;
        c->allgather(c->ctx, bytes, b.counts, b.offsets);
        k->bytes = 0;
        for (int r = 0; r < P; r++) k->bytes += bytes[r];
        free(bytes);
    }
    free(b.buf), free(b.counts), free(b.offsets);
    return s;
}

ins_status ins_texprop_export(const char *path, const ins_model *m, const ins_texprop_canonical *mesh,
                              const ins_texprop_motion *motion, const ins_texprop_export_options *opt,
                              ins_texprop_export_report *report)
{
    TEXPROP_ASSERT(path && m && mesh && motion);
    static const ins_texprop_export_options defaults = {0};
    if (!opt) opt = &defaults;
    TEXPROP_ASSERT(opt->format >= 0 && opt->format < INS_TEXPROP_FORMAT_COUNT);
    ins_texprop_export_report rep = {0};
    if (report) *report = rep;
    if (!*path) return ins_fail(INS_ERR_INVALID, "empty output path");
    if (opt->draco && opt->format != INS_TEXPROP_FORMAT_GLB_SEQ)
        return ins_fail(INS_ERR_INVALID, "Draco compression is for glb-seq only, not %s", format_names[opt->format]);
    if (opt->embed_texture && opt->format != INS_TEXPROP_FORMAT_GLB_SEQ)
        return ins_fail(INS_ERR_INVALID, "embedding the texture per frame is for glb-seq only, not %s",
                        format_names[opt->format]);
    if (opt->viewer_three_dir && opt->format == INS_TEXPROP_FORMAT_PLY)
        return ins_fail(INS_ERR_INVALID, "the viewer plays glb formats (anim-glb, glb-seq, vat), not ply");
    if (!(opt->fps >= 0) || !isfinite(opt->fps)) return ins_fail(INS_ERR_INVALID, "fps must be positive");
    if (ins_texprop_motion_num_bones(motion) != ins_model_config(m)->n_bones)
        return ins_fail(INS_ERR_MISMATCH, "the motion has %d bones, the model %d", ins_texprop_motion_num_bones(motion),
                        ins_model_config(m)->n_bones);
    int folder = ins_texprop_format_is_folder(opt->format);
    ins_status s = check_target(path, folder);
    if (s) return s;
    ins_texprop *tp;
    if ((s = ins_texprop_create(&tp, m, mesh->positions, mesh->num_vertices, mesh->faces, mesh->num_faces))) return s;
    size_t V = mesh->num_vertices;
    float *pos = malloc(sizeof(float) * 3 * V), *nrm = malloc(sizeof(float) * 3 * V);
    float bones[INS_MAX_BONES * 12];
    char tmp[4200];
    int have_tmp = 0;
    double fps = opt->fps > 0 ? opt->fps : ins_texprop_motion_fps(motion) > 0 ? ins_texprop_motion_fps(motion) : 30;
    sink k = {.mesh = mesh, .opt = opt, .path = path, .F = ins_texprop_motion_num_frames(motion),
              .fps = (float)fps, .V = V};
    const ins_comm *comm = ins_get_comm();
    int root = comm->rank == 0, ranks = comm->size > 1;
    if (!pos || !nrm) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    if (ranks) s = agree(comm, s, "memory for a frame");
    if (!s && folder && root) {
        snprintf(tmp, sizeof tmp, "%s.tmp-XXXXXX", path);
        if (!mkdtemp(tmp)) s = ins_fail(INS_ERR_IO, "cannot create a folder beside %s: %s", path, strerror(errno));
        else {
            mode_t mask = umask(0); /* mkdtemp makes 0700; give the mode mkdir would */
            umask(mask);
            chmod(tmp, 0777 & ~mask);
            have_tmp = 1, k.path = tmp;
        }
    }
    if (ranks && folder) { /* rank 0's temporary folder, where every rank writes its frames */
        s = agree(comm, s, "creating the temporary folder");
        if (!s) {
            ins_comm_from_root(tmp, sizeof tmp);
            k.path = tmp;
        }
    }
    double t0 = ins_texprop_now_seconds();
    if (!s && root) s = sink_open(&k);
    if (!root && shares_texture(&k)) k.texture_uri = SEQUENCE_TEXTURE;
    if (ranks) {
        if (!(s = agree(comm, s, "opening the output"))) s = frames_on_ranks(&k, tp, motion, &rep);
    }
    for (int f = 0; !s && !ranks && f < k.F; f++) {
        size_t failed = 0;
        if ((s = ins_texprop_motion_bones(motion, f, bones))) break;
        double r0 = ins_texprop_now_seconds();
        if ((s = ins_texprop_frame(tp, bones, pos, nrm, &failed))) {
            s = ins_fail(s, "frame %d: %s", f, ins_last_error());
            break;
        }
        rep.repose_seconds += ins_texprop_now_seconds() - r0;
        rep.failed_vertices += failed;
        rep.failed_frames += failed > 0;
        if ((s = sink_frame(&k, f, pos, nrm))) break;
        rep.frames = f + 1;
        if (opt->progress) opt->progress(opt->progress_ctx, f + 1, k.F);
    }
    if (!s && root) s = sink_close(&k);
    sink_free(&k);
    /* A folder's viewer goes in with it (one rename publishes both); anim-glb's beside it. */
    if (!s && folder && root && opt->viewer_three_dir) {
        char target[4300];
        snprintf(target, sizeof target, "%s/%s", tmp,
                 opt->format == INS_TEXPROP_FORMAT_VAT ? "vat.glb" : SEQUENCE_INDEX);
        s = ins_texprop_viewer_write(target, opt->viewer_three_dir, &rep.viewer_bytes);
    }
    if (!s && folder && root) {
        if (!(s = commit_folder(tmp, path))) have_tmp = 0;
    }
    if (!s && !folder && root && opt->viewer_three_dir)
        s = ins_texprop_viewer_write(path, opt->viewer_three_dir, &rep.viewer_bytes);
    if (have_tmp) remove_export_folder(tmp);
    if (ranks) { /* rank 0 alone closed and committed: every rank returns its outcome */
        int32_t st = (int32_t)s;
        ins_comm_from_root(&st, sizeof st);
        if (st && !s) s = ins_fail((ins_status)st, "writing the export failed on rank 0");
    }
    rep.seconds = ins_texprop_now_seconds() - t0;
    rep.vertices = V;
    rep.bytes = k.bytes;
    free(pos), free(nrm);
    ins_texprop_free(tp);
    if (s) rep.frames = 0;
    if (report) *report = rep;
    return s;
}
