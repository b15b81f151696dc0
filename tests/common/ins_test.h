/* Small helpers shared by the Check test suites. */
#ifndef INS_TEST_H
#define INS_TEST_H

#include <check.h>

/* Path of `name` in the shared test data directory ($INS_SHARED_DATA), or NULL when
 * that variable is unset or the file is not readable; then it prints a line saying
 * the test is skipped and why. The string lives until the next call. Use:
 *     const char *glb = ins_test_data_path("CesiumMan.glb");
 *     if (!glb) return;  // skipped: data absent (a fresh clone has none)  */
const char *ins_test_data_path(const char *name);

/* Prints "SKIP: why" and marks the suite so that ins_test_run_suite reports a skip (exit
 * 77, ctest's SKIP_RETURN_CODE) rather than a pass when every case that ran passed: a case
 * that could not check what it is for has not passed. Works with Check's forked cases. */
void ins_test_skip(const char *why);

/* Makes a new empty directory under $TMPDIR (or /tmp) and returns its path, which
 * ins_test_temp_dir_remove() deletes with everything in it and frees. Fails the
 * current test if the directory cannot be made. */
char *ins_test_temp_dir_make(void);
void ins_test_temp_dir_remove(char *dir);

/* "dir/name" in a malloc'd string (the caller frees). */
char *ins_test_path_join(const char *dir, const char *name);

/* Writes `size` bytes to `path` (plain, not atomic); fails the test on error. */
void ins_test_write_file(const char *path, const void *data, size_t size);

/* Number of entries in `dir`, not counting "." and "..". */
int ins_test_count_entries(const char *dir);

/* Largest deviation of bones [J,3,4] from rigid: |R^T R - I| and |det R - 1| (fails the
 * test on a non-finite entry). */
double ins_test_rigidity_error(const float *bones, int num_joints);

/* 1 when INS_TEST_LIGHT is set (scripts/valgrind.py sets it): a suite that repeats one check
 * many times runs fewer repetitions of the same code under valgrind, and a training test
 * then checks only that its loss falls, not by how much (the full runs check that). */
int ins_test_light(void);

/* `full`, or `light` under ins_test_light(). */
int ins_test_repeats(int full, int light);

/* Runs `suite` and returns the process exit status: 0 when every case passed, 77 when
 * none failed but one was skipped (ins_test_skip), 1 when one failed. */
int ins_test_run_suite(Suite *suite);

#endif /* INS_TEST_H */
