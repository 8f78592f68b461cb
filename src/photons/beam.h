/* beam.h - photon beams (Jarosz et al. 2011; transient: Marco et al. 2019, Sec. 4,
 * Eq. 11-13) and the per-iteration arena that holds them.
 *
 * A beam is one medium segment of a light subpath: origin, unit direction of travel,
 * length, the flux entering the segment, and the optical path length (metres, sum of
 * eta * length plus scattering delays converted to metres) from emission to its origin.
 * The emission time profile is not folded in: the beam keeps its light's index and the
 * film applies the profile at deposit time.
 *
 * The arena is one contiguous block of beams that lives across iterations: reset sets the
 * count to zero, and the block only grows when an iteration needs more beams than any
 * before, so memory stays bounded for a fixed number of light paths per iteration. */
#ifndef PTPB_PHOTONS_BEAM_H
#define PTPB_PHOTONS_BEAM_H

#include <stddef.h>

#include "core/spectrum.h"
#include "core/vec.h"
#include "ptpb.h"

struct medium;

/* Field order: what the kernels read at every hit first (d .. events), then o and length
 * (the exact tests and chords): with the BVH's copy (photons/beam_bvh.h) the hot fields
 * share two cache lines. */
struct beam {
    vec3 d;          /* unit direction of travel */
    rgb phi;         /* flux entering the segment, W (already divided by the path count);
                        short beams: the path's thr (media/spectral.h), long beams and
                        points: its weight beta */
    rgb dpdf;        /* short beams: the path's per-channel free-flight pdf product at o
                        (spectral MIS over the whole light path); else 1 */
    double opl0;     /* optical path length from emission to o, metres (delays included) */
    double eta;      /* index of refraction of the segment's region (time of flight) */
    int medium;      /* index into the scene media */
    int light;       /* index of the emitting light (its profile is applied at the film) */
    int events;      /* scattering events (surface or medium) before o; 0 = from the light */
    vec3 o;          /* origin */
    double length;   /* metres: to the sampled scattering vertex (short) or surface (long) */
};

struct beam_arena {
    struct beam *beams;
    size_t n, cap;
};

void beam_arena_init(struct beam_arena *a);
void beam_arena_fini(struct beam_arena *a);
/* Forget the beams, keep the block. */
static inline void beam_arena_reset(struct beam_arena *a) { a->n = 0; }
/* A new beam slot at the end (grows the block by 1.5x when full); NULL if out of memory
 * (the arena is unchanged). Not thread safe. */
struct beam *beam_arena_push(struct beam_arena *a);
/* Append all of src to dst. PTPB_ERR_MEMORY (with the message set) if it cannot grow. */
ptpb_status beam_arena_append(struct beam_arena *dst, const struct beam_arena *src);
/* Bytes held by the block (capacity, not count). */
static inline size_t beam_arena_bytes(const struct beam_arena *a) { return a->cap * sizeof(struct beam); }

/* What a beam's phi is divided by at distance s_b along it, where the transmittance is
 * tr: 1 for long beams (phi tr is the flux there); for short beams avg(dpdf tr), the
 * probability that the light path's hero-channel flight passed s_b, in spectral-MIS
 * form (grey media: tr). */
static inline double beam_reach(const struct beam *b, rgb tr, int long_beams)
{
    return long_beams ? 1.0 : rgb_avg(rgb_mul(b->dpdf, tr));
}

/* Transmittance below which a beam or camera segment is cut in an unbounded medium. */
#define BEAM_TR_CUTOFF 1e-4

/* Distance along the segment ray (its origin and direction; tmax unused) that starts at
 * optical path length opl_m (metres) in medium m (region index eta) beyond which nothing
 * it carries can be seen: every scattering channel's transmittance falls below
 * BEAM_TR_CUTOFF (homogeneous) or the ray leaves the density grid (grid), or the time
 * passes t_limit_ns (INFINITY: no time limit). Used where a segment meets no surface. */
struct medium_ray;
double beam_cut_distance(const struct medium *m, const struct medium_ray *ray, double eta, double opl_m,
                         double t_limit_ns);

#endif
