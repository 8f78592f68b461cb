/* test_hardening.c - the guards of issue 14's input-validation classes, below the loader
 * (which refuses such values first; these are the second line, for values the bounds let
 * through or that arise during a render): bin indices from any double (row 2), the
 * photon grid with a tiny radius (row 3), film sizes that overflow size_t (row 15), the
 * finite-film check (row 10), and rays that Embree's ray.valid() would abort on (row 1).
 * Every check is exact: no sampling. docs/hardening.md lists the classes. */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "film/film.h"
#include "film/temporal.h"
#include "geometry/geometry.h"
#include "geometry/shape.h"
#include "lights/light.h"
#include "photons/surface_photons.h"

static double bin_sum(struct ptpb_film *f, int px, int py)
{
    const double *b = film_pixel_bins(f, px, py);
    double s = 0;
    for (int j = 0; j < f->bins; j++)
        s += b[3 * j];
    return s;
}

/* Row 2: floor + clamp before the cast, for values far outside int. */
static void test_bin_floor(void)
{
    CHECK(film_bin_floor(2.5, 0, 10) == 2);
    CHECK(film_bin_floor(-0.5, -1, 9) == -1);
    CHECK(film_bin_floor(-0.5, -5, 9) == -1);
    CHECK(film_bin_floor(-3.0, -5, 9) == -3);
    CHECK(film_bin_floor(1e20, 0, 10) == 10);
    CHECK(film_bin_floor(-1e20, 0, 10) == 0);
    CHECK(film_bin_floor(INFINITY, -1, 9) == 9);
    CHECK(film_bin_floor(-INFINITY, -1, 9) == -1);
    CHECK(film_bin_floor(NAN, 0, 10) == 10);
    CHECK(film_bin_floor(3e9, 0, INT32_MAX) == INT32_MAX);
}

/* Row 2: deposits at times of +-1e20 ns and NaN end at once and write inside the film: a
 * continuous source switched on after the window leaves nothing, one switched on long
 * before fills every bin for its whole width. */
static void test_far_times(void)
{
    struct transient_settings ts = {1, 0.0, 10.0, 10, 0};
    struct ptpb_film *f = NULL;
    CHECK(film_create(2, 1, &ts, &f) == PTPB_OK);
    if (!f)
        return;
    struct emission_profile cont = {PROFILE_CONTINUOUS, 0, 0}, gauss = {PROFILE_GAUSSIAN, 0, 1.0};
    film_deposit(f, 0, 0, 1e20, rgb_gray(1), &cont);
    film_deposit(f, 0, 0, NAN, rgb_gray(1), &cont);
    film_deposit(f, 0, 0, 1e20, rgb_gray(1), &gauss);
    film_deposit(f, 0, 0, -1e20, rgb_gray(1), &gauss);
    film_deposit_box(f, 0, 0, 1e20, 2e20, rgb_gray(1), &cont);
    film_deposit_box(f, 0, 0, 1e20, 2e20, rgb_gray(1), &gauss);
    film_deposit_kernel(f, 0, 0, 1e20, rgb_gray(1), &cont, TEMPORAL_EPANECHNIKOV, 1.0, 0.3, 0.6);
    film_deposit_kernel(f, 0, 0, 1e20, rgb_gray(1), &gauss, TEMPORAL_EPANECHNIKOV, 1.0, 0.3, 0.6);
    film_deposit_kernel(f, 0, 0, NAN, rgb_gray(1), &gauss, TEMPORAL_EPANECHNIKOV, 1.0, 0.3, 0.6);
    CHECK_NEAR(bin_sum(f, 0, 0), 0.0, 0.0);
    /* switched on at -1e20 ns: each of the 10 bins gets its width, 1 ns */
    film_deposit(f, 1, 0, -1e20, rgb_gray(1), &cont);
    CHECK_NEAR(bin_sum(f, 1, 0), 10.0, 1e-9);
    /* the kernel's cdf differences at 1e20 cancel in double (the loader bounds times to
     * 1e9 ns); at -1e5 ns every bin still gets its width to 1e-6 */
    film_deposit_kernel(f, 1, 0, -1e5, rgb_gray(1), &cont, TEMPORAL_EPANECHNIKOV, 1.0, 0.3, 0.6);
    CHECK_NEAR(bin_sum(f, 1, 0), 20.0, 1e-6);
    film_deposit_kernel(f, 1, 0, -1e20, rgb_gray(1), &cont, TEMPORAL_EPANECHNIKOV, 1.0, 0.3, 0.6);
    CHECK(bin_sum(f, 1, 0) >= 20.0 - 1e-6 && bin_sum(f, 1, 0) <= 30.0 + 1e-6);
    ptpb_film_destroy(f);
}

/* Row 15: film sizes are computed with checked products; an overflow is SIZE_MAX and
 * film_create refuses it without allocating. */
static void test_film_size(void)
{
    CHECK(film_bytes(65536, 65536, 1 << 30) == SIZE_MAX);
    CHECK(film_bytes(1 << 20, 1 << 20, INT32_MAX) == SIZE_MAX);
    CHECK(film_bytes(0, 8, 8) == SIZE_MAX);
    CHECK(film_bytes(65536, 65536, 1) == (size_t)65536 * 65536 * (24 + 24 + 4));
    struct transient_settings ts = {1, 0.0, 10.0, 1 << 30, 0};
    struct ptpb_film *f = NULL;
    ptpb_error_clear();
    CHECK(film_create(65536, 65536, &ts, &f) == PTPB_ERR_MEMORY && f == NULL);
    CHECK(strstr(ptpb_error_message(), "overflows") != NULL);
    ptpb_error_clear();
}

/* Row 10: the finite check counts inf and NaN in the cube and steady values beyond float. */
static void test_nonfinite(void)
{
    struct transient_settings ts = {1, 0.0, 10.0, 10, 0};
    struct ptpb_film *f = NULL;
    CHECK(film_create(3, 2, &ts, &f) == PTPB_OK);
    if (!f)
        return;
    struct emission_profile pulse = {PROFILE_PULSE, 0, 0};
    for (int y = 0; y < 2; y++)
        for (int x = 0; x < 3; x++)
            f->samples[y * 3 + x] = 1;
    film_deposit(f, 0, 0, 1.5, rgb_gray(1), &pulse);
    film_finish(f);
    size_t first;
    int bin;
    CHECK(film_count_nonfinite(f, &first, &bin) == 0);
    /* the finished values (float32; the sums are gone) of pixels (2, 1) and (1, 1) */
    f->data[((size_t)1 * 3 + 2) * 10 * 3 + 3 * 4 + 1] = INFINITY;
    f->data[((size_t)1 * 3 + 1) * 10 * 3 + 3 * 7 + 0] = NAN;
    CHECK(film_count_nonfinite(f, &first, &bin) == 2 && first == 1 * 3 + 1 && bin == 7);
    f->steady[0] = 1e39; /* finite in double, inf in steady.exr */
    CHECK(film_count_nonfinite(f, &first, &bin) == 3 && first == 0 && bin == -1);
    ptpb_film_destroy(f);
}

struct found {
    int n;
    double d2;
};

static void visit(void *ctx, const struct photon *p, double d2)
{
    struct found *c = ctx;
    (void)p;
    c->n++;
    c->d2 = d2;
}

/* Row 3: a radius of 1e-20 m puts coordinates / cell beyond int64 (UB before the clamp);
 * the grid still finds exactly the photons within the radius. */
static void test_tiny_radius(void)
{
    struct photon ph[3];
    memset(ph, 0, sizeof ph);
    ph[0].p = v3(1.0, 2.0, -3.0);
    ph[1].p = v3(1.0, 2.0, -3.0 + 1e-10);
    ph[2].p = v3(-1e6, 5.0, 7.0);
    struct photon_grid g;
    photon_grid_init(&g);
    CHECK(photon_grid_build(&g, ph, 3, 1e-20) == PTPB_OK);
    struct found c = {0, -1};
    photon_grid_query(&g, v3(1.0, 2.0, -3.0), 100, visit, &c);
    CHECK(c.n == 1 && c.d2 == 0.0);
    c.n = 0;
    photon_grid_query(&g, v3(-1e6, 5.0, 7.0), 100, visit, &c);
    CHECK(c.n == 1);
    c.n = 0;
    photon_grid_query(&g, v3(1e300, -1e300, 0.0), 100, visit, &c);
    CHECK(c.n == 0);
    photon_grid_fini(&g);
}

/* Row 1: rays with origins or directions beyond float's 1.8e18 (Embree's ray.valid()),
 * NaN or zero directions and NaN intervals are misses, not aborts; valid rays still hit. */
static void test_invalid_rays(void)
{
    struct shape s;
    memset(&s, 0, sizeof s);
    s.type = SHAPE_QUAD;
    s.xform = mat4_identity();
    s.light = -1;
    snprintf(s.name, sizeof s.name, "quad");
    CHECK(shape_build_analytic(&s) == PTPB_OK);
    struct geometry *g = NULL;
    CHECK(geometry_create(&s, 1, &g) == PTPB_OK && g);
    if (!g)
        return;
    struct hit h;
    CHECK(geometry_intersect(g, v3(0.1, 1, 0.1), v3(0, -1, 0), 0, INFINITY, &h) == 1);
    CHECK_NEAR(h.t, 1.0, 1e-12);
    CHECK(geometry_intersect(g, v3(0.1, 1e20, 0.1), v3(0, -1, 0), 0, INFINITY, &h) == 0);
    CHECK(geometry_intersect(g, v3(1e300, 1, 0), v3(-1, 0, 0), 0, INFINITY, &h) == 0);
    CHECK(geometry_intersect(g, v3(0.1, 1, 0.1), v3(0, -1e30, 0), 0, INFINITY, &h) == 0);
    CHECK(geometry_intersect(g, v3(NAN, 1, 0.1), v3(0, -1, 0), 0, INFINITY, &h) == 0);
    CHECK(geometry_intersect(g, v3(0.1, 1, 0.1), v3(0, NAN, 0), 0, INFINITY, &h) == 0);
    CHECK(geometry_intersect(g, v3(0.1, 1, 0.1), v3(0, 0, 0), 0, INFINITY, &h) == 0);
    CHECK(geometry_intersect(g, v3(0.1, 1, 0.1), v3(0, -1, 0), NAN, INFINITY, &h) == 0);
    CHECK(geometry_intersect(g, v3(0.1, 1, 0.1), v3(0, -1, 0), 0, NAN, &h) == 0);
    CHECK(geometry_intersect(g, v3(0.1, 1, 0.1), v3(0, -1, 0), 1e300, INFINITY, &h) == 0);
    geometry_destroy(g);
    shape_fini(&s);
}

int main(void)
{
    test_bin_floor();
    test_far_times();
    test_film_size();
    test_nonfinite();
    test_tiny_radius();
    test_invalid_rays();
    return check_summary("test_hardening");
}
