/* 8-bit PNG images (io/png_image.c). */
#include "ins_io.h"
#include "ins_test.h"

#include <stdlib.h>
#include <string.h>

/* A W x H x C image with every byte value and no smooth structure (so a lossy or
 * converting path would show). */
static ins_io_image8 make_image(int w, int h, int c)
{
    ins_io_image8 img = {.pixels = malloc((size_t)w * h * c), .width = w, .height = h,
                         .num_channels = c};
    ck_assert_ptr_nonnull(img.pixels);
    uint32_t x = 12345;
    for (size_t i = 0; i < (size_t)w * h * c; i++) {
        x = x * 1664525u + 1013904223u;
        img.pixels[i] = (i % 7 == 0) ? (uint8_t)i : (uint8_t)(x >> 24);
    }
    return img;
}

static int has_chunk(const ins_io_buffer *b, const char *type)
{
    for (size_t i = 8; i + 8 <= b->size;) {
        uint32_t len = (uint32_t)b->data[i] << 24 | (uint32_t)b->data[i + 1] << 16 |
                       (uint32_t)b->data[i + 2] << 8 | b->data[i + 3];
        if (memcmp(b->data + i + 4, type, 4) == 0) {
            return 1;
        }
        i += 12 + (size_t)len;
    }
    return 0;
}

START_TEST(rgb_and_rgba_round_trip_exactly)
{
    char *dir = ins_test_temp_dir_make();
    for (int c = 3; c <= 4; c++) {
        ins_io_image8 img = make_image(37, 23, c);
        char *path = ins_test_path_join(dir, c == 3 ? "rgb.png" : "rgba.png");
        ck_assert_msg(ins_io_png_write(path, &img) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
        ins_io_image8 back;
        ck_assert_msg(ins_io_png_read(path, &back) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
        ck_assert_int_eq(back.width, 37);
        ck_assert_int_eq(back.height, 23);
        ck_assert_int_eq(back.num_channels, c);
        ck_assert_mem_eq(back.pixels, img.pixels, (size_t)37 * 23 * c);
        ins_io_image8_free(&back);
        ck_assert_ptr_null(back.pixels);
        ins_io_image8_free(&img);
        free(path);
    }
    ck_assert_int_eq(ins_test_count_entries(dir), 2); /* no temporary files left */
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(grey_reads_back_as_rgb_and_is_srgb_tagged)
{
    ins_io_image8 img = make_image(16, 9, 1);
    ins_io_buffer b;
    ck_assert_int_eq(ins_io_png_encode(&b, &img), INS_IO_STATUS_OK);
    ck_assert(has_chunk(&b, "sRGB"));
    ck_assert(has_chunk(&b, "IEND"));
    ins_io_image8 back;
    ck_assert_msg(ins_io_png_decode(b.data, b.size, &back) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    ck_assert_int_eq(back.num_channels, 3);
    for (int i = 0; i < 16 * 9; i++) {
        for (int k = 0; k < 3; k++) {
            ck_assert_int_eq(back.pixels[3 * i + k], img.pixels[i]);
        }
    }
    ins_io_image8_free(&back);
    ins_io_buffer_free(&b);
    ins_io_image8_free(&img);
}
END_TEST

START_TEST(bad_files_are_refused)
{
    char *dir = ins_test_temp_dir_make();
    ins_io_image8 img = make_image(64, 64, 3);
    ins_io_buffer b;
    ck_assert_int_eq(ins_io_png_encode(&b, &img), INS_IO_STATUS_OK);
    ins_io_image8 back;

    /* Truncated: header intact, image data cut. */
    char *cut = ins_test_path_join(dir, "cut.png");
    ins_test_write_file(cut, b.data, b.size / 2);
    ck_assert_int_eq(ins_io_png_read(cut, &back), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_null(back.pixels);
    ck_assert(strstr(ins_io_last_error(), "cut.png") != NULL);
    ck_assert(strchr(ins_io_last_error(), '\n') == NULL);

    /* Cut inside the header. */
    ck_assert_int_eq(ins_io_png_decode(b.data, 20, &back), INS_IO_STATUS_BAD_FILE);

    /* Wrong magic. */
    b.data[1] = 'Q';
    ck_assert_int_eq(ins_io_png_decode(b.data, b.size, &back), INS_IO_STATUS_BAD_FILE);
    ck_assert(strstr(ins_io_last_error(), "signature") != NULL);
    b.data[1] = 'P';

    /* Image data overwritten with junk (CRC and zlib errors). */
    memset(b.data + b.size / 2, 0x5a, b.size / 4);
    ck_assert_int_eq(ins_io_png_decode(b.data, b.size, &back), INS_IO_STATUS_BAD_FILE);

    ck_assert_int_eq(ins_io_png_decode(b.data, 0, &back), INS_IO_STATUS_BAD_FILE);
    ck_assert_int_eq(ins_io_png_read("/nonexistent/x.png", &back), INS_IO_STATUS_IO_ERROR);

    /* Writers refuse what PNG cannot hold, and leave nothing behind. */
    char *out = ins_test_path_join(dir, "out.png");
    ins_io_image8 two = img;
    two.num_channels = 2;
    ck_assert_int_eq(ins_io_png_write(out, &two), INS_IO_STATUS_BAD_INPUT);
    ins_io_image8 empty = {0};
    ck_assert_int_eq(ins_io_png_write(out, &empty), INS_IO_STATUS_BAD_INPUT);
    ck_assert_int_eq(ins_test_count_entries(dir), 1);

    ins_io_buffer_free(&b);
    ins_io_image8_free(&img);
    free(cut);
    free(out);
    ins_test_temp_dir_remove(dir);
}
END_TEST

static Suite *png_suite(void)
{
    Suite *s = suite_create("io_png");
    TCase *tc = tcase_create("png");
    tcase_add_test(tc, rgb_and_rgba_round_trip_exactly);
    tcase_add_test(tc, grey_reads_back_as_rgb_and_is_srgb_tagged);
    tcase_add_test(tc, bad_files_are_refused);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(png_suite());
}
