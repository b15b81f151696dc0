/* The AABB tree (sample/bvh.c): closest points; winding numbers and labels
 * (sample/winding.c) against analytic shapes. */
#include "ins_sample.h"
#include "ins_test.h"
#include "sample_meshes.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A small deterministic generator for test points (not the library's). */
static uint64_t rng_state;
static double uniform01(void)
{
    rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(rng_state >> 11) * (1.0 / 9007199254740992.0);
}

static ins_sample_tree *build(const test_mesh *m)
{
    ins_sample_tree *t = NULL;
    ck_assert_int_eq(
        ins_sample_tree_build(&t, m->vertices, m->num_vertices, m->faces, m->num_faces),
        INS_SAMPLE_STATUS_OK);
    ck_assert_ptr_nonnull(t);
    return t;
}

static float *random_points(size_t n, double lo, double hi)
{
    float *p = malloc(3 * n * sizeof *p);
    ck_assert_ptr_nonnull(p);
    for (size_t i = 0; i < 3 * n; i++) p[i] = (float)(lo + (hi - lo) * uniform01());
    return p;
}

static double norm3(const float *p)
{
    return sqrt((double)p[0] * p[0] + (double)p[1] * p[1] + (double)p[2] * p[2]);
}

/* Distance from p to triangle (a, b, c) by brute force over a fine barycentric grid and the
 * exact edge / plane formulas, independent of the library's Voronoi-region code. */
static double seg_dist(const double *p, const double *a, const double *b)
{
    double ab[3], ap[3], t = 0, l2 = 0;
    for (int k = 0; k < 3; k++) {
        ab[k] = b[k] - a[k];
        ap[k] = p[k] - a[k];
        t += ab[k] * ap[k];
        l2 += ab[k] * ab[k];
    }
    t = l2 > 0 ? fmin(1, fmax(0, t / l2)) : 0;
    double d2 = 0;
    for (int k = 0; k < 3; k++) d2 += (ap[k] - t * ab[k]) * (ap[k] - t * ab[k]);
    return sqrt(d2);
}

static double tri_dist(const double *p, const double *a, const double *b, const double *c)
{
    double e1[3], e2[3], n[3], ap[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = b[k] - a[k];
        e2[k] = c[k] - a[k];
        ap[k] = p[k] - a[k];
    }
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    double nn = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    double best = fmin(seg_dist(p, a, b), fmin(seg_dist(p, b, c), seg_dist(p, c, a)));
    /* The projection onto the plane, if it falls inside (same side of all three edges). */
    double h = (ap[0] * n[0] + ap[1] * n[1] + ap[2] * n[2]) / nn, q[3];
    for (int k = 0; k < 3; k++) q[k] = p[k] - h * n[k] / nn;
    const double *v[3] = {a, b, c};
    int inside = 1;
    for (int e = 0; e < 3; e++) {
        const double *s = v[e], *t = v[(e + 1) % 3];
        double se[3] = {t[0] - s[0], t[1] - s[1], t[2] - s[2]},
               sq[3] = {q[0] - s[0], q[1] - s[1], q[2] - s[2]};
        double cr[3] = {se[1] * sq[2] - se[2] * sq[1], se[2] * sq[0] - se[0] * sq[2],
                        se[0] * sq[1] - se[1] * sq[0]};
        if (cr[0] * n[0] + cr[1] * n[1] + cr[2] * n[2] < 0) inside = 0;
    }
    return inside ? fmin(best, fabs(h)) : best;
}

START_TEST(closest_matches_brute_force)
{
    rng_state = 1;
    test_mesh m = test_mesh_torus(1.0f, 0.35f, 40, 20);
    ins_sample_tree *t = build(&m);
    size_t n = 1500;
    float *p = random_points(n, -1.6, 1.6), *d = malloc(n * sizeof *d),
          *c = malloc(3 * n * sizeof *c);
    ins_sample_tree_closest(t, d, c, p, n, 2);
    for (size_t i = 0; i < n; i++) {
        double pi[3] = {p[3 * i], p[3 * i + 1], p[3 * i + 2]}, best = INFINITY;
        for (size_t f = 0; f < m.num_faces; f++) {
            double v[3][3];
            for (int k = 0; k < 3; k++) {
                for (int a = 0; a < 3; a++)
                    v[k][a] = m.vertices[3 * (size_t)m.faces[3 * f + k] + a];
            }
            best = fmin(best, tri_dist(pi, v[0], v[1], v[2]));
        }
        ck_assert_msg(fabs(d[i] - best) <= 1e-5 * (1 + best), "point %zu: tree %g, brute force %g",
                      i, d[i], best);
        /* The closest point is at that distance from p. */
        double cd = sqrt(pow(c[3 * i] - pi[0], 2) + pow(c[3 * i + 1] - pi[1], 2) +
                         pow(c[3 * i + 2] - pi[2], 2));
        ck_assert_double_eq_tol(cd, d[i], 1e-5);
    }
    free(p);
    free(d);
    free(c);
    ins_sample_tree_free(t);
    test_mesh_free(&m);
}
END_TEST

START_TEST(info_gives_area_and_box)
{
    const float lo[3] = {-0.5f, -0.3f, -0.2f}, hi[3] = {0.7f, 0.4f, 0.9f};
    test_mesh m = test_mesh_box(lo, hi, 5);
    ins_sample_tree *t = build(&m);
    double area;
    float bmin[3], bmax[3];
    ins_sample_tree_info(t, &area, bmin, bmax);
    double a = 1.2, b = 0.7, c = 1.1;
    ck_assert_double_eq_tol(area, 2 * (a * b + b * c + a * c), 1e-5);
    for (int k = 0; k < 3; k++) {
        ck_assert_float_eq(bmin[k], lo[k]);
        ck_assert_float_eq(bmax[k], hi[k]);
    }
    ins_sample_tree_free(t);
    test_mesh_free(&m);
}
END_TEST

/* Labels of n random points in [-1.5, 1.5]^3 against the unit sphere: every point farther
 * than 1% of the size (diameter 2) from the sphere is right. */
START_TEST(sphere_labels_are_right_away_from_the_surface)
{
    rng_state = 2;
    test_mesh m = test_mesh_icosphere(5, 1.0f); /* 20480 faces, faceting error ~ 4e-4 */
    ins_sample_tree *t = build(&m);
    size_t n = 100000, checked = 0, inside = 0, near = 0;
    float *p = random_points(n, -1.5, 1.5);
    uint8_t *labels = malloc(n);
    ck_assert_int_eq(ins_sample_tree_label(t, labels, p, n, NULL), INS_SAMPLE_STATUS_OK);
    for (size_t i = 0; i < n; i++) {
        double r = norm3(p + 3 * i);
        if (fabs(r - 1) <= 0.02) continue;
        checked++;
        inside += r < 1;
        near += fabs(r - 1) < 0.05;
        ck_assert_msg(labels[i] == (r < 1), "point %zu at radius %.6f labelled %d", i, r,
                      labels[i]);
    }
    ck_assert_uint_gt(checked, 95000);
    ck_assert_uint_gt(inside, 10000); /* both sides and the band near the surface are covered */
    ck_assert_uint_gt(near, 2000);
    free(p);
    free(labels);
    ins_sample_tree_free(t);
    test_mesh_free(&m);
}
END_TEST

START_TEST(box_labels_are_right_away_from_the_surface)
{
    rng_state = 3;
    const float lo[3] = {-0.5f, -0.3f, -0.2f}, hi[3] = {0.7f, 0.4f, 0.9f};
    test_mesh m = test_mesh_box(lo, hi, 6);
    ins_sample_tree *t = build(&m);
    size_t n = 100000, checked = 0, inside = 0;
    float *p = malloc(3 * n * sizeof *p);
    for (size_t i = 0; i < n; i++) {
        for (int k = 0; k < 3; k++) {
            double mid = 0.5 * (lo[k] + hi[k]), half = 0.5 * (hi[k] - lo[k]);
            p[3 * i + k] = (float)(mid + 1.3 * half * (2 * uniform01() - 1));
        }
    }
    uint8_t *labels = malloc(n);
    ck_assert_int_eq(ins_sample_tree_label(t, labels, p, n, NULL), INS_SAMPLE_STATUS_OK);
    for (size_t i = 0; i < n; i++) {
        double d = test_box_distance(lo, hi, p + 3 * i);
        int in = 1;
        for (int k = 0; k < 3; k++) in &= p[3 * i + k] > lo[k] && p[3 * i + k] < hi[k];
        if (d <= 0.011) continue; /* 1% of the largest side, 1.1 */
        checked++;
        inside += in;
        ck_assert_msg(labels[i] == in, "point %zu (%g, %g, %g) labelled %d", i, p[3 * i],
                      p[3 * i + 1], p[3 * i + 2], labels[i]);
    }
    ck_assert_uint_gt(checked, 90000);
    ck_assert_uint_gt(inside, 20000);
    free(p);
    free(labels);
    ins_sample_tree_free(t);
    test_mesh_free(&m);
}
END_TEST

/* Inside a convex mesh exactly when behind every face's plane: an exact reference for points
 * closer to the surface than its faceting error. Returns the signed distance to the nearest
 * plane (negative inside). */
static double convex_signed_distance(const test_mesh *m, const double p[3])
{
    double worst = -INFINITY;
    for (size_t f = 0; f < m->num_faces; f++) {
        double v[3][3];
        for (int k = 0; k < 3; k++) {
            for (int a = 0; a < 3; a++) v[k][a] = m->vertices[3 * (size_t)m->faces[3 * f + k] + a];
        }
        double e1[3], e2[3];
        for (int a = 0; a < 3; a++) {
            e1[a] = v[1][a] - v[0][a];
            e2[a] = v[2][a] - v[0][a];
        }
        double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                       e1[0] * e2[1] - e1[1] * e2[0]};
        double nn = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        double s =
            ((p[0] - v[0][0]) * n[0] + (p[1] - v[0][1]) * n[1] + (p[2] - v[0][2]) * n[2]) / nn;
        worst = fmax(worst, s);
    }
    return worst;
}

START_TEST(near_surface_labels_follow_the_facets)
{
    rng_state = 4;
    test_mesh m = test_mesh_icosphere(3, 1.0f); /* 1280 faces: faceting error ~ 7e-3 */
    ins_sample_tree *t = build(&m);
    /* Points in the band between the facets and the sphere, where the sphere and the mesh
     * disagree: the mesh decides. */
    size_t n = 20000, tested = 0, inside = 0;
    float *p = malloc(3 * n * sizeof *p);
    for (size_t i = 0; i < n; i++) {
        double d[3], l;
        do {
            for (int k = 0; k < 3; k++) d[k] = 2 * uniform01() - 1;
            l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        } while (l > 1 || l < 0.1);
        double r = 1 - 0.012 * uniform01() + 0.002; /* [0.990, 1.002] */
        for (int k = 0; k < 3; k++) p[3 * i + k] = (float)(r * d[k] / l);
    }
    uint8_t *labels = malloc(n), *again = malloc(n);
    ck_assert_int_eq(ins_sample_tree_label(t, labels, p, n, NULL), INS_SAMPLE_STATUS_OK);
    for (size_t i = 0; i < n; i++) {
        double q[3] = {p[3 * i], p[3 * i + 1], p[3 * i + 2]};
        double s = convex_signed_distance(&m, q);
        if (fabs(s) < 1e-9) continue; /* on a facet to rounding: either answer is fine */
        tested++;
        inside += s < 0;
        ck_assert_msg(labels[i] == (s < 0), "point %zu, %.3g from the nearest plane, labelled %d",
                      i, s, labels[i]);
    }
    ck_assert_uint_gt(tested, n - 10);
    ck_assert_uint_gt(inside, n / 10);
    ck_assert_uint_lt(inside, n - n / 10);
    /* Consistent: the same point gets the same label in another batch and thread count. */
    ins_sample_options one = {.num_threads = 1};
    ck_assert_int_eq(ins_sample_tree_label(t, again, p, n, &one), INS_SAMPLE_STATUS_OK);
    ck_assert_mem_eq(labels, again, n);
    free(p);
    free(labels);
    free(again);
    ins_sample_tree_free(t);
    test_mesh_free(&m);
}
END_TEST

/* Points 1e-6 off the box near its edges, corners and the diagonals that split each face
 * into triangles, where a ray through an edge or vertex would be ambiguous. */
START_TEST(points_near_edges_and_corners_of_a_box)
{
    rng_state = 5;
    const float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    test_mesh m = test_mesh_box(lo, hi, 2); /* lattice points at 0, 0.5, 1 */
    ins_sample_tree *t = build(&m);
    size_t n = 0, cap = 27 * 8 * 4;
    float *p = malloc(3 * cap * sizeof *p);
    int *want = malloc(cap * sizeof *want);
    const double eps = 1e-6;
    for (int x = 0; x <= 2; x++) {
        for (int y = 0; y <= 2; y++) {
            for (int z = 0; z <= 2; z++) {
                if (x == 1 && y == 1 && z == 1) continue; /* the centre is not on the surface */
                for (int s = 0; s < 8; s++) {
                    for (int scale = 1; scale <= 4; scale *= 2) {
                        double q[3] = {0.5 * x + ((s & 1) ? eps : -eps) * scale,
                                       0.5 * y + ((s & 2) ? eps : -eps) * scale,
                                       0.5 * z + ((s & 4) ? eps : -eps) * scale};
                        int in = 1;
                        for (int k = 0; k < 3; k++) {
                            p[3 * n + k] = (float)q[k];
                            in &= p[3 * n + k] > 0 && p[3 * n + k] < 1;
                        }
                        want[n++] = in;
                    }
                }
            }
        }
    }
    /* And points just above and below the face diagonals. */
    for (int i = 0; i < 200 && n + 2 <= cap; i++) {
        double u = uniform01();
        float a[3] = {(float)u, (float)u, (float)eps},
              b[3] = {(float)u, (float)(1 - u), (float)-eps};
        memcpy(p + 3 * n, a, sizeof a);
        want[n++] = u > 0 && u < 1;
        memcpy(p + 3 * n, b, sizeof b);
        want[n++] = 0;
    }
    uint8_t *labels = malloc(n);
    ck_assert_int_eq(ins_sample_tree_label(t, labels, p, n, NULL), INS_SAMPLE_STATUS_OK);
    for (size_t i = 0; i < n; i++) {
        ck_assert_msg(labels[i] == want[i], "point %zu (%.9g, %.9g, %.9g) labelled %d", i, p[3 * i],
                      p[3 * i + 1], p[3 * i + 2], labels[i]);
    }
    free(p);
    free(want);
    free(labels);
    ins_sample_tree_free(t);
    test_mesh_free(&m);
}
END_TEST

START_TEST(hierarchical_winding_is_close_to_exact)
{
    rng_state = 6;
    test_mesh m = test_mesh_icosphere(4, 1.0f);
    ins_sample_tree *t = build(&m);
    size_t n = 3000;
    float *p = random_points(n, -1.3, 1.3);
    double *fast = malloc(n * sizeof *fast), *exact = malloc(n * sizeof *exact);
    ins_sample_tree_winding(t, fast, p, n, 0, 0);
    ins_sample_tree_winding(t, exact, p, n, INFINITY, 0);
    double worst = 0;
    for (size_t i = 0; i < n; i++) {
        double r = norm3(p + 3 * i);
        worst = fmax(worst, fabs(fast[i] - exact[i]));
        if (fabs(r - 1) > 0.01) { /* the exact sum is an integer off the surface */
            ck_assert_double_eq_tol(exact[i], r < 1 ? 1.0 : 0.0, 1e-9);
        }
    }
    ck_assert_msg(worst < 0.1, "dipole error %g", worst);
    free(p);
    free(fast);
    free(exact);
    ins_sample_tree_free(t);
    test_mesh_free(&m);
}
END_TEST

START_TEST(inside_out_mesh_gets_the_same_labels)
{
    rng_state = 7;
    test_mesh m = test_mesh_torus(1.0f, 0.4f, 48, 24);
    ins_sample_tree *t = build(&m);
    size_t n = 20000;
    float *p = random_points(n, -1.5, 1.5);
    uint8_t *a = malloc(n), *b = malloc(n);
    ck_assert_int_eq(ins_sample_tree_label(t, a, p, n, NULL), INS_SAMPLE_STATUS_OK);
    size_t inside = 0;
    for (size_t i = 0; i < n; i++) inside += a[i];
    ck_assert_uint_gt(inside, 500);
    ins_sample_tree_free(t);
    test_mesh_flip(&m, SIZE_MAX);
    t = build(&m);
    double w;
    ins_sample_tree_winding(t, &w, (const float[3]){1.0f, 0, 0}, 1, 0, 0); /* in the tube */
    ck_assert_double_eq_tol(w, -1.0, 0.1);
    ck_assert_int_eq(ins_sample_tree_label(t, b, p, n, NULL), INS_SAMPLE_STATUS_OK);
    ck_assert_mem_eq(a, b, n);
    free(p);
    free(a);
    free(b);
    ins_sample_tree_free(t);
    test_mesh_free(&m);
}
END_TEST

START_TEST(labels_do_not_depend_on_threads_and_bad_beta_is_refused)
{
    rng_state = 8;
    test_mesh m = test_mesh_icosphere(4, 1.0f);
    ins_sample_tree *t = build(&m);
    size_t n = 30000;
    float *p = random_points(n, -1.2, 1.2);
    uint8_t *a = malloc(n), *b = malloc(n);
    ins_sample_options one = {.num_threads = 1}, two = {.num_threads = 2};
    ck_assert_int_eq(ins_sample_tree_label(t, a, p, n, &one), INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(ins_sample_tree_label(t, b, p, n, &two), INS_SAMPLE_STATUS_OK);
    ck_assert_mem_eq(a, b, n);
    ins_sample_options bad = {.winding_beta = 0.5};
    ck_assert_int_eq(ins_sample_tree_label(t, a, p, n, &bad), INS_SAMPLE_STATUS_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "winding_beta"));
    free(p);
    free(a);
    free(b);
    ins_sample_tree_free(t);
    test_mesh_free(&m);
}
END_TEST

START_TEST(build_refuses_bad_mesh)
{
    test_mesh m = test_mesh_icosphere(1, 1.0f);
    m.faces[0] = 1000;
    ins_sample_tree *t = (ins_sample_tree *)&m; /* overwritten with NULL on failure */
    ck_assert_int_eq(ins_sample_tree_build(&t, m.vertices, m.num_vertices, m.faces, m.num_faces),
                     INS_SAMPLE_STATUS_INVALID);
    ck_assert_ptr_null(t);
    ins_sample_tree_free(NULL);
    test_mesh_free(&m);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("sample_tree");
    TCase *tc = tcase_create("tree");
    tcase_add_test(tc, closest_matches_brute_force);
    tcase_add_test(tc, info_gives_area_and_box);
    tcase_add_test(tc, sphere_labels_are_right_away_from_the_surface);
    tcase_add_test(tc, box_labels_are_right_away_from_the_surface);
    tcase_add_test(tc, near_surface_labels_follow_the_facets);
    tcase_add_test(tc, points_near_edges_and_corners_of_a_box);
    tcase_add_test(tc, hierarchical_winding_is_close_to_exact);
    tcase_add_test(tc, inside_out_mesh_gets_the_same_labels);
    tcase_add_test(tc, labels_do_not_depend_on_threads_and_bad_beta_is_refused);
    tcase_add_test(tc, build_refuses_bad_mesh);
    suite_add_tcase(s, tc);
    return ins_test_run_suite(s);
}
