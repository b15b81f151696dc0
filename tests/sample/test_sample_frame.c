/* Poisson-disk surface points (sample/poisson.c), SPEC 4's point set per frame and SPEC 5's
 * IoU (sample/frame.c). */
#include "ins_sample.h"
#include "ins_test.h"
#include "sample_meshes.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static double norm3(const float *p)
{
    return sqrt((double)p[0] * p[0] + (double)p[1] * p[1] + (double)p[2] * p[2]);
}

static int cmp_x(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

/* The smallest distance between two of the n points [n, 3] (sorts a copy by x and sweeps). */
static double min_pair_distance(const float *points, size_t n)
{
    float *p = malloc(3 * n * sizeof *p);
    ck_assert_ptr_nonnull(p);
    memcpy(p, points, 3 * n * sizeof *p);
    qsort(p, n, 3 * sizeof *p, cmp_x);
    double best = INFINITY;
    for (size_t i = 0; i < n; i++) {
        for (size_t j = i + 1; j < n && p[3 * j] - p[3 * i] < best; j++) {
            double dx = p[3 * j] - p[3 * i], dy = p[3 * j + 1] - p[3 * i + 1],
                   dz = p[3 * j + 2] - p[3 * i + 2];
            best = fmin(best, sqrt(dx * dx + dy * dy + dz * dz));
        }
    }
    free(p);
    return best;
}

static double mesh_volume(const test_mesh *m)
{
    double v = 0;
    for (size_t f = 0; f < m->num_faces; f++) {
        const float *a = m->vertices + 3 * (size_t)m->faces[3 * f],
                    *b = m->vertices + 3 * (size_t)m->faces[3 * f + 1],
                    *c = m->vertices + 3 * (size_t)m->faces[3 * f + 2];
        v += (a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) -
              a[1] * ((double)b[0] * c[2] - (double)b[2] * c[0]) +
              a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0])) /
             6.0;
    }
    return v;
}

START_TEST(poisson_points_lie_on_the_surface_and_keep_apart)
{
    test_mesh m = test_mesh_icosphere(5, 1.0f);
    size_t n = 100000;
    float *p = malloc(3 * n * sizeof *p);
    double spacing;
    ins_sample_options o = {.seed = 11};
    ck_assert_int_eq(ins_sample_poisson_surface(p, n, &spacing, m.vertices, m.num_vertices, m.faces,
                                                m.num_faces, &o),
                     INS_SAMPLE_STATUS_OK);
    /* spacing = sqrt(2 A / (sqrt 3 n)) with A a little under 4 pi. */
    ck_assert_double_eq_tol(spacing, sqrt(2 * 4 * M_PI / (sqrt(3.0) * n)), 2e-4);
    ins_sample_tree *t = NULL;
    ck_assert_int_eq(ins_sample_tree_build(&t, m.vertices, m.num_vertices, m.faces, m.num_faces),
                     INS_SAMPLE_STATUS_OK);
    float *d = malloc(n * sizeof *d);
    ins_sample_tree_closest(t, d, NULL, p, n, 0);
    for (size_t i = 0; i < n; i++)
        ck_assert_msg(d[i] < 1e-5f, "point %zu is %g off the surface", i, d[i]);
    /* Poisson-disk: no two points closer than half the hexagonal spacing (uniform random
     * points would have a closest pair at about 0.005 of it). */
    double closest = min_pair_distance(p, n);
    ck_assert_msg(closest >= 0.5 * spacing, "closest pair %g = %.3f of the spacing %g", closest,
                  closest / spacing, spacing);
    free(p);
    free(d);
    ins_sample_tree_free(t);
    test_mesh_free(&m);
}
END_TEST

START_TEST(poisson_points_spread_by_area)
{
    /* A flat box: the sides have areas in the ratio 2 : 0.4 : 0.2 (x 2 each). */
    const float lo[3] = {0, 0, 0}, hi[3] = {2, 1, 0.2f};
    test_mesh m = test_mesh_box(lo, hi, 4);
    size_t n = 50000;
    float *p = malloc(3 * n * sizeof *p);
    ck_assert_int_eq(ins_sample_poisson_surface(p, n, NULL, m.vertices, m.num_vertices, m.faces,
                                                m.num_faces, NULL),
                     INS_SAMPLE_STATUS_OK);
    size_t count[3] = {0, 0, 0}; /* points on the sides normal to x, y, z */
    for (size_t i = 0; i < n; i++) {
        int side = -1;
        for (int k = 0; k < 3; k++) {
            if (fabsf(p[3 * i + k] - lo[k]) < 1e-6f || fabsf(p[3 * i + k] - hi[k]) < 1e-6f)
                side = k;
        }
        ck_assert_int_ge(side, 0);
        count[side]++;
    }
    double area[3] = {2 * 1 * 0.2, 2 * 2 * 0.2, 2 * 2 * 1}, total = area[0] + area[1] + area[2];
    for (int k = 0; k < 3; k++) {
        ck_assert_msg(fabs((double)count[k] / n - area[k] / total) < 0.01,
                      "side %d: %zu points, area %g", k, count[k], area[k] / total);
    }
    free(p);
    test_mesh_free(&m);
}
END_TEST

START_TEST(frame_with_defaults_follows_spec)
{
    test_mesh m = test_mesh_icosphere(5, 1.0f);
    ins_sample_set s;
    ck_assert_int_eq(ins_sample_frame(&s, m.vertices, m.num_vertices, m.faces, m.num_faces, NULL),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_uint_eq(s.num_points, 200000);
    ck_assert_uint_eq(s.num_surface, 100000);
    for (size_t i = 0; i < s.num_points; i++) {
        ck_assert_int_eq(s.kinds[i],
                         i < s.num_surface ? INS_SAMPLE_KIND_SURFACE : INS_SAMPLE_KIND_UNIFORM);
        ck_assert_int_le(s.labels[i], 1);
    }
    /* sigma = 0.01 * height / 1.7, the height being the bounding box's largest side (2). */
    float lo, hi;
    lo = hi = m.vertices[1];
    for (size_t v = 0; v < m.num_vertices; v++) {
        lo = fminf(lo, m.vertices[3 * v + 1]);
        hi = fmaxf(hi, m.vertices[3 * v + 1]);
    }
    ck_assert_double_eq_tol(s.sigma, 0.01 * (hi - lo) / 1.7, 1e-7);

    /* The surface half: offsets from the surface are |N(0, sigma^2)| along the normal, so
     * the mean distance is sigma sqrt(2 / pi), and nearly all are within 4 sigma. */
    ins_sample_tree *t = NULL;
    ck_assert_int_eq(ins_sample_tree_build(&t, m.vertices, m.num_vertices, m.faces, m.num_faces),
                     INS_SAMPLE_STATUS_OK);
    float *d = malloc(s.num_surface * sizeof *d);
    ins_sample_tree_closest(t, d, NULL, s.points, s.num_surface, 0);
    double mean = 0, radial2 = 0;
    size_t within = 0, inside = 0;
    for (size_t i = 0; i < s.num_surface; i++) {
        mean += d[i];
        within += d[i] <= 4 * s.sigma;
        double r = norm3(s.points + 3 * i) - 1;
        radial2 += r * r;
        inside += s.labels[i];
    }
    mean /= s.num_surface;
    double rms = sqrt(radial2 / s.num_surface);
    ck_assert_msg(fabs(mean / (s.sigma * sqrt(2 / M_PI)) - 1) < 0.06, "mean distance %g, sigma %g",
                  mean, s.sigma);
    ck_assert_msg(fabs(rms / s.sigma - 1) < 0.05, "rms radial offset %g, sigma %g", rms, s.sigma);
    ck_assert_msg((double)within / s.num_surface > 0.999, "%zu of %zu within 4 sigma", within,
                  s.num_surface);
    ck_assert_msg(fabs((double)inside / s.num_surface - 0.5) < 0.03,
                  "%zu of the surface half inside", inside);

    /* The uniform half: inside the box scaled 1.1 about its centre, filling it, and inside
     * the mesh in proportion to its volume. */
    size_t nu = s.num_points - s.num_surface, in_mesh = 0;
    double ext_lo[3] = {INFINITY, INFINITY, INFINITY},
           ext_hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int k = 0; k < 3; k++) {
        ck_assert_double_eq_tol(s.box_min[k], -1.1, 1e-6);
        ck_assert_double_eq_tol(s.box_max[k], 1.1, 1e-6);
    }
    for (size_t i = s.num_surface; i < s.num_points; i++) {
        for (int k = 0; k < 3; k++) {
            float x = s.points[3 * i + k];
            ck_assert(x >= s.box_min[k] && x <= s.box_max[k]);
            ext_lo[k] = fmin(ext_lo[k], x);
            ext_hi[k] = fmax(ext_hi[k], x);
        }
        in_mesh += s.labels[i];
    }
    for (int k = 0; k < 3; k++) {
        ck_assert_double_lt(ext_lo[k], -1.09);
        ck_assert_double_gt(ext_hi[k], 1.09);
    }
    double expect = mesh_volume(&m) / pow(2.2, 3);
    ck_assert_msg(fabs((double)in_mesh / nu - expect) < 0.01, "inside fraction %g, volume ratio %g",
                  (double)in_mesh / nu, expect);
    free(d);
    ins_sample_tree_free(t);
    ins_sample_set_free(&s);
    ck_assert_ptr_null(s.points);
    test_mesh_free(&m);
}
END_TEST

START_TEST(sigma_and_box_scale_options_apply)
{
    const float lo[3] = {-1, -1, -1}, hi[3] = {1, 3, 1}; /* height 4 along y */
    test_mesh m = test_mesh_box(lo, hi, 8);
    ins_sample_options o = {.num_points = 40001, .sigma = 0.05, .box_scale = 1.5};
    ins_sample_set s;
    ck_assert_int_eq(ins_sample_frame(&s, m.vertices, m.num_vertices, m.faces, m.num_faces, &o),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_uint_eq(s.num_surface, 20000);
    ck_assert_uint_eq(s.num_points - s.num_surface, 20001);
    ck_assert_float_eq(s.sigma, 0.05f);
    ck_assert_double_eq_tol(s.box_min[1], 1 - 3, 1e-6);
    ck_assert_double_eq_tol(s.box_max[1], 1 + 3, 1e-6);
    double mean = 0;
    size_t used = 0;
    for (size_t i = 0; i < s.num_surface; i++) {
        double dd = test_box_distance(lo, hi, s.points + 3 * i);
        /* Away from edges the distance to the box is |normal offset|. */
        int near_edge = 0;
        for (int k = 0; k < 3; k++) {
            float x = s.points[3 * i + k];
            int at_side = fabsf(x - lo[k]) < 0.25f || fabsf(x - hi[k]) < 0.25f;
            near_edge += at_side;
        }
        if (near_edge > 1) continue;
        mean += dd;
        used++;
    }
    mean /= used;
    ck_assert_msg(fabs(mean / (0.05 * sqrt(2 / M_PI)) - 1) < 0.06, "mean distance %g", mean);
    ins_sample_set_free(&s);

    o.sigma = 0; /* automatic: 0.01 * 4 / 1.7 */
    o.box_scale = 0;
    ck_assert_int_eq(ins_sample_frame(&s, m.vertices, m.num_vertices, m.faces, m.num_faces, &o),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_double_eq_tol(s.sigma, 0.04 / 1.7, 1e-7);
    ck_assert_double_eq_tol(s.box_min[0], -1.1, 1e-6);
    ck_assert_double_eq_tol(s.box_max[1], 1 + 2.2, 1e-6);
    ins_sample_set_free(&s);
    test_mesh_free(&m);
}
END_TEST

START_TEST(frame_is_deterministic_for_any_thread_count)
{
    test_mesh m = test_mesh_torus(1.0f, 0.3f, 64, 32);
    ins_sample_options o = {.num_points = 50000, .seed = 42, .num_threads = 1};
    ins_sample_set a, b, c;
    ck_assert_int_eq(ins_sample_frame(&a, m.vertices, m.num_vertices, m.faces, m.num_faces, &o),
                     INS_SAMPLE_STATUS_OK);
    o.num_threads = 2;
    ck_assert_int_eq(ins_sample_frame(&b, m.vertices, m.num_vertices, m.faces, m.num_faces, &o),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_mem_eq(a.points, b.points, 3 * a.num_points * sizeof(float));
    ck_assert_mem_eq(a.labels, b.labels, a.num_points);
    ck_assert_mem_eq(a.kinds, b.kinds, a.num_points);
    ins_sample_set_free(&b);
    o.num_threads = 3; /* an odd count: chunks split unevenly between threads */
    ck_assert_int_eq(ins_sample_frame(&b, m.vertices, m.num_vertices, m.faces, m.num_faces, &o),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_mem_eq(a.points, b.points, 3 * a.num_points * sizeof(float));
    ck_assert_mem_eq(a.labels, b.labels, a.num_points);
    o.seed = 43;
    ck_assert_int_eq(ins_sample_frame(&c, m.vertices, m.num_vertices, m.faces, m.num_faces, &o),
                     INS_SAMPLE_STATUS_OK);
    size_t same = 0;
    for (size_t i = 0; i < 3 * a.num_points; i++) same += a.points[i] == c.points[i];
    ck_assert_uint_lt(same, a.num_points / 100); /* another seed, other points */
    ins_sample_set_free(&a);
    ins_sample_set_free(&b);
    ins_sample_set_free(&c);
    test_mesh_free(&m);
}
END_TEST

START_TEST(bad_options_are_refused)
{
    test_mesh m = test_mesh_icosphere(2, 1.0f);
    ins_sample_set s;
    const char *names[] = {"num_points", "sigma", "box_scale", "candidate_ratio", "winding_beta"};
    ins_sample_options bad[] = {{.num_points = 1},
                                {.sigma = -1},
                                {.box_scale = -2},
                                {.candidate_ratio = 1},
                                {.winding_beta = 0.9}};
    for (int i = 0; i < 5; i++) {
        ck_assert_int_eq(
            ins_sample_frame(&s, m.vertices, m.num_vertices, m.faces, m.num_faces, &bad[i]),
            INS_SAMPLE_STATUS_INVALID);
        ck_assert_msg(strstr(ins_sample_last_error(), names[i]), "message: %s",
                      ins_sample_last_error());
    }
    float p[3];
    ck_assert_int_eq(ins_sample_poisson_surface(p, 0, NULL, m.vertices, m.num_vertices, m.faces,
                                                m.num_faces, NULL),
                     INS_SAMPLE_STATUS_INVALID);
    test_mesh_free(&m);
}
END_TEST

START_TEST(iou_follows_spec)
{
    const uint8_t labels[8] = {1, 1, 0, 0, 1, 0, 1, 0};
    const float probs[8] = {0.9f, 0.2f, 0.7f, 0.1f, 0.51f, 0.5f, NAN, 0.4f};
    const uint8_t kinds[8] = {0, 0, 0, 0, 1, 1, 1, 1};
    /* Surface: g = 1,1,0,0; h = 1,0,1,0: both 1, either 3. */
    ck_assert_double_eq_tol(ins_sample_iou(labels, probs, kinds, 8, INS_SAMPLE_KIND_SURFACE),
                            1.0 / 3, 1e-12);
    /* Uniform: g = 1,0,1,0; h = 1,0 (0.5 is not > 0.5),0 (NaN),0: both 1, either 2. */
    ck_assert_double_eq_tol(ins_sample_iou(labels, probs, kinds, 8, INS_SAMPLE_KIND_UNIFORM), 0.5,
                            1e-12);
    ck_assert_double_eq_tol(ins_sample_iou(labels, probs, NULL, 8, INS_SAMPLE_KIND_ALL), 2.0 / 5,
                            1e-12);
    /* Nothing inside and nothing predicted: perfect. */
    const uint8_t none[2] = {0, 0};
    const float low[2] = {0.1f, 0.0f};
    ck_assert_double_eq(ins_sample_iou(none, low, NULL, 2, INS_SAMPLE_KIND_ALL), 1.0);
    /* A perfect prediction of a real frame's labels. */
    test_mesh m = test_mesh_icosphere(3, 1.0f);
    ins_sample_options o = {.num_points = 10000};
    ins_sample_set s;
    ck_assert_int_eq(ins_sample_frame(&s, m.vertices, m.num_vertices, m.faces, m.num_faces, &o),
                     INS_SAMPLE_STATUS_OK);
    float *pr = malloc(s.num_points * sizeof *pr);
    for (size_t i = 0; i < s.num_points; i++) pr[i] = s.labels[i] ? 0.8f : 0.3f;
    ck_assert_double_eq(
        ins_sample_iou(s.labels, pr, s.kinds, s.num_points, INS_SAMPLE_KIND_SURFACE), 1.0);
    for (size_t i = 0; i < s.num_points; i++) pr[i] = 1.0f; /* everything inside */
    size_t in = 0, nu = 0;
    for (size_t i = s.num_surface; i < s.num_points; i++) in += s.labels[i], nu++;
    ck_assert_double_eq_tol(
        ins_sample_iou(s.labels, pr, s.kinds, s.num_points, INS_SAMPLE_KIND_UNIFORM),
        (double)in / nu, 1e-12);
    free(pr);
    ins_sample_set_free(&s);
    test_mesh_free(&m);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("sample_frame");
    TCase *tc = tcase_create("frame");
    tcase_add_test(tc, poisson_points_lie_on_the_surface_and_keep_apart);
    tcase_add_test(tc, poisson_points_spread_by_area);
    tcase_add_test(tc, frame_with_defaults_follows_spec);
    tcase_add_test(tc, sigma_and_box_scale_options_apply);
    tcase_add_test(tc, frame_is_deterministic_for_any_thread_count);
    tcase_add_test(tc, bad_options_are_refused);
    tcase_add_test(tc, iou_follows_spec);
    suite_add_tcase(s, tc);
    return ins_test_run_suite(s);
}
