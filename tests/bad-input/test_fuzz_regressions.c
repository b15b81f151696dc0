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
/* Found by fuzz_mesh after the fix above: "element \xff\xff\xff\x0bface 8". OpenMesh split
 * the name at the vertical tab, took "face" for the count and looped the same way. */
START_TEST(ply_vertical_tab_in_element)
{
    ins_io_mesh m;
    ck_assert_int_eq(ins_io_mesh_read(input("ply_vertical_tab_in_element.ply"), &m), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "non-text byte 0xff"));
}
END_TEST

/* Found by fuzz_mesh (a 300 s run, 43 s in): an OBJ face line "f 3/2 1/5 6/3\r\0...\0/2 6/3".
 * The precheck saw the line end at the NUL; OpenMesh's OBJ reader read on, took "/2" for a
 * corner of vertex 0 (index -1) and set its texture coordinate out of bounds (an assertion
 * in OpenMesh's property array, a heap write without one). */
START_TEST(obj_nul_in_face_line)
{
    ins_io_mesh m;
    ck_assert_int_eq(ins_io_mesh_read(input("obj_nul_in_face_line.obj"), &m), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "control byte 0x00"));
}
END_TEST

START_TEST(exr_wide_window)
{
    static const char *const rgba[] = {"R", "G", "B", "A"};
    ins_io_image im;
    ck_assert_int_eq(ins_io_exr_read(input("exr_wide_window_rgba.exr"), rgba, 4, &im), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_null(im.pixels);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "cannot be stored in"));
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

/* Found by fuzz_mesh in two minutes: a 253-byte ASCII PLY whose "end_header" is followed by
 * NUL bytes, not a newline. The precheck read the line as a C string (so as end_header);
 * OpenMesh read the whole token, never found end_header, and looped at the end of the file
 * growing a string past 2 GB. */
START_TEST(ply_nul_after_end_header)
{
    ins_io_mesh m;
    ck_assert_int_eq(ins_io_mesh_read(input("ply_nul_after_end_header.ply"), &m), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "non-text byte 0x00"));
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
    tcase_add_test(tc, ply_nul_after_end_header);
    tcase_add_test(tc, ply_vertical_tab_in_element);
    tcase_add_test(tc, obj_nul_in_face_line);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
