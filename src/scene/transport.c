/* transport.c - regions, surface crossings and shadow rays (see transport.h). */
#include "scene/transport.h"

#include <math.h>

#include "scene/scene.h"

double region_medium_eta(const struct ptpb_scene *s, int medium)
{
    return medium >= 0 ? s->media[medium].ior : 1.0;
}

void region_cross(const struct ptpb_scene *s, const struct shape *sh, int entering, struct region *r)
{
    if (sh->has_media)
        r->medium = entering ? sh->int_medium : sh->ext_medium;
    const struct bsdf *b = &s->bsdfs[sh->bsdf];
    if (b->type == BSDF_DIELECTRIC)
        r->eta = entering ? b->ior : region_medium_eta(s, r->medium);
    else if (sh->has_media)
        r->eta = region_medium_eta(s, r->medium);
}

static double offset_scale(vec3 p) { return 1e-5 * (1.0 + fmax(fabs(p.x), fmax(fabs(p.y), fabs(p.z)))); }

vec3 offset_origin(vec3 p, vec3 n, vec3 dir)
{
    double e = offset_scale(p);
    return v3_madd(p, n, v3_dot(dir, n) >= 0 ? e : -e);
}

int transport_shadow(const struct ptpb_scene *s, const struct shadow_ray *sr, rgb *tr, double *opl)
{
    vec3 x = sr->x, wi = sr->wi;
    double dist = sr->dist;
    struct region r = sr->reg;
    rgb t = rgb_gray(1.0);
    double path = 0.0, traveled = 0.0, end = dist - 4.0 * offset_scale(v3_madd(x, wi, dist));
    vec3 o = x;
    struct hit h;
    for (int guard = 0; guard < 256 && traveled < end; guard++) {
        int hit = geometry_intersect(s->geometry, o, wi, 0.0, end - traveled, &h);
        double seg = hit ? h.t : end - traveled;
        if (r.medium >= 0) {
            struct medium_ray mr = {o, wi, seg};
            t = rgb_mul(t, medium_tr(&s->media[r.medium], &mr, sr->r));
        }
        path += r.eta * seg;
        traveled += seg;
        if (!hit)
            break;
        const struct shape *sh = &s->shapes[h.shape];
        if (s->bsdfs[sh->bsdf].type != BSDF_NULL)
            return 0;
        region_cross(s, sh, v3_dot(wi, h.n) < 0, &r);
        vec3 next = offset_origin(h.p, h.n, wi);
        double step = v3_dot(v3_sub(next, h.p), wi);
        path += r.eta * step;
        traveled += step;
        o = next;
    }
    /* the last few micrometres before the light, at the last region's eta */
    path += r.eta * fmax(0.0, dist - traveled);
    *tr = t;
    *opl = path;
    return !rgb_is_black(t);
}

double russian_roulette(int events, int rr_depth, rgb beta, rng *r)
{
    if (events < rr_depth)
        return 1.0;
    double q = fmin(0.95, rgb_max(beta));
    return rng_uniform(r) < q ? 1.0 / q : 0.0;
}
