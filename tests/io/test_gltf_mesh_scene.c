/* The static glTF mesh reader in scene space (io/gltf_read_mesh.cpp): small .gltf files
 * written here (JSON and a .bin beside it) whose nodes scale, turn, mirror, instance and
 * skin a tetrahedron, each with the answer worked out by hand; the project's own glb
 * (its mesh at an identity node) read back exactly; and CesiumMan standing (../shared/data,
 * skipped when absent). */
#include "ins_io.h"
#include "ins_test.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------- a .gltf by hand */

/* The tetrahedron every file holds: vertices in centimetres, a unit normal each. */
#define NV 4
static const float tet_positions[NV * 3] = {0, 0, 0, 100, 0, 0, 0, 100, 0, 0, 0, 100};
static const float tet_normals[NV * 3] = {0, 0, 1, 1, 0, 0, 0.6f, 0.8f, 0, 0, 0.8f, 0.6f};
static const uint32_t tet_faces[12] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};

typedef struct {
    const uint8_t *joints;  /* [NV,4] JOINTS_0, or NULL: not skinned */
    const float *weights;   /* [NV,4] WEIGHTS_0 */
    const float *ibm;       /* [2,16] column-major inverse bind matrices of skin 0 */
    const char *scene_json; /* "nodes", "scenes", "scene" (and "skins") members */
} scene_file;

static size_t append(uint8_t *bin, size_t at, const void *data, size_t size)
{
    memcpy(bin + at, data, size);
    return at + size;
}

/* Writes DIR/NAME.gltf and DIR/NAME.bin; returns the .gltf's path (the caller frees).
 * Accessors: 0 POSITION, 1 NORMAL, 2 indices, 3 JOINTS_0, 4 WEIGHTS_0, 5 inverse bind
 * matrices (the last three only when skinned). */
static char *write_gltf(const char *dir, const char *name, const scene_file *f)
{
    uint8_t bin[1024];
    size_t p = 0, n = 0, i = 0, j = 0, w = 0, m = 0, end;
    n = append(bin, p, tet_positions, sizeof tet_positions);
    i = append(bin, n, tet_normals, sizeof tet_normals);
    end = append(bin, i, tet_faces, sizeof tet_faces);
    if (f->joints) {
        j = end;
        w = append(bin, j, f->joints, 4 * NV);
        m = append(bin, w, f->weights, sizeof(float) * 4 * NV);
        end = append(bin, m, f->ibm, sizeof(float) * 32);
    }
    char file[64], *bin_path, *path;
    snprintf(file, sizeof file, "%s.bin", name);
    bin_path = ins_test_path_join(dir, file);
    ins_test_write_file(bin_path, bin, end);
    free(bin_path);
    char json[4096];
    int k = snprintf(json, sizeof json,
        "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"uri\":\"%s\",\"byteLength\":%zu}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu},"
        "{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu},{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu}",
        file, end, p, n - p, n, i - n, i, sizeof tet_faces);
    if (f->joints)
        k += snprintf(json + k, sizeof json - (size_t)k,
                      ",{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%d},{\"buffer\":0,\"byteOffset\":%zu,"
                      "\"byteLength\":%zu},{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu}",
                      j, 4 * NV, w, m - w, m, end - m);
    k += snprintf(json + k, sizeof json - (size_t)k,
        "],\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":%d,\"type\":\"VEC3\","
        "\"min\":[0,0,0],\"max\":[100,100,100]},{\"bufferView\":1,\"componentType\":5126,\"count\":%d,"
        "\"type\":\"VEC3\"},{\"bufferView\":2,\"componentType\":5125,\"count\":12,\"type\":\"SCALAR\"}",
        NV, NV);
    if (f->joints)
        k += snprintf(json + k, sizeof json - (size_t)k,
                      ",{\"bufferView\":3,\"componentType\":5121,\"count\":%d,\"type\":\"VEC4\"},"
                      "{\"bufferView\":4,\"componentType\":5126,\"count\":%d,\"type\":\"VEC4\"},"
                      "{\"bufferView\":5,\"componentType\":5126,\"count\":2,\"type\":\"MAT4\"}",
                      NV, NV);
    k += snprintf(json + k, sizeof json - (size_t)k,
                  "],\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"NORMAL\":1%s},"
                  "\"indices\":2}]}],%s}",
                  f->joints ? ",\"JOINTS_0\":3,\"WEIGHTS_0\":4" : "", f->scene_json);
    ck_assert_int_lt(k, (int)sizeof json);
    snprintf(file, sizeof file, "%s.gltf", name);
    path = ins_test_path_join(dir, file);
    ins_test_write_file(path, json, strlen(json));
    return path;
}

static void read_ok(const char *path, int stored_space, ins_io_glb_mesh_data *g)
{
    ins_io_glb_mesh_options o = {stored_space};
    ck_assert_msg(ins_io_glb_mesh_read_with(path, &o, g) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_uint_eq(g->mesh.num_vertices, NV);
    ck_assert_uint_eq(g->mesh.num_faces, 4);
    ck_assert_ptr_nonnull(g->normals);
}

static void assert_near3(const float *got, double x, double y, double z, const char *what, int v)
{
    double e = fabs(got[0] - x) + fabs(got[1] - y) + fabs(got[2] - z);
    ck_assert_msg(e < 1e-5, "%s %d: (%g, %g, %g), expected (%g, %g, %g)", what, v, got[0], got[1], got[2], x, y,
                  z);
}

/* -------------------------------------------------------------------- cases */

/* As Blender writes a Z-up file in centimetres: a parent node scaled by 0.01 and turned
 * -90 degrees about X (Z up becomes Y up), moved by (1, 2, 3) m; the mesh on a child moved
 * 100 cm along its parent's x. A point p lands at t + 0.01 (p.x + 100, p.z, -p.y). */
START_TEST(scaled_turned_parent_places_the_mesh)
{
    char *dir = ins_test_temp_dir_make();
    const char *h = "0.70710678118654752";
    char json[512];
    snprintf(json, sizeof json,
             "\"nodes\":[{\"name\":\"root\",\"children\":[1],\"translation\":[1,2,3],\"rotation\":[-%s,0,0,%s],"
             "\"scale\":[0.01,0.01,0.01]},{\"mesh\":0,\"translation\":[100,0,0]}],\"scenes\":[{\"nodes\":[0]}],"
             "\"scene\":0", h, h);
    char *path = write_gltf(dir, "turned", &(scene_file){.scene_json = json});
    ins_io_glb_mesh_data g;
    read_ok(path, 0, &g);
    ck_assert_int_eq(g.node, 1);
    ck_assert_int_eq(g.skinned, 0);
    for (int v = 0; v < NV; v++) {
        const float *p = tet_positions + 3 * v, *n = tet_normals + 3 * v;
        assert_near3(g.mesh.positions + 3 * v, 1 + 0.01 * (p[0] + 100), 2 + 0.01 * p[2], 3 - 0.01 * p[1],
                     "position", v);
        assert_near3(g.normals + 3 * v, n[0], n[2], -n[1], "normal", v);
    }
    ck_assert_int_eq(memcmp(g.mesh.faces, tet_faces, sizeof tet_faces), 0); /* a turn keeps the winding */
    ins_io_glb_mesh_data_free(&g);
    /* stored_space: the positions as the file stores them */
    read_ok(path, 1, &g);
    ck_assert_int_eq(g.node, -1);
    ck_assert_int_eq(memcmp(g.mesh.positions, tet_positions, sizeof tet_positions), 0);
    ck_assert_int_eq(memcmp(g.normals, tet_normals, sizeof tet_normals), 0);
    ins_io_glb_mesh_data_free(&g);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

/* The same placement given as column-major matrices gives the same mesh. */
START_TEST(matrix_nodes_place_as_trs)
{
    char *dir = ins_test_temp_dir_make();
    const char *json =
        "\"nodes\":[{\"children\":[1],\"matrix\":[0.01,0,0,0, 0,0,-0.01,0, 0,0.01,0,0, 1,2,3,1]},"
        "{\"mesh\":0,\"matrix\":[1,0,0,0, 0,1,0,0, 0,0,1,0, 100,0,0,1]}],\"scenes\":[{\"nodes\":[0]}]";
    char *path = write_gltf(dir, "matrix", &(scene_file){.scene_json = json});
    ins_io_glb_mesh_data g;
    read_ok(path, 0, &g);
    for (int v = 0; v < NV; v++) {
        const float *p = tet_positions + 3 * v, *n = tet_normals + 3 * v;
        assert_near3(g.mesh.positions + 3 * v, 1 + 0.01 * (p[0] + 100), 2 + 0.01 * p[2], 3 - 0.01 * p[1],
                     "position", v);
        assert_near3(g.normals + 3 * v, n[0], n[2], -n[1], "normal", v);
    }
    ins_io_glb_mesh_data_free(&g);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

/* Scale (-2, 1, 1): a mirror, and not uniform. Normals go by the inverse transpose,
 * diag(-1/2, 1, 1), renormalised; the triangles are turned over to keep facing out. */
START_TEST(mirroring_node_turns_triangles_over)
{
    char *dir = ins_test_temp_dir_make();
    const char *json = "\"nodes\":[{\"mesh\":0,\"scale\":[-2,1,1]}],\"scenes\":[{\"nodes\":[0]}],\"scene\":0";
    char *path = write_gltf(dir, "mirror", &(scene_file){.scene_json = json});
    ins_io_glb_mesh_data g;
    read_ok(path, 0, &g);
    for (int v = 0; v < NV; v++) {
        const float *p = tet_positions + 3 * v, *n = tet_normals + 3 * v;
        assert_near3(g.mesh.positions + 3 * v, -2 * p[0], p[1], p[2], "position", v);
        double x = -0.5 * n[0], y = n[1], z = n[2], len = sqrt(x * x + y * y + z * z);
        assert_near3(g.normals + 3 * v, x / len, y / len, z / len, "normal", v);
    }
    for (int f = 0; f < 4; f++) {
        ck_assert_uint_eq(g.mesh.faces[3 * f], tet_faces[3 * f]);
        ck_assert_uint_eq(g.mesh.faces[3 * f + 1], tet_faces[3 * f + 2]);
        ck_assert_uint_eq(g.mesh.faces[3 * f + 2], tet_faces[3 * f + 1]);
    }
    ins_io_glb_mesh_data_free(&g);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

/* Only the default scene counts: the node in scene 0 that is not default is ignored, and
 * a mesh no node of the default scene shows is read as stored; so is one with no nodes. */
START_TEST(mesh_outside_the_default_scene_reads_as_stored)
{
    char *dir = ins_test_temp_dir_make();
    const char *other = "\"nodes\":[{\"mesh\":0,\"scale\":[3,3,3]},{\"name\":\"empty\"}],"
                        "\"scenes\":[{\"nodes\":[0]},{\"nodes\":[1]}],\"scene\":1";
    const char *second = "\"nodes\":[{\"name\":\"empty\"},{\"mesh\":0,\"scale\":[3,3,3]}],"
                         "\"scenes\":[{\"nodes\":[0]},{\"nodes\":[1]}],\"scene\":1";
    const char *none = "\"scenes\":[{\"nodes\":[]}]";
    for (int c = 0; c < 3; c++) {
        char *path = write_gltf(dir, "outside", &(scene_file){.scene_json = c == 0 ? other : c == 1 ? second : none});
        ins_io_glb_mesh_data g;
        read_ok(path, 0, &g);
        if (c == 1) {
            ck_assert_int_eq(g.node, 1);
            assert_near3(g.mesh.positions + 3, 300, 0, 0, "scene 1's scaled vertex", 1);
        } else {
            ck_assert_int_eq(g.node, -1);
            ck_assert_int_eq(memcmp(g.mesh.positions, tet_positions, sizeof tet_positions), 0);
        }
        ins_io_glb_mesh_data_free(&g);
        free(path);
    }
    ins_test_temp_dir_remove(dir);
}
END_TEST

/* Two nodes showing the mesh at one place are one mesh; at two places, refused. */
START_TEST(mesh_at_two_places_is_refused)
{
    char *dir = ins_test_temp_dir_make();
    const char *same = "\"nodes\":[{\"mesh\":0,\"translation\":[0,1,0]},{\"mesh\":0,\"translation\":[0,1,0]}],"
                       "\"scenes\":[{\"nodes\":[0,1]}]";
    const char *apart = "\"nodes\":[{\"mesh\":0},{\"children\":[2],\"translation\":[5,0,0]},{\"mesh\":0}],"
                        "\"scenes\":[{\"nodes\":[0,1]}]";
    char *path = write_gltf(dir, "same", &(scene_file){.scene_json = same});
    ins_io_glb_mesh_data g;
    read_ok(path, 0, &g);
    assert_near3(g.mesh.positions + 6, 0, 101, 0, "position", 2);
    ins_io_glb_mesh_data_free(&g);
    free(path);
    path = write_gltf(dir, "apart", &(scene_file){.scene_json = apart});
    ck_assert_int_eq(ins_io_glb_mesh_read(path, &g), INS_IO_STATUS_UNSUPPORTED);
    ck_assert_msg(strstr(ins_io_last_error(), "shown by nodes 0 and 2 at different places"), "%s",
                  ins_io_last_error());
    ck_assert_ptr_null(g.mesh.positions);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

/* A skinned mesh is posed by its skin at the joints' node transforms as stored, and its
 * own node's transform (scale 100 here) is ignored, as glTF says. The armature (node 1)
 * stands 10 m along x; joint "lower" (node 2) at (0, 1, 0) in it, joint "upper" (node 3)
 * 1 m above that and turned 90 degrees about z. The inverse bind matrices bind both at the
 * origin's armature without the turn: T(0, -1, 0) and T(0, -2, 0). So joint 0's skinning
 * matrix is T(10, 0, 0), joint 1's T(10, 0, 0) turned 90 degrees about (0, 2, 0). */
START_TEST(skinned_mesh_is_posed_by_its_joints)
{
    char *dir = ins_test_temp_dir_make();
    const char *h = "0.70710678118654752";
    char json[768];
    snprintf(json, sizeof json,
             "\"nodes\":[{\"mesh\":0,\"skin\":0,\"scale\":[100,100,100]},{\"name\":\"armature\",\"children\":[2],"
             "\"translation\":[10,0,0]},{\"name\":\"lower\",\"children\":[3],\"translation\":[0,1,0]},"
             "{\"name\":\"upper\",\"translation\":[0,1,0],\"rotation\":[0,0,%s,%s]}],"
             "\"skins\":[{\"joints\":[2,3],\"inverseBindMatrices\":5}],\"scenes\":[{\"nodes\":[0,1]}],\"scene\":0",
             h, h);
    static const float ibm[32] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1,
                                  1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -2, 0, 1};
    /* vertex 0 on joint 0, 1 and 2 on joint 1, 3 half and half (weights summing to 2: a
     * viewer normalises them, so does the reader) */
    static const uint8_t joints[16] = {0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0};
    static const float weights[16] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0};
    char *path = write_gltf(dir, "skinned", &(scene_file){joints, weights, ibm, json});
    ins_io_glb_mesh_data g;
    read_ok(path, 0, &g);
    ck_assert_int_eq(g.node, 0);
    ck_assert_int_eq(g.skinned, 1);
    /* joint 1 takes p to (10, 2, 0) + Rz90 (p - (0, 2, 0)), Rz90 (x, y, z) = (-y, x, z) */
    const float *p = g.mesh.positions, *n = g.normals;
    assert_near3(p + 0, 10, 0, 0, "position", 0);
    assert_near3(p + 3, 10 + 2, 2 + 100, 0, "position", 1);
    assert_near3(p + 6, 10 - 98, 2 + 0, 0, "position", 2);
    /* vertex 3 (0, 0, 100): the mean of (10, 0, 100) and (12, 2, 100) */
    assert_near3(p + 9, 11, 1, 100, "position", 3);
    assert_near3(n + 0, 0, 0, 1, "normal", 0);
    assert_near3(n + 3, 0, 1, 0, "normal", 1);
    assert_near3(n + 6, -0.8, 0.6, 0, "normal", 2);
    /* the blend A = (I + Rz90) / 2 is Rz45 shrunk by 1/sqrt(2) in x and y, 1 in z: A^-T
     * turns (0, 0.8, 0.6) by 45 degrees and stretches x and y by sqrt(2), to
     * (-0.8, 0.8, 0.6) before renormalising (A itself would give (-0.4, 0.4, 0.6)) */
    double x = -0.8, y = 0.8, z = 0.6, len = sqrt(x * x + y * y + z * z);
    assert_near3(n + 9, x / len, y / len, z / len, "normal", 3);
    ins_io_glb_mesh_data_free(&g);
    free(path);
    /* A weight on a joint the skin does not have is refused. */
    static const uint8_t bad[16] = {0, 0, 0, 0, 1, 0, 0, 0, 7, 0, 0, 0, 0, 1, 0, 0};
    path = write_gltf(dir, "bad", &(scene_file){bad, weights, ibm, json});
    ck_assert_int_eq(ins_io_glb_mesh_read(path, &g), INS_IO_STATUS_BAD_FILE);
    ck_assert_msg(strstr(ins_io_last_error(), "vertex 2 is weighted to joint 7 of a skin of 2"), "%s",
                  ins_io_last_error());
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

/* The project's own glb (gltf_write.c: the mesh at one identity node) reads back exactly
 * as written, plain and Draco. */
START_TEST(own_glb_round_trip_is_exact)
{
    char *dir = ins_test_temp_dir_make(), *plain = ins_test_path_join(dir, "own.glb"),
         *draco = ins_test_path_join(dir, "own_draco.glb");
    float positions[NV * 3];
    for (int i = 0; i < NV * 3; i++) positions[i] = tet_positions[i] * 0.0123f + 0.1f * (float)i;
    ins_io_glb_mesh m = {positions, tet_normals, NULL, NULL, tet_faces, NV, 4, NULL, 0, NULL};
    ck_assert_msg(ins_io_glb_write(plain, &m) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_msg(ins_io_glb_draco_write(draco, &m, NULL) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ins_io_glb_mesh_data g, raw;
    read_ok(plain, 0, &g);
    read_ok(plain, 1, &raw);
    ck_assert_int_eq(g.node, 0);
    ck_assert_int_eq(memcmp(g.mesh.positions, positions, sizeof positions), 0);
    ck_assert_int_eq(memcmp(g.normals, raw.normals, sizeof tet_normals), 0);
    ck_assert_int_eq(memcmp(g.mesh.faces, tet_faces, sizeof tet_faces), 0);
    ins_io_glb_mesh_data_free(&g);
    ins_io_glb_mesh_data_free(&raw);
    ins_io_glb_mesh_options o = {0};
    ck_assert_msg(ins_io_glb_mesh_read_with(draco, &o, &g) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_int_eq(g.draco, 1);
    ck_assert_int_eq(g.node, 0);
    o.stored_space = 1;
    ck_assert_int_eq(ins_io_glb_mesh_read_with(draco, &o, &raw), INS_IO_STATUS_OK);
    ck_assert_uint_eq(g.mesh.num_vertices, raw.mesh.num_vertices);
    ck_assert_int_eq(memcmp(g.mesh.positions, raw.mesh.positions, sizeof(float) * 3 * raw.mesh.num_vertices), 0);
    ins_io_glb_mesh_data_free(&g);
    ins_io_glb_mesh_data_free(&raw);
    free(plain), free(draco);
    ins_test_temp_dir_remove(dir);
}
END_TEST

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v, p[1] = (uint8_t)(v >> 8), p[2] = (uint8_t)(v >> 16), p[3] = (uint8_t)(v >> 24);
}

/* Rewrites the .glb at `path` with `edit` applied to its JSON (the BIN chunk kept). */
static void edit_glb_json(const char *path, void (*edit)(json_t *))
{
    FILE *f = fopen(path, "rb");
    ck_assert_ptr_nonnull(f);
    uint8_t *b = malloc(1 << 20);
    ck_assert_ptr_nonnull(b);
    size_t n = fread(b, 1, 1 << 20, f);
    fclose(f);
    ck_assert_uint_gt(n, 20);
    size_t json_size = get_u32(b + 12), bin_at = 20 + json_size;
    json_error_t err;
    json_t *g = json_loadb((const char *)b + 20, json_size, 0, &err);
    ck_assert_msg(g != NULL, "%s", err.text);
    edit(g);
    char *text = json_dumps(g, JSON_COMPACT);
    json_decref(g);
    size_t t = strlen(text), padded = (t + 3) & ~(size_t)3, total = 20 + padded + (n - bin_at);
    uint8_t *out = malloc(total);
    ck_assert_ptr_nonnull(out);
    memcpy(out, b, 20);
    put_u32(out + 8, (uint32_t)total);
    put_u32(out + 12, (uint32_t)padded);
    memset(out + 20, ' ', padded);
    memcpy(out + 20, text, t);
    memcpy(out + 20 + padded, b + bin_at, n - bin_at);
    ins_test_write_file(path, out, total);
    free(text), free(b), free(out);
}

static void scale_node_by_2(json_t *g)
{
    json_t *node = json_array_get(json_object_get(g, "nodes"), 0);
    json_object_set_new(node, "scale", json_pack("[iii]", 2, 2, 2));
    json_object_set_new(node, "translation", json_pack("[iii]", 0, 1, 0));
}

static void give_node_a_skin(json_t *g)
{
    json_object_set_new(json_array_get(json_object_get(g, "nodes"), 0), "skin", json_integer(0));
    json_object_set_new(g, "skins", json_pack("[{s:[i]}]", "joints", 0));
}

/* A Draco .glb (read by hand, not by tinygltf) is placed by its node too; a skinned one is
 * refused, its joints and weights being inside the Draco data. */
START_TEST(draco_glb_is_placed_by_its_node)
{
    char *dir = ins_test_temp_dir_make(), *path = ins_test_path_join(dir, "draco.glb");
    ins_io_glb_mesh m = {tet_positions, tet_normals, NULL, NULL, tet_faces, NV, 4, NULL, 0, NULL};
    ck_assert_msg(ins_io_glb_draco_write(path, &m, NULL) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    edit_glb_json(path, scale_node_by_2);
    ins_io_glb_mesh_data g, raw;
    ck_assert_msg(ins_io_glb_mesh_read(path, &g) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_int_eq(ins_io_glb_mesh_read_with(path, &(ins_io_glb_mesh_options){1}, &raw), INS_IO_STATUS_OK);
    ck_assert_int_eq(g.draco, 1);
    ck_assert_int_eq(g.node, 0);
    ck_assert_uint_eq(g.mesh.num_vertices, raw.mesh.num_vertices);
    for (size_t v = 0; v < raw.mesh.num_vertices; v++) {
        const float *r = raw.mesh.positions + 3 * v;
        assert_near3(g.mesh.positions + 3 * v, 2 * r[0], 2 * r[1] + 1, 2 * r[2], "position", (int)v);
    }
    ins_io_glb_mesh_data_free(&g);
    ins_io_glb_mesh_data_free(&raw);
    edit_glb_json(path, give_node_a_skin);
    ck_assert_int_eq(ins_io_glb_mesh_read(path, &g), INS_IO_STATUS_UNSUPPORTED);
    ck_assert_msg(strstr(ins_io_last_error(), "a skinned Draco mesh is not read"), "%s", ins_io_last_error());
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

static void extent(const ins_io_mesh *m, double e[3])
{
    float lo[3], hi[3];
    memcpy(lo, m->positions, sizeof lo), memcpy(hi, m->positions, sizeof hi);
    for (size_t v = 1; v < m->num_vertices; v++)
        for (int a = 0; a < 3; a++)
            lo[a] = fminf(lo[a], m->positions[3 * v + a]), hi[a] = fmaxf(hi[a], m->positions[3 * v + a]);
    for (int a = 0; a < 3; a++) e[a] = hi[a] - lo[a];
}

/* CesiumMan (a skinned mesh under a node turned to Y-up) stands in scene space: posed by its
 * skin at the joints' stored transforms it is as tall along +Y as the character reader's
 * bind pose (within 5%), where its stored positions lie along Z. */
START_TEST(cesium_man_stands)
{
    const char *glb = ins_test_data_path("CesiumMan.glb");
    if (!glb) return;
    ins_io_glb_mesh_data g, raw;
    ck_assert_msg(ins_io_glb_mesh_read(glb, &g) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_int_eq(g.skinned, 1);
    ck_assert_int_eq(ins_io_glb_mesh_read_with(glb, &(ins_io_glb_mesh_options){1}, &raw), INS_IO_STATUS_OK);
    ins_io_gltf_character c;
    ck_assert_msg(ins_io_gltf_character_read(glb, &(ins_io_gltf_options){0}, &c) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    double e[3], r[3], b[3];
    extent(&g.mesh, e), extent(&raw.mesh, r), extent(&c.mesh, b);
    ck_assert_msg(e[1] > e[0] && e[1] > e[2] && fabs(e[1] / b[1] - 1) < 0.05,
                  "scene extent (%g, %g, %g), bind pose's (%g, %g, %g)", e[0], e[1], e[2], b[0], b[1], b[2]);
    ck_assert_msg(r[2] > r[1], "stored extent (%g, %g, %g): not along z", r[0], r[1], r[2]);
    ins_io_gltf_character_free(&c);
    ins_io_glb_mesh_data_free(&g);
    ins_io_glb_mesh_data_free(&raw);
}
END_TEST

static Suite *gltf_mesh_scene_suite(void)
{
    Suite *s = suite_create("io_gltf_mesh_scene");
    TCase *tc = tcase_create("scene");
    tcase_add_test(tc, scaled_turned_parent_places_the_mesh);
    tcase_add_test(tc, matrix_nodes_place_as_trs);
    tcase_add_test(tc, mirroring_node_turns_triangles_over);
    tcase_add_test(tc, mesh_outside_the_default_scene_reads_as_stored);
    tcase_add_test(tc, mesh_at_two_places_is_refused);
    tcase_add_test(tc, skinned_mesh_is_posed_by_its_joints);
    tcase_add_test(tc, own_glb_round_trip_is_exact);
    tcase_add_test(tc, draco_glb_is_placed_by_its_node);
    tcase_add_test(tc, cesium_man_stands);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(gltf_mesh_scene_suite());
}
