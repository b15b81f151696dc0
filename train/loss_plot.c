/* The loss curve as a PNG next to the checkpoint: loss on a log axis against step, the
 * raw values pale and a running mean over them, drawn by draw/'s line chart (cairo, with
 * axes, ticks, titles and a legend) and written as PNG, atomically, by io/. */
#include "loss_plot.h"

#include "ins_io.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

void loss_plot_draw(ins_io_image8 *image, const long *steps, const double *loss, int n,
                    ins_draw_chart_layout *layout)
{
    int window = n / 40 < 1 ? 1 : n / 40 > 500 ? 500 : n / 40;
    double *x = malloc(sizeof(double) * (n > 0 ? n : 1)), *mean = malloc(sizeof(double) * (n > 0 ? n : 1));
    if (!x || !mean) { /* no memory: the chart's axes alone */
        n = 0;
        window = 1;
    }
    /* trailing mean of the last `window` positive, finite losses */
    double sum = 0;
    int in = 0;
    for (int i = 0; i < n; i++) {
        x[i] = (double)steps[i];
        int use = loss[i] > 0 && isfinite(loss[i]);
        sum += use ? loss[i] : 0, in += use;
        if (i >= window && loss[i - window] > 0 && isfinite(loss[i - window])) sum -= loss[i - window], in--;
        mean[i] = in > 0 ? sum / in : 0; /* 0: not drawn on the log axis */
    }
    uint8_t dark[3], pale[3];
    ins_draw_palette(0, dark);
    for (int c = 0; c < 3; c++) pale[c] = (uint8_t)(dark[c] + (255 - dark[c]) * 3 / 5);
    char mean_name[64];
    snprintf(mean_name, sizeof mean_name, "mean of %d steps", window);
    ins_draw_series series[2] = {
        {.name = "loss", .x = x, .y = loss, .n = n, .rgb = window > 1 ? pale : dark, .line_width = 1},
        {.name = mean_name, .x = x, .y = mean, .n = n, .rgb = dark, .line_width = 2},
    };
    ins_draw_line_chart chart = {.title = "Training loss", .x_label = "step", .y_label = "loss (log scale)",
                                 .series = series, .num_series = window > 1 ? 2 : 1, .y_log = 1, .layout = layout};
    ins_draw_line_chart_render(image, &chart);
    free(x);
    free(mean);
}

int loss_plot_write(const char *path, const long *steps, const double *loss, int n)
{
    ins_io_image8 image = {malloc((size_t)LOSS_PLOT_WIDTH * LOSS_PLOT_HEIGHT * 3), LOSS_PLOT_WIDTH, LOSS_PLOT_HEIGHT, 3};
    if (!image.pixels) return 0;
    loss_plot_draw(&image, steps, loss, n, NULL);
    int ok = ins_io_png_write(path, &image) == INS_IO_STATUS_OK;
    free(image.pixels);
    return ok;
}
