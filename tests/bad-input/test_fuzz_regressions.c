/* Inputs the fuzzers (fuzz/) found, read by the reader that failed on them: each must now be
 * refused with INS_IO_STATUS_BAD_FILE and a message, quickly and without a huge allocation.
 * The files are the fuzzers' own outputs (mutations of seeds fuzz/make_corpus wrote), with
 * the harness's selector byte removed. */
#include <check.h>
#include <string.h>
#include <sys/resource.h>

#include "ins_io.h"

static char *input(const char *name)
{
    static char path[4096];
    snprintf(path, sizeof path, "%s/fuzz/%s", INS_BAD_INPUT_DIR, name);
    return path;
}

/* Found by fuzz_exr in its first minute: a 457-byte file whose data window claims
 * 16 million rows; the reader called calloc for 4.8 GB, then decoded for seconds. */
START_TEST(exr_huge_window)
{
    static const char *const xyz[] = {"X", "Y", "Z"};
    ins_io_image im;
    ck_assert_int_eq(ins_io_exr_read(input("exr_huge_window_xyz.exr"), xyz, 3, &im), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_null(im.pixels);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "exr_huge_window_xyz.exr"));
}
END_TEST

/* Found by fuzz_exr (a 120 s run): 353 bytes whose data window is millions of pixels wide
 * over few rows, within the pixel limit and the chunk-table check; the reader called calloc
 * for gigabytes before finding the chunks empty. */
START_TEST(exr_wide_window)
{
    static const char *const rgba[] = {"R", "G", "B", "A"};
    ins_io_image im;
    ck_assert_int_eq(ins_io_exr_read(input("exr_wide_window_rgba.exr"), rgba, 4, &im), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_null(im.pixels);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "cannot be stored in"));
}
END_TEST

/* Found by fuzz_gltf (a 30 s run): an image whose bufferView runs past its buffer. tinygltf
 * hands the image loader byteLength bytes from byteOffset unchecked, and both readers read
 * them past the end of the buffer (a heap read out of bounds). */
START_TEST(glb_image_view_past_buffer)
{
    const char *path = input("glb_image_view_past_buffer.glb");
    ins_io_gltf_character c;
    ck_assert_int_eq(ins_io_gltf_character_read(path, &(ins_io_gltf_options){0}, &c), INS_IO_STATUS_BAD_FILE);
    ck_assert_msg(strstr(ins_io_last_error(), "runs past its buffer"), "%s", ins_io_last_error());
    ins_io_glb_mesh_data g;
    ck_assert_int_eq(ins_io_glb_mesh_read(path, &g), INS_IO_STATUS_BAD_FILE);
    ck_assert_msg(strstr(ins_io_last_error(), "runs past its buffer"), "%s", ins_io_last_error());
}
END_TEST

/* Not a fuzzer's find (libpng checks the header's CRC, which mutations rarely keep): a valid
 * 1 x 1 PNG whose header claims 10^6 x 10^6 pixels (make_bad_inputs.png_bytes). The decoder
 * asked calloc for 3 TB. */
START_TEST(png_huge_claim)
{
    ins_io_image8 im;
    ck_assert_int_eq(ins_io_png_read(input("png_huge_claim.png"), &im), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_null(im.pixels);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "1000000 x 1000000"));
}
END_TEST

/* Found by fuzz_mesh; each passed the precheck and broke OpenMesh's reader. */
static const struct {
    const char *file, *message;
} mesh_inputs[] = {
    /* 253 bytes: "end_header" followed by NULs, not a newline. The precheck read the line as
     * a C string (so as end_header); OpenMesh read the whole token, never found the end of
     * the header, and looped at the end of the file growing a string past 2 GB. */
    {"ply_nul_after_end_header.ply", "non-text byte 0x00"},
    /* "element \xff\xff\xff\x0bface 8": OpenMesh split the name at the vertical tab, took
     * "face" for the count and looped the same way. */
    {"ply_vertical_tab_in_element.ply", "non-text byte 0xff"},
    /* A face line "f 3/2 1/5 6/3\r\0...\0/2 6/3": the precheck saw the line end at the NUL;
     * OpenMesh read on, took "/2" for a corner of vertex 0 (index -1) and set its texture
     * coordinate out of bounds (an assertion in OpenMesh, a heap write without one). */
    {"obj_nul_in_face_line.obj", "control byte 0x00"},
    /* An ASCII face line "666...63 0 2 1" (a 66-digit list count): OpenMesh pushed that many
     * vertex indices, to 2 GB. The precheck only bounded an ASCII body's size. */
    {"ply_ascii_huge_list_count.ply", "body line 5 does not match"},
};

START_TEST(mesh_header_and_line_bytes)
{
    ins_io_mesh m;
    const char *file = mesh_inputs[_i].file;
    ck_assert_msg(ins_io_mesh_read(input(file), &m) == INS_IO_STATUS_BAD_FILE, "%s was accepted", file);
    ck_assert_msg(strstr(ins_io_last_error(), mesh_inputs[_i].message), "%s: %s", file, ins_io_last_error());
}
END_TEST

int main(void)
{
    /* 1 GB of address space is plenty for these files: a reader that asks for more fails. */
    struct rlimit lim = {1ul << 30, 1ul << 30};
#if !defined(__SANITIZE_ADDRESS__)
    setrlimit(RLIMIT_AS, &lim);
#else
    (void)lim;
#endif
    Suite *s = suite_create("fuzz_regressions");
    TCase *tc = tcase_create("readers");
    tcase_add_test(tc, exr_huge_window);
    tcase_add_test(tc, exr_wide_window);
    tcase_add_test(tc, png_huge_claim);
    tcase_add_test(tc, glb_image_view_past_buffer);
    tcase_add_loop_test(tc, mesh_header_and_line_bytes, 0, sizeof mesh_inputs / sizeof mesh_inputs[0]);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
