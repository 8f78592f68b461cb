/* test_bdpt.c - transient_bdpt (integrators/bdpt.c), the bidirectional reference:
 * - plane: a lambert plane under a point light in vacuum, one bounce, against the closed
 *   form rho/pi I cos / d^2 (phys_plane_reference) per pixel, and against the path tracer
 *   per pixel and per time bin (phys_compare_runs, no allowance: both unbiased);
 * - furnace: a closed lambert sphere around a point light, camera inside, 3 bounces:
 *   every pixel rho/pi I/r^2 (1 + rho + rho^2), and the time profile against the path tracer;
 * - medium: an infinite chromatic medium (HG, eta 1.33, exponential re-emission delay)
 *   with a Gaussian-pulse point light, unwarped, 3 bounces, against the path tracer;
 * - fog ball: a plane through a null-bounded ball of fog with a point light in it and
 *   the camera in it, 3 bounces, against the path tracer;
 * - glass: a plane under a null-quad area light with a glass sphere in between and a
 *   spot light beside it, 4 bounces; the spot's caustic through the glass is out of the
 *   path tracer's reach, so the two are compared with the area light alone (s = 0 through
 *   specular chains, null emitters, dielectric adjoint weights), and the spot without
 *   the sphere;
 * - mirror: a point light in front of a vertical mirror lighting a lambert floor, 2
 *   bounces: per pixel, the direct pulse (rho/pi I cos1 / d1^2 at (|x - cam| + d1) / c)
 *   and the mirrored one (the light's mirror image: rho_m rho/pi I cos2 / d2^2, later by
 *   (d2 - d1) / c), each pulse's energy and mean arrival time against the closed form
 *   (only light tracing, t = 1, can find the mirrored pulse; the path tracer renders it
 *   as zero, which is checked too);
 * - threads: the image with 1 and 2 threads agrees up to float rounding (the splats of
 *   light tracing are summed per thread).
 * All comparisons: within 5 standard errors over independent runs (plus the closed
 * forms' quadrature error, estimated from two resolutions). PTPB_QUICK=1: fewer samples,
 * the same tolerances. An argument runs only the case of that name. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "core/units.h"
#include "film/film.h"
#include "integrators/integrator.h"
#include "physics_util.h"
#include "scene/scene.h"

static int quick;

static ptpb_scene *load_with(const char *fmt, const char *integrator, int spp)
{
    char json[8192];
    snprintf(json, sizeof json, fmt, integrator, spp);
    return phys_load(json, NULL, 0);
}

/* Both methods on one scene (the format takes the integrator object and spp), compared
 * per pixel, per bin and in total; extra: more keys of the bdpt's integrator object. */
static void against_path_tracer_with(const char *what, const char *fmt, int max_bounces, const char *extra,
                                     int spp_bd, int spp_pt, int runs)
{
    char ib[256], ip[256];
    snprintf(ib, sizeof ib, "{\"type\": \"transient_bdpt\", \"max_bounces\": %d%s}", max_bounces, extra);
    snprintf(ip, sizeof ip, "{\"type\": \"transient_path_tracer\", \"max_bounces\": %d}", max_bounces);
    ptpb_scene *sb = load_with(fmt, ib, spp_bd), *sp = load_with(fmt, ip, spp_pt);
    struct phys_stats a, b;
    double t0 = render_now_seconds();
    phys_render_stats(sb, runs, 100, &a);
    double t1 = render_now_seconds();
    phys_render_stats(sp, runs, 200, &b);
    double t2 = render_now_seconds();
    char name[256];
    snprintf(name, sizeof name, "%s (a: bdpt %d spp %.1f s, b: path tracer %d spp %.1f s, %d runs)", what, spp_bd,
             t1 - t0, spp_pt, t2 - t1, runs);
    phys_compare_runs(name, &a, &b, 0.0);
    phys_stats_free(&a);
    phys_stats_free(&b);
    ptpb_scene_destroy(sb);
    ptpb_scene_destroy(sp);
}

static void against_path_tracer(const char *what, const char *fmt, int max_bounces, int spp_bd, int spp_pt,
                                int runs)
{
    against_path_tracer_with(what, fmt, max_bounces, "", spp_bd, spp_pt, runs);
}

/* ---------------------------------------------------------------- plane */

static const char *plane_fmt =
    "{\"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.2]}],"
    " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"scale\": 40}},"
    "   {\"type\": \"point\", \"position\": [0.3, 1.0, -0.2], \"emission\": 2}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [8, 8], \"fov\": 50,"
    "   \"transform\": {\"position\": [0.2, 2.0, 0.1], \"look_at\": [0, 0, 0], \"up\": [0, 0, -1]}},"
    " \"integrator\": %s, \"renderer\": {\"spp\": %d},"
    " \"transient\": {\"t_min\": 2, \"t_max\": 16, \"bins\": 56}}";

static void test_plane(void)
{
    int runs = 16, spp = quick ? 32 : 64;
    ptpb_scene *s = load_with(plane_fmt, "{\"type\": \"transient_bdpt\", \"max_bounces\": 1}", spp);
    struct phys_stats st;
    phys_render_stats(s, runs, 1, &st);
    size_t cells = (size_t)st.w * st.h * st.bins * 3;
    double *ref = malloc(cells * sizeof *ref), *ref2 = malloc(cells * sizeof *ref2), *q = malloc(cells * 8);
    phys_plane_reference(s, 24, ref);
    phys_plane_reference(s, 48, ref2);
    /* per pixel (summed over time) and per bin (over pixels), per channel */
    int np = st.w * st.h, T = st.bins;
    int *gp = malloc(cells * sizeof *gp), *gb = malloc(cells * sizeof *gb);
    double *pm = calloc(np * 3, 8), *ps = calloc(np * 3, 8), *pr = calloc(np * 3, 8), *pq = calloc(np * 3, 8);
    double *bm = calloc(T * 3, 8), *bs = calloc(T * 3, 8), *br = calloc(T * 3, 8), *bq = calloc(T * 3, 8);
    for (int p = 0; p < np; p++)
        for (int j = 0; j < T; j++)
            for (int c = 0; c < 3; c++) {
                size_t i = ((size_t)p * T + j) * 3 + c;
                gp[i] = p * 3 + c;
                gb[i] = j * 3 + c;
                pr[p * 3 + c] += ref2[i], pq[p * 3 + c] += ref2[i] - ref[i];
                br[j * 3 + c] += ref2[i], bq[j * 3 + c] += ref2[i] - ref[i];
            }
    /* the quadrature error of a group: twice the change of its sum between resolutions */
    for (int i = 0; i < np * 3; i++)
        pq[i] = 2 * fabs(pq[i]);
    for (int i = 0; i < T * 3; i++)
        bq[i] = 2 * fabs(bq[i]);
    phys_group_stats(&st, gp, np * 3, pm, ps);
    phys_group_stats(&st, gb, T * 3, bm, bs);
    double worst = 0;
    for (int i = 0; i < np * 3; i++)
        worst = fmax(worst, fabs(pm[i] / pr[i] - 1));
    printf("plane, point light, bdpt %d spp x %d runs: worst pixel %.2f%% off the closed form\n", spp, runs,
           100 * worst);
    CHECK(phys_compare("plane vs closed form: per pixel", pm, ps, pr, pq, np * 3, 5.0, NULL) == 0);
    CHECK(phys_compare("plane vs closed form: per bin", bm, bs, br, bq, T * 3, 5.0, NULL) == 0);
    free(gp), free(gb), free(pm), free(ps), free(pr), free(pq), free(bm), free(bs), free(br), free(bq);
    free(ref), free(ref2), free(q);
    phys_stats_free(&st);
    ptpb_scene_destroy(s);
    against_path_tracer("plane, point light, 1 bounce", plane_fmt, 1, spp, 4 * spp, runs);
}

/* ---------------------------------------------------------------- furnace */

static const char *furnace_fmt =
    "{\"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.2]}],"
    " \"primitives\": [{\"type\": \"sphere\", \"bsdf\": \"white\", \"transform\": {\"scale\": 1}},"
    "   {\"type\": \"point\", \"position\": [0, 0, 0], \"emission\": 1}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [4, 4], \"fov\": 60,"
    "   \"transform\": {\"position\": [0.3, 0.2, 0.1], \"look_at\": [0, 0, -1], \"up\": [0, 1, 0]}},"
    " \"integrator\": %s, \"renderer\": {\"spp\": %d},"
    " \"transient\": {\"t_min\": 0, \"t_max\": 24, \"bins\": 24}}";

static void test_furnace(void)
{
    int runs = 16, spp = quick ? 64 : 256;
    ptpb_scene *s = load_with(furnace_fmt, "{\"type\": \"transient_bdpt\", \"max_bounces\": 3}", spp);
    struct phys_stats st;
    phys_render_stats(s, runs, 11, &st);
    int n = st.w * st.h * 3;
    /* the steady image: every bounce arrives within the window (3 bounces < 8 m < 24 ns) */
    int *g = malloc((size_t)n * st.bins * sizeof *g);
    for (int p = 0; p < st.w * st.h; p++)
        for (int j = 0; j < st.bins; j++)
            for (int c = 0; c < 3; c++)
                g[((size_t)p * st.bins + j) * 3 + c] = p * 3 + c;
    double *m = malloc(n * 8), *se = malloc(n * 8), *ref = malloc(n * 8), worst = 0;
    phys_group_stats(&st, g, n, m, se);
    const double rho[3] = {0.8, 0.5, 0.2};
    for (int i = 0; i < n; i++) {
        double a = rho[i % 3];
        ref[i] = a / PTPB_PI * (1 + a + a * a);
        worst = fmax(worst, fabs(m[i] / ref[i] - 1));
    }
    printf("furnace, 3 bounces, bdpt %d spp x %d runs: worst pixel %.2f%% off the closed form\n", spp, runs,
           100 * worst);
    CHECK(phys_compare("furnace vs closed form", m, se, ref, NULL, n, 5.0, NULL) == 0);
    free(g), free(m), free(se), free(ref);
    phys_stats_free(&st);
    ptpb_scene_destroy(s);
    against_path_tracer("furnace, 3 bounces", furnace_fmt, 3, spp, spp, runs);
}

/* ---------------------------------------------------------------- media */

static const char *medium_fmt =
    "{\"media\": [{\"name\": \"m\", \"type\": \"homogeneous\", \"sigma_s\": [0.5, 0.8, 0.3],"
    " \"sigma_a\": [0.1, 0.05, 0.2], \"ior\": 1.33, \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.3},"
    " \"delay\": {\"type\": \"exponential\", \"mean_ns\": 0.5}}],"
    " \"primitives\": [{\"type\": \"point\", \"position\": [0.6, 0.1, 1.5], \"emission\": [1, 2, 3], \"medium\": \"m\","
    "   \"emission_profile\": {\"type\": \"gaussian\", \"t0\": 1.0, \"fwhm\": 1.5}}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [4, 3], \"fov\": 20, \"medium\": \"m\","
    "   \"transform\": {\"position\": [0, 0, 0], \"look_at\": [0, 0, 1], \"up\": [0, 1, 0]}},"
    " \"integrator\": %s, \"renderer\": {\"spp\": %d},"
    " \"transient\": {\"t_min\": 0, \"t_max\": 40, \"bins\": 20, \"unwarp\": true}}";

static const char *fog_fmt =
    "{\"media\": [{\"name\": \"fog\", \"type\": \"homogeneous\", \"sigma_s\": [0.5, 0.4, 0.3],"
    " \"sigma_a\": [0.05, 0.1, 0.05], \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.3}}],"
    " \"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.3]},"
    "   {\"name\": \"pass\", \"type\": \"null\"}],"
    " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"scale\": 4}},"
    "   {\"type\": \"sphere\", \"bsdf\": \"pass\", \"int_medium\": \"fog\", \"transform\": {\"scale\": 1.5}},"
    "   {\"type\": \"point\", \"position\": [0.7, 0.8, -0.3], \"emission\": 2, \"medium\": \"fog\"}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [6, 6], \"fov\": 60, \"medium\": \"fog\","
    "   \"transform\": {\"position\": [0.1, 1.2, 0.1], \"look_at\": [0, 0, 0], \"up\": [0, 0, -1]}},"
    " \"integrator\": %s, \"renderer\": {\"spp\": %d},"
    " \"transient\": {\"t_min\": 0, \"t_max\": 40, \"bins\": 20}}";

static void test_media(void)
{
    int runs = 16;
    against_path_tracer("infinite chromatic medium, eta 1.33, delay, Gaussian pulse, unwarped, 3 bounces",
                        medium_fmt, 3, quick ? 128 : 256, quick ? 128 : 256, runs);
    against_path_tracer("plane through a ball of fog, point light in it, 3 bounces", fog_fmt, 3, quick ? 64 : 128,
                        quick ? 64 : 128, runs);
}

/* ---------------------------------------------------------------- equiangular */

/* An infinite thin medium around a point light 0.6 m in front of the camera, seen from
 * the side (single scattering: free flight rarely scatters near the light). */
static const char *thin_fmt =
    "{\"media\": [{\"name\": \"m\", \"type\": \"homogeneous\", \"sigma_s\": [0.05, 0.08, 0.03],"
    " \"sigma_a\": [0.01, 0.005, 0.02], \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.2}}],"
    " \"primitives\": [{\"type\": \"point\", \"position\": [0.15, 0.05, 0.6], \"emission\": [2, 1, 3], \"medium\": \"m\"}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [6, 4], \"fov\": 40, \"medium\": \"m\","
    "   \"transform\": {\"position\": [0, 0, 0], \"look_at\": [0, 0, 1], \"up\": [0, 1, 0]}},"
    " \"integrator\": %s, \"renderer\": {\"spp\": %d},"
    " \"transient\": {\"t_min\": 0, \"t_max\": 20, \"bins\": 40}}";

/* A lambert plane in a thin fog, the light in the fog above it, 3 bounces. */
static const char *thin_plane_fmt =
    "{\"media\": [{\"name\": \"m\", \"type\": \"homogeneous\", \"sigma_s\": 0.03, \"sigma_a\": 0.01}],"
    " \"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.2]}],"
    " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"scale\": 40}},"
    "   {\"type\": \"point\", \"position\": [0.3, 0.4, -0.2], \"emission\": 2, \"medium\": \"m\"}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [6, 6], \"fov\": 60, \"medium\": \"m\","
    "   \"transform\": {\"position\": [0.2, 1.5, 0.1], \"look_at\": [0, 0, 0], \"up\": [0, 0, -1]}},"
    " \"integrator\": %s, \"renderer\": {\"spp\": %d},"
    " \"transient\": {\"t_min\": 0, \"t_max\": 30, \"bins\": 30}}";

/* Sum over cells of the squared standard error (the variance of the runs' mean image). */
static double total_variance(const struct phys_stats *st)
{
    size_t n = (size_t)st->w * st->h * st->bins * 3;
    double v = 0;
    for (size_t i = 0; i < n; i++)
        v += st->se[i] * st->se[i];
    return v;
}

static void test_equiangular(void)
{
    int runs = 16, spp = quick ? 16 : 64;
    /* unbiased: against the path tracer (whose medium NEE is equiangular too) and the closed form */
    against_path_tracer("thin infinite medium, point light, single scattering, equiangular", thin_fmt, 1, spp,
                        2 * spp, runs);
    against_path_tracer("plane in a thin fog, point light, 3 bounces, equiangular", thin_plane_fmt, 3, 2 * spp,
                        4 * spp, runs);
    ptpb_scene *s = load_with(thin_fmt, "{\"type\": \"transient_bdpt\", \"max_bounces\": 1}", spp);
    struct phys_stats on, off;
    double t0 = render_now_seconds();
    phys_render_stats(s, runs, 300, &on);
    double t1 = render_now_seconds();
    size_t cells = (size_t)on.w * on.h * on.bins * 3;
    double *ref = malloc(cells * 8), *ref2 = malloc(cells * 8);
    phys_single_scatter_reference(s, 4, 600, NULL, ref);
    phys_single_scatter_reference(s, 8, 1200, NULL, ref2);
    int np = on.w * on.h * 3, *gp = malloc(cells * sizeof *gp);
    double *pm = calloc(np, 8), *ps = calloc(np, 8), *pr = calloc(np, 8), *pq = calloc(np, 8);
    for (size_t i = 0; i < cells; i++) {
        int p = (int)(i / ((size_t)on.bins * 3)) * 3 + (int)(i % 3);
        gp[i] = p;
        pr[p] += ref2[i];
        pq[p] += 2 * fabs(ref2[i] - ref[i]);
    }
    phys_group_stats(&on, gp, np, pm, ps);
    CHECK(phys_compare("thin infinite medium, equiangular: per pixel vs closed form", pm, ps, pr, pq, np, 5.0, NULL) ==
          0);
    /* lower variance than free flight alone, at the same samples */
    ptpb_scene *s0 = load_with(thin_fmt, "{\"type\": \"transient_bdpt\", \"max_bounces\": 1, \"equiangular\": false}",
                               spp);
    double t2 = render_now_seconds();
    phys_render_stats(s0, runs, 300, &off);
    double t3 = render_now_seconds();
    double v_on = total_variance(&on), v_off = total_variance(&off);
    printf("equiangular: thin medium, single scattering, %d spp x %d runs: variance of the mean image %.4g with "
           "equiangular (%.2f s), %.4g free flight only (%.2f s): ratio %.3f, per unit time %.3f\n",
           spp, runs, v_on, t1 - t0, v_off, t3 - t2, v_on / v_off, v_on * (t1 - t0) / (v_off * (t3 - t2)));
    CHECK(v_on < 0.5 * v_off);
    phys_compare_runs("thin infinite medium: free flight only vs equiangular", &off, &on, 0.0);
    free(ref), free(ref2), free(gp), free(pm), free(ps), free(pr), free(pq);
    phys_stats_free(&on), phys_stats_free(&off);
    ptpb_scene_destroy(s), ptpb_scene_destroy(s0);
}

/* ---------------------------------------------------------------- glass, area and spot lights */

/* %s: the glass sphere or nothing, then the spot light or nothing */
static const char *glass_fmt =
    "{\"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.2]},"
    "   {\"name\": \"pass\", \"type\": \"null\"}, {\"name\": \"glass\", \"type\": \"dielectric\", \"ior\": 1.5}],"
    " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"scale\": 40}},"
    "   {\"type\": \"quad\", \"bsdf\": \"pass\", \"emission\": [3, 2, 1],"
    "    \"transform\": {\"position\": [0.3, 1.0, -0.2], \"rotation\": [0, 0, 180], \"scale\": 0.4}}%s%s],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [6, 6], \"fov\": 60,"
    "   \"transform\": {\"position\": [0.2, 2.0, 0.1], \"look_at\": [0, 0, 0], \"up\": [0, 0, -1]}},"
    " \"integrator\": %%s, \"renderer\": {\"spp\": %%d},"
    " \"transient\": {\"t_min\": 2, \"t_max\": 20, \"bins\": 36}}";

static void test_glass(void)
{
    const char *sphere = ", {\"type\": \"sphere\", \"bsdf\": \"glass\","
                         " \"transform\": {\"position\": [0.1, 0.45, 0.0], \"scale\": 0.2}}";
    const char *spot = ", {\"type\": \"spot\", \"position\": [-0.4, 0.8, 0.3], \"look_at\": [-0.2, 0, 0],"
                       " \"emission\": [1, 2, 3], \"angle\": 40, \"falloff\": 10}";
    char fmt[4096];
    int runs = 16;
    snprintf(fmt, sizeof fmt, glass_fmt, sphere, "");
    against_path_tracer("plane, null-quad area light, glass sphere, 4 bounces", fmt, 4, quick ? 128 : 256,
                        quick ? 256 : 512, runs);
    snprintf(fmt, sizeof fmt, glass_fmt, "", spot);
    against_path_tracer("plane, area and spot lights, 2 bounces", fmt, 2, quick ? 32 : 64, quick ? 32 : 64, runs);
}

/* ---------------------------------------------------------------- light subpaths */

/* Several light subpaths per camera sample (the multi-sample power heuristic): the fog
 * ball and the glass against the path tracer. */
static void test_light_paths(void)
{
    int runs = 16;
    against_path_tracer_with("plane through a ball of fog, 4 light subpaths per sample, 3 bounces", fog_fmt, 3,
                             ", \"light_paths\": 4", quick ? 16 : 64, quick ? 32 : 128, runs);
    char fmt[4096];
    const char *sphere = ", {\"type\": \"sphere\", \"bsdf\": \"glass\","
                         " \"transform\": {\"position\": [0.1, 0.45, 0.0], \"scale\": 0.2}}";
    snprintf(fmt, sizeof fmt, glass_fmt, sphere, "");
    against_path_tracer_with("plane, null-quad area light, glass sphere, 3 light subpaths per sample, 4 bounces", fmt,
                             4, ", \"light_paths\": 3", 128, quick ? 256 : 512, runs);
}

/* ---------------------------------------------------------------- mirror */

/* A lambert floor y = 0, a mirror in the plane x = -1 (a 4 m quad, centred on the floor
 * line) and a point light at (-0.5, 0.5, 0); the camera looks down on x in [-0.43, 1.43],
 * z in [-0.93, 0.93] and sees neither the mirror nor the floor behind it. */
static const char *mirror_fmt =
    "{\"bsdfs\": [{\"name\": \"floor\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.2]},"
    "   {\"name\": \"mirror\", \"type\": \"mirror\", \"albedo\": [0.9, 0.7, 0.5]}],"
    " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"floor\", \"transform\": {\"scale\": 40}},"
    "   {\"type\": \"quad\", \"bsdf\": \"mirror\", \"transform\": {\"position\": [-1, 0, 0], \"rotation\": [0, 0, 90],"
    "    \"scale\": 4}},"
    "   {\"type\": \"point\", \"position\": [-0.5, 0.5, 0], \"emission\": 1}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [6, 6], \"fov\": 50,"
    "   \"transform\": {\"position\": [0.5, 2.0, 0.1], \"look_at\": [0.5, 0, 0], \"up\": [0, 0, -1]}},"
    " \"integrator\": %s, \"renderer\": {\"spp\": %d},"
    " \"transient\": {\"t_min\": 6, \"t_max\": 18, \"bins\": 120}}";

/* The closed form: per pixel, sub x sub camera rays to the floor, each depositing the
 * direct pulse into ref[0] and the mirrored one into ref[1] (films' cell layout). */
static void mirror_reference(const struct ptpb_scene *s, int sub, double *ref0, double *ref1)
{
    const struct camera *cam = &s->camera;
    const struct light *l = &s->lights[0];
    rgb rho = s->bsdfs[0].albedo, rho_m = s->bsdfs[1].albedo;
    vec3 image = v3(-2.0 - l->position.x, l->position.y, l->position.z); /* mirrored in x = -1 */
    struct ptpb_film *f[2];
    for (int k = 0; k < 2; k++)
        film_create(cam->width, cam->height, &s->transient, &f[k]);
    for (int py = 0; py < cam->height; py++)
        for (int px = 0; px < cam->width; px++) {
            for (int a = 0; a < sub; a++)
                for (int b = 0; b < sub; b++) {
                    vec3 d = camera_ray_dir(cam, px, py, (a + 0.5) / sub, (b + 0.5) / sub);
                    double t = -cam->position.y / d.y;
                    vec3 x = v3_madd(cam->position, d, t);
                    for (int k = 0; k < 2; k++) {
                        vec3 src = k ? image : l->position, tl = v3_sub(src, x);
                        double r = v3_length(tl), cosl = tl.y / r;
                        rgb v = rgb_scale(rgb_mul(rho, l->intensity), PTPB_INV_PI * cosl / (r * r) / (sub * sub));
                        if (k)
                            v = rgb_mul(v, rho_m);
                        film_deposit(f[k], px, py, units_opl_to_ns(t + r), v, &l->profile);
                    }
                }
            f[0]->samples[py * cam->width + px] = f[1]->samples[py * cam->width + px] = 1;
        }
    size_t n = (size_t)cam->width * cam->height * f[0]->bins * 3;
    for (size_t i = 0; i < n; i++)
        ref0[i] = f[0]->sums[i], ref1[i] = f[1]->sums[i]; /* one sample per pixel: sums = values */
    ptpb_film_destroy(f[0]);
    ptpb_film_destroy(f[1]);
}

static void test_mirror(void)
{
    int runs = 12, spp = quick ? 1024 : 2048;
    ptpb_scene *s = load_with(mirror_fmt, "{\"type\": \"transient_bdpt\", \"max_bounces\": 2}", spp);
    struct phys_stats st;
    double t0 = render_now_seconds();
    phys_render_stats(s, runs, 7, &st);
    double t1 = render_now_seconds();
    int np = st.w * st.h, T = st.bins;
    size_t cells = (size_t)np * T * 3;
    double *r0 = malloc(cells * 8), *r1 = malloc(cells * 8), *q0 = malloc(cells * 8), *q1 = malloc(cells * 8);
    mirror_reference(s, 32, r0, r1);
    mirror_reference(s, 16, q0, q1);
    /* groups: (pixel, pulse, channel); the pulses of a pixel must not share a bin */
    int *g = malloc(cells * sizeof *g), ng = np * 2 * 3, separated = 1;
    int *split = malloc(np * sizeof *split);
    double *ref = calloc(ng, 8), *qerr = calloc(ng, 8), *tref = calloc(np * 2, 8), *tq = calloc(np * 2, 8);
    double bin = (s->transient.t_max_ns - s->transient.t_min_ns) / T;
    for (int p = 0; p < np; p++) {
        int last0 = -1, first1 = T;
        for (int j = 0; j < T; j++) {
            size_t i = ((size_t)p * T + j) * 3 + 1;
            if (r0[i] > 0 || q0[i] > 0)
                last0 = j;
            if ((r1[i] > 0 || q1[i] > 0) && first1 == T)
                first1 = j;
        }
        separated &= last0 < first1 && last0 >= 0;
        split[p] = first1;
        double m[2][2] = {{0, 0}, {0, 0}}, mq[2][2] = {{0, 0}, {0, 0}};
        for (int j = 0; j < T; j++)
            for (int c = 0; c < 3; c++) {
                size_t i = ((size_t)p * T + j) * 3 + c;
                int k = j >= first1, gi = (p * 2 + k) * 3 + c;
                g[i] = gi;
                ref[gi] += r0[i] + r1[i];
                qerr[gi] += r0[i] + r1[i] - q0[i] - q1[i];
                if (c == 1) {
                    double tc = s->transient.t_min_ns + (j + 0.5) * bin;
                    m[k][0] += r0[i] + r1[i], m[k][1] += (r0[i] + r1[i]) * tc;
                    mq[k][0] += q0[i] + q1[i], mq[k][1] += (q0[i] + q1[i]) * tc;
                }
            }
        for (int k = 0; k < 2; k++) {
            tref[p * 2 + k] = m[k][1] / m[k][0];
            tq[p * 2 + k] = 2 * fabs(m[k][1] / m[k][0] - mq[k][1] / mq[k][0]);
        }
    }
    for (int i = 0; i < ng; i++) /* twice the change of each group's sum between resolutions */
        qerr[i] = 2 * fabs(qerr[i]);
    CHECK(separated);
    /* energies of both pulses per pixel and channel */
    double *mean = malloc(ng * 8), *se = malloc(ng * 8);
    phys_group_stats(&st, g, ng, mean, se);
    double worst[2] = {0, 0}, tot[2] = {0, 0}, tot_ref[2] = {0, 0};
    for (int i = 0; i < ng; i++) {
        int k = i / 3 % 2;
        worst[k] = fmax(worst[k], fabs(mean[i] / ref[i] - 1));
        tot[k] += mean[i], tot_ref[k] += ref[i];
    }
    printf("mirror, point light, 2 bounces, bdpt %d spp x %d runs (%.1f s): direct pulse %.4g (closed form %.4g, "
           "worst pixel %.1f%%), mirrored pulse %.4g (closed form %.4g, worst pixel %.1f%%)\n",
           spp, runs, t1 - t0, tot[0], tot_ref[0], 100 * worst[0], tot[1], tot_ref[1], 100 * worst[1]);
    CHECK(phys_compare("mirror: each pulse's energy per pixel", mean, se, ref, qerr, ng, 5.0, NULL) == 0);
    /* each pulse's mean arrival time (green) per pixel, over the runs */
    double *tm = calloc(np * 2, 8), *ts = calloc(np * 2, 8), worst_dt = 0;
    for (int p = 0; p < np; p++)
        for (int k = 0; k < 2; k++) {
            double s1 = 0, s2 = 0;
            for (int r = 0; r < runs; r++) {
                const double *d = st.run_data + (size_t)r * cells;
                double m0 = 0, m1 = 0;
                for (int j = k ? split[p] : 0; j < (k ? T : split[p]); j++) {
                    double v = d[((size_t)p * T + j) * 3 + 1];
                    m0 += v, m1 += v * (s->transient.t_min_ns + (j + 0.5) * bin);
                }
                double tmean = m0 > 0 ? m1 / m0 : 0;
                s1 += tmean, s2 += tmean * tmean;
            }
            tm[p * 2 + k] = s1 / runs;
            ts[p * 2 + k] = sqrt(fmax(0.0, s2 / runs - tm[p * 2 + k] * tm[p * 2 + k]) / (runs - 1));
            worst_dt = fmax(worst_dt, fabs(tm[p * 2 + k] - tref[p * 2 + k]));
        }
    printf("mirror: mean arrival times, worst |dt| %.4f ns (bins of %.2f ns); the mirrored pulse %.3f ns after the "
           "direct one in pixel 0\n",
           worst_dt, bin, tref[1] - tref[0]);
    CHECK(phys_compare("mirror: each pulse's mean arrival time per pixel", tm, ts, tref, tq, np * 2, 5.0, NULL) == 0);
    /* the path tracer cannot see the light in the mirror: nothing in the mirrored window */
    ptpb_scene *sp = load_with(mirror_fmt, "{\"type\": \"transient_path_tracer\", \"max_bounces\": 2}", 64);
    struct phys_stats pt;
    phys_render_stats(sp, 2, 9, &pt);
    double late = 0, early = 0;
    for (int p = 0; p < np; p++)
        for (int j = 0; j < T; j++)
            *(j >= split[p] ? &late : &early) += pt.mean[((size_t)p * T + j) * 3 + 1];
    printf("mirror: the path tracer's mirrored pulse %.3g (direct %.4g)\n", late, early);
    CHECK(late == 0 && early > 0);
    phys_stats_free(&pt);
    ptpb_scene_destroy(sp);
    free(g), free(split), free(ref), free(qerr), free(tref), free(tq), free(mean), free(se), free(tm), free(ts);
    free(r0), free(r1), free(q0), free(q1);
    phys_stats_free(&st);
    ptpb_scene_destroy(s);
}

/* ---------------------------------------------------------------- threads */

static void test_threads(void)
{
    ptpb_scene *s = load_with(mirror_fmt, "{\"type\": \"transient_bdpt\", \"max_bounces\": 2}", 16);
    const float *d[2];
    ptpb_film *f[2];
    for (int k = 0; k < 2; k++) {
        ptpb_render_options o;
        ptpb_render_options_default(&o);
        o.threads = k + 1;
        CHECK(ptpb_render(s, &o, &f[k]) == PTPB_OK);
        d[k] = ptpb_film_data(f[k]);
    }
    size_t n = (size_t)s->camera.width * s->camera.height * s->transient.bins * 3;
    double worst = 0, sum = 0;
    for (size_t i = 0; i < n; i++) {
        worst = fmax(worst, fabs(d[0][i] - d[1][i]));
        sum += d[0][i];
    }
    printf("threads: 1 vs 2 threads, largest cell difference %.3g (image sum %.4g)\n", worst, sum);
    CHECK(sum > 0 && worst <= 1e-5 * sum);
    ptpb_film_destroy(f[0]);
    ptpb_film_destroy(f[1]);
    ptpb_scene_destroy(s);
}

int main(int argc, char **argv)
{
    quick = check_quick();
    const char *only = argc > 1 ? argv[1] : NULL;
    static const struct {
        const char *name;
        void (*fn)(void);
    } cases[] = {{"plane", test_plane}, {"furnace", test_furnace}, {"media", test_media},
                 {"glass", test_glass}, {"mirror", test_mirror},   {"threads", test_threads},
                 {"equiangular", test_equiangular}, {"light_paths", test_light_paths}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++)
        if (!only || strcmp(only, cases[i].name) == 0) {
            double t0 = render_now_seconds();
            cases[i].fn();
            printf("[%s: %.1f s]\n", cases[i].name, render_now_seconds() - t0);
        }
    return check_summary("test_bdpt");
}
