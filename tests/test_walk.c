/* test_walk.c - the one random walk (scene/walk.h) on its own, with counting callbacks:
 * - an infinite scattering medium (albedo 1, eta 1.25, exponential delays): every path
 *   has exactly max_events + 1 collisions (the last one ends it), as many segments and
 *   callbacks, throughput 1; its optical path length at the end has the mean
 *   (max_events + 1) (eta / sigma_t + c tau) (metres), within 5 standard errors;
 * - Russian roulette is unbiased: in a medium of albedo a the sum of the throughput over
 *   the vertices has the mean sum_k a^(k+1) (exactly that without roulette), while the
 *   paths get shorter as the survival rule min(0.95, max beta) says (mean vertex count);
 * - surfaces: inside a Lambertian sphere (albedo rho, radius R) the k-th vertex has
 *   throughput rho^k, the path max_events + 1 vertices, and the optical path at the last
 *   one the mean R + max_events 4R/3 (cosine-distributed chords 2R cos);
 * - the modes: WALK_TRANSMIT through a medium inside a null sphere (no event at the null
 *   boundary; weight exp(-sigma_t r), opl eta r + the vacuum part), WALK_PASS (the
 *   callback's weight), WALK_END, and proceed() stopping the path. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "check.h"
#include "core/units.h"
#include "geometry/geometry.h"
#include "physics_util.h"
#include "scene/scene.h"
#include "scene/walk.h"

static const char *scene_json =
    "{\"media\": [{\"name\": \"clear\", \"type\": \"homogeneous\", \"sigma_s\": 2.0, \"sigma_a\": 0.0, \"ior\": 1.25,"
    "   \"delay\": {\"type\": \"exponential\", \"mean_ns\": 0.1}},"
    "  {\"name\": \"grey\", \"type\": \"homogeneous\", \"sigma_s\": 0.7, \"sigma_a\": 0.3, \"ior\": 1.5}],"
    " \"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": 0.6},"
    "   {\"name\": \"open\", \"type\": \"forward\"}],"
    " \"primitives\": [%s {\"type\": \"point\", \"position\": [0.1, 0.2, 0.3], \"emission\": 1}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [2, 2], \"fov\": 20,"
    "   \"transform\": {\"position\": [0, 0, 0], \"look_at\": [0, 0, 1], \"up\": [0, 1, 0]}},"
    " \"integrator\": {\"type\": \"transient_path_tracer\", \"max_bounces\": 1}}";

static ptpb_scene *load(const char *shapes)
{
    char json[4096];
    snprintf(json, sizeof json, scene_json, shapes);
    return phys_load(json, NULL, 0);
}

/* What the callbacks saw on one path. */
struct counts {
    int proceed, segments, vertices, surfaces;
    double beta_sum;        /* sum of beta.r over the medium vertices */
    double surface_beta[8]; /* beta.r at the first surface vertices */
    double surface_opl[8];
    enum walk_mode mode;    /* what medium_segment answers */
    int stop_after;         /* proceed() ends the path after this many segments (0: never) */
};

static int on_proceed(void *ctx, const struct walk_path *p)
{
    struct counts *n = ctx;
    n->proceed++;
    return !(n->stop_after > 0 && p->segments >= n->stop_after);
}

static enum walk_mode on_segment(void *ctx, const struct walk_path *p, struct walk_segment *g)
{
    (void)p;
    struct counts *n = ctx;
    n->segments++;
    g->weight = rgb_gray(0.5);
    return n->mode;
}

static void on_vertex(void *ctx, const struct walk_path *p, const struct walk_segment *g, const struct walk_vertex *v)
{
    (void)g;
    (void)v;
    struct counts *n = ctx;
    n->vertices++;
    n->beta_sum += p->w.beta.r;
}

static int on_surface(void *ctx, const struct walk_path *p, const struct walk_surface *sv)
{
    (void)sv;
    struct counts *n = ctx;
    if (n->surfaces < 8) {
        n->surface_beta[n->surfaces] = p->w.beta.r;
        n->surface_opl[n->surfaces] = p->opl;
    }
    n->surfaces++;
    return 1;
}

static const struct walk_callbacks callbacks = {on_proceed, on_segment, NULL, on_vertex, on_surface};

/* One path from the origin along +z in medium `medium` (-1: vacuum). */
static void run_path(const ptpb_scene *s, int medium, int max_events, int rr_depth, uint64_t k, struct counts *n,
                     struct walk_path *p)
{
    rng r = rng_make(12345, 7, k);
    p->o = v3(0, 0, 0);
    p->d = v3(0, 0, 1);
    p->reg.medium = medium;
    p->reg.eta = region_medium_eta(s, medium);
    spectral_init(&p->w, rng_uniform(&r));
    p->opl = 0.0;
    walk_path_start(p);
    struct walk wk = {s, &callbacks, n, &r, max_events, rr_depth, 0};
    walk_run(&wk, p, NULL);
}

static void test_medium_counts(void)
{
    ptpb_scene *s = load("");
    int N = check_quick() ? 4000 : 20000, K = 5, bad = 0;
    double sum = 0, sum2 = 0;
    for (int k = 0; k < N; k++) {
        struct counts n = {.mode = WALK_FLIGHT};
        struct walk_path p;
        run_path(s, 0, K, 1000, (uint64_t)k, &n, &p);
        if (n.vertices != K + 1 || n.segments != K + 1 || n.proceed != K + 1 || n.surfaces != 0 ||
            p.events != K || p.segments != K + 1 || fabs(p.w.beta.r - 1.0) > 1e-12 || fabs(p.w.beta.b - 1.0) > 1e-12)
            bad++;
        sum += p.opl;
        sum2 += p.opl * p.opl;
    }
    CHECK(bad == 0);
    double eta = 1.25, sigma_t = 2.0, ctau = units_ns_to_opl(0.1);
    double expect = (K + 1) * (eta / sigma_t + ctau);
    double var = (K + 1) * (eta * eta / (sigma_t * sigma_t) + ctau * ctau); /* exponential lengths and delays */
    double mean = sum / N, var_s = sum2 / N - mean * mean;
    printf("medium: %d paths, opl at the end %.5f m (expected %.5f, se %.5f; sample var %.4f, expected %.4f)\n", N,
           mean, expect, sqrt(var / N), var_s, var);
    CHECK_NEAR(mean, expect, 5.0 * sqrt(var / N));
    CHECK_NEAR(var_s, var, 0.15 * var);
    /* proceed() ends the path before its third segment */
    struct counts n = {.mode = WALK_FLIGHT, .stop_after = 2};
    struct walk_path p;
    run_path(s, 0, K, 1000, 99, &n, &p);
    CHECK(p.segments == 2 && n.segments == 2 && n.proceed == 3);
    ptpb_scene_destroy(s);
}

static void test_roulette(void)
{
    ptpb_scene *s = load("");
    int N = check_quick() ? 20000 : 100000, K = 40;
    double a = 0.7, expect = a * (1.0 - pow(a, K + 1)) / (1.0 - a);
    /* without roulette every path has the same weights: the sum is exact */
    struct counts n0 = {.mode = WALK_FLIGHT};
    struct walk_path p;
    run_path(s, 1, K, 1000, 0, &n0, &p);
    CHECK(n0.vertices == K + 1);
    CHECK_NEAR(n0.beta_sum, expect, 1e-9 * expect);
    double sum = 0, sum2 = 0, len = 0, len2 = 0;
    for (int k = 0; k < N; k++) {
        struct counts n = {.mode = WALK_FLIGHT};
        run_path(s, 1, K, 0, (uint64_t)k, &n, &p);
        sum += n.beta_sum;
        sum2 += n.beta_sum * n.beta_sum;
        len += n.vertices;
        len2 += (double)n.vertices * n.vertices;
    }
    double mean = sum / N, se = sqrt((sum2 / N - mean * mean) / N);
    printf("roulette: %d paths, mean vertices %.3f (no roulette %d), sum of weights %.5f (expected %.5f, se %.5f)\n",
           N, len / N, K + 1, mean, expect, se);
    CHECK_NEAR(mean, expect, 5.0 * se);
    /* survival q = min(0.95, max beta) = a at every vertex (beta is a after each flight,
     * 1 after each survival): the vertex count is geometric, mean sum_k a^k */
    double len_expect = (1.0 - pow(a, K + 1)) / (1.0 - a), len_mean = len / N;
    CHECK_NEAR(len_mean, len_expect, 5.0 * sqrt((len2 / N - len_mean * len_mean) / N));
    ptpb_scene_destroy(s);
}

static void test_surfaces(void)
{
    ptpb_scene *s = load("{\"type\": \"sphere\", \"bsdf\": \"white\"},");
    int N = check_quick() ? 4000 : 20000, K = 4, bad = 0;
    double rho = 0.6, R = 1.0, sum = 0;
    for (int k = 0; k < N; k++) {
        struct counts n = {.mode = WALK_FLIGHT};
        struct walk_path p;
        run_path(s, -1, K, 1000, (uint64_t)k, &n, &p);
        if (n.surfaces != K + 1 || n.segments != 0 || n.proceed != K + 1 || p.events != K || p.segments != K + 1)
            bad++;
        for (int j = 0; j <= K && j < 8; j++)
            if (fabs(n.surface_beta[j] - pow(rho, j)) > 1e-12)
                bad++;
        if (fabs(n.surface_opl[0] - R) > 1e-9)
            bad++;
        sum += n.surface_opl[K < 8 ? K : 7];
    }
    CHECK(bad == 0);
    double expect = R + K * 4.0 * R / 3.0, se = sqrt(K * 2.0 * R * R / 9.0 / N);
    printf("surfaces: %d paths, opl at vertex %d %.5f m (expected %.5f, se %.5f)\n", N, K, sum / N, expect, se);
    CHECK_NEAR(sum / N, expect, 5.0 * se + 1e-4);
    ptpb_scene_destroy(s);
}

static void test_modes(void)
{
    ptpb_scene *s = load("{\"type\": \"sphere\", \"bsdf\": \"white\"},"
                         " {\"type\": \"sphere\", \"bsdf\": \"open\", \"int_medium\": \"grey\","
                         "  \"transform\": {\"scale\": 0.5}},");
    double eta = 1.5, r = 0.5;
    struct walk_path p;
    /* transmittance to the null sphere (no event there), then vacuum to the wall */
    struct counts n = {.mode = WALK_TRANSMIT};
    run_path(s, 1, 0, 1000, 1, &n, &p);
    CHECK(n.segments == 1 && n.surfaces == 2 && p.events == 0 && p.segments == 2);
    CHECK_NEAR(n.surface_beta[0], exp(-1.0 * r), 1e-4);
    CHECK_NEAR(n.surface_beta[1], exp(-1.0 * r), 1e-4);
    CHECK_NEAR(n.surface_opl[0], eta * r, 1e-4);
    CHECK_NEAR(n.surface_opl[1], eta * r + (1.0 - r), 1e-4);
    /* the callback's weight */
    struct counts m = {.mode = WALK_PASS};
    run_path(s, 1, 0, 1000, 2, &m, &p);
    CHECK(m.surfaces == 2);
    CHECK_NEAR(m.surface_beta[1], 0.5, 1e-12);
    /* the end */
    struct counts e = {.mode = WALK_END};
    run_path(s, 1, 3, 1000, 3, &e, &p);
    CHECK(e.segments == 1 && e.surfaces == 0 && e.vertices == 0 && p.segments == 1);
    ptpb_scene_destroy(s);
}

int main(void)
{
    test_medium_counts();
    test_roulette();
    test_surfaces();
    test_modes();
    return check_summary("test_walk");
}
