/* Test helper for test_gltf_write.c: reads a .glb back with TinyGLTF (and its Draco
 * bitstream with libdraco) into plain arrays, so the C tests can check what the
 * writers wrote. Everything is malloc'd; gltf_readback_free releases it. */
#ifndef GLTF_WRITE_READBACK_H
#define GLTF_WRITE_READBACK_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gltf_readback {
    char generator[64];
    size_t num_meshes, num_nodes, num_primitives, num_scenes;
    int node_mesh; /* node 0's mesh */

    /* The first primitive's attributes (NULL when absent or Draco-compressed). */
    size_t num_vertices; /* POSITION accessor count */
    float *positions, *normals, *uvs0, *uvs1, *colors;
    int has_position_bounds;
    float position_min[3], position_max[3];
    uint32_t *indices; /* NULL when Draco-compressed */
    size_t num_indices;
    int index_component_type;

    /* Material and texture. */
    int num_materials;
    int base_color_texture; /* -1 when none */
    char image_mime[32];
    char image_uri[256]; /* "" when embedded */
    int image_width, image_height; /* decoded by TinyGLTF */
    int sampler_wrap_s, sampler_mag_filter;

    /* Morph targets and animation. */
    int num_targets;
    float *target_positions, *target_normals; /* [T,V,3] deltas */
    float *target_min, *target_max;           /* [T,3] */
    size_t num_mesh_weights;
    float *mesh_weights;
    int num_target_names;      /* the mesh's extras.targetNames */
    char target_name0[32], target_name_last[32];
    int num_animations;
    char interpolation[16], channel_path[16];
    int channel_node;
    size_t num_times, num_outputs;
    float *times, *outputs;
    int times_have_bounds;

    /* KHR_draco_mesh_compression: ids of POSITION, NORMAL, TEXCOORD_0, COLOR_0 (-1 when
     * absent) and the bitstream decoded by unique id. */
    int draco, draco_required;
    int draco_ids[4];
    int attribute_has_view; /* some primitive accessor has a bufferView */
    size_t draco_num_points, draco_num_faces;
    float *draco_positions, *draco_normals, *draco_uvs, *draco_colors;
    uint32_t *draco_faces;

    /* The mesh's extras.ins_vat. */
    int has_vat;
    char vat_positions[256], vat_normals[256];
    int vat_frames;
    double vat_fps;
    int vat_width, vat_rows_per_frame, vat_height; /* its texel layout */
} gltf_readback;

/* 0 on success; else a message in `error`. */
int gltf_readback_load(const char *path, gltf_readback *out, char *error, size_t error_size);
void gltf_readback_free(gltf_readback *rb);

#ifdef __cplusplus
}
#endif

#endif
