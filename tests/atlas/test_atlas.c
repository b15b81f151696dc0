/* UV atlases (atlas/atlas.c, charts.c, lscm.c, pack.c) on a sphere, a torus and a box. */
#include "atlas_test_shapes.h"
#include "ins_atlas.h"
#include "ins_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ck_assert logs every check it passes, which is slow in loops over every texel or face;
 * this one only reports failures. */
#define REQUIRE(cond, ...)                                                                  \
    do {                                                                                    \
        if (!(cond)) {                                                                      \
            ck_abort_msg(__VA_ARGS__);                                                      \
        }                                                                                   \
    } while (0)

/* Rasterises every uv triangle on a size x size grid (texel centres) and fails when a
 * texel is covered by faces of two charts. Returns the covered fraction. */
static double check_no_overlap(const ins_atlas *a, int size)
{
    int32_t *owner = malloc(sizeof(int32_t) * (size_t)size * size);
    ck_assert_ptr_nonnull(owner);
    for (size_t i = 0; i < (size_t)size * size; i++) {
        owner[i] = -1;
    }
    size_t covered = 0;
    for (size_t f = 0; f < a->num_faces; f++) {
        double p[3][2];
        for (int k = 0; k < 3; k++) {
            p[k][0] = a->uvs[2 * (size_t)a->faces[3 * f + k]] * size;
            p[k][1] = a->uvs[2 * (size_t)a->faces[3 * f + k] + 1] * size;
        }
        double area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
        if (area == 0) {
            continue;
        }
        int x0 = (int)floor(fmin(p[0][0], fmin(p[1][0], p[2][0]))), x1 = (int)ceil(fmax(p[0][0], fmax(p[1][0], p[2][0])));
        int y0 = (int)floor(fmin(p[0][1], fmin(p[1][1], p[2][1]))), y1 = (int)ceil(fmax(p[0][1], fmax(p[1][1], p[2][1])));
        for (int y = y0 < 0 ? 0 : y0; y <= y1 && y < size; y++) {
            for (int x = x0 < 0 ? 0 : x0; x <= x1 && x < size; x++) {
                double cx = x + 0.5, cy = y + 0.5, w[3];
                for (int k = 0; k < 3; k++) {
                    const double *a0 = p[(k + 1) % 3], *b0 = p[(k + 2) % 3];
                    w[k] = ((b0[0] - a0[0]) * (cy - a0[1]) - (cx - a0[0]) * (b0[1] - a0[1])) / area;
                }
                /* Strictly inside (a texel centre on a shared edge belongs to both). */
                if (w[0] <= 1e-9 || w[1] <= 1e-9 || w[2] <= 1e-9) {
                    continue;
                }
                int32_t *o = &owner[(size_t)y * size + x];
                REQUIRE(*o < 0 || *o == (int32_t)a->face_chart[f],
                              "texel (%d, %d) is covered by charts %d and %u", x, y, *o,
                              (unsigned)a->face_chart[f]);
                covered += *o < 0;
                *o = (int32_t)a->face_chart[f];
            }
        }
    }
    free(owner);
    return (double)covered / ((double)size * size);
}

static void check_atlas(atlas_test_shape shape, int n, const char *name, double max_l2)
{
    ins_io_mesh m = atlas_test_mesh(shape, n);
    ins_atlas a;
    ins_atlas_options opt = {.texture_size = 512};
    ck_assert_msg(ins_atlas_build(&a, m.positions, m.num_vertices, m.faces, m.num_faces, &opt) == INS_OK,
                  "%s", ins_last_error());
    const ins_atlas_stats *st = &a.stats;
    printf("atlas %s: %zu faces, %d charts (%d splits), used %.3f, L2 stretch %.3f (max %.2f), "
           "conformal %.3f (max %.2f), %.3f s\n", name, m.num_faces, st->num_charts, st->num_splits,
           st->used_fraction, st->stretch_l2, st->stretch_l2_max, st->conformal_mean,
           st->conformal_max, st->seconds);
    ck_assert_uint_eq(a.num_faces, m.num_faces);
    ck_assert(a.num_vertices >= m.num_vertices);
    /* Same faces as the input through source_vertex, same positions, UVs in [0, 1]. */
    for (size_t f = 0; f < a.num_faces; f++) {
        for (int k = 0; k < 3; k++) {
            uint32_t v = a.faces[3 * f + k];
            REQUIRE(v < a.num_vertices, "face %zu: vertex %u", f, (unsigned)v);
            REQUIRE(a.source_vertex[v] == m.faces[3 * f + k], "face %zu: source vertex", f);
            REQUIRE(memcmp(a.positions + 3 * (size_t)v, m.positions + 3 * (size_t)a.source_vertex[v],
                           3 * sizeof(float)) == 0, "vertex %u moved", (unsigned)v);
            REQUIRE(a.uvs[2 * v] >= 0 && a.uvs[2 * v] <= 1, "uv out of range");
            REQUIRE(a.uvs[2 * v + 1] >= 0 && a.uvs[2 * v + 1] <= 1, "uv out of range");
        }
        REQUIRE((int)a.face_chart[f] < st->num_charts, "face %zu: chart", f);
    }
    /* A vertex belongs to one chart: faces sharing an output vertex share a chart. */
    int32_t *vchart = malloc(sizeof(int32_t) * a.num_vertices);
    for (size_t i = 0; i < a.num_vertices; i++) {
        vchart[i] = -1;
    }
    for (size_t f = 0; f < a.num_faces; f++) {
        for (int k = 0; k < 3; k++) {
            int32_t *c = &vchart[a.faces[3 * f + k]];
            REQUIRE(*c < 0 || *c == (int32_t)a.face_chart[f], "a vertex in two charts");
            *c = (int32_t)a.face_chart[f];
        }
    }
    free(vchart);
    /* No flipped face: every uv triangle has the same (positive) orientation. */
    ck_assert_uint_eq(st->flipped_faces, 0);
    for (size_t f = 0; f < a.num_faces; f++) {
        const float *p = a.uvs + 2 * (size_t)a.faces[3 * f], *q = a.uvs + 2 * (size_t)a.faces[3 * f + 1];
        const float *r = a.uvs + 2 * (size_t)a.faces[3 * f + 2];
        double area = ((double)q[0] - p[0]) * ((double)r[1] - p[1]) - ((double)r[0] - p[0]) * ((double)q[1] - p[1]);
        REQUIRE(area > 0, "%s: face %zu has uv area %g", name, f, area);
    }
    double covered = check_no_overlap(&a, 1024);
    ck_assert_msg(covered > 0.9 * st->used_fraction && covered < 1.1 * st->used_fraction + 0.01,
                  "covered %g vs used %g", covered, st->used_fraction);
    ck_assert_msg(st->used_fraction > 0.4, "%s: used fraction %g", name, st->used_fraction);
    ck_assert_msg(st->stretch_l2 < max_l2, "%s: L2 stretch %g", name, st->stretch_l2);
    ck_assert_msg(st->stretch_l2_max < 4, "%s: max L2 stretch %g", name, st->stretch_l2_max);
    ins_atlas_free(&a);
    ins_io_mesh_free(&m);
}

START_TEST(sphere_atlas)
{
    check_atlas(SHAPE_SPHERE, 48, "sphere", 1.25);
}
END_TEST

START_TEST(torus_atlas)
{
    check_atlas(SHAPE_TORUS, 56, "torus", 1.25);
}
END_TEST

START_TEST(box_atlas)
{
    check_atlas(SHAPE_BOX, 40, "box", 1.25);
}
END_TEST

START_TEST(bad_input_is_refused)
{
    float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    uint32_t faces[3] = {0, 1, 7};
    ins_atlas a;
    ck_assert_int_eq(ins_atlas_build(&a, pos, 3, faces, 1, NULL), INS_ERR_INVALID);
    ck_assert_ptr_null(a.uvs);
    faces[2] = 2;
    ins_atlas_options bad = {.max_normal_degrees = 95};
    ck_assert_int_eq(ins_atlas_build(&a, pos, 3, faces, 1, &bad), INS_ERR_INVALID);
    ck_assert(strstr(ins_last_error(), "normal") != NULL);
    /* One triangle is one chart. */
    ck_assert_int_eq(ins_atlas_build(&a, pos, 3, faces, 1, NULL), INS_OK);
    ck_assert_int_eq(a.stats.num_charts, 1);
    ck_assert(fabs(a.stats.stretch_l2 - 1) < 1e-6);
    ins_atlas_free(&a);
}
END_TEST

static Suite *atlas_suite(void)
{
    Suite *s = suite_create("atlas");
    TCase *tc = tcase_create("atlas");
    tcase_add_test(tc, sphere_atlas);
    tcase_add_test(tc, torus_atlas);
    tcase_add_test(tc, box_atlas);
    tcase_add_test(tc, bad_input_is_refused);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(atlas_suite());
}
