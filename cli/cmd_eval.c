/* ins eval --model MODEL.safetensors --data DIR [--frames LIST] [--points N] [--json] */
#include "cli.h"

#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "frame_samples.h"
#include "ins_io.h"
#include "ins_sample.h"
#include "ins_train.h"

/* Fresh points: another seed than training's, so evaluation never reuses training points. */
#define EVAL_SAMPLE_SEED 2
/* Vertices followed for the correspondence error (a subsample keeps it quick). */
#define CORR_VERTICES 2000

static const char *help =
    "usage: ins eval --model MODEL.safetensors --data DIR [--frames LIST] [--points N] [--json]\n"
    "Measure a trained model on dataset frames with freshly drawn points (SPEC 5):\n"
    "IoU over the uniform points (iou_bbox) and over the near-surface points (iou_surface),\n"
    "the fraction of points whose root finding found no valid root, and, where the dataset\n"
    "is in correspondence, the mean distance between where the model puts frame 0's surface\n"
    "points in each frame and where they are (corr_error, dataset units).\n"
    "  --frames LIST   e.g. 0-7,12 (default: all)\n"
    "  --points N      points per frame (default 200000)\n"
    "  --json          one JSON object on standard output\n";

static ins_status pose_of(ins_pose *pose, const ins_model *m, const ins_dataset *d, int frame)
{
    ins_real b[INS_MAX_BONES * 12];
    const float *src = ins_dataset_bones(d, frame);
    for (int i = 0; i < 12 * ins_dataset_num_bones(d); i++) b[i] = src[i];
    return ins_pose_prepare(pose, m, b);
}

/* Canonical points of frame 0's vertices (best valid candidate), then reposed into each frame. */
ins_status cli_eval_corr_error(double *err, const ins_model *m, const ins_dataset *d, const int *fl, int nf)
{
    char path[4096];
    ins_io_mesh ref = {0}, cur = {0};
    ins_dataset_frame_path(d, 0, path, sizeof path);
    if (ins_io_mesh_read(path, &ref)) return ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    int n = ref.num_vertices < CORR_VERTICES ? (int)ref.num_vertices : CORR_VERTICES, K = ins_model_config(m)->n_bones;
    size_t stride = ref.num_vertices / n;
    ins_real *xd = malloc(sizeof(ins_real) * 3 * n), *xc = malloc(sizeof(ins_real) * 3 * n);
    ins_real *cxc = malloc(sizeof(ins_real) * 3 * n * K), *cl = malloc(sizeof(ins_real) * n * K);
    ins_real *moved = malloc(sizeof(ins_real) * 3 * n);
    unsigned char *valid = malloc((size_t)n * K), *ok = malloc(n);
    ins_status s = xd && xc && cxc && cl && moved && valid && ok ? INS_OK : ins_fail(INS_ERR_NOMEM, "out of memory");
    for (int i = 0; !s && i < n; i++)
        for (int a = 0; a < 3; a++) xd[3 * i + a] = ref.positions[3 * (i * stride) + a];
    ins_pose pose;
    if (!s && !(s = pose_of(&pose, m, d, 0))) {
        ins_query_out o = {.cand_xc = cxc, .cand_logit = cl, .cand_valid = valid};
        s = ins_query(m, &pose, xd, n, NULL, &o, NULL);
        ins_pose_free(&pose);
    }
    for (int i = 0; !s && i < n; i++) {
        int best = -1;
        for (int k = 0; k < K; k++)
            if (valid[i * K + k] && (best < 0 || cl[i * K + k] > cl[i * K + best])) best = k;
        ok[i] = best >= 0;
        for (int a = 0; a < 3; a++) xc[3 * i + a] = best >= 0 ? cxc[3 * (i * K + best) + a] : 0;
    }
    double sum = 0;
    long count = 0;
    for (int f = 0; !s && f < nf; f++) {
        ins_dataset_frame_path(d, fl[f], path, sizeof path);
        if (ins_io_mesh_read(path, &cur)) {
            s = ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
            break;
        }
        if (cur.num_vertices != ref.num_vertices) {
            s = ins_fail(INS_ERR_MISMATCH, "%s has %zu vertices, frame 0 %zu: not in correspondence", path,
                         cur.num_vertices, ref.num_vertices);
        } else if (!(s = pose_of(&pose, m, d, fl[f]))) {
            s = ins_repose(m, &pose, xc, n, moved);
            ins_pose_free(&pose);
            for (int i = 0; !s && i < n; i++) {
                if (!ok[i]) continue;
                double e = 0;
                for (int a = 0; a < 3; a++) {
                    double dlt = moved[3 * i + a] - cur.positions[3 * (i * stride) + a];
                    e += dlt * dlt;
                }
                sum += sqrt(e);
                count++;
            }
        }
        ins_io_mesh_free(&cur);
    }
    *err = count ? sum / count : NAN;
    ins_io_mesh_free(&ref);
    free(xd), free(xc), free(cxc), free(cl), free(moved), free(valid), free(ok);
    return s;
}

ins_status cli_model_inside(void *ctx, int frame, const float *points, size_t n, unsigned char *inside,
                            long *no_root)
{
    const cli_model_inside_ctx *c = ctx;
    ins_pose pose;
    ins_status s = pose_of(&pose, c->model, c->data, frame);
    if (s) return s;
    ins_real *x = malloc(sizeof(ins_real) * 3 * n), *logit = malloc(sizeof(ins_real) * n);
    for (size_t i = 0; x && i < 3 * n; i++) x[i] = points[i];
    ins_query_stats st = {0};
    ins_query_out o = {.logit = logit};
    if (!x || !logit) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    if (!s) s = ins_query(c->model, &pose, x, (int)n, NULL, &o, &st);
    for (size_t i = 0; !s && i < n; i++) inside[i] = logit[i] > 0;
    *no_root = st.no_root;
    free(x), free(logit);
    ins_pose_free(&pose);
    return s;
}

ins_status cli_eval_iou(cli_iou *out, const ins_dataset *d, const int *fl, int nf, size_t points, int progress,
                        cli_inside_fn inside_fn, void *ctx)
{
    ins_frame_samples *fs = NULL;
    ins_status s = ins_frame_samples_open(&fs, d, EVAL_SAMPLE_SEED, points, progress);
    double inter[2] = {0}, uni[2] = {0};
    long no_root = 0, total = 0;
    for (int f = 0; !s && f < nf; f++) {
        const float *P;
        const unsigned char *L, *kinds;
        size_t n;
        if ((s = ins_frame_samples_set(fs, fl[f], &P, &L, &kinds, &n))) break;
        unsigned char *h = malloc(n ? n : 1);
        long nr = 0;
        if (!h) s = ins_fail(INS_ERR_NOMEM, "out of memory");
        if (!s) s = inside_fn(ctx, fl[f], P, n, h, &nr);
        for (size_t i = 0; !s && i < n; i++) {
            int k = kinds[i] == INS_SAMPLE_KIND_UNIFORM ? 0 : 1, g = L[i] != 0;
            inter[k] += g && h[i];
            uni[k] += g || h[i];
        }
        free(h);
        no_root += nr;
        total += (long)n;
        if (progress && !s) fprintf(stderr, "\r  evaluated frame %d (%d of %d)", fl[f], f + 1, nf);
    }
    if (progress && !s) fputc('\n', stderr);
    ins_frame_samples_free(fs);
    out->iou_bbox = uni[0] > 0 ? inter[0] / uni[0] : 1;
    out->iou_surface = uni[1] > 0 ? inter[1] / uni[1] : 1;
    out->no_root_fraction = total ? (double)no_root / total : 0;
    return s;
}

int cmd_eval(int argc, char **argv)
{
    static const struct option opts[] = {{"model", required_argument, 0, 'm'},
                                         {"data", required_argument, 0, 'd'},
                                         {"frames", required_argument, 0, 'f'},
                                         {"points", required_argument, 0, 'n'},
                                         {"json", no_argument, 0, 'j'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *model = NULL, *data = NULL, *frames = NULL;
    long points = 200000;
    int json = 0, c;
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
    if (!rc && frames && (s = ins_frames_parse(frames, ins_dataset_num_frames(d), &fl, &nf))) rc = cli_status_error("eval", s);
    if (!rc && !frames) {
        nf = ins_dataset_num_frames(d);
        fl = malloc(sizeof(int) * nf);
        for (int f = 0; fl && f < nf; f++) fl[f] = f;
    }
    int progress = isatty(2);
    cli_iou iou = {0};
    cli_model_inside_ctx mctx = {m, d};
    if (!rc && (s = cli_eval_iou(&iou, d, fl, nf, (size_t)points, progress, cli_model_inside, &mctx))) rc = cli_status_error("eval", s);
    double corr = NAN;
    int has_corr = ins_dataset_has_correspondence(d);
    if (!rc && has_corr && (s = cli_eval_corr_error(&corr, m, d, fl, nf))) rc = cli_status_error("eval", s);
    if (!rc) {
        double iou_bbox = iou.iou_bbox, iou_surf = iou.iou_surface, nr = iou.no_root_fraction;
        if (json) {
            json_t *fr = json_array();
            for (int f = 0; f < nf; f++) json_array_append_new(fr, json_integer(fl[f]));
            json_t *o = json_pack("{sosfsfsf}", "frames", fr, "iou_bbox", iou_bbox, "iou_surface", iou_surf,
                                  "no_root_fraction", nr);
            if (has_corr) json_object_set_new(o, "corr_error", json_real(corr));
            char *t = json_dumps(o, JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(6));
            puts(t);
            free(t);
            json_decref(o);
        } else {
            printf("frames %d  iou_bbox %.4f  iou_surface %.4f  no_root %.4f", nf, iou_bbox, iou_surf, nr);
            if (has_corr) printf("  corr_error %.5f", corr);
            printf("\n");
        }
    }
    free(fl);
    ins_dataset_free(d);
    ins_model_free(m);
    return rc;
}
