/* PLY and OBJ meshes through OpenMesh (io/mesh_openmesh.cpp). */
#include "ins_io.h"
#include "ins_test.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A closed octahedron (manifold, 6 vertices, 8 faces) at awkward coordinates that
 * no short decimal prints exactly, with UVs. */
static const uint32_t octahedron_faces[8 * 3] = {
    0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5,
};

static void make_octahedron(ins_io_mesh *m, float *positions, float *uvs, uint32_t *faces)
{
    static const float dirs[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0},
                                     {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int v = 0; v < 6; v++) {
        for (int k = 0; k < 3; k++) {
            positions[3 * v + k] = dirs[v][k] * (1.0f / 3.0f) + 0.1f * (float)(v + k) + 1e-7f;
        }
        uvs[2 * v] = (float)v / 7.0f;
        uvs[2 * v + 1] = 1.0f - (float)v / 11.0f;
    }
    memcpy(faces, octahedron_faces, sizeof octahedron_faces);
    m->positions = positions;
    m->uvs = uvs;
    m->faces = faces;
    m->num_vertices = 6;
    m->num_faces = 8;
}

/* Writes the octahedron (with or without UVs) to dir/name and reads it back. */
static void round_trip(const char *name, int with_uvs, ins_io_mesh *in, ins_io_mesh *out,
                       float *positions, float *uvs, uint32_t *faces)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, name);
    make_octahedron(in, positions, uvs, faces);
    if (!with_uvs) {
        in->uvs = NULL;
    }
    ck_assert_msg(ins_io_mesh_write(path, in) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_int_eq(ins_test_count_entries(dir), 1); /* no temporary file left */
    ck_assert_msg(ins_io_mesh_read(path, out) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    free(path);
    ins_test_temp_dir_remove(dir);
}

START_TEST(ply_round_trip_is_exact)
{
    float p[18], uv[12];
    uint32_t f[24];
    ins_io_mesh in, out;
    round_trip("m.ply", 1, &in, &out, p, uv, f);
    ck_assert_uint_eq(out.num_vertices, 6);
    ck_assert_uint_eq(out.num_faces, 8);
    ck_assert_mem_eq(out.positions, in.positions, sizeof p);
    ck_assert_ptr_nonnull(out.uvs);
    ck_assert_mem_eq(out.uvs, in.uvs, sizeof uv);
    ck_assert_mem_eq(out.faces, in.faces, sizeof f);
    ins_io_mesh_free(&out);
    ck_assert_ptr_null(out.positions);
}
END_TEST

START_TEST(ply_without_uvs_reads_back_without_uvs)
{
    float p[18], uv[12];
    uint32_t f[24];
    ins_io_mesh in, out;
    round_trip("m.ply", 0, &in, &out, p, uv, f);
    ck_assert_ptr_null(out.uvs);
    ck_assert_mem_eq(out.positions, in.positions, sizeof p);
    ins_io_mesh_free(&out);
}
END_TEST

START_TEST(ply_is_binary_little_endian)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "m.ply");
    float p[18], uv[12];
    uint32_t f[24];
    ins_io_mesh in;
    make_octahedron(&in, p, uv, f);
    ck_assert_int_eq(ins_io_mesh_write(path, &in), INS_IO_STATUS_OK);
    ins_io_buffer b;
    ck_assert_int_eq(ins_io_file_read(&b, path), INS_IO_STATUS_OK);
    const char *want = "ply\nformat binary_little_endian";
    ck_assert_uint_ge(b.size, strlen(want));
    ck_assert_mem_eq(b.data, want, strlen(want));
    ins_io_buffer_free(&b);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(obj_round_trip_is_exact_at_9_digits)
{
    /* OBJ is text; 9 significant digits are enough for every float to read back
     * as itself, so even the awkward coordinates survive exactly. */
    float p[18], uv[12];
    uint32_t f[24];
    ins_io_mesh in, out;
    round_trip("m.obj", 1, &in, &out, p, uv, f);
    ck_assert_uint_eq(out.num_vertices, 6);
    ck_assert_uint_eq(out.num_faces, 8);
    ck_assert_mem_eq(out.positions, in.positions, sizeof p);
    ck_assert_ptr_nonnull(out.uvs);
    ck_assert_mem_eq(out.uvs, in.uvs, sizeof uv);
    ck_assert_mem_eq(out.faces, in.faces, sizeof f);
    ins_io_mesh_free(&out);
}
END_TEST

START_TEST(write_rejects_non_manifold_face)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "bad.ply");
    /* Three triangles on one edge (0,1): a half-edge mesh cannot hold the third. */
    float p[5 * 3] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1};
    uint32_t f[3 * 3] = {0, 1, 2, 1, 0, 3, 0, 1, 4};
    ins_io_mesh m = {.positions = p, .faces = f, .num_vertices = 5, .num_faces = 3};
    ck_assert_int_eq(ins_io_mesh_write(path, &m), INS_IO_STATUS_BAD_INPUT);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "face 2"));
    ck_assert_int_eq(ins_test_count_entries(dir), 0);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(write_rejects_index_out_of_range)
{
    float p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    uint32_t f[3] = {0, 1, 3};
    ins_io_mesh m = {.positions = p, .faces = f, .num_vertices = 3, .num_faces = 1};
    ck_assert_int_eq(ins_io_mesh_write("unused.ply", &m), INS_IO_STATUS_BAD_INPUT);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "vertex 3"));
}
END_TEST

START_TEST(unknown_extension_is_unsupported)
{
    float p[18], uv[12];
    uint32_t f[24];
    ins_io_mesh in, out;
    make_octahedron(&in, p, uv, f);
    ck_assert_int_eq(ins_io_mesh_write("mesh.stl", &in), INS_IO_STATUS_UNSUPPORTED);
    ck_assert_int_eq(ins_io_mesh_read("mesh.xyz", &out), INS_IO_STATUS_UNSUPPORTED);
    ck_assert_ptr_null(out.positions);
}
END_TEST

/* Reads `contents` saved as dir/name and expects `want`, with the path in the message. */
static void expect_read_failure(const char *name, const void *contents, size_t size,
                                ins_io_status want)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, name);
    ins_test_write_file(path, contents, size);
    ins_io_mesh out;
    ck_assert_int_eq(ins_io_mesh_read(path, &out), want);
    ck_assert_msg(strstr(ins_io_last_error(), path) != NULL, "message: %s", ins_io_last_error());
    ck_assert_ptr_null(out.positions);
    free(path);
    ins_test_temp_dir_remove(dir);
}

START_TEST(read_rejects_empty_files)
{
    expect_read_failure("empty.ply", "", 0, INS_IO_STATUS_BAD_FILE);
    expect_read_failure("empty.obj", "", 0, INS_IO_STATUS_BAD_FILE);
}
END_TEST

START_TEST(read_rejects_garbage)
{
    const char junk[] = "this is not a mesh\n\x01\x02\x03 at all\n";
    expect_read_failure("junk.ply", junk, sizeof junk, INS_IO_STATUS_BAD_FILE);
    expect_read_failure("junk.obj", junk, sizeof junk, INS_IO_STATUS_BAD_FILE);
}
END_TEST

START_TEST(read_rejects_repeated_vertex_face)
{
    /* OpenMesh would silently drop the second face. */
    const char ply[] = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                       "property float y\nproperty float z\nelement face 2\n"
                       "property list uchar int vertex_indices\nend_header\n"
                       "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 0 1\n";
    expect_read_failure("degenerate.ply", ply, strlen(ply), INS_IO_STATUS_BAD_FILE);
}
END_TEST

START_TEST(read_rejects_non_manifold_obj)
{
    /* Three faces on edge 1-2: OpenMesh would split the third onto new vertices. */
    const char obj[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 0 0 -1\n"
                       "f 1 2 3\nf 2 1 4\nf 1 2 5\n";
    expect_read_failure("nonmanifold.obj", obj, strlen(obj), INS_IO_STATUS_BAD_FILE);
}
END_TEST

START_TEST(read_ignores_missing_material_and_triangulates_quads)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "quad.obj");
    const char obj[] = "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                       "usemtl none\nf 1 2 3 4\n";
    ins_test_write_file(path, obj, strlen(obj));
    ins_io_mesh out;
    ck_assert_msg(ins_io_mesh_read(path, &out) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_uint_eq(out.num_vertices, 4);
    ck_assert_uint_eq(out.num_faces, 2);
    ck_assert_ptr_null(out.uvs);
    ins_io_mesh_free(&out);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(read_rejects_malformed_obj_lines)
{
    /* Each of these once made OpenMesh skip a vertex and then write past an array. */
    const char *bad[] = {
        "v 0 0 0\nv 1 0 0\nv 0 1e39 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n",
        "v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n",
        "v 0 0 0\nv 1 0 0\nv 0 1x 0\nf 1 2 3\n",
        "v 0 0 0\nv 1 0 0\nv 0 1\nf 1 2 3\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/3\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        expect_read_failure("bad.obj", bad[i], strlen(bad[i]), INS_IO_STATUS_BAD_FILE);
    }
}
END_TEST

START_TEST(read_rejects_malformed_ply_headers)
{
    /* Damaged keywords crash OpenMesh; a header without end_header hangs it. */
    const char *bad[] = {
        "ply\nformat binary_little_endian 1.0\nel\x94ment vertex 3\nend_header\n",
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n",
        "ply\nformat ascii 2.0\nelement vertex 0\nend_header\n",
        "ply\nformat ascii 1.0\nelement vertex -3\nend_header\n",
        "ply\nformat ascii 1.0\nproperty float x\nend_header\n",
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty flaot x\nend_header\n",
        "plyx\nformat ascii 1.0\nend_header\n",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        expect_read_failure("bad.ply", bad[i], strlen(bad[i]), INS_IO_STATUS_BAD_FILE);
    }
}
END_TEST

START_TEST(obj_write_rejects_non_finite_values)
{
    float p[18], uv[12];
    uint32_t f[24];
    ins_io_mesh in;
    make_octahedron(&in, p, uv, f);
    p[7] = INFINITY;
    ck_assert_int_eq(ins_io_mesh_write("unused.obj", &in), INS_IO_STATUS_BAD_INPUT);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "vertex 2"));
}
END_TEST

START_TEST(read_rejects_truncated_binary_ply)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "m.ply");
    float p[18], uv[12];
    uint32_t f[24];
    ins_io_mesh in;
    make_octahedron(&in, p, uv, f);
    ck_assert_int_eq(ins_io_mesh_write(path, &in), INS_IO_STATUS_OK);
    ins_io_buffer b;
    ck_assert_int_eq(ins_io_file_read(&b, path), INS_IO_STATUS_OK);
    /* Every cut, through the data and the header (where OpenMesh alone would loop
     * forever), down to the first line. */
    for (size_t cut = 1; cut < b.size - 4; cut += 3) {
        expect_read_failure("cut.ply", b.data, b.size - cut, INS_IO_STATUS_BAD_FILE);
    }
    ins_io_buffer_free(&b);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(read_missing_file_is_io_error)
{
    ins_io_mesh out;
    ck_assert_int_eq(ins_io_mesh_read("/nonexistent/mesh.ply", &out), INS_IO_STATUS_IO_ERROR);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "/nonexistent/mesh.ply"));
}
END_TEST

static Suite *mesh_suite(void)
{
    Suite *s = suite_create("io_mesh");
    TCase *tc = tcase_create("round_trip");
    tcase_add_test(tc, ply_round_trip_is_exact);
    tcase_add_test(tc, ply_without_uvs_reads_back_without_uvs);
    tcase_add_test(tc, ply_is_binary_little_endian);
    tcase_add_test(tc, obj_round_trip_is_exact_at_9_digits);
    suite_add_tcase(s, tc);
    tc = tcase_create("errors");
    tcase_add_test(tc, write_rejects_non_manifold_face);
    tcase_add_test(tc, write_rejects_index_out_of_range);
    tcase_add_test(tc, unknown_extension_is_unsupported);
    tcase_add_test(tc, read_rejects_empty_files);
    tcase_add_test(tc, read_rejects_garbage);
    tcase_add_test(tc, read_rejects_repeated_vertex_face);
    tcase_add_test(tc, read_rejects_non_manifold_obj);
    tcase_add_test(tc, read_ignores_missing_material_and_triangulates_quads);
    tcase_add_test(tc, read_rejects_malformed_obj_lines);
    tcase_add_test(tc, read_rejects_malformed_ply_headers);
    tcase_add_test(tc, obj_write_rejects_non_finite_values);
    tcase_add_test(tc, read_rejects_truncated_binary_ply);
    tcase_add_test(tc, read_missing_file_is_io_error);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(mesh_suite());
}
