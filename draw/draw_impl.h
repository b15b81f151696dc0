/* Private to draw/: pixel helpers shared by the text, chart and plot code. */
#ifndef INS_DRAW_IMPL_H
#define INS_DRAW_IMPL_H

#include "ins_draw.h"

/* Asserts the image is usable (pixels unless empty, 1, 3 or 4 channels). */
void draw_check_image(const ins_io_image8 *image);

/* Blends rgb over pixel (x, y) with weight alpha in sRGB values (alpha >= 1: exactly rgb;
 * <= 0: nothing); pixels outside the image are skipped. A 4-channel image gets alpha 255. */
void draw_blend(ins_io_image8 *image, int x, int y, const uint8_t rgb[3], float alpha);

#endif
