/* test_transport.c - whole-renderer checks of the reference path tracer beyond single
 * scattering:
 * - a diffuse plane lit by a point light: per-pixel radiance rho/pi I cos / d^2 and the
 *   arrival time (|x - camera| + |x - light|) / c, warped and unwarped (light side only),
 *   against a sub-pixel quadrature reference;
 * - a furnace: a box of inward-emitting walls (radiance 1) around a non-absorbing
 *   chromatic medium: every pixel sees exactly 1 whatever the scattering;
 * - the time bins sum to the steady image when the window holds every path;
 * - continuous emission equals the running integral of the pulse response (same seed,
 *   same paths: bounded by the histogram's cumulative sums);
 * - same image whatever the thread count. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "core/units.h"
#include "film/film.h"
#include "physics_util.h"
#include "scene/scene.h"

static const char *plane_fmt =
    "{\"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.2]}],"
    " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"scale\": 40}},"
    "   {\"type\": \"point\", \"position\": [0.3, 1.0, -0.2], \"emission\": 2}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [5, 4], \"fov\": 50,"
    "   \"transform\": {\"position\": [0.2, 2.0, 0.1], \"look_at\": [0, 0, 0], \"up\": [0, 0, -1]}},"
    " \"integrator\": {\"type\": \"transient_path_tracer\", \"max_bounces\": 1},"
    " \"renderer\": {\"spp\": 16},"
    " \"transient\": {\"t_min\": 2, \"t_max\": 16, \"bins\": 56, \"unwarp\": %s}}";


static void test_plane(const char *unwarp)
{
    char json[4096];
    snprintf(json, sizeof json, plane_fmt, unwarp);
    const char *quick[] = {"renderer.spp=8"};
    ptpb_scene *s = phys_load(json, quick, check_quick());
    struct phys_stats st;
    int runs = 24;
    phys_render_stats(s, runs, 77, &st);
    size_t n = (size_t)st.w * st.h * st.bins * 3;
    double *r1 = malloc(n * 8), *r2 = malloc(n * 8), *q = malloc(n * 8);
    phys_plane_reference(s, 24, r1);
    phys_plane_reference(s, 48, r2);
    for (size_t i = 0; i < n; i++)
        q[i] = 2 * fabs(r2[i] - r1[i]);
    /* per pixel over time, per bin over pixels, and the mean arrival time per pixel */
    int T = st.bins, np = st.w * st.h;
    int *gp = malloc(n * sizeof *gp), *gb = malloc(n * sizeof *gb);
    double *pm = calloc(np * 3, 8), *ps = calloc(np * 3, 8), *pr = calloc(np * 3, 8), *pq = calloc(np * 3, 8);
    double *bm = calloc(T * 3, 8), *bs = calloc(T * 3, 8), *br = calloc(T * 3, 8), *bq = calloc(T * 3, 8);
    for (int p = 0; p < np; p++)
        for (int j = 0; j < T; j++)
            for (int c = 0; c < 3; c++) {
                size_t i = ((size_t)p * T + j) * 3 + c;
                gp[i] = p * 3 + c;
                gb[i] = j * 3 + c;
                pr[p * 3 + c] += r2[i];
                pq[p * 3 + c] += q[i];
                br[j * 3 + c] += r2[i];
                bq[j * 3 + c] += q[i];
            }
    phys_group_stats(&st, gp, np * 3, pm, ps);
    phys_group_stats(&st, gb, T * 3, bm, bs);
    char what[64];
    snprintf(what, sizeof what, "diffuse plane (unwarp %s): per pixel", unwarp);
    CHECK(phys_compare(what, pm, ps, pr, pq, np * 3, 5.0, NULL) == 0);
    snprintf(what, sizeof what, "diffuse plane (unwarp %s): per bin", unwarp);
    CHECK(phys_compare(what, bm, bs, br, bq, T * 3, 5.0, NULL) == 0);
    /* every pixel's mean arrival time (green channel) against the reference, within 5
     * standard errors of the per-run means (plus the reference's binning error) */
    double dt = (s->transient.t_max_ns - s->transient.t_min_ns) / T, worst = 0;
    size_t cells = n;
    double *m0k = malloc(st.runs * 8), *m1k = malloc(st.runs * 8);
    for (int p = 0; p < np; p++) {
        double rm0 = 0, rm1 = 0, M0 = 0, M1 = 0;
        for (int j = 0; j < T; j++) {
            size_t i = ((size_t)p * T + j) * 3 + 1;
            double tc = s->transient.t_min_ns + (j + 0.5) * dt;
            rm0 += r2[i], rm1 += r2[i] * tc;
        }
        for (int k = 0; k < st.runs; k++) {
            m0k[k] = m1k[k] = 0;
            for (int j = 0; j < T; j++) {
                double v = st.run_data[(size_t)k * cells + ((size_t)p * T + j) * 3 + 1];
                m0k[k] += v, m1k[k] += v * (s->transient.t_min_ns + (j + 0.5) * dt);
            }
            M0 += m0k[k], M1 += m1k[k];
        }
        /* ratio of the pooled moments; its standard error by the jackknife over runs */
        double theta = M1 / M0, jm = 0, jv = 0;
        for (int k = 0; k < st.runs; k++)
            jm += (M1 - m1k[k]) / (M0 - m0k[k]) / st.runs;
        for (int k = 0; k < st.runs; k++) {
            double d = (M1 - m1k[k]) / (M0 - m0k[k]) - jm;
            jv += d * d;
        }
        double se_t = sqrt(jv * (st.runs - 1.0) / st.runs);
        double z = fabs(theta - rm1 / rm0) / (se_t + 1e-3 * dt);
        worst = fmax(worst, z);
    }
    free(m0k), free(m1k);
    printf("diffuse plane (unwarp %s): worst mean arrival time deviation %.2f standard errors\n", unwarp, worst);
    CHECK(worst < 5.0);
    free(gp), free(gb), free(pm), free(ps), free(pr), free(pq), free(bm), free(bs), free(br), free(bq);
    free(r1), free(r2), free(q);
    phys_stats_free(&st);
    ptpb_scene_destroy(s);
}

/* Six inward-facing emitting walls of a 2 m box (null BSDF: they only emit), filled with
 * a chromatic non-absorbing medium. */
static const char *furnace =
    "{\"media\": [{\"name\": \"m\", \"type\": \"homogeneous\", \"sigma_s\": [0.8, 1.0, 1.3], \"sigma_a\": 0,"
    "   \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.5}}],"
    " \"bsdfs\": [{\"name\": \"wall\", \"type\": \"null\"}],"
    " \"primitives\": ["
    "  {\"type\": \"quad\", \"bsdf\": \"wall\", \"ext_medium\": \"m\", \"emission\": 1, \"transform\": {\"position\": [0, -1, 0], \"scale\": 2}},"
    "  {\"type\": \"quad\", \"bsdf\": \"wall\", \"ext_medium\": \"m\", \"emission\": 1, \"transform\": {\"position\": [0, 1, 0], \"scale\": 2, \"rotation\": [0, 0, 180]}},"
    "  {\"type\": \"quad\", \"bsdf\": \"wall\", \"ext_medium\": \"m\", \"emission\": 1, \"transform\": {\"position\": [0, 0, -1], \"scale\": 2, \"rotation\": [90, 0, 0]}},"
    "  {\"type\": \"quad\", \"bsdf\": \"wall\", \"ext_medium\": \"m\", \"emission\": 1, \"transform\": {\"position\": [0, 0, 1], \"scale\": 2, \"rotation\": [-90, 0, 0]}},"
    "  {\"type\": \"quad\", \"bsdf\": \"wall\", \"ext_medium\": \"m\", \"emission\": 1, \"transform\": {\"position\": [-1, 0, 0], \"scale\": 2, \"rotation\": [0, 0, -90]}},"
    "  {\"type\": \"quad\", \"bsdf\": \"wall\", \"ext_medium\": \"m\", \"emission\": 1, \"transform\": {\"position\": [1, 0, 0], \"scale\": 2, \"rotation\": [0, 0, 90]}}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [4, 4], \"fov\": 60, \"medium\": \"m\","
    "   \"transform\": {\"position\": [0.1, 0.2, 0.3], \"look_at\": [0, 0, -1], \"up\": [0, 1, 0]}},"
    " \"integrator\": {\"type\": \"transient_path_tracer\", \"max_bounces\": 100000},"
    " \"renderer\": {\"spp\": 64}}";

static void test_furnace(const char *sigma_s)
{
    const char *sets[] = {sigma_s, "renderer.spp=16"};
    ptpb_scene *s = phys_load(furnace, sets, 1 + check_quick());
    /* every wall must face into the box for the furnace to hold */
    for (int i = 0; i < s->n_shapes; i++) {
        vec3 c = v3(0, 0, 0), p, n;
        double pdf;
        shape_sample_point(&s->shapes[i], 0.5, 0.5, 0.5, &p, &n, &pdf);
        CHECK(v3_dot(n, v3_sub(c, p)) > 0);
    }
    struct phys_stats st;
    int runs = 16;
    phys_render_stats(s, runs, 5, &st);
    int n = st.w * st.h * 3;
    double *one = malloc(n * 8), *se = malloc(n * 8), *mean = malloc(n * 8);
    for (int i = 0; i < n; i++) {
        one[i] = 1.0;
        mean[i] = st.mean[i]; /* one bin: steady */
        se[i] = st.se[i];
    }
    CHECK(phys_compare(sigma_s, mean, se, one, NULL, n, 5.0, NULL) == 0);
    free(one), free(se), free(mean);
    phys_stats_free(&st);
    ptpb_scene_destroy(s);
}

static const char *cbox =
    "{\"media\": [{\"name\": \"fog\", \"type\": \"homogeneous\", \"sigma_s\": 1.0, \"sigma_a\": 0.1}],"
    " \"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": 0.7},"
    "   {\"name\": \"red\", \"type\": \"lambert\", \"albedo\": [0.63, 0.065, 0.05]},"
    "   {\"name\": \"glass\", \"type\": \"dielectric\", \"ior\": 1.5}, {\"name\": \"open\", \"type\": \"forward\"}],"
    " \"primitives\": ["
    "  {\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"position\": [0, 0, 0], \"rotation\": [0, 90, 0]}},"
    "  {\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"position\": [0, 1, 0], \"rotation\": [0, 0, 180]}},"
    "  {\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"position\": [0, 0.5, -0.5], \"rotation\": [0, 90, 90]}},"
    "  {\"type\": \"quad\", \"bsdf\": \"red\", \"transform\": {\"position\": [-0.5, 0.5, 0], \"rotation\": [0, 0, 90]}},"
    "  {\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"position\": [0.5, 0.5, 0], \"rotation\": [0, -180, 90]}},"
    "  {\"type\": \"quad\", \"bsdf\": \"open\", \"int_medium\": \"fog\", \"transform\": {\"position\": [0, 0.5, 0.5], \"rotation\": [0, 90, -90]}},"
    "  {\"type\": \"sphere\", \"bsdf\": \"glass\", \"ext_medium\": \"fog\", \"transform\": {\"position\": [-0.2, 0.25, 0], \"scale\": 0.2}},"
    "  {\"type\": \"point\", \"position\": [0, 0.85, 0], \"emission\": 1, \"medium\": \"fog\", \"emission_profile\": {\"type\": \"%s\"}}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [12, 12], \"fov\": 35,"
    "   \"transform\": {\"position\": [0, 0.5, 2.0], \"look_at\": [0, 0.5, 0], \"up\": [0, 1, 0]}},"
    " \"integrator\": {\"type\": \"transient_path_tracer\", \"max_bounces\": 4},"
    " \"renderer\": {\"spp\": 8, \"threads\": %d},"
    " \"transient\": {\"t_min\": 0, \"t_max\": 60, \"bins\": 120}}";

static ptpb_film *render_cbox(const char *profile, int threads)
{
    char json[8192];
    snprintf(json, sizeof json, cbox, profile, threads);
    ptpb_scene *s = phys_load(json, NULL, 0);
    ptpb_render_options o;
    ptpb_render_options_default(&o);
    ptpb_film *f;
    CHECK(ptpb_render(s, &o, &f) == PTPB_OK);
    ptpb_scene_destroy(s);
    return f;
}

static void test_bins_and_profiles(void)
{
    ptpb_film *pulse = render_cbox("pulse", 2), *one = render_cbox("pulse", 1);
    ptpb_film *cont = render_cbox("continuous", 2);
    int w, h, T;
    ptpb_film_dims(pulse, &w, &h, &T);
    const float *d = ptpb_film_data(pulse), *d1 = ptpb_film_data(one), *dc = ptpb_film_data(cont);
    const double *steady = ptpb_film_steady(pulse);
    double dt = 60.0 / T, worst_sum = 0, worst_cont = 0;
    int same = 1, nonzero = 0;
    for (int p = 0; p < w * h; p++)
        for (int c = 0; c < 3; c++) {
            double sum = 0, cum = 0, abs_sum = 0;
            for (int j = 0; j < T; j++) {
                size_t i = ((size_t)p * T + j) * 3 + c;
                double hj = d[i];
                /* continuous bin j lies between dt * sum_{k<j} H_k and dt * sum_{k<=j} H_k */
                double lo = dt * cum, hi = dt * (cum + hj), tol = 1e-5 * (hi + 1e-30);
                if (dc[i] < lo - tol || dc[i] > hi + tol)
                    worst_cont = fmax(worst_cont, fmax(lo - dc[i], dc[i] - hi) / (hi + 1e-30));
                cum += hj;
                sum += hj;
                abs_sum += fabs(hj);
                if (d[i] != d1[i])
                    same = 0;
            }
            double st = steady[p * 3 + c];
            nonzero += st > 0;
            worst_sum = fmax(worst_sum, fabs(sum - st) / (abs_sum + 1e-30));
        }
    printf("bins vs steady: worst relative difference %.3g over %d pixel channels\n", worst_sum, nonzero);
    printf("continuous vs running integral of the pulse: worst relative excess %.3g\n", worst_cont);
    CHECK(nonzero > w * h); /* the fog box is lit */
    CHECK(worst_sum < 1e-5);
    CHECK(worst_cont == 0);
    CHECK(same);
    ptpb_film_destroy(pulse);
    ptpb_film_destroy(one);
    ptpb_film_destroy(cont);
}

int main(void)
{
    test_plane("false");
    test_plane("true");
    test_furnace("media[0].sigma_s=[0.8, 1.0, 1.3]");
    /* strongly chromatic: only spectral MIS over whole paths keeps this one tame */
    test_furnace("media[0].sigma_s=[0.3, 1.5, 6.0]");
    test_bins_and_profiles();
    return check_summary("test_transport");
}
