// Reads a .glb back with TinyGLTF and libdraco for test_gltf_write.c (see the header).
#include "gltf_write_readback.h"

#include <tiny_gltf.h>

#include <jansson.h>

#include <draco/compression/decode.h>
#include <draco/mesh/mesh.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace {

struct failure {
    std::string message;
};

[[noreturn]] void fail(const std::string &message)
{
    throw failure{message};
}

template <class T> T *alloc(size_t n)
{
    T *p = static_cast<T *>(std::calloc(n ? n : 1, sizeof(T)));
    if (!p) {
        fail("out of memory");
    }
    return p;
}

// The accessor's elements as floats (float accessors only), tightly packed.
float *read_floats(const tinygltf::Model &m, int index, int components)
{
    if (index < 0 || index >= (int)m.accessors.size()) {
        fail("accessor index out of range");
    }
    const tinygltf::Accessor &a = m.accessors[index];
    if (a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT) {
        fail("accessor is not float");
    }
    if (tinygltf::GetNumComponentsInType(a.type) != components) {
        fail("accessor has the wrong type");
    }
    if (a.bufferView < 0) {
        return nullptr;
    }
    const tinygltf::BufferView &v = m.bufferViews[a.bufferView];
    const tinygltf::Buffer &b = m.buffers[v.buffer];
    size_t stride = v.byteStride ? v.byteStride : components * sizeof(float);
    size_t start = v.byteOffset + a.byteOffset;
    if (a.count > 0 && start + stride * (a.count - 1) + components * sizeof(float) > b.data.size()) {
        fail("accessor runs past its buffer");
    }
    float *out = alloc<float>(a.count * components);
    for (size_t i = 0; i < a.count; i++) {
        std::memcpy(out + components * i, b.data.data() + start + stride * i,
                    components * sizeof(float));
    }
    return out;
}

uint32_t *read_indices(const tinygltf::Model &m, int index, size_t *count, int *type)
{
    const tinygltf::Accessor &a = m.accessors.at(index);
    *count = a.count;
    *type = a.componentType;
    if (a.bufferView < 0) {
        return nullptr;
    }
    const tinygltf::BufferView &v = m.bufferViews[a.bufferView];
    const unsigned char *p = m.buffers[v.buffer].data.data() + v.byteOffset + a.byteOffset;
    uint32_t *out = alloc<uint32_t>(a.count);
    for (size_t i = 0; i < a.count; i++) {
        if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
            uint16_t x;
            std::memcpy(&x, p + 2 * i, 2);
            out[i] = x;
        } else if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
            std::memcpy(out + i, p + 4 * i, 4);
        } else {
            fail("indices are neither unsigned short nor unsigned int");
        }
    }
    return out;
}

int attribute(const std::map<std::string, int> &attributes, const char *name)
{
    auto it = attributes.find(name);
    return it == attributes.end() ? -1 : it->second;
}

float *decode_draco_attribute(const draco::Mesh &dm, int unique_id, int components)
{
    if (unique_id < 0) {
        return nullptr;
    }
    const draco::PointAttribute *a = dm.GetAttributeByUniqueId((uint32_t)unique_id);
    if (!a || a->num_components() != components) {
        fail("Draco attribute " + std::to_string(unique_id) + " missing or of the wrong size");
    }
    float *out = alloc<float>((size_t)dm.num_points() * components);
    for (uint32_t p = 0; p < dm.num_points(); p++) {
        if (!a->ConvertValue<float>(a->mapped_index(draco::PointIndex(p)), components,
                                    out + (size_t)components * p)) {
            fail("Draco attribute value does not convert");
        }
    }
    return out;
}

void decode_draco(gltf_readback *rb, const unsigned char *data, size_t size)
{
    draco::DecoderBuffer buffer;
    buffer.Init((const char *)data, size);
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok()) {
        fail(std::string("Draco: ") + decoded.status().error_msg());
    }
    const draco::Mesh &dm = *decoded.value();
    rb->draco_num_points = dm.num_points();
    rb->draco_num_faces = dm.num_faces();
    rb->draco_positions = decode_draco_attribute(dm, rb->draco_ids[0], 3);
    rb->draco_normals = decode_draco_attribute(dm, rb->draco_ids[1], 3);
    rb->draco_uvs = decode_draco_attribute(dm, rb->draco_ids[2], 2);
    rb->draco_colors = decode_draco_attribute(dm, rb->draco_ids[3], 3);
    rb->draco_faces = alloc<uint32_t>((size_t)dm.num_faces() * 3);
    for (uint32_t f = 0; f < dm.num_faces(); f++) {
        for (int k = 0; k < 3; k++) {
            rb->draco_faces[3 * f + k] = dm.face(draco::FaceIndex(f))[k].value();
        }
    }
}

uint32_t get_u32(const std::vector<unsigned char> &b, size_t at)
{
    if (at + 4 > b.size()) {
        fail("GLB truncated");
    }
    return (uint32_t)b[at] | (uint32_t)b[at + 1] << 8 | (uint32_t)b[at + 2] << 16 |
           (uint32_t)b[at + 3] << 24;
}

// Looks `key` up in object `o` (jansson), failing the read when it is missing.
json_t *get(json_t *o, const char *key)
{
    json_t *v = json_is_object(o) ? json_object_get(o, key) : nullptr;
    if (!v) {
        fail(std::string("JSON: missing \"") + key + "\"");
    }
    return v;
}

json_t *at(json_t *a, size_t i)
{
    json_t *v = json_is_array(a) ? json_array_get(a, i) : nullptr;
    if (!v) {
        fail("JSON: index " + std::to_string(i) + " out of range");
    }
    return v;
}

size_t as_size(json_t *v)
{
    if (!json_is_integer(v) || json_integer_value(v) < 0) {
        fail("JSON: expected a non-negative integer");
    }
    return (size_t)json_integer_value(v);
}

struct json_ref {
    json_t *p;
    ~json_ref() { json_decref(p); }
};

// TinyGLTF without its Draco option refuses accessors without a buffer view, so a
// Draco .glb is read here: the GLB container by hand, the JSON with jansson.
// Returns false when the file does not require KHR_draco_mesh_compression.
bool load_draco(const char *path, gltf_readback *rb)
{
    std::ifstream in(path, std::ios::binary);
    std::vector<unsigned char> b((std::istreambuf_iterator<char>(in)), {});
    if (b.size() < 20 || std::memcmp(b.data(), "glTF", 4) != 0 || get_u32(b, 8) != b.size()) {
        fail("not a GLB, or its length is wrong");
    }
    uint32_t json_size = get_u32(b, 12);
    if (20 + (size_t)json_size > b.size()) {
        fail("JSON chunk truncated");
    }
    json_error_t error;
    json_ref root{json_loadb((const char *)b.data() + 20, json_size, 0, &error)};
    if (!root.p) {
        fail(std::string("JSON: ") + error.text);
    }
    json_t *g = root.p;
    bool required = false;
    json_t *req = json_object_get(g, "extensionsRequired");
    for (size_t i = 0; i < json_array_size(req); i++) {
        const char *e = json_string_value(json_array_get(req, i));
        required |= e && std::strcmp(e, "KHR_draco_mesh_compression") == 0;
    }
    if (!required) {
        return false;
    }
    size_t bin_at = 20 + json_size;
    uint32_t bin_size = get_u32(b, bin_at);
    if (get_u32(b, bin_at + 4) != 0x004E4942u || bin_at + 8 + (size_t)bin_size > b.size()) {
        fail("BIN chunk missing or truncated");
    }
    const unsigned char *bin = b.data() + bin_at + 8;
    rb->draco_required = 1;
    const char *generator = json_string_value(json_object_get(get(g, "asset"), "generator"));
    std::snprintf(rb->generator, sizeof rb->generator, "%s", generator ? generator : "");
    rb->num_meshes = json_array_size(get(g, "meshes"));
    rb->num_nodes = json_array_size(get(g, "nodes"));
    rb->num_scenes = json_array_size(get(g, "scenes"));
    rb->node_mesh = (int)as_size(get(at(get(g, "nodes"), 0), "mesh"));
    json_t *primitives = get(at(get(g, "meshes"), 0), "primitives");
    rb->num_primitives = json_array_size(primitives);
    json_t *prim = at(primitives, 0), *attributes = get(prim, "attributes");
    json_t *accessors = get(g, "accessors");
    const char *key;
    json_t *value;
    json_object_foreach(attributes, key, value)
    {
        if (json_object_get(at(accessors, as_size(value)), "bufferView")) {
            rb->attribute_has_view = 1;
        }
    }
    json_t *pos = at(accessors, as_size(get(attributes, "POSITION")));
    rb->num_vertices = as_size(get(pos, "count"));
    json_t *min = json_object_get(pos, "min"), *max = json_object_get(pos, "max");
    if (json_array_size(min) == 3 && json_array_size(max) == 3) {
        rb->has_position_bounds = 1;
        for (int c = 0; c < 3; c++) {
            rb->position_min[c] = (float)json_number_value(json_array_get(min, c));
            rb->position_max[c] = (float)json_number_value(json_array_get(max, c));
        }
    }
    json_t *ind = at(accessors, as_size(get(prim, "indices")));
    rb->num_indices = as_size(get(ind, "count"));
    rb->index_component_type = (int)as_size(get(ind, "componentType"));
    if (json_object_get(ind, "bufferView")) {
        rb->attribute_has_view = 1;
    }
    rb->num_materials = (int)json_array_size(json_object_get(g, "materials"));
    rb->base_color_texture = -1;
    json_t *pbr = get(at(get(g, "materials"), as_size(get(prim, "material"))), "pbrMetallicRoughness");
    json_t *base = json_object_get(pbr, "baseColorTexture");
    if (base) {
        rb->base_color_texture = (int)as_size(get(base, "index"));
        json_t *texture = at(get(g, "textures"), (size_t)rb->base_color_texture);
        const char *mime =
            json_string_value(json_object_get(at(get(g, "images"), as_size(get(texture, "source"))), "mimeType"));
        std::snprintf(rb->image_mime, sizeof rb->image_mime, "%s", mime ? mime : "");
        const char *uri =
            json_string_value(json_object_get(at(get(g, "images"), as_size(get(texture, "source"))), "uri"));
        std::snprintf(rb->image_uri, sizeof rb->image_uri, "%s", uri ? uri : "");
    }
    json_t *ext = get(get(prim, "extensions"), "KHR_draco_mesh_compression");
    json_t *ids = get(ext, "attributes");
    rb->draco = 1;
    const char *names[4] = {"POSITION", "NORMAL", "TEXCOORD_0", "COLOR_0"};
    for (int i = 0; i < 4; i++) {
        json_t *id = json_object_get(ids, names[i]);
        rb->draco_ids[i] = id ? (int)as_size(id) : -1;
        if ((id != nullptr) != (json_object_get(attributes, names[i]) != nullptr)) {
            fail(std::string(names[i]) + " is in one attribute map but not the other");
        }
    }
    json_t *view = at(get(g, "bufferViews"), as_size(get(ext, "bufferView")));
    json_t *view_offset = json_object_get(view, "byteOffset");
    size_t offset = view_offset ? as_size(view_offset) : 0, length = as_size(get(view, "byteLength"));
    if (offset + length > bin_size) {
        fail("Draco buffer view runs past the BIN chunk");
    }
    decode_draco(rb, bin + offset, length);
    return true;
}

void load(const char *path, gltf_readback *rb)
{
    tinygltf::TinyGLTF loader;
    tinygltf::Model m;
    std::string err, warn;
    if (!loader.LoadBinaryFromFile(&m, &err, &warn, path)) {
        fail("TinyGLTF: " + err);
    }
    std::snprintf(rb->generator, sizeof rb->generator, "%s", m.asset.generator.c_str());
    rb->num_meshes = m.meshes.size();
    rb->num_nodes = m.nodes.size();
    rb->num_scenes = m.scenes.size();
    rb->node_mesh = m.nodes.empty() ? -1 : m.nodes[0].mesh;
    if (m.meshes.empty() || m.meshes[0].primitives.empty()) {
        fail("no mesh primitive");
    }
    const tinygltf::Mesh &mesh = m.meshes[0];
    rb->num_primitives = mesh.primitives.size();
    const tinygltf::Primitive &prim = mesh.primitives[0];

    int position = attribute(prim.attributes, "POSITION");
    if (position < 0) {
        fail("no POSITION");
    }
    const tinygltf::Accessor &pa = m.accessors.at(position);
    rb->num_vertices = pa.count;
    if (pa.minValues.size() == 3 && pa.maxValues.size() == 3) {
        rb->has_position_bounds = 1;
        for (int c = 0; c < 3; c++) {
            rb->position_min[c] = (float)pa.minValues[c];
            rb->position_max[c] = (float)pa.maxValues[c];
        }
    }
    struct {
        const char *name;
        int components;
        float **out;
    } attributes[] = {{"POSITION", 3, &rb->positions}, {"NORMAL", 3, &rb->normals},
                      {"TEXCOORD_0", 2, &rb->uvs0},    {"TEXCOORD_1", 2, &rb->uvs1},
                      {"COLOR_0", 3, &rb->colors}};
    for (auto &a : attributes) {
        int index = attribute(prim.attributes, a.name);
        if (index >= 0) {
            if (m.accessors.at(index).count != rb->num_vertices) {
                fail(std::string(a.name) + " has a different count");
            }
            if (m.accessors[index].bufferView >= 0) {
                rb->attribute_has_view = 1;
            }
            *a.out = read_floats(m, index, a.components);
        }
    }
    if (prim.indices < 0) {
        fail("no indices");
    }
    rb->indices = read_indices(m, prim.indices, &rb->num_indices, &rb->index_component_type);

    rb->num_materials = (int)m.materials.size();
    rb->base_color_texture = -1;
    if (prim.material >= 0) {
        const tinygltf::Material &mat = m.materials.at(prim.material);
        rb->base_color_texture = mat.pbrMetallicRoughness.baseColorTexture.index;
        if (rb->base_color_texture >= 0) {
            const tinygltf::Texture &t = m.textures.at(rb->base_color_texture);
            const tinygltf::Image &image = m.images.at(t.source);
            std::snprintf(rb->image_mime, sizeof rb->image_mime, "%s", image.mimeType.c_str());
            std::snprintf(rb->image_uri, sizeof rb->image_uri, "%s", image.uri.c_str());
            rb->image_width = image.width;
            rb->image_height = image.height;
            if (t.sampler >= 0) {
                rb->sampler_wrap_s = m.samplers.at(t.sampler).wrapS;
                rb->sampler_mag_filter = m.samplers.at(t.sampler).magFilter;
            }
        }
    }

    rb->num_targets = (int)prim.targets.size();
    if (rb->num_targets > 0) {
        size_t nv = rb->num_vertices, nt = prim.targets.size();
        rb->target_positions = alloc<float>(nt * nv * 3);
        rb->target_normals = alloc<float>(nt * nv * 3);
        rb->target_min = alloc<float>(nt * 3);
        rb->target_max = alloc<float>(nt * 3);
        for (size_t t = 0; t < nt; t++) {
            int tp = attribute(prim.targets[t], "POSITION"), tn = attribute(prim.targets[t], "NORMAL");
            if (tp < 0 || tn < 0) {
                fail("a target lacks POSITION or NORMAL");
            }
            const tinygltf::Accessor &a = m.accessors.at(tp);
            if (a.minValues.size() != 3 || a.maxValues.size() != 3) {
                fail("a target's POSITION has no min/max");
            }
            if (a.count != nv || m.accessors.at(tn).count != nv) {
                fail("a target has a different count");
            }
            for (int c = 0; c < 3; c++) {
                rb->target_min[3 * t + c] = (float)a.minValues[c];
                rb->target_max[3 * t + c] = (float)a.maxValues[c];
            }
            float *p = read_floats(m, tp, 3), *n = read_floats(m, tn, 3);
            std::memcpy(rb->target_positions + t * nv * 3, p, nv * 3 * sizeof(float));
            std::memcpy(rb->target_normals + t * nv * 3, n, nv * 3 * sizeof(float));
            std::free(p);
            std::free(n);
        }
    }
    rb->num_mesh_weights = mesh.weights.size();
    rb->mesh_weights = alloc<float>(mesh.weights.size());
    for (size_t i = 0; i < mesh.weights.size(); i++) {
        rb->mesh_weights[i] = (float)mesh.weights[i];
    }
    rb->num_animations = (int)m.animations.size();
    if (!m.animations.empty()) {
        const tinygltf::Animation &an = m.animations[0];
        if (an.channels.size() != 1 || an.samplers.size() != 1) {
            fail("expected one channel and one sampler");
        }
        const tinygltf::AnimationSampler &s = an.samplers[an.channels[0].sampler];
        std::snprintf(rb->interpolation, sizeof rb->interpolation, "%s", s.interpolation.c_str());
        std::snprintf(rb->channel_path, sizeof rb->channel_path, "%s",
                      an.channels[0].target_path.c_str());
        rb->channel_node = an.channels[0].target_node;
        rb->num_times = m.accessors.at(s.input).count;
        rb->times_have_bounds = m.accessors[s.input].minValues.size() == 1 &&
                                m.accessors[s.input].maxValues.size() == 1;
        rb->times = read_floats(m, s.input, 1);
        rb->num_outputs = m.accessors.at(s.output).count;
        rb->outputs = read_floats(m, s.output, 1);
    }

    for (int &id : rb->draco_ids) {
        id = -1;
    }
    if (mesh.extras.Has("ins_vat")) {
        const tinygltf::Value &vat = mesh.extras.Get("ins_vat");
        rb->has_vat = 1;
        std::snprintf(rb->vat_positions, sizeof rb->vat_positions, "%s",
                      vat.Get("positions").Get<std::string>().c_str());
        std::snprintf(rb->vat_normals, sizeof rb->vat_normals, "%s",
                      vat.Get("normals").Get<std::string>().c_str());
        rb->vat_frames = vat.Get("frames").GetNumberAsInt();
        rb->vat_fps = vat.Get("fps").GetNumberAsDouble();
        rb->vat_width = vat.Get("width").GetNumberAsInt();
        rb->vat_rows_per_frame = vat.Get("rows_per_frame").GetNumberAsInt();
        rb->vat_height = vat.Get("height").GetNumberAsInt();
    }
    if (mesh.extras.Has("targetNames")) {
        const tinygltf::Value &names = mesh.extras.Get("targetNames");
        rb->num_target_names = (int)names.ArrayLen();
        if (rb->num_target_names > 0) {
            std::snprintf(rb->target_name0, sizeof rb->target_name0, "%s",
                          names.Get(0).Get<std::string>().c_str());
            std::snprintf(rb->target_name_last, sizeof rb->target_name_last, "%s",
                          names.Get(rb->num_target_names - 1).Get<std::string>().c_str());
        }
    }
}

} // namespace

extern "C" int gltf_readback_load(const char *path, gltf_readback *out, char *error,
                                  size_t error_size)
{
    std::memset(out, 0, sizeof *out);
    try {
        for (int &id : out->draco_ids) {
            id = -1;
        }
        if (!load_draco(path, out)) {
            load(path, out);
        }
        return 0;
    } catch (const failure &f) {
        std::snprintf(error, error_size, "%s: %s", path, f.message.c_str());
    } catch (const std::exception &e) {
        std::snprintf(error, error_size, "%s: %s", path, e.what());
    }
    gltf_readback_free(out);
    return -1;
}

extern "C" void gltf_readback_free(gltf_readback *rb)
{
    float *floats[] = {rb->positions,        rb->normals,        rb->uvs0,          rb->uvs1,
                       rb->colors,           rb->target_positions, rb->target_normals,
                       rb->target_min,       rb->target_max,     rb->mesh_weights,  rb->times,
                       rb->outputs,          rb->draco_positions, rb->draco_normals,
                       rb->draco_uvs,        rb->draco_colors};
    for (float *p : floats) {
        std::free(p);
    }
    std::free(rb->indices);
    std::free(rb->draco_faces);
    std::memset(rb, 0, sizeof *rb);
}
