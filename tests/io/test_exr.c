/* Float32 OpenEXR images (io/exr_image.c). */
#include "ins_io.h"
#include "ins_test.h"

#include <math.h>
#include <openexr.h>
#include <stdlib.h>
#include <string.h>

/* A W x H x C image whose values exercise every float class a lossy or
 * converting path would damage: fractions, negatives, -0, denormals, huge, inf. */
static float *make_pixels(int w, int h, int c)
{
    float *px = malloc(sizeof(float) * (size_t)(w * h * c));
    ck_assert_ptr_nonnull(px);
    static const float specials[] = {-0.0f, 1e-40f, 3.4e38f, -INFINITY, INFINITY, 1.0f / 3.0f};
    for (int i = 0; i < w * h * c; i++) {
        px[i] = (i % 17 == 0) ? specials[(i / 17) % 6] : sinf((float)i * 0.37f) * (float)(i % 101);
    }
    return px;
}

static char *write_image(char *dir, const char *name, ins_io_image *img,
                         const char *const *names)
{
    char *path = ins_test_path_join(dir, name);
    ck_assert_msg(ins_io_exr_write(path, img, names) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    return path;
}

START_TEST(rgb_round_trip_is_bit_exact)
{
    /* 37 x 23: neither side a multiple of the 16-row ZIP chunk. */
    const char *rgb[] = {"R", "G", "B"};
    ins_io_image img = {.pixels = make_pixels(37, 23, 3), .width = 37, .height = 23,
                        .num_channels = 3};
    char *dir = ins_test_temp_dir_make();
    char *path = write_image(dir, "img.exr", &img, rgb);
    ck_assert_int_eq(ins_test_count_entries(dir), 1);

    ins_io_image back;
    ck_assert_msg(ins_io_exr_read(path, rgb, 3, &back) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    ck_assert_int_eq(back.width, 37);
    ck_assert_int_eq(back.height, 23);
    ck_assert_int_eq(back.num_channels, 3);
    ck_assert_mem_eq(back.pixels, img.pixels, sizeof(float) * 37 * 23 * 3);
    ins_io_image_free(&back);
    ck_assert_ptr_null(back.pixels);
    free(img.pixels);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(channels_are_matched_by_name)
{
    /* OpenEXR stores channels sorted (A, B, G, R); the caller's order must survive. */
    const char *rgba[] = {"R", "G", "B", "A"};
    ins_io_image img = {.pixels = make_pixels(5, 4, 4), .width = 5, .height = 4,
                        .num_channels = 4};
    char *dir = ins_test_temp_dir_make();
    char *path = write_image(dir, "img.exr", &img, rgba);

    ins_io_image back;
    ck_assert_int_eq(ins_io_exr_read(path, rgba, 4, &back), INS_IO_STATUS_OK);
    ck_assert_mem_eq(back.pixels, img.pixels, sizeof(float) * 5 * 4 * 4);
    ins_io_image_free(&back);

    /* A subset, reordered: ask for A then R. */
    const char *ar[] = {"A", "R"};
    ck_assert_int_eq(ins_io_exr_read(path, ar, 2, &back), INS_IO_STATUS_OK);
    for (int i = 0; i < 5 * 4; i++) {
        ck_assert_mem_eq(&back.pixels[2 * i], &img.pixels[4 * i + 3], sizeof(float));
        ck_assert_mem_eq(&back.pixels[2 * i + 1], &img.pixels[4 * i + 0], sizeof(float));
    }
    ins_io_image_free(&back);
    free(img.pixels);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(file_is_zip_compressed_float)
{
    const char *xyz[] = {"X", "Y", "Z"};
    ins_io_image img = {.pixels = make_pixels(8, 3, 3), .width = 8, .height = 3,
                        .num_channels = 3};
    char *dir = ins_test_temp_dir_make();
    char *path = write_image(dir, "vat.exr", &img, xyz);

    exr_context_t ctx;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    ck_assert_int_eq(exr_start_read(&ctx, path, &init), EXR_ERR_SUCCESS);
    exr_compression_t comp;
    ck_assert_int_eq(exr_get_compression(ctx, 0, &comp), EXR_ERR_SUCCESS);
    ck_assert_int_eq(comp, EXR_COMPRESSION_ZIP);
    const exr_attr_chlist_t *ch;
    ck_assert_int_eq(exr_get_channels(ctx, 0, &ch), EXR_ERR_SUCCESS);
    ck_assert_int_eq(ch->num_channels, 3);
    for (int i = 0; i < 3; i++) {
        ck_assert_int_eq(ch->entries[i].pixel_type, EXR_PIXEL_FLOAT);
    }
    exr_finish(&ctx);
    free(img.pixels);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(missing_channel_is_bad_file)
{
    const char *rgb[] = {"R", "G", "B"};
    ins_io_image img = {.pixels = make_pixels(4, 4, 3), .width = 4, .height = 4,
                        .num_channels = 3};
    char *dir = ins_test_temp_dir_make();
    char *path = write_image(dir, "img.exr", &img, rgb);
    const char *want[] = {"R", "Q"};
    ins_io_image back;
    ck_assert_int_eq(ins_io_exr_read(path, want, 2, &back), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "\"Q\""));
    ck_assert_ptr_null(back.pixels);
    free(img.pixels);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(repeated_channel_name_is_bad_input)
{
    const char *names[] = {"R", "R"};
    float px[2] = {1, 2};
    ins_io_image img = {.pixels = px, .width = 1, .height = 1, .num_channels = 2};
    ck_assert_int_eq(ins_io_exr_write("unused.exr", &img, names), INS_IO_STATUS_BAD_INPUT);
}
END_TEST

START_TEST(corrupt_files_give_errors)
{
    const char *rgb[] = {"R", "G", "B"};
    char *dir = ins_test_temp_dir_make();
    ins_io_image back;

    char *junk = ins_test_path_join(dir, "junk.exr");
    ins_test_write_file(junk, "not an exr file at all", 22);
    ck_assert_int_eq(ins_io_exr_read(junk, rgb, 3, &back), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), junk));

    char *empty = ins_test_path_join(dir, "empty.exr");
    ins_test_write_file(empty, "", 0);
    ck_assert_int_eq(ins_io_exr_read(empty, rgb, 3, &back), INS_IO_STATUS_BAD_FILE);

    /* A real file cut short: header intact, pixel chunks missing. */
    ins_io_image img = {.pixels = make_pixels(64, 64, 3), .width = 64, .height = 64,
                        .num_channels = 3};
    char *path = write_image(dir, "img.exr", &img, rgb);
    ins_io_buffer b;
    ck_assert_int_eq(ins_io_file_read(&b, path), INS_IO_STATUS_OK);
    char *cut = ins_test_path_join(dir, "cut.exr");
    ins_test_write_file(cut, b.data, b.size / 2);
    ck_assert_int_eq(ins_io_exr_read(cut, rgb, 3, &back), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_null(back.pixels);

    /* The same file with its pixel data overwritten by junk. */
    memset(b.data + b.size / 2, 0x5a, b.size - b.size / 2);
    ins_test_write_file(cut, b.data, b.size);
    ck_assert_int_eq(ins_io_exr_read(cut, rgb, 3, &back), INS_IO_STATUS_BAD_FILE);

    ck_assert_int_eq(ins_io_exr_read("/nonexistent/x.exr", rgb, 3, &back),
                     INS_IO_STATUS_IO_ERROR);
    ins_io_buffer_free(&b);
    free(img.pixels);
    free(junk);
    free(empty);
    free(path);
    free(cut);
    ins_test_temp_dir_remove(dir);
}
END_TEST

static Suite *exr_suite(void)
{
    Suite *s = suite_create("io_exr");
    TCase *tc = tcase_create("exr");
    tcase_add_test(tc, rgb_round_trip_is_bit_exact);
    tcase_add_test(tc, channels_are_matched_by_name);
    tcase_add_test(tc, file_is_zip_compressed_float);
    tcase_add_test(tc, missing_channel_is_bad_file);
    tcase_add_test(tc, repeated_channel_name_is_bad_input);
    tcase_add_test(tc, corrupt_files_give_errors);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(exr_suite());
}
