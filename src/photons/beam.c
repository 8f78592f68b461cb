/* beam.c - the beam arena and the cut distance of segments in unbounded media. */
#include "photons/beam.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/buffer.h"
#include "core/checked.h"
#include "core/status.h"
#include "core/units.h"
#include "media/medium.h"

void beam_arena_init(struct beam_arena *a)
{
    a->beams = NULL;
    a->n = a->cap = 0;
}

void beam_arena_fini(struct beam_arena *a)
{
    free(a->beams);
    beam_arena_init(a);
}

static int grow(struct beam_arena *a, size_t need)
{
    return buffer_reserve((void **)&a->beams, &a->cap, need, sizeof *a->beams, 1024);
}

struct beam *beam_arena_push(struct beam_arena *a)
{
    if (!grow(a, a->n + 1))
        return NULL;
    return &a->beams[a->n++];
}

ptpb_status beam_arena_append(struct beam_arena *dst, const struct beam_arena *src)
{
    if (!src->n)
        return PTPB_OK;
    size_t total;
    if (!size_add_ok(dst->n, src->n, &total) || !grow(dst, total))
        return error_set(PTPB_ERR_MEMORY, "out of memory storing %zu photon beams", dst->n + src->n);
    memcpy(dst->beams + dst->n, src->beams, src->n * sizeof *src->beams);
    dst->n += src->n;
    return PTPB_OK;
}

double beam_cut_distance(const struct medium *m, const struct medium_ray *ray, double eta, double opl_m,
                         double t_limit_ns)
{
    double t_tr = medium_reach(m, ray, BEAM_TR_CUTOFF);
    double t_time = INFINITY;
    if (isfinite(t_limit_ns))
        t_time = fmax(0.0, (units_ns_to_opl(t_limit_ns) - opl_m) / eta);
    return fmin(t_tr, t_time);
}
