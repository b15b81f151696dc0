/* What every bake shares: rasterising the atlas's uv triangles to texel centres,
 * dilation past chart borders, and the linear-light float copy. */
#include "atlas_impl.h"

#include "ins_draw.h"

#include <string.h>

void ins_atlas_rasterize(const ins_atlas *atlas, int size, int32_t *face, float *bary)
{
    ATLAS_ASSERT(atlas && face && bary && size > 0);
    for (size_t i = 0; i < (size_t)size * size; i++) {
        face[i] = -1;
    }
    for (size_t f = 0; f < atlas->num_faces; f++) {
        double p[3][2];
        for (int k = 0; k < 3; k++) {
            const float *uv = atlas->uvs + 2 * (size_t)atlas->faces[3 * f + k];
            p[k][0] = (double)uv[0] * size;
            p[k][1] = (double)uv[1] * size;
        }
        double area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
        if (area == 0) {
            continue;
        }
        double xmin = fmin(p[0][0], fmin(p[1][0], p[2][0])), xmax = fmax(p[0][0], fmax(p[1][0], p[2][0]));
        double ymin = fmin(p[0][1], fmin(p[1][1], p[2][1])), ymax = fmax(p[0][1], fmax(p[1][1], p[2][1]));
        int x0 = (int)floor(xmin - 0.5), x1 = (int)ceil(xmax - 0.5);
        int y0 = (int)floor(ymin - 0.5), y1 = (int)ceil(ymax - 0.5);
        x0 = x0 < 0 ? 0 : x0, y0 = y0 < 0 ? 0 : y0;
        x1 = x1 >= size ? size - 1 : x1, y1 = y1 >= size ? size - 1 : y1;
        for (int y = y0; y <= y1; y++) {
            for (int x = x0; x <= x1; x++) {
                double cx = x + 0.5, cy = y + 0.5, w[3];
                for (int k = 0; k < 3; k++) {
                    const double *a = p[(k + 1) % 3], *b = p[(k + 2) % 3];
                    w[k] = ((b[0] - a[0]) * (cy - a[1]) - (cx - a[0]) * (b[1] - a[1])) / area;
                }
                /* Inclusive edges (a small tolerance), so no gap opens between neighbours. */
                if (w[0] < -1e-9 || w[1] < -1e-9 || w[2] < -1e-9) {
                    continue;
                }
                size_t t = (size_t)y * size + x;
                face[t] = (int32_t)f;
                double sum = w[0] + w[1] + w[2];
                for (int k = 0; k < 3; k++) {
                    bary[3 * t + k] = (float)(fmax(w[k], 0) / sum);
                }
            }
        }
    }
}

void ins_atlas_dilate(ins_io_image8 *image, uint8_t *coverage, int passes)
{
    ATLAS_ASSERT(image && coverage && image->pixels);
    const int w = image->width, h = image->height, nc = image->num_channels;
    const uint8_t fresh = 0xff; /* filled in this pass: not yet a source */
    for (int pass = 0; pass < passes; pass++) {
        size_t filled = 0;
        for (int y = 0; y < h; y++) {
            for (int x = 0; x < w; x++) {
                size_t t = (size_t)y * w + x;
                if (coverage[t] != INS_ATLAS_TEXEL_EMPTY) {
                    continue;
                }
                int sum[4] = {0, 0, 0, 0}, n = 0;
                for (int dy = -1; dy <= 1; dy++) {
                    for (int dx = -1; dx <= 1; dx++) {
                        int xx = x + dx, yy = y + dy;
                        if (xx < 0 || yy < 0 || xx >= w || yy >= h) {
                            continue;
                        }
                        size_t s = (size_t)yy * w + xx;
                        if (coverage[s] == INS_ATLAS_TEXEL_EMPTY || coverage[s] == fresh) {
                            continue;
                        }
                        for (int c = 0; c < nc; c++) {
                            sum[c] += image->pixels[s * nc + c];
                        }
                        n++;
                    }
                }
                if (n > 0) {
                    for (int c = 0; c < nc; c++) {
                        image->pixels[t * nc + c] = (uint8_t)((sum[c] + n / 2) / n);
                    }
                    coverage[t] = fresh;
                    filled++;
                }
            }
        }
        for (size_t t = 0; t < (size_t)w * h; t++) {
            if (coverage[t] == fresh) {
                coverage[t] = INS_ATLAS_TEXEL_DILATED;
            }
        }
        if (filled == 0) {
            break;
        }
    }
}

ins_status ins_atlas_image_linear(ins_io_image *out, const ins_io_image8 *image)
{
    ATLAS_ASSERT(out && image && image->pixels && image->num_channels >= 3);
    memset(out, 0, sizeof *out);
    size_t n = (size_t)image->width * image->height;
    out->pixels = malloc(n * 3 * sizeof *out->pixels);
    if (!out->pixels) {
        return ins_fail(INS_ERR_NOMEM, "atlas: out of memory for a %d x %d image", image->width,
                        image->height);
    }
    float table[256];
    for (int i = 0; i < 256; i++) {
        table[i] = ins_draw_srgb8_to_linear((uint8_t)i);
    }
    for (size_t i = 0; i < n; i++) {
        for (int c = 0; c < 3; c++) {
            out->pixels[3 * i + c] = table[image->pixels[i * image->num_channels + c]];
        }
    }
    out->width = image->width;
    out->height = image->height;
    out->num_channels = 3;
    return INS_OK;
}

/* Shared by the bakes: allocates the image and the texel raster; see atlas_impl.h. */
ins_status atlas_bake_begin(atlas_bake *b, ins_io_image8 *out, const ins_atlas *atlas,
                            const ins_atlas_bake_options *options)
{
    memset(b, 0, sizeof *b);
    memset(out, 0, sizeof *out);
    ins_atlas_bake_options o = {0};
    if (options) {
        o = *options;
    }
    b->size = o.size ? o.size : atlas->texture_size;
    b->passes = o.dilate_passes == 0 ? 8 : (o.dilate_passes < 0 ? 0 : o.dilate_passes);
    if (b->size < 1 || b->size > 32768) {
        return ins_fail(INS_ERR_INVALID, "atlas bake: size %d (want 1 to 32768)", b->size);
    }
    size_t n = (size_t)b->size * b->size;
    b->face = malloc(n * sizeof *b->face);
    b->bary = malloc(n * 3 * sizeof *b->bary);
    b->coverage = calloc(n, 1);
    out->pixels = calloc(n, 3);
    if (!b->face || !b->bary || !b->coverage || !out->pixels) {
        atlas_bake_end(b);
        ins_io_image8_free(out);
        return ins_fail(INS_ERR_NOMEM, "atlas bake: out of memory for %d x %d texels", b->size,
                        b->size);
    }
    out->width = out->height = b->size;
    out->num_channels = 3;
    ins_atlas_rasterize(atlas, b->size, b->face, b->bary);
    for (size_t t = 0; t < n; t++) {
        if (b->face[t] >= 0) {
            b->coverage[t] = INS_ATLAS_TEXEL_INSIDE;
        }
    }
    return INS_OK;
}

void atlas_texel_point(const ins_atlas *atlas, const atlas_bake *b, size_t t, float *p)
{
    const uint32_t *tri = atlas->faces + 3 * (size_t)b->face[t];
    for (int a = 0; a < 3; a++) {
        p[a] = 0;
        for (int k = 0; k < 3; k++) {
            p[a] += b->bary[3 * t + k] * atlas->positions[3 * (size_t)tri[k] + a];
        }
    }
}

void atlas_bake_finish(atlas_bake *b, ins_io_image8 *out, uint8_t *coverage)
{
    ins_atlas_dilate(out, b->coverage, b->passes);
    if (coverage) {
        memcpy(coverage, b->coverage, (size_t)b->size * b->size);
    }
    atlas_bake_end(b);
}

void atlas_bake_end(atlas_bake *b)
{
    free(b->face);
    free(b->bary);
    free(b->coverage);
    memset(b, 0, sizeof *b);
}
