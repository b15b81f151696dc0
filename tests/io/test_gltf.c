/* Probing .glb files with TinyGLTF (io/gltf_probe.cpp). */
#include "ins_io.h"
#include "ins_test.h"

#include <stdlib.h>
#include <string.h>

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v, p[1] = (uint8_t)(v >> 8), p[2] = (uint8_t)(v >> 16), p[3] = (uint8_t)(v >> 24);
}

/* A .glb container around `json` (padded with spaces to 4 bytes, as the spec says);
 * `declared_length` 0 means the true length. Returns its size; `out` holds 512. */
static size_t make_glb(uint8_t *out, const char *json, uint32_t declared_length)
{
    size_t n = strlen(json), padded = (n + 3) & ~(size_t)3;
    ck_assert_uint_le(20 + padded, 512);
    size_t total = 20 + padded;
    memcpy(out, "glTF", 4);
    put_u32(out + 4, 2);
    put_u32(out + 8, declared_length ? declared_length : (uint32_t)total);
    put_u32(out + 12, (uint32_t)padded);
    memcpy(out + 16, "JSON", 4);
    memset(out + 20, ' ', padded);
    memcpy(out + 20, json, n);
    return total;
}

START_TEST(minimal_glb_counts_nothing)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "min.glb");
    uint8_t glb[512];
    ins_test_write_file(path, glb, make_glb(glb, "{\"asset\":{\"version\":\"2.0\"},"
                                                  "\"nodes\":[{},{}]}", 0));
    ins_io_gltf_counts c;
    ck_assert_msg(ins_io_gltf_probe(path, &c) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_uint_eq(c.nodes, 2);
    ck_assert_uint_eq(c.meshes, 0);
    ck_assert_uint_eq(c.skins, 0);
    ck_assert_uint_eq(c.animations, 0);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(cesium_man_has_one_skin_of_19_joints)
{
    const char *glb = ins_test_data_path("CesiumMan.glb");
    if (!glb) {
        return; /* skipped, message printed */
    }
    ins_io_gltf_counts c;
    ck_assert_msg(ins_io_gltf_probe(glb, &c) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_uint_eq(c.skins, 1);
    ck_assert_uint_eq(c.skin_joints, 19);
    ck_assert_uint_eq(c.animations, 1);
    ck_assert_uint_ge(c.meshes, 1);
    ck_assert_uint_gt(c.nodes, 19);
}
END_TEST

START_TEST(rigged_simple_has_two_joints)
{
    const char *glb = ins_test_data_path("RiggedSimple.glb");
    if (!glb) {
        return;
    }
    ins_io_gltf_counts c;
    ck_assert_int_eq(ins_io_gltf_probe(glb, &c), INS_IO_STATUS_OK);
    ck_assert_uint_eq(c.skins, 1);
    ck_assert_uint_eq(c.skin_joints, 2);
    ck_assert_uint_eq(c.animations, 1);
}
END_TEST

START_TEST(corrupt_glb_gives_error)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "bad.glb");
    ins_io_gltf_counts c;
    uint8_t glb[512];

    ins_test_write_file(path, "", 0);
    ck_assert_int_eq(ins_io_gltf_probe(path, &c), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), path));

    ins_test_write_file(path, "not a glb file, just text", 25);
    ck_assert_int_eq(ins_io_gltf_probe(path, &c), INS_IO_STATUS_BAD_FILE);

    /* Header claims more bytes than the file has. */
    ins_test_write_file(path, glb, make_glb(glb, "{\"asset\":{\"version\":\"2.0\"}}", 4000));
    ck_assert_int_eq(ins_io_gltf_probe(path, &c), INS_IO_STATUS_BAD_FILE);

    /* Well-formed container, broken JSON. */
    ins_test_write_file(path, glb, make_glb(glb, "{\"asset\":{\"version\":", 0));
    ck_assert_int_eq(ins_io_gltf_probe(path, &c), INS_IO_STATUS_BAD_FILE);

    /* Valid JSON, a node pointing at a mesh that does not exist: must not crash. */
    ins_test_write_file(path, glb, make_glb(glb, "{\"asset\":{\"version\":\"2.0\"},"
                                                  "\"nodes\":[{\"mesh\":5}]}", 0));
    ins_io_status st = ins_io_gltf_probe(path, &c);
    ck_assert_msg(st == INS_IO_STATUS_OK || st == INS_IO_STATUS_BAD_FILE, "status %d", (int)st);

    ck_assert_int_eq(ins_io_gltf_probe("/nonexistent/x.glb", &c), INS_IO_STATUS_IO_ERROR);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(truncated_cesium_man_gives_error)
{
    const char *glb = ins_test_data_path("CesiumMan.glb");
    if (!glb) {
        return;
    }
    ins_io_buffer b;
    ck_assert_int_eq(ins_io_file_read(&b, glb), INS_IO_STATUS_OK);
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "cut.glb");
    size_t cuts[] = {11, 100, b.size / 2, b.size - 1};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
        ins_test_write_file(path, b.data, cuts[i]);
        ins_io_gltf_counts c;
        ck_assert_msg(ins_io_gltf_probe(path, &c) == INS_IO_STATUS_BAD_FILE,
                      "cut at %zu bytes was accepted", cuts[i]);
    }
    ins_io_buffer_free(&b);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

static Suite *gltf_suite(void)
{
    Suite *s = suite_create("io_gltf");
    TCase *tc = tcase_create("probe");
    tcase_add_test(tc, minimal_glb_counts_nothing);
    tcase_add_test(tc, cesium_man_has_one_skin_of_19_joints);
    tcase_add_test(tc, rigged_simple_has_two_joints);
    tcase_add_test(tc, corrupt_glb_gives_error);
    tcase_add_test(tc, truncated_cesium_man_gives_error);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(gltf_suite());
}
