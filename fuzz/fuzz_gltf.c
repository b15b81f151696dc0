/* libFuzzer: glTF input, binary (.glb): the skinned-character reader (TinyGLTF shim,
 * ins_io_gltf_character_read, texture decoded) and the static mesh reader
 * (ins_io_glb_mesh_read). */
#include "fuzz_common.h"
#include "ins_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_write_file("input.glb", data, size);
    ins_io_gltf_character ch;
    ins_io_gltf_options opts = {.fps = 10};
    if (ins_io_gltf_character_read(path, &opts, &ch) == INS_IO_STATUS_OK) ins_io_gltf_character_free(&ch);
    ins_io_glb_mesh_data mesh;
    if (ins_io_glb_mesh_read(path, &mesh) == INS_IO_STATUS_OK) ins_io_glb_mesh_data_free(&mesh);
    return 0;
}
