/* surface_photons.h - photons on diffuse surfaces and a hashed uniform grid over them, for
 * the surface radiance estimate (progressive photon mapping, Hachisuka et al. 2008; the
 * transient version of Marco et al. 2019 keeps each photon's time).
 *
 * A photon is left wherever a light path reaches a non-specular surface after at least
 * one specular or medium event (direct light is the camera side's next-event estimate):
 * position,
 * geometric normal, the direction towards where the light came from, the flux it carries,
 * its optical path length (metres) from emission, its light and the events before it.
 * Photons live in an arena reset per iteration; the grid (cells of 2R, hashed, filled by
 * a counting sort in photon order) is rebuilt per iteration into reused arrays, so
 * queries visit photons in an order independent of the thread count. */
#ifndef PTPB_PHOTONS_SURFACE_PHOTONS_H
#define PTPB_PHOTONS_SURFACE_PHOTONS_H

#include <stddef.h>
#include <stdint.h>

#include "core/spectrum.h"
#include "core/vec.h"
#include "ptpb.h"

struct photon {
    vec3 p, n;       /* position, geometric normal (front side) */
    vec3 wi;         /* unit direction towards the previous vertex */
    rgb phi;         /* flux, W (already divided by the path count) */
    double opl0;     /* optical path length from emission to p, metres */
    int light;
    int events;      /* scattering events before p */
    int specular;    /* 1 if all of them were specular (a caustic photon: final gathering) */
};

struct photon_arena {
    struct photon *photons;
    size_t n, cap;
};

void photon_arena_init(struct photon_arena *a);
void photon_arena_fini(struct photon_arena *a);
static inline void photon_arena_reset(struct photon_arena *a) { a->n = 0; }
/* A new slot (grows by 1.5x); NULL if out of memory. */
struct photon *photon_arena_push(struct photon_arena *a);
ptpb_status photon_arena_append(struct photon_arena *dst, const struct photon_arena *src);
static inline size_t photon_arena_bytes(const struct photon_arena *a) { return a->cap * sizeof(struct photon); }

struct photon_grid {
    const struct photon *photons; /* borrowed until the next build */
    size_t n;
    double radius, cell;          /* query radius R, cell size 2R */
    uint32_t *start;              /* bucket b holds index[start[b] .. start[b + 1]) */
    uint32_t *index;
    size_t n_buckets, cap_buckets, cap_index;
};

typedef void (*photon_visit_fn)(void *ctx, const struct photon *p, double dist2);

void photon_grid_init(struct photon_grid *g);
void photon_grid_fini(struct photon_grid *g);
/* PTPB_ERR_MEMORY on failure. */
ptpb_status photon_grid_build(struct photon_grid *g, const struct photon *photons, size_t n, double radius);
/* Every photon within the radius of x, with events <= max_events. Thread safe. */
void photon_grid_query(const struct photon_grid *g, vec3 x, int max_events, photon_visit_fn visit, void *ctx);
size_t photon_grid_bytes(const struct photon_grid *g);

#endif
