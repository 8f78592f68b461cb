/* nee.c - next-event estimation from a diffuse surface vertex (see nee.h). The order of
 * the arithmetic is the path tracer's, so its images do not change by a bit. */
#include "integrators/nee.h"

#include <math.h>

#include "core/sampling.h"
#include "scene/scene.h"

int nee_surface(const struct ptpb_scene *s, const struct nee_vertex *x, rng *r, struct nee_contrib *out)
{
    /* the light, by power, and a point on it */
    double pmf;
    int li = scene_pick_light(s, rng_uniform(r), &pmf);
    double u1 = rng_uniform(r), u2 = rng_uniform(r), u3 = rng_uniform(r);
    if (li < 0)
        return 0;
    const struct light *l = &s->lights[li];
    struct light_sample ls;
    if (!light_sample_from(l, s->shapes, x->x, u1, u2, u3, &ls))
        return 0;
    rgb f = rgb_scale(bsdf_eval(x->b, x->n, x->wo, ls.wi), fabs(v3_dot(ls.wi, x->n)));
    if (rgb_is_black(f))
        return 0;
    /* visibility, transmittance and time of flight along the shadow ray */
    rgb tr;
    double opl_seg;
    struct shadow_ray sr = {offset_origin(x->x, x->n, ls.wi), ls.wi, ls.dist, x->reg, r};
    if (!transport_shadow(s, &sr, &tr, &opl_seg))
        return 0;
    /* MIS against BSDF sampling, for area lights of tracers that also sample the BSDF */
    double w = x->mis && ls.pdf_solid > 0 ? mis_power(ls.pdf_solid * pmf, bsdf_pdf(x->b, x->n, x->wo, ls.wi)) : 1.0;
    out->v = rgb_scale(rgb_mul(rgb_mul(x->beta, f), rgb_mul(ls.li, tr)), w / pmf);
    out->opl = opl_seg;
    out->light = li;
    return 1;
}
