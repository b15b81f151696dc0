// Canonical-mesh clean-up: largest component, degenerate faces, unused vertices, and
// optional decimation with OpenMesh's Decimater; area-weighted vertex normals.
//
// The cheap steps work on the arrays: faces that repeat a vertex go first, then
// components (faces joined by shared vertices, as ins_mc_count_components counts them)
// by union-find. Zero-area faces cannot simply be deleted from a closed mesh (that
// would open a hole), so they are removed in OpenMesh by collapsing their shortest
// edge, or flipping their longest, which keeps the surface closed. Decimation runs
// ModQuadric (priority: quadric error) with ModNormalFlipping (no collapse may turn a
// face normal by more than max_normal_degrees); OpenMesh's own link-condition check
// (is_collapse_ok) refuses collapses that would make the mesh non-manifold. The result
// is then checked on the arrays, independently of OpenMesh: every edge used by exactly
// two faces in opposite directions.
//
// Output order: surviving vertices and faces keep their relative input order.
//
// OpenMesh's decimater writes to its global log only when face normals are missing,
// which we always request first; the half-edge mesh is only built from faces that
// cannot make add_face complain (see build_openmesh).
#include "ins_io_impl.h"

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <unordered_map>
#include <vector>

namespace {

using Mesh = OpenMesh::TriMesh_ArrayKernelT<>;

// A face whose area is below this fraction of its longest edge squared is degenerate
// (a needle or a cap): about a 1e-7 radian angle, below float resolution.
constexpr double kZeroAreaRatio = 1e-7;

struct Arrays {
    std::vector<float> positions; // [V, 3]
    std::vector<float> uvs;       // [V, 2] or empty
    std::vector<uint32_t> faces;  // [F, 3]
    size_t nv() const { return positions.size() / 3; }
    size_t nf() const { return faces.size() / 3; }
};

uint32_t find_root(std::vector<uint32_t> &parent, uint32_t x)
{
    while (parent[x] != x) {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    return x;
}

// Keeps the faces of the component with the most faces (ties: the one holding the
// lowest face index). Returns the number of components.
size_t keep_largest_component(Arrays &m, size_t *dropped_faces)
{
    std::vector<uint32_t> parent(m.nv());
    std::iota(parent.begin(), parent.end(), 0u);
    for (size_t f = 0; f < m.nf(); f++) {
        uint32_t a = find_root(parent, m.faces[3 * f]);
        for (int k = 1; k < 3; k++) {
            uint32_t b = find_root(parent, m.faces[3 * f + k]);
            if (a != b) {
                parent[std::max(a, b)] = std::min(a, b);
                a = std::min(a, b);
            }
        }
    }
    std::vector<size_t> size(m.nv(), 0);
    std::vector<size_t> first(m.nv(), SIZE_MAX);
    size_t components = 0;
    for (size_t f = 0; f < m.nf(); f++) {
        uint32_t r = find_root(parent, m.faces[3 * f]);
        if (size[r]++ == 0) {
            components++;
            first[r] = f;
        }
    }
    uint32_t best = 0;
    for (uint32_t r = 0; r < m.nv(); r++) {
        if (size[r] > size[best] || (size[r] == size[best] && size[r] > 0 && first[r] < first[best])) {
            best = r;
        }
    }
    std::vector<uint32_t> kept;
    kept.reserve(m.faces.size());
    for (size_t f = 0; f < m.nf(); f++) {
        if (find_root(parent, m.faces[3 * f]) == best) {
            kept.insert(kept.end(), m.faces.begin() + 3 * f, m.faces.begin() + 3 * f + 3);
        }
    }
    *dropped_faces += m.nf() - kept.size() / 3;
    m.faces.swap(kept);
    return components;
}

// Drops vertices no face uses, keeping the order of the rest.
size_t drop_unused_vertices(Arrays &m)
{
    std::vector<uint32_t> remap(m.nv(), UINT32_MAX);
    for (uint32_t v : m.faces) {
        remap[v] = 0;
    }
    uint32_t next = 0;
    for (size_t v = 0; v < m.nv(); v++) {
        if (remap[v] == 0) {
            remap[v] = next;
            std::memcpy(&m.positions[3 * next], &m.positions[3 * v], 3 * sizeof(float));
            if (!m.uvs.empty()) {
                std::memcpy(&m.uvs[2 * next], &m.uvs[2 * v], 2 * sizeof(float));
            }
            next++;
        }
    }
    size_t dropped = m.nv() - next;
    m.positions.resize(3 * (size_t)next);
    if (!m.uvs.empty()) {
        m.uvs.resize(2 * (size_t)next);
    }
    for (uint32_t &v : m.faces) {
        v = remap[v];
    }
    return dropped;
}

uint64_t edge_key(uint32_t a, uint32_t b)
{
    return (uint64_t)a << 32 | b;
}

// Counts edges not used exactly once in each direction (boundary, non-manifold or
// misoriented); 0 means closed and 2-manifold along edges.
size_t count_bad_edges(const Arrays &m)
{
    std::unordered_map<uint64_t, int> directed;
    directed.reserve(m.faces.size() * 2);
    for (size_t f = 0; f < m.nf(); f++) {
        for (int k = 0; k < 3; k++) {
            directed[edge_key(m.faces[3 * f + k], m.faces[3 * f + (k + 1) % 3])]++;
        }
    }
    size_t bad = 0;
    for (const auto &e : directed) {
        uint32_t a = (uint32_t)(e.first >> 32), b = (uint32_t)e.first;
        auto back = directed.find(edge_key(b, a));
        if (e.second != 1 || back == directed.end() || back->second != 1) {
            bad++;
        }
    }
    return bad;
}

double face_area_ratio(const Mesh &om, Mesh::FaceHandle fh)
{
    Mesh::Point p[3];
    int k = 0;
    for (Mesh::VertexHandle vh : om.fv_range(fh)) {
        p[k++] = om.point(vh);
    }
    double e[3][3], longest = 0;
    for (int i = 0; i < 3; i++) {
        for (int a = 0; a < 3; a++) {
            e[i][a] = (double)p[(i + 1) % 3][a] - p[i][a];
        }
        longest = std::max(longest, e[i][0] * e[i][0] + e[i][1] * e[i][1] + e[i][2] * e[i][2]);
    }
    double c0 = e[0][1] * e[1][2] - e[0][2] * e[1][1];
    double c1 = e[0][2] * e[1][0] - e[0][0] * e[1][2];
    double c2 = e[0][0] * e[1][1] - e[0][1] * e[1][0];
    double area2 = std::sqrt(c0 * c0 + c1 * c1 + c2 * c2);
    return longest > 0 ? area2 / longest : 0;
}

// Builds the half-edge mesh. Faces that would reuse a directed edge (a complex edge
// for OpenMesh) are left out and counted; the array steps before make them rare.
void build_openmesh(Mesh &om, const Arrays &m, size_t *dropped)
{
    om.request_vertex_status();
    om.request_edge_status();
    om.request_halfedge_status();
    om.request_face_status();
    om.request_face_normals();
    for (size_t v = 0; v < m.nv(); v++) {
        om.add_vertex(Mesh::Point(m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]));
    }
    std::unordered_map<uint64_t, int> used;
    used.reserve(m.faces.size());
    for (size_t f = 0; f < m.nf(); f++) {
        const uint32_t *t = &m.faces[3 * f];
        bool ok = true;
        for (int k = 0; k < 3; k++) {
            ok = ok && used.find(edge_key(t[k], t[(k + 1) % 3])) == used.end();
        }
        Mesh::FaceHandle fh;
        if (ok) {
            fh = om.add_face(om.vertex_handle(t[0]), om.vertex_handle(t[1]), om.vertex_handle(t[2]));
        }
        if (!fh.is_valid()) {
            (*dropped)++;
            continue;
        }
        for (int k = 0; k < 3; k++) {
            used[edge_key(t[k], t[(k + 1) % 3])] = 1;
        }
    }
}

// Removes zero-area faces by collapsing their shortest edge or flipping their longest;
// a face neither can fix is deleted. Returns how many faces were degenerate.
size_t fix_zero_area(Mesh &om)
{
    size_t fixed = 0;
    for (int pass = 0; pass < 10; pass++) {
        // Count first: one collapse can remove several degenerate faces at once.
        size_t found = 0;
        for (Mesh::FaceHandle fh : om.faces()) {
            found += face_area_ratio(om, fh) <= kZeroAreaRatio;
        }
        if (found == 0) {
            break;
        }
        for (Mesh::FaceHandle fh : om.faces()) {
            if (om.status(fh).deleted() || face_area_ratio(om, fh) > kZeroAreaRatio) {
                continue;
            }
            Mesh::HalfedgeHandle shortest, longest;
            double lo = INFINITY, hi = -1;
            for (Mesh::HalfedgeHandle he : om.fh_range(fh)) {
                double len = om.calc_edge_length(he);
                if (len < lo) {
                    lo = len, shortest = he;
                }
                if (len > hi) {
                    hi = len, longest = he;
                }
            }
            // A needle: collapse the short edge. A cap (no short edge): flip the long one.
            if (lo <= 0.1 * hi && om.is_collapse_ok(shortest)) {
                om.collapse(shortest);
            } else if (om.is_collapse_ok(om.opposite_halfedge_handle(shortest)) && lo <= 0.1 * hi) {
                om.collapse(om.opposite_halfedge_handle(shortest));
            } else if (!om.is_boundary(om.edge_handle(longest)) && om.is_flip_ok(om.edge_handle(longest))) {
                om.flip(om.edge_handle(longest));
            } else if (om.is_collapse_ok(shortest)) {
                om.collapse(shortest);
            } else {
                om.delete_face(fh, true);
            }
        }
        fixed += found;
    }
    return fixed;
}

// Copies the live part of `om` into `m`, in handle order (input order).
void read_back(const Mesh &om, Arrays &m)
{
    std::vector<uint32_t> remap(om.n_vertices(), UINT32_MAX);
    std::vector<float> positions, uvs;
    uint32_t next = 0;
    for (size_t v = 0; v < om.n_vertices(); v++) {
        Mesh::VertexHandle vh = om.vertex_handle((unsigned)v);
        if (om.status(vh).deleted() || om.is_isolated(vh)) {
            continue;
        }
        remap[v] = next++;
        const Mesh::Point &p = om.point(vh);
        positions.insert(positions.end(), p.data(), p.data() + 3);
        if (!m.uvs.empty()) {
            uvs.insert(uvs.end(), &m.uvs[2 * v], &m.uvs[2 * v] + 2);
        }
    }
    std::vector<uint32_t> faces;
    faces.reserve(3 * om.n_faces());
    for (size_t f = 0; f < om.n_faces(); f++) {
        Mesh::FaceHandle fh = om.face_handle((unsigned)f);
        if (om.status(fh).deleted()) {
            continue;
        }
        for (Mesh::VertexHandle vh : om.fv_range(fh)) {
            faces.push_back(remap[vh.idx()]);
        }
    }
    m.positions.swap(positions);
    m.uvs.swap(uvs);
    m.faces.swap(faces);
}

bool has_zero_area(const Arrays &m)
{
    for (size_t f = 0; f < m.nf(); f++) {
        double e[3][3], longest = 0;
        for (int i = 0; i < 3; i++) {
            const float *p = &m.positions[3 * m.faces[3 * f + i]];
            const float *q = &m.positions[3 * m.faces[3 * f + (i + 1) % 3]];
            for (int a = 0; a < 3; a++) {
                e[i][a] = (double)q[a] - p[a];
            }
            longest = std::max(longest, e[i][0] * e[i][0] + e[i][1] * e[i][1] + e[i][2] * e[i][2]);
        }
        double c0 = e[0][1] * e[1][2] - e[0][2] * e[1][1];
        double c1 = e[0][2] * e[1][0] - e[0][0] * e[1][2];
        double c2 = e[0][0] * e[1][1] - e[0][1] * e[1][0];
        if (!(std::sqrt(c0 * c0 + c1 * c1 + c2 * c2) > kZeroAreaRatio * longest)) {
            return true;
        }
    }
    return false;
}

ins_io_status store(ins_io_mesh *mesh, const Arrays &m)
{
    ins_io_mesh out;
    ins_io_status status = ins_io_mesh_alloc(&out, m.nv(), m.nf(), !m.uvs.empty());
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    std::memcpy(out.positions, m.positions.data(), m.positions.size() * sizeof(float));
    if (!m.uvs.empty()) {
        std::memcpy(out.uvs, m.uvs.data(), m.uvs.size() * sizeof(float));
    }
    std::memcpy(out.faces, m.faces.data(), m.faces.size() * sizeof(uint32_t));
    ins_io_mesh_free(mesh);
    *mesh = out;
    return INS_IO_STATUS_OK;
}

ins_io_status clean(ins_io_mesh *mesh, const ins_io_clean_options &opt, ins_io_clean_report &rep)
{
    Arrays m;
    m.positions.assign(mesh->positions, mesh->positions + 3 * mesh->num_vertices);
    if (mesh->uvs) {
        m.uvs.assign(mesh->uvs, mesh->uvs + 2 * mesh->num_vertices);
    }
    m.faces.reserve(3 * mesh->num_faces);
    for (size_t f = 0; f < mesh->num_faces; f++) {
        const uint32_t *t = mesh->faces + 3 * f;
        if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) {
            rep.degenerate_faces++;
            continue;
        }
        m.faces.insert(m.faces.end(), t, t + 3);
    }
    if (m.faces.empty()) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "mesh clean: every one of %zu faces repeats a vertex",
                           mesh->num_faces);
    }
    rep.components = opt.keep_all_components ? 0 : keep_largest_component(m, &rep.component_faces_dropped);
    rep.unused_vertices_dropped = drop_unused_vertices(m);

    const bool decimate = opt.target_vertices > 0 && opt.target_vertices < m.nv();
    if (decimate || has_zero_area(m)) {
        Mesh om;
        build_openmesh(om, m, &rep.nonmanifold_faces_dropped);
        rep.degenerate_faces += fix_zero_area(om);
        if (decimate) {
            size_t boundary = 0;
            for (Mesh::EdgeHandle eh : om.edges()) {
                boundary += !om.status(eh).deleted() && om.is_boundary(eh);
            }
            if (boundary > 0) {
                return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                                   "mesh clean: cannot decimate an open mesh (%zu boundary edges); "
                                   "decimation needs a closed surface", boundary);
            }
            om.update_face_normals();
            using Decimater = OpenMesh::Decimater::DecimaterT<Mesh>;
            Decimater decimater(om);
            OpenMesh::Decimater::ModQuadricT<Mesh>::Handle quadric;
            OpenMesh::Decimater::ModNormalFlippingT<Mesh>::Handle flipping;
            decimater.add(quadric);
            decimater.add(flipping);
            decimater.module(quadric).unset_max_err();
            decimater.module(flipping).set_max_normal_deviation(
                opt.max_normal_degrees > 0 ? opt.max_normal_degrees : 45.0f);
            if (!decimater.initialize()) {
                return ins_io_fail(INS_IO_STATUS_INTERNAL, "mesh clean: OpenMesh's decimater did not start");
            }
            decimater.decimate_to(opt.target_vertices);
            rep.degenerate_faces += fix_zero_area(om);
        }
        read_back(om, m);
        if (m.faces.empty()) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "mesh clean: no faces left");
        }
        if (decimate) {
            size_t bad = count_bad_edges(m);
            if (bad > 0) {
                return ins_io_fail(INS_IO_STATUS_INTERNAL,
                                   "mesh clean: decimation left %zu edges not shared by exactly two "
                                   "faces; the mesh is no longer watertight", bad);
            }
        }
    }
    rep.vertices = m.nv();
    rep.faces = m.nf();
    return store(mesh, m);
}

} // namespace

extern "C" ins_io_status ins_io_mesh_clean(ins_io_mesh *mesh, const ins_io_clean_options *options,
                                           ins_io_clean_report *report)
{
    INS_IO_ASSERT(mesh);
    ins_io_status status = ins_io_mesh_check(mesh, "mesh clean");
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    for (size_t i = 0; i < 3 * mesh->num_vertices; i++) {
        if (!std::isfinite(mesh->positions[i])) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "mesh clean: vertex %zu is not finite", i / 3);
        }
    }
    ins_io_clean_options opt = {};
    if (options) {
        opt = *options;
    }
    ins_io_clean_report rep = {};
    status = ins_io_guard("mesh clean", [&] { return clean(mesh, opt, rep); });
    if (report) {
        *report = rep;
    }
    return status;
}

extern "C" ins_io_status ins_io_mesh_normals(float *out_normals, const ins_io_mesh *mesh)
{
    INS_IO_ASSERT(out_normals && mesh);
    ins_io_status status = ins_io_mesh_check(mesh, "mesh normals");
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    std::vector<double> acc(3 * mesh->num_vertices, 0.0);
    for (size_t f = 0; f < mesh->num_faces; f++) {
        const uint32_t *t = mesh->faces + 3 * f;
        const float *a = mesh->positions + 3 * t[0], *b = mesh->positions + 3 * t[1];
        const float *c = mesh->positions + 3 * t[2];
        double e1[3], e2[3];
        for (int k = 0; k < 3; k++) {
            e1[k] = (double)b[k] - a[k];
            e2[k] = (double)c[k] - a[k];
        }
        // |cross| is twice the area: the sum weights each face by its area.
        double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                       e1[0] * e2[1] - e1[1] * e2[0]};
        for (int k = 0; k < 3; k++) {
            for (int a2 = 0; a2 < 3; a2++) {
                acc[3 * t[k] + a2] += n[a2];
            }
        }
    }
    for (size_t v = 0; v < mesh->num_vertices; v++) {
        double *n = &acc[3 * v];
        double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int k = 0; k < 3; k++) {
            out_normals[3 * v + k] = len > 0 && std::isfinite(len) ? (float)(n[k] / len) : (k == 2 ? 1.0f : 0.0f);
        }
    }
    return INS_IO_STATUS_OK;
}
