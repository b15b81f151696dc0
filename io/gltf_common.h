// Private to io/: what both tinygltf readers (gltf_probe.cpp, gltf_skin.cpp) share.
#ifndef INS_GLTF_COMMON_H
#define INS_GLTF_COMMON_H

#include "ins_io_impl.h"

#include <tiny_gltf.h>

#include <string>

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

} // namespace ins_gltf

#endif
