/* plot.c - axes, ticks and curves (plot.h). Ticks: step = the power of ten times 1, 2 or
 * 5 closest above (max - min) / target; ticks are the multiples of the step inside the
 * range (with a relative slack of 1e-9 so the ends are kept despite rounding). */
#include "plot.h"

const color8 plot_palette[PLOT_PALETTE] = {
    {31, 119, 180}, {230, 110, 0}, {44, 160, 44}, {214, 39, 40},
    {148, 103, 189}, {140, 86, 75}, {227, 119, 194}, {110, 110, 110},
};

#include <math.h>
#include <stdio.h>

double plot_px(const struct plot_axes *a, double x)
{
    double span = a->x1 - a->x0;
    return a->left + (span != 0.0 ? (x - a->x0) / span : 0.5) * (a->width - 1);
}

double plot_py(const struct plot_axes *a, double y)
{
    double span = a->y1 - a->y0;
    return a->top + a->height - 1 - (span != 0.0 ? (y - a->y0) / span : 0.5) * (a->height - 1);
}

static double nice_step(double span, int target)
{
    double raw = span / (target > 0 ? target : 1);
    double p = pow(10.0, floor(log10(raw)));
    double m = raw / p;
    return (m <= 1.0 ? 1.0 : m <= 2.0 ? 2.0 : m <= 5.0 ? 5.0 : 10.0) * p;
}

int plot_ticks(double lo, double hi, int target, double ticks[PLOT_MAX_TICKS], double *step)
{
    double a = fmin(lo, hi), b = fmax(lo, hi);
    *step = 0.0;
    if (!isfinite(a) || !isfinite(b) || !(b > a))
        return 0;
    double s = nice_step(b - a, target), slack = 1e-9 * (b - a);
    int n = 0;
    for (double k = ceil((a - slack) / s); n < PLOT_MAX_TICKS && k * s <= b + slack; k++)
        ticks[n++] = fabs(k * s) < slack ? 0.0 : k * s;
    *step = s;
    return n;
}

void plot_format(double v, double step, char *buf, size_t size)
{
    double mag = fmax(fabs(v), step);
    if (v == 0.0) {
        snprintf(buf, size, "0");
    } else if (mag >= 1e6 || step < 1e-4) {
        snprintf(buf, size, "%.3g", v);
    } else {
        int decimals = step >= 1.0 ? 0 : (int)ceil(-log10(step) - 1e-9);
        snprintf(buf, size, "%.*f", decimals, v);
    }
}

static void x_ticks(struct raster *r, const struct plot_axes *a, const struct plot_style *s)
{
    double t[PLOT_MAX_TICKS], step;
    int n = plot_ticks(a->x0, a->x1, a->width / (60 * s->text_scale) + 2, t, &step);
    int bottom = a->top + a->height;
    for (int i = 0; i < n; i++) {
        int x = (int)lround(plot_px(a, t[i]));
        if (s->grid_lines)
            raster_fill(r, x, a->top + 1, 1, a->height - 2, s->grid);
        raster_fill(r, x, bottom, 1, 4 * s->text_scale, s->axis);
        char label[32];
        plot_format(t[i], step, label, sizeof label);
        int w = raster_text_width(label, s->text_scale);
        raster_text(r, x - w / 2, bottom + 6 * s->text_scale, label, s->text_scale, s->text);
    }
}

static void y_ticks(struct raster *r, const struct plot_axes *a, const struct plot_style *s)
{
    double t[PLOT_MAX_TICKS], step;
    int n = plot_ticks(a->y0, a->y1, a->height / (40 * s->text_scale) + 2, t, &step);
    int th = raster_text_height(s->text_scale);
    for (int i = 0; i < n; i++) {
        int y = (int)lround(plot_py(a, t[i]));
        if (s->grid_lines)
            raster_fill(r, a->left + 1, y, a->width - 2, 1, s->grid);
        raster_fill(r, a->left - 4 * s->text_scale, y, 4 * s->text_scale, 1, s->axis);
        char label[32];
        plot_format(t[i], step, label, sizeof label);
        int w = raster_text_width(label, s->text_scale);
        raster_text(r, a->left - 6 * s->text_scale - w, y - th / 2, label, s->text_scale, s->text);
    }
}

void plot_draw_axes(struct raster *r, const struct plot_axes *a, const struct plot_style *s)
{
    x_ticks(r, a, s);
    y_ticks(r, a, s);
    raster_outline(r, a->left, a->top, a->width, a->height, s->axis);
    int th = raster_text_height(s->text_scale);
    if (s->x_label) {
        int w = raster_text_width(s->x_label, s->text_scale);
        raster_text(r, a->left + (a->width - w) / 2, a->top + a->height + 6 * s->text_scale + 2 * th,
                    s->x_label, s->text_scale, s->text);
    }
    if (s->y_label)
        raster_text(r, a->left, a->top - th - 4 * s->text_scale, s->y_label, s->text_scale, s->text);
}

void plot_polyline(struct raster *r, const struct plot_axes *a, const double *x, const double *y, int n,
                   color8 c)
{
    int have = 0;
    double px = 0.0, py = 0.0;
    for (int i = 0; i < n; i++) {
        if (!isfinite(x[i]) || !isfinite(y[i])) {
            have = 0;
            continue;
        }
        double qx = plot_px(a, x[i]), qy = plot_py(a, y[i]);
        if (have)
            raster_line(r, px, py, qx, qy, 2, c);
        else
            raster_fill(r, (int)lround(qx), (int)lround(qy), 2, 2, c);
        px = qx;
        py = qy;
        have = 1;
    }
}
