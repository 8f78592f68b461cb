/* buffer.h - growable blocks kept across iterations (arenas, BVH arrays): memory grows to
 * the largest use and is then reused, never freed between iterations. */
#ifndef PTPB_CORE_BUFFER_H
#define PTPB_CORE_BUFFER_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "core/checked.h"

/* The element count a block of *cap elements grows to when it must hold need (> *cap):
 * 1.5 times its capacity, at least need and at least min_cap; 0 if the byte count
 * (elem bytes each) overflows size_t even for need alone (core/checked.h). */
static inline size_t buffer_grown_count(size_t cap, size_t need, size_t elem, size_t min_cap)
{
    size_t c, bytes;
    if (!size_add_ok(cap, cap / 2, &c))
        c = need;
    if (c < min_cap)
        c = min_cap;
    if (c < need)
        c = need;
    if (!size_mul_ok(c, elem, &bytes) && !size_mul_ok(c = need, elem, &bytes))
        return 0;
    return c;
}

/* Grow *p (an array of *cap elements of elem bytes) to hold at least need elements
 * (buffer_grown_count); a block that is big enough is kept. Returns 0, with the block
 * unchanged, if out of memory or if the byte count overflows. */
static inline int buffer_reserve(void **p, size_t *cap, size_t need, size_t elem, size_t min_cap)
{
    if (need <= *cap)
        return 1;
    size_t c = buffer_grown_count(*cap, need, elem, min_cap);
    void *q = c ? realloc(*p, c * elem) : NULL;
    if (!q)
        return 0;
    *p = q;
    *cap = c;
    return 1;
}

/* A block of n elements of elem bytes aligned to `align` bytes (a power of two: e.g. a
 * cache line, 64), its size rounded up to a multiple of align, zeroed if `zero`; NULL if
 * out of memory or if the size overflows. Freed with free(). */
static inline void *buffer_alloc_aligned(size_t n, size_t elem, size_t align, int zero)
{
    if (elem && n > (SIZE_MAX - (align - 1)) / elem)
        return NULL;
    size_t bytes = (n * elem + align - 1) / align * align;
    void *q = aligned_alloc(align, bytes ? bytes : align);
    if (q && zero)
        memset(q, 0, bytes);
    return q;
}

/* Like buffer_reserve (min_cap 0) for a block aligned to `align` bytes (a power of two
 * that divides elem, e.g. a cache line), for arrays that are rewritten whole after each
 * reserve: a block that grows is a new one and its contents are NOT kept. */
static inline int buffer_reserve_aligned(void **p, size_t *cap, size_t need, size_t elem, size_t align)
{
    if (need <= *cap)
        return 1;
    size_t c = buffer_grown_count(*cap, need, elem, 0);
    void *q = c ? buffer_alloc_aligned(c, elem, align, 0) : NULL;
    if (!q)
        return 0;
    free(*p);
    *p = q;
    *cap = c;
    return 1;
}

#endif
