/* writers.c - the file formats ptpb writes: NumPy .npy arrays, OpenEXR RGB images (via
 * the OpenEXRCore C API), 8-bit sRGB PNGs (via libpng's simplified API, so no setjmp),
 * and the tone mapping behind the PNGs.
 *
 * Atomicity and safety: every file is written into a temporary file created by
 * file_temp_create in the final file's directory, named ".NAME.tmp-XXXXXXXXXXXX" (12
 * random characters from getentropy) and opened with O_CREAT | O_EXCL | O_NOFOLLOW
 * (mode 0666 less the umask), so a planted file or symlink is never written through and
 * the name cannot be guessed in advance. The data is written, flushed, fsync'ed and
 * closed (every step checked), then the temporary is rename()d onto path. On any failure
 * (ENOSPC, EFBIG, EIO, ...) the temporary is removed and the error is PTPB_ERR_IO with the
 * final path in the message; path itself is untouched. Temporaries left by a killed
 * process are recognised by file_temp_target (also the older "NAME.tmp-PID" form) and
 * removed by the output directory (film/output_dir.c).
 *
 * .npy (format 1.0): "\x93NUMPY", major 1, minor 0, uint16 LE header length, then an
 * ASCII dict padded with spaces and ended by '\n' so that magic + length + dict is a
 * multiple of 64 bytes, then the data as little-endian float32 in C order. The reader
 * accepts format 1.0 and 2.0 (uint32 header length), '<f4', C order only.
 *
 * Tone mapping: out = round(255 * srgb(clamp(scale * linear, 0, 1))); non-finite
 * values become 0. The auto scale maps a percentile of the per-pixel channel maxima of
 * the non-zero pixels to 1 (selection by quickselect, O(n)). */
#include "film/writers.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/stat.h>
#include <unistd.h>

#include <openexr.h>
#include <png.h>

#include "core/checked.h"
#include "core/status.h"

#define NPY_MAGIC "\x93NUMPY"
#define NPY_MAGIC_LEN 6
#define NPY_MAX_DIMS 8

#define TEMP_TAG ".tmp-"
#define TEMP_RANDOM 12 /* random characters in a temporary's name */
#define TEMP_TRIES 64

/* ---------------------------------------------------------------------------------- */
/* Temporary files */

static const char temp_alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";

static uint64_t mix64(uint64_t z)
{
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/* TEMP_RANDOM characters of the alphabet: from getentropy, or (should it fail) from
 * the clock, the pid, a counter and an address, mixed. */
static void temp_random(char out[TEMP_RANDOM])
{
    unsigned char bytes[TEMP_RANDOM];
    if (getentropy(bytes, sizeof bytes) != 0) {
        static _Thread_local uint64_t counter;
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        uint64_t z = mix64((uint64_t)ts.tv_nsec ^ (uint64_t)ts.tv_sec << 30 ^ (uint64_t)getpid() << 48 ^
                           (uint64_t)(uintptr_t)&counter ^ ++counter);
        for (int i = 0; i < TEMP_RANDOM; i++, z = mix64(z + 0x9e3779b97f4a7c15ULL))
            bytes[i] = (unsigned char)z;
    }
    for (int i = 0; i < TEMP_RANDOM; i++)
        out[i] = temp_alphabet[bytes[i] % (sizeof temp_alphabet - 1)];
}

/* tmp = DIR/.NAME.tmp- followed by TEMP_RANDOM placeholders; *random points at them. */
static ptpb_status temp_pattern(char *tmp, size_t size, const char *path, char **rnd)
{
    const char *slash = strrchr(path, '/');
    const char *name = slash ? slash + 1 : path;
    int dir_len = slash ? (int)(slash - path + 1) : 0;
    if (!*name)
        return error_set(PTPB_ERR_IO, "%s: not a file name", path);
    int n = snprintf(tmp, size, "%.*s.%s" TEMP_TAG "%.*s", dir_len, path, name, TEMP_RANDOM, "XXXXXXXXXXXXXXXX");
    if (n < 0 || (size_t)n >= size || (size_t)n >= PATH_MAX)
        return error_set(PTPB_ERR_IO, "%s: path too long", path);
    *rnd = tmp + n - TEMP_RANDOM;
    return PTPB_OK;
}

ptpb_status file_temp_create(const char *path, char *tmp, size_t size, int *fd)
{
    char *rnd = NULL;
    *fd = -1;
    ptpb_status st = temp_pattern(tmp, size, path, &rnd);
    if (st != PTPB_OK)
        return st;
    for (int i = 0; i < TEMP_TRIES; i++) {
        temp_random(rnd);
        *fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
        if (*fd >= 0)
            return PTPB_OK;
        if (errno != EEXIST)
            break;
    }
    int e = errno;
    tmp[0] = 0;
    return error_set(PTPB_ERR_IO, "%s: cannot create a temporary file beside it: %s", path, strerror(e));
}

/* "frame_0003.png" for ".frame_0003.png.tmp-AbCdEfGhIjKl" (this writer) and for
 * "frame_0003.png.tmp-12345" (the "NAME.tmp-PID" of earlier versions); else NULL. */
const char *file_temp_target(const char *entry, char *name, size_t size)
{
    const char *tag = strstr(entry, TEMP_TAG);
    while (tag && strstr(tag + 1, TEMP_TAG))
        tag = strstr(tag + 1, TEMP_TAG);
    if (!tag || tag == entry)
        return NULL;
    const char *suffix = tag + strlen(TEMP_TAG);
    size_t n = strlen(suffix);
    int current = entry[0] == '.' && n == TEMP_RANDOM && strspn(suffix, temp_alphabet) == n;
    int legacy = n > 0 && strspn(suffix, "0123456789") == n;
    const char *start = current ? entry + 1 : entry;
    if ((!current && !legacy) || tag <= start || (size_t)(tag - start) >= size)
        return NULL;
    memcpy(name, start, (size_t)(tag - start));
    name[tag - start] = 0;
    return name;
}

/* Set by file_sync_defer: this thread's writes skip their fsync (the caller syncs the
 * filesystem once, output_dir_sync). */
static _Thread_local int sync_deferred;

void file_sync_defer(int on) { sync_deferred = on; }

/* fsync (unless deferred) fd; 0, or -1 with errno set. */
static int sync_fd(int fd)
{
    if (sync_deferred)
        return 0;
    return fsync(fd) != 0 && errno != EINVAL && errno != EROFS ? -1 : 0;
}

/* fsync then close fd (both checked); errno is set on failure. */
static int sync_close(int fd)
{
    int rc = sync_fd(fd);
    int e = errno;
    if (close(fd) != 0 && rc == 0)
        return -1;
    errno = e;
    return rc;
}

struct atomic_file {
    char tmp[PATH_MAX + 32];
    FILE *f;
};

static ptpb_status atomic_open(struct atomic_file *a, const char *path)
{
    int fd;
    a->f = NULL;
    ptpb_status st = file_temp_create(path, a->tmp, sizeof a->tmp, &fd);
    if (st != PTPB_OK)
        return st;
    a->f = fdopen(fd, "wb");
    if (a->f)
        return PTPB_OK;
    int e = errno;
    close(fd);
    remove(a->tmp);
    return error_set(PTPB_ERR_IO, "%s: cannot create: %s", path, strerror(e));
}

/* Close (if open) and remove the temporary; errno is preserved. */
static void atomic_abort(struct atomic_file *a)
{
    int saved = errno;
    if (a->f)
        fclose(a->f);
    a->f = NULL;
    remove(a->tmp);
    errno = saved;
}

static ptpb_status io_error(struct atomic_file *a, const char *path, const char *what)
{
    int e = errno ? errno : EIO;
    atomic_abort(a);
    return error_set(PTPB_ERR_IO, "%s: %s: %s", path, what, strerror(e));
}

static ptpb_status atomic_write(struct atomic_file *a, const char *path, const void *data, size_t size)
{
    errno = 0;
    if (size && fwrite(data, 1, size, a->f) != size)
        return io_error(a, path, "write failed");
    return PTPB_OK;
}

static ptpb_status rename_tmp(const char *tmp, const char *path)
{
    if (rename(tmp, path) != 0) {
        int e = errno;
        remove(tmp);
        return error_set(PTPB_ERR_IO, "%s: cannot rename %s onto it: %s", path, tmp, strerror(e));
    }
    return PTPB_OK;
}

static ptpb_status atomic_commit(struct atomic_file *a, const char *path)
{
    errno = 0;
    if (fflush(a->f) != 0 || ferror(a->f))
        return io_error(a, path, "write failed");
    if (sync_fd(fileno(a->f)) != 0)
        return io_error(a, path, "write failed");
    FILE *f = a->f;
    a->f = NULL;
    if (fclose(f) != 0)
        return io_error(a, path, "close failed");
    return rename_tmp(a->tmp, path);
}

ptpb_status file_write_atomic(const char *path, const void *data, size_t size)
{
    struct atomic_file a;
    ptpb_status st = atomic_open(&a, path);
    if (st == PTPB_OK)
        st = atomic_write(&a, path, data, size);
    if (st == PTPB_OK)
        st = atomic_commit(&a, path);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* NumPy .npy */

static int host_is_little_endian(void)
{
    const uint16_t one = 1;
    return *(const uint8_t *)&one == 1;
}

static void swap32(void *p, size_t n)
{
    uint8_t *b = p;
    for (size_t i = 0; i < n; i++, b += 4) {
        uint8_t t0 = b[0], t1 = b[1];
        b[0] = b[3];
        b[1] = b[2];
        b[2] = t1;
        b[3] = t0;
    }
}

/* Element count of a shape, 0 on overflow of size_t (with *ok = 0). */
/* Elements of the shape; *ok = 0 when they, or their bytes as float32, overflow size_t. */
static size_t shape_count(int ndim, const size_t *shape, int *ok)
{
    size_t n = 1, bytes;
    *ok = 1;
    for (int i = 0; i < ndim; i++)
        if (!size_mul_ok(n, shape[i], &n) || !size_mul_ok(n, sizeof(float), &bytes)) {
            *ok = 0;
            return 0;
        }
    return n;
}

/* Magic, version 1.0, header length and the padded dict; returns total bytes or 0. */
static size_t npy_header(char *buf, size_t size, int ndim, const size_t *shape)
{
    char dims[NPY_MAX_DIMS * 24 + 8] = "";
    size_t len = 0;
    for (int i = 0; i < ndim; i++)
        len += (size_t)snprintf(dims + len, sizeof dims - len, "%s%zu", i ? ", " : "", shape[i]);
    if (ndim == 1)
        snprintf(dims + len, sizeof dims - len, ",");
    char dict[sizeof dims + 96];
    int dl = snprintf(dict, sizeof dict, "{'descr': '<f4', 'fortran_order': False, 'shape': (%s), }", dims);
    size_t total = NPY_MAGIC_LEN + 4 + (size_t)dl + 1;
    total = (total + 63) / 64 * 64;
    if (total > size)
        return 0;
    size_t hlen = total - NPY_MAGIC_LEN - 4;
    memcpy(buf, NPY_MAGIC, NPY_MAGIC_LEN);
    buf[6] = 1;
    buf[7] = 0;
    buf[8] = (char)(hlen & 0xff);
    buf[9] = (char)(hlen >> 8);
    memset(buf + 10, ' ', hlen);
    memcpy(buf + 10, dict, (size_t)dl);
    buf[total - 1] = '\n';
    return total;
}

/* Write n floats little-endian, swapping through a bounce buffer on big-endian hosts. */
static ptpb_status write_f32_le(struct atomic_file *a, const char *path, const float *data, size_t n)
{
    if (host_is_little_endian())
        return atomic_write(a, path, data, n * sizeof(float));
    float chunk[4096];
    for (size_t i = 0; i < n; i += 4096) {
        size_t m = n - i < 4096 ? n - i : 4096;
        memcpy(chunk, data + i, m * sizeof(float));
        swap32(chunk, m);
        ptpb_status st = atomic_write(a, path, chunk, m * sizeof(float));
        if (st != PTPB_OK)
            return st;
    }
    return PTPB_OK;
}

ptpb_status npy_write_f32(const char *path, const float *data, int ndim, const size_t *shape)
{
    if (ndim < 0 || ndim > NPY_MAX_DIMS || (ndim && !shape))
        return error_set(PTPB_ERR_ARGUMENT, "%s: npy: bad number of dimensions %d", path, ndim);
    int ok;
    size_t n = shape_count(ndim, shape, &ok);
    if (!ok || (n && !data))
        return error_set(PTPB_ERR_ARGUMENT, "%s: npy: bad shape or no data", path);
    char header[512];
    size_t hsize = npy_header(header, sizeof header, ndim, shape);
    if (!hsize)
        return error_set(PTPB_ERR_ARGUMENT, "%s: npy: header too long", path);
    struct atomic_file a;
    ptpb_status st = atomic_open(&a, path);
    if (st == PTPB_OK)
        st = atomic_write(&a, path, header, hsize);
    if (st == PTPB_OK)
        st = write_f32_le(&a, path, data, n);
    if (st == PTPB_OK)
        st = atomic_commit(&a, path);
    return st;
}

/* Pointer to the value of 'key' in a Python dict literal, or NULL. */
static const char *dict_value(const char *dict, const char *key)
{
    size_t kl = strlen(key);
    for (const char *p = dict; (p = strstr(p, key)) != NULL; p += kl) {
        if (p == dict || (p[-1] != '\'' && p[-1] != '"') || p[kl] != p[-1])
            continue;
        const char *q = p + kl + 1;
        while (*q == ' ')
            q++;
        if (*q != ':')
            continue;
        q++;
        while (*q == ' ')
            q++;
        return q;
    }
    return NULL;
}

static int parse_shape(const char *s, int *ndim, size_t shape[NPY_MAX_DIMS])
{
    if (!s || *s != '(')
        return 0;
    s++;
    *ndim = 0;
    for (;;) {
        while (*s == ' ' || *s == ',')
            s++;
        if (*s == ')')
            return 1;
        if (*s < '0' || *s > '9' || *ndim == NPY_MAX_DIMS)
            return 0;
        char *end;
        errno = 0;
        unsigned long long v = strtoull(s, &end, 10);
        if (errno || v > SIZE_MAX)
            return 0;
        shape[(*ndim)++] = (size_t)v;
        s = end;
        while (*s == ' ')
            s++;
        if (*s != ',' && *s != ')')
            return 0;
    }
}

static int parse_dict(const char *dict, int *ndim, size_t shape[NPY_MAX_DIMS])
{
    const char *d = dict_value(dict, "descr");
    const char *f = dict_value(dict, "fortran_order");
    if (!d || !f || (*d != '\'' && *d != '"') || strncmp(d + 1, "<f4", 3) != 0 || d[4] != d[0])
        return 0;
    if (strncmp(f, "False", 5) != 0)
        return 0;
    return parse_shape(dict_value(dict, "shape"), ndim, shape);
}

/* Read magic, version and header dict; *dict malloc'ed. 0 = not a supported .npy. */
static int read_npy_header(FILE *f, char **dict)
{
    uint8_t pre[12];
    *dict = NULL;
    if (fread(pre, 1, 8, f) != 8 || memcmp(pre, NPY_MAGIC, NPY_MAGIC_LEN) != 0)
        return 0;
    size_t hlen;
    if (pre[6] == 1 && pre[7] == 0) {
        if (fread(pre + 8, 1, 2, f) != 2)
            return 0;
        hlen = pre[8] | (size_t)pre[9] << 8;
    } else if (pre[6] == 2 && pre[7] == 0) {
        if (fread(pre + 8, 1, 4, f) != 4)
            return 0;
        hlen = pre[8] | (size_t)pre[9] << 8 | (size_t)pre[10] << 16 | (size_t)pre[11] << 24;
    } else {
        return 0;
    }
    if (hlen > (1u << 24) || !(*dict = malloc(hlen + 1)))
        return 0;
    if (fread(*dict, 1, hlen, f) != hlen)
        return 0;
    (*dict)[hlen] = 0;
    return 1;
}

static ptpb_status read_npy_data(FILE *f, const char *path, size_t n, float **data)
{
    /* the shape must fit the file before anything is allocated for it */
    struct stat sb;
    long at = ftell(f);
    *data = NULL;
    if (fstat(fileno(f), &sb) != 0 || at < 0)
        return error_set(PTPB_ERR_IO, "%s: cannot read .npy data: %s", path, strerror(errno));
    uint64_t left = sb.st_size > at ? (uint64_t)(sb.st_size - at) : 0;
    if (n > left / sizeof(float))
        return error_set(PTPB_ERR_IO, "%s: truncated .npy data: the header's shape needs %zu floats, the file "
                                      "holds %llu", path, n, (unsigned long long)(left / sizeof(float)));
    *data = malloc(n ? n * sizeof(float) : 1);
    if (!*data)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory reading %zu floats", path, n);
    errno = 0;
    if (fread(*data, sizeof(float), n, f) != n) {
        int e = errno;
        free(*data);
        *data = NULL;
        return error_set(PTPB_ERR_IO, "%s: truncated .npy data: %s", path, e ? strerror(e) : "unexpected end of file");
    }
    if (!host_is_little_endian())
        swap32(*data, n);
    return PTPB_OK;
}

ptpb_status npy_read_f32(const char *path, float **data, int *ndim, size_t shape[8])
{
    *data = NULL;
    *ndim = 0;
    /* O_NONBLOCK: a FIFO does not block the open; only regular files are read */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    struct stat sb;
    if (fd < 0)
        return error_set(PTPB_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) {
        close(fd);
        return error_set(PTPB_ERR_IO, "%s: cannot read: not a regular file", path);
    }
    FILE *f = fdopen(fd, "rb");
    if (!f) {
        close(fd);
        return error_set(PTPB_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    }
    char *dict;
    ptpb_status st = PTPB_OK;
    int ok = read_npy_header(f, &dict) && parse_dict(dict, ndim, shape);
    free(dict);
    size_t n = ok ? shape_count(*ndim, shape, &ok) : 0;
    if (!ok)
        st = error_set(PTPB_ERR_SYNTAX, "%s: not a float32 ('<f4', C order) .npy file, format 1.0 or 2.0", path);
    else
        st = read_npy_data(f, path, n, data);
    fclose(f);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* OpenEXR through OpenEXRCore */

static _Thread_local char exr_message[512];

static void exr_on_error(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    (void)ctxt;
    snprintf(exr_message, sizeof exr_message, "%s (%s)", msg ? msg : "", exr_get_error_code_as_string(code));
}

static ptpb_status exr_fail(const char *path, exr_result_t rv, int saved_errno)
{
    const char *msg = exr_message[0] ? exr_message : exr_get_default_error_message(rv);
    if (saved_errno)
        return error_set(PTPB_ERR_IO, "%s: OpenEXR: %s: %s", path, msg, strerror(saved_errno));
    return error_set(PTPB_ERR_IO, "%s: OpenEXR: %s", path, msg);
}

/* One part, scanlines, R G B float32, ZIP, data window = display window = w x h. */
static exr_result_t exr_define_part(exr_context_t ctxt, int w, int h)
{
    int part;
    exr_result_t rv = exr_add_part(ctxt, NULL, EXR_STORAGE_SCANLINE, &part);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_initialize_required_attr_simple(ctxt, part, w, h, EXR_COMPRESSION_ZIP);
    const char *names[3] = {"B", "G", "R"};
    for (int c = 0; c < 3 && rv == EXR_ERR_SUCCESS; c++)
        rv = exr_add_channel(ctxt, part, names[c], EXR_PIXEL_FLOAT, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_set_lineorder(ctxt, part, EXR_LINEORDER_INCREASING_Y);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_write_header(ctxt);
    return rv;
}

/* Point the encoder's channels at rows [y, y + chunk height) of the interleaved image. */
static void exr_bind_channels(exr_encode_pipeline_t *enc, const float *rgb, int w, int y)
{
    for (int c = 0; c < enc->channel_count; c++) {
        exr_coding_channel_info_t *ch = &enc->channels[c];
        int offset = ch->channel_name[0] == 'R' ? 0 : ch->channel_name[0] == 'G' ? 1 : 2;
        ch->encode_from_ptr = (const uint8_t *)(rgb + (size_t)y * w * 3 + offset);
        ch->user_pixel_stride = 3 * sizeof(float);
        ch->user_line_stride = 3 * sizeof(float) * w;
        ch->user_data_type = EXR_PIXEL_FLOAT;
        ch->user_bytes_per_element = sizeof(float);
    }
}

static exr_result_t exr_write_pixels(exr_context_t ctxt, const float *rgb, int w, int h)
{
    int32_t lines;
    exr_result_t rv = exr_get_scanlines_per_chunk(ctxt, 0, &lines);
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    int started = 0;
    for (int y = 0; y < h && rv == EXR_ERR_SUCCESS; y += lines) {
        exr_chunk_info_t cinfo;
        rv = exr_write_scanline_chunk_info(ctxt, 0, y, &cinfo);
        if (rv != EXR_ERR_SUCCESS)
            break;
        rv = started ? exr_encoding_update(ctxt, 0, &cinfo, &enc) : exr_encoding_initialize(ctxt, 0, &cinfo, &enc);
        if (rv != EXR_ERR_SUCCESS)
            break;
        exr_bind_channels(&enc, rgb, w, y);
        if (!started)
            rv = exr_encoding_choose_default_routines(ctxt, 0, &enc);
        started = 1;
        if (rv == EXR_ERR_SUCCESS)
            rv = exr_encoding_run(ctxt, 0, &enc);
    }
    if (started)
        exr_encoding_destroy(ctxt, &enc);
    return rv;
}

/* OpenEXRCore writes through this into the temporary's descriptor (pwrite at offset). */
static int64_t exr_write_fd(exr_const_context_t ctxt, void *user, const void *buffer, uint64_t size, uint64_t offset,
                            exr_stream_error_func_ptr_t error_cb)
{
    int fd = *(const int *)user;
    const char *p = buffer;
    uint64_t done = 0;
    while (done < size) {
        ssize_t n = pwrite(fd, p + done, (size_t)(size - done), (off_t)(offset + done));
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0) {
            int e = n < 0 ? errno : EIO;
            error_cb(ctxt, EXR_ERR_WRITE_IO, "write failed: %s", strerror(e));
            errno = e;
            return -1;
        }
        done += (uint64_t)n;
    }
    return (int64_t)done;
}

ptpb_status exr_write_rgb(const char *path, const float *rgb, int w, int h)
{
    if (!rgb || w <= 0 || h <= 0)
        return error_set(PTPB_ERR_ARGUMENT, "%s: EXR: bad image %d x %d", path, w, h);
    char tmp[PATH_MAX + 32];
    int fd;
    ptpb_status st = file_temp_create(path, tmp, sizeof tmp, &fd);
    if (st != PTPB_OK)
        return st;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = exr_on_error;
    init.user_data = &fd;
    init.write_fn = exr_write_fd;
    exr_context_t ctxt = NULL;
    exr_message[0] = 0;
    errno = 0;
    exr_result_t rv = exr_start_write(&ctxt, path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_define_part(ctxt, w, h);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_write_pixels(ctxt, rgb, w, h);
    int saved = errno;
    exr_result_t fin = ctxt ? exr_finish(&ctxt) : EXR_ERR_SUCCESS;
    if (rv == EXR_ERR_SUCCESS && fin != EXR_ERR_SUCCESS) {
        rv = fin;
        saved = errno;
    }
    if (sync_close(fd) != 0 && rv == EXR_ERR_SUCCESS) {
        int e = errno;
        remove(tmp);
        return error_set(PTPB_ERR_IO, "%s: write failed: %s", path, strerror(e));
    }
    if (rv != EXR_ERR_SUCCESS) {
        remove(tmp);
        return exr_fail(path, rv, saved);
    }
    return rename_tmp(tmp, path);
}

/* Point the decoder's R, G, B channels at rows [chunk start, + height) of the
 * interleaved image (others are skipped); the data window's top row is image row 0. */
static void exr_bind_decode(exr_decode_pipeline_t *dec, float *rgb, int w, int y0)
{
    for (int c = 0; c < dec->channel_count; c++) {
        exr_coding_channel_info_t *ch = &dec->channels[c];
        const char *n = ch->channel_name;
        int offset = strcmp(n, "R") == 0 ? 0 : strcmp(n, "G") == 0 ? 1 : strcmp(n, "B") == 0 ? 2 : -1;
        ch->decode_to_ptr = offset < 0 ? NULL : (uint8_t *)(rgb + ((size_t)(dec->chunk.start_y - y0) * w) * 3 + offset);
        ch->user_pixel_stride = 3 * sizeof(float);
        ch->user_line_stride = 3 * sizeof(float) * w;
        ch->user_data_type = EXR_PIXEL_FLOAT;
        ch->user_bytes_per_element = sizeof(float);
    }
}

static exr_result_t exr_read_pixels(exr_context_t ctxt, float *rgb, int w, int y0, int y1)
{
    int32_t lines;
    exr_result_t rv = exr_get_scanlines_per_chunk(ctxt, 0, &lines);
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    int started = 0;
    for (int y = y0; y <= y1 && rv == EXR_ERR_SUCCESS; y += lines) {
        exr_chunk_info_t cinfo;
        rv = exr_read_scanline_chunk_info(ctxt, 0, y, &cinfo);
        if (rv != EXR_ERR_SUCCESS)
            break;
        rv = started ? exr_decoding_update(ctxt, 0, &cinfo, &dec) : exr_decoding_initialize(ctxt, 0, &cinfo, &dec);
        if (rv != EXR_ERR_SUCCESS)
            break;
        exr_bind_decode(&dec, rgb, w, y0);
        if (!started)
            rv = exr_decoding_choose_default_routines(ctxt, 0, &dec);
        started = 1;
        if (rv == EXR_ERR_SUCCESS)
            rv = exr_decoding_run(ctxt, 0, &dec);
    }
    if (started)
        exr_decoding_destroy(ctxt, &dec);
    return rv;
}

ptpb_status exr_read_rgb(const char *path, float **rgb, int *w, int *h)
{
    *rgb = NULL;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = exr_on_error;
    exr_context_t ctxt = NULL;
    exr_message[0] = 0;
    errno = 0;
    exr_result_t rv = exr_start_read(&ctxt, path, &init);
    exr_attr_box2i_t dw;
    memset(&dw, 0, sizeof dw);
    dw.max.x = dw.max.y = -1;
    exr_storage_t storage = EXR_STORAGE_LAST_TYPE;
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_get_data_window(ctxt, 0, &dw);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_get_storage(ctxt, 0, &storage);
    int saved = errno;
    ptpb_status st = PTPB_OK;
    int64_t iw = (int64_t)dw.max.x - dw.min.x + 1, ih = (int64_t)dw.max.y - dw.min.y + 1;
    if (rv == EXR_ERR_SUCCESS && (storage != EXR_STORAGE_SCANLINE || iw <= 0 || ih <= 0 || iw * ih > (1 << 28)))
        st = error_set(PTPB_ERR_IO, "%s: OpenEXR: expected a scanline image of up to 2^28 pixels", path);
    if (rv == EXR_ERR_SUCCESS && st == PTPB_OK && !(*rgb = calloc((size_t)(iw * ih) * 3, sizeof(float))))
        st = error_set(PTPB_ERR_MEMORY, "%s: out of memory for a %lld x %lld image", path, (long long)iw,
                       (long long)ih);
    if (rv == EXR_ERR_SUCCESS && st == PTPB_OK) {
        rv = exr_read_pixels(ctxt, *rgb, (int)iw, dw.min.y, dw.max.y);
        saved = errno;
    }
    if (ctxt)
        exr_finish(&ctxt);
    if (rv != EXR_ERR_SUCCESS)
        st = exr_fail(path, rv, saved);
    if (st != PTPB_OK) {
        free(*rgb);
        *rgb = NULL;
        return st;
    }
    *w = (int)iw;
    *h = (int)ih;
    return PTPB_OK;
}

/* ---------------------------------------------------------------------------------- */
/* PNG through libpng's simplified API */

ptpb_status png_write_rgb8(const char *path, const uint8_t *rgb, int w, int h)
{
    if (!rgb || w <= 0 || h <= 0)
        return error_set(PTPB_ERR_ARGUMENT, "%s: PNG: bad image %d x %d", path, w, h);
    struct atomic_file a;
    ptpb_status st = atomic_open(&a, path);
    if (st != PTPB_OK)
        return st;
    png_image img;
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    img.width = (png_uint_32)w;
    img.height = (png_uint_32)h;
    img.format = PNG_FORMAT_RGB;
    errno = 0;
    if (!png_image_write_to_stdio(&img, a.f, 0, rgb, 0, NULL)) {
        int e = errno;
        atomic_abort(&a);
        return error_set(PTPB_ERR_IO, "%s: libpng: %s: %s", path, img.message, e ? strerror(e) : "encoding failed");
    }
    png_image_free(&img);
    return atomic_commit(&a, path);
}

/* ---------------------------------------------------------------------------------- */
/* Tone mapping */

static float pixel_max(const float *p)
{
    float m = p[0] > p[1] ? p[0] : p[1];
    return m > p[2] ? m : p[2];
}

/* k-th smallest of v[0..n) (reorders v); Hoare partition with median-of-three pivot. */
static float select_kth(float *v, size_t n, size_t k)
{
    size_t lo = 0, hi = n - 1;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        float a = v[lo], b = v[mid], c = v[hi];
        float pivot = a < b ? (b < c ? b : (a < c ? c : a)) : (a < c ? a : (b < c ? c : b));
        size_t i = lo, j = hi;
        while (i <= j) {
            while (v[i] < pivot)
                i++;
            while (v[j] > pivot)
                j--;
            if (i <= j) {
                float t = v[i];
                v[i] = v[j];
                v[j] = t;
                i++;
                if (j == 0)
                    break;
                j--;
            }
        }
        if (k <= j)
            hi = j;
        else if (k >= i)
            lo = i;
        else
            return v[k];
    }
    return v[k];
}

double tonemap_auto_scale(const float *rgb, size_t n_pixels, size_t stride, double percentile)
{
    if (!rgb || n_pixels == 0)
        return 1.0;
    if (!(percentile >= 0.0))
        percentile = 0.0;
    if (percentile > 1.0)
        percentile = 1.0;
    float *v = malloc(n_pixels * sizeof(float));
    size_t n = 0;
    float vmax = 0.0f;
    for (size_t i = 0; i < n_pixels; i++) {
        float m = pixel_max(rgb + i * stride);
        if (!(m > 0.0f) || !isfinite(m))
            continue;
        if (v)
            v[n] = m;
        n++;
        vmax = m > vmax ? m : vmax;
    }
    /* Out of memory: fall back to the maximum rather than fail an image write. */
    double value = vmax;
    if (v && n)
        value = select_kth(v, n, (size_t)floor(percentile * (double)(n - 1) + 0.5));
    free(v);
    return n && value > 0.0 ? 1.0 / value : 1.0;
}

static uint8_t srgb8(double v)
{
    if (!(v > 0.0))
        return 0; /* negative, zero and NaN */
    if (v >= 1.0)
        return 255; /* also +inf */
    double s = v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
    return (uint8_t)(s * 255.0 + 0.5);
}

void tonemap_srgb8(const float *rgb, size_t n_pixels, size_t stride, double scale, uint8_t *out)
{
    if (!isfinite(scale))
        scale = 0.0;
    for (size_t i = 0; i < n_pixels; i++) {
        const float *p = rgb + i * stride;
        for (int c = 0; c < 3; c++) {
            double v = (double)p[c];
            out[3 * i + c] = isfinite(v) ? srgb8(v * scale) : 0;
        }
    }
}
