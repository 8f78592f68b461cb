/* cmd_backproject.c - `ptpb backproject DIR`: filtered back-projection of an nlos capture
 * (a render with camera type "nlos", single or confocal) onto a voxel grid.
 *
 * Back-projection (Velten et al. 2012): every voxel p sums, over the sensor points s (film
 * pixel x, y = the grid's cell centre, which is on the wall within 1 mm) with their laser
 * spot l (confocal: l = s; single: the spot), the capture H(s, t) (RGB summed) at the
 * time of the path l -> p -> s: t = eta (|l - p| + |p - s|) / c, plus the two device legs
 * when the capture timed them (first_and_last_legs), linearly interpolated between bin
 * centres. The filter is the usual one for FBP: the negative second difference along the
 * depth axis (the world axis closest to the wall's normal, u x v), -(V[k-1] - 2V[k] +
 * V[k+1]), zero on the first and last depth slice. Writes the filtered volume (float32,
 * (Nx, Ny, Nz), voxel centres at min + (i + 1/2) voxel) as PREFIX.npy, and the maximum
 * over depth of its positive part as PREFIX_mip.png (the other two axes, in x, y, z
 * order: columns the first, rows the second, increasing upwards), and prints the maximum
 * and the centroid of the voxels above half of it (the found object). The geometry comes from
 * meta.json's "nlos" block (src/output/outputs.c). Cost: voxels x sensor points. */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "commands.h"
#include "ptpb.h"
#include "render_dir.h"
#include "tool.h"

#define CMD "backproject"
#define C_M_PER_NS 0.299792458
#define MAX_VOXELS (1L << 27)

const char cmd_backproject_usage[] =
    "usage: ptpb backproject DIR --bounds XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX [options]\n"
    "\n"
    "Filtered back-projection of an nlos capture (a render with camera type \"nlos\",\n"
    "single or confocal scan) onto a voxel grid: each voxel sums the capture at the time\n"
    "of flight laser spot -> voxel -> sensor point, then a Laplacian filter along the depth\n"
    "axis (the axis closest to the wall's normal). Writes the filtered volume as .npy\n"
    "(float32, shape (Nx, Ny, Nz)) and its maximum-intensity projection along depth as PNG,\n"
    "and prints where the maximum is.\n"
    "\n"
    "options:\n"
    "  --bounds X0,Y0,Z0,X1,Y1,Z1  the volume, metres (required)\n"
    "  --voxel SIZE                voxel edge, metres (default 0.02)\n"
    "  -o, --output PREFIX         PREFIX.npy and PREFIX_mip.png (default DIR/backprojection)\n"
    "  -h, --help                  show this help\n"
    "\n"
    "Exit status: 0 done, 1 write failure or out of memory, 2 bad option or directory.\n";

enum { OPT_BOUNDS = 1, OPT_VOXEL, OPT_OUTPUT, OPT_HELP };

static const struct tool_option options[] = {
    {"--bounds", NULL, 1, OPT_BOUNDS},
    {"--voxel", NULL, 1, OPT_VOXEL},
    {"--output", "-o", 1, OPT_OUTPUT},
    {"--help", "-h", 0, OPT_HELP},
    {NULL, NULL, 0, 0},
};

struct bp_cli {
    const char *dir, *out;
    double lo[3], hi[3], voxel;
    int have_bounds, help;
};

static int parse_bounds(struct bp_cli *c, const char *v)
{
    char buf[256];
    snprintf(buf, sizeof buf, "%s", v);
    int n = 0;
    double d[6];
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        if (n == 6 || !tool_parse_double(tok, &d[n]))
            n = 7;
        if (n == 7)
            break;
        n++;
    }
    if (n != 6 || !(d[0] < d[3] && d[1] < d[4] && d[2] < d[5]))
        return tool_usage_error(CMD, "--bounds: expected XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX (metres, min < max), got '%s'",
                                v);
    for (int i = 0; i < 3; i++)
        c->lo[i] = d[i], c->hi[i] = d[i + 3];
    c->have_bounds = 1;
    return 0;
}

static int take_option(void *ctx, int id, const char *v)
{
    struct bp_cli *c = ctx;
    switch (id) {
    case OPT_BOUNDS: return parse_bounds(c, v);
    case OPT_VOXEL:
        if (!tool_parse_double(v, &c->voxel) || !(c->voxel > 0) || !isfinite(c->voxel))
            return tool_usage_error(CMD, "--voxel: expected a size in metres > 0, got '%s'", v);
        return 0;
    case OPT_OUTPUT:
        if (!*v)
            return tool_usage_error(CMD, "--output: expected a file prefix, got ''");
        c->out = v;
        return 0;
    default: c->help = 1; return 0;
    }
}

static int take_dir(void *ctx, const char *v)
{
    struct bp_cli *c = ctx;
    return tool_take_dir(CMD, &c->dir, v);
}

static int parse(struct bp_cli *c, int argc, char **argv)
{
    memset(c, 0, sizeof *c);
    c->voxel = 0.02;
    struct tool_args a;
    tool_args_init(&a, CMD, argc, argv);
    int rc = tool_parse_all(&a, options, take_option, take_dir, c, &c->help);
    if (rc || c->help)
        return rc;
    if (!c->dir)
        return tool_usage_error(CMD, "missing render directory DIR");
    if (!c->have_bounds)
        return tool_usage_error(CMD, "missing --bounds XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX");
    return 0;
}

/* ---------------------------------------------------------------- the capture's geometry */

struct capture {
    int confocal, legs, sx, sy;
    double sensor_origin[3], laser_origin[3], spot[3], center[3], u[3], v[3], size[2], eta;
};

static int read_vec(const cJSON *o, const char *key, int n, double *out)
{
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsArray(a) || cJSON_GetArraySize(a) != n)
        return 0;
    int i = 0;
    for (const cJSON *e = a->child; e; e = e->next, i++) {
        if (!cJSON_IsNumber(e))
            return 0;
        out[i] = e->valuedouble;
    }
    return 1;
}

static int read_nlos(const cJSON *n, struct capture *c)
{
    const cJSON *scan = cJSON_GetObjectItemCaseSensitive(n, "scan");
    const cJSON *legs = cJSON_GetObjectItemCaseSensitive(n, "first_and_last_legs");
    const cJSON *eta = cJSON_GetObjectItemCaseSensitive(n, "front_eta");
    const cJSON *g = cJSON_GetObjectItemCaseSensitive(n, "grid");
    double res[2];
    if (!cJSON_IsString(scan) || !cJSON_IsBool(legs) || !cJSON_IsNumber(eta) || !cJSON_IsObject(g))
        return 0;
    c->confocal = strcmp(scan->valuestring, "confocal") == 0;
    c->legs = cJSON_IsTrue(legs);
    c->eta = eta->valuedouble;
    if (!c->confocal && !read_vec(n, "laser_spot", 3, c->spot))
        return 0;
    if (!read_vec(n, "sensor_origin", 3, c->sensor_origin) || !read_vec(n, "laser_origin", 3, c->laser_origin) ||
        !read_vec(g, "center", 3, c->center) || !read_vec(g, "u", 3, c->u) || !read_vec(g, "v", 3, c->v) ||
        !read_vec(g, "size", 2, c->size) || !read_vec(g, "resolution", 2, res))
        return 0;
    c->sx = (int)res[0], c->sy = (int)res[1];
    return 1;
}

static int load_capture(const char *dir, struct capture *c)
{
    char path[PATH_MAX], *text;
    size_t size;
    snprintf(path, sizeof path, "%s/meta.json", dir);
    if (tool_read_file(path, &text, &size))
        return tool_fail(CMD, TOOL_EXIT_USAGE, "%s: cannot read meta.json", dir);
    cJSON *meta = cJSON_ParseWithLength(text, size);
    free(text);
    const cJSON *n = cJSON_GetObjectItemCaseSensitive(meta, "nlos");
    int ok = cJSON_IsObject(n) && read_nlos(n, c);
    cJSON_Delete(meta);
    if (!ok)
        return tool_fail(CMD, TOOL_EXIT_USAGE,
                         "%s/meta.json: no \"nlos\" block (not a render with camera type \"nlos\"?)", dir);
    return 0;
}

static double dist(const double *a, const double *b)
{
    double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
    return sqrt(x * x + y * y + z * z);
}

static void sensor_point(const struct capture *c, int x, int y, double *s)
{
    double a = ((x + 0.5) / c->sx - 0.5) * c->size[0], b = ((y + 0.5) / c->sy - 0.5) * c->size[1];
    for (int i = 0; i < 3; i++)
        s[i] = c->center[i] + a * c->u[i] + b * c->v[i];
}

/* ---------------------------------------------------------------- back-projection */

struct volume {
    int n[3];
    double lo[3], voxel;
    float *v; /* (Nx, Ny, Nz), C order */
};

/* One sensor point's capture (RGB summed, T bins) into every voxel. */
static void splat(struct volume *vol, const struct render_dir *r, const struct capture *c, int x, int y,
                  float *h)
{
    double s[3], l[3];
    sensor_point(c, x, y, s);
    memcpy(l, c->confocal ? s : c->spot, sizeof l);
    const float *px = render_dir_pixel(r, x, y);
    for (int t = 0; t < r->bins; t++)
        h[t] = px[3 * t] + px[3 * t + 1] + px[3 * t + 2];
    double extra = c->legs ? c->eta * (dist(c->laser_origin, l) + dist(s, c->sensor_origin)) : 0.0;
#pragma omp parallel for schedule(static)
    for (int i = 0; i < vol->n[0]; i++)
        for (int j = 0; j < vol->n[1]; j++)
            for (int k = 0; k < vol->n[2]; k++) {
                double p[3] = {vol->lo[0] + (i + 0.5) * vol->voxel, vol->lo[1] + (j + 0.5) * vol->voxel,
                               vol->lo[2] + (k + 0.5) * vol->voxel};
                double opl = c->eta * (dist(l, p) + dist(p, s)) + extra;
                double fb = (opl / C_M_PER_NS - r->t_min_ns) / r->bin_ns - 0.5;
                int b0 = (int)floor(fb);
                double w = fb - b0;
                double val = (b0 >= 0 && b0 < r->bins ? (1 - w) * h[b0] : 0) +
                             (b0 + 1 >= 0 && b0 + 1 < r->bins ? w * h[b0 + 1] : 0);
                vol->v[((size_t)i * vol->n[1] + j) * vol->n[2] + k] += (float)val;
            }
}

static size_t index3(const struct volume *v, const int *ijk)
{
    return ((size_t)ijk[0] * v->n[1] + ijk[1]) * v->n[2] + ijk[2];
}

/* -(second difference) along axis d, in place through a copy; 0 on the end slices. */
static int laplacian(struct volume *vol, int d)
{
    size_t total = (size_t)vol->n[0] * vol->n[1] * vol->n[2];
    float *src = malloc(total * sizeof *src);
    if (!src)
        return -1;
    memcpy(src, vol->v, total * sizeof *src);
    int ijk[3];
    for (ijk[0] = 0; ijk[0] < vol->n[0]; ijk[0]++)
        for (ijk[1] = 0; ijk[1] < vol->n[1]; ijk[1]++)
            for (ijk[2] = 0; ijk[2] < vol->n[2]; ijk[2]++) {
                size_t at = index3(vol, ijk);
                if (ijk[d] == 0 || ijk[d] == vol->n[d] - 1) {
                    vol->v[at] = 0;
                    continue;
                }
                int a[3] = {ijk[0], ijk[1], ijk[2]}, b[3] = {ijk[0], ijk[1], ijk[2]};
                a[d]--, b[d]++;
                vol->v[at] = -(src[index3(vol, a)] - 2 * src[at] + src[index3(vol, b)]);
            }
    free(src);
    return 0;
}

static int depth_axis(const struct capture *c)
{
    double n[3] = {c->u[1] * c->v[2] - c->u[2] * c->v[1], c->u[2] * c->v[0] - c->u[0] * c->v[2],
                   c->u[0] * c->v[1] - c->u[1] * c->v[0]};
    int d = 0;
    for (int i = 1; i < 3; i++)
        if (fabs(n[i]) > fabs(n[d]))
            d = i;
    return d;
}

/* The MIP along d of the positive part, tone-mapped grey; also the voxel of the maximum. */
static int write_mip(const struct volume *vol, int d, const char *path, int *best)
{
    int a = d == 0 ? 1 : 0, b = d == 2 ? 1 : 2, w = vol->n[a], h = vol->n[b];
    float *m = calloc((size_t)w * h, sizeof *m);
    uint8_t *rgb = malloc((size_t)w * h * 3);
    if (!m || !rgb) {
        free(m), free(rgb);
        return tool_fail(CMD, 1, "out of memory");
    }
    float top = 0;
    int ijk[3];
    for (ijk[0] = 0; ijk[0] < vol->n[0]; ijk[0]++)
        for (ijk[1] = 0; ijk[1] < vol->n[1]; ijk[1]++)
            for (ijk[2] = 0; ijk[2] < vol->n[2]; ijk[2]++) {
                float v = vol->v[index3(vol, ijk)];
                float *cell = &m[(size_t)(h - 1 - ijk[b]) * w + ijk[a]];
                if (v > *cell)
                    *cell = v;
                if (v > top) {
                    top = v;
                    memcpy(best, ijk, sizeof ijk);
                }
            }
    for (size_t i = 0; i < (size_t)w * h; i++) {
        uint8_t g = (uint8_t)lrint(top > 0 ? 255.0 * m[i] / top : 0.0);
        rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = g;
    }
    ptpb_error_clear();
    int rc = ptpb_png_write_rgb8(path, rgb, w, h) == PTPB_OK ? 0 : tool_library_error(CMD, 1);
    free(m), free(rgb);
    return rc;
}

/* The centroid (metres) of the voxels above half the maximum, weighted by their values:
 * where a reconstruction puts a hidden object. */
static void centroid_half_max(const struct volume *vol, const int *best, double *out)
{
    int b[3] = {best[0], best[1], best[2]};
    float half = 0.5f * vol->v[index3(vol, b)];
    double sum = 0, acc[3] = {0, 0, 0};
    int ijk[3];
    for (ijk[0] = 0; ijk[0] < vol->n[0]; ijk[0]++)
        for (ijk[1] = 0; ijk[1] < vol->n[1]; ijk[1]++)
            for (ijk[2] = 0; ijk[2] < vol->n[2]; ijk[2]++) {
                float v = vol->v[index3(vol, ijk)];
                if (!(v > half))
                    continue;
                sum += v;
                for (int i = 0; i < 3; i++)
                    acc[i] += v * (vol->lo[i] + (ijk[i] + 0.5) * vol->voxel);
            }
    for (int i = 0; i < 3; i++)
        out[i] = sum > 0 ? acc[i] / sum : NAN;
}

static int run(const struct bp_cli *cli, const struct render_dir *r, const struct capture *c)
{
    if (r->width != c->sx || r->height != c->sy)
        return tool_fail(CMD, TOOL_EXIT_USAGE, "%s: transient.npy is %d x %d pixels, the nlos grid %d x %d", cli->dir,
                         r->width, r->height, c->sx, c->sy);
    struct volume vol;
    long total = 1;
    for (int i = 0; i < 3; i++) {
        vol.n[i] = (int)ceil((cli->hi[i] - cli->lo[i]) / cli->voxel - 1e-9);
        vol.lo[i] = cli->lo[i];
        total *= vol.n[i];
        if (total > MAX_VOXELS)
            return tool_fail(CMD, TOOL_EXIT_USAGE, "--voxel %g: too many voxels (more than %ld)", cli->voxel,
                             MAX_VOXELS);
    }
    vol.voxel = cli->voxel;
    vol.v = calloc((size_t)total, sizeof *vol.v);
    float *h = malloc(sizeof *h * (size_t)r->bins);
    if (!vol.v || !h) {
        free(vol.v), free(h);
        return tool_fail(CMD, 1, "out of memory");
    }
    for (int y = 0; y < c->sy; y++)
        for (int x = 0; x < c->sx; x++)
            splat(&vol, r, c, x, y, h);
    free(h);
    int d = depth_axis(c), best[3] = {0, 0, 0}, rc = laplacian(&vol, d) ? tool_fail(CMD, 1, "out of memory") : 0;
    char npy[PATH_MAX], png[PATH_MAX];
    char prefix[PATH_MAX - 16];
    snprintf(prefix, sizeof prefix, "%s", cli->out ? cli->out : "");
    if (!cli->out)
        snprintf(prefix, sizeof prefix, "%s/backprojection", cli->dir);
    snprintf(npy, sizeof npy, "%s.npy", prefix);
    snprintf(png, sizeof png, "%s_mip.png", prefix);
    size_t shape[3] = {(size_t)vol.n[0], (size_t)vol.n[1], (size_t)vol.n[2]};
    ptpb_error_clear();
    if (!rc && ptpb_npy_write_f32(npy, vol.v, 3, shape) != PTPB_OK)
        rc = tool_library_error(CMD, 1);
    if (!rc)
        rc = write_mip(&vol, d, png, best);
    double cen[3];
    centroid_half_max(&vol, best, cen);
    if (!rc) {
        printf("wrote %s (%d x %d x %d voxels of %g m, filtered along %c) and %s\n", npy, vol.n[0], vol.n[1],
               vol.n[2], vol.voxel, "xyz"[d], png);
        printf("maximum at (%.4f, %.4f, %.4f) m; centroid above half the maximum at (%.4f, %.4f, %.4f) m\n",
               vol.lo[0] + (best[0] + 0.5) * vol.voxel, vol.lo[1] + (best[1] + 0.5) * vol.voxel,
               vol.lo[2] + (best[2] + 0.5) * vol.voxel, cen[0], cen[1], cen[2]);
    }
    free(vol.v);
    return rc;
}

int cmd_backproject(int argc, char **argv)
{
    struct bp_cli cli;
    int rc = parse(&cli, argc, argv);
    if (tool_parsed(rc, cli.help, cmd_backproject_usage))
        return rc;
    struct capture c;
    if ((rc = load_capture(cli.dir, &c)) != 0)
        return rc;
    struct render_dir r;
    if ((rc = render_dir_load(&r, cli.dir, CMD)) != 0)
        return rc;
    rc = run(&cli, &r, &c);
    render_dir_fini(&r);
    return rc;
}
