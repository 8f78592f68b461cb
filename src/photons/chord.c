/* chord.c - the 2D kernel's chord integral and its exponential sampling (see chord.h). */
#include "photons/chord.h"

#include <math.h>

rgb chord_integral(rgb sigma_t, double cs, double sb_a, double a, double len)
{
    double iv[3];
    for (int k = 0; k < 3; k++) {
        double sigma = rgb_channel(sigma_t, k), y = sigma * (1.0 + cs) * len;
        double span = y > 1e-9 ? -expm1(-y) / (sigma * (1.0 + cs)) : len;
        iv[k] = exp(-sigma * (sb_a + a)) * span;
    }
    return rgb_make(iv[0], iv[1], iv[2]);
}

double chord_sample(rgb sigma_t, double cs, double len, double u, double *pdf)
{
    double lambda = rgb_avg(sigma_t) * (1.0 + cs);
    if (!(lambda * len > 1e-9)) {
        *pdf = 1.0 / len;
        return u * len;
    }
    double mass = -expm1(-lambda * len);
    double x = -log1p(-u * mass) / lambda;
    x = x < len ? x : len;
    *pdf = lambda * exp(-lambda * x) / mass;
    return x;
}
