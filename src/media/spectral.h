/* spectral.h - the throughput of a path whose free flights all follow one "hero" colour
 * channel, chosen once per path (spectral MIS over whole paths: the balance heuristic
 * over the three channels' free-flight samplers).
 *
 * thr holds the product of the path's values over the pdfs that do not depend on the
 * channel (BSDF, phase, light picking, Russian roulette); dpdf the product of each
 * channel's free-flight pdfs; the path's weight is beta = thr / avg(dpdf). Both are
 * renormalised by max(dpdf) after each flight so long paths stay in range. Used by the
 * path tracer (camera paths) and the photon tracer (light paths; a short beam keeps thr
 * and dpdf and finishes its last flight at query time, beam_reach in photons/beam.h). */
#ifndef PTPB_MEDIA_SPECTRAL_H
#define PTPB_MEDIA_SPECTRAL_H

#include "core/spectrum.h"

struct spectral_throughput {
    rgb thr;   /* values over the channel-independent pdfs, / max(dpdf) */
    rgb dpdf;  /* per channel: product of the free-flight pdfs, max 1 */
    rgb beta;  /* thr / avg(dpdf): the path's weight */
    int hero;  /* the channel that drives free flight (0..2) */
};

/* A new path; u in [0, 1) picks the hero channel uniformly. */
static inline void spectral_init(struct spectral_throughput *s, double u)
{
    s->thr = s->dpdf = s->beta = rgb_gray(1.0);
    s->hero = (int)(u * 3.0);
    if (s->hero > 2)
        s->hero = 2;
}

/* Multiply by w, a value over a channel-independent pdf. */
static inline void spectral_scale(struct spectral_throughput *s, rgb w)
{
    s->thr = rgb_mul(s->thr, w);
    s->beta = rgb_mul(s->beta, w);
}

/* A free-flight outcome: value f and the pdf each channel would have given it. */
static inline void spectral_flight(struct spectral_throughput *s, rgb f, rgb pdf)
{
    s->thr = rgb_mul(s->thr, f);
    s->dpdf = rgb_mul(s->dpdf, pdf);
    double norm = rgb_max(s->dpdf);
    if (!(norm > 0)) {
        s->beta = s->thr = rgb_gray(0);
        return;
    }
    s->dpdf = rgb_scale(s->dpdf, 1.0 / norm);
    s->thr = rgb_scale(s->thr, 1.0 / norm);
    s->beta = rgb_scale(s->thr, 1.0 / rgb_avg(s->dpdf));
}

#endif
