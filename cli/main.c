/* `ins`: dispatch to a subcommand. */
#include "cli.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "ins_dist.h"
#include "ins_dist_gather.h"
#include "ins_sample.h"
#include "ins_train.h"

typedef struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
    int ranks; /* 1: splits its work over the ranks of an MPI job (docs/SCALING.md) */
} command;

static const command commands[] = {
    {"model-info", cmd_model_info, "parameter counts of a preset and variant", 0},
    {"train", cmd_train, "train a model on a dataset", 1},
    {"snarf-extract", cmd_snarf_extract, "the SNARF-style baseline: every frame meshed in deformed space", 1},
    {"compare", cmd_compare, "compare methods on a dataset: metrics, charts, contact sheet", 1},
    {"extract", cmd_extract, "the canonical mesh, once, by marching cubes on the occupancy", 0},
    {"eval", cmd_eval, "IoU and correspondence error of a model on dataset frames", 0},
    {"synth", cmd_synth, "write a synthetic dataset (procedural or glTF character)", 0},
    {"dataset", cmd_dataset, "a dataset from your own per-frame meshes and their motion", 0},
    {"render", cmd_render, "a picture of a (textured) mesh from several sides, as PNG", 0},
    {"curves", cmd_curves, "learning curves of runs (their evaluation CSVs) as one PNG figure", 0},
    {"demo", cmd_demo, "the whole pipeline on the built-in character (--quick: a few minutes)", 0},
    {"export", cmd_export, "the canonical mesh reposed into every frame of a motion, to glb/EXR/PLY files", 1},
};

static void usage(FILE *f)
{
    fprintf(f, "usage: ins COMMAND [OPTIONS]   (ins COMMAND --help for each; ins --version)\n\ncommands:\n");
    for (size_t i = 0; i < sizeof commands / sizeof *commands; i++)
        fprintf(f, "  %-12s %s%s\n", commands[i].name, commands[i].summary,
                commands[i].ranks && ins_dist_built_in() ? " [MPI]" : "");
    if (ins_dist_built_in())
        fprintf(f, "\n%s: [MPI] commands split their work over the ranks of `mpirun -np N ins ...`\n",
                ins_dist_describe());
    else
        fprintf(f, "\n%s: every command runs as one process\n", ins_dist_describe());
}

/* A command's exit code, with MPI ended as the job needs (ins_dist_finish). A command that
 * does not split its work refuses several ranks: each would write the same outputs. */
static int run(const command *c, int argc, char **argv)
{
    if (ins_dist_start(&argc, &argv)) return CLI_EXIT_INTERNAL;
    const ins_comm *comm = ins_get_comm();
    int rc;
    if (comm->size > 1 && !c->ranks)
        rc = cli_usage_error(c->name, "runs as one process, not %d MPI ranks (train, export, snarf-extract and compare split their work)",
                             comm->size);
    else
        rc = c->run(argc - 1, argv + 1);
    return ins_dist_finish(rc);
}

int cli_usage_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "ins %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    return CLI_EXIT_USAGE;
}

int cli_status_error(const char *cmd, ins_status s)
{
    fprintf(stderr, "ins %s: %s\n", cmd, ins_last_error());
    /* CLI.md: what a user can get wrong is 2, an internal failure 1 (out of memory, a
     * computation that went NaN: a diverged training, a mesher failure) */
    return s == INS_ERR_NOMEM || s == INS_ERR_NUMERIC ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
}

void cli_warn_open_mesh(const char *cmd, const char *what, const ins_sample_mesh_report *r,
                        const char *after)
{
    fprintf(stderr,
            "ins %s: warning: %s is not watertight (%zu boundary, %zu non-manifold, %zu "
            "inconsistently oriented edges; holes about %.2g%% of the surface): inside/outside "
            "labels come from winding numbers (meshes with holes above %g%% are refused)%s\n",
            cmd, what, r->boundary_edges, r->nonmanifold_edges, r->flipped_edges,
            100 * r->hole_fraction, 100 * INS_SAMPLE_MAX_HOLE_FRACTION, after ? after : "");
}

void cli_warn_open_frames(const char *cmd, const struct ins_dataset *d, int open_frames, int frame,
                          const ins_sample_mesh_report *r)
{
    if (open_frames < 1) return;
    char path[4096];
    ins_dataset_frame_path(d, frame, path, sizeof path);
    cli_warn_open_frame_path(cmd, frame, path, open_frames, r);
}

void cli_warn_open_frame_path(const char *cmd, int frame, const char *path, int open_frames,
                              const ins_sample_mesh_report *r)
{
    if (open_frames < 1) return;
    char what[4200], after[96] = "";
    snprintf(what, sizeof what, "frame %d (%s)", frame, path);
    if (open_frames == 2) snprintf(after, sizeof after, "; so is 1 other frame");
    else if (open_frames > 2) snprintf(after, sizeof after, "; so are %d other frames", open_frames - 1);
    cli_warn_open_mesh(cmd, what, r, after);
}

int cli_ranks_agree(int rc)
{
    const ins_comm *c = ins_get_comm();
    if (c->size < 2) return rc;
    size_t n = (size_t)c->size;
    int *all = calloc(n, sizeof *all);
    if (!all) {
        fprintf(stderr, "ins: out of memory\n");
        exit(ins_dist_finish(CLI_EXIT_INTERNAL));
    }
    all[c->rank] = rc;
    ins_dist_gather_round_robin(all, sizeof *all, (int)n); /* status r is rank r's */
    int first = 0;
    for (size_t r = 0; r < n && !first; r++) first = all[r];
    free(all);
    return first;
}

int cli_has_ext(const char *path, const char *ext)
{
    size_t n = strlen(path), e = strlen(ext);
    return n > e && strcasecmp(path + n - e, ext) == 0;
}

int cli_parse_int(const char *s, long lo, long hi, long *out)
{
    char *end;
    if (!s || !*s) return 0;
    long v = strtol(s, &end, 10);
    if (*end || v < lo || v > hi) return 0;
    *out = v;
    return 1;
}

int cli_parse_double(const char *s, double lo, double hi, double *out)
{
    char *end;
    if (!s || !*s) return 0;
    double v = strtod(s, &end);
    if (*end || !isfinite(v) || v < lo || v > hi) return 0;
    *out = v;
    return 1;
}

ins_status cli_frame_list(const struct ins_dataset *d, const char *list, int **fl, int *nf)
{
    int n = ins_dataset_num_frames(d);
    if (list) return ins_frames_parse(list, n, fl, nf);
    *fl = malloc(sizeof(int) * (size_t)(n > 0 ? n : 1));
    if (!*fl) return ins_fail(INS_ERR_NOMEM, "out of memory");
    for (int f = 0; f < n; f++) (*fl)[f] = f;
    *nf = n;
    return INS_OK;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return CLI_EXIT_USAGE;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return CLI_EXIT_OK;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("ins %s\n%s\n", INS_VERSION, ins_dist_describe());
        return CLI_EXIT_OK;
    }
    for (size_t i = 0; i < sizeof commands / sizeof *commands; i++)
        if (!strcmp(argv[1], commands[i].name)) return run(&commands[i], argc, argv);
    fprintf(stderr, "ins: unknown command '%s' (ins --help lists them)\n", argv[1]);
    return CLI_EXIT_USAGE;
}
