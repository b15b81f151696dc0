/* make_export_fixture DIR: DIR/model.safetensors (tiny, the built-in character's skeleton,
 * initial weights), DIR/canonical.glb (textured) and DIR/canonical.ply, for the shell tests. */
#include "export_fixture.h"

#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: make_export_fixture DIR\n");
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
    export_fixture_free(&f);
    return rc;
}
