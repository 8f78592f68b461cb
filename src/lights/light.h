/* light.h - point, spot, area and laser-spot lights, and their emission time profiles.
 * A laser spot (the nlos camera's, camera/nlos.h) is a collimated pulse of power P hitting
 * a diffuse wall of albedo rho at `position` (normal `axis`): the wall re-emits it as a
 * Lambertian point, intensity I(w) = P rho / pi * max(0, cos(axis, w)) W/sr, power P rho.
 * A pulse emits, in 1 ns-equivalent, the light's power (so time-integrated frames sum to
 * the steady-state image); "continuous" switches the light on at t0 and leaves it on;
 * "gaussian" emits a Gaussian pulse of the given FWHM centred at t0. */
#ifndef PTPB_LIGHTS_LIGHT_H
#define PTPB_LIGHTS_LIGHT_H

#include "core/spectrum.h"
#include "core/vec.h"

struct shape;

enum profile_type { PROFILE_PULSE, PROFILE_CONTINUOUS, PROFILE_GAUSSIAN };

struct emission_profile {
    enum profile_type type;
    double t0_ns;   /* pulse time / switch-on time / Gaussian centre, ns */
    double fwhm_ns; /* Gaussian full width at half maximum, ns */
};

enum light_type { LIGHT_POINT, LIGHT_SPOT, LIGHT_AREA, LIGHT_LASER };

struct light {
    enum light_type type;
    char name[64];
    rgb intensity;         /* point, spot (on the axis), laser (along the normal): W/sr */
    rgb radiance;          /* area: W / (sr m^2), emitted from the front side */
    vec3 position;         /* point, spot, laser (the spot on the wall) */
    vec3 axis;             /* spot: unit direction of the cone; laser: the wall's normal */
    double cos_start;      /* spot: full intensity inside this cosine */
    double cos_end;        /* spot: zero outside this cosine */
    int shape;             /* area: the emitting shape */
    int medium;            /* the medium the light sits in (-1 vacuum): photons start there */
    struct emission_profile profile;
    double power;          /* total emitted power (W, channel average), for light selection */
};

/* A sampled point on a light seen from a receiving point x. */
struct light_sample {
    vec3 p;          /* point on the light */
    vec3 wi;         /* unit direction from x towards p */
    double dist;     /* |p - x| */
    rgb li;          /* incident radiance-like term: for point/spot I(w)/d^2, for area
                        L_e * cos_light / d^2 / pdf_area (i.e. already divided by pdf) */
    double pdf_solid; /* area lights: solid-angle pdf of the sample (for MIS); 0 = delta */
};

/* Sample the light as seen from x (u1..u3 uniform). Returns 0 if it contributes nothing
 * (back side, outside the spot cone). Does not test visibility. */
int light_sample_from(const struct light *l, const struct shape *shapes, vec3 x, double u1, double u2,
                      double u3, struct light_sample *s);
/* Solid-angle pdf with which light_sample_from picks point p (normal n) from x, for MIS. */
double light_pdf_solid(const struct light *l, const struct shape *shapes, vec3 x, vec3 p, vec3 n);
/* Radiance emitted by an area light at a point with normal n towards direction w (unit,
 * pointing away from the light); zero on the back side. */
rgb light_emitted(const struct light *l, vec3 n, vec3 w);
/* Spot falloff factor in [0, 1] for unit direction w leaving the light. */
double light_spot_falloff(const struct light *l, vec3 w);
/* Total power (W, RGB) of the light; sets l->power to its channel average. */
rgb light_total_power(struct light *l, const struct shape *shapes);

/* Gaussian profile: standard deviation from the FWHM (ns). */
double profile_sigma_ns(const struct emission_profile *p);
/* The emission times (ns) that can matter: the earliest and the latest (INFINITY for a
 * continuous light; a Gaussian is taken to +-8 sigma). */
double profile_first_ns(const struct emission_profile *p);
double profile_last_ns(const struct emission_profile *p);

#endif
