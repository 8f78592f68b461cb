/* test_photon_nee.c - direct light by next-event estimation in the photon methods
 * (camera_path.c: NEE at the camera path's diffuse end vertex, integrators/nee.c;
 * photon_tracer.c: surface photons only for light that met a specular or medium event):
 * - plane: a diffuse plane under a point light in vacuum (8 x 8 pixels, 256 iterations of
 *   20 000 light paths, R_s = 5 cm, progressive_photon_beams, one camera sample per pixel
 *   and iteration): every pixel within 3% of the closed form rho/pi I cos / d^2
 *   (phys_plane_reference; surface photons alone: 15% off at this budget), and its mean
 *   arrival time within 5 standard errors (bounded from the pixel's time range);
 * - furnace: a closed lambert sphere with a point light at its centre, camera inside,
 *   max_bounces 3: every pixel sees rho/pi I/r^2 (1 + rho + rho^2) (direct by NEE, the
 *   rest by surface photons; a ball query on a sphere is unbiased for a uniform density),
 *   within 5 standard errors over independent runs, for all three photon methods;
 * - lights: the plane under an area light and a spot light, one bounce: the photon method
 *   (NEE without MIS) against the path tracer (NEE with MIS, and BSDF-sampled hits of the
 *   area light) within 5 standard errors, per pixel and per time bin;
 * - the sum of the parts: a diffuse plane through a ball of fog under a point light,
 *   max_bounces 2: NEE (through the fog's transmittance) + beams + surface photons
 *   against the path tracer, per pixel and per time bin, within 5 standard errors of the
 *   difference plus 1% of each value (the kernels' bias; the beams' single-scattering
 *   cases measure 0.01-0.7% at these radii).
 * PTPB_QUICK=1: fewer light paths or path-tracer samples; the same tolerances. An
 * argument runs only the case of that name (plane, furnace, lights, parts). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "core/units.h"
#include "integrators/integrator.h"
#include "physics_util.h"
#include "scene/scene.h"

/* ---------------------------------------------------------------- plane */

static const char *plane_fmt =
    "{\"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.2]}],"
    " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"scale\": 40}},"
    "   {\"type\": \"point\", \"position\": [0.3, 1.0, -0.2], \"emission\": 2}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [8, 8], \"fov\": 50,"
    "   \"transform\": {\"position\": [0.2, 2.0, 0.1], \"look_at\": [0, 0, 0], \"up\": [0, 0, -1]}},"
    " \"integrator\": {\"type\": \"progressive_photon_beams\", \"max_bounces\": 1, \"iterations\": %d,"
    "   \"photons_per_iteration\": %d, \"spp_per_iteration\": 1, \"surface_radius\": 0.05},"
    " \"renderer\": {\"seed\": 3},"
    " \"transient\": {\"t_min\": 2, \"t_max\": 16, \"bins\": 56}}";

static void test_plane(int quick)
{
    char json[4096];
    /* quick: fewer light paths (with one bounce they only cost time: the camera's NEE
     * sees all the light), the same camera samples */
    int iterations = 256, paths = quick ? 5000 : 20000;
    snprintf(json, sizeof json, plane_fmt, iterations, paths);
    ptpb_scene *s = phys_load(json, NULL, 0);
    ptpb_render_options o;
    ptpb_render_options_default(&o);
    ptpb_film *f;
    double t0 = render_now_seconds();
    if (ptpb_render(s, &o, &f) != PTPB_OK) {
        fprintf(stderr, "render: %s\n", ptpb_error_message());
        exit(2);
    }
    double t1 = render_now_seconds();
    int w, h, T;
    ptpb_film_dims(f, &w, &h, &T);
    size_t cells = (size_t)w * h * T * 3;
    double *ref = malloc(cells * sizeof *ref), *ref2 = malloc(cells * sizeof *ref2);
    phys_plane_reference(s, 24, ref);
    phys_plane_reference(s, 48, ref2);
    const float *d = ptpb_film_data(f);
    double bin = (s->transient.t_max_ns - s->transient.t_min_ns) / T;
    double worst = 0, worst_q = 0, worst_t = 0;
    int worst_p = -1, fails_t = 0;
    for (int p = 0; p < w * h; p++) {
        for (int c = 0; c < 3; c++) {
            double m = 0, r = 0, r1 = 0;
            for (int j = 0; j < T; j++) {
                size_t i = ((size_t)p * T + j) * 3 + c;
                m += d[i];
                r += ref2[i];
                r1 += ref[i];
            }
            double e = fabs(m / r - 1);
            if (e > worst) {
                worst = e;
                worst_p = p;
            }
            worst_q = fmax(worst_q, fabs(r1 / r - 1));
        }
        /* mean arrival time (green), from bin centres in both; a sample's time lies in the
         * pixel's range [lo, hi] of the reference, so its standard error is at most
         * (hi - lo) / (2 sqrt(N)) with N = iterations samples */
        double m0 = 0, m1 = 0, r0 = 0, r1 = 0, lo = INFINITY, hi = -INFINITY;
        for (int j = 0; j < T; j++) {
            size_t i = ((size_t)p * T + j) * 3 + 1;
            double tc = s->transient.t_min_ns + (j + 0.5) * bin;
            m0 += d[i], m1 += d[i] * tc, r0 += ref2[i], r1 += ref2[i] * tc;
            if (ref2[i] > 0)
                lo = fmin(lo, tc - 0.5 * bin), hi = fmax(hi, tc + 0.5 * bin);
        }
        double dt = fabs(m1 / m0 - r1 / r0), tol = 5 * (hi - lo) / (2 * sqrt((double)iterations));
        worst_t = fmax(worst_t, dt / tol);
        fails_t += !(dt <= tol);
    }
    printf("plane, point light, 8x8, %d iterations x %d paths, R_s 5 cm: %.1f s; worst pixel %.2f%% off the "
           "closed form (pixel %d; quadrature %.3f%%); mean arrival time: worst %.2f of its tolerance\n",
           iterations, paths, t1 - t0, 100 * worst, worst_p, 100 * worst_q, worst_t);
    CHECK(worst <= 0.03);
    CHECK(fails_t == 0);
    free(ref), free(ref2);
    ptpb_film_destroy(f);
    ptpb_scene_destroy(s);
}

/* ---------------------------------------------------------------- furnace */

/* A lambert sphere of radius 1 around a point light of intensity 1 at its centre. */
static const char *furnace_fmt =
    "{\"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.2]}],"
    " \"primitives\": [{\"type\": \"sphere\", \"bsdf\": \"white\", \"transform\": {\"scale\": 1}},"
    "   {\"type\": \"point\", \"position\": [0, 0, 0], \"emission\": 1}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [4, 4], \"fov\": 60,"
    "   \"transform\": {\"position\": [0.3, 0.2, 0.1], \"look_at\": [0, 0, -1], \"up\": [0, 1, 0]}},"
    " \"integrator\": {\"type\": \"%s\", \"max_bounces\": 3, \"iterations\": 8,"
    "   \"photons_per_iteration\": 20000, \"spp_per_iteration\": 4, \"surface_radius\": 0.05}}";

static void test_furnace(const char *method)
{
    char json[4096];
    snprintf(json, sizeof json, furnace_fmt, method);
    ptpb_scene *s = phys_load(json, NULL, 0);
    CHECK_NEAR(s->shapes[0].radius, 1.0, 1e-12);
    struct phys_stats st;
    int runs = 8; /* fewer: standard errors from too few degrees of freedom */
    double t0 = render_now_seconds();
    phys_render_stats(s, runs, 11, &st);
    double t1 = render_now_seconds();
    int n = st.w * st.h * 3;
    double *ref = malloc(n * sizeof *ref), worst = 0;
    const double rho[3] = {0.8, 0.5, 0.2};
    for (int i = 0; i < n; i++) {
        double a = rho[i % 3];
        ref[i] = a / PTPB_PI * (1 + a + a * a);
        worst = fmax(worst, fabs(st.mean[i] / ref[i] - 1));
    }
    char what[160];
    snprintf(what, sizeof what, "furnace (lambert sphere, point light at its centre, 3 bounces), %s", method);
    printf("%s: %d runs in %.1f s; worst pixel %.2f%% off the closed form\n", what, runs, t1 - t0, 100 * worst);
    CHECK(phys_compare(what, st.mean, st.se, ref, NULL, n, 5.0, NULL) == 0);
    free(ref);
    phys_stats_free(&st);
    ptpb_scene_destroy(s);
}

/* ---------------------------------------------------------------- the sum of the parts */

/* A lambert plane through a ball of fog (a null sphere of radius 1.5 m, vacuum outside)
 * under a point light outside the camera's view (camera rays never pass near it),
 * max_bounces 2: direct light on the plane (NEE through the fog and, beyond the ball,
 * through its null boundary), single and double scattering in the fog (beams, also off
 * the plane), fog -> plane (surface photons). Every segment inside the ball ends on its
 * boundary, so no beam is cut by the film window (t_max 40 ns holds every path). */
static const char *parts_fmt =
    "{\"media\": [{\"name\": \"fog\", \"type\": \"homogeneous\", \"sigma_s\": [0.5, 0.4, 0.3],"
    " \"sigma_a\": [0.05, 0.1, 0.05], \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.3}}],"
    " \"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.3]},"
    "   {\"name\": \"pass\", \"type\": \"null\"}],"
    " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"scale\": 4}},"
    "   {\"type\": \"sphere\", \"bsdf\": \"pass\", \"int_medium\": \"fog\", \"transform\": {\"scale\": 1.5}},"
    "   {\"type\": \"point\", \"position\": [0.7, 0.8, -0.3], \"emission\": 2, \"medium\": \"fog\"}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [6, 6], \"fov\": 60, \"medium\": \"fog\","
    "   \"transform\": {\"position\": [0.1, 1.2, 0.1], \"look_at\": [0, 0, 0], \"up\": [0, 0, -1]}},"
    " \"integrator\": %s,"
    " \"renderer\": {\"spp\": %d},"
    " \"transient\": {\"t_min\": 0, \"t_max\": 40, \"bins\": 20}}";

/* quick: half the light paths per iteration, the same tolerances */
static void test_parts(int quick)
{
    char json[4096], integ[512];
    int runs = 8;
    snprintf(integ, sizeof integ,
             "{\"type\": \"progressive_photon_beams\", \"max_bounces\": 2, \"iterations\": 8,"
             " \"photons_per_iteration\": %d, \"spp_per_iteration\": 8, \"radius\": 0.01, \"surface_radius\": 0.03,"
             " \"time_bandwidth\": 0}",
             quick ? 4000 : 8000);
    snprintf(json, sizeof json, parts_fmt, integ, 1);
    ptpb_scene *sb = phys_load(json, NULL, 0);
    snprintf(json, sizeof json, parts_fmt, "{\"type\": \"transient_path_tracer\", \"max_bounces\": 2}",
             quick ? 1024 : 2048);
    ptpb_scene *sp = phys_load(json, NULL, 0);
    struct phys_stats a, b;
    double t0 = render_now_seconds();
    phys_render_stats(sb, runs, 100, &a);
    double t1 = render_now_seconds();
    phys_render_stats(sp, runs, 200, &b);
    double t2 = render_now_seconds();
    char what[200];
    snprintf(what, sizeof what,
             "plane in fog, point light, 2 bounces, beams 1D + NEE + surface photons"
             " (a: photon method %.1f s, b: path tracer %.1f s)",
             t1 - t0,
             t2 - t1);
    phys_compare_runs(what, &a, &b, 0.01);
    phys_stats_free(&a);
    phys_stats_free(&b);
    ptpb_scene_destroy(sb);
    ptpb_scene_destroy(sp);
}

/* ---------------------------------------------------------------- area and spot lights */

/* The plane in vacuum under a small area light (a null quad that emits downwards) and a
 * spot light, one bounce: all light is NEE's, with MIS in the path tracer and none in
 * the photon method (nothing else samples it there). No kernel is involved, so no bias
 * allowance: within 5 standard errors of the difference. */
static const char *lights_fmt =
    "{\"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.2]},"
    "   {\"name\": \"pass\", \"type\": \"null\"}],"
    " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"scale\": 40}},"
    "   {\"type\": \"quad\", \"bsdf\": \"pass\", \"emission\": [3, 2, 1],"
    "    \"transform\": {\"position\": [0.3, 1.0, -0.2], \"rotation\": [0, 0, 180], \"scale\": 0.4}},"
    "   {\"type\": \"spot\", \"position\": [-0.4, 0.8, 0.3], \"look_at\": [-0.2, 0, 0], \"emission\": [1, 2, 3],"
    "    \"angle\": 40, \"falloff\": 10}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [6, 6], \"fov\": 60,"
    "   \"transform\": {\"position\": [0.2, 2.0, 0.1], \"look_at\": [0, 0, 0], \"up\": [0, 0, -1]}},"
    " \"integrator\": %s,"
    " \"renderer\": {\"spp\": %d},"
    " \"transient\": {\"t_min\": 2, \"t_max\": 20, \"bins\": 36}}";

static void test_lights(void)
{
    char json[4096];
    int runs = 16; /* 6 runs: a standard error from 5 degrees of freedom, too heavy-tailed for 5 sigma */
    snprintf(json, sizeof json, lights_fmt,
             "{\"type\": \"progressive_photon_beams\", \"max_bounces\": 1, \"iterations\": 8,"
             " \"photons_per_iteration\": 1000, \"spp_per_iteration\": 16}",
             1);
    ptpb_scene *sb = phys_load(json, NULL, 0);
    snprintf(json, sizeof json, lights_fmt, "{\"type\": \"transient_path_tracer\", \"max_bounces\": 1}", 128);
    ptpb_scene *sp = phys_load(json, NULL, 0);
    struct phys_stats a, b;
    double t0 = render_now_seconds();
    phys_render_stats(sb, runs, 500, &a);
    double t1 = render_now_seconds();
    phys_render_stats(sp, runs, 600, &b);
    double t2 = render_now_seconds();
    char what[200];
    snprintf(what, sizeof what,
             "plane, area and spot lights, 1 bounce, NEE without MIS vs the path tracer"
             " (a: photon method %.1f s, b: path tracer %.1f s)",
             t1 - t0,
             t2 - t1);
    phys_compare_runs(what, &a, &b, 0.0);
    phys_stats_free(&a);
    phys_stats_free(&b);
    ptpb_scene_destroy(sb);
    ptpb_scene_destroy(sp);
}

int main(int argc, char **argv)
{
    int quick = check_quick();
    const char *only = argc > 1 ? argv[1] : NULL;
    if (!only || strcmp(only, "plane") == 0)
        test_plane(quick);
    if (!only || strcmp(only, "furnace") == 0) {
        test_furnace("progressive_photon_beams");
        test_furnace("photon_beams");
        test_furnace("photon_points");
    }
    if (!only || strcmp(only, "lights") == 0)
        test_lights();
    if (!only || strcmp(only, "parts") == 0)
        test_parts(quick);
    return check_summary("test_photon_nee");
}
