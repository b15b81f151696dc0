/* ins_draw: small drawing into 8-bit images (ins_io_image8) for reports and contact sheets.
 *
 *   text      a built-in 5x7 bitmap font (ASCII 32..126), scaled by whole pixels;
 *   rects     solid axis-aligned rectangles;
 *
 * Coordinates are pixels, x to the right and y down, (0, 0) the top-left pixel's corner.
 * Everything is clipped to the image: drawing partly or wholly outside it is fine.
 * Images have 1, 3 or 4 channels; drawing into a 4-channel image writes alpha 255; into
 * a 1-channel image the mean of r, g, b. The functions here only read and write the
 * pixels they are given (no allocation, no global state), so calls on different images are
 * thread-safe. Passing a NULL image, text or colour, or a scale below 1, is a contract
 * violation (assert). */
#ifndef INS_DRAW_H
#define INS_DRAW_H

#include <stddef.h>
#include <stdint.h>

#include "ins_io.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Text (font.c) ----------------------------------------------------------------- */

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

#ifdef __cplusplus
}
#endif

#endif /* INS_DRAW_H */
