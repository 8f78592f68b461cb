/* spectrum.h - RGB spectra (linear, double precision). */
#ifndef PTPB_CORE_SPECTRUM_H
#define PTPB_CORE_SPECTRUM_H

#include <math.h>

typedef struct rgb {
    double r, g, b;
} rgb;

static inline rgb rgb_make(double r, double g, double b) { rgb c = {r, g, b}; return c; }
static inline rgb rgb_gray(double v) { return rgb_make(v, v, v); }
static inline rgb rgb_add(rgb a, rgb b) { return rgb_make(a.r + b.r, a.g + b.g, a.b + b.b); }
static inline rgb rgb_sub(rgb a, rgb b) { return rgb_make(a.r - b.r, a.g - b.g, a.b - b.b); }
static inline rgb rgb_mul(rgb a, rgb b) { return rgb_make(a.r * b.r, a.g * b.g, a.b * b.b); }
static inline rgb rgb_scale(rgb a, double s) { return rgb_make(a.r * s, a.g * s, a.b * s); }
/* exp(-a d) per channel; one exp for a grey a (the common case in the hot loops) */
static inline rgb rgb_exp_neg(rgb a, double d)
{
    if (a.r == a.g && a.g == a.b) {
        double e = exp(-a.r * d);
        return rgb_make(e, e, e);
    }
    return rgb_make(exp(-a.r * d), exp(-a.g * d), exp(-a.b * d));
}
/* fmax without the libm call: the larger of a and b, the other where one is a NaN */
static inline double spectrum_fmax(double a, double b) { return a > b || b != b ? a : b; }
static inline double rgb_max(rgb a) { return spectrum_fmax(a.r, spectrum_fmax(a.g, a.b)); }
static inline double rgb_avg(rgb a) { return (a.r + a.g + a.b) * (1.0 / 3.0); }
static inline double rgb_luminance(rgb a) { return 0.2126 * a.r + 0.7152 * a.g + 0.0722 * a.b; }
static inline int rgb_is_black(rgb a) { return a.r == 0 && a.g == 0 && a.b == 0; }
static inline double rgb_channel(rgb a, int c) { return c == 0 ? a.r : (c == 1 ? a.g : a.b); }
static inline int rgb_is_finite(rgb a) { return isfinite(a.r) && isfinite(a.g) && isfinite(a.b); }

#endif
