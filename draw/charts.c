/* Bar charts, drawn with cairo (ins_draw.h). */
#include "draw_impl.h"

#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static const uint8_t chart_white[3] = {255, 255, 255};
static const uint8_t chart_ink[3] = {25, 25, 25};
static const uint8_t chart_grid[3] = {228, 228, 228};

static void bar_chart_draw(cairo_t *cr, int W, int H, const ins_draw_bar_chart *chart, ins_draw_chart_layout *lay)
{
    const int n = chart->n;
    const char *fmt = chart->value_format ? chart->value_format : "%.3g";
    const double s = ins_draw_chart_scale(W, H), gap = 4 * s, frame = s > 1.5 ? 2 : 1;
    const ins_draw_label_style tick_st = {.size = 9 * s, .align = INS_DRAW_ALIGN_RIGHT},
                               bar_st = {.size = 9 * s, .align = INS_DRAW_ALIGN_CENTER},
                               axis_st = {.size = 10 * s, .align = INS_DRAW_ALIGN_CENTER, .up = 1},
                               title_st = {.size = 12 * s, .bold = 1, .align = INS_DRAW_ALIGN_CENTER};
    const double th = draw_label_height(cr, &tick_st), ah = draw_label_height(cr, &axis_st),
                 tih = draw_label_height(cr, &title_st);
    char buf[128], fitted[256];
    draw_fill_box(cr, 0, 0, W, H, chart_white);
    draw_set_rgb(cr, chart_ink);
    if (chart->title && chart->title[0])
        lay->title = draw_label(cr, W / 2.0, 2 * gap, &title_st, chart->title);

    double lo = 0, hi = 0;
    for (int i = 0; i < n; i++)
        if (isfinite(chart->values[i]))
            lo = fmin(lo, chart->values[i]), hi = fmax(hi, chart->values[i]);
    if (!(hi > lo))
        hi = lo + 1;
    /* Plot area: the title and the value labels above, the bar labels below, the tick
     * labels and the y title at the left. */
    double top = 2 * gap + (chart->title && chart->title[0] ? tih + 2 * gap : 0) + th + gap;
    double bottom = H - 2 * gap - th - gap;
    ins_draw_ticks ticks;
    int intervals = (int)((bottom - top) / (2.4 * th));
    ins_draw_ticks_linear(&ticks, lo, hi, intervals < 2 ? 2 : intervals > 8 ? 8 : intervals);
    lo = ticks.lo;
    hi = ticks.hi;
    double tick_w = 0;
    for (int i = 0; i < ticks.count; i++) {
        ins_draw_tick_label(buf, sizeof buf, &ticks, ticks.values[i]);
        tick_w = fmax(tick_w, draw_label_width(cr, &tick_st, buf));
    }
    const int has_y = chart->y_label && chart->y_label[0];
    const double px0 = floor(2 * gap + (has_y ? ah + 2 * gap : 0) + tick_w + gap + frame), px1 = floor(W - 8 * s);
    const double py0 = floor(top), py1 = floor(bottom);
    if (px1 - px0 < 4 || py1 - py0 < 4)
        return;
    lay->plot = (ins_draw_box){(int)px0, (int)py0, (int)px1, (int)py1};
#define CHART_Y(v) (py1 - round(((v) - lo) / (hi - lo) * (py1 - py0)))
    for (int i = 0; i < ticks.count; i++) {
        double y = CHART_Y(ticks.values[i]);
        draw_fill_box(cr, px0, y, px1, y + 1, chart_grid);
        ins_draw_tick_label(buf, sizeof buf, &ticks, ticks.values[i]);
        draw_set_rgb(cr, chart_ink);
        draw_label(cr, px0 - frame - gap, y + 0.5 - th / 2, &tick_st, buf);
    }
    lay->y_ticks = ticks.count;
    if (has_y) {
        draw_label_fit(cr, fitted, sizeof fitted, &axis_st, chart->y_label, py1 - py0);
        draw_set_rgb(cr, chart_ink);
        lay->y_label = draw_label(cr, 2 * gap, (py0 + py1) / 2, &axis_st, fitted);
    }
    const double y0 = CHART_Y(0.0);
    if (n > 0) {
        double slot = (px1 - px0) / n;
        for (int i = 0; i < n; i++) {
            double bx0 = round(px0 + i * slot + slot / 6), bx1 = round(px0 + (i + 1) * slot - slot / 6);
            if (bx1 <= bx0)
                bx1 = bx0 + 1;
            double cx = (bx0 + bx1) / 2, v = chart->values[i], top_y = y0;
            if (isfinite(v)) {
                double yv = CHART_Y(v);
                uint8_t rgb[3];
                ins_draw_palette(i, rgb);
                if (yv < y0)
                    draw_fill_box(cr, bx0, yv, bx1, y0, rgb);
                else
                    draw_fill_box(cr, bx0, y0 + 1, bx1, yv + 1, rgb);
                snprintf(buf, sizeof buf, fmt, v);
                top_y = fmin(yv, y0);
            } else {
                snprintf(buf, sizeof buf, "n/a");
            }
            draw_set_rgb(cr, chart_ink);
            draw_label_fit(cr, fitted, sizeof fitted, &bar_st, buf, slot - 2 * s);
            draw_label(cr, cx, top_y - gap / 2 - th, &bar_st, fitted);
            draw_label_fit(cr, fitted, sizeof fitted, &bar_st, chart->labels[i], slot - 2 * s);
            draw_label(cr, cx, py1 + frame + gap, &bar_st, fitted);
        }
    }
    draw_fill_box(cr, px0 - frame, py0, px0, py1 + frame, chart_ink); /* y axis */
    draw_fill_box(cr, px0, y0, px1, y0 + 1, chart_ink);               /* zero line */
#undef CHART_Y
}

void ins_draw_bar_chart_render(ins_io_image8 *image, const ins_draw_bar_chart *chart)
{
    draw_check_image(image);
    assert(chart && chart->n >= 0 && (chart->n == 0 || (chart->labels && chart->values)));
    ins_draw_chart_layout lay = {{0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, 0, 0, 0};
    draw_canvas canvas;
    if (draw_canvas_open(&canvas, image, 0, 0, image->width, image->height, 0)) {
        bar_chart_draw(canvas.cr, image->width, image->height, chart, &lay);
        draw_canvas_close(&canvas);
    }
    if (chart->layout)
        *chart->layout = lay;
}
