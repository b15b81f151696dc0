/* The labelled checker bake: patches of a 3D grid of cubic cells, each with its own hue,
 * a checker inside, and its number. */
#include "atlas_impl.h"

#include "ins_draw.h"

#include <stdio.h>
#include <string.h>

typedef struct grid {
    float lo[3];
    double cell, square;
    int dims[3];
} grid;

static size_t cell_key(const grid *g, const float *p, int *square_parity)
{
    size_t key = 0, stride = 1;
    int parity = 0;
    for (int a = 0; a < 3; a++) {
        double x = (p[a] - g->lo[a]) / g->cell;
        int i = (int)floor(x);
        i = i < 0 ? 0 : (i >= g->dims[a] ? g->dims[a] - 1 : i);
        key += stride * (size_t)i;
        stride *= (size_t)g->dims[a];
        parity += (int)floor((p[a] - g->lo[a]) / g->square);
    }
    *square_parity = parity & 1;
    return key;
}

static void hsv_to_rgb(double h, double s, double v, uint8_t *rgb)
{
    double c = v * s, hp = h * 6, x = c * (1 - fabs(fmod(hp, 2) - 1)), m = v - c;
    double r = 0, g = 0, b = 0;
    switch ((int)hp % 6) {
    case 0: r = c, g = x; break;
    case 1: r = x, g = c; break;
    case 2: g = c, b = x; break;
    case 3: g = x, b = c; break;
    case 4: r = x, b = c; break;
    default: r = c, b = x; break;
    }
    rgb[0] = (uint8_t)lround(255 * (r + m));
    rgb[1] = (uint8_t)lround(255 * (g + m));
    rgb[2] = (uint8_t)lround(255 * (b + m));
}

typedef struct label_acc {
    uint32_t chart;     /* the chart holding the patch's largest piece */
    size_t best_count;
    double sx, sy, n;   /* mean texel of that piece */
    size_t anchor;      /* its texel nearest that mean */
    double anchor_d2;
} label_acc;

typedef struct piece {
    uint64_t key; /* patch << 32 | chart */
} piece;

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : (x > y);
}

/* Numbers each patch in its largest piece: text clipped to that piece. */
static int draw_labels(ins_io_image8 *img, const ins_atlas *atlas, const atlas_bake *b,
                       const int32_t *patch, size_t num_patches)
{
    size_t n = (size_t)b->size * b->size, m = 0;
    uint64_t *keys = malloc(n * sizeof *keys);
    label_acc *acc = calloc(num_patches, sizeof *acc);
    if (!keys || !acc) {
        free(keys), free(acc);
        return 0;
    }
    for (size_t t = 0; t < n; t++) {
        if (patch[t] >= 0) {
            keys[m++] = (uint64_t)patch[t] << 32 | atlas->face_chart[b->face[t]];
        }
    }
    qsort(keys, m, sizeof *keys, cmp_u64);
    for (size_t i = 0; i < m;) {
        size_t j = i;
        while (j < m && keys[j] == keys[i]) {
            j++;
        }
        label_acc *a = &acc[keys[i] >> 32];
        if (j - i > a->best_count) {
            a->best_count = j - i;
            a->chart = (uint32_t)keys[i];
        }
        i = j;
    }
    free(keys);
    for (int pass = 0; pass < 2; pass++) {
        for (size_t t = 0; t < n; t++) {
            if (patch[t] < 0) {
                continue;
            }
            label_acc *a = &acc[patch[t]];
            if (atlas->face_chart[b->face[t]] != a->chart) {
                continue;
            }
            double x = (double)(t % (size_t)b->size), y = (double)(t / (size_t)b->size);
            if (pass == 0) {
                a->sx += x, a->sy += y, a->n += 1;
            } else {
                double dx = x - a->sx / a->n, dy = y - a->sy / a->n, d2 = dx * dx + dy * dy;
                if (a->n > 0 && (a->anchor_d2 == 0 || d2 < a->anchor_d2 - 1e-12)) {
                    a->anchor = t;
                    a->anchor_d2 = d2 + 1e-9;
                }
            }
        }
    }
    const int scale = b->size >= 1024 ? 2 : 1;
    static const uint8_t white[3] = {255, 255, 255};
    uint8_t scratch_px[(6 * 8) * 2 * 7 * 2 * 3];
    for (size_t id = 0; id < num_patches; id++) {
        label_acc *a = &acc[id];
        if (a->n == 0) {
            continue;
        }
        char text[24];
        snprintf(text, sizeof text, "%zu", id);
        int tw = ins_draw_text_width(scale, text), th = INS_DRAW_FONT_HEIGHT * scale;
        ins_io_image8 scratch = {scratch_px, tw, th, 3};
        memset(scratch_px, 0, (size_t)tw * th * 3);
        ins_draw_text(&scratch, 0, 0, scale, white, text);
        int ax = (int)(a->anchor % (size_t)b->size) - tw / 2;
        int ay = (int)(a->anchor / (size_t)b->size) - th / 2;
        for (int j = 0; j < th; j++) {
            for (int i = 0; i < tw; i++) {
                int x = ax + i, y = ay + j;
                if (!scratch_px[3 * ((size_t)j * tw + i)] || x < 0 || y < 0 || x >= b->size ||
                    y >= b->size) {
                    continue;
                }
                size_t t = (size_t)y * b->size + x;
                if (patch[t] == (int32_t)id && atlas->face_chart[b->face[t]] == a->chart) {
                    memset(img->pixels + 3 * t, 0, 3); /* black ink on the light checker */
                }
            }
        }
    }
    free(acc);
    return 1;
}

ins_status ins_atlas_bake_checker(ins_io_image8 *out, uint8_t *coverage, const ins_atlas *atlas,
                                  const ins_atlas_checker_options *options)
{
    ATLAS_ASSERT(out && atlas);
    ins_atlas_checker_options o = {0};
    if (options) {
        o = *options;
    }
    int cells = o.cells ? o.cells : 6, squares = o.squares ? o.squares : 4;
    if (cells < 1 || cells > 256 || squares < 1 || squares > 64) {
        memset(out, 0, sizeof *out);
        return ins_fail(INS_ERR_INVALID, "checker bake: %d cells, %d squares (want 1-256, 1-64)",
                        cells, squares);
    }
    atlas_bake b;
    ins_status st = atlas_bake_begin(&b, out, atlas, &o.bake);
    if (st != INS_OK) {
        return st;
    }
    grid g;
    float hi[3];
    for (int a = 0; a < 3; a++) {
        g.lo[a] = INFINITY, hi[a] = -INFINITY;
    }
    for (size_t v = 0; v < atlas->num_vertices; v++) {
        for (int a = 0; a < 3; a++) {
            g.lo[a] = fminf(g.lo[a], atlas->positions[3 * v + a]);
            hi[a] = fmaxf(hi[a], atlas->positions[3 * v + a]);
        }
    }
    double longest = fmax(hi[0] - g.lo[0], fmax(hi[1] - g.lo[1], hi[2] - g.lo[2]));
    g.cell = longest > 0 ? longest / cells : 1;
    g.square = g.cell / squares;
    size_t num_cells = 1;
    for (int a = 0; a < 3; a++) {
        g.dims[a] = (int)ceil((hi[a] - g.lo[a]) / g.cell);
        g.dims[a] = g.dims[a] < 1 ? 1 : (g.dims[a] > cells ? cells : g.dims[a]);
        num_cells *= (size_t)g.dims[a];
    }
    size_t n = (size_t)b.size * b.size;
    int32_t *patch = malloc(n * sizeof *patch);
    int32_t *number = malloc(num_cells * sizeof *number);
    unsigned char *parity = malloc(n);
    if (!patch || !number || !parity) {
        free(patch), free(number), free(parity);
        atlas_bake_end(&b);
        ins_io_image8_free(out);
        return ins_fail(INS_ERR_NOMEM, "checker bake: out of memory");
    }
    for (size_t c = 0; c < num_cells; c++) {
        number[c] = -1;
    }
    for (size_t t = 0; t < n; t++) {
        patch[t] = -1;
        if (b.face[t] >= 0) {
            float p[3];
            int par;
            atlas_texel_point(atlas, &b, t, p);
            size_t key = cell_key(&g, p, &par);
            patch[t] = (int32_t)key;
            parity[t] = (unsigned char)par;
            number[key] = 0;
        }
    }
    size_t num_patches = 0;
    for (size_t c = 0; c < num_cells; c++) {
        if (number[c] == 0) {
            number[c] = (int32_t)num_patches++;
        }
    }
    for (size_t t = 0; t < n; t++) {
        if (patch[t] >= 0) {
            patch[t] = number[patch[t]];
            double hue = fmod(0.13 + 0.6180339887 * patch[t], 1.0);
            hsv_to_rgb(hue, 0.6, parity[t] ? 0.95 : 0.72, out->pixels + 3 * t);
        }
    }
    int ok = o.no_labels || draw_labels(out, atlas, &b, patch, num_patches);
    free(patch), free(number), free(parity);
    if (!ok) {
        atlas_bake_end(&b);
        ins_io_image8_free(out);
        return ins_fail(INS_ERR_NOMEM, "checker bake: out of memory");
    }
    atlas_bake_finish(&b, out, coverage);
    return INS_OK;
}
