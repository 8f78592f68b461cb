/* beam_beam_2d.c - the beam x beam 2D kernel (Jarosz et al. 2011, Eq. 10; transient:
 * Marco et al. 2019, Eq. 15-16): integrates along the camera ray's chord through each
 * beam's cylinder of radius R, K2 = 1/(pi R^2), with the chord's time footprint either
 * exact ("exponential") or uniform over the chord (Eq. 16). Blur dimension 2:
 * beta_R = (1 - beta_t) / 2. */
#include <math.h>

#include "core/rng.h"
#include "core/units.h"
#include "film/film.h"
#include "integrators/camera_path.h"
#include "integrators/kernels/kernel.h"
#include "media/medium.h"
#include "photons/beam.h"
#include "photons/chord.h"
#include "scene/scene.h"

/* Beam x beam 2D (Eq. 10, 15-16). Along the chord [a, a + len] of the ray through the
 * beam's cylinder, s_b(a + x) = s_b(a) + x cos, so Tr_b Tr = exp(-sigma_t (s_b(a) + a))
 * exp(-sigma_t (1 + cos) x), and K2 = 1/(pi R^2). The time is linear in x along the chord.
 * - uniform footprint (the paper, Eq. 16): the chord's integral in closed form, its time
 *   spread uniformly over the chord's range (short beams divide by the probability of
 *   reaching s_b at the chord's middle: exact for grey media);
 * - exponential footprint (exact): one point x of the chord, drawn with the density of
 *   the channel-averaged decay exp(-sigma_avg (1 + cos) x), carries the chord's integral
 *   estimate f(x) / pdf(x) per channel (for grey media exactly the integral) at its own
 *   time, so the deposit's time follows the true footprint; short beams divide by the
 *   probability of reaching s_b(x) there (exact for chromatic media too).
 * With a temporal kernel (time_bandwidth T > 0) the footprint's time (drawn uniformly in
 * the uniform case) is then spread by K_T.
 * Grid media, and any medium without closed forms (medium_closed_form; heterogeneous
 * photon beams, Jarosz et al. 2011, Sec. 5): the chord's integral of sigma_s(x) Tr_b Tr
 * K2 has no closed form; one point x drawn uniformly on
 * the chord carries f(x) len, with sigma_s at x and Tr_b, Tr by the medium interface
 * (ratio tracking; short beams in grey extinction: 1 / dpdf; short camera rays: 1), at
 * its own time: the exact footprint, whichever footprint is set. */
static void visit_beam2d_tracked(const struct segment *g, const struct beam_hit *h)
{
    const struct cam *c = g->c;
    const struct medium *m = g->m;
    const struct beam *b = h->b;
    double cs = v3_dot(g->w, b->d), len = h->s_hi - h->s_lo;
    double s_r = h->s_lo + len * rng_uniform(c->r), s_b = h->s_b + (s_r - h->s_r) * cs;
    double delay = m->delay.type != DELAY_NONE ? medium_sample_delay_ns(m, c->r) : 0.0;
    rgb sigma_s = medium_sigma_s_along(m, g->o, g->w, s_r);
    if (rgb_is_black(sigma_s) || !(s_b >= 0))
        return;
    rgb tr_b;
    if (!c->long_beams) {
        /* grey extinction (photon_beams.c checks): Tr_b / avg(dpdf Tr_b) = 1 / avg(dpdf) */
        double reach = rgb_avg(b->dpdf);
        if (!(reach > 0))
            return;
        tr_b = rgb_gray(1.0 / reach);
    } else {
        struct medium_ray along = {b->o, b->d, s_b};
        tr_b = medium_tr(m, &along, c->r);
    }
    double ph = phase_eval(&m->phase, -cs);
    rgb v = rgb_mul(rgb_mul(g->beta, b->phi), rgb_mul(sigma_s, rgb_mul(tr_b, camera_path_segment_tr(g, s_r))));
    v = rgb_scale(v, ph * len / (PTPB_PI * c->R * c->R));
    double opl = b->opl0 + b->eta * s_b;
    if (!c->unwarp)
        opl += g->opl + g->eta * s_r;
    camera_path_deposit_kernel(c, opl + units_ns_to_opl(delay), v, b->light);
}

static void visit_beam2d(void *ctx, const struct beam_hit *h)
{
    const struct segment *g = ctx;
    const struct cam *c = g->c;
    const struct medium *m = g->m;
    const struct beam *b = h->b;
    if (!medium_closed_form(m)) {
        visit_beam2d_tracked(g, h);
        return;
    }
    double cs = v3_dot(g->w, b->d), a = h->s_lo, len = h->s_hi - h->s_lo;
    double sb_a = h->s_b + (a - h->s_r) * cs, sb_b = h->s_b + (h->s_hi - h->s_r) * cs;
    double opl_a = b->opl0 + b->eta * sb_a, opl_b = b->opl0 + b->eta * sb_b;
    opl_a += camera_path_segment_opl(g, a);
    opl_b += camera_path_segment_opl(g, h->s_hi);
    double delay = m->delay.type != DELAY_NONE ? medium_sample_delay_ns(m, c->r) : 0.0;
    double ph = phase_eval(&m->phase, -cs);
    rgb base = rgb_scale(rgb_mul(rgb_mul(g->beta, b->phi), m->sigma_s), ph / (PTPB_PI * c->R * c->R));
    const struct emission_profile *prof = &c->s->lights[b->light].profile;
    if (c->footprint_exact) {
        double pdf, x = chord_sample(m->sigma_t, cs, len, rng_uniform(c->r), &pdf);
        rgb tr = medium_transmittance(m, sb_a + a + (1.0 + cs) * x);
        double p_reach = beam_reach(b, medium_transmittance(m, sb_a + x * cs), c->long_beams);
        if (!(p_reach > 0))
            return;
        tr = rgb_scale(tr, 1.0 / p_reach);
        if (g->short_ray) /* the camera side's P(flight > s_r) at the sampled point */
            tr = rgb_scale(tr, 1.0 / rgb_avg(medium_transmittance(m, a + x)));
        rgb v = rgb_mul(base, rgb_scale(tr, 1.0 / pdf));
        double opl = opl_a + (opl_b - opl_a) * (len > 0 ? x / len : 0.5);
        camera_path_deposit_kernel(c, opl + units_ns_to_opl(delay), v, b->light);
        return;
    }
    rgb integral = chord_integral(m->sigma_t, cs, sb_a, a, len);
    double p_reach = beam_reach(b, medium_transmittance(m, 0.5 * (sb_a + sb_b)), c->long_beams);
    if (!(p_reach > 0))
        return;
    integral = rgb_scale(integral, 1.0 / p_reach);
    rgb v = rgb_mul(base, integral);
    if (!rgb_is_finite(v) || rgb_is_black(v))
        return;
    if (c->T > 0) {
        double opl = opl_a + (opl_b - opl_a) * rng_uniform(c->r);
        camera_path_deposit_kernel(c, opl + units_ns_to_opl(delay), v, b->light);
        return;
    }
    double t0 = units_opl_to_ns(fmin(opl_a, opl_b)) + delay, t1 = units_opl_to_ns(fmax(opl_a, opl_b)) + delay;
    film_deposit_box(c->film, c->px, c->py, t0, t1, v, prof);
}

const struct estimator_kernel estimator_beam_beam_2d = {
    .key = "2d",
    .name = "beam x beam 2d",
    .domain = ESTIMATOR_MEDIUM,
    .dim = 2.0,
    .points = 0,
    .query = BEAM_QUERY_CHORD,
    .visit = visit_beam2d,
};
