/* Atomic file writes: bytes go to PATH.tmp.XXXXXX beside PATH, then fsync and rename.
 *
 * rename() within one directory replaces PATH in one step, so a reader sees either
 * the old file or the complete new one, never half of it, even if we crash mid-write.
 * The temporary file must be in the same directory: rename() cannot cross file systems.
 */
#include "ins_io_impl.h"

#include <errno.h>
#include <fcntl.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

enum { TEMP_TRIES = 100 };

/* A few random-looking letters for the temporary name. Uniqueness is guaranteed by
 * O_EXCL below, not by these; they only make collisions rare. */
static void fill_suffix(char *out, size_t n)
{
    static const char letters[] = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
    static atomic_uint_fast64_t counter;
    struct timespec now;
    clock_gettime(CLOCK_REALTIME, &now);
    uint64_t x = (uint64_t)now.tv_nsec ^ ((uint64_t)now.tv_sec << 30) ^
                 ((uint64_t)getpid() << 16) ^ atomic_fetch_add(&counter, 1) * 0x9e3779b97f4a7c15u;
    for (size_t i = 0; i < n; i++) {
        /* splitmix64 step */
        x += 0x9e3779b97f4a7c15u;
        uint64_t z = x;
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
        z ^= z >> 31;
        out[i] = letters[z % (sizeof letters - 1)];
    }
}

ins_io_status ins_io_atomic_open(ins_io_atomic_file *file, const char *path)
{
    INS_IO_ASSERT(file && path);
    memset(file, 0, sizeof *file);
    if (path[0] == '\0') {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "empty output path");
    }
    size_t len = strlen(path);
    char *final_path = malloc(len + 1);
    char *temp_path = malloc(len + sizeof ".tmp.XXXXXX");
    if (!final_path || !temp_path) {
        free(final_path);
        free(temp_path);
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", path);
    }
    memcpy(final_path, path, len + 1);

    /* open(O_EXCL) rather than mkstemp(): mkstemp makes mode 0600 files, while this
     * lets the umask decide, as fopen() would. */
    int fd = -1;
    int err = 0;
    for (int i = 0; i < TEMP_TRIES && fd < 0; i++) {
        memcpy(temp_path, path, len);
        memcpy(temp_path + len, ".tmp.", 5);
        fill_suffix(temp_path + len + 5, 6);
        temp_path[len + 11] = '\0';
        fd = open(temp_path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        err = errno;
        if (fd < 0 && err != EEXIST) {
            break;
        }
    }
    if (fd < 0) {
        free(final_path);
        free(temp_path);
        return ins_io_fail(INS_IO_STATUS_IO_ERROR, "%s: cannot create a temporary file beside it: %s",
                           path, strerror(err));
    }
    FILE *stream = fdopen(fd, "wb");
    if (!stream) {
        err = errno;
        close(fd);
        unlink(temp_path);
        free(final_path);
        free(temp_path);
        return ins_io_fail(INS_IO_STATUS_IO_ERROR, "%s: %s", path, strerror(err));
    }
    file->stream = stream;
    file->path = final_path;
    file->temp_path = temp_path;
    return INS_IO_STATUS_OK;
}

static void release(ins_io_atomic_file *file)
{
    free(file->path);
    free(file->temp_path);
    memset(file, 0, sizeof *file);
}

/* Makes the rename itself durable. Best effort: some file systems refuse to fsync
 * a directory, and the data is already safe in the file. */
static void sync_parent_dir(const char *path)
{
    const char *slash = strrchr(path, '/');
    char *dir = slash ? strndup(path, slash == path ? 1 : (size_t)(slash - path)) : strdup(".");
    if (!dir) {
        return;
    }
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd >= 0) {
        (void)fsync(fd);
        close(fd);
    }
    free(dir);
}

ins_io_status ins_io_atomic_commit(ins_io_atomic_file *file)
{
    INS_IO_ASSERT(file && file->stream);
    const char *step = NULL;
    int err = 0;
    /* ferror() catches a write that failed earlier even if the caller missed it. */
    if (ferror(file->stream)) {
        step = "write";
        err = EIO;
    } else if (fflush(file->stream) != 0) {
        step = "write";
        err = errno;
    } else if (fsync(fileno(file->stream)) != 0) {
        step = "fsync";
        err = errno;
    }
    if (fclose(file->stream) != 0 && !step) {
        step = "close";
        err = errno;
    }
    file->stream = NULL;
    if (!step && rename(file->temp_path, file->path) != 0) {
        step = "rename";
        err = errno;
    }
    if (step) {
        unlink(file->temp_path);
        ins_io_status status = ins_io_fail(INS_IO_STATUS_IO_ERROR, "%s: %s failed: %s", file->path,
                                           step, strerror(err));
        release(file);
        return status;
    }
    sync_parent_dir(file->path);
    release(file);
    return INS_IO_STATUS_OK;
}

void ins_io_atomic_abort(ins_io_atomic_file *file)
{
    INS_IO_ASSERT(file);
    if (file->stream) {
        fclose(file->stream);
    }
    if (file->temp_path) {
        unlink(file->temp_path);
    }
    release(file);
}

ins_io_status ins_io_atomic_write(const char *path, const void *data, size_t size)
{
    INS_IO_ASSERT(path && (data || size == 0));
    ins_io_atomic_file file;
    ins_io_status status = ins_io_atomic_open(&file, path);
    if (status != INS_IO_STATUS_OK) {
        return status;
    }
    if (size > 0 && fwrite(data, 1, size, file.stream) != size) {
        int err = errno;
        ins_io_atomic_abort(&file);
        return ins_io_fail(INS_IO_STATUS_IO_ERROR, "%s: write failed: %s", path, strerror(err));
    }
    return ins_io_atomic_commit(&file);
}
