/* test_single_scatter.c - the reference path tracer against closed-form single
 * scattering in an infinite homogeneous medium lit by an isotropic point light.
 *
 * For a camera ray x(s) = o + s d, the single-scattered radiance is the line integral
 *   L = int_0^inf sigma_s f_p(cos) I exp(-sigma_t (s + r(s))) / r(s)^2 ds,
 * r(s) = |x(s) - c|, arriving at t = eta (s + r) / c (unwarped: eta r / c). With
 * s = delta + D tan(theta) the integrand becomes sigma_s f_p I exp(-sigma_t (s + r)) / D
 * d(theta), smooth on (theta_a, pi/2): a midpoint rule in theta, over a grid of
 * sub-pixel rays, is the reference; its quadrature error is estimated by comparing two
 * resolutions. Each quadrature sample is deposited with the film's own profile rules.
 * The renderer's error is the standard error over independent runs; cells must agree
 * within 5 standard errors plus the quadrature error, per time bin summed over pixels
 * and per pixel summed over time (standard errors from the spread of each run's sums,
 * since the bins of one pixel are correlated). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "core/units.h"
#include "film/film.h"
#include "lights/light.h"
#include "media/medium.h"
#include "physics_util.h"
#include "scene/scene.h"

static const char *scene_fmt =
    "{\"media\": [{\"name\": \"m\", \"type\": \"homogeneous\", \"sigma_s\": [0.5, 0.8, 0.3],"
    " \"sigma_a\": [0.1, 0.05, 0.2], \"ior\": %g, \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.3}}],"
    " \"primitives\": [{\"type\": \"point\", \"position\": [0.6, 0.1, 1.5], \"emission\": [1, 2, 3], \"medium\": \"m\","
    "   \"emission_profile\": %s}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [4, 3], \"fov\": 20, \"medium\": \"m\","
    "   \"transform\": {\"position\": [0, 0, 0], \"look_at\": [0, 0, 1], \"up\": [0, 1, 0]}},"
    " \"integrator\": {\"type\": \"transient_path_tracer\", \"max_bounces\": 1},"
    " \"renderer\": {\"spp\": %d, \"seed\": 1},"
    " \"transient\": {\"t_min\": 2, \"t_max\": 30, \"bins\": 56, \"unwarp\": %s}}";

struct result {
    double mean_time_ns; /* first moment of the summed time profile */
};

/* Render, compare per bin (over pixels) and per pixel (over bins). */
static struct result run_case(const char *name, double eta, const char *profile, const char *unwarp,
                              double delay_ns)
{
    int quick = check_quick();
    int runs = quick ? 20 : 32, spp = quick ? 6 : 32;
    char json[4096];
    snprintf(json, sizeof json, scene_fmt, eta, profile, spp, unwarp);
    char delay[128];
    snprintf(delay, sizeof delay, "media[0].delay={\"type\": \"exponential\", \"mean_ns\": %g}", delay_ns);
    const char *sets[] = {delay};
    ptpb_scene *s = phys_load(json, sets, delay_ns > 0);
    struct phys_stats st;
    phys_render_stats(s, runs, 1000, &st);
    int w = st.w, h = st.h, T = st.bins;
    size_t cells = (size_t)w * h * T * 3;
    double *ref = malloc(cells * sizeof *ref), *ref2 = malloc(cells * sizeof *ref2);
    struct phys_kernel k = {-1, 0.0, delay_ns};
    phys_single_scatter_reference(s, 6, 1500, delay_ns > 0 ? &k : NULL, ref);
    phys_single_scatter_reference(s, 12, 3000, delay_ns > 0 ? &k : NULL, ref2);
    /* aggregate per (bin, channel) over pixels and per (pixel, channel) over bins; the
     * standard errors come from the spread of each run's sums */
    /* with a delay the late tail holds few, skewed contributions per run: compare
     * groups of 4 bins there (still 14 time cells) */
    int group = delay_ns > 0 ? 4 : 1;
    int nb = (T + group - 1) / group * 3, npx = w * h * 3;
    int *gb = malloc(cells * sizeof *gb), *gp = malloc(cells * sizeof *gp);
    double *bm = calloc(nb, 8), *bs = calloc(nb, 8), *br = calloc(nb, 8), *bq = calloc(nb, 8);
    double *pm = calloc(npx, 8), *ps = calloc(npx, 8), *pr = calloc(npx, 8), *pq = calloc(npx, 8);
    double tsum = 0, wsum = 0;
    for (int p = 0; p < w * h; p++)
        for (int j = 0; j < T; j++)
            for (int c = 0; c < 3; c++) {
                size_t i = ((size_t)p * T + j) * 3 + c;
                gb[i] = j / group * 3 + c;
                gp[i] = p * 3 + c;
                br[j / group * 3 + c] += ref2[i];
                bq[j / group * 3 + c] += 2 * fabs(ref2[i] - ref[i]);
                pr[p * 3 + c] += ref2[i];
                pq[p * 3 + c] += 2 * fabs(ref2[i] - ref[i]);
                double tc = s->transient.t_min_ns + (j + 0.5) * (s->transient.t_max_ns - s->transient.t_min_ns) / T;
                tsum += tc * st.mean[i];
                wsum += st.mean[i];
            }
    phys_group_stats(&st, gb, nb, bm, bs);
    phys_group_stats(&st, gp, npx, pm, ps);
    char what[256];
    double chi2;
    snprintf(what, sizeof what, "%s: per time bin", name);
    /* with a delay, the tail's per-run sums at quick-mode sample counts are too skewed
     * for a normal error: only the full run checks the time profile there */
    int fails = phys_compare(what, bm, bs, br, bq, nb, 5.0, &chi2);
    if (!(delay_ns > 0 && quick))
        CHECK(fails == 0);
    snprintf(what, sizeof what, "%s: per pixel", name);
    CHECK(phys_compare(what, pm, ps, pr, pq, npx, 5.0, &chi2) == 0);
    free(gb), free(gp);
    struct result res = {wsum > 0 ? tsum / wsum : 0};
    free(bm), free(bs), free(br), free(bq), free(pm), free(ps), free(pr), free(pq);
    free(ref);
    free(ref2);
    phys_stats_free(&st);
    ptpb_scene_destroy(s);
    return res;
}

int main(void)
{
    struct result a = run_case("pulse eta 1", 1.0, "{\"type\": \"pulse\"}", "false", 0);
    struct result b = run_case("pulse eta 1.33", 1.33, "{\"type\": \"pulse\"}", "false", 0);
    run_case("continuous eta 1", 1.0, "{\"type\": \"continuous\", \"t0\": 0.5}", "false", 0);
    run_case("gaussian eta 1", 1.0, "{\"type\": \"gaussian\", \"t0\": 1.0, \"fwhm\": 2.0}", "false", 0);
    run_case("pulse unwarped eta 1.33", 1.33, "{\"type\": \"pulse\"}", "true", 0);
    /* exponential re-emission delay (mean 1.5 ns) at the scattering vertex: the pulse
     * response convolved with the exponential */
    struct result c = run_case("pulse eta 1, delay 1.5 ns", 1.0, "{\"type\": \"pulse\"}", "false", 1.5);
    printf("mean arrival time with a 1.5 ns mean delay: %.4f ns (without: %.4f ns)\n", c.mean_time_ns, a.mean_time_ns);
    CHECK(c.mean_time_ns > a.mean_time_ns + 1.0);
    /* time scales with eta: the light's mean arrival time (t - t_min window mostly
     * covers it) grows by 1.33; bin centring limits the check to half a bin */
    printf("mean arrival time: eta 1: %.4f ns, eta 1.33: %.4f ns, ratio %.4f\n", a.mean_time_ns, b.mean_time_ns,
           b.mean_time_ns / a.mean_time_ns);
    CHECK(b.mean_time_ns > a.mean_time_ns * 1.2);
    return check_summary("test_single_scatter");
}
