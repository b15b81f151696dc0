/* ins compare --data DIR --models NAME=MODEL[,NAME=MODEL...] [--frames LIST] --res R --out DIR
 *             [--points N] [--no-player] [--json]
 * Methods side by side on the same dataset frames. Options, the contact sheet and the
 * report files only: every measure is metrics/'s (ins_metrics_eval, as ins eval's). */
#include "cli.h"
#include "compare_report_html.h"

#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "ins_baseline.h"
#include "ins_draw.h"
#include "ins_io.h"
#include "ins_metrics.h"
#include "ins_texprop.h"
#include "ins_train.h"

#define MAX_METHODS 16
#define SHEET_COLUMNS 4
#define SHEET_CELL 200
#define SHEET_LEFT 120
#define SHEET_TOP 28
#define CHART_W 640
#define CHART_H 400

static const char *help =
    "usage: ins compare --data DIR --models NAME=MODEL[,NAME=MODEL...] [--frames LIST] --res R\n"
    "                   --out DIR [--points N] [--no-player] [--progress] [--json]\n"
    "Compare methods on the same dataset frames (docs/DESIGN.md, \"ins compare\"):\n"
    "  MODEL        a checkpoint: variants snarf and snarf-nc are run as the SNARF-style\n"
    "               per-frame baseline (each frame meshed in deformed space, as\n"
    "               ins snarf-extract); every other variant as INS (the canonical mesh\n"
    "               extracted once at --res, then reposed per frame). The word lbs instead of\n"
    "               a path: the dataset's rest mesh skinned by LBS with its rest skin weights.\n"
    "  --frames LIST  e.g. 0-7,12 (default: all frames)\n"
    "  --res R        marching-cubes cells along the longest side (8..2048)\n"
    "  --points N     evaluation points per frame for the IoUs (default 200000)\n"
    "  --out DIR      report.md, report.json, one bar chart PNG per measure,\n"
    "                 contact_sheet.png and report.html (the tables, the charts and a\n"
    "                 three.js player of the ground truth and each method side by side\n"
    "                 over the frames: player/ and three/ beside it; open it through a\n"
    "                 local web server); built beside DIR and renamed at the end\n"
    "  --no-player    report.html without the player: saves three.js (about 1.9 MB) and\n"
    "                 a Draco mesh per frame and column (about 7 bytes per vertex;\n"
    "                 report.json's player_bytes says what it took). three.js comes from\n"
    "                 $INS_THREE_DIR when set, else tools/viewer/node_modules/three; without\n"
    "                 it the player is left out, with a warning\n"
    "Measures per method (metrics/README.md), as ins eval's: iou_bbox, iou_surface (per\n"
    "frame, then the mean over frames), corr_error (frame 0's followed surface points: where\n"
    "the method's surface in each frame puts them against where they are, dataset units;\n"
    "pairs it cannot place are counted in corr_unplaced), jitter (how far the canonical\n"
    "coordinate a method shows under a fixed material point moves from one listed frame to\n"
    "the next, canonical units), seconds_per_frame (producing one frame's mesh: INS reposes,\n"
    "the baseline extracts; INS's one extraction is reported apart as extract_seconds),\n"
    "vertices_per_frame; skin_agreement for models where the dataset has skin weights.\n"
    "A dataset of scans (no skin weights, not in correspondence) is fine: corr_error and\n"
    "jitter are then null, with the reason in corr_error_reason; only lbs needs the weights.\n"
    "  --json         report.json's object on standard output\n"
    "Under `mpirun -np N` (a build with MPI) the listed frames are split over the N ranks\n"
    "(the i-th on rank i mod N, for every method; INS's canonical mesh is extracted once, by\n"
    "rank 0, and sent to the others); rank 0 writes the folder, the same files as one process\n"
    "but for the measured times (docs/SCALING.md).\n";

static const char *const kind_names[] = {"INS: canonical mesh once, reposed per frame",
                                         "SNARF-style: per-frame extraction in deformed space",
                                         "LBS of the dataset's rest mesh with its skin weights"};

typedef struct {
    char name[64];
    char path[4096];
    ins_model *m;               /* NULL for lbs */
    ins_metrics_method *mm;
    ins_metrics_method_info info;
    ins_metrics_eval_result r;
    double skin;                /* skin agreement, NaN where not measured */
} method;

typedef struct {
    ins_dataset *d;
    int *fl, nf;
    float clo[3], chi[3];           /* canonical box, for colours by position */
    ins_baseline_texture *tex;      /* colour source, or NULL */
    const float *rest;              /* the rest mesh's vertices [nrest, 3] */
    size_t nrest;
    compare_player *player;         /* report.html's player, or NULL (--no-player) */
} compare_ctx;

/* ---- the contact sheet --------------------------------------------------------------- */

typedef struct {
    ins_io_image8 image;
    int cols, rows;
    int frames[SHEET_COLUMNS];
    ins_draw_camera cams[SHEET_COLUMNS];
} sheet;

static const uint8_t ink[3] = {30, 30, 30};

static int sheet_column(const sheet *sh, int frame)
{
    for (int c = 0; c < sh->cols; c++)
        if (sh->frames[c] == frame) return c;
    return -1;
}

/* Draws a mesh with per-vertex colours into cell (row, col). */
static ins_status sheet_draw(sheet *sh, int row, int col, const float *pos, const float *colors, size_t V,
                             const uint32_t *faces, size_t F)
{
    ins_io_image8 cell = {malloc(SHEET_CELL * SHEET_CELL * 3), SHEET_CELL, SHEET_CELL, 3};
    float *depth = malloc(sizeof(float) * SHEET_CELL * SHEET_CELL);
    if (!cell.pixels || !depth) {
        free(cell.pixels), free(depth);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    memset(cell.pixels, 255, SHEET_CELL * SHEET_CELL * 3);
    ins_draw_depth_clear(depth, SHEET_CELL, SHEET_CELL);
    ins_draw_mesh dm = {.positions = pos, .colors = colors, .faces = faces, .num_vertices = V, .num_faces = F};
    ins_draw_mesh_render(&cell, depth, &sh->cams[col], &dm, NULL);
    int x0 = SHEET_LEFT + col * SHEET_CELL, y0 = SHEET_TOP + row * SHEET_CELL;
    for (int y = 0; y < SHEET_CELL; y++)
        memcpy(sh->image.pixels + ((size_t)(y0 + y) * sh->image.width + x0) * 3, cell.pixels + (size_t)y * SHEET_CELL * 3,
               SHEET_CELL * 3);
    free(cell.pixels), free(depth);
    return INS_OK;
}

static void colors_of(const compare_ctx *cc, const float *canonical, size_t n, float *colors)
{
    if (cc->tex) ins_baseline_texture_colors(cc->tex, canonical, n, colors);
    else ins_baseline_position_colors(canonical, n, cc->clo, cc->chi, colors);
}

/* Lays out the sheet: up to SHEET_COLUMNS frames spread over the list, one row per method
 * after the ground truth's. */
static ins_status sheet_init(sheet *sh, const compare_ctx *cc, const method *ms, int nm)
{
    sh->cols = cc->nf < SHEET_COLUMNS ? cc->nf : SHEET_COLUMNS;
    sh->rows = nm + 1;
    for (int k = 0; k < sh->cols; k++) sh->frames[k] = cc->fl[sh->cols > 1 ? (long)k * (cc->nf - 1) / (sh->cols - 1) : 0];
    sh->image = (ins_io_image8){malloc((size_t)(SHEET_LEFT + sh->cols * SHEET_CELL) * (SHEET_TOP + sh->rows * SHEET_CELL) * 3),
                                SHEET_LEFT + sh->cols * SHEET_CELL, SHEET_TOP + sh->rows * SHEET_CELL, 3};
    if (!sh->image.pixels) return ins_fail(INS_ERR_NOMEM, "out of memory");
    static const uint8_t white[3] = {255, 255, 255};
    ins_draw_fill_rect(&sh->image, 0, 0, sh->image.width, sh->image.height, white);
    const ins_draw_label_style row_style = {.size = 15}, col_style = {.size = 15, .align = INS_DRAW_ALIGN_CENTER};
    for (int r = 0; r < sh->rows; r++) {
        char fitted[160];
        ins_draw_label_fit(fitted, sizeof fitted, &row_style, r ? ms[r - 1].name : "ground truth", SHEET_LEFT - 12);
        ins_draw_label(&sh->image, 6, SHEET_TOP + r * SHEET_CELL + (SHEET_CELL - ins_draw_label_height(&row_style)) / 2,
                       &row_style, ink, fitted);
    }
    for (int k = 0; k < sh->cols; k++) {
        char t[32];
        snprintf(t, sizeof t, "frame %d", sh->frames[k]);
        ins_draw_label(&sh->image, SHEET_LEFT + k * SHEET_CELL + SHEET_CELL / 2.0,
                       (SHEET_TOP - ins_draw_label_height(&col_style)) / 2, &col_style, ink, t);
    }
    return INS_OK;
}

/* A dataset frame's mesh, *colors [V, 3] (malloc'd) by the rest vertex where the frame is in
 * correspondence with the rest mesh, else by position. */
static ins_status ground_truth_read(const compare_ctx *cc, int frame, ins_io_mesh *gt, float **colors)
{
    char path[4200];
    ins_dataset_frame_path(cc->d, frame, path, sizeof path);
    if (ins_io_mesh_read(path, gt)) return ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    *colors = malloc(sizeof(float) * 3 * (gt->num_vertices ? gt->num_vertices : 1));
    if (!*colors) {
        ins_io_mesh_free(gt);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    colors_of(cc, gt->num_vertices == cc->nrest ? cc->rest : gt->positions, gt->num_vertices, *colors);
    return INS_OK;
}

/* The ground-truth row, which also frames each column's camera on the true body. */
static ins_status sheet_ground_truth(sheet *sh, const compare_ctx *cc)
{
    ins_status s = INS_OK;
    for (int col = 0; !s && col < sh->cols; col++) {
        ins_io_mesh gt = {0};
        float *colors = NULL;
        if ((s = ground_truth_read(cc, sh->frames[col], &gt, &colors))) return s;
        float lo[3], hi[3];
        for (int a = 0; a < 3; a++) lo[a] = hi[a] = gt.positions[a];
        for (size_t i = 1; i < gt.num_vertices; i++)
            for (int a = 0; a < 3; a++) lo[a] = fminf(lo[a], gt.positions[3 * i + a]), hi[a] = fmaxf(hi[a], gt.positions[3 * i + a]);
        const float from[3] = {0.35f, 0.15f, 1.0f};
        ins_draw_camera_frame_box(&sh->cams[col], lo, hi, from, SHEET_CELL, SHEET_CELL, 0.95f);
        s = sheet_draw(sh, 0, col, gt.positions, colors, gt.num_vertices, gt.faces, gt.num_faces);
        free(colors);
        ins_io_mesh_free(&gt);
    }
    return s;
}

/* An ins_metrics_frame_fn: a method's mesh of a sheet frame into its row. */
typedef struct {
    sheet *sh;
    const compare_ctx *cc;
    int row;
} sheet_row;

/* report.html's player: method row - 1's mesh of this frame (`colors`, as the sheet's) into
 * its file and, with the first method's, the ground truth's, so whoever computes a frame
 * writes its files. */
static ins_status player_frame(const compare_ctx *cc, int row, int frame, const ins_metrics_frame_mesh *fm,
                               const float *colors)
{
    ins_status s = INS_OK;
    if (row == 1) {
        ins_io_mesh gt = {0};
        float *gt_colors = NULL;
        if (!(s = ground_truth_read(cc, frame, &gt, &gt_colors)))
            s = compare_player_frame(cc->player, 0, frame, gt.positions, gt_colors, gt.num_vertices, gt.faces,
                                     gt.num_faces);
        ins_io_mesh_free(&gt);
        free(gt_colors);
    }
    if (s || fm->num_faces == 0) return s; /* no surface: no file, an empty viewport */
    return compare_player_frame(cc->player, row, frame, fm->posed, colors, fm->num_vertices, fm->faces, fm->num_faces);
}

static ins_status sheet_method_frame(void *ctx, int frame, const ins_metrics_frame_mesh *fm)
{
    sheet_row *sr = ctx;
    int col = sheet_column(sr->sh, frame);
    if (!sr->cc->player && (col < 0 || fm->num_faces == 0)) return INS_OK;
    float *colors = malloc(sizeof(float) * 3 * (fm->num_vertices ? fm->num_vertices : 1));
    if (!colors) return ins_fail(INS_ERR_NOMEM, "out of memory");
    colors_of(sr->cc, fm->canonical, fm->num_vertices, colors);
    ins_status s = sr->cc->player ? player_frame(sr->cc, sr->row, frame, fm, colors) : INS_OK;
    if (!s && col >= 0 && fm->num_faces)
        s = sheet_draw(sr->sh, sr->row, col, fm->posed, colors, fm->num_vertices, fm->faces, fm->num_faces);
    free(colors);
    return s;
}

/* Several ranks: each drew its own frames' cells of a row; rank 0 gets the others' (the
 * same pixels one process draws: the same meshes, cameras and colours). A collective. */
static void sheet_gather_row(sheet *sh, const compare_ctx *cc, int row, unsigned char *cell)
{
    const ins_comm *c = ins_get_comm();
    const size_t line = SHEET_CELL * 3;
    for (int col = 0; col < sh->cols; col++) {
        int at = 0; /* the frame's place in the list decides its rank */
        while (cc->fl[at] != sh->frames[col]) at++;
        int owner = at % c->size;
        if (owner == 0) continue;
        unsigned char *corner = sh->image.pixels + ((size_t)(SHEET_TOP + row * SHEET_CELL) * sh->image.width +
                                                    SHEET_LEFT + (size_t)col * SHEET_CELL) * 3;
        for (int y = 0; c->rank == owner && y < SHEET_CELL; y++)
            memcpy(cell + y * line, corner + (size_t)y * sh->image.width * 3, line);
        ins_comm_from(owner, cell, line * SHEET_CELL);
        for (int y = 0; c->rank == 0 && y < SHEET_CELL; y++)
            memcpy(corner + (size_t)y * sh->image.width * 3, cell + y * line, line);
    }
}

/* ---- outputs ----------------------------------------------------------------------------- */

static json_t *num(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}

typedef struct {
    const char *key, *title, *unit, *fmt;
} measure;
static const measure measures[] = {
    {"iou_bbox", "IoU over the box (higher is better)", "IoU", "%.3f"},
    {"iou_surface", "IoU near the surface (higher is better)", "IoU", "%.3f"},
    {"corr_error", "Correspondence error (lower is better)", "dataset units", "%.4f"},
    {"jitter", "Texture jitter (lower is better)", "canonical units per frame", "%.4f"},
    {"seconds_per_frame", "Seconds per frame (lower is better)", "s", "%.3g"},
    {"vertices_per_frame", "Vertices per frame", "vertices", "%.0f"},
};
#define N_MEASURES ((int)(sizeof measures / sizeof measures[0]))

static double measure_value(const method *me, int k)
{
    switch (k) {
    case 0: return me->r.mean_iou_bbox;
    case 1: return me->r.mean_iou_surface;
    case 2: return me->r.mean_corr_error;
    case 3: return me->r.mean_jitter;
    case 4: return me->r.mean_seconds;
    default: return me->r.mean_vertices;
    }
}

static ins_status write_text(const char *path, const char *text)
{
    if (ins_io_atomic_write(path, text, strlen(text))) return ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    return INS_OK;
}

static ins_status write_report(const ins_baseline_folder *folder, method *ms, int nm, const compare_ctx *cc,
                               const char *data, int res, json_t **json_out)
{
    char path[4200];
    json_t *root = json_object(), *methods = json_object(), *ext = json_object(), *frames = json_array();
    json_t *empty = json_object(), *unplaced = json_object(), *skin = json_object(), *why = json_object();
    for (int f = 0; f < cc->nf; f++) json_array_append_new(frames, json_integer(cc->fl[f]));
    for (int i = 0; i < nm; i++) {
        json_t *o = json_object();
        for (int k = 0; k < N_MEASURES; k++) json_object_set_new(o, measures[k].key, num(measure_value(&ms[i], k)));
        json_object_set_new(methods, ms[i].name, o);
        if (ms[i].info.kind == INS_METRICS_METHOD_PER_FRAME)
            json_object_set_new(empty, ms[i].name, json_integer((json_int_t)ms[i].r.empty_frames));
        if (ms[i].info.kind == INS_METRICS_METHOD_INS) json_object_set_new(ext, ms[i].name, num(ms[i].info.extract_seconds));
        json_object_set_new(unplaced, ms[i].name, json_integer(ms[i].r.total_corr_unplaced));
        if (isfinite(ms[i].skin)) json_object_set_new(skin, ms[i].name, json_real(ms[i].skin));
        if (!isfinite(ms[i].r.mean_corr_error))
            json_object_set_new(why, ms[i].name, json_string(ms[i].r.corr_missing ? ms[i].r.corr_missing : "not measured"));
    }
    json_object_set_new(root, "methods", methods);
    json_object_set_new(root, "frames", frames);
    json_object_set_new(root, "extract_seconds", ext);
    json_object_set_new(root, "empty_frames", empty); /* per-frame methods: frames with no surface */
    /* (vertex, frame) pairs of corr_error that could not be placed, out of corr_pairs */
    json_object_set_new(root, "corr_unplaced", unplaced);
    json_object_set_new(root, "corr_pairs", json_integer((json_int_t)ms[0].r.corr_vertices * cc->nf));
    json_object_set_new(root, "skin_agreement", skin);
    json_object_set_new(root, "corr_error_reason", why); /* why a method's corr_error is null */
    /* report.html's player: its meshes and three.js on disk (0 with --no-player) */
    uint64_t player_bytes = 0;
    ins_status s = cc->player ? compare_player_finish(cc->player, ins_texprop_viewer_three_dir(), &player_bytes) : INS_OK;
    json_object_set_new(root, "player_bytes", json_integer((json_int_t)player_bytes));
    char *text = json_dumps(root, JSON_PRESERVE_ORDER | JSON_INDENT(2) | JSON_REAL_PRECISION(6));
    if (!s && !text) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    if (!s && !ins_baseline_folder_file(folder, "report.json", path, sizeof path)) s = ins_fail(INS_ERR_INVALID, "--out path is too long");
    if (!s) {
        size_t n = strlen(text);
        char *t2 = malloc(n + 2);
        if (!t2) s = ins_fail(INS_ERR_NOMEM, "out of memory");
        else {
            memcpy(t2, text, n);
            t2[n] = '\n', t2[n + 1] = '\0';
            s = write_text(path, t2);
            free(t2);
        }
    }
    free(text);

    /* report.md */
    size_t cap = 16384 + 512 * (size_t)nm * N_MEASURES;
    char *md = malloc(cap);
    if (!s && !md) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    if (!s) {
        size_t k = 0;
#define MD(...) (k += (size_t)snprintf(md + k, k < cap ? cap - k : 0, __VA_ARGS__))
        MD("# Comparison on %s\n\n%d frames (", data, cc->nf);
        for (int f = 0; f < cc->nf && f < 20; f++) MD("%s%d", f ? ", " : "", cc->fl[f]);
        MD("%s), marching cubes at %d cells along the longest side.\n\n", cc->nf > 20 ? ", ..." : "", res);
        MD("| method | kind |");
        for (int j = 0; j < N_MEASURES; j++) MD(" %s |", measures[j].key);
        MD("\n|---|---|");
        for (int j = 0; j < N_MEASURES; j++) MD("---|");
        MD("\n");
        for (int i = 0; i < nm; i++) {
            MD("| %s | %s |", ms[i].name, ms[i].info.kind == INS_METRICS_METHOD_INS ? "INS" : ms[i].info.kind == INS_METRICS_METHOD_PER_FRAME ? "per-frame" : "LBS");
            for (int j = 0; j < N_MEASURES; j++) {
                double v = measure_value(&ms[i], j);
                char b[64];
                if (isfinite(v)) snprintf(b, sizeof b, measures[j].fmt, v);
                else snprintf(b, sizeof b, "n/a");
                MD(" %s |", b);
            }
            MD("\n");
        }
        MD("\nMethods:\n\n");
        for (int i = 0; i < nm; i++) {
            const method *me = &ms[i];
            MD("- **%s** (`%s`): %s", me->name, me->path, kind_names[me->info.kind]);
            if (me->info.kind == INS_METRICS_METHOD_INS)
                MD("; canonical mesh of %zu vertices extracted once in %.3f s", me->info.canonical_vertices, me->info.extract_seconds);
            if (me->r.empty_frames)
                MD("; **no surface found in %zu of %d frames** (trained too little?)", me->r.empty_frames, me->r.n_frames);
            if (me->r.total_corr_unplaced)
                MD("; **%ld of %ld followed (vertex, frame) pairs could not be placed** (no valid root at frame 0, "
                   "or no surface): corr_error covers the others", me->r.total_corr_unplaced,
                   me->r.total_corr_placed + me->r.total_corr_unplaced);
            if (isfinite(me->skin)) MD("; skin agreement %.3f", me->skin);
            MD(".\n");
        }
        MD("\nMeasures:\n\n"
           "- `iou_bbox`, `iou_surface`: SPEC 5 IoU over freshly drawn uniform / near-surface points of\n"
           "  each frame, then the mean over frames, as `ins eval` (models: the query pass; lbs: winding\n"
           "  number of the skinned mesh).\n"
           "- `corr_error`: mean distance between where a method puts frame 0's surface points (a\n"
           "  subsample of %zu ground-truth vertices) in each frame and where they truly are, the same\n"
           "  way for every method: a point's identity is the canonical coordinate the method gives it at\n"
           "  frame 0 (models: root finding; lbs: its rest vertex), and its place in frame t the point of\n"
           "  the method's frame-t mesh whose canonical coordinate is closest to it. Pairs that cannot be\n"
           "  placed are counted (`corr_unplaced` in report.json), never dropped silently.\n"
           "- `jitter`: for the same ground-truth vertices, the canonical coordinate the method assigns\n"
           "  at the closest point of its frame mesh to the vertex's true position; the mean over\n"
           "  vertices and consecutive listed frames of how far that coordinate moves. A material point\n"
           "  keeps one canonical coordinate, so any change is texture sliding (0 is perfect).\n"
           "- `seconds_per_frame`: wall time to produce one frame's mesh (INS: repose; per-frame: the\n"
           "  whole extraction with the roots; lbs: skinning). INS's extraction is apart, above.\n"
           "- `vertices_per_frame`: mean vertex count of a frame's mesh.\n\n",
           ms[0].r.corr_vertices);
        for (int j = 0; j < N_MEASURES; j++) MD("![%s](%s.png)\n", measures[j].key, measures[j].key);
        MD("\n![contact sheet](contact_sheet.png)\n\nContact sheet: ground truth, then each method (rows), at "
           "a few of the frames (columns), coloured by the texture at each vertex's canonical point.\n");
#undef MD
        if (k >= cap) s = ins_fail(INS_ERR_INVALID, "report too long");
        else if (!ins_baseline_folder_file(folder, "report.md", path, sizeof path)) s = ins_fail(INS_ERR_INVALID, "--out path is too long");
        else s = write_text(path, md);
        if (!s && !ins_baseline_folder_file(folder, "report.html", path, sizeof path)) s = ins_fail(INS_ERR_INVALID, "--out path is too long");
        else if (!s) s = compare_report_html_write(path, md, cc->player);
    }
    free(md);

    /* charts */
    const char *labels[MAX_METHODS];
    double values[MAX_METHODS];
    ins_io_image8 im = {malloc(CHART_W * CHART_H * 3), CHART_W, CHART_H, 3};
    if (!s && !im.pixels) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    for (int j = 0; !s && j < N_MEASURES; j++) {
        for (int i = 0; i < nm; i++) labels[i] = ms[i].name, values[i] = measure_value(&ms[i], j);
        ins_draw_bar_chart ch = {measures[j].title, measures[j].unit, labels, values, nm, measures[j].fmt, NULL};
        ins_draw_bar_chart_render(&im, &ch);
        char name[64];
        snprintf(name, sizeof name, "%s.png", measures[j].key);
        if (!ins_baseline_folder_file(folder, name, path, sizeof path)) s = ins_fail(INS_ERR_INVALID, "--out path is too long");
        else if (ins_io_png_write(path, &im)) s = ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    }
    free(im.pixels);
    if (!s) *json_out = root;
    else json_decref(root);
    return s;
}

/* ---- the command ----------------------------------------------------------------------- */

static int parse_models(const char *spec, method *ms, int *nm)
{
    *nm = 0;
    const char *p = spec;
    while (*p) {
        const char *end = strchr(p, ','), *eq = strchr(p, '=');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        if (*nm >= MAX_METHODS || !eq || eq >= p + len || eq == p || (size_t)(eq - p) >= sizeof ms->name ||
            len - (size_t)(eq - p) - 1 == 0 || len - (size_t)(eq - p) - 1 >= sizeof ms->path)
            return 0;
        method *me = &ms[(*nm)++];
        memset(me, 0, sizeof *me);
        memcpy(me->name, p, (size_t)(eq - p));
        memcpy(me->path, eq + 1, len - (size_t)(eq - p) - 1);
        for (int i = 0; i < *nm - 1; i++)
            if (!strcmp(ms[i].name, me->name)) return 0;
        p += len;
        if (*p == ',') p++;
    }
    return *nm > 0;
}

static void method_free(method *me)
{
    ins_metrics_eval_result_free(&me->r);
    ins_metrics_method_free(me->mm);
    ins_model_free(me->m);
}

/* Opens report.html's player in the output being built. Returns an exit status. */
static int player_open(compare_ctx *cc, const ins_baseline_folder *folder, const method *ms, int nm)
{
    const char *names[MAX_METHODS];
    for (int i = 0; i < nm; i++) names[i] = ms[i].name;
    ins_status s = compare_player_create(&cc->player, folder->temp_path, names, nm, cc->fl, cc->nf, ins_dataset_fps(cc->d));
    return s ? cli_status_error("compare", s) : 0;
}

/* report.html's player in the output being built. Without three.js (checked now, not after
 * the work) report.html is written without it, with a warning. Returns an exit status. */
static int player_begin(compare_ctx *cc, const ins_baseline_folder *folder, const method *ms, int nm)
{
    const char *three = ins_texprop_viewer_three_dir();
    if (!three || access(three, R_OK) != 0) {
        fprintf(stderr, "ins compare: warning: no three.js (%s): report.html without its player (run 'npm ci --prefix "
                        "tools/viewer' or set INS_THREE_DIR; --no-player silences this)\n", three ? three : "none built in");
        return 0;
    }
    return player_open(cc, folder, ms, nm);
}

/* An error every rank has, with the same message (a collective's): rank 0 says it. */
static int shared_error(ins_status s)
{
    if (ins_get_comm()->rank == 0) return cli_status_error("compare", s);
    return s == INS_ERR_NOMEM || s == INS_ERR_NUMERIC ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
}

/* Loads and makes one method on every rank (a collective: INS's canonical mesh is
 * extracted by rank 0 and sent to the others, who would only wait as long). */
static int prepare_method(method *me, const compare_ctx *cc, int res, int progress)
{
    int root = ins_get_comm()->rank == 0, lbs = !strcmp(me->path, "lbs"), rc = 0;
    ins_status s = INS_OK;
    me->skin = NAN;
    if (!lbs && (s = ins_checkpoint_load(&me->m, me->path))) rc = cli_status_error("compare", s);
    else if (!lbs && ins_model_config(me->m)->n_bones != ins_dataset_num_bones(cc->d))
        rc = cli_usage_error("compare", "%s has %d bones, the dataset %d", me->path, ins_model_config(me->m)->n_bones,
                             ins_dataset_num_bones(cc->d));
    if ((rc = cli_ranks_agree(rc))) return rc;
    if (lbs) {
        if ((s = ins_metrics_method_lbs(&me->mm, cc->d))) rc = cli_status_error("compare", s);
    } else {
        if (progress) fprintf(stderr, "  %s: preparing...\n", me->name);
        if ((s = ins_metrics_method_model_shared(&me->mm, me->m, cc->d, res))) return shared_error(s);
        /* the report's alone: rank 0's */
        if (root && (s = ins_metrics_model_skin_agreement(&me->skin, me->m, cc->d))) rc = cli_status_error("compare", s);
    }
    if (!rc) {
        me->info = ins_metrics_method_get_info(me->mm);
        if (me->info.kind == INS_METRICS_METHOD_INS && me->info.canonical_vertices == 0) /* so on every rank */
            rc = root ? cli_usage_error("compare", "%s: the model has no surface in the dataset's box (train longer?)", me->path)
                      : CLI_EXIT_USAGE;
    }
    return cli_ranks_agree(rc);
}

int cmd_compare(int argc, char **argv)
{
    static const struct option opts[] = {{"data", required_argument, 0, 'd'},
                                         {"models", required_argument, 0, 'M'},
                                         {"frames", required_argument, 0, 'f'},
                                         {"res", required_argument, 0, 'r'},
                                         {"out", required_argument, 0, 'o'},
                                         {"points", required_argument, 0, 'n'},
                                         {"progress", no_argument, 0, 'p'},
                                         {"no-player", no_argument, 0, 'P'},
                                         {"json", no_argument, 0, 'j'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *data = NULL, *models = NULL, *frames = NULL, *out = NULL;
    long res = 0, points = 200000;
    int json = 0, progress = isatty(2), player = 1, c;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'd': data = optarg; break;
        case 'M': models = optarg; break;
        case 'f': frames = optarg; break;
        case 'o': out = optarg; break;
        case 'j': json = 1; break;
        case 'p': progress = 1; break;
        case 'P': player = 0; break;
        case 'r':
            if (!cli_parse_int(optarg, 8, 2048, &res)) return cli_usage_error("compare", "--res must be an integer from 8 to 2048");
            break;
        case 'n':
            if (!cli_parse_int(optarg, 2, 100000000, &points)) return cli_usage_error("compare", "--points must be an integer of at least 2");
            break;
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        default: return cli_usage_error("compare", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("compare", "unexpected argument '%s'", argv[optind]);
    if (!data || !models || !res || !out) return cli_usage_error("compare", "--data, --models, --res and --out are required");
    static method ms[MAX_METHODS];
    int nm = 0;
    if (!parse_models(models, ms, &nm))
        return cli_usage_error("compare", "--models must be NAME=MODEL[,NAME=MODEL...] with distinct names (at most %d)", MAX_METHODS);

    compare_ctx cc = {0};
    ins_status s;
    int rc = 0, root = ins_get_comm()->rank == 0, ranks = ins_get_comm()->size;
    if (!root) progress = 0; /* rank 0 alone reports */
    if ((s = ins_dataset_open(&cc.d, data))) rc = cli_status_error("compare", s);
    if (!rc && (s = cli_frame_list(cc.d, frames, &cc.fl, &cc.nf))) rc = cli_status_error("compare", s);
    /* Without correspondence corr_error and jitter are null, with the reason (metrics/). */
    /* The rest mesh: colours (by texture or by position in its box); the lbs method reads
     * the skin weights itself, so only it needs them. */
    float *rest = NULL;
    int nrest = 0;
    if (!rc && (s = ins_dataset_rest_points(cc.d, &rest, &nrest))) rc = cli_status_error("compare", s);
    if (!rc) {
        cc.rest = rest, cc.nrest = (size_t)nrest;
        ins_baseline_rest_box(rest, nrest, cc.clo, cc.chi);
        if ((s = ins_baseline_texture_from_dataset(&cc.tex, data))) rc = cli_status_error("compare", s);
    }
    rc = cli_ranks_agree(rc);
    /* Methods: load, make (INS: its canonical mesh is extracted here, by rank 0). */
    for (int i = 0; !rc && i < nm; i++) rc = prepare_method(&ms[i], &cc, (int)res, progress);
    sheet sh = {0};
    if (!rc && ((s = sheet_init(&sh, &cc, ms, nm)) || (s = sheet_ground_truth(&sh, &cc))))
        rc = cli_status_error("compare", s);
    unsigned char *cell = ranks > 1 && !rc ? malloc(SHEET_CELL * SHEET_CELL * 3) : NULL;
    if (ranks > 1 && !rc && !cell) rc = cli_status_error("compare", ins_fail(INS_ERR_NOMEM, "out of memory"));
    ins_baseline_folder folder = {0};
    static const char *const allowed[] = {"report", "contact_sheet", "iou_", "corr_", "jitter", "seconds_", "vertices_",
                                          "player", "three"};
    if (!rc && root && (s = ins_baseline_folder_begin(&folder, out, allowed, 9))) rc = cli_status_error("compare", s);
    /* every rank knows rank 0's temporary folder: a per-frame file made on any rank can go there */
    if ((rc = cli_ranks_agree(rc)) == 0 && ranks > 1 && (s = ins_baseline_folder_share(&folder, out)))
        rc = cli_status_error("compare", s);
    rc = cli_ranks_agree(rc);
    /* report.html's player: rank 0 decides whether there is one (three.js where it runs)
     * and makes its folders, then the other ranks open it to write the frames they make */
    if (!rc && player) {
        int have = 0;
        if (root) {
            rc = player_begin(&cc, &folder, ms, nm);
            have = cc.player != NULL;
        }
        if (ranks > 1 && !(rc = cli_ranks_agree(rc))) {
            ins_comm_from_root(&have, sizeof have);
            rc = cli_ranks_agree(!root && have ? player_open(&cc, &folder, ms, nm) : 0);
        }
    }
    /* Every measure, frame by frame (split over the ranks), each method's sheet row drawn
     * on the way by the ranks that made its frames. */
    for (int i = 0; !rc && i < nm; i++) {
        sheet_row sr = {&sh, &cc, i + 1};
        ins_metrics_eval_opts eo = {.points = (size_t)points, .progress = progress, .on_frame = sheet_method_frame,
                                    .on_frame_ctx = &sr, .split_ranks = 1};
        if (progress) fprintf(stderr, "  %s:\n", ms[i].name);
        if ((s = ins_metrics_eval(&ms[i].r, ms[i].mm, cc.d, cc.fl, cc.nf, &eo))) {
            rc = shared_error(s);
            break;
        }
        if (ranks > 1) sheet_gather_row(&sh, &cc, i + 1, cell);
        if (i == 0 && root) /* every method is measured on the same frames: one warning */
            cli_warn_open_frames("compare", cc.d, ms[i].r.open_frames, ms[i].r.first_open_frame, &ms[i].r.first_open);
    }
    free(cell);
    /* Rank 0 alone writes and commits the folder. */
    json_t *report = NULL;
    char path[4200];
    if (!rc && root && (s = write_report(&folder, ms, nm, &cc, data, (int)res, &report))) rc = cli_status_error("compare", s);
    if (!rc && root) {
        if (!ins_baseline_folder_file(&folder, "contact_sheet.png", path, sizeof path)) rc = cli_usage_error("compare", "--out path is too long");
        else if (ins_io_png_write(path, &sh.image)) rc = (fprintf(stderr, "ins compare: %s\n", ins_io_last_error()), CLI_EXIT_USAGE);
    }
    if (root) {
        if (!rc && (s = ins_baseline_folder_commit(&folder))) rc = cli_status_error("compare", s);
        if (rc) ins_baseline_folder_abort(&folder);
    } else {
        ins_baseline_folder_release(&folder);
    }
    rc = cli_ranks_agree(rc);
    if (!rc && root && json) {
        char *t = json_dumps(report, JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(6));
        puts(t);
        free(t);
    } else if (!rc && root && isatty(2)) {
        fprintf(stderr, "ins compare: wrote %s/report.md\n", out);
    }
    json_decref(report);
    compare_player_free(cc.player);
    free(sh.image.pixels);
    for (int i = 0; i < nm; i++) method_free(&ms[i]);
    free(rest), free(cc.fl);
    ins_baseline_texture_free(cc.tex);
    ins_dataset_free(cc.d);
    return rc;
}
