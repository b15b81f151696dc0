/* mc_bench: ins_mesher against scikit-image's marching cubes on the same sampled grid.
 *
 *   mc_bench [--n N] [--field gyroid|torus] [--repeats R] [--raw FILE] [--script PATH]
 *            [--python PATH]
 *
 * Samples the field on N^3 points over [-1, 1]^3 (default 256, gyroid: a gyroid labyrinth
 * of period 0.5 clipped by a ball of radius 0.9) into a raw float32 file (FILE, or a
 * temporary one that is removed), meshes it with ins_mc_mesh_grid on 1 thread and on
 * OpenMP's default thread count, meshes the field itself coarse to fine with
 * ins_mc_mesh_field (callback, so it includes the field's evaluations), then runs
 * `PYTHON mc_skimage.py FILE N N N 0` (default /usr/bin/python3 and the script next to
 * this file) in the same run. Prints a table: method, seconds (best of R, default 3;
 * meshing only, the array already in memory), vertices, triangles, field evaluations and
 * the speed-up over scikit-image (its seconds over the row's). */
#include "ins_mesher.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

typedef struct {
    int torus;
} bench_field;

static double field_value(const bench_field *f, double x, double y, double z)
{
    if (f->torus) {
        double rho = sqrt(x * x + y * y) - 0.6;
        return 0.25 - sqrt(rho * rho + z * z);
    }
    double w = 2 * M_PI / 0.5;
    double g = sin(w * x) * cos(w * y) + sin(w * y) * cos(w * z) + sin(w * z) * cos(w * x);
    double ball = w * (0.9 - sqrt(x * x + y * y + z * z));
    return g < ball ? g : ball;
}

static int field_eval(void *ctx, const float *p, int n, float *v)
{
    for (int i = 0; i < n; i++)
        v[i] = (float)field_value(ctx, p[3 * i], p[3 * i + 1], p[3 * i + 2]);
    return 0;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct {
    const char *method;
    double seconds;
    size_t vertices, triangles;
    long long evals; /* -1: not applicable */
} row;

static int run_mesher(row *r, const float *values, const ins_mc_grid *g, bench_field *f,
                      int threads, int callback, int repeats)
{
    r->seconds = INFINITY;
    for (int k = 0; k < repeats; k++) {
        ins_mc_options opt = {.n_threads = threads, .eval_concurrent = 1};
        ins_mc_mesh m;
        ins_mc_stats st;
        double t0 = now();
        ins_mc_status s = callback ? ins_mc_mesh_field(&m, field_eval, f, g, &opt, &st)
                                   : ins_mc_mesh_grid(&m, values, g, &opt, &st);
        double t = now() - t0;
        if (s != INS_MC_OK) {
            fprintf(stderr, "mc_bench: %s: %s\n", ins_mc_status_str(s), ins_mc_last_error());
            return 0;
        }
        r->seconds = t < r->seconds ? t : r->seconds;
        r->vertices = m.n_vertices;
        r->triangles = m.n_triangles;
        r->evals = callback ? (long long)st.n_evals : -1;
        if (k == 0) {
            ins_mc_edge_report rep;
            if (ins_mc_check_watertight(&rep, m.triangles, m.n_triangles, m.n_vertices) ==
                    INS_MC_OK &&
                !rep.watertight)
                fprintf(stderr, "mc_bench: %s: mesh is not watertight\n", r->method);
        }
        ins_mc_mesh_free(&m);
    }
    return 1;
}

/* The script beside this source file (its path as the compiler saw it; a relative one,
 * as ccache's base_dir leaves it, is relative to the build directory of this executable). */
static void default_script(char *out, size_t size)
{
    const char *file = __FILE__, *slash = strrchr(file, '/');
    int dir_len = slash ? (int)(slash - file) : 0;
    char exe[4096] = "";
    if (file[0] != '/') {
        ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
        exe[n > 0 ? n : 0] = '\0';
        char *end = strrchr(exe, '/');
        if (end)
            end[1] = '\0';
        else
            exe[0] = '\0';
    }
    if (slash)
        snprintf(out, size, "%s%.*s/mc_skimage.py", exe, dir_len, file);
    else
        snprintf(out, size, "%smc_skimage.py", exe);
}

int main(int argc, char **argv)
{
    int n = 256, repeats = 3;
    bench_field f = {0};
    const char *raw = NULL, *python = "/usr/bin/python3";
    char script[4096];
    default_script(script, sizeof script);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--n") && v)
            n = atoi(v);
        else if (!strcmp(a, "--repeats") && v)
            repeats = atoi(v);
        else if (!strcmp(a, "--field") && v && (!strcmp(v, "gyroid") || !strcmp(v, "torus")))
            f.torus = !strcmp(v, "torus");
        else if (!strcmp(a, "--raw") && v)
            raw = v;
        else if (!strcmp(a, "--script") && v)
            snprintf(script, sizeof script, "%s", v);
        else if (!strcmp(a, "--python") && v)
            python = v;
        else {
            fprintf(stderr, "usage: mc_bench [--n N] [--field gyroid|torus] [--repeats R] "
                            "[--raw FILE] [--script PATH] [--python PATH]\n");
            return 2;
        }
        i++;
    }
    if (n < 2 || repeats < 1) {
        fprintf(stderr, "mc_bench: --n must be >= 2 and --repeats >= 1\n");
        return 2;
    }

    ins_mc_grid g;
    for (int a = 0; a < 3; a++) {
        g.dims[a] = n;
        g.origin[a] = -1.0f;
        g.spacing[a] = 2.0f / (float)(n - 1);
    }
    size_t count = (size_t)n * n * n;
    float *values = malloc(sizeof(float) * count);
    if (!values) {
        fprintf(stderr, "mc_bench: out of memory\n");
        return 1;
    }
#pragma omp parallel for
    for (int k = 0; k < n; k++)
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++)
                values[((size_t)k * n + j) * n + i] = (float)field_value(
                    &f, g.origin[0] + g.spacing[0] * (float)i,
                    g.origin[1] + g.spacing[1] * (float)j, g.origin[2] + g.spacing[2] * (float)k);

    char tmpdir[4096] = "", rawpath[4096];
    if (raw) {
        snprintf(rawpath, sizeof rawpath, "%s", raw);
    } else {
        const char *t = getenv("TMPDIR");
        snprintf(tmpdir, sizeof tmpdir, "%s/mc_bench.XXXXXX", t && t[0] ? t : "/tmp");
        if (!mkdtemp(tmpdir)) {
            perror("mc_bench: mkdtemp");
            return 1;
        }
        snprintf(rawpath, sizeof rawpath, "%s/field.raw", tmpdir);
    }
    FILE *fp = fopen(rawpath, "wb");
    if (!fp || fwrite(values, sizeof(float), count, fp) != count || fclose(fp) != 0) {
        fprintf(stderr, "mc_bench: cannot write %s\n", rawpath);
        return 1;
    }

    int nt = omp_get_max_threads();
    char label_nt[64], label_cb[64];
    snprintf(label_nt, sizeof label_nt, "ins_mc_mesh_grid, %d threads", nt);
    snprintf(label_cb, sizeof label_cb, "ins_mc_mesh_field, %d threads", nt);
    row rows[4] = {{"ins_mc_mesh_grid, 1 thread", 0, 0, 0, -1}, {label_nt, 0, 0, 0, -1},
                   {label_cb, 0, 0, 0, -1}, {"skimage marching_cubes", 0, 0, 0, -1}};
    int ok = run_mesher(&rows[0], values, &g, &f, 1, 0, repeats) &&
             run_mesher(&rows[1], values, &g, &f, nt, 0, repeats) &&
             run_mesher(&rows[2], values, &g, &f, nt, 1, repeats);

    char cmd[3 * 4096];
    snprintf(cmd, sizeof cmd, "'%s' '%s' '%s' %d %d %d 0 %d", python, script, rawpath, n, n, n,
             repeats);
    FILE *pp = ok ? popen(cmd, "r") : NULL;
    int have_sk = 0;
    if (pp) {
        char name[64];
        double sec;
        unsigned long long nv, nf;
        if (fscanf(pp, "%63s %lf %llu %llu", name, &sec, &nv, &nf) == 4) {
            rows[3].seconds = sec;
            rows[3].vertices = (size_t)nv;
            rows[3].triangles = (size_t)nf;
            have_sk = 1;
        }
        if (pclose(pp) != 0)
            have_sk = 0;
    }
    if (ok && !have_sk)
        fprintf(stderr, "mc_bench: `%s` failed (apt-get install -y python3-skimage)\n", cmd);

    if (ok) {
        printf("field %s, %d^3 samples over [-1, 1]^3, iso 0; best of %d; meshing only\n",
               f.torus ? "torus" : "gyroid-in-ball", n, repeats);
        printf("| %-32s | %8s | %10s | %10s | %12s | %10s |\n", "method", "seconds", "vertices",
               "triangles", "evaluations", "x skimage");
        printf("|%.34s|%.10s|%.12s|%.12s|%.14s|%.12s|\n", "-----------------------------------",
               "----------", "------------", "------------", "--------------", "------------");
        for (int r = 0; r < (have_sk ? 4 : 3); r++) {
            char ev[32] = "-", ratio[32] = "-";
            if (rows[r].evals >= 0)
                snprintf(ev, sizeof ev, "%lld", rows[r].evals);
            if (have_sk && rows[r].seconds > 0) /* skimage's time over this row's */
                snprintf(ratio, sizeof ratio, "%.2f", rows[3].seconds / rows[r].seconds);
            printf("| %-32s | %8.3f | %10zu | %10zu | %12s | %10s |\n", rows[r].method,
                   rows[r].seconds, rows[r].vertices, rows[r].triangles, ev, ratio);
        }
    }
    if (!raw) {
        unlink(rawpath);
        rmdir(tmpdir);
    }
    free(values);
    return ok && have_sk ? 0 : 1;
}
