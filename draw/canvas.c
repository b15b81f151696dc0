/* The bridge between ins_io_image8 and cairo: a box of the image copied into a cairo image
 * surface (RGB24, one 32-bit word per pixel), drawn on, and copied back. */
#include "draw_impl.h"

#include <assert.h>
#include <stdlib.h>

int draw_canvas_open(draw_canvas *c, ins_io_image8 *image, int x0, int y0, int x1, int y1, int copy_in)
{
    draw_check_image(image);
    *c = (draw_canvas){0};
    x0 = x0 < 0 ? 0 : x0, y0 = y0 < 0 ? 0 : y0;
    x1 = x1 > image->width ? image->width : x1, y1 = y1 > image->height ? image->height : y1;
    if (x1 <= x0 || y1 <= y0)
        return 0;
    cairo_surface_t *surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, x1 - x0, y1 - y0);
    if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(surface);
        return 0;
    }
    cairo_surface_flush(surface);
    unsigned char *data = cairo_image_surface_get_data(surface);
    const int stride = cairo_image_surface_get_stride(surface), C = image->num_channels;
    for (int y = y0; y < y1; y++) {
        uint32_t *row = (uint32_t *)(data + (size_t)(y - y0) * (size_t)stride);
        const uint8_t *p = image->pixels + ((size_t)y * (size_t)image->width + (size_t)x0) * (size_t)C;
        for (int x = 0; x < x1 - x0; x++, p += C) {
            uint32_t r = 255, g = 255, b = 255;
            if (copy_in)
                r = p[0], g = C >= 3 ? p[1] : p[0], b = C >= 3 ? p[2] : p[0];
            row[x] = 0xff000000u | r << 16 | g << 8 | b;
        }
    }
    cairo_surface_mark_dirty(surface);
    cairo_t *cr = cairo_create(surface);
    if (cairo_status(cr) != CAIRO_STATUS_SUCCESS) {
        cairo_destroy(cr);
        cairo_surface_destroy(surface);
        return 0;
    }
    cairo_translate(cr, -x0, -y0);
    *c = (draw_canvas){image, x0, y0, x1 - x0, y1 - y0, surface, cr};
    return 1;
}

void draw_canvas_close(draw_canvas *c)
{
    if (!c->cr)
        return;
    cairo_destroy(c->cr);
    cairo_surface_flush(c->surface);
    const unsigned char *data = cairo_image_surface_get_data(c->surface);
    const int stride = cairo_image_surface_get_stride(c->surface), C = c->image->num_channels;
    for (int y = 0; y < c->height; y++) {
        const uint32_t *row = (const uint32_t *)(data + (size_t)y * (size_t)stride);
        uint8_t *p = c->image->pixels +
                     ((size_t)(c->y0 + y) * (size_t)c->image->width + (size_t)c->x0) * (size_t)C;
        for (int x = 0; x < c->width; x++, p += C) {
            uint8_t r = (uint8_t)(row[x] >> 16), g = (uint8_t)(row[x] >> 8), b = (uint8_t)row[x];
            if (C == 1) {
                p[0] = (uint8_t)((r + g + b + 1) / 3);
                continue;
            }
            p[0] = r, p[1] = g, p[2] = b;
            if (C == 4)
                p[3] = 255;
        }
    }
    cairo_surface_destroy(c->surface);
    *c = (draw_canvas){0};
}

void draw_set_rgb(cairo_t *cr, const uint8_t rgb[3])
{
    assert(rgb);
    cairo_set_source_rgb(cr, rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0);
}

void draw_fill_box(cairo_t *cr, double x0, double y0, double x1, double y1, const uint8_t rgb[3])
{
    draw_set_rgb(cr, rgb);
    cairo_rectangle(cr, x0, y0, x1 - x0, y1 - y0);
    cairo_fill(cr);
}
