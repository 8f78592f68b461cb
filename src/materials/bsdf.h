/* bsdf.h - surface scattering: lambert, mirror, smooth dielectric (Fresnel reflection and
 * refraction) and the null boundary (passes light, only switches media).
 * Directions point away from the surface; n is the geometric normal (front side). */
#ifndef PTPB_MATERIALS_BSDF_H
#define PTPB_MATERIALS_BSDF_H

#include "core/spectrum.h"
#include "core/vec.h"

enum bsdf_type { BSDF_LAMBERT, BSDF_MIRROR, BSDF_DIELECTRIC, BSDF_NULL };

struct bsdf {
    char name[64];
    enum bsdf_type type;
    rgb albedo;
    double ior; /* dielectric: index inside relative to outside */
};

/* 1 for delta BSDFs (mirror, dielectric, null): no NEE, no MIS. */
int bsdf_is_delta(const struct bsdf *b);

/* f * |cos(wi, n)| is what integrators multiply by; these return f alone (lambert only;
 * 0 for delta BSDFs). wo: towards the previous vertex, wi: towards the next. */
rgb bsdf_eval(const struct bsdf *b, vec3 n, vec3 wo, vec3 wi);
double bsdf_pdf(const struct bsdf *b, vec3 n, vec3 wo, vec3 wi);

struct bsdf_sample {
    vec3 wi;       /* sampled direction away from the surface */
    rgb weight;    /* f |cos| / pdf */
    double pdf;    /* solid-angle pdf (0 marks a delta lobe) */
    int delta;     /* 1 if specular */
    int transmit;  /* 1 if wi crosses to the other side of the surface */
    double radiance_scale; /* (eta_wo / eta_wi)^2 included in weight (refraction), else 1 */
};

/* Returns 0 if no direction could be sampled (e.g. lambert seen from below). */
int bsdf_sample(const struct bsdf *b, vec3 n, vec3 wo, double u1, double u2, struct bsdf_sample *s);

/* Unpolarised Fresnel reflectance of a smooth interface; cos_i > 0 on the incident side,
 * eta = n_transmitted / n_incident. Sets *cos_t (>= 0); returns 1 on total reflection. */
double fresnel_dielectric(double cos_i, double eta, double *cos_t);

#endif
