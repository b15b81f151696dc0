/* The procedural character's labelled texture: one tile per body part, each with its own
 * colour, a checker pattern and the part's name in ins_draw's 5x7 bitmap font. */
#include "synth_impl.h"

#include "ins_draw.h"

#include <math.h>
#include <string.h>

/* A saturated colour of hue h in [0, 1). */
static void hue_rgb(double h, double sat, double val, uint8_t rgb[3])
{
    double c[3];
    for (int i = 0; i < 3; i++) {
        double k = fmod(5 - 2 * i + h * 6, 6); /* channel order r, g, b: k = 5, 3, 1 */
        double f = fmax(0, fmin(fmin(k, 4 - k), 1));
        c[i] = val * (1 - sat * f);
    }
    for (int i = 0; i < 3; i++) rgb[i] = (uint8_t)lround(255 * fmin(fmax(c[i], 0), 1));
}

ins_status synth_texture_paint(ins_io_image8 *out, int cols, int rows, int tile_px,
                               const char *const *labels, int num_tiles)
{
    SYNTH_ASSERT(out && cols > 0 && rows > 0 && tile_px >= 16 && num_tiles <= cols * rows);
    memset(out, 0, sizeof *out);
    ins_io_image8 im = {NULL, cols * tile_px, rows * tile_px, 3};
    if (!(im.pixels = malloc(3 * (size_t)im.width * im.height))) return ins_fail(INS_ERR_NOMEM, "out of memory");
    const uint8_t white[3] = {255, 255, 255}, dark[3] = {24, 24, 24}, grey[3] = {128, 128, 128};
    int check = tile_px / 8 > 0 ? tile_px / 8 : 1;
    for (int k = 0; k < cols * rows; k++) {
        int x0 = (k % cols) * tile_px, y0 = (k / cols) * tile_px;
        if (k >= num_tiles) {
            ins_draw_fill_rect(&im, x0, y0, x0 + tile_px, y0 + tile_px, grey);
            continue;
        }
        /* Hues spread by the golden ratio so that neighbouring parts differ; checks of a
         * light and a deep shade of it. */
        double h = fmod(k * 0.6180339887, 1.0);
        uint8_t light[3], deep[3];
        hue_rgb(h, 0.55, 0.95, light);
        hue_rgb(h, 0.85, 0.70, deep);
        for (int cy = 0; cy * check < tile_px; cy++)
            for (int cx = 0; cx * check < tile_px; cx++)
                ins_draw_fill_rect(&im, x0 + cx * check, y0 + cy * check, x0 + (cx + 1) * check,
                                   y0 + (cy + 1) * check, ((cx + cy) & 1) ? deep : light);
        /* The label and the tile number in a dark box in the middle. */
        char num[16];
        snprintf(num, sizeof num, "%d", k);
        const char *label = labels[k] ? labels[k] : "";
        int scale = 3;
        while (scale > 1 && ins_draw_text_width(scale, label) > tile_px - 12) scale--;
        int lw = ins_draw_text_width(scale, label), nw = ins_draw_text_width(scale, num);
        int lh = INS_DRAW_FONT_HEIGHT * scale;
        int bw = (lw > nw ? lw : nw) + 8, bh = 2 * lh + 3 * scale + 8;
        int bx = x0 + (tile_px - bw) / 2, by = y0 + (tile_px - bh) / 2;
        ins_draw_fill_rect(&im, bx, by, bx + bw, by + bh, dark);
        ins_draw_text(&im, x0 + (tile_px - lw) / 2, by + 4, scale, white, label);
        ins_draw_text(&im, x0 + (tile_px - nw) / 2, by + 4 + lh + 3 * scale, scale, white, num);
    }
    *out = im;
    return INS_OK;
}
