/* light.c - point, spot and area lights: sampling as seen from a receiver, emitted
 * radiance, total power, and emission-profile helpers. The spot's smooth edge is a
 * smoothstep in cos(theta) between cos_end and cos_start, whose integral over the edge is
 * exactly half its width, so the power 2 pi I (1 - (cos_start + cos_end) / 2) is exact. */
#include "lights/light.h"

#include <math.h>

#include "geometry/shape.h"

double light_spot_falloff(const struct light *l, vec3 w)
{
    double c = v3_dot(w, l->axis);
    if (c >= l->cos_start)
        return 1.0;
    if (c <= l->cos_end)
        return 0.0;
    double x = (c - l->cos_end) / (l->cos_start - l->cos_end);
    return x * x * (3.0 - 2.0 * x);
}

static int sample_area(const struct light *l, const struct shape *shapes, vec3 x, double u1, double u2,
                       double u3, struct light_sample *s)
{
    vec3 p, n;
    double pdf_area;
    shape_sample_point(&shapes[l->shape], u1, u2, u3, &p, &n, &pdf_area);
    vec3 d = v3_sub(p, x);
    double dist2 = v3_length2(d);
    if (dist2 <= 0)
        return 0;
    s->dist = sqrt(dist2);
    s->wi = v3_scale(d, 1.0 / s->dist);
    double cos_l = -v3_dot(n, s->wi);
    if (cos_l <= 0)
        return 0;
    s->p = p;
    s->li = rgb_scale(l->radiance, cos_l / (dist2 * pdf_area));
    s->pdf_solid = pdf_area * dist2 / cos_l;
    return 1;
}

int light_sample_from(const struct light *l, const struct shape *shapes, vec3 x, double u1, double u2,
                      double u3, struct light_sample *s)
{
    switch (l->type) {
    case LIGHT_POINT:
    case LIGHT_SPOT:
    case LIGHT_LASER: {
        vec3 d = v3_sub(l->position, x);
        double dist2 = v3_length2(d);
        if (dist2 <= 0)
            return 0;
        s->p = l->position;
        s->dist = sqrt(dist2);
        s->wi = v3_scale(d, 1.0 / s->dist);
        double falloff = l->type == LIGHT_SPOT    ? light_spot_falloff(l, v3_neg(s->wi))
                         : l->type == LIGHT_LASER ? -v3_dot(l->axis, s->wi) /* Lambertian lobe */
                                                  : 1.0;
        if (falloff <= 0)
            return 0;
        s->li = rgb_scale(l->intensity, falloff / dist2);
        s->pdf_solid = 0;
        return 1;
    }
    case LIGHT_AREA:
        return sample_area(l, shapes, x, u1, u2, u3, s);
    }
    return 0;
}

double light_pdf_solid(const struct light *l, const struct shape *shapes, vec3 x, vec3 p, vec3 n)
{
    if (l->type != LIGHT_AREA)
        return 0.0;
    vec3 d = v3_sub(p, x);
    double dist2 = v3_length2(d), cos_l = fabs(v3_dot(n, d)) / sqrt(dist2);
    if (cos_l <= 0)
        return 0.0;
    return dist2 / (cos_l * shapes[l->shape].area);
}

rgb light_emitted(const struct light *l, vec3 n, vec3 w)
{
    if (l->type != LIGHT_AREA || v3_dot(n, w) <= 0)
        return rgb_gray(0);
    return l->radiance;
}

rgb light_total_power(struct light *l, const struct shape *shapes)
{
    rgb p = rgb_gray(0);
    switch (l->type) {
    case LIGHT_POINT:
        p = rgb_scale(l->intensity, 4.0 * PTPB_PI);
        break;
    case LIGHT_SPOT:
        p = rgb_scale(l->intensity, 2.0 * PTPB_PI * (1.0 - 0.5 * (l->cos_start + l->cos_end)));
        break;
    case LIGHT_AREA:
        p = rgb_scale(l->radiance, PTPB_PI * shapes[l->shape].area);
        break;
    case LIGHT_LASER:
        p = rgb_scale(l->intensity, PTPB_PI);
        break;
    }
    l->power = rgb_avg(p);
    return p;
}

double profile_sigma_ns(const struct emission_profile *p) { return p->fwhm_ns / (2.0 * sqrt(2.0 * log(2.0))); }

double profile_first_ns(const struct emission_profile *p)
{
    return p->type == PROFILE_GAUSSIAN ? p->t0_ns - 8.0 * profile_sigma_ns(p) : p->t0_ns;
}

double profile_last_ns(const struct emission_profile *p)
{
    switch (p->type) {
    case PROFILE_PULSE:
        return p->t0_ns;
    case PROFILE_CONTINUOUS:
        return INFINITY;
    case PROFILE_GAUSSIAN:
        return p->t0_ns + 8.0 * profile_sigma_ns(p);
    }
    return INFINITY;
}
