/* ins render --mesh FILE.glb|FILE.ply|FILE.obj --out IMAGE.png [--size PX] [--views LIST]
 * A picture of a (textured) mesh without a window: the project's own rasteriser (draw/)
 * draws it from several directions side by side. */
#include "cli.h"

#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "ins_draw.h"
#include "ins_io.h"

static const char *help =
    "usage: ins render --mesh FILE.glb|FILE.ply|FILE.obj --out IMAGE.png [--size PX]\n"
    "                  [--views LIST]\n"
    "Draw a mesh (with its base-colour texture when the .glb has one) from several\n"
    "directions side by side, orthographic, shaded, into a PNG.\n"
    "  --size PX     side of each view in pixels (default 512; 64..4096)\n"
    "  --views LIST  comma-separated of front, back, left, right, top (default front,right,back)\n";

static const struct {
    const char *name;
    float from[3];
} views[] = {{"front", {0, 0, 1}}, {"back", {0, 0, -1}}, {"left", {-1, 0, 0}},
             {"right", {1, 0, 0}}, {"top", {0, 1, 0.001f}}};

#define MAX_VIEWS 8

static int parse_views(const char *list, int *idx)
{
    int n = 0;
    char buf[256];
    if (strlen(list) >= sizeof buf) return 0;
    strcpy(buf, list);
    char *save = NULL;
    for (char *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
        int k = -1;
        for (int v = 0; v < (int)(sizeof views / sizeof *views); v++)
            if (!strcmp(t, views[v].name)) k = v;
        if (k < 0 || n == MAX_VIEWS) return 0;
        idx[n++] = k;
    }
    return n;
}

/* The mesh to draw, its normals and its texture. A skinned glTF character is drawn as a
 * viewer shows it, in scene space (io reads characters so: standing, at true size); any
 * other glTF as its first mesh, also in scene space. The texture may be PNG or JPEG. */
static ins_io_status load(const char *path, ins_io_glb_mesh_data *g, ins_io_gltf_character *ch,
                          ins_io_image8 *tex, const ins_io_mesh **mesh, const float **normals)
{
    if (!cli_has_ext(path, ".glb") && !cli_has_ext(path, ".gltf")) {
        *mesh = &g->mesh;
        return ins_io_mesh_read(path, &g->mesh);
    }
    ins_io_gltf_counts counts = {0};
    if (cli_has_ext(path, ".glb") && ins_io_gltf_probe(path, &counts) == INS_IO_STATUS_OK && counts.skins > 0) {
        ins_io_status is = ins_io_gltf_character_read(path, NULL, ch);
        if (is) return is;
        *mesh = &ch->mesh;
        *normals = ch->normals;
        if (ch->texture.pixels && ch->mesh.uvs)
            *tex = (ins_io_image8){ch->texture.pixels, ch->texture.width, ch->texture.height, 4};
        return INS_IO_STATUS_OK;
    }
    ins_io_status is = ins_io_glb_mesh_read(path, g);
    if (is) return is;
    *mesh = &g->mesh;
    *normals = g->normals;
    if (!g->texture || !g->mesh.uvs) return INS_IO_STATUS_OK;
    return !strcmp(g->texture_mime, "image/jpeg") ? ins_io_jpeg_decode(g->texture, g->texture_size, tex) : ins_io_png_decode(g->texture, g->texture_size, tex);
}

int cmd_render(int argc, char **argv)
{
    static const struct option opts[] = {{"mesh", required_argument, 0, 'm'},
                                         {"out", required_argument, 0, 'o'},
                                         {"size", required_argument, 0, 's'},
                                         {"views", required_argument, 0, 'v'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *mesh_path = NULL, *out = NULL;
    long size = 512;
    int idx[MAX_VIEWS] = {0, 3, 1}, nv = 3;
    optind = 1;
    opterr = 0;
    for (int c; (c = getopt_long(argc, argv, "", opts, NULL)) != -1;) {
        switch (c) {
        case 'm': mesh_path = optarg; break;
        case 'o': out = optarg; break;
        case 's':
            if (!cli_parse_int(optarg, 64, 4096, &size)) return cli_usage_error("render", "--size must be an integer from 64 to 4096");
            break;
        case 'v':
            if (!(nv = parse_views(optarg, idx)))
                return cli_usage_error("render", "--views must list up to %d of front, back, left, right, top", MAX_VIEWS);
            break;
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        default: return cli_usage_error("render", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("render", "unexpected argument '%s'", argv[optind]);
    if (!mesh_path || !out) return cli_usage_error("render", "--mesh and --out are required");
    if (!cli_has_ext(out, ".png")) return cli_usage_error("render", "--out must end in .png");

    ins_io_glb_mesh_data g = {0};
    ins_io_gltf_character ch = {0};
    ins_io_image8 tex = {0};
    const ins_io_mesh *m = &g.mesh;
    const float *normals = NULL;
    ins_io_status is = load(mesh_path, &g, &ch, &tex, &m, &normals);
    if (is) {
        ins_io_gltf_character_free(&ch);
        ins_io_glb_mesh_data_free(&g);
        return fprintf(stderr, "ins render: %s\n", ins_io_last_error()), CLI_EXIT_USAGE;
    }
    float lo[3], hi[3];
    for (int a = 0; a < 3; a++) lo[a] = hi[a] = m->positions[a];
    for (size_t i = 1; i < m->num_vertices; i++)
        for (int a = 0; a < 3; a++)
            lo[a] = fminf(lo[a], m->positions[3 * i + a]), hi[a] = fmaxf(hi[a], m->positions[3 * i + a]);

    int S = (int)size, rc = 0;
    ins_io_image8 img = {calloc((size_t)S * S * nv * 3, 1), S * nv, S, 3};
    float *depth = malloc(sizeof(float) * (size_t)S * S);
    ins_io_image8 cell = {malloc((size_t)S * S * 3), S, S, 3};
    if (!img.pixels || !depth || !cell.pixels) {
        rc = (fprintf(stderr, "ins render: out of memory\n"), CLI_EXIT_INTERNAL);
        goto done;
    }
    ins_draw_mesh dm = {m->positions, normals, NULL, tex.pixels ? m->uvs : NULL, tex.pixels ? &tex : NULL,
                        m->faces, m->num_vertices, m->num_faces};
    for (int v = 0; v < nv; v++) {
        memset(cell.pixels, 255, (size_t)S * S * 3); /* white background */
        ins_draw_depth_clear(depth, S, S);
        ins_draw_camera cam;
        ins_draw_camera_frame_box(&cam, lo, hi, views[idx[v]].from, S, S, 0.95f);
        ins_draw_mesh_render(&cell, depth, &cam, &dm, NULL);
        ins_draw_label(&cell, 6, 4, &(ins_draw_label_style){.size = 15}, (const uint8_t[3]){60, 60, 60}, views[idx[v]].name);
        for (int y = 0; y < S; y++)
            memcpy(img.pixels + ((size_t)y * img.width + (size_t)v * S) * 3, cell.pixels + (size_t)y * S * 3, (size_t)S * 3);
    }
    if (ins_io_png_write(out, &img)) rc = (fprintf(stderr, "ins render: %s\n", ins_io_last_error()), CLI_EXIT_USAGE);
done:
    free(img.pixels);
    free(cell.pixels);
    free(depth);
    if (!ch.texture.pixels) ins_io_image8_free(&tex); /* else tex borrows ch's pixels */
    ins_io_gltf_character_free(&ch);
    ins_io_glb_mesh_data_free(&g);
    return rc;
}
