// Loading a .glb with TinyGLTF and counting what it holds.
//
// Debian ships TinyGLTF compiled as libtinygltf.so, so no file of ours defines
// TINYGLTF_IMPLEMENTATION. Debian's libdraco.so also exports its own copy of
// tinygltf's functions, built against other struct layouts; the dynamic linker
// binds each symbol to the first library on the link line that defines it, so
// ins::gltf must come before ins::draco there. check_linkage() turns a wrong order
// into a clear error instead of memory corruption.
#include "gltf_common.h"

#include <dlfcn.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

namespace ins_gltf {

// Which shared object our calls into tinygltf reach, or "" if unknown.
static std::string tinygltf_origin()
{
    Dl_info info;
    void *fn = reinterpret_cast<void *>(&tinygltf::ReadWholeFile);
    if (dladdr(fn, &info) == 0 || !info.dli_fname) {
        return "";
    }
    return info.dli_fname;
}

ins_io_status check_linkage()
{
    std::string origin = tinygltf_origin();
    if (origin.find("libdraco") != std::string::npos) {
        return ins_io_fail(INS_IO_STATUS_INTERNAL,
                           "tinygltf calls resolve to %s: link ins::gltf before ins::draco",
                           origin.c_str());
    }
    return INS_IO_STATUS_OK;
}

bool skip_image(tinygltf::Image *, const int, std::string *, std::string *, int, int,
                const unsigned char *, int, void *)
{
    return true;
}

bool image_view_fits(const tinygltf::Image *image, const void *user_data, int index, std::string *err)
{
    const tinygltf::Model *model = static_cast<const tinygltf::Model *>(user_data);
    if (!model || image->bufferView < 0) return true;
    const tinygltf::BufferView &view = model->bufferViews[(size_t)image->bufferView];
    const tinygltf::Buffer &buffer = model->buffers[(size_t)view.buffer];
    if (view.byteOffset <= buffer.data.size() && view.byteLength <= buffer.data.size() - view.byteOffset)
        return true;
    if (err) {
        *err += "image " + std::to_string(index) + ": its bufferView (" + std::to_string(view.byteLength) +
                " bytes at " + std::to_string(view.byteOffset) + ") runs past its buffer's " +
                std::to_string(buffer.data.size()) + " bytes";
    }
    return false;
}

const char *sniff_image_mime(const unsigned char *bytes, size_t size)
{
    if (size >= 8 && std::memcmp(bytes, "\x89PNG\r\n\x1a\n", 8) == 0) return "image/png";
    if (size >= 3 && bytes[0] == 0xff && bytes[1] == 0xd8 && bytes[2] == 0xff) return "image/jpeg";
    return nullptr;
}

bool decode_image(tinygltf::Image *image, const int index, std::string *err, std::string *,
                  int, int, const unsigned char *bytes, int size, void *model)
{
    if (!image_view_fits(image, model, index, err)) return false;
    const size_t n = size > 0 ? (size_t)size : 0;
    const char *mime = sniff_image_mime(bytes, n);
    if (!mime) {
        return true;
    }
    ins_io_image8 decoded;
    ins_io_status status = std::strcmp(mime, "image/png") == 0 ? ins_io_png_decode(bytes, n, &decoded)
                                                               : ins_io_jpeg_decode(bytes, n, &decoded);
    if (status != INS_IO_STATUS_OK) {
        if (err) *err += "image " + std::to_string(index) + ": " + ins_io_last_error();
        return false;
    }
    image->width = decoded.width;
    image->height = decoded.height;
    image->component = decoded.num_channels;
    image->bits = 8;
    image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    size_t bytes_out = (size_t)decoded.width * decoded.height * decoded.num_channels;
    image->image.assign(decoded.pixels, decoded.pixels + bytes_out);
    ins_io_image8_free(&decoded);
    return true;
}

std::string first_line(const std::string &text)
{
    size_t end = text.find('\n');
    return end == std::string::npos ? text : text.substr(0, end);
}

} // namespace ins_gltf

namespace {

using ins_gltf::check_linkage;
using ins_gltf::first_line;
using ins_gltf::skip_image;

ins_io_status probe(const char *path, ins_io_gltf_counts *out)
{
    ins_io_status status = check_linkage();
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    // TinyGLTF says only "File open error"; name the real reason first.
    FILE *f = std::fopen(path, "rb");
    if (!f) {
        return ins_io_fail(INS_IO_STATUS_IO_ERROR, "%s: %s", path, std::strerror(errno));
    }
    std::fclose(f);

    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(skip_image, nullptr);
    tinygltf::Model model;
    std::string err, warn;
    if (!loader.LoadBinaryFromFile(&model, &err, &warn, path)) {
        return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: not a readable .glb: %s", path,
                           err.empty() ? "unknown error" : first_line(err).c_str());
    }
    out->meshes = model.meshes.size();
    out->nodes = model.nodes.size();
    out->skins = model.skins.size();
    out->animations = model.animations.size();
    out->skin_joints = 0;
    for (const tinygltf::Skin &skin : model.skins) {
        out->skin_joints += skin.joints.size();
    }
    return INS_IO_STATUS_OK;
}

} // namespace

extern "C" ins_io_status ins_io_gltf_probe(const char *path, ins_io_gltf_counts *out)
{
    INS_IO_ASSERT(path && out);
    std::memset(out, 0, sizeof *out);
    ins_io_status status = ins_io_guard(path, [&] { return probe(path, out); });
    if (status != INS_IO_STATUS_OK) {
        std::memset(out, 0, sizeof *out);
    }
    return status;
}
