/* ins_draw: drawing into 8-bit images (ins_io_image8) for figures, reports and textures.
 *
 *   labels    anti-aliased text in the figure font (DejaVu Sans through cairo and
 *             fontconfig), any size, for figures people read;
 *   bitmap    a built-in 5x7 bitmap font (ASCII 32..126), scaled by whole pixels, for text
 *             baked into textures, where every machine must give the same bytes;
 *   rects     solid axis-aligned rectangles;
 *   meshes    a z-buffered triangle rasteriser;
 *   charts    bar and line charts with axes, ticks, titles and legends (cairo).
 *
 * Coordinates are pixels, x to the right and y down, (0, 0) the top-left pixel's corner.
 * Everything is clipped to the image: drawing partly or wholly outside it is fine.
 * Images have 1, 3 or 4 channels; drawing into a 4-channel image writes alpha 255; into
 * a 1-channel image the mean of r, g, b. Calls on different images are thread-safe. Passing
 * a NULL image, text or colour, or a scale below 1, is a contract violation (assert).
 * Labels and charts need memory for a cairo surface; when it cannot be had they draw
 * nothing (no function here returns an error). */
#ifndef INS_DRAW_H
#define INS_DRAW_H

#include <stddef.h>
#include <stdint.h>

#include "ins_io.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Labels: anti-aliased text (label.c) ------------------------------------------ */

typedef enum ins_draw_align {
    INS_DRAW_ALIGN_LEFT,   /* x is the text's left edge */
    INS_DRAW_ALIGN_CENTER, /* x is its middle */
    INS_DRAW_ALIGN_RIGHT   /* x is its right edge */
} ins_draw_align;

/* A label's style: all zero is 12 px regular text, left-aligned. */
typedef struct ins_draw_label_style {
    double size;          /* the font's em in pixels; 0: 12 */
    int bold;
    ins_draw_align align;
    int up;               /* nonzero: turned a quarter turn counter-clockwise (reading
                             upwards, as a y-axis title); x is then the turned box's left
                             and y where the text starts (LEFT: its bottom end), its middle
                             (CENTER) or its end (RIGHT: the top end) */
} ins_draw_label_style;

/* A half-open pixel box x0 <= x < x1, y0 <= y < y1; empty when x1 <= x0 or y1 <= y0. */
typedef struct ins_draw_box {
    int x0, y0, x1, y1;
} ins_draw_box;

/* Draws one line of UTF-8 `text` in the figure font, anti-aliased (blended over what is
 * there), its line box (ascent + descent, ins_draw_label_height) with its top at y and its
 * left, middle or right at x as style->align says. style may be NULL. Returns the box the
 * line occupies (advance width by line height, whole pixels around it), also when it is
 * partly or wholly clipped. */
ins_draw_box ins_draw_label(ins_io_image8 *image, double x, double y, const ins_draw_label_style *style,
                            const uint8_t rgb[3], const char *text);

/* Advance width in pixels of `text` in that style (without drawing). */
double ins_draw_label_width(const ins_draw_label_style *style, const char *text);

/* Height of a line of text of that size: the font's ascent plus descent, in pixels. */
double ins_draw_label_height(const ins_draw_label_style *style);

/* Copies text into buf (size >= 8), shortened with an ellipsis ("...") so that it is at most
 * max_width pixels wide in that style; the ellipsis alone when even one character does not
 * fit; never cuts a UTF-8 sequence. Returns buf. */
const char *ins_draw_label_fit(char *buf, size_t size, const ins_draw_label_style *style,
                               const char *text, double max_width);

/* The family of the font labels are drawn in: "DejaVu Sans" when fontconfig finds it, else
 * fontconfig's nearest match (with one warning line on stderr, the first time), or
 * "cairo built-in" when there is no font at all (cairo's own stroke font). */
const char *ins_draw_font_family(void);

/* 1 when the figure font is DejaVu Sans itself (the font the tests and figures assume). */
int ins_draw_font_is_dejavu(void);

/* ---- Text in the bitmap font (font.c), for textures ------------------------------- */

/* Glyph cell: 5x7 font pixels of ink; each character advances 6 font pixels (one of
 * spacing). A line of text is INS_DRAW_FONT_HEIGHT * scale pixels tall. */
#define INS_DRAW_FONT_WIDTH 5
#define INS_DRAW_FONT_HEIGHT 7
#define INS_DRAW_FONT_ADVANCE 6

/* The glyph for character c: 7 rows, top first, each the low 5 bits with bit 4 the
 * leftmost column. Characters outside 32..126 give the glyph of '?'. */
const uint8_t *ins_draw_font_glyph(int c);

/* Draws `text` (one line; bytes outside 32..126 are drawn as '?') with its top-left
 * corner at (x, y), each font pixel as a scale x scale square of colour rgb; background
 * pixels are left as they were. Returns the width of the text in pixels,
 * ins_draw_text_width(scale, text), however much of it was clipped. */
int ins_draw_text(ins_io_image8 *image, int x, int y, int scale, const uint8_t rgb[3],
                  const char *text);

/* Width in pixels of `text` at `scale`: from the left edge of the first glyph to the right
 * edge of the last one's ink cell (n characters: (6n - 1) * scale; 0 for ""). */
int ins_draw_text_width(int scale, const char *text);

/* ---- Rectangles (font.c) ----------------------------------------------------------- */

/* Fills the pixels with x0 <= x < x1 and y0 <= y < y1 (half-open; nothing when x1 <= x0
 * or y1 <= y0) with rgb. */
void ins_draw_fill_rect(ins_io_image8 *image, int x0, int y0, int x1, int y1,
                        const uint8_t rgb[3]);

/* ---- Colour ------------------------------------------------------------------------ */

/* sRGB encoding of a linear value in [0, 1] (clamped) to 8 bits, and back. */
uint8_t ins_draw_linear_to_srgb8(float linear);
float ins_draw_srgb8_to_linear(uint8_t srgb);

/* Bilinear texture lookup at (u, v) (v = 0 at row 0, wrapping, texel centres at
 * ((x + 0.5) / width, (y + 0.5) / height)) of an sRGB-encoded image with at least 3
 * channels: rgb [3] in linear light (decoded before blending). */
void ins_draw_texture_sample(const ins_io_image8 *texture, float u, float v, float rgb[3]);

/* ---- Triangle rasteriser (raster.c) -------------------------------------------------- */

/* A camera: world point p goes to camera space c = R (p - eye) (rows of R: right, up,
 * back; the camera looks along -back), then to pixels
 *   orthographic: (cx + scale c.x, cy - scale c.y), depth -c.z;
 *   perspective:  (cx + scale c.x / -c.z, cy - scale c.y / -c.z), depth -c.z,
 * with `scale` in pixels per world unit (orthographic) or the focal length in pixels
 * (perspective). Perspective triangles with a corner nearer than `near` (default 1e-3)
 * are skipped whole (no clipping). */
typedef struct ins_draw_camera {
    float rotation[9]; /* R [3, 3] row-major, rigid */
    float eye[3];
    int perspective;   /* 0: orthographic */
    float scale;
    float cx, cy;
    float near;        /* 0: 1e-3 */
} ins_draw_camera;

/* A camera at `eye` looking at `target` with `up` (not parallel to target - eye) for a
 * width x height image, centred; scale as above. */
void ins_draw_camera_look_at(ins_draw_camera *camera, const float eye[3], const float target[3],
                             const float up[3], int perspective, float scale, int width,
                             int height);

/* An orthographic camera that frames the box [lo, hi] seen from direction `from` (from
 * the box's centre towards the camera, need not be unit; up is +y, or +z when `from` is
 * vertical), the box's bounding sphere filling `fill` (0: 0.9) of the smaller image side. */
void ins_draw_camera_frame_box(ins_draw_camera *camera, const float lo[3], const float hi[3],
                               const float from[3], int width, int height, float fill);

/* Projects world point p: pixel position xy [2] and depth (larger is farther). Returns 0
 * when the point is behind a perspective camera's near plane. */
int ins_draw_camera_project(const ins_draw_camera *camera, const float p[3], float xy[2],
                            float *depth);

/* A triangle mesh to draw. Colour per pixel: the texture at the interpolated UV
 * (bilinear, wrapping, v = 0 at the texture's top row as glTF) when uvs and texture are
 * given; else the interpolated vertex colour when colors is given; else `color` of the
 * options. Vertex colours are linear RGB in [0, 1]; the texture is sRGB-encoded (as PNGs
 * are); shading is computed in linear light and written sRGB-encoded. */
typedef struct ins_draw_mesh {
    const float *positions;          /* [V, 3] */
    const float *normals;            /* [V, 3] or NULL: each face's own normal */
    const float *colors;             /* [V, 3] or NULL */
    const float *uvs;                /* [V, 2] or NULL */
    const ins_io_image8 *texture;    /* 3 or 4 channels (alpha ignored), or NULL */
    const uint32_t *faces;           /* [F, 3], indices < V */
    size_t num_vertices, num_faces;
} ins_draw_mesh;

/* All zero: defaults. Lambert shading: light = ambient + (1 - ambient) max(0, n . l), with
 * n the interpolated normal turned towards the camera (so both sides of a face are lit
 * alike) and l the unit direction towards the light. */
typedef struct ins_draw_render_options {
    float light_dir[3];  /* towards the light, world space; all 0: from the camera */
    float ambient;       /* 0: 0.25; negative: no ambient at all */
    float color[3];      /* linear colour without colours or texture; all 0: 0.7 grey */
    int cull_back;       /* nonzero: skip faces whose front (right-hand rule on the
                            corner order) faces away from the camera */
} ins_draw_render_options;

/* Sets every entry of depth [width * height] to +infinity (nothing drawn yet). */
void ins_draw_depth_clear(float *depth, int width, int height);

/* Draws the mesh into image (3 or 4 channels) with the z-buffer depth [height, width]
 * (same size as the image; read and updated: a pixel is written only where the surface is
 * strictly nearer than depth). A pixel is covered when its centre (x + 0.5, y + 0.5) lies
 * inside or on the edge of the projected triangle. Attributes are interpolated
 * perspective-correctly. options may be NULL. Returns the number of pixel writes. Not
 * thread-safe on the same image or depth. */
size_t ins_draw_mesh_render(ins_io_image8 *image, float *depth, const ins_draw_camera *camera,
                            const ins_draw_mesh *mesh, const ins_draw_render_options *options);

/* ---- Charts: where their parts went ------------------------------------------------ */

/* Filled by a chart function when the chart asks for it (tests, callers that add to the
 * figure). Text boxes are line boxes (ins_draw_label's), empty when the text is absent. */
typedef struct ins_draw_chart_layout {
    ins_draw_box plot;               /* the data area, inside the frame or axes */
    ins_draw_box title, x_label, y_label;
    ins_draw_box legend;             /* line charts; empty without named series */
    int legend_entries;              /* one per named series */
    int x_ticks, y_ticks;            /* tick marks with labels drawn */
} ins_draw_chart_layout;

/* ---- Bar charts (charts.c) ------------------------------------------------------------ */

/* A bar chart: one labelled bar per value, the value printed above it, a y axis from 0 (or
 * the smallest negative value) to the largest value with ticks at round numbers, light grid
 * lines, the unit as the y-axis title and a title. A NaN or infinite value gets no bar and
 * "n/a" as its value. */
typedef struct ins_draw_bar_chart {
    const char *title;          /* may be NULL */
    const char *y_label;        /* unit or quantity, the y-axis title; may be NULL */
    const char *const *labels;  /* [n] bar labels (shortened to fit with an ellipsis) */
    const double *values;       /* [n] */
    int n;
    const char *value_format;   /* printf format for one double; NULL: "%.3g" */
    ins_draw_chart_layout *layout; /* NULL, or filled with where the parts went */
} ins_draw_bar_chart;

/* Draws the chart over the whole image (3 or 4 channels; white background, bars in the
 * palette, wholly covered bar pixels exactly their colour). Any size works; below about
 * 160 x 120 pixels the text is clipped. */
void ins_draw_bar_chart_render(ins_io_image8 *image, const ins_draw_bar_chart *chart);

/* ---- Colours of charts (plot.c) ----------------------------------------------------- */

/* The i-th colour (i >= 0, cycling) of the palette every chart here uses for bars and
 * lines, sRGB, chosen to stay apart for common colour-vision deficiencies and in grey. */
void ins_draw_palette(int i, uint8_t rgb[3]);

/* ---- Axis ticks (plot.c) -------------------------------------------------------------- */

#define INS_DRAW_MAX_TICKS 24

/* Tick values along an axis, ascending; the axis runs from values[0] to
 * values[count - 1] (lo and hi below). */
typedef struct ins_draw_ticks {
    double values[INS_DRAW_MAX_TICKS];
    int count;     /* 2 .. INS_DRAW_MAX_TICKS */
    double lo, hi; /* values[0], values[count - 1] */
    double step;   /* linear: the spacing; log: the ratio of neighbouring ticks when it
                      is one power of ten (10, 100, ...), else 0 */
    int log;       /* 1: a log10 axis */
} ins_draw_ticks;

/* Linear "nice" ticks covering [lo, hi]: the step is 1, 2 or 5 times a power of ten, the
 * smallest such step that needs at most `max_intervals` (>= 1; larger values are capped
 * so that count <= INS_DRAW_MAX_TICKS) intervals from floor(lo / step) * step to
 * ceil(hi / step) * step. Tick values are exact multiples of the step written as
 * k * m / 10^e (0.3, not 0.30000000000000004). lo > hi are swapped; lo == hi is widened
 * to a unit around it (lo +- 0.5 when lo is 0, +- 10% of |lo| else); non-finite bounds
 * give [0, 1]. */
void ins_draw_ticks_linear(ins_draw_ticks *ticks, double lo, double hi, int max_intervals);

/* Log10 ticks covering [lo, hi] (both > 0; others are treated as in ticks_linear after
 * taking logs of what is positive, [1, 10] when nothing is): whole decades 10^a .. 10^b
 * around the range, every k-th decade (k = 1, 2, 5, 10, ...) so that at most
 * max_intervals intervals remain; when the range is within one decade, the 1-2-5 values
 * (1, 2, 5, 10, 20, ...) that bracket it, or linear-looking nice ticks when even those are
 * too few. */
void ins_draw_ticks_log(ins_draw_ticks *ticks, double lo, double hi, int max_intervals);

/* Text of tick value v on an axis with those ticks: fixed decimals enough for the step
 * ("0.0", "0.2", ... "1.0"; "0", "500", "1000"), never "-0"; plain for 0.001 .. 99999
 * on log axes ("0.01", "1", "100") and "1e-5", "1e6" outside that; numbers beyond 1e6 or
 * steps below 1e-4 on linear axes also in the short exponent form. Writes at most size
 * bytes (size >= 16 always suffices). */
void ins_draw_tick_label(char *buf, size_t size, const ins_draw_ticks *ticks, double v);

/* ---- Line charts (plot.c) ------------------------------------------------------------- */

/* One line of a line chart: points (x[i], y[i]) joined in order; a point with a
 * non-finite coordinate (or y <= 0 on a log axis) breaks the line there. */
typedef struct ins_draw_series {
    const char *name;       /* legend entry; NULL or "": not in the legend */
    const double *x, *y;    /* [n] */
    int n;
    const uint8_t *rgb;     /* [3] colour; NULL: palette colour of the series' index */
    float line_width;       /* in pixels at chart scale 1 (ins_draw_chart_scale); 0: 1.5 */
    int marker;             /* 0: none; 1 circle, 2 square, 3 diamond, 4 triangle;
                               -1: the series' index mod 4, plus 1 */
} ins_draw_series;

/* A line chart with a frame, inward ticks at "nice" values with labels and light grid
 * lines, axis titles (the y title turned to read upwards), a title centred above and a
 * legend (one entry per named series: a sample of its line and marker, then its name) in
 * the corner of the plot that covers the fewest points. All zero is valid (an empty chart
 * with axes 0..1). */
typedef struct ins_draw_line_chart {
    const char *title;              /* may be NULL */
    const char *x_label, *y_label;  /* axis titles; may be NULL */
    const ins_draw_series *series;  /* [num_series] */
    int num_series;
    int y_log;                      /* nonzero: log10 y axis */
    double x_lo, x_hi;              /* range to show; x_lo >= x_hi (as all zero): the
                                       data's. Widened to whole tick steps either way. */
    double y_lo, y_hi;              /* the same for y */
    ins_draw_chart_layout *layout;  /* NULL, or filled with where the parts went */
} ins_draw_line_chart;

/* The scale of a chart's text and lines for an image of that size: min(width / 480,
 * height / 300), at least 1 and at most 8 (2 for 960 x 600). Tick labels are 9 times
 * this in pixels, axis titles 10 times, titles 12 times (bold); line widths are multiplied
 * by it. */
double ins_draw_chart_scale(int width, int height);

/* Draws the chart over the whole image (3 or 4 channels; white background) with cairo.
 * Lines (round joins and caps), markers and text are anti-aliased; where a line covers a
 * pixel wholly it has exactly its colour. Lines and markers are clipped to the plot area.
 * Any size works; below about 200 x 150 pixels text is clipped. */
void ins_draw_line_chart_render(ins_io_image8 *image, const ins_draw_line_chart *chart);

#ifdef __cplusplus
}
#endif

#endif /* INS_DRAW_H */
