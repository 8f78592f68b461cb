/* beam_beam_1d.c - the beam x beam 1D kernel (Jarosz et al. 2011, Eq. 9; transient:
 * Marco et al. 2019, Eq. 17): each beam whose closest approach u to the camera segment is
 * <= R adds K1(u) Phi_b sigma_s f_p(dot(w_b, -w)) Tr_b(s_b) Tr(s_r) / sin(theta), with the
 * box K1 = 1/(2R), at opl = beam opl0 + eta_b s_b (+ camera opl to the segment + eta s_r)
 * plus a sampled scattering delay. Tr_b = exp(-sigma_t s_b) for long beams, divided by
 * beam_reach for short beams (the probability, in spectral-MIS form over the whole light
 * path, that its hero-channel free flight passed s_b; 1 for grey media). Blur dimension 1:
 * beta_R = 1 - beta_t.
 * Heterogeneous media (Jarosz et al. 2011, Sec. 5): sigma_s at the estimate point on the
 * beam, Tr_b and Tr along beam and camera ray by the medium interface (ratio tracking in
 * grids, from the beam's origin and the segment's start: unbiased, one estimate per
 * hit); short beams in grey extinction need no Tr_b at all (1 / dpdf). */
#include "core/units.h"
#include "integrators/camera_path.h"
#include "integrators/kernels/kernel.h"
#include "media/medium.h"
#include "photons/beam.h"

/* Beam x beam 1D (Eq. 9, 17) for one beam near the segment. */
static void visit_beam(void *ctx, const struct beam_hit *h)
{
    const struct segment *g = ctx;
    const struct cam *c = g->c;
    const struct medium *m = g->m;
    const struct beam *b = h->b;
    /* light travels along the beam and leaves towards the camera */
    double ph = phase_eval(&m->phase, -v3_dot(b->d, g->w));
    rgb sigma_s = medium_sigma_s_along(m, b->o, b->d, h->s_b);
    if (rgb_is_black(sigma_s))
        return;
    rgb tr_b;
    if (!c->long_beams && medium_grey_extinction(m) && b->dpdf.r == b->dpdf.g && b->dpdf.g == b->dpdf.b &&
        b->dpdf.r > 0) {
        /* grey medium, short beam: Tr_b / beam_reach = 1 / dpdf exactly, no exp needed */
        tr_b = rgb_gray(1.0 / b->dpdf.r);
    } else if (!c->long_beams && !medium_closed_form(m) && rgb_avg(b->dpdf) > 0) {
        /* tracked media (grids: grey extinction, photon_beams.c checks), short beam: Tr_b
         * is the same in every channel, so Tr_b / avg(dpdf Tr_b) = 1 / avg(dpdf) whatever
         * dpdf */
        tr_b = rgb_gray(1.0 / rgb_avg(b->dpdf));
    } else {
        struct medium_ray along = {b->o, b->d, h->s_b};
        tr_b = medium_tr(m, &along, c->r);
        double p_reach = beam_reach(b, tr_b, c->long_beams);
        if (!(p_reach > 0))
            return;
        tr_b = rgb_scale(tr_b, 1.0 / p_reach);
    }
    rgb tr_r = camera_path_segment_tr(g, h->s_r);
    double k1 = 0.5 / c->R;
    rgb v = rgb_mul(rgb_mul(g->beta, b->phi), rgb_mul(sigma_s, rgb_mul(tr_b, tr_r)));
    v = rgb_scale(v, k1 * ph / h->sin_theta);
    double opl = b->opl0 + b->eta * h->s_b;
    opl += camera_path_segment_opl(g, h->s_r);
    if (m->delay.type != DELAY_NONE)
        opl += units_ns_to_opl(medium_sample_delay_ns(m, c->r));
    camera_path_deposit_kernel(c, opl, v, b->light);
}

const struct estimator_kernel estimator_beam_beam_1d = {
    .key = "1d",
    .name = "beam x beam 1d",
    .domain = ESTIMATOR_MEDIUM,
    .dim = 1.0,
    .points = 0,
    .query = BEAM_QUERY_1D,
    .visit = visit_beam,
};
