/* progressive.h - the radius and bandwidth schedule of progressive photon beams
 * (Marco et al. 2019, Eq. 20, App. C): after iteration i (1-based)
 *   R_{i+1} = R_i ((i + alpha) / (i + 1))^beta_R,  T_{i+1} = T_i ((i + alpha) / (i + 1))^beta_T,
 * whose closed form is R_j = R_1 (j alpha B(alpha, j))^(-beta_R) (B the Beta function). */
#ifndef PTPB_PHOTONS_PROGRESSIVE_H
#define PTPB_PHOTONS_PROGRESSIVE_H

struct progressive {
    int iteration;      /* i, 1-based: R and T below are R_i and T_i */
    double R, T;        /* kernel radius (metres) and temporal bandwidth (ns) */
    double alpha, beta_R, beta_T;
};

void progressive_init(struct progressive *p, double R1, double T1, double alpha, double beta_R, double beta_T);
/* Move to iteration i + 1. */
void progressive_advance(struct progressive *p);

#endif
