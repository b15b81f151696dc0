// Triangle meshes as Draco bitstreams (positions, optional UVs; for glTF also normals and
// colours), through libdraco.
//
// Draco has two mesh codecs. Edgebreaker walks the triangles face to face and
// stores each step as one of five symbols (about 2 bits per triangle); the decoder
// rebuilds faces in walk order and numbers each vertex when the walk first reaches
// it, so vertex i of the output is generally not vertex i of the input, and each
// attribute is predicted from neighbours along the walk. The sequential codec
// stores the face indices and the vertices as given: larger, but vertex order and
// face order survive, which per-frame meshes need (frame t's vertex i must be the
// same point of the body as frame 0's vertex i).
#include "gltf_write_impl.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

namespace {

int bits_or_default(int bits, int fallback)
{
    return bits == 0 ? fallback : bits;
}

// Adds a float attribute of `components` per vertex, copied from `values`.
int add_float_attribute(draco::Mesh &mesh, draco::GeometryAttribute::Type type, int components,
                        const float *values, size_t num_vertices)
{
    draco::GeometryAttribute ga;
    ga.Init(type, nullptr, (uint8_t)components, draco::DT_FLOAT32, false,
            (int64_t)sizeof(float) * components, 0);
    int id = mesh.AddAttribute(ga, true, (uint32_t)num_vertices);
    draco::PointAttribute *attr = mesh.attribute(id);
    for (size_t v = 0; v < num_vertices; v++) {
        attr->SetAttributeValue(draco::AttributeValueIndex((uint32_t)v), values + components * v);
    }
    return id;
}

// Encodes the attributes given (normals, uvs, colors may be NULL) and the faces; ids, when
// not NULL, receives the unique id of each attribute (-1 for an absent one).
ins_io_status encode_arrays(ins_io_buffer *out, const float *positions, const float *normals,
                            const float *uvs, const float *colors, size_t num_vertices,
                            const uint32_t *faces, size_t num_faces,
                            const ins_io_draco_options *options, ins_io_draco_attribute_ids *ids)
{
    static const ins_io_draco_options defaults = {};
    const ins_io_draco_options &opt = options ? *options : defaults;
    int position_bits = bits_or_default(opt.position_bits, 14);
    int uv_bits = bits_or_default(opt.uv_bits, 12);
    int normal_bits = bits_or_default(opt.normal_bits, 10);
    int color_bits = bits_or_default(opt.color_bits, 10);
    if (position_bits < 1 || position_bits > 30 || uv_bits < 1 || uv_bits > 30 ||
        normal_bits < 1 || normal_bits > 30 || color_bits < 1 || color_bits > 30) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                           "draco: quantisation bits must be 1..30 (position %d, uv %d, "
                           "normal %d, color %d)",
                           position_bits, uv_bits, normal_bits, color_bits);
    }

    draco::Mesh dm;
    dm.set_num_points((uint32_t)num_vertices);
    // AddAttribute gives each attribute its index as unique id; read it back rather
    // than rely on that.
    auto add = [&](draco::GeometryAttribute::Type type, int components, const float *values) {
        if (!values) {
            return -1;
        }
        int id = add_float_attribute(dm, type, components, values, num_vertices);
        return (int)dm.attribute(id)->unique_id();
    };
    int position_id = add(draco::GeometryAttribute::POSITION, 3, positions);
    int normal_id = add(draco::GeometryAttribute::NORMAL, 3, normals);
    int texcoord_id = add(draco::GeometryAttribute::TEX_COORD, 2, uvs);
    int color_id = add(draco::GeometryAttribute::COLOR, 3, colors);
    dm.SetNumFaces(num_faces);
    for (size_t f = 0; f < num_faces; f++) {
        const uint32_t *t = faces + 3 * f;
        draco::Mesh::Face face = {draco::PointIndex(t[0]), draco::PointIndex(t[1]),
                                  draco::PointIndex(t[2])};
        dm.SetFace(draco::FaceIndex((uint32_t)f), face);
    }

    draco::Encoder encoder;
    encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, position_bits);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, uv_bits);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, normal_bits);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::COLOR, color_bits);
    encoder.SetEncodingMethod(opt.method == INS_IO_DRACO_METHOD_EDGEBREAKER
                                  ? draco::MESH_EDGEBREAKER_ENCODING
                                  : draco::MESH_SEQUENTIAL_ENCODING);
    draco::EncoderBuffer bytes;
    draco::Status result = encoder.EncodeMeshToBuffer(dm, &bytes);
    if (!result.ok()) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "draco: encoding failed: %s",
                           result.error_msg());
    }
    out->data = (uint8_t *)std::malloc(bytes.size() ? bytes.size() : 1);
    if (!out->data) {
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "draco: out of memory");
    }
    std::memcpy(out->data, bytes.data(), bytes.size());
    out->size = bytes.size();
    if (ids) {
        *ids = {position_id, normal_id, texcoord_id, color_id};
    }
    return INS_IO_STATUS_OK;
}

ins_io_status encode(ins_io_buffer *out, const ins_io_mesh *mesh,
                     const ins_io_draco_options *options)
{
    ins_io_status status = ins_io_mesh_check(mesh, "draco");
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    return encode_arrays(out, mesh->positions, nullptr, mesh->uvs, nullptr, mesh->num_vertices,
                         mesh->faces, mesh->num_faces, options, nullptr);
}

ins_io_status decode(ins_io_mesh *out, const uint8_t *data, size_t size, const char *what)
{
    draco::DecoderBuffer buffer;
    buffer.Init((const char *)data, size);
    auto type = draco::Decoder::GetEncodedGeometryType(&buffer);
    if (!type.ok()) {
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: not a Draco bitstream: %s", what,
                           type.status().error_msg());
    }
    if (type.value() != draco::TRIANGULAR_MESH) {
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: Draco data is a point cloud, not a mesh",
                           what);
    }
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok()) {
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: corrupt Draco mesh: %s", what,
                           decoded.status().error_msg());
    }
    const draco::Mesh &dm = *decoded.value();
    const draco::PointAttribute *pos = dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
    const draco::PointAttribute *uv = dm.GetNamedAttribute(draco::GeometryAttribute::TEX_COORD);
    if (!pos || pos->num_components() != 3 || dm.num_points() == 0 || dm.num_faces() == 0) {
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: Draco mesh has no 3-D positions or faces",
                           what);
    }
    bool with_uvs = uv && uv->num_components() == 2;
    ins_io_status status = ins_io_mesh_alloc(out, dm.num_points(), dm.num_faces(), with_uvs);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    for (uint32_t v = 0; v < dm.num_points(); v++) {
        draco::PointIndex p(v);
        bool ok = pos->ConvertValue<float>(pos->mapped_index(p), 3, out->positions + 3 * v);
        if (ok && with_uvs) {
            ok = uv->ConvertValue<float>(uv->mapped_index(p), 2, out->uvs + 2 * v);
        }
        if (!ok) {
            return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: bad attribute value at vertex %u",
                               what, (unsigned)v);
        }
    }
    for (uint32_t f = 0; f < dm.num_faces(); f++) {
        const draco::Mesh::Face &face = dm.face(draco::FaceIndex(f));
        for (int k = 0; k < 3; k++) {
            out->faces[3 * f + k] = face[k].value();
        }
    }
    // Draco's sequential decoder does not check that damaged indices stay in range.
    if (ins_io_mesh_check(out, what) != INS_IO_STATUS_OK) {
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: corrupt Draco mesh: face index out of range",
                           what);
    }
    return INS_IO_STATUS_OK;
}

} // namespace

extern "C" ins_io_status ins_io_draco_encode(ins_io_buffer *out, const ins_io_mesh *mesh,
                                             const ins_io_draco_options *options)
{
    INS_IO_ASSERT(out && mesh);
    std::memset(out, 0, sizeof *out);
    ins_io_status status = ins_io_guard("draco", [&] { return encode(out, mesh, options); });
    if (status != INS_IO_STATUS_OK) {
        ins_io_buffer_free(out);
    }
    return status;
}

extern "C" ins_io_status ins_io_draco_encode_attributes(
    ins_io_buffer *out, const float *positions, const float *normals, const float *uvs,
    const float *colors, size_t num_vertices, const uint32_t *faces, size_t num_faces,
    const ins_io_draco_options *options, ins_io_draco_attribute_ids *ids)
{
    INS_IO_ASSERT(out && positions && faces && ids);
    std::memset(out, 0, sizeof *out);
    ins_io_status status = ins_io_guard("draco", [&] {
        return encode_arrays(out, positions, normals, uvs, colors, num_vertices, faces, num_faces,
                             options, ids);
    });
    if (status != INS_IO_STATUS_OK) {
        ins_io_buffer_free(out);
    }
    return status;
}

extern "C" ins_io_status ins_io_draco_decode(ins_io_mesh *out, const uint8_t *data, size_t size)
{
    INS_IO_ASSERT(out && (data || size == 0));
    std::memset(out, 0, sizeof *out);
    ins_io_status status = ins_io_guard("draco", [&] { return decode(out, data, size, "draco"); });
    if (status != INS_IO_STATUS_OK) {
        ins_io_mesh_free(out);
    }
    return status;
}

extern "C" ins_io_status ins_io_draco_write(const char *path, const ins_io_mesh *mesh,
                                            const ins_io_draco_options *options)
{
    INS_IO_ASSERT(path && mesh);
    ins_io_buffer bytes;
    ins_io_status status = ins_io_draco_encode(&bytes, mesh, options);
    if (status == INS_IO_STATUS_OK) {
        status = ins_io_atomic_write(path, bytes.data, bytes.size);
        ins_io_buffer_free(&bytes);
    } else {
        // Name the file in the encoder's message (copied: ins_io_fail overwrites it).
        char why[512];
        std::snprintf(why, sizeof why, "%s", ins_io_last_error());
        status = ins_io_fail(status, "%s: %s", path, why);
    }
    return status;
}

extern "C" ins_io_status ins_io_draco_read(const char *path, ins_io_mesh *out)
{
    INS_IO_ASSERT(path && out);
    std::memset(out, 0, sizeof *out);
    ins_io_buffer bytes;
    ins_io_status status = ins_io_file_read(&bytes, path);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    status = ins_io_guard(path, [&] { return decode(out, bytes.data, bytes.size, path); });
    ins_io_buffer_free(&bytes);
    if (status != INS_IO_STATUS_OK) {
        ins_io_mesh_free(out);
    }
    return status;
}
