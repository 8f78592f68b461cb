/* cmd_sensor.c - `ptpb sensor DIR`: a SPAD-like sensor (time-correlated single-photon
 * counting) applied to a render as a post-process; written for nlos captures, usable on
 * any transient render.
 *
 * Model, per pixel and time bin t (width dt ns), for one laser pulse:
 *   lambda[t] = K (irf * S)[t] + (dark_rate + ambient_rate) dt 1e-9
 * S = the bin's radiance integral, mean over RGB (the laser's wavelength when the channels
 * agree; W sr^-1 m^-2 ns per pulse of laser_power W x 1 ns), irf the timing jitter (a
 * Gaussian of the given FWHM in ps, or a CSV "t_ps,weight" resampled onto the bins and
 * normalised; the convolution keeps light inside the window only), and
 * K = efficiency x etendue x 1e-9 / (h c / wavelength) the detected photons per unit of S.
 * Counts over `pulses` pulses: without dead time, Poisson(pulses lambda[t]) per bin; with
 * a dead time, every pulse period is simulated (non-paralyzable: after each detection the
 * SPAD is blind for dead_time ns; the laser period is taken longer than the window plus
 * the dead time, so pulses are independent): arrivals of the inhomogeneous Poisson
 * process of rate lambda, drawn by inverting its cumulative, skip the dead intervals.
 * Seeded: pixel p draws from its own stream (seed, p), whatever the thread count.
 * Writes PREFIX.npy (counts) and PREFIX_expected.npy (pulses lambda, before the noise,
 * i.e. with no dead time), float32 (H, W, T) (the film's layout without channels), and
 * for an nlos render with capture.hdf5, PREFIX.hdf5: the capture in tal's layout with H
 * the counts (T, Sx, Sy) and the sensor settings in scene_info.sensor. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "commands.h"
#include "ptpb.h"
#include "render_dir.h"
#include "tool.h"

#define CMD "sensor"
#define PLANCK_J_S 6.62607015e-34
#define C_M_PER_S 299792458.0

const char cmd_sensor_usage[] =
    "usage: ptpb sensor DIR [options]\n"
    "\n"
    "A SPAD-like sensor (time-correlated single-photon counting) as a post-process of a\n"
    "render: timing jitter, Poisson photon counts from the expected signal over a number of\n"
    "laser pulses, dark counts, ambient light and an optional dead time; seeded. Writes\n"
    "PREFIX.npy (counts, float32 (H, W, T)), PREFIX_expected.npy (the expected counts) and,\n"
    "for an nlos render with capture.hdf5, PREFIX.hdf5 (tal's layout, H = the counts).\n"
    "\n"
    "options:\n"
    "  --pulses N            laser pulses accumulated (default 100000)\n"
    "  --efficiency E        photon detection efficiency, 0 < E <= 1 (default 0.3)\n"
    "  --etendue G           collection etendue of one pixel, m^2 sr (default 1e-6)\n"
    "  --wavelength NM       laser wavelength in nm, for the photon energy (default 532)\n"
    "  --jitter-fwhm PS      Gaussian timing jitter, full width at half maximum, ps (default 0)\n"
    "  --irf FILE            instrument response instead: CSV lines \"t_ps,weight\"\n"
    "  --dark-rate HZ        dark counts per second (default 0)\n"
    "  --ambient-rate HZ     detected ambient photons per second (default 0)\n"
    "  --dead-time NS        dead time after each detection, ns (default 0: none)\n"
    "  --seed N              random seed (default 1)\n"
    "  -o, --output PREFIX   output prefix (default DIR/counts)\n"
    "  -h, --help            show this help\n"
    "\n"
    "Exit status: 0 done, 1 write failure or out of memory, 2 bad option or directory.\n";

enum { OPT_PULSES = 1, OPT_EFF, OPT_ETENDUE, OPT_WAVE, OPT_JITTER, OPT_IRF, OPT_DARK, OPT_AMBIENT, OPT_DEAD,
       OPT_SEED, OPT_OUTPUT, OPT_HELP };

static const struct tool_option options[] = {
    {"--pulses", NULL, 1, OPT_PULSES},       {"--efficiency", NULL, 1, OPT_EFF},
    {"--etendue", NULL, 1, OPT_ETENDUE},     {"--wavelength", NULL, 1, OPT_WAVE},
    {"--jitter-fwhm", NULL, 1, OPT_JITTER},  {"--irf", NULL, 1, OPT_IRF},
    {"--dark-rate", NULL, 1, OPT_DARK},      {"--ambient-rate", NULL, 1, OPT_AMBIENT},
    {"--dead-time", NULL, 1, OPT_DEAD},      {"--seed", NULL, 1, OPT_SEED},
    {"--output", "-o", 1, OPT_OUTPUT},       {"--help", "-h", 0, OPT_HELP},
    {NULL, NULL, 0, 0},
};

struct sensor_cli {
    const char *dir, *out, *irf;
    double pulses, efficiency, etendue, wavelength_nm, jitter_ps, dark_hz, ambient_hz, dead_ns;
    unsigned long long seed;
    int help;
};

/* A number option: finite, >= lo (> lo when strict), <= hi. */
static int number(const char *name, const char *v, double lo, int strict, double hi, double *out)
{
    if (!tool_parse_double(v, out) || !isfinite(*out) || *out < lo || (strict && *out == lo) || *out > hi)
        return tool_usage_error(CMD, "%s: expected a number %s %g%s, got '%s'", name, strict ? ">" : ">=", lo,
                                hi < INFINITY ? " and <= 1" : "", v);
    return 0;
}

static int take_option(void *ctx, int id, const char *v)
{
    struct sensor_cli *c = ctx;
    switch (id) {
    case OPT_PULSES:
        if (number("--pulses", v, 1, 0, INFINITY, &c->pulses))
            return TOOL_EXIT_USAGE;
        if (c->pulses != floor(c->pulses) || c->pulses > 1e12)
            return tool_usage_error(CMD, "--pulses: expected an integer 1 .. 1e12, got '%s'", v);
        return 0;
    case OPT_EFF: return number("--efficiency", v, 0, 1, 1, &c->efficiency);
    case OPT_ETENDUE: return number("--etendue", v, 0, 1, INFINITY, &c->etendue);
    case OPT_WAVE: return number("--wavelength", v, 0, 1, INFINITY, &c->wavelength_nm);
    case OPT_JITTER: return number("--jitter-fwhm", v, 0, 0, INFINITY, &c->jitter_ps);
    case OPT_IRF:
        if (!*v)
            return tool_usage_error(CMD, "--irf: expected a CSV file, got ''");
        c->irf = v;
        return 0;
    case OPT_DARK: return number("--dark-rate", v, 0, 0, INFINITY, &c->dark_hz);
    case OPT_AMBIENT: return number("--ambient-rate", v, 0, 0, INFINITY, &c->ambient_hz);
    case OPT_DEAD: return number("--dead-time", v, 0, 0, INFINITY, &c->dead_ns);
    case OPT_SEED: {
        char *end;
        errno = 0;
        c->seed = strtoull(v, &end, 10);
        if (!*v || *end || errno || *v == '-')
            return tool_usage_error(CMD, "--seed: expected a non-negative integer, got '%s'", v);
        return 0;
    }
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
    struct sensor_cli *c = ctx;
    return tool_take_dir(CMD, &c->dir, v);
}

static int parse(struct sensor_cli *c, int argc, char **argv)
{
    memset(c, 0, sizeof *c);
    c->pulses = 1e5, c->efficiency = 0.3, c->etendue = 1e-6, c->wavelength_nm = 532, c->seed = 1;
    struct tool_args a;
    tool_args_init(&a, CMD, argc, argv);
    int rc = tool_parse_all(&a, options, take_option, take_dir, c, &c->help);
    if (rc || c->help)
        return rc;
    if (!c->dir)
        return tool_usage_error(CMD, "missing render directory DIR");
    if (c->irf && c->jitter_ps > 0)
        return tool_usage_error(CMD, "give --jitter-fwhm or --irf, not both");
    return 0;
}

/* ---------------------------------------------------------------- the timing response */

/* The response on bin offsets -half .. half: kernel[half + j] (sums to 1). */
struct irf {
    int half;
    double *k;
};

static int gaussian_irf(double fwhm_ps, double bin_ns, struct irf *r)
{
    double sigma = fwhm_ps * 1e-3 / (2.0 * sqrt(2.0 * log(2.0))) / bin_ns; /* in bins */
    r->half = (int)ceil(6.0 * sigma);
    r->k = malloc(sizeof *r->k * (size_t)(2 * r->half + 1));
    if (!r->k)
        return -1;
    double sum = 0;
    for (int j = -r->half; j <= r->half; j++) {
        double a = (j - 0.5) / (sigma * sqrt(2.0)), b = (j + 0.5) / (sigma * sqrt(2.0));
        sum += r->k[r->half + j] = 0.5 * (erf(b) - erf(a));
    }
    for (int j = 0; j <= 2 * r->half; j++)
        r->k[j] /= sum;
    return 0;
}

/* The CSV's weight at t_ps, linear between its samples, 0 outside. */
static double irf_at(const double *t, const double *w, int n, double x)
{
    if (x < t[0] || x > t[n - 1])
        return 0;
    int i = 0;
    while (i + 1 < n - 1 && t[i + 1] < x)
        i++;
    double f = t[i + 1] > t[i] ? (x - t[i]) / (t[i + 1] - t[i]) : 0;
    return w[i] + f * (w[i + 1] - w[i]);
}

static int csv_irf(const char *path, double bin_ns, struct irf *r)
{
    char *text;
    size_t size;
    if (tool_read_file(path, &text, &size))
        return tool_fail(CMD, TOOL_EXIT_USAGE, "--irf %s: cannot read it", path);
    int n = 0, cap = 64, line = 0, rc = 0;
    double *t = malloc(sizeof *t * cap), *w = malloc(sizeof *w * cap);
    for (char *save = NULL, *s = strtok_r(text, "\n", &save); s && !rc; s = strtok_r(NULL, "\n", &save)) {
        line++;
        while (*s == ' ' || *s == '\t')
            s++;
        if (!*s || *s == '#' || *s == '\r')
            continue;
        double a, b;
        char extra;
        if (sscanf(s, "%lf , %lf %c", &a, &b, &extra) != 2 || !isfinite(a) || !isfinite(b) || b < 0 ||
            (n > 0 && !(a > t[n - 1]))) {
            if (n == 0 && line == 1 && !strchr("0123456789+-.", *s))
                continue; /* a header line */
            rc = tool_fail(CMD, TOOL_EXIT_USAGE, "--irf %s:%d: expected \"t_ps,weight\" (t increasing, weight >= 0)",
                           path, line);
            break;
        }
        if (n == cap) {
            cap *= 2;
            t = realloc(t, sizeof *t * cap), w = realloc(w, sizeof *w * cap);
        }
        t[n] = a, w[n] = b, n++;
    }
    free(text);
    if (!rc && n < 2)
        rc = tool_fail(CMD, TOOL_EXIT_USAGE, "--irf %s: needs at least two lines \"t_ps,weight\"", path);
    double bin_ps = bin_ns * 1e3, sum = 0;
    if (!rc) {
        int lo = (int)floor(t[0] / bin_ps - 0.5), hi = (int)ceil(t[n - 1] / bin_ps + 0.5);
        r->half = abs(lo) > abs(hi) ? abs(lo) : abs(hi);
        r->k = calloc((size_t)(2 * r->half + 1), sizeof *r->k);
        for (int j = -r->half; j <= r->half && r->k; j++) {
            double acc = 0; /* the mean over the bin, 32 samples */
            for (int q = 0; q < 32; q++)
                acc += irf_at(t, w, n, (j - 0.5 + (q + 0.5) / 32.0) * bin_ps);
            sum += r->k[r->half + j] = acc;
        }
        if (!r->k)
            rc = tool_fail(CMD, 1, "out of memory");
        else if (!(sum > 0))
            rc = tool_fail(CMD, TOOL_EXIT_USAGE, "--irf %s: its weights are all zero", path);
        for (int j = 0; !rc && j <= 2 * r->half; j++)
            r->k[j] /= sum;
    }
    free(t), free(w);
    return rc;
}

/* ---------------------------------------------------------------- random numbers */

static uint64_t splitmix(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Uniform in (0, 1). */
static double uniform(uint64_t *s) { return ((double)(splitmix(s) >> 11) + 0.5) * 0x1.0p-53; }

/* Poisson(mu): inversion for small means, Hormann's transformed rejection (PTRS) above. */
static double poisson(uint64_t *s, double mu)
{
    if (!(mu > 0))
        return 0;
    if (mu < 10) {
        double l = exp(-mu), p = uniform(s);
        int k = 0;
        while (p > l) {
            p *= uniform(s);
            k++;
        }
        return k;
    }
    double slam = sqrt(mu), loglam = log(mu), b = 0.931 + 2.53 * slam, a = -0.059 + 0.02483 * b;
    double invalpha = 1.1239 + 1.1328 / (b - 3.4), vr = 0.9277 - 3.6224 / (b - 2);
    for (;;) {
        double u = uniform(s) - 0.5, v = uniform(s), us = 0.5 - fabs(u);
        double k = floor((2 * a / us + b) * u + mu + 0.43);
        if (us >= 0.07 && v <= vr)
            return k;
        if (k < 0 || (us < 0.013 && v > us))
            continue;
        if (log(v) + log(invalpha) - log(a / (us * us) + b) <= -mu + k * loglam - lgamma(k + 1))
            return k;
    }
}

/* One pixel's counts over `pulses` pulse periods with dead time `dead` (in bins): cum[t]
 * = sum of lambda over bins < t (T + 1 entries). */
static void dead_time_counts(uint64_t *s, const double *lambda, const double *cum, int T, double pulses, double dead,
                             float *counts)
{
    for (double p = 0; p < pulses; p++) {
        double base = 0;
        for (;;) {
            double target = base - log(uniform(s));
            if (!(target < cum[T]))
                break;
            int lo = 0, hi = T; /* cum[lo] <= target < cum[lo + 1] */
            while (hi - lo > 1) {
                int mid = (lo + hi) / 2;
                if (cum[mid] <= target)
                    lo = mid;
                else
                    hi = mid;
            }
            counts[lo] += 1;
            double x = lo + (target - cum[lo]) / lambda[lo] + dead;
            if (!(x < T))
                break;
            int b = (int)x;
            base = cum[b] + (x - b) * lambda[b];
        }
    }
}

/* ---------------------------------------------------------------- the sensor */

struct sensor_out {
    float *counts, *expected; /* (H, W, T) */
};

static void pixel(const struct sensor_cli *c, const struct render_dir *r, const struct irf *irf, int x, int y,
                  double *work, struct sensor_out *o)
{
    int T = r->bins;
    double K = c->efficiency * c->etendue * 1e-9 * (c->wavelength_nm * 1e-9) / (PLANCK_J_S * C_M_PER_S);
    double background = (c->dark_hz + c->ambient_hz) * r->bin_ns * 1e-9;
    const float *px = render_dir_pixel(r, x, y);
    double *lambda = work, *cum = work + T;
    for (int t = 0; t < T; t++) {
        double acc = 0;
        for (int j = -irf->half; j <= irf->half; j++) {
            int src = t - j;
            if (src >= 0 && src < T)
                acc += irf->k[irf->half + j] * (px[3 * src] + px[3 * src + 1] + px[3 * src + 2]) / 3.0;
        }
        lambda[t] = K * acc + background;
    }
    size_t at = ((size_t)y * r->width + x) * (size_t)T;
    uint64_t s = c->seed * 0x9E3779B97F4A7C15ull ^ (uint64_t)(y * r->width + x) * 0xD1B54A32D192ED03ull;
    splitmix(&s);
    for (int t = 0; t < T; t++) {
        o->expected[at + t] = (float)(c->pulses * lambda[t]);
        o->counts[at + t] = c->dead_ns > 0 ? 0.0f : (float)poisson(&s, c->pulses * lambda[t]);
    }
    if (c->dead_ns > 0) {
        cum[0] = 0;
        for (int t = 0; t < T; t++)
            cum[t + 1] = cum[t] + lambda[t];
        dead_time_counts(&s, lambda, cum, T, c->pulses, c->dead_ns / r->bin_ns, o->counts + at);
    }
}

static int simulate(const struct sensor_cli *c, const struct render_dir *r, const struct irf *irf,
                    struct sensor_out *o)
{
    size_t n = (size_t)r->width * r->height * r->bins;
    o->counts = malloc(n * sizeof(float));
    o->expected = malloc(n * sizeof(float));
    if (!o->counts || !o->expected)
        return tool_fail(CMD, 1, "out of memory");
    int failed = 0;
#pragma omp parallel
    {
        double *work = malloc(sizeof(double) * (2 * (size_t)r->bins + 1));
        if (!work) {
#pragma omp atomic write
            failed = 1;
        }
#pragma omp for schedule(dynamic, 4)
        for (int p = 0; p < r->width * r->height; p++)
            if (work)
                pixel(c, r, irf, p % r->width, p / r->width, work, o);
        free(work);
    }
    return failed ? tool_fail(CMD, 1, "out of memory") : 0;
}

static char *settings_json(const struct sensor_cli *c)
{
    char *buf = malloc(1024);
    if (buf)
        snprintf(buf, 1024,
                 "{\"model\": \"spad\", \"pulses\": %.17g, \"efficiency\": %.17g, \"etendue_m2_sr\": %.17g, "
                 "\"wavelength_nm\": %.17g, \"jitter_fwhm_ps\": %.17g, \"irf_csv\": %s%s%s, \"dark_rate_hz\": %.17g, "
                 "\"ambient_rate_hz\": %.17g, \"dead_time_ns\": %.17g, \"seed\": %llu, \"signal\": \"mean over RGB\"}",
                 c->pulses, c->efficiency, c->etendue, c->wavelength_nm, c->jitter_ps, c->irf ? "\"" : "",
                 c->irf ? "given" : "null", c->irf ? "\"" : "", c->dark_hz, c->ambient_hz, c->dead_ns, c->seed);
    return buf;
}

/* PREFIX.hdf5 from DIR/capture.hdf5 with H = the counts in (T, Sx, Sy). */
static int write_hdf5(const struct sensor_cli *c, const struct render_dir *r, const float *counts, const char *prefix)
{
    char src[PATH_MAX], dst[PATH_MAX + 8];
    snprintf(src, sizeof src, "%s/capture.hdf5", c->dir);
    snprintf(dst, sizeof dst, "%s.hdf5", prefix);
    if (access(src, R_OK) != 0) {
        fprintf(stderr, "ptpb: sensor: no %s (not an nlos render, or built without HDF5): %s not written\n", src, dst);
        return 0;
    }
    int T = r->bins, sx = r->width, sy = r->height;
    float *h = malloc(sizeof *h * (size_t)T * sx * sy);
    char *json = settings_json(c);
    if (!h || !json) {
        free(h), free(json);
        return tool_fail(CMD, 1, "out of memory");
    }
    for (int y = 0; y < sy; y++)
        for (int x = 0; x < sx; x++)
            for (int t = 0; t < T; t++)
                h[((size_t)t * sx + x) * sy + y] = counts[((size_t)y * sx + x) * T + t];
    ptpb_error_clear();
    int rc = ptpb_capture_hdf5_replace_h(src, dst, h, (size_t)T * sx * sy, json) == PTPB_OK
                 ? 0
                 : tool_library_error(CMD, 1);
    if (!rc)
        printf("wrote %s (tal's layout, H = the counts)\n", dst);
    free(h), free(json);
    return rc;
}

static int write_outputs(const struct sensor_cli *c, const struct render_dir *r, const struct sensor_out *o)
{
    char prefix[PATH_MAX - 32], npy[PATH_MAX], exp_npy[PATH_MAX];
    if (c->out)
        snprintf(prefix, sizeof prefix, "%s", c->out);
    else
        snprintf(prefix, sizeof prefix, "%s/counts", c->dir);
    snprintf(npy, sizeof npy, "%s.npy", prefix);
    snprintf(exp_npy, sizeof exp_npy, "%s_expected.npy", prefix);
    size_t shape[3] = {(size_t)r->height, (size_t)r->width, (size_t)r->bins};
    ptpb_error_clear();
    if (ptpb_npy_write_f32(npy, o->counts, 3, shape) != PTPB_OK ||
        ptpb_npy_write_f32(exp_npy, o->expected, 3, shape) != PTPB_OK)
        return tool_library_error(CMD, 1);
    double total = 0, expected = 0;
    for (size_t i = 0; i < shape[0] * shape[1] * shape[2]; i++)
        total += o->counts[i], expected += o->expected[i];
    printf("wrote %s and %s (%zu x %zu x %zu): %.0f counts (expected %.4g without dead time)\n", npy, exp_npy,
           shape[0], shape[1], shape[2], total, expected);
    return write_hdf5(c, r, o->counts, prefix);
}

int cmd_sensor(int argc, char **argv)
{
    struct sensor_cli c;
    int rc = parse(&c, argc, argv);
    if (tool_parsed(rc, c.help, cmd_sensor_usage))
        return rc;
    struct render_dir r;
    if ((rc = render_dir_load(&r, c.dir, CMD)) != 0)
        return rc;
    struct irf irf = {0, NULL};
    double one = 1.0;
    if (c.irf)
        rc = csv_irf(c.irf, r.bin_ns, &irf);
    else if (c.jitter_ps > 0)
        rc = gaussian_irf(c.jitter_ps, r.bin_ns, &irf) ? tool_fail(CMD, 1, "out of memory") : 0;
    else
        irf.k = &one;
    struct sensor_out o = {NULL, NULL};
    if (!rc)
        rc = simulate(&c, &r, &irf, &o);
    if (!rc)
        rc = write_outputs(&c, &r, &o);
    if (irf.k != &one)
        free(irf.k);
    free(o.counts), free(o.expected);
    render_dir_fini(&r);
    return rc;
}
