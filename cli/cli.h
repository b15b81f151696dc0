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
int cmd_dataset(int argc, char **argv);
int cmd_export(int argc, char **argv);
int cmd_demo(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_curves(int argc, char **argv);

/* Under several MPI ranks (ins_get_comm): the first non-zero rc in rank order, on every
 * rank (a collective), so that all stop together; rc itself with one rank. */
int cli_ranks_agree(int rc);

/* Print "ins CMD: message" on stderr and return CLI_EXIT_USAGE. */
int cli_usage_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Map a library status to an exit code, printing its message. */
int cli_status_error(const char *cmd, ins_status s);
struct ins_sample_mesh_report;
/* The one warning line for an accepted open mesh, on stderr: "ins CMD: warning: WHAT is
 * not watertight (N boundary, N non-manifold, N inconsistently oriented edges; holes about
 * X% of the surface): inside/outside labels come from winding numbers (meshes with holes
 * above 1% are refused)AFTER". after may be NULL. */
void cli_warn_open_mesh(const char *cmd, const char *what, const struct ins_sample_mesh_report *r,
                        const char *after);
struct ins_dataset;
/* The same for a dataset's frames: once, naming the first open frame and counting the
 * others (nothing when open_frames is 0). */
void cli_warn_open_frames(const char *cmd, const struct ins_dataset *d, int open_frames, int frame,
                          const struct ins_sample_mesh_report *r);
/* The same for a frame named by its file. */
void cli_warn_open_frame_path(const char *cmd, int frame, const char *path, int open_frames,
                              const struct ins_sample_mesh_report *r);
/* 1 when path ends in ext (".glb"), ignoring case, and has more before it. */
int cli_has_ext(const char *path, const char *ext);
/* Parse a whole decimal integer in [lo, hi]; 0 on failure. */
int cli_parse_int(const char *s, long lo, long hi, long *out);
/* A finite number in [lo, hi] (hi may be INFINITY); 1 on success. */
int cli_parse_double(const char *s, double lo, double hi, double *out);

/* ---- the per-frame baseline and the comparison (cmd_snarf_extract.c, cmd_compare.c) ---- */
int cmd_snarf_extract(int argc, char **argv);
int cmd_compare(int argc, char **argv);

/* ---- frame lists (main.c) ---------------------------------------------------------- */
struct ins_dataset;

/* The frames of `list` ("0-7,12"; NULL: every frame of the dataset) into *fl (malloc'd). */
ins_status cli_frame_list(const struct ins_dataset *d, const char *list, int **fl, int *nf);

#endif
