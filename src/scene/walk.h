/* walk.h - the one random walk of ptpb: the reference path tracer's camera paths
 * (integrators/path_tracer.c), the photon tracer's light paths (photons/photon_tracer.c)
 * and the photon methods' camera paths (integrators/camera_path.c) are all this walk with
 * their own callbacks; each method keeps only its estimator code. The body is one
 * template, walk_impl.h: each method instantiates it with its callbacks named (direct
 * calls the compiler inlines, no function pointers in the hot loop); walk_run is the same
 * walk calling a struct walk_callbacks through its pointers (tests, other callers).
 *
 * The walk owns: the ray/segment loop (intersect, then the medium part of the segment,
 * then the surface), the surface-or-medium decision (free flight through the medium
 * interface, media/medium.h, with the hero-channel spectral MIS of media/spectral.h), phase
 * and BSDF sampling and the throughput update (radiance or, with adjoint, flux: the BSDF
 * weight over radiance_scale), the region (medium, eta) across surfaces, the optical path
 * length (metres: eta times length per segment, plus the medium's sampled re-emission delay
 * at each medium scattering vertex), the bookkeeping of the last sampled direction's pdf
 * (for MIS), Russian roulette (transport.h's russian_roulette after rr_depth events),
 * max_events and the loop guard (WALK_MAX_SEGMENTS).
 *
 * Events: every non-null surface vertex and every medium scattering vertex is one event;
 * a path with max_events events ends at its next event (the callback still sees that
 * vertex: next-event estimation, photons or points there belong to the path).
 *
 * Order of one segment (each numbered step draws its numbers from wk->r in this order):
 *   proceed?  -> intersect -> [medium: medium_segment callback (chooses the mode) ->
 *   (1) free flight -> flight callback -> throughput -> at a collision: (2) delay ->
 *   medium_vertex callback -> events++ -> (3) roulette -> (4) phase sampling]
 *   -> opl += eta t_hit -> surface_vertex callback -> events++ -> (5) BSDF sampling ->
 *   throughput, region -> (6) roulette (non-null surfaces).
 * Non-scattering media are always crossed with their transmittance (WALK_TRANSMIT, no
 * callback). No allocation; the walk is reentrant (all state is in the walk_path and the
 * callbacks' context). */
#ifndef PTPB_SCENE_WALK_H
#define PTPB_SCENE_WALK_H

#include "core/rng.h"
#include "core/spectrum.h"
#include "core/vec.h"
#include "media/medium.h"
#include "media/spectral.h"
#include "scene/transport.h"

struct ptpb_scene;
struct hit;
struct shape;
struct bsdf;

/* Ray segments one walk traces at most (a guard against paths that never end, e.g.
 * between two ideal mirrors with Russian roulette off). */
#define WALK_MAX_SEGMENTS 100000

/* The state of a path in flight; the caller fills o, d, reg and w (its hero channel
 * drawn or not, as it likes) and opl, then walk_path_start sets the rest. */
struct walk_path {
    vec3 o, d;             /* ray origin and unit direction of travel */
    struct region reg;     /* the region o is in */
    struct spectral_throughput w; /* throughput (radiance or flux), spectral MIS */
    double opl;            /* metres from the path's start to o (delays included) */
    int events;            /* scattering events so far */
    int segments;          /* ray segments traced (0 at a caller's first vertex) */
    int last_delta;        /* the last event was the start or specular: no MIS */
    double last_pdf;       /* solid-angle pdf of the direction sampled at that event */
    vec3 last_vertex;      /* its position */
};

/* How the walk crosses a medium segment. */
enum walk_mode {
    WALK_FLIGHT,   /* hero-channel free flight: a scattering vertex or on to the surface */
    WALK_TRANSMIT, /* on to the surface with the segment's transmittance (medium_tr) */
    WALK_PASS,     /* on to the surface with the weight the callback set (g->weight) */
    WALK_END,      /* the path ends here */
};

/* The medium part of a segment, from o along d. */
struct walk_segment {
    const struct medium *m;
    vec3 o, d;
    double t_surface;  /* distance to the surface (INFINITY: none) */
    double t_flight;   /* the free flight is sampled on [0, t_flight): t_surface unless
                          the medium_segment callback shortens it (a time-window cut) */
    rgb weight;        /* WALK_PASS: the segment's weight (set by the callback) */
};

/* A medium scattering vertex at distance t along the segment. */
struct walk_vertex {
    vec3 x;
    double t;
    double opl_arrival; /* metres, at arrival (p->opl adds the sampled delay) */
};

/* A surface vertex: the hit, its shape and BSDF. */
struct walk_surface {
    const struct hit *h;
    const struct shape *sh;
    const struct bsdf *b;
};

/* Per-event callbacks (walk_run's; the methods name the same functions in their
 * instance of walk_impl.h); ctx is the method's. p is the walk's state, which callbacks may
 * read and (where not const) the method may keep fields of its own beside (they are its
 * business; the walk's fields should be changed only as documented). */
struct walk_callbacks {
    /* Before each segment: 0 ends the path (a time limit, out of memory). NULL: go on. */
    int (*proceed)(void *ctx, const struct walk_path *p);
    /* A scattering medium's segment, before its free flight: the method's estimates along
     * it (equiangular sampling, long beams, beam queries); returns the mode. */
    enum walk_mode (*medium_segment)(void *ctx, const struct walk_path *p, struct walk_segment *g);
    /* WALK_FLIGHT's outcome, before the throughput takes it (short beams). NULL: none. */
    void (*flight)(void *ctx, const struct walk_path *p, const struct walk_segment *g,
                   const struct medium_sample_spectral *ms);
    /* A medium scattering vertex: p->w includes the flight, p->opl the delay, p->o and
     * p->d are still the segment's; p->events is the count before this event (if it is
     * max_events the path ends after the callback). NULL: nothing. */
    void (*medium_vertex)(void *ctx, const struct walk_path *p, const struct walk_segment *g,
                          const struct walk_vertex *v);
    /* A surface vertex, p->opl at the hit, p->events before its event: emission seen,
     * next-event estimation, photons; 0 ends the path. */
    int (*surface_vertex)(void *ctx, const struct walk_path *p, const struct walk_surface *sv);
};

/* One walk's settings. */
struct walk {
    const struct ptpb_scene *s;
    const struct walk_callbacks *cb; /* walk_run's (NULL for a walk_impl.h instance) */
    void *ctx;
    rng *r;
    int max_events;  /* the path ends at its (max_events + 1)-th event */
    int rr_depth;    /* Russian roulette after this many events */
    int adjoint;     /* 1: light paths carry flux (BSDF weight / radiance_scale) */
};

/* Sets events, segments and the MIS bookkeeping of a new path (the start counts as a
 * delta vertex at p->o). */
void walk_path_start(struct walk_path *p);
/* Runs the walk from p until it ends, calling wk->cb; with start (not NULL) the path begins with the
 * surface vertex start (p->d arriving at it, p->opl at it; no segment traced before).
 * Thread safe for distinct p and r (the scene is read only). */
void walk_run(const struct walk *wk, struct walk_path *p, const struct hit *start);

#endif
