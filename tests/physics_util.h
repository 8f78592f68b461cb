/* physics_util.h - helpers for the whole-renderer physics tests: load a scene from a JSON
 * string, render it K times with independent seeds, and compare the mean against a
 * reference with tolerances derived from the spread between runs. */
#ifndef PTPB_TESTS_PHYSICS_UTIL_H
#define PTPB_TESTS_PHYSICS_UTIL_H

#include "ptpb.h"

/* Write json to a temporary file and load it (overrides may be NULL). Aborts on error. */
ptpb_scene *phys_load(const char *json, const char *const *overrides, int n_overrides);

/* Mean and standard error of the mean over K renders with seeds seed0 .. seed0+K-1.
 * Both arrays: H * W * T * 3 (malloc'ed; caller frees). */
struct phys_stats {
    int w, h, bins;
    double *mean, *se;        /* per cell */
    double *steady_mean;      /* H * W * 3 */
    int runs;
    double *run_data;         /* runs x cells, each run's film */
};
void phys_render_stats(ptpb_scene *scene, int runs, uint64_t seed0, struct phys_stats *out);
void phys_stats_free(struct phys_stats *s);
/* Sums of cells into groups (group[i] in [0, n_groups) or -1 to skip), formed per run,
 * then mean and standard error over the runs: correct whatever the correlation between
 * the cells of one run (e.g. the bins of one pixel). mean, se: n_groups each. */
void phys_group_stats(const struct phys_stats *s, const int *group, int n_groups, double *mean, double *se);

/* Compare cells: |mean - ref| <= z_max * se + qerr (qerr: the reference's own quadrature
 * error estimate). Returns the number of failing cells, prints the worst; *chi2 the mean
 * of z^2 over the cells with se > 0. */
int phys_compare(const char *what, const double *mean, const double *se, const double *ref,
                 const double *qerr, int n, double z_max, double *chi2);

/* Two estimators of one scene, from independent runs: per pixel (over time) and per bin
 * (over pixels) sums, per channel, and the total, each within 5 standard errors of the
 * difference plus the fraction allow of b's value (a kernel's bias); CHECKs each set and
 * prints the totals. */
void phys_compare_runs(const char *what, const struct phys_stats *a, const struct phys_stats *b, double allow);

/* Closed-form single scattering from the scene's first (point) light in its first
 * (infinite, homogeneous) medium seen by the camera (which must sit in it), as a film
 * (same layout as ptpb_film_data, values in double): for each camera ray
 *   L = int sigma_s f_p I exp(-sigma_t (s + r)) / r^2 ds,  t = eta (s + r) / c
 * (unwarped: eta r / c), by a midpoint rule in the equiangular angle with n steps, over
 * sub x sub rays per pixel. Deposited with the film's own rules: histogram, or with a
 * temporal kernel when k is given (a Gaussian profile then uses its mean emission time:
 * only pulse and continuous profiles are exact with a kernel). */
struct phys_kernel {
    int kernel;   /* enum temporal_kernel; -1: no kernel, histogram with ... */
    double h_ns;
    double delay_ns; /* > 0: each contribution delayed by an exponential of this mean */
};
struct ptpb_scene;
/* A reference film, finished, into out (H * W * T * 3 doubles); destroys the film. */
void phys_film_to_cells(struct ptpb_film *f, double *out);
void phys_single_scatter_reference(const struct ptpb_scene *s, int sub, int n, const struct phys_kernel *k,
                                   double *out);

/* Closed form for the scene's first shape, a lambert plane y = 0, lit by its first (point)
 * light in vacuum, single bounce: rho/pi I cos / d^2 at t = (|x - camera| + |x - light|) / c
 * (unwarped: |x - light| / c), over sub x sub rays per pixel, histogram deposits. */
void phys_plane_reference(const struct ptpb_scene *s, int sub, double *out);

#endif
