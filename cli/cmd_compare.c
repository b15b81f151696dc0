/* ins compare --data DIR --models NAME=MODEL[,NAME=MODEL...] [--frames LIST] --res R --out DIR
 *             [--points N] [--json]
 * Methods side by side on the same dataset frames: IoU, correspondence error, texture jitter,
 * time and size per frame; report.md, report.json, bar charts and a contact sheet. */
#include "cli.h"

#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "ins_atlas.h"
#include "ins_baseline.h"
#include "ins_draw.h"
#include "ins_io.h"
#include "ins_mesher.h"
#include "ins_sample.h"
#include "ins_train.h"

#define MAX_METHODS 16
/* Ground-truth vertices followed for jitter and correspondence (a subsample keeps it quick). */
#define FOLLOW_VERTICES 2000
#define SHEET_COLUMNS 4
#define SHEET_CELL 200
#define SHEET_LEFT 120
#define SHEET_TOP 28
#define CHART_W 640
#define CHART_H 400

static const char *help =
    "usage: ins compare --data DIR --models NAME=MODEL[,NAME=MODEL...] [--frames LIST] --res R\n"
    "                   --out DIR [--points N] [--progress] [--json]\n"
    "Compare methods on the same dataset frames (docs/DESIGN.md, \"ins compare\"):\n"
    "  MODEL        a checkpoint: variants snarf and snarf-nc are run as the SNARF-style\n"
    "               per-frame baseline (each frame meshed in deformed space, as\n"
    "               ins snarf-extract); every other variant as INS (the canonical mesh\n"
    "               extracted once at --res, then reposed per frame). The word lbs instead of\n"
    "               a path: the dataset's rest mesh skinned by LBS with its rest skin weights.\n"
    "  --frames LIST  e.g. 0-7,12 (default: all frames)\n"
    "  --res R        marching-cubes cells along the longest side (8..2048)\n"
    "  --points N     evaluation points per frame for the IoUs (default 200000)\n"
    "  --out DIR      report.md, report.json, one bar chart PNG per measure and\n"
    "                 contact_sheet.png; built beside DIR and renamed at the end\n"
    "Measures per method: iou_bbox, iou_surface (as ins eval), corr_error (where the method\n"
    "puts frame 0's surface points in each frame against where they are, dataset units),\n"
    "jitter (how far the canonical coordinate a method assigns to a fixed material point moves\n"
    "from one listed frame to the next, canonical units), seconds_per_frame (producing one\n"
    "frame's mesh: INS reposes, the baseline extracts; INS's one extraction is reported\n"
    "apart as extract_seconds), vertices_per_frame.\n"
    "  --json         report.json's object on standard output\n";

typedef enum { METHOD_INS = 0, METHOD_SNARF, METHOD_LBS } method_kind;
static const char *const kind_names[] = {"INS: canonical mesh once, reposed per frame",
                                         "SNARF-style: per-frame extraction in deformed space",
                                         "LBS of the dataset's rest mesh with its skin weights"};

typedef struct {
    char name[64];
    char path[4096];
    method_kind kind;
    ins_model *m;
    /* INS: the canonical mesh; LBS: the rest mesh and weights [V, J] */
    float *cpos, *weights;
    uint32_t *cfaces;
    size_t cv, cf;
    double extract_seconds;
    /* per-frame accumulation */
    float *ref_canonical; /* [n_follow, 3] canonical point of each followed vertex (corr) */
    float *prev;          /* [n_follow, 3] canonical coordinate seen at the previous frame */
    int have_prev;
    double jitter_sum, corr_sum, seconds, vertices;
    long jitter_count, corr_count;
    int frames;
    int empty_frames;     /* per-frame method: frames whose extraction found no surface */
    /* results */
    cli_iou iou;
    double corr, jitter;
} method;

typedef struct {
    ins_dataset *d;
    int *fl, nf;
    float clo[3], chi[3];           /* canonical box */
    ins_baseline_texture *tex;      /* colour source, or NULL */
    int J;
    size_t n_follow, stride;        /* followed ground-truth vertices: i * stride */
    float *follow_ref;              /* [n_follow, 3] in frame 0 */
    int has_corr;
} compare_ctx;

static double now_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static ins_status dataset_pose(ins_pose *pose, const ins_model *m, const ins_dataset *d, int frame)
{
    ins_real b[INS_MAX_BONES * 12];
    const float *src = ins_dataset_bones(d, frame);
    for (int i = 0; i < 12 * ins_dataset_num_bones(d); i++) b[i] = src[i];
    return ins_pose_prepare(pose, m, b);
}

/* ---- INS: the canonical mesh, once ------------------------------------------------------ */

static ins_status extract_canonical(method *me, const compare_ctx *cc, int res)
{
    ins_mc_mesh mesh = {0};
    double t0 = now_seconds();
    ins_status s = ins_baseline_extract_canonical(&mesh, NULL, NULL, me->m, cc->clo, cc->chi, res);
    if (s) return s;
    if (mesh.n_triangles == 0) {
        ins_mc_mesh_free(&mesh);
        return ins_fail(INS_ERR_INVALID, "%s: the model has no surface in the dataset's box (train longer?)", me->path);
    }
    ins_io_mesh im = {mesh.vertices, NULL, mesh.triangles, mesh.n_vertices, mesh.n_triangles};
    if (ins_io_mesh_clean(&im, NULL, NULL)) { /* keeps the largest component, as ins extract */
        ins_mc_mesh_free(&mesh);
        return ins_fail(INS_ERR_NUMERIC, "%s: %s", me->path, ins_io_last_error());
    }
    me->extract_seconds = now_seconds() - t0;
    me->cpos = im.positions;
    me->cfaces = im.faces;
    me->cv = im.num_vertices;
    me->cf = im.num_faces;
    free(im.uvs);
    return INS_OK;
}

/* ---- one frame of one method --------------------------------------------------------- */

typedef struct {
    float *posed;           /* [V, 3] */
    const float *canonical; /* [V, 3] */
    const uint32_t *faces;  /* [F, 3] */
    size_t V, F;
    ins_baseline_frame snarf; /* owns the arrays for the baseline */
} frame_mesh;

static void frame_mesh_free(frame_mesh *fm)
{
    if (fm->snarf.positions) ins_baseline_frame_free(&fm->snarf);
    else free(fm->posed);
    memset(fm, 0, sizeof *fm);
}

static void lbs_pose(float *out, const float *p, const float *w, size_t V, const float *bones, int J)
{
    for (size_t i = 0; i < V; i++) {
        double acc[3] = {0, 0, 0};
        for (int j = 0; j < J; j++) {
            double wj = w[i * (size_t)J + j];
            if (wj == 0) continue;
            const float *B = bones + 12 * j;
            for (int a = 0; a < 3; a++)
                acc[a] += wj * (B[4 * a] * p[3 * i] + B[4 * a + 1] * p[3 * i + 1] + B[4 * a + 2] * p[3 * i + 2] + B[4 * a + 3]);
        }
        for (int a = 0; a < 3; a++) out[3 * i + a] = (float)acc[a];
    }
}

static ins_status method_frame(frame_mesh *fm, method *me, const compare_ctx *cc, int frame, int res, double *secs)
{
    memset(fm, 0, sizeof *fm);
    double t0 = now_seconds();
    ins_status s = INS_OK;
    if (me->kind == METHOD_LBS) {
        fm->posed = malloc(sizeof(float) * 3 * me->cv);
        if (!fm->posed) return ins_fail(INS_ERR_NOMEM, "out of memory");
        lbs_pose(fm->posed, me->cpos, me->weights, me->cv, ins_dataset_bones(cc->d, frame), cc->J);
        fm->canonical = me->cpos, fm->faces = me->cfaces, fm->V = me->cv, fm->F = me->cf;
    } else {
        ins_pose pose;
        if ((s = dataset_pose(&pose, me->m, cc->d, frame))) return s;
        if (me->kind == METHOD_INS) {
            ins_real *xc = malloc(sizeof(ins_real) * 3 * me->cv), *xd = malloc(sizeof(ins_real) * 3 * me->cv);
            fm->posed = malloc(sizeof(float) * 3 * me->cv);
            if (!xc || !xd || !fm->posed) s = ins_fail(INS_ERR_NOMEM, "out of memory");
            for (size_t i = 0; !s && i < 3 * me->cv; i++) xc[i] = me->cpos[i];
            if (!s) s = ins_repose(me->m, &pose, xc, (int)me->cv, xd);
            for (size_t i = 0; !s && i < 3 * me->cv; i++) fm->posed[i] = (float)xd[i];
            free(xc), free(xd);
            fm->canonical = me->cpos, fm->faces = me->cfaces, fm->V = me->cv, fm->F = me->cf;
        } else {
            float lo[3], hi[3];
            ins_baseline_posed_box(me->m, &pose, cc->clo, cc->chi, lo, hi);
            s = ins_baseline_extract_frame(&fm->snarf, me->m, &pose, lo, hi, res, NULL);
            fm->posed = fm->snarf.positions, fm->canonical = fm->snarf.canonical, fm->faces = fm->snarf.faces;
            fm->V = fm->snarf.num_vertices, fm->F = fm->snarf.num_faces;
        }
        ins_pose_free(&pose);
    }
    *secs = now_seconds() - t0;
    if (s) frame_mesh_free(fm);
    return s;
}

/* Canonical coordinates at the closest points on (positions, faces) of points [n, 3],
 * interpolated from values [V, 3] on the same mesh. */
static ins_status closest_values(float *out, const float *positions, const float *values, size_t V,
                                 const uint32_t *faces, size_t F, const float *points, size_t n)
{
    ins_atlas_surface *surf;
    ins_status s = ins_atlas_surface_build(&surf, positions, V, faces, F);
    if (s) return s;
    uint32_t *face = malloc(sizeof(uint32_t) * n);
    float *bary = malloc(sizeof(float) * 3 * n);
    if (!face || !bary) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    if (!s) ins_atlas_surface_closest(surf, points, n, face, bary, NULL);
    for (size_t i = 0; !s && i < n; i++) {
        const uint32_t *f = faces + 3 * (size_t)face[i];
        for (int a = 0; a < 3; a++)
            out[3 * i + a] = bary[3 * i] * values[3 * (size_t)f[0] + a] + bary[3 * i + 1] * values[3 * (size_t)f[1] + a] +
                             bary[3 * i + 2] * values[3 * (size_t)f[2] + a];
    }
    free(face), free(bary);
    ins_atlas_surface_free(surf);
    return s;
}

static double dist3(const float *a, const float *b)
{
    double d = 0;
    for (int k = 0; k < 3; k++) d += ((double)a[k] - b[k]) * ((double)a[k] - b[k]);
    return sqrt(d);
}

/* Jitter and (per-frame-mesh methods) correspondence contributions of one frame. */
static ins_status measure_frame(method *me, const compare_ctx *cc, const frame_mesh *fm, const float *gt_follow)
{
    size_t n = cc->n_follow;
    float *c = malloc(sizeof(float) * 3 * n);
    if (!c) return ins_fail(INS_ERR_NOMEM, "out of memory");
    ins_status s = closest_values(c, fm->posed, fm->canonical, fm->V, fm->faces, fm->F, gt_follow, n);
    if (!s && me->have_prev)
        for (size_t i = 0; i < n; i++) me->jitter_sum += dist3(c + 3 * i, me->prev + 3 * i), me->jitter_count++;
    if (!s) {
        memcpy(me->prev, c, sizeof(float) * 3 * n);
        me->have_prev = 1;
    }
    /* Where the method puts frame 0's points: the point of its mesh whose canonical
     * coordinate is closest to theirs (INS uses ins eval's reposing instead). */
    if (!s && me->kind != METHOD_INS && me->ref_canonical) {
        s = closest_values(c, fm->canonical, fm->posed, fm->V, fm->faces, fm->F, me->ref_canonical, n);
        for (size_t i = 0; !s && i < n; i++) me->corr_sum += dist3(c + 3 * i, gt_follow + 3 * i), me->corr_count++;
    }
    free(c);
    return s;
}

/* ---- the LBS method's IoU: winding numbers of the skinned rest mesh ------------------- */

typedef struct {
    method *me;
    const compare_ctx *cc;
} lbs_inside_ctx;

static ins_status lbs_inside(void *ctx, int frame, const float *points, size_t n, unsigned char *inside, long *no_root)
{
    lbs_inside_ctx *c = ctx;
    method *me = c->me;
    *no_root = 0;
    float *posed = malloc(sizeof(float) * 3 * me->cv);
    if (!posed) return ins_fail(INS_ERR_NOMEM, "out of memory");
    lbs_pose(posed, me->cpos, me->weights, me->cv, ins_dataset_bones(c->cc->d, frame), c->cc->J);
    ins_sample_tree *tree = NULL;
    ins_status s = INS_OK;
    if (ins_sample_tree_build(&tree, posed, me->cv, me->cfaces, me->cf) ||
        ins_sample_tree_label(tree, inside, points, n, NULL))
        s = ins_fail(INS_ERR_NUMERIC, "lbs: %s", ins_sample_last_error());
    ins_sample_tree_free(tree);
    free(posed);
    return s;
}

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
    case 0: return me->iou.iou_bbox;
    case 1: return me->iou.iou_surface;
    case 2: return me->corr;
    case 3: return me->jitter;
    case 4: return me->frames ? me->seconds / me->frames : NAN;
    default: return me->frames ? me->vertices / me->frames : NAN;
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
    json_t *empty = json_object();
    for (int f = 0; f < cc->nf; f++) json_array_append_new(frames, json_integer(cc->fl[f]));
    for (int i = 0; i < nm; i++) {
        json_t *o = json_object();
        for (int k = 0; k < N_MEASURES; k++) json_object_set_new(o, measures[k].key, num(measure_value(&ms[i], k)));
        json_object_set_new(methods, ms[i].name, o);
        if (ms[i].kind == METHOD_SNARF) json_object_set_new(empty, ms[i].name, json_integer(ms[i].empty_frames));
        if (ms[i].kind == METHOD_INS) json_object_set_new(ext, ms[i].name, num(ms[i].extract_seconds));
    }
    json_object_set_new(root, "methods", methods);
    json_object_set_new(root, "frames", frames);
    json_object_set_new(root, "extract_seconds", ext);
    json_object_set_new(root, "empty_frames", empty); /* per-frame methods: frames with no surface */
    char *text = json_dumps(root, JSON_PRESERVE_ORDER | JSON_INDENT(2) | JSON_REAL_PRECISION(6));
    ins_status s = text ? INS_OK : ins_fail(INS_ERR_NOMEM, "out of memory");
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
            MD("| %s | %s |", ms[i].name, ms[i].kind == METHOD_INS ? "INS" : ms[i].kind == METHOD_SNARF ? "per-frame" : "LBS");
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
            MD("- **%s** (`%s`): %s", ms[i].name, ms[i].path, kind_names[ms[i].kind]);
            if (ms[i].kind == METHOD_INS) MD("; canonical mesh of %zu vertices extracted once in %.3f s", ms[i].cv, ms[i].extract_seconds);
            if (ms[i].empty_frames)
                MD("; **no surface found in %d of %d frames** (trained too little?): its jitter and "
                   "correspondence error cover only the other frames", ms[i].empty_frames, ms[i].frames);
            MD(".\n");
        }
        MD("\nMeasures:\n\n"
           "- `iou_bbox`, `iou_surface`: SPEC 5 IoU over freshly drawn uniform / near-surface points of\n"
           "  each frame, as `ins eval` (models: the query pass; lbs: winding number of the skinned mesh).\n"
           "- `corr_error`: mean distance between where a method puts frame 0's surface points (a\n"
           "  subsample of %zu ground-truth vertices) in each frame and where they truly are. INS: the\n"
           "  reposed canonical point (as `ins eval`); per-frame methods and lbs: the point of the frame's\n"
           "  mesh whose canonical coordinate is closest to the point's own.\n"
           "- `jitter`: for the same ground-truth vertices, the canonical coordinate the method assigns\n"
           "  at the closest point of its frame mesh to the vertex's true position; the mean over\n"
           "  vertices and consecutive listed frames of how far that coordinate moves. A material point\n"
           "  keeps one canonical coordinate, so any change is texture sliding (0 is perfect).\n"
           "- `seconds_per_frame`: wall time to produce one frame's mesh (INS: repose; per-frame: the\n"
           "  whole extraction with the roots; lbs: skinning). INS's extraction is apart, above.\n"
           "- `vertices_per_frame`: mean vertex count of a frame's mesh.\n\n",
           cc->n_follow);
        for (int j = 0; j < N_MEASURES; j++) MD("![%s](%s.png)\n", measures[j].key, measures[j].key);
        MD("\n![contact sheet](contact_sheet.png)\n\nContact sheet: ground truth, then each method (rows), at "
           "a few of the frames (columns), coloured by the texture at each vertex's canonical point.\n");
#undef MD
        if (k >= cap) s = ins_fail(INS_ERR_INVALID, "report too long");
        else if (!ins_baseline_folder_file(folder, "report.md", path, sizeof path)) s = ins_fail(INS_ERR_INVALID, "--out path is too long");
        else s = write_text(path, md);
    }
    free(md);

    /* charts */
    const char *labels[MAX_METHODS];
    double values[MAX_METHODS];
    ins_io_image8 im = {malloc(CHART_W * CHART_H * 3), CHART_W, CHART_H, 3};
    if (!s && !im.pixels) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    for (int j = 0; !s && j < N_MEASURES; j++) {
        for (int i = 0; i < nm; i++) labels[i] = ms[i].name, values[i] = measure_value(&ms[i], j);
        ins_draw_bar_chart ch = {measures[j].title, measures[j].unit, labels, values, nm, measures[j].fmt};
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
    ins_model_free(me->m);
    free(me->cpos), free(me->weights), free(me->cfaces), free(me->ref_canonical), free(me->prev);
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
                                         {"json", no_argument, 0, 'j'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *data = NULL, *models = NULL, *frames = NULL, *out = NULL;
    long res = 0, points = 200000;
    int json = 0, progress = isatty(2), c;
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
    int rc = 0;
    if ((s = ins_dataset_open(&cc.d, data))) rc = cli_status_error("compare", s);
    cc.J = rc ? 0 : ins_dataset_num_bones(cc.d);
    if (!rc && frames && (s = ins_frames_parse(frames, ins_dataset_num_frames(cc.d), &cc.fl, &cc.nf))) rc = cli_status_error("compare", s);
    if (!rc && !frames) {
        cc.nf = ins_dataset_num_frames(cc.d);
        cc.fl = malloc(sizeof(int) * (size_t)cc.nf);
        for (int f = 0; cc.fl && f < cc.nf; f++) cc.fl[f] = f;
    }
    if (!rc && !ins_dataset_has_correspondence(cc.d))
        rc = cli_usage_error("compare", "%s is not in correspondence (every frame the same vertices): corr_error and jitter need it", data);
    /* The rest mesh: canonical box, LBS method, colours. */
    float *rest = NULL, *rw = NULL;
    int nrest = 0;
    if (!rc && (s = ins_dataset_rest_skin(cc.d, &rest, &rw, &nrest))) rc = cli_status_error("compare", s);
    if (!rc) {
        ins_baseline_rest_box(rest, nrest, cc.clo, cc.chi);
        if ((s = ins_baseline_texture_from_dataset(&cc.tex, data))) rc = cli_status_error("compare", s);
    }
    ins_io_mesh rest_mesh = {0}, gt = {0};
    char path[4200];
    if (!rc) {
        snprintf(path, sizeof path, "%s/rest/mesh.ply", data);
        if (ins_io_mesh_read(path, &rest_mesh)) rc = (fprintf(stderr, "ins compare: %s\n", ins_io_last_error()), CLI_EXIT_USAGE);
        else if (rest_mesh.num_vertices != (size_t)nrest)
            rc = cli_usage_error("compare", "%s has %zu vertices, its skin weights %d", path, rest_mesh.num_vertices, nrest);
    }
    /* Followed vertices: a subsample of frame 0's. */
    if (!rc) {
        ins_dataset_frame_path(cc.d, 0, path, sizeof path);
        if (ins_io_mesh_read(path, &gt)) rc = (fprintf(stderr, "ins compare: %s\n", ins_io_last_error()), CLI_EXIT_USAGE);
    }
    if (!rc) {
        cc.n_follow = gt.num_vertices < FOLLOW_VERTICES ? gt.num_vertices : FOLLOW_VERTICES;
        cc.stride = cc.n_follow ? gt.num_vertices / cc.n_follow : 1;
        cc.follow_ref = malloc(sizeof(float) * 3 * (cc.n_follow ? cc.n_follow : 1));
        if (!cc.follow_ref) rc = cli_status_error("compare", ins_fail(INS_ERR_NOMEM, "out of memory"));
        for (size_t i = 0; !rc && i < cc.n_follow; i++) memcpy(cc.follow_ref + 3 * i, gt.positions + 3 * i * cc.stride, sizeof(float) * 3);
    }
    size_t gt_vertices = gt.num_vertices;
    ins_io_mesh_free(&gt);

    /* Methods: load, extract INS canonical meshes, canonical points of the followed vertices. */
    for (int i = 0; !rc && i < nm; i++) {
        method *me = &ms[i];
        me->prev = malloc(sizeof(float) * 3 * (cc.n_follow ? cc.n_follow : 1));
        me->ref_canonical = malloc(sizeof(float) * 3 * (cc.n_follow ? cc.n_follow : 1));
        if (!me->prev || !me->ref_canonical) {
            rc = cli_status_error("compare", ins_fail(INS_ERR_NOMEM, "out of memory"));
            break;
        }
        if (!strcmp(me->path, "lbs")) {
            me->kind = METHOD_LBS;
            me->cv = rest_mesh.num_vertices, me->cf = rest_mesh.num_faces;
            me->cpos = malloc(sizeof(float) * 3 * me->cv);
            me->cfaces = malloc(sizeof(uint32_t) * 3 * me->cf);
            me->weights = malloc(sizeof(float) * me->cv * (size_t)cc.J);
            if (!me->cpos || !me->cfaces || !me->weights) {
                rc = cli_status_error("compare", ins_fail(INS_ERR_NOMEM, "out of memory"));
                break;
            }
            memcpy(me->cpos, rest, sizeof(float) * 3 * me->cv);
            memcpy(me->cfaces, rest_mesh.faces, sizeof(uint32_t) * 3 * me->cf);
            memcpy(me->weights, rw, sizeof(float) * me->cv * (size_t)cc.J);
            if (gt_vertices == me->cv)
                for (size_t k = 0; k < cc.n_follow; k++) memcpy(me->ref_canonical + 3 * k, rest + 3 * k * cc.stride, sizeof(float) * 3);
            else {
                free(me->ref_canonical);
                me->ref_canonical = NULL;
            }
            continue;
        }
        if ((s = ins_checkpoint_load(&me->m, me->path))) {
            rc = cli_status_error("compare", s);
            break;
        }
        if (ins_model_config(me->m)->n_bones != cc.J) {
            rc = cli_usage_error("compare", "%s has %d bones, the dataset %d", me->path, ins_model_config(me->m)->n_bones, cc.J);
            break;
        }
        ins_variant v = ins_model_config(me->m)->variant;
        me->kind = v == INS_VARIANT_SNARF || v == INS_VARIANT_SNARF_NC ? METHOD_SNARF : METHOD_INS;
        if (me->kind == METHOD_INS) {
            if (progress) fprintf(stderr, "  %s: extracting the canonical mesh...\n", me->name);
            if ((s = extract_canonical(me, &cc, (int)res))) {
                rc = cli_status_error("compare", s);
                break;
            }
        } else {
            ins_pose pose;
            if (!(s = dataset_pose(&pose, me->m, cc.d, 0))) {
                s = ins_baseline_canonical(me->m, &pose, cc.follow_ref, cc.n_follow, me->ref_canonical, NULL);
                ins_pose_free(&pose);
            }
            if (s) {
                rc = cli_status_error("compare", s);
                break;
            }
        }
    }

    /* The contact sheet's frames: up to SHEET_COLUMNS spread over the list. */
    sheet sh = {0};
    if (!rc) {
        sh.cols = cc.nf < SHEET_COLUMNS ? cc.nf : SHEET_COLUMNS;
        sh.rows = nm + 1;
        for (int k = 0; k < sh.cols; k++) sh.frames[k] = cc.fl[sh.cols > 1 ? (long)k * (cc.nf - 1) / (sh.cols - 1) : 0];
        sh.image = (ins_io_image8){malloc((size_t)(SHEET_LEFT + sh.cols * SHEET_CELL) * (SHEET_TOP + sh.rows * SHEET_CELL) * 3),
                                   SHEET_LEFT + sh.cols * SHEET_CELL, SHEET_TOP + sh.rows * SHEET_CELL, 3};
        if (!sh.image.pixels) rc = cli_status_error("compare", ins_fail(INS_ERR_NOMEM, "out of memory"));
        else {
            static const uint8_t white[3] = {255, 255, 255};
            ins_draw_fill_rect(&sh.image, 0, 0, sh.image.width, sh.image.height, white);
            for (int r = 0; r < sh.rows; r++) {
                const char *label = r ? ms[r - 1].name : "ground truth";
                char fitted[20];
                snprintf(fitted, sizeof fitted, "%s", label);
                int scale = ins_draw_text_width(2, fitted) <= SHEET_LEFT - 10 ? 2 : 1;
                ins_draw_text(&sh.image, 6, SHEET_TOP + r * SHEET_CELL + SHEET_CELL / 2 - 7, scale, ink, fitted);
            }
            for (int k = 0; k < sh.cols; k++) {
                char t[32];
                snprintf(t, sizeof t, "frame %d", sh.frames[k]);
                ins_draw_text(&sh.image, SHEET_LEFT + k * SHEET_CELL + (SHEET_CELL - ins_draw_text_width(2, t)) / 2, 7, 2, ink, t);
            }
        }
    }

    /* Frame by frame: the ground truth once, then every method. */
    ins_baseline_folder folder = {0};
    static const char *const allowed[] = {"report", "contact_sheet", "iou_", "corr_", "jitter", "seconds_", "vertices_"};
    if (!rc && (s = ins_baseline_folder_begin(&folder, out, allowed, 7))) rc = cli_status_error("compare", s);
    float *gt_follow = cc.n_follow ? malloc(sizeof(float) * 3 * cc.n_follow) : NULL;
    if (!rc && !gt_follow) rc = cli_status_error("compare", ins_fail(INS_ERR_NOMEM, "out of memory"));
    double t_start = now_seconds();
    for (int f = 0; !rc && f < cc.nf; f++) {
        int frame = cc.fl[f];
        ins_dataset_frame_path(cc.d, frame, path, sizeof path);
        if (ins_io_mesh_read(path, &gt)) {
            rc = (fprintf(stderr, "ins compare: %s\n", ins_io_last_error()), CLI_EXIT_USAGE);
            break;
        }
        if (gt.num_vertices != gt_vertices) {
            rc = cli_usage_error("compare", "%s has %zu vertices, frame 0 %zu: not in correspondence", path, gt.num_vertices, gt_vertices);
            ins_io_mesh_free(&gt);
            break;
        }
        for (size_t i = 0; i < cc.n_follow; i++) memcpy(gt_follow + 3 * i, gt.positions + 3 * i * cc.stride, sizeof(float) * 3);
        int col = sheet_column(&sh, frame);
        if (col >= 0) {
            float lo[3], hi[3];
            for (int a = 0; a < 3; a++) lo[a] = hi[a] = gt.positions[a];
            for (size_t i = 1; i < gt.num_vertices; i++)
                for (int a = 0; a < 3; a++) lo[a] = fminf(lo[a], gt.positions[3 * i + a]), hi[a] = fmaxf(hi[a], gt.positions[3 * i + a]);
            const float from[3] = {0.35f, 0.15f, 1.0f};
            ins_draw_camera_frame_box(&sh.cams[col], lo, hi, from, SHEET_CELL, SHEET_CELL, 0.95f);
            float *colors = malloc(sizeof(float) * 3 * gt.num_vertices);
            if (!colors) s = ins_fail(INS_ERR_NOMEM, "out of memory");
            else if (gt.num_vertices == rest_mesh.num_vertices) colors_of(&cc, rest, gt.num_vertices, colors);
            else colors_of(&cc, gt.positions, gt.num_vertices, colors);
            if (!s) s = sheet_draw(&sh, 0, col, gt.positions, colors, gt.num_vertices, gt.faces, gt.num_faces);
            free(colors);
            if (s) rc = cli_status_error("compare", s);
        }
        for (int i = 0; !rc && i < nm; i++) {
            method *me = &ms[i];
            frame_mesh fm;
            double secs = 0;
            if ((s = method_frame(&fm, me, &cc, frame, (int)res, &secs))) {
                rc = cli_status_error("compare", s);
                break;
            }
            me->seconds += secs;
            me->vertices += (double)fm.V;
            me->frames++;
            /* A per-frame extraction that finds no surface (a model trained too little) is
             * counted and reported, not fatal: the other methods are still compared. */
            int empty = fm.F == 0;
            if (empty) {
                me->empty_frames++;
                if (progress) fprintf(stderr, "\n  %s: no surface in frame %d\n", me->name, frame);
            }
            if (!empty && cc.n_follow && (s = measure_frame(me, &cc, &fm, gt_follow))) rc = cli_status_error("compare", s);
            if (!rc && !empty && col >= 0) {
                float *colors = malloc(sizeof(float) * 3 * fm.V);
                if (!colors) s = ins_fail(INS_ERR_NOMEM, "out of memory");
                else {
                    colors_of(&cc, fm.canonical, fm.V, colors);
                    s = sheet_draw(&sh, i + 1, col, fm.posed, colors, fm.V, fm.faces, fm.F);
                }
                free(colors);
                if (s) rc = cli_status_error("compare", s);
            }
            frame_mesh_free(&fm);
        }
        ins_io_mesh_free(&gt);
        if (progress && !rc) fprintf(stderr, "\r  compared frame %d (%d of %d), %.1f s", frame, f + 1, cc.nf, now_seconds() - t_start);
    }
    if (progress && !rc) fputc('\n', stderr);
    free(gt_follow);

    /* IoUs (as ins eval) and INS's correspondence error (as ins eval). */
    for (int i = 0; !rc && i < nm; i++) {
        method *me = &ms[i];
        cli_model_inside_ctx mctx = {me->m, cc.d};
        lbs_inside_ctx lctx = {me, &cc};
        if (progress) fprintf(stderr, "  %s: IoU\n", me->name);
        s = me->kind == METHOD_LBS ? cli_eval_iou(&me->iou, cc.d, cc.fl, cc.nf, (size_t)points, progress, lbs_inside, &lctx)
                                   : cli_eval_iou(&me->iou, cc.d, cc.fl, cc.nf, (size_t)points, progress, cli_model_inside, &mctx);
        if (s) rc = cli_status_error("compare", s);
        me->corr = me->corr_count ? me->corr_sum / (double)me->corr_count : NAN;
        me->jitter = me->jitter_count ? me->jitter_sum / (double)me->jitter_count : NAN;
        if (!rc && me->kind == METHOD_INS && (s = cli_eval_corr_error(&me->corr, me->m, cc.d, cc.fl, cc.nf)))
            rc = cli_status_error("compare", s);
    }
    json_t *report = NULL;
    if (!rc && (s = write_report(&folder, ms, nm, &cc, data, (int)res, &report))) rc = cli_status_error("compare", s);
    if (!rc) {
        if (!ins_baseline_folder_file(&folder, "contact_sheet.png", path, sizeof path)) rc = cli_usage_error("compare", "--out path is too long");
        else if (ins_io_png_write(path, &sh.image)) rc = (fprintf(stderr, "ins compare: %s\n", ins_io_last_error()), CLI_EXIT_USAGE);
    }
    if (!rc && (s = ins_baseline_folder_commit(&folder))) rc = cli_status_error("compare", s);
    if (rc) ins_baseline_folder_abort(&folder);
    if (!rc && json) {
        char *t = json_dumps(report, JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(6));
        puts(t);
        free(t);
    } else if (!rc && isatty(2)) {
        fprintf(stderr, "ins compare: wrote %s/report.md\n", out);
    }
    json_decref(report);
    free(sh.image.pixels);
    for (int i = 0; i < nm; i++) method_free(&ms[i]);
    ins_io_mesh_free(&rest_mesh);
    free(rest), free(rw), free(cc.follow_ref), free(cc.fl);
    ins_baseline_texture_free(cc.tex);
    ins_dataset_free(cc.d);
    return rc;
}
