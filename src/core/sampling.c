/* sampling.c - direction warps and equiangular distance sampling. */
#include "core/sampling.h"

#include <math.h>

vec3 sample_cosine_hemisphere(double u1, double u2)
{
    double r = sqrt(u1), phi = 2.0 * PTPB_PI * u2;
    return v3(r * cos(phi), r * sin(phi), sqrt(fmax(0.0, 1.0 - u1)));
}

vec3 sample_uniform_sphere(double u1, double u2)
{
    double z = 1.0 - 2.0 * u1, r = sqrt(fmax(0.0, 1.0 - z * z)), phi = 2.0 * PTPB_PI * u2;
    return v3(r * cos(phi), r * sin(phi), z);
}

vec3 sample_uniform_cone(double u1, double u2, double cos_max)
{
    double z = 1.0 - u1 * (1.0 - cos_max), r = sqrt(fmax(0.0, 1.0 - z * z)), phi = 2.0 * PTPB_PI * u2;
    return v3(r * cos(phi), r * sin(phi), z);
}

void equiangular_setup(struct equiangular *e, vec3 o, vec3 d, double tmax, vec3 c)
{
    vec3 oc = v3_sub(c, o);
    e->delta = v3_dot(oc, d);
    double d2 = v3_length2(v3_sub(oc, v3_scale(d, e->delta)));
    e->dist = fmax(sqrt(d2), 1e-9 * (1.0 + v3_length(oc)));
    e->theta_a = atan2(-e->delta, e->dist);
    e->theta_b = isinf(tmax) ? 0.5 * PTPB_PI : atan2(tmax - e->delta, e->dist);
}

double equiangular_sample(const struct equiangular *e, double u, double *pdf)
{
    double theta = e->theta_a + u * (e->theta_b - e->theta_a);
    double t = e->delta + e->dist * tan(theta);
    *pdf = equiangular_pdf(e, t);
    return fmax(t, 0.0);
}

double equiangular_pdf(const struct equiangular *e, double t)
{
    double x = t - e->delta, span = e->theta_b - e->theta_a;
    if (span <= 0)
        return 0.0;
    return e->dist / (span * (e->dist * e->dist + x * x));
}
