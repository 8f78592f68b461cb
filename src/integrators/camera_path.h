/* camera_path.h - the camera paths shared by the photon-based methods (photon_beams.c):
 * same pixel sampling and (seed, pixel, sample) streams as the path tracer; they follow
 * specular chains and end at the first diffuse surface. Along every medium segment the
 * medium kernel (kernels/kernel.h) gathers the iteration's beams, and at the diffuse end
 * vertex next-event estimation (nee.h) adds direct light and the surface kernel gathers
 * its surface photons (light after at least one specular or medium event); the kernels
 * deposit through camera_path_deposit_kernel, NEE as a pulse at its exact time. With
 * final gathering the path takes one diffuse bounce from its first diffuse vertex (NEE
 * and caustic photons there) and ends at the next one. Depends on the kernel interface
 * only, never on a kernel. */
#ifndef PTPB_INTEGRATORS_CAMERA_PATH_H
#define PTPB_INTEGRATORS_CAMERA_PATH_H

#include "core/rng.h"
#include "core/spectrum.h"
#include "core/units.h"
#include "core/vec.h"
#include "film/temporal.h"
#include "media/medium.h"
#include "scene/scene.h"

struct beam_bvh;
struct photon_grid;
struct bsdf;
struct estimator_kernel;
struct render_context;

/* One iteration's camera paths: the scene, film, gathered data and kernel settings
 * (borrowed), plus the pixel and stream of the sample being traced. */
struct cam {
    const struct ptpb_scene *s;
    struct ptpb_film *film;
    const struct beam_bvh *bvh;
    const struct photon_grid *grid; /* surface photons (NULL: none) */
    double R;        /* kernel radius, metres */
    double R_s;      /* surface photon radius, metres */
    int surface_smooth; /* 2D Epanechnikov surface kernel (else box) */
    double T;        /* temporal kernel half-width, ns (0: histogram) */
    enum temporal_kernel tkernel;
    const struct estimator_kernel *kernel;  /* the medium kernel */
    const struct estimator_kernel *surface; /* the surface photon kernel */
    int footprint_exact, long_beams, unwarp, max_bounces, rr_depth;
    double camera_opl_max; /* metres: past this camera optical path nothing can land in
                              the film's window (photons/time_window.h; INFINITY: no cut) */
    int short_rays;  /* medium segments end at a sampled free flight (short camera rays) */
    int px, py;
    rng *r;
    int nee; /* direct light at the diffuse end vertex by next-event estimation (nee.h) */
    int final_gathering; /* one diffuse bounce from the first diffuse vertex before the lookups */
};

/* One medium segment of a camera path, for the medium kernels' visitors. */
struct segment {
    const struct cam *c;
    const struct medium *m;
    vec3 w;          /* ray direction, away from the camera */
    rgb beta;        /* camera throughput at the segment start */
    double opl;      /* camera -> segment start, metres */
    double eta;
    int short_ray;   /* the segment ends at a sampled free flight */
    vec3 o;          /* segment start */
    double opl_first; /* camera -> its first non-specular vertex (a final-gathering bounce
                         before the segment), metres; -1 if the segment comes before it */
};

/* The camera side's transmittance to distance s along the segment, as the kernels weight
 * it: Tr(s) on a long camera ray; Tr(s) / P(flight > s) = Tr(s) / avg(Tr(s)) on a short
 * one (the flight is drawn from the channels' mixture), so that the estimate stays
 * unbiased (Jarosz et al. 2011, short and long beams). */
static inline rgb camera_path_segment_tr(const struct segment *g, double s)
{
    if (!g->short_ray && medium_closed_form(g->m)) /* medium_tr's closed form, no ray built */
        return medium_transmittance(g->m, s);
    struct medium_ray ray = {g->o, g->w, s};
    return g->short_ray ? medium_tr_over_mixture(g->m, &ray) : medium_tr(g->m, &ray, g->c->r);
}

/* One diffuse camera vertex, for the surface kernels' visitors. */
struct gather {
    const struct cam *c;
    const struct bsdf *b;
    vec3 n, wo;
    rgb beta;
    double opl;
    double opl_first; /* as in struct segment: -1 if this is the first non-specular vertex */
    int caustic_only; /* the final-gathering vertex: only photons of purely specular paths */
};

/* The camera part of a contribution's optical path (metres): at distance s along the
 * segment, or at the gather vertex. With unwarp only what lies past the camera path's
 * first non-specular vertex (0 before it), as the path tracer unwarps. */
static inline double camera_path_segment_opl(const struct segment *g, double s)
{
    double opl = g->opl + g->eta * s;
    if (!g->c->unwarp)
        return opl;
    return g->opl_first >= 0 ? opl - g->opl_first : 0.0;
}
double camera_path_gather_opl(const struct gather *g);

/* A contribution v of light `light` arriving at optical path length opl (metres) after
 * emission: a pulse into its time bin (skipped if black or not finite). */
void camera_path_deposit(const struct cam *c, double opl, rgb v, int light);
/* A density-estimate contribution: a pulse (histogram) or, with c->T > 0, spread by the
 * temporal kernel of half-width T (two numbers from c->r, for a Gaussian profile and a
 * kernel other than the box). Inline: the medium kernels call it per beam found. */
static inline void camera_path_deposit_kernel(const struct cam *c, double opl, rgb v, int light)
{
    if (c->T > 0 && rgb_is_finite(v) && !rgb_is_black(v)) {
        const struct emission_profile *p = &c->s->lights[light].profile;
        double u1 = 0.5, u2 = 0.5;
        if (c->tkernel != TEMPORAL_BOX && p->type == PROFILE_GAUSSIAN) {
            u1 = rng_uniform(c->r);
            u2 = rng_uniform(c->r);
        }
        film_deposit_kernel(c->film, c->px, c->py, units_opl_to_ns(opl), v, p, c->tkernel, c->T, u1, u2);
        return;
    }
    camera_path_deposit(c, opl, v, light);
}

/* One camera sample of pixel (c->px, c->py), offset (u, v) in the pixel, drawing from
 * c->r, against c's beams and photons (what camera_path_pass does per sample; the nlos
 * confocal driver, integrators/confocal_photons.c, calls it per scan point). */
void camera_path_trace(const struct cam *c, double u, double v);

/* Camera samples k0 .. k1 of every pixel against base's beams and photons (render_samples;
 * base is copied per sample). Returns 1 if stopped. */
int camera_path_pass(const struct cam *base, const struct render_context *ctx, int k0, int k1);

#endif
