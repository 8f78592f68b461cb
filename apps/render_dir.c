/* render_dir.c - reading a render directory for the tools (render_dir.h). meta.json
 * gives the time axis ("time": t_min_ns, t_max_ns, bins, bin_width_ns, unwarp,
 * windowed) and the cube's "shape" [H, W, T, 3]; transient.npy must have exactly that
 * shape, with T = time.bins (else exit 2, naming both). meta.json is written last by
 * ptpb render (docs/hardening.md#outputs), so it is stat'ed before it is read and again
 * after the cube is read: a different file (or none) means a render replaced the
 * directory's contents meanwhile, and the load fails (exit 1) rather than pair one
 * render's meta.json with another's cube. */
#include "render_dir.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>

#include "ptpb.h"
#include "tool.h"

#define SAMPLE_CAP ((size_t)1 << 22)

/* ---------------------------------------------------------------------------------- */
/* meta.json */

static double number(const cJSON *o, const char *key, double fallback)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? v->valuedouble : fallback;
}

static int boolean(const cJSON *o, const char *key, int fallback)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsBool(v) ? cJSON_IsTrue(v) : fallback;
}

static int read_time_axis(struct render_dir *r, const cJSON *meta, const char *cmd)
{
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(meta, "time");
    if (!cJSON_IsObject(t))
        return tool_fail(cmd, TOOL_EXIT_USAGE, "%s/meta.json: no \"time\" object (not written by ptpb render?)",
                         r->path);
    if (!boolean(t, "windowed", 1))
        return tool_fail(cmd, TOOL_EXIT_USAGE,
                         "%s: a steady render (no transient time window): nothing to show over time", r->path);
    r->t_min_ns = number(t, "t_min_ns", NAN);
    r->t_max_ns = number(t, "t_max_ns", NAN);
    r->bin_ns = number(t, "bin_width_ns", NAN);
    double bins = number(t, "bins", NAN);
    r->unwarp = boolean(t, "unwarp", 0);
    if (!isfinite(r->t_min_ns) || !isfinite(r->bin_ns) || !(r->bin_ns > 0.0) || !(bins >= 1.0) ||
        bins > INT_MAX || bins != floor(bins))
        return tool_fail(cmd, TOOL_EXIT_USAGE,
                         "%s/meta.json: bad time axis (t_min_ns, bin_width_ns > 0 and bins >= 1 expected)", r->path);
    r->bins = (int)bins;
    if (!isfinite(r->t_max_ns))
        r->t_max_ns = r->t_min_ns + r->bins * r->bin_ns;
    return 0;
}

/* meta.json's "shape": four non-negative integers, the last 3. */
static int read_shape(struct render_dir *r, const cJSON *meta, const char *cmd)
{
    const cJSON *sh = cJSON_GetObjectItemCaseSensitive(meta, "shape");
    int ok = cJSON_IsArray(sh) && cJSON_GetArraySize(sh) == 4;
    for (int i = 0; ok && i < 4; i++) {
        const cJSON *v = cJSON_GetArrayItem(sh, i);
        ok = cJSON_IsNumber(v) && v->valuedouble >= 0 && v->valuedouble <= INT_MAX &&
             v->valuedouble == floor(v->valuedouble);
        if (ok)
            r->meta_shape[i] = (size_t)v->valuedouble;
    }
    if (!ok || r->meta_shape[3] != 3 || r->meta_shape[2] != (size_t)r->bins)
        return tool_fail(cmd, TOOL_EXIT_USAGE,
                         "%s/meta.json: \"shape\" must be [H, W, %d, 3] (time.bins = %d), as ptpb render writes it",
                         r->path, r->bins, r->bins);
    return 0;
}

static void read_extras(struct render_dir *r, const cJSON *meta)
{
    const cJSON *integ = cJSON_GetObjectItemCaseSensitive(meta, "integrator");
    if (cJSON_IsString(integ))
        snprintf(r->integrator, sizeof r->integrator, "%s", integ->valuestring);
    r->samples_per_pixel = number(meta, "samples_per_pixel", 0.0);
}

static int read_meta(struct render_dir *r, const char *cmd)
{
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/meta.json", r->path);
    char *text;
    size_t size;
    int err = tool_read_file(path, &text, &size);
    if (err)
        return tool_fail(cmd, err == ENOMEM ? 1 : TOOL_EXIT_USAGE, "%s: cannot read meta.json: %s (%s)",
                         r->path, strerror(err), "is it a directory written by ptpb render?");
    cJSON *meta = cJSON_ParseWithLength(text, size);
    free(text);
    if (!cJSON_IsObject(meta)) {
        cJSON_Delete(meta);
        return tool_fail(cmd, TOOL_EXIT_USAGE, "%s: meta.json is not a JSON object", path);
    }
    int rc = read_time_axis(r, meta, cmd);
    if (!rc)
        rc = read_shape(r, meta, cmd);
    if (!rc)
        read_extras(r, meta);
    cJSON_Delete(meta);
    return rc;
}

/* ---------------------------------------------------------------------------------- */
/* transient.npy */

static int read_cube(struct render_dir *r, const char *cmd)
{
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/transient.npy", r->path);
    int ndim;
    size_t shape[8];
    ptpb_error_clear();
    ptpb_status st = ptpb_npy_read_f32(path, &r->cube, &ndim, shape);
    if (st != PTPB_OK)
        return tool_library_error(cmd, st == PTPB_ERR_MEMORY ? 1 : TOOL_EXIT_USAGE);
    const size_t *m = r->meta_shape;
    if (ndim != 4 || shape[0] != m[0] || shape[1] != m[1] || shape[2] != m[2] || shape[3] != m[3]) {
        char got[96] = "";
        size_t len = 0;
        for (int i = 0; i < ndim && i < 8 && len < sizeof got - 24; i++)
            len += (size_t)snprintf(got + len, sizeof got - len, "%s%zu", i ? ", " : "", shape[i]);
        return tool_fail(cmd, TOOL_EXIT_USAGE, "%s: shape (%s) disagrees with meta.json's shape [%zu, %zu, %zu, %zu]",
                         path, got, m[0], m[1], m[2], m[3]);
    }
    if (shape[0] == 0 || shape[1] == 0)
        return tool_fail(cmd, TOOL_EXIT_USAGE, "%s: an empty image (%zu x %zu pixels)", path, shape[1], shape[0]);
    r->height = (int)shape[0];
    r->width = (int)shape[1];
    return 0;
}

/* Identity of DIR/meta.json (device, inode, size, mtime); 0 when it cannot be stat'ed. */
static int meta_identity(const struct render_dir *r, struct stat *sb)
{
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/meta.json", r->path);
    return stat(path, sb) == 0;
}

static int same_file(const struct stat *a, const struct stat *b)
{
    return a->st_dev == b->st_dev && a->st_ino == b->st_ino && a->st_size == b->st_size &&
           a->st_mtim.tv_sec == b->st_mtim.tv_sec && a->st_mtim.tv_nsec == b->st_mtim.tv_nsec;
}

int render_dir_load(struct render_dir *r, const char *dir, const char *cmd)
{
    memset(r, 0, sizeof *r);
    r->path = dir;
    struct stat before, after;
    int known = meta_identity(r, &before);
    int rc = read_meta(r, cmd);
    if (!rc)
        rc = read_cube(r, cmd);
    if (!rc && known && (!meta_identity(r, &after) || !same_file(&before, &after)))
        rc = tool_fail(cmd, 1, "%s: meta.json changed while the render was read (a render writing into it?); "
                       "try again when it has finished", dir);
    if (rc)
        render_dir_fini(r);
    return rc;
}

void render_dir_fini(struct render_dir *r)
{
    ptpb_free(r->cube);
    r->cube = NULL;
}

/* ---------------------------------------------------------------------------------- */
/* Access */

const float *render_dir_pixel(const struct render_dir *r, int x, int y)
{
    return r->cube + ((size_t)y * (size_t)r->width + (size_t)x) * (size_t)r->bins * 3;
}

double render_dir_bin_center(const struct render_dir *r, int bin)
{
    return r->t_min_ns + (bin + 0.5) * r->bin_ns;
}

void render_dir_frame(const struct render_dir *r, int bin, float *out)
{
    size_t n = (size_t)r->width * (size_t)r->height, step = (size_t)r->bins * 3;
    const float *src = r->cube + (size_t)bin * 3;
    float norm = (float)(1.0 / r->bin_ns);
    for (size_t i = 0; i < n; i++, src += step)
        for (int c = 0; c < 3; c++)
            out[3 * i + c] = src[c] * norm;
}

int render_dir_same_axis(const struct render_dir *a, const struct render_dir *b)
{
    double tol = 1e-9 * fmax(a->bins * a->bin_ns, 1e-300);
    return a->bins == b->bins && fabs(a->t_min_ns - b->t_min_ns) <= tol && fabs(a->bin_ns - b->bin_ns) <= tol;
}

static int exact_at(const struct render_dir *r, int d)
{
    double p = pow(10.0, d);
    for (int i = 0; i < r->bins; i++) {
        double c = render_dir_bin_center(r, i);
        if (fabs(round(c * p) / p - c) > 1e-6 * r->bin_ns)
            return 0;
    }
    return 1;
}

int render_dir_time_decimals(const struct render_dir *r)
{
    for (int d = 0; d <= 4; d++)
        if (exact_at(r, d))
            return d;
    int d = (int)ceil(-log10(r->bin_ns)) + 1;
    return d < 1 ? 1 : d > 6 ? 6 : d;
}

/* ---------------------------------------------------------------------------------- */
/* Exposure and labels */

double render_dir_frames_scale(const struct render_dir *r, int n)
{
    size_t total = 0;
    for (int i = 0; i < n; i++)
        total += (size_t)r[i].width * (size_t)r[i].height * (size_t)r[i].bins;
    size_t stride = total > SAMPLE_CAP ? (total + SAMPLE_CAP - 1) / SAMPLE_CAP : 1;
    float *s = malloc((total / stride + 1) * 3 * sizeof(float));
    if (!s)
        return 1.0;
    size_t m = 0, k = 0;
    for (int i = 0; i < n; i++) {
        size_t count = (size_t)r[i].width * (size_t)r[i].height * (size_t)r[i].bins;
        float norm = (float)(1.0 / r[i].bin_ns);
        for (; k < count; k += stride, m++)
            for (int c = 0; c < 3; c++)
                s[3 * m + c] = r[i].cube[3 * k + c] * norm;
        k -= count;
    }
    double scale = ptpb_tonemap_auto_scale(s, m, 3, RENDER_DIR_PERCENTILE);
    free(s);
    return scale;
}

/* The last path component of dir without trailing slashes ("out/demo/" -> "demo"). */
static void dir_name(const char *dir, char *out, size_t size)
{
    size_t len = strlen(dir);
    while (len > 1 && dir[len - 1] == '/')
        len--;
    size_t start = len;
    while (start > 0 && dir[start - 1] != '/')
        start--;
    size_t n = len - start;
    int dots = (n == 1 && dir[start] == '.') || (n == 2 && strncmp(dir + start, "..", 2) == 0);
    char real[PATH_MAX];
    if ((n == 0 || dots) && realpath(dir, real) && strcmp(real, "/") != 0) {
        dir_name(real, out, size);
        return;
    }
    if (n == 0 || dots)
        snprintf(out, size, "render");
    else
        snprintf(out, size, "%.*s", (int)n, dir + start);
}

int render_dir_set_labels(struct render_dir *r, int n, const char *labels, const char *cmd)
{
    for (int i = 0; i < n; i++)
        dir_name(r[i].path, r[i].label, sizeof r[i].label);
    if (!labels)
        return 0;
    const char *p = labels;
    for (int i = 0; i < n; i++) {
        size_t len = strcspn(p, ",");
        if (len == 0 || (i < n - 1 && p[len] != ','))
            return tool_usage_error(cmd, "--labels: expected %d comma-separated names, got '%s'", n, labels);
        snprintf(r[i].label, sizeof r[i].label, "%.*s", (int)len, p);
        p += len + (p[len] == ',');
    }
    if (*p || p[-1] == ',')
        return tool_usage_error(cmd, "--labels: expected %d comma-separated names, got '%s'", n, labels);
    return 0;
}
