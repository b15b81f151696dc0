/* The `ins` command line: one function per subcommand (CLI.md). Each returns the process
 * exit status: 0 success, 2 a user error (already reported in one line), 1 an internal one. */
#ifndef INS_CLI_H
#define INS_CLI_H

#include "ins.h"

#define CLI_EXIT_OK 0
#define CLI_EXIT_INTERNAL 1
#define CLI_EXIT_USAGE 2

int cmd_model_info(int argc, char **argv);
int cmd_train(int argc, char **argv);
int cmd_eval(int argc, char **argv);
int cmd_extract(int argc, char **argv);
int cmd_synth(int argc, char **argv);
int cmd_export(int argc, char **argv);
int cmd_demo(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_curves(int argc, char **argv);

/* Print "ins CMD: message" on stderr and return CLI_EXIT_USAGE. */
int cli_usage_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Map a library status to an exit code, printing its message. */
int cli_status_error(const char *cmd, ins_status s);
/* 1 when path ends in ext (".glb"), ignoring case, and has more before it. */
int cli_has_ext(const char *path, const char *ext);
/* Parse a whole decimal integer in [lo, hi]; 0 on failure. */
int cli_parse_int(const char *s, long lo, long hi, long *out);

/* ---- the per-frame baseline and the comparison (cmd_snarf_extract.c, cmd_compare.c) ---- */
int cmd_snarf_extract(int argc, char **argv);
int cmd_compare(int argc, char **argv);

/* ---- measures shared by ins eval and ins compare (cmd_eval.c) ------------------------- */
struct ins_dataset;

/* inside [n] = 1 where a method puts dataset points [n, 3] of `frame` inside the body;
 * *no_root: how many of them had no valid root (0 for methods without root finding). */
typedef ins_status (*cli_inside_fn)(void *ctx, int frame, const float *points, size_t n,
                                    unsigned char *inside, long *no_root);
/* The query pass of a model at the dataset's pose of the frame (logit > 0). */
typedef struct {
    const ins_model *model;
    const struct ins_dataset *data;
} cli_model_inside_ctx;
ins_status cli_model_inside(void *ctx, int frame, const float *points, size_t n,
                            unsigned char *inside, long *no_root);

typedef struct {
    double iou_bbox, iou_surface, no_root_fraction;
} cli_iou;
/* SPEC 5 IoU of a method over frames fl [nf] on freshly drawn points (points per frame;
 * 0: 200000), as ins eval reports it. */
ins_status cli_eval_iou(cli_iou *out, const struct ins_dataset *d, const int *fl, int nf,
                        size_t points, int progress, cli_inside_fn inside, void *ctx);
/* Mean distance between where the model reposes frame 0's vertices (a subsample of 2000)
 * in frames fl [nf] and where they are (ins eval's corr_error). */
ins_status cli_eval_corr_error(double *err, const ins_model *m, const struct ins_dataset *d,
                               const int *fl, int nf);

#endif
