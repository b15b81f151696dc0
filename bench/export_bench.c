/* export_bench [--frames N] [--paper-frames N] [--cells C]: seconds per frame of repose +
 * write of a ~50K-vertex canonical mesh (the built-in character meshed finely, cylindrical
 * UVs, a 1024x1024 PNG texture) for every export format, small and paper presets with
 * untrained weights (timing does not depend on them: the repose pass has no iterations),
 * and the bytes per frame with and without Draco. Prints a Markdown table. */
#include "ins_io.h"
#include "ins_synth.h"
#include "ins_texprop.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define TEXTURE 1024

static void die(const char *what)
{
    fprintf(stderr, "export_bench: %s: %s\n", what, ins_last_error());
    exit(1);
}

static void remove_tree(const char *path)
{
    char cmd[4400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", path);
    if (system(cmd) != 0) fprintf(stderr, "export_bench: could not remove %s\n", path);
}

int main(int argc, char **argv)
{
    int frames = 10, paper_frames = 3, cells = 250;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--frames")) frames = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--paper-frames")) paper_frames = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--cells")) cells = atoi(argv[i + 1]);
    }
    ins_synth_character ch;
    ins_synth_procedural_options po = {.cells = cells};
    if (ins_synth_character_procedural(&ch, &po)) die("character");
    size_t V = ch.mesh.num_vertices;
    float *uv = malloc(sizeof(float) * 2 * V), lo = INFINITY, hi = -INFINITY;
    for (size_t v = 0; v < V; v++) lo = fminf(lo, ch.mesh.positions[3 * v + 1]), hi = fmaxf(hi, ch.mesh.positions[3 * v + 1]);
    for (size_t v = 0; v < V; v++) {
        const float *p = ch.mesh.positions + 3 * v;
        uv[2 * v] = (float)(atan2(p[0], p[2]) / (2 * M_PI) + 0.5);
        uv[2 * v + 1] = 1.0f - (p[1] - lo) / (hi - lo);
    }
    uint8_t *px = malloc(3 * TEXTURE * TEXTURE);
    for (int y = 0; y < TEXTURE; y++)
        for (int x = 0; x < TEXTURE; x++) {
            uint8_t *q = px + 3 * (y * TEXTURE + x);
            q[0] = (uint8_t)(x / 4), q[1] = (uint8_t)(y / 4), q[2] = (uint8_t)(((x / 32 + y / 32) % 2) * 200 + 40);
        }
    ins_io_image8 img = {px, TEXTURE, TEXTURE, 3};
    ins_io_buffer png = {0};
    if (ins_io_png_encode(&png, &img)) {
        fprintf(stderr, "export_bench: %s\n", ins_io_last_error());
        return 1;
    }
    ins_texprop_canonical c = {ch.mesh.positions, uv, ch.mesh.faces, V, ch.mesh.num_faces, png.data, png.size};
    char tmp[] = "/tmp/export_bench.XXXXXX";
    if (!mkdtemp(tmp)) return 1;
    printf("canonical mesh: %zu vertices, %zu faces; texture %dx%d PNG, %zu bytes\n\n", V, ch.mesh.num_faces, TEXTURE,
           TEXTURE, png.size);
    printf("| preset | format | frames | repose s/frame | write s/frame | total s/frame | bytes/frame |\n");
    printf("|---|---|---|---|---|---|---|\n");
    static const struct { ins_texprop_format f; int draco; const char *name; } rows[] = {
        {INS_TEXPROP_FORMAT_ANIM_GLB, 0, "anim-glb"}, {INS_TEXPROP_FORMAT_GLB_SEQ, 0, "glb-seq"},
        {INS_TEXPROP_FORMAT_GLB_SEQ, 1, "glb-seq --draco"}, {INS_TEXPROP_FORMAT_VAT, 0, "vat"},
        {INS_TEXPROP_FORMAT_PLY, 0, "ply"}};
    ins_preset presets[2] = {INS_PRESET_SMALL, INS_PRESET_PAPER};
    for (int pi = 0; pi < 2; pi++) {
        ins_config cfg;
        ins_model *m;
        if (ins_config_preset(&cfg, presets[pi], INS_VARIANT_INS, ch.skeleton.num_joints) ||
            ins_model_create(&m, &cfg, 1, ch.skeleton.rest_joints, ch.skeleton.parents))
            die("model");
        ins_model_randomize(m, 2, (ins_real)0.05); /* PINs away from the identity: their full cost */
        int F = pi == 0 ? frames : paper_frames;
        ins_texprop_motion *mo;
        ins_texprop_motion_options mopt = {.num_frames = F};
        if (ins_texprop_motion_open(&mo, m, "walk", &mopt)) die("motion");
        for (size_t r = 0; r < sizeof rows / sizeof *rows; r++) {
            char out[4200];
            snprintf(out, sizeof out, "%s/out%s", tmp, rows[r].f == INS_TEXPROP_FORMAT_ANIM_GLB ? ".glb" : "");
            ins_texprop_export_options eo = {.format = rows[r].f, .draco = rows[r].draco};
            ins_texprop_export_report rep;
            if (ins_texprop_export(out, m, &c, mo, &eo, &rep)) die(rows[r].name);
            double spf = rep.seconds / F, rpf = rep.repose_seconds / F;
            printf("| %s | %s | %d | %.3f | %.3f | %.3f | %.0f |\n", ins_preset_name(presets[pi]), rows[r].name, F, rpf,
                   spf - rpf, spf, (double)rep.bytes / F);
            fflush(stdout);
            remove_tree(out);
        }
        ins_texprop_motion_free(mo);
        ins_model_free(m);
    }
    remove_tree(tmp);
    ins_io_buffer_free(&png);
    free(px), free(uv);
    ins_synth_character_free(&ch);
    return 0;
}
