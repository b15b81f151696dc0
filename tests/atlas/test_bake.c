/* Texture bakes into an atlas (atlas/bake*.c): checker, transfer, dilation. */
#include "atlas_test_shapes.h"
#include "ins_atlas.h"
#include "ins_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define REQUIRE(cond, ...)                                                                  \
    do {                                                                                    \
        if (!(cond)) {                                                                      \
            ck_abort_msg(__VA_ARGS__);                                                      \
        }                                                                                   \
    } while (0)

static ins_atlas sphere_atlas(ins_io_mesh *m, int size)
{
    *m = atlas_test_mesh(SHAPE_SPHERE, 36);
    ins_atlas a;
    ins_atlas_options opt = {.texture_size = size};
    ck_assert_msg(ins_atlas_build(&a, m->positions, m->num_vertices, m->faces, m->num_faces, &opt) == INS_OK,
                  "%s", ins_last_error());
    return a;
}

/* 1 when the centre of texel (x, y) lies strictly inside some uv triangle (an
 * independent brute-force test over all faces near it). */
static unsigned char *inside_map(const ins_atlas *a, int size)
{
    unsigned char *in = calloc((size_t)size * size, 1);
    for (size_t f = 0; f < a->num_faces; f++) {
        double p[3][2];
        for (int k = 0; k < 3; k++) {
            p[k][0] = a->uvs[2 * (size_t)a->faces[3 * f + k]] * size;
            p[k][1] = a->uvs[2 * (size_t)a->faces[3 * f + k] + 1] * size;
        }
        double area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
        for (int y = 0; y < size; y++) {
            double cy = y + 0.5;
            if (cy < fmin(p[0][1], fmin(p[1][1], p[2][1])) || cy > fmax(p[0][1], fmax(p[1][1], p[2][1]))) {
                continue;
            }
            for (int x = 0; x < size; x++) {
                double cx = x + 0.5, w[3];
                for (int k = 0; k < 3; k++) {
                    const double *s = p[(k + 1) % 3], *e = p[(k + 2) % 3];
                    w[k] = ((e[0] - s[0]) * (cy - s[1]) - (cx - s[0]) * (e[1] - s[1])) / area;
                }
                if (w[0] > 1e-6 && w[1] > 1e-6 && w[2] > 1e-6) {
                    in[(size_t)y * size + x] = 1;
                }
            }
        }
    }
    return in;
}

START_TEST(checker_fills_charts_and_a_ring_around_them)
{
    const int size = 256;
    ins_io_mesh m;
    ins_atlas a = sphere_atlas(&m, size);
    ins_io_image8 img;
    uint8_t *cov = malloc((size_t)size * size);
    ins_atlas_checker_options opt = {.bake.dilate_passes = 3};
    ck_assert_msg(ins_atlas_bake_checker(&img, cov, &a, &opt) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(img.width, size);
    ck_assert_int_eq(img.num_channels, 3);
    unsigned char *in = inside_map(&a, size);
    size_t inside = 0, dilated = 0, distinct = 0;
    static unsigned char seen[1 << 15];
    memset(seen, 0, sizeof seen);
    for (int y = 0; y < size; y++) {
        for (int x = 0; x < size; x++) {
            size_t t = (size_t)y * size + x;
            const uint8_t *px = img.pixels + 3 * t;
            if (in[t]) {
                REQUIRE(cov[t] == INS_ATLAS_TEXEL_INSIDE, "texel (%d, %d) inside a chart is empty", x, y);
            }
            inside += cov[t] == INS_ATLAS_TEXEL_INSIDE;
            dilated += cov[t] == INS_ATLAS_TEXEL_DILATED;
            /* Within 3 texels (8-neighbourhood rings) of a chart texel: filled. */
            int near = 0;
            for (int dy = -3; dy <= 3 && !near; dy++) {
                for (int dx = -3; dx <= 3 && !near; dx++) {
                    int xx = x + dx, yy = y + dy;
                    near = xx >= 0 && yy >= 0 && xx < size && yy < size &&
                           cov[(size_t)yy * size + xx] == INS_ATLAS_TEXEL_INSIDE;
                }
            }
            REQUIRE(near == (cov[t] != INS_ATLAS_TEXEL_EMPTY), "texel (%d, %d): coverage %d, near %d",
                    x, y, cov[t], near);
            if (cov[t] == INS_ATLAS_TEXEL_EMPTY) {
                REQUIRE(px[0] == 0 && px[1] == 0 && px[2] == 0, "empty texel not black");
            } else {
                unsigned key = (px[0] >> 3) << 10 | (px[1] >> 3) << 5 | (px[2] >> 3);
                distinct += !seen[key];
                seen[key] = 1;
            }
        }
    }
    ck_assert(inside > 0.3 * size * size);
    ck_assert(dilated > 0);
    /* 6 cells across: a few dozen patches, two shades each, plus labels. */
    ck_assert_msg(distinct >= 40, "%zu distinct colours", distinct);
    free(in);
    free(cov);
    ins_io_image8_free(&img);
    ins_atlas_free(&a);
    ins_io_mesh_free(&m);
}
END_TEST

START_TEST(labels_are_drawn_only_with_labels_on)
{
    const int size = 256;
    ins_io_mesh m;
    ins_atlas a = sphere_atlas(&m, size);
    ins_io_image8 with, without;
    ins_atlas_checker_options on = {0}, off = {.no_labels = 1};
    ck_assert_int_eq(ins_atlas_bake_checker(&with, NULL, &a, &on), INS_OK);
    ck_assert_int_eq(ins_atlas_bake_checker(&without, NULL, &a, &off), INS_OK);
    size_t black_on = 0, black_off = 0, differ = 0;
    for (size_t t = 0; t < (size_t)size * size; t++) {
        const uint8_t *p = with.pixels + 3 * t, *q = without.pixels + 3 * t;
        black_on += p[0] == 0 && p[1] == 0 && p[2] == 0 && (q[0] | q[1] | q[2]);
        black_off += q[0] == 0 && q[1] == 0 && q[2] == 0 && (p[0] | p[1] | p[2]);
        differ += memcmp(p, q, 3) != 0;
    }
    ck_assert(black_on > 50);
    ck_assert_uint_eq(black_off, 0);
    ck_assert(differ < (size_t)size * size / 10);
    ins_io_image8_free(&with);
    ins_io_image8_free(&without);
    ins_atlas_free(&a);
    ins_io_mesh_free(&m);
}
END_TEST

START_TEST(transfer_from_itself_reproduces_the_texture)
{
    const int size = 256;
    ins_io_mesh m;
    ins_atlas a = sphere_atlas(&m, size);
    ins_io_image8 tex, back;
    uint8_t *cov = malloc((size_t)size * size);
    ck_assert_int_eq(ins_atlas_bake_checker(&tex, cov, &a, NULL), INS_OK);
    ins_atlas_source src = {.positions = a.positions, .uvs = a.uvs, .faces = a.faces,
                            .num_vertices = a.num_vertices, .num_faces = a.num_faces, .texture = &tex};
    ck_assert_msg(ins_atlas_bake_transfer(&back, NULL, &a, &src, NULL) == INS_OK, "%s", ins_last_error());
    double err = 0;
    size_t n = 0, exact = 0;
    for (size_t t = 0; t < (size_t)size * size; t++) {
        if (cov[t] != INS_ATLAS_TEXEL_INSIDE) {
            continue;
        }
        int worst = 0;
        for (int c = 0; c < 3; c++) {
            int d = abs((int)tex.pixels[3 * t + c] - (int)back.pixels[3 * t + c]);
            err += d;
            worst = d > worst ? d : worst;
        }
        exact += worst <= 1;
        n++;
    }
    err /= 3.0 * (double)n;
    printf("self transfer: mean abs error %.3f / 255, %.1f%% of texels within 1\n", err,
           100.0 * exact / n);
    ck_assert_msg(err < 2.0, "mean abs error %g", err);
    ck_assert_msg(exact > 0.95 * n, "%zu of %zu texels within 1", exact, n);

    /* A texture that differs gives a large error: the test can fail. */
    ins_io_image8 flat = tex;
    flat.pixels = calloc((size_t)size * size, 3);
    src.texture = &flat;
    ins_io_image8 black;
    ck_assert_int_eq(ins_atlas_bake_transfer(&black, NULL, &a, &src, NULL), INS_OK);
    ck_assert(memcmp(black.pixels, tex.pixels, (size_t)size * size * 3) != 0);
    free(flat.pixels);
    ins_io_image8_free(&black);

    src.uvs = NULL;
    ck_assert_int_eq(ins_atlas_bake_transfer(&black, NULL, &a, &src, NULL), INS_ERR_INVALID);
    free(cov);
    ins_io_image8_free(&tex);
    ins_io_image8_free(&back);
    ins_atlas_free(&a);
    ins_io_mesh_free(&m);
}
END_TEST

START_TEST(dilation_and_linear_copy)
{
    uint8_t px[5 * 5 * 3] = {0}, cov[25] = {0};
    px[3 * 12] = 200, px[3 * 12 + 1] = 100, px[3 * 12 + 2] = 50;
    cov[12] = INS_ATLAS_TEXEL_INSIDE;
    ins_io_image8 img = {px, 5, 5, 3};
    ins_atlas_dilate(&img, cov, 1);
    for (int t = 0; t < 25; t++) {
        int x = t % 5, y = t / 5, ring = abs(x - 2) <= 1 && abs(y - 2) <= 1;
        ck_assert_int_eq(cov[t] != 0, ring);
        ck_assert_int_eq(px[3 * t], ring ? 200 : 0);
    }
    ins_atlas_dilate(&img, cov, 5);
    for (int t = 0; t < 25; t++) {
        ck_assert_int_eq(px[3 * t + 1], 100);
    }
    ins_io_image lin;
    ck_assert_int_eq(ins_atlas_image_linear(&lin, &img), INS_OK);
    ck_assert_int_eq(lin.num_channels, 3);
    ck_assert(fabsf(lin.pixels[0] - 0.5776f) < 1e-3f); /* sRGB 200 */
    ck_assert(fabsf(lin.pixels[2] - 0.0319f) < 1e-3f); /* sRGB 50 */
    ins_io_image_free(&lin);
}
END_TEST

static Suite *bake_suite(void)
{
    Suite *s = suite_create("atlas_bake");
    TCase *tc = tcase_create("bake");
    tcase_add_test(tc, checker_fills_charts_and_a_ring_around_them);
    tcase_add_test(tc, labels_are_drawn_only_with_labels_on);
    tcase_add_test(tc, transfer_from_itself_reproduces_the_texture);
    tcase_add_test(tc, dilation_and_linear_copy);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(bake_suite());
}
