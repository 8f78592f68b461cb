/* confocal_photons.c - the photon methods' confocal nlos scan (confocal_photons.h).
 *
 * In a confocal scan the laser is at each scan point (camera/nlos.h), so the light paths
 * of one scan point are of no use to another: scan point k's sensor point gathers only
 * the photons of k's own spot. The nlos camera's path is its sensor point alone
 * (camera_path.c: NEE to the spot and the surface photons within R_s there; the legs to
 * the devices are idealised, so no camera segment crosses the fog and no beam is ever
 * gathered). Hence, per iteration i, for each scan point k (pixel (x, y), k = y Sx + x),
 * on one thread:
 *   1. trace the M = photons_per_iteration light paths of stream k (the photon seed of
 *      (render seed, k), iteration i, path j) from k's spot: the scene with k's laser as
 *      its only light (photon_tracer_trace_paths). They run in chunks of CHUNK_PATHS; of
 *      each chunk only the surface photons within R_s of the sensor point x_k are kept
 *      (the rest, and every beam, could only be gathered by other scan points);
 *   2. build the photon grid over the kept photons and render pixel k's camera samples
 *      [i spp, (i + 1) spp) against it (camera_path_trace, streams (film seed, k, sample)
 *      as render_samples draws them), so the film counts them as any sample.
 * The estimate per scan point is the single scan's with the spot at x_k: the same
 * kernels, radius schedule and time cuts. The scan points are dealt out to the threads
 * one at a time (dynamic); each one's film pixel is written by its thread alone, and it
 * sees its photons in path order, so the film does not depend on the thread count.
 * Memory per thread: one chunk's beams and photons plus the photons kept for one scan
 * point (about M times the chance that a path returns within R_s of its spot, a few per
 * thousand in nlos_fog), whatever the scan size: nothing of the order of Sx Sy M is
 * held. The cost is Sx Sy M light paths per iteration. */
#include "integrators/confocal_photons.h"

#include <stdlib.h>

#include "camera/nlos.h"
#include "core/status.h"
#include "film/film.h"
#include "integrators/camera_path.h"
#include "integrators/integrator.h"
#include "lights/light.h"
#include "photons/beam.h"
#include "photons/photon_tracer.h"
#include "photons/surface_photons.h"
#include "scene/scene.h"

#define CHUNK_PATHS 1024

struct confocal_scratch {
    struct beam_arena beams;     /* a chunk's beams, dropped */
    struct photon_arena chunk;   /* a chunk's surface photons */
    struct photon_arena kept;    /* the scan point's photons within R_s of it */
    struct photon_grid grid;
    double kept_total;           /* photons kept over the render, for meta.json */
};

ptpb_status confocal_photons_init(struct confocal_photons *cp, struct photon_tracer *pt, const struct ptpb_scene *s,
                                  const struct render_context *ctx)
{
    const struct nlos_camera *n = s->camera.nlos;
    cp->pt = pt;
    cp->ctx = ctx;
    cp->threads = ctx->threads > 0 ? ctx->threads : 1;
    cp->scratch = calloc((size_t)cp->threads, sizeof *cp->scratch);
    if (!cp->scratch)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory (confocal photon scan)", s->path);
    for (int i = 0; i < cp->threads; i++) {
        beam_arena_init(&cp->scratch[i].beams);
        photon_arena_init(&cp->scratch[i].chunk);
        photon_arena_init(&cp->scratch[i].kept);
        photon_grid_init(&cp->scratch[i].grid);
    }
    /* the laser is light 0 of every scan point's scene: its paths may run until the
     * latest limit over the spots (a spot's pulse starts at its first leg's time) */
    size_t count = (size_t)n->res[0] * n->res[1];
    double limit = -INFINITY;
    for (size_t k = 0; k < count; k++) {
        double l = pt->set.t_max_ns - profile_first_ns(&n->spots[k].profile);
        limit = l > limit ? l : limit;
    }
    pt->t_limit_ns[0] = limit;
    return PTPB_OK;
}

void confocal_photons_fini(struct confocal_photons *cp)
{
    for (int i = 0; cp->scratch && i < cp->threads; i++) {
        beam_arena_fini(&cp->scratch[i].beams);
        photon_arena_fini(&cp->scratch[i].chunk);
        photon_arena_fini(&cp->scratch[i].kept);
        photon_grid_fini(&cp->scratch[i].grid);
    }
    free(cp->scratch);
    cp->scratch = NULL;
}

/* Step 1 for scan point k: its photons within R_s of x into sc->kept. */
static ptpb_status trace_point(const struct confocal_photons *cp, const struct ptpb_scene *own, int iteration,
                               size_t k, double R_s, struct confocal_scratch *sc)
{
    vec3 x = own->camera.nlos->points[k];
    double r2 = R_s * R_s;
    int paths = cp->pt->set.paths;
    photon_arena_reset(&sc->kept);
    for (int j0 = 0; j0 < paths; j0 += CHUNK_PATHS) {
        int j1 = paths - j0 > CHUNK_PATHS ? j0 + CHUNK_PATHS : paths;
        beam_arena_reset(&sc->beams);
        photon_arena_reset(&sc->chunk);
        ptpb_status st = photon_tracer_trace_paths(cp->pt, own, iteration, (uint64_t)k, j0, j1, &sc->beams, &sc->chunk);
        if (st != PTPB_OK)
            return st;
        for (size_t i = 0; i < sc->chunk.n; i++) {
            const struct photon *p = &sc->chunk.photons[i];
            if (v3_length2(v3_sub(p->p, x)) > r2)
                continue;
            struct photon *q = photon_arena_push(&sc->kept);
            if (!q)
                return PTPB_ERR_MEMORY;
            *q = *p;
        }
    }
    sc->kept_total += (double)sc->kept.n;
    return PTPB_OK;
}

/* One camera sample of the scan point (render_sample_fn; user: scan_point's own, writable
 * struct cam, which takes the sample's stream). */
static void point_sample(const void *user, int px, int py, rng *r, double u, double v)
{
    (void)px, (void)py;
    struct cam *c = (struct cam *)user;
    c->r = r;
    camera_path_trace(c, u, v);
}

/* Steps 1 and 2 for scan point k. */
static ptpb_status scan_point(const struct confocal_photons *cp, const struct cam *base, int iteration, int spp,
                              size_t k, struct confocal_scratch *sc)
{
    const struct nlos_camera *n = base->s->camera.nlos;
    struct ptpb_scene own = *base->s; /* k's laser spot is the only light */
    own.lights = &n->spots[k];
    struct cam c = *base;
    c.s = &own;
    c.px = (int)(k % (size_t)n->res[0]);
    c.py = (int)(k / (size_t)n->res[0]);
    if (base->grid) {
        ptpb_status st = trace_point(cp, &own, iteration, k, base->R_s, sc);
        if (st == PTPB_OK)
            st = photon_grid_build(&sc->grid, sc->kept.photons, sc->kept.n, base->R_s);
        if (st != PTPB_OK)
            return st;
        c.grid = &sc->grid;
    }
    render_pixel_samples(base->film, c.px, c.py, iteration * spp, (iteration + 1) * spp, point_sample, &c);
    return PTPB_OK;
}

double confocal_photons_kept(const struct confocal_photons *cp)
{
    double n = 0;
    for (int i = 0; cp->scratch && i < cp->threads; i++)
        n += cp->scratch[i].kept_total;
    return n;
}

struct point_loop {
    struct confocal_photons *cp;
    const struct cam *base;
    int iteration, spp;
    int oom; /* a scan point ran out of memory */
};

static int point_item(void *user, int k, int thread)
{
    struct point_loop *l = user;
    if (scan_point(l->cp, l->base, l->iteration, l->spp, (size_t)k, &l->cp->scratch[thread]) == PTPB_OK)
        return 0;
    /* the message is set by the caller, on this thread; a worker's would stay pending */
    if (thread != 0)
        ptpb_error_clear();
#pragma omp atomic write
    l->oom = 1;
    return 1;
}

int confocal_photons_pass(struct confocal_photons *cp, const struct cam *base, int iteration, int spp,
                          ptpb_status *st)
{
    const struct nlos_camera *n = base->s->camera.nlos;
    struct point_loop l = {cp, base, iteration, spp, 0};
    int stop = render_items(cp->ctx, cp->threads, n->res[0] * n->res[1], point_item, &l);
    if (l.oom) {
        *st = error_set(PTPB_ERR_MEMORY, "%s: out of memory storing the photons of a confocal scan point "
                        "(iteration %d)", base->s->path, iteration);
        return 1;
    }
    return stop;
}
