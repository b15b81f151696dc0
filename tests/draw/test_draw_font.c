/* draw/ font and rectangles: text sets exactly its glyphs' pixels, scales, clips. */
#include <stdlib.h>
#include <string.h>

#include "ins_draw.h"
#include "ins_test.h"

static const uint8_t red[3] = {200, 10, 20};

static ins_io_image8 image_make(int w, int h, int c, uint8_t fill)
{
    ins_io_image8 im = {malloc((size_t)w * h * c), w, h, c};
    ck_assert_ptr_nonnull(im.pixels);
    memset(im.pixels, fill, (size_t)w * h * c);
    return im;
}

static const uint8_t *px(const ins_io_image8 *im, int x, int y)
{
    return im->pixels + ((size_t)y * im->width + x) * im->num_channels;
}

/* 1 when font pixel (col, row) of character c has ink. */
static int ink(int c, int col, int row)
{
    return (ins_draw_font_glyph(c)[row] >> (4 - col)) & 1;
}

/* Every pixel of `im` is red where text `s` at (x, y, scale) has ink and `bg` elsewhere. */
static void check_text_pixels(const ins_io_image8 *im, int x, int y, int scale, const char *s,
                              uint8_t bg)
{
    int n = (int)strlen(s);
    for (int py = 0; py < im->height; py++)
        for (int qx = 0; qx < im->width; qx++) {
            int want = 0;
            int dx = qx - x, dy = py - y;
            if (dx >= 0 && dy >= 0 && dy < 7 * scale) {
                int cell = dx / (6 * scale), col = (dx % (6 * scale)) / scale;
                if (cell < n && col < 5)
                    want = ink((unsigned char)s[cell], col, dy / scale);
            }
            const uint8_t *p = px(im, qx, py);
            if (want)
                ck_assert_msg(p[0] == red[0] && p[1] == red[1] && p[2] == red[2],
                              "pixel (%d, %d) should be ink", qx, py);
            else
                ck_assert_msg(p[0] == bg && p[1] == bg && p[2] == bg,
                              "pixel (%d, %d) should be background", qx, py);
        }
}

START_TEST(test_glyph_shapes)
{
    /* Intended shapes of a few glyphs, row by row. */
    static const uint8_t A[7] = {0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11};
    static const uint8_t one[7] = {0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e};
    static const uint8_t T[7] = {0x1f, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04};
    ck_assert_mem_eq(ins_draw_font_glyph('A'), A, 7);
    ck_assert_mem_eq(ins_draw_font_glyph('1'), one, 7);
    ck_assert_mem_eq(ins_draw_font_glyph('T'), T, 7);
    /* Space is empty; every other glyph has ink, fits 5 columns, and differs from all others. */
    for (int r = 0; r < 7; r++)
        ck_assert_int_eq(ins_draw_font_glyph(' ')[r], 0);
    for (int c = 33; c <= 126; c++) {
        int any = 0;
        for (int r = 0; r < 7; r++) {
            ck_assert_int_eq(ins_draw_font_glyph(c)[r] & ~0x1f, 0);
            any |= ins_draw_font_glyph(c)[r];
        }
        ck_assert_msg(any, "glyph %d is empty", c);
        for (int d = c + 1; d <= 126; d++)
            ck_assert_msg(memcmp(ins_draw_font_glyph(c), ins_draw_font_glyph(d), 7) != 0,
                          "glyphs %d and %d are the same", c, d);
    }
    /* Outside the range: '?'. */
    ck_assert_ptr_eq(ins_draw_font_glyph(7), ins_draw_font_glyph('?'));
    ck_assert_ptr_eq(ins_draw_font_glyph(200), ins_draw_font_glyph('?'));
}
END_TEST

START_TEST(test_text_width)
{
    ck_assert_int_eq(ins_draw_text_width(1, ""), 0);
    ck_assert_int_eq(ins_draw_text_width(1, "A"), 5);
    ck_assert_int_eq(ins_draw_text_width(1, "AB"), 11);
    ck_assert_int_eq(ins_draw_text_width(3, "abc"), 3 * 17);
}
END_TEST

START_TEST(test_text_pixels)
{
    ins_io_image8 im = image_make(40, 12, 3, 0);
    ck_assert_int_eq(ins_draw_text(&im, 3, 2, 1, red, "Hi 7!"), 29);
    check_text_pixels(&im, 3, 2, 1, "Hi 7!", 0);
    free(im.pixels);

    im = image_make(30, 20, 3, 255);
    ck_assert_int_eq(ins_draw_text(&im, 1, 1, 2, red, "Q%"), 22);
    check_text_pixels(&im, 1, 1, 2, "Q%", 255);
    free(im.pixels);
}
END_TEST

START_TEST(test_text_changes_image)
{
    /* Different text gives different pixels; drawing nothing changes nothing. */
    ins_io_image8 a = image_make(20, 9, 3, 0), b = image_make(20, 9, 3, 0);
    ins_draw_text(&a, 1, 1, 1, red, "");
    ck_assert_mem_eq(a.pixels, b.pixels, 20 * 9 * 3);
    ins_draw_text(&a, 1, 1, 1, red, "O");
    ins_draw_text(&b, 1, 1, 1, red, "Q");
    ck_assert(memcmp(a.pixels, b.pixels, 20 * 9 * 3) != 0);
    free(a.pixels);
    free(b.pixels);
}
END_TEST

START_TEST(test_text_clips)
{
    /* Partly outside on every side: the visible part is exactly right, nothing else is
     * touched (ASan would catch writes outside the buffer). */
    const char *s = "W#M";
    int places[][2] = {{-4, 1}, {1, -3}, {8, 2}, {2, 6}, {-30, -30}, {100, 100}, {-2, -2}};
    for (size_t i = 0; i < sizeof places / sizeof places[0]; i++) {
        ins_io_image8 im = image_make(12, 9, 3, 0);
        ins_draw_text(&im, places[i][0], places[i][1], 1, red, s);
        check_text_pixels(&im, places[i][0], places[i][1], 1, s, 0);
        free(im.pixels);
    }
    /* Scaled and clipped. */
    ins_io_image8 im = image_make(7, 7, 3, 0);
    ins_draw_text(&im, -5, -5, 3, red, "8");
    check_text_pixels(&im, -5, -5, 3, "8", 0);
    free(im.pixels);
}
END_TEST

START_TEST(test_channels)
{
    ins_io_image8 im = image_make(8, 8, 4, 0);
    ins_draw_text(&im, 0, 0, 1, red, "I");
    /* 'I' row 0 is .###. */
    ck_assert_int_eq(px(&im, 1, 0)[0], red[0]);
    ck_assert_int_eq(px(&im, 1, 0)[3], 255);
    ck_assert_int_eq(px(&im, 0, 0)[3], 0);
    free(im.pixels);

    im = image_make(8, 8, 1, 0);
    ins_draw_text(&im, 0, 0, 1, red, "I");
    ck_assert_int_eq(px(&im, 1, 0)[0], (200 + 10 + 20 + 1) / 3);
    ck_assert_int_eq(px(&im, 0, 0)[0], 0);
    free(im.pixels);
}
END_TEST

START_TEST(test_fill_rect)
{
    ins_io_image8 im = image_make(10, 6, 3, 0);
    ins_draw_fill_rect(&im, -3, 2, 4, 100, red);
    ins_draw_fill_rect(&im, 5, 0, 5, 6, red);  /* empty */
    ins_draw_fill_rect(&im, 9, 4, 2, 1, red);  /* reversed: empty */
    for (int y = 0; y < 6; y++)
        for (int x = 0; x < 10; x++) {
            int in = x < 4 && y >= 2;
            ck_assert_int_eq(px(&im, x, y)[0], in ? red[0] : 0);
            ck_assert_int_eq(px(&im, x, y)[2], in ? red[2] : 0);
        }
    free(im.pixels);
}
END_TEST

static Suite *draw_font_suite(void)
{
    Suite *s = suite_create("draw_font");
    TCase *tc = tcase_create("font");
    tcase_add_test(tc, test_glyph_shapes);
    tcase_add_test(tc, test_text_width);
    tcase_add_test(tc, test_text_pixels);
    tcase_add_test(tc, test_text_changes_image);
    tcase_add_test(tc, test_text_clips);
    tcase_add_test(tc, test_channels);
    tcase_add_test(tc, test_fill_rect);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(draw_font_suite());
}
