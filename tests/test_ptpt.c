/* test_ptpt.c - progressive transient path tracing (temporal kernel density estimation)
 * against closed-form single scattering in an infinite medium, and the kernel deposits.
 *
 * The expected PTPT film is the closed-form film smoothed by each iteration's kernel
 * K_{T_i} and averaged over the iterations (the estimator is unbiased for that), so the
 * comparison has no kernel bias to allow for: cells agree within 5 standard errors over
 * independent runs plus the quadrature's own error. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "film/film.h"
#include "film/temporal.h"
#include "lights/light.h"
#include "photons/progressive.h"
#include "physics_util.h"
#include "scene/scene.h"

static void test_kernels(void)
{
    enum temporal_kernel ks[] = {TEMPORAL_BOX, TEMPORAL_EPANECHNIKOV};
    for (int k = 0; k < 2; k++) {
        /* CDF is a CDF; its integral is continuous at the support's ends */
        CHECK_NEAR(temporal_kernel_cdf(ks[k], 0.3, -0.3), 0.0, 1e-15);
        CHECK_NEAR(temporal_kernel_cdf(ks[k], 0.3, 0.0), 0.5, 1e-15);
        CHECK_NEAR(temporal_kernel_cdf(ks[k], 0.3, 0.3), 1.0, 1e-15);
        CHECK_NEAR(temporal_kernel_cdf_integral(ks[k], 0.3, 0.3 - 1e-12), 0.3, 1e-9);
        CHECK_NEAR(temporal_kernel_cdf_integral(ks[k], 0.3, -0.3), 0.0, 1e-15);
        /* the CDF integral's derivative is the CDF (central differences) */
        for (double x = -0.29; x < 0.3; x += 0.05) {
            double d = (temporal_kernel_cdf_integral(ks[k], 0.3, x + 1e-6) -
                        temporal_kernel_cdf_integral(ks[k], 0.3, x - 1e-6)) / 2e-6;
            CHECK_NEAR(d, temporal_kernel_cdf(ks[k], 0.3, x), 1e-6);
        }
        struct transient_settings ts = {1, 0.0, 10.0, 50, 0};
        struct ptpb_film *f;
        film_create(2, 1, &ts, &f);
        struct emission_profile pulse = {PROFILE_PULSE, 0, 0}, cont = {PROFILE_CONTINUOUS, 0, 0};
        film_deposit_kernel(f, 0, 0, 5.03, rgb_gray(1), &pulse, ks[k], 0.45, 0, 0);
        film_deposit_kernel(f, 1, 0, 5.03, rgb_gray(1), &cont, ks[k], 0.45, 0, 0);
        double sum = 0, mean = 0;
        double *b = film_pixel_bins(f, 0, 0), *c = film_pixel_bins(f, 1, 0);
        for (int j = 0; j < 50; j++) {
            sum += b[3 * j];
            mean += b[3 * j] * (j + 0.5) * 0.2;
        }
        CHECK_NEAR(sum, 1.0, 1e-6);
        CHECK_NEAR(mean, 5.03, 0.2 * 0.2); /* symmetric kernel: centroid within binning */
        CHECK_NEAR(c[3 * 10], 0.0, 0);     /* continuous: nothing long before the arrival */
        CHECK_NEAR(c[3 * 49], 0.2, 1e-6);  /* ... and the full bin width long after */
        ptpb_film_destroy(f);
    }
}

static const char *scene =
    "{\"media\": [{\"name\": \"m\", \"type\": \"homogeneous\", \"sigma_s\": [0.5, 0.8, 0.3],"
    " \"sigma_a\": [0.1, 0.05, 0.2], \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.3}}],"
    " \"primitives\": [{\"type\": \"point\", \"position\": [0.6, 0.1, 1.5], \"emission\": [1, 2, 3], \"medium\": \"m\","
    "   \"emission_profile\": {\"type\": \"%s\"}}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [4, 3], \"fov\": 20, \"medium\": \"m\","
    "   \"transform\": {\"position\": [0, 0, 0], \"look_at\": [0, 0, 1], \"up\": [0, 1, 0]}},"
    " \"integrator\": {\"type\": \"ptpt\", \"max_bounces\": 1, \"iterations\": %d, \"spp_per_iteration\": 2,"
    "   \"time_bandwidth\": 1.5, \"alpha\": 0.8, \"kernel\": \"%s\"},"
    " \"transient\": {\"t_min\": 2, \"t_max\": 30, \"bins\": 56}}";

static void expected(const struct ptpb_scene *s, int iterations, int kernel, int sub, int n, double *out)
{
    size_t cells = (size_t)s->camera.width * s->camera.height * s->transient.bins * 3;
    double *one = malloc(cells * sizeof *one);
    for (size_t i = 0; i < cells; i++)
        out[i] = 0;
    struct progressive sched;
    progressive_init(&sched, 0.0, 1.5, 0.8, 0.0, 1.0);
    for (int i = 0; i < iterations; i++) {
        struct phys_kernel k = {kernel, sched.T, 0.0};
        phys_single_scatter_reference(s, sub, n, &k, one);
        for (size_t c = 0; c < cells; c++)
            out[c] += one[c] / iterations;
        progressive_advance(&sched);
    }
    free(one);
}

static void run(const char *profile, const char *kernel_name, int kernel)
{
    int iterations = check_quick() ? 6 : 12, runs = 20;
    char json[4096];
    snprintf(json, sizeof json, scene, profile, iterations, kernel_name);
    ptpb_scene *s = phys_load(json, NULL, 0);
    struct phys_stats st;
    phys_render_stats(s, runs, 300, &st);
    int T = st.bins, np = st.w * st.h;
    size_t cells = (size_t)np * T * 3;
    double *r1 = malloc(cells * 8), *r2 = malloc(cells * 8);
    expected(s, iterations, kernel, 4, 800, r1);
    expected(s, iterations, kernel, 8, 1600, r2);
    int *gb = malloc(cells * sizeof *gb), *gp = malloc(cells * sizeof *gp);
    double *bm = calloc(T * 3, 8), *bs = calloc(T * 3, 8), *br = calloc(T * 3, 8), *bq = calloc(T * 3, 8);
    double *pm = calloc(np * 3, 8), *ps = calloc(np * 3, 8), *pr = calloc(np * 3, 8), *pq = calloc(np * 3, 8);
    for (int p = 0; p < np; p++)
        for (int j = 0; j < T; j++)
            for (int c = 0; c < 3; c++) {
                size_t i = ((size_t)p * T + j) * 3 + c;
                gb[i] = j * 3 + c, gp[i] = p * 3 + c;
                br[j * 3 + c] += r2[i], bq[j * 3 + c] += 2 * fabs(r2[i] - r1[i]);
                pr[p * 3 + c] += r2[i], pq[p * 3 + c] += 2 * fabs(r2[i] - r1[i]);
            }
    phys_group_stats(&st, gb, T * 3, bm, bs);
    phys_group_stats(&st, gp, np * 3, pm, ps);
    char what[128];
    snprintf(what, sizeof what, "ptpt %s %s: per time bin", profile, kernel_name);
    CHECK(phys_compare(what, bm, bs, br, bq, T * 3, 5.0, NULL) == 0);
    snprintf(what, sizeof what, "ptpt %s %s: per pixel", profile, kernel_name);
    CHECK(phys_compare(what, pm, ps, pr, pq, np * 3, 5.0, NULL) == 0);
    free(gb), free(gp), free(bm), free(bs), free(br), free(bq), free(pm), free(ps), free(pr), free(pq);
    free(r1), free(r2);
    phys_stats_free(&st);
    ptpb_scene_destroy(s);
}

/* A bad kernel name is a scene error naming the key, at load time. */
static void test_bad_key(void)
{
    char json[4096];
    snprintf(json, sizeof json, scene, "pulse", 4, "triangle");
    char path[] = "/tmp/ptpb_ptpt_XXXXXX.json";
    int fd = mkstemps(path, 5);
    FILE *f = fdopen(fd, "w");
    fputs(json, f);
    fclose(f);
    ptpb_scene *s = NULL;
    ptpb_error_clear();
    CHECK(ptpb_scene_load(path, NULL, 0, NULL, &s) == PTPB_ERR_SCENE && s == NULL);
    CHECK(strstr(ptpb_error_message(), "integrator.kernel") != NULL);
    remove(path);
}

int main(void)
{
    test_kernels();
    run("pulse", "box", TEMPORAL_BOX);
    run("pulse", "epanechnikov", TEMPORAL_EPANECHNIKOV);
    run("continuous", "epanechnikov", TEMPORAL_EPANECHNIKOV);
    test_bad_key();
    return check_summary("test_ptpt");
}
