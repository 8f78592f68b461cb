/* rng.h - PCG32 (O'Neill 2014) with streams derived from (seed, a, b) by hashing, so a
 * sample's random numbers depend only on its indices, never on the thread count. */
#ifndef PTPB_CORE_RNG_H
#define PTPB_CORE_RNG_H

#include <stdint.h>

typedef struct rng {
    uint64_t state, inc;
} rng;

static inline uint64_t rng_hash64(uint64_t x)
{
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
}

static inline uint32_t rng_next_u32(rng *r)
{
    uint64_t old = r->state;
    r->state = old * 6364136223846793005ULL + r->inc;
    uint32_t xorshifted = (uint32_t)(((old >> 18u) ^ old) >> 27u);
    uint32_t rot = (uint32_t)(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((-rot) & 31));
}

/* A generator for the (a, b)-th stream of a seed, e.g. (pixel, sample) or (pass, photon). */
static inline rng rng_make(uint64_t seed, uint64_t a, uint64_t b)
{
    rng r;
    uint64_t h = rng_hash64(seed ^ rng_hash64(a + 0x9e3779b97f4a7c15ULL) ^ rng_hash64(~b));
    r.state = 0;
    r.inc = (rng_hash64(h ^ 0x5851f42d4c957f2dULL) << 1u) | 1u;
    rng_next_u32(&r);
    r.state += h;
    rng_next_u32(&r);
    return r;
}

/* Uniform double in [0, 1) with 53 random bits. */
static inline double rng_uniform(rng *r)
{
    uint64_t hi = rng_next_u32(r) >> 5, lo = rng_next_u32(r) >> 6;
    return (double)(hi * 67108864.0 + lo) * (1.0 / 9007199254740992.0);
}

#endif
