/* camera_path.c - the photon methods' camera paths (camera_path.h), from the camera
 * through specular chains (mirror, dielectric: weights with radiance_scale; null
 * boundaries) to the first diffuse surface, where direct light comes from next-event
 * estimation (nee.c, shared with the path tracer: point, spot and area lights, shadow
 * rays through null boundaries with the media's transmittance, time = camera opl + the
 * shadow ray's opl) and the rest from the surface kernel, which gathers the surface
 * photons within R_s (the photon tracer leaves none for light straight from a light, so
 * nothing is counted twice); area lights seen through the chain are added. No MIS: the
 * path ends at the diffuse vertex and never samples a BSDF direction there, so NEE is the
 * only technique for direct light at it (weight 1), and an area light hit on the way
 * ends a different path (camera -> specular or null chain -> light), which NEE never
 * forms (weight 1, as in the path tracer after a specular vertex). Along every medium
 * segment [0, s_surface) the medium kernel gathers the beams of the same medium within R
 * (the beam BVH query of the kernel's kind). max_bounces counts events as the path tracer
 * does: beams after k events are used by camera paths with s specular events when
 * k + 1 + s <= max_bounces. Unwarp leaves out the camera part of the time. The nlos
 * camera's path is its sensor point alone (a diffuse wall point: NEE and surface photons
 * there; in a confocal scan c->s has the scan point's own laser spot as its light and
 * c->grid that spot's photons, integrators/confocal_photons.c).
 * The walk itself (segments, specular sampling, weights, time, roulette, guards) is
 * scene/walk.c; this file holds its callbacks: the beam query of a medium segment and
 * the surface vertex (emission seen, the diffuse end). */
#include <math.h>

#include "camera/nlos.h"
#include "core/units.h"
#include "film/film.h"
#include "integrators/camera_path.h"
#include "integrators/integrator.h"
#include "integrators/kernels/kernel.h"
#include "integrators/nee.h"
#include "scene/transport.h"
#include "photons/beam_bvh.h"
#include "photons/surface_photons.h"
#include "scene/scene.h"
#include "scene/walk.h"

void camera_path_deposit(const struct cam *c, double opl, rgb v, int light)
{
    if (!rgb_is_finite(v) || rgb_is_black(v))
        return;
    film_deposit(c->film, c->px, c->py, units_opl_to_ns(opl), v, &c->s->lights[light].profile);
}

double camera_path_gather_opl(const struct gather *g)
{
    if (!g->c->unwarp)
        return g->opl;
    return g->opl_first >= 0 ? g->opl - g->opl_first : 0.0;
}

/* Direct light at the diffuse vertex x of the camera path, opl metres from the camera:
 * one NEE sample (nee.c, the path tracer's), a pulse at its exact time, camera opl + the
 * shadow ray's opl (unwarp: less the camera's opl to its first non-specular vertex,
 * opl_first, or all of it when x is that vertex, opl_first < 0). */
static void nee_direct(const struct cam *c, const struct nee_vertex *x, double opl, double opl_first)
{
    struct nee_contrib nc;
    double cam = c->unwarp ? (opl_first >= 0 ? opl - opl_first : 0.0) : opl;
    if (nee_surface(c->s, x, c->r, &nc))
        camera_path_deposit(c, cam + nc.opl, nc.v, nc.light);
}

/* The beam query of a camera segment in region reg (a scattering medium) from o along w,
 * the path having throughput beta, optical path opl (metres) and `events` events, and the
 * surface at t_hit: up to the window's reach and, for short rays, to a free flight drawn
 * here (returned; INFINITY for long rays). */
static double segment_query(const struct cam *c, struct region reg, vec3 o, vec3 w, rgb beta, double opl,
                            int events, double t_hit, struct segment *g, struct beam_query *q)
{
    const struct medium *m = &c->s->media[reg.medium];
    *g = (struct segment){c, m, w, beta, opl, reg.eta, c->short_rays, o, -1.0};
    double s_max = fmin(t_hit, (c->camera_opl_max - opl) / reg.eta);
    struct medium_ray ray = {o, w, t_hit};
    double flight = c->short_rays ? medium_sample_flight_mixture(m, &ray, c->r) : INFINITY;
    *q = (struct beam_query){o, w, fmin(s_max, flight), reg.medium, c->max_bounces - 1 - events, c->kernel->query};
    return flight;
}

/* The first medium segment of a camera path when it was gathered ahead, with the
 * neighbouring pixels' (sample_batch): trace_camera then skips its query. */
struct first_segment {
    int done;
    double flight; /* the free flight drawn for it (short camera rays) */
};

/* The diffuse vertex h of a camera path (direction w, region reg, throughput beta, opl
 * metres, opl_first as in struct segment, `events` before it): direct light by NEE and
 * the surface photon estimate. Returns 1 if the path goes on with a final-gathering
 * bounce (then the lookup here takes only the photons of purely specular paths, the
 * caustics, which the gather ray cannot reach from a point light; not with
 * surface_photons false: diffuse surfaces are black then). The nlos camera's wall point
 * never gathers. */
static int diffuse_end(const struct cam *c, const struct hit *h, vec3 w, struct region reg, rgb beta, double opl,
                       double opl_first, int events)
{
    const struct bsdf *b = &c->s->bsdfs[c->s->shapes[h->shape].bsdf];
    if (events + 1 > c->max_bounces)
        return 0;
    if (c->nee) {
        struct nee_vertex x = {h->p, h->n, v3_neg(w), b, reg, beta, 0}; /* no MIS */
        nee_direct(c, &x, opl, opl_first);
    }
    int gather = c->final_gathering && c->grid && opl_first < 0 && events + 2 <= c->max_bounces &&
                 !c->s->camera.nlos;
    if (c->grid) {
        struct gather g = {c, b, h->n, v3_neg(w), beta, opl, opl_first, gather};
        photon_grid_query(c->grid, h->p, c->max_bounces - 1 - events, c->surface->visit_photon, &g);
    }
    return gather;
}

/* The nlos camera (camera/nlos.h): the path is its sensor point on the wall (diffuse),
 * reached from sensor_origin at the last leg's optical length (or 0). */
static void trace_nlos(const struct cam *c)
{
    const struct nlos_camera *n = c->s->camera.nlos;
    size_t k = (size_t)c->py * n->res[0] + c->px;
    struct hit h = {n->dist[k], n->points[k], n->normals[k], n->shapes[k], 0};
    struct region reg = {n->medium, region_medium_eta(c->s, n->medium)};
    diffuse_end(c, &h, v3_normalize(v3_sub(h.p, n->sensor_origin)), reg, rgb_gray(1.0), n->sensor_opl[k], -1.0, 0);
}

/* A camera path: the walk's state (scene/walk.h) and the estimator's. */
struct cam_path {
    struct walk_path p;
    const struct cam *c;
    double opl_first; /* camera -> the final-gathering vertex, metres; -1 before it */
    const struct first_segment *first; /* the first segment, gathered ahead (or NULL) */
};

/* Nothing past the window's reach of this path can be seen. */
static int on_proceed(void *ctx, const struct walk_path *p)
{
    const struct cam_path *q = ctx;
    return p->opl <= q->c->camera_opl_max;
}

/* A scattering medium's segment: the beam estimate along it, up to the window's reach,
 * while a camera event still fits. Long rays go on to the surface with the
 * transmittance; short rays end at their free flight, else reach the surface with
 * probability avg(Tr) (weight Tr / avg(Tr)). */
static enum walk_mode on_segment(void *ctx, const struct walk_path *p, struct walk_segment *g)
{
    const struct cam_path *q = ctx;
    const struct cam *c = q->c;
    if (p->events + 1 > c->max_bounces)
        return WALK_TRANSMIT;
    double flight;
    if (p->segments == 1 && q->first && q->first->done) {
        flight = q->first->flight;
    } else {
        struct segment sg;
        struct beam_query bq;
        flight = segment_query(c, p->reg, g->o, g->d, p->w.beta, p->opl, p->events, g->t_surface, &sg, &bq);
        sg.opl_first = q->opl_first;
        beam_bvh_query(c->bvh, &bq, c->kernel->visit, &sg);
    }
    if (!c->short_rays)
        return WALK_TRANSMIT;
    if (flight < g->t_surface || !isfinite(g->t_surface))
        return WALK_END;
    struct segment pass = {c, g->m, g->d, p->w.beta, p->opl, p->reg.eta, 1, g->o, -1.0};
    g->weight = camera_path_segment_tr(&pass, g->t_surface);
    return WALK_PASS;
}

/* A surface vertex: an area light seen through the specular chain (after a
 * final-gathering bounce never: NEE took it there, or the caustic photons through
 * specular chains); the path ends at the first diffuse surface (or, with final
 * gathering, bounces once from it). */
static int on_surface(void *ctx, const struct walk_path *p, const struct walk_surface *sv)
{
    struct cam_path *q = ctx;
    const struct cam *c = q->c;
    const struct hit *h = sv->h;
    if (sv->sh->light >= 0 && q->opl_first < 0) {
        rgb le = light_emitted(&c->s->lights[sv->sh->light], h->n, v3_neg(p->d));
        camera_path_deposit(c, c->unwarp ? 0.0 : p->opl, rgb_mul(p->w.beta, le), sv->sh->light);
    }
    if (!bsdf_is_delta(sv->b)) {
        if (!diffuse_end(c, h, p->d, p->reg, p->w.beta, p->opl, q->opl_first, p->events))
            return 0;
        q->opl_first = p->opl;
    }
    return 1;
}

/* the walk (scene/walk_impl.h) with these callbacks, called directly */
#define WALK_RUN camera_walk
#define WALK_ON_PROCEED(wk, p) on_proceed((wk)->ctx, (p))
#define WALK_ON_SEGMENT(wk, p, g) on_segment((wk)->ctx, (p), (g))
#define WALK_ON_FLIGHT(wk, p, g, ms) (void)0
#define WALK_ON_VERTEX(wk, p, g, v) (void)0
#define WALK_ON_SURFACE(wk, p, sv) on_surface((wk)->ctx, (p), (sv))
#include "scene/walk_impl.h"

static void trace_camera(const struct cam *c, double u, double v, const struct first_segment *first)
{
    const struct ptpb_scene *s = c->s;
    if (s->camera.nlos) {
        trace_nlos(c);
        return;
    }
    struct cam_path q = {.c = c, .opl_first = -1.0, .first = first};
    struct walk_path *p = &q.p;
    p->o = s->camera.position;
    p->d = camera_ray_dir(&s->camera, c->px, c->py, u, v);
    p->reg = (struct region){s->camera.medium, region_medium_eta(s, s->camera.medium)};
    /* no free flight of the walk's (short rays draw theirs above): no hero channel */
    p->w = (struct spectral_throughput){rgb_gray(1.0), rgb_gray(1.0), rgb_gray(1.0), 0};
    p->opl = 0.0;
    walk_path_start(p);
    struct walk wk = {s, NULL, &q, c->r, c->max_bounces, c->rr_depth, 0};
    camera_walk(&wk, p, NULL);
}

void camera_path_trace(const struct cam *c, double u, double v) { trace_camera(c, u, v, NULL); }

/* The first segment's query of a camera sample, exactly as trace_camera would make it
 * (guard 0: the camera's region, opl 0, no events; the flight drawn first); 0 if that
 * segment gathers nothing. */
static int first_query(const struct cam *c, double u, double v, struct segment *g, struct beam_query *q,
                       double *flight)
{
    const struct ptpb_scene *s = c->s;
    struct region reg = {s->camera.medium, region_medium_eta(s, s->camera.medium)};
    if (s->camera.nlos || reg.medium < 0 || !(0.0 <= c->camera_opl_max) || c->max_bounces < 1 ||
        !medium_scatters(&s->media[reg.medium]))
        return 0;
    vec3 o = s->camera.position, w = camera_ray_dir(&s->camera, c->px, c->py, u, v);
    struct hit h;
    int hit = geometry_intersect(s->geometry, o, w, 0.0, INFINITY, &h);
    *flight = segment_query(c, reg, o, w, rgb_gray(1.0), 0.0, 0, hit ? h.t : INFINITY, g, q);
    return 1;
}

/* Sample k of the up to RENDER_BATCH pixels of a tile (render_samples_batch): their
 * first segments walk the BVH together (beam_bvh_query_batch: each sees the hits, in the
 * order, of its own query), then each path goes on alone. The same film as one sample at
 * a time. */
_Static_assert(RENDER_BATCH <= BEAM_BATCH, "a tile's first segments walk the BVH together");
static void sample_batch(const void *user, int n, const int *px, const int *py, rng *r, const double *u,
                         const double *v)
{
    struct cam c[RENDER_BATCH];
    struct segment g[RENDER_BATCH];
    struct beam_query q[RENDER_BATCH];
    struct first_segment f[RENDER_BATCH];
    void *ctx[RENDER_BATCH];
    int nq = 0;
    for (int i = 0; i < n; i++) {
        c[i] = *(const struct cam *)user;
        c[i].px = px[i];
        c[i].py = py[i];
        c[i].r = &r[i];
        f[i].done = first_query(&c[i], u[i], v[i], &g[nq], &q[nq], &f[i].flight);
        if (f[i].done) {
            ctx[nq] = &g[nq];
            nq++;
        }
    }
    if (nq)
        beam_bvh_query_batch(c[0].bvh, q, nq, c[0].kernel->visit, ctx);
    for (int i = 0; i < n; i++)
        trace_camera(&c[i], u[i], v[i], &f[i]);
}

/* Camera samples k0 .. k1 of every pixel against the current beams. Returns 1 if stopped. */
int camera_path_pass(const struct cam *base, const struct render_context *ctx, int k0, int k1)
{
    return render_samples_batch(ctx, base->film, k0, k1, sample_batch, base, NULL, NULL);
}
