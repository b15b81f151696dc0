/* Output folders built beside their path and renamed into place. */
#define _DEFAULT_SOURCE /* mkdtemp, DT_DIR */
#include "ins_baseline.h"

#include <assert.h>
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* Removes dir with the files and folders in it (symbolic links are unlinked, never
 * followed): an output may have folders (ins compare's player/ and three/). */
static void remove_dir(const char *dir)
{
    DIR *d = opendir(dir);
    if (d) {
        struct dirent *e;
        char p[4096];
        struct stat st;
        while ((e = readdir(d)))
            if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
                snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
                if (lstat(p, &st) == 0 && S_ISDIR(st.st_mode))
                    remove_dir(p);
                else
                    unlink(p);
            }
        closedir(d);
    }
    rmdir(dir);
}

/* 1 when dir holds only regular files named with an allowed prefix, or folders so named
 * that hold only files and folders (any name: the empty prefix), at any depth. */
static int only_allowed(const char *dir, const char *const *allowed, int n)
{
    DIR *d = opendir(dir);
    if (!d)
        return 0;
    struct dirent *e;
    int ok = 1;
    while (ok && (e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
            continue;
        int match = 0;
        for (int i = 0; i < n && !match; i++)
            match = strncmp(e->d_name, allowed[i], strlen(allowed[i])) == 0;
        char p[4096];
        struct stat st;
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        static const char *const any[] = {""};
        ok = match && lstat(p, &st) == 0 && (S_ISREG(st.st_mode) || (S_ISDIR(st.st_mode) && only_allowed(p, any, 1)));
    }
    closedir(d);
    return ok;
}

ins_status ins_baseline_folder_begin(ins_baseline_folder *f, const char *path,
                                     const char *const *allowed, int n_allowed)
{
    assert(f && path && (allowed || n_allowed == 0));
    memset(f, 0, sizeof *f);
    struct stat st;
    if (lstat(path, &st) == 0 && (!S_ISDIR(st.st_mode) || !only_allowed(path, allowed, n_allowed)))
        return ins_fail(INS_ERR_INVALID, "%s exists and is not an earlier output of this command: "
                        "choose another --out", path);
    size_t n = strlen(path);
    while (n > 1 && path[n - 1] == '/')
        n--;
    f->path = malloc(n + 1);
    f->temp_path = malloc(n + 16);
    if (!f->path || !f->temp_path) {
        ins_baseline_folder_abort(f);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    memcpy(f->path, path, n);
    f->path[n] = '\0';
    snprintf(f->temp_path, n + 16, "%s.tmp-XXXXXX", f->path);
    if (!mkdtemp(f->temp_path)) {
        int e = errno;
        free(f->temp_path);
        f->temp_path = NULL;
        ins_baseline_folder_abort(f);
        return ins_fail(INS_ERR_IO, "cannot create a folder beside %s: %s", path, strerror(e));
    }
    { /* mkdtemp makes it 0700; give it the mode mkdir would */
        mode_t mask = umask(0);
        umask(mask);
        chmod(f->temp_path, 0777 & ~mask);
    }
    return INS_OK;
}

int ins_baseline_folder_file(const ins_baseline_folder *f, const char *name, char *buf, size_t size)
{
    assert(f && f->temp_path && name && buf);
    int k = snprintf(buf, size, "%s/%s", f->temp_path, name);
    return k >= 0 && (size_t)k < size;
}

ins_status ins_baseline_folder_commit(ins_baseline_folder *f)
{
    assert(f && f->path && f->temp_path);
    ins_status s = INS_OK;
    struct stat st;
    char *old = NULL;
    if (lstat(f->path, &st) == 0) { /* an earlier output: move it aside, then remove it */
        size_t n = strlen(f->path) + 16;
        old = malloc(n);
        if (!old)
            s = ins_fail(INS_ERR_NOMEM, "out of memory");
        else {
            snprintf(old, n, "%s.old-XXXXXX", f->path);
            if (!mkdtemp(old) || rename(f->path, old) != 0)
                s = ins_fail(INS_ERR_IO, "cannot move the earlier %s aside: %s", f->path, strerror(errno));
        }
    }
    if (!s && rename(f->temp_path, f->path) != 0) {
        s = ins_fail(INS_ERR_IO, "cannot rename %s to %s: %s", f->temp_path, f->path, strerror(errno));
        if (old)
            rename(old, f->path);
    }
    if (old) {
        remove_dir(old);
        free(old);
    }
    if (s) {
        ins_baseline_folder_abort(f);
        return s;
    }
    free(f->path);
    free(f->temp_path);
    memset(f, 0, sizeof *f);
    return INS_OK;
}

void ins_baseline_folder_abort(ins_baseline_folder *f)
{
    if (!f)
        return;
    if (f->temp_path)
        remove_dir(f->temp_path);
    free(f->path);
    free(f->temp_path);
    memset(f, 0, sizeof *f);
}

ins_status ins_baseline_folder_share(ins_baseline_folder *f, const char *path)
{
    char temp[4200] = "";
    int root = ins_get_comm()->rank == 0;
    if (root) snprintf(temp, sizeof temp, "%s", f->temp_path);
    ins_comm_from_root(temp, sizeof temp);
    if (root) return INS_OK;
    if (!(f->temp_path = strdup(temp)) || !(f->path = strdup(path))) {
        ins_baseline_folder_release(f);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    return INS_OK;
}

void ins_baseline_folder_release(ins_baseline_folder *f)
{
    free(f->temp_path), free(f->path);
    f->temp_path = f->path = NULL;
}
