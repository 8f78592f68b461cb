/* cmd_converge.c - `ptpb converge SCENE.json`: the convergence experiment of Fig. 7 of
 * Marco et al. 2019. Each method renders the scene for n iterations; after every
 * power-of-two iteration (and the last) the mean squared error of its film against a
 * reference is recorded with the wall time. Prints a table and the fitted log-log slope
 * of MSE against iterations, the MSE of each method at the latest time all reached
 * (equal time), and writes PREFIX.csv, PREFIX_iterations.png and PREFIX_time.png.
 *
 * The reference is a float32 (H, W, T, 3) .npy (e.g. a render's transient.npy) of the
 * scene's film shape exactly (checked before any render: the same element count in
 * another shape is refused, exit 2), or is
 * rendered with the reference path tracer at --reference-spp samples per pixel and
 * saved as PREFIX_reference/ for reuse. A method other than the scene's own (and the
 * reference) gets a fresh integrator block {type, max_bounces, rr_depth} with the
 * scene's bounce settings (its own defaults otherwise);
 * "transient_path_tracer" as a method renders 4 samples per pixel per iteration.
 * Equal time (--time S): every method runs with renderer.timeout = S (and, unless
 * --iterations is given, without an iteration limit), and the film it holds at the
 * timeout is recorded as its last point; the reference never has a timeout. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "plot.h"
#include "ptpb.h"
#include "raster.h"
#include "tool.h"

#define CMD "converge"
#define MAX_METHODS 6
#define MAX_POINTS 64
#define MAX_SETS 32

const char cmd_converge_usage[] =
    "usage: ptpb converge SCENE.json (--reference REF.npy | --reference-spp N) [options]\n"
    "\n"
    "Run one or several methods for N iterations and record the MSE of the transient\n"
    "film against a reference after each power-of-two iteration: a table, the fitted\n"
    "slope of log MSE against log iterations, the MSE at equal time, PREFIX.csv\n"
    "(method, iteration, seconds, mse) and log-log plots PREFIX_iterations.png and\n"
    "PREFIX_time.png.\n"
    "\n"
    "options:\n"
    "  --reference REF.npy    reference cube, float32 (H, W, T, 3), e.g. a transient.npy\n"
    "  --reference-spp N      render the reference with transient_path_tracer at N spp\n"
    "                         (saved as PREFIX_reference.npy)\n"
    "  --methods A,B,...      integrators to compare (default: the scene's own)\n"
    "  --iterations N         iterations per method (default 64)\n"
    "  --time S               equal time: each method runs S seconds (renderer.timeout;\n"
    "                         no iteration limit unless --iterations); its film at the\n"
    "                         timeout is its last point\n"
    "  --fit-from K           fit the slope over iterations >= K (default 4)\n"
    "  --set key.path=VALUE   override a scene key (repeatable), for every run\n"
    "  --threads N, --seed N  as for ptpb render\n"
    "  --allow-outside        let the scene read files outside its directory (as for render)\n"
    "  -o, --output PREFIX    output prefix (default converge)\n"
    "  -h, --help             show this help\n"
    "\n"
    "Exit status: 0 done, 1 render or write failure, 2 bad option or scene.\n";

enum { OPT_REF = 1, OPT_REF_SPP, OPT_METHODS, OPT_ITER, OPT_TIME, OPT_FIT, OPT_SET, OPT_THREADS, OPT_SEED, OPT_OUT, OPT_HELP,
       OPT_OUTSIDE };

static const struct tool_option options[] = {
    {"--reference", NULL, 1, OPT_REF},   {"--reference-spp", NULL, 1, OPT_REF_SPP},
    {"--methods", NULL, 1, OPT_METHODS}, {"--iterations", NULL, 1, OPT_ITER},
    {"--fit-from", NULL, 1, OPT_FIT},    {"--set", NULL, 1, OPT_SET},
    {"--time", NULL, 1, OPT_TIME},
    {"--threads", NULL, 1, OPT_THREADS}, {"--seed", NULL, 1, OPT_SEED},
    {"--output", "-o", 1, OPT_OUT},      {"--help", "-h", 0, OPT_HELP},
    {"--allow-outside", NULL, 0, OPT_OUTSIDE},
    {NULL, NULL, 0, 0},
};

struct converge_cli {
    const char *scene, *reference, *prefix;
    char methods_buf[512];
    const char *methods[MAX_METHODS];
    int n_methods;
    const char *sets[MAX_SETS];
    int n_sets;
    int reference_spp, iterations, iterations_set, fit_from, threads, seed_set, help, allow_outside;
    double time_s; /* --time: equal-time mode (renderer.timeout), 0 = off */
    char native[64]; /* the scene's own integrator */
    int max_bounces, rr_depth; /* the scene's, kept by every method and the reference */
    int width, height, bins;   /* the scene's film: the reference must be (H, W, T, 3) */
    long long seed;
};

struct series {
    const char *method;
    int n;
    double iteration[MAX_POINTS], seconds[MAX_POINTS], mse[MAX_POINTS];
    double slope;
};

struct run_state {
    const float *ref;
    struct series *out;
    int last;
    int seen; /* the last iteration reported */
};

static int split_methods(struct converge_cli *c, const char *list)
{
    snprintf(c->methods_buf, sizeof c->methods_buf, "%s", list);
    c->n_methods = 0;
    for (char *tok = strtok(c->methods_buf, ","); tok; tok = strtok(NULL, ",")) {
        if (c->n_methods == MAX_METHODS)
            return tool_usage_error(CMD, "--methods: at most %d methods", MAX_METHODS);
        c->methods[c->n_methods++] = tok;
    }
    return c->n_methods ? 0 : tool_usage_error(CMD, "--methods: expected a comma-separated list");
}

static int option(void *ctx, int id, const char *v)
{
    struct converge_cli *c = ctx;
    switch (id) {
    case OPT_REF: c->reference = v; return 0;
    case OPT_REF_SPP:
        return tool_parse_int(v, 1, 1 << 24, &c->reference_spp) ? 0 : tool_usage_error(CMD, "--reference-spp: expected a positive integer, got '%s'", v);
    case OPT_METHODS: return split_methods(c, v);
    case OPT_ITER:
        c->iterations_set = 1;
        return tool_parse_int(v, 1, 1 << 20, &c->iterations) ? 0 : tool_usage_error(CMD, "--iterations: expected a positive integer, got '%s'", v);
    case OPT_TIME:
        return tool_parse_double(v, &c->time_s) && c->time_s > 0 && c->time_s < 1e6
                   ? 0
                   : tool_usage_error(CMD, "--time: expected seconds > 0, got '%s'", v);
    case OPT_FIT:
        return tool_parse_int(v, 1, 1 << 20, &c->fit_from) ? 0 : tool_usage_error(CMD, "--fit-from: expected a positive integer, got '%s'", v);
    case OPT_SET:
        if (!strchr(v, '='))
            return tool_usage_error(CMD, "--set: expected key.path=VALUE, got '%s'", v);
        if (c->n_sets == MAX_SETS)
            return tool_usage_error(CMD, "--set: at most %d overrides", MAX_SETS);
        c->sets[c->n_sets++] = v;
        return 0;
    case OPT_THREADS:
        return tool_parse_int(v, 1, 4096, &c->threads) ? 0 : tool_usage_error(CMD, "--threads: expected a positive integer, got '%s'", v);
    case OPT_SEED: {
        int s;
        if (!tool_parse_int(v, 0, 2147483647, &s))
            return tool_usage_error(CMD, "--seed: expected an integer >= 0, got '%s'", v);
        c->seed = s;
        c->seed_set = 1;
        return 0;
    }
    case OPT_OUT: c->prefix = v; return 0;
    case OPT_HELP: c->help = 1; return 0;
    case OPT_OUTSIDE: c->allow_outside = 1; return 0;
    }
    return tool_usage_error(CMD, "unexpected option");
}

/* The positional SCENE.json. */
static int take_scene(void *ctx, const char *v)
{
    struct converge_cli *c = ctx;
    if (c->scene)
        return tool_usage_error(CMD, "expected one scene file, got '%s' too", v);
    c->scene = v;
    return 0;
}

/* Unlike the other tools, --help does not stop the scan: every argument is checked. */
static int parse_cli(struct converge_cli *c, int argc, char **argv)
{
    struct tool_args a;
    tool_args_init(&a, CMD, argc, argv);
    int rc = tool_parse_all(&a, options, option, take_scene, c, NULL);
    if (rc)
        return rc;
    if (c->help)
        return 0;
    if (!c->scene)
        return tool_usage_error(CMD, "missing SCENE.json");
    if (!c->reference == !c->reference_spp)
        return tool_usage_error(CMD, "give exactly one of --reference REF.npy and --reference-spp N");
    return 0;
}

static void on_iteration(void *user, const ptpb_film *film, int iteration, double seconds)
{
    struct run_state *rs = user;
    struct series *s = rs->out;
    rs->seen = iteration;
    int power = (iteration & (iteration - 1)) == 0;
    if ((!power && iteration != rs->last) || s->n == MAX_POINTS)
        return;
    s->iteration[s->n] = iteration;
    s->seconds[s->n] = seconds;
    s->mse[s->n] = ptpb_film_mse(film, rs->ref);
    s->n++;
}

/* Overrides for one method: its fresh integrator block (unless it is the scene's own),
 * the user's --set lines, then its iteration count (for the path tracer: its sample
 * count) and, with --time, renderer.timeout. buf holds three strings of size/3 each. */
static int method_overrides(const struct converge_cli *c, const char *method, int native, const char **sets,
                            char *buf, size_t size)
{
    int n = 0;
    size /= 3;
    char *a = buf, *b = buf + size, *t = buf + 2 * size;
    int pt = strcmp(method, "transient_path_tracer") == 0;
    if (!native) { /* first, so that the user's integrator.KEY=... apply to it */
        snprintf(a, size, "integrator={\"type\": \"%s\", \"max_bounces\": %d, \"rr_depth\": %d}", method,
                 c->max_bounces, c->rr_depth);
        sets[n++] = a;
    }
    for (int i = 0; i < c->n_sets; i++)
        sets[n++] = c->sets[i];
    int iterations = c->time_s > 0 && !c->iterations_set ? (1 << 20) : c->iterations;
    if (pt)
        snprintf(b, size, "renderer.spp=%d", 4 * iterations);
    else
        snprintf(b, size, "integrator.iterations=%d", iterations);
    sets[n++] = b;
    /* the scene's own timeout, or --time's */
    if (c->time_s > 0) {
        snprintf(t, size, "renderer.timeout=%.17g", c->time_s);
        sets[n++] = t;
    }
    return n;
}

static int load(const struct converge_cli *c, const char *const *sets, int n, FILE *warn, ptpb_scene **s)
{
    ptpb_error_clear();
    ptpb_load_options lo;
    ptpb_load_options_default(&lo);
    lo.overrides = sets;
    lo.n_overrides = n;
    lo.warn_stream = warn;
    lo.allow_outside = c->allow_outside;
    if (ptpb_scene_load_with(c->scene, NULL, &lo, s) != PTPB_OK)
        return tool_library_error(CMD, TOOL_EXIT_USAGE);
    return 0;
}

static void render_options(const struct converge_cli *c, ptpb_render_options *o)
{
    ptpb_render_options_default(o);
    o->threads = c->threads;
    o->seed_set = c->seed_set;
    o->seed = (uint64_t)c->seed;
}

struct shape_text {
    char s[200];
};

/* "(a, b, c)" */
static struct shape_text shape_text(int ndim, const size_t *shape)
{
    struct shape_text t;
    size_t len = (size_t)snprintf(t.s, sizeof t.s, "(");
    for (int i = 0; i < ndim && i < 8; i++)
        len += (size_t)snprintf(t.s + len, sizeof t.s - len, "%s%zu", i ? ", " : "", shape[i]);
    snprintf(t.s + len, sizeof t.s - len, ")");
    return t;
}

/* The reference: read it (its shape must be the scene's film), or render it with the
 * path tracer and save it. */
static int reference(const struct converge_cli *c, const char *prefix, float **ref, size_t *cells)
{
    if (c->reference) {
        int ndim;
        size_t shape[8];
        ptpb_error_clear();
        if (ptpb_npy_read_f32(c->reference, ref, &ndim, shape) != PTPB_OK)
            return tool_library_error(CMD, TOOL_EXIT_USAGE);
        *cells = 1;
        for (int i = 0; i < ndim; i++)
            *cells *= shape[i];
        if (ndim != 4 || shape[0] != (size_t)c->height || shape[1] != (size_t)c->width ||
            shape[2] != (size_t)c->bins || shape[3] != 3)
            return tool_fail(CMD, TOOL_EXIT_USAGE,
                             "%s: the reference's shape %s is not the scene's film (%d, %d, %d, 3) = (H, W, T, 3)",
                             c->reference, shape_text(ndim, shape).s, c->height, c->width, c->bins);
        return 0;
    }
    const char *sets[MAX_SETS + 1];
    char buf[160];
    int n = 0;
    for (int i = 0; i < c->n_sets; i++)
        sets[n++] = c->sets[i];
    snprintf(buf, sizeof buf, "integrator={\"type\": \"transient_path_tracer\", \"max_bounces\": %d, \"rr_depth\": %d}",
             c->max_bounces, c->rr_depth);
    sets[n++] = buf;
    char spp[64];
    snprintf(spp, sizeof spp, "renderer.spp=%d", c->reference_spp);
    const char *all[MAX_SETS + 3];
    memcpy(all, sets, sizeof(char *) * n);
    all[n++] = spp;
    all[n++] = "renderer.timeout=0"; /* the reference runs to its sample count */
    ptpb_scene *s;
    FILE *null = fopen("/dev/null", "w");
    int rc = load(c, all, n, null, &s);
    if (null)
        fclose(null);
    if (rc)
        return rc;
    ptpb_render_options o;
    render_options(c, &o);
    o.seed ^= 0x5eed5eedULL; /* independent of the methods' samples */
    o.seed_set = 1;
    ptpb_film *f;
    fprintf(stderr, "ptpb: converge: rendering the reference at %d spp\n", c->reference_spp);
    if (ptpb_render(s, &o, &f) != PTPB_OK) {
        ptpb_scene_destroy(s);
        return tool_library_error(CMD, 1);
    }
    int w, h, t;
    ptpb_film_dims(f, &w, &h, &t);
    *cells = (size_t)w * h * t * 3;
    *ref = malloc(*cells * sizeof(float));
    if (*ref)
        memcpy(*ref, ptpb_film_data(f), *cells * sizeof(float));
    /* keep it for reuse: PREFIX_reference/transient.npy (+ steady image, meta.json) */
    char dir[1024];
    snprintf(dir, sizeof dir, "%s_reference", prefix);
    ptpb_output_options oo;
    ptpb_output_options_default(&oo);
    oo.frames_every = 0;
    ptpb_error_clear();
    rc = ptpb_write_outputs(f, s, &oo, dir) == PTPB_OK ? 0 : tool_library_error(CMD, 1);
    if (!rc)
        fprintf(stderr, "ptpb: converge: reference saved as %s/transient.npy\n", dir);
    ptpb_film_destroy(f);
    ptpb_scene_destroy(s);
    return *ref ? rc : tool_fail(CMD, 1, "out of memory");
}

/* Least-squares slope of log mse against log iteration, over iterations >= from. */
static double fit_slope(const struct series *s, int from)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    for (int i = 0; i < s->n; i++) {
        if (s->iteration[i] < from || !(s->mse[i] > 0))
            continue;
        double x = log(s->iteration[i]), y = log(s->mse[i]);
        sx += x, sy += y, sxx += x * x, sxy += x * y, n++;
    }
    double d = n * sxx - sx * sx;
    return n >= 2 && d > 0 ? (n * sxy - sx * sy) / d : NAN;
}

/* log-log MSE interpolated at time t (NAN outside the series). */
static double mse_at_time(const struct series *s, double t)
{
    for (int i = 1; i < s->n; i++)
        if (s->seconds[i] >= t && s->seconds[i - 1] <= t && s->seconds[i - 1] > 0) {
            double a = log(s->seconds[i - 1]), b = log(s->seconds[i]), u = b > a ? (log(t) - a) / (b - a) : 0;
            return exp(log(s->mse[i - 1]) + u * (log(s->mse[i]) - log(s->mse[i - 1])));
        }
    return s->n && fabs(s->seconds[s->n - 1] - t) < 1e-9 ? s->mse[s->n - 1] : NAN;
}

static int run_method(const struct converge_cli *c, const char *method, const float *ref, size_t cells,
                      struct series *out)
{
    const char *sets[MAX_SETS + 3];
    char buf[768];
    int n = method_overrides(c, method, strcmp(method, c->native) == 0, sets, buf, sizeof buf);
    ptpb_scene *s;
    FILE *null = strcmp(method, c->native) ? fopen("/dev/null", "w") : NULL;
    int rc = load(c, sets, n, null, &s);
    if (null)
        fclose(null);
    if (rc)
        return rc;
    out->method = method;
    out->n = 0;
    struct run_state rs = {ref, out, c->time_s > 0 && !c->iterations_set ? (1 << 20) : c->iterations, 0};
    ptpb_render_options o;
    render_options(c, &o);
    o.on_iteration = on_iteration;
    o.user = &rs;
    ptpb_film *f;
    int w, h, t;
    if (ptpb_render(s, &o, &f) != PTPB_OK) {
        ptpb_scene_destroy(s);
        return tool_library_error(CMD, 1);
    }
    ptpb_film_dims(f, &w, &h, &t);
    /* stopped at the timeout: the film as it stands is the last point (it may hold part
     * of one more iteration than the last one reported) */
    if (ptpb_film_timed_out(f) && (size_t)w * h * t * 3 == cells) {
        if (out->n && out->iteration[out->n - 1] == rs.seen)
            out->n--;
        if (out->n < MAX_POINTS) {
            out->iteration[out->n] = rs.seen;
            out->seconds[out->n] = ptpb_film_wall_seconds(f);
            out->mse[out->n] = ptpb_film_mse(f, ref);
            out->n++;
        }
    }
    ptpb_film_destroy(f);
    ptpb_scene_destroy(s);
    if ((size_t)w * h * t * 3 != cells)
        return tool_fail(CMD, TOOL_EXIT_USAGE, "the reference has %zu values, the %s film %d x %d x %d x 3", cells,
                         method, h, w, t);
    out->slope = fit_slope(out, c->fit_from);
    return 0;
}

/* A log-log plot of the series (x: iterations or seconds). */
static int plot(const char *path, const struct series *s, int n, int by_time)
{
    struct raster img;
    if (raster_init(&img, 800, 520, (color8){255, 255, 255}))
        return tool_fail(CMD, 1, "out of memory");
    double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
    double xs[MAX_METHODS][MAX_POINTS], ys[MAX_METHODS][MAX_POINTS];
    for (int m = 0; m < n; m++)
        for (int i = 0; i < s[m].n; i++) {
            double x = by_time ? s[m].seconds[i] : s[m].iteration[i];
            xs[m][i] = x > 0 ? log10(x) : NAN;
            ys[m][i] = s[m].mse[i] > 0 ? log10(s[m].mse[i]) : NAN;
            if (isfinite(xs[m][i]) && isfinite(ys[m][i])) {
                xlo = fmin(xlo, xs[m][i]), xhi = fmax(xhi, xs[m][i]);
                ylo = fmin(ylo, ys[m][i]), yhi = fmax(yhi, ys[m][i]);
            }
        }
    if (!(xhi > xlo))
        xhi = xlo + 1;
    if (!(yhi > ylo))
        yhi = ylo + 1;
    struct plot_axes a = {90, 40, 680, 400, xlo, xhi, ylo - 0.05 * (yhi - ylo), yhi + 0.05 * (yhi - ylo)};
    struct plot_style st = {by_time ? "log10 seconds" : "log10 iterations", "log10 MSE", 1, {0, 0, 0}, {0, 0, 0},
                            {225, 225, 225}, 1};
    plot_draw_axes(&img, &a, &st);
    for (int m = 0; m < n; m++) {
        plot_polyline(&img, &a, xs[m], ys[m], s[m].n, plot_palette[m % PLOT_PALETTE]);
        char label[160];
        snprintf(label, sizeof label, "%s (slope %.2f)", s[m].method, s[m].slope);
        raster_fill(&img, 110, 50 + 16 * m, 16, 3, plot_palette[m % PLOT_PALETTE]);
        raster_text(&img, 132, 45 + 16 * m, label, 1, (color8){0, 0, 0});
    }
    ptpb_error_clear();
    int rc = ptpb_png_write_rgb8(path, img.rgb, img.w, img.h) == PTPB_OK ? 0 : tool_library_error(CMD, 1);
    raster_fini(&img);
    return rc;
}

static int write_csv(const char *prefix, const struct series *s, int n)
{
    struct tool_buf b = {0};
    tool_buf_puts(&b, "method,iteration,seconds,mse\n");
    for (int m = 0; m < n; m++)
        for (int i = 0; i < s[m].n; i++)
            tool_buf_printf(&b, "%s,%d,%.6f,%.9g\n", s[m].method, (int)s[m].iteration[i], s[m].seconds[i], s[m].mse[i]);
    char path[1024];
    snprintf(path, sizeof path, "%s.csv", prefix);
    ptpb_error_clear();
    int rc = ptpb_file_write_atomic(path, b.data, b.len) == PTPB_OK ? 0 : tool_library_error(CMD, 1);
    free(b.data);
    return rc;
}

static void report(const struct series *s, int n, int fit_from)
{
    double t_equal = INFINITY;
    for (int m = 0; m < n; m++) {
        printf("%s:\n  iteration      seconds          MSE\n", s[m].method);
        for (int i = 0; i < s[m].n; i++)
            printf("  %9d %12.3f %12.5g\n", (int)s[m].iteration[i], s[m].seconds[i], s[m].mse[i]);
        printf("  fitted log-log slope (iterations >= %d): %.3f\n", fit_from, s[m].slope);
        if (s[m].n)
            t_equal = fmin(t_equal, s[m].seconds[s[m].n - 1]);
    }
    if (n > 1 && isfinite(t_equal)) {
        printf("equal time (%.3f s):", t_equal);
        for (int m = 0; m < n; m++)
            printf("  %s MSE %.5g", s[m].method, mse_at_time(&s[m], t_equal));
        printf("\n");
    }
}

int cmd_converge(int argc, char **argv)
{
    struct converge_cli c = {0};
    c.iterations = 64;
    c.fit_from = 4;
    c.prefix = "converge";
    int rc = parse_cli(&c, argc, argv);
    if (tool_parsed(rc, c.help, cmd_converge_usage))
        return rc;
    ptpb_scene *scene;
    if ((rc = load(&c, c.sets, c.n_sets, NULL, &scene)) != 0)
        return rc;
    snprintf(c.native, sizeof c.native, "%s", ptpb_scene_integrator(scene));
    c.max_bounces = ptpb_scene_max_bounces(scene);
    c.rr_depth = ptpb_scene_rr_depth(scene);
    ptpb_scene_film_dims(scene, &c.width, &c.height, &c.bins);
    ptpb_scene_destroy(scene);
    if (!c.n_methods) {
        c.methods[0] = c.native;
        c.n_methods = 1;
    }
    float *ref = NULL;
    size_t cells = 0;
    if ((rc = reference(&c, c.prefix, &ref, &cells)) != 0)
        return rc;
    struct series *s = calloc(MAX_METHODS, sizeof *s);
    int n = c.n_methods;
    for (int m = 0; m < n && !rc; m++)
        rc = run_method(&c, c.methods[m], ref, cells, &s[m]);
    if (!rc) {
        report(s, n, c.fit_from);
        char path[1024];
        rc = write_csv(c.prefix, s, n);
        snprintf(path, sizeof path, "%s_iterations.png", c.prefix);
        rc = rc ? rc : plot(path, s, n, 0);
        snprintf(path, sizeof path, "%s_time.png", c.prefix);
        rc = rc ? rc : plot(path, s, n, 1);
    }
    free(s);
    ptpb_free(ref);
    return rc;
}
