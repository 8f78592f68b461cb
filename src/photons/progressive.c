/* progressive.c - see progressive.h. */
#include "photons/progressive.h"

#include <math.h>

void progressive_init(struct progressive *p, double R1, double T1, double alpha, double beta_R, double beta_T)
{
    p->iteration = 1;
    p->R = R1;
    p->T = T1;
    p->alpha = alpha;
    p->beta_R = beta_R;
    p->beta_T = beta_T;
}

void progressive_advance(struct progressive *p)
{
    double i = p->iteration, ratio = (i + p->alpha) / (i + 1.0);
    p->R *= pow(ratio, p->beta_R);
    p->T *= pow(ratio, p->beta_T);
    p->iteration++;
}
