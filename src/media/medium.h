/* medium.h - participating media behind one interface: coefficients at a point, free
 * flight along a segment, transmittance along a segment, the majorant. Two kinds, a
 * closed enum dispatched by switch: homogeneous (closed forms) and grid (a grey density
 * grid times RGB scales, media/grid.h: delta tracking and ratio tracking against the
 * grid's majorant). Phase functions (isotropic, Henyey-Greenstein) and optional
 * scattering delays are shared.
 *
 * Free-flight sampling with chromatic coefficients follows one hero colour channel per
 * path and combines the channels' samplers over the whole path (spectral MIS,
 * media/spectral.h), so weights stay bounded. In a grid the channels' samplers are delta
 * trackers against their majorants mu_c = sigma_t_c * d_max: a tentative collision is
 * real with the channel-independent probability d(x) / d_max, so the trackers differ only
 * in their tentative-collision pdfs (mu_c exp(-mu_c x)), which is what dpdf collects
 * (null collisions give f = pdf). Units: coefficients per metre, distances metres. */
#ifndef PTPB_MEDIA_MEDIUM_H
#define PTPB_MEDIA_MEDIUM_H

#include <stddef.h>

#include <math.h>

#include "core/rng.h"
#include "core/spectrum.h"
#include "core/vec.h"
#include "media/grid.h"

enum phase_type { PHASE_ISOTROPIC, PHASE_HG };

struct phase {
    enum phase_type type;
    double g; /* HG anisotropy in (-1, 1) */
};

enum delay_type { DELAY_NONE, DELAY_EXPONENTIAL };

struct delay {
    enum delay_type type;
    double mean_ns; /* mean of the exponential delay, ns */
};

enum medium_type { MEDIUM_HOMOGENEOUS, MEDIUM_GRID };

struct medium {
    enum medium_type type;
    char name[64];
    /* homogeneous: the coefficients (per metre, density applied); grid: the coefficients
     * at density 1 (the scales of the grid's density) */
    rgb sigma_s, sigma_a, sigma_t;
    struct phase phase;
    double ior;                    /* light travels at c / ior inside */
    struct delay delay;            /* scattering delay (photon methods) */
    struct medium_grid *grid;      /* MEDIUM_GRID: the density (owned by the medium) */
};

/* A segment x(t) = o + t d, t in [0, tmax] (d unit; tmax may be INFINITY). */
struct medium_ray {
    vec3 o, d;
    double tmax;
};

/* The operations that the kernels call per beam found (phase_eval, the coefficients at
 * a point, medium_tr and medium_transmittance) are inline here: the calls cost as much
 * as their homogeneous bodies. They switch over the closed enums like the rest, so a new
 * kind is still a -Wswitch warning at each of them. */

/* Phase function value for light arriving along wi (direction of travel) and leaving
 * along wo (direction of travel); cos_theta = dot(wi, wo). Per steradian. */
static inline double phase_eval(const struct phase *p, double cos_theta)
{
    switch (p->type) {
    case PHASE_ISOTROPIC:
        return PTPB_INV_4PI;
    case PHASE_HG: {
        double g = p->g, denom = 1.0 + g * g - 2.0 * g * cos_theta;
        return PTPB_INV_4PI * (1.0 - g * g) / (denom * sqrt(denom));
    }
    }
    return 0.0;
}
/* Sample an outgoing direction of travel given the incoming direction of travel wi;
 * returns the direction, *pdf = phase_eval (the sampling is exact). */
vec3 phase_sample(const struct phase *p, vec3 wi, double u1, double u2, double *pdf);

/* The density at x that scales the coefficients (homogeneous: 1). */
static inline double medium_density_at(const struct medium *m, vec3 x)
{
    switch (m->type) {
    case MEDIUM_HOMOGENEOUS:
        return 1.0;
    case MEDIUM_GRID:
        return medium_grid_density(m->grid, x);
    }
    return 0.0;
}
/* Scattering and extinction coefficients at x (per metre). */
static inline rgb medium_sigma_s_at(const struct medium *m, vec3 x)
{
    return rgb_scale(m->sigma_s, medium_density_at(m, x));
}
static inline rgb medium_sigma_t_at(const struct medium *m, vec3 x)
{
    return rgb_scale(m->sigma_t, medium_density_at(m, x));
}
/* An upper bound of sigma_t over the medium, per channel (homogeneous: sigma_t). */
rgb medium_majorant(const struct medium *m);
/* 1 if the medium scatters somewhere (sigma_s > 0 in some channel). */
int medium_scatters(const struct medium *m);
/* 1 if sigma_t is the same in the three channels everywhere. */
static inline int medium_grey_extinction(const struct medium *m)
{
    return m->sigma_t.r == m->sigma_t.g && m->sigma_t.g == m->sigma_t.b;
}

/* Free flight driven by one colour channel (the path's hero channel, chosen once per
 * path), reporting per channel the value f (tr * sigma_s at a scattering event, tr when
 * passing; grids: the tracker's values, see the file head) and the pdf each channel would
 * have given the same outcome. A path that multiplies f and pdf over its segments and
 * divides by the average pdf product is the balance-heuristic combination of the three
 * channels' samplers over the whole path (spectral MIS), so strongly chromatic media do
 * not blow weights up. Homogeneous media draw one number from r, grids as many as the
 * tracker needs. */
struct medium_sample_spectral {
    int scattered;
    double t;
    rgb f, pdf;
};
void medium_sample_flight(const struct medium *m, const struct medium_ray *ray, int channel, rng *r,
                          struct medium_sample_spectral *out);
/* Homogeneous transmittance over distance d (closed form; the homogeneous case of
 * medium_tr, for callers where medium_closed_form holds). */
static inline rgb medium_transmittance(const struct medium *m, double d)
{
    if (isinf(d))
        return rgb_make(m->sigma_t.r > 0 ? 0 : 1, m->sigma_t.g > 0 ? 0 : 1, m->sigma_t.b > 0 ? 0 : 1);
    return rgb_exp_neg(m->sigma_t, d);
}
/* Transmittance along [0, ray->tmax]: closed form (homogeneous, r unused) or an unbiased
 * ratio-tracking estimate (grid). */
static inline rgb medium_tr(const struct medium *m, const struct medium_ray *ray, rng *r)
{
    switch (m->type) {
    case MEDIUM_HOMOGENEOUS:
        return medium_transmittance(m, ray->tmax);
    case MEDIUM_GRID:
        return grid_tr(m, ray, r);
    }
    return rgb_gray(0.0);
}
/* The free-flight density of a scattering event at distance t, averaged over the three
 * channels, as the MIS weights against equiangular sampling use it (per metre):
 * homogeneous: exact; grid: a deterministic stand-in, sigma_t(x(t)) times the majorant's
 * transmittance (any fixed function keeps the MIS combination unbiased). */
double medium_distance_pdf(const struct medium *m, const struct medium_ray *ray, double t);
/* Short camera rays (photon methods): a free flight from the equal mixture of the three
 * channels' samplers (one number picks the channel, then its flight: homogeneous one more
 * number, grids delta tracking). Returns the distance, or a value >= ray->tmax (INFINITY
 * for grids) when the flight passes ray->tmax. P(flight > s) = avg over channels Tr(s). */
double medium_sample_flight_mixture(const struct medium *m, const struct medium_ray *ray, rng *r);
/* The weight of a short camera ray at distance ray->tmax: Tr / P(mixture flight > tmax),
 * homogeneous Tr / avg(Tr); grids 1 (their extinction must be grey for short rays, which
 * the photon methods check at load). */
rgb medium_tr_over_mixture(const struct medium *m, const struct medium_ray *ray);
/* Where the medium stops mattering along ray (its tmax unused), ignoring time: past it
 * nothing scatters, or every scattering channel's transmittance is below tr_cutoff
 * (homogeneous: -log(tr_cutoff) / sigma_t of the least extinguished scattering channel;
 * grids: the exit from the grid's box). INFINITY when it never stops. */
double medium_reach(const struct medium *m, const struct medium_ray *ray, double tr_cutoff);
/* 1 if the coefficients are the same everywhere inside (sigma_s, sigma_t), so that
 * transmittance and the beam kernels' chord integrals have closed forms in sigma_t
 * (medium_transmittance, photons/chord.h) that callers may use; 0: only the operations
 * above apply (sampled point-wise, tracked along segments). */
static inline int medium_closed_form(const struct medium *m)
{
    switch (m->type) {
    case MEDIUM_HOMOGENEOUS:
        return 1;
    case MEDIUM_GRID:
        return 0;
    }
    return 0;
}
/* medium_sigma_s_at(m, o + t d), the point formed only where the coefficients vary (the
 * photon kernels' visitors call it per beam found). */
static inline rgb medium_sigma_s_along(const struct medium *m, vec3 o, vec3 d, double t)
{
    return medium_closed_form(m) ? m->sigma_s : medium_sigma_s_at(m, v3_madd(o, d, t));
}
/* The kind's part of `ptpb info`'s line for the medium (e.g. a grid's resolution, bounds
 * and majorant, ending in ", "; empty for homogeneous media) into buf; returns the unit
 * of the scene's coefficients m->sigma_* (" /m", or " /m per unit density"). */
const char *medium_describe(const struct medium *m, char *buf, size_t size);
/* Sampled scattering delay (ns); 0 when the medium has none. */
double medium_sample_delay_ns(const struct medium *m, rng *r);
/* Free what the medium owns (the grid). */
void medium_fini(struct medium *m);

#endif
