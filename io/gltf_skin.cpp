// Loading a skinned glTF 2.0 character with TinyGLTF: mesh, skin weights, skeleton,
// base-colour texture and one animation sampled at a fixed rate.
//
// Linking: as gltf_probe.cpp explains, Debian's libtinygltf.so is the implementation
// (no TINYGLTF_IMPLEMENTATION here) and libdraco.so exports a second, incompatible
// copy of its symbols, so ins::gltf must precede ins::draco on the link line;
// check_linkage() refuses to run otherwise.
//
// Spaces: the glTF spec places a skinned vertex v at G_joint IBM v in the scene (G: global
// node transforms; the skinned mesh node's own transform is ignored), and the scene is in
// metres with +Y up. Everything here is in scene space, so a character exported with its
// armature scaled or turned to Y-up stands at its true size: the mesh is bound at
// M v, where M = G_root IBM_root maps the file's bind space into the scene by the skeleton
// root's default pose; a joint's rest transform is then M IBM^-1 and its scene-space
// inverse bind matrix IBM M^-1, so B = G(t) IBM M^-1 takes a rest point M v to G(t) IBM v.
//
// Errors inside the loader throw gltf_error after ins_io_fail has recorded the
// message; the extern "C" function catches it (and everything else) at the boundary.
#include "skeleton_impl.h"

#include "gltf_common.h"


#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace {

// glTF's joint indices are 16-bit at most (JOINTS_n is ubyte or ushort).
constexpr size_t max_joints = 65535;
// A cap on sampled frames, against a corrupt key time like 1e30.
constexpr double max_frames = 1e6;
constexpr double default_fps = 30.0;

struct gltf_error {
    ins_io_status status;
};

[[noreturn]] __attribute__((format(printf, 2, 3))) void fail(ins_io_status status,
                                                             const char *format, ...)
{
    char message[400];
    va_list args;
    va_start(args, format);
    std::vsnprintf(message, sizeof message, format, args);
    va_end(args);
    throw gltf_error{ins_io_fail(status, "%s", message)};
}

using ins_gltf::check_linkage;
using ins_gltf::first_line;
using ins_gltf::decode_image;
using ins_gltf::skip_image;

using ins_gltf::affine;
using ins_gltf::from_trs;
using ins_gltf::identity;
using ins_gltf::normalise_quaternion;

// ------------------------------------------------------------ the loader

struct loader {
    const char *path;
    tinygltf::Model model;

    // --------------------------------------------------------- accessors

    static size_t component_size(int type)
    {
        switch (type) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
        default: return 0;
        }
    }

    static double component_value(const unsigned char *p, int type, bool normalized)
    {
        switch (type) {
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
            int8_t v;
            std::memcpy(&v, p, 1);
            return normalized ? std::max(v / 127.0, -1.0) : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0 : p[0];
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            int16_t v;
            std::memcpy(&v, p, 2);
            return normalized ? std::max(v / 32767.0, -1.0) : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t v;
            std::memcpy(&v, p, 2);
            return normalized ? v / 65535.0 : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            uint32_t v;
            std::memcpy(&v, p, 4);
            return v;
        }
        default: {
            float v;
            std::memcpy(&v, p, 4);
            return v;
        }
        }
    }

    // The bytes [offset, offset + (count - 1) * stride + element) of buffer view
    // `view`, checked to lie inside it and its buffer.
    const unsigned char *view_bytes(int view, size_t offset, size_t count, size_t stride,
                                    size_t element, const char *what) const
    {
        if (view < 0 || (size_t)view >= model.bufferViews.size()) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: %s refers to buffer view %d of %zu", path, what,
                 view, model.bufferViews.size());
        }
        const tinygltf::BufferView &bv = model.bufferViews[(size_t)view];
        if (bv.buffer < 0 || (size_t)bv.buffer >= model.buffers.size()) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: buffer view %d refers to buffer %d of %zu", path,
                 view, bv.buffer, model.buffers.size());
        }
        const std::vector<unsigned char> &data = model.buffers[(size_t)bv.buffer].data;
        if (bv.byteOffset > data.size() || bv.byteLength > data.size() - bv.byteOffset) {
            fail(INS_IO_STATUS_BAD_FILE,
                 "%s: buffer view %d (%zu bytes at %zu) lies outside its buffer of %zu bytes",
                 path, view, bv.byteLength, bv.byteOffset, data.size());
        }
        if (count > 0 && (offset > bv.byteLength || element > bv.byteLength - offset ||
                          (count - 1) > (bv.byteLength - offset - element) / stride)) {
            fail(INS_IO_STATUS_BAD_FILE,
                 "%s: %s (%zu elements of %zu bytes, stride %zu, at %zu) overruns buffer view "
                 "%d of %zu bytes",
                 path, what, count, element, stride, offset, view, bv.byteLength);
        }
        return data.data() + bv.byteOffset + offset;
    }

    // Accessor `index` as doubles, [count, components], with normalised integers
    // mapped to [0, 1] or [-1, 1] and sparse substitutions applied. `types` lists the
    // component types allowed; `type` the element type (TINYGLTF_TYPE_*).
    std::vector<double> read_accessor(int index, int type, std::initializer_list<int> types,
                                      const char *what, size_t *count_out) const
    {
        if (index < 0 || (size_t)index >= model.accessors.size()) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: %s refers to accessor %d of %zu", path, what, index,
                 model.accessors.size());
        }
        const tinygltf::Accessor &acc = model.accessors[(size_t)index];
        if (acc.type != type) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: %s (accessor %d) has element type %d, expected %d",
                 path, what, index, acc.type, type);
        }
        if (std::find(types.begin(), types.end(), acc.componentType) == types.end()) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: %s (accessor %d) has component type %d, which it "
                 "may not have", path, what, index, acc.componentType);
        }
        size_t ncomp = (size_t)tinygltf::GetNumComponentsInType((uint32_t)type);
        size_t csize = component_size(acc.componentType);
        size_t element = ncomp * csize, count = acc.count;
        if (count > (size_t)1 << 28) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: %s (accessor %d) claims %zu elements", path, what,
                 index, count);
        }
        std::vector<double> out(count * ncomp, 0.0);
        if (acc.bufferView >= 0) {
            size_t stride = element;
            if ((size_t)acc.bufferView < model.bufferViews.size() &&
                model.bufferViews[(size_t)acc.bufferView].byteStride != 0) {
                stride = model.bufferViews[(size_t)acc.bufferView].byteStride;
            }
            if (stride < element) {
                fail(INS_IO_STATUS_BAD_FILE, "%s: %s (accessor %d) has stride %zu below its "
                     "element size %zu", path, what, index, stride, element);
            }
            const unsigned char *p =
                view_bytes(acc.bufferView, acc.byteOffset, count, stride, element, what);
            for (size_t i = 0; i < count; i++) {
                for (size_t c = 0; c < ncomp; c++) {
                    out[i * ncomp + c] = component_value(p + i * stride + c * csize,
                                                         acc.componentType, acc.normalized);
                }
            }
        } else if (!acc.sparse.isSparse) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: %s (accessor %d) has no data", path, what, index);
        }
        if (acc.sparse.isSparse) {
            size_t n = acc.sparse.count > 0 ? (size_t)acc.sparse.count : 0;
            int itype = acc.sparse.indices.componentType;
            size_t isize = component_size(itype);
            if (n > count || isize == 0 || itype == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                itype == TINYGLTF_COMPONENT_TYPE_BYTE || itype == TINYGLTF_COMPONENT_TYPE_SHORT ||
                acc.sparse.indices.byteOffset < 0 || acc.sparse.values.byteOffset < 0) {
                fail(INS_IO_STATUS_BAD_FILE, "%s: %s (accessor %d) has a bad sparse part", path,
                     what, index);
            }
            const unsigned char *ip =
                view_bytes(acc.sparse.indices.bufferView, (size_t)acc.sparse.indices.byteOffset,
                           n, isize, isize, what);
            const unsigned char *vp =
                view_bytes(acc.sparse.values.bufferView, (size_t)acc.sparse.values.byteOffset, n,
                           element, element, what);
            for (size_t k = 0; k < n; k++) {
                double at = component_value(ip + k * isize, itype, false);
                if (at >= (double)count) {
                    fail(INS_IO_STATUS_BAD_FILE, "%s: %s (accessor %d) has a sparse index %.0f "
                         "beyond its %zu elements", path, what, index, at, count);
                }
                for (size_t c = 0; c < ncomp; c++) {
                    out[(size_t)at * ncomp + c] = component_value(
                        vp + k * element + c * csize, acc.componentType, acc.normalized);
                }
            }
        }
        for (double v : out) {
            if (!std::isfinite(v)) {
                fail(INS_IO_STATUS_BAD_FILE, "%s: %s (accessor %d) holds a non-finite value",
                     path, what, index);
            }
        }
        *count_out = count;
        return out;
    }

    // ----------------------------------------------------------- nodes

    // The node hierarchy as stored (gltf_nodes.cpp, shared with gltf_read_mesh.cpp).
    ins_gltf::node_tree nodes;
    std::vector<int> &parent = nodes.parent;           // [nodes] -1 for a scene root
    std::vector<affine> &node_default = nodes.local;   // [nodes] without animation
    using trs = ins_gltf::node_trs;
    std::vector<trs> &node_trs = nodes.trs;            // [nodes] matrix nodes: is_matrix

    affine from_column_major(const double *m, const char *what, int index) const
    {
        affine a{};
        ins_io_status st = ins_gltf::from_column_major(&a, m, path, what, index);
        if (st != INS_IO_STATUS_OK) {
            throw gltf_error{st};
        }
        return a;
    }

    void read_nodes()
    {
        ins_io_status st = ins_gltf::read_node_tree(&nodes, model, path);
        if (st != INS_IO_STATUS_OK) {
            throw gltf_error{st};
        }
    }

    affine global_default(int node) const { return nodes.world(node); }

    // ----------------------------------------------------------- skin

    int mesh_node = -1;
    std::vector<int> joint_node;   // [J] glTF node, skeleton order
    std::vector<int> joint_parent; // [J] skeleton order
    std::vector<int> skin_to_skel; // [J] skin index -> skeleton index
    std::vector<affine> ibm;       // [J] skeleton order
    affine bind_to_scene{}, scene_to_bind{}; // M and M^-1 (see the top of the file)

    void find_mesh_node()
    {
        for (size_t i = 0; i < model.nodes.size(); i++) {
            if (model.nodes[i].mesh >= 0 && model.nodes[i].skin >= 0) {
                mesh_node = (int)i;
                break;
            }
        }
        if (mesh_node < 0) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: no skinned mesh (no node has both a mesh and a "
                 "skin; %zu skins, %zu meshes)", path, model.skins.size(), model.meshes.size());
        }
        const tinygltf::Node &node = model.nodes[(size_t)mesh_node];
        if ((size_t)node.mesh >= model.meshes.size() || (size_t)node.skin >= model.skins.size()) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: node %d refers to mesh %d and skin %d, which do "
                 "not exist", path, mesh_node, node.mesh, node.skin);
        }
    }

    void read_skin()
    {
        const tinygltf::Skin &skin = model.skins[(size_t)model.nodes[(size_t)mesh_node].skin];
        size_t num = skin.joints.size(), n = model.nodes.size();
        if (num == 0 || num > max_joints) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: skin '%s' has %zu joints (1 .. %zu)", path,
                 skin.name.c_str(), num, max_joints);
        }
        std::vector<int> joint_of_node(n, -1);
        for (size_t k = 0; k < num; k++) {
            int node = skin.joints[k];
            if (node < 0 || (size_t)node >= n) {
                fail(INS_IO_STATUS_BAD_FILE, "%s: skin joint %zu is node %d of %zu", path, k, node,
                     n);
            }
            if (joint_of_node[(size_t)node] >= 0) {
                fail(INS_IO_STATUS_BAD_FILE, "%s: node %d is listed twice in the skin", path,
                     node);
            }
            joint_of_node[(size_t)node] = (int)k;
        }
        // Parents in skin order: the nearest ancestor that is a joint.
        std::vector<int> skin_parent(num, -1), depth(num, 0);
        bool ordered = true;
        for (size_t k = 0; k < num; k++) {
            for (int a = parent[(size_t)skin.joints[k]]; a >= 0; a = parent[(size_t)a]) {
                depth[k]++;
                if (skin_parent[k] < 0 && joint_of_node[(size_t)a] >= 0) {
                    skin_parent[k] = joint_of_node[(size_t)a];
                }
            }
            ordered = ordered && skin_parent[k] < (int)k;
        }
        // Skeleton order: the skin's, or by depth (stable) when it lists a child first.
        std::vector<int> order(num);
        for (size_t k = 0; k < num; k++) {
            order[k] = (int)k;
        }
        if (!ordered) {
            std::stable_sort(order.begin(), order.end(),
                             [&](int a, int b) { return depth[(size_t)a] < depth[(size_t)b]; });
        }
        skin_to_skel.assign(num, -1);
        for (size_t j = 0; j < num; j++) {
            skin_to_skel[(size_t)order[j]] = (int)j;
        }
        joint_node.resize(num);
        joint_parent.resize(num);
        for (size_t j = 0; j < num; j++) {
            int k = order[j];
            joint_node[j] = skin.joints[(size_t)k];
            joint_parent[j] = skin_parent[(size_t)k] < 0 ? -1 : skin_to_skel[(size_t)skin_parent[(size_t)k]];
        }
        // Inverse bind matrices (identity when absent, as the spec says).
        ibm.assign(num, identity());
        if (skin.inverseBindMatrices >= 0) {
            size_t count;
            std::vector<double> m = read_accessor(skin.inverseBindMatrices, TINYGLTF_TYPE_MAT4,
                                                  {TINYGLTF_COMPONENT_TYPE_FLOAT},
                                                  "the inverse bind matrices", &count);
            if (count < num) {
                fail(INS_IO_STATUS_BAD_FILE, "%s: %zu inverse bind matrices for %zu joints", path,
                     count, num);
            }
            for (size_t k = 0; k < num; k++) {
                ibm[(size_t)skin_to_skel[k]] =
                    from_column_major(m.data() + 16 * k, "inverse bind matrix", (int)k);
            }
        }
        // Skeleton joint 0 is a root (parents come first).
        bind_to_scene = global_default(joint_node[0]) * ibm[0];
        if (!ins_io_affine_invert(scene_to_bind.m, bind_to_scene.m)) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: the root joint's default transform times its "
                 "inverse bind matrix is singular", path);
        }
    }

    // The joint's local transform in the skeleton from node-local transforms: the
    // nodes from the joint up to (not including) its parent joint's node; for a
    // root, every node above it (scene space).
    affine joint_local(size_t j, const std::vector<affine> &node_local) const
    {
        int stop = joint_parent[j] >= 0 ? joint_node[(size_t)joint_parent[j]] : -1;
        affine l = node_local[(size_t)joint_node[j]];
        for (int a = parent[(size_t)joint_node[j]]; a != stop; a = parent[(size_t)a]) {
            l = node_local[(size_t)a] * l;
        }
        return l;
    }

    void make_skeleton(ins_io_gltf_character *out)
    {
        size_t num = joint_node.size();
        ins_io_skeleton *s = &out->skeleton;
        if (ins_io_skeleton_alloc(s, (int)num) != INS_IO_STATUS_OK) {
            throw std::bad_alloc();
        }
        std::vector<affine> rest(num);
        for (size_t j = 0; j < num; j++) {
            affine bind{};
            if (!ins_io_affine_invert(bind.m, ibm[j].m)) {
                fail(INS_IO_STATUS_BAD_FILE, "%s: joint node %d has a singular inverse bind "
                     "matrix", path, joint_node[j]);
            }
            rest[j] = bind_to_scene * bind;
        }
        for (size_t j = 0; j < num; j++) {
            const std::string &name = model.nodes[(size_t)joint_node[j]].name;
            std::string fallback = "node" + std::to_string(joint_node[j]);
            const std::string &use = name.empty() ? fallback : name;
            if (ins_io_skeleton_set_name(s, (int)j, use.data(), use.size()) != INS_IO_STATUS_OK) {
                throw std::bad_alloc();
            }
            s->parents[j] = joint_parent[j];
            affine local = rest[j];
            if (joint_parent[j] >= 0) {
                affine inv{};
                ins_io_affine_invert(inv.m, rest[(size_t)joint_parent[j]].m); // invertible: checked
                local = inv * rest[j];
            }
            ins_io_affine_to_float(s->rest_local + 12 * j, local.m);
            ins_io_affine_to_float(s->rest_global + 12 * j, rest[j].m);
            for (int i = 0; i < 3; i++) {
                s->rest_joints[3 * j + (size_t)i] = (float)rest[j].m[4 * i + 3];
            }
        }
        out->joint_nodes = alloc<int>(num);
        out->inverse_bind = alloc<float>(12 * num);
        for (size_t j = 0; j < num; j++) {
            out->joint_nodes[j] = joint_node[j];
            ins_io_affine_to_float(out->inverse_bind + 12 * j, (ibm[j] * scene_to_bind).m);
        }
        ins_io_affine_to_float(out->bind_to_scene, bind_to_scene.m);
    }

    template <class T> static T *alloc(size_t n)
    {
        T *p = static_cast<T *>(std::calloc(n ? n : 1, sizeof(T)));
        if (!p) {
            throw std::bad_alloc();
        }
        return p;
    }

    // ----------------------------------------------------------- mesh

    struct influence {
        int joint;
        double weight;
    };

    // The 4 largest of `in` (joints merged, zeros dropped), normalised, largest first.
    static bool top_four(std::vector<influence> &in, uint16_t joints[4], float weights[4])
    {
        std::sort(in.begin(), in.end(),
                  [](const influence &a, const influence &b) { return a.joint < b.joint; });
        std::vector<influence> merged;
        for (const influence &x : in) {
            if (!merged.empty() && merged.back().joint == x.joint) {
                merged.back().weight += x.weight;
            } else if (x.weight > 0) {
                merged.push_back(x);
            }
        }
        std::stable_sort(merged.begin(), merged.end(),
                         [](const influence &a, const influence &b) { return a.weight > b.weight; });
        if (merged.size() > 4) {
            merged.resize(4);
        }
        double sum = 0;
        for (const influence &x : merged) {
            sum += x.weight;
        }
        for (int k = 0; k < 4; k++) {
            joints[k] = 0;
            weights[k] = 0;
        }
        if (!(sum > 0)) {
            return false;
        }
        for (size_t k = 0; k < merged.size(); k++) {
            joints[k] = (uint16_t)merged[k].joint;
            weights[k] = (float)(merged[k].weight / sum);
        }
        return true;
    }

    std::vector<float> positions, normals, uvs, weights;
    std::vector<uint16_t> joints;
    std::vector<uint32_t> faces;
    bool any_normals = false, any_uvs = false;
    int texture_material = -1;

    void read_mesh()
    {
        const tinygltf::Mesh &mesh = model.meshes[(size_t)model.nodes[(size_t)mesh_node].mesh];
        if (mesh.primitives.empty()) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: the skinned mesh '%s' has no primitives", path,
                 mesh.name.c_str());
        }
        const std::initializer_list<int> floats = {TINYGLTF_COMPONENT_TYPE_FLOAT};
        const std::initializer_list<int> unorm = {TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                  TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                                  TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT};
        const std::initializer_list<int> small_uints = {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                                        TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT};
        for (const tinygltf::Primitive &prim : mesh.primitives) {
            if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) {
                fail(INS_IO_STATUS_UNSUPPORTED, "%s: a primitive of mesh '%s' has mode %d; only "
                     "triangles (4) are supported", path, mesh.name.c_str(), prim.mode);
            }
            if (prim.extensions.count("KHR_draco_mesh_compression")) {
                fail(INS_IO_STATUS_UNSUPPORTED, "%s: Draco-compressed primitives "
                     "(KHR_draco_mesh_compression) are not supported", path);
            }
            auto attribute = [&](const char *name) {
                auto it = prim.attributes.find(name);
                return it == prim.attributes.end() ? -1 : it->second;
            };
            if (attribute("POSITION") < 0 || attribute("JOINTS_0") < 0 ||
                attribute("WEIGHTS_0") < 0) {
                fail(INS_IO_STATUS_BAD_FILE, "%s: a primitive of the skinned mesh lacks POSITION, "
                     "JOINTS_0 or WEIGHTS_0", path);
            }
            size_t nv, n;
            std::vector<double> pos =
                read_accessor(attribute("POSITION"), TINYGLTF_TYPE_VEC3, floats, "POSITION", &nv);
            auto read_same = [&](const char *name, int type,
                                 std::initializer_list<int> types) -> std::vector<double> {
                int index = attribute(name);
                if (index < 0) {
                    return {};
                }
                std::vector<double> v = read_accessor(index, type, types, name, &n);
                if (n != nv) {
                    fail(INS_IO_STATUS_BAD_FILE, "%s: %s has %zu elements but POSITION %zu", path,
                         name, n, nv);
                }
                return v;
            };
            std::vector<double> nrm = read_same("NORMAL", TINYGLTF_TYPE_VEC3, floats);
            std::vector<double> uv = read_same("TEXCOORD_0", TINYGLTF_TYPE_VEC2, unorm);
            std::vector<double> j0 = read_same("JOINTS_0", TINYGLTF_TYPE_VEC4, small_uints);
            std::vector<double> w0 = read_same("WEIGHTS_0", TINYGLTF_TYPE_VEC4, unorm);
            std::vector<double> j1, w1;
            if (attribute("JOINTS_1") >= 0 && attribute("WEIGHTS_1") >= 0) {
                j1 = read_same("JOINTS_1", TINYGLTF_TYPE_VEC4, small_uints);
                w1 = read_same("WEIGHTS_1", TINYGLTF_TYPE_VEC4, unorm);
            }
            size_t base = positions.size() / 3;
            if (base + nv > UINT32_MAX / 2) {
                fail(INS_IO_STATUS_BAD_FILE, "%s: too many vertices", path);
            }
            positions.insert(positions.end(), pos.begin(), pos.end());
            // A primitive without normals or UVs gets zeros (the arrays cover all).
            if (!nrm.empty() && !any_normals) {
                normals.assign(3 * base, 0.0f);
                any_normals = true;
            }
            if (any_normals) {
                if (nrm.empty()) {
                    normals.insert(normals.end(), 3 * nv, 0.0f);
                } else {
                    normals.insert(normals.end(), nrm.begin(), nrm.end());
                }
            }
            if (!uv.empty() && !any_uvs) {
                uvs.assign(2 * base, 0.0f);
                any_uvs = true;
            }
            if (any_uvs) {
                if (uv.empty()) {
                    uvs.insert(uvs.end(), 2 * nv, 0.0f);
                } else {
                    uvs.insert(uvs.end(), uv.begin(), uv.end());
                }
            }
            size_t num_joints = joint_node.size();
            std::vector<influence> in;
            for (size_t v = 0; v < nv; v++) {
                in.clear();
                for (int set = 0; set < 2; set++) {
                    const std::vector<double> &jj = set ? j1 : j0, &ww = set ? w1 : w0;
                    for (size_t k = 0; k < 4 && !jj.empty(); k++) {
                        double w = ww[4 * v + k], j = jj[4 * v + k];
                        if (w < 0) {
                            fail(INS_IO_STATUS_BAD_FILE, "%s: vertex %zu has a negative skin "
                                 "weight", path, base + v);
                        }
                        if (w == 0) {
                            continue;
                        }
                        if (j >= (double)num_joints) {
                            fail(INS_IO_STATUS_BAD_FILE, "%s: vertex %zu uses joint %.0f but the "
                                 "skin has %zu", path, base + v, j, num_joints);
                        }
                        in.push_back({skin_to_skel[(size_t)j], w});
                    }
                }
                uint16_t jo[4];
                float wo[4];
                if (!top_four(in, jo, wo)) {
                    fail(INS_IO_STATUS_BAD_FILE, "%s: vertex %zu has no skin weight", path,
                         base + v);
                }
                joints.insert(joints.end(), jo, jo + 4);
                weights.insert(weights.end(), wo, wo + 4);
            }
            if (prim.indices >= 0) {
                std::vector<double> idx = read_accessor(
                    prim.indices, TINYGLTF_TYPE_SCALAR,
                    {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                     TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT},
                    "the indices", &n);
                if (n % 3 != 0) {
                    fail(INS_IO_STATUS_BAD_FILE, "%s: %zu indices do not make triangles", path, n);
                }
                for (double i : idx) {
                    if (i >= (double)nv) {
                        fail(INS_IO_STATUS_BAD_FILE, "%s: index %.0f beyond the primitive's %zu "
                             "vertices", path, i, nv);
                    }
                    faces.push_back((uint32_t)(base + (size_t)i));
                }
            } else {
                if (nv % 3 != 0) {
                    fail(INS_IO_STATUS_BAD_FILE, "%s: %zu unindexed vertices do not make "
                         "triangles", path, nv);
                }
                for (size_t i = 0; i < nv; i++) {
                    faces.push_back((uint32_t)(base + i));
                }
            }
            if (texture_material < 0 && prim.material >= 0 &&
                (size_t)prim.material < model.materials.size() &&
                model.materials[(size_t)prim.material].pbrMetallicRoughness.baseColorTexture.index >= 0) {
                texture_material = prim.material;
            }
        }
        if (positions.empty() || faces.empty()) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: the skinned mesh has no triangles", path);
        }
    }

    // Positions to M v, normals to M^-T n renormalised (M may scale unevenly).
    void mesh_to_scene()
    {
        const double *m = bind_to_scene.m, *n = scene_to_bind.m;
        for (size_t v = 0; v < positions.size() / 3; v++) {
            float *p = &positions[3 * v];
            double q[3];
            for (int r = 0; r < 3; r++) {
                q[r] = m[4 * r] * p[0] + m[4 * r + 1] * p[1] + m[4 * r + 2] * p[2] + m[4 * r + 3];
            }
            for (int r = 0; r < 3; r++) {
                p[r] = (float)q[r];
            }
        }
        for (size_t v = 0; v < normals.size() / 3; v++) {
            float *p = &normals[3 * v];
            double q[3], len = 0;
            for (int r = 0; r < 3; r++) {
                q[r] = n[r] * p[0] + n[4 + r] * p[1] + n[8 + r] * p[2]; // (M^-1)^T
                len += q[r] * q[r];
            }
            len = std::sqrt(len);
            for (int r = 0; r < 3; r++) {
                p[r] = len > 0 ? (float)(q[r] / len) : 0.0f; // a zero normal stays zero
            }
        }
    }

    void make_mesh(ins_io_gltf_character *out)
    {
        mesh_to_scene();
        size_t nv = positions.size() / 3, nf = faces.size() / 3;
        if (ins_io_mesh_alloc(&out->mesh, nv, nf, any_uvs) != INS_IO_STATUS_OK) {
            throw std::bad_alloc();
        }
        std::copy(positions.begin(), positions.end(), out->mesh.positions);
        std::copy(faces.begin(), faces.end(), out->mesh.faces);
        if (any_uvs) {
            std::copy(uvs.begin(), uvs.end(), out->mesh.uvs);
        }
        if (any_normals) {
            out->normals = alloc<float>(3 * nv);
            std::copy(normals.begin(), normals.end(), out->normals);
        }
        out->joints = alloc<uint16_t>(4 * nv);
        out->weights = alloc<float>(4 * nv);
        std::copy(joints.begin(), joints.end(), out->joints);
        std::copy(weights.begin(), weights.end(), out->weights);

        // Weld within 1e-6 of the bounding box's diagonal.
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (size_t v = 0; v < nv; v++) {
            for (int i = 0; i < 3; i++) {
                lo[i] = std::min(lo[i], (double)positions[3 * v + (size_t)i]);
                hi[i] = std::max(hi[i], (double)positions[3 * v + (size_t)i]);
            }
        }
        double diag = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                (hi[2] - lo[2]) * (hi[2] - lo[2]));
        out->weld_map = alloc<uint32_t>(nv);
        size_t nw = ins_io_weld_positions(out->weld_map, out->mesh.positions, nv, 1e-6 * diag);
        if (nw == 0) {
            throw std::bad_alloc();
        }
        std::vector<uint32_t> welded_faces;
        welded_faces.reserve(faces.size());
        for (size_t f = 0; f < nf; f++) {
            uint32_t a = out->weld_map[faces[3 * f]], b = out->weld_map[faces[3 * f + 1]],
                     c = out->weld_map[faces[3 * f + 2]];
            if (a != b && b != c && c != a) {
                welded_faces.insert(welded_faces.end(), {a, b, c});
            }
        }
        if (ins_io_mesh_alloc(&out->welded, nw, welded_faces.size() / 3, 0) != INS_IO_STATUS_OK) {
            throw std::bad_alloc();
        }
        std::copy(welded_faces.begin(), welded_faces.end(), out->welded.faces);
        out->welded_joints = alloc<uint16_t>(4 * nw);
        out->welded_weights = alloc<float>(4 * nw);
        // Members of each welded vertex, in original order (the first is the lowest).
        std::vector<size_t> first(nw, SIZE_MAX), next(nv, SIZE_MAX), last(nw, SIZE_MAX);
        for (size_t v = 0; v < nv; v++) {
            uint32_t w = out->weld_map[v];
            if (first[w] == SIZE_MAX) {
                first[w] = v;
                for (int i = 0; i < 3; i++) {
                    out->welded.positions[3 * w + (size_t)i] = positions[3 * v + (size_t)i];
                }
            } else {
                next[last[w]] = v;
            }
            last[w] = v;
        }
        std::vector<influence> in;
        for (size_t w = 0; w < nw; w++) {
            size_t v0 = first[w], members = 0;
            bool same = true;
            in.clear();
            for (size_t v = v0; v != SIZE_MAX; v = next[v]) {
                members++;
                same = same && std::memcmp(&joints[4 * v], &joints[4 * v0], 4 * sizeof(uint16_t)) == 0 &&
                       std::memcmp(&weights[4 * v], &weights[4 * v0], 4 * sizeof(float)) == 0;
                for (size_t k = 0; k < 4; k++) {
                    in.push_back({joints[4 * v + k], weights[4 * v + k]});
                }
            }
            if (same) {
                std::copy(&joints[4 * v0], &joints[4 * v0] + 4, out->welded_joints + 4 * w);
                std::copy(&weights[4 * v0], &weights[4 * v0] + 4, out->welded_weights + 4 * w);
            } else {
                for (influence &x : in) {
                    x.weight /= (double)members;
                }
                top_four(in, out->welded_joints + 4 * w, out->welded_weights + 4 * w);
            }
        }
    }

    // --------------------------------------------------------- texture

    void make_texture(ins_io_gltf_character *out)
    {
        if (texture_material < 0) {
            return;
        }
        int t = model.materials[(size_t)texture_material].pbrMetallicRoughness.baseColorTexture.index;
        if ((size_t)t >= model.textures.size()) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: material %d uses texture %d of %zu", path,
                 texture_material, t, model.textures.size());
        }
        int source = model.textures[(size_t)t].source;
        if (source < 0 || (size_t)source >= model.images.size()) {
            return; // e.g. only an extension's image (KTX2, WebP): no texture for us
        }
        const tinygltf::Image &image = model.images[(size_t)source];
        size_t w = image.width > 0 ? (size_t)image.width : 0;
        size_t h = image.height > 0 ? (size_t)image.height : 0;
        size_t comp = image.component > 0 ? (size_t)image.component : 0;
        size_t bytes = image.bits == 16 ? 2 : image.bits == 8 ? 1 : 0;
        if (w == 0 || h == 0 || comp == 0 || comp > 4 || bytes == 0 ||
            image.image.size() != w * h * comp * bytes) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: image %d decoded to %dx%d, %d channels of %d bits, "
                 "%zu bytes: cannot use it", path, source, image.width, image.height,
                 image.component, image.bits, image.image.size());
        }
        out->texture.pixels = alloc<uint8_t>(4 * w * h);
        out->texture.width = (int)w;
        out->texture.height = (int)h;
        for (size_t p = 0; p < w * h; p++) {
            uint8_t c[4] = {0, 0, 0, 255};
            for (size_t k = 0; k < comp; k++) {
                const unsigned char *src = &image.image[(p * comp + k) * bytes];
                if (bytes == 2) {
                    uint16_t v;
                    std::memcpy(&v, src, 2);
                    c[k] = (uint8_t)((v * 255u + 32767u) / 65535u);
                } else {
                    c[k] = src[0];
                }
            }
            if (comp <= 2) { // grey, grey + alpha
                c[3] = comp == 2 ? c[1] : 255;
                c[1] = c[2] = c[0];
            }
            std::memcpy(out->texture.pixels + 4 * p, c, 4);
        }
    }

    // -------------------------------------------------------- animation

    struct channel {
        int node;
        int path; // 0 translation, 1 rotation, 2 scale
        int interpolation; // 0 linear, 1 step, 2 cubic spline
        std::vector<double> times, values;
        int width; // 3 or 4
    };

    std::vector<channel> read_channels(const tinygltf::Animation &anim, int index)
    {
        std::vector<channel> out;
        for (const tinygltf::AnimationChannel &ch : anim.channels) {
            int path_kind = ch.target_path == "translation" ? 0
                            : ch.target_path == "rotation"  ? 1
                            : ch.target_path == "scale"     ? 2
                                                            : -1;
            if (path_kind < 0) {
                continue; // morph weights, extensions: nothing of the skeleton
            }
            if (ch.target_node < 0 || (size_t)ch.target_node >= model.nodes.size()) {
                fail(INS_IO_STATUS_BAD_FILE, "%s: animation %d targets node %d of %zu", path,
                     index, ch.target_node, model.nodes.size());
            }
            if (node_trs[(size_t)ch.target_node].is_matrix) {
                fail(INS_IO_STATUS_BAD_FILE, "%s: animation %d animates node %d, which has a "
                     "matrix (the spec forbids it)", path, index, ch.target_node);
            }
            if (ch.sampler < 0 || (size_t)ch.sampler >= anim.samplers.size()) {
                fail(INS_IO_STATUS_BAD_FILE, "%s: animation %d has a channel with sampler %d of "
                     "%zu", path, index, ch.sampler, anim.samplers.size());
            }
            const tinygltf::AnimationSampler &sampler = anim.samplers[(size_t)ch.sampler];
            channel c;
            c.node = ch.target_node;
            c.path = path_kind;
            c.width = path_kind == 1 ? 4 : 3;
            if (sampler.interpolation == "LINEAR" || sampler.interpolation.empty()) {
                c.interpolation = 0;
            } else if (sampler.interpolation == "STEP") {
                c.interpolation = 1;
            } else if (sampler.interpolation == "CUBICSPLINE") {
                c.interpolation = 2;
            } else {
                fail(INS_IO_STATUS_BAD_FILE, "%s: animation %d has unknown interpolation '%s'",
                     path, index, sampler.interpolation.c_str());
            }
            size_t nt, nv;
            c.times = read_accessor(sampler.input, TINYGLTF_TYPE_SCALAR,
                                    {TINYGLTF_COMPONENT_TYPE_FLOAT}, "animation key times", &nt);
            c.values = read_accessor(
                sampler.output, path_kind == 1 ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3,
                path_kind == 1 ? std::initializer_list<int>{TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                            TINYGLTF_COMPONENT_TYPE_BYTE,
                                                            TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                                            TINYGLTF_COMPONENT_TYPE_SHORT,
                                                            TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT}
                               : std::initializer_list<int>{TINYGLTF_COMPONENT_TYPE_FLOAT},
                "animation key values", &nv);
            if (nt == 0 || nv != (c.interpolation == 2 ? 3 * nt : nt)) {
                fail(INS_IO_STATUS_BAD_FILE, "%s: animation %d has %zu key times and %zu values",
                     path, index, nt, nv);
            }
            for (size_t k = 1; k < nt; k++) {
                if (c.times[k] < c.times[k - 1]) {
                    fail(INS_IO_STATUS_BAD_FILE, "%s: animation %d's key times decrease at key "
                         "%zu", path, index, k);
                }
            }
            out.push_back(std::move(c));
        }
        return out;
    }

    static void slerp(double out[4], const double *a, const double *b, double u)
    {
        double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
        double sign = d < 0 ? -1.0 : 1.0;
        d = std::fabs(d);
        double wa = 1 - u, wb = u;
        if (d < 1 - 1e-9) {
            double angle = std::acos(std::min(d, 1.0)), s = std::sin(angle);
            wa = std::sin((1 - u) * angle) / s;
            wb = std::sin(u * angle) / s;
        }
        for (int i = 0; i < 4; i++) {
            out[i] = wa * a[i] + sign * wb * b[i];
        }
        normalise_quaternion(out);
    }

    // The channel's value at time t into out[width].
    static void sample(const channel &c, double t, double *out)
    {
        size_t n = c.times.size(), w = (size_t)c.width;
        // Cubic-spline outputs are (in-tangent, value, out-tangent) per key.
        size_t stride = c.interpolation == 2 ? 3 : 1, at = c.interpolation == 2 ? 1 : 0;
        auto value = [&](size_t k) { return &c.values[(stride * k + at) * w]; };
        if (t <= c.times[0] || n == 1) {
            std::copy(value(0), value(0) + w, out);
        } else if (t >= c.times[n - 1]) {
            std::copy(value(n - 1), value(n - 1) + w, out);
        } else {
            size_t k = (size_t)(std::upper_bound(c.times.begin(), c.times.end(), t) -
                                c.times.begin()) - 1;
            double dt = c.times[k + 1] - c.times[k], u = dt > 0 ? (t - c.times[k]) / dt : 0.0;
            if (c.interpolation == 1) {
                std::copy(value(k), value(k) + w, out);
            } else if (c.interpolation == 0 && c.path == 1) {
                slerp(out, value(k), value(k + 1), u);
            } else if (c.interpolation == 0) {
                for (size_t i = 0; i < w; i++) {
                    out[i] = (1 - u) * value(k)[i] + u * value(k + 1)[i];
                }
            } else {
                const double *p0 = value(k), *p1 = value(k + 1);
                const double *m0 = &c.values[(3 * k + 2) * w], *m1 = &c.values[(3 * (k + 1)) * w];
                double u2 = u * u, u3 = u2 * u;
                for (size_t i = 0; i < w; i++) {
                    out[i] = (2 * u3 - 3 * u2 + 1) * p0[i] + (u3 - 2 * u2 + u) * dt * m0[i] +
                             (-2 * u3 + 3 * u2) * p1[i] + (u3 - u2) * dt * m1[i];
                }
            }
        }
        if (c.path == 1) {
            normalise_quaternion(out);
        }
    }

    // One frame of joint locals from per-node TRS (defaults overridden by channels).
    void frame_locals(float *local, const std::vector<channel> *channels, double t) const
    {
        std::vector<affine> node_local = node_default;
        if (channels) {
            std::vector<trs> pose = node_trs;
            for (const channel &c : *channels) {
                trs &x = pose[(size_t)c.node];
                sample(c, t, c.path == 0 ? x.t : c.path == 1 ? x.r : x.s);
            }
            for (const channel &c : *channels) {
                node_local[(size_t)c.node] = from_trs(pose[(size_t)c.node]);
            }
        }
        for (size_t j = 0; j < joint_node.size(); j++) {
            ins_io_affine_to_float(local + 12 * j, joint_local(j, node_local).m);
        }
    }

    void make_motions(ins_io_gltf_character *out, const ins_io_gltf_options &opt)
    {
        int num = (int)joint_node.size();
        if (ins_io_motion_alloc(&out->node_pose, 1, num, 0.0) != INS_IO_STATUS_OK) {
            throw std::bad_alloc();
        }
        frame_locals(out->node_pose.local, nullptr, 0.0);

        size_t na = model.animations.size();
        out->num_animations = (int)na;
        out->animation_names = alloc<char *>(na);
        for (size_t a = 0; a < na; a++) {
            const std::string &name = model.animations[a].name;
            out->animation_names[a] = alloc<char>(name.size() + 1);
            std::memcpy(out->animation_names[a], name.c_str(), name.size() + 1);
        }
        int pick = -1;
        if (opt.animation_name) {
            for (size_t a = 0; a < na && pick < 0; a++) {
                if (model.animations[a].name == opt.animation_name) {
                    pick = (int)a;
                }
            }
            if (pick < 0) {
                std::string names;
                for (size_t a = 0; a < na && a < 8; a++) {
                    names += (a ? ", '" : "'") + model.animations[a].name + "'";
                }
                fail(INS_IO_STATUS_BAD_INPUT, "%s: no animation named '%s' (the file has %zu%s%s)",
                     path, opt.animation_name, na, na ? ": " : "", names.c_str());
            }
        } else if (opt.animation_index < 0 || (size_t)opt.animation_index >= na) {
            if (na > 0 || opt.animation_index != 0) {
                fail(INS_IO_STATUS_BAD_INPUT, "%s: no animation %d (the file has %zu)", path,
                     opt.animation_index, na);
            }
        } else {
            pick = opt.animation_index;
        }
        out->animation = pick;
        double fps = opt.fps > 0 ? opt.fps : default_fps;
        if (pick < 0) {
            if (ins_io_motion_alloc(&out->motion, 0, num, fps) != INS_IO_STATUS_OK) {
                throw std::bad_alloc();
            }
            return;
        }
        std::vector<channel> channels = read_channels(model.animations[(size_t)pick], pick);
        double duration = 0;
        for (const channel &c : channels) {
            duration = std::max(duration, c.times.back());
        }
        double frames = std::floor(duration * fps + 1e-6) + 1;
        if (!(frames <= max_frames)) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: animation %d lasts %g s: %g frames at %g fps is too "
                 "many", path, pick, duration, frames, fps);
        }
        if (ins_io_motion_alloc(&out->motion, (int)frames, num, fps) != INS_IO_STATUS_OK) {
            throw std::bad_alloc();
        }
        for (int f = 0; f < (int)frames; f++) {
            frame_locals(out->motion.local + (size_t)f * (size_t)num * 12, &channels, f / fps);
        }
    }

    // ------------------------------------------------------------ load

    void load(const ins_io_gltf_options &opt, ins_io_gltf_character *out)
    {
        ins_io_status st = check_linkage();
        if (st != INS_IO_STATUS_OK) {
            throw gltf_error{st};
        }
        if (!(opt.fps >= 0) || !std::isfinite(opt.fps)) {
            fail(INS_IO_STATUS_BAD_INPUT, "%s: fps %g must be positive (or 0 for %g)", path,
                 opt.fps, default_fps);
        }
        // TinyGLTF says only "File open error"; name the real reason, and pick the
        // container from the first bytes rather than the extension.
        FILE *f = std::fopen(path, "rb");
        if (!f) {
            fail(INS_IO_STATUS_IO_ERROR, "%s: %s", path, std::strerror(errno));
        }
        char magic[4] = {0, 0, 0, 0};
        size_t got = std::fread(magic, 1, 4, f);
        std::fclose(f);
        if (got == 0) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: empty file, not glTF", path);
        }
        bool binary = got == 4 && std::memcmp(magic, "glTF", 4) == 0;

        tinygltf::TinyGLTF gltf;
        gltf.SetImageLoader(opt.skip_texture ? skip_image : decode_image, &model);
        std::string err, warn;
        bool ok = binary ? gltf.LoadBinaryFromFile(&model, &err, &warn, path)
                         : gltf.LoadASCIIFromFile(&model, &err, &warn, path);
        if (!ok) {
            fail(INS_IO_STATUS_BAD_FILE, "%s: not a readable %s: %s", path,
                 binary ? ".glb" : "glTF file", err.empty() ? "unknown error" : first_line(err).c_str());
        }
        for (const std::string &ext : model.extensionsRequired) {
            if (ext == "KHR_draco_mesh_compression" || ext == "EXT_meshopt_compression") {
                fail(INS_IO_STATUS_UNSUPPORTED, "%s: requires %s, which is not supported", path,
                     ext.c_str());
            }
        }
        read_nodes();
        find_mesh_node();
        read_skin();
        read_mesh();
        make_skeleton(out);
        make_mesh(out);
        make_motions(out, opt);
        if (!opt.skip_texture) {
            make_texture(out);
        }
    }
};

} // namespace

extern "C" void ins_io_texture_free(ins_io_texture *texture)
{
    INS_IO_ASSERT(texture);
    std::free(texture->pixels);
    std::memset(texture, 0, sizeof *texture);
}

extern "C" void ins_io_gltf_character_free(ins_io_gltf_character *c)
{
    INS_IO_ASSERT(c);
    ins_io_mesh_free(&c->mesh);
    std::free(c->normals);
    std::free(c->joints);
    std::free(c->weights);
    ins_io_mesh_free(&c->welded);
    std::free(c->weld_map);
    std::free(c->welded_joints);
    std::free(c->welded_weights);
    ins_io_skeleton_free(&c->skeleton);
    std::free(c->joint_nodes);
    std::free(c->inverse_bind);
    ins_io_motion_free(&c->node_pose);
    ins_io_motion_free(&c->motion);
    if (c->animation_names) {
        for (int a = 0; a < c->num_animations; a++) {
            std::free(c->animation_names[a]);
        }
    }
    std::free(c->animation_names);
    ins_io_texture_free(&c->texture);
    std::memset(c, 0, sizeof *c);
}

extern "C" ins_io_status ins_io_gltf_character_read(const char *path,
                                                    const ins_io_gltf_options *options,
                                                    ins_io_gltf_character *out)
{
    INS_IO_ASSERT(path && out);
    std::memset(out, 0, sizeof *out);
    out->animation = -1;
    ins_io_gltf_options opt;
    std::memset(&opt, 0, sizeof opt);
    if (options) {
        opt = *options;
    }
    ins_io_status status = ins_io_guard(path, [&]() -> ins_io_status {
        try {
            loader l;
            l.path = path;
            l.load(opt, out);
            return INS_IO_STATUS_OK;
        } catch (const gltf_error &e) {
            return e.status;
        }
    });
    if (status != INS_IO_STATUS_OK) {
        ins_io_gltf_character_free(out);
        out->animation = -1;
    }
    return status;
}
