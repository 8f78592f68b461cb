/* test_sampling.c - sampling routines against their pdfs, phase functions against their
 * normalisation, Fresnel against energy conservation and closed forms, free-flight
 * sampling against transmittance. Tolerances: 5 standard errors of the estimate. */
#include <math.h>

#include "check.h"
#include "core/rng.h"
#include "core/sampling.h"
#include "materials/bsdf.h"
#include "media/medium.h"

/* Integral of the phase function over the sphere by stratified quadrature in cos. */
static void test_phase_normalised(void)
{
    double gs[] = {0.0, 0.3, -0.6, 0.9};
    for (int k = 0; k < 4; k++) {
        struct phase ph = {gs[k] == 0 ? PHASE_ISOTROPIC : PHASE_HG, gs[k]};
        int n = 200000;
        double sum = 0;
        for (int i = 0; i < n; i++) {
            double c = -1.0 + 2.0 * (i + 0.5) / n;
            sum += phase_eval(&ph, c) * 2.0 * PTPB_PI * (2.0 / n);
        }
        CHECK_NEAR(sum, 1.0, 1e-4);
    }
}

/* Sampled HG directions: mean cosine equals g, and the returned pdf equals phase_eval. */
static void test_phase_sampling(void)
{
    double gs[] = {0.0, 0.5, -0.3, 0.95};
    rng r = rng_make(7, 1, 2);
    for (int k = 0; k < 4; k++) {
        struct phase ph = {PHASE_HG, gs[k]};
        vec3 wi = v3_normalize(v3(0.3, -0.4, 0.8));
        int n = 400000;
        double sum = 0, sum2 = 0, max_pdf_err = 0;
        for (int i = 0; i < n; i++) {
            double pdf;
            vec3 wo = phase_sample(&ph, wi, rng_uniform(&r), rng_uniform(&r), &pdf);
            double c = v3_dot(wi, wo);
            sum += c;
            sum2 += c * c;
            max_pdf_err = fmax(max_pdf_err, fabs(pdf - phase_eval(&ph, c)) / pdf);
            if (fabs(v3_length(wo) - 1.0) > 1e-9)
                max_pdf_err = 1;
        }
        double mean = sum / n, se = sqrt((sum2 / n - mean * mean) / n);
        CHECK_NEAR(mean, gs[k], 5 * se + 1e-12);
        CHECK(max_pdf_err < 1e-9);
    }
}

/* Cosine hemisphere: E[z] = 2/3, pdf integrates to 1 (E[1/pdf] over samples = area pi... ) */
static void test_cosine_hemisphere(void)
{
    rng r = rng_make(3, 4, 5);
    int n = 400000;
    double sum = 0, sum2 = 0;
    for (int i = 0; i < n; i++) {
        vec3 w = sample_cosine_hemisphere(rng_uniform(&r), rng_uniform(&r));
        sum += w.z;
        sum2 += w.z * w.z;
    }
    double mean = sum / n, se = sqrt((sum2 / n - mean * mean) / n);
    CHECK_NEAR(mean, 2.0 / 3.0, 5 * se);
}

static void test_fresnel(void)
{
    double cos_t;
    double eta = 1.5, r0 = (eta - 1) / (eta + 1);
    CHECK_NEAR(fresnel_dielectric(1.0, eta, &cos_t), r0 * r0, 1e-12);
    CHECK_NEAR(cos_t, 1.0, 1e-12);
    /* total internal reflection beyond the critical angle, from inside */
    double crit = asin(1.0 / eta);
    CHECK_NEAR(fresnel_dielectric(cos(crit + 0.01), 1.0 / eta, &cos_t), 1.0, 0);
    /* reciprocity: F(theta_i) from outside == F(theta_t) from inside */
    for (int i = 1; i < 20; i++) {
        double ci = i / 20.0, ct;
        double f_out = fresnel_dielectric(ci, eta, &ct), ct2;
        double f_in = fresnel_dielectric(ct, 1.0 / eta, &ct2);
        CHECK_NEAR(f_out, f_in, 1e-12);
        CHECK_NEAR(ct2, ci, 1e-12);
        CHECK(f_out > 0 && f_out < 1);
    }
    /* energy: sampled dielectric weights average to albedo (R + T (1/eta^2) eta^2 = 1)
     * when the radiance scale is divided out */
    struct bsdf glass = {"g", BSDF_DIELECTRIC, {1, 1, 1}, 1.5};
    rng r = rng_make(1, 1, 1);
    vec3 n = v3(0, 0, 1), wo = v3_normalize(v3(0.5, 0.1, 0.7));
    int nn = 200000, refl = 0;
    double sum = 0;
    for (int i = 0; i < nn; i++) {
        struct bsdf_sample s;
        if (!bsdf_sample(&glass, n, wo, rng_uniform(&r), rng_uniform(&r), &s))
            check_failed++;
        sum += s.weight.r / s.radiance_scale;
        refl += !s.transmit;
        if (s.transmit) {
            /* Snell: sin_t = sin_i / eta */
            double si = sqrt(1 - wo.z * wo.z), st = sqrt(1 - s.wi.z * s.wi.z);
            if (fabs(st - si / 1.5) > 1e-9 || s.wi.z >= 0)
                check_failed++;
        }
    }
    CHECK_NEAR(sum / nn, 1.0, 1e-12);
    double ct2, f = fresnel_dielectric(wo.z, 1.5, &ct2), se = sqrt(f * (1 - f) / nn);
    CHECK_NEAR((double)refl / nn, f, 5 * se);
}

static void test_lambert(void)
{
    struct bsdf b = {"w", BSDF_LAMBERT, {0.5, 0.5, 0.5}, 1};
    vec3 n = v3(0, 1, 0), wo = v3_normalize(v3(0.2, 0.9, 0.1));
    rng r = rng_make(9, 9, 9);
    int nn = 100000, bad = 0;
    for (int i = 0; i < nn; i++) {
        struct bsdf_sample s;
        bsdf_sample(&b, n, wo, rng_uniform(&r), rng_uniform(&r), &s);
        double pdf = bsdf_pdf(&b, n, wo, s.wi);
        rgb f = bsdf_eval(&b, n, wo, s.wi);
        if (fabs(pdf - s.pdf) > 1e-9 * pdf || fabs(f.r * fabs(s.wi.y) / pdf - s.weight.r) > 1e-9)
            bad++;
    }
    CHECK(bad == 0);
    /* two-sided: seen from below it reflects below */
    struct bsdf_sample s;
    CHECK(bsdf_sample(&b, n, v3(0, -1, 0), 0.3, 0.3, &s) && s.wi.y < 0);
}

static void test_equiangular(void)
{
    vec3 o = v3(0, 0, 0), d = v3(1, 0, 0), c = v3(0.7, 0.3, 0.1);
    double tmaxs[] = {2.0, INFINITY};
    for (int k = 0; k < 2; k++) {
        struct equiangular e;
        equiangular_setup(&e, o, d, tmaxs[k], c);
        /* pdf integrates to 1 (substitution t = delta + D tan(theta)) */
        int n = 200000;
        double sum = 0, lim = isinf(tmaxs[k]) ? 0.5 * PTPB_PI : atan2(tmaxs[k] - e.delta, e.dist);
        double a = atan2(-e.delta, e.dist);
        for (int i = 0; i < n; i++) {
            double th = a + (lim - a) * (i + 0.5) / n, t = e.delta + e.dist * tan(th);
            double dt = e.dist / (cos(th) * cos(th)) * (lim - a) / n;
            sum += equiangular_pdf(&e, t) * dt;
        }
        CHECK_NEAR(sum, 1.0, 1e-6);
        double pdf, t = equiangular_sample(&e, 0.37, &pdf);
        CHECK_NEAR(pdf, equiangular_pdf(&e, t), 1e-12);
    }
}

/* Hero-channel free flight (the path and photon tracers'): with the hero channel uniform,
 * the estimate f / avg(pdf) is the balance-heuristic combination of the three channels'
 * samplers, so E[weight * 1(pass)] = Tr(d) per channel and E[weight * 1(scatter)] =
 * sigma_s / sigma_t (1 - Tr(d)); the pdf it reports for the hero
 * channel is that channel's own density. */
static void test_free_flight_hero(void)
{
    struct medium m = {0};
    m.sigma_s = rgb_make(0.3, 1.5, 6.0);
    m.sigma_a = rgb_make(0.1, 0.0, 0.5);
    m.sigma_t = rgb_add(m.sigma_s, m.sigma_a);
    double dist = 0.8;
    rng r = rng_make(11, 12, 13);
    int n = 600000;
    double pass[3] = {0}, scat[3] = {0}, pass2[3] = {0}, scat2[3] = {0};
    for (int i = 0; i < n; i++) {
        int hero = (int)(rng_uniform(&r) * 3.0);
        struct medium_sample_spectral s;
        struct medium_ray ray = {v3(0, 0, 0), v3(0, 0, 1), dist};
        medium_sample_flight(&m, &ray, hero > 2 ? 2 : hero, &r, &s);
        double avg = rgb_avg(s.pdf);
        for (int c = 0; c < 3; c++) {
            double w = avg > 0 ? rgb_channel(s.f, c) / avg : 0;
            double *acc = s.scattered ? scat : pass, *acc2 = s.scattered ? scat2 : pass2;
            acc[c] += w;
            acc2[c] += w * w;
        }
    }
    for (int c = 0; c < 3; c++) {
        double st = rgb_channel(m.sigma_t, c), ss = rgb_channel(m.sigma_s, c), tr = exp(-st * dist);
        double mp = pass[c] / n, ms = scat[c] / n;
        double sp = sqrt((pass2[c] / n - mp * mp) / n), sss = sqrt((scat2[c] / n - ms * ms) / n);
        CHECK_NEAR(mp, tr, 5 * sp + 1e-12);
        CHECK_NEAR(ms, ss / st * (1 - tr), 5 * sss + 1e-12);
    }
}

int main(void)
{
    test_phase_normalised();
    test_phase_sampling();
    test_cosine_hemisphere();
    test_fresnel();
    test_lambert();
    test_equiangular();
    test_free_flight_hero();
    return check_summary("test_sampling");
}
