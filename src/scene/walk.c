/* walk.c - the one random walk (walk.h): its start, and walk_run, the template of
 * walk_impl.h instantiated with calls through wk->cb (for callbacks known only at run
 * time; the methods instantiate it with their own, called directly). */
#include "scene/walk.h"

#include <stddef.h>

void walk_path_start(struct walk_path *p)
{
    p->events = 0;
    p->segments = 0;
    p->last_delta = 1;
    p->last_pdf = 0.0;
    p->last_vertex = p->o;
}

#define WALK_RUN walk_run_callbacks
#define WALK_ON_PROCEED(wk, p) (!(wk)->cb->proceed || (wk)->cb->proceed((wk)->ctx, (p)))
#define WALK_ON_SEGMENT(wk, p, g) (wk)->cb->medium_segment((wk)->ctx, (p), (g))
#define WALK_ON_FLIGHT(wk, p, g, ms)                                                                  \
    do {                                                                                           \
        if ((wk)->cb->flight)                                                                      \
            (wk)->cb->flight((wk)->ctx, (p), (g), (ms));                                           \
    } while (0)
#define WALK_ON_VERTEX(wk, p, g, v)                                                                   \
    do {                                                                                           \
        if ((wk)->cb->medium_vertex)                                                               \
            (wk)->cb->medium_vertex((wk)->ctx, (p), (g), (v));                                     \
    } while (0)
#define WALK_ON_SURFACE(wk, p, sv) (wk)->cb->surface_vertex((wk)->ctx, (p), (sv))
#include "scene/walk_impl.h"

void walk_run(const struct walk *wk, struct walk_path *p, const struct hit *start)
{
    walk_run_callbacks(wk, p, start);
}
