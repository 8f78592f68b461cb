/* buffer.h - growable blocks kept across iterations (arenas, BVH arrays): memory grows to
 * the largest use and is then reused, never freed between iterations. */
#ifndef PTPB_CORE_BUFFER_H
#define PTPB_CORE_BUFFER_H

#include <stdlib.h>

/* Grow *p (an array of *cap elements of elem bytes) to hold at least need elements: to
 * 1.5 times its capacity, at least need and at least min_cap; a block that is big enough
 * is kept. Returns 0, with the block unchanged, if out of memory. */
static inline int buffer_reserve(void **p, size_t *cap, size_t need, size_t elem, size_t min_cap)
{
    if (need <= *cap)
        return 1;
    size_t c = *cap + *cap / 2;
    if (c < min_cap)
        c = min_cap;
    if (c < need)
        c = need;
    void *q = realloc(*p, c * elem);
    if (!q)
        return 0;
    *p = q;
    *cap = c;
    return 1;
}

#endif
