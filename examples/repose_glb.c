/* repose_glb: the canonical mesh moved into every frame of a motion, one .glb per frame.
 *
 * Shows: a reposer (ins_texprop_create) made once from a model and its canonical mesh,
 * then for each frame's bones ins_texprop_frame (the closed-form repose pass, no root
 * finding: the same vertices and faces in every frame) and io/'s glb writer.
 *
 * Run:  ./example_repose_glb tiny.safetensors canonical.ply frames/
 * (the files of example_train_tiny and example_extract_mesh); writes frames/frame_000.glb
 * to frame_011.glb, a bend of the limb there and back. Exits 1 if a vertex is not finite.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "ins.h"
#include "ins_io.h"
#include "ins_texprop.h"

#define FRAMES 12

/* Bones of frame f for any chain-like skeleton: each joint with a parent and a child bends
 * about z at its rest position, all by the same angle, swinging to 0.9 rad and back. Bone
 * j = its parent's bone * its own rotation, so parents must come before their children. */
static int bend_frame(const ins_model *m, int f, float *bones)
{
    int J = ins_model_config(m)->n_bones;
    const float *rest = ins_model_rest_joints(m);
    const int *par = ins_model_parents(m);
    float angle = 0.9f * sinf(3.14159265f * (float)f / (FRAMES - 1));
    for (int j = 0; j < J; j++) {
        int has_child = 0;
        for (int k = 0; k < J; k++) has_child |= par[k] == j;
        float a = par[j] >= 0 && has_child ? angle : 0, c = cosf(a), s = sinf(a);
        float x = rest[3 * j], y = rest[3 * j + 1];
        float l[12] = {c, -s, 0, x - c * x + s * y, s, c, 0, y - s * x - c * y, 0, 0, 1, 0};
        float *g = bones + 12 * j;
        if (par[j] < 0) {
            memcpy(g, l, sizeof l);
            continue;
        }
        if (par[j] > j) return 0;
        const float *p = bones + 12 * par[j];
        for (int r = 0; r < 3; r++)
            for (int k = 0; k < 4; k++)
                g[4 * r + k] = p[4 * r] * l[k] + p[4 * r + 1] * l[4 + k] + p[4 * r + 2] * l[8 + k] +
                               (k == 3 ? p[4 * r + 3] : 0);
    }
    return 1;
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: %s MODEL.safetensors CANONICAL.ply OUT_DIR\n", argv[0]);
        return 2;
    }
    ins_model *m = NULL;
    ins_io_mesh mesh = {0};
    ins_texprop *tp = NULL;
    float *bones = NULL, *pos = NULL, *nrm = NULL;
    if (ins_checkpoint_load(&m, argv[1])) {
        fprintf(stderr, "%s\n", ins_last_error());
        return 1;
    }
    size_t V = 0;
    if (ins_io_mesh_read(argv[2], &mesh)) {
        fprintf(stderr, "%s\n", ins_io_last_error());
    } else if (ins_texprop_create(&tp, m, mesh.positions, mesh.num_vertices, mesh.faces,
                                  mesh.num_faces)) { /* copies the mesh, borrows the model */
        fprintf(stderr, "reposer: %s\n", ins_last_error());
    } else if (mkdir(argv[3], 0777) && errno != EEXIST) {
        fprintf(stderr, "%s: %s\n", argv[3], strerror(errno));
    } else {
        V = mesh.num_vertices;
        bones = malloc(sizeof(float) * 12 * ins_model_config(m)->n_bones);
        pos = malloc(sizeof(float) * 3 * V), nrm = malloc(sizeof(float) * 3 * V);
        if (!bones || !pos || !nrm) fprintf(stderr, "out of memory\n");
    }
    char path[4096];
    int written = 0;
    for (int f = 0; bones && pos && nrm && f < FRAMES; f++) {
        size_t failed = 0;
        if (!bend_frame(m, f, bones)) {
            fprintf(stderr, "the skeleton lists a child before its parent\n");
            break;
        }
        if (ins_texprop_frame(tp, bones, pos, nrm, &failed)) {
            fprintf(stderr, "frame %d: %s\n", f, ins_last_error());
            break;
        }
        /* A vertex that fails keeps its last position (counted in failed); check anyway. */
        size_t bad = 0;
        for (size_t i = 0; i < 3 * V; i++) bad += !isfinite(pos[i]) || !isfinite(nrm[i]);
        if (bad) {
            fprintf(stderr, "frame %d: %zu coordinates are not finite\n", f, bad);
            break;
        }
        /* The faces are the canonical mesh's: only the positions and normals change. */
        ins_io_glb_mesh g = {.positions = pos, .normals = nrm, .faces = mesh.faces,
                             .num_vertices = V, .num_faces = mesh.num_faces};
        snprintf(path, sizeof path, "%s/frame_%03d.glb", argv[3], f);
        if (ins_io_glb_write(path, &g)) {
            fprintf(stderr, "%s\n", ins_io_last_error());
            break;
        }
        printf("wrote %s (%zu vertices, %zu failed)\n", path, V, failed);
        written++;
    }
    free(bones), free(pos), free(nrm);
    ins_texprop_free(tp);
    ins_io_mesh_free(&mesh);
    ins_model_free(m);
    return written == FRAMES ? 0 : 1;
}
