/* path_tracer.c - "transient_path_tracer", the reference (unbiased) estimator.
 *
 * Volumetric path tracing from the camera. At every non-specular vertex (diffuse surface
 * or medium scattering) next-event estimation samples one light, chosen by power:
 * area lights are combined with BSDF/phase sampling by MIS (power heuristic). The
 * surface NEE is nee.c's, shared with the photon methods' camera paths. Along each
 * medium segment, point and spot lights are also reached by equiangular sampling
 * (Kulla and Fajardo 2012), combined by MIS with the free-flight vertex, which tames the
 * 1/d^2 singularity of NEE near a point light in a medium. Russian roulette after
 * rr_depth events. max_bounces counts scattering events (surface or medium; null
 * boundaries do not count), so 1 = single scattering.
 *
 * Time: each path carries its optical path length (metres, sum of eta * length, plus the
 * medium's sampled re-emission delay at each medium scattering vertex, in metres); a
 * contribution arrives at t = opl / c (ns) after emission and is deposited into the bin
 * of its time (histogram, no kernel); the light's emission profile is applied exactly by
 * the film. With unwarp, the camera subpath's time up to the first non-specular vertex
 * (or the light, seen directly or through specular chains) is left out: the frame shows
 * when light reaches each point the camera sees.
 *
 * "ptpt" (progressive transient path tracing, Jarabo et al. 2014) is the same tracer with
 * temporal kernel density estimation: iteration i renders spp_per_iteration samples per
 * pixel and deposits each contribution with a kernel of half-width T_i (ns), shrinking
 * as T_{i+1} = T_i (i + alpha) / (i + 1) (default alpha 4/5, the 1D-kernel optimum); the
 * film averages the iterations (Eq. 19 of Marco et al. 2019).
 *
 * The nlos camera (camera/nlos.h): a pixel's path starts at its sensor point on the wall,
 * seen from sensor_origin (the first vertex, which counts as an event), with the time of
 * the last leg when first_and_last_legs; confocal: the only light of the pixel's paths is
 * the laser at its own sensor point (the scene is copied per sample with that light).
 *
 * The walk (segments, free flight, phase and BSDF sampling, time, roulette, guards) is
 * scene/walk.c; this file holds the estimator's callbacks: equiangular NEE on a medium
 * segment, NEE at a medium vertex, emission hit and NEE at a surface vertex.
 *
 * Determinism: sample s of pixel p draws from the (seed, p, s) stream; pixels are
 * disjoint between threads, so the image does not depend on the thread count. */
#include <limits.h>
#include <math.h>
#include <stdlib.h>

#include "camera/nlos.h"
#include "core/rng.h"
#include "core/sampling.h"
#include "core/params.h"
#include "core/status.h"
#include "core/units.h"
#include "film/film.h"
#include "film/temporal.h"
#include "integrators/integrator.h"
#include "integrators/nee.h"
#include "scene/transport.h"
#include "media/spectral.h"
#include "photons/progressive.h"
#include "scene/scene.h"
#include "scene/walk.h"

struct tracer {
    const struct ptpb_scene *s;
    struct ptpb_film *film;
    int px, py;
    rng *r;
    int unwarp;
    int max_bounces, rr_depth;
    int kernel_on;               /* PTPT: deposit with the temporal kernel */
    enum temporal_kernel kernel;
    double h_ns;                 /* its half-width this iteration */
};

/* A camera path: the walk's state (scene/walk.h) and the estimator's. */
struct path {
    struct walk_path p;
    const struct tracer *t;
    double opl_first;  /* camera -> first non-specular vertex (unwarp), metres */
    int have_first;
};

static void deposit(const struct path *q, double opl_total, rgb v, const struct light *l)
{
    const struct tracer *t = q->t;
    if (!rgb_is_finite(v) || rgb_is_black(v))
        return;
    double opl = t->unwarp ? opl_total - q->opl_first : opl_total;
    if (t->kernel_on) {
        double u1 = rng_uniform(t->r), u2 = rng_uniform(t->r);
        film_deposit_kernel(t->film, t->px, t->py, units_opl_to_ns(opl), v, &l->profile, t->kernel, t->h_ns, u1, u2);
        return;
    }
    film_deposit(t->film, t->px, t->py, units_opl_to_ns(opl), v, &l->profile);
}

static void mark_first(struct path *q, double opl)
{
    if (!q->have_first) {
        q->have_first = 1;
        q->opl_first = opl;
    }
}

/* Next-event estimation from a surface vertex x (normal n, towards the camera wo), MIS
 * against the BSDF sampling that continues the path (nee.c, shared with the photon
 * methods). */
static void nee_at_surface(const struct path *q, vec3 x, vec3 n, vec3 wo, const struct bsdf *b)
{
    const struct tracer *t = q->t;
    struct nee_vertex xv = {x, n, wo, b, q->p.reg, q->p.w.beta, 1};
    struct nee_contrib nc;
    if (nee_surface(t->s, &xv, t->r, &nc))
        deposit(q, q->p.opl + nc.opl, nc.v, &t->s->lights[nc.light]);
}

/* A light sample seen from a medium point x: light li (picked with pmf), sample ls. */
struct medium_connection {
    vec3 x;
    rgb beta;    /* weight of the path to x */
    double opl;  /* optical path camera -> x, metres (delay included) */
    int li;
    double pmf;
    const struct light_sample *ls;
};

/* Connect a medium point to its light sample; w: the MIS weight of the technique that
 * produced the point. */
static void connect_medium(const struct path *q, const struct medium *m, const struct medium_connection *k, double w)
{
    const struct ptpb_scene *s = q->t->s;
    double ph = phase_eval(&m->phase, v3_dot(q->p.d, k->ls->wi));
    rgb tr;
    double opl_seg;
    struct shadow_ray sr = {k->x, k->ls->wi, k->ls->dist, q->p.reg, q->t->r};
    if (!transport_shadow(s, &sr, &tr, &opl_seg))
        return;
    rgb v = rgb_scale(rgb_mul(k->beta, rgb_mul(k->ls->li, tr)), ph * w / k->pmf);
    deposit(q, k->opl + opl_seg, v, &s->lights[k->li]);
}

/* NEE from a free-flight scattering vertex at distance t_x along the segment (o, d, tmax). */
static void nee_medium(const struct path *q, const struct medium *m, vec3 seg_o, double seg_tmax, double t_x)
{
    const struct tracer *t = q->t;
    const struct ptpb_scene *s = t->s;
    double pmf;
    int li = scene_pick_light(s, rng_uniform(t->r), &pmf);
    double u1 = rng_uniform(t->r), u2 = rng_uniform(t->r), u3 = rng_uniform(t->r);
    if (li < 0)
        return;
    const struct light *l = &s->lights[li];
    vec3 d = q->p.d, x = v3_madd(seg_o, d, t_x);
    struct light_sample ls;
    if (!light_sample_from(l, s->shapes, x, u1, u2, u3, &ls))
        return;
    double w;
    if (l->type == LIGHT_AREA) {
        w = mis_power(ls.pdf_solid * pmf, phase_eval(&m->phase, v3_dot(d, ls.wi)));
    } else {
        struct equiangular e;
        equiangular_setup(&e, seg_o, d, seg_tmax, l->position);
        struct medium_ray seg = {seg_o, d, seg_tmax};
        w = mis_power(medium_distance_pdf(m, &seg, t_x), equiangular_pdf(&e, t_x));
    }
    struct medium_connection k = {x, q->p.w.beta, q->p.opl, li, pmf, &ls};
    connect_medium(q, m, &k, w);
}

/* Equiangular sampling of a scattering point on the segment towards a point/spot light. */
static void equiangular_medium(const struct path *q, const struct medium *m, double seg_tmax)
{
    const struct tracer *t = q->t;
    const struct ptpb_scene *s = t->s;
    const struct walk_path *p = &q->p;
    double pmf;
    int li = scene_pick_light(s, rng_uniform(t->r), &pmf);
    double u = rng_uniform(t->r);
    if (li < 0 || s->lights[li].type == LIGHT_AREA)
        return;
    const struct light *l = &s->lights[li];
    struct equiangular e;
    equiangular_setup(&e, p->o, p->d, seg_tmax, l->position);
    double pdf_eq;
    double tx = equiangular_sample(&e, u, &pdf_eq);
    if (!(pdf_eq > 0) || !(tx < seg_tmax))
        return;
    vec3 x = v3_madd(p->o, p->d, tx);
    struct light_sample ls;
    if (!light_sample_from(l, s->shapes, x, 0, 0, 0, &ls))
        return;
    /* sigma_s at x (0 outside a grid's density) and the tracked transmittance to x
     * (closed form in homogeneous media) */
    rgb sigma_s = medium_sigma_s_at(m, x);
    if (rgb_is_black(sigma_s))
        return;
    struct medium_ray seg = {p->o, p->d, tx};
    rgb tr = medium_tr(m, &seg, t->r);
    rgb beta = rgb_scale(rgb_mul(p->w.beta, rgb_mul(tr, sigma_s)), 1.0 / pdf_eq);
    seg.tmax = seg_tmax;
    double w = mis_power(pdf_eq, medium_distance_pdf(m, &seg, tx));
    double opl = p->opl + p->reg.eta * tx;
    struct path at = *q;
    mark_first(&at, opl);
    opl += units_ns_to_opl(medium_sample_delay_ns(m, t->r)); /* re-emission delay at x */
    struct medium_connection k = {x, beta, opl, li, pmf, &ls};
    connect_medium(&at, m, &k, w);
}

/* Emission of an area light hit at h, MIS-weighted against light sampling. */
static void hit_emitter(struct path *q, const struct hit *h)
{
    const struct ptpb_scene *s = q->t->s;
    const struct walk_path *p = &q->p;
    int li = s->shapes[h->shape].light;
    if (li < 0)
        return;
    const struct light *l = &s->lights[li];
    rgb le = light_emitted(l, h->n, v3_neg(p->d));
    if (rgb_is_black(le))
        return;
    double w = 1.0;
    if (!p->last_delta)
        w = mis_power(p->last_pdf, light_pdf_solid(l, s->shapes, p->last_vertex, h->p, h->n) * scene_light_pmf(s, li));
    mark_first(q, p->opl);
    deposit(q, p->opl, rgb_scale(rgb_mul(p->w.beta, le), w), l);
}

/* ---------------------------------------------------------------- the walk's callbacks */

/* A scattering medium's segment: equiangular sampling towards point and spot lights while
 * a scattering event still fits, then free flight. */
static enum walk_mode on_segment(void *ctx, const struct walk_path *p, struct walk_segment *g)
{
    const struct path *q = ctx;
    if (p->events < q->t->max_bounces)
        equiangular_medium(q, g->m, g->t_surface);
    return WALK_FLIGHT;
}

/* A free-flight scattering vertex: NEE, MIS against equiangular sampling (point/spot) or
 * phase sampling (area lights). */
static void on_medium_vertex(void *ctx, const struct walk_path *p, const struct walk_segment *g,
                             const struct walk_vertex *v)
{
    struct path *q = ctx;
    if (p->events >= q->t->max_bounces)
        return;
    mark_first(q, v->opl_arrival);
    nee_medium(q, g->m, g->o, g->t_surface, v->t);
}

/* A surface vertex: emission seen (not at the nlos camera's first vertex), NEE at a
 * non-specular event that still fits. */
static int on_surface(void *ctx, const struct walk_path *p, const struct walk_surface *sv)
{
    struct path *q = ctx;
    if (p->segments > 0)
        hit_emitter(q, sv->h);
    const struct bsdf *b = sv->b;
    if (b->type != BSDF_NULL && !bsdf_is_delta(b) && p->events < q->t->max_bounces) {
        mark_first(q, p->opl);
        nee_at_surface(q, sv->h->p, sv->h->n, v3_neg(p->d), b);
    }
    return 1;
}

/* the walk (scene/walk_impl.h) with these callbacks, called directly */
#define WALK_RUN camera_walk
#define WALK_ON_PROCEED(wk, p) 1 /* no time limit */
#define WALK_ON_SEGMENT(wk, p, g) on_segment((wk)->ctx, (p), (g))
#define WALK_ON_FLIGHT(wk, p, g, ms) (void)0
#define WALK_ON_VERTEX(wk, p, g, v) on_medium_vertex((wk)->ctx, (p), (g), (v))
#define WALK_ON_SURFACE(wk, p, sv) on_surface((wk)->ctx, (p), (sv))
#include "scene/walk_impl.h"

static void trace_sample(const struct tracer *t, double u, double v)
{
    const struct ptpb_scene *s = t->s;
    struct path q = {.t = t, .opl_first = 0.0, .have_first = 0};
    struct walk_path *p = &q.p;
    p->o = s->camera.position;
    p->d = s->camera.nlos ? v3(0, 0, 1) : camera_ray_dir(&s->camera, t->px, t->py, u, v);
    p->reg.medium = s->camera.medium;
    p->reg.eta = region_medium_eta(s, s->camera.medium);
    spectral_init(&p->w, rng_uniform(t->r));
    p->opl = 0.0;
    walk_path_start(p);
    struct walk wk = {s, NULL, &q, t->r, t->max_bounces, t->rr_depth, 0};
    if (!s->camera.nlos) {
        camera_walk(&wk, p, NULL);
        return;
    }
    /* the nlos camera's first vertex: the pixel's sensor point on the wall, reached from
     * sensor_origin at opl = the last leg's optical length (or 0) */
    const struct nlos_camera *n = s->camera.nlos;
    size_t k = (size_t)t->py * n->res[0] + t->px;
    struct hit h = {n->dist[k], n->points[k], n->normals[k], n->shapes[k], 0};
    p->d = v3_normalize(v3_sub(h.p, n->sensor_origin));
    p->opl = n->sensor_opl[k];
    camera_walk(&wk, p, &h);
}

/* One camera sample of pixel (px, py) (render_samples). */
static void sample(const void *user, int px, int py, rng *r, double u, double v)
{
    struct tracer t = *(const struct tracer *)user;
    t.px = px;
    t.py = py;
    t.r = r;
    const struct nlos_camera *n = t.s->camera.nlos;
    if (n && n->scan == NLOS_CONFOCAL) {
        /* the pixel's own laser spot is the only light */
        struct ptpb_scene own = *t.s;
        own.lights = &n->spots[(size_t)py * n->res[0] + px];
        t.s = &own;
        trace_sample(&t, u, v);
        return;
    }
    trace_sample(&t, u, v);
}

/* One pass: samples [s0, s1) of every pixel, tiles in parallel. Returns 1 if stopped. */
static int render_pass(const struct tracer *base, const struct render_context *ctx, int s0, int s1,
                       struct progress *prog, double *done)
{
    return render_samples(ctx, base->film, s0, s1, sample, base, prog, done);
}

struct pass_user {
    const struct tracer *base;
    const struct render_context *ctx;
};

static int pass_fn(void *user, int s0, int s1, struct progress *prog, double *done)
{
    const struct pass_user *p = user;
    return render_pass(p->base, p->ctx, s0, s1, prog, done);
}

static ptpb_status render(struct ptpb_scene *s, struct ptpb_film *film, const struct render_context *ctx)
{
    struct tracer base = {s, film, 0, 0, NULL, film->unwarp, s->integrator.max_bounces, s->integrator.rr_depth,
                          0, TEMPORAL_BOX, 0.0};
    struct pass_user pu = {&base, ctx};
    film_setting_string(film, "method", "transient_path_tracer");
    film_setting_number(film, "spp", s->renderer.spp);
    film_setting_number(film, "max_bounces", s->integrator.max_bounces);
    film_setting_number(film, "rr_depth", s->integrator.rr_depth);
    film_setting_string(film, "temporal_kernel", "histogram");
    return render_spp(ctx, film, s->renderer.spp, pass_fn, &pu);
}

const struct integrator_desc integrator_transient_path_tracer = {
    "transient_path_tracer",
    "reference volumetric path tracer with NEE (MIS for area lights, equiangular for point lights)",
    NULL,
    render,
    NULL,
};

/* ---------------------------------------------------------------- PTPT */

/* Keys of "ptpt" (besides max_bounces, rr_depth):
 *   iterations         -       64     progressive iterations (with renderer.timeout: until then)
 *   spp_per_iteration  -       1      camera samples per pixel per iteration
 *   time_bandwidth     ns      4 bins kernel half-width T_1 of the first iteration
 *   alpha              -       0.8    T_{i+1} = T_i (i + alpha) / (i + 1)
 *   kernel             -       "box"  "box" | "epanechnikov"
 *   progressive        bool    true   false: keep T_1 (a biased, non-converging baseline)
 */
static const char *const ptpt_keys[] = {"iterations", "spp_per_iteration", "time_bandwidth", "alpha", "kernel",
                                         "progressive", NULL};

/* Parsed once, at scene load (ptpt_parse), and kept as scene->integrator.settings. */
struct ptpt_settings {
    int iterations, spp_per_iteration, progressive;
    double time_bandwidth_ns, alpha;
    enum temporal_kernel kernel;
};

static ptpb_status ptpt_settings(const struct ptpb_scene *s, struct ptpt_settings *o)
{
    struct params p;
    params_init(&p, s->integrator.json, s->path, "integrator");
    double bin = s->transient.enabled ? (s->transient.t_max_ns - s->transient.t_min_ns) / s->transient.bins : 0.0;
    const char *kernel;
    ptpb_status st = PTPB_OK;
    /* with renderer.timeout, the default is to iterate until the timeout (equal time) */
    int until_timeout = s->renderer.timeout_s > 0 && !params_has(&p, "iterations");
    if ((st = params_int(&p, "iterations", until_timeout ? INT_MAX : 64, 1, &o->iterations)) ||
        (st = params_int(&p, "spp_per_iteration", 1, 1, &o->spp_per_iteration)) ||
        (st = params_double_min(&p, "time_bandwidth", 4.0 * bin, 0.0, &o->time_bandwidth_ns)) ||
        (st = params_double(&p, "alpha", 0.8, &o->alpha)) || (st = params_bool(&p, "progressive", 1, &o->progressive)) ||
        (st = params_string(&p, "kernel", "box", &kernel)))
        return st;
    if (!(o->alpha > 0 && o->alpha < 1))
        return params_error(&p, "alpha", "expected a number in (0, 1), got %g", o->alpha);
    /* sample indices (iteration x spp_per_iteration) are ints */
    if ((long long)o->iterations * o->spp_per_iteration > INT_MAX) {
        if (!until_timeout)
            return params_error(&p, "iterations", "iterations x spp_per_iteration = %lld exceeds 2^31 - 1 samples",
                                (long long)o->iterations * o->spp_per_iteration);
        o->iterations = INT_MAX / o->spp_per_iteration;
    }
    if (!temporal_kernel_parse(kernel, &o->kernel))
        return params_error(&p, "kernel", "unknown temporal kernel \"%s\" (known: box, epanechnikov)", kernel);
    return PTPB_OK;
}

/* The scene loader's hook (integrator_desc.parse): PTPT's settings, once. */
static ptpb_status ptpt_parse(const struct ptpb_scene *s, void **out)
{
    struct ptpt_settings *o = malloc(sizeof *o);
    if (!o)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", s->path);
    ptpb_status st = ptpt_settings(s, o);
    if (st != PTPB_OK) {
        free(o);
        return st;
    }
    *out = o;
    return PTPB_OK;
}

static ptpb_status ptpt_render(struct ptpb_scene *s, struct ptpb_film *film, const struct render_context *ctx)
{
    const struct ptpt_settings o = *(const struct ptpt_settings *)s->integrator.settings;
    struct tracer base = {s, film, 0, 0, NULL, film->unwarp, s->integrator.max_bounces, s->integrator.rr_depth,
                          1, o.kernel, o.time_bandwidth_ns};
    struct progressive sched;
    progressive_init(&sched, 0.0, o.time_bandwidth_ns, o.alpha, 0.0, o.progressive ? 1.0 : 0.0);
    film_setting_string(film, "method", "ptpt");
    film_setting_number(film, "iterations", o.iterations == INT_MAX ? 0 : o.iterations); /* 0: until the timeout */
    film_setting_number(film, "spp_per_iteration", o.spp_per_iteration);
    film_setting_string(film, "temporal_kernel", temporal_kernel_name(o.kernel));
    film_setting_number(film, "time_bandwidth_ns", o.time_bandwidth_ns);
    film_setting_number(film, "alpha", o.alpha);
    film_setting_number(film, "beta_t", o.progressive ? 1.0 : 0.0);
    film_setting_bool(film, "progressive", o.progressive);
    film_setting_number(film, "max_bounces", s->integrator.max_bounces);
    film_setting_number(film, "rr_depth", s->integrator.rr_depth);
    film->has_schedule = 1;
    film->schedule[0] = 0.0;
    film->schedule[1] = o.time_bandwidth_ns;
    film->schedule[2] = o.alpha;
    film->schedule[3] = 0.0;
    film->schedule[4] = o.progressive ? 1.0 : 0.0;
    ptpb_status st = render_units_begin(ctx, film, o.iterations, "iterations");
    if (st != PTPB_OK)
        return st;
    /* iterations ctx->start_unit .. in rounds over the ranks; T_i by advancing from T_1 */
    struct progress prog;
    int64_t rounds = render_rounds(ctx, o.iterations, 1), at = 0;
    progress_begin(&prog, (double)s->camera.width * s->camera.height * (double)rounds * o.spp_per_iteration,
                   "samples", ctx->progress);
    double done = 0;
    int stop = 0;
    for (int64_t j = 0; j < rounds && !stop; j++) {
        int64_t slot = render_slot(ctx, j, o.iterations, 1);
        int stopped = 0, partial = 0;
        if (slot >= 0) {
            int i = (int)slot;
            for (; at < i; at++)
                progressive_advance(&sched);
            base.h_ns = sched.T;
            stopped = render_should_stop(ctx);
            if (!stopped && !(stopped = partial = render_pass(&base, ctx, i * o.spp_per_iteration,
                                                              (i + 1) * o.spp_per_iteration, &prog, &done))) {
                film->units_done++;
                render_iteration_done(ctx, film, i + 1);
            }
        }
        stop = render_round_end(ctx, film, stopped, partial, &st);
    }
    progress_end(&prog, done);
    film_setting_number(film, "iterations_done", (double)film->units_done);
    return st;
}

const struct integrator_desc integrator_ptpt = {
    "ptpt",
    "progressive transient path tracing with temporal kernel density estimation (Jarabo et al. 2014)",
    ptpt_keys,
    ptpt_render,
    ptpt_parse,
};
