/* draw/ line charts: nice ticks on known ranges, tick labels, lines in their colours inside
 * the plot only, the legend, rotated text, odd sizes and data. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ins_draw.h"
#include "ins_test.h"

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

START_TEST(test_legend)
{
    /* Named series get a legend entry: with the lines drawn off the plot (a fixed range
     * that excludes them), their colours appear only in the legend. */
    const double x[2] = {100, 200}, y[2] = {100, 200};
    const uint8_t grey[3] = {120, 120, 120};
    ins_draw_series s[3] = {{.name = "alpha", .x = x, .y = y, .n = 2},
                            {.name = "beta", .x = x, .y = y, .n = 2, .rgb = grey},
                            {.name = "", .x = x, .y = y, .n = 2}};
    ins_draw_line_chart c = {.series = s, .num_series = 3, .x_lo = 0, .x_hi = 1, .y_lo = 0, .y_hi = 1};
    ins_io_image8 im = image_make(640, 400, 3);
    ins_draw_line_chart_render(&im, &c);
    uint8_t c0[3], c2[3];
    ins_draw_palette(0, c0);
    ins_draw_palette(2, c2);
    ck_assert_int_gt(count_rgb(&im, c0, 0, 0, 640, 400), 20);
    ck_assert_int_gt(count_rgb(&im, grey, 0, 0, 640, 400), 20);
    ck_assert_int_eq(count_rgb(&im, c2, 0, 0, 640, 400), 0); /* "": no entry */
    /* The legend avoids the data: with points filling the upper right, it moves. */
    double xs[40], ys[40];
    for (int i = 0; i < 40; i++)
        xs[i] = 0.6 + 0.01 * i, ys[i] = 0.8 + 0.02 * (i % 10);
    ins_draw_series d[1] = {{.name = "data", .x = xs, .y = ys, .n = 40, .rgb = grey}};
    ins_draw_line_chart e = {.series = d, .num_series = 1, .x_lo = 0, .x_hi = 1, .y_lo = 0, .y_hi = 1};
    ins_draw_line_chart_render(&im, &e);
    /* the legend's text (ink) is then in the left half */
    const uint8_t ink[3] = {25, 25, 25};
    ck_assert_int_gt(count_rgb(&im, ink, 100, 40, 320, 200), 10);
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

START_TEST(test_text_up)
{
    /* Upward text is the upright text turned: pixel (x, y) of the upright image is pixel
     * (y, w - 1 - x) of the turned one. */
    const uint8_t red[3] = {200, 10, 20}, white[3] = {255, 255, 255};
    const char *s = "Ag1";
    int w = ins_draw_text_width(2, s), h = 14;
    ins_io_image8 a = image_make(w, h, 3), b = image_make(h, w, 3);
    ins_draw_fill_rect(&a, 0, 0, w, h, white);
    ins_draw_fill_rect(&b, 0, 0, h, w, white);
    ins_draw_text(&a, 0, 0, 2, red, s);
    ck_assert_int_eq(ins_draw_text_up(&b, 0, 0, 2, red, s), w);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            ck_assert_mem_eq(a.pixels + 3 * ((size_t)y * w + x), b.pixels + 3 * ((size_t)(w - 1 - x) * h + y), 3);
    ck_assert_int_gt(count_rgb(&a, red, 0, 0, w, h), 20);
    free(a.pixels);
    free(b.pixels);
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
    tcase_add_test(tc, test_text_up);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(plot_suite());
}
