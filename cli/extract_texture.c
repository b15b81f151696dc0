/* ins extract's texture: a UV atlas of the canonical mesh, then a bake into it, either a
 * labelled checker or a transfer from a textured source in the same (canonical) space. */
#include "extract_texture.h"

#include "cli.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

int extract_texture_parse(const char *spec, extract_texture_kind *kind, const char **source)
{
    *source = NULL;
    if (!strcmp(spec, "none")) *kind = EXTRACT_TEXTURE_NONE;
    else if (!strcmp(spec, "checker")) *kind = EXTRACT_TEXTURE_CHECKER;
    else if (!strncmp(spec, "transfer:", 9) && spec[9]) *kind = EXTRACT_TEXTURE_TRANSFER, *source = spec + 9;
    else return 0;
    return 1;
}

/* A textured source: positions, uvs, faces and image, owned. */
typedef struct {
    ins_io_mesh mesh;
    ins_io_image8 image;
    ins_io_gltf_character gltf; /* holds the arrays when the source is a .glb */
} texture_source;

static void source_free(texture_source *s)
{
    ins_io_mesh_free(&s->mesh);
    ins_io_image8_free(&s->image);
    ins_io_gltf_character_free(&s->gltf);
}

static ins_status io_fail(void)
{
    return ins_fail(INS_ERR_INVALID, "%s", ins_io_last_error());
}

/* A skinned glTF's own mesh (split at UV seams, so the texture has no smear) and image.
 * Its vertices are in the skeleton's bind space, which is the canonical space of a model
 * trained on a dataset made from that file. */
static ins_status source_gltf(texture_source *s, const char *path)
{
    if (ins_io_gltf_character_read(path, NULL, &s->gltf)) return io_fail();
    ins_io_gltf_character *g = &s->gltf;
    if (!g->mesh.uvs || !g->texture.pixels)
        return ins_fail(INS_ERR_INVALID, "%s has no base-colour texture with UVs to transfer", path);
    /* The image takes the texture's RGBA pixels over. */
    s->image = (ins_io_image8){g->texture.pixels, g->texture.width, g->texture.height, 4};
    g->texture.pixels = NULL;
    return INS_OK;
}

/* A dataset's rest character (docs/DATASET.md): rest/mesh.ply, "uv" of
 * rest/skin.safetensors and rest/texture.png. */
static ins_status source_dataset(texture_source *s, const char *dir)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/rest/mesh.ply", dir);
    if (ins_io_mesh_read(path, &s->mesh)) return io_fail();
    snprintf(path, sizeof path, "%s/rest/skin.safetensors", dir);
    ins_st_file *f;
    ins_status st = ins_st_read(&f, path);
    if (st) return st;
    ins_st_tensor uv;
    if (!ins_st_get(f, "uv", &uv) || strcmp(uv.dtype, "F32") || uv.ndim != 2 || uv.shape[1] != 2 ||
        (size_t)uv.shape[0] != s->mesh.num_vertices) {
        ins_st_free(f);
        return ins_fail(INS_ERR_INVALID, "%s has no F32 \"uv\" [%zu, 2] for the rest mesh's vertices", path,
                        s->mesh.num_vertices);
    }
    free(s->mesh.uvs);
    s->mesh.uvs = malloc(uv.bytes);
    if (s->mesh.uvs) memcpy(s->mesh.uvs, uv.data, uv.bytes);
    ins_st_free(f);
    if (!s->mesh.uvs) return ins_fail(INS_ERR_NOMEM, "out of memory");
    snprintf(path, sizeof path, "%s/rest/texture.png", dir);
    if (ins_io_png_read(path, &s->image)) return io_fail();
    return INS_OK;
}

static ins_status source_open(texture_source *s, const char *spec)
{
    memset(s, 0, sizeof *s);
    struct stat sb;
    ins_status st;
    if (cli_has_ext(spec, ".glb")) st = source_gltf(s, spec);
    else if (stat(spec, &sb) == 0 && S_ISDIR(sb.st_mode)) st = source_dataset(s, spec);
    else st = ins_fail(INS_ERR_INVALID, "transfer:%s is neither a .glb file nor a dataset directory", spec);
    if (st) source_free(s);
    return st;
}

ins_status extract_texture_make(extract_texture *out, const ins_io_mesh *mesh, extract_texture_kind kind,
                                const char *source, int size)
{
    memset(out, 0, sizeof *out);
    texture_source src = {0};
    ins_status st = INS_OK;
    if (kind == EXTRACT_TEXTURE_TRANSFER) st = source_open(&src, source);
    ins_atlas_options ao = {.texture_size = size};
    if (!st) st = ins_atlas_build(&out->atlas, mesh->positions, mesh->num_vertices, mesh->faces, mesh->num_faces, &ao);
    if (!st && kind == EXTRACT_TEXTURE_CHECKER) {
        st = ins_atlas_bake_checker(&out->image, NULL, &out->atlas, NULL);
    } else if (!st) {
        const ins_io_mesh *sm = src.gltf.mesh.positions ? &src.gltf.mesh : &src.mesh;
        ins_atlas_source as = {sm->positions, sm->uvs, sm->faces, sm->num_vertices, sm->num_faces, &src.image};
        st = ins_atlas_bake_transfer(&out->image, NULL, &out->atlas, &as, NULL);
    }
    source_free(&src);
    if (st) extract_texture_free(out);
    return st;
}

/* "dir/name.glb" -> "dir/name.texture.EXT". */
static char *beside(const char *mesh_path, const char *ext)
{
    const char *dot = strrchr(mesh_path, '.'), *slash = strrchr(mesh_path, '/');
    size_t stem = dot && (!slash || dot > slash) ? (size_t)(dot - mesh_path) : strlen(mesh_path);
    size_t n = stem + strlen(".texture.") + strlen(ext) + 1;
    char *p = malloc(n);
    if (p) snprintf(p, n, "%.*s.texture.%s", (int)stem, mesh_path, ext);
    return p;
}

ins_status extract_texture_write_images(const extract_texture *t, const char *mesh_path, char **png_path,
                                        char **exr_path)
{
    *png_path = beside(mesh_path, "png");
    *exr_path = beside(mesh_path, "exr");
    if (!*png_path || !*exr_path) return ins_fail(INS_ERR_NOMEM, "out of memory");
    if (ins_io_png_write(*png_path, &t->image)) return io_fail();
    ins_io_image lin = {0};
    ins_status st = ins_atlas_image_linear(&lin, &t->image);
    static const char *const rgb[] = {"R", "G", "B"};
    if (!st && ins_io_exr_write(*exr_path, &lin, rgb)) st = io_fail();
    ins_io_image_free(&lin);
    return st;
}

void extract_texture_free(extract_texture *t)
{
    ins_atlas_free(&t->atlas);
    ins_io_image8_free(&t->image);
}
