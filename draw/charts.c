/* Bar charts (ins_draw.h). */
#include "ins_draw.h"

#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static const uint8_t chart_white[3] = {255, 255, 255};
static const uint8_t chart_ink[3] = {30, 30, 30};
static const uint8_t chart_grid[3] = {225, 225, 225};

/* Copies text into buf, shortened with ".." to at most max_chars characters. */
static const char *fit_text(char *buf, size_t size, const char *text, int max_chars)
{
    snprintf(buf, size, "%s", text ? text : "");
    if (max_chars < 0)
        max_chars = 0;
    if ((int)strlen(buf) > max_chars && (size_t)max_chars < size) {
        buf[max_chars] = '\0';
        if (max_chars >= 3)
            buf[max_chars - 2] = buf[max_chars - 1] = '.';
    }
    return buf;
}

void ins_draw_bar_chart_render(ins_io_image8 *image, const ins_draw_bar_chart *chart)
{
    assert(image && chart && chart->n >= 0 && (chart->n == 0 || (chart->labels && chart->values)));
    const int W = image->width, H = image->height, n = chart->n;
    const char *fmt = chart->value_format ? chart->value_format : "%.3g";
    const int s = ins_draw_chart_text_scale(W, H);
    const int line = (INS_DRAW_FONT_HEIGHT + 3) * s;
    char buf[128];
    ins_draw_fill_rect(image, 0, 0, W, H, chart_white);
    if (chart->title)
        ins_draw_text(image, (W - ins_draw_text_width(s, chart->title)) / 2, line / 2, s, chart_ink,
                      chart->title);

    double lo = 0, hi = 0;
    for (int i = 0; i < n; i++)
        if (isfinite(chart->values[i]))
            lo = fmin(lo, chart->values[i]), hi = fmax(hi, chart->values[i]);
    if (!(hi > lo))
        hi = lo + 1;
    ins_draw_ticks ticks;
    ins_draw_ticks_linear(&ticks, lo, hi, 5);
    lo = ticks.lo;
    hi = ticks.hi;

    /* Plot area: room for the tick labels at the left, title and value above, labels below. */
    int tick_chars = 0;
    for (int i = 0; i < ticks.count; i++) {
        ins_draw_tick_label(buf, sizeof buf, &ticks, ticks.values[i]);
        int k = (int)strlen(buf);
        if (k > tick_chars)
            tick_chars = k;
    }
    int px0 = (tick_chars * INS_DRAW_FONT_ADVANCE + 4) * s + 4, px1 = W - 8 * s;
    int py0 = 3 * line, py1 = H - 2 * line;
    if (px1 <= px0 || py1 <= py0)
        return;
    if (chart->y_label)
        ins_draw_text(image, 4, 2 * line - line / 2, s, chart_ink, chart->y_label);
#define CHART_Y(v) (py1 - (int)lround(((v) - lo) / (hi - lo) * (double)(py1 - py0)))
    for (int i = 0; i < ticks.count; i++) {
        int y = CHART_Y(ticks.values[i]);
        ins_draw_fill_rect(image, px0, y, px1, y + 1, chart_grid);
        ins_draw_tick_label(buf, sizeof buf, &ticks, ticks.values[i]);
        ins_draw_text(image, px0 - 4 * s - ins_draw_text_width(s, buf),
                      y - INS_DRAW_FONT_HEIGHT * s / 2, s, chart_ink, buf);
    }
    int y0 = CHART_Y(0.0);
    ins_draw_fill_rect(image, px0 - 1, py0, px0 + 1, py1 + 1, chart_ink); /* y axis */
    ins_draw_fill_rect(image, px0, y0, px1, y0 + 1, chart_ink);           /* zero line */
    if (n == 0)
        return;
    int slot = (px1 - px0) / n;
    int max_chars = (slot - 2 * s) / (INS_DRAW_FONT_ADVANCE * s);
    for (int i = 0; i < n; i++) {
        int bx0 = px0 + i * slot + slot / 6, bx1 = px0 + (i + 1) * slot - slot / 6;
        if (bx1 <= bx0)
            bx1 = bx0 + 1;
        int cxm = (bx0 + bx1) / 2;
        double v = chart->values[i];
        int top;
        if (isfinite(v)) {
            int yv = CHART_Y(v);
            uint8_t rgb[3];
            ins_draw_palette(i, rgb);
            ins_draw_fill_rect(image, bx0, yv < y0 ? yv : y0 + 1, bx1, yv < y0 ? y0 : yv + 1, rgb);
            snprintf(buf, sizeof buf, fmt, v);
            top = yv < y0 ? yv : y0;
        } else {
            snprintf(buf, sizeof buf, "n/a");
            top = y0;
        }
        char fitted[128];
        fit_text(fitted, sizeof fitted, buf, max_chars > 3 ? max_chars : 3);
        ins_draw_text(image, cxm - ins_draw_text_width(s, fitted) / 2,
                      top - (INS_DRAW_FONT_HEIGHT + 3) * s, s, chart_ink, fitted);
        fit_text(fitted, sizeof fitted, chart->labels[i], max_chars);
        ins_draw_text(image, cxm - ins_draw_text_width(s, fitted) / 2, py1 + line / 2, s,
                      chart_ink, fitted);
    }
#undef CHART_Y
}
