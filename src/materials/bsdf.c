/* bsdf.c - lambert (two-sided), mirror, smooth dielectric and null boundary.
 * The dielectric's transmitted weight carries the radiance scaling (eta_wo / eta_wi)^2
 * of camera (radiance) transport, pbrt's convention; photon tracing (adjoint transport)
 * divides it back out through bsdf_sample.radiance_scale. */
#include "materials/bsdf.h"

#include <math.h>

#include "core/sampling.h"

int bsdf_is_delta(const struct bsdf *b)
{
    switch (b->type) {
    case BSDF_LAMBERT:
        return 0;
    case BSDF_MIRROR:
    case BSDF_DIELECTRIC:
    case BSDF_NULL:
        return 1;
    }
    return 1;
}

rgb bsdf_eval(const struct bsdf *b, vec3 n, vec3 wo, vec3 wi)
{
    if (b->type != BSDF_LAMBERT)
        return rgb_gray(0);
    if (v3_dot(wo, n) * v3_dot(wi, n) <= 0)
        return rgb_gray(0);
    return rgb_scale(b->albedo, PTPB_INV_PI);
}

double bsdf_pdf(const struct bsdf *b, vec3 n, vec3 wo, vec3 wi)
{
    if (b->type != BSDF_LAMBERT)
        return 0.0;
    double co = v3_dot(wo, n), ci = v3_dot(wi, n);
    if (co * ci <= 0)
        return 0.0;
    return fabs(ci) * PTPB_INV_PI;
}

double fresnel_dielectric(double cos_i, double eta, double *cos_t)
{
    double sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.0) {
        *cos_t = 0.0;
        return 1.0;
    }
    double ct = sqrt(1.0 - sin2_t);
    double rs = (cos_i - eta * ct) / (cos_i + eta * ct);
    double rp = (eta * cos_i - ct) / (eta * cos_i + ct);
    *cos_t = ct;
    return 0.5 * (rs * rs + rp * rp);
}

static vec3 reflect(vec3 wo, vec3 n) { return v3_sub(v3_scale(n, 2.0 * v3_dot(wo, n)), wo); }

static int sample_dielectric(const struct bsdf *b, vec3 n, vec3 wo, double u1, struct bsdf_sample *s)
{
    double cos_i = v3_dot(wo, n), eta = b->ior;
    vec3 nn = n;
    if (cos_i < 0) { /* inside, looking out */
        cos_i = -cos_i;
        eta = 1.0 / eta;
        nn = v3_neg(n);
    }
    double cos_t;
    double f = fresnel_dielectric(cos_i, eta, &cos_t);
    s->delta = 1;
    s->pdf = 0;
    if (u1 < f) {
        s->wi = reflect(wo, nn);
        s->weight = b->albedo;
        s->transmit = 0;
        s->radiance_scale = 1.0;
        return 1;
    }
    /* Refraction: wi = -wo / eta + (cos_i / eta - cos_t) nn. */
    s->wi = v3_normalize(v3_add(v3_scale(wo, -1.0 / eta), v3_scale(nn, cos_i / eta - cos_t)));
    s->transmit = 1;
    s->radiance_scale = 1.0 / (eta * eta);
    s->weight = rgb_scale(b->albedo, s->radiance_scale);
    return 1;
}

int bsdf_sample(const struct bsdf *b, vec3 n, vec3 wo, double u1, double u2, struct bsdf_sample *s)
{
    s->radiance_scale = 1.0;
    switch (b->type) {
    case BSDF_LAMBERT: {
        vec3 ns = v3_dot(wo, n) >= 0 ? n : v3_neg(n);
        frame f = frame_from_normal(ns);
        vec3 l = sample_cosine_hemisphere(u1, u2);
        if (l.z <= 0)
            return 0;
        s->wi = frame_to_world(&f, l);
        s->pdf = l.z * PTPB_INV_PI;
        s->weight = b->albedo; /* f cos / pdf = (albedo / pi) cos / (cos / pi) */
        s->delta = 0;
        s->transmit = 0;
        return 1;
    }
    case BSDF_MIRROR:
        s->wi = reflect(wo, n);
        s->pdf = 0;
        s->weight = b->albedo;
        s->delta = 1;
        s->transmit = 0;
        return 1;
    case BSDF_DIELECTRIC:
        return sample_dielectric(b, n, wo, u1, s);
    case BSDF_NULL:
        s->wi = v3_neg(wo);
        s->pdf = 0;
        s->weight = b->albedo;
        s->delta = 1;
        s->transmit = 1;
        return 1;
    }
    return 0;
}
