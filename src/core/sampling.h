/* sampling.h - warps from the unit square to directions and their pdfs (solid angle),
 * equiangular distance sampling, and the MIS power heuristic. */
#ifndef PTPB_CORE_SAMPLING_H
#define PTPB_CORE_SAMPLING_H

#include "core/vec.h"

/* Cosine-weighted hemisphere around +z; pdf = z / pi. */
vec3 sample_cosine_hemisphere(double u1, double u2);
/* Uniform sphere; pdf = 1 / (4 pi). */
vec3 sample_uniform_sphere(double u1, double u2);
/* Uniform cone around +z with cos_max; pdf = 1 / (2 pi (1 - cos_max)). */
vec3 sample_uniform_cone(double u1, double u2, double cos_max);

/* Equiangular sampling (Kulla and Fajardo 2012) of a distance t in [0, tmax) along a ray
 * from o with unit direction d, proportional to 1 / |o + t d - c|^2 for a point c.
 * tmax may be INFINITY. */
struct equiangular {
    double delta;  /* distance along the ray to the point closest to c */
    double dist;   /* distance of c from the ray (clamped away from 0) */
    double theta_a, theta_b;
};
void equiangular_setup(struct equiangular *e, vec3 o, vec3 d, double tmax, vec3 c);
double equiangular_sample(const struct equiangular *e, double u, double *pdf);
double equiangular_pdf(const struct equiangular *e, double t);

/* Power heuristic (beta = 2) for the technique with pdf a against one with pdf b. */
static inline double mis_power(double a, double b)
{
    double a2 = a * a, b2 = b * b;
    return a2 + b2 > 0 ? a2 / (a2 + b2) : 0.0;
}

#endif
