/* ins_io: file formats for ins (PLY/OBJ meshes, OpenEXR images, Draco bitstreams, glTF).
 *
 * A C interface over thin C++ shims (OpenMesh, Draco, TinyGLTF) and OpenEXR's C API.
 *
 * Errors: every function that can fail returns an ins_io_status. Anything a user can
 * cause (a missing, empty or corrupt file, data a format cannot hold) returns a
 * non-OK status, and ins_io_last_error() then gives a one-line message naming the
 * file and the problem. No function calls exit(), and no C++ exception crosses this
 * interface. Passing NULL where a pointer is required is a programming error and
 * aborts with the file and line.
 *
 * Memory: readers allocate with malloc and fill a struct the caller owns; one
 * *_free() per struct releases everything and zeroes it (freeing a zeroed struct is
 * a no-op). Writers never take ownership.
 *
 * Files: every writer writes atomically (a temporary file beside the target, then
 * fsync and rename), so a failed or interrupted write leaves any old file intact.
 *
 * Threads: functions may be called from several threads on different data; error
 * messages are per thread. OpenMesh calls are serialised internally (its log
 * streams are global).
 */
#ifndef INS_IO_H
#define INS_IO_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------- status */

typedef enum ins_io_status {
    INS_IO_STATUS_OK = 0,
    INS_IO_STATUS_IO_ERROR,    /* the OS refused: open, read, write, fsync or rename failed */
    INS_IO_STATUS_BAD_FILE,    /* the file is empty, truncated, corrupt or not that format */
    INS_IO_STATUS_BAD_INPUT,   /* data given to a writer that the format cannot hold */
    INS_IO_STATUS_UNSUPPORTED, /* a file extension or feature this library does not handle */
    INS_IO_STATUS_NO_MEMORY,
    INS_IO_STATUS_INTERNAL,    /* a library failed in a way that is a bug, not the user's fault */
} ins_io_status;

/* A fixed name for a status ("bad file"); never NULL. */
const char *ins_io_status_str(ins_io_status status);

/* The one-line message of the most recent failure on the calling thread ("" if
 * none). Successful calls leave it unchanged. Valid until the next failing call. */
const char *ins_io_last_error(void);

/* ----------------------------------------------------------- atomic file */

/* A file being written atomically. Fields are read-only for the caller. */
typedef struct ins_io_atomic_file {
    FILE *stream;    /* write the contents here (binary mode) */
    char *path;      /* the final path */
    char *temp_path; /* "PATH.tmp.XXXXXX" in the same directory, where bytes go first */
} ins_io_atomic_file;

/* Creates the temporary file beside `path` (permissions as fopen would give) and
 * fills `file`. On failure `file` is zeroed. Libraries that write by file name
 * (rather than to a FILE*) may write to file->temp_path instead of file->stream. */
ins_io_status ins_io_atomic_open(ins_io_atomic_file *file, const char *path);

/* Flushes, fsyncs and closes the stream, then renames the temporary file over
 * `path`. On any failure the temporary file is removed and `path` is untouched.
 * Either way `file` is released and zeroed. */
ins_io_status ins_io_atomic_commit(ins_io_atomic_file *file);

/* Closes and removes the temporary file, leaving `path` as it was; releases and
 * zeroes `file`. A no-op on a zeroed (committed or never opened) file, so cleanup
 * code may always call it. */
void ins_io_atomic_abort(ins_io_atomic_file *file);

/* Convenience: writes `size` bytes to `path` atomically. */
ins_io_status ins_io_atomic_write(const char *path, const void *data, size_t size);

/* ------------------------------------------------------------ whole files */

/* A byte buffer allocated by the library. */
typedef struct ins_io_buffer {
    uint8_t *data;
    size_t size;
} ins_io_buffer;

/* Releases `buffer->data` and zeroes `buffer`. */
void ins_io_buffer_free(ins_io_buffer *buffer);

/* Reads the whole file at `path` into `out` (overwritten). */
ins_io_status ins_io_file_read(ins_io_buffer *out, const char *path);

/* ------------------------------------------------------------------ mesh */

/* An indexed triangle mesh. */
typedef struct ins_io_mesh {
    float *positions;    /* [num_vertices, 3] */
    float *uvs;          /* [num_vertices, 2], or NULL when the mesh has none */
    uint32_t *faces;     /* [num_faces, 3], vertex indices, counter-clockwise */
    size_t num_vertices;
    size_t num_faces;
} ins_io_mesh;

/* Releases what a reader allocated and zeroes `mesh`. */
void ins_io_mesh_free(ins_io_mesh *mesh);

/* Writes `mesh` with OpenMesh; the format comes from the extension of `path`:
 * ".ply" (binary little-endian, exact) or ".obj" (text, 9 significant digits, which
 * is enough to read every float back exactly). UVs are written when mesh->uvs is
 * not NULL. OpenMesh stores meshes as half-edges, so a face that would make an edge
 * non-manifold, or that repeats a vertex, gives INS_IO_STATUS_BAD_INPUT. */
ins_io_status ins_io_mesh_write(const char *path, const ins_io_mesh *mesh);

/* Reads a ".ply" (ASCII or binary) or ".obj" triangle mesh into `out` (overwritten,
 * not freed first). Vertices and faces keep the file's order; polygons are
 * triangulated by OpenMesh. out->uvs is NULL when the file has no per-vertex UVs.
 * A file with no vertices or no faces, or one OpenMesh reports an error for (bad
 * indices, faces that repeat a vertex or make an edge non-manifold, which it would
 * otherwise drop or split silently), gives INS_IO_STATUS_BAD_FILE. OpenMesh's mere
 * warnings (an OBJ's missing .mtl file) are ignored. */
ins_io_status ins_io_mesh_read(const char *path, ins_io_mesh *out);

/* ------------------------------------------------------------ EXR image */

#define INS_IO_IMAGE_MAX_CHANNELS 16

/* A float32 image, channels interleaved. */
typedef struct ins_io_image {
    float *pixels;       /* [height, width, num_channels], row 0 at the top */
    int width;
    int height;
    int num_channels;    /* 1 .. INS_IO_IMAGE_MAX_CHANNELS */
} ins_io_image;

/* Releases what a reader allocated and zeroes `image`. */
void ins_io_image_free(ins_io_image *image);

/* Writes `image` as a scanline OpenEXR file, float32, ZIP compression (lossless).
 * channel_names[c] names channel c ("R", "G", "B", "A"; or "X", "Y", "Z" for
 * vertex-animation textures); names must be distinct. */
ins_io_status ins_io_exr_write(const char *path, const ins_io_image *image,
                               const char *const *channel_names);

/* Reads the channels named channel_names[0 .. num_channels-1] of an OpenEXR file
 * into `out` (overwritten), in that order, converted to float32. A named channel
 * the file lacks gives INS_IO_STATUS_BAD_FILE. */
ins_io_status ins_io_exr_read(const char *path, const char *const *channel_names,
                              int num_channels, ins_io_image *out);

/* ----------------------------------------------------------------- Draco */

typedef enum ins_io_draco_method {
    /* Keeps vertex and face order: vertex i of the input is vertex i of the
     * output. Needed wherever vertex identity matters (per-frame meshes). */
    INS_IO_DRACO_METHOD_SEQUENTIAL = 0,
    /* Smaller, but renumbers vertices and faces (see draco_mesh.cpp). */
    INS_IO_DRACO_METHOD_EDGEBREAKER,
} ins_io_draco_method;

/* All zero means: sequential, 14 position bits, 12 UV bits. */
typedef struct ins_io_draco_options {
    ins_io_draco_method method;
    int position_bits; /* 1..30 bits per coordinate over the bounding box; 0 = 14 */
    int uv_bits;       /* 1..30; 0 = 12 */
} ins_io_draco_options;

/* Encodes `mesh` (positions, and UVs when not NULL) into a Draco bitstream in
 * `out` (overwritten). `options` may be NULL for the defaults. */
ins_io_status ins_io_draco_encode(ins_io_buffer *out, const ins_io_mesh *mesh,
                                  const ins_io_draco_options *options);

/* Decodes a Draco mesh bitstream into `out` (overwritten). */
ins_io_status ins_io_draco_decode(ins_io_mesh *out, const uint8_t *data, size_t size);

/* ins_io_draco_encode, then an atomic write of the bitstream to `path` (.drc). */
ins_io_status ins_io_draco_write(const char *path, const ins_io_mesh *mesh,
                                 const ins_io_draco_options *options);

/* Reads a whole .drc file and decodes it into `out` (overwritten). */
ins_io_status ins_io_draco_read(const char *path, ins_io_mesh *out);

/* ------------------------------------------------------------------ glTF */

/* What a glTF file holds, counted. */
typedef struct ins_io_gltf_counts {
    size_t meshes;
    size_t nodes;
    size_t skins;
    size_t skin_joints; /* joints summed over all skins */
    size_t animations;
} ins_io_gltf_counts;

/* Loads a binary glTF (.glb) with TinyGLTF and counts its parts into `out`. */
ins_io_status ins_io_gltf_probe(const char *path, ins_io_gltf_counts *out);

#ifdef __cplusplus
}
#endif

#endif /* INS_IO_H */
