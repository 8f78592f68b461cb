/* cmd_video.c - `ptpb video DIR [DIR2 ...]`: an MP4 of a render's time bins, or of
 * several renders side by side (warped vs unwarped, pulse vs continuous, two methods).
 *
 * Each video frame is one time bin: bin / bin width (the mean radiance over the bin, as
 * frames/ holds), tone-mapped to sRGB with scale = 2^EV x (auto ? 1 / the 99.5th
 * percentile of the channel maxima of the non-zero values of ALL frames of ALL panels :
 * 1), so brightness compares across time and across panels (--separate-exposure: one
 * auto scale per panel). Pixels are scaled up by an integer k (so small renders are
 * watchable), panels are placed left to right with their label above them (when there
 * are several, or --labels is given), and the bin centre "t = 7.25 ns" is burnt in below
 * with the built-in font (per panel when the panels' time axes differ). Frame sizes are
 * rounded up to even numbers for yuv420p.
 *
 * The frames go as PNGs into a temporary directory (mkdtemp under $TMPDIR or /tmp),
 * ffmpeg (found on PATH, started with posix_spawn, no shell) encodes them with libx264,
 * yuv420p, into the library's exclusive temporary beside OUT (ptpb_file_create_temp:
 * ".OUT.tmp-RANDOM", O_EXCL | O_NOFOLLOW), handed to ffmpeg as descriptor 3
 * (/dev/fd/3), fsync'ed and renamed to OUT on success. The temporary files are removed
 * in every case. */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "commands.h"
#include "font.h"
#include "ptpb.h"
#include "raster.h"
#include "render_dir.h"
#include "tool.h"

#define CMD "video"
#define MAX_PANELS 8

extern char **environ;

const char cmd_video_usage[] =
    "usage: ptpb video DIR [DIR2 ...] [options]\n"
    "\n"
    "Make an MP4 (H.264, yuv420p) of a render's time bins, one video frame per bin, with the\n"
    "bin centre \"t = ... ns\" burnt in. Several directories (or --side-by-side) are shown\n"
    "side by side, each with its label; they must have the same number of bins.\n"
    "Frames show bin / bin width (mean radiance over the bin), tone-mapped to sRGB with one\n"
    "automatic exposure over all frames and panels, times 2^EV. Needs ffmpeg.\n"
    "\n"
    "options:\n"
    "  -o, --output FILE       output video (default DIR/video.mp4 of the first DIR)\n"
    "  --fps N                 frames per second, 1 .. 240 (default 24)\n"
    "  --exposure EV           exposure in stops, added to the automatic exposure (default 0)\n"
    "  --no-auto-exposure      frame = sRGB(2^EV x radiance), no automatic scale\n"
    "  --separate-exposure     one automatic exposure per panel instead of a common one\n"
    "  --side-by-side DIR2     add a render to the right (may be repeated; same as giving\n"
    "                          more directories)\n"
    "  --labels A,B,...        panel labels (default: the directory names)\n"
    "  --scale K               draw each pixel as a K x K block, 1 .. 64 (default: the\n"
    "                          smallest K that makes the widest panel at least 320 pixels)\n"
    "  -h, --help              show this help\n"
    "\n"
    "Exit status: 0 done, 1 ffmpeg missing or failed, or a write failure, 2 bad option or\n"
    "render directory.\n";

enum { OPT_OUTPUT = 1, OPT_FPS, OPT_EXPOSURE, OPT_NO_AUTO, OPT_SEPARATE, OPT_SIDE, OPT_LABELS, OPT_SCALE, OPT_HELP };

static const struct tool_option options[] = {
    {"--output", "-o", 1, OPT_OUTPUT},
    {"--fps", NULL, 1, OPT_FPS},
    {"--exposure", NULL, 1, OPT_EXPOSURE},
    {"--no-auto-exposure", NULL, 0, OPT_NO_AUTO},
    {"--separate-exposure", NULL, 0, OPT_SEPARATE},
    {"--side-by-side", NULL, 1, OPT_SIDE},
    {"--labels", NULL, 1, OPT_LABELS},
    {"--scale", NULL, 1, OPT_SCALE},
    {"--help", "-h", 0, OPT_HELP},
    {NULL, NULL, 0, 0},
};

static const color8 background = {16, 16, 16}, ink = {240, 240, 240};

struct video_cli {
    const char *dirs[MAX_PANELS];
    int n_dirs;
    const char *out, *labels;
    int fps;
    double ev;
    int auto_exposure, separate, scale, help;
};

struct layout {
    int k;              /* each render pixel is a k x k block */
    int ts;             /* font scale */
    int header, footer; /* strip heights (header 0 when no labels are shown) */
    int w, h;           /* frame size, even */
    int x[MAX_PANELS];  /* left edge of each panel */
    int shared_time;    /* all panels have the same time axis: one caption */
};

struct video {
    struct render_dir r[MAX_PANELS];
    int n;
    double scale[MAX_PANELS]; /* tone-mapping scale per panel */
    struct layout lay;
    char tmpdir[PATH_MAX - 32];
    int frames_written;
};

/* ---------------------------------------------------------------------------------- */
/* Command line */

/* A positional DIR or --side-by-side DIR. */
static int add_dir(void *ctx, const char *v)
{
    struct video_cli *c = ctx;
    if (c->n_dirs == MAX_PANELS)
        return tool_usage_error(CMD, "at most %d panels, got more ('%s')", MAX_PANELS, v);
    c->dirs[c->n_dirs++] = v;
    return 0;
}

static int take_option(void *ctx, int id, const char *v)
{
    struct video_cli *c = ctx;
    switch (id) {
    case OPT_OUTPUT:
        if (!*v)
            return tool_usage_error(CMD, "--output: expected a file name, got ''");
        c->out = v;
        return 0;
    case OPT_FPS:
        if (!tool_parse_int(v, 1, 240, &c->fps))
            return tool_usage_error(CMD, "--fps: expected an integer 1 .. 240, got '%s'", v);
        return 0;
    case OPT_EXPOSURE:
        if (!tool_parse_double(v, &c->ev))
            return tool_usage_error(CMD, "--exposure: expected a number of stops (EV), got '%s'", v);
        return 0;
    case OPT_NO_AUTO: c->auto_exposure = 0; return 0;
    case OPT_SEPARATE: c->separate = 1; return 0;
    case OPT_SIDE: return add_dir(c, v);
    case OPT_LABELS: c->labels = v; return 0;
    case OPT_SCALE:
        if (!tool_parse_int(v, 1, 64, &c->scale))
            return tool_usage_error(CMD, "--scale: expected an integer 1 .. 64, got '%s'", v);
        return 0;
    default: c->help = 1; return 0;
    }
}

static int parse(struct video_cli *c, int argc, char **argv)
{
    memset(c, 0, sizeof *c);
    c->fps = 24;
    c->auto_exposure = 1;
    struct tool_args a;
    tool_args_init(&a, CMD, argc, argv);
    int rc = tool_parse_all(&a, options, take_option, add_dir, c, &c->help);
    if (!rc && !c->help && c->n_dirs == 0)
        return tool_usage_error(CMD, "missing render directory DIR");
    return rc;
}

/* ---------------------------------------------------------------------------------- */
/* ffmpeg */

/* The absolute path of `name` on PATH into out; 0 when not found. */
static int find_program(const char *name, char *out, size_t size)
{
    const char *path = getenv("PATH");
    if (!path || !*path)
        path = "/usr/local/bin:/usr/bin:/bin";
    while (*path) {
        size_t len = strcspn(path, ":");
        struct stat sb;
        int n = snprintf(out, size, "%.*s/%s", (int)len, len ? path : ".", name);
        if (n > 0 && (size_t)n < size && stat(out, &sb) == 0 && S_ISREG(sb.st_mode) && access(out, X_OK) == 0)
            return 1;
        path += len + (path[len] == ':');
    }
    return 0;
}

/* ffmpeg writes the video into descriptor 3 (the temporary, opened exclusively by
 * ptpb_file_create_temp), named /dev/fd/3 so that it never opens a path of its own; where
 * /dev/fd is missing, into the temporary's name. */
#define VIDEO_FD 3

static int spawn_ffmpeg(const char *ffmpeg, char *const *args, int fd, pid_t *pid)
{
    posix_spawn_file_actions_t fa;
    int err = posix_spawn_file_actions_init(&fa);
    if (!err)
        err = posix_spawn_file_actions_adddup2(&fa, fd, VIDEO_FD);
    if (!err)
        err = posix_spawn(pid, ffmpeg, &fa, NULL, args, environ);
    posix_spawn_file_actions_destroy(&fa);
    return err;
}

static int run_ffmpeg(const char *ffmpeg, const struct video *v, int fps, const char *tmp_out, int fd)
{
    char rate[16], pattern[PATH_MAX], target[PATH_MAX + 32];
    snprintf(rate, sizeof rate, "%d", fps);
    snprintf(pattern, sizeof pattern, "%s/frame_%%05d.png", v->tmpdir);
    snprintf(target, sizeof target, "%s", access("/dev/fd", X_OK) == 0 ? "/dev/fd/3" : tmp_out);
    char *const args[] = {(char *)"ffmpeg", (char *)"-nostdin", (char *)"-hide_banner", (char *)"-loglevel",
                          (char *)"error", (char *)"-y", (char *)"-framerate", rate, (char *)"-i", pattern,
                          (char *)"-c:v", (char *)"libx264", (char *)"-pix_fmt", (char *)"yuv420p", (char *)"-crf",
                          (char *)"18", (char *)"-movflags", (char *)"+faststart", (char *)"-f", (char *)"mp4",
                          target, NULL};
    pid_t pid;
    int err = spawn_ffmpeg(ffmpeg, args, fd, &pid);
    if (err)
        return tool_fail(CMD, 1, "cannot start %s: %s", ffmpeg, strerror(err));
    int status;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR)
            return tool_fail(CMD, 1, "waiting for ffmpeg: %s", strerror(errno));
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0)
        return 0;
    if (WIFEXITED(status))
        return tool_fail(CMD, 1, "ffmpeg failed (exit status %d) writing %s", WEXITSTATUS(status), tmp_out);
    return tool_fail(CMD, 1, "ffmpeg was killed by signal %d", WTERMSIG(status));
}

/* Into an exclusive temporary beside out, fsync'ed, then renamed onto out. */
static int encode(const char *ffmpeg, const struct video *v, const struct video_cli *c, const char *out)
{
    char tmp_out[PATH_MAX + 32];
    int fd;
    ptpb_error_clear();
    if (ptpb_file_create_temp(out, tmp_out, sizeof tmp_out, &fd) != PTPB_OK)
        return tool_library_error(CMD, 1);
    if (fd == VIDEO_FD) { /* dup2 onto itself would keep O_CLOEXEC */
        int moved = fcntl(fd, F_DUPFD_CLOEXEC, VIDEO_FD + 1);
        close(fd);
        fd = moved;
    }
    int rc = fd < 0 ? tool_fail(CMD, 1, "%s: %s", tmp_out, strerror(errno)) : run_ffmpeg(ffmpeg, v, c->fps, tmp_out, fd);
    if (!rc && fsync(fd) != 0 && errno != EINVAL)
        rc = tool_fail(CMD, 1, "%s: write failed: %s", out, strerror(errno));
    if (fd >= 0 && close(fd) != 0 && !rc)
        rc = tool_fail(CMD, 1, "%s: write failed: %s", out, strerror(errno));
    if (!rc && rename(tmp_out, out) != 0)
        rc = tool_fail(CMD, 1, "%s: cannot rename the finished video into place: %s", out, strerror(errno));
    if (rc)
        remove(tmp_out);
    return rc;
}

/* ---------------------------------------------------------------------------------- */
/* Layout and frames */

static void make_layout(struct video *v, const struct video_cli *c)
{
    struct layout *L = &v->lay;
    int wmax = 1, hmax = 1;
    for (int i = 0; i < v->n; i++) {
        wmax = v->r[i].width > wmax ? v->r[i].width : wmax;
        hmax = v->r[i].height > hmax ? v->r[i].height : hmax;
    }
    L->k = c->scale ? c->scale : (320 + wmax - 1) / wmax;
    int gap = v->n > 1 ? 8 : 0, w = 0;
    for (int i = 0; i < v->n; i++) {
        L->x[i] = w + (i ? gap : 0);
        w = L->x[i] + L->k * v->r[i].width;
    }
    L->ts = w < 200 ? 1 : 1 + w / 320;
    L->ts = L->ts > 6 ? 6 : L->ts;
    L->header = v->n > 1 || c->labels ? FONT_LINE * L->ts + 6 * L->ts : 0;
    L->footer = FONT_LINE * L->ts + 6 * L->ts;
    L->w = (w + 1) & ~1;
    L->h = (L->header + L->k * hmax + L->footer + 1) & ~1;
    L->shared_time = 1;
    for (int i = 1; i < v->n; i++)
        L->shared_time = L->shared_time && render_dir_same_axis(&v->r[0], &v->r[i]);
}

/* Text centred in [x, x + w), cut at the right to fit. */
static void centered(struct raster *img, int x, int w, int y, const char *text, int ts)
{
    char s[128];
    snprintf(s, sizeof s, "%s", text);
    size_t n = strlen(s);
    while (n > 1 && raster_text_width(s, ts) > w)
        s[--n] = 0;
    raster_text(img, x + (w - raster_text_width(s, ts)) / 2, y, s, ts, ink);
}

static void caption(struct raster *img, const struct video *v, int i, int bin, int x, int w)
{
    const struct render_dir *r = &v->r[i];
    char text[64];
    snprintf(text, sizeof text, "t = %.*f ns", render_dir_time_decimals(r), render_dir_bin_center(r, bin));
    centered(img, x, w, img->h - v->lay.footer + 3 * v->lay.ts, text, v->lay.ts);
}

static void draw_panel(struct raster *img, const struct video *v, int i, int bin, float *frame, uint8_t *srgb)
{
    const struct render_dir *r = &v->r[i];
    const struct layout *L = &v->lay;
    render_dir_frame(r, bin, frame);
    ptpb_tonemap_srgb8(frame, (size_t)r->width * (size_t)r->height, 3, v->scale[i], srgb);
    raster_blit(img, srgb, r->width, r->height, (struct raster_place){L->x[i], L->header, L->k, L->k});
    int pw = L->k * r->width;
    if (L->header)
        centered(img, L->x[i], pw, 3 * L->ts, r->label, L->ts);
    if (!L->shared_time)
        caption(img, v, i, bin, L->x[i], pw);
}

static int write_frame(struct video *v, int bin, struct raster *img, float *frame, uint8_t *srgb)
{
    raster_fill(img, 0, 0, img->w, img->h, background);
    for (int i = 0; i < v->n; i++)
        draw_panel(img, v, i, bin, frame, srgb);
    if (v->lay.shared_time)
        caption(img, v, 0, bin, 0, img->w);
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/frame_%05d.png", v->tmpdir, bin);
    ptpb_error_clear();
    if (ptpb_png_write_rgb8(path, img->rgb, img->w, img->h) != PTPB_OK)
        return tool_library_error(CMD, 1);
    v->frames_written = bin + 1;
    return 0;
}

static int write_frames(struct video *v)
{
    size_t most = 1;
    for (int i = 0; i < v->n; i++) {
        size_t n = (size_t)v->r[i].width * (size_t)v->r[i].height;
        most = n > most ? n : most;
    }
    float *frame = malloc(most * 3 * sizeof(float));
    uint8_t *srgb = malloc(most * 3);
    struct raster img = {0, 0, NULL};
    int rc = 0;
    if (!frame || !srgb || raster_init(&img, v->lay.w, v->lay.h, background))
        rc = tool_fail(CMD, 1, "out of memory");
    for (int bin = 0; !rc && bin < v->r[0].bins; bin++)
        rc = write_frame(v, bin, &img, frame, srgb);
    raster_fini(&img);
    free(frame);
    free(srgb);
    return rc;
}

/* ---------------------------------------------------------------------------------- */
/* Driver */

static int load(struct video *v, const struct video_cli *c)
{
    memset(v, 0, sizeof *v);
    for (int i = 0; i < c->n_dirs; i++) {
        int rc = render_dir_load(&v->r[i], c->dirs[i], CMD);
        if (rc)
            return rc;
        v->n++;
        if (v->r[i].bins != v->r[0].bins)
            return tool_fail(CMD, TOOL_EXIT_USAGE, "%s has %d time bins, %s has %d: panels side by side need the same "
                             "bin count", c->dirs[i], v->r[i].bins, c->dirs[0], v->r[0].bins);
    }
    return render_dir_set_labels(v->r, v->n, c->labels, CMD);
}

static void exposures(struct video *v, const struct video_cli *c)
{
    double common = c->auto_exposure && !c->separate ? render_dir_frames_scale(v->r, v->n) : 1.0;
    for (int i = 0; i < v->n; i++) {
        double a = !c->auto_exposure ? 1.0 : c->separate ? render_dir_frames_scale(&v->r[i], 1) : common;
        v->scale[i] = a * exp2(c->ev);
    }
}

static int make_tmpdir(struct video *v)
{
    const char *base = getenv("TMPDIR");
    snprintf(v->tmpdir, sizeof v->tmpdir, "%s/ptpb-video-XXXXXX", base && *base ? base : "/tmp");
    if (mkdtemp(v->tmpdir))
        return 0;
    int e = errno;
    v->tmpdir[0] = 0;
    return tool_fail(CMD, 1, "cannot create a temporary directory under %s: %s", base && *base ? base : "/tmp",
                     strerror(e));
}

static void remove_tmpdir(struct video *v)
{
    if (!v->tmpdir[0])
        return;
    char path[PATH_MAX];
    for (int bin = 0; bin <= v->frames_written; bin++) {
        snprintf(path, sizeof path, "%s/frame_%05d.png", v->tmpdir, bin);
        remove(path);
    }
    rmdir(v->tmpdir);
}

static int make_video(struct video *v, const struct video_cli *c, const char *ffmpeg)
{
    char out[PATH_MAX];
    if (c->out)
        snprintf(out, sizeof out, "%s", c->out);
    else
        snprintf(out, sizeof out, "%s/video.mp4", c->dirs[0]);
    exposures(v, c);
    make_layout(v, c);
    int rc = make_tmpdir(v);
    if (!rc)
        rc = write_frames(v);
    if (!rc)
        rc = encode(ffmpeg, v, c, out);
    remove_tmpdir(v);
    if (!rc)
        printf("wrote %s (%d frames of %d x %d pixels, %d fps, %d panel%s)\n", out, v->r[0].bins, v->lay.w, v->lay.h,
               c->fps, v->n, v->n > 1 ? "s" : "");
    return rc;
}

int cmd_video(int argc, char **argv)
{
    struct video_cli c;
    int rc = parse(&c, argc, argv);
    if (tool_parsed(rc, c.help, cmd_video_usage))
        return rc;
    char ffmpeg[PATH_MAX];
    if (!find_program("ffmpeg", ffmpeg, sizeof ffmpeg))
        return tool_fail(CMD, 1, "ffmpeg not found on PATH: install it (Debian: apt-get install ffmpeg, or run "
                                 "tools/deps.sh as root)");
    struct video *v = malloc(sizeof *v);
    if (!v)
        return tool_fail(CMD, 1, "out of memory");
    rc = load(v, &c);
    if (!rc)
        rc = make_video(v, &c, ffmpeg);
    for (int i = 0; i < v->n; i++)
        render_dir_fini(&v->r[i]);
    free(v);
    return rc;
}
