/* time_window.h - what part of the light's travel can still land in the film's window.
 *
 * A contribution of light l lands at t = t_emit + (light opl + camera opl) / c (+ delays),
 * spread by the temporal kernel over [t - T, t + T]; the film keeps [t_min, t_max). So a
 * light subpath whose optical path length (metres, from emission; delays included) passes
 *   opl_hi(l) = c (t_max + T - first emission time of l)
 * leaves nothing that can be seen, and neither does a camera subpath past max_l opl_hi(l)
 * (warped time; unwarped the camera's time is left out). Below
 *   opl_lo(l) = c (t_min - T - last emission time of l)
 * nothing lands either, but only where nothing can add time afterwards: unwarped, with no
 * medium delays (they are drawn at the camera vertex) and no continuous light; else
 * opl_lo = -INFINITY. These cuts change no value inside the window, only the work. */
#ifndef PTPB_PHOTONS_TIME_WINDOW_H
#define PTPB_PHOTONS_TIME_WINDOW_H

#include "ptpb.h"

struct ptpb_scene;
struct beam;

#define TIME_WINDOW_LIGHTS 64 /* lights with their own limits; more share the widest */

struct time_window {
    double t_min_ns, t_max_ns;   /* the film's window (-/+INFINITY: none) */
    int lower;                   /* 1: the lower cut applies (see above) */
    int whole_beams;             /* 1: a beam is kept or dropped whole (2D chords with the
                                    uniform footprint) */
    int n_lights;
    double first_ns[TIME_WINDOW_LIGHTS], last_ns[TIME_WINDOW_LIGHTS];
    double T_ns;                 /* the temporal kernel's half-width now */
    double opl_lo[TIME_WINDOW_LIGHTS], opl_hi[TIME_WINDOW_LIGHTS]; /* metres */
    double camera_opl_hi;        /* metres: camera subpaths end there (warped) */
};

/* The window of scene s's film: windowed (else no cut), unwarp, kernel half-width T_ns,
 * whole_beams for kernels whose hits cannot be cut along the beam. */
void time_window_init(struct time_window *w, const struct ptpb_scene *s, int windowed, double t_min_ns,
                      double t_max_ns, int unwarp, double T_ns, int whole_beams);
/* The kernel's half-width changed (progressive T). */
void time_window_set_bandwidth(struct time_window *w, double T_ns);
/* The parameters [*s0, *s1] (metres along it) of a beam of light `light` whose light opl
 * runs opl0 + eta s, s in [0, length] (length 0: a photon point), that lie in [opl_lo,
 * opl_hi]; 0 if none (nothing it carries can land in the window). */
int time_window_part(const struct time_window *w, int light, double opl0, double eta, double length, double *s0,
                     double *s1);
/* beam_span_fn (photons/beam_bvh.h): time_window_part of beam b, or the whole beam where
 * beams are kept whole (whole_beams); 0 if none. */
int time_window_span(void *w, const struct beam *b, double *a, double *e);

#endif
