/* Writes one .glb of each kind the glTF writers make into DIR, for
 * check_gltf_validator.sh to run the Khronos validator over:
 *     gltf_write_samples DIR
 * Exits non-zero, with a one-line message, when a write fails. */
#include "gltf_write_fixture.h"
#include "ins_io.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failed(const char *what)
{
    fprintf(stderr, "gltf_write_samples: %s: %s\n", what, ins_io_last_error());
    return 1;
}

static char *join(const char *dir, const char *name)
{
    static char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    return path;
}

static int write_anim(const char *path, const gltf_fixture *f, int frames, int linear)
{
    ins_io_anim_glb_options opt = {.fps = 24, .linear = linear};
    ins_io_anim_glb *w;
    if (ins_io_anim_glb_open(&w, path, &f->mesh, frames, &opt) != INS_IO_STATUS_OK) {
        return failed(path);
    }
    float *frame = malloc(f->mesh.num_vertices * 3 * sizeof(float));
    if (!frame) {
        ins_io_anim_glb_abort(w);
        return failed("out of memory");
    }
    for (int k = 0; k < frames; k++) {
        gltf_fixture_frame(f, k, frame);
        if (ins_io_anim_glb_add_frame(w, frame, NULL) != INS_IO_STATUS_OK) {
            free(frame);
            ins_io_anim_glb_abort(w);
            return failed(path);
        }
    }
    free(frame);
    return ins_io_anim_glb_commit(w) == INS_IO_STATUS_OK ? 0 : failed(path);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: gltf_write_samples DIR\n");
        return 2;
    }
    const char *dir = argv[1];
    gltf_fixture small, big;
    if (gltf_fixture_make(&small, 12, 0) != 0 || gltf_fixture_make(&big, 260, 0) != 0) {
        return failed("fixture");
    }
    int bad = 0;
    /* Static: textured with colours; plain (no uvs, no texture); 32-bit indices. */
    bad |= ins_io_glb_write(join(dir, "static_textured.glb"), &small.mesh) != INS_IO_STATUS_OK &&
           failed("static_textured.glb");
    ins_io_glb_mesh plain = small.mesh;
    plain.uvs = NULL, plain.colors = NULL, plain.texture_png = NULL, plain.texture_png_size = 0;
    bad |= ins_io_glb_write(join(dir, "static_plain.glb"), &plain) != INS_IO_STATUS_OK &&
           failed("static_plain.glb");
    ins_io_glb_mesh wide = big.mesh;
    wide.texture_png = NULL, wide.texture_png_size = 0;
    bad |= ins_io_glb_write(join(dir, "static_uint32.glb"), &wide) != INS_IO_STATUS_OK &&
           failed("static_uint32.glb");
    /* Draco: textured with colours, and plain. */
    bad |= ins_io_glb_draco_write(join(dir, "draco_textured.glb"), &small.mesh, NULL) !=
               INS_IO_STATUS_OK &&
           failed("draco_textured.glb");
    bad |= ins_io_glb_draco_write(join(dir, "draco_plain.glb"), &plain, NULL) != INS_IO_STATUS_OK &&
           failed("draco_plain.glb");
    /* Animations: 60 morph targets, STEP and LINEAR. */
    bad |= write_anim(join(dir, "anim_step.glb"), &small, 60, 0);
    bad |= write_anim(join(dir, "anim_linear.glb"), &small, 60, 1);
    bad |= write_anim(join(dir, "anim_one_frame.glb"), &small, 1, 0);
    /* The vertex-animation-texture canonical mesh. */
    bad |= ins_io_vat_glb_write(join(dir, "vat.glb"), &small.mesh, 60, 24.0f, "positions.exr",
                                "normals.exr") != INS_IO_STATUS_OK &&
           failed("vat.glb");
    /* Untextured: the vertex index goes in TEXCOORD_0 (no gap in the sets). */
    bad |= ins_io_vat_glb_write(join(dir, "vat_plain.glb"), &plain, 60, 24.0f, "positions.exr",
                                "normals.exr") != INS_IO_STATUS_OK &&
           failed("vat_plain.glb");
    /* Past 4096 vertices: the rows wrap (the layout in the extras). */
    ins_io_glb_mesh wide_plain = big.mesh;
    wide_plain.uvs = NULL, wide_plain.colors = NULL, wide_plain.texture_png = NULL, wide_plain.texture_png_size = 0;
    bad |= ins_io_vat_glb_write(join(dir, "vat_wide.glb"), &wide_plain, 30, 30.0f, "positions.exr",
                                "normals.exr") != INS_IO_STATUS_OK &&
           failed("vat_wide.glb");
    /* A sequence's frames share texture.png beside them (the validator opens it). */
    FILE *png = fopen(join(dir, "texture.png"), "wb");
    bad |= (!png || fwrite(small.png.data, 1, small.png.size, png) != small.png.size) && failed("texture.png");
    if (png) {
        fclose(png);
    }
    ins_io_glb_mesh shared = small.mesh;
    shared.texture_uri = "texture.png";
    bad |= ins_io_glb_write(join(dir, "static_texture_uri.glb"), &shared) != INS_IO_STATUS_OK &&
           failed("static_texture_uri.glb");
    bad |= ins_io_glb_draco_write(join(dir, "draco_texture_uri.glb"), &shared, NULL) != INS_IO_STATUS_OK &&
           failed("draco_texture_uri.glb");
    gltf_fixture_free(&small);
    gltf_fixture_free(&big);
    return bad ? 1 : 0;
}
