/* draw/ rasteriser: coverage, z-buffer, texture, vertex colour, Lambert shading, cameras. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ins_draw.h"
#include "ins_test.h"

enum { W = 24, H = 20 };

typedef struct {
    ins_io_image8 im;
    float depth[W * H];
} canvas;

static void canvas_init(canvas *c)
{
    c->im = (ins_io_image8){calloc(W * H * 3, 1), W, H, 3};
    ck_assert_ptr_nonnull(c->im.pixels);
    ins_draw_depth_clear(c->depth, W, H);
}

static const uint8_t *px(const canvas *c, int x, int y)
{
    return c->im.pixels + ((size_t)y * W + x) * 3;
}

/* Orthographic, 1 pixel per unit, looking down -z from z = 10: world (x, y) lands on
 * pixel position (12 + x, 10 - y). */
static ins_draw_camera front_camera(void)
{
    ins_draw_camera cam;
    const float eye[3] = {0, 0, 10}, at[3] = {0, 0, 0}, up[3] = {0, 1, 0};
    ins_draw_camera_look_at(&cam, eye, at, up, 0, 1.0f, W, H);
    return cam;
}

/* World point for pixel position (x, y) at height z. */
static void world_of(float *p, float x, float y, float z)
{
    p[0] = x - 12, p[1] = 10 - y, p[2] = z;
}

START_TEST(test_triangle_coverage)
{
    canvas c;
    canvas_init(&c);
    ins_draw_camera cam = front_camera();
    float pos[9];
    world_of(pos, 2, 2, 0);
    world_of(pos + 3, 15, 2, 0);
    world_of(pos + 6, 2, 15, 0);
    const uint32_t faces[3] = {0, 2, 1}; /* counter-clockwise seen from +z */
    ins_draw_mesh m = {.positions = pos, .faces = faces, .num_vertices = 3, .num_faces = 1};
    ins_draw_render_options o = {.color = {1, 1, 1}, .ambient = -1};
    size_t writes = ins_draw_mesh_render(&c.im, c.depth, &cam, &m, &o);
    size_t expected = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            float cx = x + 0.5f, cy = y + 0.5f;
            int in = cx >= 2 && cy >= 2 && cx + cy <= 17;
            expected += in;
            /* Facing the camera with the headlight: full brightness, exactly white. */
            ck_assert_msg(px(&c, x, y)[0] == (in ? 255 : 0), "pixel (%d, %d)", x, y);
            ck_assert(in ? fabsf(c.depth[y * W + x] - 10.0f) < 1e-5f : isinf(c.depth[y * W + x]));
        }
    ck_assert_uint_eq(writes, expected);
    ck_assert_uint_eq(expected, 13 * 14 / 2); /* sanity of the count itself */
    free(c.im.pixels);
}
END_TEST

/* A quad of pixel rectangle [x0, x1] x [y0, y1] at height z, colour rgb (vertex colours). */
static void draw_quad(canvas *c, const ins_draw_camera *cam, float x0, float y0, float x1,
                      float y1, float z, const float *rgb)
{
    float pos[12], col[12];
    world_of(pos, x0, y0, z);
    world_of(pos + 3, x1, y0, z);
    world_of(pos + 6, x1, y1, z);
    world_of(pos + 9, x0, y1, z);
    for (int i = 0; i < 12; i++)
        col[i] = rgb[i % 3];
    const uint32_t faces[6] = {0, 3, 2, 0, 2, 1};
    ins_draw_mesh m = {.positions = pos, .colors = col, .faces = faces, .num_vertices = 4,
                       .num_faces = 2};
    ins_draw_render_options o = {.ambient = -1};
    ins_draw_mesh_render(&c->im, c->depth, cam, &m, &o);
}

START_TEST(test_zbuffer_keeps_nearer)
{
    const float red[3] = {1, 0, 0}, blue[3] = {0, 0, 1};
    ins_draw_camera cam = front_camera();
    for (int order = 0; order < 2; order++) {
        canvas c;
        canvas_init(&c);
        /* Red far (z = 0), blue nearer (z = 2); they overlap on [8, 12] x [6, 10]. */
        if (order == 0) {
            draw_quad(&c, &cam, 2, 2, 12, 10, 0, red);
            draw_quad(&c, &cam, 8, 6, 20, 16, 2, blue);
        } else {
            draw_quad(&c, &cam, 8, 6, 20, 16, 2, blue);
            draw_quad(&c, &cam, 2, 2, 12, 10, 0, red);
        }
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++) {
                float cx = x + 0.5f, cy = y + 0.5f;
                int in_red = cx >= 2 && cx <= 12 && cy >= 2 && cy <= 10;
                int in_blue = cx >= 8 && cx <= 20 && cy >= 6 && cy <= 16;
                const uint8_t *p = px(&c, x, y);
                int want_r = in_red && !in_blue ? 255 : 0, want_b = in_blue ? 255 : 0;
                ck_assert_msg(p[0] == want_r && p[2] == want_b && p[1] == 0,
                              "order %d pixel (%d, %d): %d %d %d", order, x, y, p[0], p[1], p[2]);
            }
        free(c.im.pixels);
    }
}
END_TEST

START_TEST(test_texture_lookup)
{
    /* A 2x2 texture: top-left red, top-right green, bottom-left blue, bottom-right white,
     * on a quad with v = 0 at the top; nearest texel centres sit at the quad's quarters. */
    uint8_t texels[12] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};
    ins_io_image8 tex = {texels, 2, 2, 3};
    canvas c;
    canvas_init(&c);
    ins_draw_camera cam = front_camera();
    float pos[12];
    world_of(pos, 0, 0, 0);
    world_of(pos + 3, 16, 0, 0);
    world_of(pos + 6, 16, 16, 0);
    world_of(pos + 9, 0, 16, 0);
    const float uv[8] = {0, 0, 1, 0, 1, 1, 0, 1};
    const uint32_t faces[6] = {0, 3, 2, 0, 2, 1};
    ins_draw_mesh m = {.positions = pos, .uvs = uv, .texture = &tex, .faces = faces,
                       .num_vertices = 4, .num_faces = 2};
    ins_draw_render_options o = {.ambient = -1};
    ins_draw_mesh_render(&c.im, c.depth, &cam, &m, &o);
    /* Pixel (4, 4) has centre uv (0.28125, 0.28125): texel coordinate 0.0625 past the red
     * texel's centre on both axes, so bilinear weights 0.9375^2 red, 0.9375 * 0.0625 green
     * and blue, 0.0625^2 white (in linear light). */
    const uint8_t *p = px(&c, 4, 4);
    float a = 0.9375f, b = 0.0625f;
    ck_assert_int_le(abs(p[0] - ins_draw_linear_to_srgb8(a * a + b * b)), 1);
    ck_assert_int_le(abs(p[1] - ins_draw_linear_to_srgb8(a * b + b * b)), 1);
    ck_assert_int_le(abs(p[2] - ins_draw_linear_to_srgb8(a * b + b * b)), 1);
    /* The other quadrants at the mirrored pixels: green, blue, white dominate (each with
     * some white mixed in: up to 0.12 in linear light). */
    p = px(&c, 11, 4);
    ck_assert(p[1] > 230 && p[0] < 110 && p[2] < 110);
    p = px(&c, 4, 11);
    ck_assert(p[2] > 230 && p[0] < 110 && p[1] < 110);
    p = px(&c, 11, 11);
    ck_assert(p[0] > 230 && p[1] > 230 && p[2] > 230);
    /* Exactly between red and green (u = 0.5): a blend of both, in linear light. */
    p = px(&c, 8, 4);
    ck_assert(p[0] > 150 && p[1] > 150 && p[2] < 90);
    free(c.im.pixels);
}
END_TEST

START_TEST(test_lambert_shading)
{
    /* A face tilted 60 degrees from the view gets cos 60 = 0.5 of the light (no ambient). */
    canvas c;
    canvas_init(&c);
    ins_draw_camera cam = front_camera();
    float pos[9] = {-10, -8, 0, 10, -8, 0, 0, 8, 0};
    float s = sinf((float)M_PI / 3), co = cosf((float)M_PI / 3);
    for (int k = 0; k < 3; k++) { /* rotate about y by 60 degrees */
        float x = pos[3 * k], zz = pos[3 * k + 2];
        pos[3 * k] = co * x + s * zz;
        pos[3 * k + 2] = -s * x + co * zz;
    }
    const uint32_t faces[3] = {0, 1, 2};
    ins_draw_mesh m = {.positions = pos, .faces = faces, .num_vertices = 3, .num_faces = 1};
    ins_draw_render_options o = {.ambient = -1, .color = {1, 1, 1}};
    ck_assert_uint_gt(ins_draw_mesh_render(&c.im, c.depth, &cam, &m, &o), 10);
    ck_assert_int_eq(px(&c, 12, 10)[0], ins_draw_linear_to_srgb8(0.5f));
    /* The same face drawn back side first: lit the same (normals turn to the camera);
     * culled with cull_back. */
    const uint32_t flipped[3] = {0, 2, 1};
    canvas d;
    canvas_init(&d);
    m.faces = flipped;
    ins_draw_mesh_render(&d.im, d.depth, &cam, &m, &o);
    ck_assert_mem_eq(c.im.pixels, d.im.pixels, W * H * 3);
    o.cull_back = 1;
    canvas e;
    canvas_init(&e);
    ck_assert_uint_eq(ins_draw_mesh_render(&e.im, e.depth, &cam, &m, &o), 0);
    free(c.im.pixels), free(d.im.pixels), free(e.im.pixels);
}
END_TEST

START_TEST(test_perspective)
{
    ins_draw_camera cam;
    const float eye[3] = {0, 0, 5}, at[3] = {0, 0, 0}, up[3] = {0, 1, 0};
    ins_draw_camera_look_at(&cam, eye, at, up, 1, 10.0f, W, H);
    float xy[2], d;
    const float p[3] = {1, 1, 0};
    ck_assert(ins_draw_camera_project(&cam, p, xy, &d));
    ck_assert_float_eq_tol(xy[0], 12 + 10 * 1 / 5.0f, 1e-4);
    ck_assert_float_eq_tol(xy[1], 10 - 10 * 1 / 5.0f, 1e-4);
    ck_assert_float_eq_tol(d, 5, 1e-5);
    const float behind[3] = {0, 0, 6};
    ck_assert(!ins_draw_camera_project(&cam, behind, xy, &d));
    /* A nearer copy of a triangle covers more pixels. */
    size_t n[2];
    for (int k = 0; k < 2; k++) {
        canvas c;
        canvas_init(&c);
        float z = k ? 2.0f : 0.0f;
        float pos[9] = {-1, -1, z, 1, -1, z, 0, 1, z};
        const uint32_t faces[3] = {0, 1, 2};
        ins_draw_mesh m = {.positions = pos, .faces = faces, .num_vertices = 3, .num_faces = 1};
        n[k] = ins_draw_mesh_render(&c.im, c.depth, &cam, &m, NULL);
        free(c.im.pixels);
    }
    ck_assert_uint_gt(n[1], 2 * n[0]);
}
END_TEST

START_TEST(test_frame_box_and_clipping)
{
    /* A framed box lands inside the image; a mesh far outside writes nothing. */
    ins_draw_camera cam;
    const float lo[3] = {-1, 0, -0.5f}, hi[3] = {1, 2, 0.5f}, from[3] = {0, 0, 1};
    ins_draw_camera_frame_box(&cam, lo, hi, from, W, H, 0);
    for (int k = 0; k < 8; k++) {
        float p[3] = {k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]}, xy[2], d;
        ck_assert(ins_draw_camera_project(&cam, p, xy, &d));
        ck_assert(xy[0] >= 0 && xy[0] <= W && xy[1] >= 0 && xy[1] <= H && d > 0);
    }
    canvas c;
    canvas_init(&c);
    ins_draw_camera front = front_camera();
    float pos[9] = {100, 100, 0, 140, 100, 0, 100, 140, 0};
    const uint32_t faces[3] = {0, 1, 2};
    ins_draw_mesh m = {.positions = pos, .faces = faces, .num_vertices = 3, .num_faces = 1};
    ck_assert_uint_eq(ins_draw_mesh_render(&c.im, c.depth, &front, &m, NULL), 0);
    /* Partly outside: only inside pixels are written (ASan checks the rest). */
    float big[9] = {-100, -100, 0, 100, -100, 0, 0, 100, 0};
    m.positions = big;
    ck_assert_uint_le(ins_draw_mesh_render(&c.im, c.depth, &front, &m, NULL), W * H);
    free(c.im.pixels);
}
END_TEST

START_TEST(test_srgb)
{
    ck_assert_int_eq(ins_draw_linear_to_srgb8(0), 0);
    ck_assert_int_eq(ins_draw_linear_to_srgb8(1), 255);
    ck_assert_int_eq(ins_draw_linear_to_srgb8(0.5f), 188);
    for (int v = 0; v < 256; v++)
        ck_assert_int_eq(ins_draw_linear_to_srgb8(ins_draw_srgb8_to_linear((uint8_t)v)), v);
}
END_TEST

static Suite *raster_suite(void)
{
    Suite *s = suite_create("draw_raster");
    TCase *tc = tcase_create("raster");
    tcase_add_test(tc, test_triangle_coverage);
    tcase_add_test(tc, test_zbuffer_keeps_nearer);
    tcase_add_test(tc, test_texture_lookup);
    tcase_add_test(tc, test_lambert_shading);
    tcase_add_test(tc, test_perspective);
    tcase_add_test(tc, test_frame_box_and_clipping);
    tcase_add_test(tc, test_srgb);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(raster_suite());
}
