/* Small helpers shared by the Check test suites. */
#include "ins_test.h"

#include <dirent.h>
#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define SKIP_MARK_ENV "INS_TEST_SKIP_MARK"

void ins_test_skip(const char *why)
{
    printf("SKIP: %s\n", why);
    fflush(stdout);
    /* a forked case cannot tell its parent through memory: a file the parent named */
    const char *mark = getenv(SKIP_MARK_ENV);
    FILE *f = mark && mark[0] ? fopen(mark, "w") : NULL;
    if (f) fclose(f);
}

const char *ins_test_data_path(const char *name)
{
    static char path[4096];
    char why[4200];
    const char *dir = getenv("INS_SHARED_DATA");
    if (!dir || !dir[0]) {
        snprintf(why, sizeof why, "%s: INS_SHARED_DATA is not set", name);
        ins_test_skip(why);
        return NULL;
    }
    snprintf(path, sizeof path, "%s/%s", dir, name);
    if (access(path, R_OK) != 0) {
        snprintf(why, sizeof why, "%s not found (shared data is absent from a fresh clone)", path);
        ins_test_skip(why);
        return NULL;
    }
    return path;
}

int ins_test_light(void)
{
    const char *v = getenv("INS_TEST_LIGHT");
    return v && v[0] && strcmp(v, "0") != 0;
}

int ins_test_repeats(int full, int light) { return ins_test_light() ? light : full; }

char *ins_test_path_join(const char *dir, const char *name)
{
    size_t n = strlen(dir) + strlen(name) + 2;
    char *path = malloc(n);
    ck_assert_ptr_nonnull(path);
    snprintf(path, n, "%s/%s", dir, name);
    return path;
}

char *ins_test_temp_dir_make(void)
{
    const char *tmp = getenv("TMPDIR");
    char *dir = ins_test_path_join(tmp && tmp[0] ? tmp : "/tmp", "ins-test-XXXXXX");
    ck_assert_msg(mkdtemp(dir) != NULL, "cannot make a temporary directory %s", dir);
    return dir;
}

static int remove_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st;
    (void)flag;
    (void)ftw;
    return remove(path);
}

void ins_test_temp_dir_remove(char *dir)
{
    if (!dir) {
        return;
    }
    /* Depth first, not following links: children before their directory. */
    nftw(dir, remove_entry, 16, FTW_DEPTH | FTW_PHYS);
    free(dir);
}

void ins_test_write_file(const char *path, const void *data, size_t size)
{
    FILE *f = fopen(path, "wb");
    ck_assert_msg(f != NULL, "cannot create %s", path);
    ck_assert_uint_eq(fwrite(data, 1, size, f), size);
    ck_assert_int_eq(fclose(f), 0);
}

int ins_test_count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    ck_assert_msg(d != NULL, "cannot list %s", dir);
    int n = 0;
    for (struct dirent *e; (e = readdir(d)) != NULL;) {
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0) {
            n++;
        }
    }
    closedir(d);
    return n;
}

int ins_test_run_suite(Suite *suite)
{
    const char *tmp = getenv("TMPDIR");
    char mark[4200];
    snprintf(mark, sizeof mark, "%s/ins-test-skip-%ld", tmp && tmp[0] ? tmp : "/tmp", (long)getpid());
    remove(mark);
    setenv(SKIP_MARK_ENV, mark, 1);
    SRunner *runner = srunner_create(suite);
    srunner_run_all(runner, CK_NORMAL);
    int failed = srunner_ntests_failed(runner);
    srunner_free(runner);
    int skipped = access(mark, F_OK) == 0;
    remove(mark);
    if (failed) return EXIT_FAILURE;
    if (skipped) printf("some cases were skipped (SKIP lines above): reported as a skip, not a pass\n");
    return skipped ? 77 : EXIT_SUCCESS;
}

/* Largest deviation of the bones' linear parts from a rotation: |R^T R - I| and
 * |det R - 1|; fails the test on a non-finite entry. */
double ins_test_rigidity_error(const float *bones, int num_joints)
{
    double worst = 0.0;
    for (int j = 0; j < num_joints; j++) {
        const float *b = bones + 12 * j;
        for (int i = 0; i < 12; i++) {
            ck_assert_msg(isfinite(b[i]), "bone %d entry %d is not finite", j, i);
        }
        for (int r = 0; r < 3; r++) {
            for (int c = 0; c < 3; c++) {
                double dot = 0.0;
                for (int k = 0; k < 3; k++) {
                    dot += (double)b[4 * k + r] * b[4 * k + c];
                }
                worst = fmax(worst, fabs(dot - (r == c ? 1.0 : 0.0)));
            }
        }
        double det = b[0] * ((double)b[5] * b[10] - (double)b[6] * b[9]) -
                     b[1] * ((double)b[4] * b[10] - (double)b[6] * b[8]) +
                     b[2] * ((double)b[4] * b[9] - (double)b[5] * b[8]);
        worst = fmax(worst, fabs(det - 1.0));
    }
    return worst;
}
