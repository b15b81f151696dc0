// Reading the first mesh of a glTF 2.0 file with TinyGLTF, as a static textured mesh:
// positions, normals, TEXCOORD_0, triangles, and the base-colour image's encoded bytes
// as stored (not decoded). Debian's TinyGLTF is built without Draco and refuses the
// accessors of KHR_draco_mesh_compression (they have no buffer view), so a .glb that
// requires it is read here by hand (GLB container, JSON by jansson) and its bitstreams
// decoded with io's Draco codec. Linking: see gltf_probe.cpp (ins::gltf before
// ins::draco; check_linkage()).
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

struct draco_glb {
    const char *path;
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

    void read_mesh(ins_io_glb_mesh_data *out)
    {
        if (model.meshes.empty()) fail(INS_IO_STATUS_BAD_FILE, "%s: no mesh", path);
        const tinygltf::Mesh &mesh = model.meshes[0];
        if (mesh.primitives.empty()) fail(INS_IO_STATUS_BAD_FILE, "%s: the first mesh has no primitives", path);
        out->num_morph_targets = mesh.primitives[0].targets.size();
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
        read_mesh(out);
        read_texture(out);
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

extern "C" ins_io_status ins_io_glb_mesh_read(const char *path, ins_io_glb_mesh_data *out)
{
    INS_IO_ASSERT(path && out);
    std::memset(out, 0, sizeof *out);
    ins_io_status st = ins_io_guard(path, [&]() -> ins_io_status {
        try {
            draco_glb d;
            d.path = path;
            if (d.load(out)) return INS_IO_STATUS_OK;
            ins_io_glb_mesh_data_free(out);
            reader r;
            r.path = path;
            return r.load(out);
        } catch (const read_error &e) {
            return e.status;
        }
    });
    if (st != INS_IO_STATUS_OK) ins_io_glb_mesh_data_free(out);
    return st;
}
