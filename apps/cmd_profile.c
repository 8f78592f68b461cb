/* cmd_profile.c - `ptpb profile DIR [DIR2 ...] --pixel x,y`: the temporal profile of one
 * pixel of one or several renders, as a CSV table and a PNG line plot.
 *
 * Values: the pixel's mean radiance over each bin, bin value / bin width
 * (W sr^-1 m^-2), for R, G, B and the luminance 0.2126 R + 0.7152 G + 0.0722 B (Rec. 709
 * / sRGB primaries). CSV: a header line, then one row per bin: t_ns (the bin centre),
 * then NAME_r, NAME_g, NAME_b, NAME_lum per render. Renders whose time axes differ each
 * get their own NAME_t_ns column instead of the shared t_ns, and rows beyond a render's
 * bin count leave its cells empty. Plot: one curve per render (luminance, or the
 * channel --channel picks), one colour each, axes in ns and a legend. */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "font.h"
#include "plot.h"
#include "ptpb.h"
#include "raster.h"
#include "render_dir.h"
#include "tool.h"

#define CMD "profile"
#define MAX_RENDERS 8

const char cmd_profile_usage[] =
    "usage: ptpb profile DIR [DIR2 ...] --pixel X,Y [options]\n"
    "\n"
    "Write the temporal profile of pixel (X, Y) (column X, row Y from the top) of one or\n"
    "several renders (directories written by ptpb render) as PREFIX.csv and PREFIX.png.\n"
    "Values are the mean radiance over each bin, bin value / bin width (W sr^-1 m^-2).\n"
    "CSV columns: t_ns (bin centre), then NAME_r, NAME_g, NAME_b, NAME_lum per render\n"
    "(lum = 0.2126 R + 0.7152 G + 0.0722 B). The plot draws one curve per render.\n"
    "\n"
    "options:\n"
    "  --pixel X,Y           the pixel (required)\n"
    "  -o, --output PREFIX   output file prefix (default DIR/profile_xX_yY of the first DIR)\n"
    "  --labels A,B,...      names of the renders (default: the directory names)\n"
    "  --channel C           what the plot shows: lum (default), r, g or b\n"
    "  --size WxH            plot size in pixels (default 800x500)\n"
    "  -h, --help            show this help\n"
    "\n"
    "Exit status: 0 done, 1 write failure, 2 bad option, render directory or pixel.\n";

enum { OPT_PIXEL = 1, OPT_OUTPUT, OPT_LABELS, OPT_CHANNEL, OPT_SIZE, OPT_HELP };

static const struct tool_option options[] = {
    {"--pixel", NULL, 1, OPT_PIXEL},
    {"--output", "-o", 1, OPT_OUTPUT},
    {"--labels", NULL, 1, OPT_LABELS},
    {"--channel", NULL, 1, OPT_CHANNEL},
    {"--size", NULL, 1, OPT_SIZE},
    {"--help", "-h", 0, OPT_HELP},
    {NULL, NULL, 0, 0},
};

static const char *const channel_names[4] = {"r", "g", "b", "lum"};


struct profile_cli {
    const char *dirs[MAX_RENDERS];
    int n_dirs;
    int x, y, have_pixel;
    const char *prefix, *labels;
    int channel; /* 0 r, 1 g, 2 b, 3 lum */
    int width, height;
    int help;
};

struct profile {
    struct render_dir r[MAX_RENDERS];
    int n;
    double *v[MAX_RENDERS]; /* bins * 4: r, g, b, lum per bin */
    double *t[MAX_RENDERS]; /* bin centres, ns */
};

/* ---------------------------------------------------------------------------------- */
/* Command line */

static int take_channel(struct profile_cli *c, const char *v)
{
    for (int i = 0; i < 4; i++)
        if (strcmp(v, channel_names[i]) == 0) {
            c->channel = i;
            return 0;
        }
    return tool_usage_error(CMD, "--channel: expected lum, r, g or b, got '%s'", v);
}

static int take_size(struct profile_cli *c, const char *v)
{
    char *end;
    long w = strtol(v, &end, 10), h = *end == 'x' ? strtol(end + 1, &end, 10) : 0;
    if (*end || w < 200 || h < 150 || w > 8192 || h > 8192)
        return tool_usage_error(CMD, "--size: expected WxH with 200 <= W <= 8192, 150 <= H <= 8192, got '%s'", v);
    c->width = (int)w;
    c->height = (int)h;
    return 0;
}

static int take_option(void *ctx, int id, const char *v)
{
    struct profile_cli *c = ctx;
    switch (id) {
    case OPT_PIXEL:
        if (!tool_parse_pair(v, &c->x, &c->y))
            return tool_usage_error(CMD, "--pixel: expected X,Y (non-negative integers), got '%s'", v);
        c->have_pixel = 1;
        return 0;
    case OPT_OUTPUT:
        if (!*v)
            return tool_usage_error(CMD, "--output: expected a file prefix, got ''");
        c->prefix = v;
        return 0;
    case OPT_LABELS: c->labels = v; return 0;
    case OPT_CHANNEL: return take_channel(c, v);
    case OPT_SIZE: return take_size(c, v);
    default: c->help = 1; return 0;
    }
}

/* The positional render directory. */
static int take_dir(void *ctx, const char *v)
{
    struct profile_cli *c = ctx;
    if (c->n_dirs == MAX_RENDERS)
        return tool_usage_error(CMD, "at most %d render directories, got more ('%s')", MAX_RENDERS, v);
    c->dirs[c->n_dirs++] = v;
    return 0;
}

static int parse(struct profile_cli *c, int argc, char **argv)
{
    memset(c, 0, sizeof *c);
    c->channel = 3;
    c->width = 800;
    c->height = 500;
    struct tool_args a;
    tool_args_init(&a, CMD, argc, argv);
    int rc = tool_parse_all(&a, options, take_option, take_dir, c, &c->help);
    if (rc || c->help)
        return rc;
    if (c->n_dirs == 0)
        return tool_usage_error(CMD, "missing render directory DIR");
    if (!c->have_pixel)
        return tool_usage_error(CMD, "missing --pixel X,Y");
    return 0;
}

/* ---------------------------------------------------------------------------------- */
/* Data */

static void profile_fini(struct profile *p)
{
    for (int i = 0; i < p->n; i++) {
        render_dir_fini(&p->r[i]);
        free(p->v[i]);
        free(p->t[i]);
    }
}

static int check_pixel(const struct profile_cli *c, const struct render_dir *r)
{
    if (c->x < r->width && c->y < r->height)
        return 0;
    return tool_fail(CMD, TOOL_EXIT_USAGE, "--pixel %d,%d: outside %s (%d x %d pixels: x in 0..%d, y in 0..%d)", c->x,
                     c->y, r->path, r->width, r->height, r->width - 1, r->height - 1);
}

static int extract(struct profile *p, int i, int x, int y)
{
    const struct render_dir *r = &p->r[i];
    p->v[i] = malloc((size_t)r->bins * 4 * sizeof(double));
    p->t[i] = malloc((size_t)r->bins * sizeof(double));
    if (!p->v[i] || !p->t[i])
        return tool_fail(CMD, 1, "out of memory");
    const float *px = render_dir_pixel(r, x, y);
    for (int b = 0; b < r->bins; b++) {
        double *o = p->v[i] + 4 * b;
        for (int ch = 0; ch < 3; ch++)
            o[ch] = (double)px[3 * b + ch] / r->bin_ns;
        o[3] = 0.2126 * o[0] + 0.7152 * o[1] + 0.0722 * o[2];
        p->t[i][b] = render_dir_bin_center(r, b);
    }
    return 0;
}

static int load(struct profile *p, const struct profile_cli *c)
{
    memset(p, 0, sizeof *p);
    int rc = 0;
    for (int i = 0; i < c->n_dirs && !rc; i++) {
        rc = render_dir_load(&p->r[i], c->dirs[i], CMD);
        if (!rc)
            p->n++;
        if (!rc)
            rc = check_pixel(c, &p->r[i]);
        if (!rc)
            rc = extract(p, i, c->x, c->y);
    }
    return rc ? rc : render_dir_set_labels(p->r, p->n, c->labels, CMD);
}

/* ---------------------------------------------------------------------------------- */
/* CSV */

static int shared_axis(const struct profile *p)
{
    for (int i = 1; i < p->n; i++)
        if (!render_dir_same_axis(&p->r[0], &p->r[i]))
            return 0;
    return 1;
}

/* A label as a CSV column name: commas, quotes and blanks become '_'. */
static void put_name(struct tool_buf *b, const char *label, const char *suffix)
{
    for (const char *s = label; *s; s++) {
        char ch = strchr(",\"' \t\r\n", *s) ? '_' : *s;
        tool_buf_append(b, &ch, 1);
    }
    tool_buf_printf(b, "_%s", suffix);
}

static void csv_header(struct tool_buf *b, const struct profile *p, int shared)
{
    if (shared)
        tool_buf_puts(b, "t_ns");
    for (int i = 0; i < p->n; i++) {
        if (!shared) {
            tool_buf_puts(b, i ? "," : "");
            put_name(b, p->r[i].label, "t_ns");
        }
        for (int ch = 0; ch < 4; ch++) {
            tool_buf_puts(b, ",");
            put_name(b, p->r[i].label, channel_names[ch]);
        }
    }
    tool_buf_puts(b, "\n");
}

static void csv_row(struct tool_buf *b, const struct profile *p, int shared, int row)
{
    if (shared)
        tool_buf_printf(b, "%.10g", p->t[0][row]);
    for (int i = 0; i < p->n; i++) {
        int have = row < p->r[i].bins;
        if (!shared) {
            tool_buf_puts(b, i ? "," : "");
            if (have)
                tool_buf_printf(b, "%.10g", p->t[i][row]);
        }
        for (int ch = 0; ch < 4; ch++) {
            tool_buf_puts(b, ",");
            if (have)
                tool_buf_printf(b, "%.9g", p->v[i][4 * row + ch]);
        }
    }
    tool_buf_puts(b, "\n");
}

static int write_csv(const struct profile *p, const char *path)
{
    struct tool_buf b = {0};
    int shared = shared_axis(p), rows = 0;
    for (int i = 0; i < p->n; i++)
        rows = p->r[i].bins > rows ? p->r[i].bins : rows;
    csv_header(&b, p, shared);
    for (int row = 0; row < rows; row++)
        csv_row(&b, p, shared, row);
    int rc = 0;
    ptpb_error_clear();
    if (b.failed)
        rc = tool_fail(CMD, 1, "out of memory building %s", path);
    else if (ptpb_file_write_atomic(path, b.data, b.len) != PTPB_OK)
        rc = tool_library_error(CMD, 1);
    free(b.data);
    return rc;
}

/* ---------------------------------------------------------------------------------- */
/* Plot */

static void value_range(const struct profile *p, int ch, struct plot_axes *a)
{
    double lo = 0.0, hi = 0.0;
    a->x0 = INFINITY;
    a->x1 = -INFINITY;
    for (int i = 0; i < p->n; i++) {
        a->x0 = fmin(a->x0, p->r[i].t_min_ns);
        a->x1 = fmax(a->x1, p->r[i].t_min_ns + p->r[i].bins * p->r[i].bin_ns);
        for (int b = 0; b < p->r[i].bins; b++) {
            double v = p->v[i][4 * b + ch];
            if (isfinite(v)) {
                lo = fmin(lo, v);
                hi = fmax(hi, v);
            }
        }
    }
    if (!(hi > lo))
        hi = lo + 1.0;
    a->y0 = lo < 0.0 ? lo - 0.06 * (hi - lo) : 0.0;
    a->y1 = hi + 0.06 * (hi - lo);
}

/* The widest y tick label for the axes' current vertical extent. */
static int y_label_width(const struct plot_axes *a, int ts)
{
    double t[PLOT_MAX_TICKS], step;
    int n = plot_ticks(a->y0, a->y1, a->height / (40 * ts) + 2, t, &step), w = 0;
    for (int i = 0; i < n; i++) {
        char label[32];
        plot_format(t[i], step, label, sizeof label);
        int lw = raster_text_width(label, ts);
        w = lw > w ? lw : w;
    }
    return w;
}

static void layout(struct plot_axes *a, const struct profile *p, int ch, int w, int h, int ts)
{
    value_range(p, ch, a);
    a->top = 2 * FONT_LINE * ts + 10 * ts;
    a->height = h - a->top - (6 * ts + 2 * FONT_LINE * ts + 8 * ts);
    a->left = y_label_width(a, ts) + 12 * ts;
    a->width = w - a->left - 12 * ts;
}

static void legend(struct raster *img, const struct plot_axes *a, const struct profile *p, int ts)
{
    int wmax = 0, th = FONT_LINE * ts;
    for (int i = 0; i < p->n; i++) {
        int lw = raster_text_width(p->r[i].label, ts);
        wmax = lw > wmax ? lw : wmax;
    }
    int bw = wmax + 30 * ts, bh = p->n * th + 6 * ts;
    int x = a->left + a->width - bw - 8 * ts, y = a->top + 8 * ts;
    raster_fill(img, x, y, bw, bh, (color8){255, 255, 255});
    raster_outline(img, x, y, bw, bh, (color8){160, 160, 160});
    for (int i = 0; i < p->n; i++) {
        int ly = y + 3 * ts + i * th;
        raster_fill(img, x + 4 * ts, ly + 3 * ts, 16 * ts, 2 * ts, plot_palette[i % PLOT_PALETTE]);
        raster_text(img, x + 24 * ts, ly, p->r[i].label, ts, (color8){0, 0, 0});
    }
}

static void title(struct raster *img, const struct profile_cli *c, int ts)
{
    static const char *const what[4] = {"red channel", "green channel", "blue channel", "luminance"};
    char text[160];
    snprintf(text, sizeof text, "pixel (%d, %d): mean radiance over each bin, %s", c->x, c->y, what[c->channel]);
    raster_text(img, 8 * ts, 4 * ts, text, ts, (color8){0, 0, 0});
}

static int write_plot(const struct profile *p, const struct profile_cli *c, const char *path)
{
    int ts = (c->width < c->height ? c->width : c->height) >= 400 ? 2 : 1;
    struct raster img;
    if (raster_init(&img, c->width, c->height, (color8){255, 255, 255}))
        return tool_fail(CMD, 1, "out of memory for a %d x %d plot", c->width, c->height);
    struct plot_axes a;
    layout(&a, p, c->channel, c->width, c->height, ts);
    struct plot_style s = {"t [ns]", "L [W sr^-1 m^-2]", ts, {0, 0, 0}, {0, 0, 0}, {225, 225, 225}, 1};
    plot_draw_axes(&img, &a, &s);
    int most = 1;
    for (int i = 0; i < p->n; i++)
        most = p->r[i].bins > most ? p->r[i].bins : most;
    double *y = malloc(sizeof(double) * (size_t)most);
    for (int i = 0; i < p->n && y; i++) {
        for (int b = 0; b < p->r[i].bins; b++)
            y[b] = p->v[i][4 * b + c->channel];
        plot_polyline(&img, &a, p->t[i], y, p->r[i].bins, plot_palette[i % PLOT_PALETTE]);
    }
    free(y);
    legend(&img, &a, p, ts);
    title(&img, c, ts);
    ptpb_error_clear();
    int rc = ptpb_png_write_rgb8(path, img.rgb, img.w, img.h) == PTPB_OK ? 0 : tool_library_error(CMD, 1);
    raster_fini(&img);
    return rc;
}

/* ---------------------------------------------------------------------------------- */
/* Driver */

static int write_outputs(const struct profile *p, const struct profile_cli *c)
{
    char prefix[PATH_MAX - 8], csv[PATH_MAX], png[PATH_MAX];
    if (c->prefix)
        snprintf(prefix, sizeof prefix, "%s", c->prefix);
    else
        snprintf(prefix, sizeof prefix, "%s/profile_x%d_y%d", c->dirs[0], c->x, c->y);
    snprintf(csv, sizeof csv, "%s.csv", prefix);
    snprintf(png, sizeof png, "%s.png", prefix);
    int rc = write_csv(p, csv);
    if (!rc)
        rc = write_plot(p, c, png);
    if (!rc)
        printf("wrote %s (one row per bin: t_ns, then r, g, b, lum per render, W sr^-1 m^-2) and %s (%d x %d)\n",
               csv, png, c->width, c->height);
    return rc;
}

int cmd_profile(int argc, char **argv)
{
    struct profile_cli c;
    int rc = parse(&c, argc, argv);
    if (tool_parsed(rc, c.help, cmd_profile_usage))
        return rc;
    struct profile p;
    rc = load(&p, &c);
    if (!rc)
        rc = write_outputs(&p, &c);
    profile_fini(&p);
    return rc;
}
