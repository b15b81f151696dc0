/* ins train --data DIR --preset NAME [--variant V] [--steps N] [--seed S] [--frames LIST]
 *           --out MODEL.safetensors [--resume] [--checkpoint-every N]
 *           [--skin-joints all|auto|NAME,...] [--drop-joints NAME,...] [--progress] [--json] */
#include "cli.h"

#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <jansson.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "frame_samples.h"
#include "ins_metrics.h"
#include "ins_train.h"

static const char *help =
    "usage: ins train --data DIR --preset tiny|small|paper [--variant V] [--steps N] [--seed S]\n"
    "                 [--frames LIST] --out MODEL.safetensors [--resume] [--checkpoint-every N]\n"
    "                 [--skin-joints all|auto|NAME,...] [--drop-joints NAME,...] [--progress] [--json]\n"
    "Train an INS model (or a baseline variant) on a dataset (docs/DATASET.md).\n"
    "  --variant V           ins (default), snarf, snarf-nc, no-siren, no-lbsnet, no-pins\n"
    "  --steps N             total optimiser steps (default: tiny 300, small 3000, paper 100000)\n"
    "  --seed S              initialisation and batch seed (default 1)\n"
    "  --frames LIST         training frames, e.g. 0-7,12 (default: all)\n"
    "  --resume              continue from MODEL.safetensors to --steps; the result is the same\n"
    "                        bits as a run that never stopped\n"
    "  --checkpoint-every N  steps between checkpoints (default 100)\n"
    "  --skin-joints SET     the joints the learned skinning gives weight to: all (default),\n"
    "                        auto (all but those no vertex of rest/skin.safetensors weights,\n"
    "                        roots kept; without it, all but dataset.json's \"weightless\"\n"
    "                        joints, which ins dataset lists from a glTF skin) or\n"
    "                        NAME,NAME,...; the others (end sites, helpers) move with their\n"
    "                        nearest skinning ancestor and stay in poses, motions and rigs\n"
    "  --drop-joints NAMES   leave these joints out of the skinning joints (after\n"
    "                        --skin-joints); a root cannot be left out\n"
    "  --init-lbs-from-skin  start the LBS network from the dataset's rest skin weights\n"
    "                        (rest/skin.safetensors): a prior real scans do not have; off by\n"
    "                        default\n"
    "  --bootstrap-steps N   steps with SNARF's skeleton bootstrap losses (default: the\n"
    "                        preset's, tiny 500, small 200, paper 1000); 0 turns it off\n"
    "  --bootstrap-rule R    snarf: SNARF's two losses (bone occupancy, weights at the\n"
    "                        joints); nearest: also the weights around every bone, on the\n"
    "                        nearest bone of the rest skeleton (default: snarf for snarf and\n"
    "                        snarf-nc, nearest for the others)\n"
    "  --lr-decay F          cosine decay of the learning rates to F times their value at the\n"
    "                        end of the run (--steps, or --time-limit when that ends it first);\n"
    "                        default: none, constant after the warm-up as in the paper\n"
    "  --lr-pins LR          the PINs' learning rate (default 1e-4, the paper's; the rest 1e-3)\n"
    "  --warmup-steps N      linear warm-up from 0.2 of the rates (default: tiny 20, small 200,\n"
    "                        paper 2400; snarf and snarf-nc none)\n"
    "  --surface-fraction F  share of near-surface points in a batch, the rest uniform in the\n"
    "                        box (default 0.5); fixed when the model is created\n"
    "  --frame-points N      labelled points sampled (and cached) per training frame, half near\n"
    "                        the surface, half in the box (default 200000, SPEC 4)\n"
    "  --time-limit SEC      stop once the run has trained SEC seconds (wall clock, earlier\n"
    "                        calls of a resumed run included, evaluations excluded), with a\n"
    "                        checkpoint; --resume with a larger limit or --steps continues it\n"
    "  --eval-data DIR       a dataset of unseen poses: its mean per-frame IoU goes to\n"
    "                        MODEL.eval.csv (step, training seconds, iou_bbox, iou_surface)\n"
    "                        for `ins curves`; evaluation time is not counted as training\n"
    "  --eval-every N        steps between evaluations (default 100)\n"
    "  --eval-points N       points per evaluated frame (default 20000)\n"
    "  --progress            progress bar on standard error even when it is not a terminal\n"
    "  --json                one JSON object on standard output (\"ranks\": MPI ranks used)\n"
    "Training needs only the dataset's meshes and bone transforms; coordinates are\n"
    "normalised from the body's size, so any units train alike.\n"
    "Writes MODEL.safetensors, MODEL.csv (the loss log) and MODEL.png (the loss curve).\n"
    "Under `mpirun -np N` (a build with MPI) each step's tiles are split over the N ranks and\n"
    "the result is the same bits as one process; rank 0 writes every output\n"
    "(docs/SCALING.md).\n";

/* Training samples are the same for every run, so each frame's cache is made once. */
#define TRAIN_SAMPLE_SEED 1

static long default_steps(ins_preset p)
{
    return p == INS_PRESET_TINY ? 300 : p == INS_PRESET_SMALL ? 3000 : 100000;
}

/* Steps and learning rate of the skin-weight fit: enough to match smooth weights closely. */
#define LBS_FIT_STEPS 500
#define LBS_FIT_LR 3e-3f

static int init_lbs_from_skin(ins_model *m, const ins_dataset *d, int progress)
{
    float *p, *w;
    int n;
    ins_status s = ins_dataset_rest_skin(d, &p, &w, &n);
    double ce = 0;
    if (!s) s = ins_lbs_fit(m, p, w, n, LBS_FIT_STEPS, LBS_FIT_LR, &ce);
    free(p);
    free(w);
    if (s) return cli_status_error("train", s);
    if (progress) fprintf(stderr, "  LBS network fitted to %d skin-weighted vertices (cross-entropy %.4f)\n", n, ce);
    return 0;
}

/* Which joints the skinning leaves out, on standard error. */
static void report_skin_joints(const ins_dataset *d, const int *skin, int n_skin)
{
    int J = ins_dataset_num_bones(d), k = 0, shown = 0;
    fprintf(stderr, "ins train: %d of %d joints are skinning joints; left out:", n_skin, J);
    for (int j = 0; j < J; j++) {
        if (k < n_skin && skin[k] == j) {
            k++;
            continue;
        }
        if (shown++ < 10) fprintf(stderr, " %s", ins_dataset_joint_name(d, j));
    }
    fprintf(stderr, shown > 10 ? " ...\n" : "\n");
}

/* The checkpoint must be for this dataset's skeleton and the variant asked for. */
static int check_resumable(const ins_model *m, const ins_dataset *d, const char *preset,
                           const char *variant, const char *out)
{
    const ins_config *c = ins_model_config(m);
    int J = ins_dataset_num_bones(d);
    if (c->n_bones != J)
        return cli_usage_error("train", "%s has %d bones, the dataset %d", out, c->n_bones, J);
    if (memcmp(ins_model_rest_joints(m), ins_dataset_rest_joints(d), sizeof(float) * 3 * J) ||
        memcmp(ins_model_parents(m), ins_dataset_parents(d), sizeof(int) * J))
        return cli_usage_error("train", "%s was trained on another skeleton than this dataset's", out);
    if (preset && strcmp(preset, ins_preset_name(c->preset)))
        return cli_usage_error("train", "%s is a '%s' model, not '%s'", out, ins_preset_name(c->preset), preset);
    if (variant && strcmp(variant, ins_variant_name(c->variant)))
        return cli_usage_error("train", "%s is a '%s' model, not '%s'", out, ins_variant_name(c->variant), variant);
    return 0;
}

/* The learning curve's measure: SPEC 5's IoUs on unseen frames, per frame then averaged. */
typedef struct {
    const ins_dataset *data;
    int *frames, n_frames;
    long points;
    int warned; /* about open meshes among the frames, once per run */
} eval_ctx;

static ins_status eval_model(void *p, const ins_model *m, double *iou_bbox, double *iou_surface)
{
    eval_ctx *e = p;
    ins_metrics_eval_result r = {0};
    ins_metrics_eval_opts o = {.points = (size_t)e->points, .skip_meshes = 1};
    ins_status s = ins_metrics_eval_model(&r, m, e->data, e->frames, e->n_frames, 0, &o);
    if (!s && r.open_frames && !e->warned) {
        e->warned = 1;
        cli_warn_open_frames("train", e->data, r.open_frames, r.first_open_frame, &r.first_open);
    }
    *iou_bbox = r.mean_iou_bbox;
    *iou_surface = r.mean_iou_surface;
    ins_metrics_eval_result_free(&r);
    return s;
}

/* The first open training frame loaded (frames load as training first draws them). */
static void warn_open_frame(void *ctx, int frame, const char *mesh_path, const ins_sample_mesh_report *r)
{
    (void)ctx;
    if (ins_get_comm()->rank != 0) return; /* rank 0 loads every frame too, and says it once */
    char what[4200];
    snprintf(what, sizeof what, "frame %d (%s)", frame, mesh_path);
    cli_warn_open_mesh("train", what, r, "; later open frames are not reported");
}

int cmd_train(int argc, char **argv)
{
    static const struct option opts[] = {{"data", required_argument, 0, 'd'},
                                         {"preset", required_argument, 0, 'p'},
                                         {"variant", required_argument, 0, 'v'},
                                         {"steps", required_argument, 0, 's'},
                                         {"seed", required_argument, 0, 'S'},
                                         {"frames", required_argument, 0, 'f'},
                                         {"out", required_argument, 0, 'o'},
                                         {"resume", no_argument, 0, 'r'},
                                         {"checkpoint-every", required_argument, 0, 'c'},
                                         {"progress", no_argument, 0, 'P'},
                                         {"init-lbs-from-skin", no_argument, 0, 'L'},
                                         {"json", no_argument, 0, 'j'},
                                         {"bootstrap-steps", required_argument, 0, 'B'},
                                         {"bootstrap-rule", required_argument, 0, 'R'},
                                         {"lr-decay", required_argument, 0, 'D'},
                                         {"lr-pins", required_argument, 0, 'I'},
                                         {"warmup-steps", required_argument, 0, 'W'},
                                         {"time-limit", required_argument, 0, 'T'},
                                         {"surface-fraction", required_argument, 0, 'F'},
                                         {"frame-points", required_argument, 0, 'N'},
                                         {"eval-data", required_argument, 0, 'E'},
                                         {"eval-every", required_argument, 0, 'e'},
                                         {"eval-points", required_argument, 0, 'n'},
                                         {"skin-joints", required_argument, 0, 'K'},
                                         {"drop-joints", required_argument, 0, 'X'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *data = NULL, *preset = NULL, *variant = NULL, *frames = NULL, *out = NULL;
    const char *eval_data = NULL, *rule = NULL, *skin_spec = NULL, *drop = NULL;
    long steps = -1, seed = 1, every = 100, boot = -1, eval_every = 100, eval_points = 20000, frame_points = 0;
    double time_limit = 0, surface_fraction = -1, lr_final = -1, lr_pins = -1;
    long warmup = -1;
    const ins_comm *comm = ins_get_comm();
    int resume = 0, progress = isatty(2), json = 0, init_lbs = 0, c;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'd': data = optarg; break;
        case 'p': preset = optarg; break;
        case 'v': variant = optarg; break;
        case 'f': frames = optarg; break;
        case 'o': out = optarg; break;
        case 'r': resume = 1; break;
        case 'P': progress = 1; break;
        case 'L': init_lbs = 1; break;
        case 'j': json = 1; break;
        case 's':
            if (!cli_parse_int(optarg, 1, 100000000, &steps)) return cli_usage_error("train", "--steps must be a positive integer");
            break;
        case 'S':
            if (!cli_parse_int(optarg, 0, 0x7fffffff, &seed)) return cli_usage_error("train", "--seed must be a non-negative integer");
            break;
        case 'c':
            if (!cli_parse_int(optarg, 1, 100000000, &every)) return cli_usage_error("train", "--checkpoint-every must be a positive integer");
            break;
        case 'B':
            if (!cli_parse_int(optarg, 0, 100000000, &boot)) return cli_usage_error("train", "--bootstrap-steps must be a non-negative integer");
            break;
        case 'R':
            if (strcmp(optarg, "snarf") && strcmp(optarg, "nearest"))
                return cli_usage_error("train", "--bootstrap-rule must be snarf or nearest");
            rule = optarg;
            break;
        case 'D':
            if (!cli_parse_double(optarg, 1e-6, 1, &lr_final))
                return cli_usage_error("train", "--lr-decay must be a factor in (0, 1]");
            break;
        case 'I':
            if (!cli_parse_double(optarg, 1e-8, 1, &lr_pins)) return cli_usage_error("train", "--lr-pins must be a learning rate in (0, 1]");
            break;
        case 'W':
            if (!cli_parse_int(optarg, 0, 100000000, &warmup)) return cli_usage_error("train", "--warmup-steps must be a non-negative integer");
            break;
        case 'T':
            if (!cli_parse_double(optarg, 1e-3, INFINITY, &time_limit))
                return cli_usage_error("train", "--time-limit must be a positive number of seconds");
            break;
        case 'F':
            if (!cli_parse_double(optarg, 0, 1, &surface_fraction))
                return cli_usage_error("train", "--surface-fraction must be a number from 0 to 1");
            break;
        case 'N':
            if (!cli_parse_int(optarg, 100, 100000000, &frame_points)) return cli_usage_error("train", "--frame-points must be an integer of at least 100");
            break;
        case 'E': eval_data = optarg; break;
        case 'K': skin_spec = optarg; break;
        case 'X': drop = optarg; break;
        case 'e':
            if (!cli_parse_int(optarg, 1, 100000000, &eval_every)) return cli_usage_error("train", "--eval-every must be a positive integer");
            break;
        case 'n':
            if (!cli_parse_int(optarg, 100, 100000000, &eval_points)) return cli_usage_error("train", "--eval-points must be an integer of at least 100");
            break;
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        default: return cli_usage_error("train", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("train", "unexpected argument '%s'", argv[optind]);
    if (comm->rank != 0) progress = 0; /* one progress bar, rank 0's */
    if (!data) return cli_usage_error("train", "--data DIR is required");
    if (!out) return cli_usage_error("train", "--out MODEL.safetensors is required");
    if (!preset && !resume) return cli_usage_error("train", "--preset is required (tiny, small or paper)");
    ins_preset p = INS_PRESET_SMALL;
    ins_variant v = INS_VARIANT_INS;
    ins_status s;
    if ((preset && (s = ins_preset_parse(preset, &p))) || (variant && (s = ins_variant_parse(variant, &v))))
        return cli_status_error("train", s);
    int exists = access(out, F_OK) == 0;
    if (exists && !resume)
        return cli_usage_error("train", "%s exists: pass --resume to continue it, or choose another --out", out);
    ins_dataset *d;
    if ((s = ins_dataset_open(&d, data))) return cli_status_error("train", s);
    int rc = CLI_EXIT_OK, *fl = NULL, nf = 0;
    ins_model *m = NULL;
    ins_frame_samples *fs = NULL;
    if (frames && (s = ins_frames_parse(frames, ins_dataset_num_frames(d), &fl, &nf))) rc = cli_status_error("train", s);
    if (!rc && resume && exists) {
        if ((s = ins_checkpoint_load(&m, out))) rc = cli_status_error("train", s);
        else rc = check_resumable(m, d, preset, variant, out);
        if (!rc && (boot >= 0 || surface_fraction >= 0 || rule || lr_final >= 0 || lr_pins >= 0 || warmup >= 0 ||
                    skin_spec || drop))
            rc = cli_usage_error("train", "--bootstrap-steps, --bootstrap-rule, --lr-decay, --lr-pins, --warmup-steps, --surface-fraction, --skin-joints and --drop-joints are fixed when a model is created, not on --resume");
        if (!rc) p = ins_model_config(m)->preset;
    } else if (!rc) {
        ins_config cfg;
        if ((s = ins_config_preset(&cfg, p, v, ins_dataset_num_bones(d)))) rc = cli_status_error("train", s);
        if (!rc && boot >= 0) cfg.bootstrap_steps = (int)boot;
        if (!rc && rule) cfg.bootstrap_nearest = !strcmp(rule, "nearest");
        if (!rc && lr_final >= 0) cfg.lr_final = (float)lr_final;
        if (!rc && lr_pins >= 0) cfg.lr_pin = (float)lr_pins;
        if (!rc && warmup >= 0) cfg.warmup_steps = (int)warmup;
        if (!rc && surface_fraction >= 0) cfg.surface_fraction = (float)surface_fraction;
        int skin[INS_MAX_BONES], n_skin = 0;
        if (!rc && (s = ins_dataset_skin_joints(d, skin_spec, drop, skin, &n_skin))) rc = cli_status_error("train", s);
        if (!rc && ((s = ins_model_create_skin(&m, &cfg, (uint64_t)seed, ins_dataset_rest_joints(d),
                                               ins_dataset_parents(d), skin, n_skin)) ||
                    (s = ins_dataset_normalize_model(m, d))))
            rc = cli_status_error("train", s);
        if (!rc && progress && n_skin < cfg.n_bones) report_skin_joints(d, skin, n_skin);
        else if (!rc && init_lbs) rc = init_lbs_from_skin(m, d, progress);
    }
    ins_dataset *ed = NULL;
    eval_ctx ec = {0};
    if (!rc && eval_data) {
        if ((s = ins_dataset_open(&ed, eval_data))) rc = cli_status_error("train", s);
        else if (ins_dataset_num_bones(ed) != ins_dataset_num_bones(d))
            rc = cli_usage_error("train", "--eval-data has %d joints, the training data %d", ins_dataset_num_bones(ed),
                                 ins_dataset_num_bones(d));
        ec.data = ed;
        ec.points = eval_points;
        if (!rc && (s = cli_frame_list(ed, NULL, &ec.frames, &ec.n_frames))) rc = cli_status_error("train", s);
    }
    if (!rc && (s = ins_frame_samples_open(&fs, d, TRAIN_SAMPLE_SEED, (size_t)frame_points, progress))) rc = cli_status_error("train", s);
    if (!rc) ins_frame_samples_on_open_mesh(fs, warn_open_frame, NULL);
    if (!rc && (s = ins_frame_samples_prepare(fs, fl, fl ? nf : 0))) rc = cli_status_error("train", s);
    ins_train_report rep = {0};
    if (!rc) {
        ins_train_opts o = {.out = out,
                            .steps = steps > 0 ? steps : default_steps(p),
                            .seed = (uint64_t)seed,
                            .frames = fl,
                            .n_frames = nf,
                            .checkpoint_every = (int)every,
                            .progress = progress,
                            .time_limit = time_limit,
                            .eval = ed ? eval_model : NULL,
                            .eval_ctx = &ec,
                            .eval_every = (int)eval_every};
        if (ins_model_step(m) > o.steps)
            rc = cli_usage_error("train", "%s is already at step %ld, past --steps %ld", out, ins_model_step(m), o.steps);
        else if ((s = ins_train_run(m, d, ins_frame_samples_get, fs, &o, &rep)))
            rc = cli_status_error("train", s);
    }
    if (!rc && json && comm->rank == 0) {
        /* no step run (a checkpoint already at --steps): no loss to report */
        int n_skin;
        ins_model_skin_joints(m, &n_skin);
        json_t *o = json_pack("{sssIsIsosfsfsfsIsI}", "model", out, "step", (json_int_t)ins_model_step(m), "steps_run",
                              (json_int_t)rep.steps_done, "loss",
                              isfinite(rep.last_loss) ? json_real(rep.last_loss) : json_null(), "seconds",
                              rep.seconds, "train_seconds", rep.train_seconds, "no_root_fraction",
                              rep.no_root_fraction, "ranks", (json_int_t)comm->size, "skin_joints",
                              (json_int_t)n_skin);
        char *t = json_dumps(o, JSON_PRESERVE_ORDER);
        puts(t);
        free(t);
        json_decref(o);
    } else if (!rc && progress) {
        fprintf(stderr, "ins train: %s at step %ld, loss %.4f (%.1f s)\n", out, ins_model_step(m), rep.last_loss, rep.seconds);
    }
    ins_frame_samples_free(fs);
    ins_model_free(m);
    free(fl);
    free(ec.frames);
    ins_dataset_free(ed);
    ins_dataset_free(d);
    return rc;
}
