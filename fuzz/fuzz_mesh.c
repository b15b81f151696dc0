/* libFuzzer: PLY and OBJ meshes (ins_io_mesh_read: the precheck, then OpenMesh). The first
 * byte picks the format (even: .ply, odd: .obj); the rest is the file. */
#include "fuzz_common.h"
#include "ins_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    const char *path = fuzz_write_file(data[0] & 1 ? "mesh.obj" : "mesh.ply", data + 1, size - 1);
    ins_io_mesh mesh;
    if (ins_io_mesh_read(path, &mesh) == INS_IO_STATUS_OK) {
        /* What training does next: every face index must name a vertex. */
        for (size_t i = 0; i < 3 * mesh.num_faces; i++)
            if (mesh.faces[i] >= mesh.num_vertices) __builtin_trap();
        ins_io_mesh_free(&mesh);
    }
    return 0;
}
