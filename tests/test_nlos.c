/* test_nlos.c - the nlos camera against closed forms and between estimators.
 *
 * A relay wall z = 0 (lambert rho_w) and a hidden square patch (lambert rho_p, facing the
 * wall) in vacuum. A sensor point x_s sees the laser spot x_l's light after one bounce on
 * the patch (three bounces counting the laser's on the wall):
 *   L(x_s) = int_patch (rho_w / pi) (rho_p / pi) I(x_l -> y) cos_p1 cos_p2 cos_s / (d1^2 d2^2) dA
 * with I = P rho_w / pi cos_l (the wall re-emitting the pulse), arriving at
 * t = (d1 + d2) / c (first_and_last_legs false). The patch integral is a midpoint rule
 * (qerr from halving it), deposited into the film's bins. The path tracer's per-pixel and
 * per-bin sums must match it within 5 standard errors over independent runs, for a single
 * and a confocal scan; the photon method (surface photons at the wall from the laser spot)
 * must match the path tracer on the same single capture, and on a confocal capture in fog
 * (each scan point with light paths of its own); first_and_last_legs shifts every
 * pixel's response by its two legs exactly; and a point off the wall is a scene error.
 * An nlos camera gathers no beams, so its photon tracer stores none: the same light paths
 * leave the same surface photons with it (photon_tracer.no_beams) as without. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "core/units.h"
#include "core/vec.h"
#include "integrators/integrator.h"
#include "photons/photon_tracer.h"
#include "physics_util.h"

#define RHO_W 0.7
#define RHO_P 0.9
#define SIDE 0.3
#define PZ 0.8
#define PX 0.1
#define RES 4
#define BINS 60
#define T_MAX 12.0

static const double origin[3] = {0, 1.5, 2.0}, spot[3] = {-0.2, 0.1, 0};

static char *scene_json_fog(const char *scan, const char *integrator, int spp, int legs, int fog)
{
    char *buf = malloc(4096);
    char laser[96] = "";
    if (strcmp(scan, "single") == 0)
        snprintf(laser, sizeof laser, "\"laser_point\": [%g, %g, %g],", spot[0], spot[1], spot[2]);
    snprintf(buf, 4096,
             "{%s \"bsdfs\": [{\"name\": \"wall\", \"type\": \"lambert\", \"albedo\": %g},"
             " {\"name\": \"patch\", \"type\": \"lambert\", \"albedo\": %g}],"
             " \"primitives\": [{\"name\": \"wall\", \"type\": \"quad\", \"bsdf\": \"wall\","
             "   \"transform\": {\"scale\": [3, 1, 3], \"rotation\": [90, 0, 0]}},"
             "  {\"name\": \"patch\", \"type\": \"quad\", \"bsdf\": \"patch\","
             "   \"transform\": {\"scale\": [%g, 1, %g], \"rotation\": [-90, 0, 0], \"position\": [%g, 0, %g]}}],"
             " \"camera\": {\"type\": \"nlos\", \"scan\": \"%s\","
             "  \"grid\": {\"center\": [0, 0, 0], \"u\": [1, 0, 0], \"v\": [0, 1, 0], \"size\": [1, 1],"
             "   \"resolution\": [%d, %d]}, %s"
             "  \"laser_origin\": [%g, %g, %g], \"sensor_origin\": [%g, %g, %g],"
             "  \"first_and_last_legs\": %s, \"laser_power\": 2 %s},"
             " \"integrator\": %s,"
             " \"renderer\": {\"spp\": %d}, \"transient\": {\"t_min\": 0, \"t_max\": %g, \"bins\": %d}}",
             fog ? "\"media\": [{\"name\": \"fog\", \"type\": \"homogeneous\", \"sigma_s\": 0.4, \"sigma_a\": 0.1}]," : "",
             RHO_W, RHO_P, SIDE, SIDE, PX, PZ, scan, RES, RES, laser, origin[0], origin[1], origin[2], origin[0],
             origin[1], origin[2], legs ? "true" : "false", fog ? ", \"medium\": \"fog\"" : "", integrator, spp, T_MAX,
             BINS);
    return buf;
}

static char *scene_json(const char *scan, const char *integrator, int spp, int legs)
{
    return scene_json_fog(scan, integrator, spp, legs, 0);
}

static double dist3(const double *a, const double *b)
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

/* The closed form over an m x m midpoint rule: out[pixel * BINS + bin] (summed channels
 * are equal: grey albedos, so one channel). */
static void reference(int confocal, int m, double *out)
{
    memset(out, 0, sizeof *out * RES * RES * BINS);
    double bin_ns = T_MAX / BINS, dA = SIDE * SIDE / ((double)m * m), P = 2.0;
    for (int j = 0; j < RES; j++)
        for (int i = 0; i < RES; i++) {
            double xs[3] = {((i + 0.5) / RES - 0.5), ((j + 0.5) / RES - 0.5), 0};
            const double *xl = confocal ? xs : spot;
            for (int b = 0; b < m; b++)
                for (int a = 0; a < m; a++) {
                    double y[3] = {PX + ((a + 0.5) / m - 0.5) * SIDE, ((b + 0.5) / m - 0.5) * SIDE, PZ};
                    double d1 = dist3(xl, y), d2 = dist3(y, xs);
                    /* wall normal +z, patch normal -z: every cosine is z / d */
                    double cos_l = PZ / d1, cos_p1 = PZ / d1, cos_p2 = PZ / d2, cos_s = PZ / d2;
                    double I = P * RHO_W / PTPB_PI * cos_l;
                    double L = RHO_W / PTPB_PI * RHO_P / PTPB_PI * I * cos_p1 * cos_p2 * cos_s / (d1 * d1 * d2 * d2) * dA;
                    int bin = (int)floor(units_opl_to_ns(d1 + d2) / bin_ns);
                    if (bin >= 0 && bin < BINS)
                        out[(j * RES + i) * BINS + bin] += L;
                }
        }
}

/* Per-pixel and per-bin sums (channel 1) of the runs against the closed form. */
static void against_reference(const char *what, const struct phys_stats *st, int confocal)
{
    int np = RES * RES;
    size_t n = (size_t)np * BINS * 3;
    double *ref = malloc(sizeof *ref * np * BINS), *coarse = malloc(sizeof *ref * np * BINS);
    reference(confocal, 240, ref);
    reference(confocal, 120, coarse);
    int *gp = malloc(n * sizeof *gp), *gb = malloc(n * sizeof *gb);
    for (size_t c = 0; c < n; c++) {
        int p = (int)(c / (BINS * 3)), bin = (int)(c / 3 % BINS), ch = (int)(c % 3);
        gp[c] = ch == 1 ? p : -1;
        gb[c] = ch == 1 ? bin : -1;
    }
    double mean[RES * RES + BINS], se[RES * RES + BINS], r[RES * RES + BINS], q[RES * RES + BINS];
    /* per pixel */
    phys_group_stats(st, gp, np, mean, se);
    for (int p = 0; p < np; p++) {
        r[p] = q[p] = 0;
        for (int b = 0; b < BINS; b++) {
            r[p] += ref[p * BINS + b];
            q[p] += coarse[p * BINS + b];
        }
        q[p] = fabs(q[p] - r[p]);
    }
    char name[128];
    snprintf(name, sizeof name, "%s: per pixel", what);
    CHECK(phys_compare(name, mean, se, r, q, np, 5.0, NULL) == 0);
    double tot = 0, tot_ref = 0, tot_se2 = 0;
    for (int p = 0; p < np; p++)
        tot += mean[p], tot_ref += r[p], tot_se2 += se[p] * se[p];
    printf("%s: total %.6g, closed form %.6g (%+.2f%% +- %.2f%%)\n", what, tot, tot_ref, 100 * (tot / tot_ref - 1),
           100 * sqrt(tot_se2) / tot_ref);
    /* per bin over the pixels: the time profile */
    phys_group_stats(st, gb, BINS, mean, se);
    int first = -1, first_ref = -1;
    for (int b = 0; b < BINS; b++) {
        r[b] = q[b] = 0;
        for (int p = 0; p < np; p++) {
            r[b] += ref[p * BINS + b];
            q[b] += coarse[p * BINS + b];
        }
        q[b] = fabs(q[b] - r[b]);
        if (first < 0 && mean[b] > 0)
            first = b;
        if (first_ref < 0 && r[b] > 0)
            first_ref = b;
    }
    snprintf(name, sizeof name, "%s: per bin", what);
    CHECK(phys_compare(name, mean, se, r, q, BINS, 5.0, NULL) == 0);
    /* the first return: the shortest spot -> patch -> sensor point path over the pixels */
    printf("%s: first return in bin %d (closed form %d, %.3f ns)\n", what, first, first_ref,
           first_ref * T_MAX / BINS);
    CHECK(first == first_ref);
    free(ref), free(coarse), free(gp), free(gb);
}

static const char *const pt = "{\"type\": \"transient_path_tracer\", \"max_bounces\": 2}";

static void closed_form(int quick)
{
    const char *scans[2] = {"single", "confocal"};
    for (int k = 0; k < 2; k++) {
        char *json = scene_json(scans[k], pt, quick ? 4096 : 32768, 0);
        ptpb_scene *s = phys_load(json, NULL, 0);
        struct phys_stats st;
        phys_render_stats(s, 8, 11, &st);
        against_reference(scans[k], &st, k == 1);
        phys_stats_free(&st);
        ptpb_scene_destroy(s);
        free(json);
    }
}

/* first_and_last_legs: pixel p's response moves by (|x_l - origin| + |x_s - origin|) / c. */
static void legs(void)
{
    char *a = scene_json("single", pt, 512, 0), *b = scene_json("single", pt, 512, 1);
    /* a window that holds the late (timed legs) response too */
    const char *const wide[] = {"transient.t_max=40", "transient.bins=200"};
    ptpb_scene *sa = phys_load(a, wide, 2), *sb = phys_load(b, wide, 2);
    ptpb_render_options o;
    ptpb_render_options_default(&o);
    ptpb_film *fa, *fb;
    CHECK(ptpb_render(sa, &o, &fa) == PTPB_OK && ptpb_render(sb, &o, &fb) == PTPB_OK);
    const float *da = ptpb_film_data(fa), *db = ptpb_film_data(fb);
    double bin_ns = 40.0 / 200;
    for (int p = 0; p < RES * RES; p += 5) {
        double xs[3] = {((p % RES + 0.5) / RES - 0.5), ((p / RES + 0.5) / RES - 0.5), 0};
        double shift = units_opl_to_ns(dist3(spot, origin) + dist3(xs, origin));
        double ta = 0, wa = 0, tb = 0, wb = 0;
        for (int j = 0; j < 200; j++) {
            ta += (j + 0.5) * bin_ns * da[((size_t)p * 200 + j) * 3 + 1], wa += da[((size_t)p * 200 + j) * 3 + 1];
            tb += (j + 0.5) * bin_ns * db[((size_t)p * 200 + j) * 3 + 1], wb += db[((size_t)p * 200 + j) * 3 + 1];
        }
        /* the same samples (same seed), each moved by the shift, binned: within a bin */
        CHECK(wa > 0 && wb > 0);
        CHECK_NEAR(tb / wb - ta / wa, shift, bin_ns);
    }
    ptpb_film_destroy(fa), ptpb_film_destroy(fb);
    ptpb_scene_destroy(sa), ptpb_scene_destroy(sb);
    free(a), free(b);
}

/* The photon method (surface photons on the wall, from photons emitted at the spot,
 * after the patch or the fog) against the path tracer on the same single capture, in
 * vacuum and in fog (the wall's front filled with it). */
static void photons(int quick, int fog)
{
    char *a = scene_json_fog("single", fog ? "{\"type\": \"transient_path_tracer\", \"max_bounces\": 3}" : pt,
                             quick ? 2048 : 8192, 0, fog);
    char method[256];
    snprintf(method, sizeof method,
             "{\"type\": \"progressive_photon_beams\", \"max_bounces\": %d, \"iterations\": %d,"
             " \"photons_per_iteration\": 100000, \"time_bandwidth\": 0, \"surface_radius\": 0.04}",
             fog ? 3 : 2, quick ? 4 : 16);
    char *b = scene_json_fog("single", method, 1, 0, fog);
    ptpb_scene *sa = phys_load(a, NULL, 0), *sb = phys_load(b, NULL, 0);
    struct phys_stats ra, rb;
    phys_render_stats(sa, 4, 100, &ra);
    phys_render_stats(sb, 4, 200, &rb);
    phys_compare_runs(fog ? "photon beams vs path tracer, fog" : "photon beams vs path tracer", &rb, &ra, 0.03);
    phys_stats_free(&ra), phys_stats_free(&rb);
    ptpb_scene_destroy(sa), ptpb_scene_destroy(sb);
    free(a), free(b);
}

/* The photon tracer of an nlos render in fog stores no beams (no_beams), and its light
 * paths leave the same surface photons as when it stores them. */
static void no_beams(void)
{
    char *j = scene_json_fog("single", "{\"type\": \"progressive_photon_beams\", \"max_bounces\": 3}", 1, 0, 1);
    ptpb_scene *s = phys_load(j, NULL, 0);
    struct photon_settings ps = {4000, 3, 5, 0, 1, 3, T_MAX, 0};
    struct photon_tracer with, without;
    CHECK(photon_tracer_init(&with, s, &ps) == PTPB_OK);
    CHECK(photon_tracer_init(&without, s, &ps) == PTPB_OK);
    without.no_beams = 1;
    CHECK(photon_tracer_run(&with, s, 0, 2) == PTPB_OK);
    CHECK(photon_tracer_run(&without, s, 0, 2) == PTPB_OK);
    printf("nlos photon tracer: %zu beams and %zu surface photons stored; with no_beams %zu and %zu\n", with.beams.n,
           with.photons.n, without.beams.n, without.photons.n);
    CHECK(with.beams.n > 1000 && without.beams.n == 0);
    int same = with.photons.n == without.photons.n && with.photons.n > 100;
    for (size_t i = 0; same && i < with.photons.n; i++) {
        const struct photon *a = &with.photons.photons[i], *b = &without.photons.photons[i];
        same = a->p.x == b->p.x && a->p.y == b->p.y && a->p.z == b->p.z && a->phi.r == b->phi.r &&
               a->phi.b == b->phi.b && a->opl0 == b->opl0 && a->events == b->events;
    }
    CHECK(same);
    photon_tracer_fini(&with);
    photon_tracer_fini(&without);
    ptpb_scene_destroy(s);
    free(j);
}

/* transient_bdpt (the sensor point as a delta camera, the laser spot as a Lambertian
 * point light): against the closed form for both scans in vacuum, and against the path
 * tracer in fog: single scan with first_and_last_legs, confocal from 1 ns on (a
 * confocal capture in fog diverges at t -> 0: the light that the fog right at the spot
 * sends back to it, as the 1 / r^2 of both legs). */
static void bdpt(int quick)
{
    const char *bd = "{\"type\": \"transient_bdpt\", \"max_bounces\": 2}";
    const char *scans[2] = {"single", "confocal"};
    for (int k = 0; k < 2; k++) {
        char *json = scene_json(scans[k], bd, quick ? 512 : 1024, 0), what[64];
        ptpb_scene *s = phys_load(json, NULL, 0);
        struct phys_stats st;
        double t0 = render_now_seconds();
        phys_render_stats(s, 16, 31, &st);
        snprintf(what, sizeof what, "bdpt, %s (%.1f s)", scans[k], render_now_seconds() - t0);
        against_reference(what, &st, k == 1);
        phys_stats_free(&st);
        ptpb_scene_destroy(s);
        free(json);
    }
    const char *bd3 = "{\"type\": \"transient_bdpt\", \"max_bounces\": 3}";
    const char *pt3 = "{\"type\": \"transient_path_tracer\", \"max_bounces\": 3}";
    for (int k = 0; k < 2; k++) {
        const char *const window[2][3] = {{"transient.t_min=0", "transient.t_max=40", "transient.bins=80"},
                                          {"transient.t_min=1", "transient.t_max=21", "transient.bins=50"}};
        char *a = scene_json_fog(scans[k], bd3, quick ? 128 : 512, k == 0, 1);
        char *b = scene_json_fog(scans[k], pt3, quick ? 256 : 1024, k == 0, 1);
        ptpb_scene *sa = phys_load(a, window[k], 3), *sb = phys_load(b, window[k], 3);
        struct phys_stats ra, rb;
        double t0 = render_now_seconds();
        phys_render_stats(sa, 8, 41, &ra);
        double t1 = render_now_seconds();
        phys_render_stats(sb, 8, 51, &rb);
        char what[160];
        snprintf(what, sizeof what, "bdpt vs path tracer, fog, %s%s (%.1f s, %.1f s)", scans[k],
                 k ? ", from 1 ns" : ", first and last legs", t1 - t0, render_now_seconds() - t1);
        phys_compare_runs(what, &ra, &rb, 0.0);
        phys_stats_free(&ra), phys_stats_free(&rb);
        ptpb_scene_destroy(sa), ptpb_scene_destroy(sb);
        free(a), free(b);
    }
}

/* A confocal scan with the photon method: every scan point traces its own light paths
 * from its own spot (integrators/confocal_photons.c), against the path tracer's confocal
 * capture, with the wall's front in fog. The window starts at 0.6 ns: a confocal bin from
 * t = 0 holds the fog's divergent backscatter at the spot (docs/nlos.md), which the path
 * tracer cannot estimate with finite variance; 19 bins of 0.6 ns, so that most runs see
 * every bin (PTPB_QUICK too). Tolerances as in the single scan's test:
 * 5 standard errors (8 runs each) plus 3 % for the surface kernel. Then the same render
 * with 1 and 2 threads must be the same film. */
static void photons_confocal(int quick)
{
    const char *const window[] = {"transient.t_min=0.6", "transient.bins=19"};
    char *a = scene_json_fog("confocal", "{\"type\": \"transient_path_tracer\", \"max_bounces\": 3}",
                             quick ? 512 : 2048, 0, 1);
    char method[256];
    snprintf(method, sizeof method,
             "{\"type\": \"progressive_photon_beams\", \"max_bounces\": 3, \"iterations\": %d,"
             " \"photons_per_iteration\": %d, \"time_bandwidth\": 0, \"surface_radius\": 0.04}",
             quick ? 1 : 2, quick ? 8000 : 16000);
    char *b = scene_json_fog("confocal", method, 1, 0, 1);
    ptpb_scene *sa = phys_load(a, window, 2), *sb = phys_load(b, window, 2);
    struct phys_stats ra, rb;
    phys_render_stats(sa, 8, 300, &ra);
    phys_render_stats(sb, 8, 400, &rb);
    phys_compare_runs("confocal photon beams vs path tracer, fog", &rb, &ra, 0.03);
    phys_stats_free(&ra), phys_stats_free(&rb);
    /* the scan points are dealt out to the threads: the same film with 1 and 2 (2000
     * paths per point) */
    ptpb_scene_destroy(sb);
    const char *const few[] = {"transient.t_min=0.6", "transient.bins=19", "integrator.photons_per_iteration=2000"};
    sb = phys_load(b, few, 3);
    ptpb_render_options o;
    ptpb_render_options_default(&o);
    ptpb_film *f[2];
    for (int k = 0; k < 2; k++) {
        o.threads = k + 1;
        CHECK(ptpb_render(sb, &o, &f[k]) == PTPB_OK);
    }
    int w, h, bins;
    ptpb_film_dims(f[0], &w, &h, &bins);
    double sum = 0;
    for (size_t i = 0; i < (size_t)w * h * bins * 3; i++)
        sum += ptpb_film_data(f[0])[i];
    CHECK(sum > 0);
    CHECK(memcmp(ptpb_film_data(f[0]), ptpb_film_data(f[1]), sizeof(float) * w * h * bins * 3) == 0);
    ptpb_film_destroy(f[0]), ptpb_film_destroy(f[1]);
    ptpb_scene_destroy(sa), ptpb_scene_destroy(sb);
    free(a), free(b);
}

int main(int argc, char **argv)
{
    int quick = check_quick();
    if (argc > 1 && strcmp(argv[1], "bdpt") == 0) { /* only this case */
        bdpt(quick);
        return check_summary("test_nlos");
    }
    no_beams();
    closed_form(quick);
    legs();
    photons(quick, 0);
    photons(quick, 1);
    photons_confocal(quick);
    bdpt(quick);
    return check_summary("test_nlos");
}
