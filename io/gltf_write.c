/* Binary glTF 2.0 (.glb) writers: static textured meshes, the same with
 * KHR_draco_mesh_compression, animated meshes (one morph target per frame) streamed
 * frame by frame, and canonical meshes for vertex-animation textures.
 *
 * Our own GLB container with jansson for the JSON chunk, rather than TinyGLTF's
 * writer, because an animation must not be held in memory: its frames go to a
 * temporary file as they come, and at commit the JSON (which needs every length and
 * each target's min/max) is written first and the frames are copied after it.
 *
 * A GLB is a 12-byte header ("glTF", version 2, total length), a JSON chunk padded
 * with spaces to 4 bytes, and a BIN chunk padded with zeros to 4 bytes; every buffer
 * view here starts on a 4-byte boundary, which satisfies every accessor's alignment.
 * The binary chunk is assembled from "pieces" (memory, a file, or generated one-hot
 * weights) so nothing is copied into one big buffer first.
 */
#include "gltf_write_impl.h"

#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "gltf_write.c writes host floats as glTF's little-endian data"
#endif

enum {
    GL_UNSIGNED_SHORT = 5123,
    GL_UNSIGNED_INT = 5125,
    GL_FLOAT = 5126,
    GL_ARRAY_BUFFER = 34962,
    GL_ELEMENT_ARRAY_BUFFER = 34963,
    GL_LINEAR = 9729,
    GL_LINEAR_MIPMAP_LINEAR = 9987,
    GL_REPEAT = 10497,
    GL_TRIANGLES = 4,
};

enum { MAX_PIECES = 16, MAX_OWNED = 16, COPY_CHUNK = 1 << 20 };

static const char DRACO_EXTENSION[] = "KHR_draco_mesh_compression";

static size_t align4(size_t n)
{
    return (n + 3) & ~(size_t)3;
}

/* ------------------------------------------------------------ GLB builder */

typedef enum piece_kind {
    PIECE_MEMORY,  /* `data`, `size` bytes */
    PIECE_FILE,    /* `size` bytes of `file` from its start */
    PIECE_ONE_HOT, /* [frames + 1, frames] floats, row k one-hot at min(k, frames - 1) */
} piece_kind;

typedef struct piece {
    piece_kind kind;
    const void *data;
    FILE *file;
    size_t size;
    int frames;
} piece;

typedef struct glb {
    json_t *root, *buffer_views, *accessors;
    int nomem; /* a jansson allocation failed somewhere */
    piece pieces[MAX_PIECES];
    int num_pieces;
    size_t bin_size;
    void *owned[MAX_OWNED]; /* freed with the builder */
    int num_owned;
} glb;

/* Sets obj[key] = value (stolen), remembering an allocation failure. */
static void set(glb *g, json_t *obj, const char *key, json_t *value)
{
    if (!obj || !value || json_object_set_new(obj, key, value) != 0) {
        g->nomem = 1;
    }
}

static void append(glb *g, json_t *array, json_t *value)
{
    if (!array || !value || json_array_append_new(array, value) != 0) {
        g->nomem = 1;
    }
}

static json_t *integer(size_t v)
{
    return json_integer((json_int_t)v);
}

static void glb_free(glb *g)
{
    json_decref(g->root);
    for (int i = 0; i < g->num_owned; i++) {
        free(g->owned[i]);
    }
    memset(g, 0, sizeof *g);
}

static void glb_init(glb *g)
{
    memset(g, 0, sizeof *g);
    g->root = json_object();
    g->buffer_views = json_array();
    g->accessors = json_array();
    json_t *asset = json_object();
    set(g, asset, "version", json_string("2.0"));
    set(g, asset, "generator", json_string("ins"));
    set(g, g->root, "asset", asset);
    set(g, g->root, "bufferViews", g->buffer_views);
    set(g, g->root, "accessors", g->accessors);
}

/* Keeps `p` (malloc'd) until glb_free; returns it, or NULL (and frees it) when full. */
static void *glb_own(glb *g, void *p)
{
    if (!p || g->num_owned == MAX_OWNED) {
        free(p);
        g->nomem = 1;
        return NULL;
    }
    g->owned[g->num_owned++] = p;
    return p;
}

/* Appends a piece to the binary chunk and returns its offset there. */
static size_t glb_piece(glb *g, piece p)
{
    INS_IO_ASSERT(g->num_pieces < MAX_PIECES);
    size_t offset = g->bin_size;
    g->pieces[g->num_pieces++] = p;
    g->bin_size += align4(p.size);
    return offset;
}

static size_t glb_memory(glb *g, const void *data, size_t size)
{
    return glb_piece(g, (piece){.kind = PIECE_MEMORY, .data = data, .size = size});
}

/* Adds a buffer view over [offset, offset + length) of the binary chunk; target 0:
 * none. Returns its index. */
static size_t glb_view(glb *g, size_t offset, size_t length, int target)
{
    json_t *v = json_object();
    set(g, v, "buffer", json_integer(0));
    set(g, v, "byteOffset", integer(offset));
    set(g, v, "byteLength", integer(length));
    if (target) {
        set(g, v, "target", json_integer(target));
    }
    append(g, g->buffer_views, v);
    return json_array_size(g->buffer_views) - 1;
}

static json_t *float_array(const float *v, int n)
{
    json_t *a = json_array();
    for (int i = 0; i < n; i++) {
        json_array_append_new(a, json_real(v[i]));
    }
    return a;
}

/* Adds an accessor; view < 0: none (Draco). min/max [components] or NULL. */
static size_t glb_accessor(glb *g, long view, int component_type, size_t count, const char *type,
                           const float *min, const float *max, int components)
{
    json_t *a = json_object();
    if (view >= 0) {
        set(g, a, "bufferView", json_integer(view));
    }
    set(g, a, "componentType", json_integer(component_type));
    set(g, a, "count", integer(count));
    set(g, a, "type", json_string(type));
    if (min && max) {
        set(g, a, "min", float_array(min, components));
        set(g, a, "max", float_array(max, components));
    }
    append(g, g->accessors, a);
    return json_array_size(g->accessors) - 1;
}

/* Adds `data` as a piece with its own view and a float accessor of `components`. */
static size_t glb_float_accessor(glb *g, const float *data, size_t count, int components,
                                 const char *type, int with_min_max, int target)
{
    size_t size = count * components * sizeof(float);
    size_t offset = glb_memory(g, data, size);
    size_t view = glb_view(g, offset, size, target);
    float min[4] = {0}, max[4] = {0};
    if (with_min_max) {
        for (int c = 0; c < components; c++) {
            min[c] = INFINITY, max[c] = -INFINITY;
        }
        for (size_t i = 0; i < count; i++) {
            for (int c = 0; c < components; c++) {
                float x = data[components * i + c];
                min[c] = fminf(min[c], x), max[c] = fmaxf(max[c], x);
            }
        }
    }
    return glb_accessor(g, (long)view, GL_FLOAT, count, type, with_min_max ? min : NULL,
                        with_min_max ? max : NULL, components);
}

static int write_all(FILE *f, const void *data, size_t size)
{
    return size == 0 || fwrite(data, 1, size, f) == size;
}

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v, p[1] = (uint8_t)(v >> 8), p[2] = (uint8_t)(v >> 16), p[3] = (uint8_t)(v >> 24);
}

/* Writes one piece and its zero padding; 0 on a failed write or read. */
static int write_piece(FILE *f, const piece *p, uint8_t *chunk)
{
    static const uint8_t zeros[4];
    int ok = 1;
    if (p->kind == PIECE_MEMORY) {
        ok = write_all(f, p->data, p->size);
    } else if (p->kind == PIECE_FILE) {
        ok = fflush(p->file) == 0 && fseek(p->file, 0, SEEK_SET) == 0;
        for (size_t done = 0; ok && done < p->size;) {
            size_t n = p->size - done < COPY_CHUNK ? p->size - done : COPY_CHUNK;
            ok = fread(chunk, 1, n, p->file) == n && write_all(f, chunk, n);
            done += n;
        }
    } else {
        /* One row at a time in `chunk`: frames floats (<= COPY_CHUNK bytes, checked). The
         * last row, the clip's closing key, holds the last frame. */
        float *row = (float *)chunk;
        for (int k = 0; ok && k <= p->frames; k++) {
            memset(row, 0, (size_t)p->frames * sizeof(float));
            row[k < p->frames ? k : p->frames - 1] = 1.0f;
            ok = write_all(f, row, (size_t)p->frames * sizeof(float));
        }
    }
    return ok && write_all(f, zeros, align4(p->size) - p->size);
}

/* Finishes the JSON (the one buffer) and writes the .glb to `path` atomically. */
static ins_io_status glb_write(glb *g, const char *path)
{
    json_t *buffers = json_array(), *buffer = json_object();
    set(g, buffer, "byteLength", integer(g->bin_size));
    append(g, buffers, buffer);
    set(g, g->root, "buffers", buffers);
    char *json = g->nomem ? NULL : json_dumps(g->root, JSON_COMPACT);
    uint8_t *chunk = malloc(COPY_CHUNK);
    if (!json || !chunk) {
        free(json);
        free(chunk);
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory for the glTF JSON", path);
    }
    size_t json_size = strlen(json), json_padded = align4(json_size);
    size_t total = 12 + 8 + json_padded + 8 + g->bin_size;
    if (total > UINT32_MAX) {
        free(json);
        free(chunk);
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                           "%s: %zu bytes do not fit a .glb (at most 4 GiB)", path, total);
    }

    ins_io_atomic_file file;
    ins_io_status status = ins_io_atomic_open(&file, path);
    if (status != INS_IO_STATUS_OK) {
        free(json);
        free(chunk);
        return status;
    }
    uint8_t header[20];
    memcpy(header, "glTF", 4);
    put_u32(header + 4, 2);
    put_u32(header + 8, (uint32_t)total);
    put_u32(header + 12, (uint32_t)json_padded);
    memcpy(header + 16, "JSON", 4);
    int ok = write_all(file.stream, header, 20) && write_all(file.stream, json, json_size) &&
             write_all(file.stream, "   ", json_padded - json_size);
    put_u32(header, (uint32_t)g->bin_size);
    memcpy(header + 4, "BIN\0", 4);
    ok = ok && write_all(file.stream, header, 8);
    for (int i = 0; ok && i < g->num_pieces; i++) {
        ok = write_piece(file.stream, &g->pieces[i], chunk);
    }
    int err = errno;
    free(json);
    free(chunk);
    if (!ok) {
        ins_io_atomic_abort(&file);
        return ins_io_fail(INS_IO_STATUS_IO_ERROR, "%s: write failed: %s", path,
                           strerror(err ? err : EIO));
    }
    return ins_io_atomic_commit(&file);
}

/* ------------------------------------------------------------ mesh checks */

static int finite_all(const float *v, size_t n, size_t *bad)
{
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            *bad = i;
            return 0;
        }
    }
    return 1;
}

static ins_io_status check_mesh(const ins_io_glb_mesh *m, const char *path)
{
    INS_IO_ASSERT(m->positions || m->num_vertices == 0);
    INS_IO_ASSERT(m->faces || m->num_faces == 0);
    INS_IO_ASSERT(m->texture_png || m->texture_png_size == 0);
    size_t nv = m->num_vertices, bad;
    if (nv == 0 || m->num_faces == 0) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: mesh has %zu vertices and %zu faces",
                           path, nv, m->num_faces);
    }
    if (nv >= UINT32_MAX || m->num_faces > UINT32_MAX / 3) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: mesh too large for glTF (%zu vertices)",
                           path, nv);
    }
    if (!finite_all(m->positions, 3 * nv, &bad)) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: position of vertex %zu is not finite",
                           path, bad / 3);
    }
    if (m->normals) {
        if (!finite_all(m->normals, 3 * nv, &bad)) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: normal of vertex %zu is not finite",
                               path, bad / 3);
        }
        for (size_t v = 0; v < nv; v++) {
            const float *n = m->normals + 3 * v;
            if (n[0] == 0 && n[1] == 0 && n[2] == 0) {
                return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: normal of vertex %zu is zero",
                                   path, v);
            }
        }
    }
    if (m->uvs && !finite_all(m->uvs, 2 * nv, &bad)) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: uv of vertex %zu is not finite", path,
                           bad / 2);
    }
    if (m->colors && !finite_all(m->colors, 3 * nv, &bad)) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: colour of vertex %zu is not finite",
                           path, bad / 3);
    }
    for (size_t i = 0; i < 3 * m->num_faces; i++) {
        if (m->faces[i] >= nv) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                               "%s: face %zu uses vertex %u but the mesh has %zu vertices", path,
                               i / 3, (unsigned)m->faces[i], nv);
        }
    }
    if (m->texture_uri) {
        json_t *uri = json_string(m->texture_uri);
        json_decref(uri);
        if (!uri || !m->texture_uri[0]) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: the texture URI must be non-empty UTF-8",
                               path);
        }
        if (!m->uvs) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: a texture needs uvs", path);
        }
    } else if (m->texture_png) {
        static const uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
        if (m->texture_png_size < 8 || memcmp(m->texture_png, signature, 8) != 0) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: the texture is not PNG data", path);
        }
        if (!m->uvs) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: a texture needs uvs", path);
        }
    }
    return INS_IO_STATUS_OK;
}

/* Area-weighted vertex normals of positions [V,3] over faces into out [V,3]; a vertex
 * on no face (or only degenerate ones) gets +Z, so every normal is unit. */
static void vertex_normals(float *out, const float *positions, size_t nv, const uint32_t *faces,
                           size_t nf)
{
    memset(out, 0, nv * 3 * sizeof(float));
    for (size_t f = 0; f < nf; f++) {
        const uint32_t *t = faces + 3 * f;
        const float *a = positions + 3 * t[0], *b = positions + 3 * t[1], *c = positions + 3 * t[2];
        float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        float e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        /* |e1 x e2| is twice the area: the sum weights each face by its area. */
        float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                      e1[0] * e2[1] - e1[1] * e2[0]};
        for (int k = 0; k < 3; k++) {
            float *o = out + 3 * t[k];
            o[0] += n[0], o[1] += n[1], o[2] += n[2];
        }
    }
    for (size_t v = 0; v < nv; v++) {
        float *o = out + 3 * v;
        double len = sqrt((double)o[0] * o[0] + (double)o[1] * o[1] + (double)o[2] * o[2]);
        if (len > 0 && isfinite(len)) {
            o[0] = (float)(o[0] / len), o[1] = (float)(o[1] / len), o[2] = (float)(o[2] / len);
        } else {
            o[0] = 0, o[1] = 0, o[2] = 1;
        }
    }
}

/* Unit copies of normals [V,3] (nonzero, checked). */
static void normalise_copy(float *out, const float *normals, size_t nv)
{
    for (size_t v = 0; v < nv; v++) {
        const float *n = normals + 3 * v;
        double len = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
        for (int k = 0; k < 3; k++) {
            out[3 * v + k] = (float)(n[k] / len);
        }
    }
}

/* What a writer sends: the checked mesh with unit normals, clamped colours and the
 * indices in their component type. Arrays are the caller's or owned by the builder. */
typedef struct prepared {
    const float *positions, *normals, *uvs, *colors;
    const void *indices;
    int index_type;
    size_t index_size;
} prepared;

static ins_io_status prepare(glb *g, const ins_io_glb_mesh *m, prepared *p, const char *path)
{
    size_t nv = m->num_vertices, ni = 3 * m->num_faces;
    memset(p, 0, sizeof *p);
    p->positions = m->positions;
    p->uvs = m->uvs;
    float *normals = glb_own(g, malloc(nv * 3 * sizeof(float)));
    if (!normals) {
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", path);
    }
    if (m->normals) {
        normalise_copy(normals, m->normals, nv);
    } else {
        vertex_normals(normals, m->positions, nv, m->faces, m->num_faces);
    }
    p->normals = normals;
    if (m->colors) {
        float *colors = glb_own(g, malloc(nv * 3 * sizeof(float)));
        if (!colors) {
            return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", path);
        }
        for (size_t i = 0; i < 3 * nv; i++) {
            colors[i] = fminf(fmaxf(m->colors[i], 0.0f), 1.0f);
        }
        p->colors = colors;
    }
    /* 65535 is the primitive-restart value, which glTF forbids as an index. */
    if (nv <= 65535) {
        uint16_t *indices = glb_own(g, malloc(ni * sizeof(uint16_t)));
        if (!indices) {
            return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", path);
        }
        for (size_t i = 0; i < ni; i++) {
            indices[i] = (uint16_t)m->faces[i];
        }
        p->indices = indices;
        p->index_type = GL_UNSIGNED_SHORT;
        p->index_size = ni * sizeof(uint16_t);
    } else {
        p->indices = m->faces;
        p->index_type = GL_UNSIGNED_INT;
        p->index_size = ni * sizeof(uint32_t);
    }
    return INS_IO_STATUS_OK;
}

/* ------------------------------------------------------------ scene parts */

/* The material (0), with the texture (image, sampler and texture 0) when given. */
static void add_material(glb *g, const ins_io_glb_mesh *m)
{
    json_t *pbr = json_object();
    set(g, pbr, "metallicFactor", json_real(0.0));
    set(g, pbr, "roughnessFactor", json_real(1.0));
    if (m->texture_png || m->texture_uri) {
        json_t *image = json_object();
        if (m->texture_uri) {
            set(g, image, "uri", json_string(m->texture_uri));
        } else {
            size_t offset = glb_memory(g, m->texture_png, m->texture_png_size);
            set(g, image, "bufferView", integer(glb_view(g, offset, m->texture_png_size, 0)));
        }
        set(g, image, "mimeType", json_string("image/png"));
        json_t *images = json_array();
        append(g, images, image);
        set(g, g->root, "images", images);

        json_t *sampler = json_object();
        set(g, sampler, "magFilter", json_integer(GL_LINEAR));
        set(g, sampler, "minFilter", json_integer(GL_LINEAR_MIPMAP_LINEAR));
        set(g, sampler, "wrapS", json_integer(GL_REPEAT));
        set(g, sampler, "wrapT", json_integer(GL_REPEAT));
        json_t *samplers = json_array();
        append(g, samplers, sampler);
        set(g, g->root, "samplers", samplers);

        json_t *texture = json_object();
        set(g, texture, "sampler", json_integer(0));
        set(g, texture, "source", json_integer(0));
        json_t *textures = json_array();
        append(g, textures, texture);
        set(g, g->root, "textures", textures);

        json_t *info = json_object();
        set(g, info, "index", json_integer(0));
        set(g, pbr, "baseColorTexture", info);
    }
    json_t *material = json_object();
    set(g, material, "name", json_string("ins"));
    set(g, material, "pbrMetallicRoughness", pbr);
    json_t *materials = json_array();
    append(g, materials, material);
    set(g, g->root, "materials", materials);
}

/* One scene with one node showing mesh 0; returns the node. */
static json_t *add_scene(glb *g, json_t *mesh)
{
    json_t *meshes = json_array();
    append(g, meshes, mesh);
    set(g, g->root, "meshes", meshes);
    json_t *node = json_object();
    set(g, node, "mesh", json_integer(0));
    json_t *nodes = json_array();
    append(g, nodes, node);
    set(g, g->root, "nodes", nodes);
    json_t *scene_nodes = json_array();
    append(g, scene_nodes, json_integer(0));
    json_t *scene = json_object();
    set(g, scene, "nodes", scene_nodes);
    json_t *scenes = json_array();
    append(g, scenes, scene);
    set(g, g->root, "scenes", scenes);
    set(g, g->root, "scene", json_integer(0));
    return node;
}

/* The uncompressed primitive: indices and attributes in buffer views. */
static json_t *add_primitive(glb *g, const prepared *p, size_t nv, size_t ni, const float *uv1)
{
    size_t offset = glb_memory(g, p->indices, p->index_size);
    size_t view = glb_view(g, offset, p->index_size, GL_ELEMENT_ARRAY_BUFFER);
    size_t indices = glb_accessor(g, (long)view, p->index_type, ni, "SCALAR", NULL, NULL, 0);
    json_t *attributes = json_object();
    set(g, attributes, "POSITION",
        integer(glb_float_accessor(g, p->positions, nv, 3, "VEC3", 1, GL_ARRAY_BUFFER)));
    set(g, attributes, "NORMAL",
        integer(glb_float_accessor(g, p->normals, nv, 3, "VEC3", 0, GL_ARRAY_BUFFER)));
    if (p->uvs) {
        set(g, attributes, "TEXCOORD_0",
            integer(glb_float_accessor(g, p->uvs, nv, 2, "VEC2", 0, GL_ARRAY_BUFFER)));
    }
    if (uv1) { /* the first free set: glTF allows no gap in TEXCOORD_n */
        set(g, attributes, p->uvs ? "TEXCOORD_1" : "TEXCOORD_0",
            integer(glb_float_accessor(g, uv1, nv, 2, "VEC2", 0, GL_ARRAY_BUFFER)));
    }
    if (p->colors) {
        set(g, attributes, "COLOR_0",
            integer(glb_float_accessor(g, p->colors, nv, 3, "VEC3", 0, GL_ARRAY_BUFFER)));
    }
    json_t *primitive = json_object();
    set(g, primitive, "attributes", attributes);
    set(g, primitive, "indices", integer(indices));
    set(g, primitive, "material", json_integer(0));
    set(g, primitive, "mode", json_integer(GL_TRIANGLES));
    return primitive;
}

static json_t *mesh_with(glb *g, json_t *primitive)
{
    json_t *primitives = json_array();
    append(g, primitives, primitive);
    json_t *mesh = json_object();
    set(g, mesh, "primitives", primitives);
    return mesh;
}

/* ---------------------------------------------------------- static writers */

/* A static .glb; uv1 [V,2] or NULL, extras (stolen) or NULL. */
static ins_io_status write_static(const char *path, const ins_io_glb_mesh *m, const float *uv1,
                                  json_t *extras)
{
    glb g;
    glb_init(&g);
    prepared p;
    ins_io_status status = prepare(&g, m, &p, path);
    if (status == INS_IO_STATUS_OK) {
        json_t *mesh = mesh_with(&g, add_primitive(&g, &p, m->num_vertices, 3 * m->num_faces, uv1));
        if (extras) {
            set(&g, mesh, "extras", extras);
            extras = NULL;
        }
        add_material(&g, m);
        add_scene(&g, mesh);
        status = glb_write(&g, path);
    }
    json_decref(extras);
    glb_free(&g);
    return status;
}

ins_io_status ins_io_glb_write(const char *path, const ins_io_glb_mesh *mesh)
{
    INS_IO_ASSERT(path && mesh);
    ins_io_status status = check_mesh(mesh, path);
    return status != INS_IO_STATUS_OK ? status : write_static(path, mesh, NULL, NULL);
}

ins_io_status ins_io_glb_draco_write(const char *path, const ins_io_glb_mesh *mesh,
                                     const ins_io_draco_options *options)
{
    INS_IO_ASSERT(path && mesh);
    ins_io_status status = check_mesh(mesh, path);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    glb g;
    glb_init(&g);
    prepared p;
    ins_io_buffer bits = {0};
    ins_io_draco_attribute_ids ids;
    status = prepare(&g, mesh, &p, path);
    if (status == INS_IO_STATUS_OK) {
        status = ins_io_draco_encode_attributes(&bits, p.positions, p.normals, p.uvs, p.colors,
                                                mesh->num_vertices, mesh->faces, mesh->num_faces,
                                                options, &ids);
        if (status != INS_IO_STATUS_OK) {
            char why[512];
            snprintf(why, sizeof why, "%s", ins_io_last_error());
            status = ins_io_fail(status, "%s: %s", path, why);
        }
    }
    if (status == INS_IO_STATUS_OK) {
        size_t nv = mesh->num_vertices;
        size_t view = glb_view(&g, glb_memory(&g, bits.data, bits.size), bits.size, 0);
        json_t *draco_attributes = json_object(), *attributes = json_object();
        /* Accessors without a buffer view: the decoder fills them. POSITION keeps the
         * input's min/max (the decoded values are within a quantisation step). */
        float min[3] = {INFINITY, INFINITY, INFINITY}, max[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (size_t v = 0; v < nv; v++) {
            for (int c = 0; c < 3; c++) {
                min[c] = fminf(min[c], p.positions[3 * v + c]);
                max[c] = fmaxf(max[c], p.positions[3 * v + c]);
            }
        }
        struct {
            const char *name;
            int id;
            const char *type;
        } table[] = {{"POSITION", ids.position, "VEC3"},
                     {"NORMAL", ids.normal, "VEC3"},
                     {"TEXCOORD_0", ids.texcoord, "VEC2"},
                     {"COLOR_0", ids.color, "VEC3"}};
        for (size_t i = 0; i < sizeof table / sizeof table[0]; i++) {
            if (table[i].id < 0) {
                continue;
            }
            int is_position = i == 0;
            size_t a = glb_accessor(&g, -1, GL_FLOAT, nv, table[i].type, is_position ? min : NULL,
                                    is_position ? max : NULL, 3);
            set(&g, attributes, table[i].name, integer(a));
            set(&g, draco_attributes, table[i].name, json_integer(table[i].id));
        }
        size_t indices =
            glb_accessor(&g, -1, p.index_type, 3 * mesh->num_faces, "SCALAR", NULL, NULL, 0);
        json_t *draco = json_object(), *extensions = json_object();
        set(&g, draco, "bufferView", integer(view));
        set(&g, draco, "attributes", draco_attributes);
        set(&g, extensions, DRACO_EXTENSION, draco);
        json_t *primitive = json_object();
        set(&g, primitive, "attributes", attributes);
        set(&g, primitive, "indices", integer(indices));
        set(&g, primitive, "material", json_integer(0));
        set(&g, primitive, "mode", json_integer(GL_TRIANGLES));
        set(&g, primitive, "extensions", extensions);
        add_material(&g, mesh);
        add_scene(&g, mesh_with(&g, primitive));
        json_t *used = json_array(), *required = json_array();
        append(&g, used, json_string(DRACO_EXTENSION));
        append(&g, required, json_string(DRACO_EXTENSION));
        set(&g, g.root, "extensionsUsed", used);
        set(&g, g.root, "extensionsRequired", required);
        status = glb_write(&g, path);
    }
    ins_io_buffer_free(&bits);
    glb_free(&g);
    return status;
}

ins_io_status ins_io_vat_layout_make(ins_io_vat_layout *out, size_t num_vertices, int num_frames)
{
    INS_IO_ASSERT(out && num_vertices >= 1 && num_frames >= 1);
    memset(out, 0, sizeof *out);
    size_t width = num_vertices < INS_IO_VAT_MAX_WIDTH ? num_vertices : INS_IO_VAT_MAX_WIDTH;
    size_t rows = (num_vertices + width - 1) / width;
    if (rows * (size_t)num_frames > INS_IO_VAT_MAX_HEIGHT) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                           "a vertex-animation texture of %zu vertices and %d frames needs %zu rows, "
                           "more than the %d a GPU takes: export at most %zu frames",
                           num_vertices, num_frames, rows * (size_t)num_frames,
                           INS_IO_VAT_MAX_HEIGHT, INS_IO_VAT_MAX_HEIGHT / rows);
    }
    out->width = (int)width;
    out->rows_per_frame = (int)rows;
    out->height = (int)rows * num_frames;
    return INS_IO_STATUS_OK;
}

ins_io_status ins_io_vat_glb_write(const char *path, const ins_io_glb_mesh *mesh, int num_frames,
                                   float fps, const char *positions_exr, const char *normals_exr)
{
    INS_IO_ASSERT(path && mesh && positions_exr && normals_exr);
    ins_io_status status = check_mesh(mesh, path);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    if (num_frames < 1 || !(fps > 0) || !isfinite(fps)) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                           "%s: a vertex animation needs frames >= 1 and fps > 0 (got %d, %g)",
                           path, num_frames, (double)fps);
    }
    ins_io_vat_layout layout;
    if ((status = ins_io_vat_layout_make(&layout, mesh->num_vertices, num_frames)) != INS_IO_STATUS_OK) {
        char why[512];
        snprintf(why, sizeof why, "%s", ins_io_last_error());
        return ins_io_fail(status, "%s: %s", path, why);
    }
    json_t *positions = json_string(positions_exr), *normals = json_string(normals_exr);
    if (!positions || !normals || !positions_exr[0] || !normals_exr[0]) {
        json_decref(positions);
        json_decref(normals);
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                           "%s: the EXR file names must be non-empty UTF-8", path);
    }
    json_t *vat = json_pack("{s:o,s:o,s:i,s:f,s:i,s:i,s:i,s:i}", "positions", positions, "normals",
                            normals, "frames", num_frames, "fps", (double)fps, "uv_set",
                            mesh->uvs ? 1 : 0, "width", layout.width, "rows_per_frame",
                            layout.rows_per_frame, "height", layout.height);
    json_t *extras = vat ? json_pack("{s:o}", "ins_vat", vat) : NULL;
    size_t nv = mesh->num_vertices;
    float *uv1 = malloc(nv * 2 * sizeof(float));
    if (!extras || !uv1) {
        json_decref(extras);
        free(uv1);
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", path);
    }
    for (size_t v = 0; v < nv; v++) {
        uv1[2 * v] = (float)(((double)(v % (size_t)layout.width) + 0.5) / layout.width);
        uv1[2 * v + 1] = (float)(((double)(v / (size_t)layout.width) + 0.5) / layout.height);
    }
    status = write_static(path, mesh, uv1, extras);
    free(uv1);
    return status;
}

/* ------------------------------------------------------------- animation */

struct ins_io_anim_glb {
    char *path;
    ins_io_glb_mesh mesh;   /* copies of the canonical arrays (normals always set) */
    float *base_normals;
    int num_frames, frames_added;
    float fps;
    int linear;
    FILE *frames;              /* the deltas, [frame][position, normal][V,3]; unlinked */
    float *scratch;            /* [2,V,3]: a frame's deltas */
    float *normal_scratch;     /* [V,3]: a frame's computed normals */
    float (*bounds)[6];        /* [frames] min xyz, max xyz of the position deltas */
    ins_io_status failed;      /* sticky: OK until something fails */
    char failure[512];
};

static void *copy_of(const void *src, size_t size)
{
    if (!src) {
        return NULL;
    }
    void *p = malloc(size ? size : 1);
    if (p) {
        memcpy(p, src, size);
    }
    return p;
}

void ins_io_anim_glb_abort(ins_io_anim_glb *w)
{
    if (!w) {
        return;
    }
    if (w->frames) {
        fclose(w->frames);
    }
    free(w->path);
    free((void *)w->mesh.positions);
    free((void *)w->mesh.uvs);
    free((void *)w->mesh.colors);
    free((void *)w->mesh.faces);
    free((void *)w->mesh.texture_png);
    free((void *)w->mesh.texture_uri);
    free(w->base_normals);
    free(w->scratch);
    free(w->normal_scratch);
    free(w->bounds);
    free(w);
}

ins_io_status ins_io_anim_glb_open(ins_io_anim_glb **out, const char *path,
                                   const ins_io_glb_mesh *canonical, int num_frames,
                                   const ins_io_anim_glb_options *options)
{
    INS_IO_ASSERT(out && path && canonical);
    *out = NULL;
    ins_io_status status = check_mesh(canonical, path);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    float fps = options && options->fps != 0 ? options->fps : 30.0f;
    if (num_frames < 1 || !(fps > 0) || !isfinite(fps)) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                           "%s: an animation needs frames >= 1 and fps > 0 (got %d, %g)", path,
                           num_frames, (double)fps);
    }
    /* The one-hot weights are written a row at a time from a COPY_CHUNK buffer. */
    if ((size_t)num_frames > COPY_CHUNK / sizeof(float)) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: %d frames are too many for one .glb",
                           path, num_frames);
    }
    ins_io_anim_glb *w = calloc(1, sizeof *w);
    if (!w) {
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", path);
    }
    size_t nv = canonical->num_vertices, nf = canonical->num_faces;
    w->path = copy_of(path, strlen(path) + 1);
    w->mesh = *canonical;
    w->mesh.positions = copy_of(canonical->positions, nv * 3 * sizeof(float));
    w->mesh.normals = NULL;
    w->mesh.uvs = copy_of(canonical->uvs, nv * 2 * sizeof(float));
    w->mesh.colors = copy_of(canonical->colors, nv * 3 * sizeof(float));
    w->mesh.faces = copy_of(canonical->faces, nf * 3 * sizeof(uint32_t));
    w->mesh.texture_png = copy_of(canonical->texture_png, canonical->texture_png_size);
    w->mesh.texture_uri = canonical->texture_uri
                              ? copy_of(canonical->texture_uri, strlen(canonical->texture_uri) + 1)
                              : NULL;
    w->base_normals = malloc(nv * 3 * sizeof(float));
    w->scratch = malloc(nv * 6 * sizeof(float));
    w->normal_scratch = malloc(nv * 3 * sizeof(float));
    w->bounds = malloc((size_t)num_frames * sizeof *w->bounds);
    w->num_frames = num_frames;
    w->fps = fps;
    w->linear = options && options->linear;
    if (!w->path || !w->mesh.positions || (canonical->uvs && !w->mesh.uvs) ||
        (canonical->colors && !w->mesh.colors) || !w->mesh.faces ||
        (canonical->texture_png && !w->mesh.texture_png) ||
        (canonical->texture_uri && !w->mesh.texture_uri) || !w->base_normals || !w->scratch ||
        !w->normal_scratch || !w->bounds) {
        ins_io_anim_glb_abort(w);
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", path);
    }
    if (canonical->normals) {
        normalise_copy(w->base_normals, canonical->normals, nv);
    } else {
        vertex_normals(w->base_normals, w->mesh.positions, nv, w->mesh.faces, nf);
    }
    w->mesh.normals = w->base_normals;

    /* The frames' file sits beside the output (same file system, no size limit of a
     * small /tmp) and is unlinked at once: a crash leaves nothing behind. */
    size_t len = strlen(path);
    char *temp = malloc(len + sizeof ".frames.XXXXXX");
    if (!temp) {
        ins_io_anim_glb_abort(w);
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", path);
    }
    memcpy(temp, path, len);
    memcpy(temp + len, ".frames.XXXXXX", sizeof ".frames.XXXXXX");
    int fd = mkstemp(temp);
    int err = errno;
    if (fd >= 0) {
        unlink(temp);
        w->frames = fdopen(fd, "w+b");
        err = errno;
        if (!w->frames) {
            close(fd);
        }
    }
    free(temp);
    if (!w->frames) {
        ins_io_anim_glb_abort(w);
        return ins_io_fail(INS_IO_STATUS_IO_ERROR, "%s: cannot create a temporary file beside it: %s",
                           path, strerror(err));
    }
    *out = w;
    return INS_IO_STATUS_OK;
}

static ins_io_status anim_fail(ins_io_anim_glb *w, ins_io_status status)
{
    w->failed = status;
    snprintf(w->failure, sizeof w->failure, "%s", ins_io_last_error());
    return status;
}

ins_io_status ins_io_anim_glb_add_frame(ins_io_anim_glb *w, const float *positions,
                                        const float *normals)
{
    INS_IO_ASSERT(w && positions);
    if (w->failed != INS_IO_STATUS_OK) {
        return ins_io_fail(w->failed, "%s", w->failure);
    }
    size_t nv = w->mesh.num_vertices, bad;
    int frame = w->frames_added;
    if (frame >= w->num_frames) {
        ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: more than the %d frames announced", w->path,
                    w->num_frames);
        return anim_fail(w, INS_IO_STATUS_BAD_INPUT);
    }
    if (!finite_all(positions, 3 * nv, &bad)) {
        ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: frame %d: position of vertex %zu is not finite",
                    w->path, frame, bad / 3);
        return anim_fail(w, INS_IO_STATUS_BAD_INPUT);
    }
    if (normals && !finite_all(normals, 3 * nv, &bad)) {
        ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: frame %d: normal of vertex %zu is not finite",
                    w->path, frame, bad / 3);
        return anim_fail(w, INS_IO_STATUS_BAD_INPUT);
    }
    if (normals) {
        /* Renormalised, so base + delta is a unit normal as the base is. */
        for (size_t v = 0; v < nv; v++) {
            const float *n = normals + 3 * v;
            if (n[0] == 0 && n[1] == 0 && n[2] == 0) {
                ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: frame %d: normal of vertex %zu is zero",
                            w->path, frame, v);
                return anim_fail(w, INS_IO_STATUS_BAD_INPUT);
            }
        }
        normalise_copy(w->normal_scratch, normals, nv);
    } else {
        vertex_normals(w->normal_scratch, positions, nv, w->mesh.faces, w->mesh.num_faces);
    }
    const float *frame_normals = w->normal_scratch;

    float *dp = w->scratch, *dn = w->scratch + 3 * nv;
    float *b = w->bounds[frame];
    b[0] = b[1] = b[2] = INFINITY;
    b[3] = b[4] = b[5] = -INFINITY;
    for (size_t i = 0; i < 3 * nv; i++) {
        dp[i] = positions[i] - w->mesh.positions[i];
        dn[i] = frame_normals[i] - w->base_normals[i];
        int c = (int)(i % 3);
        b[c] = fminf(b[c], dp[i]);
        b[3 + c] = fmaxf(b[3 + c], dp[i]);
    }
    for (size_t i = 0; i < 3 * nv; i++) {
        if (!isfinite(dp[i])) { /* finite inputs whose difference overflows */
            ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: frame %d: vertex %zu moves too far",
                        w->path, frame, i / 3);
            return anim_fail(w, INS_IO_STATUS_BAD_INPUT);
        }
    }
    if (fwrite(w->scratch, sizeof(float), 6 * nv, w->frames) != 6 * nv) {
        ins_io_fail(INS_IO_STATUS_IO_ERROR, "%s: writing frame %d failed: %s", w->path, frame,
                    strerror(errno));
        return anim_fail(w, INS_IO_STATUS_IO_ERROR);
    }
    w->frames_added++;
    return INS_IO_STATUS_OK;
}

ins_io_status ins_io_anim_glb_commit(ins_io_anim_glb *w)
{
    INS_IO_ASSERT(w);
    ins_io_status status = w->failed;
    if (status != INS_IO_STATUS_OK) {
        ins_io_fail(status, "%s", w->failure);
        ins_io_anim_glb_abort(w);
        return status;
    }
    if (w->frames_added != w->num_frames) {
        status = ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: only %d of the %d frames announced",
                             w->path, w->frames_added, w->num_frames);
        ins_io_anim_glb_abort(w);
        return status;
    }
    const ins_io_glb_mesh *m = &w->mesh;
    size_t nv = m->num_vertices, nt = (size_t)w->num_frames;
    glb g;
    glb_init(&g);
    prepared p;
    float *times = glb_own(&g, malloc((nt + 1) * sizeof(float)));
    status = times ? prepare(&g, m, &p, w->path)
                   : ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", w->path);
    if (status == INS_IO_STATUS_OK) {
        json_t *primitive = add_primitive(&g, &p, nv, 3 * m->num_faces, NULL);
        /* The targets: one piece (the frames' file), two views per frame in it. */
        size_t frame_bytes = nv * 3 * sizeof(float);
        size_t base = glb_piece(&g, (piece){.kind = PIECE_FILE,
                                            .file = w->frames,
                                            .size = 2 * frame_bytes * nt});
        json_t *targets = json_array(), *weights = json_array(), *names = json_array();
        for (size_t k = 0; k < nt; k++) {
            size_t at = base + 2 * frame_bytes * k;
            size_t pv = glb_view(&g, at, frame_bytes, GL_ARRAY_BUFFER);
            size_t nvw = glb_view(&g, at + frame_bytes, frame_bytes, GL_ARRAY_BUFFER);
            const float *b = w->bounds[k];
            json_t *target = json_object();
            set(&g, target, "POSITION",
                integer(glb_accessor(&g, (long)pv, GL_FLOAT, nv, "VEC3", b, b + 3, 3)));
            set(&g, target, "NORMAL",
                integer(glb_accessor(&g, (long)nvw, GL_FLOAT, nv, "VEC3", NULL, NULL, 3)));
            append(&g, targets, target);
            /* Frame 0 by default: a viewer that does not play shows a pose of the motion,
             * not the canonical one, which never occurs in it. */
            append(&g, weights, json_real(k == 0 ? 1.0 : 0.0));
            char name[32];
            snprintf(name, sizeof name, "frame_%06zu", k);
            append(&g, names, json_string(name));
        }
        set(&g, primitive, "targets", targets);
        json_t *mesh = mesh_with(&g, primitive);
        set(&g, mesh, "weights", weights);
        json_t *extras = json_object();
        set(&g, extras, "targetNames", names); /* the convention three.js and Blender read */
        set(&g, mesh, "extras", extras);
        add_material(&g, m);
        add_scene(&g, mesh);

        /* Keys at k / fps and a closing key at frames / fps holding the last frame: players
         * take a clip's length from its last key, so without it a loop would last
         * (frames - 1) / fps and show the last frame for no time (DESIGN.md). */
        for (size_t k = 0; k <= nt; k++) {
            times[k] = (float)((double)k / w->fps);
        }
        size_t input = glb_float_accessor(&g, times, nt + 1, 1, "SCALAR", 1, 0);
        size_t weights_size = (nt + 1) * nt * sizeof(float);
        size_t wo = glb_piece(&g, (piece){.kind = PIECE_ONE_HOT, .size = weights_size,
                                          .frames = w->num_frames});
        size_t output = glb_accessor(&g, (long)glb_view(&g, wo, weights_size, 0), GL_FLOAT,
                                     (nt + 1) * nt, "SCALAR", NULL, NULL, 0);
        json_t *animation = json_pack(
            "{s:s,s:[{s:i,s:{s:i,s:s}}],s:[{s:I,s:s,s:I}]}", "name", "ins", "channels",
            "sampler", 0, "target", "node", 0, "path", "weights", "samplers", "input",
            (json_int_t)input, "interpolation", w->linear ? "LINEAR" : "STEP", "output",
            (json_int_t)output);
        json_t *animations = json_array();
        append(&g, animations, animation);
        set(&g, g.root, "animations", animations);
        status = glb_write(&g, w->path);
    }
    glb_free(&g);
    ins_io_anim_glb_abort(w);
    return status;
}

/* ------------------------------------------------------------ skinned rig */

/* A float [count, c] accessor over bytes [offset, offset + count c 4) of an existing piece,
 * with its own view; min/max from `data` (the piece's memory there) when asked. */
static size_t piece_accessor(glb *g, size_t offset, const float *data, size_t count, int c,
                             const char *type, int with_min_max, int target)
{
    size_t view = glb_view(g, offset, count * c * sizeof(float), target);
    float min[4], max[4];
    for (int k = 0; k < c; k++) {
        min[k] = INFINITY, max[k] = -INFINITY;
    }
    for (size_t i = 0; with_min_max && i < count; i++) {
        for (int k = 0; k < c; k++) {
            min[k] = fminf(min[k], data[c * i + k]), max[k] = fmaxf(max[k], data[c * i + k]);
        }
    }
    return glb_accessor(g, (long)view, GL_FLOAT, count, type, with_min_max ? min : NULL,
                        with_min_max ? max : NULL, c);
}

static ins_io_status check_rig(const ins_io_rig_glb *r, const char *path)
{
    ins_io_status status = check_mesh(&r->mesh, path);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    int J = r->num_joints;
    size_t nv = r->mesh.num_vertices, bad;
    if (J < 1 || J > INS_IO_RIG_MAX_JOINTS) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: %d joints (1 to %d)", path, J,
                           INS_IO_RIG_MAX_JOINTS);
    }
    INS_IO_ASSERT(r->joints && r->weights && r->parents && r->rest_joints);
    for (int j = 0; j < J; j++) {
        if (r->parents[j] >= j || r->parents[j] < -1) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: joint %d has parent %d (must precede it)",
                               path, j, r->parents[j]);
        }
    }
    if (!finite_all(r->rest_joints, 3 * (size_t)J, &bad)) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: rest joint %zu is not finite", path, bad / 3);
    }
    for (size_t v = 0; v < nv; v++) {
        double sum = 0;
        for (int k = 0; k < 4; k++) {
            float w = r->weights[4 * v + k];
            if (!(w >= 0) || !isfinite(w) || r->joints[4 * v + k] >= J) {
                return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                                   "%s: vertex %zu has skin weight %g on joint %d of %d", path, v,
                                   (double)w, r->joints[4 * v + k], J);
            }
            sum += w;
        }
        if (fabs(sum - 1) > 1e-3) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: the skin weights of vertex %zu sum to %g",
                               path, v, sum);
        }
    }
    if (r->num_targets < 0 || r->num_frames < 0 || (r->num_frames > 0 && !(r->fps > 0 && isfinite(r->fps)))) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: %d targets, %d frames at %g fps", path,
                           r->num_targets, r->num_frames, (double)r->fps);
    }
    size_t K = (size_t)r->num_targets, F = (size_t)r->num_frames;
    INS_IO_ASSERT(K == 0 || r->target_positions);
    if (K && !finite_all(r->target_positions, K * nv * 3, &bad)) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: target %zu is not finite", path, bad / (3 * nv));
    }
    if (F) {
        INS_IO_ASSERT(r->rotations && r->translations && r->animate_translation);
        INS_IO_ASSERT(K == 0 || r->target_weights);
        if (!finite_all(r->translations, F * J * 3, &bad) ||
            (K && !finite_all(r->target_weights, F * K, &bad))) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: a translation or target weight is not finite", path);
        }
        for (size_t i = 0; i < F * J; i++) {
            const float *q = r->rotations + 4 * i;
            double n = (double)q[0] * q[0] + (double)q[1] * q[1] + (double)q[2] * q[2] + (double)q[3] * q[3];
            if (!isfinite(n) || fabs(n - 1) > 1e-3) {
                return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                                   "%s: frame %zu: the rotation of joint %zu is not a unit quaternion",
                                   path, i / J, i % J);
            }
        }
    }
    return INS_IO_STATUS_OK;
}

/* The skin (0): joints are nodes 1 .. J, inverse bind matrices translations by -rest. */
static json_t *add_skin(glb *g, const ins_io_rig_glb *r)
{
    int J = r->num_joints;
    float *ibm = glb_own(g, calloc(16 * (size_t)J, sizeof(float)));
    if (!ibm) {
        return NULL;
    }
    json_t *joints = json_array(), *nodes = json_object_get(g->root, "nodes");
    json_t *scene_nodes = json_object_get(json_array_get(json_object_get(g->root, "scenes"), 0), "nodes");
    int roots = 0, root = 0;
    for (int j = 0; j < J; j++) {
        float *m = ibm + 16 * j; /* column-major */
        m[0] = m[5] = m[10] = m[15] = 1;
        const float *p = r->rest_joints + 3 * j;
        for (int a = 0; a < 3; a++) {
            m[12 + a] = -p[a];
        }
        json_t *node = json_object();
        char name[32];
        snprintf(name, sizeof name, "joint_%d", j);
        const char *n = r->joint_names && r->joint_names[j] ? r->joint_names[j] : name;
        json_t *ns = json_string(n);
        set(g, node, "name", ns ? ns : json_string(name));
        int par = r->parents[j];
        float t[3];
        for (int a = 0; a < 3; a++) {
            t[a] = p[a] - (par >= 0 ? r->rest_joints[3 * par + a] : 0.0f);
        }
        if (t[0] != 0 || t[1] != 0 || t[2] != 0) {
            set(g, node, "translation", float_array(t, 3));
        }
        append(g, nodes, node);
        append(g, joints, json_integer(1 + j));
        if (par < 0) {
            append(g, scene_nodes, json_integer(1 + j));
            roots++, root = j;
        } else {
            json_t *parent = json_array_get(nodes, 1 + par), *children = json_object_get(parent, "children");
            if (!children) {
                children = json_array();
                set(g, parent, "children", children);
            }
            append(g, children, json_integer(1 + j));
        }
    }
    size_t size = 16 * (size_t)J * sizeof(float);
    size_t view = glb_view(g, glb_memory(g, ibm, size), size, 0);
    json_t *skin = json_object();
    set(g, skin, "inverseBindMatrices", integer(glb_accessor(g, (long)view, GL_FLOAT, J, "MAT4", NULL, NULL, 0)));
    set(g, skin, "joints", joints);
    if (roots == 1) {
        set(g, skin, "skeleton", json_integer(1 + root));
    }
    set(g, skin, "name", json_string("ins"));
    json_t *skins = json_array();
    append(g, skins, skin);
    set(g, g->root, "skins", skins);
    return skin;
}

/* One channel of the animation: sampler over `input` with `output`, driving node.path. */
static void add_channel(glb *g, json_t *channels, json_t *samplers, size_t input, size_t output, int node,
                        const char *path)
{
    json_t *sampler = json_pack("{s:I,s:s,s:I}", "input", (json_int_t)input, "interpolation", "LINEAR",
                                "output", (json_int_t)output);
    append(g, samplers, sampler);
    json_t *channel = json_pack("{s:I,s:{s:i,s:s}}", "sampler", (json_int_t)(json_array_size(samplers) - 1),
                                "target", "node", node, "path", path);
    append(g, channels, channel);
}

/* The animation: keys 0 .. F - 1 and a closing key F repeating the last frame. */
static ins_io_status add_rig_animation(glb *g, const ins_io_rig_glb *r, const char *path)
{
    size_t F = (size_t)r->num_frames, J = (size_t)r->num_joints, K = (size_t)r->num_targets, nk = F + 1;
    size_t nt = 0;
    for (size_t j = 0; j < J; j++) {
        nt += r->animate_translation[j] != 0;
    }
    float *times = glb_own(g, malloc(nk * sizeof(float)));
    float *rot = glb_own(g, malloc(J * nk * 4 * sizeof(float)));      /* [J, F + 1, 4] */
    float *tra = glb_own(g, malloc((nt ? nt : 1) * nk * 3 * sizeof(float))); /* [nt, F + 1, 3] */
    float *tw = K ? glb_own(g, malloc(nk * K * sizeof(float))) : NULL; /* [F + 1, K] */
    if (!times || !rot || !tra || (K && !tw)) {
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", path);
    }
    for (size_t k = 0; k < nk; k++) {
        size_t f = k < F ? k : F - 1;
        times[k] = (float)((double)k / r->fps);
        for (size_t j = 0, ti = 0; j < J; j++) {
            const float *q = r->rotations + 4 * (f * J + j);
            double n = sqrt((double)q[0] * q[0] + (double)q[1] * q[1] + (double)q[2] * q[2] + (double)q[3] * q[3]);
            for (int a = 0; a < 4; a++) {
                rot[4 * (j * nk + k) + a] = (float)(q[a] / n);
            }
            if (r->animate_translation[j]) {
                memcpy(tra + 3 * (ti * nk + k), r->translations + 3 * (f * J + j), 3 * sizeof(float));
                ti++;
            }
        }
        if (K) {
            memcpy(tw + k * K, r->target_weights + f * K, K * sizeof(float));
        }
    }
    size_t input = glb_float_accessor(g, times, nk, 1, "SCALAR", 1, 0);
    json_t *channels = json_array(), *samplers = json_array();
    size_t rot_at = glb_memory(g, rot, J * nk * 4 * sizeof(float));
    size_t tra_at = nt ? glb_memory(g, tra, nt * nk * 3 * sizeof(float)) : 0;
    for (size_t j = 0, ti = 0; j < J; j++) {
        if (r->animate_translation[j]) {
            size_t out = piece_accessor(g, tra_at + ti * nk * 3 * sizeof(float), NULL, nk, 3, "VEC3", 0, 0);
            add_channel(g, channels, samplers, input, out, (int)(1 + j), "translation");
            ti++;
        }
        size_t out = piece_accessor(g, rot_at + j * nk * 4 * sizeof(float), NULL, nk, 4, "VEC4", 0, 0);
        add_channel(g, channels, samplers, input, out, (int)(1 + j), "rotation");
    }
    if (K) {
        size_t out = piece_accessor(g, glb_memory(g, tw, nk * K * sizeof(float)), NULL, nk * K, 1, "SCALAR", 0, 0);
        add_channel(g, channels, samplers, input, out, 0, "weights");
    }
    json_t *animation = json_object();
    set(g, animation, "name", json_string("ins"));
    set(g, animation, "channels", channels);
    set(g, animation, "samplers", samplers);
    json_t *animations = json_array();
    append(g, animations, animation);
    set(g, g->root, "animations", animations);
    return INS_IO_STATUS_OK;
}

ins_io_status ins_io_rig_glb_write(const char *path, const ins_io_rig_glb *r)
{
    INS_IO_ASSERT(path && r);
    ins_io_status status = check_rig(r, path);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    json_t *extras = NULL;
    if (r->extras_json) {
        extras = json_loads(r->extras_json, 0, NULL);
        if (!json_is_object(extras)) {
            json_decref(extras);
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: the extras are not a JSON object", path);
        }
    }
    const ins_io_glb_mesh *m = &r->mesh;
    size_t nv = m->num_vertices, K = (size_t)r->num_targets;
    glb g;
    glb_init(&g);
    prepared p;
    status = prepare(&g, m, &p, path);
    if (status == INS_IO_STATUS_OK) {
        json_t *primitive = add_primitive(&g, &p, nv, 3 * m->num_faces, NULL);
        json_t *attributes = json_object_get(primitive, "attributes");
        size_t jsize = nv * 4;
        size_t jv = glb_view(&g, glb_memory(&g, r->joints, jsize), jsize, GL_ARRAY_BUFFER);
        set(&g, attributes, "JOINTS_0", integer(glb_accessor(&g, (long)jv, 5121 /* UNSIGNED_BYTE */, nv, "VEC4", NULL, NULL, 0)));
        set(&g, attributes, "WEIGHTS_0", integer(glb_float_accessor(&g, r->weights, nv, 4, "VEC4", 0, GL_ARRAY_BUFFER)));
        if (!extras) {
            extras = json_object();
        }
        if (K) {
            size_t tsize = nv * 3 * sizeof(float);
            size_t base = glb_memory(&g, r->target_positions, K * tsize);
            json_t *targets = json_array(), *weights = json_array(), *names = json_array();
            for (size_t k = 0; k < K; k++) {
                json_t *target = json_object();
                set(&g, target, "POSITION", integer(piece_accessor(&g, base + k * tsize, r->target_positions + k * nv * 3,
                                                                   nv, 3, "VEC3", 1, GL_ARRAY_BUFFER)));
                append(&g, targets, target);
                append(&g, weights, json_real(0.0));
                char name[32];
                snprintf(name, sizeof name, "corrective_%02zu", k);
                json_t *ns = r->target_names && r->target_names[k] ? json_string(r->target_names[k]) : NULL;
                append(&g, names, ns ? ns : json_string(name));
            }
            set(&g, primitive, "targets", targets);
            set(&g, extras, "targetNames", names);
            json_t *mesh = mesh_with(&g, primitive);
            set(&g, mesh, "weights", weights);
            set(&g, mesh, "extras", extras);
            add_material(&g, m);
            add_scene(&g, mesh);
        } else {
            json_t *mesh = mesh_with(&g, primitive);
            set(&g, mesh, "extras", extras);
            add_material(&g, m);
            add_scene(&g, mesh);
        }
        extras = NULL;
        json_t *node = json_array_get(json_object_get(g.root, "nodes"), 0);
        set(&g, node, "name", json_string("ins_mesh"));
        set(&g, node, "skin", json_integer(0));
        if (!add_skin(&g, r)) {
            status = ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", path);
        }
        if (status == INS_IO_STATUS_OK && r->num_frames > 0) {
            status = add_rig_animation(&g, r, path);
        }
        if (status == INS_IO_STATUS_OK) {
            status = glb_write(&g, path);
        }
    }
    json_decref(extras);
    glb_free(&g);
    return status;
}
