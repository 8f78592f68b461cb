/* confocal_photons.h - the photon methods' confocal nlos scan (camera/nlos.h): the laser
 * is at each scan point, so each scan point has light paths of its own, traced from its
 * own spot and gathered only by its own sensor point (see confocal_photons.c). Used by
 * photon_beams.c's driver in place of its per-iteration photon pass, BVH and camera pass. */
#ifndef PTPB_INTEGRATORS_CONFOCAL_PHOTONS_H
#define PTPB_INTEGRATORS_CONFOCAL_PHOTONS_H

#include "ptpb.h"

struct photon_tracer;
struct ptpb_scene;
struct render_context;
struct cam;
struct confocal_scratch;

struct confocal_photons {
    const struct photon_tracer *pt;   /* borrowed: settings, seed, time limit */
    const struct render_context *ctx; /* borrowed */
    struct confocal_scratch *scratch; /* one per thread, reused across iterations */
    int threads;
};

/* For scene s (an nlos camera with a confocal scan) and photon tracer pt (initialised
 * for s: photons_per_iteration paths per scan point). Sets pt's time limit to the latest
 * one over the scan points' spots (their pulses start at different times with
 * first_and_last_legs). PTPB_ERR_MEMORY on failure (nothing to fini then). */
ptpb_status confocal_photons_init(struct confocal_photons *cp, struct photon_tracer *pt, const struct ptpb_scene *s,
                                  const struct render_context *ctx);
void confocal_photons_fini(struct confocal_photons *cp);
/* Iteration `iteration` of every scan point: its light paths of stream (seed, iteration,
 * point) and its camera samples [iteration spp, (iteration + 1) spp) against them, base
 * giving the film, radii and kernels (base->grid NULL: no surface photons, NEE only).
 * Returns 1 if stopped (render_should_stop) before every point was done; *st gets
 * PTPB_ERR_MEMORY (with its message) if an arena could not grow. */
int confocal_photons_pass(struct confocal_photons *cp, const struct cam *base, int iteration, int spp,
                          ptpb_status *st);
/* The photons kept (within R_s of their scan point) so far, over all points. */
double confocal_photons_kept(const struct confocal_photons *cp);

#endif
