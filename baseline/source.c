/* Colour sources read from a dataset or a mesh file. */
#include "ins_baseline.h"

#include <assert.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

static int has_ext(const char *path, const char *ext)
{
    size_t n = strlen(path), e = strlen(ext);
    return n > e && strcasecmp(path + n - e, ext) == 0;
}

/* A .glb's first mesh with its UVs and PNG base-colour texture (ins extract's output). */
static ins_status texture_from_glb(ins_baseline_texture **out, const char *path)
{
    ins_io_glb_mesh_data g = {0};
    if (ins_io_glb_mesh_read(path, &g))
        return ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    ins_io_image8 image = {0};
    ins_status s = INS_OK;
    if (g.texture && g.mesh.uvs) {
        if (strcmp(g.texture_mime, "image/png"))
            s = ins_fail(INS_ERR_FORMAT, "%s: the base-colour texture is %s, not PNG", path,
                         g.texture_mime[0] ? g.texture_mime : "of an unknown type");
        else if (ins_io_png_decode(g.texture, g.texture_size, &image))
            s = ins_fail(INS_ERR_FORMAT, "%s: %s", path, ins_io_last_error());
    }
    if (!s)
        s = ins_baseline_texture_create(out, &g.mesh, image.pixels ? &image : NULL);
    ins_io_image8_free(&image);
    ins_io_glb_mesh_data_free(&g);
    return s;
}

ins_status ins_baseline_texture_from_file(ins_baseline_texture **out, const char *path)
{
    assert(out && path);
    *out = NULL;
    if (has_ext(path, ".glb") || has_ext(path, ".gltf"))
        return texture_from_glb(out, path);
    ins_io_mesh mesh = {0};
    if (ins_io_mesh_read(path, &mesh))
        return ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    ins_status s = ins_baseline_texture_create(out, &mesh, NULL);
    ins_io_mesh_free(&mesh);
    return s;
}

ins_status ins_baseline_texture_from_dataset(ins_baseline_texture **out, const char *dir)
{
    assert(out && dir);
    *out = NULL;
    char path[4096];
    snprintf(path, sizeof path, "%s/rest/mesh.ply", dir);
    ins_io_mesh mesh = {0};
    if (ins_io_mesh_read(path, &mesh))
        return ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    ins_io_image8 image = {0};
    float *uvs = NULL;
    ins_status s = INS_OK;
    snprintf(path, sizeof path, "%s/rest/texture.png", dir);
    if (access(path, F_OK) == 0) {
        if (ins_io_png_read(path, &image))
            s = ins_fail(INS_ERR_FORMAT, "%s", ins_io_last_error());
        char skin[4096];
        snprintf(skin, sizeof skin, "%s/rest/skin.safetensors", dir);
        ins_st_file *f = NULL;
        ins_st_tensor uv;
        if (!s && access(skin, F_OK) == 0 && !(s = ins_st_read(&f, skin)) && ins_st_get(f, "uv", &uv)) {
            if (strcmp(uv.dtype, "F32") || uv.ndim != 2 || uv.shape[1] != 2 ||
                (size_t)uv.shape[0] != mesh.num_vertices)
                s = ins_fail(INS_ERR_FORMAT, "%s: \"uv\" is not F32 [%zu, 2]", skin, mesh.num_vertices);
            else if (!(uvs = malloc(sizeof(float) * 2 * mesh.num_vertices)))
                s = ins_fail(INS_ERR_NOMEM, "out of memory");
            else
                memcpy(uvs, uv.data, sizeof(float) * 2 * mesh.num_vertices);
        }
        ins_st_free(f);
    }
    if (!s && uvs) {
        free(mesh.uvs);
        mesh.uvs = uvs;
        uvs = NULL;
    }
    if (!s)
        s = ins_baseline_texture_create(out, &mesh, image.pixels && mesh.uvs ? &image : NULL);
    free(uvs);
    ins_io_image8_free(&image);
    ins_io_mesh_free(&mesh);
    return s;
}
