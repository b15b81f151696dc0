/* ins_io: file formats for ins (PLY/OBJ meshes, OpenEXR images, Draco bitstreams, glTF,
 * skinned glTF characters and BVH motion capture).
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

/* ------------------------------------------------------ mesh clean-up */

/* All zero means: keep the largest component, no decimation. */
typedef struct ins_io_clean_options {
    size_t target_vertices;   /* > 0: decimate to about this many vertices (a closed mesh
                                 only); 0 or >= the vertex count: no decimation */
    int keep_all_components;  /* nonzero: keep every connected component */
    float max_normal_degrees; /* decimation: most a collapse may turn a face normal;
                                 0 = 45 */
} ins_io_clean_options;

/* What ins_io_mesh_clean did. */
typedef struct ins_io_clean_report {
    size_t components;                /* connected components of the input (0 when kept) */
    size_t component_faces_dropped;   /* faces of the smaller components */
    size_t degenerate_faces;          /* faces repeating a vertex, or of zero area */
    size_t nonmanifold_faces_dropped; /* faces reusing a directed edge (rare) */
    size_t unused_vertices_dropped;
    size_t vertices, faces;           /* the result's counts */
} ins_io_clean_report;

/* Cleans `mesh` in place (its arrays are replaced; free it as usual): keeps the
 * largest connected component (faces joined by shared vertices; ties: the one with
 * the lowest face index) unless options->keep_all_components; drops faces that repeat
 * a vertex; removes zero-area faces by collapsing their short edge or flipping their
 * long edge (which keeps a closed surface closed); drops unused vertices; then, when
 * options->target_vertices asks for it, decimates with OpenMesh's Decimater (quadric
 * error, no normal flips beyond max_normal_degrees, collapses that keep the mesh
 * manifold) and checks that every edge is still shared by exactly two faces. Surviving
 * vertices and faces keep their relative order (a face's vertices may be rotated);
 * UVs follow their vertex. options and report may be NULL. Errors:
 * INS_IO_STATUS_BAD_INPUT (bad indices, non-finite positions, decimating an open mesh,
 * nothing left), INS_IO_STATUS_INTERNAL (decimation broke watertightness); on failure
 * `mesh` is unchanged. */
ins_io_status ins_io_mesh_clean(ins_io_mesh *mesh, const ins_io_clean_options *options,
                                ins_io_clean_report *report);

/* Area-weighted vertex normals of `mesh` into out_normals [num_vertices, 3]
 * (overwritten): each vertex gets the normalised sum of its faces' (b - a) x (c - a),
 * so outward for counter-clockwise faces; (0, 0, 1) for a vertex no face of non-zero
 * area uses. */
ins_io_status ins_io_mesh_normals(float *out_normals, const ins_io_mesh *mesh);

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
 * channel_names[c] names channel c ("R", "G", "B", "A" for what viewers should read as
 * a colour image, vertex-animation textures included); names must be distinct. */
ins_io_status ins_io_exr_write(const char *path, const ins_io_image *image,
                               const char *const *channel_names);

/* Reads the channels named channel_names[0 .. num_channels-1] of an OpenEXR file
 * into `out` (overwritten), in that order, converted to float32. A named channel
 * the file lacks gives INS_IO_STATUS_BAD_FILE. */
ins_io_status ins_io_exr_read(const char *path, const char *const *channel_names,
                              int num_channels, ins_io_image *out);

/* ------------------------------------------------------------ PNG image */

/* An 8-bit image, channels interleaved: pixels [height, width, num_channels], row 0 at
 * the top; num_channels 1 (grey), 3 (RGB) or 4 (RGBA, straight alpha). Values are
 * sRGB-encoded colours. */
typedef struct ins_io_image8 {
    uint8_t *pixels;
    int width;
    int height;
    int num_channels;
} ins_io_image8;

/* Releases `image->pixels` (malloc'd) and zeroes `image`. */
void ins_io_image8_free(ins_io_image8 *image);

/* Encodes `image` as PNG bytes (8-bit, sRGB chunk) into `out` (overwritten). */
ins_io_status ins_io_png_encode(ins_io_buffer *out, const ins_io_image8 *image);

/* ins_io_png_encode, then an atomic write to `path`. */
ins_io_status ins_io_png_write(const char *path, const ins_io_image8 *image);

/* Reads any PNG (grey, palette, 16-bit, with or without alpha) into `out`
 * (overwritten), converted to 8 bits: 4 channels when the file has alpha (or tRNS),
 * else 3. A file without the PNG signature, or truncated or corrupt, gives
 * INS_IO_STATUS_BAD_FILE. */
ins_io_status ins_io_png_read(const char *path, ins_io_image8 *out);

/* The same from `size` bytes in memory. */
ins_io_status ins_io_png_decode(const uint8_t *data, size_t size, ins_io_image8 *out);

/* Decodes a baseline or progressive JPEG from `size` bytes into `out` (overwritten):
 * 3 channels (grey and YCbCr become RGB). Not a JPEG, truncated, corrupt, over 2^28
 * pixels: INS_IO_STATUS_BAD_FILE; CMYK: INS_IO_STATUS_BAD_FILE too (libjpeg cannot
 * convert it to RGB). */
ins_io_status ins_io_jpeg_decode(const uint8_t *data, size_t size, ins_io_image8 *out);

/* Encodes a grey or RGB `image` as a baseline JPEG at `quality` (1-100) into `out`
 * (overwritten). Tests and the fuzzers' seed corpus use it: ins itself writes PNG. */
ins_io_status ins_io_jpeg_encode(ins_io_buffer *out, const ins_io_image8 *image, int quality);

/* ----------------------------------------------------------------- Draco */

typedef enum ins_io_draco_method {
    /* Keeps vertex and face order: vertex i of the input is vertex i of the
     * output. Needed wherever vertex identity matters (per-frame meshes). */
    INS_IO_DRACO_METHOD_SEQUENTIAL = 0,
    /* Smaller, but renumbers vertices and faces (see draco_mesh.cpp). */
    INS_IO_DRACO_METHOD_EDGEBREAKER,
} ins_io_draco_method;

/* All zero means: sequential, 14 position bits, 12 UV bits (10 normal and colour bits
 * where the glTF writer encodes those). */
typedef struct ins_io_draco_options {
    ins_io_draco_method method;
    int position_bits; /* 1..30 bits per coordinate over the bounding box; 0 = 14 */
    int uv_bits;       /* 1..30; 0 = 12 */
    int normal_bits;   /* 1..30 (octahedral); 0 = 10 */
    int color_bits;    /* 1..30; 0 = 10 */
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

/* A static mesh read from a glTF file (io/gltf_read_mesh.cpp). */
typedef struct ins_io_glb_mesh_data {
    ins_io_mesh mesh;         /* the first mesh's TRIANGLES primitives concatenated, in file
                               * order; uvs = TEXCOORD_0, NULL unless every primitive has it */
    float *normals;           /* [V,3] as stored, or NULL unless every primitive has them */
    uint8_t *texture;         /* the base-colour image's bytes as stored (encoded, e.g. PNG),
                               * or NULL when the first textured material has none */
    size_t texture_size;
    char texture_mime[32];    /* "image/png", "image/jpeg" (from the bytes), or "" */
    size_t num_morph_targets; /* morph targets of the first primitive */
    size_t num_animations;
    int draco;                /* 1: a primitive was KHR_draco_mesh_compression (decoded;
                               * normals are then NULL) */
    int node;                 /* the node of the default scene that shows the mesh and
                               * placed it in scene space, or -1: none (read as stored) */
    int skinned;              /* 1: that node has a skin, which posed the mesh */
} ins_io_glb_mesh_data;

/* How to read it; all zero: the defaults. */
typedef struct ins_io_glb_mesh_options {
    int stored_space; /* 1: positions and normals as stored in the mesh, without its node's
                       * transform or skin (0: in scene space, as a viewer shows it) */
} ins_io_glb_mesh_options;

/* Reads the first mesh of a .glb (or .gltf with its resources beside it) into `out`
 * (overwritten; zeroed on failure), in scene space (glTF: metres, +Y up): by the world
 * transform (matrix or TRS, through every parent) of the node of the default scene
 * (`scene`, else scene 0, else every root when there are no scenes) that shows it, normals
 * by its inverse transpose and renormalised, triangles turned over when it mirrors. A
 * skinned node is posed by its skin at the joints' node transforms as stored (glTF ignores
 * the skinned node's own transform), as a viewer shows it without animation; morph target
 * weights are not applied. A mesh no node of the scene shows is read as stored; one shown
 * by several nodes at different places is refused (UNSUPPORTED). An identity world
 * transform (the project's own files) leaves every value exactly as stored.
 * Errors: INS_IO_STATUS_IO_ERROR (cannot open), INS_IO_STATUS_BAD_FILE (not glTF, no mesh
 * or triangles, accessors out of bounds, non-finite positions, a bad node hierarchy, a
 * singular world transform, bad skin weights or joints), INS_IO_STATUS_UNSUPPORTED
 * (non-triangle primitives, sparse accessors, a skinned Draco mesh, the mesh at several
 * places). `options` may be NULL (defaults). */
ins_io_status ins_io_glb_mesh_read_with(const char *path, const ins_io_glb_mesh_options *options,
                                        ins_io_glb_mesh_data *out);

/* ins_io_glb_mesh_read_with with the default options (scene space). */
ins_io_status ins_io_glb_mesh_read(const char *path, ins_io_glb_mesh_data *out);

/* Releases everything in `data` and zeroes it (no-op when zeroed). */
void ins_io_glb_mesh_data_free(ins_io_glb_mesh_data *data);

/* -------------------------------------------------------- glTF writing */

/* Binary glTF 2.0 (.glb) writers (io/gltf_write.c): one mesh in one node in one scene,
 * asset.generator "ins", every file passing the Khronos glTF validator with no errors
 * or warnings (tests/io/check_gltf_validator.sh). All write atomically.
 *
 * Input checks (INS_IO_STATUS_BAD_INPUT, nothing written): no vertices or no faces, a
 * non-finite position, normal, uv or colour, a zero normal, a face index >= V, a
 * texture that is not PNG bytes, a texture without uvs. Normals are renormalised and
 * colours clamped to [0, 1] on the way out; the caller's arrays are never changed.
 * Indices are UNSIGNED_SHORT when V <= 65535, else UNSIGNED_INT. */

/* A mesh to write; the writer copies what it needs and takes no ownership. */
typedef struct ins_io_glb_mesh {
    const float *positions;     /* [V,3] */
    const float *normals;       /* [V,3] unit, or NULL: computed (area-weighted) */
    const float *uvs;           /* [V,2] in [0,1], v down as glTF expects, or NULL */
    const float *colors;        /* [V,3] linear RGB vertex colours (COLOR_0), or NULL */
    const uint32_t *faces;      /* [F,3] counter-clockwise */
    size_t num_vertices;
    size_t num_faces;
    const uint8_t *texture_png; /* encoded PNG (base colour, sRGB), or NULL: none */
    size_t texture_png_size;
    const char *texture_uri;    /* or NULL; when set, the base colour image is this URI
                                 * reference (a PNG the caller writes, e.g. "texture.png"
                                 * beside the .glb; non-empty UTF-8) instead of texture_png,
                                 * which is then ignored: a sequence shares one texture */
} ins_io_glb_mesh;

/* One static mesh: POSITION (with min/max), NORMAL, TEXCOORD_0 when uvs, COLOR_0 when
 * colors, and a metallicRoughness material (metallic 0, roughness 1) whose
 * baseColorTexture is the PNG embedded in the binary chunk (sampler linear, repeat),
 * or a plain white one without a texture. */
ins_io_status ins_io_glb_write(const char *path, const ins_io_glb_mesh *mesh);

/* The same with the mesh in KHR_draco_mesh_compression (listed in extensionsUsed and
 * extensionsRequired): the Draco bitstream (ins_io_draco_encode's codec with normals
 * and colours too) in a buffer view, the primitive's accessors with count, type and
 * POSITION's min/max but no buffer view. `options` as for ins_io_draco_encode (NULL:
 * defaults); the sequential method keeps vertex i as vertex i (edgebreaker does
 * not, so per-frame meshes must use sequential). */
ins_io_status ins_io_glb_draco_write(const char *path, const ins_io_glb_mesh *mesh,
                                     const ins_io_draco_options *options);

/* An animated mesh written frame by frame: the canonical mesh plus one morph target per
 * frame (POSITION and NORMAL deltas from the canonical mesh, POSITION with min/max),
 * named frame_000000, ... in the mesh's extras.targetNames, mesh weights those of frame 0
 * (1, 0, ..., 0: a viewer that does not play shows the motion's first pose), and one
 * animation whose sampler's input is the frame times k / fps, k = 0 .. num_frames, and
 * output the weights, one-hot per frame ([num_frames + 1, num_frames] floats; the closing
 * key at num_frames / fps holds the last frame, so the clip lasts num_frames / fps),
 * driving the node's "weights". Memory stays O(V + F + num_frames): each frame's deltas go to
 * an unlinked temporary file beside `path` as they come, and the .glb is assembled
 * at commit. */
typedef struct ins_io_anim_glb ins_io_anim_glb;

/* All zero means: 30 fps, STEP interpolation. */
typedef struct ins_io_anim_glb_options {
    float fps;  /* frames per second, > 0; 0 means 30 */
    int linear; /* nonzero: LINEAR interpolation between frames instead of STEP */
} ins_io_anim_glb_options;

/* Starts an animation of `num_frames` (>= 1) frames of `canonical` (checked as for
 * ins_io_glb_write; copied, so it need not outlive this call). `options` may be NULL.
 * On success *out owns the writer: finish it with ins_io_anim_glb_commit or
 * ins_io_anim_glb_abort. On failure *out is NULL and nothing is left on disk. */
ins_io_status ins_io_anim_glb_open(ins_io_anim_glb **out, const char *path,
                                   const ins_io_glb_mesh *canonical, int num_frames,
                                   const ins_io_anim_glb_options *options);

/* Adds the next frame: positions [V,3] of the canonical mesh's vertices, normals [V,3]
 * or NULL (computed from the positions and the canonical faces). A non-finite value
 * or a frame beyond num_frames gives INS_IO_STATUS_BAD_INPUT. Any failure is sticky:
 * later calls and the commit return it, so a file never misses a frame. */
ins_io_status ins_io_anim_glb_add_frame(ins_io_anim_glb *w, const float *positions,
                                        const float *normals);

/* Writes the .glb atomically and frees `w` (also on failure). Fewer frames than
 * announced give INS_IO_STATUS_BAD_INPUT, and no file. */
ins_io_status ins_io_anim_glb_commit(ins_io_anim_glb *w);

/* Frees `w`, leaving no output (any old file intact); NULL is a no-op. */
void ins_io_anim_glb_abort(ins_io_anim_glb *w);

/* The texel layout of a vertex-animation texture (VAT) of V vertices and F frames: the
 * image is `width` = min(V, INS_IO_VAT_MAX_WIDTH) texels wide; vertex i of frame f is
 * texel (i mod width, f * rows_per_frame + i div width), rows_per_frame = ceil(V / width),
 * so the image is width x F * rows_per_frame (row 0 at the top). */
#define INS_IO_VAT_MAX_WIDTH 4096
/* The most rows a VAT may have: the texture size every WebGL 2 / desktop GPU takes. */
#define INS_IO_VAT_MAX_HEIGHT 16384

typedef struct ins_io_vat_layout {
    int width, rows_per_frame, height;
} ins_io_vat_layout;

/* The layout of V >= 1 vertices and F >= 1 frames; INS_IO_STATUS_BAD_INPUT (with a
 * message naming the most frames that fit) when the height would pass
 * INS_IO_VAT_MAX_HEIGHT. */
ins_io_status ins_io_vat_layout_make(ins_io_vat_layout *out, size_t num_vertices, int num_frames);

/* The canonical mesh for a vertex-animation-texture player: as ins_io_glb_write plus
 * TEXCOORD_1 = the centre of vertex i's texel in frame 0 of the layout above,
 * ((i mod width + 0.5) / width, (i div width + 0.5) / height) (TEXCOORD_0 when the mesh
 * has no UVs, since glTF allows no gap in the sets); frame f's texel is that plus
 * (0, f / F). The mesh's extras hold
 * {"ins_vat": {"positions": positions_exr, "normals": normals_exr, "frames": num_frames,
 * "fps": fps, "uv_set": 1 or 0, "width", "rows_per_frame", "height"}}; the EXR images'
 * channels R, G, B are x, y, z. The EXR names are stored as given (relative to the .glb,
 * by convention), non-empty UTF-8; num_frames >= 1, fps > 0 finite, and the layout must
 * fit (ins_io_vat_layout_make), else INS_IO_STATUS_BAD_INPUT. */
ins_io_status ins_io_vat_glb_write(const char *path, const ins_io_glb_mesh *mesh,
                                   int num_frames, float fps, const char *positions_exr,
                                   const char *normals_exr);

/* A skinned character (a rig): the mesh bound to a skeleton as a glTF skin, its joints
 * animated by node TRS channels, with optional morph targets (pose correctives) whose
 * weights are animated too. Scene: node 0 holds the mesh and the skin (at the scene's
 * root, no transform, as glTF requires of a skinned mesh), nodes 1 .. J the joints (node
 * 1 + j is joint j, named), their rest pose rotation-free: translation = rest joint minus
 * its parent's, so joint j's inverse bind matrix is a translation by -rest_joints[j].
 * JOINTS_0 is UNSIGNED_BYTE (J <= 256), WEIGHTS_0 FLOAT. With frames, one animation
 * "ins" whose keys are at k / fps, k = 0 .. frames - 1, plus a closing key at frames /
 * fps repeating the last (so the clip lasts frames / fps, as anim-glb's), LINEAR: every
 * joint's rotation, the translations of the joints `animate_translation` marks, and the
 * mesh node's morph weights when there are targets. The default pose (no animation) is
 * the rest pose, which is the mesh as given. Checks as ins_io_glb_write, plus: weights
 * finite and >= 0 summing to 1 within 1e-3 per vertex, joint indices < J, parents[j] < j,
 * unit quaternions and finite values (INS_IO_STATUS_BAD_INPUT). Written atomically. */
#define INS_IO_RIG_MAX_JOINTS 256
typedef struct ins_io_rig_glb {
    ins_io_glb_mesh mesh;          /* positions in the bind (rest) pose */
    const uint8_t *joints;         /* [V,4] joint indices */
    const float *weights;          /* [V,4] */
    int num_joints;                /* J, 1 .. INS_IO_RIG_MAX_JOINTS */
    const int *parents;            /* [J] -1 for a root; parents[j] < j */
    const float *rest_joints;      /* [J,3] joint positions in the bind pose */
    const char *const *joint_names; /* [J] or NULL ("joint_J") */
    int num_targets;               /* K >= 0 morph targets */
    const float *target_positions; /* [K,V,3] position deltas in the bind pose */
    const char *const *target_names; /* [K] or NULL; in mesh.extras.targetNames */
    int num_frames;                /* F >= 0; 0: no animation */
    float fps;                     /* > 0 when F > 0 */
    const float *rotations;        /* [F,J,4] local rotations, unit quaternions x, y, z, w */
    const float *translations;     /* [F,J,3] local translations */
    const uint8_t *animate_translation; /* [J] nonzero: a translation channel */
    const float *target_weights;   /* [F,K] per-frame morph weights (K > 0) */
    const char *extras_json;       /* a JSON object for the mesh's extras (merged beside
                                    * targetNames), or NULL */
} ins_io_rig_glb;

ins_io_status ins_io_rig_glb_write(const char *path, const ins_io_rig_glb *rig);

/* ------------------------------------------------------ skeleton, motion */

/* Transforms are affine 3x4 matrices, row-major, rows of [A | t]: a point p maps to
 * A p + t. A [J,3,4] array holds one per joint, 12 floats each.
 *
 * Forward kinematics: G_j = G_parent(j) L_j, with G_j = L_j for a root, where L_j is
 * joint j's local transform (relative to its parent; a root's relative to the
 * skeleton's space). Bone transform (docs/DATASET.md): B_j(t) = G_j(t) G_j(rest)^-1,
 * which maps rest-pose points to frame t. */

/* A tree of joints with its rest pose, shared by the BVH and glTF readers. */
typedef struct ins_io_skeleton {
    int num_joints;     /* J >= 1 */
    char **names;       /* [J] NUL-terminated joint names */
    int *parents;       /* [J] parent joint, -1 for a root; parents[j] < j */
    float *rest_local;  /* [J,3,4] rest transforms relative to the parent (roots: to
                         * the skeleton's space) */
    float *rest_global; /* [J,3,4] rest transforms in the skeleton's space: forward
                         * kinematics of rest_local */
    float *rest_joints; /* [J,3] rest joint positions: rest_global's translations */
} ins_io_skeleton;

/* Releases what a reader allocated and zeroes `skeleton` (no-op when zeroed). */
void ins_io_skeleton_free(ins_io_skeleton *skeleton);

/* A sampled animation of a skeleton's joints. */
typedef struct ins_io_motion {
    int num_frames; /* F >= 0 */
    int num_joints; /* J, as the skeleton it animates */
    double fps;     /* frames per second; 0 for a single pose */
    float *local;   /* [F,J,3,4] each joint's local transform [R | t] per frame
                     * (may be NULL when F = 0). R is a rotation for BVH; for glTF
                     * it is rotation * scale (TRS), a rotation wherever the file's
                     * scales are 1 */
} ins_io_motion;

/* Releases what a reader allocated and zeroes `motion` (no-op when zeroed). */
void ins_io_motion_free(ins_io_motion *motion);

/* Forward kinematics: global[J,3,4] (overwritten) from local[J,3,4], both in the
 * layout above; computed in double (fails only with INS_IO_STATUS_NO_MEMORY). */
ins_io_status ins_io_skeleton_globals(const ins_io_skeleton *skeleton, const float *local,
                                      float *global);

/* Bone transforms of frame `frame` (0 <= frame < motion->num_frames):
 * bones[J,3,4] (overwritten) = G_j(frame) G_j(rest)^-1 with G(rest) =
 * skeleton->rest_global. Rigid when the motion's local transforms are (always for
 * BVH; for glTF when its joints are not scaled relative to the bind pose).
 * motion->num_joints must equal skeleton->num_joints and `frame` be in range
 * (contract: aborts otherwise). A singular rest transform or a non-finite result
 * gives INS_IO_STATUS_BAD_INPUT. Thread-safe; computed in double. */
ins_io_status ins_io_motion_bones(const ins_io_skeleton *skeleton, const ins_io_motion *motion,
                                  int frame, float *bones);

/* Linear blend skinning: out[v] = sum_k weights[v,k] * bones[joints[v,k]] (p_v), for
 * p_v = positions[v]. out [V,3] (overwritten, must not overlap `positions`),
 * positions [V,3], joints [V,4] joint indices < num_joints, weights [V,4],
 * bones [num_joints,3,4] (as from ins_io_motion_bones). An index >= num_joints with
 * a nonzero weight is a contract violation. */
void ins_io_skin_positions(float *out, const float *positions, const uint16_t *joints,
                           const float *weights, size_t num_vertices, const float *bones,
                           int num_joints);

/* ----------------------------------------------------------------- weld */

/* Welds vertices that lie within `tolerance` (Euclidean, >= 0; 0 welds only equal
 * positions) of each other, transitively. positions [V,3], finite (contract).
 * map[V] (overwritten) receives each vertex's welded index; welded vertices are
 * numbered in the order their lowest original vertex appears (so map[v] <= v, and a
 * caller can give welded vertex w that vertex's position). Returns the number of
 * welded vertices; 0 for V = 0, or when out of memory (with ins_io_last_error()
 * set). O(V log V) plus, per cell of a tolerance-sized grid, the square of the
 * number of vertices in it (a few for meshes split along seams). */
size_t ins_io_weld_positions(uint32_t *map, const float *positions, size_t num_vertices,
                             double tolerance);

/* ------------------------------------------------------------------ BVH */

/* The most joints (ROOT and JOINT entries; End Sites are not joints) a BVH file may
 * have; more gives INS_IO_STATUS_BAD_FILE. */
#define INS_IO_BVH_MAX_JOINTS 256

/* The largest magnitude accepted for any number in a BVH file (an OFFSET, a root
 * position, an angle in degrees); beyond it the file is rejected as corrupt. */
#define INS_IO_BVH_MAX_VALUE 1e6

/* All zero means: lengths kept in the file's units, the frame count enforced. */
typedef struct ins_io_bvh_options {
    /* Every length (OFFSETs and position channels) is multiplied by this; 0 means 1.
     * The CMU clips (cgspeed's conversion) are in the CMU ASF unit, inches / 0.45
     * (5.6444 cm): 0.056444 gives metres, and 01_01's rest skeleton is then 1.45 m
     * from its lowest End Site (toe) to its highest (head). */
    double scale;
    /* When > 0, overrides `scale`: lengths are scaled so that the rest skeleton's
     * height, the Y extent of its joints and End Sites, equals this (in the units
     * the caller wants). */
    double height;
    /* Nonzero: frame lines beyond the "Frames:" count are ignored instead of being
     * an error (some exporters write one more, e.g. assimp's Boxing_Toes.bvh). */
    int ignore_extra_frames;
} ins_io_bvh_options;

/* Reads a Biovision hierarchy file. `skeleton` (overwritten) gets the ROOT and
 * JOINT entries in file order (so a parent comes before its children; several
 * ROOTs give several roots), rest_local = [I | OFFSET]. `motion` (overwritten)
 * gets every frame: a joint's local transform is R = R_1 R_2 R_3, the rotation
 * channels' axis rotations (degrees) multiplied in the order CHANNELS lists them,
 * and t = its position channels when it has them (they replace the OFFSET, as
 * exporters that give every joint 6 channels expect), else its OFFSET. fps =
 * 1 / Frame Time. `options` may be NULL.
 *
 * Errors (INS_IO_STATUS_BAD_FILE, message "PATH:LINE: problem"): an unknown keyword,
 * a missing or extra brace, CHANNELS other than 3 rotations or 3 positions + 3
 * rotations (or a count that does not match the names listed), a number that is
 * not finite or exceeds INS_IO_BVH_MAX_VALUE, more than INS_IO_BVH_MAX_JOINTS
 * joints, a frame line with the wrong number of values, and fewer or more frame
 * lines than "Frames:" says (each frame is one line; see ignore_extra_frames). On
 * failure both outputs are zeroed. */
ins_io_status ins_io_bvh_read(const char *path, const ins_io_bvh_options *options,
                              ins_io_skeleton *skeleton, ins_io_motion *motion);

/* ----------------------------------------------------- skinned glTF */

/* An 8-bit RGBA image. */
typedef struct ins_io_texture {
    uint8_t *pixels; /* [height, width, 4] RGBA, row 0 at the top (glTF's v = 0) */
    int width;
    int height;
} ins_io_texture;

/* Releases `texture->pixels` and zeroes `texture`. */
void ins_io_texture_free(ins_io_texture *texture);

/* All zero means: 30 fps, the file's first animation, texture decoded. */
typedef struct ins_io_gltf_options {
    double fps;                 /* animation sampling rate; 0 means 30 */
    const char *animation_name; /* select the animation by name; NULL: by index */
    int animation_index;        /* 0-based, used when animation_name is NULL */
    int skip_texture;           /* nonzero: do not decode images (texture stays empty) */
} ins_io_gltf_options;

/* A skinned character from a glTF 2.0 file: the first node (in node order) that has
 * both a mesh and a skin. Everything is in scene space (glTF: metres, +Y up), as a
 * viewer shows it: the mesh bound where the skeleton root's default pose puts it
 * (bind_to_scene, applied to the file's vertices); the skinned mesh node's own
 * transform is ignored, as the glTF spec says. */
typedef struct ins_io_gltf_character {
    /* The mesh as the file has it: the primitives (TRIANGLES) concatenated,
     * vertices split along UV seams. uvs (TEXCOORD_0) NULL when none has them. */
    ins_io_mesh mesh;
    float *normals;    /* [V,3] or NULL when no primitive has normals */
    uint16_t *joints;  /* [V,4] skeleton joint indices (not the skin's order) */
    float *weights;    /* [V,4] sorted largest first, summing to 1; unused slots 0.
                        * JOINTS_1/WEIGHTS_1, when present, compete for the 4 slots */

    /* The mesh welded: vertices within 1e-6 of the bounding-box diagonal merged
     * (ins_io_weld_positions), faces rewritten, faces made degenerate dropped;
     * uvs NULL. Welded vertex w has the position of its lowest original vertex. */
    ins_io_mesh welded;
    uint32_t *weld_map;      /* [V] the welded vertex of each original vertex */
    uint16_t *welded_joints; /* [W,4] */
    float *welded_weights;   /* [W,4] as `weights`; where merged vertices disagree,
                              * the mean of their weights, 4 largest kept, renormalised */

    /* The skin's joints as a skeleton, parents restricted to the skin's joints (a
     * joint's parent is its nearest ancestor node in the skin). Order: the skin's,
     * or by depth when the skin lists a child before its parent. The rest pose is
     * the bind pose: rest_global = inverse bind matrix^-1, so rest_joints are where
     * the mesh is bound, and B = G(t) IBM from ins_io_motion_bones. */
    ins_io_skeleton skeleton;
    int *joint_nodes;          /* [J] the glTF node of each skeleton joint */
    float *inverse_bind;       /* [J,3,4] the inverse bind matrices in scene space, skeleton
                                * order: the file's times bind_to_scene^-1 */
    float bind_to_scene[12];   /* [3,4] M = G_root IBM_root (default pose): the file's
                                * bind space to the scene */

    /* The nodes' own (un-animated) transforms as a one-frame motion (fps 0): the
     * pose the file shows without animation, usually but not necessarily the bind
     * pose. */
    ins_io_motion node_pose;
    /* The selected animation sampled at options->fps from t = 0 to its last key
     * (frames = floor(duration * fps) + 1), LINEAR (slerp for rotations), STEP or
     * CUBICSPLINE; a property without a channel keeps the node's value. Animated
     * nodes above the skeleton's roots are followed too. 0 frames when the file has
     * no animation. */
    ins_io_motion motion;
    int animation;           /* index of the sampled animation, -1 when none */
    int num_animations;
    char **animation_names;  /* [num_animations], "" for an unnamed one */

    /* The base-colour texture of the first primitive whose material has one,
     * decoded to RGBA8; pixels NULL when there is none or options->skip_texture. */
    ins_io_texture texture;
} ins_io_gltf_character;

/* Releases everything in `character` and zeroes it (no-op when zeroed). */
void ins_io_gltf_character_free(ins_io_gltf_character *character);

/* Loads the skinned character of a .glb (or .gltf with its resources beside it)
 * into `out` (overwritten; zeroed on failure). `options` may be NULL. Errors:
 * INS_IO_STATUS_IO_ERROR (cannot open), INS_IO_STATUS_BAD_FILE (not glTF, truncated,
 * no node with a mesh and a skin, accessors out of bounds, a vertex without skin
 * weight, a joint index outside the skin, non-finite data),
 * INS_IO_STATUS_UNSUPPORTED (non-triangle primitives, Draco-compressed meshes),
 * INS_IO_STATUS_BAD_INPUT (an animation name or index the file does not have). */
ins_io_status ins_io_gltf_character_read(const char *path, const ins_io_gltf_options *options,
                                         ins_io_gltf_character *out);

#ifdef __cplusplus
}
#endif

#endif /* INS_IO_H */
