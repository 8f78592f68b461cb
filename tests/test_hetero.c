/* test_hetero.c - heterogeneous ("grid") media (media/grid.c, the medium interface):
 * - vol: a .vol file read back: the values at the lattice vertices, trilinear between
 *   them, zero outside the box, the majorant;
 * - trackers: a density linear along y, chromatic scales, on 2^3 and 17^3 vertices (one
 *   majorant cell, and 4^3 crossed by the DDA): ratio tracking's mean equals
 *   exp(-sigma_t L d(midpoint)) per channel (the optical depth of a segment in a linear
 *   density is its length times the density at its midpoint), and delta tracking with the
 *   hero channel's spectral MIS gives, per channel, E[w 1(pass)] = Tr and
 *   E[w 1(scatter before s)] = sigma_s / sigma_t (1 - Tr(s)) (both within 5 standard
 *   errors of 200 000 flights);
 * - constant: a grid of constant density 1 is the homogeneous medium: the path tracer in
 *   it against the closed-form single scattering of an infinite medium
 *   (phys_single_scatter_reference), per time bin and per pixel within 5 standard errors
 *   plus the quadrature's error;
 * - linear: single scattering (path tracer, max_bounces 1, point light) in the linear
 *   density against a quadrature of the closed form along each camera ray: sigma_s(x) f_p I
 *   exp(-tau_camera - tau_light) / r^2 with both optical depths exact (length x density at
 *   the midpoint), per time bin and per pixel;
 * - smoke: a small procedural smoke grid inside a null cube (int_medium), point light
 *   inside, max_bounces 3: progressive photon beams (1D, short beams), the 2D kernel with
 *   long beams and long camera rays and with short beams and short camera rays, photon
 *   points and PTPT against the path tracer,
 *   per pixel and per time bin within 5 standard errors of the difference plus the
 *   kernels' bias allowance (phys_compare_runs).
 * - vdb (with OpenVDB only): the smoke puff written as .vdb and read back through the
 *   loader has the .vol's density everywhere;
 * PTPB_QUICK=1: fewer samples (tolerances follow the counts). An argument runs only the
 * case of that name. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "core/units.h"
#include "film/film.h"
#include "integrators/integrator.h"
#include "media/grid.h"
#include "media/medium.h"
#include "media/vdb.h"
#include "physics_util.h"
#include "scene/scene.h"

/* ---------------------------------------------------------------- helpers */

static void put_i32(FILE *f, int32_t v) { fwrite(&v, 4, 1, f); }
static void put_f32(FILE *f, float v) { fwrite(&v, 4, 1, f); }

/* Write a .vol file (little-endian host). */
static void write_vol(const char *path, int nx, int ny, int nz, const float box[6], const float *v)
{
    FILE *f = fopen(path, "wb");
    if (!f) {
        perror(path);
        exit(1);
    }
    fwrite("VOL", 1, 3, f);
    fputc(3, f);
    put_i32(f, 1);
    put_i32(f, nx);
    put_i32(f, ny);
    put_i32(f, nz);
    put_i32(f, 1);
    for (int k = 0; k < 6; k++)
        put_f32(f, box[k]);
    fwrite(v, sizeof *v, (size_t)nx * ny * nz, f);
    fclose(f);
}

static char tmp_dir[256];

static const char *tmp_path(const char *name)
{
    static char buf[4][512];
    static int k;
    k = (k + 1) & 3;
    snprintf(buf[k], sizeof buf[k], "%s/%s", tmp_dir, name);
    return buf[k];
}

/* A file of tmp_dir as a scene in /tmp (phys_load) names it: relative to the scene's
 * directory (scene_path.h refuses absolute paths). */
static const char *scene_rel(const char *path) { return path + strlen("/tmp/"); }

/* The linear density along y of the tracker and linear cases: d = 0.5 + 0.2 y on
 * [-2, 2]^3 (0.1 .. 0.9), n vertices per axis (trilinear = exactly linear; n = 17: the
 * trackers cross 4 x 4 x 4 majorant cells). */
static const float linear_box[6] = {-2, -2, -2, 2, 2, 2};
static double linear_density(vec3 x) { return 0.5 + 0.2 * x.y; }

static void write_linear_vol(const char *path, int n)
{
    float *v = malloc((size_t)n * n * n * sizeof *v);
    for (int k = 0; k < n; k++)
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++)
                v[i + n * (j + n * k)] = (float)(0.5 + 0.2 * (-2.0 + 4.0 * j / (n - 1)));
    write_vol(path, n, n, n, linear_box, v);
    free(v);
}

/* Optical depth per unit sigma_t of the segment [a, b] clipped to the box. */
static double linear_depth(const struct medium_grid *g, vec3 a, vec3 b)
{
    vec3 d = v3_sub(b, a);
    double len = v3_length(d), t0, t1;
    if (!(len > 0))
        return 0.0;
    struct medium_ray ray = {a, v3_scale(d, 1.0 / len), len};
    if (!medium_grid_clip(g, &ray, &t0, &t1))
        return 0.0;
    return (t1 - t0) * linear_density(v3_madd(a, ray.d, 0.5 * (t0 + t1)));
}

/* ---------------------------------------------------------------- vol */

static void test_vol(void)
{
    const float box[6] = {-1, 0, 2, 1, 4, 3};
    float v[3 * 2 * 2];
    for (int i = 0; i < 12; i++)
        v[i] = (float)(i * 0.5);
    const char *path = tmp_path("lattice.vol");
    write_vol(path, 3, 2, 2, box, v);
    struct medium_grid *g;
    char why[256];
    CHECK(medium_grid_load_vol(path, &g, why, sizeof why) == PTPB_OK);
    if (!g)
        return;
    CHECK(g->nx == 3 && g->ny == 2 && g->nz == 2);
    CHECK_NEAR(g->d_max, 5.5, 0);
    /* vertex (i, j, k) at lo + (i / 2, j, k) * size: value index i + 3 j + 6 k */
    for (int k = 0; k < 2; k++)
        for (int j = 0; j < 2; j++)
            for (int i = 0; i < 3; i++) {
                vec3 x = v3(-1 + i, 0 + 4 * j, 2 + k);
                CHECK_NEAR(medium_grid_density(g, x), 0.5 * (i + 3 * j + 6 * k), 1e-6);
            }
    /* the centre of the first cell: the mean of its 8 vertices */
    double mean = 0.125 * 0.5 * (0 + 1 + 3 + 4 + 6 + 7 + 9 + 10);
    CHECK_NEAR(medium_grid_density(g, v3(-0.5, 2, 2.5)), mean, 1e-6);
    CHECK_NEAR(medium_grid_density(g, v3(1.5, 2, 2.5)), 0.0, 0);
    medium_grid_destroy(g);
    /* a truncated copy and a bad header are refused with a reason */
    FILE *f = fopen(path, "r+b");
    CHECK(f && ftruncate(fileno(f), 48 + 20) == 0);
    if (f)
        fclose(f);
    CHECK(medium_grid_load_vol(path, &g, why, sizeof why) != PTPB_OK && g == NULL);
    CHECK(strstr(why, "truncated") != NULL);
    printf("truncated: %s\n", why);
}

/* ---------------------------------------------------------------- trackers */

static void grid_medium(struct medium *m, struct medium_grid *g, rgb sigma_t, rgb sigma_s)
{
    memset(m, 0, sizeof *m);
    m->type = MEDIUM_GRID;
    m->sigma_t = sigma_t;
    m->sigma_s = sigma_s;
    m->sigma_a = rgb_sub(sigma_t, sigma_s);
    m->ior = 1.0;
    m->grid = g;
}

static void test_trackers(int quick, int res)
{
    const char *path = tmp_path("linear.vol");
    write_linear_vol(path, res);
    printf("trackers, %d^3 vertices:\n", res);
    struct medium_grid *g;
    char why[256];
    CHECK(medium_grid_load_vol(path, &g, why, sizeof why) == PTPB_OK);
    if (!g)
        return;
    struct medium m;
    rgb kt = rgb_make(0.9, 1.6, 0.4), ks = rgb_make(0.6, 1.0, 0.35);
    grid_medium(&m, g, kt, ks);
    /* a segment that climbs the gradient and leaves the box (the part outside is clear) */
    vec3 a = v3(-1.5, -1.8, -0.5), b = v3(1.0, 2.5, 1.2);
    vec3 dir = v3_normalize(v3_sub(b, a));
    double len = v3_length(v3_sub(b, a));
    struct medium_ray ray = {a, dir, len};
    double depth = linear_depth(g, a, b), depth_half = linear_depth(g, a, v3_madd(a, dir, 0.5 * len));
    int n = quick ? 100000 : 200000;
    rng r = rng_make(5, 6, 7);
    /* ratio tracking */
    double s1[3] = {0}, s2[3] = {0};
    for (int i = 0; i < n; i++) {
        rgb tr = medium_tr(&m, &ray, &r);
        for (int c = 0; c < 3; c++) {
            double v = rgb_channel(tr, c);
            s1[c] += v;
            s2[c] += v * v;
        }
    }
    for (int c = 0; c < 3; c++) {
        double mean = s1[c] / n, se = sqrt(fmax(0.0, s2[c] / n - mean * mean) / n);
        double ref = exp(-rgb_channel(kt, c) * depth);
        printf("ratio tracking channel %d: %.5f +- %.5f, closed form %.5f\n", c, mean, se, ref);
        CHECK_NEAR(mean, ref, 5 * se + 1e-12);
    }
    /* delta tracking with the hero channel's spectral MIS */
    double pass[3] = {0}, pass2[3] = {0}, early[3] = {0}, early2[3] = {0}, scat[3] = {0}, scat2[3] = {0};
    for (int i = 0; i < n; i++) {
        int hero = (int)(rng_uniform(&r) * 3.0);
        struct medium_sample_spectral s;
        medium_sample_flight(&m, &ray, hero > 2 ? 2 : hero, &r, &s);
        double avg = rgb_avg(s.pdf);
        for (int c = 0; c < 3; c++) {
            double w = avg > 0 ? rgb_channel(s.f, c) / avg : 0;
            if (!s.scattered) {
                pass[c] += w, pass2[c] += w * w;
                continue;
            }
            scat[c] += w, scat2[c] += w * w;
            if (s.t < 0.5 * len)
                early[c] += w, early2[c] += w * w;
        }
    }
    for (int c = 0; c < 3; c++) {
        double st = rgb_channel(kt, c), ss = rgb_channel(ks, c), tr = exp(-st * depth);
        double tr_half = exp(-st * depth_half);
        double mp = pass[c] / n, ms = scat[c] / n, me = early[c] / n;
        double sp = sqrt(fmax(0.0, pass2[c] / n - mp * mp) / n), sss = sqrt(fmax(0.0, scat2[c] / n - ms * ms) / n);
        double se = sqrt(fmax(0.0, early2[c] / n - me * me) / n);
        printf("delta tracking channel %d: pass %.5f (Tr %.5f), scatter %.5f (%.5f), first half %.5f (%.5f)\n", c, mp,
               tr, ms, ss / st * (1 - tr), me, ss / st * (1 - tr_half));
        CHECK_NEAR(mp, tr, 5 * sp + 1e-12);
        CHECK_NEAR(ms, ss / st * (1 - tr), 5 * sss + 1e-12);
        CHECK_NEAR(me, ss / st * (1 - tr_half), 5 * se + 1e-12);
    }
    /* the MIS stand-in pdf is positive where the density is, zero outside */
    CHECK(medium_distance_pdf(&m, &ray, 0.3 * len) > 0);
    struct medium_ray out = {v3(3, 0, 0), v3(1, 0, 0), 5};
    CHECK(medium_distance_pdf(&m, &out, 1.0) == 0);
    CHECK(rgb_max(medium_tr(&m, &out, &r)) == 1.0);
    medium_grid_destroy(g);
}

/* ---------------------------------------------------------------- renders vs closed forms */

/* Per (bin, channel) over pixels and per (pixel, channel) over bins, each within 5
 * standard errors plus the reference's quadrature error qerr (per cell; NULL: none). */
static void compare_film(const char *name, const struct phys_stats *st, const double *ref, const double *qerr)
{
    int w = st->w, h = st->h, T = st->bins;
    size_t cells = (size_t)w * h * T * 3;
    int nb = T * 3, npx = w * h * 3;
    int *gb = malloc(cells * sizeof *gb), *gp = malloc(cells * sizeof *gp);
    double *bm = calloc(nb, 8), *bs = calloc(nb, 8), *br = calloc(nb, 8), *bq = calloc(nb, 8);
    double *pm = calloc(npx, 8), *ps = calloc(npx, 8), *pr = calloc(npx, 8), *pq = calloc(npx, 8);
    for (int p = 0; p < w * h; p++)
        for (int j = 0; j < T; j++)
            for (int c = 0; c < 3; c++) {
                size_t i = ((size_t)p * T + j) * 3 + c;
                gb[i] = j * 3 + c;
                gp[i] = p * 3 + c;
                br[j * 3 + c] += ref[i];
                pr[p * 3 + c] += ref[i];
                if (qerr) {
                    bq[j * 3 + c] += qerr[i];
                    pq[p * 3 + c] += qerr[i];
                }
            }
    phys_group_stats(st, gb, nb, bm, bs);
    phys_group_stats(st, gp, npx, pm, ps);
    char what[256];
    double chi2;
    snprintf(what, sizeof what, "%s: per time bin", name);
    CHECK(phys_compare(what, bm, bs, br, bq, nb, 5.0, &chi2) == 0);
    snprintf(what, sizeof what, "%s: per pixel", name);
    CHECK(phys_compare(what, pm, ps, pr, pq, npx, 5.0, &chi2) == 0);
    free(gb), free(gp);
    free(bm), free(bs), free(br), free(bq), free(pm), free(ps), free(pr), free(pq);
}

static const char *single_fmt =
    "{\"media\": [{\"name\": \"m\", \"type\": \"grid\", \"density\": \"%s\", %s,"
    " \"ior\": %g, \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.3}}],"
    " \"primitives\": [{\"type\": \"point\", \"position\": [%s], \"emission\": [1, 2, 3], \"medium\": \"m\"}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [4, 3], \"fov\": %g, \"medium\": \"m\","
    "   \"transform\": {\"position\": [%s], \"look_at\": [%s], \"up\": [0, 1, 0]}},"
    " \"integrator\": {\"type\": \"transient_path_tracer\", \"max_bounces\": 1},"
    " \"renderer\": {\"spp\": %d, \"seed\": 1},"
    " \"transient\": {\"t_min\": %g, \"t_max\": %g, \"bins\": %d}}";

/* A constant grid (density 1 over +-60 m: beyond, e^-36) is the homogeneous medium of
 * test_single_scatter: the same closed form. */
static void test_constant(int quick)
{
    const float box[6] = {-60, -60, -60, 60, 60, 60};
    const float ones[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    const char *vol = tmp_path("constant.vol");
    write_vol(vol, 2, 2, 2, box, ones);
    int runs = quick ? 12 : 24, spp = quick ? 6 : 16;
    char json[4096];
    snprintf(json, sizeof json, single_fmt, scene_rel(vol), "\"sigma_s\": [0.5, 0.8, 0.3], \"sigma_a\": [0.1, 0.05, 0.2]", 1.33,
             "0.6, 0.1, 1.5", 20.0, "0, 0, 0", "0, 0, 1", spp, 2.0, 30.0, 28);
    ptpb_scene *s = phys_load(json, NULL, 0);
    struct phys_stats st;
    phys_render_stats(s, runs, 300, &st);
    size_t cells = (size_t)st.w * st.h * st.bins * 3;
    double *ref = malloc(cells * sizeof *ref), *ref2 = malloc(cells * sizeof *ref2), *q = malloc(cells * sizeof *q);
    phys_single_scatter_reference(s, 6, 1500, NULL, ref);
    phys_single_scatter_reference(s, 12, 3000, NULL, ref2);
    for (size_t i = 0; i < cells; i++)
        q[i] = 2 * fabs(ref2[i] - ref[i]);
    compare_film("constant grid = homogeneous, path tracer", &st, ref2, q);
    free(ref), free(ref2), free(q);
    phys_stats_free(&st);
    ptpb_scene_destroy(s);
}

/* Single scattering in the linear density: a midpoint rule in the equiangular angle
 * along each of sub x sub rays per pixel, deposited by the film's own rules. */
static void linear_reference(const struct ptpb_scene *s, int sub, int n, double *out)
{
    const struct medium *m = &s->media[0];
    const struct light *l = &s->lights[0];
    const struct camera *cam = &s->camera;
    struct ptpb_film *f;
    film_create(cam->width, cam->height, &s->transient, &f);
    for (int py = 0; py < cam->height; py++)
        for (int px = 0; px < cam->width; px++) {
            for (int a = 0; a < sub; a++)
                for (int b = 0; b < sub; b++) {
                    vec3 d = camera_ray_dir(cam, px, py, (a + 0.5) / sub, (b + 0.5) / sub);
                    struct medium_ray ray = {cam->position, d, INFINITY};
                    double t0, t1;
                    if (!medium_grid_clip(m->grid, &ray, &t0, &t1))
                        continue;
                    vec3 oc = v3_sub(l->position, cam->position);
                    double delta = v3_dot(oc, d), D = v3_length(v3_sub(oc, v3_scale(d, delta)));
                    double th0 = atan2(t0 - delta, D), th1 = atan2(t1 - delta, D), dth = (th1 - th0) / n;
                    for (int i = 0; i < n; i++) {
                        double th = th0 + (i + 0.5) * dth, sr = delta + D * tan(th);
                        vec3 x = v3_madd(cam->position, d, sr);
                        vec3 to_light = v3_sub(l->position, x);
                        double r = v3_length(to_light);
                        double tau = linear_depth(m->grid, cam->position, x) + linear_depth(m->grid, x, l->position);
                        double ph = phase_eval(&m->phase, v3_dot(d, v3_scale(to_light, 1.0 / r)));
                        rgb w = rgb_mul(rgb_mul(medium_sigma_s_at(m, x), l->intensity), rgb_exp_neg(m->sigma_t, tau));
                        w = rgb_scale(w, ph / D * dth / (sub * sub));
                        film_deposit(f, px, py, units_opl_to_ns(m->ior * (sr + r)), w, &l->profile);
                    }
                }
            f->samples[py * cam->width + px] = 1;
        }
    phys_film_to_cells(f, out);
}

static void test_linear(int quick)
{
    const char *vol = tmp_path("linear.vol");
    write_linear_vol(vol, 9);
    int runs = quick ? 12 : 24, spp = quick ? 8 : 24;
    char json[4096];
    /* camera low in the thin part looking up the gradient past the light */
    snprintf(json, sizeof json, single_fmt, scene_rel(vol), "\"sigma_t\": [1.2, 2.0, 0.8], \"albedo\": [0.7, 0.5, 0.9]", 1.0,
             "0.3, 0.6, 0.2", 50.0, "0, -1.5, -1.5", "0.2, 0.8, 0.5", spp, 0.0, 25.0, 25);
    ptpb_scene *s = phys_load(json, NULL, 0);
    struct phys_stats st;
    phys_render_stats(s, runs, 400, &st);
    size_t cells = (size_t)st.w * st.h * st.bins * 3;
    double *ref = malloc(cells * sizeof *ref), *ref2 = malloc(cells * sizeof *ref2), *q = malloc(cells * sizeof *q);
    linear_reference(s, 6, 1500, ref);
    linear_reference(s, 12, 3000, ref2);
    for (size_t i = 0; i < cells; i++)
        q[i] = 2 * fabs(ref2[i] - ref[i]);
    compare_film("linear density, single scattering, path tracer", &st, ref2, q);
    free(ref), free(ref2), free(q);
    phys_stats_free(&st);
    ptpb_scene_destroy(s);
}

/* ---------------------------------------------------------------- smoke: every method */

/* A small smoke puff: 12^3 vertices over [-0.5, 0.5]^3, a lumpy ball of densities up to
 * about 4 (scaled by sigma_t), zero at the box faces. */
static void write_smoke_vol(const char *path)
{
    enum { N = 12 };
    static float v[N * N * N];
    const float box[6] = {-0.5f, -0.5f, -0.5f, 0.5f, 0.5f, 0.5f};
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                double x = i / (N - 1.0) - 0.5, y = j / (N - 1.0) - 0.5, z = k / (N - 1.0) - 0.5;
                double r2 = (x * x + y * y * 1.5 + z * z) / 0.2;
                double lump = 1.0 + 0.5 * sin(9 * x) * cos(7 * z) + 0.3 * sin(11 * y);
                double d = r2 < 1 ? 4.0 * (1 - r2) * lump : 0.0;
                v[i + N * (j + N * k)] = (float)fmax(0.0, d);
            }
    write_vol(path, N, N, N, box, v);
}

static const char *smoke_fmt =
    "{\"media\": [{\"name\": \"smoke\", \"type\": \"grid\", \"density\": \"%s\", \"sigma_t\": 2.5,"
    " \"albedo\": [0.9, 0.8, 0.6], \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.4}}],"
    " \"bsdfs\": [{\"name\": \"pass\", \"type\": \"null\"}],"
    " \"primitives\": [{\"type\": \"cube\", \"bsdf\": \"pass\", \"int_medium\": \"smoke\"},"
    "   {\"type\": \"point\", \"position\": [0.1, 0.15, -0.05], \"emission\": 1, \"medium\": \"smoke\"}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [6, 6], \"fov\": 40,"
    "   \"transform\": {\"position\": [0.3, 0.4, -2.0], \"look_at\": [0, 0, 0], \"up\": [0, 1, 0]}},"
    " \"integrator\": %s,"
    " \"renderer\": {\"spp\": %d},"
    " \"transient\": {\"t_min\": 4, \"t_max\": 14, \"bins\": 10}}";

struct method_case {
    const char *name, *integrator;
    double allow; /* the kernel's bias allowance, a fraction of the reference */
};

static void test_smoke(int quick)
{
    const char *vol = tmp_path("smoke.vol");
    write_smoke_vol(vol);
    int runs = 8;
    char json[4096], integ[768];
    snprintf(json, sizeof json, smoke_fmt, scene_rel(vol), "{\"type\": \"transient_path_tracer\", \"max_bounces\": 3}",
             quick ? 512 : 1024);
    ptpb_scene *sp = phys_load(json, NULL, 0);
    struct phys_stats ref;
    double t0 = render_now_seconds();
    phys_render_stats(sp, runs, 700, &ref);
    printf("smoke: path tracer %.1f s\n", render_now_seconds() - t0);
    int photons = quick ? 3000 : 6000;
    const struct method_case cases[] = {
        {"beams 1D (short)", "\"type\": \"progressive_photon_beams\", \"radius\": 0.01, \"time_bandwidth\": 0", 0.02},
        {"beams 2D (long beams, long camera rays)",
         "\"type\": \"progressive_photon_beams\", \"kernel\": \"2d\", \"long_beams\": true, \"radius\": 0.01,"
         " \"time_bandwidth\": 0",
         0.02},
        {"beams 2D (short beams, short camera rays)",
         "\"type\": \"progressive_photon_beams\", \"kernel\": \"2d\", \"camera_rays\": \"short\", \"radius\": 0.01,"
         " \"time_bandwidth\": 0",
         0.02},
        {"photon points", "\"type\": \"photon_points\", \"radius\": 0.03, \"time_bandwidth\": 0", 0.03},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        snprintf(integ, sizeof integ,
                 "{%s, \"max_bounces\": 3, \"iterations\": 8, \"photons_per_iteration\": %d,"
                 " \"spp_per_iteration\": 4}",
                 cases[k].integrator, photons);
        snprintf(json, sizeof json, smoke_fmt, scene_rel(vol), integ, 1);
        ptpb_scene *s = phys_load(json, NULL, 0);
        struct phys_stats st;
        t0 = render_now_seconds();
        phys_render_stats(s, runs, 800 + 10 * (int)k, &st);
        char what[256];
        snprintf(what, sizeof what, "smoke grid, 3 bounces: %s (%.1f s) vs path tracer", cases[k].name,
                 render_now_seconds() - t0);
        phys_compare_runs(what, &st, &ref, cases[k].allow);
        phys_stats_free(&st);
        ptpb_scene_destroy(s);
    }
    /* PTPT: the path tracer with a temporal kernel (half-width 0.05 ns, bins of 1 ns) */
    snprintf(integ, sizeof integ,
             "{\"type\": \"ptpt\", \"max_bounces\": 3, \"iterations\": 32, \"spp_per_iteration\": %d,"
             " \"time_bandwidth\": 0.05}",
             quick ? 16 : 32);
    snprintf(json, sizeof json, smoke_fmt, scene_rel(vol), integ, 1);
    ptpb_scene *s = phys_load(json, NULL, 0);
    struct phys_stats st;
    t0 = render_now_seconds();
    phys_render_stats(s, runs, 900, &st);
    char what[256];
    snprintf(what, sizeof what, "smoke grid, 3 bounces: PTPT (%.1f s) vs path tracer", render_now_seconds() - t0);
    phys_compare_runs(what, &st, &ref, 0.02);
    phys_stats_free(&st);
    ptpb_scene_destroy(s);
    phys_stats_free(&ref);
    ptpb_scene_destroy(sp);
}

/* ---------------------------------------------------------------- vdb */

/* The smoke puff written as a .vdb (media/vdb.cpp) and read back through the scene
 * loader: the same density everywhere (the lattice read back is the active box plus one
 * voxel, within the original, zero beyond), the same majorant; a missing grid name is
 * refused by name. */
static void test_vdb(void)
{
#ifdef PTPB_HAVE_OPENVDB
    const char *vol = tmp_path("smoke.vol"), *vdb = tmp_path("smoke.vdb");
    write_smoke_vol(vol);
    struct medium_grid *a;
    char why[512];
    CHECK(medium_grid_load_vol(vol, &a, why, sizeof why) == PTPB_OK);
    if (!a)
        return;
    CHECK(medium_grid_write_vdb(vdb, "density", a, why, sizeof why) == PTPB_OK);
    char json[2048];
    snprintf(json, sizeof json, smoke_fmt, scene_rel(vdb), "{\"type\": \"transient_path_tracer\"}", 1);
    ptpb_scene *s = phys_load(json, NULL, 0);
    const struct medium_grid *b = s->media[0].grid;
    CHECK(b && b->nx <= a->nx && b->ny <= a->ny && b->nz <= a->nz && b->nx >= 10);
    CHECK_NEAR(b->d_max, a->d_max, 0);
    rng r = rng_make(1, 2, 3);
    double worst = 0;
    for (int i = 0; i < 20000; i++) {
        vec3 x = v3(1.2 * rng_uniform(&r) - 0.6, 1.2 * rng_uniform(&r) - 0.6, 1.2 * rng_uniform(&r) - 0.6);
        worst = fmax(worst, fabs(medium_grid_density(a, x) - medium_grid_density(b, x)));
    }
    printf("vdb: %d x %d x %d, largest density difference to the .vol at 20000 points %.3g\n", b->nx, b->ny, b->nz,
           worst);
    CHECK(worst <= 1e-6 * a->d_max);
    struct medium_grid *c;
    CHECK(medium_grid_load_vdb(vdb, "smoke", &c, why, sizeof why) != PTPB_OK && c == NULL);
    CHECK(strstr(why, "no grid named \"smoke\"") != NULL && strstr(why, "density") != NULL);
    printf("vdb, wrong grid name: %s\n", why);
    ptpb_scene_destroy(s);
    medium_grid_destroy(a);
    remove(vdb);
#else
    printf("vdb: skipped (ptpb built without OpenVDB)\n");
#endif
}

int main(int argc, char **argv)
{
    int quick = check_quick();
    snprintf(tmp_dir, sizeof tmp_dir, "/tmp/ptpb_hetero_XXXXXX");
    if (!mkdtemp(tmp_dir)) {
        perror("mkdtemp");
        return 1;
    }
    const char *only = argc > 1 ? argv[1] : NULL;
    if (!only || !strcmp(only, "vol"))
        test_vol();
    if (!only || !strcmp(only, "trackers")) {
        test_trackers(quick, 2);
        test_trackers(quick, 17);
    }
    if (!only || !strcmp(only, "constant"))
        test_constant(quick);
    if (!only || !strcmp(only, "linear"))
        test_linear(quick);
    if (!only || !strcmp(only, "vdb"))
        test_vdb();
    if (!only || !strcmp(only, "smoke"))
        test_smoke(quick);
    const char *names[] = {"lattice.vol", "linear.vol", "constant.vol", "smoke.vol"};
    for (int i = 0; i < 4; i++)
        remove(tmp_path(names[i]));
    rmdir(tmp_dir);
    return check_summary("test_hetero");
}
