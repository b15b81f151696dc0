/* train/'s loss plot: a log-scale chart with its title, axis titles and one legend entry
 * per line (the raw loss, and its running mean once there are enough steps), as a PNG of
 * its size. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ins_test.h"
#include "loss_plot.h"
#include "ink.h"

START_TEST(test_loss_plot)
{
    enum { N = 400 };
    long steps[N];
    double loss[N];
    for (int i = 0; i < N; i++)
        steps[i] = i + 1, loss[i] = 2.0 * exp(-i / 80.0) * (1 + 0.3 * ((i * 7919) % 13 - 6) / 6.0);
    loss[17] = NAN; /* a NaN step breaks the line, nothing else */
    ins_io_image8 im = {malloc(LOSS_PLOT_WIDTH * LOSS_PLOT_HEIGHT * 3), LOSS_PLOT_WIDTH, LOSS_PLOT_HEIGHT, 3};
    ck_assert_ptr_nonnull(im.pixels);
    ins_draw_chart_layout lay;
    loss_plot_draw(&im, steps, loss, N, &lay);
    ck_assert_int_eq(lay.legend_entries, 2); /* loss, mean of 10 steps */
    ck_assert_int_gt(ink_in(&im, lay.title), 200);
    ck_assert_int_gt(ink_in(&im, lay.x_label), 50);
    ck_assert_int_gt(ink_in(&im, lay.y_label), 100);
    ck_assert_int_gt(ink_in(&im, lay.legend), 200);
    ck_assert_int_ge(lay.y_ticks, 2);
    ck_assert_int_ge(lay.x_ticks, 3);
    /* the mean's colour (palette 0, full) draws a line across most of the plot */
    uint8_t dark[3];
    ins_draw_palette(0, dark);
    int columns = 0;
    for (int x = lay.plot.x0; x < lay.plot.x1; x++) {
        int has = 0;
        for (int y = lay.plot.y0; y < lay.plot.y1 && !has; y++)
            has = !memcmp(im.pixels + 3 * ((size_t)y * LOSS_PLOT_WIDTH + x), dark, 3);
        columns += has;
    }
    ck_assert_int_gt(columns, (lay.plot.x1 - lay.plot.x0) * 8 / 10);
    /* few steps: the raw loss only */
    loss_plot_draw(&im, steps, loss, 20, &lay);
    ck_assert_int_eq(lay.legend_entries, 1);
    /* the PNG: its size, read back */
    char *dir = ins_test_temp_dir_make(), *path = ins_test_path_join(dir, "loss.png");
    ck_assert_int_eq(loss_plot_write(path, steps, loss, N), 1);
    ins_io_image8 back = {0};
    ck_assert_int_eq(ins_io_png_read(path, &back), INS_IO_STATUS_OK);
    ck_assert_int_eq(back.width, LOSS_PLOT_WIDTH);
    ck_assert_int_eq(back.height, LOSS_PLOT_HEIGHT);
    loss_plot_draw(&im, steps, loss, N, NULL);
    ck_assert_mem_eq(back.pixels, im.pixels, LOSS_PLOT_WIDTH * LOSS_PLOT_HEIGHT * 3);
    ins_io_image8_free(&back);
    free(path);
    ins_test_temp_dir_remove(dir);
    free(im.pixels);
}
END_TEST

static Suite *loss_plot_suite(void)
{
    Suite *s = suite_create("loss_plot");
    TCase *tc = tcase_create("loss_plot");
    tcase_add_test(tc, test_loss_plot);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(loss_plot_suite());
}
