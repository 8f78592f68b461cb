/* walk_impl.h - the body of the one random walk (walk.h) as a template: a file that
 * includes it (once) first defines the five hooks as expressions of (wk, p, ...), and
 * gets `static void WALK_RUN(const struct walk *wk, struct walk_path *p, const struct
 * hit *start)`, the walk with those hooks called directly (and inlined by the compiler):
 *   WALK_ON_PROCEED(wk, p)          int: 0 ends the path before its next segment
 *   WALK_ON_SEGMENT(wk, p, g)       enum walk_mode for a scattering medium's segment
 *   WALK_ON_FLIGHT(wk, p, g, ms)    the free flight's outcome (a statement; may be empty)
 *   WALK_ON_VERTEX(wk, p, g, v)     a medium scattering vertex (a statement; may be empty)
 *   WALK_ON_SURFACE(wk, p, sv)      int: a surface vertex, 0 ends the path
 * with the meanings of struct walk_callbacks (walk.h). The methods (path_tracer.c,
 * photon_tracer.c, camera_path.c) name their callbacks there; walk.c instantiates it
 * with calls through wk->cb for walk_run. The segment loop, the medium part of a segment
 * (free flight, scattering vertex, phase sampling), the surface vertex (BSDF sampling,
 * region crossing) and Russian roulette, with the hooks in between. */
#ifdef PTPB_SCENE_WALK_IMPL_H
#error "walk_impl.h: include it once per file"
#endif
#define PTPB_SCENE_WALK_IMPL_H
#if !defined(WALK_RUN) || !defined(WALK_ON_PROCEED) || !defined(WALK_ON_SEGMENT) || !defined(WALK_ON_FLIGHT) || \
    !defined(WALK_ON_VERTEX) || !defined(WALK_ON_SURFACE)
#error "walk_impl.h: define WALK_RUN and the five hooks first"
#endif

#include <math.h>

#include "core/units.h"
#include "scene/scene.h"
#include "scene/walk.h"

/* Russian roulette after an event: 0 if the path ends, else its weight takes 1/q. */
static int walk_survive(const struct walk *wk, struct walk_path *p)
{
    double f = russian_roulette(p->events, wk->rr_depth, p->w.beta, wk->r);
    if (f != 1.0)
        spectral_scale(&p->w, rgb_gray(f));
    return f > 0;
}

/* On to the surface with weight tr: 0 if it is reached, -1 if the path ends. */
static int walk_pass_to_surface(struct walk_path *p, const struct walk_segment *g, rgb tr)
{
    if (!isfinite(g->t_surface))
        return -1;
    spectral_scale(&p->w, tr);
    return rgb_is_black(p->w.beta) ? -1 : 0;
}

/* WALK_FLIGHT: 1 if the path scattered (p at the vertex, turned), 0 if it reached the
 * surface, -1 if it ended. */
static int walk_flight(const struct walk *wk, struct walk_path *p, const struct walk_segment *g)
{
    const struct medium *m = g->m;
    struct medium_ray ray = {g->o, g->d, g->t_flight};
    struct medium_sample_spectral ms;
    medium_sample_flight(m, &ray, p->w.hero, wk->r, &ms);
    WALK_ON_FLIGHT(wk, p, g, &ms);
    spectral_flight(&p->w, ms.f, ms.pdf);
    if (!ms.scattered)
        return isfinite(g->t_surface) && !rgb_is_black(p->w.beta) ? 0 : -1;
    /* the scattering vertex: time at arrival, then the re-emission delay */
    struct walk_vertex v = {v3_madd(g->o, g->d, ms.t), ms.t, p->opl + p->reg.eta * ms.t};
    p->opl = v.opl_arrival + units_ns_to_opl(medium_sample_delay_ns(m, wk->r));
    WALK_ON_VERTEX(wk, p, g, &v);
    if (p->events >= wk->max_events)
        return -1;
    p->events++;
    if (!walk_survive(wk, p))
        return -1;
    double pdf;
    vec3 wo = phase_sample(&m->phase, p->d, rng_uniform(wk->r), rng_uniform(wk->r), &pdf);
    p->o = v.x;
    p->d = wo;
    p->last_vertex = v.x;
    p->last_delta = 0;
    p->last_pdf = pdf;
    return 1;
}

/* The medium part of a segment towards the surface at t_surface (INFINITY: none). */
static int walk_medium_part(const struct walk *wk, struct walk_path *p, double t_surface)
{
    const struct medium *m = &wk->s->media[p->reg.medium];
    struct walk_segment g = {m, p->o, p->d, t_surface, t_surface, rgb_gray(1.0)};
    enum walk_mode mode = medium_scatters(m) ? WALK_ON_SEGMENT(wk, p, &g) : WALK_TRANSMIT;
    switch (mode) {
    case WALK_FLIGHT:
        return walk_flight(wk, p, &g);
    case WALK_TRANSMIT: {
        if (!isfinite(t_surface))
            return -1;
        struct medium_ray ray = {g.o, g.d, t_surface};
        return walk_pass_to_surface(p, &g, medium_tr(m, &ray, wk->r));
    }
    case WALK_PASS:
        return walk_pass_to_surface(p, &g, g.weight);
    case WALK_END:
        return -1;
    }
    return -1;
}

/* The surface vertex h: the callback, the event, BSDF sampling. 0 if the path ends. */
static int walk_surface_vertex(const struct walk *wk, struct walk_path *p, const struct hit *h)
{
    const struct ptpb_scene *s = wk->s;
    const struct shape *sh = &s->shapes[h->shape];
    const struct bsdf *b = &s->bsdfs[sh->bsdf];
    struct walk_surface sv = {h, sh, b};
    if (!WALK_ON_SURFACE(wk, p, &sv))
        return 0;
    int event = b->type != BSDF_NULL; /* null boundaries only switch the region */
    if (event) {
        if (p->events >= wk->max_events)
            return 0;
        p->events++;
    }
    struct bsdf_sample bs;
    if (!bsdf_sample(b, h->n, v3_neg(p->d), rng_uniform(wk->r), rng_uniform(wk->r), &bs))
        return 0;
    spectral_scale(&p->w, wk->adjoint ? rgb_scale(bs.weight, 1.0 / bs.radiance_scale) : bs.weight);
    if (event) {
        p->last_delta = bs.delta;
        p->last_pdf = bs.pdf;
        p->last_vertex = h->p;
    }
    if (bs.transmit)
        region_cross(s, sh, v3_dot(bs.wi, h->n) < 0, &p->reg);
    p->o = offset_origin(h->p, h->n, bs.wi);
    p->d = bs.wi;
    if (event && !walk_survive(wk, p))
        return 0;
    return !rgb_is_black(p->w.beta);
}

static void WALK_RUN(const struct walk *wk, struct walk_path *p, const struct hit *start)
{
    if (start && !walk_surface_vertex(wk, p, start))
        return;
    for (int guard = 0; guard < WALK_MAX_SEGMENTS; guard++) {
        if (!WALK_ON_PROCEED(wk, p))
            return;
        struct hit h;
        int hit = geometry_intersect(wk->s->geometry, p->o, p->d, 0.0, INFINITY, &h);
        p->segments++;
        if (p->reg.medium >= 0) {
            int r = walk_medium_part(wk, p, hit ? h.t : INFINITY);
            if (r < 0)
                return;
            if (r > 0)
                continue;
        }
        if (!hit)
            return;
        p->opl += p->reg.eta * h.t;
        if (!walk_surface_vertex(wk, p, &h))
            return;
    }
}
