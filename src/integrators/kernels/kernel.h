/* kernel.h - the estimator kernel interface: what the progressive driver (photon_beams.c)
 * and the camera paths (camera_path.c) need from one density-estimation kernel, named by
 * Jarosz's taxonomy (query x data x blur, Jarosz et al. 2011):
 *   medium kernels   gather beams (or photon points) along a camera ray's medium
 *                    segment: a beam BVH query kind and its visitor (ctx: struct segment);
 *   surface kernels  gather surface photons at the diffuse vertex that ends a camera
 *                    path: a photon grid visitor (ctx: struct gather).
 * Variance per iteration grows as 1/R^dim, so R^dim shrinks as (i + alpha) / (i + 1):
 * beta_R = (1 - beta_t) / dim (Eq. 20 of Marco et al. 2019; Knaus and Zwicker 2011).
 * Adding a kernel: its file in this folder (a visitor and one const struct
 * estimator_kernel) and one line in kernels.c's table. This header depends only on the
 * photon query types, so the camera paths and the kernels can both include it. */
#ifndef PTPB_INTEGRATORS_KERNELS_KERNEL_H
#define PTPB_INTEGRATORS_KERNELS_KERNEL_H

#include "photons/beam_bvh.h"
#include "photons/surface_photons.h"

enum estimator_domain {
    ESTIMATOR_MEDIUM,  /* along camera ray segments in media: query + visit */
    ESTIMATOR_SURFACE, /* at diffuse camera vertices: visit_photon */
};

struct estimator_kernel {
    const char *key;  /* its value of the "kernel" setting ("1d", "2d"), or the fixed name a
                         method without that setting uses ("points", "surface") */
    const char *name; /* query x data blur, for meta.json: "beam x beam 1d" */
    enum estimator_domain domain;
    double dim;       /* blur dimension: beta_R = (1 - beta_t) / dim */
    int points;       /* gathers photon points: the photon tracer stores scattering vertices
                         as zero-length beams instead of beams */
    enum beam_query_kind query; /* ESTIMATOR_MEDIUM: what the BVH returns per beam */
    beam_visit_fn visit;        /* ESTIMATOR_MEDIUM: one beam near a struct segment */
    photon_visit_fn visit_photon; /* ESTIMATOR_SURFACE: one photon near a struct gather */
};

/* The kernel whose key is key, or NULL. */
const struct estimator_kernel *estimator_kernel_find(const char *key);
/* NULL-terminated list of all kernels. */
const struct estimator_kernel *const *estimator_kernel_list(void);

/* The shrinking exponent of R for a temporal share beta_t (0 without a temporal kernel). */
static inline double estimator_kernel_beta_r(const struct estimator_kernel *k, double beta_t)
{
    return (1.0 - beta_t) / k->dim;
}

#endif
