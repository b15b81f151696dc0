/* ins snarf-extract --model MODEL.safetensors --motion SPEC [--data DIR] [--frames N] --res R
 *                   --out DIR [--mesh FILE.glb|.ply|.obj] [--json]
 * The SNARF-style baseline (SPEC 6): every frame meshed on its own in deformed space. */
#include "cli.h"

#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "ins_baseline.h"
#include "ins_io.h"
#include "ins_texprop.h"
#include "ins_train.h"

static const char *help =
    "usage: ins snarf-extract --model MODEL.safetensors --motion SPEC [--data DIR] [--frames N]\n"
    "                         --res R --out DIR [--mesh FILE] [--seed S] [--progress] [--json]\n"
    "The SNARF-style per-frame baseline: for every frame of the motion, the query pass (root\n"
    "finding from every bone) is evaluated on a coarse-to-fine grid over the frame's box in\n"
    "deformed space and meshed by marching cubes; each vertex is mapped back to canonical\n"
    "through its winning root and coloured there. Works for snarf, snarf-nc and ins models.\n"
    "  --motion SPEC  data, walk, squat, arms, twist, kick, random, FILE.bvh, anim:NAME: as\n"
    "                 `ins export` (see its --help)\n"
    "  --frames N     frames to extract (default: the motion's own count)\n"
    "  --res R        cells along the longest side of each frame's box (8..2048)\n"
    "  --out DIR      folder of frame_000000.glb ... (per-vertex colours), built beside DIR and\n"
    "                 renamed at the end, replacing an earlier output (never other files)\n"
    "  --mesh FILE    colour source: the canonical .glb of `ins extract` (its UVs and texture),\n"
    "                 or a .ply/.obj (colours by canonical position);\n"
    "                 default: --data DIR's rest mesh with its texture, else colours by position\n"
    "  --data DIR     the dataset (poses for --motion data, joint names, the canonical box)\n"
    "  --json         one JSON object on standard output: frames, seconds, seconds_per_frame,\n"
    "                 vertices_per_frame (mean over frames with a surface), field_evaluations,\n"
    "                 empty_frames (frames with no surface: warned about, no file written;\n"
    "                 an error only when every frame is empty)\n"
    "Under `mpirun -np N` (a build with MPI) frame f is meshed by rank f mod N; the folder is\n"
    "the same files as one process writes (docs/SCALING.md).\n";

/* The canonical box: the dataset's rest mesh grown by 5% (as ins extract --data), else the
 * rest skeleton's box grown by the body's reach (ins_baseline_skeleton_box). */
static ins_status canonical_box(const ins_model *m, const char *data, float *lo, float *hi)
{
    if (!data) {
        ins_baseline_skeleton_box(m, lo, hi);
        return INS_OK;
    }
    ins_dataset *d;
    ins_status s = ins_dataset_open(&d, data);
    if (s) return s;
    float *p;
    int n;
    s = ins_dataset_rest_points(d, &p, &n);
    ins_dataset_free(d);
    if (s) {
        ins_baseline_skeleton_box(m, lo, hi);
        return INS_OK;
    }
    ins_baseline_rest_box(p, n, lo, hi);
    free(p);
    return INS_OK;
}

static double now_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* What one frame adds to the report. */
typedef struct {
    double vertices;
    int64_t evaluations;
    int32_t empty, pad;
} frame_tally;

/* Every rank's row of tallies ([size, nf]) to every rank. */
static void gather_tallies(frame_tally *tally, int nf)
{
    const ins_comm *c = ins_get_comm();
    size_t *counts = malloc(sizeof(size_t) * (size_t)c->size), *offsets = malloc(sizeof(size_t) * (size_t)c->size);
    if (!counts || !offsets) {
        fprintf(stderr, "ins snarf-extract: out of memory\n");
        abort();
    }
    for (int r = 0; r < c->size; r++)
        counts[r] = sizeof *tally * (size_t)nf, offsets[r] = sizeof *tally * (size_t)nf * (size_t)r;
    c->allgather(c->ctx, tally, counts, offsets);
    free(counts), free(offsets);
}

int cmd_snarf_extract(int argc, char **argv)
{
    static const struct option opts[] = {{"model", required_argument, 0, 'm'},
                                         {"motion", required_argument, 0, 'n'},
                                         {"data", required_argument, 0, 'd'},
                                         {"frames", required_argument, 0, 'f'},
                                         {"res", required_argument, 0, 'r'},
                                         {"out", required_argument, 0, 'o'},
                                         {"mesh", required_argument, 0, 'M'},
                                         {"seed", required_argument, 0, 's'},
                                         {"progress", no_argument, 0, 'p'},
                                         {"json", no_argument, 0, 'j'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *model = NULL, *motion = NULL, *data = NULL, *out = NULL, *mesh = NULL;
    long frames = 0, res = 0, seed = 1;
    int json = 0, progress = isatty(2), c;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'm': model = optarg; break;
        case 'n': motion = optarg; break;
        case 'd': data = optarg; break;
        case 'o': out = optarg; break;
        case 'M': mesh = optarg; break;
        case 'j': json = 1; break;
        case 'p': progress = 1; break;
        case 'f':
            if (!cli_parse_int(optarg, 1, 1000000, &frames)) return cli_usage_error("snarf-extract", "--frames must be a positive integer");
            break;
        case 'r':
            if (!cli_parse_int(optarg, 8, 2048, &res)) return cli_usage_error("snarf-extract", "--res must be an integer from 8 to 2048");
            break;
        case 's':
            if (!cli_parse_int(optarg, 0, 0x7fffffffL, &seed)) return cli_usage_error("snarf-extract", "--seed must be a non-negative integer");
            break;
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        default: return cli_usage_error("snarf-extract", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("snarf-extract", "unexpected argument '%s'", argv[optind]);
    if (!model || !motion || !res || !out) return cli_usage_error("snarf-extract", "--model, --motion, --res and --out are required");

    ins_model *m = NULL;
    ins_texprop_motion *mo = NULL;
    ins_baseline_texture *tex = NULL;
    ins_baseline_folder folder = {0};
    ins_status s;
    int rc = 0;
    float clo[3], chi[3];
    if ((s = ins_checkpoint_load(&m, model))) return cli_status_error("snarf-extract", s);
    ins_texprop_motion_options mopt = {.data_dir = data, .num_frames = (int)frames, .seed = (uint64_t)seed};
    if ((s = ins_texprop_motion_open(&mo, m, motion, &mopt))) rc = cli_status_error("snarf-extract", s);
    if (!rc && (s = canonical_box(m, data, clo, chi))) rc = cli_status_error("snarf-extract", s);
    if (!rc && mesh && (s = ins_baseline_texture_from_file(&tex, mesh))) rc = cli_status_error("snarf-extract", s);
    if (!rc && !mesh && data && access(data, F_OK) == 0) {
        char rest[4096];
        snprintf(rest, sizeof rest, "%s/rest/mesh.ply", data);
        if (access(rest, F_OK) == 0 && (s = ins_baseline_texture_from_dataset(&tex, data))) rc = cli_status_error("snarf-extract", s);
    }
    static const char *const allowed[] = {"frame_"};
    /* several ranks: rank 0 makes the temporary folder, every rank writes its frames there */
    const ins_comm *comm = ins_get_comm();
    int me = comm->rank, P = comm->size;
    if (!rc && me == 0 && (s = ins_baseline_folder_begin(&folder, out, allowed, 1))) rc = cli_status_error("snarf-extract", s);
    if ((rc = cli_ranks_agree(rc)) == 0 && P > 1 && (s = ins_baseline_folder_share(&folder, out)))
        rc = cli_status_error("snarf-extract", s);

    int nf = mo ? ins_texprop_motion_num_frames(mo) : 0, J = m ? ins_model_config(m)->n_bones : 0;
    double t0 = now_seconds(), vertex_sum = 0;
    int64_t evals = 0;
    /* per frame, filled by the frame's rank and summed in frame order: the one-process sums */
    frame_tally *tally = calloc((size_t)P * (nf > 0 ? nf : 1), sizeof *tally), *mine = NULL;
    if (!rc && !tally) rc = cli_status_error("snarf-extract", ins_fail(INS_ERR_NOMEM, "out of memory"));
    if (tally) mine = tally + (size_t)me * nf;
    json_t *empty = json_array(); /* frames without a surface: no file, counted (as compare does) */
    for (int f = me; !rc && f < nf; f += P) {
        float bones[INS_MAX_BONES * 12];
        ins_real b[INS_MAX_BONES * 12];
        ins_pose pose;
        if ((s = ins_texprop_motion_bones(mo, f, bones))) {
            rc = cli_status_error("snarf-extract", s);
            break;
        }
        for (int i = 0; i < 12 * J; i++) b[i] = bones[i];
        if ((s = ins_pose_prepare(&pose, m, b))) {
            rc = cli_status_error("snarf-extract", s);
            break;
        }
        float lo[3], hi[3];
        ins_baseline_posed_box(m, &pose, clo, chi, lo, hi);
        ins_baseline_frame fr = {0};
        s = ins_baseline_extract_frame(&fr, m, &pose, lo, hi, (int)res, NULL);
        ins_pose_free(&pose);
        if (s) {
            rc = cli_status_error("snarf-extract", s);
            break;
        }
        mine[f].evaluations = fr.field_evaluations;
        if (fr.num_faces == 0) {
            mine[f].empty = 1;
            ins_baseline_frame_free(&fr);
            continue;
        }
        float *colors = malloc(sizeof(float) * 3 * fr.num_vertices);
        if (!colors) {
            rc = cli_status_error("snarf-extract", ins_fail(INS_ERR_NOMEM, "out of memory"));
        } else {
            if (tex) ins_baseline_texture_colors(tex, fr.canonical, fr.num_vertices, colors);
            else ins_baseline_position_colors(fr.canonical, fr.num_vertices, clo, chi, colors);
            char name[64], path[4200];
            snprintf(name, sizeof name, "frame_%06d.glb", f);
            ins_io_glb_mesh gm = {.positions = fr.positions, .colors = colors, .faces = fr.faces,
                                  .num_vertices = fr.num_vertices, .num_faces = fr.num_faces};
            if (!ins_baseline_folder_file(&folder, name, path, sizeof path))
                rc = cli_usage_error("snarf-extract", "--out path is too long");
            else if (ins_io_glb_write(path, &gm))
                rc = (fprintf(stderr, "ins snarf-extract: %s\n", ins_io_last_error()), CLI_EXIT_USAGE);
        }
        free(colors);
        mine[f].vertices = (double)fr.num_vertices;
        ins_baseline_frame_free(&fr);
        if (progress && !rc && me == 0) {
            double el = now_seconds() - t0;
            fprintf(stderr, "\r  frame %d of %d, %.2f s per frame, ETA %.0f s   ", f + 1, nf, el / (f + 1),
                    el / (f + 1) * (nf - f - 1));
        }
    }
    if (progress && nf && me == 0) fputc('\n', stderr);
    if ((rc = cli_ranks_agree(rc)) == 0 && P > 1) gather_tallies(tally, nf);
    for (int f = 0; !rc && f < nf; f++) {
        const frame_tally *t = &tally[(size_t)(f % P) * nf + f];
        evals += t->evaluations;
        if (t->empty) json_array_append_new(empty, json_integer(f));
        else vertex_sum += t->vertices;
    }
    free(tally);
    double secs = now_seconds() - t0;
    size_t n_empty = json_array_size(empty);
    if (!rc && nf && n_empty == (size_t)nf)
        rc = cli_usage_error("snarf-extract", "the model has no surface in any frame's box (train longer?)");
    else if (!rc && n_empty && me == 0)
        fprintf(stderr, "ins snarf-extract: warning: %zu of %d frames have no surface (no file written for them; listed in --json's empty_frames)\n",
                n_empty, nf);
    if (me == 0) {
        if (!rc && (s = ins_baseline_folder_commit(&folder))) rc = cli_status_error("snarf-extract", s);
        if (rc) ins_baseline_folder_abort(&folder);
    } else {
        ins_baseline_folder_release(&folder);
    }
    rc = cli_ranks_agree(rc);
    if (!rc && me == 0) {
        int nonempty = nf - (int)n_empty;
        json_t *o = json_pack("{sisfsfsfsIsO}", "frames", nf, "seconds", secs, "seconds_per_frame", nf ? secs / nf : 0.0,
                              "vertices_per_frame", nonempty ? vertex_sum / nonempty : 0.0, "field_evaluations",
                              (json_int_t)evals, "empty_frames", empty);
        if (json) {
            char *t = json_dumps(o, JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(6));
            puts(t);
            free(t);
        } else if (isatty(2)) {
            fprintf(stderr, "ins snarf-extract: %s: %d frames, %.3f s per frame, %.0f vertices per frame, %lld field evaluations\n",
                    out, nf, nf ? secs / nf : 0.0, nf ? vertex_sum / nf : 0.0, (long long)evals);
        }
        json_decref(o);
    }
    json_decref(empty);
    ins_baseline_texture_free(tex);
    ins_texprop_motion_free(mo);
    ins_model_free(m);
    return rc;
}
