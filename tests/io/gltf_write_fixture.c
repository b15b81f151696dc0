/* Test meshes for the glTF writer tests (see the header). */
#include "gltf_write_fixture.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int gltf_fixture_make(gltf_fixture *f, int n, int flat)
{
    memset(f, 0, sizeof *f);
    size_t nv = (size_t)n * n, nf = 2 * (size_t)(n - 1) * (n - 1);
    f->positions = malloc(nv * 3 * sizeof(float));
    f->uvs = malloc(nv * 2 * sizeof(float));
    f->colors = malloc(nv * 3 * sizeof(float));
    f->faces = malloc(nf * 3 * sizeof(uint32_t));
    if (!f->positions || !f->uvs || !f->colors || !f->faces) {
        gltf_fixture_free(f);
        return -1;
    }
    for (int j = 0; j < n; j++) {
        for (int i = 0; i < n; i++) {
            size_t v = (size_t)j * n + i;
            float x = 2.0f * i / (n - 1), y = 2.0f * j / (n - 1);
            f->positions[3 * v + 0] = x;
            f->positions[3 * v + 1] = y;
            f->positions[3 * v + 2] = flat ? 0.0f : 0.3f * sinf(3 * x) * cosf(2 * y);
            f->uvs[2 * v + 0] = x / 2;
            f->uvs[2 * v + 1] = y / 2;
            f->colors[3 * v + 0] = x / 2;
            f->colors[3 * v + 1] = y / 2;
            f->colors[3 * v + 2] = 0.25f;
        }
    }
    size_t t = 0;
    for (int j = 0; j + 1 < n; j++) {
        for (int i = 0; i + 1 < n; i++) {
            uint32_t a = (uint32_t)(j * n + i), b = a + 1, c = a + (uint32_t)n, d = c + 1;
            uint32_t *q = f->faces + 3 * t;
            q[0] = a, q[1] = b, q[2] = d, q[3] = a, q[4] = d, q[5] = c;
            t += 2;
        }
    }
    uint8_t pixels[8 * 8 * 3];
    for (int p = 0; p < 64; p++) {
        uint8_t on = ((p % 8) + (p / 8)) % 2 ? 230 : 40;
        pixels[3 * p + 0] = on, pixels[3 * p + 1] = 120, pixels[3 * p + 2] = (uint8_t)(255 - on);
    }
    ins_io_image8 image = {.pixels = pixels, .width = 8, .height = 8, .num_channels = 3};
    if (ins_io_png_encode(&f->png, &image) != INS_IO_STATUS_OK) {
        gltf_fixture_free(f);
        return -1;
    }
    f->mesh = (ins_io_glb_mesh){.positions = f->positions,
                                .uvs = f->uvs,
                                .colors = f->colors,
                                .faces = f->faces,
                                .num_vertices = nv,
                                .num_faces = nf,
                                .texture_png = f->png.data,
                                .texture_png_size = f->png.size};
    return 0;
}

void gltf_fixture_free(gltf_fixture *f)
{
    free(f->positions);
    free(f->uvs);
    free(f->colors);
    free(f->faces);
    if (f->png.data) {
        ins_io_buffer_free(&f->png);
    }
    memset(f, 0, sizeof *f);
}

void gltf_fixture_frame(const gltf_fixture *f, int k, float *out)
{
    for (size_t v = 0; v < f->mesh.num_vertices; v++) {
        const float *p = f->positions + 3 * v;
        out[3 * v + 0] = p[0] + 0.05f * sinf(0.4f * k + p[1]);
        out[3 * v + 1] = p[1];
        out[3 * v + 2] = p[2] + 0.2f * sinf(0.3f * k + 2 * p[0]);
    }
}
