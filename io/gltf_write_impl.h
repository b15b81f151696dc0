/* Private to io/: what the glTF writers (gltf_write.c) need from the Draco shim
 * (draco_mesh.cpp). */
#ifndef INS_GLTF_WRITE_IMPL_H
#define INS_GLTF_WRITE_IMPL_H

#include "ins_io_impl.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The Draco unique ids of the attributes in a bitstream, as the
 * KHR_draco_mesh_compression "attributes" map names them; -1 for an absent one. */
typedef struct ins_io_draco_attribute_ids {
    int position;
    int normal;
    int texcoord;
    int color;
} ins_io_draco_attribute_ids;

/* Encodes positions [V,3], and normals [V,3] (unit), uvs [V,2], colors [V,3] where not
 * NULL, with faces [F,3], into a Draco bitstream in `out` (overwritten); `ids`
 * (overwritten) receives each attribute's unique id. `options` may be NULL. The
 * caller has checked the data (finite values, indices < V). */
ins_io_status ins_io_draco_encode_attributes(ins_io_buffer *out, const float *positions,
                                             const float *normals, const float *uvs,
                                             const float *colors, size_t num_vertices,
                                             const uint32_t *faces, size_t num_faces,
                                             const ins_io_draco_options *options,
                                             ins_io_draco_attribute_ids *ids);

#ifdef __cplusplus
}
#endif

#endif /* INS_GLTF_WRITE_IMPL_H */
