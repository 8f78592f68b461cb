/* surface_photon_2d.c - the surface photon x point 2D kernel (progressive photon mapping,
 * Hachisuka et al. 2008): at the diffuse vertex that ends a camera path, each surface
 * photon within R_s adds f_r Phi_p K_s. Blur dimension 2: R_s^2 takes the share of R,
 * beta_R = (1 - beta_t) / 2. */
#include <math.h>

#include "core/vec.h"
#include "integrators/camera_path.h"
#include "integrators/kernels/kernel.h"
#include "materials/bsdf.h"
#include "photons/surface_photons.h"

/* Surface photon x point 2D (progressive photon mapping): f_r Phi_p K_s(d), with the box
 * K_s = 1/(pi R_s^2) or the 2D Epanechnikov K_s = 2 (1 - d^2/R_s^2) / (pi R_s^2) (the
 * default: the same normalisation, but a disc that fades to its rim, so sparse photons
 * on dim surfaces do not print sharp-edged discs). */
static void visit_photon(void *ctx, const struct photon *p, double dist2)
{
    const struct gather *g = ctx;
    if (g->caustic_only && !p->specular)
        return;
    rgb f = bsdf_eval(g->b, g->n, g->wo, p->wi);
    if (rgb_is_black(f))
        return;
    double r2 = g->c->R_s * g->c->R_s;
    double k = g->c->surface_smooth ? 2.0 * fmax(0.0, 1.0 - dist2 / r2) : 1.0;
    rgb v = rgb_scale(rgb_mul(rgb_mul(g->beta, f), p->phi), k / (PTPB_PI * r2));
    camera_path_deposit_kernel(g->c, p->opl0 + camera_path_gather_opl(g), v, p->light);
}

const struct estimator_kernel estimator_surface_photon_2d = {
    .key = "surface",
    .name = "surface photon x point 2d",
    .domain = ESTIMATOR_SURFACE,
    .dim = 2.0,
    .points = 0,
    .visit_photon = visit_photon,
};
