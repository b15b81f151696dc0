/* ins curves --run [NAME=]MODEL.safetensors|FILE.csv [--run ...] [--metric COLUMN]
 *            [--x seconds|step] [--title TEXT] [--size WxH] --out FIGURE.png [--json]
 * Learning curves: a metric of the evaluations that ins train wrote beside each model
 * (MODEL.eval.csv, header "step,seconds,iou_bbox,iou_surface", one row per evaluation)
 * against training time, one line per run, as a PNG drawn by draw/'s line chart. */
#include "cli.h"

#include <ctype.h>
#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ins_draw.h"
#include "ins_io.h"

static const char *help =
    "usage: ins curves --run [NAME=]MODEL.safetensors|FILE.csv [--run ...] --out FIGURE.png\n"
    "                  [--metric COLUMN] [--x seconds|step] [--title TEXT] [--size WxH] [--json]\n"
    "Learning curves: a metric of the evaluations ins train wrote beside each model\n"
    "(MODEL.eval.csv: step,seconds,iou_bbox,iou_surface, one row per evaluation) against\n"
    "training wall-clock time, one line per run, with axes and a legend, as a PNG.\n"
    "  --run NAME=PATH  a run: its model (the CSV beside it is read) or the CSV itself;\n"
    "                   NAME is the legend entry (default: the file name); repeat per run\n"
    "  --metric COLUMN  iou_surface (default: surface IoU on unseen poses), iou_bbox, or\n"
    "                   any other column every CSV has\n"
    "  --x seconds|step the x axis: training time (default; shown in s, min or h) or step\n"
    "  --title TEXT     title above the chart (default \"Learning curves\"; \"\" for none)\n"
    "  --size WxH       figure size in pixels (default 960x600; 320x240 .. 4096x4096)\n"
    "  --out FIGURE.png the figure, written atomically\n"
    "  --json           one JSON object on standard output: the runs, their colours and\n"
    "                   last and largest values\n";

#define MAX_RUNS 16
#define MARKER_MAX_ROWS 40 /* runs with more evaluations than this get no markers */

typedef struct {
    char name[128];
    char *csv;         /* path of the CSV read */
    double *x, *y;     /* [n] */
    int n;
} curve_run;

static const struct {
    const char *column, *axis;
} known_metrics[] = {{"iou_surface", "surface IoU (unseen poses)"},
                     {"iou_bbox", "bbox IoU (unseen poses)"}};

/* The CSV of a run: PATH itself when it ends in .csv, else PATH with .safetensors (if
 * there) replaced by .eval.csv. malloc'd. */
static char *run_csv_path(const char *path)
{
    size_t keep = strlen(path);
    const char *tail = cli_has_ext(path, ".csv") ? "" : ".eval.csv";
    if (cli_has_ext(path, ".safetensors")) keep -= strlen(".safetensors");
    char *out = malloc(keep + strlen(tail) + 1);
    if (out) memcpy(out, path, keep), strcpy(out + keep, tail);
    return out;
}

/* Default legend name: the file name without its directory and .safetensors, .eval.csv or
 * .csv ending. */
static void run_default_name(char *name, size_t size, const char *path)
{
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    size_t n = strlen(base);
    static const char *const ends[] = {".safetensors", ".eval.csv", ".csv"};
    for (size_t i = 0; i < sizeof ends / sizeof *ends; i++)
        if (cli_has_ext(base, ends[i])) {
            n -= strlen(ends[i]);
            break;
        }
    snprintf(name, size, "%.*s", (int)(n < size - 1 ? n : size - 1), base);
}

/* Splits line (modified in place) at commas into at most max fields, each trimmed of
 * spaces; returns the number of fields, or max + 1 when there are more. */
static int split_fields(char *line, char **fields, int max)
{
    int n = 0;
    for (char *p = line;;) {
        char *comma = strchr(p, ',');
        if (comma) *comma = '\0';
        while (*p == ' ' || *p == '\t') p++;
        char *end = p + strlen(p);
        while (end > p && (end[-1] == ' ' || end[-1] == '\t')) *--end = '\0';
        if (n == max) return max + 1;
        fields[n++] = p;
        if (!comma) return n;
        p = comma + 1;
    }
}

#define MAX_COLUMNS 64

/* A number of a CSV cell: "" and nan/inf are missing (NaN: the line breaks there). 0 when
 * the cell is not a number. */
static int parse_cell(const char *cell, double *v)
{
    if (!*cell) return *v = NAN, 1;
    char *end;
    *v = strtod(cell, &end);
    if (*end) return 0;
    if (!isfinite(*v)) *v = NAN;
    return 1;
}

/* Reads the columns x_col and y_col of the CSV of run r. On a user error prints it (one
 * line) and returns CLI_EXIT_USAGE. */
static int read_run_csv(curve_run *r, const char *x_col, const char *y_col)
{
    ins_io_buffer buf = {0};
    if (ins_io_file_read(&buf, r->csv))
        return cli_usage_error("curves", "run '%s': cannot read %s", r->name, ins_io_last_error());
    int rc = CLI_EXIT_OK, line_no = 0, xi = -1, yi = -1, columns = 0;
    char *text = malloc(buf.size + 1), *save = NULL, *header = NULL;
    size_t cap = 0;
    if (!text) {
        ins_io_buffer_free(&buf);
        return fprintf(stderr, "ins curves: out of memory\n"), CLI_EXIT_INTERNAL;
    }
    size_t size = buf.size;
    memcpy(text, buf.data, size);
    text[size] = '\0';
    ins_io_buffer_free(&buf);
    if (strlen(text) != size) {
        rc = cli_usage_error("curves", "%s: not a text CSV (it has NUL bytes)", r->csv);
        goto done;
    }
    char *p = text;
    if (!strncmp(p, "\xef\xbb\xbf", 3)) p += 3; /* a UTF-8 byte order mark */
    for (char *line = strtok_r(p, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        line_no++;
        size_t len = strlen(line);
        if (len && line[len - 1] == '\r') line[--len] = '\0';
        if (strspn(line, " \t") == len) continue;
        char *f[MAX_COLUMNS + 1];
        int nf = split_fields(line, f, MAX_COLUMNS);
        if (!header) {
            header = line;
            if (nf > MAX_COLUMNS) {
                rc = cli_usage_error("curves", "%s line %d: more than %d columns", r->csv, line_no, MAX_COLUMNS);
                goto done;
            }
            for (int i = 0; i < nf; i++) {
                int ok = *f[i] != '\0';
                for (const char *c = f[i]; *c; c++) ok &= isalnum((unsigned char)*c) || *c == '_' || *c == '-' || *c == '.';
                if (!ok) {
                    rc = cli_usage_error("curves", "%s line %d: not a CSV header of column names (expected step,seconds,iou_bbox,iou_surface)",
                                         r->csv, line_no);
                    goto done;
                }
                for (int j = 0; j < i; j++)
                    if (!strcmp(f[i], f[j])) {
                        rc = cli_usage_error("curves", "%s: column '%s' appears twice in the header", r->csv, f[i]);
                        goto done;
                    }
                if (!strcmp(f[i], x_col)) xi = i;
                if (!strcmp(f[i], y_col)) yi = i;
            }
            columns = nf;
            if (xi < 0 || yi < 0) {
                char list[512] = "";
                for (int i = 0; i < nf; i++)
                    snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", i ? ", " : "", f[i]);
                rc = cli_usage_error("curves", "%s has no column '%s' (it has %s)", r->csv, xi < 0 ? x_col : y_col, list);
                goto done;
            }
            continue;
        }
        if (nf != columns) {
            rc = cli_usage_error("curves", "%s line %d: %d fields, the header has %d", r->csv, line_no,
                                 nf > MAX_COLUMNS ? MAX_COLUMNS + 1 : nf, columns);
            goto done;
        }
        double x = NAN, y = NAN;
        int bad = !parse_cell(f[xi], &x) ? xi : !parse_cell(f[yi], &y) ? yi : -1;
        if (bad >= 0) {
            char cell[40];
            snprintf(cell, sizeof cell, "%s", f[bad]);
            rc = cli_usage_error("curves", "%s line %d: '%s' is not a number (column %s)", r->csv, line_no, cell,
                                 bad == xi ? x_col : y_col);
            goto done;
        }
        if ((size_t)r->n == cap) {
            cap = cap ? 2 * cap : 64;
            double *nx = realloc(r->x, cap * sizeof *nx), *ny = nx ? realloc(r->y, cap * sizeof *ny) : NULL;
            if (nx) r->x = nx;
            if (ny) r->y = ny;
            if (!nx || !ny) {
                rc = (fprintf(stderr, "ins curves: out of memory\n"), CLI_EXIT_INTERNAL);
                goto done;
            }
        }
        r->x[r->n] = x, r->y[r->n] = y, r->n++;
    }
    if (!header) rc = cli_usage_error("curves", "%s is empty (expected a header step,seconds,iou_bbox,iou_surface)", r->csv);
    else if (r->n == 0) rc = cli_usage_error("curves", "%s has a header but no evaluation rows", r->csv);
done:
    free(text);
    return rc;
}

static void hex_colour(char *buf, const uint8_t rgb[3])
{
    snprintf(buf, 8, "#%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
}

int cmd_curves(int argc, char **argv)
{
    static const struct option opts[] = {{"run", required_argument, 0, 'r'},
                                         {"metric", required_argument, 0, 'm'},
                                         {"x", required_argument, 0, 'x'},
                                         {"title", required_argument, 0, 't'},
                                         {"size", required_argument, 0, 's'},
                                         {"out", required_argument, 0, 'o'},
                                         {"json", no_argument, 0, 'j'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *runs[MAX_RUNS], *metric = "iou_surface", *x_col = "seconds", *title = "Learning curves", *out = NULL;
    int nr = 0, json = 0, width = 960, height = 600;
    optind = 1;
    opterr = 0;
    for (int c; (c = getopt_long(argc, argv, "", opts, NULL)) != -1;) {
        switch (c) {
        case 'r':
            if (nr == MAX_RUNS) return cli_usage_error("curves", "at most %d --run", MAX_RUNS);
            runs[nr++] = optarg;
            break;
        case 'm': metric = optarg; break;
        case 'x':
            if (strcmp(optarg, "seconds") && strcmp(optarg, "step"))
                return cli_usage_error("curves", "--x must be seconds or step, not '%s'", optarg);
            x_col = optarg;
            break;
        case 't': title = optarg; break;
        case 's': {
            char tail;
            if (sscanf(optarg, "%dx%d%c", &width, &height, &tail) != 2 || width < 320 || height < 240 ||
                width > 4096 || height > 4096)
                return cli_usage_error("curves", "--size must be WxH from 320x240 to 4096x4096, not '%s'", optarg);
            break;
        }
        case 'o': out = optarg; break;
        case 'j': json = 1; break;
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        default: return cli_usage_error("curves", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("curves", "unexpected argument '%s'", argv[optind]);
    if (!nr) return cli_usage_error("curves", "at least one --run NAME=MODEL.safetensors is required");
    if (!out) return cli_usage_error("curves", "--out FIGURE.png is required");
    if (!cli_has_ext(out, ".png")) return cli_usage_error("curves", "--out must end in .png");
    if (!*metric || !strcmp(metric, "step") || !strcmp(metric, "seconds") || strchr(metric, ','))
        return cli_usage_error("curves", "--metric '%s' is not a metric (iou_surface, iou_bbox or another column)", metric);

    curve_run rs[MAX_RUNS];
    memset(rs, 0, sizeof rs);
    int rc = CLI_EXIT_OK;
    for (int i = 0; i < nr && !rc; i++) {
        const char *eq = strchr(runs[i], '='), *path = eq ? eq + 1 : runs[i];
        if (eq == runs[i] || !*path) {
            rc = cli_usage_error("curves", "--run '%s': expected NAME=MODEL.safetensors (or a .csv)", runs[i]);
            break;
        }
        if (eq) snprintf(rs[i].name, sizeof rs[i].name, "%.*s", (int)(eq - runs[i]), runs[i]);
        else run_default_name(rs[i].name, sizeof rs[i].name, path);
        for (int j = 0; j < i; j++)
            if (!strcmp(rs[i].name, rs[j].name)) rc = cli_usage_error("curves", "two runs are named '%s'", rs[i].name);
        if (!rc && !(rs[i].csv = run_csv_path(path))) rc = (fprintf(stderr, "ins curves: out of memory\n"), CLI_EXIT_INTERNAL);
        if (!rc) rc = read_run_csv(&rs[i], x_col, metric);
    }

    /* Time in the unit that keeps the numbers short. */
    double x_max = 0;
    for (int i = 0; i < nr && !rc; i++)
        for (int k = 0; k < rs[i].n; k++)
            if (isfinite(rs[i].x[k]) && rs[i].x[k] > x_max) x_max = rs[i].x[k];
    const char *unit = "s";
    double per = 1;
    if (!strcmp(x_col, "seconds") && x_max >= 7200) unit = "h", per = 3600;
    else if (!strcmp(x_col, "seconds") && x_max >= 300) unit = "min", per = 60;
    char x_label[64], y_label[160];
    if (!strcmp(x_col, "seconds")) snprintf(x_label, sizeof x_label, "training time (%s)", unit);
    else snprintf(x_label, sizeof x_label, "training step");
    snprintf(y_label, sizeof y_label, "%s", metric);
    for (size_t k = 0; k < sizeof known_metrics / sizeof *known_metrics; k++)
        if (!strcmp(metric, known_metrics[k].column)) snprintf(y_label, sizeof y_label, "%s", known_metrics[k].axis);

    ins_draw_series series[MAX_RUNS];
    int markers = 1;
    for (int i = 0; i < nr && !rc; i++) markers &= rs[i].n <= MARKER_MAX_ROWS;
    for (int i = 0; i < nr && !rc; i++) {
        for (int k = 0; k < rs[i].n; k++) rs[i].x[k] /= per;
        series[i] = (ins_draw_series){.name = rs[i].name, .x = rs[i].x, .y = rs[i].y, .n = rs[i].n,
                                      .line_width = 1.5f, .marker = markers ? -1 : 0};
    }
    ins_io_image8 im = {0};
    if (!rc) {
        ins_draw_line_chart chart = {.title = title, .x_label = x_label, .y_label = y_label, .series = series,
                                     .num_series = nr, .x_lo = 0, .x_hi = x_max / per};
        im = (ins_io_image8){malloc((size_t)width * height * 3), width, height, 3};
        if (!im.pixels) rc = (fprintf(stderr, "ins curves: out of memory\n"), CLI_EXIT_INTERNAL);
        else ins_draw_line_chart_render(&im, &chart);
    }
    if (!rc && ins_io_png_write(out, &im)) rc = cli_usage_error("curves", "%s", ins_io_last_error());
    if (!rc && json) {
        json_t *list = json_array();
        for (int i = 0; i < nr; i++) {
            uint8_t rgb[3];
            char hex[8];
            ins_draw_palette(i, rgb);
            hex_colour(hex, rgb);
            double last = NAN, max = NAN;
            for (int k = 0; k < rs[i].n; k++)
                if (isfinite(rs[i].y[k])) last = rs[i].y[k], max = isnan(max) || rs[i].y[k] > max ? rs[i].y[k] : max;
            json_array_append_new(list, json_pack("{sssssisssoso}", "name", rs[i].name, "csv", rs[i].csv, "rows",
                                                  rs[i].n, "color", hex, "last", isnan(last) ? json_null() : json_real(last),
                                                  "max", isnan(max) ? json_null() : json_real(max)));
        }
        json_t *o = json_pack("{sssisissssssssso}", "out", out, "width", width, "height", height, "metric", metric,
                              "x", x_col, "x_unit", !strcmp(x_col, "seconds") ? unit : "step", "title", title,
                              "runs", list);
        char *text = json_dumps(o, JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(9));
        puts(text);
        free(text);
        json_decref(o);
    }
    ins_io_image8_free(&im);
    for (int i = 0; i < nr; i++) free(rs[i].csv), free(rs[i].x), free(rs[i].y);
    return rc;
}
