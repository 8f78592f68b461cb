/* buffer.h - growable blocks kept across iterations (arenas, BVH arrays): memory grows to
 * the largest use and is then reused, never freed between iterations. */
#ifndef PTPB_CORE_BUFFER_H
#define PTPB_CORE_BUFFER_H

#include <stdlib.h>

#include "core/checked.h"

/* Grow *p (an array of *cap elements of elem bytes) to hold at least need elements: to
 * 1.5 times its capacity, at least need and at least min_cap; a block that is big enough
 * is kept. Returns 0, with the block unchanged, if out of memory or if the byte count
 * overflows size_t (core/checked.h). */
static inline int buffer_reserve(void **p, size_t *cap, size_t need, size_t elem, size_t min_cap)
{
    if (need <= *cap)
        return 1;
    size_t c, bytes;
    if (!size_add_ok(*cap, *cap / 2, &c))
        c = need;
    if (c < min_cap)
        c = min_cap;
    if (c < need)
        c = need;
    if (!size_mul_ok(c, elem, &bytes) && !size_mul_ok(c = need, elem, &bytes))
        return 0; /* the size overflows: as out of memory */
    void *q = realloc(*p, bytes);
    if (!q)
        return 0;
    *p = q;
    *cap = c;
    return 1;
}

/* Like buffer_reserve for a block aligned to `align` bytes (a power of two that divides
 * elem, e.g. a cache line), for arrays that are rewritten whole after each reserve: a
 * block that grows is a new one and its contents are NOT kept. */
static inline int buffer_reserve_aligned(void **p, size_t *cap, size_t need, size_t elem, size_t align)
{
    if (need <= *cap)
        return 1;
    size_t c, bytes;
    if (!size_add_ok(need, need / 2, &c))
        c = need;
    if (!size_mul_ok(c, elem, &bytes) && !size_mul_ok(c = need, elem, &bytes))
        return 0;
    void *q = aligned_alloc(align, bytes); /* bytes is a multiple of align: elem is */
    if (!q)
        return 0;
    free(*p);
    *p = q;
    *cap = c;
    return 1;
}

#endif
