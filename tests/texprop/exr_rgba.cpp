// Reads an OpenEXR file with Imf::RgbaInputFile for test_texprop.c (see exr_rgba.h).
#include "exr_rgba.h"

#include <ImfArray.h>
#include <ImfRgbaFile.h>

#include <cstdio>
#include <cstdlib>
#include <exception>

extern "C" int exr_rgba_read(const char *path, exr_rgba *out, char *error, int error_size)
{
    *out = exr_rgba{};
    try {
        Imf::RgbaInputFile file(path);
        const Imath::Box2i dw = file.dataWindow();
        const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
        const Imf::RgbaChannels c = file.channels();
        Imf::Array2D<Imf::Rgba> px(h, w);
        file.setFrameBuffer(&px[0][0] - dw.min.x - dw.min.y * w, 1, w);
        file.readPixels(dw.min.y, dw.max.y);
        out->pixels = static_cast<float *>(std::malloc(sizeof(float) * 4 * (size_t)w * h));
        if (!out->pixels) {
            std::snprintf(error, error_size, "out of memory");
            return -1;
        }
        for (int y = 0; y < h; y++) {
            for (int x = 0; x < w; x++) {
                float *o = out->pixels + 4 * ((size_t)y * w + x);
                o[0] = px[y][x].r, o[1] = px[y][x].g, o[2] = px[y][x].b, o[3] = px[y][x].a;
            }
        }
        out->width = w, out->height = h;
        out->has_r = (c & Imf::WRITE_R) != 0, out->has_g = (c & Imf::WRITE_G) != 0;
        out->has_b = (c & Imf::WRITE_B) != 0, out->has_a = (c & Imf::WRITE_A) != 0;
        out->has_y = (c & Imf::WRITE_Y) != 0;
        return 0;
    } catch (const std::exception &e) {
        std::snprintf(error, error_size, "%s: %s", path, e.what());
    }
    exr_rgba_free(out);
    return -1;
}

extern "C" void exr_rgba_free(exr_rgba *img)
{
    std::free(img->pixels);
    *img = exr_rgba{};
}
