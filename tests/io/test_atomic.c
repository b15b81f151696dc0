/* Atomic writes (io/atomic_file.c) and whole-file reads (io/read_file.c). */
#include "ins_io.h"
#include "ins_test.h"

#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* The file's contents as a NUL-terminated string (the caller frees). */
static char *slurp(const char *path)
{
    ins_io_buffer b;
    ck_assert_int_eq(ins_io_file_read(&b, path), INS_IO_STATUS_OK);
    char *s = malloc(b.size + 1);
    ck_assert_ptr_nonnull(s);
    memcpy(s, b.data, b.size);
    s[b.size] = '\0';
    ins_io_buffer_free(&b);
    return s;
}

START_TEST(commit_replaces_file_and_leaves_no_temp)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "out.txt");
    ins_test_write_file(path, "old", 3);

    ins_io_atomic_file f;
    ck_assert_int_eq(ins_io_atomic_open(&f, path), INS_IO_STATUS_OK);
    ck_assert_ptr_nonnull(strstr(f.temp_path, "out.txt.tmp."));
    fputs("new contents", f.stream);
    ck_assert_int_eq(ins_io_atomic_commit(&f), INS_IO_STATUS_OK);
    ck_assert_ptr_null(f.stream); /* released */

    char *text = slurp(path);
    ck_assert_str_eq(text, "new contents");
    ck_assert_int_eq(ins_test_count_entries(dir), 1);
    free(text);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(abort_leaves_existing_file_unchanged)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "out.txt");
    ins_test_write_file(path, "old", 3);

    ins_io_atomic_file f;
    ck_assert_int_eq(ins_io_atomic_open(&f, path), INS_IO_STATUS_OK);
    fputs("half written", f.stream);
    ins_io_atomic_abort(&f);

    char *text = slurp(path);
    ck_assert_str_eq(text, "old");
    ck_assert_int_eq(ins_test_count_entries(dir), 1);
    ins_io_atomic_abort(&f); /* a second abort, on the zeroed struct, is a no-op */
    free(text);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(new_file_gets_umask_permissions)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "new.bin");
    mode_t old = umask(022);
    ck_assert_int_eq(ins_io_atomic_write(path, "abc", 3), INS_IO_STATUS_OK);
    umask(old);
    struct stat st;
    ck_assert_int_eq(stat(path, &st), 0);
    ck_assert_int_eq(st.st_mode & 0777, 0644); /* as fopen would, not mkstemp's 0600 */
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(open_in_missing_directory_fails_with_path)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "no/such/dir/out.txt");
    ins_io_atomic_file f;
    ck_assert_int_eq(ins_io_atomic_open(&f, path), INS_IO_STATUS_IO_ERROR);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), path));
    ck_assert_ptr_null(f.stream);
    ins_io_atomic_abort(&f); /* harmless on the zeroed struct */
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(failed_rename_removes_temp_file)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "taken");
    ck_assert_int_eq(mkdir(path, 0755), 0); /* a file cannot be renamed over a directory */

    ins_io_atomic_file f;
    ck_assert_int_eq(ins_io_atomic_open(&f, path), INS_IO_STATUS_OK);
    fputs("data", f.stream);
    ck_assert_int_eq(ins_io_atomic_commit(&f), INS_IO_STATUS_IO_ERROR);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "rename"));
    ck_assert_int_eq(ins_test_count_entries(dir), 1); /* only the directory */
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(large_file_round_trips)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "big.bin");
    size_t n = 300000; /* several times the reader's first allocation */
    unsigned char *data = malloc(n);
    ck_assert_ptr_nonnull(data);
    for (size_t i = 0; i < n; i++) {
        data[i] = (unsigned char)(i * 7 + i / 256);
    }
    ck_assert_int_eq(ins_io_atomic_write(path, data, n), INS_IO_STATUS_OK);
    ins_io_buffer b;
    ck_assert_int_eq(ins_io_file_read(&b, path), INS_IO_STATUS_OK);
    ck_assert_uint_eq(b.size, n);
    ck_assert_mem_eq(b.data, data, n);
    ins_io_buffer_free(&b);
    ck_assert_ptr_null(b.data);
    free(data);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(reading_missing_file_fails_with_path)
{
    ins_io_buffer b;
    ck_assert_int_eq(ins_io_file_read(&b, "/nonexistent/ins/file"), INS_IO_STATUS_IO_ERROR);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "/nonexistent/ins/file"));
    ck_assert_ptr_null(b.data);
}
END_TEST

static Suite *atomic_suite(void)
{
    Suite *s = suite_create("io_atomic");
    TCase *tc = tcase_create("atomic");
    tcase_add_test(tc, commit_replaces_file_and_leaves_no_temp);
    tcase_add_test(tc, abort_leaves_existing_file_unchanged);
    tcase_add_test(tc, new_file_gets_umask_permissions);
    tcase_add_test(tc, open_in_missing_directory_fails_with_path);
    tcase_add_test(tc, failed_rename_removes_temp_file);
    tcase_add_test(tc, large_file_round_trips);
    tcase_add_test(tc, reading_missing_file_fails_with_path);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(atomic_suite());
}
