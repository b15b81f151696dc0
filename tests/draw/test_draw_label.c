/* draw/ labels: anti-aliased text in the figure font lands in the box it reports, aligns,
 * scales with its size, turns upwards, fits with an ellipsis, clips, and is the same twice. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ins_draw.h"
#include "ins_test.h"

static const uint8_t ink[3] = {20, 20, 20};

static ins_io_image8 image_make(int w, int h, int c)
{
    ins_io_image8 im = {malloc((size_t)w * h * c), w, h, c};
    ck_assert_ptr_nonnull(im.pixels);
    memset(im.pixels, 255, (size_t)w * h * c);
    return im;
}

static const uint8_t *px(const ins_io_image8 *im, int x, int y)
{
    return im->pixels + ((size_t)y * im->width + x) * im->num_channels;
}

/* Darkness of the pixel: 0 white .. 255 black (the first channel; labels here are grey). */
static int dark(const ins_io_image8 *im, int x, int y)
{
    return 255 - px(im, x, y)[0];
}

/* Pixels that are not white inside box b, and, through *outside, outside b grown by m. */
static long ink_in(const ins_io_image8 *im, ins_draw_box b, int m, long *outside)
{
    long in = 0, out = 0;
    for (int y = 0; y < im->height; y++)
        for (int x = 0; x < im->width; x++) {
            if (!dark(im, x, y))
                continue;
            if (x >= b.x0 && x < b.x1 && y >= b.y0 && y < b.y1)
                in++;
            else if (!(x >= b.x0 - m && x < b.x1 + m && y >= b.y0 - m && y < b.y1 + m))
                out++;
        }
    if (outside)
        *outside = out;
    return in;
}

/* The figure font must be DejaVu Sans for the sizes below; without it the case is a skip. */
static int need_dejavu(void)
{
    if (ins_draw_font_is_dejavu())
        return 1;
    ins_test_skip("the figure font DejaVu Sans is not installed (fonts-dejavu-core)");
    return 0;
}

START_TEST(test_font_family)
{
    const char *family = ins_draw_font_family();
    ck_assert_ptr_nonnull(family);
    ck_assert(family[0] != '\0');
    if (!need_dejavu())
        return;
    ck_assert_str_eq(family, "DejaVu Sans");
}
END_TEST

START_TEST(test_ink_in_box)
{
    /* The text is drawn, anti-aliased, inside the box it reports; nothing far outside. */
    if (!need_dejavu())
        return;
    ins_io_image8 im = image_make(320, 60, 3);
    ins_draw_label_style st = {.size = 18};
    ins_draw_box b = ins_draw_label(&im, 20, 10, &st, ink, "Figures, Ag1");
    double w = ins_draw_label_width(&st, "Figures, Ag1"), h = ins_draw_label_height(&st);
    ck_assert_int_eq(b.x0, 20);
    ck_assert_int_eq(b.y0, 10);
    ck_assert_int_eq(b.x1, (int)ceil(20 + w));
    ck_assert_int_eq(b.y1, (int)ceil(10 + h));
    ck_assert(h > 18 && h < 24); /* DejaVu Sans: ascent + descent ~ 1.16 em */
    ck_assert(w > 5 * 18 && w < 9 * 18);
    long outside;
    long in = ink_in(&im, b, 2, &outside);
    ck_assert_int_gt(in, 150);
    ck_assert_int_eq(outside, 0);
    /* Anti-aliased: partial pixels, between the ink and white, as well as full ones. */
    long partial = 0, full = 0;
    for (int y = b.y0; y < b.y1; y++)
        for (int x = b.x0; x < b.x1; x++) {
            int d = dark(&im, x, y);
            partial += d > 0 && d < 200;
            full += d >= 200;
        }
    ck_assert_int_gt(partial, 50);
    ck_assert_int_gt(full, 20);
    /* The same call again gives the same bytes. */
    ins_io_image8 again = image_make(320, 60, 3);
    ins_draw_label(&again, 20, 10, &st, ink, "Figures, Ag1");
    ck_assert_mem_eq(im.pixels, again.pixels, 320 * 60 * 3);
    free(im.pixels);
    free(again.pixels);
}
END_TEST

/* Horizontal centre of the ink (weighted by darkness) and its left and right columns. */
static double ink_centre(const ins_io_image8 *im, int *left, int *right)
{
    double sum = 0, sx = 0;
    *left = im->width, *right = -1;
    for (int y = 0; y < im->height; y++)
        for (int x = 0; x < im->width; x++) {
            int d = dark(im, x, y);
            if (!d)
                continue;
            sum += d, sx += d * (x + 0.5);
            *left = x < *left ? x : *left;
            *right = x > *right ? x : *right;
        }
    return sum > 0 ? sx / sum : -1;
}

START_TEST(test_align_and_size)
{
    if (!need_dejavu())
        return;
    ins_draw_label_style st = {.size = 14};
    /* Hinting is off, so widths grow in proportion to the size. */
    double w14 = ins_draw_label_width(&st, "learning curves");
    st.size = 28;
    double w28 = ins_draw_label_width(&st, "learning curves");
    ck_assert(fabs(w28 - 2 * w14) < 0.01 * w28);
    ck_assert(ins_draw_label_width(&st, "") == 0);
    /* Centred: the ink is centred on x; right-aligned: it ends at x. */
    st.size = 16;
    st.align = INS_DRAW_ALIGN_CENTER;
    ins_io_image8 im = image_make(300, 40, 3);
    ins_draw_label(&im, 150, 8, &st, ink, "HOH");
    int l, r;
    ck_assert(fabs(ink_centre(&im, &l, &r) - 150) < 1.5);
    memset(im.pixels, 255, 300 * 40 * 3);
    st.align = INS_DRAW_ALIGN_RIGHT;
    ins_draw_label(&im, 200, 8, &st, ink, "HOH");
    ink_centre(&im, &l, &r);
    ck_assert_int_le(r, 200);
    ck_assert_int_ge(r, 196); /* H's side bearing is about 1.5 px at 16 px */
    free(im.pixels);
}
END_TEST

START_TEST(test_up)
{
    /* Upward text: its box is the upright box turned (height across, width along), the
     * ink stays in it, with about as much ink as upright, and reads from the bottom: the
     * ink of the first letter ("W", wider than "i") is in the lower part. */
    if (!need_dejavu())
        return;
    const char *text = "Wiiiiii";
    ins_draw_label_style st = {.size = 16};
    ins_io_image8 a = image_make(120, 40, 3), b = image_make(40, 120, 3);
    ins_draw_box ba = ins_draw_label(&a, 5, 5, &st, ink, text);
    st.up = 1;
    ins_draw_box bb = ins_draw_label(&b, 5, 110, &st, ink, text); /* LEFT: starts at y = 110 */
    ck_assert_int_eq(bb.x1 - bb.x0, ba.y1 - ba.y0);
    ck_assert_int_eq(bb.y1 - bb.y0, ba.x1 - ba.x0);
    ck_assert_int_eq(bb.y1, 110);
    long out_a, out_b;
    long ia = ink_in(&a, ba, 2, &out_a), ib = ink_in(&b, bb, 2, &out_b);
    ck_assert_int_eq(out_a, 0);
    ck_assert_int_eq(out_b, 0);
    ck_assert(labs(ia - ib) < ia / 5);
    long low = 0, high = 0, mid = (bb.y0 + bb.y1) / 2;
    for (int y = bb.y0; y < bb.y1; y++)
        for (int x = bb.x0; x < bb.x1; x++)
            *(y >= mid ? &low : &high) += dark(&b, x, y);
    ck_assert_int_gt(low, high);
    free(a.pixels);
    free(b.pixels);
}
END_TEST

START_TEST(test_fit)
{
    if (!need_dejavu())
        return;
    ins_draw_label_style st = {.size = 12};
    char buf[64];
    ck_assert_str_eq(ins_draw_label_fit(buf, sizeof buf, &st, "ins", 100), "ins");
    ins_draw_label_fit(buf, sizeof buf, &st, "a rather long method name", 60);
    ck_assert(ins_draw_label_width(&st, buf) <= 60);
    size_t n = strlen(buf);
    ck_assert(n > 3 && !strcmp(buf + n - 3, "\xe2\x80\xa6")); /* ends in the ellipsis */
    ck_assert(!strncmp(buf, "a rather", n - 3 < 8 ? n - 3 : 8));
    /* never cuts a two-byte character in half */
    ins_draw_label_fit(buf, sizeof buf, &st, "\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9", 30);
    n = strlen(buf);
    ck_assert(n >= 3 && (n - 3) % 2 == 0);
    ins_draw_label_fit(buf, sizeof buf, &st, "wide", 1);
    ck_assert_str_eq(buf, "\xe2\x80\xa6");
}
END_TEST

START_TEST(test_clips_and_channels)
{
    /* Partly or wholly outside, on 1-, 3- and 4-channel and tiny images: no memory outside
     * the image is touched (ASan), alpha is 255, grey images get grey ink. */
    const uint8_t blue[3] = {0, 0, 255};
    int sizes[][2] = {{1, 1}, {7, 5}, {64, 32}};
    for (int c = 1; c <= 4; c++) {
        if (c == 2)
            continue;
        for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
            ins_io_image8 im = image_make(sizes[k][0], sizes[k][1], c);
            ins_draw_label_style st = {.size = 20};
            ins_draw_label(&im, -10, -6, &st, blue, "clipped text");
            ins_draw_label(&im, sizes[k][0] - 3, sizes[k][1] - 3, &st, blue, "edge");
            ins_draw_label(&im, 5000, 5000, &st, blue, "far away");
            st.up = 1, st.align = INS_DRAW_ALIGN_CENTER;
            ins_draw_label(&im, -2, sizes[k][1] / 2.0, &st, blue, "up");
            if (c == 4)
                ck_assert_int_eq(im.pixels[3], 255);
            if (c == 1 && k == 2) { /* the blue ink as its grey: mean of r, g, b */
                int darkest = 255;
                for (int i = 0; i < 64 * 32; i++)
                    darkest = im.pixels[i] < darkest ? im.pixels[i] : darkest;
                ck_assert_int_lt(darkest, 200);
                ck_assert_int_ge(darkest, 80);
            }
            free(im.pixels);
        }
    }
}
END_TEST

static Suite *label_suite(void)
{
    Suite *s = suite_create("draw_label");
    TCase *tc = tcase_create("label");
    tcase_add_test(tc, test_font_family);
    tcase_add_test(tc, test_ink_in_box);
    tcase_add_test(tc, test_align_and_size);
    tcase_add_test(tc, test_up);
    tcase_add_test(tc, test_fit);
    tcase_add_test(tc, test_clips_and_channels);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(label_suite());
}
