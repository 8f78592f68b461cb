/* photon_tracer.h - light random walks that leave photon beams, with their start times
 * (Marco et al. 2019, Sec. 4, Eq. 11-13).
 *
 * Each iteration traces M light paths; besides beams they may leave photons on diffuse
 * surfaces (surface_photons.h). Path j of iteration i draws its random numbers
 * from its own stream (a photon seed derived from the render seed, i, j), and paths are
 * traced in fixed chunks whose beams are concatenated in path order, so the beams of an
 * iteration do not depend on the thread count. The beams live in arenas reset (not
 * freed) each iteration. */
#ifndef PTPB_PHOTONS_PHOTON_TRACER_H
#define PTPB_PHOTONS_PHOTON_TRACER_H

#include <stddef.h>
#include <stdint.h>

#include "photons/beam.h"
#include "photons/surface_photons.h"
#include "photons/time_window.h"
#include "ptpb.h"

struct ptpb_scene;

struct photon_settings {
    int paths;          /* light paths per iteration (M) */
    int max_bounces;    /* scattering events per full path, as the path tracer counts them */
    int rr_depth;       /* Russian roulette after this many events */
    int long_beams;     /* 1: beams run to the next surface; 0: to the next scattering vertex */
    int surface_photons; /* 1: also leave photons on diffuse surfaces (after >= 1 event) */
    uint64_t seed;      /* render seed */
    double t_max_ns;    /* latest time (ns) at which a contribution can still be seen: the
                           end of the film window plus the temporal kernel's reach
                           (INFINITY when not windowed); light paths end there */
    int points;         /* 1: leave photon points at medium scattering vertices instead of
                           beams (zero-length beams, see photon_tracer.c) */
};

struct photon_tracer {
    struct photon_settings set;
    struct beam_arena beams;    /* this iteration's beams, in path order */
    struct photon_arena photons; /* this iteration's surface photons, in path order */
    struct beam_arena *chunks;  /* per-chunk scratch, freed once merged into beams */
    struct photon_arena *photon_chunks;
    int n_chunks;
    double *t_limit_ns;         /* per light: latest emission-relative time that can be seen */
    int n_lights;
    const struct time_window *window; /* NULL (init): every beam is stored; else only the
                                       beams and photon points with a part that can land
                                       in the window (time_window_part). Borrowed, set by
                                       the caller, read during tracing. */
    int no_beams;               /* 0 (init); 1: light paths store no beams or photon points,
                                   only surface photons (a camera that gathers none: the
                                   nlos camera, whose path is its wall point) */
};

/* Borrowed scene; PTPB_ERR_MEMORY on failure (nothing to fini then). */
ptpb_status photon_tracer_init(struct photon_tracer *pt, const struct ptpb_scene *s,
                               const struct photon_settings *set);
void photon_tracer_fini(struct photon_tracer *pt);
/* Reset the arenas and trace iteration `iteration` (0-based) with `threads` threads;
 * pt->beams and pt->photons then hold its beams and surface photons. Thread safe against nothing else on pt. */
ptpb_status photon_tracer_run(struct photon_tracer *pt, const struct ptpb_scene *s, int iteration, int threads);
/* Light paths j0 .. j1 - 1 of stream `stream` of iteration `iteration`, traced on the
 * calling thread and appended (not reset) to beams and photons: path j draws from
 * rng_make(photon seed of (render seed, stream), iteration, j), so a stream's paths do
 * not depend on how the caller chunks or schedules them. Fluxes are divided by
 * pt->set.paths as in photon_tracer_run. s may differ from the scene of
 * photon_tracer_init in its lights only (the nlos confocal scan: the scan point's own
 * laser spot, same light count). Reads pt only: thread safe across calls with distinct
 * arenas. PTPB_ERR_MEMORY if an arena cannot grow, with no message (error_set's message is
 * per thread and this may run on a worker: the caller sets it). */
ptpb_status photon_tracer_trace_paths(const struct photon_tracer *pt, const struct ptpb_scene *s, int iteration,
                                      uint64_t stream, int j0, int j1, struct beam_arena *beams,
                                      struct photon_arena *photons);
/* Bytes held by all arenas (capacity). */
size_t photon_tracer_bytes(const struct photon_tracer *pt);

#endif
