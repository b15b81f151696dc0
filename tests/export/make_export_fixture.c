/* make_export_fixture DIR [COPIES]: DIR/model.safetensors (tiny, the built-in character's
 * skeleton, initial weights), DIR/canonical.glb (textured) and DIR/canonical.ply, for the
 * shell tests; with COPIES, also DIR/canonical_crowd.glb: the mesh repeated COPIES times
 * side by side (one mesh, COPIES times the vertices), for a vertex-animation texture wider
 * than its row limit. */
#include "export_fixture.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* The fixture's mesh COPIES times in rows of 8, each copy a body width and a half apart. */
static int write_crowd(const export_fixture *f, int copies, const char *path)
{
    size_t V0 = f->mesh.num_vertices, F0 = f->mesh.num_faces, V = V0 * copies, F = F0 * copies;
    float lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < V0; i++) lo = fminf(lo, f->mesh.positions[3 * i]), hi = fmaxf(hi, f->mesh.positions[3 * i]);
    float step = 1.5f * (hi - lo);
    float *pos = malloc(sizeof(float) * 3 * V), *uv = malloc(sizeof(float) * 2 * V);
    uint32_t *faces = malloc(sizeof(uint32_t) * 3 * F);
    int rc = !pos || !uv || !faces;
    for (size_t k = 0; !rc && k < (size_t)copies; k++) {
        for (size_t i = 0; i < V0; i++) {
            const float *p = f->mesh.positions + 3 * i;
            float *q = pos + 3 * (k * V0 + i);
            q[0] = p[0] + step * (float)(k % 8), q[1] = p[1], q[2] = p[2] - step * (float)(k / 8);
            uv[2 * (k * V0 + i)] = f->mesh.uvs[2 * i], uv[2 * (k * V0 + i) + 1] = f->mesh.uvs[2 * i + 1];
        }
        for (size_t j = 0; j < 3 * F0; j++) faces[3 * F0 * k + j] = f->mesh.faces[j] + (uint32_t)(k * V0);
    }
    ins_io_glb_mesh g = {.positions = pos, .uvs = uv, .faces = faces, .num_vertices = V, .num_faces = F,
                         .texture_png = f->png.data, .texture_png_size = f->png.size};
    if (rc) fprintf(stderr, "make_export_fixture: out of memory\n");
    else if (ins_io_glb_write(path, &g)) fprintf(stderr, "make_export_fixture: %s\n", ins_io_last_error()), rc = 1;
    free(pos), free(uv), free(faces);
    return rc;
}

int main(int argc, char **argv)
{
    int copies = argc == 3 ? atoi(argv[2]) : 0;
    if (argc < 2 || argc > 3 || (argc == 3 && (copies < 1 || copies > 1000))) {
        fprintf(stderr, "usage: make_export_fixture DIR [COPIES (1 to 1000)]\n");
        return 2;
    }
    export_fixture f;
    if (export_fixture_make(&f, 40)) return 1;
    char path[4096];
    int rc = 0;
    snprintf(path, sizeof path, "%s/model.safetensors", argv[1]);
    if (ins_checkpoint_save(f.model, path)) fprintf(stderr, "%s\n", ins_last_error()), rc = 1;
    snprintf(path, sizeof path, "%s/canonical.glb", argv[1]);
    if (!rc) rc = export_fixture_write_glb(&f, path);
    snprintf(path, sizeof path, "%s/canonical.ply", argv[1]);
    ins_io_mesh plain = f.mesh;
    plain.uvs = NULL;
    if (!rc && ins_io_mesh_write(path, &plain)) fprintf(stderr, "%s\n", ins_io_last_error()), rc = 1;
    snprintf(path, sizeof path, "%s/canonical_crowd.glb", argv[1]);
    if (!rc && copies) rc = write_crowd(&f, copies, path);
    export_fixture_free(&f);
    return rc;
}
