/* Private to draw/: pixel helpers and the cairo canvas shared by the text, chart and plot
 * code. */
#ifndef INS_DRAW_IMPL_H
#define INS_DRAW_IMPL_H

#include <cairo.h>

#include "ins_draw.h"

/* Asserts the image is usable (pixels unless empty, 1, 3 or 4 channels). */
void draw_check_image(const ins_io_image8 *image);

/* Blends rgb over pixel (x, y) with weight alpha in sRGB values (alpha >= 1: exactly rgb;
 * <= 0: nothing); pixels outside the image are skipped. A 4-channel image gets alpha 255. */
void draw_blend(ins_io_image8 *image, int x, int y, const uint8_t rgb[3], float alpha);

/* ---- the cairo canvas (canvas.c) ---- */

/* A cairo context over a box of an image, in the image's pixel coordinates. Cairo draws
 * into its own 32-bit surface; closing the canvas writes that box back. */
typedef struct draw_canvas {
    ins_io_image8 *image;
    int x0, y0, width, height;  /* the box, clipped to the image */
    cairo_surface_t *surface;
    cairo_t *cr;
} draw_canvas;

/* Opens a canvas over x0 <= x < x1, y0 <= y < y1 of image (clipped to it), starting from
 * the image's pixels when copy_in, else white. Returns 0, with nothing to close, when the
 * box is empty or cairo has no memory. */
int draw_canvas_open(draw_canvas *canvas, ins_io_image8 *image, int x0, int y0, int x1, int y1,
                     int copy_in);

/* Writes the canvas's pixels into its box of the image and frees it. */
void draw_canvas_close(draw_canvas *canvas);

/* The source colour rgb (sRGB bytes), opaque. */
void draw_set_rgb(cairo_t *cr, const uint8_t rgb[3]);
/* The rectangle x0..x1, y0..y1 filled with rgb. */
void draw_fill_box(cairo_t *cr, double x0, double y0, double x1, double y1, const uint8_t rgb[3]);

/* ---- labels on a cairo context (label.c) ---- */

/* Selects the figure font (regular or bold) at size pixels on cr. */
void draw_font_set(cairo_t *cr, double size, int bold);

/* ins_draw_label, ins_draw_label_width and ins_draw_label_height on a context. */
ins_draw_box draw_label(cairo_t *cr, double x, double y, const ins_draw_label_style *style,
                        const char *text);
double draw_label_width(cairo_t *cr, const ins_draw_label_style *style, const char *text);
double draw_label_height(cairo_t *cr, const ins_draw_label_style *style);

/* ins_draw_label_fit on a context. */
const char *draw_label_fit(cairo_t *cr, char *buf, size_t size, const ins_draw_label_style *style,
                           const char *text, double max_width);

/* A label's style with the defaults filled in. */
ins_draw_label_style draw_label_style(const ins_draw_label_style *style);

#endif
