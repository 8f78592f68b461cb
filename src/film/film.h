/* film.h - the transient film: W x H pixels x T time bins x RGB (layout (H, W, T, 3),
 * C order) plus a double-precision steady image and per-pixel sample counts. A bin holds
 * the pixel's radiance integrated over the bin's duration (W sr^-1 m^-2 ns); the steady
 * image holds the radiance integrated over all times. During rendering both hold sums
 * over samples in double (`sums`: float32 sums of many small deposits would round at
 * 1e-5 relative, and a render split over ranks or resumed must add up to the same
 * result); film_finish divides by the counts into the float32 `data`, in place.
 *
 * Emission profiles are applied at deposit time, exactly: a pulse lands in the bin of its
 * arrival time, a Gaussian is spread by the integral of the Gaussian over each bin, a
 * continuous source fills every bin after its arrival with the bin's covered duration.
 * Thread safety: a pixel must be written by one thread at a time. */
#ifndef PTPB_FILM_FILM_H
#define PTPB_FILM_FILM_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "core/spectrum.h"
#include "lights/light.h"
#include "ptpb.h"

struct transient_settings {
    int enabled;          /* 0: steady-state render, one bin holding all times */
    double t_min_ns, t_max_ns;
    int bins;
    int unwarp;           /* leave out the camera subpath's time */
};

/* One effective setting of the integrator, for meta.json's "method_settings" object. */
enum film_setting_type { FILM_SETTING_NUMBER, FILM_SETTING_BOOL, FILM_SETTING_STRING };
struct film_setting {
    const char *key;           /* borrowed, static (a string literal); units in the name (_m, _ns) */
    enum film_setting_type type;
    double number;             /* NUMBER; BOOL: 0 or 1 */
    char string[32];           /* STRING (truncated) */
};
#define FILM_SETTINGS_MAX 32

struct ptpb_film {
    int width, height, bins;
    int windowed;          /* 1: bins cover [t_min, t_max); 0: one bin, all times */
    double t_min_ns, t_max_ns, bin_ns;
    double inv_bin_ns;     /* 1 / bin_ns (0 for one bin over all times) */
    int unwarp;
    double *sums;          /* H * W * T * 3 while rendering; NULL after film_finish */
    float *data;           /* H * W * T * 3 after film_finish (the same memory); else NULL */
    double *steady;        /* H * W * 3 */
    uint32_t *samples;     /* H * W camera samples taken */
    int stopped;           /* set by the integrator: 1 if it stopped early (Ctrl-C or the timeout) */
    int interrupted;       /* 1 if stopped early by the interrupt flag (Ctrl-C); set by ptpb_render */
    int timed_out;         /* 1 if stopped early by renderer.timeout: a normal end; set by ptpb_render */
    int finished;          /* 1 after film_finish */
    double wall_s;
    uint64_t seed;
    int threads;
    double in_window_fraction; /* sum of bins / steady, over the whole image */
    /* the work units (ptpb_work) held: complete ones, and whether part of one more is in */
    int64_t units_done;
    const char *units;     /* "iterations" or "samples" (per pixel); static */
    int partial;           /* 1: stopped inside a unit, part of it is in the sums */
    /* the radius/bandwidth schedule (progressive.h) of a progressive method, for the
     * checkpoint: R_1 (metres), T_1 (ns), alpha, beta_R, beta_T; has_schedule 0 if none */
    int has_schedule;
    double schedule[5];
    /* the integrator's effective (derived) settings, in order, for meta.json */
    struct film_setting method_settings[FILM_SETTINGS_MAX];
    int n_method_settings;
};

/* Bytes of a width x height x bins film while rendering (double sums); SIZE_MAX when that
 * overflows size_t (or a dimension is not positive). */
size_t film_bytes(int width, int height, int bins);

/* floor(x) as an int clamped to [lo, hi], for a bin index computed from times: the clamp
 * comes before the cast, so every double (1e20, inf) is defined; NaN gives hi, so a loop
 * from a NaN start runs no times. No libm (hot path). */
static inline int film_bin_floor(double x, int lo, int hi)
{
    if (!(x < (double)hi))
        return hi;
    if (!(x > (double)lo))
        return lo;
    int i = (int)x;
    return (double)i > x ? i - 1 : i;
}
ptpb_status film_create(int width, int height, const struct transient_settings *ts, struct ptpb_film **out);

/* Add a contribution of value v (radiance x 1 ns-equivalent for pulses) that reaches the
 * sensor at t_ns for a pulse emitted at 0; the profile shifts and shapes it. */
void film_deposit(struct ptpb_film *f, int px, int py, double t_ns, rgb v, const struct emission_profile *p);
/* The sums of a pixel's bins (an unfinished film; 3 doubles per bin). */
static inline double *film_pixel_bins(struct ptpb_film *f, int px, int py)
{
    return f->sums + ((size_t)py * f->width + px) * (size_t)f->bins * 3;
}
/* Add v to pixel (px, py)'s steady sum; returns film_pixel_bins. */
static inline double *film_pixel_add_steady(struct ptpb_film *f, int px, int py, rgb v)
{
    double *st = f->steady + 3 * ((size_t)py * f->width + px);
    st[0] += v.r;
    st[1] += v.g;
    st[2] += v.b;
    return film_pixel_bins(f, px, py);
}
/* Bin j of a pixel's sums (3 doubles per bin) += w v. */
static inline void film_add_bin(double *bins, int j, rgb v, double w)
{
    bins[3 * j + 0] += v.r * w;
    bins[3 * j + 1] += v.g * w;
    bins[3 * j + 2] += v.b * w;
}
/* A box of arrival times [lo, hi] (ns, the profile's shift included) of a pulse: bin j
 * gets the overlap of [lo, hi) with it over the box width. In bin units
 * x = (t - t_min) / bin: the first and last bins touched get their partial overlaps, the
 * bins between them the whole weight; parts outside the window are dropped. One division
 * per deposit and no libm calls. */
static inline void film_box_pulse(const struct ptpb_film *f, double *bins, double lo, double hi, rgb v)
{
    double x0 = (lo - f->t_min_ns) * f->inv_bin_ns, x1 = (hi - f->t_min_ns) * f->inv_bin_ns;
    if (!(x1 >= 0) || !(x0 < f->bins) || !(x1 > x0))
        return;
    rgb w = rgb_scale(v, 1.0 / (x1 - x0)); /* per bin of overlap */
    int j0 = x0 > 0 ? (int)x0 : 0, j1 = x1 < f->bins ? (int)x1 : f->bins - 1;
    double a = x0 > j0 ? x0 : j0;          /* where the box starts inside bin j0 */
    if (j0 == j1) {
        double b = x1 < j0 + 1 ? x1 : j0 + 1;
        film_add_bin(bins, j0, w, b - a);
        return;
    }
    film_add_bin(bins, j0, w, j0 + 1 - a);
    for (int j = j0 + 1; j < j1; j++)
        film_add_bin(bins, j, w, 1.0);
    film_add_bin(bins, j1, w, (x1 < j1 + 1 ? x1 : j1 + 1) - j1);
}
/* film_deposit_box's part after the steady sum, for any profile (the pulse's is
 * film_box_pulse; the Gaussian and the continuous source are convolved exactly). */
void film_deposit_box_shaped(struct ptpb_film *f, double *bins, double lo, double hi, rgb v,
                             const struct emission_profile *p);
/* Like film_deposit, for a contribution whose arrival time is spread uniformly over
 * [t_lo_ns, t_hi_ns] (a box temporal kernel, or a 2D beam kernel's chord): each bin gets
 * v times the fraction of the box that reaches it, convolved exactly with the profile.
 * Falls back to film_deposit at the centre when the box has no width. Inline, with the
 * pulse's case: the photon kernels call it per beam found. */
static inline void film_deposit_box(struct ptpb_film *f, int px, int py, double t_lo_ns, double t_hi_ns, rgb v,
                                    const struct emission_profile *p)
{
    if (!(t_hi_ns - t_lo_ns > 1e-12 * (1.0 + fabs(t_hi_ns))) || !f->windowed) {
        film_deposit(f, px, py, 0.5 * (t_lo_ns + t_hi_ns), v, p);
        return;
    }
    double *bins = film_pixel_add_steady(f, px, py, v);
    double lo = t_lo_ns + p->t0_ns, hi = t_hi_ns + p->t0_ns;
    if (p->type == PROFILE_PULSE)
        film_box_pulse(f, bins, lo, hi, v);
    else
        film_deposit_box_shaped(f, bins, lo, hi, v, p);
}
/* Record one effective setting of the integrator (film_setting): a number, a boolean or
 * a string under key (borrowed: a string literal). Settings beyond FILM_SETTINGS_MAX are
 * dropped (a debug assert). Not thread safe: call before or after rendering. */
void film_setting_number(struct ptpb_film *f, const char *key, double v);
void film_setting_bool(struct ptpb_film *f, const char *key, int v);
void film_setting_string(struct ptpb_film *f, const char *key, const char *v);
/* Set the number value of the setting `key` (added if missing). */
void film_setting_update(struct ptpb_film *f, const char *key, double v);
/* Divide sums by the sample counts (idempotent). */
void film_finish(struct ptpb_film *f);
/* After film_finish: how many values of the cube are not finite, plus those of the steady
 * image that do not fit in float32 (steady.exr); *first_pixel (y * width + x) and
 * *first_bin (-1: the steady image) locate the first. */
size_t film_count_nonfinite(const struct ptpb_film *f, size_t *first_pixel, int *first_bin);
/* After film_finish: PTPB_ERR_SCENE if a value is not finite (film_count_nonfinite), the
 * message beginning with `who` (the scene path) when not NULL. */
ptpb_status film_check_finite(const struct ptpb_film *f, const char *who);

#endif
