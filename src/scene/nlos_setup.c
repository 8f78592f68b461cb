/* nlos_setup.c - the nlos camera's keys and its sensor points and laser spots on the
 * scene's surfaces (see nlos_setup.h, camera/nlos.h).
 *
 * Keys of a "camera" of type "nlos":
 *   scan                 string   "confocal"  "confocal" (the laser at each sensor point) or
 *                                             "single" (one laser_point for every sensor point)
 *   grid                 object   required    {center [m], u, v (directions), size [m, m],
 *                                             resolution [Sx, Sy]}: sensor points at the cell
 *                                             centres, pixel (x, y) = (u index, v index)
 *   laser_origin         [m]      required    where the laser is (its pulse's first leg)
 *   sensor_origin        [m]      required    where the sensor looks from (the last leg)
 *   laser_point          [m]      single: required  the laser spot on the wall
 *   first_and_last_legs  bool     false       times include laser_origin -> spot and
 *                                             wall point -> sensor_origin
 *   laser_power          W > 0    1           the pulse's energy (W x 1 ns-equivalent)
 *   medium               name     vacuum      the medium at the wall's front (hidden side)
 * A point is on the wall when the ray from the origin towards it first hits a surface
 * within NLOS_TOLERANCE_M of it; the wall's BSDF must be lambert. */
#include "scene/nlos_setup.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "camera/nlos.h"
#include "core/params.h"
#include "core/status.h"
#include "core/units.h"
#include "scene/scene.h"
#include "scene/transport.h"

#define TRY(expr)                                                                        \
    do {                                                                                 \
        ptpb_status st_ = (expr);                                                        \
        if (st_ != PTPB_OK)                                                              \
            return st_;                                                                  \
    } while (0)

/* [a, b], both numbers > 0 (integers when integral is set). */
static ptpb_status read_pair(struct params *p, const char *key, int integral, double out[2])
{
    const cJSON *v = params_get(p, key);
    const char *what = integral ? "[Sx, Sy] (integers >= 1)" : "[a, b] (numbers > 0, metres)";
    if (!v)
        return params_error(p, key, "missing (required: %s)", what);
    if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != 2 || !cJSON_IsNumber(v->child) ||
        !cJSON_IsNumber(v->child->next))
        return params_type_error(p, key, what, v);
    for (int i = 0; i < 2; i++) {
        out[i] = (i ? v->child->next : v->child)->valuedouble;
        if (!(out[i] > 0 && isfinite(out[i])) || (integral && (out[i] != floor(out[i]) || out[i] > 1 << 16)))
            return params_type_error(p, key, what, v);
    }
    return PTPB_OK;
}

static ptpb_status required_vec3(struct params *p, const char *key, vec3 *out)
{
    if (!params_has(p, key))
        return params_error(p, key, "missing (required for an nlos camera: [x, y, z] in metres)");
    return params_vec3(p, key, v3(0, 0, 0), out);
}

static ptpb_status parse_grid(struct params *cam, struct nlos_camera *n)
{
    const cJSON *g = params_get(cam, "grid");
    if (!g)
        return params_error(cam, "grid", "missing (required for an nlos camera: center, u, v, size, resolution)");
    if (!cJSON_IsObject(g))
        return params_type_error(cam, "grid", "an object", g);
    struct params p;
    char path[300];
    snprintf(path, sizeof path, "%s.grid", cam->path);
    params_init(&p, g, cam->file, path);
    double size[2], res[2];
    TRY(required_vec3(&p, "center", &n->center));
    TRY(required_vec3(&p, "u", &n->u));
    TRY(required_vec3(&p, "v", &n->v));
    TRY(read_pair(&p, "size", 0, size));
    TRY(read_pair(&p, "resolution", 1, res));
    if (!(v3_length2(n->u) > 0) || !(v3_length2(n->v) > 0) ||
        !(v3_length2(v3_cross(v3_normalize(n->u), v3_normalize(n->v))) > 1e-12))
        return params_error(&p, "v", "u and v must be non-zero and not parallel");
    n->u = v3_normalize(n->u);
    n->v = v3_normalize(n->v);
    for (int i = 0; i < 2; i++) {
        n->size[i] = size[i];
        n->res[i] = (int)res[i];
    }
    params_warn_unused(&p);
    return PTPB_OK;
}

static ptpb_status parse_keys(struct params *p, struct nlos_camera *n)
{
    const char *scan;
    TRY(params_string(p, "scan", "confocal", &scan));
    if (strcmp(scan, "confocal") == 0)
        n->scan = NLOS_CONFOCAL;
    else if (strcmp(scan, "single") == 0)
        n->scan = NLOS_SINGLE;
    else
        return params_error(p, "scan", "expected \"confocal\" or \"single\", got \"%s\"", scan);
    TRY(parse_grid(p, n));
    TRY(required_vec3(p, "laser_origin", &n->laser_origin));
    TRY(required_vec3(p, "sensor_origin", &n->sensor_origin));
    if (n->scan == NLOS_SINGLE)
        TRY(required_vec3(p, "laser_point", &n->laser_point));
    else if (params_has(p, "laser_point"))
        return params_error(p, "laser_point", "only for scan \"single\" (confocal: the laser is at each sensor point)");
    TRY(params_bool(p, "first_and_last_legs", 0, &n->legs));
    TRY(params_double(p, "laser_power", 1.0, &n->laser_power));
    if (!(n->laser_power > 0))
        return params_error(p, "laser_power", "must be > 0 W, got %g", n->laser_power);
    return PTPB_OK;
}

ptpb_status nlos_parse(struct params *p, int medium, struct nlos_camera **out)
{
    struct nlos_camera *n = calloc(1, sizeof *n);
    if (!n)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", p->file);
    n->medium = medium;
    ptpb_status st = parse_keys(p, n);
    if (st != PTPB_OK) {
        nlos_camera_destroy(n);
        return st;
    }
    *out = n;
    return PTPB_OK;
}

/* ---------------------------------------------------------------- on the wall */

/* The surface point that the ray from origin towards q first hits, if within the
 * tolerance of q and diffuse: *h, with h->n turned towards origin. Else an error for key. */
static ptpb_status find_on_wall(const struct ptpb_scene *s, vec3 origin, vec3 q, const char *key, const char *what,
                                struct hit *h)
{
    vec3 d = v3_sub(q, origin);
    double dist = v3_length(d);
    if (!(dist > NLOS_TOLERANCE_M))
        return error_set(PTPB_ERR_SCENE, "%s: camera.%s: %s at (%g, %g, %g) coincides with its origin", s->path, key,
                         what, q.x, q.y, q.z);
    d = v3_scale(d, 1.0 / dist);
    if (!geometry_intersect(s->geometry, origin, d, 0.0, INFINITY, h))
        return error_set(PTPB_ERR_SCENE,
                         "%s: camera.%s: %s at (%g, %g, %g) is not on a surface of the scene (the ray from (%g, %g, "
                         "%g) towards it hits nothing)",
                         s->path, key, what, q.x, q.y, q.z, origin.x, origin.y, origin.z);
    const struct shape *sh = &s->shapes[h->shape];
    if (v3_length(v3_sub(h->p, q)) > NLOS_TOLERANCE_M)
        return error_set(PTPB_ERR_SCENE,
                         "%s: camera.%s: %s at (%g, %g, %g) is not on a surface seen from (%g, %g, %g): that ray "
                         "first hits \"%s\" at (%g, %g, %g), %.4g m away (tolerance %g m)",
                         s->path, key, what, q.x, q.y, q.z, origin.x, origin.y, origin.z, sh->name, h->p.x, h->p.y,
                         h->p.z, v3_length(v3_sub(h->p, q)), NLOS_TOLERANCE_M);
    if (s->bsdfs[sh->bsdf].type != BSDF_LAMBERT)
        return error_set(PTPB_ERR_SCENE, "%s: camera.%s: %s lies on \"%s\", whose bsdf \"%s\" is not lambert (the "
                         "relay wall must be diffuse)", s->path, key, what, sh->name, s->bsdfs[sh->bsdf].name);
    if (v3_dot(h->n, d) > 0)
        h->n = v3_neg(h->n);
    return PTPB_OK;
}

/* The laser light at spot h (normal towards laser_origin). */
static void laser_light(const struct ptpb_scene *s, const struct nlos_camera *n, const struct hit *h,
                        struct light *l)
{
    double eta = region_medium_eta(s, n->medium);
    memset(l, 0, sizeof *l);
    l->type = LIGHT_LASER;
    snprintf(l->name, sizeof l->name, "laser");
    l->position = h->p;
    l->axis = h->n;
    l->intensity = rgb_scale(s->bsdfs[s->shapes[h->shape].bsdf].albedo, n->laser_power / PTPB_PI);
    l->shape = -1;
    l->medium = n->medium;
    l->profile.type = PROFILE_PULSE;
    l->profile.t0_ns = n->legs ? units_segment_ns(eta, v3_length(v3_sub(h->p, n->laser_origin))) : 0.0;
    light_total_power(l, s->shapes);
}

static ptpb_status alloc_points(struct nlos_camera *n, const char *path)
{
    size_t count = (size_t)n->res[0] * n->res[1];
    n->points = malloc(count * sizeof *n->points);
    n->normals = malloc(count * sizeof *n->normals);
    n->shapes = malloc(count * sizeof *n->shapes);
    n->dist = malloc(count * sizeof *n->dist);
    n->sensor_opl = malloc(count * sizeof *n->sensor_opl);
    if (n->scan == NLOS_CONFOCAL)
        n->spots = malloc(count * sizeof *n->spots);
    if (!n->points || !n->normals || !n->shapes || !n->dist || !n->sensor_opl ||
        (n->scan == NLOS_CONFOCAL && !n->spots))
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory (nlos camera)", path);
    return PTPB_OK;
}

ptpb_status nlos_setup(struct ptpb_scene *s)
{
    struct nlos_camera *n = s->camera.nlos;
    double eta = region_medium_eta(s, n->medium);
    if (!s->transient.enabled)
        return error_set(PTPB_ERR_SCENE, "%s: transient: missing; an nlos camera's capture is time-resolved (give "
                         "\"transient\": {\"t_min\": ..., \"t_max\": ..., \"bins\": ...})", s->path);
    TRY(alloc_points(n, s->path));
    char what[64];
    for (int j = 0; j < n->res[1]; j++)
        for (int i = 0; i < n->res[0]; i++) {
            size_t k = (size_t)j * n->res[0] + i;
            struct hit h;
            snprintf(what, sizeof what, "sensor point [%d, %d]", i, j);
            TRY(find_on_wall(s, n->sensor_origin, nlos_grid_point(n, i, j), "grid", what, &h));
            n->points[k] = h.p;
            n->normals[k] = h.n;
            n->shapes[k] = h.shape;
            n->dist[k] = h.t;
            n->sensor_opl[k] = n->legs ? eta * h.t : 0.0;
            if (n->scan == NLOS_CONFOCAL) {
                TRY(find_on_wall(s, n->laser_origin, h.p, "laser_origin", what, &h));
                laser_light(s, n, &h, &n->spots[k]);
            }
        }
    if (n->scan == NLOS_CONFOCAL) {
        s->lights[0] = n->spots[0];
        n->spot = n->points[0];
        n->spot_normal = n->normals[0];
        return PTPB_OK;
    }
    struct hit h;
    TRY(find_on_wall(s, n->laser_origin, n->laser_point, "laser_point", "the laser point", &h));
    laser_light(s, n, &h, &s->lights[0]);
    n->spot = h.p;
    n->spot_normal = h.n;
    return PTPB_OK;
}
