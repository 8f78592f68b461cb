/* geometry.c - the bridge to Embree 3 (the only file that includes embree3): one device,
 * one scene, one Embree geometry per shape (geomID = position in refs, mapped to the
 * shape index), and closest-hit queries answered in double precision.
 *
 * Triangles: an Embree triangle mesh per shape (vertices and indices copied into
 * Embree-owned, padded buffers). Embree finds the closest triangle in float; the hit is
 * then refined in double from the world-space float vertices: normal
 * normalize(cross(v1 - v0, v2 - v0)), t from the triangle's plane.
 * Spheres: an Embree user geometry per sphere whose callback solves the ray-sphere
 * quadratic entirely in double with the double ray carried in an extended intersect
 * context (struct ray_ctx); Embree only sees the rounded t for ordering.
 *
 * Ray interval: Embree gets [tnear, tfar] rounded outwards to float; the refined double t
 * must satisfy tmin < t < tmax. A triangle hit whose refined t <= tmin (a surface at the
 * origin that float arithmetic put just ahead of it) is skipped by tracing again from just
 * past it, at most MAX_RETRACE times. A negative tmin is taken as 0.
 * Every ray handed to Embree is valid (ray_ok): origin and direction finite and within
 * LIMIT_COORD_M, tnear <= tfar, neither NaN; any other query is a miss.
 *
 * Scene flags: RTC_SCENE_FLAG_ROBUST (watertight traversal and intersection) and high
 * build quality. Embree errors are reported through error_set (the device's error
 * function) and turn the failing call into PTPB_ERR_INTERNAL (PTPB_ERR_MEMORY when out of
 * memory). Queries are thread safe: all per-ray state lives on the caller's stack, and
 * nothing is allocated per query.
 */
#include "geometry/geometry.h"

#include <embree3/rtcore.h>
#include <float.h>
#include <stdlib.h>
#include <string.h>

#include "core/limits.h"
#include "core/status.h"

#define MAX_RETRACE 8

struct geom_ref {
    const struct shape *s;
    int shape; /* index into the shapes array */
    int sphere;
};

struct geometry {
    RTCDevice device;
    RTCScene scene;
    struct geom_ref *refs; /* indexed by Embree geomID */
    int n_refs;
    bbox bounds;
};

/* The Embree context first, so the sphere callback can cast back to the whole ray. */
struct ray_ctx {
    struct RTCIntersectContext rtc;
    vec3 o, d;
    double tmin, tmax;
    double t_sphere; /* double t of the last sphere hit Embree accepted */
};

/* Float rounding towards -infinity / +infinity, so Embree's interval contains [x, y]. */
static float float_below(double x)
{
    if (x >= FLT_MAX)
        return FLT_MAX;
    float f = (float)x;
    return (double)f > x ? nextafterf(f, -INFINITY) : f;
}

static float float_above(double x)
{
    if (x >= FLT_MAX)
        return INFINITY;
    float f = (float)x;
    return (double)f < x ? nextafterf(f, INFINITY) : f;
}

static const char *error_name(enum RTCError code)
{
    switch (code) {
    case RTC_ERROR_NONE:
        return "no error";
    case RTC_ERROR_UNKNOWN:
        return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
        return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
        return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
        return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
        return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
        return "cancelled";
    }
    return "unknown error";
}

static void on_embree_error(void *user, enum RTCError code, const char *str)
{
    (void)user;
    error_set(code == RTC_ERROR_OUT_OF_MEMORY ? PTPB_ERR_MEMORY : PTPB_ERR_INTERNAL, "embree: %s (%s)",
              str ? str : "", error_name(code));
}

/* PTPB_OK if the device has no pending error, else the error's status (the message was
 * set by on_embree_error, or here if Embree gave none). */
static ptpb_status device_status(RTCDevice device, const char *what)
{
    enum RTCError code = rtcGetDeviceError(device);
    if (code == RTC_ERROR_NONE)
        return PTPB_OK;
    return error_set(code == RTC_ERROR_OUT_OF_MEMORY ? PTPB_ERR_MEMORY : PTPB_ERR_INTERNAL,
                     "embree: %s failed (%s)", what, error_name(code));
}

/* Nearest root of |o + t d - c| = r with tmin < t < tmax (d unit), INFINITY if none.
 * The perpendicular form of the discriminant and the q / (c / q) pair of roots avoid
 * cancellation (Haines et al., Ray Tracing Gems, ch. 7). */
static double sphere_root(vec3 c, double r, vec3 o, vec3 d, double tmin, double tmax)
{
    vec3 oc = v3_sub(o, c);
    double b = v3_dot(oc, d);
    double h2 = r * r - v3_length2(v3_madd(oc, d, -b));
    if (h2 < 0)
        return INFINITY;
    double q = -b - copysign(sqrt(h2), b);
    double t0 = q, t1 = q != 0 ? (v3_length2(oc) - r * r) / q : 0;
    double lo = fmin(t0, t1), hi = fmax(t0, t1);
    if (lo > tmin && lo < tmax)
        return lo;
    if (hi > tmin && hi < tmax)
        return hi;
    return INFINITY;
}

static void sphere_bounds(const struct RTCBoundsFunctionArguments *a)
{
    const struct shape *s = a->geometryUserPtr;
    struct RTCBounds *b = a->bounds_o;
    b->lower_x = float_below(s->center.x - s->radius);
    b->lower_y = float_below(s->center.y - s->radius);
    b->lower_z = float_below(s->center.z - s->radius);
    b->upper_x = float_above(s->center.x + s->radius);
    b->upper_y = float_above(s->center.y + s->radius);
    b->upper_z = float_above(s->center.z + s->radius);
}

/* rtcIntersect1 calls user geometry with N == 1, so the packet is one RTCRayHit. */
static void sphere_intersect(const struct RTCIntersectFunctionNArguments *a)
{
    if (a->N != 1 || !a->valid[0])
        return;
    struct ray_ctx *c = (struct ray_ctx *)a->context;
    const struct shape *s = a->geometryUserPtr;
    struct RTCRayHit *rh = (struct RTCRayHit *)a->rayhit;
    double tfar = fmin(c->tmax, (double)rh->ray.tfar);
    double t = sphere_root(s->center, s->radius, c->o, c->d, c->tmin, tfar);
    if (!(t < tfar))
        return;
    vec3 n = v3_sub(v3_madd(c->o, c->d, t), s->center);
    rh->ray.tfar = (float)t;
    rh->hit.Ng_x = (float)n.x;
    rh->hit.Ng_y = (float)n.y;
    rh->hit.Ng_z = (float)n.z;
    rh->hit.u = rh->hit.v = 0;
    rh->hit.primID = a->primID;
    rh->hit.geomID = a->geomID;
    rh->hit.instID[0] = a->context->instID[0];
    c->t_sphere = t;
}

static ptpb_status attach(struct geometry *g, RTCGeometry geom, const struct shape *s, int index)
{
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(g->scene, geom, (unsigned)g->n_refs);
    rtcReleaseGeometry(geom);
    ptpb_status st = device_status(g->device, s->name);
    if (st)
        return st;
    g->refs[g->n_refs].s = s;
    g->refs[g->n_refs].shape = index;
    g->refs[g->n_refs].sphere = s->type == SHAPE_SPHERE;
    g->n_refs++;
    return PTPB_OK;
}

static ptpb_status add_sphere(struct geometry *g, const struct shape *s, int index)
{
    RTCGeometry geom = rtcNewGeometry(g->device, RTC_GEOMETRY_TYPE_USER);
    if (!geom)
        return device_status(g->device, s->name);
    rtcSetGeometryUserPrimitiveCount(geom, 1);
    rtcSetGeometryUserData(geom, (void *)s);
    rtcSetGeometryBoundsFunction(geom, sphere_bounds, NULL);
    rtcSetGeometryIntersectFunction(geom, sphere_intersect);
    g->bounds = bbox_grow(g->bounds, v3_madd(s->center, v3(1, 1, 1), -s->radius));
    g->bounds = bbox_grow(g->bounds, v3_madd(s->center, v3(1, 1, 1), s->radius));
    return attach(g, geom, s, index);
}

static ptpb_status check_triangles(const struct shape *s)
{
    if (!s->verts || !s->tris || s->n_verts <= 0)
        return error_set(PTPB_ERR_INTERNAL, "%s: triangles without vertices", s->name);
    for (long i = 0; i < 3L * s->n_tris; i++)
        if (s->tris[i] >= (uint32_t)s->n_verts)
            return error_set(PTPB_ERR_INTERNAL, "%s: vertex index out of range", s->name);
    return PTPB_OK;
}

static ptpb_status add_triangles(struct geometry *g, const struct shape *s, int index)
{
    ptpb_status st = check_triangles(s);
    if (st)
        return st;
    RTCGeometry geom = rtcNewGeometry(g->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    if (!geom)
        return device_status(g->device, s->name);
    float *v = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                       (size_t)s->n_verts);
    uint32_t *ix = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                           3 * sizeof(uint32_t), (size_t)s->n_tris);
    if (!v || !ix) {
        rtcReleaseGeometry(geom);
        return device_status(g->device, s->name);
    }
    memcpy(v, s->verts, 3 * sizeof(float) * (size_t)s->n_verts);
    memcpy(ix, s->tris, 3 * sizeof(uint32_t) * (size_t)s->n_tris);
    rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
    for (int i = 0; i < s->n_verts; i++)
        g->bounds = bbox_grow(g->bounds, v3(v[3 * i], v[3 * i + 1], v[3 * i + 2]));
    return attach(g, geom, s, index);
}

static ptpb_status add_shape(struct geometry *g, const struct shape *s, int index)
{
    switch (s->type) {
    case SHAPE_SPHERE:
        return add_sphere(g, s, index);
    case SHAPE_QUAD:
    case SHAPE_CUBE:
    case SHAPE_MESH:
        break;
    }
    if (s->n_tris <= 0)
        return error_set(PTPB_ERR_INTERNAL, "%s: shape has no triangles (not built)", s->name);
    return add_triangles(g, s, index);
}

static ptpb_status build(struct geometry *g, const struct shape *shapes, int n_shapes)
{
    g->device = rtcNewDevice(NULL);
    if (!g->device)
        return device_status(NULL, "rtcNewDevice");
    rtcSetDeviceErrorFunction(g->device, on_embree_error, NULL);
    g->scene = rtcNewScene(g->device);
    if (!g->scene)
        return device_status(g->device, "rtcNewScene");
    rtcSetSceneFlags(g->scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(g->scene, RTC_BUILD_QUALITY_HIGH);
    g->refs = calloc((size_t)(n_shapes > 0 ? n_shapes : 1), sizeof *g->refs);
    if (!g->refs)
        return error_set(PTPB_ERR_MEMORY, "geometry: out of memory");
    for (int i = 0; i < n_shapes; i++) {
        ptpb_status st = add_shape(g, &shapes[i], i);
        if (st)
            return st;
    }
    rtcCommitScene(g->scene);
    return device_status(g->device, "building the scene");
}

ptpb_status geometry_create(const struct shape *shapes, int n_shapes, struct geometry **out)
{
    *out = NULL;
    struct geometry *g = calloc(1, sizeof *g);
    if (!g)
        return error_set(PTPB_ERR_MEMORY, "geometry: out of memory");
    g->bounds = bbox_empty();
    ptpb_status st = build(g, shapes, n_shapes);
    if (st) {
        geometry_destroy(g);
        return st;
    }
    *out = g;
    return PTPB_OK;
}

void geometry_destroy(struct geometry *g)
{
    if (!g)
        return;
    if (g->scene)
        rtcReleaseScene(g->scene);
    if (g->device)
        rtcReleaseDevice(g->device);
    free(g->refs);
    free(g);
}

bbox geometry_bounds(const struct geometry *g) { return g ? g->bounds : bbox_empty(); }

static void init_rayhit(struct RTCRayHit *rh, vec3 o, vec3 d, float tnear, float tfar)
{
    rh->ray.org_x = (float)o.x;
    rh->ray.org_y = (float)o.y;
    rh->ray.org_z = (float)o.z;
    rh->ray.tnear = tnear;
    rh->ray.dir_x = (float)d.x;
    rh->ray.dir_y = (float)d.y;
    rh->ray.dir_z = (float)d.z;
    rh->ray.time = 0;
    rh->ray.tfar = tfar;
    rh->ray.mask = 0xffffffffu;
    rh->ray.id = 0;
    rh->ray.flags = 0;
    rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh->hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

/* Double t from the plane of triangle prim and its unit normal; Embree's t if the ray is
 * parallel to the plane in double. */
static double refine_triangle(const struct shape *s, unsigned prim, const struct ray_ctx *c, float t_rtc,
                              vec3 *n)
{
    const uint32_t *ix = s->tris + 3 * (size_t)prim;
    const float *a = s->verts + 3 * (size_t)ix[0];
    const float *b = s->verts + 3 * (size_t)ix[1];
    const float *e = s->verts + 3 * (size_t)ix[2];
    vec3 p0 = v3(a[0], a[1], a[2]);
    vec3 ng = v3_cross(v3(b[0] - p0.x, b[1] - p0.y, b[2] - p0.z), v3(e[0] - p0.x, e[1] - p0.y, e[2] - p0.z));
    *n = v3_normalize(ng);
    double t = v3_dot(v3_sub(p0, c->o), *n) / v3_dot(c->d, *n);
    return isfinite(t) ? t : (double)t_rtc;
}

/* Embree's ray.valid(): finite origin and direction below 1.8e18 in float, tnear and tfar
 * not NaN. A ray outside LIMIT_COORD_M (a free flight of 1e20 m in a thin medium) misses
 * everything instead of aborting inside Embree. */
static int ray_ok(vec3 o, vec3 d)
{
    return fabs(o.x) <= LIMIT_COORD_M && fabs(o.y) <= LIMIT_COORD_M && fabs(o.z) <= LIMIT_COORD_M &&
           fabs(d.x) <= LIMIT_COORD_M && fabs(d.y) <= LIMIT_COORD_M && fabs(d.z) <= LIMIT_COORD_M &&
           (d.x != 0 || d.y != 0 || d.z != 0);
}

int geometry_intersect(const struct geometry *g, vec3 o, vec3 d, double tmin, double tmax, struct hit *h)
{
    if (!g || g->n_refs == 0 || !(tmax > tmin) || !ray_ok(o, d))
        return 0;
    tmin = fmax(tmin, 0.0); /* Embree rays start at the origin */
    struct ray_ctx c;
    rtcInitIntersectContext(&c.rtc);
    c.o = o, c.d = d, c.tmin = tmin, c.tmax = tmax, c.t_sphere = INFINITY;
    float tnear = float_below(tmin), tfar = float_above(tmax);
    for (int pass = 0; pass < MAX_RETRACE && tnear <= tfar; pass++) {
        struct RTCRayHit rh;
        init_rayhit(&rh, o, d, tnear, tfar);
        rtcIntersect1(g->scene, &c.rtc, &rh);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
            return 0;
        const struct geom_ref *r = &g->refs[rh.hit.geomID];
        vec3 n;
        double t = r->sphere ? c.t_sphere : refine_triangle(r->s, rh.hit.primID, &c, rh.ray.tfar, &n);
        if (t >= tmax)
            return 0;
        if (t <= tmin) {
            tnear = nextafterf(rh.ray.tfar, INFINITY);
            continue;
        }
        h->t = t;
        h->p = v3_madd(o, d, t);
        h->n = r->sphere ? v3_normalize(v3_sub(h->p, r->s->center)) : n;
        h->shape = r->shape;
        h->prim = r->sphere ? 0 : (int)rh.hit.primID;
        return 1;
    }
    return 0;
}
