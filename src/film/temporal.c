/* temporal.c - kernel deposits into the film (see temporal.h). */
#include "film/temporal.h"

#include <math.h>
#include <string.h>

#include "film/film.h"
#include "lights/light.h"

int temporal_kernel_parse(const char *name, enum temporal_kernel *k)
{
    if (strcmp(name, "box") == 0)
        *k = TEMPORAL_BOX;
    else if (strcmp(name, "epanechnikov") == 0)
        *k = TEMPORAL_EPANECHNIKOV;
    else
        return 0;
    return 1;
}

const char *temporal_kernel_name(enum temporal_kernel k)
{
    switch (k) {
    case TEMPORAL_BOX:
        return "box";
    case TEMPORAL_EPANECHNIKOV:
        return "epanechnikov";
    }
    return "?";
}

double temporal_kernel_cdf(enum temporal_kernel k, double h, double x)
{
    double u = x / h;
    if (u <= -1)
        return 0.0;
    if (u >= 1)
        return 1.0;
    switch (k) {
    case TEMPORAL_BOX:
        return 0.5 * (u + 1.0);
    case TEMPORAL_EPANECHNIKOV:
        return 0.5 + 0.75 * u - 0.25 * u * u * u;
    }
    return 0.0;
}

double temporal_kernel_cdf_integral(enum temporal_kernel k, double h, double x)
{
    double u = x / h;
    if (u <= -1)
        return 0.0;
    if (u >= 1)
        return x;
    switch (k) {
    case TEMPORAL_BOX:
        return h * 0.25 * (u + 1.0) * (u + 1.0);
    case TEMPORAL_EPANECHNIKOV:
        return h * (0.5 * u + 0.375 * u * u - u * u * u * u / 16.0 + 3.0 / 16.0);
    }
    return 0.0;
}

/* Bins j0..j1 that the kernel around c touches (continuous: to the end). */
static void bin_range(const struct ptpb_film *f, double lo, double hi, int *j0, int *j1)
{
    *j0 = film_bin_floor((lo - f->t_min_ns) / f->bin_ns, 0, f->bins);
    *j1 = film_bin_floor((hi - f->t_min_ns) / f->bin_ns, -1, f->bins - 1);
}

void film_deposit_smooth(struct ptpb_film *f, int px, int py, double t_ns, rgb v,
                         const struct emission_profile *p, enum temporal_kernel k, double h_ns, double u1,
                         double u2)
{
    if (!f->windowed || !(h_ns > 0)) {
        film_deposit(f, px, py, t_ns, v, p);
        return;
    }
    double *bins = film_pixel_add_steady(f, px, py, v);
    double c = t_ns + p->t0_ns;
    if (p->type == PROFILE_GAUSSIAN) /* sample the emission time (Box-Muller) */
        c += profile_sigma_ns(p) * sqrt(-2.0 * log1p(-u1)) * cos(2.0 * 3.14159265358979323846 * u2);
    int j0, j1;
    if (p->type == PROFILE_CONTINUOUS) {
        bin_range(f, c - h_ns, INFINITY, &j0, &j1);
        j1 = f->bins - 1;
        for (int j = j0; j <= j1; j++) {
            double a = f->t_min_ns + j * f->bin_ns - c, b = a + f->bin_ns;
            film_add_bin(bins, j, v, temporal_kernel_cdf_integral(k, h_ns, b) - temporal_kernel_cdf_integral(k, h_ns, a));
        }
        return;
    }
    bin_range(f, c - h_ns, c + h_ns, &j0, &j1);
    for (int j = j0; j <= j1; j++) {
        double a = f->t_min_ns + j * f->bin_ns - c, b = a + f->bin_ns;
        double w = temporal_kernel_cdf(k, h_ns, b) - temporal_kernel_cdf(k, h_ns, a);
        if (w > 0)
            film_add_bin(bins, j, v, w);
    }
}
