/* ins extract --model MODEL.safetensors --res R --out FILE.ply|FILE.obj [--data DIR]
 *             [--bbox X0,Y0,Z0,X1,Y1,Z1] [--json]
 * The canonical mesh: marching cubes, coarse to fine, on the occupancy network (SPEC 7). */
#include "cli.h"

#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <time.h>
#include <unistd.h>

#include "ins_io.h"
#include "ins_mesher.h"
#include "ins_train.h"

/* Bisection steps along each vertex's edge on the network: sub-voxel vertex positions. */
#define REFINE_STEPS 4

static const char *help =
    "usage: ins extract --model MODEL.safetensors --res R --out FILE.ply|FILE.obj [--data DIR]\n"
    "                   [--bbox X0,Y0,Z0,X1,Y1,Z1] [--json]\n"
    "Extract the canonical mesh once, by marching cubes on the occupancy network, evaluating\n"
    "the network only near the surface (coarse to fine).\n"
    "  --res R      cells along the longest side of the box (e.g. 256)\n"
    "  --data DIR   take the box from the dataset's rest mesh (grown by 10%)\n"
    "  --bbox ...   the box in canonical space (default: the rest skeleton, generously grown)\n"
    "  --keep-all   keep every connected component (default: only the largest)\n"
    "  --json       one JSON object on standard output\n"
    "Not yet: .glb output, --decimate and --texture (come with the canonical-mesh work).\n";

typedef struct {
    const ins_model *m;
    ins_real *buf;
    int cap;
    int failed;
    float lo[3], hi[3]; /* the grid's box: its faces count as outside, so the mesh closes */
} field_ctx;

/* A logit well below the level, for the samples on the box's faces. */
#define OUTSIDE_LOGIT (-20.0f)

static int eval_occupancy(void *p, const float *points, int n, float *values)
{
    field_ctx *c = p;
    if (n > c->cap) {
        free(c->buf);
        c->buf = malloc(sizeof(ins_real) * n);
        c->cap = c->buf ? n : 0;
        if (!c->buf) return 1;
    }
    ins_real *xc = malloc(sizeof(ins_real) * 3 * n);
    if (!xc) return 1;
    for (int i = 0; i < 3 * n; i++) xc[i] = points[i];
    ins_status s = ins_occupancy(c->m, NULL, xc, n, c->buf);
    free(xc);
    if (s) {
        c->failed = 1;
        return 1;
    }
    for (int i = 0; i < n; i++) {
        const float *p3 = points + 3 * i;
        int face = 0;
        for (int a = 0; a < 3; a++) face |= p3[a] <= c->lo[a] || p3[a] >= c->hi[a];
        values[i] = face ? OUTSIDE_LOGIT : (float)c->buf[i];
    }
    return 0;
}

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

/* The rest skeleton's box grown by half its diagonal plus 0.2 units: room for the flesh
 * around the joints of a body in metres. */
static void skeleton_box(const ins_model *m, float *lo, float *hi)
{
    const float *j = ins_model_rest_joints(m);
    int J = ins_model_config(m)->n_bones;
    for (int a = 0; a < 3; a++) lo[a] = hi[a] = j[a];
    for (int b = 1; b < J; b++)
        for (int a = 0; a < 3; a++) lo[a] = fminf(lo[a], j[3 * b + a]), hi[a] = fmaxf(hi[a], j[3 * b + a]);
    double d = 0;
    for (int a = 0; a < 3; a++) d += (hi[a] - lo[a]) * (hi[a] - lo[a]);
    float grow = (float)(0.5 * sqrt(d) + 0.2);
    for (int a = 0; a < 3; a++) lo[a] -= grow, hi[a] += grow;
}

static ins_status dataset_box(const char *dir, float *lo, float *hi)
{
    ins_dataset *d;
    ins_status s = ins_dataset_open(&d, dir);
    if (s) return s;
    float *p, *w;
    int n;
    s = ins_dataset_rest_skin(d, &p, &w, &n);
    ins_dataset_free(d);
    if (s) return s;
    for (int a = 0; a < 3; a++) lo[a] = hi[a] = p[a];
    for (int i = 1; i < n; i++)
        for (int a = 0; a < 3; a++) lo[a] = fminf(lo[a], p[3 * i + a]), hi[a] = fmaxf(hi[a], p[3 * i + a]);
    for (int a = 0; a < 3; a++) {
        float g = 0.05f * (hi[a] - lo[a]) + 1e-3f;
        lo[a] -= g, hi[a] += g;
    }
    free(p);
    free(w);
    return INS_OK;
}

static uint32_t find_root(uint32_t *parent, uint32_t v)
{
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
}

/* Keeps the connected component with the most triangles (marching cubes on a network
 * that is not yet trained well leaves small detached blobs), reindexing the vertices.
 * Returns 0 when out of memory. */
static int keep_largest_component(ins_mc_mesh *m)
{
    size_t nv = m->n_vertices, nt = m->n_triangles;
    uint32_t *parent = malloc(sizeof(uint32_t) * (nv ? nv : 1)), *count = calloc(nv ? nv : 1, sizeof(uint32_t));
    uint32_t *remap = malloc(sizeof(uint32_t) * (nv ? nv : 1));
    if (!parent || !count || !remap) {
        free(parent), free(count), free(remap);
        return 0;
    }
    for (size_t v = 0; v < nv; v++) parent[v] = (uint32_t)v;
    for (size_t t = 0; t < nt; t++)
        for (int k = 1; k < 3; k++) {
            uint32_t a = find_root(parent, m->triangles[3 * t]), b = find_root(parent, m->triangles[3 * t + k]);
            if (a != b) parent[a < b ? b : a] = a < b ? a : b;
        }
    uint32_t best = 0;
    for (size_t t = 0; t < nt; t++) {
        uint32_t r = find_root(parent, m->triangles[3 * t]);
        if (++count[r] > count[best]) best = r;
    }
    size_t kv = 0, kt = 0;
    for (size_t v = 0; v < nv; v++) {
        remap[v] = UINT32_MAX;
        if (find_root(parent, (uint32_t)v) == best) {
            remap[v] = (uint32_t)kv;
            memmove(m->vertices + 3 * kv, m->vertices + 3 * v, sizeof(float) * 3);
            kv++;
        }
    }
    for (size_t t = 0; t < nt; t++) {
        if (remap[m->triangles[3 * t]] == UINT32_MAX) continue;
        for (int k = 0; k < 3; k++) m->triangles[3 * kt + k] = remap[m->triangles[3 * t + k]];
        kt++;
    }
    m->n_vertices = kv;
    m->n_triangles = kt;
    free(parent), free(count), free(remap);
    return 1;
}

static int has_ext(const char *path, const char *ext)
{
    size_t n = strlen(path), e = strlen(ext);
    return n > e && strcasecmp(path + n - e, ext) == 0;
}

int cmd_extract(int argc, char **argv)
{
    static const struct option opts[] = {{"model", required_argument, 0, 'm'},
                                         {"res", required_argument, 0, 'r'},
                                         {"out", required_argument, 0, 'o'},
                                         {"data", required_argument, 0, 'd'},
                                         {"bbox", required_argument, 0, 'b'},
                                         {"json", no_argument, 0, 'j'},
                                         {"keep-all", no_argument, 0, 'k'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *model = NULL, *out = NULL, *data = NULL, *bbox = NULL;
    int keep_all = 0;
    long res = 0;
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
        case 'r':
            if (!cli_parse_int(optarg, 8, 2048, &res)) return cli_usage_error("extract", "--res must be an integer from 8 to 2048");
            break;
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        default: return cli_usage_error("extract", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("extract", "unexpected argument '%s'", argv[optind]);
    if (!model || !out || !res) return cli_usage_error("extract", "--model, --res and --out are required");
    if (has_ext(out, ".glb")) return cli_usage_error("extract", ".glb output is not implemented yet: write .ply or .obj");
    if (!has_ext(out, ".ply") && !has_ext(out, ".obj"))
        return cli_usage_error("extract", "--out must end in .ply or .obj");
    float lo[3], hi[3];
    if (bbox && !parse_bbox(bbox, lo, hi)) return cli_usage_error("extract", "--bbox must be six numbers X0,Y0,Z0,X1,Y1,Z1 with X1>X0, Y1>Y0, Z1>Z0");
    ins_model *m;
    ins_status s;
    if ((s = ins_checkpoint_load(&m, model))) return cli_status_error("extract", s);
    if (!bbox && data && (s = dataset_box(data, lo, hi))) {
        ins_model_free(m);
        return cli_status_error("extract", s);
    }
    if (!bbox && !data) skeleton_box(m, lo, hi);
    float side = fmaxf(hi[0] - lo[0], fmaxf(hi[1] - lo[1], hi[2] - lo[2])), h = side / (float)res;
    ins_mc_grid g;
    for (int a = 0; a < 3; a++) {
        g.dims[a] = (int)ceilf((hi[a] - lo[a]) / h) + 1;
        g.origin[a] = lo[a];
        g.spacing[a] = h;
    }
    field_ctx ctx = {m, NULL, 0, 0, {0}, {0}};
    for (int a = 0; a < 3; a++) {
        ctx.lo[a] = g.origin[a];
        ctx.hi[a] = g.origin[a] + g.spacing[a] * (float)(g.dims[a] - 1);
    }
    ins_mc_options mo = {.refine_steps = REFINE_STEPS};
    ins_mc_stats st = {0};
    ins_mc_mesh mesh = {0};
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    if (isatty(2)) fprintf(stderr, "  extracting %dx%dx%d...\n", g.dims[0], g.dims[1], g.dims[2]);
    ins_mc_status ms = ins_mc_mesh_field(&mesh, eval_occupancy, &ctx, &g, &mo, &st);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double secs = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    int rc = 0;
    if (ms) rc = ctx.failed ? cli_status_error("extract", INS_ERR_INVALID)
                            : (fprintf(stderr, "ins extract: %s\n", ins_mc_last_error()), CLI_EXIT_INTERNAL);
    if (!rc && mesh.n_triangles == 0)
        rc = cli_usage_error("extract", "the model has no surface inside the box: train longer, or give --bbox or --data");
    if (!rc && !keep_all && !keep_largest_component(&mesh)) rc = cli_status_error("extract", ins_fail(INS_ERR_NOMEM, "out of memory"));
    ins_mc_edge_report rep = {0};
    int64_t comps = 0;
    if (!rc && (ins_mc_check_watertight(&rep, mesh.triangles, mesh.n_triangles, mesh.n_vertices) ||
                ins_mc_count_components(&comps, mesh.triangles, mesh.n_triangles, mesh.n_vertices)))
        rc = (fprintf(stderr, "ins extract: %s\n", ins_mc_last_error()), CLI_EXIT_INTERNAL);
    if (!rc) {
        ins_io_mesh om = {mesh.vertices, NULL, mesh.triangles, mesh.n_vertices, mesh.n_triangles};
        if (ins_io_mesh_write(out, &om)) rc = (fprintf(stderr, "ins extract: %s\n", ins_io_last_error()), CLI_EXIT_USAGE);
    }
    if (!rc) {
        json_t *o = json_pack("{sIsIsIsbsfsI}", "vertices", (json_int_t)mesh.n_vertices, "faces",
                              (json_int_t)mesh.n_triangles, "components", (json_int_t)comps, "watertight",
                              rep.watertight, "seconds", secs, "field_evaluations",
                              (json_int_t)(st.n_evals + st.n_refine_evals));
        if (json) {
            char *t = json_dumps(o, JSON_PRESERVE_ORDER);
            puts(t);
            free(t);
        } else if (isatty(2)) {
            fprintf(stderr, "ins extract: %s: %zu vertices, %zu faces, %lld components, %s, %.2f s, %lld field evaluations\n",
                    out, mesh.n_vertices, mesh.n_triangles, (long long)comps, rep.watertight ? "watertight" : "NOT watertight",
                    secs, (long long)(st.n_evals + st.n_refine_evals));
        }
        json_decref(o);
    }
    ins_mc_mesh_free(&mesh);
    free(ctx.buf);
    ins_model_free(m);
    return rc;
}
