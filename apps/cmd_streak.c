/* cmd_streak.c - `ptpb streak DIR --row Y`: the streak image of one image row, the x-t
 * slice of the cube that a streak camera records: image row t is time bin t (time
 * increases downwards), column x is pixel x of row Y. Values are bin / bin width (mean
 * radiance over the bin), tone-mapped like ptpb render's PNGs: sRGB of scale x value,
 * scale = 2^EV x (auto ? 1 / the 99.5th percentile of the slice's non-zero channel
 * maxima : 1).
 *
 * --raw writes exactly W x T pixels. Otherwise each pixel is drawn as a kx x kt block,
 * kx = ceil(256 / W), kt = ceil(256 / T) (at least 1; --scale K sets both), framed by
 * axes: time in ns on the left ("t [ns]"), x in pixels below. The margins
 * are 64 s (left), 12 s (right), 24 s (top) and 40 s (bottom) pixels, s = 1 when the
 * scaled slice is narrower than 512 pixels, else 2, so the file is
 * (kx W + 76 s) x (kt T + 64 s) pixels. */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "plot.h"
#include "ptpb.h"
#include "raster.h"
#include "render_dir.h"
#include "tool.h"

#define CMD "streak"

const char cmd_streak_usage[] =
    "usage: ptpb streak DIR --row Y [options]\n"
    "\n"
    "Write the streak image of image row Y (0 = top) of a render: one image row per time\n"
    "bin (time increases downwards), one column per pixel x, the mean radiance over the\n"
    "bin tone-mapped to sRGB, framed by a time axis in ns and an x axis in pixels.\n"
    "\n"
    "options:\n"
    "  --row Y               the image row (required)\n"
    "  -o, --output FILE     output PNG (default DIR/streak_yY.png)\n"
    "  --exposure EV         exposure in stops, added to the automatic exposure (default 0)\n"
    "  --no-auto-exposure    PNG = sRGB(2^EV x radiance), no automatic scale\n"
    "  --scale K             draw each pixel as a K x K block (default: about 256 pixels\n"
    "                        each way: ceil(256 / W) wide, ceil(256 / T) tall)\n"
    "  --raw                 no axes and no scaling: exactly W x T pixels\n"
    "  -h, --help            show this help\n"
    "\n"
    "Exit status: 0 done, 1 write failure, 2 bad option, render directory or row.\n";

enum { OPT_ROW = 1, OPT_OUTPUT, OPT_EXPOSURE, OPT_NO_AUTO, OPT_SCALE, OPT_RAW, OPT_HELP };

static const struct tool_option options[] = {
    {"--row", NULL, 1, OPT_ROW},
    {"--output", "-o", 1, OPT_OUTPUT},
    {"--exposure", NULL, 1, OPT_EXPOSURE},
    {"--no-auto-exposure", NULL, 0, OPT_NO_AUTO},
    {"--scale", NULL, 1, OPT_SCALE},
    {"--raw", NULL, 0, OPT_RAW},
    {"--help", "-h", 0, OPT_HELP},
    {NULL, NULL, 0, 0},
};

struct streak_cli {
    const char *dir, *out;
    int row, have_row;
    double ev;
    int auto_exposure, scale, raw, help;
};

static int take_option(void *ctx, int id, const char *v)
{
    struct streak_cli *c = ctx;
    switch (id) {
    case OPT_ROW:
        if (!tool_parse_int(v, 0, INT_MAX, &c->row))
            return tool_usage_error(CMD, "--row: expected a non-negative integer, got '%s'", v);
        c->have_row = 1;
        return 0;
    case OPT_OUTPUT:
        if (!*v)
            return tool_usage_error(CMD, "--output: expected a file name, got ''");
        c->out = v;
        return 0;
    case OPT_EXPOSURE:
        if (!tool_parse_double(v, &c->ev))
            return tool_usage_error(CMD, "--exposure: expected a number of stops (EV), got '%s'", v);
        return 0;
    case OPT_NO_AUTO: c->auto_exposure = 0; return 0;
    case OPT_SCALE:
        if (!tool_parse_int(v, 1, 64, &c->scale))
            return tool_usage_error(CMD, "--scale: expected an integer 1 .. 64, got '%s'", v);
        return 0;
    case OPT_RAW: c->raw = 1; return 0;
    default: c->help = 1; return 0;
    }
}

/* The positional render directory. */
static int take_dir(void *ctx, const char *v)
{
    struct streak_cli *c = ctx;
    return tool_take_dir(CMD, &c->dir, v);
}

static int parse(struct streak_cli *c, int argc, char **argv)
{
    memset(c, 0, sizeof *c);
    c->auto_exposure = 1;
    struct tool_args a;
    tool_args_init(&a, CMD, argc, argv);
    int rc = tool_parse_all(&a, options, take_option, take_dir, c, &c->help);
    if (rc || c->help)
        return rc;
    if (!c->dir)
        return tool_usage_error(CMD, "missing render directory DIR");
    if (!c->have_row)
        return tool_usage_error(CMD, "missing --row Y");
    return 0;
}

/* The tone-mapped slice: T rows of W pixels, sRGB bytes (W * T * 3, malloc'ed). */
static uint8_t *tone_mapped_slice(const struct render_dir *r, const struct streak_cli *c)
{
    size_t n = (size_t)r->width * (size_t)r->bins;
    float *v = malloc(n * 3 * sizeof(float));
    uint8_t *out = malloc(n * 3);
    if (!v || !out) {
        free(v);
        free(out);
        return NULL;
    }
    for (int x = 0; x < r->width; x++) {
        const float *p = render_dir_pixel(r, x, c->row);
        for (int t = 0; t < r->bins; t++)
            for (int ch = 0; ch < 3; ch++)
                v[((size_t)t * (size_t)r->width + (size_t)x) * 3 + (size_t)ch] = (float)(p[3 * t + ch] / r->bin_ns);
    }
    double scale = exp2(c->ev) * (c->auto_exposure ? ptpb_tonemap_auto_scale(v, n, 3, RENDER_DIR_PERCENTILE) : 1.0);
    ptpb_tonemap_srgb8(v, n, 3, scale, out);
    free(v);
    return out;
}

static void block_size(const struct render_dir *r, const struct streak_cli *c, int *kx, int *kt)
{
    *kx = c->scale ? c->scale : (256 + r->width - 1) / r->width;
    *kt = c->scale ? c->scale : (256 + r->bins - 1) / r->bins;
    *kx = *kx < 1 ? 1 : *kx;
    *kt = *kt < 1 ? 1 : *kt;
}

/* The slice scaled into axes; returns 0 or -1 when out of memory. */
static int annotate(struct raster *img, const struct render_dir *r, const struct streak_cli *c, const uint8_t *slice)
{
    int kx, kt;
    block_size(r, c, &kx, &kt);
    int s = kx * r->width < 512 ? 1 : 2;
    if (raster_init(img, kx * r->width + 76 * s, kt * r->bins + 64 * s, (color8){255, 255, 255}))
        return -1;
    struct plot_axes a = {64 * s, 24 * s, kx * r->width, kt * r->bins, 0.0, (double)r->width,
                          r->t_min_ns + r->bins * r->bin_ns, r->t_min_ns};
    raster_blit(img, slice, r->width, r->bins, (struct raster_place){a.left, a.top, kx, kt});
    char x_label[64];
    snprintf(x_label, sizeof x_label, "x [pixel] of row y = %d", c->row);
    struct plot_style st = {x_label, "t [ns]", s, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}, 0};
    a.left--;
    a.top--;
    a.width += 2;
    a.height += 2;
    plot_draw_axes(img, &a, &st);
    return 0;
}

static int write_streak(const struct render_dir *r, const struct streak_cli *c, const char *path)
{
    uint8_t *slice = tone_mapped_slice(r, c);
    if (!slice)
        return tool_fail(CMD, 1, "out of memory");
    struct raster img = {0, 0, NULL};
    int rc = 0;
    ptpb_error_clear();
    if (c->raw)
        rc = ptpb_png_write_rgb8(path, slice, r->width, r->bins) == PTPB_OK ? 0 : tool_library_error(CMD, 1);
    else if (annotate(&img, r, c, slice))
        rc = tool_fail(CMD, 1, "out of memory");
    else
        rc = ptpb_png_write_rgb8(path, img.rgb, img.w, img.h) == PTPB_OK ? 0 : tool_library_error(CMD, 1);
    if (!rc)
        printf("wrote %s (%d x %d pixels: %s)\n", path, c->raw ? r->width : img.w, c->raw ? r->bins : img.h,
               c->raw ? "x by time bin" : "streak with axes");
    raster_fini(&img);
    free(slice);
    return rc;
}

int cmd_streak(int argc, char **argv)
{
    struct streak_cli c;
    int rc = parse(&c, argc, argv);
    if (tool_parsed(rc, c.help, cmd_streak_usage))
        return rc;
    struct render_dir r;
    rc = render_dir_load(&r, c.dir, CMD);
    if (rc)
        return rc;
    if (c.row >= r.height)
        rc = tool_fail(CMD, TOOL_EXIT_USAGE, "--row %d: outside %s (%d rows: y in 0..%d)", c.row, c.dir, r.height,
                       r.height - 1);
    char path[PATH_MAX];
    if (c.out)
        snprintf(path, sizeof path, "%s", c.out);
    else
        snprintf(path, sizeof path, "%s/streak_y%d.png", c.dir, c.row);
    if (!rc)
        rc = write_streak(&r, &c, path);
    render_dir_fini(&r);
    return rc;
}
