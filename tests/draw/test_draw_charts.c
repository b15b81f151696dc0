/* draw/ bar charts: bar heights proportional to the values, NaN without a bar, titles and
 * labels with ink where the layout says, a PNG. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ins_draw.h"
#include "ins_test.h"
#include "ink.h"

/* Height in pixels of the tallest column of pixels with colour rgb, and how many columns. */
static int bar_height(const ins_io_image8 *im, const uint8_t *rgb, int *columns)
{
    int best = 0;
    *columns = 0;
    for (int x = 0; x < im->width; x++) {
        int h = 0;
        for (int y = 0; y < im->height; y++) {
            const uint8_t *p = im->pixels + ((size_t)y * im->width + x) * im->num_channels;
            h += p[0] == rgb[0] && p[1] == rgb[1] && p[2] == rgb[2];
        }
        *columns += h > 0;
        if (h > best)
            best = h;
    }
    return best;
}

START_TEST(test_bars_proportional)
{
    uint8_t blue[3], orange[3], green[3];
    ins_draw_palette(0, blue);
    ins_draw_palette(1, orange);
    ins_draw_palette(2, green);
    const char *labels[3] = {"ins", "snarf", "broken"};
    const double values[3] = {1.0, 3.0, NAN};
    ins_draw_chart_layout lay;
    ins_draw_bar_chart chart = {"IoU", "fraction", labels, values, 3, "%.2f", &lay};
    ins_io_image8 im = {malloc(480 * 360 * 3), 480, 360, 3};
    ck_assert_ptr_nonnull(im.pixels);
    ins_draw_bar_chart_render(&im, &chart);
    int c1, c2, c3;
    int h1 = bar_height(&im, blue, &c1), h2 = bar_height(&im, orange, &c2);
    ck_assert_int_gt(h1, 10);
    ck_assert_int_le(abs(h2 - 3 * h1), 3);
    ck_assert_int_gt(c1, 20);
    ck_assert_int_eq(c1, c2);
    ck_assert_int_eq(bar_height(&im, green, &c3), 0); /* NaN: no bar */
    /* The title and the y-axis title have ink in their boxes, above and left of the plot;
     * the y title is turned (taller than wide). */
    ck_assert_int_gt(ink_in(&im, lay.title), 60);
    ck_assert_int_gt(ink_in(&im, lay.y_label), 40);
    ck_assert_int_le(lay.title.y1, lay.plot.y0);
    ck_assert_int_le(lay.y_label.x1, lay.plot.x0);
    ck_assert_int_gt(lay.y_label.y1 - lay.y_label.y0, lay.y_label.x1 - lay.y_label.x0);
    ck_assert_int_ge(lay.y_ticks, 3);
    /* Bar labels and values: ink below the plot under each bar, and above the bars. */
    ck_assert_int_gt(ink_in(&im, (ins_draw_box){lay.plot.x0, lay.plot.y1 + 2, lay.plot.x1, 360}), 60);
    /* The text is there: changing a label changes pixels. */
    ins_io_image8 other = {malloc(480 * 360 * 3), 480, 360, 3};
    ck_assert_ptr_nonnull(other.pixels);
    labels[0] = "lbs";
    ins_draw_bar_chart_render(&other, &chart);
    ck_assert(memcmp(im.pixels, other.pixels, 480 * 360 * 3) != 0);
    /* And it is a valid PNG. */
    char *dir = ins_test_temp_dir_make(), *path = ins_test_path_join(dir, "chart.png");
    ck_assert_int_eq(ins_io_png_write(path, &im), INS_IO_STATUS_OK);
    ins_io_image8 back = {0};
    ck_assert_int_eq(ins_io_png_read(path, &back), INS_IO_STATUS_OK);
    ck_assert_int_eq(back.width, 480);
    ck_assert_mem_eq(back.pixels, im.pixels, 480 * 360 * 3);
    ins_io_image8_free(&back);
    free(path);
    ins_test_temp_dir_remove(dir);
    free(im.pixels);
    free(other.pixels);
}
END_TEST

START_TEST(test_small_and_empty)
{
    /* Tiny or empty charts draw without touching memory outside the image (ASan). */
    const char *labels[2] = {"a very long label indeed", "-"};
    const double values[2] = {-2.0, 5e6};
    int sizes[][2] = {{1, 1}, {30, 20}, {160, 120}, {640, 400}};
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        ins_io_image8 im = {malloc((size_t)sizes[k][0] * sizes[k][1] * 4), sizes[k][0], sizes[k][1], 4};
        ins_draw_bar_chart chart = {"t", NULL, labels, values, 2, NULL, NULL};
        ins_draw_bar_chart_render(&im, &chart);
        chart.n = 0;
        ins_draw_bar_chart_render(&im, &chart);
        ck_assert_int_eq(im.pixels[3], 255);
        free(im.pixels);
    }
}
END_TEST

static Suite *charts_suite(void)
{
    Suite *s = suite_create("draw_charts");
    TCase *tc = tcase_create("charts");
    tcase_add_test(tc, test_bars_proportional);
    tcase_add_test(tc, test_small_and_empty);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(charts_suite());
}
