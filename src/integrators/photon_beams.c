/* photon_beams.c - "progressive_photon_beams": progressive transient photon beams
 * (Marco et al. 2019), beam x beam 1D and 2D estimates (Jarosz et al. 2011), plus surface
 * photons (progressive photon mapping) where camera paths end; and the two photon
 * baselines that share its camera paths: "photon_beams" (non-progressive, 2D, Marco et
 * al. 2017) and "photon_points" (progressive volumetric photon points, point x beam 2D).
 *
 * Keys of the "integrator" object (beyond type, max_bounces, rr_depth); the defaults that
 * are derived from the scene are recorded in meta.json's method_settings (radius_from,
 * radius_depth_m, radius_pixels, time_bandwidth_bins):
 *   iterations             int >= 1    16      progressive iterations (renderer.spp unused);
 *                                              with renderer.timeout: until the timeout
 *   photons_per_iteration  int >= 1    10000   light paths M traced per iteration (a confocal
 *                                              nlos scan: per scan point, confocal_photons.c)
 *   spp_per_iteration      int >= 1    1       camera samples per pixel per iteration
 *   kernel                 string      "1d"    "1d" = beam x beam 1D, box K1 = 1/(2R);
 *                                              "2d" = beam x beam 2D, box K2 = 1/(pi R^2)
 *   radius                 metres > 0  2 pixel footprints at the median depth the camera
 *                                              sees, surfaces or medium (default_radius)   R_1
 *   alpha                  (0, 1)      2/3     shrinking rate (Eq. 20)
 *   time_bandwidth         ns >= 0     2 film bins (photon_points: 1; photon_beams: 0)
 *                                              T_1, half-width of a temporal box kernel
 *                                              (K_T = 1/(2T) on [t - T, t + T]); 0 = histogram
 *   beta_t                 [0, 1)      1/2 with a temporal kernel, else 0
 *                                              the shrinking share of T; R gets 1 - beta_t
 *   temporal_kernel        string      "box"   K_T: "box" or "epanechnikov" (with time_bandwidth)
 *   footprint              string      "exponential"  2D kernel: the chord's time distribution,
 *                                              exact ("exponential") or uniform (Eq. 16)
 *   progressive            bool        true    shrink R (and T) after every iteration
 *   long_beams             bool        false   beams to the next surface (else to the next
 *                                              sampled scattering vertex)
 *   surface_photons        bool        true    the first diffuse surface a camera path meets:
 *                                              direct light by NEE (nee.c) plus photons left
 *                                              after a specular or medium event (2D kernel
 *                                              1/(pi R_s^2)); false: diffuse surfaces are black
 *   surface_radius         metres > 0  radius  R_s,1 (shrinks with beta_R / 2)
 *   surface_kernel         string      "epanechnikov"  surface photons' 2D kernel, or "box"
 *   camera_rays            string      "long"  "long": camera segments gather all the way
 *                                              to the surface (weight Tr); "short": to a
 *                                              free flight drawn per segment (weight
 *                                              Tr / P(flight > s), unbiased; the path ends
 *                                              there)
 *   final_gathering        bool        false   one diffuse bounce from the camera path's
 *                                              first diffuse vertex (NEE there, and only
 *                                              the photons of purely specular paths, the
 *                                              caustics); the beams along the gather ray
 *                                              and NEE plus all photons at its next
 *                                              diffuse vertex take the rest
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
 * boundaries) and end at the first diffuse surface, where next-event estimation (the path
 * tracer's, nee.c; no MIS, the path ends there) adds direct light at its exact time and
 * the surface photons within R_s, left only by light that met a specular or medium
 * event, add f_r Phi_p / (pi R_s^2) (progressive photon mapping); area lights seen
 * through the chain are added. Along every medium segment [0, s_surface) each beam of the same medium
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
 * camera part. The 2D kernel integrates along the ray's chord through each beam's
 * cylinder instead (Eq. 10, 15-16); photon_points store scattering vertices as
 * zero-length beams and gather them with the point x beam 2D kernel. Final gathering
 * (final_gathering): see the key; no light is counted twice (area lights hit by the gather
 * ray are left out: NEE or the caustic photons at the first vertex took them).
 *
 * The nlos camera (camera/nlos.h): its path is the sensor point on the wall (NEE and the
 * surface photons there). A confocal scan has its laser at each scan point, so each scan
 * point traces photons_per_iteration light paths of its own per iteration and only its
 * own sensor point gathers them (confocal_photons.c, in place of the photon pass, BVH and
 * camera pass here).
 * Files: this one is the settings and the progressive driver of the three methods; the
 * camera paths are camera_path.c, and each kernel is one file in kernels/ behind
 * kernels/kernel.h (beam_beam_1d.c, beam_beam_2d.c, point_beam_2d.c,
 * surface_photon_2d.c), chosen from the table in kernels/kernels.c. */
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "camera/nlos.h"
#include "core/params.h"
#include "core/status.h"
#include "film/film.h"
#include "film/temporal.h"
#include "integrators/camera_path.h"
#include "integrators/confocal_photons.h"
#include "integrators/integrator.h"
#include "integrators/kernels/kernel.h"
#include "photons/beam_bvh.h"
#include "photons/photon_tracer.h"
#include "photons/progressive.h"
#include "photons/time_window.h"
#include "photons/surface_photons.h"
#include "scene/scene.h"

/* The three methods that share this driver and the camera paths of camera_path.c. */
enum pb_method {
    PB_PROGRESSIVE, /* progressive_photon_beams (Marco et al. 2019) */
    PB_CLASSIC,     /* photon_beams: non-progressive, 2D, fixed radius (Marco et al. 2017) */
    PB_POINTS,      /* photon_points: progressive volumetric photon points, space-time kernel */
};

/* Parsed once, at scene load (parse_method), and kept as scene->integrator.settings. */
struct pb_settings {
    enum pb_method method;
    int iterations, photons, spp;
    double radius, surface_radius, alpha, time_bandwidth, beta_t;
    int progressive, long_beams, surface_photons, final_gathering;
    const struct estimator_kernel *kernel;  /* the medium kernel (kernels/kernel.h) */
    const struct estimator_kernel *surface; /* the surface photon kernel */
    int footprint_exact;          /* 2D kernel: 1 = exponential time footprint, 0 = uniform (Eq. 16) */
    int short_rays;               /* camera rays end at a sampled free flight ("camera_rays") */
    enum temporal_kernel tkernel; /* K_T of Eq. 18 when time_bandwidth > 0 */
    int surface_smooth;           /* surface photons: 2D Epanechnikov kernel (else box) */
    /* how the defaults were derived from the scene, for meta.json */
    const char *radius_from;      /* "scene" (the key), or default_radius's "surfaces", "medium", "bounds" */
    double radius_depth;          /* default_radius's median depth (metres); 0 with the key */
    double time_bandwidth_bins;   /* the default T_1 in film bins; 0 with the key or no film window */
};

static const char *const keys[] = {"iterations", "photons_per_iteration", "spp_per_iteration", "kernel",
                                   "radius", "alpha", "time_bandwidth", "beta_t", "progressive",
                                   "long_beams", "surface_photons", "surface_radius", "temporal_kernel",
                                   "footprint", "surface_kernel", "camera_rays", "final_gathering", NULL};

static const char *const point_keys[] = {"iterations", "photons_per_iteration", "spp_per_iteration", "radius",
                                         "alpha", "time_bandwidth", "beta_t", "progressive", "surface_photons",
                                         "surface_radius", "temporal_kernel", "surface_kernel", "camera_rays",
                                         "final_gathering", NULL};

/* The default radius R_1 (metres), from what the camera sees: RADIUS_PIXELS times the
 * footprint of one pixel at the median depth seen by a 9 x 9 grid of camera rays. A ray's
 * depth is the distance to the first surface it meets, at most the distance at which a
 * footprint of RADIUS_PIXELS would be 1% of the bounds diagonal (a big floor far from the
 * action, pumpkin, does not inflate R); a ray that meets no surface counts, when the
 * camera sits in a scattering medium, the medium depth below, else the (capped) bounds
 * diagonal. A blur below a few pixels cannot be seen.
 * The medium depth (beyond the paper): how far the ray sees into the medium, its
 * distance to the closest approach of the nearest point or spot light (where the
 * in-scattered radiance peaks), at most MEDIUM_DEPTH_MFP mean free paths (channel mean of
 * sigma_t; the transmittance is then e^-2). In an unbounded medium the bounds are only
 * the camera and the lights, so the 1% cap would otherwise pick R. */
#define RADIUS_PIXELS 2.0
#define MEDIUM_DEPTH_MFP 2.0
struct radius_choice {
    double radius, depth; /* R_1 and the median depth it came from (metres) */
    const char *from;     /* "surfaces", "medium" or "bounds": what the median ray saw */
};

struct depth_sample {
    double d;
    int kind; /* 0 surface, 1 medium, 2 bounds */
};

static int cmp_depth(const void *a, const void *b)
{
    double x = ((const struct depth_sample *)a)->d, y = ((const struct depth_sample *)b)->d;
    return (x > y) - (x < y);
}

/* The medium depth of the camera ray o + s w (INFINITY in vacuum or a clear medium). */
static double medium_depth(const struct ptpb_scene *s, vec3 o, vec3 w)
{
    if (s->camera.medium < 0)
        return INFINITY;
    const struct medium *m = &s->media[s->camera.medium];
    double sigma_t = rgb_avg(medium_majorant(m));
    if (!(sigma_t > 0))
        return INFINITY;
    double depth = MEDIUM_DEPTH_MFP / sigma_t, best = INFINITY;
    for (int i = 0; i < s->n_lights; i++) {
        const struct light *l = &s->lights[i];
        if (l->type == LIGHT_AREA)
            continue;
        vec3 d = v3_sub(l->position, o);
        double along = v3_dot(d, w), miss = v3_length(v3_sub(d, v3_scale(w, along)));
        if (along > 0 && miss < best) {
            best = miss;
            depth = fmin(along, MEDIUM_DEPTH_MFP / sigma_t);
        }
    }
    return depth;
}

static struct radius_choice default_radius(const struct ptpb_scene *s)
{
    struct radius_choice rc = {0.01, 0.0, "bounds"};
    const struct nlos_camera *wall = s->camera.nlos;
    if (wall) /* the nlos camera gathers on the wall: one grid cell */
        return (struct radius_choice){fmax(wall->size[0] / wall->res[0], wall->size[1] / wall->res[1]), 0.0,
                                      "nlos_grid"};
    double diag = bbox_diagonal(s->bounds);
    const struct camera *cam = &s->camera;
    /* the angle one pixel spans at the image centre */
    int cx = cam->width / 2, cy = cam->height / 2;
    vec3 a = camera_ray_dir(cam, cx, cy, 0.0, 0.5), b = camera_ray_dir(cam, cx, cy, 1.0, 0.5);
    double pixel_angle = v3_length(v3_sub(a, b));
    if (!(pixel_angle > 0))
        return rc;
    double cap = diag > 0 ? 0.01 * diag / (RADIUS_PIXELS * pixel_angle) : INFINITY;
    struct depth_sample d[81];
    int n = 0;
    for (int j = 0; j < 9; j++)
        for (int i = 0; i < 9; i++) {
            int px = (int)((i + 0.5) / 9.0 * cam->width), py = (int)((j + 0.5) / 9.0 * cam->height);
            vec3 w = camera_ray_dir(cam, px, py, 0.5, 0.5);
            struct hit h;
            double md = medium_depth(s, cam->position, w);
            if (geometry_intersect(s->geometry, cam->position, w, 0.0, INFINITY, &h))
                d[n++] = (struct depth_sample){fmin(h.t, cap), 0};
            else if (isfinite(md))
                d[n++] = (struct depth_sample){md, 1};
            else
                d[n++] = (struct depth_sample){fmin(diag, cap), 2};
        }
    qsort(d, (size_t)n, sizeof *d, cmp_depth);
    static const char *const kinds[] = {"surfaces", "medium", "bounds"};
    double r = RADIUS_PIXELS * d[n / 2].d * pixel_angle;
    if (r > 0 && isfinite(r))
        rc = (struct radius_choice){r, d[n / 2].d, kinds[d[n / 2].kind]};
    return rc;
}

/* The default T_1, in film bins: the space-time kernel of Eq. 18 (with beta_t = 1/2, the
 * optimum of Eq. 25). progressive_photon_beams: two bins (at equal time on
 * bench/scenes/media_only.json, 20 s, R_1 2.5 cm: MSE 2.3e-9 with one bin, 1.8e-9 with
 * two, 5.5e-9 with the histogram; docs/convergence.md); photon_points: one bin;
 * photon_beams (the non-progressive 2017 method): none, the histogram. */
static double default_bandwidth_bins(enum pb_method method)
{
    return method == PB_PROGRESSIVE ? 2.0 : method == PB_POINTS ? 1.0 : 0.0;
}

/* PB_CLASSIC: the same keys, with the 2D kernel, the uniform footprint and a fixed radius
 * by default. PB_POINTS: no kernel, footprint or long_beams. The temporal kernel is on by
 * default for the progressive methods (T_1 = default_bandwidth_bins film bins). */
static const char *const method_names[] = {"progressive_photon_beams", "photon_beams", "photon_points"};

static ptpb_status parse_settings(const struct ptpb_scene *s, enum pb_method method, struct pb_settings *o)
{
    struct params p;
    const char *kernel = "points", *footprint = "exponential";
    int classic = method == PB_CLASSIC, points = method == PB_POINTS;
    params_init(&p, s->integrator.json, s->path, "integrator");
    const struct transient_settings *ts = &s->transient;
    double bin_ns = ts->enabled && ts->bins > 0 ? (ts->t_max_ns - ts->t_min_ns) / ts->bins : 0.0;
    ptpb_status st;
    o->method = method;
    o->long_beams = 0;
    struct radius_choice rc = {0.0, 0.0, "scene"};
    if (!params_has(&p, "radius"))
        rc = default_radius(s);
    o->radius_from = rc.from;
    o->radius_depth = rc.depth;
    o->time_bandwidth_bins = params_has(&p, "time_bandwidth") || !(bin_ns > 0) ? 0.0 : default_bandwidth_bins(method);
    /* with renderer.timeout, the default is to iterate until the timeout (equal time) */
    int until_timeout = s->renderer.timeout_s > 0 && !params_has(&p, "iterations");
    if ((st = params_int(&p, "iterations", until_timeout ? INT_MAX : 16, 1, &o->iterations)) ||
        (st = params_int(&p, "photons_per_iteration", 10000, 1, &o->photons)) ||
        (st = params_int(&p, "spp_per_iteration", 1, 1, &o->spp)) ||
        (!points && (st = params_string(&p, "kernel", classic ? "2d" : "1d", &kernel))) ||
        (!points && (st = params_string(&p, "footprint", classic ? "uniform" : "exponential", &footprint))) ||
        (st = params_double(&p, "radius", rc.radius, &o->radius)) ||
        (st = params_double(&p, "alpha", 2.0 / 3.0, &o->alpha)) ||
        (st = params_double_min(&p, "time_bandwidth", o->time_bandwidth_bins * bin_ns, 0.0, &o->time_bandwidth)) ||
        (st = params_double(&p, "beta_t", o->time_bandwidth > 0 ? 0.5 : 0.0, &o->beta_t)) ||
        (st = params_bool(&p, "progressive", !classic, &o->progressive)) ||
        (!points && (st = params_bool(&p, "long_beams", 0, &o->long_beams))) ||
        (st = params_bool(&p, "surface_photons", 1, &o->surface_photons)) ||
        (st = params_bool(&p, "final_gathering", 0, &o->final_gathering)) ||
        (st = params_double(&p, "surface_radius", o->radius, &o->surface_radius)))
        return st;
    const char *tk, *sk, *cr;
    if ((st = params_string(&p, "temporal_kernel", "box", &tk)) != PTPB_OK ||
        (st = params_string(&p, "surface_kernel", "epanechnikov", &sk)) != PTPB_OK ||
        (st = params_string(&p, "camera_rays", "long", &cr)) != PTPB_OK)
        return st;
    o->short_rays = strcmp(cr, "short") == 0;
    if (!o->short_rays && strcmp(cr, "long") != 0)
        return params_error(&p, "camera_rays", "expected \"long\" or \"short\", got \"%s\"", cr);
    o->surface_smooth = strcmp(sk, "epanechnikov") == 0;
    if (!o->surface_smooth && strcmp(sk, "box") != 0)
        return params_error(&p, "surface_kernel", "expected \"epanechnikov\" or \"box\", got \"%s\"", sk);
    if (!temporal_kernel_parse(tk, &o->tkernel))
        return params_error(&p, "temporal_kernel", "expected \"box\" or \"epanechnikov\", got \"%s\"", tk);
    /* photon points: the point kernel; else a beam x beam kernel named by "kernel" */
    o->kernel = estimator_kernel_find(kernel);
    o->surface = estimator_kernel_find("surface");
    if (!o->kernel || o->kernel->domain != ESTIMATOR_MEDIUM || o->kernel->points != points)
        return params_error(&p, "kernel", "expected \"1d\" or \"2d\" (beam x beam), got \"%s\"", kernel);
    o->footprint_exact = strcmp(footprint, "exponential") == 0;
    if (!o->footprint_exact && strcmp(footprint, "uniform") != 0)
        return params_error(&p, "footprint", "expected \"exponential\" or \"uniform\", got \"%s\"", footprint);
    if (o->short_rays && o->kernel->query == BEAM_QUERY_CHORD && !o->footprint_exact)
        return params_error(&p, "camera_rays",
                            "short camera rays need the exponential footprint with the 2d kernel, got \"uniform\"");
    /* short beams and short camera rays divide a transmittance by the probability of
     * reaching it: in a grid both come from one tracker only when the extinction is grey */
    for (int i = 0; i < s->n_media; i++) {
        const struct medium *m = &s->media[i];
        if (medium_closed_form(m) || medium_grey_extinction(m))
            continue;
        if (o->short_rays)
            return params_error(&p, "camera_rays", "short camera rays need a grey sigma_t in grid medium \"%s\"",
                                m->name);
        if (!points && !o->long_beams)
            return params_error(&p, "long_beams",
                                "grid medium \"%s\" has a coloured sigma_t: short beams need a grey one (set "
                                "long_beams or make sigma_t grey and colour the albedo)",
                                m->name);
    }
    if (!(o->radius > 0))
        return params_error(&p, "radius", "must be > 0 metres, got %g", o->radius);
    if (!(o->surface_radius > 0))
        return params_error(&p, "surface_radius", "must be > 0 metres, got %g", o->surface_radius);
    if (!(o->alpha > 0 && o->alpha < 1))
        return params_error(&p, "alpha", "must lie in (0, 1), got %g", o->alpha);
    /* sample indices (iteration x spp_per_iteration) are ints */
    if ((long long)o->iterations * o->spp > INT_MAX) {
        if (!until_timeout)
            return params_error(&p, "iterations", "iterations x spp_per_iteration = %lld exceeds 2^31 - 1 samples",
                                (long long)o->iterations * o->spp);
        o->iterations = INT_MAX / o->spp;
    }
    if (!(o->beta_t >= 0 && o->beta_t < 1))
        return params_error(&p, "beta_t", "must lie in [0, 1), got %g", o->beta_t);
    return PTPB_OK;
}

/* ---------------------------------------------------------------- the progressive driver */


/* The effective settings, for meta.json's "method_settings" (units in the keys). */
static void record_settings(struct ptpb_film *film, const struct ptpb_scene *s, const struct pb_settings *set,
                            double beta_r, double beta_t)
{
    film_setting_string(film, "method", method_names[set->method]);
    /* 0 = until renderer.timeout */
    film_setting_number(film, "iterations", set->iterations == INT_MAX ? 0 : set->iterations);
    film_setting_number(film, "photons_per_iteration", set->photons);
    film_setting_number(film, "spp_per_iteration", set->spp);
    film_setting_string(film, "kernel", set->kernel->key);
    film_setting_string(film, "estimator", set->kernel->name);
    if (!set->kernel->points)
        film_setting_bool(film, "long_beams", set->long_beams);
    if (set->kernel->query == BEAM_QUERY_CHORD)
        film_setting_string(film, "footprint", set->footprint_exact ? "exponential" : "uniform");
    film_setting_string(film, "camera_rays", set->short_rays ? "short" : "long");
    film_setting_number(film, "radius_m", set->radius);
    /* the derived defaults: R_1 = RADIUS_PIXELS pixel footprints at radius_depth_m, as seen
     * by the median camera ray ("surfaces", "medium" or "bounds"); "scene" = the key */
    film_setting_string(film, "radius_from", set->radius_from);
    if (set->radius_depth > 0) {
        film_setting_number(film, "radius_depth_m", set->radius_depth);
        film_setting_number(film, "radius_pixels", RADIUS_PIXELS);
    }
    film_setting_bool(film, "surface_photons", set->surface_photons);
    film_setting_number(film, "surface_radius_m", set->surface_radius);
    film_setting_string(film, "surface_kernel", set->surface_smooth ? "epanechnikov" : "box");
    film_setting_bool(film, "final_gathering", set->final_gathering);
    film_setting_number(film, "time_bandwidth_ns", set->time_bandwidth);
    /* the default T_1 in film bins (0: the key, or no film window) */
    film_setting_number(film, "time_bandwidth_bins", set->time_bandwidth_bins);
    film_setting_string(film, "temporal_kernel",
                        set->time_bandwidth > 0 ? temporal_kernel_name(set->tkernel) : "histogram");
    film_setting_number(film, "alpha", set->alpha);
    film_setting_number(film, "beta_r", beta_r);
    film_setting_number(film, "beta_t", beta_t);
    film_setting_bool(film, "progressive", set->progressive);
    film_setting_number(film, "max_bounces", s->integrator.max_bounces);
    film_setting_number(film, "rr_depth", s->integrator.rr_depth);
}

static ptpb_status render(struct ptpb_scene *s, struct ptpb_film *film, const struct render_context *ctx)
{
    const struct pb_settings *set = s->integrator.settings;
    ptpb_status st;
    /* The time cuts (photons/time_window.h): light paths end at the kernel's widest reach
     * past the window, beams keep only the part that can land in it, camera segments end
     * where nothing can. The 2D kernel's uniform footprint (Eq. 16) spreads a chord's
     * integral over the chord's whole time range, so cutting a chord would move light in
     * time: there beams are kept or dropped whole and neither beams nor camera segments
     * are cut. */
    int cut_chords = !(set->kernel->query == BEAM_QUERY_CHORD && !set->footprint_exact);
    struct time_window win;
    /* unwarped, the camera adds no time before its first diffuse vertex; after a final
     * gathering bounce it does, so then no lower cut (time_window.h) */
    time_window_init(&win, s, film->windowed, film->t_min_ns, film->t_max_ns, film->unwarp && !set->final_gathering,
                     set->time_bandwidth, !cut_chords);
    struct photon_settings ps = {set->photons, s->integrator.max_bounces, s->integrator.rr_depth, set->long_beams,
                                 set->surface_photons, film->seed,
                                 film->windowed && cut_chords ? film->t_max_ns + set->time_bandwidth : INFINITY,
                                 set->kernel->points};
    struct photon_tracer pt;
    if ((st = photon_tracer_init(&pt, s, &ps)) != PTPB_OK)
        return st;
    pt.window = &win; /* beams that cannot meet the window are not stored */
    pt.no_beams = s->camera.nlos != NULL; /* nor any where no camera segment gathers them */
    struct beam_bvh bvh;
    beam_bvh_init(&bvh);
    struct photon_grid grid;
    photon_grid_init(&grid);
    /* a confocal nlos scan: light paths per scan point (confocal_photons.c) */
    struct confocal_photons confocal = {0};
    int is_confocal = s->camera.nlos && s->camera.nlos->scan == NLOS_CONFOCAL;
    if (is_confocal && (st = confocal_photons_init(&confocal, &pt, s, ctx)) != PTPB_OK) {
        photon_tracer_fini(&pt);
        return st;
    }
    struct progressive sched, sched_s;
    double beta_t = set->time_bandwidth > 0 ? set->beta_t : 0.0;
    /* variance per iteration ~ 1/R (1D) or 1/R^2 (2D): R^dim shrinks as (i + alpha)/(i + 1) */
    double beta_r = estimator_kernel_beta_r(set->kernel, beta_t);
    progressive_init(&sched, set->radius, set->time_bandwidth, set->alpha, beta_r, beta_t);
    record_settings(film, s, set, beta_r, beta_t);
    if (is_confocal) /* photons_per_iteration light paths from each scan point's spot */
        film_setting_number(film, "light_paths_per_iteration",
                            (double)set->photons * s->camera.nlos->res[0] * s->camera.nlos->res[1]);
    /* the 2D surface kernel: R_s^2 takes the share of R */
    double beta_r_s = estimator_kernel_beta_r(set->surface, beta_t);
    progressive_init(&sched_s, set->surface_radius, 0.0, set->alpha, beta_r_s, 0.0);
    struct cam base = {s, film, &bvh, set->surface_photons ? &grid : NULL, set->radius, set->surface_radius,
                       set->surface_smooth, set->time_bandwidth, set->tkernel, set->kernel, set->surface,
                       set->footprint_exact, set->long_beams, film->unwarp, s->integrator.max_bounces,
                       s->integrator.rr_depth, INFINITY, 0, 0, 0, NULL, set->surface_photons,
                       set->final_gathering};
    film->has_schedule = 1;
    film->schedule[0] = set->radius;
    film->schedule[1] = set->time_bandwidth;
    film->schedule[2] = set->alpha;
    film->schedule[3] = set->progressive ? beta_r : 0.0;
    film->schedule[4] = set->progressive ? beta_t : 0.0;
    if ((st = render_units_begin(ctx, film, set->iterations, "iterations")) != PTPB_OK)
        goto out;
    /* Iterations ctx->start_unit .. in rounds over the ranks (ptpb_work): iteration it is
     * the photons of (seed, it), the camera samples [it spp, (it + 1) spp) and the
     * schedule's R_it, T_it, reached by advancing it from iteration 1 as always. */
    struct progress prog;
    int64_t rounds = render_rounds(ctx, set->iterations, 1), at = 0;
    progress_begin(&prog, (double)rounds, "iterations", ctx->progress);
    int stop = 0, done = 0;
    for (int64_t j = 0; j < rounds && !stop; j++) {
        int64_t slot = render_slot(ctx, j, set->iterations, 1);
        int stopped = 0, partial = 0;
        if (slot >= 0 && render_should_stop(ctx))
            stopped = 1;
        else if (slot >= 0) {
            int it = (int)slot;
            for (; set->progressive && at < it; at++) {
                progressive_advance(&sched);
                progressive_advance(&sched_s);
            }
            time_window_set_bandwidth(&win, sched.T);
            base.R = sched.R;
            base.R_s = sched_s.R;
            base.T = sched.T;
            base.camera_opl_max = film->unwarp || !cut_chords ? INFINITY : win.camera_opl_hi;
            base.short_rays = set->short_rays;
            if (is_confocal) {
                /* each scan point's photons, traced and gathered point by point */
                stopped = partial = confocal_photons_pass(&confocal, &base, it, set->spp, &st);
                if (st != PTPB_OK)
                    break;
            } else {
                if ((st = photon_tracer_run(&pt, s, it, ctx->threads)) != PTPB_OK)
                    break;
                /* an nlos camera's path is its wall point: no segment gathers beams */
                if (!s->camera.nlos && (st = beam_bvh_build_spans(&bvh, pt.beams.beams, pt.beams.n, sched.R,
                                                                  ctx->threads, time_window_span, &win)) != PTPB_OK)
                    break;
                if ((st = photon_grid_build(&grid, pt.photons.photons, pt.photons.n, sched_s.R)) != PTPB_OK)
                    break;
                /* a stop inside the pass leaves part of this iteration in the film */
                stopped = partial = camera_path_pass(&base, ctx, it * set->spp, (it + 1) * set->spp);
            }
            if (!stopped) {
                film->units_done++;
                render_iteration_done(ctx, film, it + 1);
                done++;
            }
        }
        stop = render_round_end(ctx, film, stopped, partial, &st);
        progress_update(&prog, done);
    }
    progress_end(&prog, done);
    film_setting_number(film, "iterations_done", (double)film->units_done);
    if (is_confocal) /* the surface photons that landed within R_s of their own scan point */
        film_setting_number(film, "photons_kept", confocal_photons_kept(&confocal));
out:
    beam_bvh_fini(&bvh);
    photon_grid_fini(&grid);
    confocal_photons_fini(&confocal);
    photon_tracer_fini(&pt);
    return st;
}

/* The scene loader's hook (integrator_desc.parse): the settings of one method, once. */
static ptpb_status parse_method(const struct ptpb_scene *s, enum pb_method method, void **out)
{
    struct pb_settings *o = malloc(sizeof *o);
    if (!o)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", s->path);
    ptpb_status st = parse_settings(s, method, o);
    if (st != PTPB_OK) {
        free(o);
        return st;
    }
    *out = o;
    return PTPB_OK;
}

static ptpb_status parse_progressive(const struct ptpb_scene *s, void **out)
{
    return parse_method(s, PB_PROGRESSIVE, out);
}

static ptpb_status parse_classic(const struct ptpb_scene *s, void **out) { return parse_method(s, PB_CLASSIC, out); }

static ptpb_status parse_points(const struct ptpb_scene *s, void **out) { return parse_method(s, PB_POINTS, out); }

const struct integrator_desc integrator_progressive_photon_beams = {
    "progressive_photon_beams",
    "progressive transient photon beams, beam x beam 1D or 2D (Marco et al. 2019)",
    keys,
    render,
    parse_progressive,
};

const struct integrator_desc integrator_photon_beams = {
    "photon_beams",
    "non-progressive transient photon beams, beam x beam 2D, fixed radius (Marco et al. 2017)",
    keys,
    render,
    parse_classic,
};

const struct integrator_desc integrator_photon_points = {
    "photon_points",
    "progressive transient volumetric photon points, point x beam 2D with a temporal kernel (baseline)",
    point_keys,
    render,
    parse_points,
};
