/* Mesh checks on small hand-made meshes. */
#include "ins_test.h"
#include "mc_test_util.h"

#include <math.h>
#include <string.h>

/* A unit right tetrahedron, outward, and a second one shifted along x. */
static const float verts[8 * 3] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1,
                                   5, 0, 0, 6, 0, 0, 5, 1, 0, 5, 0, 1};
static const uint32_t tet[4 * 3] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};

static ins_mc_edge_report report(const uint32_t *t, size_t nt, size_t nv)
{
    ins_mc_edge_report r;
    ck_assert_int_eq(ins_mc_check_watertight(&r, t, nt, nv), INS_MC_OK);
    return r;
}

START_TEST(tetrahedron_is_closed_with_known_volume)
{
    ins_mc_edge_report r = report(tet, 4, 4);
    ck_assert(r.watertight);
    ck_assert_int_eq(r.n_edges, 6);
    int64_t chi, comp;
    ck_assert_int_eq(ins_mc_euler_characteristic(&chi, tet, 4, 4), INS_MC_OK);
    ck_assert_int_eq(chi, 2);
    ck_assert_int_eq(ins_mc_count_components(&comp, tet, 4, 4), INS_MC_OK);
    ck_assert_int_eq(comp, 1);
    ck_assert_double_eq_tol(ins_mc_enclosed_volume(verts, 4, tet, 4), 1.0 / 6.0, 1e-12);
}
END_TEST

START_TEST(flipped_triangle_is_misoriented)
{
    uint32_t t[12];
    memcpy(t, tet, sizeof t);
    uint32_t s = t[1];
    t[1] = t[2];
    t[2] = s;
    ins_mc_edge_report r = report(t, 4, 4);
    ck_assert(!r.watertight);
    ck_assert_int_eq(r.n_misoriented_edges, 3);
    ck_assert_int_eq(r.n_boundary_edges, 0);
}
END_TEST

START_TEST(missing_triangle_leaves_boundary)
{
    ins_mc_edge_report r = report(tet, 3, 4);
    ck_assert(!r.watertight);
    ck_assert_int_eq(r.n_boundary_edges, 3);
    int64_t chi;
    ck_assert_int_eq(ins_mc_euler_characteristic(&chi, tet, 3, 4), INS_MC_OK);
    ck_assert_int_eq(chi, 1); /* a disc */
}
END_TEST

START_TEST(third_triangle_on_an_edge_is_nonmanifold)
{
    uint32_t t[15];
    memcpy(t, tet, sizeof tet);
    t[12] = 0;
    t[13] = 1;
    t[14] = 4; /* shares edge 0-1 with two others */
    ins_mc_edge_report r = report(t, 5, 8);
    ck_assert(!r.watertight);
    ck_assert_int_eq(r.n_nonmanifold_edges, 1);
}
END_TEST

START_TEST(degenerate_triangle_is_counted)
{
    uint32_t t[15];
    memcpy(t, tet, sizeof tet);
    t[12] = 2;
    t[13] = 2;
    t[14] = 3;
    ins_mc_edge_report r = report(t, 5, 4);
    ck_assert(!r.watertight);
    ck_assert_int_eq(r.n_degenerate_triangles, 1);
}
END_TEST

START_TEST(two_tetrahedra_are_two_components)
{
    uint32_t t[24];
    memcpy(t, tet, sizeof tet);
    for (int i = 0; i < 12; i++)
        t[12 + i] = tet[i] + 4;
    int64_t chi, comp;
    ck_assert_int_eq(ins_mc_count_components(&comp, t, 8, 8), INS_MC_OK);
    ck_assert_int_eq(comp, 2);
    ck_assert_int_eq(ins_mc_euler_characteristic(&chi, t, 8, 8), INS_MC_OK);
    ck_assert_int_eq(chi, 4);
    ck_assert(report(t, 8, 8).watertight);
    ck_assert_double_eq_tol(ins_mc_enclosed_volume(verts, 8, t, 8), 2.0 / 6.0, 1e-12);
    /* Unused vertices are not components. */
    ck_assert_int_eq(ins_mc_count_components(&comp, tet, 4, 8), INS_MC_OK);
    ck_assert_int_eq(comp, 1);
}
END_TEST

/* Two tetrahedra sharing only a vertex: every edge is fine, the vertex is not. */
START_TEST(vertex_shared_by_two_fans_is_found)
{
    float v[7 * 3] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, -1, 0, 0, 0, -1};
    uint32_t t[24];
    memcpy(t, tet, sizeof tet);
    const uint32_t map[4] = {0, 4, 5, 6}; /* mirrored: reverse each triangle */
    for (int i = 0; i < 4; i++) {
        t[12 + 3 * i] = map[tet[3 * i]];
        t[12 + 3 * i + 1] = map[tet[3 * i + 2]];
        t[12 + 3 * i + 2] = map[tet[3 * i + 1]];
    }
    ck_assert(report(t, 8, 7).watertight);
    ins_mc_mesh m = {v, t, 7, 8};
    ck_assert_int_eq(mct_nonmanifold_vertices(&m), 1);
    ins_mc_mesh one = {v, (uint32_t *)tet, 4, 4};
    ck_assert_int_eq(mct_nonmanifold_vertices(&one), 0);
    ck_assert_double_eq_tol(ins_mc_enclosed_volume(v, 7, t, 8), 2.0 / 6.0, 1e-12);
}
END_TEST

START_TEST(index_past_the_vertices_is_invalid)
{
    const uint32_t bad[3] = {0, 1, 9};
    ins_mc_edge_report r;
    int64_t n;
    ck_assert_int_eq(ins_mc_check_watertight(&r, bad, 1, 4), INS_MC_ERR_INVALID);
    ck_assert_int_eq(ins_mc_count_components(&n, bad, 1, 4), INS_MC_ERR_INVALID);
    ck_assert_int_eq(ins_mc_euler_characteristic(&n, bad, 1, 4), INS_MC_ERR_INVALID);
    ck_assert(isnan(ins_mc_enclosed_volume(verts, 4, bad, 1)));
}
END_TEST

START_TEST(empty_mesh)
{
    ins_mc_edge_report r = report(NULL, 0, 0);
    ck_assert(r.watertight);
    ck_assert_int_eq(r.n_edges, 0);
    ck_assert_double_eq(ins_mc_enclosed_volume(NULL, 0, NULL, 0), 0.0);
    ins_mc_mesh_free(NULL);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("mesher_ops");
    TCase *tc = tcase_create("ops");
    tcase_add_test(tc, tetrahedron_is_closed_with_known_volume);
    tcase_add_test(tc, flipped_triangle_is_misoriented);
    tcase_add_test(tc, missing_triangle_leaves_boundary);
    tcase_add_test(tc, third_triangle_on_an_edge_is_nonmanifold);
    tcase_add_test(tc, degenerate_triangle_is_counted);
    tcase_add_test(tc, two_tetrahedra_are_two_components);
    tcase_add_test(tc, vertex_shared_by_two_fans_is_found);
    tcase_add_test(tc, index_past_the_vertices_is_invalid);
    tcase_add_test(tc, empty_mesh);
    suite_add_tcase(s, tc);
    return s;
}

int main(void) { return ins_test_run_suite(suite()); }
