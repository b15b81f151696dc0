/* Line charts with real axes: nice ticks, tick labels, axis titles, legend (ins_draw.h). */
#include "draw_impl.h"

#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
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

int ins_draw_chart_text_scale(int width, int height)
{
    if (width < 480 || height < 320)
        return 1;
    int s = width / 480 < height / 300 ? width / 480 : height / 300;
    return s < 2 ? 2 : s > 8 ? 8 : s;
}

/* ---- ticks ------------------------------------------------------------------------------ */

/* k * m * 10^e, dividing by 10^-e for e < 0 so that decimal ticks come out as the nearest
 * doubles (3 * 1 / 10 is 0.3; 3 * 0.1 is not). */
static double tick_value(long k, int m, int e)
{
    return e >= 0 ? (double)k * m * pow(10, e) : (double)k * m / pow(10, -e);
}

static void ticks_fallback(ins_draw_ticks *t, double lo, double hi, int log)
{
    t->count = 2;
    t->values[0] = t->lo = lo;
    t->values[1] = t->hi = hi;
    t->step = log ? hi / lo : hi - lo;
    t->log = log;
}

void ins_draw_ticks_linear(ins_draw_ticks *t, double lo, double hi, int max_intervals)
{
    assert(t);
    memset(t, 0, sizeof *t);
    if (!isfinite(lo) || !isfinite(hi)) {
        ticks_fallback(t, 0, 1, 0);
        return;
    }
    if (lo > hi) {
        double swap = lo;
        lo = hi, hi = swap;
    }
    if (lo == hi) {
        double pad = lo == 0 ? 0.5 : 0.1 * fabs(lo);
        lo -= pad, hi += pad;
    }
    if (max_intervals < 1)
        max_intervals = 1;
    if (max_intervals > INS_DRAW_MAX_TICKS - 1)
        max_intervals = INS_DRAW_MAX_TICKS - 1;
    double span = hi - lo;
    if (!isfinite(span) || span < 1e-300) {
        ticks_fallback(t, lo, hi, 0);
        return;
    }
    static const int mantissa[3] = {1, 2, 5};
    for (int e = (int)floor(log10(span / max_intervals)) - 1; e < 310; e++)
        for (int i = 0; i < 3; i++) {
            double step = tick_value(1, mantissa[i], e);
            double a = floor(lo / step + 1e-9), b = ceil(hi / step - 1e-9);
            if (b - a > max_intervals)
                continue;
            t->count = (int)(b - a) + 1;
            for (int k = 0; k < t->count; k++)
                t->values[k] = tick_value((long)a + k, mantissa[i], e);
            t->lo = t->values[0];
            t->hi = t->values[t->count - 1];
            t->step = step;
            return;
        }
    ticks_fallback(t, lo, hi, 0); /* not reached for finite spans */
}

/* The 1-2-5 values around [lo, hi]: the largest <= lo to the smallest >= hi. Returns the
 * count, or 0 when more than INS_DRAW_MAX_TICKS would be needed. */
static int ticks_125(double *values, double lo, double hi)
{
    static const int mantissa[3] = {1, 2, 5};
    int n = 0;
    for (int e = (int)floor(log10(lo) + 1e-9) - 1;; e++)
        for (int i = 0; i < 3; i++) {
            double v = tick_value(1, mantissa[i], e); /* starts a decade below lo */
            double next = i < 2 ? tick_value(1, mantissa[i + 1], e) : tick_value(1, 1, e + 1);
            if (next <= lo * (1 + 1e-9))
                continue; /* a later value still is <= lo */
            if (n == INS_DRAW_MAX_TICKS)
                return 0;
            values[n++] = v;
            if (v >= hi * (1 - 1e-9))
                return n;
        }
}

void ins_draw_ticks_log(ins_draw_ticks *t, double lo, double hi, int max_intervals)
{
    assert(t);
    int lo_ok = lo > 0 && isfinite(lo), hi_ok = hi > 0 && isfinite(hi);
    if (!lo_ok && !hi_ok)
        lo = 1, hi = 10;
    else if (!lo_ok)
        lo = hi / 10;
    else if (!hi_ok)
        hi = lo * 10;
    if (lo > hi) {
        double swap = lo;
        lo = hi, hi = swap;
    }
    if (lo == hi)
        lo /= 2, hi *= 2;
    if (max_intervals < 1)
        max_intervals = 1;
    if (max_intervals > INS_DRAW_MAX_TICKS - 1)
        max_intervals = INS_DRAW_MAX_TICKS - 1;
    memset(t, 0, sizeof *t);
    t->log = 1;
    int n = ticks_125(t->values, lo, hi);
    if (n >= 3 && n - 1 <= max_intervals) {
        t->count = n;
    } else {
        double a = floor(log10(lo) + 1e-9), b = ceil(log10(hi) - 1e-9);
        if (b - a < 2) { /* within one decade: linear nice ticks if they stay positive */
            ins_draw_ticks_linear(t, lo, hi, max_intervals);
            t->log = 1;
            if (t->lo > 0) {
                t->step = 0;
                return;
            }
        }
        long k = 1;
        for (int i = 0; ceil(b / k) - floor(a / k) > max_intervals; i++)
            k = (long)tick_value(1, (int[]){2, 5, 10}[i % 3], i / 3);
        double aa = floor(a / k) * k, bb = ceil(b / k) * k;
        t->count = (int)((bb - aa) / k) + 1;
        for (int i = 0; i < t->count; i++)
            t->values[i] = pow(10, aa + (double)i * k);
        t->step = pow(10, k);
        t->lo = t->values[0];
        t->hi = t->values[t->count - 1];
        return;
    }
    t->lo = t->values[0];
    t->hi = t->values[t->count - 1];
    t->step = 0;
}

/* "%.3g" without the exponent's '+' and leading zeros: 1e-05 -> 1e-5, 2.5e+06 -> 2.5e6. */
static void short_exponent(char *buf, size_t size, double v)
{
    char raw[32];
    snprintf(raw, sizeof raw, "%.3g", v);
    char *e = strchr(raw, 'e');
    if (e) {
        char *d = e + 1, *w = e + 1;
        if (*d == '+')
            d++;
        else if (*d == '-')
            *w++ = *d++;
        while (*d == '0' && d[1])
            d++;
        memmove(w, d, strlen(d) + 1);
    }
    snprintf(buf, size, "%s", raw);
}

void ins_draw_tick_label(char *buf, size_t size, const ins_draw_ticks *t, double v)
{
    assert(buf && size > 0 && t);
    double a = fabs(v);
    if (t->log) {
        if (a >= 1e-4 && a < 1e5)
            snprintf(buf, size, "%g", v);
        else
            short_exponent(buf, size, v);
        return;
    }
    if (fabs(v) < 1e-9 * t->step)
        v = 0;
    if (t->step < 1e-4 || fmax(fabs(t->lo), fabs(t->hi)) >= 1e6) {
        short_exponent(buf, size, v);
        return;
    }
    int decimals = t->step >= 1 ? 0 : (int)ceil(-log10(t->step) - 1e-9);
    snprintf(buf, size, "%.*f", decimals, v);
    if (buf[0] == '-' && strspn(buf + 1, "0.") == strlen(buf + 1))
        memmove(buf, buf + 1, strlen(buf)); /* "-0.0" -> "0.0" */
}

/* ---- antialiased shapes ----------------------------------------------------------------- */

/* Pixel rectangle [x0, x1) x [y0, y1) that drawing is clipped to. */
typedef struct {
    int x0, y0, x1, y1;
} plot_rect;

/* Coverage of the pixel with centre (px, py) by a shape whose signed distance there is d. */
static float coverage(double d)
{
    return d <= -0.5 ? 1.0f : d >= 0.5 ? 0.0f : (float)(0.5 - d);
}

/* Distance from p to the segment a-b. */
static double segment_distance(double px, double py, double ax, double ay, double bx, double by)
{
    double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
    double u = len2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / len2 : 0;
    u = u < 0 ? 0 : u > 1 ? 1 : u;
    double ex = px - ax - u * dx, ey = py - ay - u * dy;
    return sqrt(ex * ex + ey * ey); /* not hypot(): far slower, and nothing here overflows */
}

/* A thick segment with round ends into the coverage plane cov [r.y1 - r.y0, r.x1 - r.x0]
 * (max of coverages, so joints are not drawn twice), or straight into the image when cov
 * is NULL. */
static void plot_segment(ins_io_image8 *im, float *cov, plot_rect r, const uint8_t rgb[3],
                         double ax, double ay, double bx, double by, double half_width)
{
    double pad = half_width + 1;
    int x0 = (int)floor(fmin(ax, bx) - pad), x1 = (int)ceil(fmax(ax, bx) + pad);
    int y0 = (int)floor(fmin(ay, by) - pad), y1 = (int)ceil(fmax(ay, by) + pad);
    x0 = x0 < r.x0 ? r.x0 : x0, y0 = y0 < r.y0 ? r.y0 : y0;
    x1 = x1 > r.x1 ? r.x1 : x1, y1 = y1 > r.y1 ? r.y1 : y1;
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++) {
            float c = coverage(segment_distance(x + 0.5, y + 0.5, ax, ay, bx, by) - half_width);
            if (c <= 0)
                continue;
            if (cov) {
                float *p = cov + (size_t)(y - r.y0) * (size_t)(r.x1 - r.x0) + (size_t)(x - r.x0);
                if (c > *p)
                    *p = c;
            } else {
                draw_blend(im, x, y, rgb, c);
            }
        }
}

/* Signed distance from (dx, dy) (relative to the centre) to a marker of radius r. */
static double marker_distance(int shape, double dx, double dy, double r)
{
    switch (shape) {
    case 2: return fmax(fabs(dx), fabs(dy)) - 0.85 * r;            /* square, same area-ish */
    case 3: return (fabs(dx) + fabs(dy)) / sqrt(2.0) - 0.8 * r;     /* diamond */
    case 4: {                                                        /* triangle, point up */
        double k = sqrt(3.0), x = fabs(dx), y = dy - 0.25 * r;       /* centroid lower */
        double s = 1.15 * r;
        return fmax(y - 0.5 * s, (k * x - y) / 2 - 0.5 * s);
    }
    default: return sqrt(dx * dx + dy * dy) - r;                     /* circle */
    }
}

static void plot_marker(ins_io_image8 *im, plot_rect r, const uint8_t rgb[3], int shape,
                        double cx, double cy, double radius)
{
    int x0 = (int)floor(cx - radius - 2), x1 = (int)ceil(cx + radius + 2);
    int y0 = (int)floor(cy - radius - 2), y1 = (int)ceil(cy + radius + 2);
    x0 = x0 < r.x0 ? r.x0 : x0, y0 = y0 < r.y0 ? r.y0 : y0;
    x1 = x1 > r.x1 ? r.x1 : x1, y1 = y1 > r.y1 ? r.y1 : y1;
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++)
            draw_blend(im, x, y, rgb, coverage(marker_distance(shape, x + 0.5 - cx, y + 0.5 - cy, radius)));
}

/* ---- the chart ------------------------------------------------------------------------ */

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

/* Widest tick label of ticks t at text scale s. */
static int tick_labels_width(const ins_draw_ticks *t, int s)
{
    char buf[32];
    int w = 0;
    for (int i = 0; i < t->count; i++) {
        ins_draw_tick_label(buf, sizeof buf, t, t->values[i]);
        int k = ins_draw_text_width(s, buf);
        w = k > w ? k : w;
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
    ins_io_image8 *im;
    float *cov;
    plot_rect clip;
    const uint8_t *rgb;
    double half_width;
    int marker;
    long hits; /* plot_points_in */
} plot_walk;

static void walk_segment(void *ctx, const double from[2], const double to[2], int joined, int alone)
{
    plot_walk *w = ctx;
    if (joined)
        plot_segment(w->im, w->cov, w->clip, w->rgb, from[0], from[1], to[0], to[1], w->half_width);
    else if (alone) /* a lone point: a dot */
        plot_segment(w->im, w->cov, w->clip, w->rgb, to[0], to[1], to[0], to[1], w->half_width);
}

static void walk_marker(void *ctx, const double from[2], const double to[2], int joined, int alone)
{
    plot_walk *w = ctx;
    (void)from, (void)joined, (void)alone;
    plot_marker(w->im, w->clip, w->rgb, w->marker, to[0], to[1], w->half_width);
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

/* Draws one series' line, then its markers, into the plot: the line through a coverage
 * plane when one can be had, so the joints of a polyline are not blended twice. */
static void plot_series(ins_io_image8 *im, const ins_draw_line_chart *c, const plot_axes *ax,
                        plot_rect clip, const ins_draw_series *sr, const uint8_t rgb[3],
                        double half_width, int marker, double marker_radius)
{
    size_t cw = (size_t)(clip.x1 - clip.x0), ch = (size_t)(clip.y1 - clip.y0);
    plot_walk w = {im, calloc(cw * ch, sizeof(float)), clip, rgb, half_width, marker, 0};
    series_walk(c, ax, sr, walk_segment, &w); /* cov NULL: blends each segment directly */
    if (w.cov) {
        for (size_t y = 0; y < ch; y++)
            for (size_t x = 0; x < cw; x++)
                if (w.cov[y * cw + x] > 0)
                    draw_blend(im, clip.x0 + (int)x, clip.y0 + (int)y, rgb, w.cov[y * cw + x]);
        free(w.cov);
    }
    w.half_width = marker_radius;
    if (marker)
        series_walk(c, ax, sr, walk_marker, &w);
}

/* How many of the chart's points, and of points every few pixels along its lines, fall in
 * the pixel box b: the legend goes where this is smallest. */
static long plot_points_in(const ins_draw_line_chart *c, const plot_axes *ax, plot_rect b)
{
    plot_walk w = {.clip = b};
    for (int k = 0; k < c->num_series; k++)
        series_walk(c, ax, &c->series[k], walk_count, &w);
    return w.hits;
}

static void plot_legend(ins_io_image8 *im, const ins_draw_line_chart *c, const plot_axes *ax,
                        int s, double half_width)
{
    int entries = 0, name_w = 0;
    for (int k = 0; k < c->num_series; k++)
        if (c->series[k].name && c->series[k].name[0]) {
            entries++;
            int w = ins_draw_text_width(s, c->series[k].name);
            name_w = w > name_w ? w : name_w;
        }
    if (!entries)
        return;
    const int pad = 5 * s, sample = 22 * s, row = (INS_DRAW_FONT_HEIGHT + 5) * s;
    int bw = pad + sample + 4 * s + name_w + pad, bh = 2 * pad + entries * row - 5 * s;
    int inset = 6 * s, x0 = (int)ax->px0, x1 = (int)ax->px1, y0 = (int)ax->py0, y1 = (int)ax->py1;
    /* upper right, upper left, lower right, lower left; ties go to the first */
    plot_rect corners[4] = {{x1 - inset - bw, y0 + inset, x1 - inset, y0 + inset + bh},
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
    plot_rect b = corners[best];
    ins_draw_fill_rect(im, b.x0, b.y0, b.x1, b.y1, plot_legend_edge);
    ins_draw_fill_rect(im, b.x0 + 1, b.y0 + 1, b.x1 - 1, b.y1 - 1, plot_white);
    plot_rect clip = {b.x0, b.y0, b.x1, b.y1};
    int y = b.y0 + pad;
    for (int k = 0; k < c->num_series; k++) {
        const ins_draw_series *sr = &c->series[k];
        if (!sr->name || !sr->name[0])
            continue;
        uint8_t rgb[3];
        series_colour(sr, k, rgb);
        double cy = y + INS_DRAW_FONT_HEIGHT * s / 2.0, sx0 = b.x0 + pad, sx1 = sx0 + sample;
        plot_segment(im, NULL, clip, rgb, sx0 + half_width, cy, sx1 - half_width, cy,
                     sr->line_width > 0 ? sr->line_width * s / 2.0 : half_width);
        int m = series_marker(sr, k);
        if (m)
            plot_marker(im, clip, rgb, m, (sx0 + sx1) / 2, cy, 2.6 * s);
        ins_draw_text(im, (int)sx1 + 4 * s, y, s, plot_ink, sr->name);
        y += row;
    }
}

void ins_draw_line_chart_render(ins_io_image8 *im, const ins_draw_line_chart *c)
{
    draw_check_image(im);
    assert(c && c->num_series >= 0 && (c->num_series == 0 || c->series));
    for (int k = 0; k < c->num_series; k++)
        assert(c->series[k].n >= 0 && (c->series[k].n == 0 || (c->series[k].x && c->series[k].y)));
    const int W = im->width, H = im->height, s = ins_draw_chart_text_scale(W, H);
    const int fh = INS_DRAW_FONT_HEIGHT * s, gap = 4 * s;
    ins_draw_fill_rect(im, 0, 0, W, H, plot_white);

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
    double top = gap * 2 + (c->title && c->title[0] ? fh + 2 * gap : 0);
    double bottom = H - gap * 2 - fh - gap - (c->x_label && c->x_label[0] ? fh + 2 * gap : 0);
    int y_intervals = (int)((bottom - top) / (24 * s));
    if (c->y_log)
        ins_draw_ticks_log(&ax.yt, ylo, yhi, y_intervals);
    else
        ins_draw_ticks_linear(&ax.yt, ylo, yhi, y_intervals);
    double left = gap * 2 + (c->y_label && c->y_label[0] ? fh + 2 * gap : 0) +
                  tick_labels_width(&ax.yt, s) + gap;
    double right = W - 12 * s;
    /* x ticks: as many as fit with room between their labels; the last label may need a
     * wider right margin, which leaves less room, so twice */
    for (int pass = 0; pass < 2; pass++) {
        int x_intervals = (int)((right - left) / (40 * s));
        for (;;) {
            ins_draw_ticks_linear(&ax.xt, xlo, xhi, x_intervals);
            int w = tick_labels_width(&ax.xt, s) + 10 * s;
            if (x_intervals <= 1 || (double)w * (ax.xt.count - 1) <= right - left)
                break;
            x_intervals = ax.xt.count - 2;
        }
        char last[32];
        ins_draw_tick_label(last, sizeof last, &ax.xt, ax.xt.hi);
        double need = W - ins_draw_text_width(s, last) / 2.0 - 4 * s;
        if (need >= right)
            break;
        right = need;
    }
    ax.px0 = floor(left), ax.px1 = floor(right), ax.py0 = floor(top), ax.py1 = floor(bottom);
    if (ax.px1 - ax.px0 < 4 || ax.py1 - ax.py0 < 4)
        return;
    const int X0 = (int)ax.px0, X1 = (int)ax.px1, Y0 = (int)ax.py0, Y1 = (int)ax.py1;
    const int frame = s > 1 ? 2 : 1, tick_len = 4 * s;
    char buf[32];

    /* Grid, then the data, then the frame and ticks over them. */
    for (int i = 0; i < ax.yt.count; i++) {
        int y = (int)lround(axis_pos(&ax.yt, ax.yt.values[i], ax.py1, ax.py0));
        ins_draw_fill_rect(im, X0, y, X1, y + 1, plot_grid);
    }
    for (int i = 0; i < ax.xt.count; i++) {
        int x = (int)lround(axis_pos(&ax.xt, ax.xt.values[i], ax.px0, ax.px1));
        ins_draw_fill_rect(im, x, Y0, x + 1, Y1, plot_grid);
    }
    plot_rect clip = {X0, Y0, X1, Y1};
    for (int k = 0; k < c->num_series; k++) {
        const ins_draw_series *sr = &c->series[k];
        uint8_t rgb[3];
        series_colour(sr, k, rgb);
        double hw = (sr->line_width > 0 ? sr->line_width : 1.5) * s / 2.0;
        plot_series(im, c, &ax, clip, sr, rgb, hw, series_marker(sr, k), 2.6 * s);
    }
    ins_draw_fill_rect(im, X0 - frame, Y0 - frame, X1 + frame, Y0, plot_ink);
    ins_draw_fill_rect(im, X0 - frame, Y1, X1 + frame, Y1 + frame, plot_ink);
    ins_draw_fill_rect(im, X0 - frame, Y0, X0, Y1, plot_ink);
    ins_draw_fill_rect(im, X1, Y0, X1 + frame, Y1, plot_ink);
    for (int i = 0; i < ax.yt.count; i++) {
        int y = (int)lround(axis_pos(&ax.yt, ax.yt.values[i], ax.py1, ax.py0));
        ins_draw_fill_rect(im, X0, y - frame / 2, X0 + tick_len, y - frame / 2 + frame, plot_ink);
        ins_draw_tick_label(buf, sizeof buf, &ax.yt, ax.yt.values[i]);
        ins_draw_text(im, X0 - frame - gap - ins_draw_text_width(s, buf), y - fh / 2, s, plot_ink, buf);
    }
    for (int i = 0; i < ax.xt.count; i++) {
        int x = (int)lround(axis_pos(&ax.xt, ax.xt.values[i], ax.px0, ax.px1));
        ins_draw_fill_rect(im, x - frame / 2, Y1 - tick_len, x - frame / 2 + frame, Y1, plot_ink);
        ins_draw_tick_label(buf, sizeof buf, &ax.xt, ax.xt.values[i]);
        ins_draw_text(im, x - ins_draw_text_width(s, buf) / 2, Y1 + frame + gap + s, s, plot_ink, buf);
    }
    /* Titles. */
    if (c->title && c->title[0])
        ins_draw_text(im, (X0 + X1 - ins_draw_text_width(s, c->title)) / 2, 2 * gap, s, plot_ink, c->title);
    if (c->x_label && c->x_label[0])
        ins_draw_text(im, (X0 + X1 - ins_draw_text_width(s, c->x_label)) / 2,
                      Y1 + frame + gap + s + fh + 2 * gap, s, plot_ink, c->x_label);
    if (c->y_label && c->y_label[0]) { /* smaller, then shortened, to fit the plot's height */
        int ys = s;
        while (ys > 1 && ins_draw_text_width(ys, c->y_label) > Y1 - Y0)
            ys--;
        char fitted[128];
        snprintf(fitted, sizeof fitted, "%s", c->y_label);
        for (size_t n = strlen(fitted); n > 3 && ins_draw_text_width(ys, fitted) > Y1 - Y0; n--)
            strcpy(fitted + n - 3, "..");
        ins_draw_text_up(im, 2 * gap + (s - ys) * INS_DRAW_FONT_HEIGHT,
                         (Y0 + Y1 - ins_draw_text_width(ys, fitted)) / 2, ys, plot_ink, fitted);
    }
    plot_legend(im, c, &ax, s, 0.75 * s);
}
