/* photon_tracer.c - light random walks that leave photon beams (see photon_tracer.h).
 *
 * Emission (Eq. 11): a light is picked by power (pmf), then point lights emit uniformly
 * over the sphere, spots uniformly over the cone of cos_end (weighted by the falloff),
 * area lights from a uniform point by area in a cosine-weighted direction of the front
 * side, laser spots (the nlos camera's) from the spot in a cosine-weighted direction around
 * the wall's normal. Flux = emitted radiance or intensity / (pdfs * pmf * M): exactly power / (pmf M)
 * for point and area lights.
 * Walk (Eq. 12): free flight in media driven by one hero channel per path with spectral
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

#define CHUNK_PATHS 512

/* A photon in flight. */
struct walk {
    vec3 o, d;
    struct region reg;
    rgb phi0;      /* flux at emission */
    struct spectral_throughput tp; /* throughput since emission (spectral MIS over the path) */
    double opl;    /* metres from emission to o */
    int events;
    int diffuse;   /* a diffuse or medium event happened (else a caustic path) */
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

static int emit(struct tracer *t, struct walk *w)
{
    const struct ptpb_scene *s = t->s;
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
        w->phi0 = rgb_scale(l->intensity, 4.0 * PTPB_PI * scale);
        break;
    case LIGHT_SPOT: {
        double one_minus = 1.0 - l->cos_end;
        if (!(one_minus > 0))
            return 0;
        frame f = frame_from_normal(l->axis);
        w->o = l->position;
        w->d = v3_normalize(frame_to_world(&f, sample_uniform_cone(u1, u2, l->cos_end)));
        double falloff = light_spot_falloff(l, w->d);
        w->phi0 = rgb_scale(l->intensity, falloff * 2.0 * PTPB_PI * one_minus * scale);
        break;
    }
    case LIGHT_LASER: {
        /* the wall's Lambertian re-emission: I cos / (cos / pi) */
        frame f = frame_from_normal(l->axis);
        w->d = v3_normalize(frame_to_world(&f, sample_cosine_hemisphere(u1, u2)));
        w->o = offset_origin(l->position, l->axis, w->d);
        w->phi0 = rgb_scale(l->intensity, PTPB_PI * scale);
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
        w->phi0 = rgb_scale(l->radiance, PTPB_PI / pdf_area * scale);
        break;
    }
    }
    if (rgb_is_black(w->phi0))
        return 0;
    w->reg.medium = l->medium;
    w->reg.eta = region_medium_eta(s, l->medium);
    spectral_init(&w->tp, rng_uniform(t->r));
    w->opl = 0.0;
    w->events = 0;
    w->diffuse = 0;
    w->light = li;
    return 1;
}

/* ---------------------------------------------------------------- the walk */

/* A beam of the given length from the walk's position (length 0: a photon point). */
static void store(struct tracer *t, const struct walk *w, double length)
{
    if (!(length > 0) && !(length == 0 && t->pt->set.points))
        return;
    struct beam *b = beam_arena_push(t->out);
    if (!b) {
        t->oom = 1;
        return;
    }
    b->o = w->o;
    b->d = w->d;
    b->length = length;
    /* a short beam's flight ends at query time (spectral_value at s_b): keep thr and dpdf;
     * long beams and points carry the path weight */
    if (length > 0 && !t->pt->set.long_beams) {
        b->phi = rgb_mul(w->phi0, w->tp.thr);
        b->dpdf = w->tp.dpdf;
    } else {
        b->phi = rgb_mul(w->phi0, w->tp.beta);
        b->dpdf = rgb_gray(1.0);
    }
    b->opl0 = w->opl;
    b->eta = w->reg.eta;
    b->medium = w->reg.medium;
    b->light = w->light;
    b->events = w->events;
}

static int survive(struct tracer *t, struct walk *w)
{
    double f = russian_roulette(w->events, t->pt->set.rr_depth, w->tp.beta, t->r);
    if (f != 1.0)
        spectral_scale(&w->tp, rgb_gray(f));
    return f > 0;
}

/* The medium part of a segment (surface at t_surf, INFINITY if none). Returns 1 if the
 * photon scattered (w moved and turned), 0 if it reached the surface, -1 if it ended. */
static int medium_segment(struct tracer *t, struct walk *w, double t_surf)
{
    const struct medium *m = &t->s->media[w->reg.medium];
    int hit = isfinite(t_surf);
    struct medium_ray seg = {w->o, w->d, t_surf};
    if (!medium_scatters(m)) {
        spectral_scale(&w->tp, medium_tr(m, &seg, t->r));
        return hit && !rgb_is_black(w->tp.beta) ? 0 : -1;
    }
    double t_end = hit ? t_surf : beam_cut_distance(m, &seg, w->reg.eta, w->opl, t->pt->t_limit_ns[w->light]);
    int can_scatter = w->events < t->last_event;
    int points = t->pt->set.points;
    if (t->pt->set.long_beams && !points) {
        store(t, w, t_end);
        if (!can_scatter) {
            spectral_scale(&w->tp, medium_tr(m, &seg, t->r));
            return hit && !rgb_is_black(w->tp.beta) ? 0 : -1;
        }
    }
    struct medium_sample_spectral ms;
    seg.tmax = t_end;
    medium_sample_flight(m, &seg, w->tp.hero, t->r, &ms);
    if (!t->pt->set.long_beams && !points)
        store(t, w, ms.scattered ? ms.t : t_end);
    spectral_flight(&w->tp, ms.f, ms.pdf);
    if (!ms.scattered)
        return hit && !rgb_is_black(w->tp.beta) ? 0 : -1;
    w->opl += w->reg.eta * ms.t + units_ns_to_opl(medium_sample_delay_ns(m, t->r));
    w->o = v3_madd(w->o, w->d, ms.t);
    if (points)
        store(t, w, 0.0);
    if (!can_scatter)
        return -1;
    w->events++;
    w->diffuse = 1;
    if (!survive(t, w))
        return -1;
    double pdf;
    w->d = phase_sample(&m->phase, w->d, rng_uniform(t->r), rng_uniform(t->r), &pdf);
    return 1;
}

/* A photon where the walk reaches a diffuse surface. */
static void store_photon(struct tracer *t, const struct walk *w, const struct hit *h)
{
    struct photon *p = photon_arena_push(t->photons_out);
    if (!p) {
        t->oom = 1;
        return;
    }
    p->p = h->p;
    p->n = h->n;
    p->wi = v3_neg(w->d);
    p->phi = rgb_mul(w->phi0, w->tp.beta);
    p->opl0 = w->opl;
    p->light = w->light;
    p->events = w->events;
    p->specular = !w->diffuse;
}

/* Scattering at a surface hit (adjoint BSDF weight). Returns 0 if the photon ends. */
static int surface_vertex(struct tracer *t, struct walk *w, const struct hit *h)
{
    const struct ptpb_scene *s = t->s;
    const struct shape *sh = &s->shapes[h->shape];
    const struct bsdf *b = &s->bsdfs[sh->bsdf];
    /* events == 0: straight from the light (null boundaries, media crossed without
     * scattering), which the camera side takes by next-event estimation */
    if (t->pt->set.surface_photons && !bsdf_is_delta(b) && w->events > 0 && w->events <= t->last_event)
        store_photon(t, w, h);
    if (b->type != BSDF_NULL) {
        if (w->events >= t->last_event)
            return 0;
        w->events++;
        w->diffuse |= !bsdf_is_delta(b);
    }
    struct bsdf_sample bs;
    if (!bsdf_sample(b, h->n, v3_neg(w->d), rng_uniform(t->r), rng_uniform(t->r), &bs))
        return 0;
    spectral_scale(&w->tp, rgb_scale(bs.weight, 1.0 / bs.radiance_scale));
    if (bs.transmit)
        region_cross(s, sh, v3_dot(bs.wi, h->n) < 0, &w->reg);
    w->o = offset_origin(h->p, h->n, bs.wi);
    w->d = bs.wi;
    if (b->type != BSDF_NULL && !survive(t, w))
        return 0;
    return !rgb_is_black(w->tp.beta);
}

static void trace_path(struct tracer *t)
{
    struct walk w;
    if (t->last_event < 0 || !emit(t, &w))
        return;
    double opl_limit = units_ns_to_opl(t->pt->t_limit_ns[w.light]);
    for (int guard = 0; guard < 100000 && !t->oom; guard++) {
        /* past the latest time that can be seen, nothing this path leaves counts */
        if (!(w.opl <= opl_limit))
            return;
        struct hit h;
        int hit = geometry_intersect(t->s->geometry, w.o, w.d, 0.0, INFINITY, &h);
        double t_surf = hit ? h.t : INFINITY;
        if (w.reg.medium >= 0) {
            int r = medium_segment(t, &w, t_surf);
            if (r < 0)
                return;
            if (r > 0)
                continue;
        }
        if (!hit)
            return;
        w.opl += w.reg.eta * h.t;
        if (!surface_vertex(t, &w, &h))
            return;
    }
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
    for (int c = 0; c < pt->n_chunks; c++) {
        ptpb_status st = beam_arena_append(&pt->beams, &pt->chunks[c]);
        if (st == PTPB_OK)
            st = photon_arena_append(&pt->photons, &pt->photon_chunks[c]);
        if (st != PTPB_OK)
            return st;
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
