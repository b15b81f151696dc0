/* draw/ line charts: nice ticks on known ranges, tick labels, lines in their colours inside
 * the plot only, one legend entry per named series, titles and axis labels with ink where
 * the layout puts them, a PNG round trip, odd sizes and data. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ins_draw.h"
#include "ins_test.h"
#include "ink.h"

static void check_ticks(const ins_draw_ticks *t, const double *want, int n)
{
    ck_assert_int_eq(t->count, n);
    for (int i = 0; i < n; i++)
        ck_assert_msg(t->values[i] == want[i], "tick %d is %.17g, want %.17g", i, t->values[i], want[i]);
    ck_assert(t->lo == want[0] && t->hi == want[n - 1]);
}

START_TEST(test_ticks_linear)
{
    ins_draw_ticks t;
    ins_draw_ticks_linear(&t, 0, 1, 5);
    check_ticks(&t, (double[]){0, 0.2, 0.4, 0.6, 0.8, 1.0}, 6); /* 0.6 is the double 0.6 */
    ck_assert(t.step == 0.2 && !t.log);
    ins_draw_ticks_linear(&t, 0, 97, 5);
    check_ticks(&t, (double[]){0, 20, 40, 60, 80, 100}, 6);
    ins_draw_ticks_linear(&t, 0.3, 0.87, 5); /* 0.1 would need 6 intervals */
    check_ticks(&t, (double[]){0.2, 0.4, 0.6, 0.8, 1.0}, 5);
    ins_draw_ticks_linear(&t, 0.3, 0.87, 6);
    check_ticks(&t, (double[]){0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9}, 7);
    ins_draw_ticks_linear(&t, 7, -3, 5); /* swapped; step 2 would need 6 */
    check_ticks(&t, (double[]){-5, 0, 5, 10}, 4);
    ins_draw_ticks_linear(&t, 1234, 1234, 5); /* one value: widened by 10% */
    check_ticks(&t, (double[]){1100, 1200, 1300, 1400}, 4);
    ins_draw_ticks_linear(&t, 0, 0, 4);
    check_ticks(&t, (double[]){-0.5, 0, 0.5}, 3);
    ins_draw_ticks_linear(&t, NAN, 3, 5);
    check_ticks(&t, (double[]){0, 1}, 2);
    ins_draw_ticks_linear(&t, 2e-7, 9e-7, 4);
    check_ticks(&t, (double[]){2e-7, 4e-7, 6e-7, 8e-7, 1e-6}, 5);
    ins_draw_ticks_linear(&t, 0, 1e9, 1000); /* capped at the array */
    ck_assert_int_le(t.count, INS_DRAW_MAX_TICKS);
    ck_assert_int_ge(t.count, INS_DRAW_MAX_TICKS / 3);
}
END_TEST

START_TEST(test_ticks_log)
{
    ins_draw_ticks t;
    ins_draw_ticks_log(&t, 0.02, 0.7, 6); /* within 1-2-5 steps */
    check_ticks(&t, (double[]){0.02, 0.05, 0.1, 0.2, 0.5, 1}, 6);
    ck_assert(t.log && t.step == 0);
    ins_draw_ticks_log(&t, 1e-4, 3, 5); /* decades */
    check_ticks(&t, (double[]){1e-4, 1e-3, 1e-2, 1e-1, 1, 10}, 6);
    ck_assert(t.step == 10);
    ins_draw_ticks_log(&t, 1e-8, 1e8, 5); /* every fifth decade */
    check_ticks(&t, (double[]){1e-10, 1e-5, 1, 1e5, 1e10}, 5);
    ck_assert(t.step == 1e5);
    ins_draw_ticks_log(&t, 0.62, 0.91, 5); /* inside one decade: linear-looking */
    check_ticks(&t, (double[]){0.6, 0.7, 0.8, 0.9, 1.0}, 5);
    ck_assert(t.log);
    ins_draw_ticks_log(&t, -1, 0, 5); /* nothing positive */
    ck_assert(t.lo <= 1 && t.hi >= 10 && t.lo > 0);
}
END_TEST

START_TEST(test_tick_labels)
{
    ins_draw_ticks t;
    char buf[32];
    ins_draw_ticks_linear(&t, 0, 1, 5);
    ins_draw_tick_label(buf, sizeof buf, &t, t.values[0]);
    ck_assert_str_eq(buf, "0.0");
    ins_draw_tick_label(buf, sizeof buf, &t, t.values[3]);
    ck_assert_str_eq(buf, "0.6");
    ins_draw_ticks_linear(&t, -0.1, 0.1, 4); /* step 0.05 */
    ins_draw_tick_label(buf, sizeof buf, &t, t.values[2]);
    ck_assert_str_eq(buf, "0.00"); /* never "-0.00" */
    ins_draw_tick_label(buf, sizeof buf, &t, -1e-18);
    ck_assert_str_eq(buf, "0.00");
    ins_draw_tick_label(buf, sizeof buf, &t, 0.1);
    ck_assert_str_eq(buf, "0.10");
    ins_draw_ticks_linear(&t, 0, 97, 5);
    ins_draw_tick_label(buf, sizeof buf, &t, 60);
    ck_assert_str_eq(buf, "60");
    ins_draw_ticks_linear(&t, 0, 3e6, 3);
    ins_draw_tick_label(buf, sizeof buf, &t, 2e6);
    ck_assert_str_eq(buf, "2e6");
    ins_draw_ticks_log(&t, 1e-6, 1, 8);
    ins_draw_tick_label(buf, sizeof buf, &t, 1e-5);
    ck_assert_str_eq(buf, "1e-5");
    ins_draw_tick_label(buf, sizeof buf, &t, 0.01);
    ck_assert_str_eq(buf, "0.01");
    ins_draw_tick_label(buf, sizeof buf, &t, 1e6);
    ck_assert_str_eq(buf, "1e6");
}
END_TEST

static ins_io_image8 image_make(int w, int h, int c)
{
    ins_io_image8 im = {malloc((size_t)w * h * c), w, h, c};
    ck_assert_ptr_nonnull(im.pixels);
    return im;
}

/* Pixels of exactly rgb in rows y0 <= y < y1 and columns x0 <= x < x1 (clipped). */
static long count_rgb(const ins_io_image8 *im, const uint8_t *rgb, int x0, int y0, int x1, int y1)
{
    long n = 0;
    for (int y = y0 < 0 ? 0 : y0; y < y1 && y < im->height; y++)
        for (int x = x0 < 0 ? 0 : x0; x < x1 && x < im->width; x++) {
            const uint8_t *p = im->pixels + ((size_t)y * im->width + x) * im->num_channels;
            n += p[0] == rgb[0] && p[1] == rgb[1] && p[2] == rgb[2];
        }
    return n;
}

START_TEST(test_lines_in_their_colours)
{
    /* Two unnamed lines: one flat at y = 0.5 over x in [0, 10], one rising to the top. */
    const double x[3] = {0, 5, 10}, flat[3] = {0.5, 0.5, 0.5}, rise[3] = {0, 0.5, 1};
    ins_draw_series s[2] = {{.x = x, .y = flat, .n = 3}, {.x = x, .y = rise, .n = 3, .marker = -1}};
    ins_draw_line_chart c = {.title = "t", .x_label = "x", .y_label = "y", .series = s, .num_series = 2};
    ins_io_image8 im = image_make(800, 500, 3);
    ins_draw_line_chart_render(&im, &c);
    uint8_t c0[3], c1[3];
    ins_draw_palette(0, c0);
    ins_draw_palette(1, c1);
    ck_assert(memcmp(c0, c1, 3) != 0);
    /* The flat line: one band of rows holds (nearly) all its pixels, in the middle. */
    int best_row = -1;
    long best = 0, total = count_rgb(&im, c0, 0, 0, 800, 500);
    for (int y = 0; y < 500; y++) {
        long k = count_rgb(&im, c0, 0, y, 800, y + 1);
        if (k > best)
            best = k, best_row = y;
    }
    ck_assert_int_gt(best, 500); /* most of the plot's width */
    ck_assert_int_gt(best_row, 150);
    ck_assert_int_lt(best_row, 350);
    ck_assert_int_le(total, 4 * best);
    /* The rising line: its colour in the lower left and upper right, not the upper left. */
    long lower_left = count_rgb(&im, c1, 0, 250, 400, 500), upper_right = count_rgb(&im, c1, 400, 0, 800, 250);
    long upper_left = count_rgb(&im, c1, 0, 0, 300, 150);
    ck_assert_int_gt(lower_left, 100);
    ck_assert_int_gt(upper_right, 100);
    ck_assert_int_eq(upper_left, 0);
    /* Fixed range: the part beyond it is clipped to the plot area (no colour at the right
     * edge, where only the margin is). */
    c.x_lo = 0, c.x_hi = 4;
    ins_draw_line_chart_render(&im, &c);
    ck_assert_int_eq(count_rgb(&im, c0, 780, 0, 800, 500), 0);
    ck_assert_int_gt(count_rgb(&im, c0, 0, 0, 800, 500), 300);
    free(im.pixels);
}
END_TEST

static int box_inside(ins_draw_box in, ins_draw_box out)
{
    return in.x0 >= out.x0 && in.y0 >= out.y0 && in.x1 <= out.x1 && in.y1 <= out.y1;
}

/* Rows of box b that hold pixels of exactly rgb, counted as bands of adjacent rows. */
static int colour_bands(const ins_io_image8 *im, const uint8_t *rgb, ins_draw_box b)
{
    int bands = 0, prev = 0;
    for (int y = b.y0; y < b.y1; y++) {
        int has = count_rgb(im, rgb, b.x0, y, b.x1, y + 1) > 0;
        bands += has && !prev;
        prev = has;
    }
    return bands;
}

START_TEST(test_legend)
{
    /* One legend entry per named series: with the lines drawn off the plot (a fixed range
     * that excludes them), each named series' colour appears once, as one band of rows
     * (its sample line), inside the legend and nowhere else; an unnamed one has none. */
    const double x[2] = {100, 200}, y[2] = {100, 200};
    const uint8_t grey[3] = {150, 40, 120}; /* not a grey: anti-aliased text makes greys */
    ins_draw_chart_layout lay;
    ins_draw_series s[4] = {{.name = "alpha", .x = x, .y = y, .n = 2},
                            {.name = "beta", .x = x, .y = y, .n = 2, .rgb = grey},
                            {.name = "", .x = x, .y = y, .n = 2},
                            {.name = "delta", .x = x, .y = y, .n = 2, .marker = 2}};
    ins_draw_line_chart c = {.series = s, .num_series = 4, .x_lo = 0, .x_hi = 1, .y_lo = 0, .y_hi = 1,
                             .layout = &lay};
    ins_io_image8 im = image_make(640, 400, 3);
    ins_draw_line_chart_render(&im, &c);
    ck_assert_int_eq(lay.legend_entries, 3);
    ck_assert(box_inside(lay.legend, lay.plot));
    uint8_t c0[3], c2[3], c3[3];
    ins_draw_palette(0, c0);
    ins_draw_palette(2, c2);
    ins_draw_palette(3, c3);
    const uint8_t *named[3] = {c0, grey, c3};
    int first_row[3];
    for (int k = 0; k < 3; k++) {
        long all = count_rgb(&im, named[k], 0, 0, 640, 400);
        ck_assert_int_gt(all, 20);
        ck_assert_int_eq(count_rgb(&im, named[k], lay.legend.x0, lay.legend.y0, lay.legend.x1, lay.legend.y1), all);
        ck_assert_int_eq(colour_bands(&im, named[k], lay.legend), 1);
        for (first_row[k] = lay.legend.y0; !count_rgb(&im, named[k], 0, first_row[k], 640, first_row[k] + 1);)
            first_row[k]++;
    }
    ck_assert(first_row[0] < first_row[1] && first_row[1] < first_row[2]); /* in order */
    ck_assert_int_eq(count_rgb(&im, c2, 0, 0, 640, 400), 0); /* "": no entry */
    /* the names: grey ink (the lines' colours and their anti-aliased edges are not grey),
     * inside the legend's 1-pixel grey edge */
    long grey_ink = 0;
    for (int y = lay.legend.y0 + 1; y < lay.legend.y1 - 1; y++)
        for (int x = lay.legend.x0 + 1; x < lay.legend.x1 - 1; x++) {
            const uint8_t *p = im.pixels + ((size_t)y * 640 + x) * 3;
            grey_ink += p[0] == p[1] && p[1] == p[2] && p[0] < 250;
        }
    ck_assert_int_gt(grey_ink, 100);
    /* The legend avoids the data: with points filling the upper right, it moves left. */
    double xs[40], ys[40];
    for (int i = 0; i < 40; i++)
        xs[i] = 0.6 + 0.01 * i, ys[i] = 0.8 + 0.02 * (i % 10);
    ins_draw_series d[1] = {{.name = "data", .x = xs, .y = ys, .n = 40, .rgb = grey}};
    ins_draw_line_chart e = {.series = d, .num_series = 1, .x_lo = 0, .x_hi = 1, .y_lo = 0, .y_hi = 1,
                             .layout = &lay};
    ins_draw_line_chart_render(&im, &e);
    ck_assert_int_eq(lay.legend_entries, 1);
    ck_assert_int_lt(lay.legend.x1, 320);
    ck_assert_int_lt(lay.legend.y1, 200);
    /* No named series: no legend. */
    s[0].name = s[1].name = s[3].name = NULL;
    ins_draw_line_chart_render(&im, &c);
    ck_assert_int_eq(lay.legend_entries, 0);
    ck_assert_int_le(lay.legend.x1, lay.legend.x0);
    free(im.pixels);
}
END_TEST

START_TEST(test_titles_and_axis_labels)
{
    /* The title, the axis titles and the tick labels produce ink where the layout says:
     * title above the plot, x title below it, y title at its left (taller than wide); and
     * a chart without them has no ink there. */
    const double x[3] = {0, 50, 100}, y[3] = {0.1, 0.5, 0.9};
    ins_draw_series s[1] = {{.name = "run", .x = x, .y = y, .n = 3}};
    ins_draw_chart_layout lay;
    ins_draw_line_chart c = {.title = "Learning curves", .x_label = "training time (s)",
                             .y_label = "surface IoU", .series = s, .num_series = 1, .layout = &lay};
    ins_io_image8 im = image_make(960, 600, 3);
    ins_draw_line_chart_render(&im, &c);
    ck_assert_int_gt(ink_in(&im, lay.title), 300);
    ck_assert_int_gt(ink_in(&im, lay.x_label), 300);
    ck_assert_int_gt(ink_in(&im, lay.y_label), 200);
    ck_assert_int_le(lay.title.y1, lay.plot.y0);
    ck_assert_int_ge(lay.x_label.y0, lay.plot.y1);
    ck_assert_int_le(lay.y_label.x1, lay.plot.x0);
    ck_assert_int_gt(lay.y_label.y1 - lay.y_label.y0, 2 * (lay.y_label.x1 - lay.y_label.x0));
    ck_assert_int_ge(lay.x_ticks, 3);
    ck_assert_int_ge(lay.y_ticks, 3);
    /* tick labels: ink between the plot and the x title, and left of the plot */
    ins_draw_box below = {lay.plot.x0, lay.plot.y1 + 3, lay.plot.x1, lay.x_label.y0};
    ins_draw_box left = {lay.y_label.x1, lay.plot.y0, lay.plot.x0 - 3, lay.plot.y1};
    ck_assert_int_gt(ink_in(&im, below), 100);
    ck_assert_int_gt(ink_in(&im, left), 100);
    /* the same layout with blank titles (one space each): those boxes have no ink */
    ins_draw_box title = lay.title, xl = lay.x_label, yl = lay.y_label;
    c.title = c.x_label = c.y_label = " ";
    ins_draw_line_chart_render(&im, &c);
    ck_assert_int_eq(lay.title.y1, title.y1);
    ck_assert_int_eq(lay.x_label.y0, xl.y0);
    ck_assert_int_eq(lay.y_label.x0, yl.x0);
    ck_assert_int_eq(ink_in(&im, title), 0);
    ck_assert_int_eq(ink_in(&im, xl), 0);
    ck_assert_int_eq(ink_in(&im, yl), 0);
    /* and without them the plot grows into their room */
    ins_draw_box plot = lay.plot;
    ins_draw_line_chart bare = {.series = s, .num_series = 1, .layout = &lay};
    ins_draw_line_chart_render(&im, &bare);
    ck_assert_int_le(lay.title.x1, lay.title.x0);
    ck_assert_int_le(lay.x_label.x1, lay.x_label.x0);
    ck_assert_int_le(lay.y_label.x1, lay.y_label.x0);
    ck_assert_int_lt(lay.plot.y0, plot.y0);
    ck_assert_int_gt(lay.plot.y1, plot.y1);
    ck_assert_int_lt(lay.plot.x0, plot.x0);
    free(im.pixels);
}
END_TEST

START_TEST(test_png_round_trip)
{
    /* The chart as a PNG reads back with its size and pixels. */
    const double x[3] = {1, 2, 3}, y[3] = {3, 1, 2};
    ins_draw_series s[1] = {{.name = "a", .x = x, .y = y, .n = 3, .marker = -1}};
    ins_draw_line_chart c = {.title = "t", .series = s, .num_series = 1};
    ins_io_image8 im = image_make(500, 320, 3);
    ins_draw_line_chart_render(&im, &c);
    char *dir = ins_test_temp_dir_make(), *path = ins_test_path_join(dir, "chart.png");
    ck_assert_int_eq(ins_io_png_write(path, &im), INS_IO_STATUS_OK);
    ins_io_image8 back = {0};
    ck_assert_int_eq(ins_io_png_read(path, &back), INS_IO_STATUS_OK);
    ck_assert_int_eq(back.width, 500);
    ck_assert_int_eq(back.height, 320);
    ck_assert_int_eq(back.num_channels, 3);
    ck_assert_mem_eq(back.pixels, im.pixels, 500 * 320 * 3);
    ins_io_image8_free(&back);
    free(path);
    ins_test_temp_dir_remove(dir);
    free(im.pixels);
}
END_TEST

START_TEST(test_log_axis_and_odd_data)
{
    /* Non-positive values on a log axis, NaN, a single point, empty series, tiny images:
     * all draw without touching memory outside the image (ASan) and keep the frame. */
    const double x[5] = {0, 1, NAN, 3, 4}, y[5] = {1, -1, 2, 0.001, INFINITY};
    ins_draw_series s[3] = {{.name = "a", .x = x, .y = y, .n = 5, .marker = 4},
                            {.name = "one", .x = x, .y = y, .n = 1, .marker = -1},
                            {.name = "none", .n = 0}};
    int sizes[][2] = {{1, 1}, {30, 20}, {200, 150}, {640, 400}};
    for (int log = 0; log < 2; log++)
        for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
            ins_io_image8 im = image_make(sizes[k][0], sizes[k][1], 4);
            ins_draw_line_chart c = {.title = "a long title that does not fit", .y_label = "y", .series = s,
                                     .num_series = 3, .y_log = log};
            ins_draw_line_chart_render(&im, &c);
            ck_assert_int_eq(im.pixels[3], 255);
            ins_draw_line_chart empty = {0};
            ins_draw_line_chart_render(&im, &empty);
            free(im.pixels);
        }
}
END_TEST

static Suite *plot_suite(void)
{
    Suite *s = suite_create("draw_plot");
    TCase *tc = tcase_create("plot");
    tcase_add_test(tc, test_ticks_linear);
    tcase_add_test(tc, test_ticks_log);
    tcase_add_test(tc, test_tick_labels);
    tcase_add_test(tc, test_lines_in_their_colours);
    tcase_add_test(tc, test_legend);
    tcase_add_test(tc, test_log_axis_and_odd_data);
    tcase_add_test(tc, test_titles_and_axis_labels);
    tcase_add_test(tc, test_png_round_trip);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(plot_suite());
}
