/* photon_beams.c - "progressive_photon_beams": progressive transient photon beams
 * (Marco et al. 2019), beam x beam 1D and 2D estimates (Jarosz et al. 2011), plus surface
 * photons (progressive photon mapping) where camera paths end; and the two photon
 * baselines that share its camera paths: "photon_beams" (non-progressive, 2D, Marco et
 * al. 2017) and "photon_points" (progressive volumetric photon points, point x beam 2D).
 *
 * Keys of the "integrator" object (beyond type, max_bounces, rr_depth):
 *   iterations             int >= 1    16      progressive iterations (renderer.spp unused)
 *   photons_per_iteration  int >= 1    10000   light paths M traced per iteration
 *   spp_per_iteration      int >= 1    1       camera samples per pixel per iteration
 *   kernel                 string      "1d"    "1d" = beam x beam 1D, box K1 = 1/(2R);
 *                                              "2d" = beam x beam 2D, box K2 = 1/(pi R^2)
 *   radius                 metres > 0  2 pixel footprints (default_radius)   R_1
 *   alpha                  (0, 1)      2/3     shrinking rate (Eq. 20)
 *   time_bandwidth         ns >= 0     0       T_1, half-width of a temporal box kernel
 *                                              (K_T = 1/(2T) on [t - T, t + T]); 0 = histogram
 *   beta_t                 [0, 1)      1/2 with a temporal kernel, else 0
 *                                              the shrinking share of T; R gets 1 - beta_t
 *   temporal_kernel        string      "box"   K_T: "box" or "epanechnikov" (with time_bandwidth)
 *   footprint              string      "exponential"  2D kernel: the chord's time distribution,
 *                                              exact ("exponential") or uniform (Eq. 16)
 *   progressive            bool        true    shrink R (and T) after every iteration
 *   long_beams             bool        false   beams to the next surface (else to the next
 *                                              sampled scattering vertex)
 *   surface_photons        bool        true    photons on diffuse surfaces, gathered where a
 *                                              camera path ends (2D kernel 1/(pi R_s^2))
 *   surface_radius         metres > 0  radius  R_s,1 (shrinks with beta_R / 2)
 *   surface_kernel         string      "epanechnikov"  surface photons' 2D kernel, or "box"
 *
 * Algorithm (Eq. 19-20): every iteration i traces M light paths into beams (photons/),
 * builds a BVH over them with radius R_i, and renders spp_per_iteration camera samples per
 * pixel against them; the film averages over all samples, so L_n = (1/n) sum_i L_i and
 * only one iteration's beams are held. Then R_{i+1} = R_i ((i + alpha) / (i + 1))^beta_R
 * (beta_R = 1 for the histogram: all the shrinking goes to the 1D kernel, as in
 * progressive photon beams; 1 - beta_t with a temporal kernel; halved for the 2D kernel,
 * whose variance grows as 1/R^2).
 * Camera paths (same pixel sampling and (seed, pixel, sample) streams as the path
 * tracer) follow specular chains (mirror, dielectric: weights with radiance_scale; null
 * boundaries) and end at the first diffuse surface, where the surface photons within R_s
 * add f_r Phi_p / (pi R_s^2) (progressive photon mapping); area lights seen through the
 * chain are added. Along every medium segment [0, s_surface) each beam of the same medium
 * whose closest approach u <= R adds (Eq. 9, 17)
 *   K1(u) Phi_b sigma_s f_p(dot(w_b, -w)) Tr_b(s_b) Tr(s_r) / sin(theta)
 * with Tr_b = exp(-sigma_t s_b) for long beams and exp(-sigma_t s_b) / beam_reach for short
 * beams (the probability, in spectral-MIS form over the whole light path, that its
 * hero-channel free flight passed s_b; 1 for grey media). max_bounces counts events as the path tracer does: beams after k events
 * are used by camera paths with s specular events when k + 1 + s <= max_bounces.
 * Time: opl = beam opl0 + eta_b s_b + camera opl to the segment + eta s_r; the
 * contribution arrives at t = opl / c (plus a sampled scattering delay at the camera
 * vertex) and is deposited as a pulse (histogram, Eq. 17) or, with time_bandwidth T > 0,
 * spread uniformly over [t - T, t + T] (box K_T, Eq. 18; each bin gets the kernel's
 * integral over it, convolved exactly with the emission profile). Unwarp leaves out the
 * camera part. The 2D kernel (visit_beam2d) integrates along the ray's chord through each
 * beam's cylinder instead (Eq. 10, 15-16); photon_points store scattering vertices as
 * zero-length beams and gather them with the point x beam 2D kernel (visit_point). Not
 * yet: final gathering. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/params.h"
#include "core/rng.h"
#include "core/status.h"
#include "core/units.h"
#include "integrators/integrator.h"
#include "integrators/transport.h"
#include "photons/beam_bvh.h"
#include "photons/chord.h"
#include "film/temporal.h"
#include "photons/photon_tracer.h"
#include "photons/progressive.h"
#include "photons/surface_photons.h"
#include "scene/scene.h"

/* The three methods that share this file's camera paths. */
enum pb_method {
    PB_PROGRESSIVE, /* progressive_photon_beams (Marco et al. 2019) */
    PB_CLASSIC,     /* photon_beams: non-progressive, 2D, fixed radius (Marco et al. 2017) */
    PB_POINTS,      /* photon_points: progressive volumetric photon points, space-time kernel */
};

/* The radiance estimate along camera ray segments in media. */
enum pb_kernel {
    PB_KERNEL_1D,     /* beam x beam 1D (Eq. 9, 17) */
    PB_KERNEL_2D,     /* beam x beam 2D (Eq. 10, 15-16) */
    PB_KERNEL_POINTS, /* point x beam 2D (photon points, the beam radiance estimate) */
};

struct pb_settings {
    int iterations, photons, spp;
    double radius, surface_radius, alpha, time_bandwidth, beta_t;
    int progressive, long_beams, surface_photons;
    enum pb_kernel kernel;
    int footprint_exact;          /* 2D kernel: 1 = exponential time footprint, 0 = uniform (Eq. 16) */
    enum temporal_kernel tkernel; /* K_T of Eq. 18 when time_bandwidth > 0 */
    int surface_smooth;           /* surface photons: 2D Epanechnikov kernel (else box) */
};

static const char *const keys[] = {"iterations", "photons_per_iteration", "spp_per_iteration", "kernel",
                                   "radius", "alpha", "time_bandwidth", "beta_t", "progressive",
                                   "long_beams", "surface_photons", "surface_radius", "temporal_kernel",
                                   "footprint", "surface_kernel", NULL};

static const char *const point_keys[] = {"iterations", "photons_per_iteration", "spp_per_iteration", "radius",
                                         "alpha", "time_bandwidth", "beta_t", "progressive", "surface_photons",
                                         "surface_radius", "temporal_kernel", "surface_kernel", NULL};

/* The default radius R_1 (metres), from what the camera sees: RADIUS_PIXELS times the
 * footprint of one pixel at the median distance of the first surfaces seen by a 9 x 9
 * grid of camera rays (rays that see nothing count as the scene's bounds diagonal), and
 * at most 1% of the bounds diagonal. A blur below a few pixels cannot be seen, and a
 * scene with a big floor far from the action (pumpkin) no longer gets a radius of
 * decimetres. */
#define RADIUS_PIXELS 2.0
static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double default_radius(const struct ptpb_scene *s)
{
    double diag = bbox_diagonal(s->bounds);
    if (!(diag > 0))
        return 0.01;
    const struct camera *cam = &s->camera;
    double d[81];
    int n = 0;
    for (int j = 0; j < 9; j++)
        for (int i = 0; i < 9; i++) {
            int px = (int)((i + 0.5) / 9.0 * cam->width), py = (int)((j + 0.5) / 9.0 * cam->height);
            vec3 w = camera_ray_dir(cam, px, py, 0.5, 0.5);
            struct hit h;
            d[n++] = geometry_intersect(s->geometry, cam->position, w, 0.0, INFINITY, &h) ? h.t : diag;
        }
    qsort(d, (size_t)n, sizeof *d, cmp_double);
    /* the angle one pixel spans at the image centre */
    int cx = cam->width / 2, cy = cam->height / 2;
    vec3 a = camera_ray_dir(cam, cx, cy, 0.0, 0.5), b = camera_ray_dir(cam, cx, cy, 1.0, 0.5);
    double pixel_angle = v3_length(v3_sub(a, b));
    double r = RADIUS_PIXELS * d[n / 2] * pixel_angle;
    return r > 0 && r < 0.01 * diag ? r : 0.01 * diag;
}

/* PB_CLASSIC: the same keys, with the 2D kernel, the uniform footprint and a fixed radius
 * by default. PB_POINTS: no kernel, footprint or long_beams; the temporal kernel is on by
 * default (T_1 = one film bin). */
static ptpb_status parse_settings(const struct ptpb_scene *s, enum pb_method method, struct pb_settings *o)
{
    struct params p;
    const char *kernel = "points", *footprint = "exponential";
    int classic = method == PB_CLASSIC, points = method == PB_POINTS;
    params_init(&p, s->integrator.json, s->path, "integrator");
    const struct transient_settings *ts = &s->transient;
    double bin_ns = ts->enabled && ts->bins > 0 ? (ts->t_max_ns - ts->t_min_ns) / ts->bins : 0.0;
    ptpb_status st;
    o->long_beams = 0;
    if ((st = params_int(&p, "iterations", 16, 1, &o->iterations)) ||
        (st = params_int(&p, "photons_per_iteration", 10000, 1, &o->photons)) ||
        (st = params_int(&p, "spp_per_iteration", 1, 1, &o->spp)) ||
        (!points && (st = params_string(&p, "kernel", classic ? "2d" : "1d", &kernel))) ||
        (!points && (st = params_string(&p, "footprint", classic ? "uniform" : "exponential", &footprint))) ||
        (st = params_double(&p, "radius", default_radius(s), &o->radius)) ||
        (st = params_double(&p, "alpha", 2.0 / 3.0, &o->alpha)) ||
        (st = params_double_min(&p, "time_bandwidth", points ? bin_ns : 0.0, 0.0, &o->time_bandwidth)) ||
        (st = params_double(&p, "beta_t", o->time_bandwidth > 0 ? 0.5 : 0.0, &o->beta_t)) ||
        (st = params_bool(&p, "progressive", !classic, &o->progressive)) ||
        (!points && (st = params_bool(&p, "long_beams", 0, &o->long_beams))) ||
        (st = params_bool(&p, "surface_photons", 1, &o->surface_photons)) ||
        (st = params_double(&p, "surface_radius", o->radius, &o->surface_radius)))
        return st;
    const char *tk, *sk;
    if ((st = params_string(&p, "temporal_kernel", "box", &tk)) != PTPB_OK ||
        (st = params_string(&p, "surface_kernel", "epanechnikov", &sk)) != PTPB_OK)
        return st;
    o->surface_smooth = strcmp(sk, "epanechnikov") == 0;
    if (!o->surface_smooth && strcmp(sk, "box") != 0)
        return params_error(&p, "surface_kernel", "expected \"epanechnikov\" or \"box\", got \"%s\"", sk);
    if (!temporal_kernel_parse(tk, &o->tkernel))
        return params_error(&p, "temporal_kernel", "expected \"box\" or \"epanechnikov\", got \"%s\"", tk);
    if (points)
        o->kernel = PB_KERNEL_POINTS;
    else if (strcmp(kernel, "1d") == 0)
        o->kernel = PB_KERNEL_1D;
    else if (strcmp(kernel, "2d") == 0)
        o->kernel = PB_KERNEL_2D;
    else
        return params_error(&p, "kernel", "expected \"1d\" or \"2d\" (beam x beam), got \"%s\"", kernel);
    o->footprint_exact = strcmp(footprint, "exponential") == 0;
    if (!o->footprint_exact && strcmp(footprint, "uniform") != 0)
        return params_error(&p, "footprint", "expected \"exponential\" or \"uniform\", got \"%s\"", footprint);
    if (!(o->radius > 0))
        return params_error(&p, "radius", "must be > 0 metres, got %g", o->radius);
    if (!(o->surface_radius > 0))
        return params_error(&p, "surface_radius", "must be > 0 metres, got %g", o->surface_radius);
    if (!(o->alpha > 0 && o->alpha < 1))
        return params_error(&p, "alpha", "must lie in (0, 1), got %g", o->alpha);
    if (!(o->beta_t >= 0 && o->beta_t < 1))
        return params_error(&p, "beta_t", "must lie in [0, 1), got %g", o->beta_t);
    return PTPB_OK;
}

/* ---------------------------------------------------------------- camera paths */

struct cam {
    const struct ptpb_scene *s;
    struct ptpb_film *film;
    const struct beam_bvh *bvh;
    const struct photon_grid *grid; /* surface photons (NULL: none) */
    double R;        /* kernel radius, metres */
    double R_s;      /* surface photon radius, metres */
    int surface_smooth; /* 2D Epanechnikov surface kernel (else box) */
    double T;        /* temporal kernel half-width, ns (0: histogram) */
    enum temporal_kernel tkernel;
    enum pb_kernel kernel;
    int footprint_exact, long_beams, unwarp, max_bounces, rr_depth;
    int px, py;
    rng *r;
};

/* One medium segment of a camera path, for the beam visitor. */
struct segment {
    const struct cam *c;
    const struct medium *m;
    vec3 w;          /* ray direction, away from the camera */
    rgb beta;        /* camera throughput at the segment start */
    double opl;      /* camera -> segment start, metres */
    double eta;
};

static void deposit(const struct cam *c, double opl, rgb v, int light)
{
    if (!rgb_is_finite(v) || rgb_is_black(v))
        return;
    film_deposit(c->film, c->px, c->py, units_opl_to_ns(opl), v, &c->s->lights[light].profile);
}

/* A density-estimate contribution: a pulse (histogram) or a temporal box of half-width T. */
static void deposit_kernel(const struct cam *c, double opl, rgb v, int light)
{
    if (c->T > 0 && rgb_is_finite(v) && !rgb_is_black(v)) {
        double u1 = rng_uniform(c->r), u2 = rng_uniform(c->r);
        film_deposit_kernel(c->film, c->px, c->py, units_opl_to_ns(opl), v, &c->s->lights[light].profile, c->tkernel,
                            c->T, u1, u2);
        return;
    }
    deposit(c, opl, v, light);
}

/* Beam x beam 1D (Eq. 9, 17) for one beam near the segment. */
static void visit_beam(void *ctx, const struct beam_hit *h)
{
    const struct segment *g = ctx;
    const struct cam *c = g->c;
    const struct medium *m = g->m;
    const struct beam *b = h->b;
    /* light travels along the beam and leaves towards the camera */
    double ph = phase_eval(&m->phase, -v3_dot(b->d, g->w));
    rgb tr_b = medium_transmittance(m, h->s_b);
    double p_reach = beam_reach(b, tr_b, c->long_beams);
    if (!(p_reach > 0))
        return;
    tr_b = rgb_scale(tr_b, 1.0 / p_reach);
    rgb tr_r = medium_transmittance(m, h->s_r);
    double k1 = 0.5 / c->R;
    rgb v = rgb_mul(rgb_mul(g->beta, b->phi), rgb_mul(m->sigma_s, rgb_mul(tr_b, tr_r)));
    v = rgb_scale(v, k1 * ph / h->sin_theta);
    double opl = b->opl0 + b->eta * h->s_b;
    if (!c->unwarp)
        opl += g->opl + g->eta * h->s_r;
    if (m->delay.type != DELAY_NONE)
        opl += units_ns_to_opl(medium_sample_delay_ns(m, c->r));
    deposit_kernel(c, opl, v, b->light);
}

/* One diffuse camera vertex, for the photon visitor. */
struct gather {
    const struct cam *c;
    const struct bsdf *b;
    vec3 n, wo;
    rgb beta;
    double opl;
};

/* Surface photon x point 2D (progressive photon mapping): f_r Phi_p K_s(d), with the box
 * K_s = 1/(pi R_s^2) or the 2D Epanechnikov K_s = 2 (1 - d^2/R_s^2) / (pi R_s^2) (the
 * default: the same normalisation, but a disc that fades to its rim, so sparse photons
 * on dim surfaces do not print sharp-edged discs). */
static void visit_photon(void *ctx, const struct photon *p, double dist2)
{
    const struct gather *g = ctx;
    rgb f = bsdf_eval(g->b, g->n, g->wo, p->wi);
    if (rgb_is_black(f))
        return;
    double r2 = g->c->R_s * g->c->R_s;
    double k = g->c->surface_smooth ? 2.0 * fmax(0.0, 1.0 - dist2 / r2) : 1.0;
    rgb v = rgb_scale(rgb_mul(rgb_mul(g->beta, f), p->phi), k / (PTPB_PI * r2));
    deposit_kernel(g->c, p->opl0 + (g->c->unwarp ? 0.0 : g->opl), v, p->light);
}

/* Beam x beam 2D (Eq. 10, 15-16). Along the chord [a, a + len] of the ray through the
 * beam's cylinder, s_b(a + x) = s_b(a) + x cos, so Tr_b Tr = exp(-sigma_t (s_b(a) + a))
 * exp(-sigma_t (1 + cos) x), and K2 = 1/(pi R^2). The time is linear in x along the chord.
 * - uniform footprint (the paper, Eq. 16): the chord's integral in closed form, its time
 *   spread uniformly over the chord's range (short beams divide by the probability of
 *   reaching s_b at the chord's middle: exact for grey media);
 * - exponential footprint (exact): one point x of the chord, drawn with the density of
 *   the channel-averaged decay exp(-sigma_avg (1 + cos) x), carries the chord's integral
 *   estimate f(x) / pdf(x) per channel (for grey media exactly the integral) at its own
 *   time, so the deposit's time follows the true footprint; short beams divide by the
 *   probability of reaching s_b(x) there (exact for chromatic media too).
 * With a temporal kernel (time_bandwidth T > 0) the footprint's time (drawn uniformly in
 * the uniform case) is then spread by K_T. */
static void visit_beam2d(void *ctx, const struct beam_hit *h)
{
    const struct segment *g = ctx;
    const struct cam *c = g->c;
    const struct medium *m = g->m;
    const struct beam *b = h->b;
    double cs = v3_dot(g->w, b->d), a = h->s_lo, len = h->s_hi - h->s_lo;
    double sb_a = h->s_b + (a - h->s_r) * cs, sb_b = h->s_b + (h->s_hi - h->s_r) * cs;
    double opl_a = b->opl0 + b->eta * sb_a, opl_b = b->opl0 + b->eta * sb_b;
    if (!c->unwarp) {
        opl_a += g->opl + g->eta * a;
        opl_b += g->opl + g->eta * h->s_hi;
    }
    double delay = m->delay.type != DELAY_NONE ? medium_sample_delay_ns(m, c->r) : 0.0;
    double ph = phase_eval(&m->phase, -cs);
    rgb base = rgb_scale(rgb_mul(rgb_mul(g->beta, b->phi), m->sigma_s), ph / (PTPB_PI * c->R * c->R));
    const struct emission_profile *prof = &c->s->lights[b->light].profile;
    if (c->footprint_exact) {
        double pdf, x = chord_sample(m->sigma_t, cs, len, rng_uniform(c->r), &pdf);
        rgb tr = medium_transmittance(m, sb_a + a + (1.0 + cs) * x);
        double p_reach = beam_reach(b, medium_transmittance(m, sb_a + x * cs), c->long_beams);
        if (!(p_reach > 0))
            return;
        tr = rgb_scale(tr, 1.0 / p_reach);
        rgb v = rgb_mul(base, rgb_scale(tr, 1.0 / pdf));
        double opl = opl_a + (opl_b - opl_a) * (len > 0 ? x / len : 0.5);
        deposit_kernel(c, opl + units_ns_to_opl(delay), v, b->light);
        return;
    }
    rgb integral = chord_integral(m->sigma_t, cs, sb_a, a, len);
    double p_reach = beam_reach(b, medium_transmittance(m, 0.5 * (sb_a + sb_b)), c->long_beams);
    if (!(p_reach > 0))
        return;
    integral = rgb_scale(integral, 1.0 / p_reach);
    rgb v = rgb_mul(base, integral);
    if (!rgb_is_finite(v) || rgb_is_black(v))
        return;
    if (c->T > 0) {
        double opl = opl_a + (opl_b - opl_a) * rng_uniform(c->r);
        deposit_kernel(c, opl + units_ns_to_opl(delay), v, b->light);
        return;
    }
    double t0 = units_opl_to_ns(fmin(opl_a, opl_b)) + delay, t1 = units_opl_to_ns(fmax(opl_a, opl_b)) + delay;
    film_deposit_box(c->film, c->px, c->py, t0, t1, v, prof);
}

/* Point x beam 2D (photon points; the beam radiance estimate of Jarosz et al. 2008): each
 * point within R of the ray adds K2(u) Phi_p f_p Tr(s_r), K2 = 1/(pi R^2). The points'
 * flux already holds sigma_s (they sample scattering vertices) and their time the
 * scattering delay; the contribution arrives at opl_p (+ camera opl to s_r). */
static void visit_point(void *ctx, const struct beam_hit *h)
{
    const struct segment *g = ctx;
    const struct cam *c = g->c;
    const struct medium *m = g->m;
    const struct beam *b = h->b;
    double ph = phase_eval(&m->phase, -v3_dot(b->d, g->w));
    rgb v = rgb_mul(rgb_mul(g->beta, b->phi), medium_transmittance(m, h->s_r));
    v = rgb_scale(v, ph / (PTPB_PI * c->R * c->R));
    double opl = b->opl0;
    if (!c->unwarp)
        opl += g->opl + g->eta * h->s_r;
    deposit_kernel(c, opl, v, b->light);
}

static void trace_camera(const struct cam *c, double u, double v)
{
    const struct ptpb_scene *s = c->s;
    vec3 o = s->camera.position, w = camera_ray_dir(&s->camera, c->px, c->py, u, v);
    struct region reg = {s->camera.medium, region_medium_eta(s, s->camera.medium)};
    rgb beta = rgb_gray(1.0);
    double opl = 0.0;
    int events = 0;
    for (int guard = 0; guard < 10000; guard++) {
        struct hit h;
        int hit = geometry_intersect(s->geometry, o, w, 0.0, INFINITY, &h);
        double t_hit = hit ? h.t : INFINITY;
        /* the beam estimate along the medium segment */
        if (reg.medium >= 0) {
            const struct medium *m = &s->media[reg.medium];
            if (rgb_max(m->sigma_s) > 0 && events + 1 <= c->max_bounces) {
                struct segment g = {c, m, w, beta, opl, reg.eta};
                static const enum beam_query_kind kinds[] = {BEAM_QUERY_1D, BEAM_QUERY_CHORD, BEAM_QUERY_POINT};
                static const beam_visit_fn visits[] = {visit_beam, visit_beam2d, visit_point};
                struct beam_query q = {o, w, t_hit, reg.medium, c->max_bounces - 1 - events, kinds[c->kernel]};
                beam_bvh_query(c->bvh, &q, visits[c->kernel], &g);
            }
            beta = rgb_mul(beta, medium_transmittance(m, t_hit));
        }
        if (!hit || rgb_is_black(beta))
            return;
        opl += reg.eta * h.t;
        /* an area light seen through the specular chain */
        const struct shape *sh = &s->shapes[h.shape];
        if (sh->light >= 0) {
            rgb le = light_emitted(&s->lights[sh->light], h.n, v3_neg(w));
            deposit(c, c->unwarp ? 0.0 : opl, rgb_mul(beta, le), sh->light);
        }
        /* the path ends at the first diffuse surface, with the surface photon estimate */
        const struct bsdf *b = &s->bsdfs[sh->bsdf];
        if (!bsdf_is_delta(b)) {
            if (c->grid && events + 1 <= c->max_bounces) {
                struct gather g = {c, b, h.n, v3_neg(w), beta, opl};
                photon_grid_query(c->grid, h.p, c->max_bounces - 1 - events, visit_photon, &g);
            }
            return;
        }
        if (b->type != BSDF_NULL) {
            if (events + 1 > c->max_bounces)
                return;
            events++;
        }
        struct bsdf_sample bs;
        if (!bsdf_sample(b, h.n, v3_neg(w), rng_uniform(c->r), rng_uniform(c->r), &bs))
            return;
        beta = rgb_mul(beta, bs.weight);
        if (bs.transmit)
            region_cross(s, sh, v3_dot(bs.wi, h.n) < 0, &reg);
        o = offset_origin(h.p, h.n, bs.wi);
        w = bs.wi;
        if (b->type != BSDF_NULL) {
            double f = russian_roulette(events, c->rr_depth, beta, c->r);
            if (!(f > 0))
                return;
            beta = rgb_scale(beta, f);
        }
        if (rgb_is_black(beta))
            return;
    }
}

/* One camera sample of pixel (px, py) against the current beams (render_samples). */
static void sample(const void *user, int px, int py, rng *r, double u, double v)
{
    struct cam c = *(const struct cam *)user;
    c.px = px;
    c.py = py;
    c.r = r;
    trace_camera(&c, u, v);
}

/* Camera samples k0 .. k1 of every pixel against the current beams. Returns 1 if stopped. */
static int camera_pass(const struct cam *base, const struct render_context *ctx, int k0, int k1)
{
    return render_samples(ctx, base->film, k0, k1, sample, base, NULL, NULL);
}

/* ---------------------------------------------------------------- the progressive driver */

static const char *const method_names[] = {"progressive_photon_beams", "photon_beams", "photon_points"};
static const char *const kernel_names[] = {"beam x beam 1d", "beam x beam 2d", "point x beam 2d"};

static ptpb_status render_method(struct ptpb_scene *s, struct ptpb_film *film, const struct render_context *ctx,
                                 enum pb_method method)
{
    struct pb_settings set;
    ptpb_status st = parse_settings(s, method, &set);
    if (st != PTPB_OK)
        return st;
    struct photon_settings ps = {set.photons, s->integrator.max_bounces, s->integrator.rr_depth, set.long_beams,
                                 set.surface_photons, film->seed, film->windowed ? film->t_max_ns : INFINITY,
                                 set.kernel == PB_KERNEL_POINTS};
    struct photon_tracer pt;
    if ((st = photon_tracer_init(&pt, s, &ps)) != PTPB_OK)
        return st;
    struct beam_bvh bvh;
    beam_bvh_init(&bvh);
    struct photon_grid grid;
    photon_grid_init(&grid);
    struct progressive sched, sched_s;
    double beta_t = set.time_bandwidth > 0 ? set.beta_t : 0.0;
    /* variance per iteration ~ 1/R (1D) or 1/R^2 (2D): R^dim shrinks as (i + alpha)/(i + 1) */
    double beta_r = (1.0 - beta_t) / (set.kernel == PB_KERNEL_1D ? 1.0 : 2.0);
    progressive_init(&sched, set.radius, set.time_bandwidth, set.alpha, beta_r, beta_t);
    snprintf(film->method_settings, sizeof film->method_settings,
             "%s: iterations %d, light paths %d, spp %d per iteration, kernel %s, %s, %s footprint, R_1 %.6g m, "
             "surface R_1 %.6g m, T_1 %.6g ns (%s), alpha %.4g, beta_R %.4g, beta_T %.4g, progressive %d",
             method_names[method], set.iterations, set.photons, set.spp, kernel_names[set.kernel],
             set.kernel == PB_KERNEL_POINTS ? "points" : set.long_beams ? "long beams" : "short beams",
             set.kernel == PB_KERNEL_2D ? (set.footprint_exact ? "exponential" : "uniform") : "no", set.radius,
             set.surface_radius, set.time_bandwidth,
             set.time_bandwidth > 0 ? temporal_kernel_name(set.tkernel) : "histogram", set.alpha, beta_r, beta_t,
             set.progressive);
    /* the 2D surface kernel: R_s^2 takes the share of R */
    progressive_init(&sched_s, set.surface_radius, 0.0, set.alpha, 0.5 * (1.0 - beta_t), 0.0);
    struct cam base = {s, film, &bvh, set.surface_photons ? &grid : NULL, set.radius, set.surface_radius,
                       set.surface_smooth, set.time_bandwidth, set.tkernel, set.kernel, set.footprint_exact, set.long_beams, film->unwarp,
                       s->integrator.max_bounces, s->integrator.rr_depth, 0, 0, NULL};
    struct progress prog;
    progress_begin(&prog, set.iterations, "iterations", ctx->progress);
    int stop = 0, done = 0;
    for (int it = 0; it < set.iterations && !stop && st == PTPB_OK; it++) {
        if (render_should_stop(ctx)) {
            stop = 1;
            break;
        }
        if ((st = photon_tracer_run(&pt, s, it, ctx->threads)) != PTPB_OK)
            break;
        if ((st = beam_bvh_build(&bvh, pt.beams.beams, pt.beams.n, sched.R, ctx->threads)) != PTPB_OK)
            break;
        if ((st = photon_grid_build(&grid, pt.photons.photons, pt.photons.n, sched_s.R)) != PTPB_OK)
            break;
        base.R = sched.R;
        base.R_s = sched_s.R;
        base.T = sched.T;
        stop = camera_pass(&base, ctx, it * set.spp, (it + 1) * set.spp);
        done = it + 1;
        if (!stop)
            render_iteration_done(ctx, film, done);
        if (set.progressive) {
            progressive_advance(&sched);
            progressive_advance(&sched_s);
        }
        progress_update(&prog, done);
    }
    progress_end(&prog, done);
    film->interrupted = stop;
    beam_bvh_fini(&bvh);
    photon_grid_fini(&grid);
    photon_tracer_fini(&pt);
    return st;
}

static ptpb_status render(struct ptpb_scene *s, struct ptpb_film *film, const struct render_context *ctx)
{
    return render_method(s, film, ctx, PB_PROGRESSIVE);
}

static ptpb_status render_classic(struct ptpb_scene *s, struct ptpb_film *film, const struct render_context *ctx)
{
    return render_method(s, film, ctx, PB_CLASSIC);
}

static ptpb_status render_points(struct ptpb_scene *s, struct ptpb_film *film, const struct render_context *ctx)
{
    return render_method(s, film, ctx, PB_POINTS);
}

static ptpb_status check(const struct ptpb_scene *s)
{
    struct pb_settings o;
    return parse_settings(s, PB_PROGRESSIVE, &o);
}

static ptpb_status check_classic(const struct ptpb_scene *s)
{
    struct pb_settings o;
    return parse_settings(s, PB_CLASSIC, &o);
}

static ptpb_status check_points(const struct ptpb_scene *s)
{
    struct pb_settings o;
    return parse_settings(s, PB_POINTS, &o);
}

const struct integrator_desc integrator_progressive_photon_beams = {
    "progressive_photon_beams",
    "progressive transient photon beams, beam x beam 1D or 2D (Marco et al. 2019)",
    keys,
    render,
    check,
};

const struct integrator_desc integrator_photon_beams = {
    "photon_beams",
    "non-progressive transient photon beams, beam x beam 2D, fixed radius (Marco et al. 2017)",
    keys,
    render_classic,
    check_classic,
};

const struct integrator_desc integrator_photon_points = {
    "photon_points",
    "progressive transient volumetric photon points, point x beam 2D with a temporal kernel (baseline)",
    point_keys,
    render_points,
    check_points,
};
