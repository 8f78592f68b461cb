/* chord.h - the beam x beam 2D kernel's integral along the chord of a camera ray through a
 * beam's cylinder (Jarosz et al. 2011; transient: Marco et al. 2019, Eq. 10, 15-16).
 *
 * With x in [0, len] along the chord, the beam point's distance s_b(x) = sb_a + x cos and
 * the ray's s(x) = a + x, so the two transmittances multiply to
 *   exp(-sigma_t (sb_a + a)) exp(-sigma_t (1 + cos) x),
 * and the contribution's time is linear in x. The paper spreads the chord's integral
 * uniformly over the chord's time range (Eq. 16: biased in time where sigma_t (1 + cos)
 * len is not small); the exact footprint follows the exponential. Per metre, metres. */
#ifndef PTPB_PHOTONS_CHORD_H
#define PTPB_PHOTONS_CHORD_H

#include "core/spectrum.h"

/* Per channel, the integral over x in [0, len] of exp(-sigma_t (sb_a + a + (1 + cs) x)). */
rgb chord_integral(rgb sigma_t, double cs, double sb_a, double a, double len);

/* A point x of [0, len] drawn from the channel-averaged decay: density
 * lambda exp(-lambda x) / (1 - exp(-lambda len)), lambda = avg(sigma_t) (1 + cs)
 * (uniform when lambda len is tiny); *pdf its density (per metre). u in [0, 1). */
double chord_sample(rgb sigma_t, double cs, double len, double u, double *pdf);

#endif
