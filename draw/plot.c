/* Line charts with real axes, drawn with cairo: nice ticks, tick labels, axis titles, a
 * title and a legend (ins_draw.h). The chart palette and scale live here too. */
#include "draw_impl.h"

#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* Okabe & Ito's colour-blind-safe set, in an order whose first colours also differ in
 * lightness (blue, orange, green, vermilion, purple, sky, yellow, grey). */
static const uint8_t plot_palette[8][3] = {{0, 114, 178},   {230, 159, 0},  {0, 158, 115},
                                           {213, 94, 0},    {204, 121, 167}, {86, 180, 233},
                                           {170, 150, 30},  {90, 90, 90}};
static const uint8_t plot_white[3] = {255, 255, 255};
static const uint8_t plot_ink[3] = {25, 25, 25};
static const uint8_t plot_grid[3] = {232, 232, 232};
static const uint8_t plot_legend_edge[3] = {200, 200, 200};

void ins_draw_palette(int i, uint8_t rgb[3])
{
    assert(i >= 0 && rgb);
    memcpy(rgb, plot_palette[i % 8], 3);
}

double ins_draw_chart_scale(int width, int height)
{
    double s = fmin(width / 480.0, height / 300.0);
    return s < 1 ? 1 : s > 8 ? 8 : s;
}

typedef struct {
    ins_draw_ticks xt, yt;
    double px0, py0, px1, py1; /* plot area in continuous pixel coordinates */
} plot_axes;

static double axis_pos(const ins_draw_ticks *t, double v, double p0, double p1)
{
    double a = t->log ? log10(t->lo) : t->lo, b = t->log ? log10(t->hi) : t->hi;
    double u = t->log ? log10(v) : v;
    return p0 + (u - a) / (b - a) * (p1 - p0);
}

static int point_ok(const ins_draw_line_chart *c, double x, double y)
{
    return isfinite(x) && isfinite(y) && (!c->y_log || y > 0);
}

static int series_marker(const ins_draw_series *s, int index)
{
    return s->marker < 0 ? index % 4 + 1 : s->marker;
}

static void series_colour(const ins_draw_series *s, int index, uint8_t rgb[3])
{
    if (s->rgb)
        memcpy(rgb, s->rgb, 3);
    else
        ins_draw_palette(index, rgb);
}

/* Widest tick label of ticks t in that style. */
static double tick_labels_width(cairo_t *cr, const ins_draw_ticks *t, const ins_draw_label_style *st)
{
    char buf[32];
    double w = 0;
    for (int i = 0; i < t->count; i++) {
        ins_draw_tick_label(buf, sizeof buf, t, t->values[i]);
        w = fmax(w, draw_label_width(cr, st, buf));
    }
    return w;
}

/* Calls fn for every drawn point of sr in order with its pixel position `to`; `joined`
 * when the point before it was drawn too (then `from` is that one's position), `alone`
 * when neither neighbour is drawn. */
typedef void (*series_fn)(void *ctx, const double from[2], const double to[2], int joined, int alone);

static void series_walk(const ins_draw_line_chart *c, const plot_axes *ax, const ins_draw_series *sr,
                        series_fn fn, void *ctx)
{
    double prev[2] = {0, 0};
    int have_prev = 0;
    for (int i = 0; i < sr->n; i++) {
        if (!point_ok(c, sr->x[i], sr->y[i])) {
            have_prev = 0;
            continue;
        }
        double p[2] = {axis_pos(&ax->xt, sr->x[i], ax->px0, ax->px1), axis_pos(&ax->yt, sr->y[i], ax->py1, ax->py0)};
        int next_ok = i + 1 < sr->n && point_ok(c, sr->x[i + 1], sr->y[i + 1]);
        fn(ctx, prev, p, have_prev, !have_prev && !next_ok);
        prev[0] = p[0], prev[1] = p[1], have_prev = 1;
    }
}

typedef struct {
    cairo_t *cr;
    int marker;
    double radius;
    ins_draw_box clip; /* walk_count */
    long hits;
} plot_walk;

/* The line as one cairo path, so its joints are stroked once (round joins); a lone point
 * is a zero-length segment, which a round cap draws as a dot. */
static void walk_path(void *ctx, const double from[2], const double to[2], int joined, int alone)
{
    plot_walk *w = ctx;
    (void)from;
    if (joined) {
        cairo_line_to(w->cr, to[0], to[1]);
    } else {
        cairo_move_to(w->cr, to[0], to[1]);
        if (alone)
            cairo_line_to(w->cr, to[0], to[1]);
    }
}

/* A marker's outline centred on (cx, cy), about as large as a circle of radius r. */
static void marker_path(cairo_t *cr, int shape, double cx, double cy, double r)
{
    cairo_new_sub_path(cr);
    switch (shape) {
    case 2: /* square */
        cairo_rectangle(cr, cx - 0.85 * r, cy - 0.85 * r, 1.7 * r, 1.7 * r);
        break;
    case 3: { /* diamond */
        double a = 1.15 * r;
        cairo_move_to(cr, cx, cy - a);
        cairo_line_to(cr, cx + a, cy);
        cairo_line_to(cr, cx, cy + a);
        cairo_line_to(cr, cx - a, cy);
        cairo_close_path(cr);
        break;
    }
    case 4: { /* triangle, point up, its centroid on the point */
        double a = 1.3 * r;
        for (int k = 0; k < 3; k++) {
            double t = -M_PI / 2 + k * 2 * M_PI / 3;
            (k ? cairo_line_to : cairo_move_to)(cr, cx + a * cos(t), cy + a * sin(t));
        }
        cairo_close_path(cr);
        break;
    }
    default: /* circle */
        cairo_arc(cr, cx, cy, r, 0, 2 * M_PI);
    }
}

static void walk_marker(void *ctx, const double from[2], const double to[2], int joined, int alone)
{
    plot_walk *w = ctx;
    (void)from, (void)joined, (void)alone;
    marker_path(w->cr, w->marker, to[0], to[1], w->radius);
}

/* Counts the point, and points every 4 pixels along the segment to it, inside w->clip. */
static void walk_count(void *ctx, const double from[2], const double to[2], int joined, int alone)
{
    plot_walk *w = ctx;
    (void)alone;
    int parts = joined ? 1 + (int)(fabs(to[0] - from[0]) + fabs(to[1] - from[1])) / 4 : 1;
    for (int j = 1; j <= parts; j++) {
        double u = joined ? (double)j / parts : 1;
        double x = from[0] + u * (to[0] - from[0]), y = from[1] + u * (to[1] - from[1]);
        w->hits += x >= w->clip.x0 && x < w->clip.x1 && y >= w->clip.y0 && y < w->clip.y1;
    }
}

/* How many of the chart's points, and of points every few pixels along its lines, fall in
 * the pixel box b: the legend goes where this is smallest. */
static long plot_points_in(const ins_draw_line_chart *c, const plot_axes *ax, ins_draw_box b)
{
    plot_walk w = {.clip = b};
    for (int k = 0; k < c->num_series; k++)
        series_walk(c, ax, &c->series[k], walk_count, &w);
    return w.hits;
}

static double series_width(const ins_draw_series *sr, double s)
{
    return (sr->line_width > 0 ? sr->line_width : 1.5) * s;
}

/* Draws one series: its line, then its markers. */
static void plot_series(cairo_t *cr, const ins_draw_line_chart *c, const plot_axes *ax, const ins_draw_series *sr,
                        int index, double s)
{
    uint8_t rgb[3];
    series_colour(sr, index, rgb);
    draw_set_rgb(cr, rgb);
    plot_walk w = {.cr = cr, .marker = series_marker(sr, index), .radius = 2.6 * s};
    cairo_new_path(cr);
    series_walk(c, ax, sr, walk_path, &w);
    cairo_set_line_width(cr, series_width(sr, s));
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_stroke(cr);
    if (w.marker) {
        series_walk(c, ax, sr, walk_marker, &w);
        cairo_fill(cr);
    }
}

static ins_draw_box plot_legend(cairo_t *cr, const ins_draw_line_chart *c, const plot_axes *ax, double s,
                                int *entries_out)
{
    const ins_draw_label_style st = {.size = 9 * s};
    int entries = 0;
    double name_w = 0;
    for (int k = 0; k < c->num_series; k++)
        if (c->series[k].name && c->series[k].name[0]) {
            entries++;
            name_w = fmax(name_w, draw_label_width(cr, &st, c->series[k].name));
        }
    *entries_out = entries;
    if (!entries)
        return (ins_draw_box){0, 0, 0, 0};
    const double row_h = draw_label_height(cr, &st);
    const int pad = (int)lround(5 * s), sample = (int)lround(24 * s), row = (int)ceil(row_h + 2 * s);
    int bw = (int)ceil(pad + sample + 5 * s + name_w + pad), bh = 2 * pad + entries * row - (int)lround(2 * s);
    int inset = (int)lround(6 * s), x0 = (int)ax->px0, x1 = (int)ax->px1, y0 = (int)ax->py0, y1 = (int)ax->py1;
    /* upper right, upper left, lower right, lower left; ties go to the first */
    ins_draw_box corners[4] = {{x1 - inset - bw, y0 + inset, x1 - inset, y0 + inset + bh},
                               {x0 + inset, y0 + inset, x0 + inset + bw, y0 + inset + bh},
                               {x1 - inset - bw, y1 - inset - bh, x1 - inset, y1 - inset},
                               {x0 + inset, y1 - inset - bh, x0 + inset + bw, y1 - inset}};
    int best = 0;
    long best_hits = -1;
    for (int i = 0; i < 4; i++) {
        long h = plot_points_in(c, ax, corners[i]);
        if (best_hits < 0 || h < best_hits)
            best = i, best_hits = h;
    }
    ins_draw_box b = corners[best];
    draw_fill_box(cr, b.x0, b.y0, b.x1, b.y1, plot_legend_edge);
    draw_fill_box(cr, b.x0 + 1, b.y0 + 1, b.x1 - 1, b.y1 - 1, plot_white);
    cairo_save(cr);
    cairo_rectangle(cr, b.x0, b.y0, b.x1 - b.x0, b.y1 - b.y0);
    cairo_clip(cr);
    int y = b.y0 + pad;
    for (int k = 0; k < c->num_series; k++) {
        const ins_draw_series *sr = &c->series[k];
        if (!sr->name || !sr->name[0])
            continue;
        uint8_t rgb[3];
        series_colour(sr, k, rgb);
        /* the sample's centre on a pixel centre, so a line 1 px or wider covers a row of
         * pixels wholly (their colour exactly the series') */
        double cy = floor(y + row_h / 2) + 0.5, sx0 = b.x0 + pad, sx1 = sx0 + sample;
        draw_set_rgb(cr, rgb);
        cairo_set_line_width(cr, series_width(sr, s));
        cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
        cairo_move_to(cr, sx0, cy);
        cairo_line_to(cr, sx1, cy);
        cairo_stroke(cr);
        int m = series_marker(sr, k);
        if (m) {
            marker_path(cr, m, (sx0 + sx1) / 2, cy, 2.6 * s);
            cairo_fill(cr);
        }
        draw_set_rgb(cr, plot_ink);
        draw_label(cr, sx1 + 5 * s, y, &st, sr->name);
        y += row;
    }
    cairo_restore(cr);
    return b;
}

/* The chart on a canvas over the whole image. */
static void line_chart_draw(cairo_t *cr, int W, int H, const ins_draw_line_chart *c, ins_draw_chart_layout *lay)
{
    const double s = ins_draw_chart_scale(W, H), gap = 4 * s;
    const ins_draw_label_style tick_st = {.size = 9 * s}, axis_st = {.size = 10 * s},
                               title_st = {.size = 12 * s, .bold = 1, .align = INS_DRAW_ALIGN_CENTER};
    const double th = draw_label_height(cr, &tick_st), ah = draw_label_height(cr, &axis_st),
                 tih = draw_label_height(cr, &title_st);
    const int has_title = c->title && c->title[0], has_x = c->x_label && c->x_label[0],
              has_y = c->y_label && c->y_label[0];
    draw_fill_box(cr, 0, 0, W, H, plot_white);

    /* Data ranges (or the ones asked for). */
    double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
    for (int k = 0; k < c->num_series; k++)
        for (int i = 0; i < c->series[k].n; i++) {
            double x = c->series[k].x[i], y = c->series[k].y[i];
            if (!point_ok(c, x, y))
                continue;
            xlo = fmin(xlo, x), xhi = fmax(xhi, x), ylo = fmin(ylo, y), yhi = fmax(yhi, y);
        }
    if (c->x_lo < c->x_hi)
        xlo = c->x_lo, xhi = c->x_hi;
    if (c->y_lo < c->y_hi)
        ylo = c->y_lo, yhi = c->y_hi;
    if (!(xlo <= xhi))
        xlo = 0, xhi = 1;
    if (!(ylo <= yhi))
        ylo = c->y_log ? 1 : 0, yhi = c->y_log ? 10 : 1;

    /* Layout: title, plot, x tick labels and title below; y title and labels at the left. */
    plot_axes ax;
    const double frame = s > 1.5 ? 2 : 1, tick_len = 4 * s;
    double top = 2 * gap + (has_title ? tih + 2 * gap : 0);
    double bottom = H - 2 * gap - th - gap - frame - (has_x ? ah + gap : 0);
    int y_intervals = (int)((bottom - top) / (2.4 * th));
    if (c->y_log)
        ins_draw_ticks_log(&ax.yt, ylo, yhi, y_intervals);
    else
        ins_draw_ticks_linear(&ax.yt, ylo, yhi, y_intervals);
    double left = 2 * gap + (has_y ? ah + 2 * gap : 0) + tick_labels_width(cr, &ax.yt, &tick_st) + gap + frame;
    double right = W - 12 * s;
    /* x ticks: as many as fit with room between their labels; the last label may need a
     * wider right margin, which leaves less room, so twice */
    for (int pass = 0; pass < 2; pass++) {
        int x_intervals = (int)((right - left) / (40 * s));
        for (;;) {
            ins_draw_ticks_linear(&ax.xt, xlo, xhi, x_intervals);
            double w = tick_labels_width(cr, &ax.xt, &tick_st) + 10 * s;
            if (x_intervals <= 1 || w * (ax.xt.count - 1) <= right - left)
                break;
            x_intervals = ax.xt.count - 2;
        }
        char last[32];
        ins_draw_tick_label(last, sizeof last, &ax.xt, ax.xt.hi);
        double need = W - draw_label_width(cr, &tick_st, last) / 2 - 4 * s;
        if (need >= right)
            break;
        right = need;
    }
    ax.px0 = floor(left), ax.px1 = floor(right), ax.py0 = floor(top), ax.py1 = floor(bottom);
    if (has_title) {
        draw_set_rgb(cr, plot_ink);
        lay->title = draw_label(cr, (fmax(ax.px0, 0) + fmin(ax.px1, W)) / 2, 2 * gap, &title_st, c->title);
    }
    if (ax.px1 - ax.px0 < 4 || ax.py1 - ax.py0 < 4)
        return;
    const double X0 = ax.px0, X1 = ax.px1, Y0 = ax.py0, Y1 = ax.py1;
    lay->plot = (ins_draw_box){(int)X0, (int)Y0, (int)X1, (int)Y1};
    char buf[32];

    /* Grid, then the data (clipped to the plot), then the frame and ticks over them. */
    for (int i = 0; i < ax.yt.count; i++) {
        double y = round(axis_pos(&ax.yt, ax.yt.values[i], Y1, Y0));
        draw_fill_box(cr, X0, y, X1, y + 1, plot_grid);
    }
    for (int i = 0; i < ax.xt.count; i++) {
        double x = round(axis_pos(&ax.xt, ax.xt.values[i], X0, X1));
        draw_fill_box(cr, x, Y0, x + 1, Y1, plot_grid);
    }
    cairo_save(cr);
    cairo_rectangle(cr, X0, Y0, X1 - X0, Y1 - Y0);
    cairo_clip(cr);
    for (int k = 0; k < c->num_series; k++)
        plot_series(cr, c, &ax, &c->series[k], k, s);
    cairo_restore(cr);
    draw_fill_box(cr, X0 - frame, Y0 - frame, X1 + frame, Y0, plot_ink);
    draw_fill_box(cr, X0 - frame, Y1, X1 + frame, Y1 + frame, plot_ink);
    draw_fill_box(cr, X0 - frame, Y0, X0, Y1, plot_ink);
    draw_fill_box(cr, X1, Y0, X1 + frame, Y1, plot_ink);
    ins_draw_label_style right_st = tick_st, centre_st = tick_st;
    right_st.align = INS_DRAW_ALIGN_RIGHT, centre_st.align = INS_DRAW_ALIGN_CENTER;
    for (int i = 0; i < ax.yt.count; i++) {
        double y = round(axis_pos(&ax.yt, ax.yt.values[i], Y1, Y0));
        draw_fill_box(cr, X0, y - floor(frame / 2), X0 + tick_len, y - floor(frame / 2) + frame, plot_ink);
        ins_draw_tick_label(buf, sizeof buf, &ax.yt, ax.yt.values[i]);
        draw_set_rgb(cr, plot_ink);
        draw_label(cr, X0 - frame - gap, y + 0.5 - th / 2, &right_st, buf);
    }
    for (int i = 0; i < ax.xt.count; i++) {
        double x = round(axis_pos(&ax.xt, ax.xt.values[i], X0, X1));
        draw_fill_box(cr, x - floor(frame / 2), Y1 - tick_len, x - floor(frame / 2) + frame, Y1, plot_ink);
        ins_draw_tick_label(buf, sizeof buf, &ax.xt, ax.xt.values[i]);
        draw_set_rgb(cr, plot_ink);
        draw_label(cr, x + 0.5, Y1 + frame + gap, &centre_st, buf);
    }
    lay->x_ticks = ax.xt.count, lay->y_ticks = ax.yt.count;
    /* Axis titles: x centred below the tick labels, y turned and fitted to the plot's height. */
    draw_set_rgb(cr, plot_ink);
    if (has_x) {
        ins_draw_label_style st = axis_st;
        st.align = INS_DRAW_ALIGN_CENTER;
        char fitted[256];
        draw_label_fit(cr, fitted, sizeof fitted, &st, c->x_label, X1 - X0);
        lay->x_label = draw_label(cr, (X0 + X1) / 2, Y1 + frame + gap + th + gap, &st, fitted);
    }
    if (has_y) {
        ins_draw_label_style st = axis_st;
        st.align = INS_DRAW_ALIGN_CENTER, st.up = 1;
        char fitted[256];
        draw_label_fit(cr, fitted, sizeof fitted, &st, c->y_label, Y1 - Y0);
        lay->y_label = draw_label(cr, 2 * gap, (Y0 + Y1) / 2, &st, fitted);
    }
    lay->legend = plot_legend(cr, c, &ax, s, &lay->legend_entries);
}

void ins_draw_line_chart_render(ins_io_image8 *im, const ins_draw_line_chart *c)
{
    draw_check_image(im);
    assert(c && c->num_series >= 0 && (c->num_series == 0 || c->series));
    for (int k = 0; k < c->num_series; k++)
        assert(c->series[k].n >= 0 && (c->series[k].n == 0 || (c->series[k].x && c->series[k].y)));
    ins_draw_chart_layout lay = {{0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, 0, 0, 0};
    draw_canvas canvas;
    if (draw_canvas_open(&canvas, im, 0, 0, im->width, im->height, 0)) {
        line_chart_draw(canvas.cr, im->width, im->height, c, &lay);
        draw_canvas_close(&canvas);
    }
    if (c->layout)
        *c->layout = lay;
}
