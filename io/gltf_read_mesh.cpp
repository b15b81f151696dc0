// Reading the first mesh of a glTF 2.0 file with TinyGLTF, as a static textured mesh:
// positions, normals, TEXCOORD_0, triangles, and the base-colour image's encoded bytes
// as stored (not decoded). Draco-compressed primitives are decoded with io's Draco
// codec. Linking: see gltf_probe.cpp (ins::gltf before ins::draco; check_linkage()).
//
// Errors inside throw read_error after ins_io_fail has recorded the message; the
// extern "C" functions catch it (and everything else) at the boundary.
#include "gltf_common.h"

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
bool keep_image_bytes(tinygltf::Image *image, const int, std::string *, std::string *, int, int,
                      const unsigned char *bytes, int size, void *)
{
    if (size > 0) image->image.assign(bytes, bytes + size);
    image->as_is = true;
    return true;
}

struct reader {
    const char *path;
    tinygltf::Model model;
    std::vector<float> positions, normals, uvs;
    std::vector<uint32_t> faces;
    bool any_normals = true, any_uvs = true;
    bool draco = false;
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

    void read_draco(const tinygltf::Primitive &prim, const tinygltf::Value &ext, size_t base)
    {
        const tinygltf::Value &bv = ext.Get("bufferView");
        if (!bv.IsInt()) fail(INS_IO_STATUS_BAD_FILE, "%s: KHR_draco_mesh_compression without a bufferView", path);
        int view = bv.Get<int>();
        size_t len = (size_t)view >= 0 && (size_t)view < model.bufferViews.size()
                         ? model.bufferViews[(size_t)view].byteLength
                         : 0;
        const unsigned char *bytes = view_bytes(view, 0, 1, 1, len, "the Draco bitstream");
        ins_io_mesh dm = {};
        ins_io_status st = ins_io_draco_decode(&dm, bytes, len);
        if (st != INS_IO_STATUS_OK) throw read_error{st};
        std::vector<float> p(dm.positions, dm.positions + 3 * dm.num_vertices);
        std::vector<float> uv;
        if (dm.uvs) uv.assign(dm.uvs, dm.uvs + 2 * dm.num_vertices);
        std::vector<uint32_t> f(dm.faces, dm.faces + 3 * dm.num_faces);
        size_t nv = dm.num_vertices;
        ins_io_mesh_free(&dm);
        (void)prim;
        positions.insert(positions.end(), p.begin(), p.end());
        any_normals = false; // io's Draco decoder returns positions and UVs only
        if (uv.empty()) any_uvs = false;
        else uvs.insert(uvs.end(), uv.begin(), uv.end());
        for (uint32_t i : f) faces.push_back((uint32_t)(base + i));
        (void)nv;
        draco = true;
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
            auto dr = prim.extensions.find("KHR_draco_mesh_compression");
            if (dr != prim.extensions.end()) {
                read_draco(prim, dr->second, base);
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
        out->draco = draco;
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
        const char *mime = b.size() >= 8 && !std::memcmp(b.data(), "\x89PNG\r\n\x1a\n", 8) ? "image/png"
                           : b.size() >= 3 && b[0] == 0xff && b[1] == 0xd8 && b[2] == 0xff ? "image/jpeg"
                           : image.mimeType.c_str();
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
        gltf.SetImageLoader(keep_image_bytes, nullptr);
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
