/* grid.h - the density grid of a "grid" medium: a lattice of grey densities (Mitsuba's
 * .vol, media/grid.c) over an axis-aligned box in world space (metres), trilinear between
 * the lattice vertices, zero outside the box; its global majorant d_max. The medium's
 * coefficients are its RGB scales times the density (media/medium.h); the trackers that
 * sample and estimate along a segment live here too (medium.c dispatches to them). */
#ifndef PTPB_MEDIA_GRID_H
#define PTPB_MEDIA_GRID_H

#include <stddef.h>

#include "core/rng.h"
#include "core/spectrum.h"
#include "core/vec.h"
#include "ptpb.h"

struct medium;
struct medium_ray;
struct medium_sample_spectral;

struct medium_grid {
    int nx, ny, nz;  /* lattice vertices per axis (>= 1; 1: constant along that axis) */
    float *v;        /* nx * ny * nz densities, x fastest, then y, then z */
    bbox box;        /* world space, metres: vertex (0,0,0) at lo, (nx-1, ny-1, nz-1) at hi */
    double d_max;    /* largest density (the global majorant) */
    double d_mean;   /* mean over the vertices (for ptpb info) */
    /* the majorant grid: coarse cells of MEDIUM_GRID_BLOCK lattice cells per axis, each
     * holding the largest density of its vertices and their neighbours' (a bound of the
     * trilinear density over the cell, with a margin for rounding at its faces) */
    int mx, my, mz;
    vec3 cell;       /* coarse cell size, metres */
    float *major;    /* mx * my * mz, x fastest */
};

#define MEDIUM_GRID_BLOCK 4

/* Read a Mitsuba .vol file (binary "VOL", version 3, encoding 1 = float32, xres, yres,
 * zres and channels = 1 as int32, the box as 6 float32 xmin ymin zmin xmax ymax zmax,
 * then the values, x fastest). On failure returns PTPB_ERR_SCENE with the reason in why
 * (no error is set: the caller names the file and the key) and *out NULL. The caller
 * owns *out (medium_grid_destroy). */
ptpb_status medium_grid_load_vol(const char *path, struct medium_grid **out, char *why, size_t why_size);
/* A grid from values already in memory (copied); same checks as the file reader. */
ptpb_status medium_grid_create(int nx, int ny, int nz, bbox box, const float *v, struct medium_grid **out,
                               char *why, size_t why_size);
void medium_grid_destroy(struct medium_grid *g);

/* Density at x (trilinear; 0 outside the box). */
double medium_grid_density(const struct medium_grid *g, vec3 x);
/* The part [*t0, *t1] of [0, ray->tmax] inside the box; 0 if none. */
int medium_grid_clip(const struct medium_grid *g, const struct medium_ray *ray, double *t0, double *t1);

/* The grid cases of medium.h's operations (m->type == MEDIUM_GRID). */
void grid_sample_flight(const struct medium *m, const struct medium_ray *ray, int channel, rng *r,
                        struct medium_sample_spectral *out);
rgb grid_tr(const struct medium *m, const struct medium_ray *ray, rng *r);
double grid_distance_pdf(const struct medium *m, const struct medium_ray *ray, double t);
/* "grid NX x NY x NZ, bounds [..] .. [..] m, density max D mean D, majorant [..] /m, " */
double grid_reach(const struct medium *m, const struct medium_ray *ray);
void grid_describe(const struct medium *m, char *buf, size_t size);

#endif
