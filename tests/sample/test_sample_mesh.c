/* Mesh validation and the watertightness check (sample/mesh_check.c). */
#include "ins_sample.h"
#include "ins_test.h"
#include "sample_meshes.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static ins_sample_status check(const test_mesh *m)
{
    return ins_sample_mesh_check(m->vertices, m->num_vertices, m->faces, m->num_faces);
}

START_TEST(closed_meshes_pass)
{
    const float lo[3] = {-1, -2, 0.5f}, hi[3] = {1, 0.5f, 2};
    test_mesh meshes[3] = {test_mesh_icosphere(3, 1.0f), test_mesh_box(lo, hi, 3),
                           test_mesh_torus(1.0f, 0.3f, 24, 12)};
    for (int i = 0; i < 3; i++) {
        ck_assert_msg(check(&meshes[i]) == INS_SAMPLE_STATUS_OK, "mesh %d: %s", i,
                      ins_sample_last_error());
        test_mesh_free(&meshes[i]);
    }
}
END_TEST

START_TEST(hole_is_refused_with_its_edges)
{
    test_mesh m = test_mesh_icosphere(2, 1.0f);
    test_mesh_remove_face(&m, 17);
    ck_assert_int_eq(check(&m), INS_SAMPLE_STATUS_NOT_WATERTIGHT);
    const char *msg = ins_sample_last_error();
    ck_assert_msg(strstr(msg, "3 boundary") && strstr(msg, "hole"), "message: %s", msg);
    test_mesh_free(&m);
}
END_TEST

START_TEST(flipped_face_is_refused)
{
    test_mesh m = test_mesh_torus(1.0f, 0.3f, 16, 8);
    test_mesh_flip(&m, 5);
    ck_assert_int_eq(check(&m), INS_SAMPLE_STATUS_NOT_WATERTIGHT);
    const char *msg = ins_sample_last_error();
    ck_assert_msg(strstr(msg, "3 inconsistently oriented") && strstr(msg, "flipped"), "message: %s",
                  msg);
    /* Every face flipped is consistent again (an inside-out mesh): accepted. */
    test_mesh_flip(&m, 5);
    test_mesh_flip(&m, SIZE_MAX);
    ck_assert_int_eq(check(&m), INS_SAMPLE_STATUS_OK);
    test_mesh_free(&m);
}
END_TEST

START_TEST(edge_in_three_faces_is_refused)
{
    test_mesh m = test_mesh_icosphere(1, 1.0f);
    /* A second copy of face 0, reversed: each of its edges is now in three faces. */
    m.faces = realloc(m.faces, 3 * (m.num_faces + 1) * sizeof *m.faces);
    ck_assert_ptr_nonnull(m.faces);
    m.faces[3 * m.num_faces] = m.faces[0];
    m.faces[3 * m.num_faces + 1] = m.faces[2];
    m.faces[3 * m.num_faces + 2] = m.faces[1];
    m.num_faces++;
    ck_assert_int_eq(check(&m), INS_SAMPLE_STATUS_NOT_WATERTIGHT);
    ck_assert_msg(strstr(ins_sample_last_error(), "3 non-manifold"), "message: %s",
                  ins_sample_last_error());
    test_mesh_free(&m);
}
END_TEST

START_TEST(bad_indices_and_values_are_invalid)
{
    test_mesh m = test_mesh_icosphere(1, 1.0f);
    uint32_t keep = m.faces[7];
    m.faces[7] = (uint32_t)m.num_vertices;
    ck_assert_int_eq(check(&m), INS_SAMPLE_STATUS_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "face 2 uses vertex"));
    m.faces[7] = m.faces[6];
    ck_assert_int_eq(check(&m), INS_SAMPLE_STATUS_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "repeats a vertex"));
    m.faces[7] = keep;
    m.vertices[4] = NAN;
    ck_assert_int_eq(check(&m), INS_SAMPLE_STATUS_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "vertex 1"));
    ck_assert_int_eq(ins_sample_mesh_check(m.vertices, m.num_vertices, m.faces, 0),
                     INS_SAMPLE_STATUS_INVALID);
    test_mesh_free(&m);
}
END_TEST

START_TEST(frame_refuses_open_mesh_and_zeroes_output)
{
    test_mesh m = test_mesh_icosphere(2, 1.0f);
    test_mesh_remove_face(&m, 0);
    ins_sample_set set;
    memset(&set, 0xab, sizeof set);
    ins_sample_options o = {.num_points = 1000};
    ck_assert_int_eq(ins_sample_frame(&set, m.vertices, m.num_vertices, m.faces, m.num_faces, &o),
                     INS_SAMPLE_STATUS_NOT_WATERTIGHT);
    ck_assert_ptr_null(set.points);
    ck_assert_uint_eq(set.num_points, 0);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "not watertight"));
    ins_sample_set_free(&set); /* zeroed: a no-op */
    test_mesh_free(&m);
}
END_TEST

START_TEST(every_status_has_a_distinct_name)
{
    for (int a = INS_SAMPLE_STATUS_OK; a <= INS_SAMPLE_STATUS_NO_MEMORY; a++) {
        const char *na = ins_sample_status_str((ins_sample_status)a);
        ck_assert_ptr_nonnull(na);
        ck_assert_str_ne(na, "unknown status");
        for (int b = 0; b < a; b++)
            ck_assert_str_ne(na, ins_sample_status_str((ins_sample_status)b));
    }
}
END_TEST

int main(void)
{
    Suite *s = suite_create("sample_mesh");
    TCase *tc = tcase_create("mesh");
    tcase_add_test(tc, closed_meshes_pass);
    tcase_add_test(tc, hole_is_refused_with_its_edges);
    tcase_add_test(tc, flipped_face_is_refused);
    tcase_add_test(tc, edge_in_three_faces_is_refused);
    tcase_add_test(tc, bad_indices_and_values_are_invalid);
    tcase_add_test(tc, frame_refuses_open_mesh_and_zeroes_output);
    tcase_add_test(tc, every_status_has_a_distinct_name);
    suite_add_tcase(s, tc);
    return ins_test_run_suite(s);
}
