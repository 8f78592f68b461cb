/* cmd_view.c - `ptpb view DIR`: one self-contained HTML file to look at a transient render
 * in a browser, from file:// without a server: the frames with a time slider and a play
 * button, an exposure control, the steady image beside them, and a click on a pixel
 * plots its temporal profile. The page's layout and script are in view_page.c.
 *
 * Data: the frames (bin / bin width, the mean radiance over the bin) as uint16 codes on
 * a log scale of `STOPS` stops below the cube's maximum M: code 0 is zero (or negative,
 * or non-finite), else code = 1 + round(65534 (log2(v / M) / STOPS + 1)), clamped to
 * 1 .. 65535, so a value is kept to 2^(STOPS / 65534) - 1 = 0.034 % and values below
 * M 2^-STOPS are raised to it. Stored (T, H, W, 3), little-endian, base64. When the file
 * would exceed --max-mb (default 20 MB), the image is downsampled by the smallest
 * integer factor f that fits (block means, partial blocks at the edges averaged over
 * their pixels), and the page says so. steady.png is embedded as is when it takes at
 * most a quarter of the budget, else the page shows the sum of the bins.
 *
 * Exposure in the page: sRGB(2^EV x auto_scale x value), auto_scale = 1 / the 99.5th
 * percentile of the channel maxima of the non-zero values of all frames, as for ptpb
 * render's PNGs. The file is written under a temporary name and renamed. */
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "commands.h"
#include "ptpb.h"
#include "render_dir.h"
#include "tool.h"
#include "view_page.h"

#define CMD "view"
#define STOPS 32
#define META_RESERVE 4096 /* bytes for the #meta element and the tags around the data */

const char cmd_view_usage[] =
    "usage: ptpb view DIR [options]\n"
    "\n"
    "Write a self-contained HTML viewer of a render (one file, no external resources; open\n"
    "it from file:// in a browser): frames with a time slider and a play button, an\n"
    "exposure control, the steady image beside them, and a click on a pixel plots its\n"
    "temporal profile (mean radiance over each bin, R, G, B). The frames are stored\n"
    "log-encoded in 16 bits (0.034 % steps); an image that would make the file larger than\n"
    "the limit is downsampled by an integer factor (block means), as the page says.\n"
    "Open VIEW.html#selftest to run the page's self-test.\n"
    "\n"
    "options:\n"
    "  -o, --output FILE     output HTML file (default DIR/view.html)\n"
    "  --max-mb N            size limit of the file in MB (10^6 bytes), N >= 0.03 (default\n"
    "                        20); the page without data takes about 0.02 MB\n"
    "  -h, --help            show this help\n"
    "\n"
    "Exit status: 0 done, 1 write failure, 2 bad option or render directory.\n";

enum { OPT_OUTPUT = 1, OPT_MAX_MB, OPT_HELP };

static const struct tool_option options[] = {
    {"--output", "-o", 1, OPT_OUTPUT},
    {"--max-mb", NULL, 1, OPT_MAX_MB},
    {"--help", "-h", 0, OPT_HELP},
    {NULL, NULL, 0, 0},
};

struct view_cli {
    const char *dir, *out;
    double max_mb;
    int help;
};

/* The cube as the page stores it. */
struct encoded {
    int f, w, h, bins;  /* downsampling factor, stored size */
    float *v;           /* (T, h, w, 3) mean radiance over the bin */
    double max, auto_scale;
    uint8_t *bytes;     /* little-endian uint16 codes, 2 * n */
    size_t n;           /* values: bins * h * w * 3 */
};

/* ---------------------------------------------------------------------------------- */
/* Command line */

static int take_option(void *ctx, int id, const char *v)
{
    struct view_cli *c = ctx;
    switch (id) {
    case OPT_OUTPUT:
        if (!*v)
            return tool_usage_error(CMD, "--output: expected a file name, got ''");
        c->out = v;
        return 0;
    case OPT_MAX_MB:
        if (!tool_parse_double(v, &c->max_mb) || c->max_mb < 0.03)
            return tool_usage_error(CMD, "--max-mb: expected a number of MB >= 0.03, got '%s'", v);
        return 0;
    default: c->help = 1; return 0;
    }
}

/* The positional render directory. */
static int take_dir(void *ctx, const char *v)
{
    struct view_cli *c = ctx;
    return tool_take_dir(CMD, &c->dir, v);
}

static int parse(struct view_cli *c, int argc, char **argv)
{
    memset(c, 0, sizeof *c);
    c->max_mb = 20.0;
    struct tool_args a;
    tool_args_init(&a, CMD, argc, argv);
    int rc = tool_parse_all(&a, options, take_option, take_dir, c, &c->help);
    if (!rc && !c->help && !c->dir)
        return tool_usage_error(CMD, "missing render directory DIR");
    return rc;
}

/* ---------------------------------------------------------------------------------- */
/* Encoding */

static size_t base64_size(size_t bytes)
{
    return (bytes + 2) / 3 * 4;
}

/* The smallest downsampling factor whose page fits in budget bytes. */
static int choose_factor(const struct render_dir *r, double budget)
{
    for (int f = 1;; f++) {
        size_t w = (size_t)(r->width + f - 1) / (size_t)f, h = (size_t)(r->height + f - 1) / (size_t)f;
        double size = (double)base64_size(w * h * (size_t)r->bins * 6);
        if (size <= budget || (w == 1 && h == 1))
            return f;
    }
}

/* The mean of the f x f block (bx, by) of bin t, divided by the bin width. */
static void block_mean(const struct render_dir *r, int f, int bx, int by, int t, float out[3])
{
    double sum[3] = {0, 0, 0};
    int count = 0;
    for (int y = by * f; y < (by + 1) * f && y < r->height; y++)
        for (int x = bx * f; x < (bx + 1) * f && x < r->width; x++, count++)
            for (int c = 0; c < 3; c++)
                sum[c] += render_dir_pixel(r, x, y)[3 * t + c];
    for (int c = 0; c < 3; c++)
        out[c] = (float)(sum[c] / count / r->bin_ns);
}

static int downsample(struct encoded *e, const struct render_dir *r)
{
    e->w = (r->width + e->f - 1) / e->f;
    e->h = (r->height + e->f - 1) / e->f;
    e->bins = r->bins;
    e->n = (size_t)e->bins * (size_t)e->h * (size_t)e->w * 3;
    e->v = malloc(e->n * sizeof(float));
    if (!e->v)
        return -1;
    float *out = e->v;
    for (int t = 0; t < e->bins; t++)
        for (int y = 0; y < e->h; y++)
            for (int x = 0; x < e->w; x++, out += 3)
                block_mean(r, e->f, x, y, t, out);
    return 0;
}

static unsigned code_of(float v, double max)
{
    if (!(v > 0.0f) || !isfinite(v))
        return 0;
    double c = 1.0 + floor(65534.0 * (log2(v / max) / STOPS + 1.0) + 0.5);
    return c < 1.0 ? 1u : c > 65535.0 ? 65535u : (unsigned)c;
}

static int encode(struct encoded *e)
{
    e->max = 0.0;
    for (size_t i = 0; i < e->n; i++)
        if (isfinite(e->v[i]) && e->v[i] > e->max)
            e->max = e->v[i];
    if (!(e->max > 0.0))
        e->max = 1.0;
    e->auto_scale = ptpb_tonemap_auto_scale(e->v, e->n / 3, 3, RENDER_DIR_PERCENTILE);
    e->bytes = malloc(e->n * 2);
    if (!e->bytes)
        return -1;
    for (size_t i = 0; i < e->n; i++) {
        unsigned c = code_of(e->v[i], e->max);
        e->bytes[2 * i] = (uint8_t)(c & 255u);
        e->bytes[2 * i + 1] = (uint8_t)(c >> 8);
    }
    return 0;
}

static void encoded_fini(struct encoded *e)
{
    free(e->v);
    free(e->bytes);
}

/* ---------------------------------------------------------------------------------- */
/* The page */

static cJSON *page_meta(const struct render_dir *r, const struct encoded *e, const struct view_cli *c,
                        const char *steady_note)
{
    cJSON *m = cJSON_CreateObject();
    cJSON_AddStringToObject(m, "name", r->label);
    cJSON_AddNumberToObject(m, "width", e->w);
    cJSON_AddNumberToObject(m, "height", e->h);
    cJSON_AddNumberToObject(m, "bins", e->bins);
    cJSON_AddNumberToObject(m, "t_min_ns", r->t_min_ns);
    cJSON_AddNumberToObject(m, "bin_width_ns", r->bin_ns);
    cJSON_AddNumberToObject(m, "time_decimals", render_dir_time_decimals(r));
    cJSON_AddNumberToObject(m, "max", e->max);
    cJSON_AddNumberToObject(m, "stops", STOPS);
    cJSON_AddNumberToObject(m, "auto_scale", e->auto_scale);
    cJSON_AddNumberToObject(m, "percentile", RENDER_DIR_PERCENTILE);
    cJSON_AddNumberToObject(m, "downsample", e->f);
    cJSON_AddNumberToObject(m, "full_width", r->width);
    cJSON_AddNumberToObject(m, "full_height", r->height);
    cJSON_AddNumberToObject(m, "max_mb", c->max_mb);
    cJSON_AddBoolToObject(m, "unwarp", r->unwarp);
    cJSON_AddStringToObject(m, "integrator", r->integrator);
    cJSON_AddNumberToObject(m, "samples_per_pixel", r->samples_per_pixel);
    cJSON_AddStringToObject(m, "steady_note", steady_note);
    return m;
}

/* JSON inside <script>: "</" written as "<\/" so no "</script>" can end it early. */
static void put_json(struct tool_buf *b, const char *json)
{
    for (const char *p = json; *p; p++) {
        if (p[0] == '<' && p[1] == '/')
            tool_buf_puts(b, "<\\");
        else
            tool_buf_append(b, p, 1);
    }
}

static int put_meta(struct tool_buf *b, const struct render_dir *r, const struct encoded *e,
                    const struct view_cli *c, const char *steady_note)
{
    cJSON *m = page_meta(r, e, c, steady_note);
    char *json = m ? cJSON_PrintUnformatted(m) : NULL;
    cJSON_Delete(m);
    if (!json)
        return -1;
    tool_buf_puts(b, "<script id=\"meta\" type=\"application/json\">");
    put_json(b, json);
    tool_buf_puts(b, "</script>\n");
    free(json);
    return 0;
}

static int build_page(struct tool_buf *b, const struct render_dir *r, const struct encoded *e,
                      const struct view_cli *c, const char *steady, size_t steady_size)
{
    const char *note = steady ? "" : "steady.png is missing or too large to embed: the steady image shown is the "
                                     "sum of the bins.";
    tool_buf_puts(b, view_page_head);
    if (put_meta(b, r, e, c, note))
        return -1;
    tool_buf_puts(b, "<script id=\"cube\" type=\"application/octet-stream\">");
    tool_buf_base64(b, e->bytes, e->n * 2);
    tool_buf_puts(b, "</script>\n");
    if (steady) {
        tool_buf_puts(b, "<script id=\"steadypng\" type=\"text/plain\">");
        tool_buf_base64(b, steady, steady_size);
        tool_buf_puts(b, "</script>\n");
    }
    tool_buf_puts(b, "<script>\n");
    tool_buf_puts(b, view_page_script);
    tool_buf_puts(b, "</script>\n</body>\n</html>\n");
    return b->failed ? -1 : 0;
}

/* ---------------------------------------------------------------------------------- */
/* Driver */

/* steady.png's bytes when present and small enough (else NULL). */
static char *read_steady(const char *dir, double budget, size_t *size)
{
    char path[PATH_MAX], *data;
    snprintf(path, sizeof path, "%s/steady.png", dir);
    if (tool_read_file(path, &data, size))
        return NULL;
    if ((double)base64_size(*size) > budget / 4) {
        free(data);
        return NULL;
    }
    return data;
}

static int write_view(const struct render_dir *r, const struct view_cli *c, const char *out)
{
    double budget = c->max_mb * 1e6 - (double)(strlen(view_page_head) + strlen(view_page_script) + META_RESERVE);
    size_t steady_size = 0;
    char *steady = read_steady(r->path, budget, &steady_size);
    struct encoded e = {0};
    e.f = choose_factor(r, budget - (steady ? (double)base64_size(steady_size) : 0.0));
    struct tool_buf b = {0};
    int rc = downsample(&e, r) || encode(&e) || build_page(&b, r, &e, c, steady, steady_size)
                 ? tool_fail(CMD, 1, "out of memory building %s", out)
                 : 0;
    ptpb_error_clear();
    if (!rc && ptpb_file_write_atomic(out, b.data, b.len) != PTPB_OK)
        rc = tool_library_error(CMD, 1);
    if (!rc)
        printf("wrote %s (%.0f kB; %d x %d pixels%s, %d bins; open it in a browser)\n", out, (double)b.len / 1e3,
               e.w, e.h, e.f > 1 ? ", downsampled" : "", e.bins);
    free(b.data);
    free(steady);
    encoded_fini(&e);
    return rc;
}

int cmd_view(int argc, char **argv)
{
    struct view_cli c;
    int rc = parse(&c, argc, argv);
    if (tool_parsed(rc, c.help, cmd_view_usage))
        return rc;
    struct render_dir r;
    rc = render_dir_load(&r, c.dir, CMD);
    if (rc)
        return rc;
    render_dir_set_labels(&r, 1, NULL, CMD);
    char out[PATH_MAX];
    if (c.out)
        snprintf(out, sizeof out, "%s", c.out);
    else
        snprintf(out, sizeof out, "%s/view.html", c.dir);
    rc = write_view(&r, &c, out);
    render_dir_fini(&r);
    return rc;
}
