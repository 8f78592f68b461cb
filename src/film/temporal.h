/* temporal.h - temporal density estimation into the film: a contribution at time t is
 * spread by a normalised kernel K_T of half-width h (ns) centred at t (Eq. 18 of Marco
 * et al. 2019; Jarabo et al. 2014), and each bin receives the kernel's exact integral
 * over the bin, so energy is conserved. Kernels: box K = 1/(2h) on [-h, h] and
 * Epanechnikov K = 3/(4h) (1 - (x/h)^2). Emission profiles compose exactly: a pulse
 * deposits bin integrals of K (differences of its CDF F); a continuous source deposits
 * integrals of F (differences of G = int F); a Gaussian profile's emission time is
 * sampled from u1, u2 (Box-Muller), which is exact in expectation. The box kernel is
 * film_deposit_box over [t - h, t + h] (exact for every profile, Gaussian included).
 * h_ns <= 0 falls back to the histogram (film_deposit). */
#ifndef PTPB_FILM_TEMPORAL_H
#define PTPB_FILM_TEMPORAL_H

#include "core/spectrum.h"
#include "film/film.h"

struct emission_profile;

enum temporal_kernel { TEMPORAL_BOX, TEMPORAL_EPANECHNIKOV };

/* Parse "box" / "epanechnikov"; returns 0 if unknown. */
int temporal_kernel_parse(const char *name, enum temporal_kernel *k);
const char *temporal_kernel_name(enum temporal_kernel k);
/* CDF of the kernel and its integral, for x in ns. */
double temporal_kernel_cdf(enum temporal_kernel k, double h, double x);
double temporal_kernel_cdf_integral(enum temporal_kernel k, double h, double x);

/* film_deposit_kernel for every kernel but the box (and, with h_ns <= 0 or a film
 * without a window, the histogram). */
void film_deposit_smooth(struct ptpb_film *f, int px, int py, double t_ns, rgb v,
                         const struct emission_profile *p, enum temporal_kernel k, double h_ns, double u1,
                         double u2);
/* Deposit v arriving at t_ns (pulse emitted at 0) with kernel k of half-width h_ns.
 * u1, u2 in [0, 1): used to sample the emission time of a Gaussian profile. Inline, since
 * the photon kernels call it per beam found: the box goes straight to film_deposit_box
 * (which takes the histogram when the film has no window), the rest to
 * film_deposit_smooth. */
static inline void film_deposit_kernel(struct ptpb_film *f, int px, int py, double t_ns, rgb v,
                                       const struct emission_profile *p, enum temporal_kernel k, double h_ns,
                                       double u1, double u2)
{
    if (k == TEMPORAL_BOX && h_ns > 0) /* one implementation of the box: exact for every profile */
        film_deposit_box(f, px, py, t_ns - h_ns, t_ns + h_ns, v, p);
    else
        film_deposit_smooth(f, px, py, t_ns, v, p, k, h_ns, u1, u2);
}

#endif
