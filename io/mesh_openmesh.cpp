// PLY and OBJ triangle meshes through OpenMesh.
//
// OpenMesh builds a half-edge mesh while reading or before writing. Two habits of
// its importer would change a mesh silently: it drops faces that repeat a vertex,
// and it splits faces that would make an edge non-manifold onto fresh copies of
// their vertices. It reports both only on its global log stream omerr(), so we
// capture that stream during each call and turn any error it prints (anything but
// a "Warning!") into a failure. Its readers also crash or hang on some malformed
// files, which mesh_precheck.c turns away before OpenMesh sees them.
#include "ins_io_impl.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <strings.h>

#include <cmath>
#include <cstring>
#include <mutex>
#include <sstream>
#include <string>

namespace {

using Mesh = OpenMesh::TriMesh_ArrayKernelT<>;

// omerr()/omlog() are process-wide, so one call at a time touches them.
std::mutex openmesh_lock;

// Points omerr() and omlog() at private buffers for its lifetime. Swapping the
// stream buffer (rather than OpenMesh's connect/disconnect) allocates nothing that
// could leak and keeps OpenMesh's messages off our standard error.
class LogCapture {
  public:
    LogCapture()
        : old_err_(omerr().rdbuf(err_.rdbuf())),
          old_log_(omlog().rdbuf(log_.rdbuf()))
    {
    }
    ~LogCapture()
    {
        omerr().rdbuf(old_err_);
        omlog().rdbuf(old_log_);
    }
    LogCapture(const LogCapture &) = delete;
    LogCapture &operator=(const LogCapture &) = delete;

    // The first line OpenMesh wrote to omerr() that is not a "Warning!" (such as a
    // missing .mtl beside an OBJ, which does not change the mesh), or "" if none.
    std::string first_error() const
    {
        std::istringstream lines(err_.str());
        for (std::string line; std::getline(lines, line);) {
            size_t start = line.find_first_not_of(" \t\r");
            if (start != std::string::npos && line.compare(start, 7, "Warning") != 0) {
                return line.substr(start);
            }
        }
        return "";
    }

  private:
    std::ostringstream err_;
    std::ostringstream log_;
    std::streambuf *old_err_;
    std::streambuf *old_log_;
};

enum class Format { PLY, OBJ, UNKNOWN };

Format format_of(const char *path)
{
    const char *dot = std::strrchr(path, '.');
    if (dot && strcasecmp(dot, ".ply") == 0) {
        return Format::PLY;
    }
    if (dot && strcasecmp(dot, ".obj") == 0) {
        return Format::OBJ;
    }
    return Format::UNKNOWN;
}

ins_io_status write_mesh(const char *path, const ins_io_mesh *mesh)
{
    Format format = format_of(path);
    if (format == Format::UNKNOWN) {
        return ins_io_fail(INS_IO_STATUS_UNSUPPORTED,
                           "%s: unknown mesh format (use .ply or .obj)", path);
    }
    ins_io_status status = ins_io_mesh_check(mesh, path);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }

    if (format == Format::OBJ) {
        // Text cannot carry nan or inf in a form OpenMesh (or most tools) read back.
        size_t n = 3 * mesh->num_vertices;
        for (size_t i = 0; i < n + (mesh->uvs ? 2 * mesh->num_vertices : 0); i++) {
            float x = i < n ? mesh->positions[i] : mesh->uvs[i - n];
            if (!std::isfinite(x)) {
                return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                                   "%s: vertex %zu is not finite; OBJ cannot store it", path,
                                   i < n ? i / 3 : (i - n) / 2);
            }
        }
    }

    std::lock_guard<std::mutex> lock(openmesh_lock);
    LogCapture log;
    Mesh om;
    OpenMesh::IO::Options options;
    if (mesh->uvs) {
        om.request_vertex_texcoords2D();
        options += OpenMesh::IO::Options::VertexTexCoord;
    }
    for (size_t v = 0; v < mesh->num_vertices; v++) {
        const float *p = mesh->positions + 3 * v;
        Mesh::VertexHandle vh = om.add_vertex(Mesh::Point(p[0], p[1], p[2]));
        if (mesh->uvs) {
            om.set_texcoord2D(vh, Mesh::TexCoord2D(mesh->uvs[2 * v], mesh->uvs[2 * v + 1]));
        }
    }
    for (size_t f = 0; f < mesh->num_faces; f++) {
        const uint32_t *t = mesh->faces + 3 * f;
        Mesh::FaceHandle fh = om.add_face(om.vertex_handle(t[0]), om.vertex_handle(t[1]),
                                          om.vertex_handle(t[2]));
        if (!fh.is_valid()) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                               "%s: face %zu (%u %u %u) repeats a vertex or makes an edge "
                               "non-manifold; OpenMesh cannot store it",
                               path, f, (unsigned)t[0], (unsigned)t[1], (unsigned)t[2]);
        }
    }

    // Serialise in memory, then write through the atomic file: OpenMesh picks its
    // writer from the file name's extension, which the temporary name lacks.
    std::ostringstream bytes(std::ios::out | std::ios::binary);
    const char *ext = format == Format::PLY ? ".ply" : ".obj";
    if (format == Format::PLY) {
        options += OpenMesh::IO::Options::Binary;
        options += OpenMesh::IO::Options::LSB;
    }
    // 9 significant digits read back as the same float (only OBJ is text).
    if (!OpenMesh::IO::write_mesh(om, bytes, ext, options, 9)) {
        std::string why = log.first_error();
        return ins_io_fail(INS_IO_STATUS_INTERNAL, "%s: OpenMesh could not write it%s%s", path,
                           why.empty() ? "" : ": ", why.c_str());
    }
    const std::string data = bytes.str();
    return ins_io_atomic_write(path, data.data(), data.size());
}

ins_io_status read_mesh(const char *path, ins_io_mesh *out)
{
    std::memset(out, 0, sizeof *out);
    if (format_of(path) == Format::UNKNOWN) {
        return ins_io_fail(INS_IO_STATUS_UNSUPPORTED,
                           "%s: unknown mesh format (use .ply or .obj)", path);
    }
    // OpenMesh's readers trust their input; keep malformed files away from them.
    ins_io_status status = ins_io_mesh_precheck(path, format_of(path) == Format::PLY);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }

    std::lock_guard<std::mutex> lock(openmesh_lock);
    LogCapture log;
    Mesh om;
    om.request_vertex_texcoords2D();
    OpenMesh::IO::Options options = OpenMesh::IO::Options::VertexTexCoord;
    bool ok = OpenMesh::IO::read_mesh(om, path, options);
    std::string why = log.first_error();
    if (!ok || !why.empty()) {
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: not a readable mesh%s%s", path,
                           why.empty() ? "" : ": ", why.c_str());
    }
    if (om.n_vertices() == 0 || om.n_faces() == 0) {
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: no triangles (%zu vertices, %zu faces)",
                           path, om.n_vertices(), om.n_faces());
    }

    bool with_uvs = options.check(OpenMesh::IO::Options::VertexTexCoord);
    status = ins_io_mesh_alloc(out, om.n_vertices(), om.n_faces(), with_uvs);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    for (Mesh::VertexHandle vh : om.vertices()) {
        const Mesh::Point &p = om.point(vh);
        std::memcpy(out->positions + 3 * vh.idx(), p.data(), 3 * sizeof(float));
        if (with_uvs) {
            const Mesh::TexCoord2D &uv = om.texcoord2D(vh);
            std::memcpy(out->uvs + 2 * vh.idx(), uv.data(), 2 * sizeof(float));
        }
    }
    for (Mesh::FaceHandle fh : om.faces()) {
        uint32_t *t = out->faces + 3 * fh.idx();
        int k = 0;
        for (Mesh::VertexHandle vh : om.fv_range(fh)) {
            t[k++] = (uint32_t)vh.idx();
        }
    }
    return INS_IO_STATUS_OK;
}

} // namespace

extern "C" ins_io_status ins_io_mesh_write(const char *path, const ins_io_mesh *mesh)
{
    INS_IO_ASSERT(path && mesh);
    return ins_io_guard(path, [&] { return write_mesh(path, mesh); });
}

extern "C" ins_io_status ins_io_mesh_read(const char *path, ins_io_mesh *out)
{
    INS_IO_ASSERT(path && out);
    std::memset(out, 0, sizeof *out);
    ins_io_status status = ins_io_guard(path, [&] { return read_mesh(path, out); });
    if (status != INS_IO_STATUS_OK) {
        ins_io_mesh_free(out);
    }
    return status;
}
