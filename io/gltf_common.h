// Private to io/: what both tinygltf readers (gltf_probe.cpp, gltf_skin.cpp) share.
#ifndef INS_GLTF_COMMON_H
#define INS_GLTF_COMMON_H

#include "ins_io_impl.h"

#include <tiny_gltf.h>

#include <string>
#include <vector>

namespace ins_gltf {

// Debian's libdraco.so exports its own copy of tinygltf's functions, built against other
// struct layouts; the dynamic linker binds each symbol to the first library on the link
// line, so ins::gltf must come before ins::draco. This turns a wrong order into an error.
ins_io_status check_linkage();

// An image loader that accepts every image without decoding it.
bool skip_image(tinygltf::Image *, const int, std::string *, std::string *, int, int,
                const unsigned char *, int, void *);

// "image/png" or "image/jpeg" from an encoded image's first bytes, or nullptr.
const char *sniff_image_mime(const unsigned char *bytes, size_t size);

// For an image loader given the model being loaded as its user data: true when the image's
// bytes lie inside their buffer (or come from a URI). tinygltf hands a loader
// `byteLength` bytes from `byteOffset` without checking them against the buffer's size.
bool image_view_fits(const tinygltf::Image *image, const void *model, int index, std::string *err);

// An image loader that decodes PNG (libpng) and JPEG (libjpeg) through ins_io, with its
// checks (size limits, damaged data refused), instead of tinygltf's built-in stb_image;
// images of other types (an extension's KTX2 or WebP) are left undecoded and empty. Its
// user data is the tinygltf::Model being loaded (image_view_fits).
bool decode_image(tinygltf::Image *image, const int index, std::string *err, std::string *warn,
                  int, int, const unsigned char *bytes, int size, void *);

// The first line of tinygltf's (multi-line) error text.
std::string first_line(const std::string &text);

// ------------------------------------------------ node transforms (gltf_nodes.cpp)

// An affine 3x4 transform, row-major (ins_io.h's layout), in double.
struct affine {
    double m[12];
};

affine identity();
affine operator*(const affine &a, const affine &b);

// A node's translation, rotation (unit quaternion x, y, z, w) and scale, as animation
// channels replace them; a node given by a matrix has none (is_matrix).
struct node_trs {
    double t[3] = {0, 0, 0}, r[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
    bool is_matrix = false;
};

affine from_trs(const node_trs &x);
void normalise_quaternion(double q[4]);

// A glTF 4x4 column-major matrix as 3x4 row-major; a non-finite or projective one is
// refused (BAD_FILE, message naming `what` and `index`).
ins_io_status from_column_major(affine *out, const double *m, const char *path, const char *what,
                                int index);

// The node hierarchy with every node's transform as stored (no animation).
struct node_tree {
    std::vector<int> parent;       // [nodes] parent node, -1 for a root
    std::vector<affine> local;     // [nodes] local transform (matrix or TRS)
    std::vector<node_trs> trs;     // [nodes] the TRS behind `local`
    // The node's world transform: its local transform and every ancestor's.
    affine world(int node) const;
};

// Reads model.nodes: children links (each node at most one parent, no cycles) and
// transforms (well-formed, finite, non-zero quaternions normalised). BAD_FILE with a
// message on a malformed hierarchy or transform.
ins_io_status read_node_tree(node_tree *out, const tinygltf::Model &model, const char *path);

// The nodes of the default scene (`scene`, else scene 0; with no scenes at all, every
// root node), each root followed by its descendants, depth first. Node indices out of
// range are skipped (read_node_tree has checked children).
std::vector<int> default_scene_nodes(const node_tree &tree, const tinygltf::Model &model);

} // namespace ins_gltf

#endif
