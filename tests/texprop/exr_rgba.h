/* Test helper: reads an OpenEXR file through OpenEXR's C++ RGBA interface
 * (Imf::RgbaInputFile), the way Blender and most tools see a colour image, to check what
 * they get from the vertex-animation textures. */
#ifndef EXR_RGBA_H
#define EXR_RGBA_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct exr_rgba {
    int width, height;
    int has_r, has_g, has_b, has_a, has_y; /* what RgbaInputFile::channels() reports */
    float *pixels; /* [height, width, 4] R, G, B, A (half values widened), row 0 at the top */
} exr_rgba;

/* 0 on success; else -1 with a message in error. */
int exr_rgba_read(const char *path, exr_rgba *out, char *error, int error_size);
void exr_rgba_free(exr_rgba *img);

#ifdef __cplusplus
}
#endif

#endif
