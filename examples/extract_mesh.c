/* extract_mesh: the canonical mesh of a trained model, by marching cubes on its occupancy.
 *
 * Shows: ins_occupancy (the occupancy network in canonical space, the rest pose) given to
 * the mesher as a batched callback (ins_mc_mesh_field), over a box around the rest
 * skeleton; the mesh checked (ins_mc_check_watertight) and written as PLY with io/.
 *
 * Run:  ./example_extract_mesh tiny.safetensors canonical.ply
 * (the checkpoint from example_train_tiny). Exits 1 if the mesh comes out empty.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "ins.h"
#include "ins_io.h"
#include "ins_mesher.h"

#define CELLS 128          /* grid cells along the box's longest side */
#define OUTSIDE_LOGIT -20  /* given to the box's faces, so the mesh always closes */

typedef struct {
    const ins_model *m;
    float lo[3], hi[3];    /* the grid's first and last samples */
} field_ctx;

/* The mesher asks for values at a batch of points; inside is value > 0 (a logit's p = 0.5). */
static int occupancy_field(void *p, const float *points, int n, float *values)
{
    field_ctx *c = p;
    if (n < 1) return 0;
    ins_real *xc = malloc(sizeof(ins_real) * 3 * (size_t)n), *logit = malloc(sizeof(ins_real) * (size_t)n);
    int failed = !xc || !logit;
    if (!failed) {
        for (int i = 0; i < 3 * n; i++) xc[i] = points[i];
        failed = ins_occupancy(c->m, NULL, xc, n, logit) != INS_OK; /* NULL: the rest pose */
        if (failed) fprintf(stderr, "occupancy: %s\n", ins_last_error());
    }
    for (int i = 0; !failed && i < n; i++) {
        const float *x = points + 3 * i;
        int face = 0;
        for (int a = 0; a < 3; a++) face |= x[a] <= c->lo[a] || x[a] >= c->hi[a];
        values[i] = face ? OUTSIDE_LOGIT : (float)logit[i];
    }
    free(xc), free(logit);
    return failed;
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: %s MODEL.safetensors OUT.ply\n", argv[0]);
        return 2;
    }
    ins_model *m;
    if (ins_checkpoint_load(&m, argv[1])) {
        fprintf(stderr, "%s\n", ins_last_error());
        return 1;
    }

    /* The occupancy is only trained near the body: search the rest skeleton's box widened
     * by the body's reach (stored in the checkpoint by the trainer) and a margin. */
    int J = ins_model_config(m)->n_bones;
    const float *joints = ins_model_rest_joints(m);
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, side = 0;
    for (int j = 0; j < J; j++)
        for (int a = 0; a < 3; a++)
            lo[a] = fminf(lo[a], joints[3 * j + a]), hi[a] = fmaxf(hi[a], joints[3 * j + a]);
    for (int a = 0; a < 3; a++) side = fmaxf(side, hi[a] - lo[a]);
    float pad = ins_model_reach(m) > 0 ? 2 * ins_model_reach(m) : 0.25f * side; /* 0: unknown */
    ins_mc_grid grid;
    field_ctx ctx = {.m = m};
    float h = (side + 2 * pad) / CELLS;
    for (int a = 0; a < 3; a++) {
        grid.origin[a] = lo[a] - pad;
        grid.spacing[a] = h;
        grid.dims[a] = (int)ceilf((hi[a] - lo[a] + 2 * pad) / h) + 1;
        ctx.lo[a] = grid.origin[a];
        ctx.hi[a] = grid.origin[a] + h * (float)(grid.dims[a] - 1);
    }

    /* Coarse to fine by default: only cells near the surface are evaluated at full
     * resolution; refine_steps bisects each vertex along its edge on the network. */
    ins_mc_options opt = {.refine_steps = 3};
    ins_mc_mesh mesh = {0};
    ins_mc_stats stats;
    ins_mc_status ms = ins_mc_mesh_field(&mesh, occupancy_field, &ctx, &grid, &opt, &stats);
    int rc = 0;
    if (ms) {
        fprintf(stderr, "marching cubes: %s\n", ins_mc_last_error());
        rc = 1;
    } else if (mesh.n_triangles == 0) {
        fprintf(stderr, "the mesh is empty: the occupancy is outside everywhere in the box "
                        "(train longer?)\n");
        rc = 1;
    }
    if (!rc) {
        ins_mc_edge_report edges;
        int closed = !ins_mc_check_watertight(&edges, mesh.triangles, mesh.n_triangles, mesh.n_vertices) &&
                     edges.watertight;
        printf("grid %dx%dx%d, %lld of %lld samples evaluated\n", grid.dims[0], grid.dims[1],
               grid.dims[2], (long long)stats.n_evals, (long long)stats.n_samples);
        printf("canonical mesh: %zu vertices, %zu triangles, %s, volume %.4f\n", mesh.n_vertices,
               mesh.n_triangles, closed ? "watertight" : "not watertight",
               ins_mc_enclosed_volume(mesh.vertices, mesh.n_vertices, mesh.triangles, mesh.n_triangles));
        /* ins_io_mesh borrows the arrays: nothing is copied. */
        ins_io_mesh out = {.positions = mesh.vertices, .faces = mesh.triangles,
                           .num_vertices = mesh.n_vertices, .num_faces = mesh.n_triangles};
        if (ins_io_mesh_write(argv[2], &out)) {
            fprintf(stderr, "%s\n", ins_io_last_error());
            rc = 1;
        } else {
            printf("wrote %s\n", argv[2]);
        }
    }
    ins_mc_mesh_free(&mesh);
    ins_model_free(m);
    return rc;
}
