/* Atlas benchmark: clean-up, UV atlas, checker and transfer bakes of one mesh.
 *
 *   atlas_bench [MESH.ply|.obj] [--size N] [--target-vertices V] [--out DIR]
 *
 * Without a mesh it meshes a sphere of about 20K faces. Prints one line per step with
 * its time and the atlas's statistics; with --out it writes checker.png and transfer.png
 * (the checker transferred back into the same atlas). */
#include "ins_atlas.h"
#include "ins_io.h"
#include "ins_mesher.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int sphere(ins_io_mesh *m)
{
    const int n = 58;
    float h = 2.4f / (n - 1);
    ins_mc_grid grid = {.dims = {n, n, n}, .origin = {-1.2f, -1.2f, -1.2f}, .spacing = {h, h, h}};
    float *v = malloc(sizeof(float) * n * n * n);
    if (!v) {
        return 0;
    }
    for (int k = 0; k < n; k++) {
        for (int j = 0; j < n; j++) {
            for (int i = 0; i < n; i++) {
                float x = -1.2f + h * i + 0.01f, y = -1.2f + h * j, z = -1.2f + h * k;
                v[((size_t)k * n + j) * n + i] = 1 - sqrtf(x * x + y * y + z * z);
            }
        }
    }
    ins_mc_mesh mc;
    int ok = ins_mc_mesh_grid(&mc, v, &grid, NULL, NULL) == INS_MC_OK;
    free(v);
    *m = (ins_io_mesh){.positions = mc.vertices, .faces = mc.triangles,
                       .num_vertices = mc.n_vertices, .num_faces = mc.n_triangles};
    return ok;
}

int main(int argc, char **argv)
{
    const char *path = NULL, *out = NULL;
    int size = 1024;
    size_t target = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--size") && i + 1 < argc) {
            size = atoi(argv[++i]);
        } else if (!strcmp(argv[i], "--target-vertices") && i + 1 < argc) {
            target = (size_t)atol(argv[++i]);
        } else if (!strcmp(argv[i], "--out") && i + 1 < argc) {
            out = argv[++i];
        } else {
            path = argv[i];
        }
    }
    ins_io_mesh m;
    if (path ? ins_io_mesh_read(path, &m) != INS_IO_STATUS_OK : !sphere(&m)) {
        fprintf(stderr, "atlas_bench: %s\n", path ? ins_io_last_error() : "cannot mesh the sphere");
        return 1;
    }
    printf("mesh: %s, %zu vertices, %zu faces\n", path ? path : "sphere", m.num_vertices, m.num_faces);
    double t = now();
    ins_io_clean_options copt = {.target_vertices = target};
    ins_io_clean_report rep;
    if (ins_io_mesh_clean(&m, &copt, &rep) != INS_IO_STATUS_OK) {
        fprintf(stderr, "atlas_bench: %s\n", ins_io_last_error());
        return 1;
    }
    printf("clean: %.3f s, %zu components, %zu degenerate faces, -> %zu vertices, %zu faces\n",
           now() - t, rep.components, rep.degenerate_faces, rep.vertices, rep.faces);
    ins_atlas a;
    ins_atlas_options aopt = {.texture_size = size};
    if (ins_atlas_build(&a, m.positions, m.num_vertices, m.faces, m.num_faces, &aopt) != INS_OK) {
        fprintf(stderr, "atlas_bench: %s\n", ins_last_error());
        return 1;
    }
    const ins_atlas_stats *s = &a.stats;
    printf("atlas %d: %.3f s, %d charts (%d splits), %zu output vertices, used %.3f, "
           "L2 stretch %.4f (max %.3f), sigma ratio %.4f (max %.3f), %zu flipped\n",
           size, s->seconds, s->num_charts, s->num_splits, a.num_vertices, s->used_fraction,
           s->stretch_l2, s->stretch_l2_max, s->conformal_mean, s->conformal_max, s->flipped_faces);
    t = now();
    ins_io_image8 checker, transfer;
    if (ins_atlas_bake_checker(&checker, NULL, &a, NULL) != INS_OK) {
        fprintf(stderr, "atlas_bench: %s\n", ins_last_error());
        return 1;
    }
    printf("checker bake %d: %.3f s\n", size, now() - t);
    ins_atlas_source src = {.positions = a.positions, .uvs = a.uvs, .faces = a.faces,
                            .num_vertices = a.num_vertices, .num_faces = a.num_faces,
                            .texture = &checker};
    t = now();
    if (ins_atlas_bake_transfer(&transfer, NULL, &a, &src, NULL) != INS_OK) {
        fprintf(stderr, "atlas_bench: %s\n", ins_last_error());
        return 1;
    }
    printf("transfer bake %d: %.3f s\n", size, now() - t);
    if (out) {
        char p[4096];
        snprintf(p, sizeof p, "%s/checker.png", out);
        int ok = ins_io_png_write(p, &checker) == INS_IO_STATUS_OK;
        snprintf(p, sizeof p, "%s/transfer.png", out);
        ok = ok && ins_io_png_write(p, &transfer) == INS_IO_STATUS_OK;
        if (!ok) {
            fprintf(stderr, "atlas_bench: %s\n", ins_io_last_error());
            return 1;
        }
    }
    ins_io_image8_free(&checker);
    ins_io_image8_free(&transfer);
    ins_atlas_free(&a);
    ins_io_mesh_free(&m);
    return 0;
}
