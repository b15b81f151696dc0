// The glTF node hierarchy and its transforms, shared by the character reader
// (gltf_skin.cpp) and the static mesh reader (gltf_read_mesh.cpp): both place what they
// read in scene space by the same world matrices.
#include "skeleton_impl.h"

#include "gltf_common.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>

namespace ins_gltf {

affine identity()
{
    affine a{};
    ins_io_affine_identity(a.m);
    return a;
}

affine operator*(const affine &a, const affine &b)
{
    affine r{};
    ins_io_affine_mul(r.m, a.m, b.m);
    return r;
}

affine from_trs(const node_trs &x)
{
    affine a{};
    ins_io_affine_from_trs(a.m, x.t, x.r, x.s);
    return a;
}

void normalise_quaternion(double q[4])
{
    double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (n > 0) {
        for (int i = 0; i < 4; i++) {
            q[i] /= n;
        }
    }
}

ins_io_status from_column_major(affine *out, const double *m, const char *path, const char *what,
                                int index)
{
    for (int i = 0; i < 16; i++) {
        if (!std::isfinite(m[i])) {
            return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: %s %d has a non-finite matrix", path,
                               what, index);
        }
    }
    if (std::fabs(m[3]) > 1e-6 || std::fabs(m[7]) > 1e-6 || std::fabs(m[11]) > 1e-6 ||
        std::fabs(m[15] - 1.0) > 1e-6) {
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: %s %d has a matrix that is not affine",
                           path, what, index);
    }
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 4; k++) {
            out->m[4 * i + k] = m[i + 4 * k];
        }
    }
    return INS_IO_STATUS_OK;
}

affine node_tree::world(int node) const
{
    affine g = identity();
    for (int a = node; a >= 0; a = parent[(size_t)a]) {
        g = local[(size_t)a] * g;
    }
    return g;
}

ins_io_status read_node_tree(node_tree *out, const tinygltf::Model &model, const char *path)
{
    size_t n = model.nodes.size();
    out->parent.assign(n, -1);
    out->local.assign(n, identity());
    out->trs.assign(n, node_trs());
    for (size_t i = 0; i < n; i++) {
        const tinygltf::Node &node = model.nodes[i];
        for (int c : node.children) {
            if (c < 0 || (size_t)c >= n || (size_t)c == i) {
                return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: node %zu has a bad child %d", path,
                                   i, c);
            }
            if (out->parent[(size_t)c] >= 0) {
                return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: node %d has two parents (%d and "
                                   "%zu)", path, c, out->parent[(size_t)c], i);
            }
            out->parent[(size_t)c] = (int)i;
        }
        node_trs &x = out->trs[i];
        if (node.matrix.size() == 16) {
            x.is_matrix = true;
            ins_io_status st = from_column_major(&out->local[i], node.matrix.data(), path, "node",
                                                 (int)i);
            if (st != INS_IO_STATUS_OK) {
                return st;
            }
            continue;
        }
        if (!node.matrix.empty() || (!node.translation.empty() && node.translation.size() != 3) ||
            (!node.rotation.empty() && node.rotation.size() != 4) ||
            (!node.scale.empty() && node.scale.size() != 3)) {
            return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: node %zu has a malformed transform",
                               path, i);
        }
        std::copy(node.translation.begin(), node.translation.end(), x.t);
        std::copy(node.rotation.begin(), node.rotation.end(), x.r);
        std::copy(node.scale.begin(), node.scale.end(), x.s);
        for (double v : {x.t[0], x.t[1], x.t[2], x.r[0], x.r[1], x.r[2], x.r[3], x.s[0], x.s[1],
                         x.s[2]}) {
            if (!std::isfinite(v)) {
                return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: node %zu has a non-finite "
                                   "transform", path, i);
            }
        }
        if (x.r[0] == 0 && x.r[1] == 0 && x.r[2] == 0 && x.r[3] == 0) {
            return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: node %zu has a zero rotation "
                               "quaternion", path, i);
        }
        normalise_quaternion(x.r);
        out->local[i] = from_trs(x);
    }
    // The parent links must form a forest: walking up ends within n steps.
    for (size_t i = 0; i < n; i++) {
        size_t steps = 0;
        for (int a = out->parent[i]; a >= 0; a = out->parent[(size_t)a]) {
            if (++steps > n) {
                return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: the node hierarchy has a cycle "
                                   "through node %zu", path, i);
            }
        }
    }
    return INS_IO_STATUS_OK;
}

std::vector<int> default_scene_nodes(const node_tree &tree, const tinygltf::Model &model)
{
    size_t n = model.nodes.size();
    std::vector<int> roots;
    if (model.scenes.empty()) {
        for (size_t i = 0; i < n; i++) {
            if (tree.parent[i] < 0) {
                roots.push_back((int)i);
            }
        }
    } else {
        size_t s = model.defaultScene >= 0 && (size_t)model.defaultScene < model.scenes.size()
                       ? (size_t)model.defaultScene
                       : 0;
        roots = model.scenes[s].nodes;
    }
    // A scene lists root nodes; one that is a child, listed twice, or out of range would
    // make a node appear twice, so each node is taken once.
    std::vector<char> seen(n, 0);
    std::vector<int> out, stack;
    for (int r : roots) {
        if (r < 0 || (size_t)r >= n) {
            continue;
        }
        stack.push_back(r);
        while (!stack.empty()) {
            int v = stack.back();
            stack.pop_back();
            if (seen[(size_t)v]) {
                continue;
            }
            seen[(size_t)v] = 1;
            out.push_back(v);
            const std::vector<int> &ch = model.nodes[(size_t)v].children;
            for (size_t k = ch.size(); k-- > 0;) {
                stack.push_back(ch[k]);
            }
        }
    }
    return out;
}

} // namespace ins_gltf
