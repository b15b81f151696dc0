/* Counting a figure's ink: the draw tests check where text and lines land by the pixels
 * that are not white inside a box. */
#ifndef INS_TEST_INK_H
#define INS_TEST_INK_H

#include "ins_draw.h"

/* Pixels that are not white in box b (clipped to the image). */
static inline long ink_in(const ins_io_image8 *im, ins_draw_box b)
{
    long n = 0;
    for (int y = b.y0 < 0 ? 0 : b.y0; y < b.y1 && y < im->height; y++)
        for (int x = b.x0 < 0 ? 0 : b.x0; x < b.x1 && x < im->width; x++) {
            const uint8_t *p = im->pixels + ((size_t)y * im->width + x) * im->num_channels;
            n += p[0] != 255 || p[1] != 255 || p[2] != 255;
        }
    return n;
}

#endif
