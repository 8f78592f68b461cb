/* checked.h - overflow-checked size arithmetic for every allocation whose size comes from
 * input (film resolution x bins, photon and beam counts, mesh counts, .npy header shapes).
 * Each helper returns 1 and stores the exact result, or returns 0 (and stores SIZE_MAX) when
 * the result does not fit in size_t; callers turn 0 into a PTPB_ERR_* status naming the
 * input, never into a smaller allocation. Header-only; no libm, no allocation. */
#ifndef PTPB_CORE_CHECKED_H
#define PTPB_CORE_CHECKED_H

#include <stddef.h>
#include <stdint.h>

/* *out = a * b; 0 if it overflows size_t. */
static inline int size_mul_ok(size_t a, size_t b, size_t *out)
{
    if (a != 0 && b > SIZE_MAX / a) {
        *out = SIZE_MAX;
        return 0;
    }
    *out = a * b;
    return 1;
}

/* *out = a + b; 0 if it overflows size_t. */
static inline int size_add_ok(size_t a, size_t b, size_t *out)
{
    if (b > SIZE_MAX - a) {
        *out = SIZE_MAX;
        return 0;
    }
    *out = a + b;
    return 1;
}

/* *out = a * b * c (e.g. width x height x bins, or count x components x element size);
 * 0 if any partial product overflows size_t. */
static inline int size_mul3_ok(size_t a, size_t b, size_t c, size_t *out)
{
    size_t ab;
    if (!size_mul_ok(a, b, &ab)) {
        *out = SIZE_MAX;
        return 0;
    }
    return size_mul_ok(ab, c, out);
}

/* A double that is to become an index or a count: 1 if lo <= x <= hi (NaN fails; with finite
 * lo and hi, 1 means x is finite, so that a cast (int)x or (long)x is defined). */
static inline int double_in_range(double x, double lo, double hi)
{
    return x >= lo && x <= hi;
}

#endif
