/* JPEG textures (io/jpeg_image.c): decode what the encoder wrote, refuse damaged files, and
 * the glTF character reader's own image loader (PNG and JPEG through io, not stb_image). */
#include "ins_io.h"
#include "ins_test.h"

#include <stdlib.h>
#include <string.h>

/* A smooth W x H x C image (JPEG's 8x8 blocks keep it within a few levels). */
static ins_io_image8 smooth_image(int w, int h, int c)
{
    ins_io_image8 img = {.pixels = malloc((size_t)w * h * c), .width = w, .height = h,
                         .num_channels = c};
    ck_assert_ptr_nonnull(img.pixels);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            for (int k = 0; k < c; k++)
                img.pixels[((size_t)y * w + x) * c + k] = (uint8_t)(40 + 160 * (k == 0 ? x : k == 1 ? y : x + y) / (w + h));
    return img;
}

static int max_difference(const ins_io_image8 *a, const ins_io_image8 *b_rgb)
{
    int worst = 0;
    for (size_t p = 0; p < (size_t)a->width * a->height; p++)
        for (int k = 0; k < 3; k++) {
            int va = a->pixels[p * a->num_channels + (a->num_channels == 1 ? 0 : k)];
            int d = abs(va - b_rgb->pixels[p * 3 + k]);
            if (d > worst) worst = d;
        }
    return worst;
}

START_TEST(rgb_and_grey_decode_to_rgb)
{
    for (int c = 1; c <= 3; c += 2) {
        ins_io_image8 img = smooth_image(37, 23, c), back;
        ins_io_buffer jpg;
        ck_assert_int_eq(ins_io_jpeg_encode(&jpg, &img, 95), INS_IO_STATUS_OK);
        ck_assert_uint_gt(jpg.size, 100);
        ck_assert_int_eq(ins_io_jpeg_decode(jpg.data, jpg.size, &back), INS_IO_STATUS_OK);
        ck_assert_int_eq(back.width, 37);
        ck_assert_int_eq(back.height, 23);
        ck_assert_int_eq(back.num_channels, 3);
        int d = max_difference(&img, &back);
        ck_assert_msg(d <= 8, "%d channels: decoded pixels differ by up to %d", c, d);
        ins_io_image8_free(&back);
        ins_io_buffer_free(&jpg);
        free(img.pixels);
    }
}
END_TEST

START_TEST(damaged_files_are_refused)
{
    ins_io_image8 img = smooth_image(64, 48, 3), back;
    ins_io_buffer jpg;
    ck_assert_int_eq(ins_io_jpeg_encode(&jpg, &img, 90), INS_IO_STATUS_OK);
    /* truncated: libjpeg would fill the missing rows grey */
    ck_assert_int_eq(ins_io_jpeg_decode(jpg.data, jpg.size / 2, &back), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_null(back.pixels);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "JPEG"));
    /* not a JPEG at all */
    static const uint8_t text[] = "plain text, no SOI";
    ck_assert_int_eq(ins_io_jpeg_decode(text, sizeof text, &back), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "not a JPEG"));
    /* a frame header claiming 65000 x 65000 pixels: refused before any allocation */
    uint8_t *huge = malloc(jpg.size);
    memcpy(huge, jpg.data, jpg.size);
    int patched = 0;
    for (size_t i = 2; i + 9 < jpg.size; i++)
        if (huge[i] == 0xff && huge[i + 1] == 0xc0) { /* SOF0: length, precision, height, width */
            huge[i + 5] = 0xfd, huge[i + 6] = 0xe8, huge[i + 7] = 0xfd, huge[i + 8] = 0xe8;
            patched = 1;
            break;
        }
    ck_assert(patched);
    ck_assert_int_eq(ins_io_jpeg_decode(huge, jpg.size, &back), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "out of range"));
    /* corrupt entropy-coded data in the middle: an error or a decode, never a crash */
    memcpy(huge, jpg.data, jpg.size);
    for (size_t i = jpg.size / 2; i < jpg.size / 2 + 16; i++) huge[i] = 0xff;
    if (ins_io_jpeg_decode(huge, jpg.size, &back) == INS_IO_STATUS_OK) ins_io_image8_free(&back);
    free(huge);
    ins_io_buffer_free(&jpg);
    free(img.pixels);
    ins_io_buffer empty = {0};
    ck_assert_int_eq(ins_io_jpeg_encode(&empty, &(ins_io_image8){0}, 90), INS_IO_STATUS_BAD_INPUT);
}
END_TEST

/* CesiumMan's texture is a JPEG: the character reader decodes it through io. */
START_TEST(gltf_character_texture_through_io)
{
    const char *glb = ins_test_data_path("CesiumMan.glb");
    if (!glb) return;
    ins_io_gltf_options opt = {0};
    ins_io_gltf_character c;
    ck_assert_msg(ins_io_gltf_character_read(glb, &opt, &c) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_int_eq(c.texture.width, 1024);
    ck_assert_int_eq(c.texture.height, 1024);
    /* its bytes, decoded here directly, give the same pixels */
    ins_io_glb_mesh_data g;
    ck_assert_int_eq(ins_io_glb_mesh_read(glb, &g), INS_IO_STATUS_OK);
    ck_assert_str_eq(g.texture_mime, "image/jpeg");
    ins_io_image8 direct;
    ck_assert_int_eq(ins_io_jpeg_decode(g.texture, g.texture_size, &direct), INS_IO_STATUS_OK);
    for (size_t p = 0; p < 1024 * 1024; p++)
        ck_assert(memcmp(c.texture.pixels + 4 * p, direct.pixels + 3 * p, 3) == 0 && c.texture.pixels[4 * p + 3] == 255);
    ins_io_image8_free(&direct);
    ins_io_glb_mesh_data_free(&g);
    ins_io_gltf_character_free(&c);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("io: JPEG");
    TCase *tc = tcase_create("decode");
    tcase_add_test(tc, rgb_and_grey_decode_to_rgb);
    tcase_add_test(tc, damaged_files_are_refused);
    tcase_add_test(tc, gltf_character_texture_through_io);
    suite_add_tcase(s, tc);
    return ins_test_run_suite(s);
}
