/* time_window.c - the time cuts of the photon methods (see time_window.h). */
#include "photons/time_window.h"

#include <math.h>

#include "core/units.h"
#include "lights/light.h"
#include "media/medium.h"
#include "photons/beam.h"
#include "scene/scene.h"

void time_window_init(struct time_window *w, const struct ptpb_scene *s, int windowed, double t_min_ns,
                      double t_max_ns, int unwarp, double T_ns, int whole_beams)
{
    w->t_min_ns = windowed ? t_min_ns : -INFINITY;
    w->t_max_ns = windowed ? t_max_ns : INFINITY;
    w->whole_beams = whole_beams;
    w->lower = windowed && unwarp;
    for (int i = 0; i < s->n_media; i++)
        if (s->media[i].delay.type != DELAY_NONE)
            w->lower = 0;
    w->n_lights = s->n_lights < TIME_WINDOW_LIGHTS ? s->n_lights : TIME_WINDOW_LIGHTS;
    double first = INFINITY, last = -INFINITY;
    for (int i = 0; i < s->n_lights; i++) {
        first = fmin(first, profile_first_ns(&s->lights[i].profile));
        last = fmax(last, profile_last_ns(&s->lights[i].profile));
    }
    for (int i = 0; i < w->n_lights; i++) {
        w->first_ns[i] = profile_first_ns(&s->lights[i].profile);
        w->last_ns[i] = profile_last_ns(&s->lights[i].profile);
    }
    /* lights beyond the table share the widest limits */
    if (s->n_lights > TIME_WINDOW_LIGHTS) {
        w->first_ns[TIME_WINDOW_LIGHTS - 1] = first;
        w->last_ns[TIME_WINDOW_LIGHTS - 1] = last;
    }
    time_window_set_bandwidth(w, T_ns);
}

void time_window_set_bandwidth(struct time_window *w, double T_ns)
{
    w->T_ns = T_ns > 0 ? T_ns : 0.0;
    w->camera_opl_hi = -INFINITY;
    for (int i = 0; i < w->n_lights; i++) {
        w->opl_hi[i] = units_ns_to_opl(w->t_max_ns + w->T_ns - w->first_ns[i]);
        w->opl_lo[i] = w->lower ? units_ns_to_opl(w->t_min_ns - w->T_ns - w->last_ns[i]) : -INFINITY;
        if (isnan(w->opl_lo[i]))
            w->opl_lo[i] = -INFINITY;
        w->camera_opl_hi = fmax(w->camera_opl_hi, w->opl_hi[i]);
    }
    if (!w->n_lights)
        w->camera_opl_hi = INFINITY;
}

int time_window_span(void *user, const struct beam *b, double *a, double *e)
{
    const struct time_window *w = user;
    int l = b->light < w->n_lights ? b->light : w->n_lights - 1;
    if (l < 0)
        return 1;
    /* opl along the beam: opl0 + eta s, s in [0, length] */
    double lo = (w->opl_lo[l] - b->opl0) / b->eta, hi = (w->opl_hi[l] - b->opl0) / b->eta;
    double s0 = fmax(0.0, lo), s1 = fmin(b->length, hi);
    if (!(s1 >= s0))
        return 0;
    if (w->whole_beams) {
        *a = 0.0;
        *e = b->length;
    } else {
        *a = s0;
        *e = s1;
    }
    return 1;
}
