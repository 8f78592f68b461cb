/* film.c - the transient film: creation, deposits with exact emission profiles, and the
 * final division by sample counts. Bin j covers [t_min + j dt, t_min + (j + 1) dt). */
#include "film/film.h"

#include <assert.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/buffer.h"
#include "core/checked.h"
#include "core/status.h"
#include "lights/light.h"

/* Element counts of the three blocks; 0 if a size overflows size_t (or is not positive). */
static int film_counts(int width, int height, int bins, size_t *px, size_t *cube)
{
    return width > 0 && height > 0 && bins > 0 && size_mul_ok((size_t)width, (size_t)height, px) &&
           size_mul3_ok(*px, (size_t)bins, 3, cube);
}

size_t film_bytes(int width, int height, int bins)
{
    size_t px, cube, a, b, c, ab, total;
    if (!film_counts(width, height, bins, &px, &cube) || !size_mul_ok(cube, sizeof(double), &a) ||
        !size_mul3_ok(px, 3, sizeof(double), &b) || !size_mul_ok(px, sizeof(uint32_t), &c) ||
        !size_add_ok(a, b, &ab) || !size_add_ok(ab, c, &total))
        return SIZE_MAX;
    return total;
}

ptpb_status film_create(int width, int height, const struct transient_settings *ts, struct ptpb_film **out)
{
    struct ptpb_film *f = calloc(1, sizeof *f);
    if (!f)
        return error_set(PTPB_ERR_MEMORY, "out of memory allocating the film");
    f->width = width;
    f->height = height;
    f->windowed = ts->enabled;
    f->bins = ts->enabled ? ts->bins : 1;
    f->t_min_ns = ts->enabled ? ts->t_min_ns : 0.0;
    f->t_max_ns = ts->enabled ? ts->t_max_ns : INFINITY;
    f->bin_ns = ts->enabled ? (ts->t_max_ns - ts->t_min_ns) / ts->bins : INFINITY;
    f->inv_bin_ns = 1.0 / f->bin_ns;
    f->unwarp = ts->unwarp;
    size_t px, cube;
    if (!film_counts(width, height, f->bins, &px, &cube) || film_bytes(width, height, f->bins) == SIZE_MAX) {
        int bins = f->bins;
        ptpb_film_destroy(f);
        return error_set(PTPB_ERR_MEMORY, "a %d x %d x %d film does not fit in memory (its size overflows)", width,
                         height, bins);
    }
    /* on cache lines: a pixel's bins (200 bins: 4800 bytes) and an 8-pixel tile row of the
     * steady image (192 bytes) fill whole lines, so threads on neighbouring tiles never
     * write the same line */
    f->sums = buffer_alloc_aligned(cube, sizeof(double), 64, 1);
    f->steady = buffer_alloc_aligned(px * 3, sizeof(double), 64, 1);
    f->samples = calloc(px, sizeof(uint32_t));
    if (!f->sums || !f->steady || !f->samples) {
        int bins = f->bins;
        ptpb_film_destroy(f);
        return error_set(PTPB_ERR_MEMORY, "out of memory allocating a %d x %d x %d film", width, height, bins);
    }
    *out = f;
    return PTPB_OK;
}

static struct film_setting *add_setting(struct ptpb_film *f, const char *key, enum film_setting_type type)
{
    assert(f->n_method_settings < FILM_SETTINGS_MAX);
    if (f->n_method_settings >= FILM_SETTINGS_MAX)
        return NULL;
    struct film_setting *e = &f->method_settings[f->n_method_settings++];
    e->key = key;
    e->type = type;
    e->number = 0.0;
    e->string[0] = 0;
    return e;
}

void film_setting_number(struct ptpb_film *f, const char *key, double v)
{
    struct film_setting *e = add_setting(f, key, FILM_SETTING_NUMBER);
    if (e)
        e->number = v;
}

void film_setting_bool(struct ptpb_film *f, const char *key, int v)
{
    struct film_setting *e = add_setting(f, key, FILM_SETTING_BOOL);
    if (e)
        e->number = v != 0;
}

void film_setting_string(struct ptpb_film *f, const char *key, const char *v)
{
    struct film_setting *e = add_setting(f, key, FILM_SETTING_STRING);
    if (e)
        snprintf(e->string, sizeof e->string, "%s", v);
}

void film_setting_update(struct ptpb_film *f, const char *key, double v)
{
    for (int i = 0; i < f->n_method_settings; i++)
        if (f->method_settings[i].type == FILM_SETTING_NUMBER && strcmp(f->method_settings[i].key, key) == 0) {
            f->method_settings[i].number = v;
            return;
        }
    film_setting_number(f, key, v);
}

void ptpb_film_destroy(struct ptpb_film *f)
{
    if (!f)
        return;
    free(f->sums);
    free(f->data);
    free(f->steady);
    free(f->samples);
    free(f);
}

static double normal_cdf(double x) { return 0.5 * erfc(-x * 0.70710678118654752440); }

/* Gaussian pulse centred at c: each bin gets the Gaussian's integral over it. */
static void deposit_gaussian(struct ptpb_film *f, double *bins, double c, double sigma, rgb v)
{
    double lo = c - 8.0 * sigma, hi = c + 8.0 * sigma;
    int j0 = film_bin_floor((lo - f->t_min_ns) / f->bin_ns, 0, f->bins);
    int j1 = film_bin_floor((hi - f->t_min_ns) / f->bin_ns, -1, f->bins - 1);
    double prev = normal_cdf((f->t_min_ns + j0 * f->bin_ns - c) / sigma);
    for (int j = j0; j <= j1; j++) {
        double next = normal_cdf((f->t_min_ns + (j + 1) * f->bin_ns - c) / sigma);
        if (next > prev)
            film_add_bin(bins, j, v, next - prev);
        prev = next;
    }
}

/* Source switched on at `on`: bin j gets the duration of [on, inf) inside it. */
static void deposit_continuous(struct ptpb_film *f, double *bins, double on, rgb v)
{
    int j0 = film_bin_floor((on - f->t_min_ns) / f->bin_ns, 0, f->bins);
    for (int j = j0; j < f->bins; j++) {
        double a = f->t_min_ns + j * f->bin_ns, b = a + f->bin_ns;
        double covered = b - fmax(a, on);
        if (covered > 0)
            film_add_bin(bins, j, v, fmin(covered, f->bin_ns));
    }
}

void film_deposit(struct ptpb_film *f, int px, int py, double t_ns, rgb v, const struct emission_profile *p)
{
    double *bins = film_pixel_add_steady(f, px, py, v);
    if (!f->windowed) {
        film_add_bin(bins, 0, v, 1.0);
        return;
    }
    double t = t_ns + p->t0_ns;
    switch (p->type) {
    case PROFILE_PULSE: {
        double x = (t - f->t_min_ns) / f->bin_ns;
        if (x >= 0 && x < f->bins)
            film_add_bin(bins, (int)x, v, 1.0);
        return;
    }
    case PROFILE_GAUSSIAN:
        deposit_gaussian(f, bins, t, profile_sigma_ns(p), v);
        return;
    case PROFILE_CONTINUOUS:
        deposit_continuous(f, bins, t, v);
        return;
    }
}

/* ---- box-spread deposits (film_deposit_box) */

/* Integral over arrival times tau < x of the duration of [tau, inf) inside [a, b]. */
static double covered_integral(double x, double a, double b)
{
    if (x <= a)
        return (b - a) * x;
    if (x >= b)
        return (b - a) * a + 0.5 * (b - a) * (b - a);
    return (b - a) * a + (b * x - 0.5 * x * x) - (b * a - 0.5 * a * a);
}

/* Continuous source switched on at an arrival time uniform in [lo, hi]. */
static void box_continuous(struct ptpb_film *f, double *bins, double lo, double hi, rgb v)
{
    int j0 = film_bin_floor((lo - f->t_min_ns) / f->bin_ns, 0, f->bins);
    for (int j = j0; j < f->bins; j++) {
        double a = f->t_min_ns + j * f->bin_ns, b = a + f->bin_ns;
        double w = (covered_integral(hi, a, b) - covered_integral(lo, a, b)) / (hi - lo);
        if (w > 0)
            film_add_bin(bins, j, v, w);
    }
}

/* x Phi(x) + phi(x): an antiderivative of the normal cdf. */
static double normal_cdf_integral(double x) { return x * normal_cdf(x) + 0.39894228040143267794 * exp(-0.5 * x * x); }

/* Gaussian pulse (sigma) whose centre is uniform in [lo, hi]. */
static void box_gaussian(struct ptpb_film *f, double *bins, double lo, double hi, double sigma, rgb v)
{
    int j0 = film_bin_floor((lo - 8.0 * sigma - f->t_min_ns) / f->bin_ns, 0, f->bins);
    int j1 = film_bin_floor((hi + 8.0 * sigma - f->t_min_ns) / f->bin_ns, -1, f->bins - 1);
    for (int j = j0; j <= j1; j++) {
        double a = f->t_min_ns + j * f->bin_ns, b = a + f->bin_ns;
        /* (1/(hi-lo)) int_lo^hi [Phi((b - c)/s) - Phi((a - c)/s)] dc */
        double ib = normal_cdf_integral((b - lo) / sigma) - normal_cdf_integral((b - hi) / sigma);
        double ia = normal_cdf_integral((a - lo) / sigma) - normal_cdf_integral((a - hi) / sigma);
        double w = sigma * (ib - ia) / (hi - lo);
        if (w > 0)
            film_add_bin(bins, j, v, w);
    }
}

void film_deposit_box_shaped(struct ptpb_film *f, double *bins, double lo, double hi, rgb v,
                             const struct emission_profile *p)
{
    switch (p->type) {
    case PROFILE_PULSE:
        film_box_pulse(f, bins, lo, hi, v);
        return;
    case PROFILE_GAUSSIAN:
        box_gaussian(f, bins, lo, hi, profile_sigma_ns(p), v);
        return;
    case PROFILE_CONTINUOUS:
        box_continuous(f, bins, lo, hi, v);
        return;
    }
}

/* Divides the double sums by the counts and stores them as float32 over the same memory
 * (value i's 4 bytes land at or below the 8 bytes it was read from, so a forward pass
 * never overwrites a sum it has yet to read; memcpy keeps the type punning defined),
 * then shrinks the block. */
void film_finish(struct ptpb_film *f)
{
    if (f->finished)
        return;
    size_t px = (size_t)f->width * f->height, per = (size_t)f->bins * 3;
    double sum_bins = 0, sum_steady = 0;
    char *mem = (char *)f->sums;
    for (size_t i = 0; i < px; i++) {
        double inv = f->samples[i] ? 1.0 / f->samples[i] : 0.0;
        for (size_t k = 0; k < per; k++) {
            size_t n = i * per + k;
            double v;
            memcpy(&v, mem + n * sizeof(double), sizeof v);
            float out = (float)(v * inv);
            memcpy(mem + n * sizeof(float), &out, sizeof out);
            sum_bins += out;
        }
        for (int c = 0; c < 3; c++) {
            f->steady[3 * i + c] *= inv;
            sum_steady += f->steady[3 * i + c];
        }
    }
    float *data = realloc(mem, px * per * sizeof(float));
    f->data = data ? data : (float *)(void *)mem;
    f->sums = NULL;
    f->in_window_fraction = sum_steady > 0 ? sum_bins / sum_steady : 0.0;
    f->finished = 1;
}

size_t film_count_nonfinite(const struct ptpb_film *f, size_t *first_pixel, int *first_bin)
{
    size_t px = (size_t)f->width * f->height, per = (size_t)f->bins * 3, n = 0;
    *first_pixel = 0, *first_bin = -1;
    for (size_t i = 0; i < px; i++) {
        const float *b = f->data + i * per;
        for (size_t k = 0; k < per; k++)
            if (!isfinite(b[k]) && n++ == 0)
                *first_pixel = i, *first_bin = (int)(k / 3);
        for (int c = 0; c < 3; c++)
            if (!(fabs(f->steady[3 * i + c]) <= FLT_MAX) && n++ == 0)
                *first_pixel = i, *first_bin = -1;
    }
    return n;
}

ptpb_status film_check_finite(const struct ptpb_film *f, const char *who)
{
    size_t first;
    int bin;
    size_t n = film_count_nonfinite(f, &first, &bin);
    if (n == 0)
        return PTPB_OK;
    char where[48];
    if (bin >= 0)
        snprintf(where, sizeof where, "bin %d", bin);
    else
        snprintf(where, sizeof where, "the steady image");
    return error_set(PTPB_ERR_SCENE,
                     "%s%sthe render overflowed: %zu values are inf or NaN (the first at pixel (%zu, %zu), %s); "
                     "lower the emission, power or medium coefficients (see docs/hardening.md)",
                     who ? who : "", who ? ": " : "", n, first % (size_t)f->width, first / (size_t)f->width, where);
}

ptpb_status ptpb_film_finish(struct ptpb_film *f)
{
    film_finish(f);
    return film_check_finite(f, NULL);
}

ptpb_status ptpb_film_get_sums(struct ptpb_film *f, ptpb_film_sums *out)
{
    if (f->finished)
        return error_set(PTPB_ERR_ARGUMENT, "the film is finished: its sums are gone (render with ptpb_render_options.work)");
    size_t px = (size_t)f->width * f->height;
    *out = (ptpb_film_sums){f->sums, f->steady, f->samples, px * (size_t)f->bins * 3, px * 3, px};
    return PTPB_OK;
}

int64_t ptpb_film_units_done(const struct ptpb_film *f) { return f->units_done; }
const char *ptpb_film_units(const struct ptpb_film *f) { return f->units ? f->units : "samples"; }
int ptpb_film_partial(const struct ptpb_film *f) { return f->partial; }

/* The count is also meta.json's method_settings "iterations_done" or "spp_done". */
void ptpb_film_set_units_done(struct ptpb_film *f, int64_t units)
{
    f->units_done = units;
    film_setting_update(f, f->units && strcmp(f->units, "iterations") == 0 ? "iterations_done" : "spp_done",
                        (double)units);
}

ptpb_status ptpb_film_clone(const struct ptpb_film *src, struct ptpb_film **out)
{
    struct ptpb_film *f = malloc(sizeof *f);
    if (!f)
        return error_set(PTPB_ERR_MEMORY, "out of memory copying the film");
    *f = *src;
    size_t px = (size_t)src->width * src->height, n = px * (size_t)src->bins * 3;
    f->sums = src->sums ? buffer_alloc_aligned(n, sizeof(double), 64, 0) : NULL;
    f->data = src->data ? malloc(n * sizeof(float)) : NULL;
    f->steady = buffer_alloc_aligned(px * 3, sizeof(double), 64, 0);
    f->samples = malloc(px * sizeof(uint32_t));
    if ((src->sums && !f->sums) || (src->data && !f->data) || !f->steady || !f->samples) {
        ptpb_film_destroy(f);
        return error_set(PTPB_ERR_MEMORY, "out of memory copying a %d x %d x %d film", src->width, src->height,
                         src->bins);
    }
    if (src->sums)
        memcpy(f->sums, src->sums, n * sizeof(double));
    if (src->data)
        memcpy(f->data, src->data, n * sizeof(float));
    memcpy(f->steady, src->steady, px * 3 * sizeof(double));
    memcpy(f->samples, src->samples, px * sizeof(uint32_t));
    *out = f;
    return PTPB_OK;
}

void ptpb_film_dims(const struct ptpb_film *f, int *width, int *height, int *bins)
{
    if (width)
        *width = f->width;
    if (height)
        *height = f->height;
    if (bins)
        *bins = f->bins;
}
const float *ptpb_film_data(const struct ptpb_film *f) { return f->data; }
const double *ptpb_film_steady(const struct ptpb_film *f) { return f->steady; }
void ptpb_film_time_axis(const struct ptpb_film *f, double *t_min_ns, double *t_max_ns)
{
    if (t_min_ns)
        *t_min_ns = f->t_min_ns;
    if (t_max_ns)
        *t_max_ns = f->t_max_ns;
}
int ptpb_film_interrupted(const struct ptpb_film *f) { return f->interrupted; }
int ptpb_film_timed_out(const struct ptpb_film *f) { return f->timed_out; }
const char *ptpb_film_stop_reason(const struct ptpb_film *f)
{
    return f->interrupted ? "interrupt" : f->timed_out ? "timeout" : "completed";
}
double ptpb_film_wall_seconds(const struct ptpb_film *f) { return f->wall_s; }
uint64_t ptpb_film_samples(const struct ptpb_film *f)
{
    size_t px = (size_t)f->width * f->height;
    uint64_t s = 0;
    for (size_t i = 0; i < px; i++)
        s += f->samples[i];
    return px ? s / px : 0;
}

double ptpb_film_mse(const struct ptpb_film *f, const float *ref)
{
    size_t px = (size_t)f->width * f->height, per = (size_t)f->bins * 3, n = px * per;
    double sum = 0;
    for (size_t i = 0; i < px; i++) {
        double scale = f->finished ? 1.0 : (f->samples[i] ? 1.0 / f->samples[i] : 0.0);
        const float *r = ref + i * per;
        for (size_t k = 0; k < per; k++) {
            double d = (f->finished ? f->data[i * per + k] : f->sums[i * per + k]) * scale - r[k];
            sum += d * d;
        }
    }
    return n ? sum / n : 0.0;
}
