/* Open meshes: labels by winding number on a closed mesh with holes cut in it agree with the
 * closed mesh's on SPEC 4's 200K points, the far-field expansion never decides one, and
 * holes past INS_SAMPLE_MAX_HOLE_FRACTION are refused in one line. */
#include "ins_sample.h"
#include "ins_test.h"
#include "sample_meshes.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Round holes of `radius` around n points of the surface: on the sphere of radius 1, the
 * directions; on the torus (R 1, r 0.3 about y), the tube angle v at ring angle u. */
static void sphere_holes(test_mesh *m, int n, float radius)
{
    static const float dirs[6][3] = {{0.36f, 0.48f, 0.8f}, {-0.6f, 0.8f, 0},  {0, -0.6f, 0.8f},
                                     {0.8f, 0, -0.6f},     {-0.48f, -0.6f, -0.64f}, {1, 0, 0}};
    for (int i = 0; i < n; i++) ck_assert_uint_gt(test_mesh_cut_ball(m, dirs[i], radius), 0);
}

static void torus_holes(test_mesh *m, int n, float radius)
{
    /* outside (v = 0), top, inside (the saddle, v = pi), bottom, ... */
    static const double uv[6][2] = {{0.3, 0}, {1.4, 1.571}, {2.5, 3.1416}, {3.6, 4.712},
                                    {4.7, 0.8}, {5.8, 2.4}};
    for (int i = 0; i < n; i++) {
        double u = uv[i][0], v = uv[i][1];
        float c[3] = {(float)((1 + 0.3 * cos(v)) * cos(u)), (float)(0.3 * sin(v)),
                      (float)((1 + 0.3 * cos(v)) * sin(u))};
        ck_assert_uint_gt(test_mesh_cut_ball(m, c, radius), 0);
    }
}

/* The closed mesh's 200K points, relabelled on the mesh with holes: the share that agrees.
 * Also checks that the open labels are those of the exact sum wherever the tree's value
 * was nearest to being trusted wrongly. */
static double agreement(const test_mesh *closed, const test_mesh *open, ins_sample_mesh_report *r)
{
    ins_sample_options o = {.seed = 5};
    ins_sample_set set;
    ck_assert_int_eq(ins_sample_frame(&set, closed->vertices, closed->num_vertices, closed->faces,
                                      closed->num_faces, &o),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_uint_eq(set.num_points, 200000);
    ck_assert_msg(ins_sample_mesh_check(r, open->vertices, open->num_vertices, open->faces,
                                        open->num_faces) == INS_SAMPLE_STATUS_OK,
                  "%s", ins_sample_last_error());
    ins_sample_tree *t = NULL;
    ck_assert_int_eq(ins_sample_tree_build(&t, open->vertices, open->num_vertices, open->faces,
                                           open->num_faces),
                     INS_SAMPLE_STATUS_OK);
    uint8_t *labels = malloc(set.num_points);
    double *w = malloc(set.num_points * sizeof *w);
    ck_assert(labels && w);
    ck_assert_int_eq(ins_sample_tree_label(t, labels, set.points, set.num_points, &o),
                     INS_SAMPLE_STATUS_OK);
    size_t same = 0;
    for (size_t i = 0; i < set.num_points; i++) same += labels[i] == set.labels[i];

    /* The expansion on the open mesh: at the points whose tree value is trusted (within
     * 0.2 of an integer) but least so (more than 0.1 away), the exact sum is within 0.3,
     * so the label is the exact sum's. */
    ins_sample_tree_winding(t, w, set.points, set.num_points, 0, 0);
    size_t checked = 0;
    for (size_t i = 0; i < set.num_points && checked < 300; i++) {
        double a = fabs(w[i]), d = fabs(a - nearbyint(a));
        if (d <= 0.1 || d > 0.2) continue;
        double exact;
        ins_sample_tree_winding(t, &exact, set.points + 3 * i, 1, INFINITY, 1);
        ck_assert_msg(fabs(exact - w[i]) < 0.3, "point %zu: tree %g, exact %g", i, w[i], exact);
        ck_assert_int_eq(labels[i], fabs(exact) > 0.5);
        checked++;
    }
    ck_assert_uint_gt(checked, 0);
    free(labels);
    free(w);
    ins_sample_tree_free(t);
    ins_sample_set_free(&set);
    return (double)same / 200000.0;
}

START_TEST(sphere_with_holes_keeps_its_labels)
{
    test_mesh closed = test_mesh_icosphere(5, 1.0f), open = test_mesh_icosphere(5, 1.0f);
    sphere_holes(&open, 5, 0.06f);
    ins_sample_mesh_report r;
    double agree = agreement(&closed, &open, &r);
    ck_assert_uint_eq(r.loops, 5);
    ck_assert_uint_gt(r.boundary_edges, 50);
    ck_assert_msg(r.hole_fraction > 0.004 && r.hole_fraction < INS_SAMPLE_MAX_HOLE_FRACTION,
                  "hole fraction %g", r.hole_fraction);
    printf("sphere: %zu boundary edges in %zu loops, holes %.2f%% of the surface: %.3f%% of the "
           "labels agree\n", r.boundary_edges, r.loops, 100 * r.hole_fraction, 100 * agree);
    ck_assert_msg(agree >= 0.99, "%.4f%% of the labels agree", 100 * agree);
    test_mesh_free(&closed);
    test_mesh_free(&open);
}
END_TEST

START_TEST(torus_with_holes_keeps_its_labels)
{
    /* A torus curves both ways (its inner ring is a saddle): holes there close less flat. */
    test_mesh closed = test_mesh_torus(1.0f, 0.3f, 160, 64), open = test_mesh_torus(1.0f, 0.3f, 160, 64);
    torus_holes(&open, 6, 0.05f);
    ins_sample_mesh_report r;
    double agree = agreement(&closed, &open, &r);
    ck_assert_uint_eq(r.loops, 6);
    ck_assert_msg(r.hole_fraction > 0.004 && r.hole_fraction < INS_SAMPLE_MAX_HOLE_FRACTION,
                  "hole fraction %g", r.hole_fraction);
    printf("torus: %zu boundary edges in %zu loops, holes %.2f%% of the surface: %.3f%% of the "
           "labels agree\n", r.boundary_edges, r.loops, 100 * r.hole_fraction, 100 * agree);
    ck_assert_msg(agree >= 0.99, "%.4f%% of the labels agree", 100 * agree);
    test_mesh_free(&closed);
    test_mesh_free(&open);
}
END_TEST

START_TEST(open_mesh_frame_is_sampled_and_inside_out_labels_the_same)
{
    test_mesh m = test_mesh_icosphere(4, 1.0f);
    sphere_holes(&m, 3, 0.06f);
    ins_sample_options o = {.num_points = 20000, .seed = 3};
    ins_sample_set a;
    ck_assert_msg(ins_sample_frame(&a, m.vertices, m.num_vertices, m.faces, m.num_faces, &o) ==
                      INS_SAMPLE_STATUS_OK,
                  "%s", ins_sample_last_error());
    size_t inside = 0;
    for (size_t i = 0; i < a.num_points; i++) inside += a.labels[i];
    ck_assert_uint_gt(inside, 0);
    /* The same points on the mesh turned inside out (w negated): the same labels. */
    test_mesh_flip(&m, SIZE_MAX);
    ins_sample_tree *t = NULL;
    ck_assert_int_eq(ins_sample_tree_build(&t, m.vertices, m.num_vertices, m.faces, m.num_faces),
                     INS_SAMPLE_STATUS_OK);
    uint8_t *labels = malloc(a.num_points);
    ck_assert_ptr_nonnull(labels);
    ck_assert_int_eq(ins_sample_tree_label(t, labels, a.points, a.num_points, &o), INS_SAMPLE_STATUS_OK);
    ck_assert_mem_eq(a.labels, labels, a.num_points);
    free(labels);
    ins_sample_tree_free(t);
    ins_sample_set_free(&a);
    test_mesh_free(&m);
}
END_TEST

START_TEST(holes_past_the_bound_are_refused_in_one_line)
{
    test_mesh m = test_mesh_torus(1.0f, 0.3f, 160, 64);
    torus_holes(&m, 6, 0.09f); /* about 1.9% of the surface */
    ins_sample_mesh_report r;
    ck_assert_int_eq(ins_sample_mesh_check(&r, m.vertices, m.num_vertices, m.faces, m.num_faces),
                     INS_SAMPLE_STATUS_TOO_OPEN);
    ck_assert_msg(r.hole_fraction > INS_SAMPLE_MAX_HOLE_FRACTION, "hole fraction %g", r.hole_fraction);
    ins_sample_set set;
    ck_assert_int_eq(ins_sample_frame(&set, m.vertices, m.num_vertices, m.faces, m.num_faces, NULL),
                     INS_SAMPLE_STATUS_TOO_OPEN);
    const char *msg = ins_sample_last_error();
    ck_assert_msg(strstr(msg, "holes too large to label") && strstr(msg, "boundary") &&
                      strstr(msg, "6 loops") && strstr(msg, "of its surface area (at most 1%)"),
                  "message: %s", msg);
    ck_assert_ptr_null(strchr(msg, '\n'));
    test_mesh_free(&m);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("sample_open");
    TCase *tc = tcase_create("open");
    tcase_add_test(tc, sphere_with_holes_keeps_its_labels);
    tcase_add_test(tc, torus_with_holes_keeps_its_labels);
    tcase_add_test(tc, open_mesh_frame_is_sampled_and_inside_out_labels_the_same);
    tcase_add_test(tc, holes_past_the_bound_are_refused_in_one_line);
    suite_add_tcase(s, tc);
    return ins_test_run_suite(s);
}
