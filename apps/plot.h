/* plot.h - axes for the tools' plots on a raster (raster.h): a linear data-to-pixel
 * mapping, "nice" ticks (1, 2 or 5 times a power of ten), tick labels, axis labels and
 * polylines. The same mapping serves an image with axes (the streak image), where the
 * y axis may run downwards (y0 at the bottom edge greater than y1 at the top). */
#ifndef PTPB_APPS_PLOT_H
#define PTPB_APPS_PLOT_H

#include <stddef.h>

#include "raster.h"

#define PLOT_MAX_TICKS 32
#define PLOT_PALETTE 8

/* Distinct line colours for up to PLOT_PALETTE curves. */
extern const color8 plot_palette[PLOT_PALETTE];

struct plot_axes {
    int left, top, width, height; /* the data area, in pixels of the raster */
    double x0, x1;                /* data x at the left and right edges */
    double y0, y1;                /* data y at the bottom and top edges */
};

struct plot_style {
    const char *x_label, *y_label; /* below the x axis; above the y axis, left-aligned */
    int text_scale;                /* font scale of ticks and labels */
    color8 axis, text, grid;
    int grid_lines;                /* nonzero: light lines at the ticks across the area */
};

double plot_px(const struct plot_axes *a, double x);
double plot_py(const struct plot_axes *a, double y);

/* Nice tick values within [min(lo, hi), max(lo, hi)], about `target` of them; returns
 * the count (<= PLOT_MAX_TICKS) and the step in *step. */
int plot_ticks(double lo, double hi, int target, double ticks[PLOT_MAX_TICKS], double *step);
/* A tick label for v on an axis with tick spacing step: as many decimals as the step
 * needs, or %g notation for very small or large numbers. */
void plot_format(double v, double step, char *buf, size_t size);

/* The frame of the data area, ticks on the left and bottom with their labels, and the
 * axis labels. */
void plot_draw_axes(struct raster *r, const struct plot_axes *a, const struct plot_style *s);
/* Lines through (x[i], y[i]), i < n, skipping non-finite points. */
void plot_polyline(struct raster *r, const struct plot_axes *a, const double *x, const double *y, int n,
                   color8 c);

#endif
