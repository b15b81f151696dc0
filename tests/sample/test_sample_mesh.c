/* Mesh validation and the report of what is open (sample/mesh_check.c). */
#include "ins_sample.h"
#include "ins_test.h"
#include "sample_meshes.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static ins_sample_status check(const test_mesh *m, ins_sample_mesh_report *r)
{
    return ins_sample_mesh_check(r, m->vertices, m->num_vertices, m->faces, m->num_faces);
}

static double face_area(const test_mesh *m, size_t f)
{
    const float *a = m->vertices + 3 * (size_t)m->faces[3 * f],
                *b = m->vertices + 3 * (size_t)m->faces[3 * f + 1],
                *c = m->vertices + 3 * (size_t)m->faces[3 * f + 2];
    double e1[3], e2[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = (double)b[k] - a[k];
        e2[k] = (double)c[k] - a[k];
    }
    double x = e1[1] * e2[2] - e1[2] * e2[1], y = e1[2] * e2[0] - e1[0] * e2[2],
           z = e1[0] * e2[1] - e1[1] * e2[0];
    return 0.5 * sqrt(x * x + y * y + z * z);
}

START_TEST(closed_meshes_pass)
{
    const float lo[3] = {-1, -2, 0.5f}, hi[3] = {1, 0.5f, 2};
    test_mesh meshes[3] = {test_mesh_icosphere(3, 1.0f), test_mesh_box(lo, hi, 3),
                           test_mesh_torus(1.0f, 0.3f, 24, 12)};
    const double areas[3] = {4 * M_PI, 2 * (2 * 2.5 + 2 * 1.5 + 2.5 * 1.5), 4 * M_PI * M_PI * 0.3};
    for (int i = 0; i < 3; i++) {
        ins_sample_mesh_report r;
        memset(&r, 0xab, sizeof r);
        ck_assert_msg(check(&meshes[i], &r) == INS_SAMPLE_STATUS_OK, "mesh %d: %s", i,
                      ins_sample_last_error());
        ck_assert_int_eq(r.watertight, 1);
        ck_assert_uint_eq(r.boundary_edges + r.nonmanifold_edges + r.flipped_edges, 0);
        ck_assert_uint_eq(r.open_edges, 0);
        ck_assert_uint_eq(r.loops, 0);
        ck_assert(r.hole_area == 0 && r.hole_fraction == 0 && r.boundary_length == 0);
        ck_assert_str_eq(r.first, "");
        ck_assert_msg(fabs(r.area - areas[i]) < 0.05 * areas[i], "mesh %d: area %g", i, r.area);
        ck_assert_int_eq(check(&meshes[i], NULL), INS_SAMPLE_STATUS_OK);
        test_mesh_free(&meshes[i]);
    }
}
END_TEST

START_TEST(small_hole_is_accepted_and_counted)
{
    test_mesh m = test_mesh_icosphere(2, 1.0f);
    double hole = face_area(&m, 17);
    test_mesh_remove_face(&m, 17);
    ins_sample_mesh_report r;
    ck_assert_int_eq(check(&m, &r), INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(r.watertight, 0);
    ck_assert_uint_eq(r.boundary_edges, 3);
    ck_assert_uint_eq(r.open_edges, 3);
    ck_assert_uint_eq(r.loops, 1);
    /* A triangle's border spans the triangle: the hole's area is that face's. */
    ck_assert_double_eq_tol(r.hole_area, hole, 1e-6 * hole);
    ck_assert_double_eq_tol(r.hole_fraction, r.hole_area / (r.area + r.hole_area), 1e-12);
    ck_assert_msg(strstr(r.first, "hole"), "first: %s", r.first);
    /* Two holes far apart: two loops, areas added (not cancelled, though their normals
     * point opposite ways). */
    test_mesh two = test_mesh_icosphere(3, 1.0f);
    /* The fans of 5 faces around two opposite corners of the icosahedron. */
    const double g = (1 + sqrt(5.0)) / 2, n = sqrt(1 + g * g);
    const float up[3] = {0, (float)(1 / n), (float)(g / n)}, down[3] = {0, -up[1], -up[2]};
    ck_assert_uint_eq(test_mesh_cut(&two, up, 0.99f), 5);
    ck_assert_uint_eq(test_mesh_cut(&two, down, 0.99f), 5);
    ck_assert_int_eq(check(&two, &r), INS_SAMPLE_STATUS_OK);
    ck_assert_uint_eq(r.loops, 2);
    ck_assert_uint_eq(r.boundary_edges, 10);
    ck_assert_msg(r.hole_fraction > 0.001 && r.hole_fraction < INS_SAMPLE_MAX_HOLE_FRACTION,
                  "hole fraction %g", r.hole_fraction);
    test_mesh_free(&two);
    test_mesh_free(&m);
}
END_TEST

START_TEST(large_hole_is_refused_in_one_line)
{
    test_mesh m = test_mesh_icosphere(3, 1.0f);
    const float up[3] = {0, 0, 1};
    ck_assert_uint_gt(test_mesh_cut(&m, up, 0.5f), 0); /* a quarter of the sphere */
    ins_sample_mesh_report r;
    ck_assert_int_eq(check(&m, &r), INS_SAMPLE_STATUS_TOO_OPEN);
    /* The report is filled on refusal too. The flat disk closing it, radius^2 = 1 - 0.5^2,
     * has 0.75 pi, the rest of the sphere 3 pi: a fifth of the closed surface. */
    ck_assert_uint_eq(r.loops, 1);
    ck_assert_msg(fabs(r.hole_fraction - 0.2) < 0.01, "hole fraction %g", r.hole_fraction);
    const char *msg = ins_sample_last_error();
    ck_assert_msg(strstr(msg, "holes too large") && strstr(msg, "boundary") && strstr(msg, "at most 1%"),
                  "message: %s", msg);
    ck_assert_ptr_null(strchr(msg, '\n'));
    ck_assert_str_eq(ins_sample_status_str(INS_SAMPLE_STATUS_TOO_OPEN),
                     "mesh has holes too large to label");
    /* Inspecting refuses nothing. */
    ck_assert_int_eq(ins_sample_mesh_inspect(&r, m.vertices, m.num_vertices, m.faces, m.num_faces),
                     INS_SAMPLE_STATUS_OK);
    test_mesh_free(&m);
}
END_TEST

START_TEST(flipped_face_counts_twice)
{
    test_mesh m = test_mesh_torus(1.0f, 0.3f, 16, 8);
    double a = face_area(&m, 5);
    test_mesh_flip(&m, 5);
    ins_sample_mesh_report r;
    ck_assert_int_eq(check(&m, &r), INS_SAMPLE_STATUS_OK);
    ck_assert_uint_eq(r.flipped_edges, 3);
    ck_assert_uint_eq(r.boundary_edges, 0);
    ck_assert_msg(strstr(r.first, "flipped"), "first: %s", r.first);
    /* Its edges are the boundary twice over: a hole of twice its area. */
    ck_assert_double_eq_tol(r.hole_area, 2 * a, 1e-6 * a);
    /* Every face flipped is consistent again (an inside-out mesh): closed. */
    test_mesh_flip(&m, 5);
    test_mesh_flip(&m, SIZE_MAX);
    ck_assert_int_eq(check(&m, &r), INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(r.watertight, 1);
    test_mesh_free(&m);
}
END_TEST

START_TEST(non_manifold_edges_are_counted)
{
    test_mesh m = test_mesh_icosphere(2, 1.0f);
    double a = face_area(&m, 0);
    /* A second copy of face 0, reversed: each of its edges is now in three faces, and the
     * copy cancels face 0, so the boundary is face 0's border once. */
    m.faces = realloc(m.faces, 3 * (m.num_faces + 1) * sizeof *m.faces);
    ck_assert_ptr_nonnull(m.faces);
    m.faces[3 * m.num_faces] = m.faces[0];
    m.faces[3 * m.num_faces + 1] = m.faces[2];
    m.faces[3 * m.num_faces + 2] = m.faces[1];
    m.num_faces++;
    ins_sample_mesh_report r;
    ck_assert_int_eq(check(&m, &r), INS_SAMPLE_STATUS_OK);
    ck_assert_uint_eq(r.nonmanifold_edges, 3);
    ck_assert_uint_eq(r.open_edges, 3);
    ck_assert_double_eq_tol(r.hole_area, a, 1e-6 * a);
    ck_assert_msg(strstr(r.first, "non-manifold"), "first: %s", r.first);
    test_mesh_free(&m);
}
END_TEST

START_TEST(closed_pieces_touching_along_an_edge_are_not_open)
{
    /* Two unit cubes sharing the edge x = 1, y = 1 (the second shifted by (1, 1, 0)): that
     * edge is in four faces, two each way, so the boundary is empty. */
    const float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    test_mesh a = test_mesh_box(lo, hi, 1), b = test_mesh_box(lo, hi, 1);
    for (size_t v = 0; v < b.num_vertices; v++) {
        b.vertices[3 * v] += 1;
        b.vertices[3 * v + 1] += 1;
    }
    test_mesh m = {malloc(3 * (a.num_vertices + b.num_vertices) * sizeof(float)),
                   malloc(3 * (a.num_faces + b.num_faces) * sizeof(uint32_t)),
                   a.num_vertices + b.num_vertices, a.num_faces + b.num_faces};
    ck_assert(m.vertices && m.faces);
    memcpy(m.vertices, a.vertices, 3 * a.num_vertices * sizeof(float));
    memcpy(m.vertices + 3 * a.num_vertices, b.vertices, 3 * b.num_vertices * sizeof(float));
    memcpy(m.faces, a.faces, 3 * a.num_faces * sizeof(uint32_t));
    for (size_t i = 0; i < 3 * b.num_faces; i++)
        m.faces[3 * a.num_faces + i] = b.faces[i] + (uint32_t)a.num_vertices;
    ins_sample_mesh_report r;
    ck_assert_int_eq(check(&m, &r), INS_SAMPLE_STATUS_OK);
    /* The shared edge's vertices are duplicated but at the same positions: one edge. */
    ck_assert_uint_eq(r.nonmanifold_edges, 1);
    ck_assert_uint_eq(r.open_edges, 0);
    ck_assert(r.hole_fraction == 0);
    test_mesh_free(&a);
    test_mesh_free(&b);
    test_mesh_free(&m);
}
END_TEST

START_TEST(duplicated_seam_vertices_are_not_a_hole)
{
    /* Give every face of the upper half its own copies of its vertices at the same
     * positions: by index the mesh is cut open along the equator and everywhere, by
     * position it is the closed sphere. */
    test_mesh m = test_mesh_icosphere(2, 1.0f);
    size_t nv = m.num_vertices;
    m.vertices = realloc(m.vertices, 3 * (nv + 3 * m.num_faces) * sizeof(float));
    ck_assert_ptr_nonnull(m.vertices);
    for (size_t f = 0; f < m.num_faces; f++) {
        uint32_t *t = m.faces + 3 * f;
        if (m.vertices[3 * (size_t)t[0] + 2] <= 0) continue;
        for (int k = 0; k < 3; k++) {
            memcpy(m.vertices + 3 * m.num_vertices, m.vertices + 3 * (size_t)t[k], 3 * sizeof(float));
            t[k] = (uint32_t)m.num_vertices++;
        }
    }
    ck_assert_uint_gt(m.num_vertices, nv);
    ins_sample_mesh_report r;
    ck_assert_int_eq(check(&m, &r), INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(r.watertight, 1);
    test_mesh_free(&m);
}
END_TEST

START_TEST(bad_indices_and_values_are_invalid)
{
    test_mesh m = test_mesh_icosphere(1, 1.0f);
    uint32_t keep = m.faces[7];
    m.faces[7] = (uint32_t)m.num_vertices;
    ck_assert_int_eq(check(&m, NULL), INS_SAMPLE_STATUS_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "face 2 uses vertex"));
    m.faces[7] = m.faces[6];
    ck_assert_int_eq(check(&m, NULL), INS_SAMPLE_STATUS_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "repeats a vertex"));
    m.faces[7] = keep;
    m.vertices[4] = NAN;
    ins_sample_mesh_report r;
    memset(&r, 0xab, sizeof r);
    ck_assert_int_eq(check(&m, &r), INS_SAMPLE_STATUS_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "vertex 1"));
    ck_assert_uint_eq(r.boundary_edges, 0); /* zeroed on failure */
    m.vertices[4] = INFINITY;
    ck_assert_int_eq(check(&m, NULL), INS_SAMPLE_STATUS_INVALID);
    ck_assert_int_eq(ins_sample_mesh_check(NULL, m.vertices, m.num_vertices, m.faces, 0),
                     INS_SAMPLE_STATUS_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "empty"));
    test_mesh_free(&m);
}
END_TEST

START_TEST(frame_takes_small_holes_refuses_large_and_zeroes_output)
{
    test_mesh m = test_mesh_icosphere(2, 1.0f);
    test_mesh_remove_face(&m, 0);
    ins_sample_set set;
    ins_sample_options o = {.num_points = 1000};
    ck_assert_int_eq(ins_sample_frame(&set, m.vertices, m.num_vertices, m.faces, m.num_faces, &o),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_uint_eq(set.num_points, 1000);
    ins_sample_set_free(&set);

    const float up[3] = {0, 0, 1};
    test_mesh_cut(&m, up, 0.5f);
    memset(&set, 0xab, sizeof set);
    ck_assert_int_eq(ins_sample_frame(&set, m.vertices, m.num_vertices, m.faces, m.num_faces, &o),
                     INS_SAMPLE_STATUS_TOO_OPEN);
    ck_assert_ptr_null(set.points);
    ck_assert_uint_eq(set.num_points, 0);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "holes too large"));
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
    tcase_add_test(tc, small_hole_is_accepted_and_counted);
    tcase_add_test(tc, large_hole_is_refused_in_one_line);
    tcase_add_test(tc, flipped_face_counts_twice);
    tcase_add_test(tc, non_manifold_edges_are_counted);
    tcase_add_test(tc, closed_pieces_touching_along_an_edge_are_not_open);
    tcase_add_test(tc, duplicated_seam_vertices_are_not_a_hole);
    tcase_add_test(tc, bad_indices_and_values_are_invalid);
    tcase_add_test(tc, frame_takes_small_holes_refuses_large_and_zeroes_output);
    tcase_add_test(tc, every_status_has_a_distinct_name);
    suite_add_tcase(s, tc);
    return ins_test_run_suite(s);
}
