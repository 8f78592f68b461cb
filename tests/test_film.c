/* test_film.c - film deposits: pulse bin placement, Gaussian and continuous profiles
 * deposited exactly (closed forms), steady accumulation and the division by samples. */
#include <math.h>

#include "check.h"
#include "film/film.h"
#include "lights/light.h"

static double bin_sum(struct ptpb_film *f, int px, int py, int c)
{
    double *b = film_pixel_bins(f, px, py);
    double s = 0;
    for (int j = 0; j < f->bins; j++)
        s += b[3 * j + c];
    return s;
}

int main(void)
{
    struct transient_settings ts = {1, 2.0, 12.0, 100, 0};
    struct ptpb_film *f;
    CHECK(film_create(4, 3, &ts, &f) == PTPB_OK);
    CHECK_NEAR(f->bin_ns, 0.1, 1e-15);
    struct emission_profile pulse = {PROFILE_PULSE, 0.0, 0.0};
    film_deposit(f, 1, 2, 5.05, rgb_make(1, 2, 3), &pulse);
    double *b = film_pixel_bins(f, 1, 2);
    CHECK_NEAR(b[3 * 30 + 1], 2.0, 0);
    film_deposit(f, 1, 2, 1.99, rgb_gray(1), &pulse);  /* before the window */
    film_deposit(f, 1, 2, 12.0, rgb_gray(1), &pulse);  /* at t_max: outside */
    CHECK_NEAR(bin_sum(f, 1, 2, 0), 1.0, 0);
    CHECK_NEAR(f->steady[3 * (2 * 4 + 1)], 3.0, 0);

    /* pulse emitted at t0 = 1 ns: shifted by one nanosecond = 10 bins */
    struct emission_profile late = {PROFILE_PULSE, 1.0, 0.0};
    film_deposit(f, 0, 0, 5.05, rgb_gray(1), &late);
    CHECK_NEAR(film_pixel_bins(f, 0, 0)[3 * 40], 1.0, 0);

    /* Gaussian: the bins hold the Gaussian's integrals; inside the window they sum to 1 */
    struct emission_profile g = {PROFILE_GAUSSIAN, 0.0, 0.5};
    film_deposit(f, 2, 0, 6.0, rgb_gray(1), &g);
    CHECK_NEAR(bin_sum(f, 2, 0, 0), 1.0, 1e-6);
    double sigma = 0.5 / (2 * sqrt(2 * log(2.0)));
    double expect = 0.5 * (erf(0.1 / (sigma * sqrt(2.0))) - erf(0.0));
    CHECK_NEAR(film_pixel_bins(f, 2, 0)[3 * 40], expect, 1e-6); /* bin [6.0, 6.1) */

    /* continuous from 3.05 ns: bin 10 [3.0, 3.1) gets 0.05, later bins 0.1 each */
    struct emission_profile cont = {PROFILE_CONTINUOUS, 0.0, 0.0};
    film_deposit(f, 3, 1, 3.05, rgb_gray(2), &cont);
    double *c = film_pixel_bins(f, 3, 1);
    CHECK_NEAR(c[3 * 9], 0.0, 0);
    CHECK_NEAR(c[3 * 10], 2 * 0.05, 1e-6);
    CHECK_NEAR(c[3 * 11], 2 * 0.1, 1e-6);
    CHECK_NEAR(c[3 * 99], 2 * 0.1, 1e-6);
    CHECK_NEAR(bin_sum(f, 3, 1, 0), 2 * (12.0 - 3.05), 1e-4);

    /* division by the samples */
    f->samples[2 * 4 + 1] = 2;
    film_finish(f);
    CHECK(f->sums == NULL && f->data != NULL); /* float32 over the sums' memory */
    CHECK_NEAR(f->data[((size_t)2 * 4 + 1) * f->bins * 3 + 3 * 30 + 1], 1.0, 0);
    CHECK_NEAR(f->steady[3 * (2 * 4 + 1) + 2], (3.0 + 1 + 1) / 2, 0);
    ptpb_film_destroy(f);

    /* steady render: one bin holding everything */
    struct transient_settings st = {0, 0, 0, 1, 0};
    CHECK(film_create(2, 2, &st, &f) == PTPB_OK);
    CHECK(f->bins == 1 && !f->windowed);
    film_deposit(f, 0, 0, 1e6, rgb_gray(1), &pulse);
    CHECK_NEAR(film_pixel_bins(f, 0, 0)[0], 1.0, 0);
    CHECK(film_bytes(10, 10, 7) == 10 * 10 * 7 * 3 * 8 + 10 * 10 * 3 * 8 + 10 * 10 * 4);
    ptpb_film_destroy(f);
    return check_summary("test_film");
}
