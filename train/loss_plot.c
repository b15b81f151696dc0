/* The loss curve as a small PNG next to the checkpoint: log-scale loss against step,
 * drawn into an RGB buffer and written as PNG, atomically, by io/. */
#include "loss_plot.h"

#include "ins_io.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define W 640
#define H 360
#define MARGIN 40

static void put(unsigned char *img, int x, int y, const unsigned char *rgb)
{
    if (x < 0 || y < 0 || x >= W || y >= H) return;
    memcpy(img + 3 * ((size_t)y * W + x), rgb, 3);
}

static void line(unsigned char *img, double x0, double y0, double x1, double y1, const unsigned char *rgb)
{
    int steps = (int)(fmax(fabs(x1 - x0), fabs(y1 - y0)) + 1);
    for (int i = 0; i <= steps; i++) {
        double t = (double)i / steps;
        put(img, (int)lround(x0 + t * (x1 - x0)), (int)lround(y0 + t * (y1 - y0)), rgb);
    }
}

int loss_plot_write(const char *path, const long *steps, const double *loss, int n)
{
    unsigned char *img = malloc((size_t)W * H * 3);
    if (!img) return 0;
    memset(img, 255, (size_t)W * H * 3);
    static const unsigned char axis[3] = {60, 60, 60}, grid[3] = {225, 225, 225}, curve[3] = {200, 40, 40};
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < n; i++)
        if (loss[i] > 0 && isfinite(loss[i])) lo = fmin(lo, log10(loss[i])), hi = fmax(hi, log10(loss[i]));
    if (!(hi > lo)) lo = (isfinite(lo) ? lo : 0) - 1, hi = lo + 2;
    lo = floor(lo), hi = ceil(hi);
    double s0 = n ? steps[0] : 0, s1 = n ? steps[n - 1] : 1;
    if (s1 <= s0) s1 = s0 + 1;
    for (double d = lo; d <= hi; d += 1) { /* one grid line per decade */
        double y = H - MARGIN - (d - lo) / (hi - lo) * (H - 2 * MARGIN);
        line(img, MARGIN, y, W - MARGIN, y, grid);
    }
    line(img, MARGIN, H - MARGIN, W - MARGIN, H - MARGIN, axis);
    line(img, MARGIN, MARGIN, MARGIN, H - MARGIN, axis);
    for (int i = 1; i < n; i++) {
        if (!(loss[i] > 0 && loss[i - 1] > 0)) continue;
        double xa = MARGIN + (steps[i - 1] - s0) / (s1 - s0) * (W - 2 * MARGIN);
        double xb = MARGIN + (steps[i] - s0) / (s1 - s0) * (W - 2 * MARGIN);
        double ya = H - MARGIN - (log10(loss[i - 1]) - lo) / (hi - lo) * (H - 2 * MARGIN);
        double yb = H - MARGIN - (log10(loss[i]) - lo) / (hi - lo) * (H - 2 * MARGIN);
        line(img, xa, ya, xb, yb, curve);
    }
    ins_io_image8 image = {.pixels = img, .width = W, .height = H, .num_channels = 3};
    int ok = ins_io_png_write(path, &image) == INS_IO_STATUS_OK;
    free(img);
    return ok;
}
