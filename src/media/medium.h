/* medium.h - homogeneous participating media with RGB coefficients, phase functions
 * (isotropic, Henyey-Greenstein) and optional scattering delays.
 *
 * Free-flight sampling with chromatic coefficients follows one hero colour channel per
 * path and combines the channels' samplers over the whole path (spectral MIS,
 * media/spectral.h), so weights stay bounded. Units: coefficients per metre, distances metres. */
#ifndef PTPB_MEDIA_MEDIUM_H
#define PTPB_MEDIA_MEDIUM_H

#include "core/rng.h"
#include "core/spectrum.h"
#include "core/vec.h"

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

struct medium {
    char name[64];
    rgb sigma_s, sigma_a, sigma_t; /* per metre, density already applied */
    struct phase phase;
    double ior;                    /* light travels at c / ior inside */
    struct delay delay;            /* scattering delay (photon methods) */
};

/* Phase function value for light arriving along wi (direction of travel) and leaving
 * along wo (direction of travel); cos_theta = dot(wi, wo). Per steradian. */
double phase_eval(const struct phase *p, double cos_theta);
/* Sample an outgoing direction of travel given the incoming direction of travel wi;
 * returns the direction, *pdf = phase_eval (the sampling is exact). */
vec3 phase_sample(const struct phase *p, vec3 wi, double u1, double u2, double *pdf);

/* Free flight driven by one colour channel (the path's hero channel, chosen once per
 * path), reporting per channel the value f (tr * sigma_s at a scattering event, tr when
 * passing) and the pdf each channel would have given the same outcome. A path that
 * multiplies f and pdf over its segments and divides by the average pdf product is the
 * balance-heuristic combination of the three channels' samplers over the whole path
 * (spectral MIS), so strongly chromatic media do not blow weights up. */
struct medium_sample_spectral {
    int scattered;
    double t;
    rgb f, pdf;
};
void medium_sample_distance_hero(const struct medium *m, double tmax, int channel, double u,
                                 struct medium_sample_spectral *out);
/* Density of a scattering event at distance t averaged over the three channels' free
 * flights (per metre): the hero-channel sampler's density with the hero uniform. */
double medium_distance_pdf(const struct medium *m, double t);
/* Transmittance over distance d. */
rgb medium_transmittance(const struct medium *m, double d);
/* Sampled scattering delay (ns); 0 when the medium has none. */
double medium_sample_delay_ns(const struct medium *m, rng *r);

#endif
