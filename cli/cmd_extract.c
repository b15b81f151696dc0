/* ins extract --model MODEL.safetensors --res R [--decimate VERTS]
 *             [--texture none|checker|transfer:FILE.glb|transfer:DATASET_DIR] [--texture-size PX]
 *             --out FILE.glb|FILE.ply|FILE.obj [--json]
 * The canonical mesh, once: marching cubes, coarse to fine, on the occupancy network
 * (SPEC 7), cleaned (largest component, degenerate faces, optional decimation), then
 * UV-mapped and textured (extract_texture.c). */
#include "cli.h"

#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <time.h>
#include <unistd.h>

#include "extract_texture.h"
#include "ins_baseline.h"
#include "ins_io.h"
#include "ins_mesher.h"
#include "ins_train.h"

static const char *help =
    "usage: ins extract --model MODEL.safetensors --res R [--decimate VERTS]\n"
    "                   [--texture none|checker|transfer:FILE.glb|transfer:DATASET_DIR]\n"
    "                   [--texture-size PX] --out FILE.glb|FILE.ply|FILE.obj [--json]\n"
    "Extract the canonical mesh once, by marching cubes on the occupancy network, evaluating\n"
    "the network only near the surface (coarse to fine); keep its largest piece, drop\n"
    "degenerate faces, and optionally decimate and texture it.\n"
    "  --res R             cells along the longest side of the box (e.g. 256)\n"
    "  --decimate VERTS    reduce to about VERTS vertices (quadric decimation, stays closed)\n"
    "  --texture T         none (default); checker: a labelled checker of numbered patches to\n"
    "                      follow across frames; transfer:FILE.glb: the skinned character's own\n"
    "                      texture; transfer:DIR: a dataset's rest texture (rest/texture.png)\n"
    "                      through the closest point of its rest surface\n"
    "  --texture-size PX   texture side in texels (default 1024; 64..8192)\n"
    "  --out FILE          .glb (binary glTF, textured), .ply or .obj (with UVs when textured);\n"
    "                      a texture also goes beside it as FILE.texture.png (8-bit sRGB)\n"
    "                      and FILE.texture.exr (linear float)\n"
    "  --data DIR          take the box from the dataset's rest mesh (grown by 10%)\n"
    "  --bbox ...          X0,Y0,Z0,X1,Y1,Z1: the box in canonical space (default: the rest\n"
    "                      skeleton grown by the body's reach, measured in training)\n"
    "  --keep-all          keep every connected component (default: only the largest)\n"
    "  --progress          progress on standard error even when it is not a terminal\n"
    "  --json              one JSON object on standard output\n"
    "A textured mesh is cut along its UV charts' seams (one UV per vertex); \"watertight\" and\n"
    "\"components\" describe the surface before the cut.\n";

static int parse_bbox(const char *s, float *lo, float *hi)
{
    double v[6];
    char tail;
    if (sscanf(s, "%lf,%lf,%lf,%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &tail) != 6) return 0;
    for (int a = 0; a < 3; a++) {
        if (!isfinite(v[a]) || !isfinite(v[a + 3]) || !(v[a + 3] > v[a])) return 0;
        lo[a] = (float)v[a], hi[a] = (float)v[a + 3];
    }
    return 1;
}

static ins_status dataset_box(const char *dir, float *lo, float *hi)
{
    ins_dataset *d;
    ins_status s = ins_dataset_open(&d, dir);
    if (s) return s;
    float *p;
    int n;
    s = ins_dataset_rest_points(d, &p, &n);
    ins_dataset_free(d);
    if (s) return s;
    ins_baseline_rest_box(p, n, lo, hi);
    free(p);
    return INS_OK;
}


/* What was written, for the JSON and the terminal line. */
typedef struct {
    size_t vertices, faces;
    int64_t components;
    int watertight;
    char *png, *exr;
    ins_atlas_stats atlas;
    int textured;
} extract_result;

/* Cleans the marching-cubes mesh, textures it if asked and writes it. */
static int write_mesh(extract_result *r, ins_io_mesh *mesh, const char *out, int keep_all, long decimate,
                      extract_texture_kind tex, const char *tex_source, int tex_size, int progress)
{
    ins_io_clean_options co = {.target_vertices = (size_t)decimate, .keep_all_components = keep_all};
    if (progress && decimate) fprintf(stderr, "  decimating to about %ld vertices...\n", decimate);
    if (ins_io_mesh_clean(mesh, &co, NULL))
        return fprintf(stderr, "ins extract: %s\n", ins_io_last_error()), CLI_EXIT_INTERNAL;
    ins_mc_edge_report rep = {0};
    if (ins_mc_check_watertight(&rep, mesh->faces, mesh->num_faces, mesh->num_vertices) ||
        ins_mc_count_components(&r->components, mesh->faces, mesh->num_faces, mesh->num_vertices))
        return fprintf(stderr, "ins extract: %s\n", ins_mc_last_error()), CLI_EXIT_INTERNAL;
    r->watertight = rep.watertight;

    /* Normals on the closed surface, so the UV cut leaves no shading seam. */
    float *normals = malloc(sizeof(float) * 3 * mesh->num_vertices);
    if (!normals || ins_io_mesh_normals(normals, mesh)) {
        free(normals);
        return fprintf(stderr, "ins extract: out of memory\n"), CLI_EXIT_INTERNAL;
    }
    extract_texture t = {0};
    int rc = 0;
    ins_status st = INS_OK;
    ins_io_mesh w = *mesh; /* what is written: the mesh, or its atlas */
    float *wn = normals;
    if (tex != EXTRACT_TEXTURE_NONE) {
        if (progress) fprintf(stderr, "  UV atlas and %s texture (%d px)...\n", tex == EXTRACT_TEXTURE_CHECKER ? "checker" : "transferred", tex_size);
        st = extract_texture_make(&t, mesh, tex, tex_source, tex_size);
        if (!st) {
            w = (ins_io_mesh){t.atlas.positions, t.atlas.uvs, t.atlas.faces, t.atlas.num_vertices, t.atlas.num_faces};
            wn = malloc(sizeof(float) * 3 * w.num_vertices);
            if (!wn) st = ins_fail(INS_ERR_NOMEM, "out of memory");
            for (size_t i = 0; wn && i < w.num_vertices; i++)
                memcpy(wn + 3 * i, normals + 3 * (size_t)t.atlas.source_vertex[i], sizeof(float) * 3);
            r->atlas = t.atlas.stats;
            r->textured = 1;
        }
        if (!st) st = extract_texture_write_images(&t, out, &r->png, &r->exr);
        if (st) rc = cli_status_error("extract", st);
    }
    if (!rc && cli_has_ext(out, ".glb")) {
        ins_io_buffer png = {0};
        if (r->textured && ins_io_png_encode(&png, &t.image)) {
            rc = (fprintf(stderr, "ins extract: %s\n", ins_io_last_error()), CLI_EXIT_INTERNAL);
        } else {
            ins_io_glb_mesh g = {.positions = w.positions, .normals = wn, .uvs = w.uvs, .faces = w.faces,
                                 .num_vertices = w.num_vertices, .num_faces = w.num_faces,
                                 .texture_png = png.data, .texture_png_size = png.size};
            if (ins_io_glb_write(out, &g)) rc = (fprintf(stderr, "ins extract: %s\n", ins_io_last_error()), CLI_EXIT_USAGE);
        }
        ins_io_buffer_free(&png);
    } else if (!rc && ins_io_mesh_write(out, &w)) {
        rc = (fprintf(stderr, "ins extract: %s\n", ins_io_last_error()), CLI_EXIT_USAGE);
    }
    r->vertices = w.num_vertices;
    r->faces = w.num_faces;
    if (wn != normals) free(wn);
    free(normals);
    extract_texture_free(&t);
    return rc;
}

int cmd_extract(int argc, char **argv)
{
    static const struct option opts[] = {{"model", required_argument, 0, 'm'},
                                         {"res", required_argument, 0, 'r'},
                                         {"out", required_argument, 0, 'o'},
                                         {"data", required_argument, 0, 'd'},
                                         {"bbox", required_argument, 0, 'b'},
                                         {"decimate", required_argument, 0, 'D'},
                                         {"texture", required_argument, 0, 't'},
                                         {"texture-size", required_argument, 0, 's'},
                                         {"json", no_argument, 0, 'j'},
                                         {"keep-all", no_argument, 0, 'k'},
                                         {"progress", no_argument, 0, 'P'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *model = NULL, *out = NULL, *data = NULL, *bbox = NULL, *tex_source = NULL;
    extract_texture_kind tex = EXTRACT_TEXTURE_NONE;
    int keep_all = 0, progress = isatty(2);
    long res = 0, decimate = 0, tex_size = 1024;
    int json = 0, c;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'm': model = optarg; break;
        case 'o': out = optarg; break;
        case 'd': data = optarg; break;
        case 'b': bbox = optarg; break;
        case 'j': json = 1; break;
        case 'k': keep_all = 1; break;
        case 'P': progress = 1; break;
        case 'r':
            if (!cli_parse_int(optarg, 8, 2048, &res)) return cli_usage_error("extract", "--res must be an integer from 8 to 2048");
            break;
        case 'D':
            if (!cli_parse_int(optarg, 100, 100000000, &decimate)) return cli_usage_error("extract", "--decimate must be a vertex count from 100 up");
            break;
        case 's':
            if (!cli_parse_int(optarg, 64, 8192, &tex_size)) return cli_usage_error("extract", "--texture-size must be an integer from 64 to 8192");
            break;
        case 't':
            if (!extract_texture_parse(optarg, &tex, &tex_source))
                return cli_usage_error("extract", "--texture must be none, checker, transfer:FILE.glb or transfer:DATASET_DIR, not '%s'", optarg);
            break;
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        default: return cli_usage_error("extract", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("extract", "unexpected argument '%s'", argv[optind]);
    if (!model || !out || !res) return cli_usage_error("extract", "--model, --res and --out are required");
    if (!cli_has_ext(out, ".glb") && !cli_has_ext(out, ".ply") && !cli_has_ext(out, ".obj"))
        return cli_usage_error("extract", "--out must end in .glb, .ply or .obj");
    float lo[3], hi[3];
    if (bbox && !parse_bbox(bbox, lo, hi)) return cli_usage_error("extract", "--bbox must be six numbers X0,Y0,Z0,X1,Y1,Z1 with X1>X0, Y1>Y0, Z1>Z0");
    ins_model *m;
    ins_status s;
    if ((s = ins_checkpoint_load(&m, model))) return cli_status_error("extract", s);
    if (!bbox && data && (s = dataset_box(data, lo, hi))) {
        ins_model_free(m);
        return cli_status_error("extract", s);
    }
    if (!bbox && !data) ins_baseline_skeleton_box(m, lo, hi);
    ins_mc_stats st = {0};
    ins_mc_mesh mesh = {0};
    int dims[3] = {0};
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    if (progress) fprintf(stderr, "  extracting at %ld cells along the longest side...\n", res);
    int rc = 0;
    if ((s = ins_baseline_extract_canonical(&mesh, &st, dims, m, lo, hi, (int)res)))
        rc = s == INS_ERR_INVALID ? cli_status_error("extract", s) : (fprintf(stderr, "ins extract: %s\n", ins_last_error()), CLI_EXIT_INTERNAL);
    if (!rc && mesh.n_triangles == 0)
        rc = cli_usage_error("extract", "the model has no surface inside the box: train longer, or give --bbox or --data");
    /* The mesher's arrays move into an io mesh (both malloc'd) for clean-up and writing. */
    ins_io_mesh om = {mesh.vertices, NULL, mesh.triangles, mesh.n_vertices, mesh.n_triangles};
    mesh = (ins_mc_mesh){0};
    extract_result r = {0};
    if (!rc) rc = write_mesh(&r, &om, out, keep_all, decimate, tex, tex_source, (int)tex_size, progress);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double secs = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    if (!rc) {
        long long evals = (long long)(st.n_evals + st.n_refine_evals);
        json_t *o = json_pack("{sIsIsIsbsfsI}", "vertices", (json_int_t)r.vertices, "faces", (json_int_t)r.faces,
                              "components", (json_int_t)r.components, "watertight", r.watertight, "seconds", secs,
                              "field_evaluations", (json_int_t)evals);
        json_object_set_new(o, "grid_points", json_integer((json_int_t)dims[0] * dims[1] * dims[2]));
        if (r.textured) {
            json_object_set_new(o, "texture_png", json_string(r.png));
            json_object_set_new(o, "texture_exr", json_string(r.exr));
            json_object_set_new(o, "atlas", json_pack("{sisfsfsfsI}", "charts", r.atlas.num_charts, "used_fraction",
                                                      r.atlas.used_fraction, "stretch_l2", r.atlas.stretch_l2,
                                                      "stretch_l2_max", r.atlas.stretch_l2_max, "flipped_faces",
                                                      (json_int_t)r.atlas.flipped_faces));
        }
        if (json) {
            char *t = json_dumps(o, JSON_PRESERVE_ORDER);
            puts(t);
            free(t);
        }
        if (progress)
            fprintf(stderr, "ins extract: %s: %zu vertices, %zu faces, %lld components, %s, %.2f s, %lld field evaluations\n",
                    out, r.vertices, r.faces, (long long)r.components, r.watertight ? "watertight" : "NOT watertight",
                    secs, evals);
        json_decref(o);
    }
    free(r.png);
    free(r.exr);
    ins_io_mesh_free(&om);
    ins_model_free(m);
    return rc;
}
