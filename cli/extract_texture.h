/* ins extract's texture (--texture none|checker|transfer:FILE.glb|transfer:DATASET_DIR). */
#ifndef INS_CLI_EXTRACT_TEXTURE_H
#define INS_CLI_EXTRACT_TEXTURE_H

#include "ins.h"
#include "ins_atlas.h"
#include "ins_io.h"

typedef enum {
    EXTRACT_TEXTURE_NONE = 0,
    EXTRACT_TEXTURE_CHECKER,  /* labelled checker of patches (ins_atlas_bake_checker) */
    EXTRACT_TEXTURE_TRANSFER, /* from a source's own texture, by closest point */
} extract_texture_kind;

/* Parses --texture; *source points into spec for transfer:. 0 when spec is not valid. */
int extract_texture_parse(const char *spec, extract_texture_kind *kind, const char **source);

/* The atlas (the mesh cut along chart seams, one UV per vertex) and the baked image. */
typedef struct {
    ins_atlas atlas;
    ins_io_image8 image; /* RGB, sRGB, size x size */
} extract_texture;

/* Atlas of `mesh` packed for a size x size texture, then the bake (kind != NONE). The
 * transfer source is a skinned .glb (its mesh split at UV seams and its image) or a
 * dataset directory (rest/mesh.ply, the "uv" of rest/skin.safetensors, rest/texture.png),
 * both in the canonical space. INS_ERR_INVALID with a one-line message for a bad source. */
ins_status extract_texture_make(extract_texture *out, const ins_io_mesh *mesh, extract_texture_kind kind,
                                const char *source, int size);

/* Writes the image beside the mesh as NAME.texture.png (8-bit sRGB) and NAME.texture.exr
 * (linear float RGB), atomically; the paths are returned (malloc'd) even on failure. */
ins_status extract_texture_write_images(const extract_texture *t, const char *mesh_path, char **png_path,
                                        char **exr_path);

void extract_texture_free(extract_texture *t);

#endif
