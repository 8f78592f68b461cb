/* bdpt.c - "transient_bdpt", a bidirectional transient path tracer (Veach 1997, ch. 10;
 * Lafortune and Willems 1993), the reference for light seen through specular chains.
 *
 * Each camera sample traces one camera subpath z_0 .. z_{t-1} (z_0 the pinhole) and then
 * k = light_paths light subpaths y_0 .. y_{s-1} (a light picked by power, a point on it,
 * an emitted direction), one after the other in the same scratch array. Vertices are
 * non-null surface hits (lambert, mirror, dielectric) and medium scattering points, the
 * latter by free-flight sampling driven by the sample's hero colour channel (one channel
 * for all subpaths; media/spectral.h). Null boundaries are not vertices: they switch the
 * region and the walk goes on, and connections pass them (transport_shadow). Every
 * strategy (s, t) of a path with s + t - 2 <= max_bounces scattering events is used:
 *   s = 0: the camera subpath hits an area light (null or lambert emitters);
 *   s = 1: next-event estimation, a fresh light point (light_sample_from) joined to z_{t-1};
 *   equiangular: on each medium segment of the camera subpath, a distance drawn towards
 *          a point, spot or laser light (Kulla and Fajardo 2012, core/sampling.h, as the
 *          path tracer) and that temporary vertex joined to the light (an s = 1 strategy);
 *   t = 1: light tracing, y_{s-1} joined to the pinhole and splatted to the pixel that
 *          sees it (camera_raster, importance camera_pdf_dir), into per-thread films;
 *   s, t >= 2: y_{s-1} joined to z_{t-1} by a shadow ray.
 * s = 0, s = 1 and equiangular run during the camera walk, once; the rest once per light
 * subpath, each scaled by 1 / k.
 * A connection needs both end vertices non-specular; paths through specular vertices
 * are found only by the strategies that sample across them (a point light seen in a
 * mirror: light tracing alone).
 *
 * MIS: the power heuristic over all strategies that can make the path, computed with
 * ratios of vertex densities (each vertex keeps the area density of being sampled from
 * either neighbour, pdf_fwd along its subpath and pdf_rev from the other side; the
 * connection rewrites those of the four vertices around it; a density through a
 * specular lobe is stored as 0 and counts as 1 in the ratios, and strategies that would
 * connect at a specular vertex or reach a point light are left out), as in pbrt-v3's
 * scheme. The densities include a free-flight factor (channel average of transmittance,
 * times sigma_t at a medium vertex): a proxy, like leaving out Russian roulette; any
 * weights that sum to 1 over the strategies keep the estimate unbiased. With k light
 * subpaths it is the multi-sample power heuristic, (n_j p_j)^2 / sum (n_i p_i)^2, n = k
 * for the strategies that use a light subpath. The equiangular strategy adds one term,
 * its density of the vertex next to a delta light over the free-flight one (eq_ratio:
 * a stand-in that depends on the path alone).
 *
 * Spectral MIS: both subpaths follow one hero channel; a strategy's value is the two
 * subpaths' channel-independent throughputs times the connection, over the channel
 * average of the product of both subpaths' free-flight densities, which is the balance
 * heuristic over the channels for the whole path, as in the path tracer.
 *
 * Time: each vertex carries the optical path length from its subpath's start (eta times
 * length per region) and its own sampled re-emission delay (medium vertices); a full
 * path arrives at (opl(y_{s-1}) + delay + connection + opl(z_{t-1}) + delay) / c after
 * emission, deposited into the film with the light's emission profile applied exactly
 * (film_deposit: pulse, continuous, Gaussian), as the path tracer does. Unwarp leaves
 * out the camera's optical path to the first non-specular vertex from the camera (for
 * t = 1 the connection itself; for s = 0 through specular chains the light).
 *
 * The nlos camera (camera/nlos.h): z_0 is sensor_origin, its direction a delta towards
 * the pixel's sensor point z_1 on the wall (so no light tracing, and z_1's forward
 * density counts as 1), reached after the last leg's optical length (or 0) with no
 * medium on that leg, as in the path tracer; confocal: the pixel's own laser spot is the
 * only light (the scene is copied per sample with that light).
 *
 * Light tracing normalisation: splats of a pass are added to pixel p scaled by
 * n_p / (L / P): n_p camera samples taken at p in the pass, L camera samples (each with
 * its k light subpaths, the splats scaled by 1 / k), P pixels; 1 when the pass
 * completes, and still unbiased for a pass cut by a timeout.
 * Determinism: every sample draws from its own stream; the splats of one pass are summed
 * per thread, so images agree across thread counts up to float rounding in those sums.
 * Vertices per subpath are capped at 4096 (max_bounces beyond that is truncated).
 * Memory: one extra film per thread for the splats. */
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "camera/camera.h"
#include "camera/nlos.h"
#include "core/params.h"
#include "core/rng.h"
#include "core/sampling.h"
#include "core/status.h"
#include "core/units.h"
#include "film/film.h"
#include "integrators/integrator.h"
#include "media/spectral.h"
#include "scene/scene.h"
#include "scene/transport.h"

#define MAX_VERTICES 4096

enum vertex_kind { VERTEX_CAMERA, VERTEX_LIGHT, VERTEX_SURFACE, VERTEX_MEDIUM };

struct vertex {
    enum vertex_kind kind;
    vec3 p, n;               /* n: surface or area-light normal */
    vec3 wo;                 /* unit direction towards the previous vertex of its subpath */
    const struct bsdf *b;    /* surface */
    const struct medium *m;  /* medium vertex */
    int light;               /* light vertex: its light */
    int delta;               /* specular surface: no connection here */
    struct region reg;       /* where connections from it start */
    rgb thr, dpdf;           /* subpath throughput up to here (spectral_throughput parts) */
    rgb seg_tr;              /* transmittance of the segment from the previous vertex */
    double opl;              /* metres of optical path from the subpath's start to here */
    double delay;            /* metres: this vertex's sampled scattering delay */
    double first;            /* camera subpath: opl to its first non-specular vertex, -1 none */
    double pdf_fwd, pdf_rev; /* area (volume) densities: from its subpath, from the other side */
};

/* What one pass shares between threads. */
struct bdpt {
    const struct ptpb_scene *s;
    struct ptpb_film *film;
    struct ptpb_film **splat;  /* per thread */
    struct vertex *scratch;    /* per thread: 2 * cap vertices */
    int cap;                   /* vertices per subpath array: max vertices + 1 */
    int max_n;                 /* vertices per subpath: max_bounces + 1 (capped) */
    int rr_depth, unwarp;
    int k;                     /* light subpaths per camera sample */
    double inv_k;
    int eq;                    /* equiangular medium vertices on camera subpaths */
};

/* One sample in flight. */
struct sample {
    const struct bdpt *b;
    int px, py;
    rng *r;
    struct ptpb_film *splat;
    struct vertex *y, *z;
    int ny, nz;
    int light;     /* the light subpath's light */
    rgb le;        /* its emission over the emission pdfs: scales y_1 .. */
};

/* What a walk has crossed since its last vertex (null boundaries pass). */
struct crossing {
    rgb tr;     /* transmittance */
    double opl; /* optical path, metres */
};

/* A random walk's state. */
struct walker {
    vec3 o, d;
    struct region reg;
    struct spectral_throughput w;
    double pdf_dir; /* solid-angle pdf of d at the last vertex; 0 through a specular lobe */
    int camera;     /* 1: camera subpath (radiance), 0: light subpath (importance) */
    const struct hit *start; /* nlos: the first hit, given (the sensor point), reached over
                              * start_opl metres without a medium segment; else NULL */
    double start_opl;
};

/* ---------------------------------------------------------------- densities */

static double remap0(double x) { return x != 0 ? x : 1.0; }

static int light_is_delta(const struct light *l) { return l->type != LIGHT_AREA; }

/* Solid-angle pdf with which light l emits along unit w from a point with normal n. */
static double emit_pdf_dir(const struct light *l, vec3 n, vec3 w)
{
    switch (l->type) {
    case LIGHT_POINT:
        return PTPB_INV_4PI;
    case LIGHT_SPOT:
        return v3_dot(w, l->axis) >= l->cos_end && l->cos_end < 1 ? 1.0 / (2.0 * PTPB_PI * (1.0 - l->cos_end))
                                                                   : 0.0;
    case LIGHT_AREA:
        return fmax(0.0, v3_dot(n, w)) * PTPB_INV_PI;
    case LIGHT_LASER: /* the wall's Lambertian re-emission around its normal */
        return fmax(0.0, v3_dot(l->axis, w)) * PTPB_INV_PI;
    }
    return 0.0;
}

/* Solid-angle pdf of sampling unit w_next at v given unit w_prev (towards the other
 * neighbour, away from v). */
static double pdf_dir_at(const struct bdpt *b, const struct vertex *v, vec3 w_prev, vec3 w_next)
{
    switch (v->kind) {
    case VERTEX_CAMERA:
        return camera_pdf_dir(&b->s->camera, w_next);
    case VERTEX_LIGHT:
        return emit_pdf_dir(&b->s->lights[v->light], v->n, w_next);
    case VERTEX_SURFACE:
        return v->delta ? 0.0 : bsdf_pdf(v->b, v->n, w_prev, w_next);
    case VERTEX_MEDIUM:
        return phase_eval(&v->m->phase, -v3_dot(w_prev, w_next));
    }
    return 0.0;
}

/* Solid angle at a to area (volume) at v: cos at v / d^2 (1 / d^2 in a medium). */
static double to_area(const struct bdpt *b, vec3 a, const struct vertex *v)
{
    vec3 d = v3_sub(v->p, a);
    double d2 = v3_length2(d);
    if (!(d2 > 0))
        return 0.0;
    switch (v->kind) {
    case VERTEX_CAMERA:
    case VERTEX_MEDIUM:
        return 1.0 / d2;
    case VERTEX_LIGHT:
        if (light_is_delta(&b->s->lights[v->light]))
            return 0.0;
        return fabs(v3_dot(v->n, d)) / (d2 * sqrt(d2));
    case VERTEX_SURFACE:
        return fabs(v3_dot(v->n, d)) / (d2 * sqrt(d2));
    }
    return 0.0;
}

/* The free-flight proxy of reaching v over a segment of transmittance tr. */
static double flight(rgb tr, const struct vertex *v)
{
    return v->kind == VERTEX_MEDIUM ? rgb_avg(rgb_mul(tr, v->m->sigma_t)) : rgb_avg(tr);
}

/* Area density of v's neighbour `to` sampled at v (arriving from w_prev), over a segment
 * of transmittance tr. */
static double pdf_area(const struct bdpt *b, const struct vertex *v, vec3 w_prev, const struct vertex *to, rgb tr)
{
    vec3 w = v3_normalize(v3_sub(to->p, v->p));
    return pdf_dir_at(b, v, w_prev, w) * to_area(b, v->p, to) * flight(tr, to);
}

/* The densities that a connection rewrites (see mis_weight), and what the weights need
 * besides the vertices. */
struct rewrite {
    double y1, y2;   /* pdf_rev of y_{s-1}, y_{s-2} */
    double z1, z2;   /* pdf_rev of z_{t-1}, z_{t-2} */
    int light_delta; /* the path's light is a point or spot: no strategy can hit it */
    double eq;       /* the path's equiangular strategy over its (s = 1) NEE strategy, 0 none */
    int k;           /* light subpaths per camera sample */
};

/* Samples per camera sample of strategy (s, t): those that use the light subpath (s >= 2,
 * or light tracing) are taken once per light subpath. */
static double strategy_count(const struct rewrite *rw, int s, int t) { return s >= 2 || t == 1 ? rw->k : 1; }

/* Power-heuristic weight of strategy (s, t) for the path y_0 .. y_{s-1} z_{t-1} .. z_0,
 * by the ratios p_j / p_s of the other strategies' densities, each times its count n_j
 * (the multi-sample power heuristic, (n_j p_j)^2 / sum_k (n_k p_k)^2). The equiangular
 * strategy makes the vertex next to the light on the camera side like NEE's (s = 1)
 * strategy, with rw->eq times its density. */
static double mis_weight(const struct vertex *y, int s, const struct vertex *z, int t, const struct rewrite *rw)
{
    double n = strategy_count(rw, s, t), sum = 1.0, r = 1.0, q;
    for (int i = t - 1; i >= 1; i--) { /* the connection moves towards the camera: (s + t - i, i) */
        double rev = i == t - 1 ? rw->z1 : i == t - 2 ? rw->z2 : z[i].pdf_rev;
        r *= remap0(rev) / remap0(z[i].pdf_fwd);
        if (!z[i].delta && !z[i - 1].delta) {
            q = r * strategy_count(rw, s + t - i, i) / n;
            sum += q * q;
        }
    }
    r = 1.0;
    for (int i = s - 1; i >= 0; i--) { /* towards the light: (i, s + t - i) */
        double rev = i == s - 1 ? rw->y1 : i == s - 2 ? rw->y2 : y[i].pdf_rev;
        r *= remap0(rev) / remap0(y[i].pdf_fwd);
        int prev_delta = i > 0 ? y[i - 1].delta : rw->light_delta;
        if (!y[i].delta && !prev_delta) {
            q = r * strategy_count(rw, i, s + t - i) / n;
            sum += q * q;
        }
        if (i == 1 && rw->eq > 0) { /* the equiangular strategy, taken once */
            q = r * rw->eq / n;
            sum += q * q;
        }
    }
    if (s == 1 && rw->eq > 0)
        sum += rw->eq * rw->eq / (n * n);
    return 1.0 / sum;
}

/* Equiangular sampling in the MIS weights. The strategy (strategy_equiangular) samples
 * a distance along a camera medium segment towards a point, spot or laser light, joined
 * to that light: the path's vertex x next to its light, seen from the vertex a after it
 * on the camera side. Its density in the weights is a stand-in that depends on the path
 * alone: equiangular on the half-line from a through x (the sampler uses the segment up
 * to the next surface, a pdf that needs rays to evaluate); any such function, positive
 * where the strategy can make the path, keeps the weights summing to 1. Returned: that
 * density over the free-flight density of x from a (flight, over a segment of
 * transmittance tr), 0 if the strategy cannot make the path. */
static double eq_ratio(const struct bdpt *b, const struct vertex *x, vec3 a, rgb tr, int light)
{
    if (!b->eq || x->kind != VERTEX_MEDIUM || light < 0 || !light_is_delta(&b->s->lights[light]))
        return 0.0;
    vec3 d = v3_sub(x->p, a);
    double t = v3_length(d), ff = flight(tr, x);
    if (!(t > 0) || !(ff > 0))
        return 0.0;
    struct equiangular e;
    equiangular_setup(&e, a, v3_scale(d, 1.0 / t), INFINITY, b->s->lights[light].position);
    return equiangular_pdf(&e, t) / ff;
}

/* rw->eq of a path whose light subpath part y_0 .. y_{s-1} (s >= 2) is joined to the
 * point `next` over a connection of transmittance tr. */
static double eq_of_light_subpath(const struct sample *x, int s_, vec3 next, rgb tr)
{
    if (s_ == 2)
        return eq_ratio(x->b, &x->y[1], next, tr, x->light);
    return eq_ratio(x->b, &x->y[1], x->y[2].p, x->y[2].seg_tr, x->light);
}

/* ---------------------------------------------------------------- deposits */

/* A contribution v of light `light` to the sample's pixel, opl metres after emission. */
static void deposit(const struct sample *x, double opl, rgb v, int light)
{
    if (!rgb_is_finite(v) || rgb_is_black(v))
        return;
    film_deposit(x->b->film, x->px, x->py, units_opl_to_ns(opl), v, &x->b->s->lights[light].profile);
}

/* A light-tracing contribution to pixel (px, py), into this thread's splat film. */
static void splat(const struct sample *x, int px, int py, double opl, rgb v)
{
    if (!rgb_is_finite(v) || rgb_is_black(v))
        return;
    film_deposit(x->splat, px, py, units_opl_to_ns(opl), v, &x->b->s->lights[x->light].profile);
}

/* Value of scattering at v between the unit directions w_from and w_to (both away from
 * v: light arrives from w_from and leaves along w_to, or the reverse): f |cos(w_to)| at
 * a surface, the phase function in a medium. */
static rgb scatter_value(const struct vertex *v, vec3 w_from, vec3 w_to)
{
    if (v->kind == VERTEX_MEDIUM)
        return rgb_gray(phase_eval(&v->m->phase, -v3_dot(w_from, w_to)));
    return rgb_scale(bsdf_eval(v->b, v->n, w_from, w_to), fabs(v3_dot(w_to, v->n)));
}

/* Shadow ray from vertex v along unit w over dist. */
static int shadow(const struct ptpb_scene *s, rng *r, const struct vertex *v, vec3 w, double dist, rgb *tr,
                  double *opl)
{
    vec3 o = v->kind == VERTEX_SURFACE || v->kind == VERTEX_LIGHT ? offset_origin(v->p, v->n, w) : v->p;
    struct shadow_ray sr = {o, w, dist, v->reg, r};
    return transport_shadow(s, &sr, tr, opl);
}

static double unwarped(const struct sample *x, double opl, double first) { return x->b->unwarp ? opl - first : opl; }

/* ---------------------------------------------------------------- strategies */

/* s = 0: the camera walk reached emitter e (a temporary vertex in z[nz]) from z[nz - 1]. */
static void strategy_emitter(struct sample *x, const struct walker *wk, const struct hit *h, const struct crossing *cr)
{
    const struct ptpb_scene *s = x->b->s;
    int li = s->shapes[h->shape].light;
    const struct light *l = &s->lights[li];
    rgb le = light_emitted(l, h->n, v3_neg(wk->d));
    if (rgb_is_black(le))
        return;
    const struct vertex *prev = &x->z[x->nz - 1];
    struct vertex *e = &x->z[x->nz];
    memset(e, 0, sizeof *e);
    e->kind = VERTEX_SURFACE;
    e->p = h->p;
    e->n = h->n;
    e->wo = v3_neg(wk->d);
    e->b = &s->bsdfs[s->shapes[h->shape].bsdf];
    e->seg_tr = cr->tr;
    e->pdf_fwd = wk->pdf_dir * to_area(x->b, prev->p, e) * flight(cr->tr, e);
    double opl = prev->opl + prev->delay + cr->opl, first = prev->first >= 0 ? prev->first : opl;
    struct rewrite rw = {0, 0, 0, 0, 0, 0.0, x->b->k};
    rw.z1 = scene_light_pmf(s, li) / s->shapes[l->shape].area;
    rw.z2 = emit_pdf_dir(l, h->n, e->wo) * to_area(x->b, h->p, prev) * flight(cr->tr, prev);
    double w = mis_weight(NULL, 0, x->z, x->nz + 1, &rw);
    deposit(x, unwarped(x, opl, first), rgb_scale(rgb_mul(wk->w.beta, le), w), li);
}

/* s = 1: light li (picked with probability pmf) joined to camera vertex z = z[nz - 1]
 * at a point drawn with u1 .. u3; eq: z is an equiangular vertex (strategy_equiangular),
 * else next-event estimation from a sampled vertex. */
static void connect_light(struct sample *x, int li, double pmf, const double u[3], int eq)
{
    const struct ptpb_scene *s = x->b->s;
    const struct vertex *z = &x->z[x->nz - 1], *zp = &x->z[x->nz - 2];
    const struct light *l = &s->lights[li];
    struct light_sample ls;
    if (!light_sample_from(l, s->shapes, z->p, u[0], u[1], u[2], &ls))
        return;
    rgb f = scatter_value(z, z->wo, ls.wi);
    if (rgb_is_black(f))
        return;
    rgb tr;
    double opl_c;
    if (!shadow(s, x->r, z, ls.wi, ls.dist, &tr, &opl_c))
        return;
    /* the light vertex and the rewritten densities */
    struct vertex y0;
    memset(&y0, 0, sizeof y0);
    y0.kind = VERTEX_LIGHT;
    y0.light = li;
    y0.p = ls.p;
    int area = l->type == LIGHT_AREA;
    double area_m2 = area ? s->shapes[l->shape].area : 1.0;
    double cos_l = area && ls.pdf_solid > 0 ? ls.dist * ls.dist / (area_m2 * ls.pdf_solid) : 1.0;
    y0.pdf_fwd = pmf / area_m2;
    struct rewrite rw;
    rw.y1 = area ? pdf_dir_at(x->b, z, z->wo, ls.wi) * cos_l / (ls.dist * ls.dist) * rgb_avg(tr) : 0.0;
    rw.y2 = 0;
    double emit = area ? cos_l * PTPB_INV_PI : emit_pdf_dir(l, y0.n, v3_neg(ls.wi));
    rw.z1 = emit * to_area(x->b, ls.p, z) * flight(tr, z);
    rw.z2 = pdf_area(x->b, z, ls.wi, zp, z->seg_tr);
    rw.light_delta = light_is_delta(l);
    rw.eq = eq_ratio(x->b, z, zp->p, z->seg_tr, li);
    rw.k = x->b->k;
    double w = mis_weight(&y0, 1, x->z, x->nz, &rw);
    if (eq) /* the same path, by the equiangular strategy: rw.eq times NEE's density */
        w *= rw.eq * rw.eq;
    rgb v = rgb_scale(rgb_mul(rgb_mul(z->thr, f), rgb_mul(ls.li, tr)), w / (pmf * rgb_avg(z->dpdf)));
    deposit(x, unwarped(x, z->opl + z->delay + opl_c, z->first), v, li);
}

/* s = 1: next-event estimation from camera vertex z[nz - 1]. */
static void strategy_nee(struct sample *x)
{
    double pmf, u[3];
    int li = scene_pick_light(x->b->s, rng_uniform(x->r), &pmf);
    for (int k = 0; k < 3; k++)
        u[k] = rng_uniform(x->r);
    if (li >= 0 && pmf > 0)
        connect_light(x, li, pmf, u, 0);
}

/* s >= 2, t >= 2: y[s - 1] joined to z = z[nz - 1]. */
static void strategy_connect(struct sample *x, int s_)
{
    const struct ptpb_scene *s = x->b->s;
    const struct vertex *y = &x->y[s_ - 1], *yp = &x->y[s_ - 2];
    const struct vertex *z = &x->z[x->nz - 1], *zp = &x->z[x->nz - 2];
    if (y->delta)
        return;
    vec3 d = v3_sub(z->p, y->p);
    double dist2 = v3_length2(d), dist = sqrt(dist2);
    if (!(dist > 0))
        return;
    vec3 w = v3_scale(d, 1.0 / dist);
    rgb fy = scatter_value(y, y->wo, w), fz = scatter_value(z, z->wo, v3_neg(w));
    if (rgb_is_black(fy) || rgb_is_black(fz))
        return;
    rgb tr;
    double opl_c;
    if (!shadow(s, x->r, y, w, dist, &tr, &opl_c))
        return;
    struct rewrite rw;
    rw.y1 = pdf_area(x->b, z, z->wo, y, tr);
    rw.y2 = pdf_area(x->b, y, w, yp, y->seg_tr);
    rw.z1 = pdf_area(x->b, y, y->wo, z, tr);
    rw.z2 = pdf_area(x->b, z, v3_neg(w), zp, z->seg_tr);
    rw.light_delta = light_is_delta(&s->lights[x->light]);
    rw.eq = eq_of_light_subpath(x, s_, z->p, tr);
    rw.k = x->b->k;
    double mw = mis_weight(x->y, s_, x->z, x->nz, &rw);
    rgb v = rgb_mul(rgb_mul(x->le, rgb_mul(y->thr, z->thr)), rgb_mul(rgb_mul(fy, fz), tr));
    v = rgb_scale(v, mw * x->b->inv_k / (dist2 * rgb_avg(rgb_mul(y->dpdf, z->dpdf))));
    double opl = y->opl + y->delay + opl_c + z->opl + z->delay;
    deposit(x, unwarped(x, opl, z->first), v, x->light);
}

/* t = 1: y[s - 1] joined to the pinhole, splatted to the pixel that sees it. */
static void strategy_camera(struct sample *x, int s_)
{
    const struct ptpb_scene *s = x->b->s;
    const struct camera *cam = &s->camera;
    const struct vertex *y = &x->y[s_ - 1];
    if (y->delta || (s_ == 1 && light_is_delta(&s->lights[x->light])))
        return;
    vec3 d = v3_sub(cam->position, y->p);
    double dist2 = v3_length2(d), dist = sqrt(dist2);
    if (!(dist > 0))
        return;
    vec3 w = v3_scale(d, 1.0 / dist);
    double fx, fy;
    if (!camera_raster(cam, v3_neg(w), &fx, &fy))
        return;
    rgb f;
    if (s_ == 1)
        f = rgb_scale(rgb_mul(y->thr, light_emitted(&s->lights[x->light], y->n, w)), fabs(v3_dot(y->n, w)));
    else
        f = rgb_mul(rgb_mul(x->le, y->thr), scatter_value(y, y->wo, w));
    if (rgb_is_black(f))
        return;
    rgb tr;
    double opl_c;
    if (!shadow(s, x->r, y, w, dist, &tr, &opl_c))
        return;
    double we = camera_pdf_dir(cam, v3_neg(w));
    struct vertex c;
    memset(&c, 0, sizeof c);
    c.kind = VERTEX_CAMERA;
    c.p = cam->position;
    c.pdf_fwd = 1.0;
    struct rewrite rw = {0, 0, 0, 0, light_is_delta(&s->lights[x->light]), 0.0, x->b->k};
    rw.y1 = we * to_area(x->b, cam->position, y) * flight(tr, y);
    rw.y2 = s_ >= 2 ? pdf_area(x->b, y, w, &x->y[s_ - 2], y->seg_tr) : 0.0;
    if (s_ >= 2)
        rw.eq = eq_of_light_subpath(x, s_, cam->position, tr);
    double mw = mis_weight(x->y, s_, &c, 1, &rw);
    rgb v = rgb_scale(rgb_mul(f, tr), we * mw * x->b->inv_k / (dist2 * rgb_avg(y->dpdf)));
    int px = (int)fx, py = (int)fy;
    px = px < cam->width ? px : cam->width - 1;
    py = py < cam->height ? py : cam->height - 1;
    double opl = y->opl + y->delay + opl_c;
    splat(x, px, py, x->b->unwarp ? opl - opl_c : opl, v);
}

/* The strategies with a fresh light point that end at the new camera vertex z[nz - 1]
 * (non-specular); those with the light subpaths come after the walk (connect_subpath). */
static void connect_camera_vertex(struct sample *x)
{
    if (x->b->max_n + 1 - x->nz >= 1) /* s + t - 2 <= max_bounces */
        strategy_nee(x);
}

/* Every strategy with the light subpath y[0 .. ny): light tracing from each of its
 * vertices (not for the nlos camera, whose sensor sees one point), and each vertex
 * joined to each non-specular camera vertex. */
static void connect_subpath(struct sample *x, int nz)
{
    if (!x->b->s->camera.nlos)
        for (int s_ = 1; s_ <= x->ny && s_ <= x->b->max_n; s_++)
            strategy_camera(x, s_);
    for (int t = 2; t <= nz; t++) {
        if (x->z[t - 1].delta)
            continue;
        x->nz = t;
        for (int s_ = 2; s_ <= x->ny && s_ <= x->b->max_n + 1 - t; s_++)
            strategy_connect(x, s_);
    }
}

/* The equiangular strategy on the camera walk's medium segment (wk->o, wk->d, tmax) in
 * the walker's medium, crossed so far by cr since the last vertex z[n - 1]: a point, spot or laser
 * light picked by power, a distance drawn with the equiangular pdf towards it (Kulla and
 * Fajardo 2012, core/sampling.h, as the path tracer), a temporary vertex z[n] there
 * joined to the light (connect_light). */
static void strategy_equiangular(struct sample *x, const struct walker *wk, const struct crossing *cr, double tmax,
                                 int n)
{
    const struct bdpt *b = x->b;
    const struct ptpb_scene *s = b->s;
    const struct medium *m = &s->media[wk->reg.medium];
    double pmf, pdf_eq, zero[3] = {0, 0, 0};
    int li = scene_pick_light(s, rng_uniform(x->r), &pmf);
    double u = rng_uniform(x->r);
    if (li < 0 || !(pmf > 0) || !light_is_delta(&s->lights[li]))
        return;
    struct equiangular e;
    equiangular_setup(&e, wk->o, wk->d, tmax, s->lights[li].position);
    double tx = equiangular_sample(&e, u, &pdf_eq);
    if (!(pdf_eq > 0) || !(tx < tmax))
        return;
    const struct vertex *prev = &x->z[n - 1];
    struct vertex *v = &x->z[n];
    memset(v, 0, sizeof *v);
    v->kind = VERTEX_MEDIUM;
    v->p = v3_madd(wk->o, wk->d, tx);
    v->m = m;
    v->wo = v3_neg(wk->d);
    v->reg = wk->reg;
    v->light = -1;
    rgb tr = medium_transmittance(m, tx);
    v->seg_tr = rgb_mul(cr->tr, tr);
    /* not a free flight: every channel has the same pdf here, dpdf stays */
    v->thr = rgb_scale(rgb_mul(wk->w.thr, rgb_mul(tr, medium_sigma_s_at(m, v->p))), 1.0 / pdf_eq);
    v->dpdf = wk->w.dpdf;
    v->opl = prev->opl + prev->delay + cr->opl + wk->reg.eta * tx;
    v->first = prev->first >= 0 ? prev->first : v->opl;
    v->delay = units_ns_to_opl(medium_sample_delay_ns(m, x->r));
    v->pdf_fwd = wk->pdf_dir * to_area(b, prev->p, v) * flight(v->seg_tr, v);
    x->nz = n + 1;
    connect_light(x, li, pmf, zero, 1);
}

/* ---------------------------------------------------------------- random walks */

static struct vertex *new_vertex(struct vertex *path, int n, enum vertex_kind kind, const struct walker *wk,
                                 const struct crossing *cr)
{
    struct vertex *v = &path[n], *prev = &path[n - 1];
    memset(v, 0, sizeof *v);
    v->kind = kind;
    v->wo = v3_neg(wk->d);
    v->reg = wk->reg;
    v->thr = wk->w.thr;
    v->dpdf = wk->w.dpdf;
    v->seg_tr = cr->tr;
    v->opl = prev->opl + prev->delay + cr->opl;
    v->first = prev->first;
    v->light = -1;
    return v;
}

/* After v = path[n - 1] sampled the direction w_next: the density of its predecessor. */
static void set_reverse(const struct bdpt *b, struct vertex *path, int n, vec3 w_next, int delta)
{
    struct vertex *v = &path[n - 1];
    path[n - 2].pdf_rev = delta ? 0.0 : pdf_area(b, v, w_next, &path[n - 2], v->seg_tr);
}

static int survive(struct sample *x, struct walker *wk, int events)
{
    double f = russian_roulette(events, x->b->rr_depth, wk->w.beta, x->r);
    if (f != 1.0)
        spectral_scale(&wk->w, rgb_gray(f));
    return f > 0;
}

/* Extend the subpath path[0 .. *n) from the walker's ray; camera walks run their
 * strategies at each new vertex. */
static void walk(struct sample *x, struct vertex *path, int *n, struct walker *wk)
{
    const struct bdpt *b = x->b;
    const struct ptpb_scene *s = b->s;
    struct crossing cr = {rgb_gray(1.0), 0.0};
    for (int guard = 0; guard < 100000; guard++) {
        struct hit h;
        const struct hit *start = wk->start;
        wk->start = NULL;
        int hit = start ? (h = *start, 1) : geometry_intersect(s->geometry, wk->o, wk->d, 0.0, INFINITY, &h);
        double tmax = hit ? h.t : INFINITY;
        /* a medium segment: equiangular towards a light, then free flight */
        if (wk->reg.medium >= 0 && !start) {
            const struct medium *m = &s->media[wk->reg.medium];
            if (wk->camera && b->eq && *n < b->max_n && medium_scatters(m))
                strategy_equiangular(x, wk, &cr, tmax, *n);
            struct medium_sample_spectral ms;
            struct medium_ray ray = {wk->o, wk->d, tmax};
            medium_sample_flight(m, &ray, wk->w.hero, x->r, &ms);
            spectral_flight(&wk->w, ms.f, ms.pdf);
            if (rgb_is_black(wk->w.beta))
                return;
            cr.tr = rgb_mul(cr.tr, medium_transmittance(m, ms.t));
            if (ms.scattered) {
                cr.opl += wk->reg.eta * ms.t;
                if (*n >= b->max_n)
                    return;
                struct vertex *v = new_vertex(path, *n, VERTEX_MEDIUM, wk, &cr);
                v->p = v3_madd(wk->o, wk->d, ms.t);
                v->m = m;
                v->pdf_fwd = wk->pdf_dir * to_area(b, path[*n - 1].p, v) * flight(cr.tr, v);
                if (v->first < 0)
                    v->first = v->opl;
                v->delay = units_ns_to_opl(medium_sample_delay_ns(m, x->r));
                (*n)++;
                if (wk->camera) {
                    x->nz = *n;
                    connect_camera_vertex(x);
                }
                if (!survive(x, wk, *n - 1))
                    return;
                double pdf;
                vec3 wi = phase_sample(&m->phase, wk->d, rng_uniform(x->r), rng_uniform(x->r), &pdf);
                set_reverse(b, path, *n, wi, 0);
                wk->o = v->p;
                wk->d = wi;
                wk->pdf_dir = pdf;
                cr = (struct crossing){rgb_gray(1.0), 0.0};
                continue;
            }
        }
        if (!hit)
            return;
        cr.opl += start ? wk->start_opl : wk->reg.eta * h.t;
        const struct shape *sh = &s->shapes[h.shape];
        const struct bsdf *bs = &s->bsdfs[sh->bsdf];
        if (wk->camera && sh->light >= 0) {
            x->nz = *n;
            strategy_emitter(x, wk, &h, &cr);
        }
        if (bs->type == BSDF_NULL) { /* not a vertex: cross and go on */
            region_cross(s, sh, v3_dot(wk->d, h.n) < 0, &wk->reg);
            wk->o = offset_origin(h.p, h.n, wk->d);
            continue;
        }
        /* a surface vertex */
        if (*n >= b->max_n)
            return;
        struct vertex *v = new_vertex(path, *n, VERTEX_SURFACE, wk, &cr);
        v->p = h.p;
        v->n = h.n;
        v->b = bs;
        v->delta = bsdf_is_delta(bs);
        v->pdf_fwd = wk->pdf_dir * to_area(b, path[*n - 1].p, v) * flight(cr.tr, v);
        if (!v->delta && v->first < 0)
            v->first = v->opl;
        (*n)++;
        if (wk->camera && !v->delta) {
            x->nz = *n;
            connect_camera_vertex(x);
        }
        struct bsdf_sample smp;
        if (!bsdf_sample(bs, h.n, v->wo, rng_uniform(x->r), rng_uniform(x->r), &smp))
            return;
        rgb weight = wk->camera ? smp.weight : rgb_scale(smp.weight, 1.0 / smp.radiance_scale);
        spectral_scale(&wk->w, weight);
        set_reverse(b, path, *n, smp.wi, smp.delta);
        if (smp.transmit)
            region_cross(s, sh, v3_dot(smp.wi, h.n) < 0, &wk->reg);
        wk->o = offset_origin(h.p, h.n, smp.wi);
        wk->d = smp.wi;
        wk->pdf_dir = smp.delta ? 0.0 : smp.pdf;
        cr = (struct crossing){rgb_gray(1.0), 0.0};
        if (!survive(x, wk, *n - 1) || rgb_is_black(wk->w.beta))
            return;
    }
}

/* The light subpath's first vertex and direction (emission as the photon tracer's). */
static int emit(struct sample *x, struct walker *wk)
{
    const struct ptpb_scene *s = x->b->s;
    double pmf;
    int li = scene_pick_light(s, rng_uniform(x->r), &pmf);
    double u1 = rng_uniform(x->r), u2 = rng_uniform(x->r), u3 = rng_uniform(x->r);
    double u4 = rng_uniform(x->r), u5 = rng_uniform(x->r);
    if (li < 0 || !(pmf > 0))
        return 0;
    const struct light *l = &s->lights[li];
    struct vertex *y = &x->y[0];
    memset(y, 0, sizeof *y);
    y->kind = VERTEX_LIGHT;
    y->light = li;
    y->first = -1;
    y->reg.medium = l->medium;
    y->reg.eta = region_medium_eta(s, l->medium);
    y->dpdf = y->seg_tr = rgb_gray(1.0);
    double pdf_pos = 1.0, pdf_dir = 0.0;
    rgb e = rgb_gray(0.0);
    switch (l->type) {
    case LIGHT_POINT:
        y->p = l->position;
        wk->d = sample_uniform_sphere(u1, u2);
        pdf_dir = PTPB_INV_4PI;
        e = l->intensity;
        break;
    case LIGHT_SPOT: {
        if (!(l->cos_end < 1))
            return 0;
        frame f = frame_from_normal(l->axis);
        y->p = l->position;
        wk->d = v3_normalize(frame_to_world(&f, sample_uniform_cone(u1, u2, l->cos_end)));
        pdf_dir = emit_pdf_dir(l, y->n, wk->d);
        e = rgb_scale(l->intensity, light_spot_falloff(l, wk->d));
        break;
    }
    case LIGHT_LASER: {
        frame f = frame_from_normal(l->axis);
        y->p = l->position;
        y->n = l->axis;
        wk->d = v3_normalize(frame_to_world(&f, sample_cosine_hemisphere(u1, u2)));
        pdf_dir = emit_pdf_dir(l, y->n, wk->d);
        e = rgb_scale(l->intensity, fmax(0.0, v3_dot(l->axis, wk->d)));
        break;
    }
    case LIGHT_AREA: {
        vec3 p, n;
        shape_sample_point(&s->shapes[l->shape], u3, u4, u5, &p, &n, &pdf_pos);
        if (!(pdf_pos > 0))
            return 0;
        frame f = frame_from_normal(n);
        y->p = p;
        y->n = n;
        wk->d = v3_normalize(frame_to_world(&f, sample_cosine_hemisphere(u1, u2)));
        pdf_dir = emit_pdf_dir(l, n, wk->d);
        e = rgb_scale(l->radiance, fabs(v3_dot(n, wk->d)));
        break;
    }
    }
    if (!(pdf_dir > 0) || rgb_is_black(e))
        return 0;
    y->pdf_fwd = pmf * pdf_pos;
    y->thr = rgb_gray(1.0 / (pmf * pdf_pos));
    x->le = rgb_scale(e, 1.0 / (pmf * pdf_pos * pdf_dir));
    x->light = li;
    wk->o = l->type == LIGHT_AREA || l->type == LIGHT_LASER ? offset_origin(y->p, y->n, wk->d) : y->p;
    wk->reg = y->reg;
    wk->pdf_dir = pdf_dir;
    wk->camera = 0;
    wk->start = NULL;
    wk->start_opl = 0;
    return 1;
}

/* The camera subpath of pixel (px, py), with the strategies that end at each of its
 * vertices with a fresh light point (s = 0, s = 1, equiangular); returns its vertex
 * count. The nlos camera's starts at the pixel's sensor point on the wall, seen from
 * sensor_origin (a delta direction: z_0 counts as specular), reached after the last
 * leg's optical length (or 0), as the path tracer's. */
static int camera_subpath(struct sample *x, double u_hero, double u, double v)
{
    const struct ptpb_scene *s = x->b->s;
    const struct camera *cam = &s->camera;
    const struct nlos_camera *nl = cam->nlos;
    struct vertex *z0 = &x->z[0];
    memset(z0, 0, sizeof *z0);
    z0->kind = VERTEX_CAMERA;
    z0->p = cam->position;
    z0->reg.medium = cam->medium;
    z0->reg.eta = region_medium_eta(s, cam->medium);
    z0->thr = z0->dpdf = z0->seg_tr = rgb_gray(1.0);
    z0->first = -1;
    z0->pdf_fwd = 1.0;
    z0->light = -1;
    x->nz = 1;
    struct walker wc;
    spectral_init(&wc.w, u_hero);
    wc.o = cam->position;
    wc.reg = z0->reg;
    wc.camera = 1;
    wc.start = NULL;
    wc.start_opl = 0;
    struct hit sensor;
    if (nl) {
        size_t k = (size_t)x->py * nl->res[0] + x->px;
        sensor = (struct hit){nl->dist[k], nl->points[k], nl->normals[k], nl->shapes[k], 0};
        z0->delta = 1;
        wc.d = v3_normalize(v3_sub(sensor.p, nl->sensor_origin));
        wc.pdf_dir = 0.0;
        wc.start = &sensor;
        wc.start_opl = nl->sensor_opl[k];
    } else {
        wc.d = camera_ray_dir(cam, x->px, x->py, u, v);
        wc.pdf_dir = camera_pdf_dir(cam, wc.d);
    }
    int nz = 1;
    walk(x, x->z, &nz, &wc);
    return nz;
}

/* One camera sample of pixel (px, py) (render_samples): the camera subpath, then k light
 * subpaths (one hero channel for all), each with every strategy that uses it. */
static void trace(const void *user, int px, int py, rng *r, double u, double v)
{
    const struct bdpt *b = user;
    const struct nlos_camera *nl = b->s->camera.nlos;
    struct ptpb_scene own;
    struct bdpt own_b;
    if (nl && nl->scan == NLOS_CONFOCAL) { /* the pixel's own laser spot is the only light */
        own = *b->s;
        own.lights = &nl->spots[(size_t)py * nl->res[0] + px];
        own_b = *b;
        own_b.s = &own;
        b = &own_b;
    }
    int tid = omp_get_thread_num();
    struct sample x;
    x.b = b;
    x.px = px;
    x.py = py;
    x.r = r;
    x.splat = b->splat[tid];
    x.y = b->scratch + (size_t)tid * 2 * b->cap;
    x.z = x.y + b->cap;
    x.ny = x.nz = 0;
    x.light = -1;
    double u_hero = rng_uniform(r);
    int nz = camera_subpath(&x, u_hero, u, v);
    for (int k = 0; k < b->k; k++) {
        struct walker wk;
        spectral_init(&wk.w, u_hero);
        x.ny = 0;
        if (!emit(&x, &wk))
            continue;
        x.ny = 1;
        walk(&x, x.y, &x.ny, &wk);
        connect_subpath(&x, nz);
    }
}

/* ---------------------------------------------------------------- passes */

/* Keys of "transient_bdpt" (besides max_bounces, rr_depth):
 *   light_paths  int in [1, 65536]  1     light subpaths per camera sample, each joined to
 *                                         the whole camera subpath (and light traced)
 *   equiangular  bool               true  also equiangular medium vertices on the camera
 *                                         subpath, joined to point, spot and laser lights
 */
static const char *const keys[] = {"light_paths", "equiangular", NULL};

/* Parsed once, at scene load (parse), and kept as scene->integrator.settings. */
struct bdpt_settings {
    int light_paths, equiangular;
};

/* Add the pass's splats to the film (scaled by n_p / (L / P), see the header) and clear
 * them. n0: each pixel's sample count before the pass. */
static void merge_splats(const struct bdpt *b, int threads, const uint32_t *n0)
{
    struct ptpb_film *f = b->film;
    size_t px = (size_t)f->width * f->height, per = (size_t)f->bins * 3;
    double paths = 0;
    for (size_t i = 0; i < px; i++)
        paths += f->samples[i] - n0[i];
    if (!(paths > 0))
        return;
    double per_pixel = paths / (double)px;
    for (int k = 0; k < threads; k++) {
        struct ptpb_film *sp = b->splat[k];
        for (size_t i = 0; i < px; i++) {
            double scale = (f->samples[i] - n0[i]) / per_pixel;
            double *d = f->sums + i * per, *src = sp->sums + i * per;
            for (size_t j = 0; j < per; j++)
                d[j] += src[j] * scale;
            for (int c = 0; c < 3; c++)
                f->steady[3 * i + c] += sp->steady[3 * i + c] * scale;
        }
        memset(sp->sums, 0, px * per * sizeof *sp->sums);
        memset(sp->steady, 0, px * 3 * sizeof *sp->steady);
    }
}

/* One pass of samples for render_spp: the camera samples, then the light-tracing splats
 * of the pass merged with their weights. */
struct pass_user {
    struct bdpt *b;
    const struct render_context *ctx;
    struct ptpb_film *film;
    uint32_t *n0; /* samples per pixel before the pass */
    int threads;
};

static int pass_fn(void *user, int s0, int s1, struct progress *prog, double *done)
{
    struct pass_user *p = user;
    size_t px = (size_t)p->film->width * p->film->height;
    memcpy(p->n0, p->film->samples, px * sizeof *p->n0);
    struct render_context c = *p->ctx;
    c.threads = p->threads;
    int stop = render_samples(&c, p->film, s0, s1, trace, p->b, prog, done);
    merge_splats(p->b, p->threads, p->n0);
    return stop;
}

static void release(struct bdpt *b, int threads)
{
    for (int k = 0; b->splat && k < threads; k++)
        ptpb_film_destroy(b->splat[k]);
    free(b->splat);
    free(b->scratch);
}

static ptpb_status render(struct ptpb_scene *s, struct ptpb_film *film, const struct render_context *ctx)
{
    int threads = ctx->threads > 0 ? ctx->threads : 1;
    const struct bdpt_settings *o = s->integrator.settings;
    /* The MIS densities use the segments' transmittance, which grids only estimate
     * (ratio tracking): weights from random estimates would not sum to 1. */
    for (int i = 0; i < s->n_media; i++)
        if (!medium_closed_form(&s->media[i]))
            return error_set(PTPB_ERR_SCENE, "%s: media[%d] (\"%s\"): transient_bdpt does not support grid media yet; "
                             "use transient_path_tracer", s->path, i, s->media[i].name);
    struct bdpt b;
    memset(&b, 0, sizeof b);
    b.s = s;
    b.film = film;
    b.max_n = (s->integrator.max_bounces < MAX_VERTICES - 1 ? s->integrator.max_bounces : MAX_VERTICES - 1) + 1;
    b.cap = b.max_n + 1;
    b.rr_depth = s->integrator.rr_depth;
    b.unwarp = film->unwarp;
    b.k = o->light_paths;
    b.inv_k = 1.0 / o->light_paths;
    b.eq = o->equiangular;
    size_t px = (size_t)film->width * film->height;
    b.splat = calloc((size_t)threads, sizeof *b.splat);
    b.scratch = malloc((size_t)threads * 2 * b.cap * sizeof *b.scratch);
    uint32_t *n0 = malloc(px * sizeof *n0);
    ptpb_status st = PTPB_OK;
    if (!b.splat || !b.scratch || !n0)
        st = error_set(PTPB_ERR_MEMORY, "%s: out of memory setting up transient_bdpt", s->path);
    for (int k = 0; st == PTPB_OK && k < threads; k++)
        st = film_create(film->width, film->height, &s->transient, &b.splat[k]);
    if (st != PTPB_OK) {
        release(&b, threads);
        free(n0);
        return st;
    }
    film_setting_string(film, "method", "transient_bdpt");
    film_setting_number(film, "spp", s->renderer.spp);
    film_setting_number(film, "max_bounces", s->integrator.max_bounces);
    film_setting_number(film, "rr_depth", s->integrator.rr_depth);
    film_setting_string(film, "temporal_kernel", "histogram");
    film_setting_string(film, "medium_vertices", o->equiangular ? "free_flight+equiangular" : "free_flight");
    film_setting_number(film, "light_paths", o->light_paths);
    film_setting_string(film, "mis", "power");
    struct pass_user pu = {&b, ctx, film, n0, threads};
    st = render_spp(ctx, film, s->renderer.spp, pass_fn, &pu);
    release(&b, threads);
    free(n0);
    return st;
}

/* The scene loader's hook (integrator_desc.parse): the settings, once. */
static ptpb_status parse(const struct ptpb_scene *s, void **out)
{
    struct bdpt_settings *o = malloc(sizeof *o);
    if (!o)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", s->path);
    struct params p;
    params_init(&p, s->integrator.json, s->path, "integrator");
    ptpb_status st = params_int(&p, "light_paths", 1, 1, &o->light_paths);
    if (st == PTPB_OK && o->light_paths > 65536)
        st = params_error(&p, "light_paths", "expected at most 65536 light subpaths per camera sample, got %d",
                          o->light_paths);
    if (st == PTPB_OK)
        st = params_bool(&p, "equiangular", 1, &o->equiangular);
    if (st != PTPB_OK) {
        free(o);
        return st;
    }
    *out = o;
    return PTPB_OK;
}

const struct integrator_desc integrator_transient_bdpt = {
    "transient_bdpt",
    "bidirectional transient path tracer: every (s, t) strategy incl. light tracing, power-heuristic MIS",
    keys,
    render,
    parse,
};
