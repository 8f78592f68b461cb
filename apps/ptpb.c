/* ptpb.c - the command-line program. Reaches the library only through include/ptpb.h.
 *
 *   ptpb render SCENE.json -o DIR [options]   render and write DIR/{transient.npy,
 *                                             steady.exr, steady.png, frames/, meta.json}
 *   ptpb info SCENE.json [--set ...]          print what the scene holds and needs
 *   ptpb help [CMD], ptpb --help, ptpb --version
 *
 * Exit codes: 0 success (also after Ctrl-C or SIGTERM: the partial result is written), 1
 * render or output failure (I/O, library; also an output directory that cannot be
 * written or is locked by another render, found before rendering), 2 bad command line,
 * scene that does not load, or a film above the memory limit, 130 a second Ctrl-C or
 * SIGTERM (immediate exit).
 * Options take their value as the next argument or after '=' (--threads=4); "--" ends
 * the options. A bad option prints one line naming it and what was expected, then a
 * pointer to the subcommand's --help. */
#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "ptpb.h"

#include "commands.h"
#include "parallel.h"
#include "progress_bar.h"

#define EXIT_USAGE 2
#define EXIT_INTERRUPTED 130
#define GIB 1073741824.0

static const char usage_main[] =
    "usage: ptpb <command> [arguments]\n"
    "\n"
    "ptpb renders time-resolved (transient) light transport in participating media.\n"
    "Units: metres, nanoseconds (c = 0.299792458 m/ns), radiance in W sr^-1 m^-2.\n"
    "\n"
    "commands:\n"
    "  render SCENE.json -o DIR [options]  render the scene and write the outputs into DIR\n"
    "  info SCENE.json [--set ...]         print the scene's objects, settings and film memory\n"
    "  video DIR [DIR2 ...] [-o OUT.mp4]   MP4 of the time bins (t in ns burnt in); several\n"
    "                                      renders side by side\n"
    "  profile DIR [DIR2 ...] --pixel X,Y  a pixel's temporal profile: CSV and PNG plot\n"
    "  streak DIR --row Y                  the x-t streak image of one image row (PNG)\n"
    "  view DIR                            a self-contained HTML viewer (DIR/view.html)\n"
    "  converge SCENE.json --reference ... MSE against a reference per iteration, slopes\n"
    "  backproject DIR --bounds ...        NLOS reconstruction of an nlos capture (.npy, PNG)\n"
    "  sensor DIR [options]                a SPAD sensor model: photon counts (.npy, HDF5)\n"
    "  help [COMMAND]                      show this help, or a command's options\n"
    "\n"
    "options:\n"
    "  -h, --help      show this help\n"
    "  --version       print the version\n"
    "\n"
    "See 'ptpb help render' for the render options and the output files, 'ptpb help video'\n"
    "(profile, streak, view) for the tools that look at a render (docs/tools.md).\n";

static const char usage_render[] =
    "usage: ptpb render SCENE.json -o DIR [options]\n"
    "\n"
    "Render SCENE.json with the integrator it names and write into DIR (created if missing):\n"
    "  transient.npy         float32 array (H, W, T, 3): radiance integrated over each time\n"
    "                        bin (W sr^-1 m^-2 ns)\n"
    "  steady.exr, .png      radiance integrated over all times (for a pulse: the\n"
    "                        steady-state image), float RGB / tone-mapped 8-bit sRGB\n"
    "  frames/frame_NNNN.exr, .png\n"
    "                        bin NNNN divided by the bin width: mean radiance over the bin\n"
    "                        (W sr^-1 m^-2); all PNG frames share one exposure\n"
    "  meta.json             units, time axis, statistics and the effective scene settings\n"
    "  checkpoint            what --resume continues: the film's double sums, the iterations\n"
    "                        (samples) done, the seed and a fingerprint of the scene\n"
    "Every file is written under an exclusive temporary name and renamed; meta.json is\n"
    "removed first and written last, so its presence means the render is complete. DIR\n"
    "is checked and locked before the render starts: a second render into it fails at once.\n"
    "\n"
    "options:\n"
    "  -o, --output DIR      output directory (required)\n"
    "  --set KEY.PATH=VALUE  override a scene setting before it is read, e.g.\n"
    "                        --set renderer.spp=64 --set transient.t_max=20; VALUE is\n"
    "                        parsed as JSON, else taken as a string; may be repeated\n"
    "  --threads N           worker threads, 1 <= N <= 1024 (default: the scene's\n"
    "                        renderer.threads, else all cores); the image does not depend on N\n"
    "  --seed N              random seed, an integer 0 .. 2^64-1 (default: renderer.seed)\n"
    "  --exposure EV         exposure of the PNGs in stops (EV), -64 <= EV <= 64, added to\n"
    "                        the automatic exposure: scale x 2^EV (default 0)\n"
    "  --no-auto-exposure    no automatic exposure: PNG = sRGB(2^EV x radiance)\n"
    "                        (default: the 99.5th percentile of the non-zero pixels maps to 1)\n"
    "  --frames-every K      write every K-th time bin into frames/, K >= 0 (default 1;\n"
    "                        0 = no frames)\n"
    "  --memory-limit GIB    refuse a film larger than GIB GiB (gibibytes, 2^30 bytes),\n"
    "                        GIB > 0 (default: half of the physical memory)\n"
    "  --checkpoint-every S  also write DIR/checkpoint every S seconds (S > 0; it is always\n"
    "                        written at the end)\n"
    "  --no-checkpoint       do not write DIR/checkpoint\n"
    "  --resume              continue the render in DIR/checkpoint (same scene, film, method\n"
    "                        and seed; integrator.iterations or renderer.spp may be raised)\n"
    "                        up to the scene's iterations or spp\n"
    "  --no-progress         no progress bar (it is shown only when stderr is a terminal)\n"
    "  --allow-outside       let the scene read files (meshes) by absolute paths or outside\n"
    "                        its directory (default: relative paths inside it only)\n"
    "  -q, --quiet           print nothing but errors and warnings\n"
    "  -h, --help            show this help\n"
    "\n"
    "Ctrl-C (or SIGTERM) stops after the current pass and writes what was rendered\n"
    "(meta.json marks it \"interrupted\"); a second one quits at once (exit 130).\n"
    "Exit status: 0 done, 1 render or output failure (also DIR not writable or locked),\n"
    "2 bad option or scene.\n"
    "\n"
    "MPI: 'mpirun -np N ptpb render ...' (a build with MPI) shares the iterations (the path\n"
    "tracer: the samples) between N ranks and reduces the film; rank 0 writes DIR and shows\n"
    "the progress. As root add --allow-run-as-root; more ranks than cores: --oversubscribe.\n"
    "Ctrl-C: give mpirun time to let the ranks write (--mca odls_base_sigkill_timeout 30).\n";

static const char usage_info[] =
    "usage: ptpb info SCENE.json [options]\n"
    "\n"
    "Load SCENE.json and print its objects, its settings and the film's memory, without\n"
    "rendering.\n"
    "\n"
    "options:\n"
    "  --set KEY.PATH=VALUE  override a scene setting before it is read (as for render);\n"
    "                        may be repeated\n"
    "  --allow-outside       let the scene read files outside its directory (as for render)\n"
    "  -h, --help            show this help\n"
    "\n"
    "Exit status: 0 done, 2 bad option or scene.\n";

/* ---------------------------------------------------------------------------------- */
/* Errors */

static const char *command; /* "render", "info" or NULL while parsing the top level */

static int usage_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* One line "ptpb: CMD: message", then where to find the usage; returns exit code 2. */
static int usage_error(const char *fmt, ...)
{
    if (par_rank() > 0) /* every rank sees the same arguments: rank 0 says it */
        return EXIT_USAGE;
    fprintf(stderr, "ptpb: ");
    if (command)
        fprintf(stderr, "%s: ", command);
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    if (command)
        fprintf(stderr, "see 'ptpb %s --help'\n", command);
    else
        fprintf(stderr, "see 'ptpb --help'\n");
    return EXIT_USAGE;
}

/* The library's message, with the file named if the message does not name it. */
static void library_error(const char *file)
{
    const char *msg = ptpb_error_message();
    if (!*msg)
        msg = "unknown error";
    if (par_rank() > 0)
        fprintf(stderr, "ptpb: rank %d: ", par_rank());
    if (file && !strstr(msg, file))
        fprintf(stderr, "ptpb: %s: %s\n", file, msg);
    else
        fprintf(stderr, "ptpb: %s\n", msg);
}

/* ---------------------------------------------------------------------------------- */
/* Option values */

static int parse_long(const char *s, long min, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || end == s || *end || v < min || v > INT_MAX)
        return 0;
    *out = v;
    return 1;
}

static int parse_u64(const char *s, uint64_t *out)
{
    char *end;
    if (!*s || *s == '-' || *s == '+' || *s == ' ')
        return 0;
    errno = 0;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno || *end)
        return 0;
    *out = v;
    return 1;
}

static int parse_double(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || end == s || *end || !isfinite(v))
        return 0;
    *out = v;
    return 1;
}

/* ---------------------------------------------------------------------------------- */
/* Argument scanning */

struct scanner {
    int argc, i;
    char **argv;
    int options_done; /* after "--" */
};

struct cli {
    const char *scene, *out_dir;
    const char **sets;
    int n_sets;
    int threads;
    int seed_set;
    uint64_t seed;
    double exposure_ev;
    int auto_exposure;
    int frames_every;
    double memory_gib;
    double checkpoint_every; /* seconds; 0 = only at the end */
    int no_checkpoint, resume;
    int no_progress, quiet, help;
    int allow_outside;
};

/* The value of option `name` (current argument): after '=' or the next argument. */
static int option_value(struct scanner *sc, const char *name, const char **value)
{
    const char *arg = sc->argv[sc->i];
    const char *eq = strchr(arg, '=');
    if (arg[0] == '-' && arg[1] == '-' && eq) {
        *value = eq + 1;
        return 0;
    }
    if (sc->i + 1 >= sc->argc)
        return usage_error("%s: missing value", name);
    *value = sc->argv[++sc->i];
    return 0;
}

/* Does the current argument name option `name` (or its short form), with or
 * without "=value"? */
static int is_option(const char *arg, const char *name, const char *short_name)
{
    if (short_name && strcmp(arg, short_name) == 0)
        return 1;
    size_t n = strlen(name);
    return strncmp(arg, name, n) == 0 && (arg[n] == 0 || arg[n] == '=');
}

static int take_set(struct cli *c, const char *v)
{
    const char *eq = strchr(v, '=');
    if (!eq || eq == v)
        return usage_error("--set: expected KEY.PATH=VALUE, got '%s'", v);
    c->sets[c->n_sets++] = v;
    return 0;
}

static int take_int(const char *name, const char *v, long min, int *out)
{
    long x;
    if (!parse_long(v, min, &x))
        return usage_error(min > 0 ? "%s: expected a positive integer, got '%s'"
                                   : "%s: expected a non-negative integer, got '%s'",
                           name, v);
    *out = (int)x;
    return 0;
}

static int take_threads(struct cli *c, const char *v)
{
    long x;
    if (!parse_long(v, 1, &x) || x > PTPB_THREADS_MAX)
        return usage_error("--threads: expected an integer in [1, %d], got '%s'", PTPB_THREADS_MAX, v);
    c->threads = (int)x;
    return 0;
}

static int take_seed(struct cli *c, const char *v)
{
    if (!parse_u64(v, &c->seed))
        return usage_error("%s: expected an integer 0 .. 2^64-1, got '%s'", "--seed", v);
    c->seed_set = 1;
    return 0;
}

static int take_exposure(struct cli *c, const char *v)
{
    if (!parse_double(v, &c->exposure_ev) || fabs(c->exposure_ev) > PTPB_EXPOSURE_EV_MAX)
        return usage_error("%s: expected a number of stops (EV) in [-%g, %g], got '%s'", "--exposure",
                           PTPB_EXPOSURE_EV_MAX, PTPB_EXPOSURE_EV_MAX, v);
    return 0;
}

static int take_memory(struct cli *c, const char *v)
{
    if (!parse_double(v, &c->memory_gib) || c->memory_gib <= 0.0)
        return usage_error("%s: expected a positive number of GiB, got '%s'", "--memory-limit", v);
    return 0;
}

static int take_seconds(struct cli *c, const char *v)
{
    if (!parse_double(v, &c->checkpoint_every) || c->checkpoint_every <= 0.0)
        return usage_error("%s: expected a positive number of seconds, got '%s'", "--checkpoint-every", v);
    return 0;
}

static int take_output(struct cli *c, const char *v)
{
    if (!*v)
        return usage_error("--output: expected a directory, got ''");
    c->out_dir = v;
    return 0;
}

/* Set *out to `value` for a flag; a flag given as --flag=x is an error. */
static int flag(const char *arg, int *out, int value)
{
    if (strchr(arg, '='))
        return usage_error("%s: takes no value", arg);
    *out = value;
    return 0;
}

/* Options with a value; *handled = 0 when arg is none of them. */
static int render_value_option(struct scanner *sc, struct cli *c, int *handled)
{
    const char *arg = sc->argv[sc->i], *v;
    static const char *const names[] = {"--output", "--set", "--threads", "--seed", "--exposure",
                                        "--frames-every", "--memory-limit", "--checkpoint-every"};
    int k = -1;
    for (int j = 0; j < 8 && k < 0; j++)
        if (is_option(arg, names[j], j == 0 ? "-o" : NULL))
            k = j;
    *handled = k >= 0;
    if (k < 0)
        return 0;
    if (option_value(sc, names[k], &v))
        return EXIT_USAGE;
    switch (k) {
    case 0: return take_output(c, v);
    case 1: return take_set(c, v);
    case 2: return take_threads(c, v);
    case 3: return take_seed(c, v);
    case 4: return take_exposure(c, v);
    case 5: return take_int("--frames-every", v, 0, &c->frames_every);
    case 6: return take_memory(c, v);
    default: return take_seconds(c, v);
    }
}

static int render_flag_option(const char *arg, struct cli *c, int *handled)
{
    *handled = 1;
    if (is_option(arg, "--help", "-h"))
        return flag(arg, &c->help, 1);
    if (is_option(arg, "--no-auto-exposure", NULL))
        return flag(arg, &c->auto_exposure, 0);
    if (is_option(arg, "--resume", NULL))
        return flag(arg, &c->resume, 1);
    if (is_option(arg, "--no-checkpoint", NULL))
        return flag(arg, &c->no_checkpoint, 1);
    if (is_option(arg, "--no-progress", NULL))
        return flag(arg, &c->no_progress, 1);
    if (is_option(arg, "--quiet", "-q"))
        return flag(arg, &c->quiet, 1);
    if (is_option(arg, "--allow-outside", NULL))
        return flag(arg, &c->allow_outside, 1);
    *handled = 0;
    return 0;
}

static int positional(struct cli *c, const char *arg)
{
    if (c->scene)
        return usage_error("unexpected argument '%s' (one scene file only)", arg);
    c->scene = arg;
    return 0;
}

/* One argument of render or info; `render` enables the render-only options. */
static int scan_one(struct scanner *sc, struct cli *c, int render)
{
    const char *arg = sc->argv[sc->i];
    if (sc->options_done || arg[0] != '-' || arg[1] == 0)
        return positional(c, arg);
    if (strcmp(arg, "--") == 0) {
        sc->options_done = 1;
        return 0;
    }
    int handled, rc;
    if (render) {
        rc = render_value_option(sc, c, &handled);
        if (!handled)
            rc = render_flag_option(arg, c, &handled);
    } else if (is_option(arg, "--set", NULL)) {
        const char *v;
        handled = 1;
        rc = option_value(sc, "--set", &v);
        if (!rc)
            rc = take_set(c, v);
    } else if (is_option(arg, "--allow-outside", NULL)) {
        handled = 1;
        rc = flag(arg, &c->allow_outside, 1);
    } else {
        handled = is_option(arg, "--help", "-h");
        rc = handled ? flag(arg, &c->help, 1) : 0;
    }
    return handled ? rc : usage_error("unknown option '%s'", arg);
}

static void cli_defaults(struct cli *c, const char **sets)
{
    memset(c, 0, sizeof *c);
    c->sets = sets;
    c->auto_exposure = 1;
    c->frames_every = 1;
}

/* Parse argv[first..argc). Returns 0, or the exit code after printing the error. */
static int parse_args(int argc, char **argv, int first, struct cli *c, int render)
{
    struct scanner sc = {argc, first, argv, 0};
    for (; sc.i < argc; sc.i++) {
        int rc = scan_one(&sc, c, render);
        if (rc)
            return rc;
        if (c->help)
            return 0;
    }
    if (!c->scene)
        return usage_error("missing SCENE.json");
    if (render && !c->out_dir)
        return usage_error("missing output directory: give -o DIR");
    if (c->no_checkpoint && c->checkpoint_every > 0)
        return usage_error("--no-checkpoint: cannot be combined with --checkpoint-every");
    return 0;
}

/* ---------------------------------------------------------------------------------- */
/* Ctrl-C and SIGTERM */

static volatile int interrupt_flag;
static volatile sig_atomic_t first_signal_s; /* monotonic seconds of the first signal */

/* The first SIGINT or SIGTERM asks the render to stop after the current pass (the
 * partial result is written, exit 0); a second one of either exits at once (130),
 * leaving no meta.json (the next render into the directory removes the temporaries).
 * Under mpirun one Ctrl-C can arrive twice (SIGINT from the terminal, SIGTERM from
 * mpirun): a second signal within 2 s of the first is the same stop, not a quit. */
static void on_stop_signal(int sig)
{
    static const char first_int[] = "\nptpb: interrupted; finishing the current pass and writing what was "
                                    "rendered (Ctrl-C again to quit)\n";
    static const char first_term[] = "\nptpb: terminated (SIGTERM); finishing the current pass and writing what "
                                     "was rendered (a second signal quits)\n";
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    if (interrupt_flag && !(par_size() > 1 && ts.tv_sec - first_signal_s < 2))
        _exit(EXIT_INTERRUPTED);
    if (interrupt_flag)
        return;
    interrupt_flag = 1;
    first_signal_s = (sig_atomic_t)ts.tv_sec;
    if (par_rank() == 0) {
        ssize_t n = sig == SIGTERM ? write(STDERR_FILENO, first_term, sizeof first_term - 1)
                                   : write(STDERR_FILENO, first_int, sizeof first_int - 1);
        (void)n;
    }
}

/* SIGINT and SIGTERM; in an MPI job also SIGUSR1 (which mpirun forwards: `kill -USR1
 * MPIRUN_PID` stops the job and keeps the result). */
static void install_stop_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaddset(&sa.sa_mask, SIGINT);
    sigaddset(&sa.sa_mask, SIGTERM);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    if (par_size() > 1)
        sigaction(SIGUSR1, &sa, NULL);
}

/* ---------------------------------------------------------------------------------- */
/* Commands */

/* argv joined by spaces; arguments with spaces or shell characters single-quoted. */
static char *join_command_line(int argc, char **argv)
{
    size_t size = 1;
    for (int i = 0; i < argc; i++)
        size += 4 * strlen(argv[i]) + 3;
    char *s = malloc(size), *p = s;
    if (!s)
        return NULL;
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        int quote = !*a || strpbrk(a, " \t\n'\"\\$`*?[]{}()<>|&;#~!") != NULL;
        if (i)
            *p++ = ' ';
        if (quote)
            *p++ = '\'';
        for (; *a; a++) {
            if (*a == '\'' && quote) {
                memcpy(p, "'\\''", 4);
                p += 4;
            } else {
                *p++ = *a;
            }
        }
        if (quote)
            *p++ = '\'';
    }
    *p = 0;
    return s;
}

/* A scene that does not load: 2 for bad input (syntax, meaning, arguments, a film above
 * the memory limit, a scene path that names no file), 1 when an existing file could not
 * be read (I/O) or the library failed. */
static int load_status_exit(ptpb_status st, const char *path)
{
    struct stat sb;
    switch (st) {
    case PTPB_OK: return 0;
    case PTPB_ERR_SYNTAX:
    case PTPB_ERR_SCENE:
    case PTPB_ERR_ARGUMENT:
    case PTPB_ERR_MEMORY: return EXIT_USAGE;
    case PTPB_ERR_IO: return stat(path, &sb) != 0 && (errno == ENOENT || errno == ENOTDIR) ? EXIT_USAGE : 1;
    case PTPB_ERR_INTERNAL: return 1;
    }
    return 1;
}

static int load_scene(const struct cli *c, ptpb_scene **scene)
{
    ptpb_error_clear();
    ptpb_load_options lo;
    ptpb_load_options_default(&lo);
    FILE *warn = par_rank() > 0 ? fopen("/dev/null", "w") : NULL; /* rank 0 warns */
    lo.overrides = c->sets;
    lo.n_overrides = c->n_sets;
    lo.warn_stream = warn ? warn : stderr;
    lo.allow_outside = c->allow_outside;
    ptpb_status st = ptpb_scene_load_with(c->scene, NULL, &lo, scene);
    if (warn)
        fclose(warn);
    if (st != PTPB_OK) {
        if (par_rank() == 0)
            library_error(c->scene);
        return load_status_exit(st, c->scene);
    }
    return 0;
}

static int count_frames(const char *dir)
{
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/frames", dir);
    DIR *d = opendir(path);
    if (!d)
        return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        size_t len = strlen(e->d_name);
        n += strncmp(e->d_name, "frame_", 6) == 0 && len > 4 && strcmp(e->d_name + len - 4, ".png") == 0;
    }
    closedir(d);
    return n;
}

static double reduce_seconds; /* the final reduction of the ranks' films */
static double now_seconds(void);

static void print_summary(const struct cli *c, const ptpb_film *film)
{
    int w, h, t;
    ptpb_film_dims(film, &w, &h, &t);
    printf("wrote %s/transient.npy (%d x %d x %d x 3), %s/steady.png", c->out_dir, h, w, t, c->out_dir);
    int frames = count_frames(c->out_dir);
    if (frames > 0)
        printf(", %s/frames/ (%d frames)", c->out_dir, frames);
    char capture[PATH_MAX];
    snprintf(capture, sizeof capture, "%s/capture.hdf5", c->out_dir);
    if (access(capture, F_OK) == 0)
        printf(", %s", capture);
    printf(", %s/meta.json\n", c->out_dir);
    printf("render time %.2f s, %llu samples per pixel\n", ptpb_film_wall_seconds(film),
           (unsigned long long)ptpb_film_samples(film));
    if (par_size() > 1)
        printf("%d ranks; the film reduced into rank 0 in %.3f s\n", par_size(), reduce_seconds);
}

static void render_options(const struct cli *c, ptpb_render_options *ro)
{
    ptpb_render_options_default(ro);
    if (c->threads > 0)
        ro->threads = c->threads;
    if (c->seed_set) {
        ro->seed_set = 1;
        ro->seed = c->seed;
    }
    if (c->memory_gib > 0.0)
        ro->memory_limit_bytes = c->memory_gib * GIB;
    ro->interrupt = &interrupt_flag;
}

static int render_status_exit(ptpb_status st)
{
    switch (st) {
    case PTPB_OK: return 0;
    case PTPB_ERR_SYNTAX:
    case PTPB_ERR_SCENE:
    case PTPB_ERR_ARGUMENT:
    case PTPB_ERR_MEMORY: return EXIT_USAGE;
    case PTPB_ERR_IO:
    case PTPB_ERR_INTERNAL: return 1;
    }
    return 1;
}

static int write_outputs(const struct cli *c, ptpb_output_dir *dir, const ptpb_film *film, const ptpb_scene *scene,
                         char *cmdline)
{
    ptpb_output_options oo;
    ptpb_output_options_default(&oo);
    oo.exposure_ev = c->exposure_ev;
    oo.auto_exposure = c->auto_exposure;
    oo.frames_every = c->frames_every;
    oo.command_line = cmdline;
    ptpb_error_clear();
    if (ptpb_output_dir_write(dir, film, scene, &oo) != PTPB_OK) {
        library_error(NULL);
        return 1;
    }
    if (ptpb_film_interrupted(film))
        fprintf(stderr, "ptpb: interrupted: wrote partial result\n");
    else if (ptpb_film_timed_out(film) && !c->quiet)
        fprintf(stderr, "ptpb: stopped at renderer.timeout after %.1f s (a normal end)\n", ptpb_film_wall_seconds(film));
    if (!c->quiet)
        print_summary(c, film);
    return 0;
}

/* ---- ptpb_work for the ranks of this job (parallel.h; one rank without MPI) */

struct job {
    const struct cli *c;
    const ptpb_scene *scene;
    char path[PATH_MAX];   /* DIR/checkpoint */
    double last_s;         /* when the last checkpoint was written (rank 0's clock) */
};

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* par_reduce_film, its time kept for the summary */
static ptpb_status timed_reduce(ptpb_film *film)
{
    double t0 = now_seconds();
    ptpb_status st = par_reduce_film(film);
    reduce_seconds = now_seconds() - t0;
    return st;
}

/* After every round: rank 0 asks for a checkpoint every --checkpoint-every seconds. */
static int job_sync(void *user, int flags)
{
    struct job *j = user;
    if (par_rank() == 0 && j->c->checkpoint_every > 0 && now_seconds() - j->last_s >= j->c->checkpoint_every)
        flags |= PTPB_SYNC_CHECKPOINT;
    return par_or(flags);
}

/* The sum of every rank's film (and units) into DIR/checkpoint; the same status on every rank. */
static ptpb_status write_checkpoint(struct job *j, ptpb_film *film)
{
    ptpb_error_clear();
    int64_t units = par_sum_i64(ptpb_film_units_done(film));
    ptpb_status st = timed_reduce(film);
    if (st == PTPB_OK && par_rank() == 0) {
        ptpb_film_set_units_done(film, units);
        st = ptpb_checkpoint_write(film, j->scene, j->path);
        if (st != PTPB_OK)
            library_error(NULL);
    }
    j->last_s = now_seconds();
    return (ptpb_status)par_bcast_i64(st);
}

/* A periodic checkpoint during the render: reduce into a copy of rank 0's film. */
static ptpb_status job_checkpoint(void *user, const ptpb_film *film)
{
    struct job *j = user;
    if (par_size() == 1) {
        ptpb_error_clear();
        ptpb_status st = ptpb_checkpoint_write(film, j->scene, j->path);
        if (st != PTPB_OK)
            library_error(NULL);
        j->last_s = now_seconds();
        return st;
    }
    /* rank 0 sums into a copy (its film goes on rendering); the others only send theirs */
    ptpb_film *sum = NULL;
    if (par_rank() == 0 && ptpb_film_clone(film, &sum) != PTPB_OK) {
        library_error(NULL);
        par_abort(1);
    }
    ptpb_status st = write_checkpoint(j, sum ? sum : (ptpb_film *)film);
    ptpb_film_destroy(sum);
    return st;
}

/* --resume: rank 0 reads and checks DIR/checkpoint; every rank learns how many units
 * it holds, or that it was refused (exit 2) or unreadable (exit 1). */
static int read_resume(struct job *j, ptpb_scene *scene, const ptpb_render_options *ro, ptpb_work *w,
                       ptpb_film **base)
{
    int64_t start = 0, rc = 0;
    if (par_rank() == 0) {
        ptpb_error_clear();
        ptpb_status st = ptpb_checkpoint_read(j->path, scene, ro, base);
        if (st != PTPB_OK) {
            library_error(NULL);
            rc = render_status_exit(st);
        } else {
            start = ptpb_film_units_done(*base);
        }
    }
    if ((rc = par_bcast_i64(rc)) != 0)
        return (int)rc;
    w->start = par_bcast_i64(start);
    w->base = *base;
    return 0;
}

static int run_render(const struct cli *c, ptpb_scene *scene, char *cmdline)
{
    ptpb_render_options ro;
    render_options(c, &ro);
    struct progress_bar bar;
    progress_bar_start(&bar);
    if (isatty(STDERR_FILENO) && !c->no_progress && par_rank() == 0) {
        ro.on_progress = progress_bar_report;
        ro.user = &bar;
    }
    install_stop_signals();
    /* rank 0 writes DIR: it is created, checked and locked before the render starts, and
     * stays locked until the outputs are written (or the process ends) */
    ptpb_output_dir *dir = NULL;
    ptpb_error_clear();
    if (par_rank() == 0 && ptpb_output_dir_open(c->out_dir, &dir) != PTPB_OK) {
        library_error(NULL);
        if (par_size() > 1)
            par_abort(1);
        return 1;
    }
    /* checkpoints of this render go into DIR from now on: meta.json (of an earlier render)
     * goes first */
    if (dir && !c->no_checkpoint && ptpb_output_dir_begin(dir) != PTPB_OK) {
        library_error(NULL);
        if (par_size() > 1)
            par_abort(1);
        ptpb_output_dir_close(dir);
        return 1;
    }
    struct job job = {c, scene, "", now_seconds()};
    snprintf(job.path, sizeof job.path, "%s/checkpoint", c->out_dir);
    ptpb_work work = {par_rank(), par_size(), 0, NULL, job_sync, c->no_checkpoint ? NULL : job_checkpoint, &job};
    ro.work = &work;
    ptpb_film *film = NULL, *base = NULL;
    int rc = c->resume ? read_resume(&job, scene, &ro, &work, &base) : 0;
    if (rc) {
        ptpb_output_dir_close(dir);
        return rc;
    }
    /* the render starts here (after the output directory's checks and the resume) */
    if (!c->quiet && par_rank() == 0) {
        int w, h, bins;
        ptpb_scene_film_dims(scene, &w, &h, &bins);
        size_t bytes = ptpb_scene_film_bytes(scene);
        if (bytes != SIZE_MAX)
            fprintf(stderr, "ptpb: film %d x %d pixels x %d bins x RGB (double sums): %.1f MiB\n", w, h, bins,
                    (double)bytes / 1048576.0);
    }
    ptpb_error_clear();
    ptpb_status st = ptpb_render(scene, &ro, &film);
    progress_bar_end(&bar);
    ptpb_film_destroy(base);
    if (st != PTPB_OK) {
        /* a refused resume fails alike on every rank: rank 0 says it; other failures may
         * be one rank's own (memory): it says it and the job ends */
        if (par_rank() == 0 || st != PTPB_ERR_ARGUMENT)
            library_error(c->resume ? job.path : NULL);
        if (par_size() > 1 && st != PTPB_ERR_ARGUMENT)
            par_abort(render_status_exit(st));
        ptpb_output_dir_close(dir);
        return render_status_exit(st);
    }
    /* the job's result: every rank's sums into rank 0's film, then the checkpoint (unless
     * a stop inside a unit left part of one in it) and the outputs */
    if (c->no_checkpoint || ptpb_film_partial(film)) {
        int64_t units = par_sum_i64(ptpb_film_units_done(film));
        if (timed_reduce(film) == PTPB_OK && par_rank() == 0)
            ptpb_film_set_units_done(film, units);
    } else if (write_checkpoint(&job, film) != PTPB_OK) {
        rc = 1;
    }
    if (par_rank() == 0) {
        if (ptpb_film_finish(film) != PTPB_OK) {
            library_error(NULL);
            rc = rc ? rc : EXIT_USAGE;
        }
        if (ptpb_film_partial(film) && !c->no_checkpoint && !c->quiet)
            fprintf(stderr, access(job.path, F_OK) == 0
                                ? "ptpb: stopped inside a work unit: %s is the one of the last round's end\n"
                                : "ptpb: stopped inside a work unit: no checkpoint written (%s)\n",
                    job.path);
        if (!rc) /* never outputs of an overflowed film */
            rc = write_outputs(c, dir, film, scene, cmdline);
    }
    ptpb_film_destroy(film);
    ptpb_output_dir_close(dir);
    return rc;
}

static int cmd_render(int argc, char **argv)
{
    command = "render";
    struct cli c;
    const char **sets = malloc((size_t)argc * sizeof *sets);
    if (!sets)
        return 1;
    cli_defaults(&c, sets);
    int rc = parse_args(argc, argv, 2, &c, 1);
    if (!rc && c.help)
        fputs(usage_render, stdout);
    ptpb_scene *scene = NULL;
    if (!rc && !c.help)
        rc = load_scene(&c, &scene);
    if (!rc && !c.help) {
        char *cmdline = join_command_line(argc, argv);
        rc = run_render(&c, scene, cmdline);
        free(cmdline);
    }
    ptpb_scene_destroy(scene);
    free(sets);
    return rc;
}

static int cmd_info(int argc, char **argv)
{
    command = "info";
    struct cli c;
    const char **sets = malloc((size_t)argc * sizeof *sets);
    if (!sets)
        return 1;
    cli_defaults(&c, sets);
    int rc = parse_args(argc, argv, 2, &c, 0);
    if (!rc && c.help)
        fputs(usage_info, stdout);
    ptpb_scene *scene = NULL;
    if (!rc && !c.help)
        rc = load_scene(&c, &scene);
    if (!rc && !c.help)
        ptpb_scene_print_info(scene, stdout);
    ptpb_scene_destroy(scene);
    free(sets);
    return rc;
}

static int cmd_help(int argc, char **argv)
{
    if (argc < 3) {
        fputs(usage_main, stdout);
        return 0;
    }
    if (argc > 3)
        return usage_error("help: expected one command, got '%s ...'", argv[2]);
    if (cmd_tool_help(argv[2]) == 0)
        return 0;
    if (strcmp(argv[2], "render") == 0)
        fputs(usage_render, stdout);
    else if (strcmp(argv[2], "info") == 0)
        fputs(usage_info, stdout);
    else if (strcmp(argv[2], "help") == 0)
        fputs(usage_main, stdout);
    else
        return usage_error("help: unknown command '%s'", argv[2]);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc >= 2 && strcmp(argv[1], "render") == 0) {
        par_init(&argc, &argv);
        int rc = cmd_render(argc, argv);
        par_finalize();
        return rc;
    }
    if (argc < 2) {
        fputs(usage_main, stderr);
        return EXIT_USAGE;
    }
    const char *cmd = argv[1];
    if (strcmp(cmd, "info") == 0)
        return cmd_info(argc, argv);
    if (strcmp(cmd, "help") == 0)
        return cmd_help(argc, argv);
    if (strcmp(cmd, "video") == 0)
        return cmd_video(argc - 2, argv + 2);
    if (strcmp(cmd, "profile") == 0)
        return cmd_profile(argc - 2, argv + 2);
    if (strcmp(cmd, "streak") == 0)
        return cmd_streak(argc - 2, argv + 2);
    if (strcmp(cmd, "view") == 0)
        return cmd_view(argc - 2, argv + 2);
    if (strcmp(cmd, "converge") == 0)
        return cmd_converge(argc - 2, argv + 2);
    if (strcmp(cmd, "backproject") == 0)
        return cmd_backproject(argc - 2, argv + 2);
    if (strcmp(cmd, "sensor") == 0)
        return cmd_sensor(argc - 2, argv + 2);
    if (strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0) {
        fputs(usage_main, stdout);
        return 0;
    }
    if (strcmp(cmd, "--version") == 0) {
        printf("ptpb %s\n", PTPB_VERSION);
        return 0;
    }
    if (cmd[0] == '-')
        return usage_error("unknown option '%s'", cmd);
    return usage_error("unknown command '%s'", cmd);
}
