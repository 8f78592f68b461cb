/* output_dir.c - the output directory of a render (ptpb_output_dir in include/ptpb.h).
 *
 * Open, before the render starts:
 *   1. mkdir -p DIR; DIR (or a component) that exists and is not a directory is an error;
 *      so is DIR/frames that exists and is not a directory.
 *   2. Lock: open DIR/.ptpb.lock (O_CREAT | O_NOFOLLOW; this also checks that DIR is
 *      writable: EACCES, EROFS are reported here, not after the render) and take
 *      flock(LOCK_EX | LOCK_NB). A lock held by another writer (a render, Python's
 *      save(), converge's reference) fails at once, naming DIR. The lock is held until
 *      close, and dies with the process (SIGKILL included). Close unlinks the lock file
 *      while still holding it, so a finished render leaves no .ptpb.lock behind; a
 *      locker therefore checks, after flock succeeds, that the path still names the
 *      file it locked (same device and inode) and retries otherwise.
 *   3. Under the lock, remove the temporaries a killed writer left: entries of DIR and
 *      DIR/frames that are temporaries (file_temp_target: ".NAME.tmp-RANDOM" and the
 *      older "NAME.tmp-PID") of a render output (transient.npy, steady.exr, steady.png,
 *      meta.json, frames/frame_NNNN.{exr,png}). Nothing else is touched.
 * Writing (outputs.c): output_dir_begin removes meta.json first, every file goes
 * through a temporary + fsync + rename, meta.json is written last, then the directory
 * is fsync'ed (output_dir_sync). So meta.json present means every other file is
 * complete and of the render that wrote it. */
#define _GNU_SOURCE /* syncfs */
#include "film/output_dir.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include "core/status.h"
#include "film/writers.h"

#define LOCK_NAME ".ptpb.lock"
#define LOCK_TRIES 32

struct ptpb_output_dir {
    char path[PATH_MAX];
    char lock_path[PATH_MAX];
    int lock_fd;
};

const char *output_dir_path(const ptpb_output_dir *d)
{
    return d->path;
}

/* ---------------------------------------------------------------------------------- */
/* Creating */

ptpb_status output_dir_make_one(const char *path, const char *shown)
{
    if (mkdir(path, 0777) == 0)
        return PTPB_OK;
    int e = errno;
    struct stat sb;
    if (e == EEXIST && stat(path, &sb) == 0 && S_ISDIR(sb.st_mode))
        return PTPB_OK;
    if (e == EEXIST)
        return error_set(PTPB_ERR_IO, "%s: cannot create directory: %s exists and is not a directory", shown, path);
    return error_set(PTPB_ERR_IO, "%s: cannot create directory: %s", shown, strerror(e));
}

/* mkdir -p */
static ptpb_status make_dirs(const char *dir)
{
    char path[PATH_MAX];
    size_t len = strlen(dir);
    memcpy(path, dir, len + 1);
    for (size_t i = 1; i < len; i++) {
        if (path[i] != '/' || path[i - 1] == '/')
            continue;
        path[i] = 0;
        ptpb_status st = output_dir_make_one(path, dir);
        path[i] = '/';
        if (st != PTPB_OK)
            return st;
    }
    return output_dir_make_one(path, dir);
}

static ptpb_status join(char *buf, const char *dir, const char *name)
{
    int n = snprintf(buf, PATH_MAX, "%s/%s", dir, name);
    if (n < 0 || n >= PATH_MAX)
        return error_set(PTPB_ERR_IO, "%s/%s: path too long", dir, name);
    return PTPB_OK;
}

static ptpb_status check_frames(const char *dir)
{
    char path[PATH_MAX];
    struct stat sb;
    ptpb_status st = join(path, dir, "frames");
    if (st == PTPB_OK && stat(path, &sb) == 0 && !S_ISDIR(sb.st_mode))
        st = error_set(PTPB_ERR_IO, "%s: %s exists and is not a directory (frames/ is written there)", dir, path);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Lock */

/* 1 if fd is still the file at path, 0 if path was unlinked or replaced meanwhile. */
static int still_linked(int fd, const char *path)
{
    struct stat a, b;
    return fstat(fd, &a) == 0 && stat(path, &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

static ptpb_status lock_dir(ptpb_output_dir *d)
{
    ptpb_status st = join(d->lock_path, d->path, LOCK_NAME);
    for (int i = 0; st == PTPB_OK && i < LOCK_TRIES; i++) {
        int fd = open(d->lock_path, O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0666);
        if (fd < 0)
            return error_set(PTPB_ERR_IO, "%s: cannot write into the output directory (creating %s): %s", d->path,
                             LOCK_NAME, strerror(errno));
        int rc;
        while ((rc = flock(fd, LOCK_EX | LOCK_NB)) != 0 && errno == EINTR)
            ;
        if (rc != 0) {
            int e = errno;
            close(fd);
            if (e == EWOULDBLOCK)
                return error_set(PTPB_ERR_IO,
                                 "%s: another render is writing into this directory (%s is locked); wait for it "
                                 "to end or choose another directory",
                                 d->path, d->lock_path);
            return error_set(PTPB_ERR_IO, "%s: cannot lock %s: %s", d->path, d->lock_path, strerror(e));
        }
        if (still_linked(fd, d->lock_path)) {
            d->lock_fd = fd;
            return PTPB_OK;
        }
        close(fd); /* the previous holder removed it as we opened it: try the new one */
    }
    return st == PTPB_OK ? error_set(PTPB_ERR_IO, "%s: cannot lock %s: it keeps changing", d->path, d->lock_path) : st;
}

/* ---------------------------------------------------------------------------------- */
/* Stale temporaries */

int output_dir_is_frame_name(const char *name)
{
    if (strncmp(name, "frame_", 6) != 0)
        return 0;
    const char *p = name + 6;
    size_t digits = strspn(p, "0123456789");
    return digits >= 4 && (strcmp(p + digits, ".exr") == 0 || strcmp(p + digits, ".png") == 0);
}

static int is_output_name(const char *name, int in_frames)
{
    if (in_frames)
        return output_dir_is_frame_name(name);
    return strcmp(name, "transient.npy") == 0 || strcmp(name, "steady.exr") == 0 ||
           strcmp(name, "steady.png") == 0 || strcmp(name, "meta.json") == 0;
}

static ptpb_status remove_stale_in(const char *dir, int in_frames)
{
    DIR *dp = opendir(dir);
    if (!dp)
        return errno == ENOENT ? PTPB_OK : error_set(PTPB_ERR_IO, "%s: cannot list: %s", dir, strerror(errno));
    ptpb_status st = PTPB_OK;
    struct dirent *e;
    char path[PATH_MAX], target[NAME_MAX + 1];
    struct stat sb;
    while (st == PTPB_OK && (e = readdir(dp)) != NULL) {
        if (!file_temp_target(e->d_name, target, sizeof target) || !is_output_name(target, in_frames))
            continue;
        st = join(path, dir, e->d_name);
        if (st != PTPB_OK || lstat(path, &sb) != 0 || !(S_ISREG(sb.st_mode) || S_ISLNK(sb.st_mode)))
            continue;
        if (unlink(path) != 0 && errno != ENOENT)
            st = error_set(PTPB_ERR_IO, "%s: cannot remove a stale temporary file: %s", path, strerror(errno));
    }
    closedir(dp);
    return st;
}

static ptpb_status remove_stale(const ptpb_output_dir *d)
{
    char frames[PATH_MAX];
    ptpb_status st = remove_stale_in(d->path, 0);
    if (st == PTPB_OK)
        st = join(frames, d->path, "frames");
    if (st == PTPB_OK)
        st = remove_stale_in(frames, 1);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Public */

ptpb_status ptpb_output_dir_open(const char *dir, ptpb_output_dir **out)
{
    if (!out)
        return error_set(PTPB_ERR_ARGUMENT, "ptpb_output_dir_open: no output pointer");
    *out = NULL;
    if (!dir || !*dir || strlen(dir) >= PATH_MAX - sizeof LOCK_NAME - 1)
        return error_set(PTPB_ERR_IO, "'%s': bad output directory name", dir ? dir : "");
    ptpb_output_dir *d = calloc(1, sizeof *d);
    if (!d)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", dir);
    snprintf(d->path, sizeof d->path, "%s", dir);
    d->lock_fd = -1;
    ptpb_status st = make_dirs(d->path);
    if (st == PTPB_OK)
        st = check_frames(d->path);
    if (st == PTPB_OK)
        st = lock_dir(d);
    if (st == PTPB_OK)
        st = remove_stale(d);
    if (st != PTPB_OK) {
        ptpb_output_dir_close(d);
        return st;
    }
    *out = d;
    return PTPB_OK;
}

void ptpb_output_dir_close(ptpb_output_dir *d)
{
    if (!d)
        return;
    if (d->lock_fd >= 0) {
        unlink(d->lock_path); /* while still holding the lock; see the top of the file */
        close(d->lock_fd);
    }
    free(d);
}

ptpb_status output_dir_begin(ptpb_output_dir *d)
{
    char path[PATH_MAX];
    ptpb_status st = join(path, d->path, "meta.json");
    if (st == PTPB_OK && unlink(path) != 0 && errno != ENOENT)
        st = error_set(PTPB_ERR_IO, "%s: cannot remove the old meta.json: %s", path, strerror(errno));
    return st;
}

static ptpb_status sync_dir(const char *path)
{
    int fd = open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return errno == ENOENT ? PTPB_OK : error_set(PTPB_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    int rc = fsync(fd) != 0 && errno != EINVAL && errno != EROFS && errno != EBADF ? errno : 0;
    close(fd);
    return rc ? error_set(PTPB_ERR_IO, "%s: fsync failed: %s", path, strerror(rc)) : PTPB_OK;
}

ptpb_status output_dir_sync(ptpb_output_dir *d)
{
    /* the data of every file written (their fsyncs deferred: file_sync_defer), at once */
    int fd = open(d->path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd >= 0) {
        int rc = syncfs(fd) != 0 ? errno : 0;
        close(fd);
        if (rc)
            return error_set(PTPB_ERR_IO, "%s: syncfs failed: %s", d->path, strerror(rc));
    }
    char frames[PATH_MAX];
    ptpb_status st = join(frames, d->path, "frames");
    if (st == PTPB_OK)
        st = sync_dir(frames);
    if (st == PTPB_OK)
        st = sync_dir(d->path);
    return st;
}

ptpb_status ptpb_output_dir_begin(ptpb_output_dir *d) { return output_dir_begin(d); }
