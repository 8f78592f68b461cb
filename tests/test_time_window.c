/* test_time_window.c - any window, same values (issue 8, must-show 5): a render over a
 * narrow window [t_min, t_max) gives the values that the whole cube gives for those bins.
 *
 * The scene is an infinite chromatic medium with a point light and the camera inside it,
 * multiple scattering (max_bounces 3), so camera paths have one segment and light paths
 * take their random numbers from their own streams: with the same seed, the gate and the
 * cube see the same light paths up to the gate's reach, and wherever the estimator draws
 * no random number per contribution (1D kernel: histogram, box and Epanechnikov temporal
 * kernels; 2D kernel with the uniform footprint and the histogram) the gate's bins equal
 * the cube's up to float summation order (relative 1e-5). Where it does (2D kernel with
 * the exponential footprint, or a temporal kernel), the paired difference gate - cube is
 * averaged over independent seeds and must be within 5 standard errors of zero. Cases:
 * warped and unwarped time, one bin and several bins, windows whose kernels reach in
 * from outside (the light that was lost when paths ended at c t_max). And the beams that
 * cannot meet the window are not stored: with the window given to the photon tracer, an
 * iteration's beams are exactly those of the same iteration traced without it that have
 * a part in the window (time_window_part), in the same order. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "photons/photon_tracer.h"
#include "photons/time_window.h"
#include "physics_util.h"
#include "ptpb.h"

static const char *scene_fmt =
    "{\"media\": [{\"name\": \"m\", \"type\": \"homogeneous\", \"sigma_s\": [0.5, 0.8, 0.3],"
    " \"sigma_a\": [0.1, 0.05, 0.2], \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.3}}],"
    " \"primitives\": [{\"type\": \"point\", \"position\": [0.3, 0.1, 1.2], \"emission\": [1, 2, 3], \"medium\": \"m\"}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [6, 4], \"fov\": 40, \"medium\": \"m\","
    "   \"transform\": {\"position\": [0, 0, 0], \"look_at\": [0, 0, 1], \"up\": [0, 1, 0]}},"
    " \"integrator\": {\"type\": \"progressive_photon_beams\", \"max_bounces\": 3, \"iterations\": %d,"
    "   \"photons_per_iteration\": %d, \"radius\": 0.05, \"kernel\": \"%s\", \"footprint\": \"%s\","
    "   \"time_bandwidth\": %g, \"temporal_kernel\": \"%s\"},"
    " \"renderer\": {\"seed\": 1, \"threads\": 2},"
    " \"transient\": {\"t_min\": %g, \"t_max\": %g, \"bins\": %d, \"unwarp\": %s}}";

struct window_case {
    const char *kernel, *footprint, *tkernel;
    double T;
    int unwarp;
    int exact; /* no random number per contribution: gate == cube to float rounding */
};

/* The cube: 0-16 ns in 80 bins of 0.2 ns. */
enum { CUBE_BINS = 80 };
static const double cube_t0 = 0.0, cube_t1 = 16.0;

static ptpb_film *render(const struct window_case *c, double t0, double t1, int bins, uint64_t seed, int iterations)
{
    char json[4096];
    snprintf(json, sizeof json, scene_fmt, iterations, 3000, c->kernel, c->footprint, c->T, c->tkernel, t0, t1, bins,
             c->unwarp ? "true" : "false");
    ptpb_scene *s = phys_load(json, NULL, 0);
    ptpb_render_options o;
    ptpb_render_options_default(&o);
    o.seed_set = 1;
    o.seed = seed;
    ptpb_film *f;
    if (ptpb_render(s, &o, &f) != PTPB_OK) {
        fprintf(stderr, "render: %s\n", ptpb_error_message());
        exit(2);
    }
    ptpb_scene_destroy(s);
    return f;
}

/* Sum over pixels and channels of bins [j0, j0 + n) of a film with `bins` bins. */
static double window_sum(const ptpb_film *f, int j0, int n)
{
    int w, h, b;
    ptpb_film_dims(f, &w, &h, &b);
    const float *d = ptpb_film_data(f);
    double sum = 0;
    for (int p = 0; p < w * h; p++)
        for (int j = j0; j < j0 + n; j++)
            for (int k = 0; k < 3; k++)
                sum += d[((size_t)p * b + j) * 3 + k];
    return sum;
}

/* Largest relative difference of the gate's cells from the cube's bins j0 .. j0 + n. */
static double cell_diff(const ptpb_film *gate, const ptpb_film *cube, int j0, int n, double *scale)
{
    int w, h, bg, bc;
    ptpb_film_dims(gate, &w, &h, &bg);
    ptpb_film_dims(cube, &w, &h, &bc);
    const float *g = ptpb_film_data(gate), *c = ptpb_film_data(cube);
    double worst = 0, top = 0;
    for (int p = 0; p < w * h; p++)
        for (int j = 0; j < n; j++)
            for (int k = 0; k < 3; k++)
                top = fmax(top, fabs(c[((size_t)p * bc + j0 + j) * 3 + k]));
    for (int p = 0; p < w * h; p++)
        for (int j = 0; j < n; j++)
            for (int k = 0; k < 3; k++) {
                double a = g[((size_t)p * bg + j) * 3 + k], b = c[((size_t)p * bc + j0 + j) * 3 + k];
                worst = fmax(worst, fabs(a - b) / (top > 0 ? top : 1));
            }
    *scale = top;
    return worst;
}

static void check_case(const struct window_case *c, double t0, int n_bins)
{
    double width = (cube_t1 - cube_t0) / CUBE_BINS;
    int j0 = (int)lround((t0 - cube_t0) / width);
    double t1 = t0 + n_bins * width;
    char what[256];
    snprintf(what, sizeof what, "%s kernel%s%s, %s %g ns, %s, window [%g, %g) ns", c->kernel,
             strcmp(c->kernel, "2d") == 0 ? ", footprint " : "", strcmp(c->kernel, "2d") == 0 ? c->footprint : "",
             c->T > 0 ? c->tkernel : "histogram", c->T, c->unwarp ? "unwarped" : "warped", t0, t1);
    if (c->exact) {
        ptpb_film *cube = render(c, cube_t0, cube_t1, CUBE_BINS, 1, 2);
        ptpb_film *gate = render(c, t0, t1, n_bins, 1, 2);
        double scale, diff = cell_diff(gate, cube, j0, n_bins, &scale);
        printf("%s: same seed, worst cell differs by %.2e of the largest (%.4g)\n", what, diff, scale);
        CHECK(scale > 0);
        CHECK(diff <= 1e-5);
        ptpb_film_destroy(cube);
        ptpb_film_destroy(gate);
        return;
    }
    int runs = check_quick() ? 8 : 16;
    double sum = 0, sum2 = 0, level = 0;
    for (int k = 0; k < runs; k++) {
        ptpb_film *cube = render(c, cube_t0, cube_t1, CUBE_BINS, 100 + k, 1);
        ptpb_film *gate = render(c, t0, t1, n_bins, 100 + k, 1);
        double a = window_sum(gate, 0, n_bins), b = window_sum(cube, j0, n_bins);
        sum += a - b;
        sum2 += (a - b) * (a - b);
        level += b / runs;
        ptpb_film_destroy(cube);
        ptpb_film_destroy(gate);
    }
    double mean = sum / runs, se = sqrt(fmax(0.0, sum2 / runs - mean * mean) / (runs - 1.0));
    printf("%s: gate - cube over %d seeds %.4g +- %.2g (cube %.4g, %.2f%%)\n", what, runs, mean, se, level,
           100.0 * mean / level);
    CHECK(level > 0);
    CHECK(fabs(mean) <= 5.0 * se + 1e-6 * level);
}

/* The photon tracer with and without the window (unwarped gate [6, 6.2) ns, T 0.3 ns):
 * the same light paths, the stored beams filtered by time_window_part and nothing else. */
static void check_stored_beams(void)
{
    struct window_case c = {"1d", "exponential", "box", 0.3, 1, 1};
    char json[4096];
    snprintf(json, sizeof json, scene_fmt, 1, 3000, c.kernel, c.footprint, c.T, c.tkernel, 6.0, 6.2, 1, "true");
    ptpb_scene *s = phys_load(json, NULL, 0);
    struct time_window win;
    time_window_init(&win, s, 1, 6.0, 6.2, 1, c.T, 0);
    struct photon_settings ps = {3000, 3, 5, 0, 0, 7, 6.2 + c.T, 0};
    struct photon_tracer all, cut;
    CHECK(photon_tracer_init(&all, s, &ps) == PTPB_OK);
    CHECK(photon_tracer_init(&cut, s, &ps) == PTPB_OK);
    cut.window = &win;
    int missing = 0, extra = 0, kept = 0;
    for (int it = 0; it < 3; it++) {
        CHECK(photon_tracer_run(&all, s, it, 2) == PTPB_OK);
        CHECK(photon_tracer_run(&cut, s, it, 1) == PTPB_OK);
        size_t j = 0;
        for (size_t i = 0; i < all.beams.n; i++) {
            const struct beam *a = &all.beams.beams[i];
            double s0, s1;
            if (!time_window_part(&win, a->light, a->opl0, a->eta, a->length, &s0, &s1))
                continue;
            const struct beam *b = j < cut.beams.n ? &cut.beams.beams[j] : NULL;
            if (!b || b->opl0 != a->opl0 || b->length != a->length || b->o.x != a->o.x || b->d.y != a->d.y ||
                b->phi.g != a->phi.g)
                missing++;
            else
                j++;
        }
        extra += (int)(cut.beams.n - j);
        kept += (int)cut.beams.n;
        printf("stored beams, iteration %d: %zu of %zu traced meet the window [6, 6.2) ns\n", it, cut.beams.n,
               all.beams.n);
        /* a short beam from the light reaches the gate's c (t_min - T) = 1.71 m with
         * probability 36-62% per channel, and later beams start past it: many are dropped */
        CHECK(cut.beams.n > 0 && cut.beams.n * 10 < all.beams.n * 9);
    }
    CHECK(missing == 0 && extra == 0 && kept > 0);
    photon_tracer_fini(&all);
    photon_tracer_fini(&cut);
    ptpb_scene_destroy(s);
}

int main(void)
{
    check_stored_beams();
    static const struct window_case exact[] = {
        {"1d", "exponential", "box", 0.0, 0, 1},          {"1d", "exponential", "box", 0.0, 1, 1},
        {"1d", "exponential", "box", 0.3, 0, 1},          {"1d", "exponential", "box", 0.3, 1, 1},
        {"1d", "exponential", "epanechnikov", 0.3, 0, 1}, {"1d", "exponential", "epanechnikov", 0.3, 1, 1},
        {"2d", "uniform", "box", 0.0, 0, 1},              {"2d", "uniform", "box", 0.0, 1, 1},
    };
    static const struct window_case random[] = {
        {"2d", "exponential", "box", 0.0, 0, 0},
        {"2d", "exponential", "box", 0.3, 1, 0},
        {"2d", "uniform", "epanechnikov", 0.3, 0, 0},
    };
    for (size_t i = 0; i < sizeof exact / sizeof *exact; i++) {
        check_case(&exact[i], 6.0, 1);
        check_case(&exact[i], 5.0, 5);
    }
    for (size_t i = 0; i < sizeof random / sizeof *random; i++)
        check_case(&random[i], 6.0, 1);
    return check_summary("test_time_window");
}
