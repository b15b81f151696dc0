/* The harnesses' temporary files (fuzz_common.h). */
#include "fuzz_common.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <errno.h>
#include <sys/stat.h>
#include <unistd.h>

static char dir[512];

static void remove_dir(void)
{
    char cmd[600];
    /* Only our own mkdtemp directory; its name has no shell metacharacters. */
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0) fprintf(stderr, "fuzz: could not remove %s\n", dir);
}

const char *fuzz_dir(void)
{
    if (dir[0]) return dir;
    const char *tmp = getenv("TMPDIR");
    snprintf(dir, sizeof dir, "%s/ins-fuzz.XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(dir)) {
        perror("fuzz: mkdtemp");
        abort();
    }
    atexit(remove_dir);
    return dir;
}

const char *fuzz_write_file(const char *name, const uint8_t *data, size_t size)
{
    static char path[8][600];
    static char names[8][64];
    int slot = 0;
    while (slot < 7 && names[slot][0] && strcmp(names[slot], name)) slot++;
    snprintf(names[slot], sizeof names[slot], "%s", name);
    snprintf(path[slot], sizeof path[slot], "%s/%s", fuzz_dir(), name);
    /* A name may hold one folder level (frames/000000.ply): make the folder. */
    const char *slash = strrchr(name, '/');
    if (slash) {
        char sub[600];
        snprintf(sub, sizeof sub, "%s/%.*s", fuzz_dir(), (int)(slash - name), name);
        if (mkdir(sub, 0700) != 0 && errno != EEXIST) {
            perror("fuzz: mkdir");
            abort();
        }
    }
    FILE *f = fopen(path[slot], "wb");
    if (!f || (size && fwrite(data, 1, size, f) != size) || fclose(f) != 0) {
        perror("fuzz: writing the input file");
        abort();
    }
    return path[slot];
}

void fuzz_split(const uint8_t *data, size_t size, const uint8_t **p0, size_t *n0,
                const uint8_t **p1, size_t *n1)
{
    const size_t k = sizeof FUZZ_SEPARATOR - 1;
    *p0 = data;
    *n0 = size;
    *p1 = data + size;
    *n1 = 0;
    for (size_t i = 0; size >= k && i + k <= size; i++)
        if (!memcmp(data + i, FUZZ_SEPARATOR, k)) {
            *n0 = i;
            *p1 = data + i + k;
            *n1 = size - i - k;
            return;
        }
}
