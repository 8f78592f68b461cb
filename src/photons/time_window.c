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

int time_window_part(const struct time_window *w, int light, double opl0, double eta, double length, double *s0,
                     double *s1)
{
    int l = light < w->n_lights ? light : w->n_lights - 1;
    if (l < 0) { /* no lights, or a beam of none: all of it */
        *s0 = 0.0;
        *s1 = length;
        return 1;
    }
    /* opl along the beam: opl0 + eta s */
    double lo = (w->opl_lo[l] - opl0) / eta, hi = (w->opl_hi[l] - opl0) / eta;
    *s0 = fmax(0.0, lo);
    *s1 = fmin(length, hi);
    return *s1 >= *s0;
}

int time_window_span(void *user, const struct beam *b, double *a, double *e)
{
    const struct time_window *w = user;
    double s0, s1;
    if (!time_window_part(w, b->light, b->opl0, b->eta, b->length, &s0, &s1))
        return 0;
    *a = w->whole_beams ? 0.0 : s0;
    *e = w->whole_beams ? b->length : s1;
    return 1;
}
