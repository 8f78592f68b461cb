/* test_checked.c - the overflow-checked size helpers of core/checked.h: exact products and
 * sums where they fit, refusal (0 and SIZE_MAX) where they wrap; range checks of doubles
 * that become indices refuse NaN and out-of-range values. */
#include <math.h>
#include <stdint.h>

#include "check.h"
#include "core/checked.h"

static void test_mul(void)
{
    size_t o = 7;
    CHECK(size_mul_ok(3, 4, &o) && o == 12);
    CHECK(size_mul_ok(0, SIZE_MAX, &o) && o == 0);
    CHECK(size_mul_ok(SIZE_MAX, 1, &o) && o == SIZE_MAX);
    CHECK(!size_mul_ok(SIZE_MAX / 2 + 1, 2, &o) && o == SIZE_MAX);
    CHECK(size_mul_ok(SIZE_MAX / 3, 3, &o) && o == SIZE_MAX / 3 * 3);
    /* the film of issue 14 row 15: 65536^2 pixels x 2^30 bins x 3 floats of 4 bytes */
    size_t px;
    CHECK(size_mul_ok(65536, 65536, &px) && px == (size_t)1 << 32);
    CHECK(size_mul3_ok(px, (size_t)1 << 30, 3, &o) && o == (size_t)3 << 62);
    CHECK(!size_mul3_ok(px, (size_t)1 << 30, 12, &o) || sizeof(size_t) > 8);
    CHECK(size_mul3_ok(640, 480, 3, &o) && o == 921600);
}

static void test_add(void)
{
    size_t o;
    CHECK(size_add_ok(1, 2, &o) && o == 3);
    CHECK(size_add_ok(SIZE_MAX - 1, 1, &o) && o == SIZE_MAX);
    CHECK(!size_add_ok(SIZE_MAX, 1, &o) && o == SIZE_MAX);
}

static void test_range(void)
{
    CHECK(double_in_range(0.0, 0.0, 10.0));
    CHECK(double_in_range(10.0, 0.0, 10.0));
    CHECK(!double_in_range(10.5, 0.0, 10.0));
    CHECK(!double_in_range(-1e-300, 0.0, 10.0));
    CHECK(!double_in_range(NAN, 0.0, 10.0));
    CHECK(!double_in_range(1e20, 0.0, 2147483647.0));
}

int main(void)
{
    test_mul();
    test_add();
    test_range();
    return check_summary("test_checked");
}
