/* surface_photons.c - the photon arena and the hashed grid (see surface_photons.h). */
#include "photons/surface_photons.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/buffer.h"
#include "core/checked.h"
#include "core/status.h"

void photon_arena_init(struct photon_arena *a)
{
    a->photons = NULL;
    a->n = a->cap = 0;
}

void photon_arena_fini(struct photon_arena *a)
{
    free(a->photons);
    photon_arena_init(a);
}

static int grow(struct photon_arena *a, size_t need)
{
    return buffer_reserve((void **)&a->photons, &a->cap, need, sizeof *a->photons, 1024);
}

struct photon *photon_arena_push(struct photon_arena *a)
{
    if (!grow(a, a->n + 1))
        return NULL;
    return &a->photons[a->n++];
}

ptpb_status photon_arena_append(struct photon_arena *dst, const struct photon_arena *src)
{
    if (!src->n)
        return PTPB_OK;
    size_t total;
    if (!size_add_ok(dst->n, src->n, &total) || !grow(dst, total))
        return error_set(PTPB_ERR_MEMORY, "out of memory storing %zu surface photons", dst->n + src->n);
    memcpy(dst->photons + dst->n, src->photons, src->n * sizeof *src->photons);
    dst->n += src->n;
    return PTPB_OK;
}

/* ---------------------------------------------------------------- the grid */

void photon_grid_init(struct photon_grid *g) { memset(g, 0, sizeof *g); }

void photon_grid_fini(struct photon_grid *g)
{
    free(g->start);
    free(g->index);
    photon_grid_init(g);
}

size_t photon_grid_bytes(const struct photon_grid *g)
{
    return (g->cap_buckets + 1) * sizeof *g->start + g->cap_index * sizeof *g->index;
}

/* The cell of coordinate x: floor(x / cell), clamped to +-2^52 before the cast (a tiny radius
 * or a far photon gives quotients beyond int64, whose cast is undefined); neighbours
 * cell +- 1 stay in range. Photons merged into a clamped cell are still told apart by
 * their distance, so the clamp costs speed only, never correctness. */
#define CELL_MAX 4503599627370496.0 /* 2^52 */
static inline int64_t cell_of(double x, double cell)
{
    double q = floor(x / cell);
    if (!(q > -CELL_MAX))
        return q != q ? 0 : -(int64_t)CELL_MAX;
    if (!(q < CELL_MAX))
        return (int64_t)CELL_MAX;
    return (int64_t)q;
}

static inline size_t bucket_of(int64_t x, int64_t y, int64_t z, size_t n_buckets)
{
    uint64_t h = (uint64_t)x * 73856093ULL ^ (uint64_t)y * 19349663ULL ^ (uint64_t)z * 83492791ULL;
    h ^= h >> 29;
    h *= 0xbf58476d1ce4e5b9ULL;
    h ^= h >> 32;
    return (size_t)(h & (n_buckets - 1));
}

static inline size_t bucket_of_point(vec3 p, double cell, size_t n_buckets)
{
    return bucket_of(cell_of(p.x, cell), cell_of(p.y, cell), cell_of(p.z, cell), n_buckets);
}

ptpb_status photon_grid_build(struct photon_grid *g, const struct photon *photons, size_t n, double radius)
{
    g->photons = photons;
    g->n = n;
    g->radius = radius;
    g->cell = 2.0 * radius;
    size_t nb = 1024, bytes;
    if (n > UINT32_MAX || !size_mul_ok(n, sizeof *g->index, &bytes))
        return error_set(PTPB_ERR_MEMORY, "too many surface photons for the photon grid (%zu)", n);
    while (nb < 2 * n)
        nb *= 2;
    if (nb > g->cap_buckets) {
        uint32_t *s = realloc(g->start, (nb + 1) * sizeof *s);
        if (!s)
            return error_set(PTPB_ERR_MEMORY, "out of memory building the photon grid");
        g->start = s;
        g->cap_buckets = nb;
    }
    if (n > g->cap_index) {
        uint32_t *x = realloc(g->index, n * sizeof *x);
        if (!x)
            return error_set(PTPB_ERR_MEMORY, "out of memory building the photon grid");
        g->index = x;
        g->cap_index = n;
    }
    g->n_buckets = nb;
    /* counting sort by bucket, photons in order within a bucket */
    memset(g->start, 0, (nb + 1) * sizeof *g->start);
    for (size_t i = 0; i < n; i++)
        g->start[bucket_of_point(photons[i].p, g->cell, nb) + 1]++;
    for (size_t b = 0; b < nb; b++)
        g->start[b + 1] += g->start[b];
    for (size_t i = 0; i < n; i++) {
        size_t b = bucket_of_point(photons[i].p, g->cell, nb);
        g->index[g->start[b]++] = (uint32_t)i;
    }
    for (size_t b = nb; b > 0; b--)
        g->start[b] = g->start[b - 1];
    g->start[0] = 0;
    return PTPB_OK;
}

void photon_grid_query(const struct photon_grid *g, vec3 x, int max_events, photon_visit_fn visit, void *ctx)
{
    if (!g->n)
        return;
    double r2 = g->radius * g->radius;
    int64_t cx = cell_of(x.x, g->cell), cy = cell_of(x.y, g->cell), cz = cell_of(x.z, g->cell);
    for (int64_t dz = -1; dz <= 1; dz++)
        for (int64_t dy = -1; dy <= 1; dy++)
            for (int64_t dx = -1; dx <= 1; dx++) {
                int64_t ix = cx + dx, iy = cy + dy, iz = cz + dz;
                size_t b = bucket_of(ix, iy, iz, g->n_buckets);
                for (uint32_t k = g->start[b]; k < g->start[b + 1]; k++) {
                    const struct photon *p = &g->photons[g->index[k]];
                    /* a bucket may hold other cells: each photon is counted in its own */
                    if (cell_of(p->p.x, g->cell) != ix || cell_of(p->p.y, g->cell) != iy ||
                        cell_of(p->p.z, g->cell) != iz || p->events > max_events)
                        continue;
                    double d2 = v3_length2(v3_sub(p->p, x));
                    if (d2 <= r2)
                        visit(ctx, p, d2);
                }
            }
}
