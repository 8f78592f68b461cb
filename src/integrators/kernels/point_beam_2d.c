/* point_beam_2d.c - the point x beam 2D kernel of photon points (the beam radiance
 * estimate, Jarosz et al. 2008): the photon tracer stores scattering vertices as
 * zero-length beams, gathered along the camera ray within R. Blur dimension 2:
 * beta_R = (1 - beta_t) / 2. */
#include "core/vec.h"
#include "integrators/camera_path.h"
#include "integrators/kernels/kernel.h"
#include "media/medium.h"
#include "photons/beam.h"

/* Point x beam 2D (photon points; the beam radiance estimate of Jarosz et al. 2008): each
 * point within R of the ray adds K2(u) Phi_p f_p Tr(s_r), K2 = 1/(pi R^2). The points'
 * flux already holds sigma_s (they sample scattering vertices) and their time the
 * scattering delay; the contribution arrives at opl_p (+ camera opl to s_r). */
static void visit_point(void *ctx, const struct beam_hit *h)
{
    const struct segment *g = ctx;
    const struct cam *c = g->c;
    const struct medium *m = g->m;
    const struct beam *b = h->b;
    double ph = phase_eval(&m->phase, -v3_dot(b->d, g->w));
    rgb v = rgb_mul(rgb_mul(g->beta, b->phi), camera_path_segment_tr(g, h->s_r));
    v = rgb_scale(v, ph / (PTPB_PI * c->R * c->R));
    double opl = b->opl0 + camera_path_segment_opl(g, h->s_r);
    camera_path_deposit_kernel(c, opl, v, b->light);
}

const struct estimator_kernel estimator_point_beam_2d = {
    .key = "points",
    .name = "point x beam 2d",
    .domain = ESTIMATOR_MEDIUM,
    .dim = 2.0,
    .points = 1,
    .query = BEAM_QUERY_POINT,
    .visit = visit_point,
};
