/* See export_fixture.h. */
#include "export_fixture.h"

#include "ins_synth.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TEXTURE_SIZE 128
#define LBS_FIT_STEPS 150

void export_fixture_free(export_fixture *f)
{
    ins_model_free(f->model);
    ins_io_mesh_free(&f->mesh);
    ins_io_buffer_free(&f->png);
    memset(f, 0, sizeof *f);
}

/* Hue around the texture's width, stripes of brightness down it, and a checker. */
static void paint(uint8_t *px, int n)
{
    for (int y = 0; y < n; y++)
        for (int x = 0; x < n; x++) {
            double h = 6.0 * x / n, k = h - floor(h), v = 0.55 + 0.45 * ((y / 8) % 2), c = ((x / 16 + y / 16) % 2) ? 1 : 0.7;
            double rgb[3];
            switch ((int)h % 6) {
            case 0: rgb[0] = 1, rgb[1] = k, rgb[2] = 0; break;
            case 1: rgb[0] = 1 - k, rgb[1] = 1, rgb[2] = 0; break;
            case 2: rgb[0] = 0, rgb[1] = 1, rgb[2] = k; break;
            case 3: rgb[0] = 0, rgb[1] = 1 - k, rgb[2] = 1; break;
            case 4: rgb[0] = k, rgb[1] = 0, rgb[2] = 1; break;
            default: rgb[0] = 1, rgb[1] = 0, rgb[2] = 1 - k; break;
            }
            for (int a = 0; a < 3; a++) px[3 * (y * n + x) + a] = (uint8_t)lround(255 * rgb[a] * v * c);
        }
}

int export_fixture_make(export_fixture *f, int cells)
{
    memset(f, 0, sizeof *f);
    ins_synth_character ch;
    ins_synth_procedural_options po = {.cells = cells};
    if (ins_synth_character_procedural(&ch, &po)) {
        fprintf(stderr, "fixture: %s\n", ins_last_error());
        return 1;
    }
    const ins_io_skeleton *sk = &ch.skeleton;
    ins_config cfg;
    int rc = ins_config_preset(&cfg, INS_PRESET_TINY, INS_VARIANT_INS, sk->num_joints) ||
             ins_model_create(&f->model, &cfg, 7, sk->rest_joints, sk->parents);
    if (rc) fprintf(stderr, "fixture: %s\n", ins_last_error());
    size_t V = ch.mesh.num_vertices, F = ch.mesh.num_faces;
    /* A random LBS network gives nearly one bone everywhere; fit it to the character's skin
     * weights (PINs stay the identity), so the model poses the body as skinning would. */
    float *dense = malloc(sizeof(float) * V * (size_t)sk->num_joints);
    ins_real *pts = malloc(sizeof(ins_real) * 3 * V), *w = malloc(sizeof(ins_real) * V * (size_t)sk->num_joints);
    double ce = 0;
    if (!rc && dense && pts && w) {
        ins_synth_weights_dense(dense, &ch);
        for (size_t i = 0; i < 3 * V; i++) pts[i] = ch.mesh.positions[i];
        for (size_t i = 0; i < V * (size_t)sk->num_joints; i++) w[i] = dense[i];
        rc = ins_lbs_fit(f->model, pts, w, (int)V, LBS_FIT_STEPS, (ins_real)1e-2, &ce) != INS_OK;
    } else {
        rc = 1;
    }
    free(dense), free(pts), free(w);
    f->mesh.positions = malloc(sizeof(float) * 3 * V);
    f->mesh.uvs = malloc(sizeof(float) * 2 * V);
    f->mesh.faces = malloc(sizeof(uint32_t) * 3 * F);
    f->mesh.num_vertices = V, f->mesh.num_faces = F;
    if (rc || !f->mesh.positions || !f->mesh.uvs || !f->mesh.faces) rc = 1;
    float lo = INFINITY, hi = -INFINITY;
    for (size_t v = 0; !rc && v < V; v++) lo = fminf(lo, ch.mesh.positions[3 * v + 1]), hi = fmaxf(hi, ch.mesh.positions[3 * v + 1]);
    for (size_t v = 0; !rc && v < V; v++) {
        const float *p = ch.mesh.positions + 3 * v;
        memcpy(f->mesh.positions + 3 * v, p, sizeof(float) * 3);
        f->mesh.uvs[2 * v] = (float)(atan2(p[0], p[2]) / (2 * M_PI) + 0.5);
        f->mesh.uvs[2 * v + 1] = 1.0f - (p[1] - lo) / (hi - lo);
    }
    if (!rc) memcpy(f->mesh.faces, ch.mesh.faces, sizeof(uint32_t) * 3 * F);
    ins_synth_character_free(&ch);
    uint8_t *px = malloc(3 * TEXTURE_SIZE * TEXTURE_SIZE);
    if (!rc && px) {
        paint(px, TEXTURE_SIZE);
        ins_io_image8 img = {px, TEXTURE_SIZE, TEXTURE_SIZE, 3};
        rc = ins_io_png_encode(&f->png, &img) != INS_IO_STATUS_OK;
    }
    free(px);
    if (rc) export_fixture_free(f);
    return rc;
}

int export_fixture_write_glb(const export_fixture *f, const char *path)
{
    ins_io_glb_mesh g = {.positions = f->mesh.positions, .uvs = f->mesh.uvs, .faces = f->mesh.faces,
                         .num_vertices = f->mesh.num_vertices, .num_faces = f->mesh.num_faces,
                         .texture_png = f->png.data, .texture_png_size = f->png.size};
    if (ins_io_glb_write(path, &g)) {
        fprintf(stderr, "fixture: %s\n", ins_io_last_error());
        return 1;
    }
    return 0;
}
