/* test_photon_beams.c - progressive transient photon beams (progressive_photon_beams):
 * - the radius schedule against its closed form R_j = R_1 (j alpha B(alpha, j))^(-beta)
 *   (App. C), to 1e-9;
 * - film_deposit_box (temporal box kernel) against point deposits, for every profile;
 * - the arenas (beams, BVH) do not grow with the iterations for a fixed photon count;
 * - the same image whatever the thread count;
 * - single scattering in an infinite homogeneous chromatic medium lit by a point light
 *   (the scene of test_single_scatter.c, max_bounces 1): pulse, continuous and Gaussian
 *   emission, warped and unwarped, eta 1 and 1.33, short and long beams: the estimate
 *   summed over pixels per time bin and over time per pixel agrees with a closed-form
 *   quadrature reference within 5 standard errors (of those sums, formed per run, across
 *   independent runs) plus the quadrature error plus the kernel bias. The kernel bias
 *   grows as R^2; it is measured from renders at 4 R (bias(R) = bias(4R) / 16) and
 *   reported. Bins that only a handful of beams reach in every run (the far tail of the
 *   unwarped profile) get an absolute floor of 1e-4 of the brightest bin.
 * - the same for photon_points (point x beam 2D over photon points, histogram and
 *   temporal kernels) and the 2D kernel's exponential and uniform time footprints, with
 *   and without a temporal kernel;
 * - the 2D chord's exponential sampling against the closed form of its time footprint;
 * - BVH queries (1D beams and points) against brute force.
 * PTPB_QUICK=1 (the sanitizer build): fewer runs, tolerances from the same statistics,
 * and each code path once: cases that differ from a kept one only in a combination of
 * settings the kept cases already cover are skipped (see full_only()). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "core/rng.h"
#include "core/sampling.h"
#include "core/units.h"
#include "film/film.h"
#include "film/temporal.h"
#include "integrators/integrator.h"
#include "lights/light.h"
#include "media/medium.h"
#include "photons/beam_bvh.h"
#include "photons/chord.h"
#include "photons/photon_tracer.h"
#include "photons/progressive.h"
#include "physics_util.h"
#include "scene/scene.h"

static const char *scene_fmt =
    "{\"media\": [{\"name\": \"m\", \"type\": \"homogeneous\", \"sigma_s\": [0.5, 0.8, 0.3],"
    " \"sigma_a\": [0.1, 0.05, 0.2], \"ior\": %g, \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.3}}],"
    " \"primitives\": [{\"type\": \"point\", \"position\": [0.6, 0.1, 1.5], \"emission\": [1, 2, 3], \"medium\": \"m\","
    "   \"emission_profile\": %s}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [4, 3], \"fov\": 20, \"medium\": \"m\","
    "   \"transform\": {\"position\": [0, 0, 0], \"look_at\": [0, 0, 1], \"up\": [0, 1, 0]}},"
    " \"integrator\": %s,"
    " \"renderer\": {\"seed\": 1, \"threads\": %d},"
    " \"transient\": {\"t_min\": 2, \"t_max\": 30, \"bins\": 56, \"unwarp\": %s}}";

struct config {
    double eta;
    int iterations, photons, spp;
    double radius;
    int long_beams, threads, unwarp;
    double time_bandwidth; /* ns; 0 = histogram (then the radius shrinks progressively) */
    int kernel2d;
};

/* The method of the cases: progressive_photon_beams, "photon_beams" (non-progressive,
 * Marco et al. 2017) or "photon_points"; the temporal kernel of the cases with a time
 * bandwidth; the 2D kernel's time footprint. */
enum { METHOD_BEAMS, METHOD_CLASSIC, METHOD_POINTS };
static int case_method = METHOD_BEAMS;
static enum temporal_kernel case_kernel = TEMPORAL_BOX;
static const char *case_footprint = "exponential";
static const char *case_profile = "{\"type\": \"pulse\"}";
static int case_bounces = 1; /* max_bounces: 1 = single scattering (the closed form) */

/* The scene's JSON for a configuration. A time bandwidth fixes R and T (no shrinking). */
static void scene_json(const struct config *c, char *json, size_t size)
{
    char integ[1024];
    const char *tk = case_kernel == TEMPORAL_EPANECHNIKOV ? "epanechnikov" : "box";
    const char *progressive = c->time_bandwidth > 0 ? "false" : "true";
    if (case_method == METHOD_POINTS)
        snprintf(integ, sizeof integ,
                 "{\"type\": \"photon_points\", \"max_bounces\": %d, \"iterations\": %d, \"photons_per_iteration\": %d,"
                 " \"spp_per_iteration\": %d, \"radius\": %g, \"time_bandwidth\": %g, \"progressive\": %s,"
                 " \"temporal_kernel\": \"%s\"}",
                 case_bounces, c->iterations, c->photons, c->spp, c->radius, c->time_bandwidth, progressive, tk);
    else
        snprintf(integ, sizeof integ,
                 "{\"type\": \"%s\", \"max_bounces\": %d, \"iterations\": %d, \"photons_per_iteration\": %d,"
                 " \"spp_per_iteration\": %d, \"radius\": %g, \"long_beams\": %s, \"time_bandwidth\": %g,"
                 " \"progressive\": %s, \"kernel\": \"%s\", \"temporal_kernel\": \"%s\", \"footprint\": \"%s\"}",
                 case_method == METHOD_CLASSIC ? "photon_beams" : "progressive_photon_beams", case_bounces,
                 c->iterations, c->photons,
                 c->spp, c->radius, c->long_beams ? "true" : "false", c->time_bandwidth, progressive,
                 c->kernel2d ? "2d" : "1d", tk, case_footprint);
    snprintf(json, size, scene_fmt, c->eta, case_profile, integ, c->threads, c->unwarp ? "true" : "false");
}

static ptpb_scene *load(const struct config *c)
{
    char json[4096];
    scene_json(c, json, sizeof json);
    return phys_load(json, NULL, 0);
}

/* ---------------------------------------------------------------- schedule */

static double closed_form(double x1, double alpha, double beta, int j)
{
    double log_jab = log((double)j) + log(alpha) + lgamma(alpha) + lgamma((double)j) - lgamma(alpha + j);
    return x1 * exp(-beta * log_jab);
}

static void test_schedule(void)
{
    const double alphas[] = {2.0 / 3.0, 0.5, 0.8};
    const double betas[] = {1.0, 0.5, 0.25};
    double worst = 0;
    for (int a = 0; a < 3; a++) {
        struct progressive p;
        progressive_init(&p, 0.05, 0.2, alphas[a], betas[a], 1.0 - betas[a]);
        for (int j = 1; j <= 5000; j++) {
            double r = closed_form(0.05, alphas[a], betas[a], j), t = closed_form(0.2, alphas[a], 1.0 - betas[a], j);
            worst = fmax(worst, fmax(fabs(p.R / r - 1), fabs(p.T / t - 1)));
            if (j == 5000) {
                CHECK(p.iteration == 5000);
                CHECK(p.R < r * (1 + 1e-9) && p.R > r * (1 - 1e-9));
            }
            progressive_advance(&p);
        }
    }
    printf("schedule: worst relative difference from the closed form over 5000 iterations: %.3g\n", worst);
    CHECK(worst < 1e-9);
}

/* ---------------------------------------------------------------- film_deposit_box */

/* The box deposit equals the average of point deposits over the box (midpoint rule,
 * summed in double; its error is about 1/n of a bin at each bin edge). */
static void test_film_box(void)
{
    struct transient_settings ts = {1, 2.0, 12.0, 20, 0};
    struct emission_profile profiles[3] = {{PROFILE_PULSE, 0.3, 0}, {PROFILE_GAUSSIAN, 0.5, 0.8},
                                           {PROFILE_CONTINUOUS, 0.2, 0}};
    double worst = 0, lo = 3.37, hi = 5.91;
    int n = 20000;
    for (int k = 0; k < 3; k++) {
        struct ptpb_film *a, *b;
        film_create(1, 1, &ts, &a);
        film_create(1, 1, &ts, &b);
        film_deposit_box(a, 0, 0, lo, hi, rgb_gray(1.0), &profiles[k]);
        double ref[20] = {0};
        for (int i = 0; i < n; i++) {
            memset(b->sums, 0, sizeof(double) * 3 * ts.bins);
            film_deposit(b, 0, 0, lo + (hi - lo) * (i + 0.5) / n, rgb_gray(1.0), &profiles[k]);
            for (int j = 0; j < ts.bins; j++)
                ref[j] += b->sums[3 * j] / (double)n;
        }
        for (int j = 0; j < ts.bins; j++)
            worst = fmax(worst, fabs(a->sums[3 * j] - ref[j]));
        CHECK_NEAR(a->steady[0], 1.0, 1e-12);
        ptpb_film_destroy(a);
        ptpb_film_destroy(b);
    }
    printf("film_deposit_box: worst bin difference from %d point deposits %.3g (pulse, gaussian, continuous)\n", n,
           worst);
    CHECK(worst < 1e-4);
}

/* ---------------------------------------------------------------- 2D time footprint */

/* The 2D kernel's chord (photons/chord.h): one exponential sample x per chord, weighted
 * f(x) / pdf(x), estimates the chord's integral and, binned by x (time is linear in x),
 * its exact time footprint: each of 10 equal parts of the chord gets its closed-form
 * share within 5 standard errors of N samples. The paper's uniform footprint (each part
 * gets a tenth) misses the closed form by many standard errors at these coefficients,
 * which is the temporal bias the exponential footprint removes. */
static void test_footprint(void)
{
    const rgb sigma = rgb_make(2.0, 3.0, 5.0);
    const double cs = 0.5, sb_a = 0.1, a = 0.2, len = 0.3;
    const int N = 200000, P = 10;
    double sum[3] = {0}, sum2[3] = {0}, part[10][3] = {{0}}, part2[10][3] = {{0}};
    rng r = rng_make(11, 0, 0);
    for (int i = 0; i < N; i++) {
        double pdf, x = chord_sample(sigma, cs, len, rng_uniform(&r), &pdf);
        CHECK(x >= 0 && x <= len && pdf > 0);
        int j = (int)(x / len * P);
        j = j < P ? j : P - 1;
        for (int k = 0; k < 3; k++) {
            double v = exp(-rgb_channel(sigma, k) * (sb_a + a + (1 + cs) * x)) / pdf;
            sum[k] += v, sum2[k] += v * v;
            part[j][k] += v, part2[j][k] += v * v;
        }
    }
    rgb total = chord_integral(sigma, cs, sb_a, a, len);
    double worst_z = 0, worst_uniform_z = 0;
    for (int k = 0; k < 3; k++) {
        double m = sum[k] / N, se = sqrt((sum2[k] / N - m * m) / N);
        CHECK(fabs(m - rgb_channel(total, k)) < 5 * se + 1e-12);
        for (int j = 0; j < P; j++) {
            double pm = part[j][k] / N, pse = sqrt((part2[j][k] / N - pm * pm) / N);
            /* closed form over [x0, x1] */
            double sg = rgb_channel(sigma, k), x0 = len * j / P, x1 = len * (j + 1) / P;
            double ref = exp(-sg * (sb_a + a)) * (exp(-sg * (1 + cs) * x0) - exp(-sg * (1 + cs) * x1)) / (sg * (1 + cs));
            worst_z = fmax(worst_z, fabs(pm - ref) / pse);
            worst_uniform_z = fmax(worst_uniform_z, fabs(rgb_channel(total, k) / P - ref) / pse);
        }
    }
    printf("2D footprint: exponential sampling, worst part %.2f standard errors from the closed form; the uniform "
           "footprint misses it by up to %.0f standard errors\n", worst_z, worst_uniform_z);
    CHECK(worst_z < 5.0);
    CHECK(worst_uniform_z > 20.0);
}

/* ---------------------------------------------------------------- BVH queries */

/* The BVH reports exactly the beams (1D: closest approach within R inside both segments;
 * points: within R of the ray segment) that a brute-force loop over all of them finds,
 * each once, for random beams, points and rays. */
struct bvh_count {
    int *hits;
    const struct beam *base;
};

static void count_hit(void *ctx, const struct beam_hit *h)
{
    struct bvh_count *k = ctx;
    (void)k->base;
    k->hits[h->index]++;
}

static void test_bvh_brute_force(void)
{
    enum { NB = 3000, NR = 300 };
    static struct beam beams[NB];
    static int hits[NB];
    rng r = rng_make(3, 1, 2);
    const double R = 0.04;
    int mismatches = 0, found[2] = {0, 0};
    for (int kind = 0; kind < 2; kind++) {
        for (int i = 0; i < NB; i++) {
            vec3 o = v3(rng_uniform(&r), rng_uniform(&r), rng_uniform(&r));
            vec3 d = sample_uniform_sphere(rng_uniform(&r), rng_uniform(&r));
            beams[i] = (struct beam){.o = o, .d = d, .length = kind ? 0.0 : 0.3 * rng_uniform(&r), .phi = rgb_gray(1),
                                     .dpdf = rgb_gray(1), .opl0 = 0, .eta = 1};
        }
        struct beam_bvh bvh;
        beam_bvh_init(&bvh);
        CHECK(beam_bvh_build(&bvh, beams, NB, R, 2) == PTPB_OK);
        for (int j = 0; j < NR; j++) {
            vec3 o = v3(-0.2 + 1.4 * rng_uniform(&r), -0.2 + 1.4 * rng_uniform(&r), -0.2);
            vec3 d = v3_normalize(v3(rng_uniform(&r) - 0.5, rng_uniform(&r) - 0.5, 1.0));
            double s_max = 0.5 + rng_uniform(&r);
            struct beam_query q = {o, d, s_max, 0, 10, kind ? BEAM_QUERY_POINT : BEAM_QUERY_1D};
            memset(hits, 0, sizeof hits);
            struct bvh_count k = {hits, beams};
            beam_bvh_query(&bvh, &q, count_hit, &k);
            for (int i = 0; i < NB; i++) {
                const struct beam *b = &beams[i];
                vec3 dd = v3_sub(b->o, o);
                int expect;
                if (kind) {
                    double s_r = v3_dot(dd, d);
                    expect = s_r >= 0 && s_r < s_max && v3_length2(v3_sub(dd, v3_scale(d, s_r))) <= R * R;
                } else {
                    vec3 c = v3_cross(d, b->d);
                    double sin2 = v3_length2(c), cw = v3_dot(d, b->d), dw = v3_dot(dd, d), db = v3_dot(dd, b->d);
                    double s_r = (dw - cw * db) / sin2, s_b = (cw * dw - db) / sin2;
                    expect = s_r >= 0 && s_r < s_max && s_b >= 0 && s_b < b->length &&
                             fabs(v3_dot(dd, c)) / sqrt(sin2) <= R;
                }
                found[kind] += expect;
                mismatches += hits[i] != expect;
            }
        }
        beam_bvh_fini(&bvh);
    }
    printf("BVH vs brute force: %d beam and %d point hits over %d rays, %d mismatches\n", found[0], found[1], NR,
           mismatches);
    CHECK(mismatches == 0);
    CHECK(found[0] > 100 && found[1] > 100);
}

/* ---------------------------------------------------------------- memory */

static void test_memory(void)
{
    struct config c = {1.0, 1, 2000, 1, 0.02, 0, 2, 0, 0, 0};
    ptpb_scene *s = load(&c);
    struct photon_settings ps = {2000, 1, 5, 0, 0, 7, 30.0, 0};
    struct photon_tracer pt;
    CHECK(photon_tracer_init(&pt, s, &ps) == PTPB_OK);
    struct beam_bvh bvh;
    beam_bvh_init(&bvh);
    size_t bytes_early = 0, bytes_max = 0, n_min = (size_t)-1, n_max = 0;
    for (int it = 0; it < 40; it++) {
        CHECK(photon_tracer_run(&pt, s, it, 2) == PTPB_OK);
        CHECK(beam_bvh_build(&bvh, pt.beams.beams, pt.beams.n, 0.02, 2) == PTPB_OK);
        size_t bytes = photon_tracer_bytes(&pt) + beam_bvh_bytes(&bvh);
        if (it == 3)
            bytes_early = bytes;
        if (bytes > bytes_max)
            bytes_max = bytes;
        n_min = pt.beams.n < n_min ? pt.beams.n : n_min;
        n_max = pt.beams.n > n_max ? pt.beams.n : n_max;
    }
    printf("memory: beams per iteration %zu .. %zu, arena bytes after 4 iterations %zu, max over 40 %zu\n", n_min,
           n_max, bytes_early, bytes_max);
    /* max_bounces 1 and a point light: exactly one beam per light path */
    CHECK(n_min == 2000 && n_max == 2000);
    CHECK(bytes_max == bytes_early);
    beam_bvh_fini(&bvh);
    photon_tracer_fini(&pt);
    ptpb_scene_destroy(s);
}

/* ---------------------------------------------------------------- determinism */

static ptpb_film *render_once(const struct config *c, uint64_t seed)
{
    ptpb_scene *s = load(c);
    ptpb_render_options o;
    ptpb_render_options_default(&o);
    o.seed_set = 1;
    o.seed = seed;
    ptpb_film *f = NULL;
    if (ptpb_render(s, &o, &f) != PTPB_OK) {
        fprintf(stderr, "render: %s\n", ptpb_error_message());
        exit(2);
    }
    ptpb_scene_destroy(s);
    return f;
}

static void test_threads(void)
{
    struct config c1 = {1.0, 3, 3000, 2, 0.03, 0, 1, 0, 0, 0}, c2 = c1;
    c2.threads = 2;
    ptpb_film *a = render_once(&c1, 5), *b = render_once(&c2, 5);
    int w, h, t;
    ptpb_film_dims(a, &w, &h, &t);
    size_t n = (size_t)w * h * t * 3;
    CHECK(memcmp(ptpb_film_data(a), ptpb_film_data(b), n * sizeof(float)) == 0);
    double sum = 0;
    for (size_t i = 0; i < n; i++)
        sum += ptpb_film_data(a)[i];
    printf("threads: 1 and 2 threads give the same film (sum %.6g)\n", sum);
    CHECK(sum > 0);
    CHECK(ptpb_film_samples(a) == 6);
    ptpb_film_destroy(a);
    ptpb_film_destroy(b);
}

/* Settings that parse but mean nothing valid fail at load time (the integrator's check
 * hook), with the file and the key in the message, and no scene is returned. */
static void test_bad_settings(void)
{
    const char *bad[][2] = {{"integrator.kernel=\"3d\"", "integrator.kernel"}, {"integrator.radius=-1", "radius"},
                            {"integrator.alpha=1.5", "alpha"}, {"integrator.beta_t=1", "beta_t"},
                            {"integrator.iterations=0", "iterations"},
                            {"integrator.footprint=\"gaussian\"", "integrator.footprint"}};
    struct config c = {1.0, 1, 100, 1, 0.02, 0, 1, 0, 0, 0};
    char json[4096], path[] = "/tmp/ptpb_badpb_XXXXXX.json";
    scene_json(&c, json, sizeof json);
    int fd = mkstemps(path, 5);
    FILE *fp = fdopen(fd, "w");
    fputs(json, fp);
    fclose(fp);
    for (int k = 0; k < 6; k++) {
        ptpb_scene *s = NULL;
        ptpb_error_clear();
        ptpb_status st = ptpb_scene_load(path, &bad[k][0], 1, NULL, &s);
        CHECK(st == PTPB_ERR_SCENE && s == NULL);
        CHECK(strstr(ptpb_error_message(), bad[k][1]) != NULL);
        CHECK(strstr(ptpb_error_message(), path) != NULL);
        ptpb_scene_destroy(s);
    }
    printf("bad settings: %s\n", ptpb_error_message());
    remove(path);
}

/* renderer.timeout stops between tiles and iterations; the film keeps what was done, and
 * the stop is a normal end (an equal-time render), not an interruption. */
static void test_timeout(void)
{
    struct config c = {1.0, 100000, 2000, 1, 0.02, 0, 0, 0, 0, 0};
    char json[4096];
    scene_json(&c, json, sizeof json);
    const char *ov[] = {"renderer.timeout=0.5"};
    ptpb_scene *s = phys_load(json, ov, 1);
    ptpb_render_options o;
    ptpb_render_options_default(&o);
    ptpb_film *f = NULL;
    CHECK(ptpb_render(s, &o, &f) == PTPB_OK);
    printf("timeout: %s (interrupted %d) after %.2f s with %llu samples per pixel\n", ptpb_film_stop_reason(f),
           ptpb_film_interrupted(f), ptpb_film_wall_seconds(f), (unsigned long long)ptpb_film_samples(f));
    CHECK(ptpb_film_interrupted(f) == 0);
    CHECK(ptpb_film_timed_out(f) == 1);
    CHECK(strcmp(ptpb_film_stop_reason(f), "timeout") == 0);
    CHECK(ptpb_film_wall_seconds(f) < 5.0);
    CHECK(ptpb_film_samples(f) > 0 && ptpb_film_samples(f) < 100000);
    ptpb_film_destroy(f);
    ptpb_scene_destroy(s);
}

/* ---------------------------------------------------------------- single scattering */

/* Closed-form single scattering (as in test_single_scatter.c): along a camera ray with
 * s = delta + D tan(theta), the integrand sigma_s f_p I exp(-sigma_t (s + r)) / D in theta,
 * midpoint rule, sub x sub rays per pixel, each sample deposited with the film's rules
 * (spread over [t - T, t + T] when T > 0). */
/* The closed form (physics_util.c), with the temporal box of half-width T when T > 0. */
static void reference(const struct ptpb_scene *s, int sub, int n, double T, double *out)
{
    struct phys_kernel k = {case_kernel, T, 0.0};
    phys_single_scatter_reference(s, sub, n, T > 0 ? &k : NULL, out);
}

/* Sums over pixels per (bin, channel) and over bins per (pixel, channel). */
struct sums {
    int nb, np;
    double *bin, *pix;
};

static void sums_of(const double *cells, int w, int h, int T, struct sums *o)
{
    o->nb = T * 3;
    o->np = w * h * 3;
    o->bin = calloc(o->nb, sizeof(double));
    o->pix = calloc(o->np, sizeof(double));
    for (int p = 0; p < w * h; p++)
        for (int j = 0; j < T; j++)
            for (int c = 0; c < 3; c++) {
                double v = cells[((size_t)p * T + j) * 3 + c];
                o->bin[j * 3 + c] += v;
                o->pix[p * 3 + c] += v;
            }
}

/* The standard error of the whole film's sum, per run across the runs. */
static double total_se(const struct phys_stats *st)
{
    size_t cells = (size_t)st->w * st->h * st->bins * 3;
    int *g = calloc(cells, sizeof *g);
    double m, se;
    phys_group_stats(st, g, 1, &m, &se);
    free(g);
    return se;
}

/* Standard errors of those sums, formed per run and compared across the runs: the cells
 * of one run are correlated (bins of a pixel share photons; with a continuous source one
 * contribution fills every later bin), so their errors do not add in quadrature. */
static void sums_se(const struct phys_stats *st, struct sums *o)
{
    int w = st->w, h = st->h, T = st->bins;
    size_t cells = (size_t)w * h * T * 3;
    int *gb = malloc(cells * sizeof *gb), *gp = malloc(cells * sizeof *gp);
    for (int p = 0; p < w * h; p++)
        for (int j = 0; j < T; j++)
            for (int c = 0; c < 3; c++) {
                size_t i = ((size_t)p * T + j) * 3 + c;
                gb[i] = j * 3 + c;
                gp[i] = p * 3 + c;
            }
    o->nb = T * 3;
    o->np = w * h * 3;
    o->bin = calloc(o->nb, sizeof(double));
    o->pix = calloc(o->np, sizeof(double));
    double *mb = malloc(o->nb * sizeof *mb), *mp = malloc(o->np * sizeof *mp);
    phys_group_stats(st, gb, o->nb, mb, o->bin);
    phys_group_stats(st, gp, o->np, mp, o->pix);
    free(gb), free(gp), free(mb), free(mp);
}

static void sums_free(struct sums *s)
{
    free(s->bin);
    free(s->pix);
}

static double total(const double *v, int n)
{
    double t = 0;
    for (int i = 0; i < n; i++)
        t += v[i];
    return t;
}

/* order: how the kernel bias scales with R: 2 (smooth fields: bias(R) = bias(4R) / 16)
 * or 1 (bias(4R) / 4: a kernel that blurs a discontinuity in time, see the photon points
 * cases). */
static void run_case_order(const char *name, struct config c, int runs, int order)
{
    const double shrink = order == 1 ? 4.0 : 16.0;
    ptpb_scene *s = load(&c);
    struct phys_stats st, st4;
    double t0 = render_now_seconds();
    phys_render_stats(s, runs, 1000, &st);
    double t1 = render_now_seconds();
    /* the same at 4 R for the kernel bias (its variance is lower, and its error counts
     * 1/16 here: a few runs do) */
    struct config c4 = c;
    c4.radius = 4 * c.radius;
    ptpb_scene *s4 = load(&c4);
    phys_render_stats(s4, 4, 5000, &st4);
    int w = st.w, h = st.h, T = st.bins;
    size_t cells = (size_t)w * h * T * 3;
    double *ref = malloc(cells * sizeof *ref), *ref2 = malloc(cells * sizeof *ref2);
    reference(s, 6, 1500, c.time_bandwidth, ref);
    reference(s, 12, 3000, c.time_bandwidth, ref2);
    double *qe = malloc(cells * sizeof *qe);
    for (size_t i = 0; i < cells; i++)
        qe[i] = fabs(ref2[i] - ref[i]);
    struct sums m, se, r, q, m4, se4;
    sums_of(st.mean, w, h, T, &m);
    sums_se(&st, &se);
    sums_of(ref2, w, h, T, &r);
    sums_of(qe, w, h, T, &q);
    sums_of(st4.mean, w, h, T, &m4);
    sums_se(&st4, &se4);
    /* kernel bias at R = (bias at 4R) / 16, kept positive; add it to the quadrature error */
    double bias4 = 0, bias4_se2 = 0;
    for (int i = 0; i < m.nb; i++) {
        q.bin[i] += fabs(m4.bin[i] - r.bin[i]) / shrink + 2.0 * se4.bin[i] / shrink;
        bias4 += m4.bin[i] - r.bin[i];
        if (isfinite(se4.bin[i]))
            bias4_se2 += se4.bin[i] * se4.bin[i];
    }
    for (int i = 0; i < m.np; i++)
        q.pix[i] += fabs(m4.pix[i] - r.pix[i]) / shrink + 2.0 * se4.pix[i] / shrink;
    /* late bins that only a handful of beams reach in all runs (se then underestimates the
     * error, or is 0): an absolute floor of 1e-4 of the brightest bin */
    double peak = 0;
    for (int i = 0; i < m.nb; i++)
        peak = fmax(peak, r.bin[i]);
    for (int i = 0; i < m.nb; i++)
        q.bin[i] += 1e-4 * peak;
    double tot = total(r.bin, m.nb), tot_m = total(m.bin, m.nb), tot_se = total_se(&st);
    printf("%s: %d runs in %.1f s; image total %.6g vs reference %.6g (%.2f%% +- %.2f%%); "
           "kernel bias at 4R %.3f%% +- %.3f%% -> at R ~%.4f%%\n",
           name, runs, t1 - t0, tot_m, tot, 100 * (tot_m / tot - 1), 100 * tot_se / tot, 100 * bias4 / tot,
           100 * sqrt(bias4_se2) / tot, 100 * bias4 / tot / shrink);
    char what[256];
    snprintf(what, sizeof what, "%s: per time bin", name);
    CHECK(phys_compare(what, m.bin, se.bin, r.bin, q.bin, m.nb, 5.0, NULL) == 0);
    snprintf(what, sizeof what, "%s: per pixel", name);
    CHECK(phys_compare(what, m.pix, se.pix, r.pix, q.pix, m.np, 5.0, NULL) == 0);
    CHECK(fabs(tot_m - tot) < 5 * tot_se + 0.01 * tot);
    sums_free(&m), sums_free(&se), sums_free(&r), sums_free(&q), sums_free(&m4), sums_free(&se4);
    free(ref), free(ref2), free(qe);
    phys_stats_free(&st);
    phys_stats_free(&st4);
    ptpb_scene_destroy(s);
    ptpb_scene_destroy(s4);
}

static void run_case(const char *name, struct config c, int runs) { run_case_order(name, c, runs, 2); }

/* 1 when quick mode skips a case whose code paths other cases cover (said on stdout). */
static int full_only(const char *name)
{
    if (!check_quick())
        return 0;
    printf("%s: skipped in quick mode (its settings are covered by the other cases)\n", name);
    return 1;
}

/* ---------------------------------------------------------------- against the path tracer */

/* A photon method's runs (a) against the path tracer's (b): per time bin and per pixel
 * within 5 standard errors of the difference plus the allowances, 1% of each value for
 * the kernel bias and 1e-4 of the brightest bin for late bins that few paths reach; the
 * image total within 5 standard errors plus 1%. what names the case in the messages. */
static void compare_to_path_tracer(const char *what, const struct phys_stats *a, const struct phys_stats *b)
{
    int w = a->w, h = a->h, T = a->bins;
    struct sums ma, sa, mb, sbs;
    sums_of(a->mean, w, h, T, &ma);
    sums_se(a, &sa);
    sums_of(b->mean, w, h, T, &mb);
    sums_se(b, &sbs);
    double *qb = malloc(ma.nb * sizeof *qb), *qp = malloc(ma.np * sizeof *qp);
    double peak = 0;
    for (int i = 0; i < ma.nb; i++)
        peak = fmax(peak, mb.bin[i]);
    for (int i = 0; i < ma.nb; i++) {
        sa.bin[i] = sqrt(sa.bin[i] * sa.bin[i] + sbs.bin[i] * sbs.bin[i]);
        qb[i] = 0.01 * mb.bin[i] + 1e-4 * peak;
    }
    for (int i = 0; i < ma.np; i++) {
        sa.pix[i] = sqrt(sa.pix[i] * sa.pix[i] + sbs.pix[i] * sbs.pix[i]);
        qp[i] = 0.01 * mb.pix[i];
    }
    double ta = total(ma.bin, ma.nb), tb = total(mb.bin, mb.nb);
    double se = sqrt(total_se(a) * total_se(a) + total_se(b) * total_se(b));
    printf("%s: estimate %.6g, path tracer %.6g (%d and %d runs): %+.2f%% +- %.2f%%\n", what, ta, tb, a->runs,
           b->runs, 100 * (ta / tb - 1), 100 * se / tb);
    char name[200];
    snprintf(name, sizeof name, "%s: per time bin", what);
    CHECK(phys_compare(name, ma.bin, sa.bin, mb.bin, qb, ma.nb, 5.0, NULL) == 0);
    snprintf(name, sizeof name, "%s: per pixel", what);
    CHECK(phys_compare(name, ma.pix, sa.pix, mb.pix, qp, ma.np, 5.0, NULL) == 0);
    CHECK(fabs(ta - tb) < 5 * se + 0.01 * tb);
    free(qb), free(qp);
    sums_free(&ma), sums_free(&sa), sums_free(&mb), sums_free(&sbs);
}

/* Multiple scattering (max_bounces 3) in fog around a glass sphere (with fog inside, at
 * the glass's eta) before a coloured mirror: the camera sees only fog and specular
 * surfaces, so the beams (which stop at diffuse surfaces) estimate everything the path
 * tracer does. Two lights:
 * - a small area light (a null quad that emits downwards): area emission, photons through
 *   glass and off the mirror, the emitter seen through Fresnel reflections (rare camera
 *   events: hence many camera samples per iteration);
 * - a spot light whose cone misses the sphere and the mirror: spot emission, long beams.
 * A point or spot light that shines on the specular objects is left out on purpose: the
 * path tracer cannot sample paths that reach such a light through a specular chain
 * (fog -> mirror -> light), which the beams include (they then read higher, rightly). */
static const char *glass_fmt =
    "{\"media\": [{\"name\": \"fog\", \"type\": \"homogeneous\", \"sigma_s\": [0.5, 0.6, 0.4],"
    " \"sigma_a\": [0.05, 0.1, 0.05], \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.3}}],"
    " \"bsdfs\": [{\"name\": \"glass\", \"type\": \"dielectric\", \"ior\": 1.5},"
    "   {\"name\": \"mirror\", \"type\": \"mirror\", \"albedo\": [0.9, 0.8, 0.7]}, {\"name\": \"pass\", \"type\": \"null\"}],"
    " \"primitives\": [%s,"
    "   {\"type\": \"sphere\", \"bsdf\": \"glass\", \"int_medium\": \"fog\", \"ext_medium\": \"fog\","
    "    \"transform\": {\"position\": [0.15, 0, 2.2], \"scale\": 0.35}},"
    "   {\"type\": \"quad\", \"bsdf\": \"mirror\", \"ext_medium\": \"fog\", \"int_medium\": \"fog\","
    "    \"transform\": {\"position\": [0, 0, 3.2], \"rotation\": [-90, 0, 0], \"scale\": 3}}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [6, 4], \"fov\": 40, \"medium\": \"fog\","
    "   \"transform\": {\"position\": [0, 0, 0], \"look_at\": [0, 0, 1], \"up\": [0, 1, 0]}},"
    " \"integrator\": %s,"
    " \"renderer\": {\"spp\": %d, \"seed\": 1},"
    " \"transient\": {\"t_min\": 0, \"t_max\": 40, \"bins\": 20}}";

static const char *area_light =
    "{\"type\": \"quad\", \"bsdf\": \"pass\", \"emission\": [10, 15, 20], \"int_medium\": \"fog\","
    " \"ext_medium\": \"fog\", \"transform\": {\"position\": [-0.4, 0.6, 1.6], \"rotation\": [0, 0, 180], \"scale\": 0.3}}";
static const char *spot_light =
    "{\"type\": \"spot\", \"position\": [-0.4, 0.6, 1.6], \"look_at\": [-0.4, 2.0, 1.2], \"emission\": [2, 3, 4],"
    " \"angle\": 40, \"falloff\": 10, \"medium\": \"fog\"}";

/* points: photon_points (100 000 light paths, R = 2 cm, histogram) instead
 * of the beams. */
static void test_against_path_tracer(const char *light, int long_beams, int spp_iter, int pt_spp,
                                     int points)
{
    char json[4096], integ[512];
    int runs = 6;
    if (points)
        snprintf(integ, sizeof integ,
                 "{\"type\": \"photon_points\", \"max_bounces\": 3, \"iterations\": 8,"
                 " \"photons_per_iteration\": 100000, \"spp_per_iteration\": %d, \"radius\": 0.02, \"time_bandwidth\": 0}",
                 spp_iter);
    else
        snprintf(integ, sizeof integ,
                 "{\"type\": \"progressive_photon_beams\", \"max_bounces\": 3, \"iterations\": %d,"
                 " \"photons_per_iteration\": 5000, \"spp_per_iteration\": %d, \"radius\": 0.01, \"long_beams\": %s,"
                 " \"time_bandwidth\": 0}",
                 8, spp_iter, long_beams ? "true" : "false");
    snprintf(json, sizeof json, glass_fmt, light, integ, 1);
    ptpb_scene *sb = phys_load(json, NULL, 0);
    snprintf(json, sizeof json, glass_fmt, light, "{\"type\": \"transient_path_tracer\", \"max_bounces\": 3}",
             pt_spp);
    ptpb_scene *sp = phys_load(json, NULL, 0);
    struct phys_stats a, b;
    double t0 = render_now_seconds();
    phys_render_stats(sb, runs, 100, &a);
    double t1 = render_now_seconds();
    phys_render_stats(sp, runs, 200, &b);
    double t2 = render_now_seconds();
    const char *name = points ? (light == area_light ? "area light, photon points" : "spot light, photon points")
                              : (light == area_light ? "area light" : "spot light");
    char what[160];
    snprintf(what, sizeof what, "glass and mirror in fog, %s, 3 bounces, %s (%.1f s and %.1f s)", name,
             points ? "points" : long_beams ? "long beams" : "short beams", t1 - t0, t2 - t1);
    compare_to_path_tracer(what, &a, &b);
    phys_stats_free(&a);
    phys_stats_free(&b);
    ptpb_scene_destroy(sb);
    ptpb_scene_destroy(sp);
}

/* Multiple scattering (max_bounces 4) in the infinite chromatic medium of the single
 * scattering cases, against the path tracer (equiangular sampling towards the point
 * light, 6 runs of 4096 spp): per time bin and per pixel within 5 standard errors of the
 * difference plus 1% of the value for the kernel bias (the single-scattering cases
 * measure 0.01-0.7% at these radii),
 * and 1e-4 of the brightest bin for late bins. Warped only: unwarped, the window holds
 * light paths of up to 9 m whose last bins few beams reach; there 6 runs of 8 iterations
 * are right-skewed (a few cells read low by more than 5 of their estimated standard
 * errors), while one render of 128 iterations agrees with the path tracer in the last
 * bins to 0.88-1.03 per group of 5 bins (grey medium), i.e. noise, not bias. */
static void test_infinite_multiple(const char *name, struct config c, int method)
{
    case_method = method;
    case_bounces = 4;
    ptpb_scene *sb = load(&c);
    char json[4096];
    scene_json(&c, json, sizeof json);
    const char *pt[] = {"integrator={\"type\": \"transient_path_tracer\", \"max_bounces\": 4}", "renderer.spp=4096"};
    ptpb_scene *sp = phys_load(json, pt, 2);
    case_bounces = 1;
    case_method = METHOD_BEAMS;
    struct phys_stats a, b;
    int runs = 6;
    double t0 = render_now_seconds();
    phys_render_stats(sb, runs, 300, &a);
    double t1 = render_now_seconds();
    phys_render_stats(sp, runs, 400, &b);
    double t2 = render_now_seconds();
    char what[160];
    snprintf(what, sizeof what, "infinite medium, 4 bounces, %s (%.1f s and %.1f s)", name, t1 - t0, t2 - t1);
    compare_to_path_tracer(what, &a, &b);
    phys_stats_free(&a);
    phys_stats_free(&b);
    ptpb_scene_destroy(sb);
    ptpb_scene_destroy(sp);
}

/* The same film with 1 and 2 threads in a scene with multiple scattering, specular
 * chains and surface photons (a diffuse floor under the glass sphere). */
static void test_threads_glass(void)
{
    char integ[512], json[4096], scene[4096];
    snprintf(integ, sizeof integ,
             "{\"type\": \"progressive_photon_beams\", \"max_bounces\": 4, \"iterations\": 2,"
             " \"photons_per_iteration\": 3000, \"spp_per_iteration\": 2, \"radius\": 0.02, \"time_bandwidth\": 0}");
    snprintf(scene, sizeof scene, glass_fmt, area_light, integ, 1);
    /* a lambert floor below everything */
    const char *floor_prim = "{\"type\": \"quad\", \"bsdf\": {\"type\": \"lambert\", \"albedo\": 0.6},"
                             " \"transform\": {\"position\": [0, -0.4, 2], \"scale\": 6}}, ";
    const char *at = strstr(scene, "\"primitives\": [") + strlen("\"primitives\": [");
    snprintf(json, sizeof json, "%.*s%s%s", (int)(at - scene), scene, floor_prim, at);
    ptpb_film *f[2];
    for (int k = 0; k < 2; k++) {
        ptpb_scene *s = phys_load(json, NULL, 0);
        ptpb_render_options o;
        ptpb_render_options_default(&o);
        o.threads = k + 1;
        if (ptpb_render(s, &o, &f[k]) != PTPB_OK) {
            fprintf(stderr, "render: %s\n", ptpb_error_message());
            exit(2);
        }
        ptpb_scene_destroy(s);
    }
    int w, h, t;
    ptpb_film_dims(f[0], &w, &h, &t);
    size_t n = (size_t)w * h * t * 3;
    double sum = 0;
    for (size_t i = 0; i < n; i++)
        sum += ptpb_film_data(f[0])[i];
    printf("threads, glass + mirror + diffuse floor: 1 and 2 threads %s (sum %.6g)\n",
           memcmp(ptpb_film_data(f[0]), ptpb_film_data(f[1]), n * sizeof(float)) ? "DIFFER" : "agree", sum);
    CHECK(memcmp(ptpb_film_data(f[0]), ptpb_film_data(f[1]), n * sizeof(float)) == 0);
    CHECK(sum > 0);
    ptpb_film_destroy(f[0]);
    ptpb_film_destroy(f[1]);
}

/* ---------------------------------------------------------------- surface photons */

/* A diffuse plane lit by a point light in vacuum (the scene of test_transport.c): with
 * one bounce all its light is direct, which the camera paths take by next-event
 * estimation (the photon tracer leaves no surface photon for it; test_photon_nee.c has
 * the cases where photons carry the indirect part). Per pixel rho/pi I cos / d^2 at t = (|x - camera| + |x - light|)
 * / c (unwarped: the light side only), sub-pixel quadrature reference. */
static const char *plane_fmt =
    "{\"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.2]}],"
    " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"scale\": 40}},"
    "   {\"type\": \"point\", \"position\": [0.3, 1.0, -0.2], \"emission\": 2}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [5, 4], \"fov\": 50,"
    "   \"transform\": {\"position\": [0.2, 2.0, 0.1], \"look_at\": [0, 0, 0], \"up\": [0, 0, -1]}},"
    " \"integrator\": {\"type\": \"progressive_photon_beams\", \"max_bounces\": 1, \"iterations\": 8,"
    "   \"photons_per_iteration\": %d, \"spp_per_iteration\": 16, \"surface_radius\": 0.02, \"time_bandwidth\": 0},"
    " \"transient\": {\"t_min\": 2, \"t_max\": 16, \"bins\": 56, \"unwarp\": %s}}";


static void test_surface_photons(int quick, int unwarp, int box)
{
    char json[4096];
    int runs = 8; /* few runs give unreliable standard errors (t with runs - 1 degrees of freedom) */
    snprintf(json, sizeof json, plane_fmt, quick ? 50000 : 100000, unwarp ? "true" : "false");
    const char *box_kernel[] = {"integrator.surface_kernel=\"box\""};
    ptpb_scene *s = phys_load(json, box_kernel, box ? 1 : 0);
    struct phys_stats st;
    double t0 = render_now_seconds();
    phys_render_stats(s, runs, 300, &st);
    double t1 = render_now_seconds();
    int w = st.w, h = st.h, T = st.bins;
    size_t cells = (size_t)w * h * T * 3;
    double *ref = malloc(cells * sizeof *ref), *ref2 = malloc(cells * sizeof *ref2), *qe = malloc(cells * sizeof *qe);
    phys_plane_reference(s, 16, ref);
    phys_plane_reference(s, 48, ref2);
    for (size_t i = 0; i < cells; i++)
        qe[i] = fabs(ref2[i] - ref[i]);
    struct sums m, se, r, q;
    sums_of(st.mean, w, h, T, &m);
    sums_se(&st, &se);
    sums_of(ref2, w, h, T, &r);
    sums_of(qe, w, h, T, &q);
    /* allowances: the 2D kernel's bias (R_s = 2 cm on a field that varies over ~1 m), and
     * 1e-3 of the brightest bin for the late bins of the far corners, which few photons reach */
    double peak = 0;
    for (int i = 0; i < m.nb; i++)
        peak = fmax(peak, r.bin[i]);
    for (int i = 0; i < m.nb; i++)
        q.bin[i] += 0.005 * r.bin[i] + 1e-3 * peak;
    for (int i = 0; i < m.np; i++)
        q.pix[i] += 0.005 * r.pix[i];
    double tm = total(m.bin, m.nb), tr = total(r.bin, m.nb);
    printf("surface photons (%s kernel), plane, %s: %d runs in %.1f s; image total %.6g vs reference %.6g "
           "(%+.2f%%)\n", box ? "box" : "epanechnikov", unwarp ? "unwarped" : "warped", runs, t1 - t0, tm, tr,
           100 * (tm / tr - 1));
    char what[128];
    snprintf(what, sizeof what, "surface photons, %s: per time bin", unwarp ? "unwarped" : "warped");
    CHECK(phys_compare(what, m.bin, se.bin, r.bin, q.bin, m.nb, 5.0, NULL) == 0);
    snprintf(what, sizeof what, "surface photons, %s: per pixel", unwarp ? "unwarped" : "warped");
    CHECK(phys_compare(what, m.pix, se.pix, r.pix, q.pix, m.np, 5.0, NULL) == 0);
    sums_free(&m), sums_free(&se), sums_free(&r), sums_free(&q);
    free(ref), free(ref2), free(qe);
    phys_stats_free(&st);
    ptpb_scene_destroy(s);
}

/* ---------------------------------------------------------------- convergence */

/* The error against the reference falls with the iterations (Eq. 19-20): the RMS error
 * per cell (over time bins summed per pixel and channel) after 16 iterations is well
 * below the one after 2, averaged over a few seeds. */
static void test_convergence(int quick)
{
    struct config c = {1.0, 2, 5000, 2, 0.02, 0, 0, 0, 0, 0};
    int seeds = quick ? 3 : 4;
    ptpb_scene *s = load(&c);
    int w = s->camera.width, h = s->camera.height, T = s->transient.bins;
    size_t cells = (size_t)w * h * T * 3;
    double *ref = malloc(cells * sizeof *ref);
    reference(s, 8, 2000, 0.0, ref);
    ptpb_scene_destroy(s);
    struct sums r;
    sums_of(ref, w, h, T, &r);
    double rms[2] = {0, 0};
    const int iters[2] = {2, 16};
    for (int k = 0; k < 2; k++) {
        c.iterations = iters[k];
        for (int seed = 0; seed < seeds; seed++) {
            ptpb_film *f = render_once(&c, 50 + seed);
            double *cellv = malloc(cells * sizeof *cellv);
            for (size_t i = 0; i < cells; i++)
                cellv[i] = ptpb_film_data(f)[i];
            struct sums m;
            sums_of(cellv, w, h, T, &m);
            for (int i = 0; i < m.np; i++)
                rms[k] += (m.pix[i] - r.pix[i]) * (m.pix[i] - r.pix[i]) / (m.np * seeds);
            sums_free(&m);
            free(cellv);
            ptpb_film_destroy(f);
        }
        rms[k] = sqrt(rms[k]);
    }
    printf("convergence: per-pixel RMS error after 2 iterations %.4g, after 16 %.4g (ratio %.2f; n^-1/3 gives 0.5)\n",
           rms[0], rms[1], rms[1] / rms[0]);
    CHECK(rms[1] < 0.75 * rms[0]);
    sums_free(&r);
    free(ref);
}

/* argv[1] "1": the unit checks and the scene comparisons; "2": the infinite-medium cases
 * of the beams (run_case); "3": those of the photon points; none: all. ctest runs the
 * parts as three tests, side by side. */
int main(int argc, char **argv)
{
    int part = argc > 1 ? atoi(argv[1]) : 0;
    int quick = check_quick();
    /* a run's estimate is right-skewed (beam x beam 1D: 1/sin(theta)), so each run keeps
     * 8 iterations and quick mode only takes fewer runs */
    int runs = quick ? 8 : 12, iters = 8;
    if (part == 2)
        goto cases;
    if (part == 3)
        goto points;
    test_schedule();
    test_film_box();
    test_footprint();
    test_bvh_brute_force();
    test_memory();
    test_threads();
    test_bad_settings();
    test_timeout();
    test_threads_glass();
    test_convergence(quick);
    test_surface_photons(quick, 0, 0);
    test_surface_photons(quick, 1, 0);
    test_surface_photons(quick, 0, 1);
    test_against_path_tracer(area_light, 0, 64, 8192, 0);
    test_against_path_tracer(spot_light, 1, 8, 4096, 0);
    test_against_path_tracer(area_light, 0, 64, 8192, 1);
    {
        struct config cm = {1.0, 8, 10000, 4, 0.01, 0, 0, 0, 0, 0};
        test_infinite_multiple("beams 1D, short", cm, METHOD_BEAMS);
        cm.kernel2d = 1;
        test_infinite_multiple("beams 2D, short", cm, METHOD_BEAMS);
        struct config cq = {1.0, 8, 200000, 4, 0.04, 0, 0, 0, 0, 0};
        if (!full_only("infinite medium, photon points"))
            test_infinite_multiple("photon points", cq, METHOD_POINTS);
    }
    if (part == 1)
        return check_summary("test_photon_beams 1");
cases:;
    struct config c = {1.0, iters, 10000, 4, 0.01, 0, 0, 0, 0, 0};
    run_case("pulse eta 1, short beams", c, runs);
    c.long_beams = 1;
    if (!full_only("pulse eta 1, long beams"))
        run_case("pulse eta 1, long beams", c, runs);
    c.long_beams = 0;
    c.eta = 1.33;
    c.unwarp = 1;
    run_case("pulse unwarped eta 1.33, short beams", c, runs);
    c.unwarp = 0;
    c.time_bandwidth = 0.6;
    if (!full_only("pulse eta 1.33, temporal box T = 0.6 ns (fixed R, T)"))
        run_case("pulse eta 1.33, temporal box T = 0.6 ns (fixed R, T)", c, runs);
    case_kernel = TEMPORAL_EPANECHNIKOV;
    run_case("pulse eta 1.33, temporal Epanechnikov T = 0.6 ns (fixed R, T)", c, runs);
    case_kernel = TEMPORAL_BOX;
    c.time_bandwidth = 0;
    c.kernel2d = 1;
    if (!full_only("pulse eta 1.33, 2D kernel, short beams"))
        run_case("pulse eta 1.33, 2D kernel, short beams", c, runs);
    c.long_beams = 1;
    c.unwarp = 1;
    run_case("pulse unwarped eta 1.33, 2D kernel, long beams", c, runs);
    c.long_beams = 0;
    c.unwarp = 0;
    c.time_bandwidth = 0.6;
    if (!full_only("pulse eta 1.33, 2D kernel, exponential footprint, temporal box T = 0.6 ns (fixed R, T)"))
        run_case("pulse eta 1.33, 2D kernel, exponential footprint, temporal box T = 0.6 ns (fixed R, T)", c, runs);
    c.time_bandwidth = 0;
    /* the non-progressive method: a fixed radius (here the 2D kernel, long beams, the
     * paper's uniform footprint) */
    case_method = METHOD_CLASSIC;
    case_footprint = "uniform";
    c.long_beams = 1;
    run_case("photon_beams (non-progressive), 2D kernel, uniform footprint, long beams", c, runs);
    case_footprint = "exponential";
    case_method = METHOD_BEAMS;
    /* other emission profiles (the film applies them exactly, the reference too) */
    struct config cc = {1.33, iters, 10000, 4, 0.01, 0, 0, 0, 0, 0};
    case_profile = "{\"type\": \"continuous\", \"t0\": 0.5}";
    run_case("continuous eta 1.33, 1D kernel, short beams", cc, runs);
    cc.kernel2d = 1;
    cc.unwarp = 1;
    cc.time_bandwidth = 0.6;
    case_kernel = TEMPORAL_EPANECHNIKOV;
    if (!full_only("continuous unwarped eta 1.33, 2D kernel, temporal Epanechnikov T = 0.6 ns (fixed R, T)"))
        run_case("continuous unwarped eta 1.33, 2D kernel, temporal Epanechnikov T = 0.6 ns (fixed R, T)", cc, runs);
    case_kernel = TEMPORAL_BOX;
    cc.kernel2d = 0;
    cc.unwarp = 0;
    case_profile = "{\"type\": \"gaussian\", \"t0\": 1.0, \"fwhm\": 1.5}";
    run_case("gaussian eta 1.33, 1D kernel, temporal box T = 0.6 ns (fixed R, T)", cc, runs);
    case_profile = "{\"type\": \"pulse\"}";
    /* photon points: the 2D kernel over points is noisier than over beams (a ray meets
     * far fewer points), so more light paths and a wider radius. The camera sits in the
     * medium, so every camera ray starts at |camera - light| from the light: the signal
     * has an edge in time there (unwarped: at 1.62 m eta / c = 7.2 ns), and a point within
     * R of the ray's start shifts its time by up to R eta / c. That blur's error near the
     * edge is first order in R (measured: points at R = 4 cm read 10% above beams at
     * R = 1 cm in the bin before the edge), so these cases scale the bias measured at 4 R
     * linearly. */
    if (part == 2)
        return check_summary("test_photon_beams 2");
points:
    case_method = METHOD_POINTS;
    struct config cp = {1.0, iters, 200000, 4, 0.04, 0, 0, 0, 0, 0};
    run_case_order("photon points, pulse eta 1, histogram (progressive R)", cp, runs, 1);
    cp.eta = 1.33;
    cp.unwarp = 1;
    cp.time_bandwidth = 0.6;
    cp.radius = 0.02;
    cp.photons = 400000;
    if (!full_only("photon points, pulse unwarped eta 1.33, temporal box T = 0.6 ns (fixed R, T)"))
        run_case_order("photon points, pulse unwarped eta 1.33, temporal box T = 0.6 ns (fixed R, T)", cp, runs, 1);
    cp.unwarp = 0;
    cp.radius = 0.04;
    cp.photons = 200000;
    case_kernel = TEMPORAL_EPANECHNIKOV;
    run_case_order("photon points, pulse eta 1.33, temporal Epanechnikov T = 0.6 ns (fixed R, T)", cp, runs, 1);
    case_kernel = TEMPORAL_BOX;
    case_method = METHOD_BEAMS;
    return check_summary("test_photon_beams");
}
