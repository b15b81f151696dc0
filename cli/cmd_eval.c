/* ins eval --model MODEL.safetensors --data DIR [--frames LIST] [--points N] [--res R] [--json]
 * Options and printing only: the measures are metrics/'s (ins_metrics_eval_model). */
#include "cli.h"

#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "ins_metrics.h"
#include "ins_train.h"

/* Marching-cubes cells of the meshes the correspondence error is measured on. */
#define EVAL_DEFAULT_RES 64

static const char *help =
    "usage: ins eval --model MODEL.safetensors --data DIR [--frames LIST] [--points N] [--res R] [--json]\n"
    "Measure a trained model on dataset frames with freshly drawn points (SPEC 5): IoU per\n"
    "frame over the uniform points (iou_bbox) and over the near-surface points (iou_surface),\n"
    "then the mean over frames, and where it is lost (false_inside, false_outside: shares of\n"
    "the union predicted inside but outside, and the reverse; iou = 1 - the two); the fraction\n"
    "of points whose root finding found no valid root;\n"
    "where the dataset is in correspondence, corr_error (dataset units): for frame 0's followed\n"
    "surface points, the distance between where the model's surface in each frame puts them\n"
    "and where they are (metrics/README.md; null with corr_error_reason when it cannot be\n"
    "measured, corr_unplaced counts the (vertex, frame) pairs that could not be placed); and,\n"
    "where the dataset has rest skin weights, skin_agreement (fraction of rest vertices whose\n"
    "dominant bone the model's weights get right).\n"
    "  --frames LIST   e.g. 0-7,12 (default: all)\n"
    "  --points N      points per frame (default 200000)\n"
    "  --res R         marching-cubes cells of the model's meshes for corr_error (default 64;\n"
    "                  0: no corr_error)\n"
    "  --progress      progress on standard error even when it is not a terminal\n"
    "  --json          one JSON object on standard output, with per-frame arrays in per_frame\n";

static json_t *num(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}

static json_t *num_array(const double *v, int n)
{
    json_t *a = json_array();
    for (int i = 0; i < n; i++) json_array_append_new(a, num(v[i]));
    return a;
}

static void print_json(const ins_metrics_eval_result *r, double skin)
{
    json_t *fr = json_array(), *unplaced = json_array();
    for (int f = 0; f < r->n_frames; f++) {
        json_array_append_new(fr, json_integer(r->frames[f]));
        json_array_append_new(unplaced, json_integer(r->corr_unplaced[f]));
    }
    json_t *o = json_pack("{sosfsfsf}", "frames", fr, "iou_bbox", r->mean_iou_bbox, "iou_surface", r->mean_iou_surface,
                          "no_root_fraction", r->mean_no_root_fraction);
    /* where the IoU is lost: iou = 1 - false_inside - false_outside, per point set */
    json_object_set_new(o, "false_inside", json_pack("{sfsf}", "bbox", r->mean_misses[0], "surface", r->mean_misses[2]));
    json_object_set_new(o, "false_outside", json_pack("{sfsf}", "bbox", r->mean_misses[1], "surface", r->mean_misses[3]));
    json_object_set_new(o, "corr_error", num(r->mean_corr_error));
    if (!isfinite(r->mean_corr_error))
        json_object_set_new(o, "corr_error_reason", json_string(r->corr_missing ? r->corr_missing : "not measured"));
    json_object_set_new(o, "corr_unplaced", json_integer(r->total_corr_unplaced));
    json_object_set_new(o, "corr_pairs", json_integer(r->total_corr_placed + r->total_corr_unplaced));
    if (isfinite(skin)) json_object_set_new(o, "skin_agreement", json_real(skin));
    json_t *pf = json_object();
    json_object_set_new(pf, "iou_bbox", num_array(r->iou_bbox, r->n_frames));
    json_object_set_new(pf, "iou_surface", num_array(r->iou_surface, r->n_frames));
    json_object_set_new(pf, "no_root_fraction", num_array(r->no_root_fraction, r->n_frames));
    json_object_set_new(pf, "corr_error", num_array(r->corr_error, r->n_frames));
    json_object_set_new(pf, "corr_unplaced", unplaced);
    json_object_set_new(pf, "vertices", num_array(r->vertices, r->n_frames)); /* null: no meshes */
    json_object_set_new(o, "empty_frames", json_integer((json_int_t)r->empty_frames));
    json_object_set_new(o, "per_frame", pf);
    char *t = json_dumps(o, JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(6));
    puts(t);
    free(t);
    json_decref(o);
}

static void print_text(const ins_metrics_eval_result *r, double skin)
{
    printf("frames %d  iou_bbox %.4f  iou_surface %.4f  no_root %.4f", r->n_frames, r->mean_iou_bbox,
           r->mean_iou_surface, r->mean_no_root_fraction);
    if (isfinite(r->mean_corr_error)) printf("  corr_error %.5f", r->mean_corr_error);
    else printf("  corr_error n/a (%s)", r->corr_missing ? r->corr_missing : "not measured");
    if (r->total_corr_unplaced) printf("  corr_unplaced %ld of %ld", r->total_corr_unplaced, r->total_corr_placed + r->total_corr_unplaced);
    if (isfinite(skin)) printf("  skin_agreement %.4f", skin);
    printf("\n");
}

int cmd_eval(int argc, char **argv)
{
    static const struct option opts[] = {{"model", required_argument, 0, 'm'},
                                         {"data", required_argument, 0, 'd'},
                                         {"frames", required_argument, 0, 'f'},
                                         {"points", required_argument, 0, 'n'},
                                         {"res", required_argument, 0, 'r'},
                                         {"json", no_argument, 0, 'j'},
                                         {"progress", no_argument, 0, 'P'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *model = NULL, *data = NULL, *frames = NULL;
    long points = 200000, res = EVAL_DEFAULT_RES;
    int json = 0, c;
    int force_progress = 0;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'm': model = optarg; break;
        case 'd': data = optarg; break;
        case 'f': frames = optarg; break;
        case 'j': json = 1; break;
        case 'n':
            if (!cli_parse_int(optarg, 2, 100000000, &points)) return cli_usage_error("eval", "--points must be an integer of at least 2");
            break;
        case 'r':
            if (!cli_parse_int(optarg, 0, 2048, &res) || (res && res < 8))
                return cli_usage_error("eval", "--res must be 0 or an integer from 8 to 2048");
            break;
        case 'P': force_progress = 1; break;
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        default: return cli_usage_error("eval", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("eval", "unexpected argument '%s'", argv[optind]);
    if (!model || !data) return cli_usage_error("eval", "--model and --data are required");
    ins_model *m;
    ins_dataset *d;
    ins_status s;
    if ((s = ins_checkpoint_load(&m, model))) return cli_status_error("eval", s);
    if ((s = ins_dataset_open(&d, data))) {
        ins_model_free(m);
        return cli_status_error("eval", s);
    }
    int rc = 0, *fl = NULL, nf = 0;
    if (ins_model_config(m)->n_bones != ins_dataset_num_bones(d))
        rc = cli_usage_error("eval", "%s has %d bones, the dataset %d", model, ins_model_config(m)->n_bones, ins_dataset_num_bones(d));
    if (!rc && (s = cli_frame_list(d, frames, &fl, &nf))) rc = cli_status_error("eval", s);
    ins_metrics_eval_result r = {0};
    ins_metrics_eval_opts eo = {.points = (size_t)points, .progress = force_progress || isatty(2)};
    if (!rc && (s = ins_metrics_eval_model(&r, m, d, fl, nf, (int)res, &eo))) rc = cli_status_error("eval", s);
    if (!rc) cli_warn_open_frames("eval", d, r.open_frames, r.first_open_frame, &r.first_open);
    double skin = NAN;
    if (!rc && (s = ins_metrics_model_skin_agreement(&skin, m, d))) rc = cli_status_error("eval", s);
    if (!rc && json) print_json(&r, skin);
    else if (!rc) print_text(&r, skin);
    ins_metrics_eval_result_free(&r);
    free(fl);
    ins_dataset_free(d);
    ins_model_free(m);
    return rc;
}
