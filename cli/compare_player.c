/* The files of report.html's player: each column's mesh of each compared frame, then the
 * list of them and three.js for the page (compare_report_html.h). */
#include "compare_report_html.h"

#include <errno.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "ins_io.h"
#include "ins_texprop.h"

#define NAME_MAX_LEN 64

struct compare_player {
    char *out_dir;
    int ncols;
    char (*names)[NAME_MAX_LEN];  /* shown above each column */
    char (*folders)[NAME_MAX_LEN + 16]; /* under player/: "0-ground-truth", "1-NAME", ... */
    int *frames, nf;
    double fps;
    json_t *manifest;           /* compare_player_finish's list, for the page */
};

/* A folder name from a method's name: its index first (so names cannot clash), then the
 * name with anything but letters, digits, '-' and '_' as '_'. */
static void folder_name(char *buf, size_t size, int column, const char *name)
{
    int k = snprintf(buf, size, "%d-", column);
    for (const char *c = name; *c && (size_t)k + 1 < size; c++)
        buf[k++] = ((*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9') || *c == '-')
                       ? *c
                       : '_';
    buf[k] = '\0';
}

static ins_status make_dir(const char *path)
{
    if (mkdir(path, 0777) != 0 && errno != EEXIST) return ins_fail(INS_ERR_IO, "cannot create %s: %s", path, strerror(errno));
    return INS_OK;
}

void compare_player_free(compare_player *p)
{
    if (!p) return;
    json_decref(p->manifest);
    free(p->out_dir), free(p->names), free(p->folders), free(p->frames);
    free(p);
}

ins_status compare_player_create(compare_player **out, const char *out_dir, const char *const *method_names, int nm,
                                 const int *frames, int nf, double fps)
{
    *out = NULL;
    compare_player *p = calloc(1, sizeof *p);
    if (!p) return ins_fail(INS_ERR_NOMEM, "out of memory");
    p->ncols = nm + 1;
    p->nf = nf;
    p->fps = fps > 0 ? fps : 10;
    p->out_dir = strdup(out_dir);
    p->names = calloc((size_t)p->ncols, sizeof *p->names);
    p->folders = calloc((size_t)p->ncols, sizeof *p->folders);
    p->frames = malloc(sizeof(int) * (size_t)nf);
    if (!p->out_dir || !p->names || !p->folders || !p->frames) {
        compare_player_free(p);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    memcpy(p->frames, frames, sizeof(int) * (size_t)nf);
    for (int c = 0; c < p->ncols; c++) {
        snprintf(p->names[c], sizeof p->names[c], "%s", c ? method_names[c - 1] : "ground truth");
        folder_name(p->folders[c], sizeof p->folders[c], c, c ? method_names[c - 1] : "ground-truth");
    }
    char path[4400];
    snprintf(path, sizeof path, "%s/player", out_dir);
    ins_status s = make_dir(path);
    for (int c = 0; !s && c < p->ncols; c++) {
        snprintf(path, sizeof path, "%s/player/%s", out_dir, p->folders[c]);
        s = make_dir(path);
    }
    if (s) compare_player_free(p);
    else *out = p;
    return s;
}

/* The file of (column, frame), relative to the output folder. */
static void frame_file(const compare_player *p, int column, int frame, char *buf, size_t size)
{
    snprintf(buf, size, "player/%s/%06d.glb", p->folders[column], frame);
}

ins_status compare_player_frame(const compare_player *p, int column, int frame, const float *positions,
                                const float *colors, size_t num_vertices, const uint32_t *faces, size_t num_faces)
{
    char rel[256], path[4400];
    frame_file(p, column, frame, rel, sizeof rel);
    snprintf(path, sizeof path, "%s/%s", p->out_dir, rel);
    ins_io_glb_mesh mesh = {.positions = positions, .colors = colors, .faces = faces, .num_vertices = num_vertices,
                            .num_faces = num_faces};
    /* Edgebreaker: the smallest files, and nothing here needs vertex order kept. */
    const ins_io_draco_options draco = {.method = INS_IO_DRACO_METHOD_EDGEBREAKER};
    ins_io_status is = ins_io_glb_draco_write(path, &mesh, &draco);
    if (is) return ins_fail(is == INS_IO_STATUS_NO_MEMORY ? INS_ERR_NOMEM : INS_ERR_IO, "%s", ins_io_last_error());
    return INS_OK;
}

ins_status compare_player_finish(compare_player *p, const char *three_dir, uint64_t *bytes)
{
    *bytes = 0;
    ins_status s = ins_texprop_viewer_three_write(p->out_dir, three_dir, bytes);
    if (s) return s;
    json_t *m = json_object(), *frames = json_array(), *columns = json_array();
    for (int k = 0; k < p->nf; k++) json_array_append_new(frames, json_integer(p->frames[k]));
    for (int c = 0; c < p->ncols; c++) {
        json_t *files = json_array();
        for (int k = 0; k < p->nf; k++) {
            char rel[256], path[4400];
            struct stat st;
            frame_file(p, c, p->frames[k], rel, sizeof rel);
            snprintf(path, sizeof path, "%s/%s", p->out_dir, rel);
            if (stat(path, &st) == 0) {
                json_array_append_new(files, json_string(rel));
                *bytes += (uint64_t)st.st_size;
            } else {
                json_array_append_new(files, json_null());
            }
        }
        json_t *name = json_string(p->names[c]); /* NULL when not UTF-8: the folder's name then */
        json_array_append_new(columns, json_pack("{s:o, s:o}", "name", name ? name : json_string(p->folders[c]), "files", files));
    }
    json_object_set_new(m, "frames", frames);
    json_object_set_new(m, "fps", json_real(p->fps));
    json_object_set_new(m, "columns", columns);
    json_decref(p->manifest);
    p->manifest = m;
    return INS_OK;
}

char *compare_player_manifest_json(const compare_player *p)
{
    return p->manifest ? json_dumps(p->manifest, JSON_COMPACT | JSON_PRESERVE_ORDER | JSON_ESCAPE_SLASH) : NULL;
}
