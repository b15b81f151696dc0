/* Private to train/: the loss-curve PNG. */
#ifndef INS_LOSS_PLOT_H
#define INS_LOSS_PLOT_H

/* Writes the curve (n points) to path atomically; 1 on success. */
int loss_plot_write(const char *path, const long *steps, const double *loss, int n);

#endif
