/* A small model and canonical mesh for the texprop and export tests: the built-in
 * character's skeleton, a tiny-preset model whose LBS network is fitted to the character's
 * skin weights and whose PINs keep their initial identity, and the character's rest mesh as the canonical mesh with cylindrical UVs and a colourful
 * PNG texture. */
#ifndef INS_EXPORT_FIXTURE_H
#define INS_EXPORT_FIXTURE_H

#include <stddef.h>
#include <stdint.h>

#include "ins.h"
#include "ins_io.h"

typedef struct export_fixture {
    ins_model *model;
    ins_io_mesh mesh;  /* positions, uvs ([V,2], v down), faces */
    ins_io_buffer png; /* the texture, encoded */
} export_fixture;

/* cells: marching-cubes cells over the character's height (24..64 keep it small).
 * Returns 0 on success. */
int export_fixture_make(export_fixture *f, int cells);
void export_fixture_free(export_fixture *f);
/* The fixture as a textured .glb (ins_io_glb_write); 0 on success. */
int export_fixture_write_glb(const export_fixture *f, const char *path);

#endif
