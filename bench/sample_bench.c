/* Seconds per frame of SPEC 4's sampling (ins_sample_frame: 200K points with labels) on a
 * closed ~20K-triangle mesh the program makes (a torus with a bumpy tube, 1.7 units across,
 * so sigma is SPEC's 1 cm), for 1 and 2 threads, with the parts timed on their own.
 * Prints a table; the best of --reps runs (default 3) per cell.
 * Usage: sample_bench [--reps N] [--points N] [--threads "1 2 4"]. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ins_sample.h"

#define NU 100 /* around the ring */
#define NV 100 /* around the tube: 2 * NU * NV = 20000 triangles */

static double now(void)
{
    return omp_get_wtime();
}

/* The torus about the y axis, tube radius varying smoothly with both angles (closed, and
 * not self-intersecting since the bumps stay under the ring radius). */
static void make_mesh(float *v, uint32_t *f)
{
    const double R = 1.0, r = 0.35, two_pi = 6.283185307179586;
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int i = 0; i < NU; i++) {
        double u = two_pi * i / NU;
        for (int j = 0; j < NV; j++) {
            double a = two_pi * j / NV;
            double rr = r * (1 + 0.25 * sin(3 * u) * cos(2 * a) + 0.1 * sin(7 * u + a) +
                             0.05 * cos(11 * a));
            float *p = v + 3 * (i * NV + j);
            p[0] = (float)((R + rr * cos(a)) * cos(u));
            p[1] = (float)(rr * sin(a));
            p[2] = (float)((R + rr * cos(a)) * sin(u));
            for (int k = 0; k < 3; k++) {
                lo[k] = fminf(lo[k], p[k]);
                hi[k] = fmaxf(hi[k], p[k]);
            }
        }
    }
    float size = fmaxf(hi[0] - lo[0], fmaxf(hi[1] - lo[1], hi[2] - lo[2]));
    for (int i = 0; i < 3 * NU * NV; i++) v[i] *= 1.7f / size;
    for (int i = 0; i < NU; i++) {
        for (int j = 0; j < NV; j++) {
            uint32_t a = (uint32_t)(i * NV + j), b = (uint32_t)(((i + 1) % NU) * NV + j),
                     c = (uint32_t)(((i + 1) % NU) * NV + (j + 1) % NV),
                     d = (uint32_t)(i * NV + (j + 1) % NV);
            uint32_t t[6] = {a, d, c, a, c, b};
            memcpy(f + 6 * (i * NV + j), t, sizeof t);
        }
    }
}

static void die(const char *what, ins_sample_status s)
{
    fprintf(stderr, "sample_bench: %s: %s: %s\n", what, ins_sample_status_str(s),
            ins_sample_last_error());
    exit(1);
}

int main(int argc, char **argv)
{
    int reps = 3;
    size_t points = INS_SAMPLE_DEFAULT_POINTS;
    const char *thread_list = "1 2";
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--reps") && i + 1 < argc)
            reps = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--points") && i + 1 < argc)
            points = (size_t)atol(argv[++i]);
        else if (!strcmp(argv[i], "--threads") && i + 1 < argc)
            thread_list = argv[++i];
        else {
            fprintf(stderr, "usage: sample_bench [--reps N] [--points N] [--threads \"1 2 4\"]\n");
            return 2;
        }
    }
    size_t nv = NU * NV, nf = 2 * NU * NV;
    float *v = malloc(3 * nv * sizeof *v);
    uint32_t *f = malloc(3 * nf * sizeof *f);
    float *surface = malloc(3 * (points / 2) * sizeof *surface);
    uint8_t *labels = malloc(points);
    if (!v || !f || !surface || !labels) return 1;
    make_mesh(v, f);
    ins_sample_status s = ins_sample_mesh_check(NULL, v, nv, f, nf);
    if (s != INS_SAMPLE_STATUS_OK) die("mesh check", s);

    printf(
        "sample_bench: bumpy torus, %zu vertices, %zu triangles, 1.7 across; %zu points per frame "
        "(%zu surface); best of %d\n",
        nv, nf, points, points / 2, reps);
    printf("%7s | %9s | %9s | %9s | %9s | %12s\n", "threads", "check+bvh", "poisson", "labels",
           "frame", "points/s");
    printf("--------+-----------+-----------+-----------+-----------+-------------\n");
    char list[256];
    snprintf(list, sizeof list, "%s", thread_list);
    for (char *tok = strtok(list, " ,"); tok; tok = strtok(NULL, " ,")) {
        int threads = atoi(tok);
        if (threads < 1) continue;
        ins_sample_options o = {.num_points = points, .num_threads = threads};
        double best[4] = {INFINITY, INFINITY, INFINITY, INFINITY};
        for (int r = 0; r < reps; r++) {
            double t0 = now();
            ins_sample_tree *tree = NULL;
            s = ins_sample_mesh_check(NULL, v, nv, f, nf);
            if (s == INS_SAMPLE_STATUS_OK) s = ins_sample_tree_build(&tree, v, nv, f, nf);
            if (s != INS_SAMPLE_STATUS_OK) die("tree", s);
            double t1 = now();
            s = ins_sample_poisson_surface(surface, points / 2, NULL, v, nv, f, nf, &o);
            if (s != INS_SAMPLE_STATUS_OK) die("poisson", s);
            double t2 = now();
            ins_sample_set set;
            s = ins_sample_frame(&set, v, nv, f, nf, &o);
            if (s != INS_SAMPLE_STATUS_OK) die("frame", s);
            double t3 = now();
            s = ins_sample_tree_label(tree, labels, set.points, set.num_points, &o);
            if (s != INS_SAMPLE_STATUS_OK) die("labels", s);
            double t4 = now();
            if (memcmp(labels, set.labels, set.num_points) != 0) {
                fprintf(stderr, "sample_bench: labels differ between the frame and the tree\n");
                return 1;
            }
            double t[4] = {t1 - t0, t2 - t1, t4 - t3, t3 - t2};
            for (int k = 0; k < 4; k++) best[k] = fmin(best[k], t[k]);
            ins_sample_set_free(&set);
            ins_sample_tree_free(tree);
        }
        printf("%7d | %9.3f | %9.3f | %9.3f | %9.3f | %12.0f\n", threads, best[0], best[1], best[2],
               best[3], points / best[3]);
    }
    printf("(seconds; \"frame\" is ins_sample_frame, which includes the other three)\n");
    free(v);
    free(f);
    free(surface);
    free(labels);
    return 0;
}
