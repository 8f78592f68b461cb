/* medium.c - the medium interface (medium.h): one switch per operation over the medium
 * kinds (docs/architecture.md lists them); the homogeneous case in closed form here (free-flight sampling with one-sample
 * spectral MIS over the RGB channels, transmittance), the grid case in media/grid.c.
 * Also the isotropic and Henyey-Greenstein phase functions and exponential scattering
 * delays. Phase directions are directions of travel: the HG
 * lobe with g > 0 peaks at cos_theta = dot(wi, wo) = 1 (forward scattering). */
#include "media/medium.h"

#include <stdlib.h>

#include "media/grid.h"

#include <math.h>

static double hg_sample_cos(double g, double u)
{
    if (fabs(g) < 1e-4)
        return 1.0 - 2.0 * u;
    double s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
    double c = (1.0 + g * g - s * s) / (2.0 * g);
    return fmin(1.0, fmax(-1.0, c));
}

vec3 phase_sample(const struct phase *p, vec3 wi, double u1, double u2, double *pdf)
{
    double cos_t = 1.0;
    switch (p->type) {
    case PHASE_ISOTROPIC:
        cos_t = 1.0 - 2.0 * u1;
        break;
    case PHASE_HG:
        cos_t = hg_sample_cos(p->g, u1);
        break;
    }
    double sin_t = sqrt(fmax(0.0, 1.0 - cos_t * cos_t)), phi = 2.0 * PTPB_PI * u2;
    frame f = frame_from_normal(wi);
    vec3 wo = frame_to_world(&f, v3(sin_t * cos(phi), sin_t * sin(phi), cos_t));
    *pdf = phase_eval(p, cos_t);
    return v3_normalize(wo);
}

static void homogeneous_flight(const struct medium *m, double tmax, int channel, double u,
                               struct medium_sample_spectral *out)
{
    if (rgb_max(m->sigma_s) <= 0.0) {
        out->scattered = 0;
        out->t = tmax;
        out->f = medium_transmittance(m, tmax);
        out->pdf = rgb_gray(1.0);
        return;
    }
    double sigma = rgb_channel(m->sigma_t, channel);
    double t = sigma > 0 ? -log1p(-u) / sigma : INFINITY;
    if (t < tmax) {
        rgb tr = medium_transmittance(m, t);
        out->scattered = 1;
        out->t = t;
        out->f = rgb_mul(tr, m->sigma_s);
        out->pdf = rgb_mul(tr, m->sigma_t);
        return;
    }
    out->scattered = 0;
    out->t = tmax;
    out->f = medium_transmittance(m, tmax);
    out->pdf = out->f;
}

void medium_sample_flight(const struct medium *m, const struct medium_ray *ray, int channel, rng *r,
                          struct medium_sample_spectral *out)
{
    switch (m->type) {
    case MEDIUM_HOMOGENEOUS:
        homogeneous_flight(m, ray->tmax, channel, rng_uniform(r), out);
        return;
    case MEDIUM_GRID:
        if (rgb_max(m->sigma_s) <= 0.0) {
            out->scattered = 0;
            out->t = ray->tmax;
            out->f = grid_tr(m, ray, r);
            out->pdf = rgb_gray(1.0);
            return;
        }
        grid_sample_flight(m, ray, channel, r, out);
        return;
    }
}

rgb medium_majorant(const struct medium *m)
{
    switch (m->type) {
    case MEDIUM_HOMOGENEOUS:
        return m->sigma_t;
    case MEDIUM_GRID:
        return rgb_scale(m->sigma_t, m->grid->d_max);
    }
    return rgb_gray(0.0);
}

int medium_scatters(const struct medium *m)
{
    switch (m->type) {
    case MEDIUM_HOMOGENEOUS:
        return rgb_max(m->sigma_s) > 0;
    case MEDIUM_GRID:
        return rgb_max(m->sigma_s) > 0 && m->grid->d_max > 0;
    }
    return 0;
}

double medium_distance_pdf(const struct medium *m, const struct medium_ray *ray, double t)
{
    switch (m->type) {
    case MEDIUM_HOMOGENEOUS: {
        rgb tr = medium_transmittance(m, t);
        return rgb_avg(rgb_mul(m->sigma_t, tr));
    }
    case MEDIUM_GRID:
        return grid_distance_pdf(m, ray, t);
    }
    return 0.0;
}

double medium_sample_flight_mixture(const struct medium *m, const struct medium_ray *ray, rng *r)
{
    double u = rng_uniform(r);
    int channel = u < 1.0 / 3.0 ? 0 : (u < 2.0 / 3.0 ? 1 : 2);
    switch (m->type) {
    case MEDIUM_HOMOGENEOUS: {
        double x = rng_uniform(r), sigma = rgb_channel(m->sigma_t, channel);
        return sigma > 0 ? -log1p(-x) / sigma : INFINITY;
    }
    case MEDIUM_GRID: {
        struct medium_sample_spectral ms;
        medium_sample_flight(m, ray, channel, r, &ms);
        return ms.scattered ? ms.t : INFINITY;
    }
    }
    return INFINITY;
}

rgb medium_tr_over_mixture(const struct medium *m, const struct medium_ray *ray)
{
    switch (m->type) {
    case MEDIUM_HOMOGENEOUS: {
        rgb tr = medium_transmittance(m, ray->tmax);
        return rgb_scale(tr, 1.0 / rgb_avg(tr));
    }
    case MEDIUM_GRID:
        return rgb_gray(1.0);
    }
    return rgb_gray(0.0);
}

double medium_reach(const struct medium *m, const struct medium_ray *ray, double tr_cutoff)
{
    switch (m->type) {
    case MEDIUM_HOMOGENEOUS: {
        /* channels that do not scatter carry nothing a beam estimate could see */
        double sigma = INFINITY;
        for (int c = 0; c < 3; c++)
            if (rgb_channel(m->sigma_s, c) > 0)
                sigma = fmin(sigma, rgb_channel(m->sigma_t, c));
        return sigma > 0 && isfinite(sigma) ? -log(tr_cutoff) / sigma : INFINITY;
    }
    case MEDIUM_GRID:
        return grid_reach(m, ray);
    }
    return 0.0;
}

const char *medium_describe(const struct medium *m, char *buf, size_t size)
{
    if (size > 0)
        buf[0] = '\0';
    switch (m->type) {
    case MEDIUM_HOMOGENEOUS:
        return " /m";
    case MEDIUM_GRID:
        grid_describe(m, buf, size);
        return " /m per unit density";
    }
    return " /m";
}

void medium_fini(struct medium *m)
{
    if (!m)
        return;
    medium_grid_destroy(m->grid);
    m->grid = NULL;
}

double medium_sample_delay_ns(const struct medium *m, rng *r)
{
    switch (m->delay.type) {
    case DELAY_NONE:
        return 0.0;
    case DELAY_EXPONENTIAL:
        return -m->delay.mean_ns * log1p(-rng_uniform(r));
    }
    return 0.0;
}
