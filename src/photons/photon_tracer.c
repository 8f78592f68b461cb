/* photon_tracer.c - light random walks that leave photon beams (see photon_tracer.h).
 *
 * Emission (Eq. 11): a light is picked by power (pmf), then point lights emit uniformly
 * over the sphere, spots uniformly over the cone of cos_end (weighted by the falloff),
 * area lights from a uniform point by area in a cosine-weighted direction of the front
 * side, laser spots (the nlos camera's) from the spot in a cosine-weighted direction around
 * the wall's normal. Flux = emitted radiance or intensity / (pdfs * pmf * M): exactly power / (pmf M)
 * for point and area lights.
 * Walk (Eq. 12, scene/walk.c with this file's callbacks storing beams, points and
 * photons): free flight in media driven by one hero channel per path with spectral
 * MIS over the whole path (media/spectral.h, as the path tracer), exact phase
 * sampling, BSDF sampling with the adjoint weight (bsdf weight / radiance_scale: photons
 * carry flux, not radiance), null boundaries switch regions, Russian roulette after
 * rr_depth events on the throughput. Every segment through a scattering medium becomes a
 * beam; beams are kept only while a camera scattering event still fits in max_bounces
 * (events <= max_bounces - 1), counting events as the path tracer does.
 * Time (Eq. 13): each vertex carries the optical path length from emission (eta * length
 * of every segment, plus sampled scattering delays in metres).
 * Photon points (set.points, volumetric photon mapping, Jensen and Christensen 1998): no
 * beams; each medium scattering vertex with events <= max_bounces - 1 becomes a
 * zero-length beam at the vertex: flux after the free-flight weight (so the points'
 * density is sigma_s times the fluence, as the beams' is), direction of travel into the
 * vertex, optical path length to the vertex plus the sampled scattering delay.
 * Surface photons: where a walk reaches a non-specular surface with
 * 1 <= events <= max_bounces - 1, it leaves a photon (before the bounce), for the surface
 * estimate; with no event yet (straight from the light through null boundaries and
 * unscattering media) it leaves none: the camera paths take that direct light by
 * next-event estimation (integrators/nee.c), so it is not counted twice. A photon whose
 * events were all specular is marked (photon.specular): with final gathering the camera's
 * first diffuse vertex takes only those (caustics).
 * Unbounded media: a segment that meets no surface is cut by beam_cut_distance (nothing
 * later than the film window, or below 1e-4 transmittance, can be seen). */
#include "photons/photon_tracer.h"

#include <math.h>
#include <omp.h>
#include <stdlib.h>

#include "core/rng.h"
#include "core/sampling.h"
#include "core/status.h"
#include "core/units.h"
#include "scene/transport.h"
#include "lights/light.h"
#include "media/spectral.h"
#include "scene/scene.h"
#include "scene/walk.h"

#define CHUNK_PATHS 512

/* A photon in flight: the walk's state (scene/walk.h) and the tracer's. */
struct light_path {
    struct walk_path p; /* its throughput is the flux's, relative to phi0 */
    struct tracer *t;
    rgb phi0;           /* flux at emission */
    double opl_limit;   /* metres: past this nothing the path leaves can be seen */
    int diffuse;        /* a diffuse or medium event happened (else a caustic path) */
    int light;
};

struct tracer {
    const struct photon_tracer *pt;
    const struct ptpb_scene *s;
    rng *r;
    struct beam_arena *out;
    struct photon_arena *photons_out;
    int oom;
    int last_event; /* beams need events <= last_event */
};

ptpb_status photon_tracer_init(struct photon_tracer *pt, const struct ptpb_scene *s,
                               const struct photon_settings *set)
{
    pt->set = *set;
    beam_arena_init(&pt->beams);
    photon_arena_init(&pt->photons);
    pt->n_chunks = (int)(((long long)set->paths + CHUNK_PATHS - 1) / CHUNK_PATHS); /* no int overflow */
    pt->n_lights = s->n_lights;
    pt->window = NULL;
    pt->no_beams = 0;
    size_t nc = pt->n_chunks > 0 ? (size_t)pt->n_chunks : 1;
    pt->chunks = calloc(nc, sizeof *pt->chunks);
    pt->photon_chunks = calloc(nc, sizeof *pt->photon_chunks);
    pt->t_limit_ns = calloc(s->n_lights > 0 ? (size_t)s->n_lights : 1, sizeof *pt->t_limit_ns);
    if (!pt->chunks || !pt->photon_chunks || !pt->t_limit_ns) {
        free(pt->chunks);
        free(pt->photon_chunks);
        free(pt->t_limit_ns);
        return error_set(PTPB_ERR_MEMORY, "out of memory setting up the photon tracer");
    }
    for (int i = 0; i < pt->n_chunks; i++) {
        beam_arena_init(&pt->chunks[i]);
        photon_arena_init(&pt->photon_chunks[i]);
    }
    for (int i = 0; i < s->n_lights; i++)
        pt->t_limit_ns[i] = set->t_max_ns - profile_first_ns(&s->lights[i].profile);
    return PTPB_OK;
}

void photon_tracer_fini(struct photon_tracer *pt)
{
    beam_arena_fini(&pt->beams);
    photon_arena_fini(&pt->photons);
    for (int i = 0; i < pt->n_chunks; i++) {
        beam_arena_fini(&pt->chunks[i]);
        photon_arena_fini(&pt->photon_chunks[i]);
    }
    free(pt->chunks);
    free(pt->photon_chunks);
    free(pt->t_limit_ns);
    pt->chunks = NULL;
    pt->photon_chunks = NULL;
    pt->t_limit_ns = NULL;
    pt->n_chunks = 0;
}

size_t photon_tracer_bytes(const struct photon_tracer *pt)
{
    size_t b = beam_arena_bytes(&pt->beams) + photon_arena_bytes(&pt->photons);
    for (int i = 0; i < pt->n_chunks; i++)
        b += beam_arena_bytes(&pt->chunks[i]) + photon_arena_bytes(&pt->photon_chunks[i]);
    return b;
}

/* ---------------------------------------------------------------- emission */

static int emit(struct tracer *t, struct light_path *lp)
{
    const struct ptpb_scene *s = t->s;
    struct walk_path *w = &lp->p;
    double pmf;
    int li = scene_pick_light(s, rng_uniform(t->r), &pmf);
    double u1 = rng_uniform(t->r), u2 = rng_uniform(t->r), u3 = rng_uniform(t->r);
    double u4 = rng_uniform(t->r), u5 = rng_uniform(t->r);
    if (li < 0 || !(pmf > 0))
        return 0;
    const struct light *l = &s->lights[li];
    double scale = 1.0 / (pmf * t->pt->set.paths);
    switch (l->type) {
    case LIGHT_POINT:
        w->o = l->position;
        w->d = sample_uniform_sphere(u1, u2);
        lp->phi0 = rgb_scale(l->intensity, 4.0 * PTPB_PI * scale);
        break;
    case LIGHT_SPOT: {
        double one_minus = 1.0 - l->cos_end;
        if (!(one_minus > 0))
            return 0;
        frame f = frame_from_normal(l->axis);
        w->o = l->position;
        w->d = v3_normalize(frame_to_world(&f, sample_uniform_cone(u1, u2, l->cos_end)));
        double falloff = light_spot_falloff(l, w->d);
        lp->phi0 = rgb_scale(l->intensity, falloff * 2.0 * PTPB_PI * one_minus * scale);
        break;
    }
    case LIGHT_LASER: {
        /* the wall's Lambertian re-emission: I cos / (cos / pi) */
        frame f = frame_from_normal(l->axis);
        w->d = v3_normalize(frame_to_world(&f, sample_cosine_hemisphere(u1, u2)));
        w->o = offset_origin(l->position, l->axis, w->d);
        lp->phi0 = rgb_scale(l->intensity, PTPB_PI * scale);
        break;
    }
    case LIGHT_AREA: {
        vec3 p, n;
        double pdf_area;
        shape_sample_point(&s->shapes[l->shape], u3, u4, u5, &p, &n, &pdf_area);
        if (!(pdf_area > 0))
            return 0;
        frame f = frame_from_normal(n);
        w->d = v3_normalize(frame_to_world(&f, sample_cosine_hemisphere(u1, u2)));
        w->o = offset_origin(p, n, w->d);
        /* L cos / (pdf_area cos / pi) */
        lp->phi0 = rgb_scale(l->radiance, PTPB_PI / pdf_area * scale);
        break;
    }
    }
    if (rgb_is_black(lp->phi0))
        return 0;
    w->reg.medium = l->medium;
    w->reg.eta = region_medium_eta(s, l->medium);
    spectral_init(&w->w, rng_uniform(t->r));
    w->opl = 0.0;
    walk_path_start(w);
    lp->diffuse = 0;
    lp->light = li;
    lp->opl_limit = units_ns_to_opl(t->pt->t_limit_ns[li]);
    return 1;
}

/* ---------------------------------------------------------------- the walk's callbacks */

/* A beam of the given length from o along the path's direction (length 0: a photon point). */
static void store(const struct light_path *lp, const struct walk_path *w, vec3 o, double length)
{
    struct tracer *t = lp->t;
    if (t->pt->no_beams || (!(length > 0) && !(length == 0 && t->pt->set.points)))
        return;
    double s0, s1; /* nothing it carries can land in the window: not stored */
    if (t->pt->window && !time_window_part(t->pt->window, lp->light, w->opl, w->reg.eta, length, &s0, &s1))
        return;
    struct beam *b = beam_arena_push(t->out);
    if (!b) {
        t->oom = 1;
        return;
    }
    b->o = o;
    b->d = w->d;
    b->length = length;
    /* a short beam's flight ends at query time (spectral_value at s_b): keep thr and dpdf;
     * long beams and points carry the path weight */
    if (length > 0 && !t->pt->set.long_beams) {
        b->phi = rgb_mul(lp->phi0, w->w.thr);
        b->dpdf = w->w.dpdf;
    } else {
        b->phi = rgb_mul(lp->phi0, w->w.beta);
        b->dpdf = rgb_gray(1.0);
    }
    b->opl0 = w->opl;
    b->eta = w->reg.eta;
    b->medium = w->reg.medium;
    b->light = lp->light;
    b->events = w->events;
}

/* Nothing later than the film window can be seen; out of memory stops the chunk. */
static int on_proceed(void *ctx, const struct walk_path *w)
{
    const struct light_path *lp = ctx;
    return !lp->t->oom && w->opl <= lp->opl_limit;
}

/* A scattering medium's segment: cut at the window's reach when no surface ends it; a
 * long beam over all of it (then, with no event left, on to the surface with its
 * transmittance); else free flight. */
static enum walk_mode on_segment(void *ctx, const struct walk_path *w, struct walk_segment *g)
{
    const struct light_path *lp = ctx;
    const struct tracer *t = lp->t;
    if (!isfinite(g->t_surface)) {
        struct medium_ray seg = {g->o, g->d, g->t_surface};
        g->t_flight = beam_cut_distance(g->m, &seg, w->reg.eta, w->opl, t->pt->t_limit_ns[lp->light]);
    }
    if (t->pt->set.long_beams && !t->pt->set.points) {
        store(lp, w, g->o, g->t_flight);
        if (w->events >= t->last_event)
            return WALK_TRANSMIT;
    }
    return WALK_FLIGHT;
}

/* A short beam to the flight's end (before the throughput takes the flight). */
static void on_flight(void *ctx, const struct walk_path *w, const struct walk_segment *g,
                      const struct medium_sample_spectral *ms)
{
    const struct light_path *lp = ctx;
    if (!lp->t->pt->set.long_beams && !lp->t->pt->set.points)
        store(lp, w, g->o, ms->scattered ? ms->t : g->t_flight);
}

/* A medium scattering vertex: a photon point there (set.points). */
static void on_medium_vertex(void *ctx, const struct walk_path *w, const struct walk_segment *g,
                             const struct walk_vertex *v)
{
    (void)g;
    struct light_path *lp = ctx;
    if (lp->t->pt->set.points)
        store(lp, w, v->x, 0.0);
    lp->diffuse = 1;
}

/* A photon where the walk reaches a diffuse surface. */
static void store_photon(const struct light_path *lp, const struct walk_path *w, const struct hit *h)
{
    struct photon *p = photon_arena_push(lp->t->photons_out);
    if (!p) {
        lp->t->oom = 1;
        return;
    }
    p->p = h->p;
    p->n = h->n;
    p->wi = v3_neg(w->d);
    p->phi = rgb_mul(lp->phi0, w->w.beta);
    p->opl0 = w->opl;
    p->light = lp->light;
    p->events = w->events;
    p->specular = !lp->diffuse;
}

/* A surface vertex: a surface photon on a non-specular surface after at least one event
 * (events == 0: straight from the light through null boundaries and media crossed without
 * scattering, which the camera side takes by next-event estimation). */
static int on_surface(void *ctx, const struct walk_path *w, const struct walk_surface *sv)
{
    struct light_path *lp = ctx;
    const struct tracer *t = lp->t;
    int delta = bsdf_is_delta(sv->b);
    if (t->pt->set.surface_photons && !delta && w->events > 0 && w->events <= t->last_event)
        store_photon(lp, w, sv->h);
    if (sv->b->type != BSDF_NULL)
        lp->diffuse |= !delta;
    return 1;
}

/* the walk (scene/walk_impl.h) with these callbacks, called directly */
#define WALK_RUN light_walk
#define WALK_ON_PROCEED(wk, p) on_proceed((wk)->ctx, (p))
#define WALK_ON_SEGMENT(wk, p, g) on_segment((wk)->ctx, (p), (g))
#define WALK_ON_FLIGHT(wk, p, g, ms) on_flight((wk)->ctx, (p), (g), (ms))
#define WALK_ON_VERTEX(wk, p, g, v) on_medium_vertex((wk)->ctx, (p), (g), (v))
#define WALK_ON_SURFACE(wk, p, sv) on_surface((wk)->ctx, (p), (sv))
#include "scene/walk_impl.h"

static void trace_path(struct tracer *t)
{
    struct light_path lp = {.t = t};
    if (t->last_event < 0 || !emit(t, &lp))
        return;
    struct walk wk = {t->s, NULL, &lp, t->r, t->last_event, t->pt->set.rr_depth, 1};
    light_walk(&wk, &lp.p, NULL);
}

ptpb_status photon_tracer_run(struct photon_tracer *pt, const struct ptpb_scene *s, int iteration, int threads)
{
    const struct photon_settings *set = &pt->set;
    uint64_t seed = rng_hash64(set->seed ^ 0x70686f746f6e2d62ULL); /* apart from the camera streams */
    int oom = 0;
    beam_arena_reset(&pt->beams);
    photon_arena_reset(&pt->photons);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int c = 0; c < pt->n_chunks; c++) {
        struct tracer t = {pt, s, NULL, &pt->chunks[c], &pt->photon_chunks[c], 0, set->max_bounces - 1};
        beam_arena_reset(t.out);
        photon_arena_reset(t.photons_out);
        long long end = (long long)(c + 1) * CHUNK_PATHS; /* paths up to INT_MAX: no int overflow */
        int j1 = end < set->paths ? (int)end : set->paths;
        for (int j = c * CHUNK_PATHS; j < j1 && !t.oom; j++) {
            rng r = rng_make(seed, (uint64_t)iteration, (uint64_t)j);
            t.r = &r;
            trace_path(&t);
        }
        if (t.oom) {
#pragma omp atomic write
            oom = 1;
        }
    }
    if (oom)
        return error_set(PTPB_ERR_MEMORY, "out of memory storing photon beams (iteration %d)", iteration);
    /* each chunk's blocks are given back once merged, so that the iteration's beams are
     * held once while the BVH is built over them (the peak of an iteration) */
    for (int c = 0; c < pt->n_chunks; c++) {
        ptpb_status st = beam_arena_append(&pt->beams, &pt->chunks[c]);
        if (st == PTPB_OK)
            st = photon_arena_append(&pt->photons, &pt->photon_chunks[c]);
        if (st != PTPB_OK)
            return st;
        beam_arena_fini(&pt->chunks[c]);
        photon_arena_fini(&pt->photon_chunks[c]);
    }
    return PTPB_OK;
}

ptpb_status photon_tracer_trace_paths(const struct photon_tracer *pt, const struct ptpb_scene *s, int iteration,
                                      uint64_t stream, int j0, int j1, struct beam_arena *beams,
                                      struct photon_arena *photons)
{
    uint64_t seed = rng_hash64(rng_hash64(pt->set.seed ^ 0x70686f746f6e2d73ULL) ^ rng_hash64(stream));
    struct tracer t = {pt, s, NULL, beams, photons, 0, pt->set.max_bounces - 1};
    for (int j = j0; j < j1 && !t.oom; j++) {
        rng r = rng_make(seed, (uint64_t)iteration, (uint64_t)j);
        t.r = &r;
        trace_path(&t);
    }
    return t.oom ? PTPB_ERR_MEMORY : PTPB_OK;
}
