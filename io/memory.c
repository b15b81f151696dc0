/* What readers allocate, how it is freed, and the checks writers share. */
#include "ins_io_impl.h"

#include <stdlib.h>
#include <string.h>

void ins_io_mesh_free(ins_io_mesh *mesh)
{
    INS_IO_ASSERT(mesh);
    free(mesh->positions);
    free(mesh->uvs);
    free(mesh->faces);
    memset(mesh, 0, sizeof *mesh);
}

ins_io_status ins_io_mesh_alloc(ins_io_mesh *mesh, size_t num_vertices, size_t num_faces,
                                int with_uvs)
{
    INS_IO_ASSERT(mesh);
    memset(mesh, 0, sizeof *mesh);
    /* calloc checks the count * size product for overflow. */
    mesh->positions = calloc(num_vertices ? num_vertices : 1, 3 * sizeof(float));
    mesh->faces = calloc(num_faces ? num_faces : 1, 3 * sizeof(uint32_t));
    mesh->uvs = with_uvs ? calloc(num_vertices ? num_vertices : 1, 2 * sizeof(float)) : NULL;
    if (!mesh->positions || !mesh->faces || (with_uvs && !mesh->uvs)) {
        ins_io_mesh_free(mesh);
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "out of memory for a mesh of %zu vertices",
                           num_vertices);
    }
    mesh->num_vertices = num_vertices;
    mesh->num_faces = num_faces;
    return INS_IO_STATUS_OK;
}

ins_io_status ins_io_mesh_check(const ins_io_mesh *mesh, const char *what)
{
    INS_IO_ASSERT(mesh && what);
    INS_IO_ASSERT(mesh->positions || mesh->num_vertices == 0);
    INS_IO_ASSERT(mesh->faces || mesh->num_faces == 0);
    if (mesh->num_vertices == 0 || mesh->num_faces == 0) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: mesh has %zu vertices and %zu faces",
                           what, mesh->num_vertices, mesh->num_faces);
    }
    if (mesh->num_vertices > UINT32_MAX) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: %zu vertices do not fit 32-bit indices",
                           what, mesh->num_vertices);
    }
    for (size_t i = 0; i < 3 * mesh->num_faces; i++) {
        if (mesh->faces[i] >= mesh->num_vertices) {
            return ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                               "%s: face %zu uses vertex %u but the mesh has %zu vertices", what,
                               i / 3, (unsigned)mesh->faces[i], mesh->num_vertices);
        }
    }
    return INS_IO_STATUS_OK;
}

void ins_io_image_free(ins_io_image *image)
{
    INS_IO_ASSERT(image);
    free(image->pixels);
    memset(image, 0, sizeof *image);
}

void ins_io_buffer_free(ins_io_buffer *buffer)
{
    INS_IO_ASSERT(buffer);
    free(buffer->data);
    memset(buffer, 0, sizeof *buffer);
}
