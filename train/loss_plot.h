/* Private to train/: the loss-curve PNG. */
#ifndef INS_LOSS_PLOT_H
#define INS_LOSS_PLOT_H

#include "ins_draw.h"

#define LOSS_PLOT_WIDTH 800
#define LOSS_PLOT_HEIGHT 450

/* Draws the curve (n points) over image (3 or 4 channels, any size): loss on a log axis
 * against step, the raw values pale with a running mean over them once there are enough.
 * layout, when not NULL, gets where the chart's parts went. */
void loss_plot_draw(ins_io_image8 *image, const long *steps, const double *loss, int n,
                    ins_draw_chart_layout *layout);

/* Writes the curve (n points), LOSS_PLOT_WIDTH x LOSS_PLOT_HEIGHT, to path atomically; 1 on
 * success. */
int loss_plot_write(const char *path, const long *steps, const double *loss, int n);

#endif
