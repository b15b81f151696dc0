// Reading the first mesh of a glTF 2.0 file with TinyGLTF, as a static textured mesh:
// positions, normals, TEXCOORD_0, triangles, and the base-colour image's encoded bytes
// as stored (not decoded). The mesh is placed in scene space (glTF: metres, +Y up), as a
// viewer shows it: by the world transform of the default scene's node that shows it
// (normals by its inverse transpose, triangles turned over by a mirroring one), or, for a
// skinned node, by its skin at the joints' node transforms as stored (see place_mesh).
// Debian's TinyGLTF is built without Draco and refuses the accessors of
// KHR_draco_mesh_compression (they have no buffer view), so a .glb that requires it is read
// here by hand (GLB container, JSON by jansson) and its bitstreams decoded with io's Draco
// codec. Linking: see gltf_probe.cpp (ins::gltf before ins::draco; check_linkage()).
//
// Errors inside throw read_error after ins_io_fail has recorded the message; the
// extern "C" functions catch it (and everything else) at the boundary.
#include "gltf_common.h"

#include <jansson.h>

#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <string>
#include <vector>

namespace {

struct read_error {
    ins_io_status status;
};

[[noreturn]] __attribute__((format(printf, 2, 3))) void fail(ins_io_status status, const char *format, ...)
{
    char message[400];
    va_list args;
    va_start(args, format);
    std::vsnprintf(message, sizeof message, format, args);
    va_end(args);
    throw read_error{ins_io_fail(status, "%s", message)};
}

// Keeps every image's bytes as stored (PNG, JPEG, ...), undecoded.
bool keep_image_bytes(tinygltf::Image *image, const int index, std::string *err, std::string *, int,
                      int, const unsigned char *bytes, int size, void *model)
{
    if (!ins_gltf::image_view_fits(image, model, index, err)) return false;
    if (size > 0) image->image.assign(bytes, bytes + size);
    image->as_is = true;
    return true;
}

// ------------------------------------------------------------ scene placement

using ins_gltf::affine;

// Where mesh 0 is in the scene: the node that shows it (-1: none, read as stored), its
// world transform, and its skin (-1: none).
struct placement {
    int node = -1;
    int skin = -1;
    affine world = ins_gltf::identity();
    std::vector<affine> joint_world; // [skin joints] each joint node's world transform
};

bool is_identity(const affine &a)
{
    affine i = ins_gltf::identity();
    return std::memcmp(a.m, i.m, sizeof a.m) == 0;
}

// The node of the default scene that shows mesh 0. A mesh that no node in the scene shows
// is read as stored; one shown by several nodes must be shown at one place by one skin (a
// frame is one body, and which copy it is cannot be told).
placement place_mesh(const tinygltf::Model &model, const char *path)
{
    ins_gltf::node_tree tree;
    ins_io_status st = ins_gltf::read_node_tree(&tree, model, path);
    if (st != INS_IO_STATUS_OK) throw read_error{st};
    placement p;
    for (int v : ins_gltf::default_scene_nodes(tree, model)) {
        const tinygltf::Node &node = model.nodes[(size_t)v];
        if (node.mesh != 0) continue;
        if (node.skin >= 0 && (size_t)node.skin >= model.skins.size())
            fail(INS_IO_STATUS_BAD_FILE, "%s: node %d refers to skin %d of %zu", path, v, node.skin,
                 model.skins.size());
        affine w = tree.world(v);
        if (p.node < 0) {
            p.node = v, p.skin = node.skin, p.world = w;
        } else if (node.skin != p.skin || (p.skin < 0 && std::memcmp(w.m, p.world.m, sizeof w.m) != 0)) {
            fail(INS_IO_STATUS_UNSUPPORTED,
                 "%s: the first mesh is shown by nodes %d and %d at different places; a frame is one "
                 "mesh: keep one node", path, p.node, v);
        }
    }
    if (p.skin >= 0) {
        // glTF ignores a skinned node's own transform: the joints place the mesh.
        p.world = ins_gltf::identity();
        p.joint_world.clear();
        const tinygltf::Skin &skin = model.skins[(size_t)p.skin];
        if (skin.joints.empty()) fail(INS_IO_STATUS_BAD_FILE, "%s: skin %d has no joints", path, p.skin);
        for (int j : skin.joints) {
            if (j < 0 || (size_t)j >= model.nodes.size())
                fail(INS_IO_STATUS_BAD_FILE, "%s: skin %d has joint node %d of %zu", path, p.skin, j,
                     model.nodes.size());
            p.joint_world.push_back(tree.world(j));
        }
    }
    return p;
}

double det3(const double *m) // the linear part of a 3x4
{
    return m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
           m[2] * (m[4] * m[9] - m[5] * m[8]);
}

// n' = normalise(A^-T n) for A the linear part of m, through A's cofactor matrix
// (det(A) A^-T), so that the sign of det(A) keeps it pointing outward. Left unchanged
// when it vanishes (a singular blend of joints).
void transform_normal(const double *m, float *n)
{
    double c[9] = {m[5] * m[10] - m[6] * m[9], m[6] * m[8] - m[4] * m[10], m[4] * m[9] - m[5] * m[8],
                   m[2] * m[9] - m[1] * m[10], m[0] * m[10] - m[2] * m[8], m[1] * m[8] - m[0] * m[9],
                   m[1] * m[6] - m[2] * m[5], m[2] * m[4] - m[0] * m[6], m[0] * m[5] - m[1] * m[4]};
    double sign = det3(m) < 0 ? -1 : 1, r[3];
    for (int i = 0; i < 3; i++) r[i] = sign * (c[3 * i] * n[0] + c[3 * i + 1] * n[1] + c[3 * i + 2] * n[2]);
    double len = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    if (!(len > 0) || !std::isfinite(len)) return;
    for (int i = 0; i < 3; i++) n[i] = (float)(r[i] / len);
}

void transform_point(const double *m, float *p)
{
    double x = p[0], y = p[1], z = p[2];
    for (int i = 0; i < 3; i++) p[i] = (float)(m[4 * i] * x + m[4 * i + 1] * y + m[4 * i + 2] * z + m[4 * i + 3]);
}

// Positions and normals [V,3] by the node's world transform; a mirroring one (det < 0)
// turns the triangles over, as glTF says, so that they keep facing outward.
void place_rigid(const placement &p, std::vector<float> &positions, std::vector<float> &normals,
                 std::vector<uint32_t> &faces, const char *path)
{
    if (is_identity(p.world)) return; // the project's own files: exact round trips
    double d = det3(p.world.m);
    if (!(std::fabs(d) > 0))
        fail(INS_IO_STATUS_BAD_FILE, "%s: node %d's world transform is singular (a zero scale)", path, p.node);
    for (size_t i = 0; i < positions.size(); i += 3) transform_point(p.world.m, &positions[i]);
    for (size_t i = 0; i < normals.size(); i += 3) transform_normal(p.world.m, &normals[i]);
    if (d < 0)
        for (size_t f = 0; f < faces.size(); f += 3) std::swap(faces[f + 1], faces[f + 2]);
}

// ---------------------------------------------------------------- Draco .glb by hand

uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

struct json_ref {
    json_t *p;
    ~json_ref() { json_decref(p); }
};

struct buffer_ref {
    ins_io_buffer b{};
    ~buffer_ref() { ins_io_buffer_free(&b); }
};

// The nodes, scenes and default scene of a glTF's JSON, as tinygltf would read them, for
// place_mesh (a Draco .glb is not read by tinygltf). A value of the wrong type becomes a
// non-finite number or a bad index, which read_node_tree refuses.
void json_nodes(tinygltf::Model *m, json_t *g)
{
    auto numbers = [](json_t *a, std::vector<double> *out) {
        for (size_t i = 0; i < json_array_size(a); i++) {
            json_t *v = json_array_get(a, i);
            out->push_back(json_is_number(v) ? json_number_value(v) : NAN);
        }
    };
    auto indices = [](json_t *a, std::vector<int> *out) {
        for (size_t i = 0; i < json_array_size(a); i++) {
            json_t *v = json_array_get(a, i);
            json_int_t k = json_is_integer(v) ? json_integer_value(v) : -1;
            out->push_back(k >= 0 && k <= INT32_MAX ? (int)k : -1);
        }
    };
    auto index = [](json_t *v) {
        json_int_t k = json_is_integer(v) ? json_integer_value(v) : -1;
        return k >= 0 && k <= INT32_MAX ? (int)k : -1;
    };
    json_t *nodes = json_object_get(g, "nodes");
    for (size_t i = 0; i < json_array_size(nodes); i++) {
        json_t *n = json_array_get(nodes, i);
        tinygltf::Node node;
        indices(json_object_get(n, "children"), &node.children);
        numbers(json_object_get(n, "matrix"), &node.matrix);
        numbers(json_object_get(n, "translation"), &node.translation);
        numbers(json_object_get(n, "rotation"), &node.rotation);
        numbers(json_object_get(n, "scale"), &node.scale);
        node.mesh = index(json_object_get(n, "mesh"));
        node.skin = index(json_object_get(n, "skin"));
        m->nodes.push_back(node);
    }
    json_t *scenes = json_object_get(g, "scenes");
    for (size_t i = 0; i < json_array_size(scenes); i++) {
        tinygltf::Scene scene;
        indices(json_object_get(json_array_get(scenes, i), "nodes"), &scene.nodes);
        m->scenes.push_back(scene);
    }
    m->defaultScene = index(json_object_get(g, "scene"));
    json_t *skins = json_object_get(g, "skins");
    for (size_t i = 0; i < json_array_size(skins); i++) {
        tinygltf::Skin skin;
        indices(json_object_get(json_array_get(skins, i), "joints"), &skin.joints);
        m->skins.push_back(skin);
    }
}

struct draco_glb {
    const char *path;
    bool stored_space = false;
    json_t *g = nullptr;
    const uint8_t *bin = nullptr;
    size_t bin_size = 0;

    json_t *at(json_t *array, json_t *index, const char *what) const
    {
        if (!json_is_integer(index) || json_integer_value(index) < 0 ||
            (size_t)json_integer_value(index) >= json_array_size(array))
            fail(INS_IO_STATUS_BAD_FILE, "%s: %s is missing or out of range", path, what);
        return json_array_get(array, (size_t)json_integer_value(index));
    }

    // The bytes of buffer view `index` (buffer 0, the BIN chunk).
    const uint8_t *view(json_t *index, size_t *size, const char *what) const
    {
        json_t *v = at(json_object_get(g, "bufferViews"), index, what);
        json_int_t off = json_integer_value(json_object_get(v, "byteOffset"));
        json_int_t len = json_integer_value(json_object_get(v, "byteLength"));
        json_int_t buf = json_integer_value(json_object_get(v, "buffer"));
        if (buf != 0 || off < 0 || len <= 0 || (size_t)off > bin_size || (size_t)len > bin_size - (size_t)off)
            fail(INS_IO_STATUS_BAD_FILE, "%s: %s lies outside the binary chunk", path, what);
        *size = (size_t)len;
        return bin + off;
    }

    // Returns false when the file is not a .glb that requires KHR_draco_mesh_compression.
    bool load(ins_io_glb_mesh_data *out)
    {
        buffer_ref file;
        ins_io_status st = ins_io_file_read(&file.b, path);
        if (st != INS_IO_STATUS_OK) throw read_error{st};
        const uint8_t *b = file.b.data;
        size_t n = file.b.size;
        if (n < 20 || std::memcmp(b, "glTF", 4) != 0 || get_u32(b + 16) != 0x4E4F534Au) return false;
        size_t json_size = get_u32(b + 12);
        if (json_size > n - 20) return false;
        json_error_t err;
        json_ref root{json_loadb((const char *)b + 20, json_size, 0, &err)};
        if (!root.p) return false;
        g = root.p;
        bool required = false;
        json_t *req = json_object_get(g, "extensionsRequired");
        for (size_t i = 0; i < json_array_size(req); i++) {
            const char *e = json_string_value(json_array_get(req, i));
            required |= e && !std::strcmp(e, "KHR_draco_mesh_compression");
        }
        if (!required) return false;
        size_t at_bin = 20 + ((json_size + 3) & ~(size_t)3);
        if (at_bin + 8 > n || get_u32(b + at_bin + 4) != 0x004E4942u || get_u32(b + at_bin) > n - at_bin - 8)
            fail(INS_IO_STATUS_BAD_FILE, "%s: the binary chunk is missing or truncated", path);
        bin = b + at_bin + 8;
        bin_size = get_u32(b + at_bin);
        json_t *meshes = json_object_get(g, "meshes");
        json_t *prims = json_object_get(json_array_get(meshes, 0), "primitives");
        if (!json_array_size(prims)) fail(INS_IO_STATUS_BAD_FILE, "%s: no mesh with primitives", path);
        out->num_morph_targets = json_array_size(json_object_get(json_array_get(prims, 0), "targets"));
        out->num_animations = json_array_size(json_object_get(g, "animations"));
        std::vector<float> positions, uvs;
        std::vector<uint32_t> faces;
        bool any_uvs = true;
        json_t *texture_image = nullptr;
        for (size_t i = 0; i < json_array_size(prims); i++) {
            json_t *prim = json_array_get(prims, i);
            json_t *ext = json_object_get(json_object_get(prim, "extensions"), "KHR_draco_mesh_compression");
            json_t *mode = json_object_get(prim, "mode");
            if (mode && json_integer_value(mode) != TINYGLTF_MODE_TRIANGLES)
                fail(INS_IO_STATUS_UNSUPPORTED, "%s: a primitive has mode %lld; only triangles (4) are read", path,
                     (long long)json_integer_value(mode));
            if (!ext) fail(INS_IO_STATUS_UNSUPPORTED, "%s: Draco and plain primitives mixed", path);
            size_t size;
            const uint8_t *bytes = view(json_object_get(ext, "bufferView"), &size, "the Draco bitstream");
            ins_io_mesh dm = {};
            st = ins_io_draco_decode(&dm, bytes, size);
            if (st != INS_IO_STATUS_OK) throw read_error{st};
            size_t base = positions.size() / 3;
            positions.insert(positions.end(), dm.positions, dm.positions + 3 * dm.num_vertices);
            if (!dm.uvs) any_uvs = false;
            else uvs.insert(uvs.end(), dm.uvs, dm.uvs + 2 * dm.num_vertices);
            for (size_t k = 0; k < 3 * dm.num_faces; k++) faces.push_back((uint32_t)(base + dm.faces[k]));
            ins_io_mesh_free(&dm);
            json_t *mat = json_object_get(prim, "material");
            if (!texture_image && mat) {
                json_t *m = at(json_object_get(g, "materials"), mat, "a material");
                json_t *bc = json_object_get(json_object_get(m, "pbrMetallicRoughness"), "baseColorTexture");
                if (bc) {
                    json_t *t = at(json_object_get(g, "textures"), json_object_get(bc, "index"), "a texture");
                    json_t *src = json_object_get(t, "source");
                    if (src) texture_image = at(json_object_get(g, "images"), src, "an image");
                }
            }
        }
        if (positions.empty() || faces.empty()) fail(INS_IO_STATUS_BAD_FILE, "%s: the first mesh has no triangles", path);
        if (!stored_space) {
            tinygltf::Model nodes;
            json_nodes(&nodes, g);
            placement p = place_mesh(nodes, path);
            if (p.skin >= 0)
                fail(INS_IO_STATUS_UNSUPPORTED, "%s: a skinned Draco mesh is not read (its joints and weights are "
                     "in the Draco data); give it uncompressed", path);
            std::vector<float> no_normals;
            place_rigid(p, positions, no_normals, faces, path);
            for (float v : positions)
                if (!std::isfinite(v)) fail(INS_IO_STATUS_BAD_FILE, "%s: a position is not finite", path);
            out->node = p.node;
        }
        if (ins_io_mesh_alloc(&out->mesh, positions.size() / 3, faces.size() / 3, any_uvs) != INS_IO_STATUS_OK)
            throw std::bad_alloc();
        std::memcpy(out->mesh.positions, positions.data(), sizeof(float) * positions.size());
        std::memcpy(out->mesh.faces, faces.data(), sizeof(uint32_t) * faces.size());
        if (any_uvs) std::memcpy(out->mesh.uvs, uvs.data(), sizeof(float) * uvs.size());
        out->draco = 1;
        if (texture_image && json_object_get(texture_image, "bufferView")) {
            size_t size;
            const uint8_t *bytes = view(json_object_get(texture_image, "bufferView"), &size, "the texture image");
            const char *mime = json_string_value(json_object_get(texture_image, "mimeType"));
            std::snprintf(out->texture_mime, sizeof out->texture_mime, "%s", mime ? mime : "");
            out->texture = static_cast<uint8_t *>(std::malloc(size));
            if (!out->texture) throw std::bad_alloc();
            std::memcpy(out->texture, bytes, size);
            out->texture_size = size;
        } else if (texture_image && json_is_string(json_object_get(texture_image, "uri"))) {
            // A file beside the .glb (a glb-seq frame's shared texture.png), as tinygltf
            // resolves it for the frames it reads itself; data: URIs are not read here.
            std::string uri = json_string_value(json_object_get(texture_image, "uri"));
            std::string file = path, dir = file.substr(0, file.find_last_of('/') + 1);
            if (uri.compare(0, 5, "data:") != 0 && uri.find("..") == std::string::npos) {
                ins_io_buffer b = {};
                ins_io_status st = ins_io_file_read(&b, (dir + uri).c_str());
                if (st != INS_IO_STATUS_OK) throw read_error{st};
                const char *mime = ins_gltf::sniff_image_mime(b.data, b.size);
                std::snprintf(out->texture_mime, sizeof out->texture_mime, "%s", mime ? mime : "");
                out->texture = b.data;
                out->texture_size = b.size;
            }
        }
        return true;
    }
};

// ------------------------------------------------------------------- TinyGLTF

struct reader {
    const char *path;
    tinygltf::Model model;
    std::vector<float> positions, normals, uvs;
    std::vector<uint32_t> faces;
    bool any_normals = true, any_uvs = true;
    int texture_material = -1;
    bool stored_space = false;           // ins_io_glb_mesh_options
    placement place;                     // identity, no node: read as stored
    size_t skin_sets = 0;                // JOINTS_n/WEIGHTS_n pairs read per vertex
    std::vector<uint32_t> skin_joints;   // [V, 4 * skin_sets] skin joint indices
    std::vector<double> skin_weights;    // [V, 4 * skin_sets]

    // The bytes of buffer view `view` from `offset`, holding `count` elements of
    // `element` bytes `stride` apart, checked to lie inside the view and its buffer.
    const unsigned char *view_bytes(int view, size_t offset, size_t count, size_t stride, size_t element,
                                    const char *what) const
    {
        if (view < 0 || (size_t)view >= model.bufferViews.size())
            fail(INS_IO_STATUS_BAD_FILE, "%s: %s refers to buffer view %d of %zu", path, what, view,
                 model.bufferViews.size());
        const tinygltf::BufferView &bv = model.bufferViews[(size_t)view];
        if (bv.buffer < 0 || (size_t)bv.buffer >= model.buffers.size())
            fail(INS_IO_STATUS_BAD_FILE, "%s: buffer view %d refers to buffer %d", path, view, bv.buffer);
        const std::vector<unsigned char> &data = model.buffers[(size_t)bv.buffer].data;
        if (bv.byteOffset > data.size() || bv.byteLength > data.size() - bv.byteOffset)
            fail(INS_IO_STATUS_BAD_FILE, "%s: buffer view %d lies outside its buffer", path, view);
        if (count > 0 && (offset > bv.byteLength || element > bv.byteLength - offset ||
                          (count - 1) > (bv.byteLength - offset - element) / stride))
            fail(INS_IO_STATUS_BAD_FILE, "%s: %s overruns buffer view %d", path, what, view);
        return data.data() + bv.byteOffset + offset;
    }

    // Accessor `index` as floats [count, n]: float components, or (for TEXCOORD_0)
    // normalised unsigned bytes/shorts; for indices, unsigned integers. No sparse.
    std::vector<double> accessor(int index, int type, bool indices, const char *what, size_t *count_out) const
    {
        if (index < 0 || (size_t)index >= model.accessors.size())
            fail(INS_IO_STATUS_BAD_FILE, "%s: %s refers to accessor %d of %zu", path, what, index,
                 model.accessors.size());
        const tinygltf::Accessor &acc = model.accessors[(size_t)index];
        if (acc.type != type) fail(INS_IO_STATUS_BAD_FILE, "%s: %s has element type %d, expected %d", path, what, acc.type, type);
        if (acc.sparse.isSparse) fail(INS_IO_STATUS_UNSUPPORTED, "%s: %s is a sparse accessor", path, what);
        if (acc.bufferView < 0) fail(INS_IO_STATUS_BAD_FILE, "%s: %s has no data", path, what);
        int ct = acc.componentType;
        size_t csize = ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ? 1
                       : ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                       : ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT || ct == TINYGLTF_COMPONENT_TYPE_FLOAT ? 4
                                                                                                           : 0;
        bool ok = indices ? csize && ct != TINYGLTF_COMPONENT_TYPE_FLOAT
                          : ct == TINYGLTF_COMPONENT_TYPE_FLOAT || (acc.normalized && csize && csize < 4);
        if (!ok) fail(INS_IO_STATUS_BAD_FILE, "%s: %s has component type %d, which it may not have", path, what, ct);
        size_t n = (size_t)tinygltf::GetNumComponentsInType((uint32_t)type), element = n * csize;
        size_t count = acc.count, stride = model.bufferViews[(size_t)acc.bufferView].byteStride;
        if (count > (size_t)1 << 28) fail(INS_IO_STATUS_BAD_FILE, "%s: %s claims %zu elements", path, what, count);
        if (stride == 0) stride = element;
        if (stride < element) fail(INS_IO_STATUS_BAD_FILE, "%s: %s has a stride below its element size", path, what);
        const unsigned char *p = view_bytes(acc.bufferView, acc.byteOffset, count, stride, element, what);
        std::vector<double> out(count * n);
        for (size_t i = 0; i < count; i++)
            for (size_t c = 0; c < n; c++) {
                const unsigned char *q = p + i * stride + c * csize;
                double v;
                if (ct == TINYGLTF_COMPONENT_TYPE_FLOAT) {
                    float f;
                    std::memcpy(&f, q, 4);
                    v = f;
                } else if (csize == 1) {
                    v = q[0];
                } else if (csize == 2) {
                    uint16_t u;
                    std::memcpy(&u, q, 2);
                    v = u;
                } else {
                    uint32_t u;
                    std::memcpy(&u, q, 4);
                    v = u;
                }
                if (!indices && ct != TINYGLTF_COMPONENT_TYPE_FLOAT) v /= csize == 1 ? 255.0 : 65535.0;
                if (!std::isfinite(v)) fail(INS_IO_STATUS_BAD_FILE, "%s: %s holds a non-finite value", path, what);
                out[i * n + c] = v;
            }
        *count_out = count;
        return out;
    }

    // JOINTS_n and WEIGHTS_n of a primitive of the skinned mesh, `nv` vertices, as
    // skin_sets groups of 4 per vertex (sets the primitive lacks weigh 0).
    void read_skin_attributes(const tinygltf::Primitive &prim, size_t nv)
    {
        size_t base = skin_joints.size();
        skin_joints.resize(base + nv * 4 * skin_sets, 0);
        skin_weights.resize(base + nv * 4 * skin_sets, 0.0);
        for (size_t k = 0; k < skin_sets; k++) {
            std::string j = "JOINTS_" + std::to_string(k), w = "WEIGHTS_" + std::to_string(k);
            auto ji = prim.attributes.find(j), wi = prim.attributes.find(w);
            if (ji == prim.attributes.end() || wi == prim.attributes.end()) {
                if (k == 0)
                    fail(INS_IO_STATUS_BAD_FILE, "%s: a primitive of the skinned mesh has no JOINTS_0 and WEIGHTS_0", path);
                continue;
            }
            size_t nj, nw;
            std::vector<double> jv = accessor(ji->second, TINYGLTF_TYPE_VEC4, true, j.c_str(), &nj);
            std::vector<double> wv = accessor(wi->second, TINYGLTF_TYPE_VEC4, false, w.c_str(), &nw);
            if (nj != nv || nw != nv)
                fail(INS_IO_STATUS_BAD_FILE, "%s: %s or %s does not have POSITION's %zu elements", path, j.c_str(),
                     w.c_str(), nv);
            for (size_t v = 0; v < nv; v++)
                for (size_t c = 0; c < 4; c++) {
                    size_t at = base + v * 4 * skin_sets + 4 * k + c;
                    skin_joints[at] = (uint32_t)jv[4 * v + c];
                    skin_weights[at] = wv[4 * v + c];
                }
        }
    }

    // A skinned mesh as a viewer shows it without animation: each vertex by its joints'
    // world transforms as stored times their inverse bind matrices, blended by its
    // weights (divided by their sum, which glTF asks to be 1); normals by the inverse
    // transpose of the blend.
    void pose_by_skin()
    {
        const tinygltf::Skin &skin = model.skins[(size_t)place.skin];
        size_t J = skin.joints.size();
        std::vector<affine> joint(J, ins_gltf::identity());
        if (skin.inverseBindMatrices >= 0) {
            size_t count;
            std::vector<double> m = accessor(skin.inverseBindMatrices, TINYGLTF_TYPE_MAT4, false,
                                             "the inverse bind matrices", &count);
            if (count < J) fail(INS_IO_STATUS_BAD_FILE, "%s: %zu inverse bind matrices for %zu joints", path, count, J);
            for (size_t k = 0; k < J; k++) {
                ins_io_status st = ins_gltf::from_column_major(&joint[k], m.data() + 16 * k, path,
                                                               "inverse bind matrix", (int)k);
                if (st != INS_IO_STATUS_OK) throw read_error{st};
            }
        }
        for (size_t k = 0; k < J; k++) joint[k] = place.joint_world[k] * joint[k];
        size_t nv = positions.size() / 3, per = 4 * skin_sets;
        for (size_t v = 0; v < nv; v++) {
            double m[12] = {0}, sum = 0;
            for (size_t i = v * per; i < (v + 1) * per; i++) {
                double w = skin_weights[i];
                if (w == 0) continue;
                if (w < 0) fail(INS_IO_STATUS_BAD_FILE, "%s: vertex %zu has a negative skin weight", path, v);
                if (skin_joints[i] >= J)
                    fail(INS_IO_STATUS_BAD_FILE, "%s: vertex %zu is weighted to joint %u of a skin of %zu", path,
                         v, skin_joints[i], J);
                for (int c = 0; c < 12; c++) m[c] += w * joint[skin_joints[i]].m[c];
                sum += w;
            }
            if (!(sum > 0)) fail(INS_IO_STATUS_BAD_FILE, "%s: vertex %zu has no skin weight", path, v);
            for (double &c : m) c /= sum;
            transform_point(m, &positions[3 * v]);
            if (!normals.empty()) transform_normal(m, &normals[3 * v]);
        }
    }

    void read_mesh(ins_io_glb_mesh_data *out)
    {
        if (model.meshes.empty()) fail(INS_IO_STATUS_BAD_FILE, "%s: no mesh", path);
        const tinygltf::Mesh &mesh = model.meshes[0];
        if (mesh.primitives.empty()) fail(INS_IO_STATUS_BAD_FILE, "%s: the first mesh has no primitives", path);
        out->num_morph_targets = mesh.primitives[0].targets.size();
        if (place.skin >= 0)
            for (const tinygltf::Primitive &prim : mesh.primitives)
                for (size_t k = 0; prim.attributes.count("JOINTS_" + std::to_string(k)); k++)
                    skin_sets = std::max(skin_sets, k + 1);
        if (place.skin >= 0 && skin_sets == 0)
            fail(INS_IO_STATUS_BAD_FILE, "%s: node %d has a skin but its mesh has no JOINTS_0 and WEIGHTS_0", path,
                 place.node);
        for (const tinygltf::Primitive &prim : mesh.primitives) {
            if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1)
                fail(INS_IO_STATUS_UNSUPPORTED, "%s: a primitive has mode %d; only triangles (4) are read", path, prim.mode);
            size_t base = positions.size() / 3;
            if (prim.extensions.count("KHR_draco_mesh_compression")) {
                fail(INS_IO_STATUS_UNSUPPORTED, "%s: Draco primitives are read from .glb files only", path);
            } else {
                auto attribute = [&](const char *name) {
                    auto it = prim.attributes.find(name);
                    return it == prim.attributes.end() ? -1 : it->second;
                };
                if (attribute("POSITION") < 0) fail(INS_IO_STATUS_BAD_FILE, "%s: a primitive has no POSITION", path);
                size_t nv, n;
                std::vector<double> p = accessor(attribute("POSITION"), TINYGLTF_TYPE_VEC3, false, "POSITION", &nv);
                positions.insert(positions.end(), p.begin(), p.end());
                if (attribute("NORMAL") < 0) {
                    any_normals = false;
                } else {
                    std::vector<double> q = accessor(attribute("NORMAL"), TINYGLTF_TYPE_VEC3, false, "NORMAL", &n);
                    if (n != nv) fail(INS_IO_STATUS_BAD_FILE, "%s: NORMAL has %zu elements, POSITION %zu", path, n, nv);
                    normals.insert(normals.end(), q.begin(), q.end());
                }
                if (attribute("TEXCOORD_0") < 0) {
                    any_uvs = false;
                } else {
                    std::vector<double> q = accessor(attribute("TEXCOORD_0"), TINYGLTF_TYPE_VEC2, false, "TEXCOORD_0", &n);
                    if (n != nv) fail(INS_IO_STATUS_BAD_FILE, "%s: TEXCOORD_0 has %zu elements, POSITION %zu", path, n, nv);
                    uvs.insert(uvs.end(), q.begin(), q.end());
                }
                if (place.skin >= 0) read_skin_attributes(prim, nv);
                if (prim.indices >= 0) {
                    std::vector<double> idx = accessor(prim.indices, TINYGLTF_TYPE_SCALAR, true, "the indices", &n);
                    if (n % 3) fail(INS_IO_STATUS_BAD_FILE, "%s: %zu indices do not make triangles", path, n);
                    for (double i : idx) {
                        if (i >= (double)nv) fail(INS_IO_STATUS_BAD_FILE, "%s: index %.0f beyond %zu vertices", path, i, nv);
                        faces.push_back((uint32_t)(base + (size_t)i));
                    }
                } else {
                    if (nv % 3) fail(INS_IO_STATUS_BAD_FILE, "%s: %zu unindexed vertices do not make triangles", path, nv);
                    for (size_t i = 0; i < nv; i++) faces.push_back((uint32_t)(base + i));
                }
            }
            if (positions.size() / 3 > UINT32_MAX / 2) fail(INS_IO_STATUS_BAD_FILE, "%s: too many vertices", path);
            if (texture_material < 0 && prim.material >= 0 && (size_t)prim.material < model.materials.size() &&
                model.materials[(size_t)prim.material].pbrMetallicRoughness.baseColorTexture.index >= 0)
                texture_material = prim.material;
        }
        if (positions.empty() || faces.empty()) fail(INS_IO_STATUS_BAD_FILE, "%s: the first mesh has no triangles", path);
        if (!any_normals) normals.clear();
        if (place.skin >= 0) pose_by_skin();
        else place_rigid(place, positions, normals, faces, path);
        for (float v : positions)
            if (!std::isfinite(v)) fail(INS_IO_STATUS_BAD_FILE, "%s: a position is not finite", path);
        size_t nv = positions.size() / 3;
        if (ins_io_mesh_alloc(&out->mesh, nv, faces.size() / 3, any_uvs) != INS_IO_STATUS_OK) throw std::bad_alloc();
        std::memcpy(out->mesh.positions, positions.data(), sizeof(float) * positions.size());
        std::memcpy(out->mesh.faces, faces.data(), sizeof(uint32_t) * faces.size());
        if (any_uvs) std::memcpy(out->mesh.uvs, uvs.data(), sizeof(float) * uvs.size());
        if (any_normals) {
            out->normals = static_cast<float *>(std::malloc(sizeof(float) * normals.size()));
            if (!out->normals) throw std::bad_alloc();
            std::memcpy(out->normals, normals.data(), sizeof(float) * normals.size());
        }
    }

    void read_texture(ins_io_glb_mesh_data *out)
    {
        if (texture_material < 0) return;
        int t = model.materials[(size_t)texture_material].pbrMetallicRoughness.baseColorTexture.index;
        if ((size_t)t >= model.textures.size())
            fail(INS_IO_STATUS_BAD_FILE, "%s: material %d uses texture %d of %zu", path, texture_material, t,
                 model.textures.size());
        int source = model.textures[(size_t)t].source;
        if (source < 0 || (size_t)source >= model.images.size()) return; // only an extension's image
        const tinygltf::Image &image = model.images[(size_t)source];
        const std::vector<unsigned char> &b = image.image;
        if (b.empty()) return;
        const char *mime = ins_gltf::sniff_image_mime(b.data(), b.size());
        if (!mime) mime = image.mimeType.c_str();
        std::snprintf(out->texture_mime, sizeof out->texture_mime, "%s", mime);
        out->texture = static_cast<uint8_t *>(std::malloc(b.size()));
        if (!out->texture) throw std::bad_alloc();
        std::memcpy(out->texture, b.data(), b.size());
        out->texture_size = b.size();
    }

    ins_io_status load(ins_io_glb_mesh_data *out)
    {
        ins_io_status st = ins_gltf::check_linkage();
        if (st != INS_IO_STATUS_OK) return st;
        FILE *f = std::fopen(path, "rb");
        if (!f) fail(INS_IO_STATUS_IO_ERROR, "%s: %s", path, std::strerror(errno));
        char magic[4] = {0, 0, 0, 0};
        size_t got = std::fread(magic, 1, 4, f);
        std::fclose(f);
        if (got == 0) fail(INS_IO_STATUS_BAD_FILE, "%s: empty file, not glTF", path);
        bool binary = got == 4 && std::memcmp(magic, "glTF", 4) == 0;
        tinygltf::TinyGLTF gltf;
        gltf.SetImageLoader(keep_image_bytes, &model);
        std::string err, warn;
        bool ok = binary ? gltf.LoadBinaryFromFile(&model, &err, &warn, path)
                         : gltf.LoadASCIIFromFile(&model, &err, &warn, path);
        if (!ok)
            fail(INS_IO_STATUS_BAD_FILE, "%s: not a readable %s: %s", path, binary ? ".glb" : "glTF file",
                 err.empty() ? "unknown error" : ins_gltf::first_line(err).c_str());
        out->num_animations = model.animations.size();
        if (!stored_space) place = place_mesh(model, path);
        read_mesh(out);
        read_texture(out);
        out->node = place.node;
        out->skinned = place.skin >= 0;
        return INS_IO_STATUS_OK;
    }
};

} // namespace

extern "C" void ins_io_glb_mesh_data_free(ins_io_glb_mesh_data *m)
{
    INS_IO_ASSERT(m);
    ins_io_mesh_free(&m->mesh);
    std::free(m->normals);
    std::free(m->texture);
    std::memset(m, 0, sizeof *m);
}

extern "C" ins_io_status ins_io_glb_mesh_read_with(const char *path, const ins_io_glb_mesh_options *options,
                                                   ins_io_glb_mesh_data *out)
{
    INS_IO_ASSERT(path && out);
    std::memset(out, 0, sizeof *out);
    bool stored = options && options->stored_space;
    ins_io_status st = ins_io_guard(path, [&]() -> ins_io_status {
        try {
            draco_glb d;
            d.path = path;
            d.stored_space = stored;
            out->node = -1;
            if (d.load(out)) return INS_IO_STATUS_OK;
            ins_io_glb_mesh_data_free(out);
            out->node = -1;
            reader r;
            r.path = path;
            r.stored_space = stored;
            return r.load(out);
        } catch (const read_error &e) {
            return e.status;
        }
    });
    if (st != INS_IO_STATUS_OK) ins_io_glb_mesh_data_free(out);
    return st;
}

extern "C" ins_io_status ins_io_glb_mesh_read(const char *path, ins_io_glb_mesh_data *out)
{
    return ins_io_glb_mesh_read_with(path, nullptr, out);
}
