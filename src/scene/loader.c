/* loader.c - reads a scene file (JSON, a compatible subset of Tungsten's format plus the
 * "transient" block; docs/scene-format.md is the reference) into a struct ptpb_scene.
 *
 * Steps: read the file, parse it (syntax errors give line:column), apply the --set
 * overrides to the tree, then interpret the tree object by object through params.c, so
 * every error of meaning names the file, the JSON path and the offending value, and every
 * key nobody read is reported as a warning. Order: media, bsdfs, primitives (they refer
 * to media and bsdfs by name), camera, integrator, renderer, transient; scene_finalize
 * then builds the light CDF, the Embree geometry and the bounds.
 *
 * Transforms follow Tungsten (src/core/io/JsonUtils.cpp): a basis from look_at / up /
 * x_axis / y_axis / z_axis, orthonormalised in Tungsten's order; then "scale" on the basis
 * vectors; then "rotation" (degrees) with Tungsten's Mat4f::rotYXZ, which equals
 * Ry(-y) Rx(x) Rz(z) for standard right-handed axis rotations; then "position".
 * Invariant: on any error the partial scene is destroyed and *out stays NULL. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/limits.h"
#include "core/params.h"
#include "core/status.h"
#include "camera/nlos.h"
#include "media/grid.h"
#include "media/vdb.h"
#include "scene/nlos_setup.h"
#include "scene/loader.h"
#include "scene/scene.h"
#include "scene/scene_path.h"

#define TRY(expr)                                                                        \
    do {                                                                                 \
        ptpb_status st_ = (expr);                                                        \
        if (st_ != PTPB_OK)                                                              \
            return st_;                                                                  \
    } while (0)

struct loader {
    struct ptpb_scene *s;
    const struct scene_methods *methods; /* the rendering methods a scene may name */
    const char *file;  /* the scene path, for messages */
    int bsdf_cap;      /* capacity of s->bsdfs */
    int default_bsdf;  /* index of the default lambert, -1 until a primitive needs it */
    int allow_outside; /* files may lie outside the scene's directory (scene_path.h) */
};

static const char *const medium_types[] = {"homogeneous", "grid", NULL};
static const char *const phase_types[] = {"isotropic", "henyey_greenstein", NULL};
static const char *const delay_types[] = {"none", "exponential", NULL};
static const char *const bsdf_types[] = {"lambert", "mirror", "dielectric", "null", "forward", NULL};
static const char *const prim_types[] = {"quad", "sphere", "cube", "mesh", "point", "spot", NULL};
static const char *const profile_types[] = {"pulse", "continuous", "gaussian", NULL};

/* ---------------------------------------------------------------- small helpers */

static void copy_name(char *dst, size_t size, const char *src)
{
    size_t i = 0;
    for (; src && src[i] && i + 1 < size; i++)
        dst[i] = src[i];
    dst[i] = 0;
}

static int find_name(const char *const *names, const char *name)
{
    for (int i = 0; names[i]; i++)
        if (strcmp(names[i], name) == 0)
            return i;
    return -1;
}

static const char *join_names(const char *const *names, char *buf, size_t size)
{
    size_t len = 0;
    buf[0] = 0;
    for (int i = 0; names[i] && len + 1 < size; i++)
        len += (size_t)snprintf(buf + len, size - len, "%s%s", i ? ", " : "", names[i]);
    return buf;
}

static void accept_keys(struct params *p, const char *const *keys)
{
    for (int i = 0; keys && keys[i]; i++)
        params_get(p, keys[i]);
}

/* Child params for member key of p (an object), or for element [index] when key is NULL. */
static void child_params(struct params *c, const struct params *p, const char *key, int index,
                         const cJSON *obj)
{
    char path[256];
    if (!key)
        snprintf(path, sizeof path, "%.200s[%d]", p->path, index);
    else if (!p->path[0])
        snprintf(path, sizeof path, "%.200s", key);
    else
        snprintf(path, sizeof path, "%.150s.%.90s", p->path, key);
    params_init(c, obj, p->file, path);
}

/* A required "type" string, looked up in names; *index its position. */
static ptpb_status read_type(struct params *p, const char *what, const char *const *names, int *index)
{
    const char *type = NULL;
    char list[256];
    TRY(params_string(p, "type", NULL, &type));
    join_names(names, list, sizeof list);
    if (!type)
        return params_error(p, "type", "missing (one of: %s)", list);
    *index = find_name(names, type);
    if (*index < 0)
        return params_error(p, "type", "unknown %s type \"%s\" (supported: %s)", what, type, list);
    return PTPB_OK;
}

/* Optional object member: NULL if absent, an error if present and not an object. */
static ptpb_status get_object(struct params *p, const char *key, const cJSON **out)
{
    *out = params_get(p, key);
    if (*out && !cJSON_IsObject(*out))
        return params_type_error(p, key, "an object", *out);
    return PTPB_OK;
}

/* p.key (already read as a number, or absent: its default is valid) lies in (lo, hi). */
static ptpb_status require_range(struct params *p, const char *key, double lo, double hi, const char *what)
{
    const cJSON *v = params_get(p, key);
    if (!v || (v->valuedouble > lo && v->valuedouble < hi))
        return PTPB_OK;
    return params_type_error(p, key, what, v);
}

/* ---------------------------------------------------------------- transforms */

static mat4 rot_x(double a)
{
    mat4 m = mat4_identity();
    m.m[1][1] = cos(a), m.m[1][2] = -sin(a), m.m[2][1] = sin(a), m.m[2][2] = cos(a);
    return m;
}

static mat4 rot_y(double a)
{
    mat4 m = mat4_identity();
    m.m[0][0] = cos(a), m.m[0][2] = sin(a), m.m[2][0] = -sin(a), m.m[2][2] = cos(a);
    return m;
}

static mat4 rot_z(double a)
{
    mat4 m = mat4_identity();
    m.m[0][0] = cos(a), m.m[0][1] = -sin(a), m.m[1][0] = sin(a), m.m[1][1] = cos(a);
    return m;
}

/* Tungsten's Mat4f::rotYXZ(rot) (degrees), written as a product of axis rotations. */
static mat4 rot_yxz(vec3 deg)
{
    double k = PTPB_PI / 180.0;
    return mat4_mul(rot_y(-deg.y * k), mat4_mul(rot_x(deg.x * k), rot_z(deg.z * k)));
}

static vec3 any_orthogonal(vec3 a)
{
    vec3 r = fabs(a.x) > fabs(a.y) ? v3(0, 1, 0) : v3(1, 0, 0);
    return v3_normalize(v3_cross(a, r));
}

/* Gram-Schmidt as Tungsten does it: a keeps its direction, b and c are made orthogonal. */
static void orthonormalize(vec3 *a, vec3 *b, vec3 *c)
{
    *a = v3_normalize(*a);
    *b = v3_sub(*b, v3_scale(*a, v3_dot(*a, *b)));
    *b = v3_length2(*b) < 1e-10 ? any_orthogonal(*a) : v3_normalize(*b);
    *c = v3_sub(*c, v3_scale(*a, v3_dot(*a, *c)));
    *c = v3_sub(*c, v3_scale(*b, v3_dot(*b, *c)));
    *c = v3_length2(*c) < 1e-10 ? v3_cross(*a, *b) : v3_normalize(*c);
}

/* axis[0..2] = x, y, z; given[i]: set explicitly. Tungsten's priority and handedness fix. */
static void basis_finish(vec3 axis[3], const int given[3])
{
    static const int order[8][3] = {{2, 1, 0}, {0, 2, 1}, {1, 2, 0}, {1, 0, 2},
                                    {2, 1, 0}, {2, 0, 1}, {2, 1, 0}, {2, 1, 0}};
    const int *o = order[given[2] * 4 + given[1] * 2 + given[0]];
    orthonormalize(&axis[o[0]], &axis[o[1]], &axis[o[2]]);
    if (v3_dot(v3_cross(axis[0], axis[1]), axis[2]) < 0) {
        int flip = !given[0] ? 0 : (!given[1] ? 1 : 2);
        axis[flip] = v3_neg(axis[flip]);
    }
}

/* t.key, already read into v, is a direction: not zero, and not parallel to a (when a is
 * not zero), else an error naming the key. */
static ptpb_status check_direction(struct params *t, const char *key, vec3 v, vec3 a, const char *a_name)
{
    double l2 = v3_length2(v);
    if (!(l2 > 1e-20))
        return params_type_error(t, key, "a non-zero direction", params_get(t, key));
    double la2 = v3_length2(a);
    if (a_name && la2 > 0 && !(v3_length2(v3_cross(v, a)) > 1e-12 * l2 * la2)) {
        char what[96];
        snprintf(what, sizeof what, "a direction not parallel to %s", a_name);
        return params_type_error(t, key, what, params_get(t, key));
    }
    return PTPB_OK;
}

static ptpb_status transform_basis(struct params *t, vec3 pos, vec3 axis[3])
{
    static const char *const names[3] = {"x_axis", "y_axis", "z_axis"};
    int given[3] = {0, 0, 0};
    axis[0] = v3(1, 0, 0), axis[1] = v3(0, 1, 0), axis[2] = v3(0, 0, 1);
    if (params_has(t, "look_at")) {
        vec3 at;
        TRY(params_vec3(t, "look_at", pos, &at));
        if (v3_length2(v3_sub(at, pos)) == 0)
            return params_type_error(t, "look_at", "a point other than position", params_get(t, "look_at"));
        axis[2] = v3_sub(at, pos), given[2] = 1;
    }
    if (params_has(t, "up")) {
        TRY(params_vec3(t, "up", axis[1], &axis[1]));
        TRY(check_direction(t, "up", axis[1], given[2] ? axis[2] : v3(0, 0, 0), "the view direction (look_at)"));
        given[1] = 1;
    }
    for (int i = 0; i < 3; i++)
        if (params_has(t, names[i])) {
            TRY(params_vec3(t, names[i], axis[i], &axis[i]));
            TRY(check_direction(t, names[i], axis[i], v3(0, 0, 0), NULL));
            given[i] = 1;
        }
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++)
            if (given[i] && given[j] && params_has(t, names[i]) && params_has(t, names[j]))
                TRY(check_direction(t, names[j], axis[j], axis[i], names[i]));
    if (params_has(t, "up") && !params_has(t, "y_axis") && params_has(t, "z_axis"))
        TRY(check_direction(t, "up", axis[1], axis[2], "z_axis"));
    basis_finish(axis, given);
    return PTPB_OK;
}

static ptpb_status transform_object(struct params *t, mat4 *m)
{
    vec3 pos, axis[3], scale, rot;
    TRY(params_vec3(t, "position", v3(0, 0, 0), &pos));
    TRY(transform_basis(t, pos, axis));
    TRY(params_vec3(t, "scale", v3(1, 1, 1), &scale));
    if (!(scale.x > 0 && scale.y > 0 && scale.z > 0))
        return params_type_error(t, "scale", "a number > 0 or [x, y, z] (numbers > 0; mirror with the axes)",
                                 params_get(t, "scale"));
    TRY(params_vec3(t, "rotation", v3(0, 0, 0), &rot));
    mat4 b = mat4_identity(), r = rot_yxz(rot);
    double s[3] = {scale.x, scale.y, scale.z};
    for (int j = 0; j < 3; j++) {
        double c[3] = {axis[j].x, axis[j].y, axis[j].z};
        for (int i = 0; i < 3; i++)
            b.m[i][j] = c[i] * s[j];
    }
    *m = mat4_mul(r, b);
    m->m[0][3] = pos.x, m->m[1][3] = pos.y, m->m[2][3] = pos.z;
    params_warn_unused(t);
    return PTPB_OK;
}

/* Determinant of the linear (upper-left 3x3) part. */
static double mat3_det(const mat4 *m)
{
    const double(*a)[4] = m->m;
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

static ptpb_status transform_matrix(struct params *p, const char *key, const cJSON *v, mat4 *m)
{
    int i = 0;
    if (cJSON_GetArraySize(v) != 16)
        return params_type_error(p, key, "16 numbers (a row-major 4x4 matrix) or an object", v);
    for (const cJSON *e = v->child; e; e = e->next, i++) {
        if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble))
            return params_type_error(p, key, "16 finite numbers (a row-major 4x4 matrix)", v);
        m->m[i / 4][i % 4] = e->valuedouble;
    }
    if (m->m[3][0] != 0 || m->m[3][1] != 0 || m->m[3][2] != 0 || m->m[3][3] != 1)
        return params_type_error(p, key, "an affine matrix (last row 0, 0, 0, 1)", v);
    if (!(fabs(mat3_det(m)) > 0) || !isfinite(mat3_det(m)))
        return params_type_error(p, key, "an invertible matrix (its 3x3 part is singular)", v);
    return PTPB_OK;
}

/* p.key as a transform (16 numbers or an object); identity if absent. */
static ptpb_status parse_transform(struct params *p, const char *key, mat4 *m)
{
    const cJSON *v = params_get(p, key);
    *m = mat4_identity();
    if (!v)
        return PTPB_OK;
    if (cJSON_IsArray(v))
        return transform_matrix(p, key, v, m);
    if (!cJSON_IsObject(v))
        return params_type_error(p, key, "16 numbers (a row-major 4x4 matrix) or an object", v);
    struct params t;
    child_params(&t, p, key, 0, v);
    return transform_object(&t, m);
}

/* ---------------------------------------------------------------- lookups by name */

static int medium_index(const struct ptpb_scene *s, const char *name)
{
    for (int i = 0; i < s->n_media; i++)
        if (strcmp(s->media[i].name, name) == 0)
            return i;
    return -1;
}

static int bsdf_index(const struct ptpb_scene *s, const char *name)
{
    for (int i = 0; i < s->n_bsdfs; i++)
        if (strcmp(s->bsdfs[i].name, name) == 0)
            return i;
    return -1;
}

/* p.key names a medium: *index its index, -1 (vacuum) when the key is absent. */
static ptpb_status resolve_medium(struct loader *L, struct params *p, const char *key, int *index)
{
    const char *name = NULL;
    *index = -1;
    TRY(params_string(p, key, NULL, &name));
    if (!name)
        return PTPB_OK;
    *index = medium_index(L->s, name);
    if (*index < 0)
        return params_error(p, key, "no medium named \"%s\"", name);
    return PTPB_OK;
}

/* ---------------------------------------------------------------- media */

static ptpb_status parse_phase(struct params *p, struct phase *ph)
{
    const cJSON *v;
    int type;
    ph->type = PHASE_ISOTROPIC, ph->g = 0;
    TRY(get_object(p, "phase_function", &v));
    if (!v)
        return PTPB_OK;
    struct params q;
    child_params(&q, p, "phase_function", 0, v);
    TRY(read_type(&q, "phase function", phase_types, &type));
    if (type == 1) {
        ph->type = PHASE_HG;
        TRY(params_double(&q, "g", 0.0, &ph->g));
        TRY(require_range(&q, "g", -1, 1, "a number in (-1, 1)"));
    }
    params_warn_unused(&q);
    return PTPB_OK;
}

static ptpb_status parse_delay(struct params *p, struct delay *d)
{
    const cJSON *v;
    int type;
    d->type = DELAY_NONE, d->mean_ns = 0;
    TRY(get_object(p, "delay", &v));
    if (!v)
        return PTPB_OK;
    struct params q;
    child_params(&q, p, "delay", 0, v);
    TRY(read_type(&q, "delay", delay_types, &type));
    if (type == 1) {
        d->type = DELAY_EXPONENTIAL;
        if (!params_has(&q, "mean_ns"))
            return params_error(&q, "mean_ns", "missing (required for an exponential delay)");
        TRY(params_double(&q, "mean_ns", 0, &d->mean_ns));
        TRY(require_range(&q, "mean_ns", 0, LIMIT_TIME_NS, "a number of ns in (0, 1e9)"));
    }
    params_warn_unused(&q);
    return PTPB_OK;
}

/* Tungsten's "transmittance": only {"type": "exponential"} (the default) is accepted. */
static ptpb_status parse_transmittance(struct params *p)
{
    const cJSON *v;
    static const char *const exponential[] = {"exponential", NULL};
    int type;
    TRY(get_object(p, "transmittance", &v));
    if (!v)
        return PTPB_OK;
    struct params q;
    child_params(&q, p, "transmittance", 0, v);
    TRY(read_type(&q, "transmittance", exponential, &type));
    params_warn_unused(&q);
    return PTPB_OK;
}

/* A derived coefficient (per metre, after density) must be at most LIMIT_COEFF_PER_M. */
static ptpb_status check_coefficient(struct params *p, const char *key, rgb c)
{
    double mx = fmax(c.r, fmax(c.g, c.b));
    if (mx <= LIMIT_COEFF_PER_M)
        return PTPB_OK;
    const char *what = strcmp(key, "density") == 0 ? "(sigma_s + sigma_a)" : key;
    return params_error(p, key, "%s x density is %.3g per metre, above the bound %g (a mean free path of 1 nm; "
                        "see docs/hardening.md)", what, mx, LIMIT_COEFF_PER_M);
}

/* A grid medium's coefficients at density 1: sigma_t and albedo, or sigma_s and sigma_a. */
static ptpb_status parse_grid_scales(struct params *p, struct medium *m)
{
    int by_albedo = params_has(p, "sigma_t") || params_has(p, "albedo");
    if (by_albedo && (params_has(p, "sigma_s") || params_has(p, "sigma_a")))
        return params_error(p, params_has(p, "sigma_s") ? "sigma_s" : "sigma_a",
                            "a grid medium takes sigma_t and albedo, or sigma_s and sigma_a, not both");
    if (!by_albedo) {
        TRY(params_rgb(p, "sigma_s", rgb_gray(0), 0.0, &m->sigma_s));
        TRY(params_rgb(p, "sigma_a", rgb_gray(0), 0.0, &m->sigma_a));
        m->sigma_t = rgb_add(m->sigma_s, m->sigma_a);
        return PTPB_OK;
    }
    rgb albedo;
    TRY(params_rgb(p, "sigma_t", rgb_gray(1), 0.0, &m->sigma_t));
    TRY(params_rgb(p, "albedo", rgb_gray(1), 0.0, &albedo));
    if (rgb_max(albedo) > 1)
        return params_error(p, "albedo", "expected numbers in [0, 1], got [%g, %g, %g]", albedo.r, albedo.g, albedo.b);
    m->sigma_s = rgb_mul(albedo, m->sigma_t);
    m->sigma_a = rgb_sub(m->sigma_t, m->sigma_s);
    return PTPB_OK;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), k = strlen(suffix);
    return n >= k && strcmp(s + n - k, suffix) == 0;
}

/* A grid medium's density file (relative to the scene file): a .vol, or a .vdb with the
 * float grid named by "grid" (default "density"). Read last so that nothing can fail
 * after it is owned by m. */
static ptpb_status load_grid(struct loader *L, struct params *p, struct medium *m)
{
    const char *file = NULL, *grid_name = NULL;
    TRY(params_string(p, "density", NULL, &file));
    TRY(params_string(p, "grid", "density", &grid_name));
    if (!file)
        return params_error(p, "density", "missing (the .vol file of a grid medium)");
    char full[4096], why[512];
    const char *refused = scene_path_resolve(L->s->dir, file, L->allow_outside, full, sizeof full);
    if (refused)
        return params_error(p, "density", "refused \"%.200s\": %s", file, refused);
    if (ends_with(file, ".vdb")) {
#ifdef PTPB_HAVE_OPENVDB
        if (medium_grid_load_vdb(full, grid_name, &m->grid, why, sizeof why) != PTPB_OK)
            return params_error(p, "density", "%s: %s", full, why);
        return PTPB_OK;
#else
        return params_error(p, "density",
                            "%s: .vdb grids need ptpb built with OpenVDB (Debian: libopenvdb-dev libboost-dev)", full);
#endif
    }
    if (params_has(p, "grid"))
        return params_error(p, "grid", "only for .vdb density files (%s is read as .vol)", file);
    if (medium_grid_load_vol(full, &m->grid, why, sizeof why) != PTPB_OK)
        return params_error(p, "density", "%s: %s", full, why);
    return PTPB_OK;
}

static ptpb_status parse_medium(struct loader *L, struct params *p, struct medium *m)
{
    const char *name = NULL;
    int type;
    double density = 1.0;
    rgb ss, sa;
    TRY(params_string(p, "name", NULL, &name));
    if (!name)
        return params_error(p, "name", "missing (required)");
    if (medium_index(L->s, name) >= 0)
        return params_error(p, "name", "a medium named \"%s\" exists already", name);
    copy_name(m->name, sizeof m->name, name);
    TRY(read_type(p, "medium", medium_types, &type));
    m->type = type == 1 ? MEDIUM_GRID : MEDIUM_HOMOGENEOUS;
    if (m->type == MEDIUM_GRID) {
        TRY(parse_grid_scales(p, m));
    } else {
        TRY(params_rgb(p, "sigma_s", rgb_gray(0), 0.0, &ss));
        TRY(params_rgb(p, "sigma_a", rgb_gray(0), 0.0, &sa));
        TRY(params_double_min(p, "density", 1.0, 0.0, &density));
        m->sigma_s = rgb_scale(ss, density);
        m->sigma_a = rgb_scale(sa, density);
        m->sigma_t = rgb_scale(rgb_add(ss, sa), density);
    }
    TRY(parse_phase(p, &m->phase));
    TRY(params_double_min(p, "ior", 1.0, 1.0, &m->ior));
    TRY(parse_delay(p, &m->delay));
    TRY(parse_transmittance(p));
    params_get(p, "max_bounces"); /* Tungsten's; accepted and ignored */
    if (m->type == MEDIUM_GRID)
        TRY(load_grid(L, p, m));
    TRY(check_coefficient(p, "sigma_s", m->sigma_s));
    TRY(check_coefficient(p, "sigma_a", m->sigma_a));
    TRY(check_coefficient(p, "density", m->sigma_t));
    params_warn_unused(p);
    return PTPB_OK;
}

/* Checks that p.key is an array if present; *n its size (0 if absent). */
static ptpb_status get_array(struct params *p, const char *key, const cJSON **out, int *n)
{
    *out = params_get(p, key);
    *n = 0;
    if (!*out)
        return PTPB_OK;
    if (!cJSON_IsArray(*out))
        return params_type_error(p, key, "an array", *out);
    *n = cJSON_GetArraySize(*out);
    return PTPB_OK;
}

static ptpb_status load_media(struct loader *L, struct params *root)
{
    const cJSON *arr;
    int n, i = 0;
    TRY(get_array(root, "media", &arr, &n));
    L->s->media = calloc((size_t)n + 1, sizeof *L->s->media);
    if (!L->s->media)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", L->file);
    struct params list;
    child_params(&list, root, "media", 0, arr);
    for (const cJSON *e = arr ? arr->child : NULL; e; e = e->next, i++) {
        struct params p;
        child_params(&p, &list, NULL, i, e);
        if (!cJSON_IsObject(e))
            return params_type_error(&p, NULL, "an object", e);
        TRY(parse_medium(L, &p, &L->s->media[i]));
        L->s->n_media = i + 1;
    }
    return PTPB_OK;
}

/* ---------------------------------------------------------------- bsdfs */

/* albedo: a number or [r, g, b], every component finite and in [0, 1]. */
static ptpb_status parse_albedo(struct params *p, double def, rgb *out)
{
    const cJSON *v = params_get(p, "albedo");
    const char *what = "a number in [0, 1] or [r, g, b] with components in [0, 1]";
    if (v && cJSON_IsArray(v) && cJSON_GetArraySize(v) == 3) {
        for (const cJSON *e = v->child; e; e = e->next)
            if (!cJSON_IsNumber(e) || !(e->valuedouble >= 0 && e->valuedouble <= 1))
                return params_type_error(p, "albedo", what, v);
    } else if (v && !(cJSON_IsNumber(v) && v->valuedouble >= 0 && v->valuedouble <= 1)) {
        return params_type_error(p, "albedo", what, v);
    }
    return params_rgb(p, "albedo", rgb_gray(def), 0.0, out);
}

static ptpb_status parse_dielectric(struct params *p, struct bsdf *b)
{
    int refract;
    TRY(params_double_min(p, "ior", 1.5, 1.0, &b->ior));
    TRY(params_bool(p, "enable_refraction", 1, &refract));
    if (!refract)
        return params_type_error(p, "enable_refraction", "true (the only supported value)",
                                 params_get(p, "enable_refraction"));
    return PTPB_OK;
}

/* One bsdf object (an entry of "bsdfs" or an inline "bsdf" of a primitive) at p's path. */
static ptpb_status parse_bsdf(struct loader *L, struct params *p, struct bsdf *b)
{
    const char *name = NULL;
    int type;
    TRY(params_string(p, "name", NULL, &name));
    if (name && bsdf_index(L->s, name) >= 0)
        return params_error(p, "name", "a bsdf named \"%s\" exists already", name);
    copy_name(b->name, sizeof b->name, name ? name : p->path);
    TRY(read_type(p, "bsdf", bsdf_types, &type));
    static const double default_albedo[] = {0.5, 1, 1, 1, 1};
    static const enum bsdf_type kinds[] = {BSDF_LAMBERT, BSDF_MIRROR, BSDF_DIELECTRIC, BSDF_NULL,
                                           BSDF_NULL};
    b->type = kinds[type];
    b->ior = 1.0;
    TRY(parse_albedo(p, default_albedo[type], &b->albedo));
    if (b->type == BSDF_DIELECTRIC)
        TRY(parse_dielectric(p, b));
    params_warn_unused(p);
    return PTPB_OK;
}

static ptpb_status load_bsdfs(struct loader *L, struct params *root, int n_prims)
{
    const cJSON *arr;
    int n, i = 0;
    TRY(get_array(root, "bsdfs", &arr, &n));
    L->bsdf_cap = n + n_prims + 1; /* room for inline bsdfs and the default */
    L->s->bsdfs = calloc((size_t)L->bsdf_cap, sizeof *L->s->bsdfs);
    if (!L->s->bsdfs)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", L->file);
    struct params list;
    child_params(&list, root, "bsdfs", 0, arr);
    for (const cJSON *e = arr ? arr->child : NULL; e; e = e->next, i++) {
        struct params p;
        child_params(&p, &list, NULL, i, e);
        if (!cJSON_IsObject(e))
            return params_type_error(&p, NULL, "an object", e);
        TRY(parse_bsdf(L, &p, &L->s->bsdfs[i]));
        L->s->n_bsdfs = i + 1;
    }
    return PTPB_OK;
}

static int default_bsdf(struct loader *L)
{
    if (L->default_bsdf < 0) {
        struct bsdf *b = &L->s->bsdfs[L->s->n_bsdfs];
        copy_name(b->name, sizeof b->name, "(default)");
        b->type = BSDF_LAMBERT, b->albedo = rgb_gray(0.5), b->ior = 1.0;
        L->default_bsdf = L->s->n_bsdfs++;
    }
    return L->default_bsdf;
}

/* p."bsdf": a name, an inline object (appended to the scene's bsdfs) or absent. */
static ptpb_status resolve_bsdf(struct loader *L, struct params *p, int *index)
{
    const cJSON *v = params_get(p, "bsdf");
    if (!v) {
        *index = default_bsdf(L);
        return PTPB_OK;
    }
    if (cJSON_IsString(v)) {
        *index = bsdf_index(L->s, v->valuestring);
        if (*index < 0)
            return params_error(p, "bsdf", "no bsdf named \"%s\"", v->valuestring);
        return PTPB_OK;
    }
    if (!cJSON_IsObject(v))
        return params_type_error(p, "bsdf", "the name of a bsdf or a bsdf object", v);
    struct params q;
    child_params(&q, p, "bsdf", 0, v);
    TRY(parse_bsdf(L, &q, &L->s->bsdfs[L->s->n_bsdfs]));
    *index = L->s->n_bsdfs++;
    return PTPB_OK;
}

/* ---------------------------------------------------------------- lights */

static ptpb_status parse_profile(struct params *p, struct emission_profile *e)
{
    const cJSON *v;
    int type;
    e->type = PROFILE_PULSE, e->t0_ns = 0, e->fwhm_ns = 0;
    TRY(get_object(p, "emission_profile", &v));
    if (!v)
        return PTPB_OK;
    struct params q;
    child_params(&q, p, "emission_profile", 0, v);
    TRY(read_type(&q, "emission profile", profile_types, &type));
    static const enum profile_type kinds[] = {PROFILE_PULSE, PROFILE_CONTINUOUS, PROFILE_GAUSSIAN};
    e->type = kinds[type];
    TRY(params_double(&q, "t0", 0.0, &e->t0_ns));
    TRY(require_range(&q, "t0", -LIMIT_TIME_NS, LIMIT_TIME_NS, "a time in ns in (-1e9, 1e9)"));
    if (e->type == PROFILE_GAUSSIAN) {
        if (!params_has(&q, "fwhm"))
            return params_error(&q, "fwhm", "missing (required for a gaussian profile, ns)");
        TRY(params_double(&q, "fwhm", 0.0, &e->fwhm_ns));
        TRY(require_range(&q, "fwhm", 0, LIMIT_TIME_NS, "a number of ns in (0, 1e9)"));
    }
    params_warn_unused(&q);
    return PTPB_OK;
}

enum emission_kind { EMIT_NONE, EMIT_EMISSION, EMIT_POWER };

/* "emission" or "power" (not both): *value the RGB given, *kind which one. */
static ptpb_status parse_emission(struct params *p, rgb *value, enum emission_kind *kind)
{
    int has_e = params_has(p, "emission"), has_p = params_has(p, "power");
    *kind = EMIT_NONE;
    *value = rgb_gray(0);
    if (has_e && has_p)
        return params_error(p, NULL, "give \"emission\" or \"power\", not both");
    if (!has_e && !has_p)
        return PTPB_OK;
    const char *key = has_e ? "emission" : "power";
    TRY(params_rgb(p, key, rgb_gray(0), 0.0, value));
    if (fmax(value->r, fmax(value->g, value->b)) > LIMIT_EMISSION)
        return params_type_error(p, key, "a number <= 1e15 or [r, g, b] (components in [0, 1e15])",
                                 params_get(p, key));
    if (!rgb_is_black(*value))
        *kind = has_e ? EMIT_EMISSION : EMIT_POWER;
    return PTPB_OK;
}

/* A light's derived intensity (W/sr) or radiance (W sr^-1 m^-2), from "power" over a small
 * solid angle or area, must stay within LIMIT_EMISSION too. */
static ptpb_status check_derived(struct params *p, const char *key, rgb v, const char *what)
{
    double mx = fmax(v.r, fmax(v.g, v.b));
    if (mx <= LIMIT_EMISSION)
        return PTPB_OK;
    return params_error(p, key, "gives %s of %.3g, above the bound 1e15 (see docs/hardening.md)", what, mx);
}

static struct light *new_light(struct loader *L, enum light_type type, const char *name)
{
    struct light *l = &L->s->lights[L->s->n_lights++];
    memset(l, 0, sizeof *l);
    l->type = type;
    l->shape = -1;
    l->medium = -1;
    copy_name(l->name, sizeof l->name, name);
    return l;
}

static ptpb_status light_common(struct loader *L, struct params *p, struct light *l)
{
    int m = -1, ext = -1;
    TRY(resolve_medium(L, p, "medium", &m));
    TRY(resolve_medium(L, p, "ext_medium", &ext));
    if (params_has(p, "medium") && params_has(p, "ext_medium") && m != ext)
        return params_error(p, "ext_medium", "differs from \"medium\"; give one of them");
    l->medium = m >= 0 ? m : ext;
    params_get(p, "bsdf"); /* Tungsten gives every primitive one; a point light has no use for it */
    return parse_profile(p, &l->profile);
}

static ptpb_status parse_point(struct loader *L, struct params *p, const char *name)
{
    mat4 m;
    rgb value;
    enum emission_kind kind;
    TRY(parse_transform(p, "transform", &m));
    TRY(parse_emission(p, &value, &kind));
    if (!params_has(p, "emission") && !params_has(p, "power"))
        return params_error(p, NULL, "a point light needs \"emission\" (W/sr) or \"power\" (W)");
    struct light *l = new_light(L, LIGHT_POINT, name);
    TRY(params_vec3(p, "position", mat4_point(&m, v3(0, 0, 0)), &l->position));
    l->intensity = kind == EMIT_POWER ? rgb_scale(value, PTPB_INV_4PI) : value;
    return light_common(L, p, l);
}

/* Spot position and unit axis: transform (+z forward), overridden by "position" and by
 * "look_at" or "direction". */
static ptpb_status spot_frame(struct params *p, struct light *l)
{
    mat4 m;
    TRY(parse_transform(p, "transform", &m));
    vec3 axis = mat4_vector(&m, v3(0, 0, 1));
    TRY(params_vec3(p, "position", mat4_point(&m, v3(0, 0, 0)), &l->position));
    if (params_has(p, "look_at") && params_has(p, "direction"))
        return params_error(p, "direction", "give \"look_at\" or \"direction\", not both");
    if (params_has(p, "look_at")) {
        vec3 at;
        TRY(params_vec3(p, "look_at", v3(0, 0, 0), &at));
        axis = v3_sub(at, l->position);
    }
    TRY(params_vec3(p, "direction", axis, &axis));
    if (!(v3_length2(axis) > 0))
        return params_error(p, NULL, "the spot light has no direction (look_at equals position?)");
    l->axis = v3_normalize(axis);
    return PTPB_OK;
}

static ptpb_status parse_spot(struct loader *L, struct params *p, const char *name)
{
    double angle, falloff;
    rgb value;
    enum emission_kind kind;
    TRY(parse_emission(p, &value, &kind));
    if (!params_has(p, "emission") && !params_has(p, "power"))
        return params_error(p, NULL, "a spot light needs \"emission\" (W/sr) or \"power\" (W)");
    TRY(params_double(p, "angle", 30.0, &angle));
    TRY(require_range(p, "angle", 0, 90.0 + 1e-12, "a number of degrees in (0, 90]"));
    TRY(params_double(p, "falloff", fmin(5.0, angle), &falloff));
    if (!(falloff >= 0 && falloff <= angle)) {
        char what[64];
        snprintf(what, sizeof what, "a number of degrees in [0, angle = %g]", angle);
        return params_type_error(p, "falloff", what, params_get(p, "falloff"));
    }
    struct light *l = new_light(L, LIGHT_SPOT, name);
    TRY(spot_frame(p, l));
    l->cos_end = cos(angle * PTPB_PI / 180.0);
    l->cos_start = cos((angle - falloff) * PTPB_PI / 180.0);
    double solid = 2.0 * PTPB_PI * (1.0 - 0.5 * (l->cos_start + l->cos_end));
    l->intensity = kind == EMIT_POWER ? rgb_scale(value, 1.0 / solid) : value;
    TRY(check_derived(p, kind == EMIT_POWER ? "power" : "emission", l->intensity,
                      "an intensity (W/sr) over the cone"));
    return light_common(L, p, l);
}

/* ---------------------------------------------------------------- shapes */

static ptpb_status load_mesh_file(struct loader *L, struct params *p, struct shape *sh)
{
    const char *file = NULL;
    char full[4096];
    static const char *const ignored[] = {"smooth", "backface_culling", "recompute_normals", NULL};
    accept_keys(p, ignored);
    TRY(params_string(p, "file", NULL, &file));
    if (!file)
        return params_error(p, "file", "missing (required for a mesh)");
    const char *refused = scene_path_resolve(L->s->dir, file, L->allow_outside, full, sizeof full);
    if (refused)
        return params_error(p, "file", "refused \"%.200s\": %s", file, refused);
    int fd = open(full, O_RDONLY | O_NONBLOCK); /* O_NONBLOCK: a FIFO does not hang here */
    if (fd < 0)
        return params_error(p, "file", "cannot read mesh \"%s\": %s", full, strerror(errno));
    close(fd);
    ptpb_status st = shape_load_mesh(sh, full);
    if (st == PTPB_ERR_SCENE) { /* the message names the mesh; put the scene and key before it */
        char why[1024];
        snprintf(why, sizeof why, "%s", ptpb_error_message());
        ptpb_error_clear();
        return params_error(p, "file", "%s", why);
    }
    return st;
}

static ptpb_status shape_light(struct loader *L, struct params *p, int index, rgb value,
                               enum emission_kind kind)
{
    struct shape *sh = &L->s->shapes[index];
    if (kind == EMIT_NONE)
        return PTPB_OK;
    if (kind == EMIT_POWER && !(sh->area > 0))
        return params_error(p, "power", "the shape has zero area, so power cannot become radiance");
    struct light *l = new_light(L, LIGHT_AREA, sh->name);
    l->shape = index;
    l->medium = sh->ext_medium;
    l->radiance = kind == EMIT_POWER ? rgb_scale(value, 1.0 / (PTPB_PI * sh->area)) : value;
    TRY(check_derived(p, kind == EMIT_POWER ? "power" : "emission", l->radiance,
                      "a radiance (W sr^-1 m^-2) over the shape's area"));
    sh->light = L->s->n_lights - 1;
    return parse_profile(p, &l->profile);
}

static ptpb_status parse_shape(struct loader *L, struct params *p, enum shape_type type, const char *name)
{
    rgb value;
    enum emission_kind kind;
    int index = L->s->n_shapes++;
    struct shape *sh = &L->s->shapes[index];
    memset(sh, 0, sizeof *sh);
    sh->type = type;
    sh->light = -1;
    copy_name(sh->name, sizeof sh->name, name);
    TRY(parse_transform(p, "transform", &sh->xform));
    TRY(resolve_bsdf(L, p, &sh->bsdf));
    TRY(resolve_medium(L, p, "int_medium", &sh->int_medium));
    TRY(resolve_medium(L, p, "ext_medium", &sh->ext_medium));
    sh->has_media = params_has(p, "int_medium") || params_has(p, "ext_medium");
    TRY(parse_emission(p, &value, &kind));
    if (type == SHAPE_MESH)
        TRY(load_mesh_file(L, p, sh));
    else
        TRY(shape_build_analytic(sh));
    return shape_light(L, p, index, value, kind);
}

static ptpb_status parse_primitive(struct loader *L, struct params *p)
{
    const char *name = NULL;
    int type;
    static const enum shape_type shapes[] = {SHAPE_QUAD, SHAPE_SPHERE, SHAPE_CUBE, SHAPE_MESH};
    TRY(params_string(p, "name", NULL, &name));
    TRY(read_type(p, "primitive", prim_types, &type));
    if (!name)
        name = p->path;
    if (type < 4)
        TRY(parse_shape(L, p, shapes[type], name));
    else if (type == 4)
        TRY(parse_point(L, p, name));
    else
        TRY(parse_spot(L, p, name));
    params_warn_unused(p);
    return PTPB_OK;
}

static ptpb_status load_primitives(struct loader *L, const cJSON *arr, int n)
{
    struct ptpb_scene *s = L->s;
    int i = 0;
    s->shapes = calloc((size_t)n + 1, sizeof *s->shapes);
    s->lights = calloc((size_t)n + 1, sizeof *s->lights);
    if (!s->shapes || !s->lights)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", L->file);
    struct params list;
    params_init(&list, arr, L->file, "primitives");
    for (const cJSON *e = arr ? arr->child : NULL; e; e = e->next, i++) {
        struct params p;
        child_params(&p, &list, NULL, i, e);
        if (!cJSON_IsObject(e))
            return params_type_error(&p, NULL, "an object", e);
        TRY(parse_primitive(L, &p));
    }
    return PTPB_OK;
}

/* ---------------------------------------------------------------- camera */

static ptpb_status parse_resolution(struct params *p, int *w, int *h)
{
    const cJSON *v = params_get(p, "resolution");
    const char *what = "an integer >= 1 or [width, height] (integers >= 1)";
    double d[2] = {512, 512};
    if (v && cJSON_IsNumber(v)) {
        d[0] = d[1] = v->valuedouble;
    } else if (v && cJSON_IsArray(v) && cJSON_GetArraySize(v) == 2 && cJSON_IsNumber(v->child) &&
               cJSON_IsNumber(v->child->next)) {
        d[0] = v->child->valuedouble, d[1] = v->child->next->valuedouble;
    } else if (v) {
        return params_type_error(p, "resolution", what, v);
    }
    for (int i = 0; i < 2; i++)
        if (!(d[i] >= 1 && d[i] <= 1 << 20 && d[i] == floor(d[i])))
            return params_type_error(p, "resolution", what, v);
    *w = (int)d[0], *h = (int)d[1];
    return PTPB_OK;
}

static ptpb_status camera_options(struct params *p)
{
    const char *type = "pinhole", *filter = "box";
    TRY(params_string(p, "type", "pinhole", &type));
    if (strcmp(type, "pinhole") != 0)
        return params_error(p, "type", "camera type \"%s\" is not supported (supported: pinhole, nlos)", type);
    params_get(p, "tonemap"); /* Tungsten's; PNGs are tonemapped by the writers */
    TRY(params_string(p, "reconstruction_filter", "box", &filter));
    if (strcmp(filter, "box") != 0)
        warn("%s: %s.reconstruction_filter: only the box filter is implemented (\"%s\" ignored)",
             p->file, p->path, filter);
    return PTPB_OK;
}

/* An "nlos" camera (scene/nlos_setup.c reads its keys): a film of the grid's resolution,
 * and its laser as the scene's only light (placed on the wall by nlos_setup). */
static ptpb_status load_nlos_camera(struct loader *L, struct params *p)
{
    struct ptpb_scene *s = L->s;
    int m;
    TRY(resolve_medium(L, p, "medium", &m));
    TRY(nlos_parse(p, m, &s->camera.nlos));
    if (s->n_lights > 0)
        return params_error(p, "type", "an nlos camera's laser is the scene's only light; the scene has %d other "
                            "(\"%s\" first): remove them", s->n_lights, s->lights[0].name);
    struct light *l = realloc(s->lights, sizeof *l * (size_t)(s->n_lights + 1));
    if (!l)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", L->file);
    s->lights = l;
    l = new_light(L, LIGHT_LASER, "laser");
    l->position = s->camera.nlos->center;
    s->camera.width = s->camera.nlos->res[0];
    s->camera.height = s->camera.nlos->res[1];
    s->camera.position = s->camera.nlos->sensor_origin;
    s->camera.medium = m;
    params_warn_unused(p);
    return PTPB_OK;
}

static ptpb_status load_camera(struct loader *L, struct params *root)
{
    const cJSON *v;
    struct camera *c = &L->s->camera;
    mat4 m;
    TRY(get_object(root, "camera", &v));
    if (!v)
        return params_error(root, "camera", "missing (required)");
    struct params p;
    child_params(&p, root, "camera", 0, v);
    const char *type;
    TRY(params_string(&p, "type", "pinhole", &type));
    if (strcmp(type, "nlos") == 0)
        return load_nlos_camera(L, &p);
    TRY(camera_options(&p));
    TRY(parse_resolution(&p, &c->width, &c->height));
    TRY(params_double(&p, "fov", 45.0, &c->fov_deg));
    TRY(require_range(&p, "fov", 0, 180, "a number of degrees in (0, 180)"));
    TRY(resolve_medium(L, &p, "medium", &c->medium));
    TRY(parse_transform(&p, "transform", &m));
    vec3 pos = mat4_point(&m, v3(0, 0, 0)), fwd = mat4_vector(&m, v3(0, 0, 1));
    vec3 up = mat4_vector(&m, v3(0, 1, 0));
    if (!(v3_length2(fwd) > 0) || !(v3_length2(v3_cross(fwd, up)) > 0))
        return params_error(&p, "transform", "degenerate camera basis (forward and up must be independent)");
    camera_setup(c, pos, v3_add(pos, v3_normalize(fwd)), up);
    params_warn_unused(&p);
    return PTPB_OK;
}

/* ---------------------------------------------------------------- settings blocks */

static ptpb_status integrator_type(struct params *p, const struct scene_methods *m, struct integrator_settings *is,
                                  const char *const **keys)
{
    const char *type = "transient_path_tracer";
    char list[512];
    size_t len = 0;
    TRY(params_string(p, "type", type, &type));
    if (strcmp(type, "path_tracer") == 0) /* Tungsten's name for the reference method */
        type = "transient_path_tracer";
    if (m->find(type, keys, NULL)) {
        copy_name(is->type, sizeof is->type, type);
        return PTPB_OK;
    }
    list[0] = 0;
    const char *name;
    for (int i = 0; (name = m->name(i)) != NULL && len + 1 < sizeof list; i++)
        len += (size_t)snprintf(list + len, sizeof list - len, "%s%s", i ? ", " : "", name);
    return params_error(p, "type", "unknown integrator \"%s\" (registered: %s)", type, list);
}

static ptpb_status load_integrator(struct loader *L, struct params *root)
{
    const cJSON *v;
    struct integrator_settings *is = &L->s->integrator;
    static const char *const tungsten[] = {"min_bounces", "enable_light_sampling",
        "enable_volume_light_sampling", "low_order_scattering", "include_surfaces",
        "enable_consistency_checks", "enable_two_sided_shading", NULL};
    TRY(get_object(root, "integrator", &v));
    struct params p;
    const char *const *keys = NULL;
    child_params(&p, root, "integrator", 0, v);
    TRY(integrator_type(&p, L->methods, is, &keys));
    TRY(params_int(&p, "max_bounces", 64, 0, &is->max_bounces));
    TRY(params_int(&p, "rr_depth", 5, 1, &is->rr_depth));
    accept_keys(&p, tungsten);
    accept_keys(&p, keys);
    is->json = v;
    params_warn_unused(&p);
    return PTPB_OK;
}

/* Tungsten writes the timeout as a string ("0"); a number is accepted too. */
static ptpb_status parse_timeout(struct params *p, double *out)
{
    const cJSON *v = params_get(p, "timeout");
    const char *what = "a number of seconds >= 0 (or a numeric string)";
    char *end = NULL;
    *out = 0;
    if (!v)
        return PTPB_OK;
    if (cJSON_IsNumber(v))
        *out = v->valuedouble;
    else if (cJSON_IsString(v))
        *out = strtod(v->valuestring, &end);
    else
        return params_type_error(p, "timeout", what, v);
    if ((end && (end == v->valuestring || *end)) || !isfinite(*out) || *out < 0)
        return params_type_error(p, "timeout", what, v);
    return PTPB_OK;
}

static ptpb_status parse_seed(struct params *p, uint64_t *seed)
{
    const cJSON *v = params_get(p, "seed");
    *seed = 1;
    if (!v)
        return PTPB_OK;
    if (!cJSON_IsNumber(v) || !(v->valuedouble >= 0 && v->valuedouble <= 9007199254740992.0) ||
        v->valuedouble != floor(v->valuedouble))
        return params_type_error(p, "seed", "an integer >= 0 (at most 2^53)", v);
    *seed = (uint64_t)v->valuedouble;
    return PTPB_OK;
}

static ptpb_status load_renderer(struct loader *L, struct params *root)
{
    const cJSON *v;
    struct renderer_settings *r = &L->s->renderer;
    static const char *const tungsten[] = {"output_file", "hdr_output_file", "overwrite_output_files",
        "adaptive_sampling", "stratified_sampler", "scene_bvh", "enable_resume_render",
        "checkpoint_interval", "spp_step", "output_directory", "resume_render_file",
        "variance_output_file", "output_buffers", NULL};
    TRY(get_object(root, "renderer", &v));
    struct params p;
    child_params(&p, root, "renderer", 0, v);
    TRY(params_int(&p, "spp", 64, 1, &r->spp));
    TRY(parse_seed(&p, &r->seed));
    TRY(params_int(&p, "threads", 0, 0, &r->threads));
    if (r->threads > PTPB_THREADS_MAX)
        return params_type_error(&p, "threads", "an integer in [0, 1024] (0 = all cores)", params_get(&p, "threads"));
    TRY(parse_timeout(&p, &r->timeout_s));
    accept_keys(&p, tungsten);
    params_warn_unused(&p);
    return PTPB_OK;
}

static ptpb_status load_transient(struct loader *L, struct params *root)
{
    const cJSON *v;
    struct transient_settings *t = &L->s->transient;
    t->enabled = 0, t->t_min_ns = 0, t->t_max_ns = 0, t->bins = 1, t->unwarp = 0;
    TRY(get_object(root, "transient", &v));
    if (!v)
        return PTPB_OK;
    struct params p;
    child_params(&p, root, "transient", 0, v);
    t->enabled = 1;
    TRY(params_double(&p, "t_min", 0.0, &t->t_min_ns));
    TRY(require_range(&p, "t_min", -LIMIT_TIME_NS, LIMIT_TIME_NS, "a time in ns in (-1e9, 1e9)"));
    if (!params_has(&p, "t_max"))
        return params_error(&p, "t_max", "missing (required in \"transient\", ns)");
    TRY(params_double(&p, "t_max", 0.0, &t->t_max_ns));
    TRY(require_range(&p, "t_max", -LIMIT_TIME_NS, LIMIT_TIME_NS, "a time in ns in (-1e9, 1e9)"));
    if (!(t->t_max_ns > t->t_min_ns)) {
        char what[64];
        snprintf(what, sizeof what, "a time in ns greater than t_min = %g", t->t_min_ns);
        return params_type_error(&p, "t_max", what, params_get(&p, "t_max"));
    }
    TRY(params_int(&p, "bins", 256, 1, &t->bins));
    if (!((t->t_max_ns - t->t_min_ns) / t->bins >= LIMIT_BIN_NS_MIN)) {
        char what[128];
        snprintf(what, sizeof what, "at most %.6g bins (a bin of (t_max - t_min) / bins must be >= 1e-9 ns)",
                 floor((t->t_max_ns - t->t_min_ns) / LIMIT_BIN_NS_MIN));
        return params_type_error(&p, "bins", what, params_get(&p, "bins"));
    }
    TRY(params_bool(&p, "unwarp", 0, &t->unwarp));
    params_warn_unused(&p);
    return PTPB_OK;
}

/* ---------------------------------------------------------------- reading and parsing */

/* The whole file into *out (NUL-terminated; *len its length). Regular files larger than
 * LIMIT_SCENE_FILE_BYTES are refused before reading; other files (pipes, devices) are read
 * up to the bound and refused if they deliver more; directories are refused. */
static ptpb_status read_text(const char *path, char **out, size_t *out_len)
{
    FILE *f = fopen(path, "rb");
    size_t cap = 1 << 16, len = 0, limit = LIMIT_SCENE_FILE_BYTES;
    char *buf = NULL;
    struct stat sb;
    if (!f)
        return error_set(PTPB_ERR_IO, "%s: cannot read scene: %s", path, strerror(errno));
    int have_stat = fstat(fileno(f), &sb) == 0;
    if (have_stat && S_ISDIR(sb.st_mode)) {
        fclose(f);
        return error_set(PTPB_ERR_ARGUMENT, "%s: cannot read scene: is a directory, not a file", path);
    }
    if (have_stat && S_ISREG(sb.st_mode) && (unsigned long long)sb.st_size > limit) {
        fclose(f);
        return error_set(PTPB_ERR_SCENE, "%s: the scene file is %.1f MiB, above the limit of %zu MiB", path,
                         (double)sb.st_size / 1048576.0, limit >> 20);
    }
    for (;;) {
        char *nb = realloc(buf, cap + 1);
        if (!nb) {
            free(buf);
            fclose(f);
            return error_set(PTPB_ERR_MEMORY, "%s: out of memory reading the scene", path);
        }
        buf = nb;
        len += fread(buf + len, 1, cap - len, f);
        if (len < cap || len > limit)
            break;
        cap = cap * 2 > limit ? limit + 1 : cap * 2;
    }
    int err = ferror(f) ? errno : 0;
    fclose(f);
    if (err || len > limit) {
        free(buf);
        if (err)
            return error_set(PTPB_ERR_IO, "%s: cannot read scene: %s", path, strerror(err));
        return error_set(PTPB_ERR_SCENE, "%s: the scene is larger than the limit of %zu MiB (not a regular file?)",
                         path, limit >> 20);
    }
    buf[len] = 0;
    *out = buf;
    *out_len = len;
    return PTPB_OK;
}

/* Line and column (from 1) of pos in text. */
static void line_col(const char *text, const char *pos, int *line, int *col)
{
    *line = 1, *col = 1;
    for (const char *c = text; c < pos && *c; c++) {
        if (*c == '\n')
            ++*line, *col = 1;
        else
            ++*col;
    }
}

/* Depth of [ and { open at pos (outside strings): cJSON refuses depths beyond its
 * CJSON_NESTING_LIMIT with a plain failure, which syntax_error then names. */
static int nesting_at(const char *text, const char *pos)
{
    int depth = 0, in_string = 0;
    for (const char *c = text; c < pos && *c; c++) {
        if (in_string) {
            if (*c == '\\' && c[1])
                c++;
            else if (*c == '"')
                in_string = 0;
        } else if (*c == '"') {
            in_string = 1;
        } else if (*c == '[' || *c == '{') {
            depth++;
        } else if ((*c == ']' || *c == '}') && depth > 0) {
            depth--;
        }
    }
    return depth;
}

/* "file:line:col: syntax error near '...'" for a parse that stopped at pos; the snippet
 * is the stretch of pos's line around it (cJSON often stops just past the culprit). */
static ptpb_status syntax_error(const char *path, const char *text, const char *pos)
{
    int line, col;
    const char *line_start = pos, *end = pos;
    char near[40];
    line_col(text, pos, &line, &col);
    while (line_start > text && line_start[-1] != '\n')
        line_start--;
    if (nesting_at(text, pos) >= CJSON_NESTING_LIMIT)
        return error_set(PTPB_ERR_SYNTAX, "%s:%d:%d: arrays and objects nested deeper than %d levels (the JSON "
                         "parser's limit)", path, line, col, CJSON_NESTING_LIMIT);
    const char *from = pos - line_start > 16 ? pos - 16 : line_start;
    while (from < pos && (*from == ' ' || *from == '\t'))
        from++;
    while (*end && *end != '\n' && *end != '\r' && end - pos < 16)
        end++;
    snprintf(near, sizeof near, "%.*s", (int)(end - from), from);
    for (char *c = near; *c; c++) /* no control character reaches the terminal */
        if ((unsigned char)*c < 0x20 || *c == 0x7f)
            *c = '?';
    const char *rest = pos;
    while (*rest == ' ' || *rest == '\t' || *rest == '\n' || *rest == '\r')
        rest++;
    const char *eof = *rest ? "" : " (unexpected end of file)";
    if (!near[0])
        return error_set(PTPB_ERR_SYNTAX, "%s:%d:%d: syntax error%s", path, line, col, eof);
    return error_set(PTPB_ERR_SYNTAX, "%s:%d:%d: syntax error near '%s'%s", path, line, col, near, eof);
}

/* Parse text (a scene; errors name `path`) into *root. */
static ptpb_status parse_text(const char *path, const char *text, cJSON **root)
{
    const char *end = NULL;
    const char *start = strncmp(text, "\xEF\xBB\xBF", 3) == 0 ? text + 3 : text; /* UTF-8 BOM */
    *root = cJSON_ParseWithOpts(start, &end, 1);
    ptpb_status st = PTPB_OK;
    if (!*root)
        st = syntax_error(path, start, end ? end : start);
    else if (!cJSON_IsObject(*root))
        st = error_set(PTPB_ERR_SCENE, "%s: expected a JSON object at the top level", path);
    if (st != PTPB_OK) {
        cJSON_Delete(*root);
        *root = NULL;
    }
    return st;
}

static ptpb_status parse_file(const char *path, cJSON **root)
{
    char *text = NULL;
    size_t len = 0;
    TRY(read_text(path, &text, &len));
    const char *nul = memchr(text, 0, len);
    if (nul) {
        int line, col;
        line_col(text, nul, &line, &col);
        free(text);
        return error_set(PTPB_ERR_SYNTAX, "%s:%d:%d: a NUL byte (the scene must be JSON text)", path, line, col);
    }
    ptpb_status st = parse_text(path, text, root);
    free(text);
    return st;
}

/* ---------------------------------------------------------------- --set overrides */

#define OVERRIDE_MAX_SEGS 32

/* "a.b[3].c" -> segments a, b, 3, c (in buf); returns the count, -1 if malformed: an empty
 * name, a '[' not closed by ']' right after its digits, a ']' without its '[', or anything
 * but '.', '[' or the end after a ']'. */
static int split_key(const char *key, size_t len, char *buf, char **seg)
{
    size_t o = 0, i = 0;
    int n = 0;
    if (len && key[0] == '[')
        return -1; /* the scene is an object: the path starts with a name */
    while (i < len) {
        if (n == OVERRIDE_MAX_SEGS)
            return -1;
        seg[n++] = buf + o;
        if (key[i] == '[') {
            size_t d = ++i;
            while (i < len && key[i] >= '0' && key[i] <= '9')
                buf[o++] = key[i++];
            if (i == d || i == len || key[i] != ']')
                return -1;
            i++;
        } else {
            size_t start = i;
            while (i < len && key[i] != '.' && key[i] != '[' && key[i] != ']')
                buf[o++] = key[i++];
            if (i == start || (i < len && key[i] == ']'))
                return -1;
        }
        buf[o++] = 0;
        if (i < len && key[i] == '.') {
            if (++i == len || key[i] == '[')
                return -1; /* a trailing '.', or ".[" */
        } else if (i < len && key[i] != '[') {
            return -1;
        }
    }
    return n;
}

static int parse_index(const char *s, int size)
{
    char *end;
    long v = strtol(s, &end, 10);
    if (*end || end == s || v < 0 || v >= size)
        return -1;
    return (int)v;
}

/* The error for a path whose first n segments lead to v, neither object nor array. */
static ptpb_status not_a_container(const char *key, char **seg, int n, const cJSON *v)
{
    char prefix[512], text[64];
    size_t len = 0;
    prefix[0] = 0;
    for (int i = 0; i < n && len + 1 < sizeof prefix; i++)
        len += (size_t)snprintf(prefix + len, sizeof prefix - len, "%s%s", i ? "." : "", seg[i]);
    char *printed = cJSON_PrintUnformatted(v);
    snprintf(text, sizeof text, "%.60s", printed ? printed : "?");
    free(printed);
    return error_set(PTPB_ERR_ARGUMENT, "--set %s: %s is %s, not an object or array", key, prefix, text);
}

static ptpb_status out_of_range(const char *key, const char *index, const cJSON *array)
{
    return error_set(PTPB_ERR_ARGUMENT, "--set %s: index \"%s\" out of range (the array has %d elements)", key,
                     index, cJSON_GetArraySize(array));
}

/* Walk to the parent of the last segment, creating missing objects on the way. */
static ptpb_status override_walk(cJSON *root, char **seg, int n, const char *key, cJSON **parent)
{
    cJSON *cur = root;
    for (int i = 0; i < n - 1; i++) {
        cJSON *next;
        if (cJSON_IsObject(cur)) {
            next = cJSON_GetObjectItemCaseSensitive(cur, seg[i]);
            if (!next)
                next = cJSON_AddObjectToObject(cur, seg[i]);
            if (!next)
                return error_set(PTPB_ERR_MEMORY, "--set %s: out of memory", key);
        } else if (cJSON_IsArray(cur)) {
            int idx = parse_index(seg[i], cJSON_GetArraySize(cur));
            if (idx < 0)
                return out_of_range(key, seg[i], cur);
            next = cJSON_GetArrayItem(cur, idx);
        } else {
            return not_a_container(key, seg, i, cur);
        }
        cur = next;
    }
    if (!cJSON_IsObject(cur) && !cJSON_IsArray(cur))
        return not_a_container(key, seg, n - 1, cur);
    if (cJSON_IsArray(cur) && parse_index(seg[n - 1], cJSON_GetArraySize(cur)) < 0)
        return out_of_range(key, seg[n - 1], cur);
    *parent = cur;
    return PTPB_OK;
}

/* Store value (owned) as the last segment of parent (checked by override_walk). */
static ptpb_status override_store(cJSON *parent, const char *last, cJSON *value, const char *key)
{
    cJSON_bool ok;
    if (cJSON_IsArray(parent))
        ok = cJSON_ReplaceItemInArray(parent, parse_index(last, cJSON_GetArraySize(parent)), value);
    else if (cJSON_GetObjectItemCaseSensitive(parent, last))
        ok = cJSON_ReplaceItemInObjectCaseSensitive(parent, last, value);
    else
        ok = cJSON_AddItemToObject(parent, last, value);
    if (!ok) {
        cJSON_Delete(value);
        return error_set(PTPB_ERR_MEMORY, "--set %s: out of memory", key);
    }
    return PTPB_OK;
}

static ptpb_status apply_override(cJSON *root, const char *arg)
{
    const char *eq = arg ? strchr(arg, '=') : NULL;
    char key[512], buf[512], *seg[OVERRIDE_MAX_SEGS];
    if (!eq || eq == arg || (size_t)(eq - arg) >= sizeof key)
        return error_set(PTPB_ERR_ARGUMENT, "--set %s: expected key.path=value", arg ? arg : "(null)");
    memcpy(key, arg, (size_t)(eq - arg));
    key[eq - arg] = 0;
    int n = split_key(key, strlen(key), buf, seg);
    if (n <= 0)
        return error_set(PTPB_ERR_ARGUMENT, "--set %s: malformed key path (use a.b.c or a[3].b)", key);
    cJSON *parent = NULL, *value = cJSON_ParseWithOpts(eq + 1, NULL, 1);
    if (!value)
        value = cJSON_CreateString(eq + 1);
    if (!value)
        return error_set(PTPB_ERR_MEMORY, "--set %s: out of memory", key);
    ptpb_status st = override_walk(root, seg, n, key, &parent);
    if (st != PTPB_OK) {
        cJSON_Delete(value);
        return st;
    }
    return override_store(parent, seg[n - 1], value, key);
}

/* ---------------------------------------------------------------- the scene */

static char *dir_of(const char *path)
{
    const char *slash = strrchr(path, '/');
    size_t n = slash ? (size_t)(slash - path) : 0;
    if (slash && n == 0)
        n = 1; /* "/x.json" -> "/" */
    char *d = malloc(n + 1);
    if (d) {
        memcpy(d, path, n);
        d[n] = 0;
    }
    return d;
}

static ptpb_status interpret(struct loader *L)
{
    struct params root;
    const cJSON *prims;
    int n_prims;
    static const char *const top[] = {"media", "bsdfs", "primitives", "camera", "integrator",
                                      "renderer", "transient", NULL};
    params_init(&root, L->s->root, L->file, "");
    TRY(get_array(&root, "primitives", &prims, &n_prims));
    TRY(load_media(L, &root));
    TRY(load_bsdfs(L, &root, n_prims));
    TRY(load_primitives(L, prims, n_prims));
    TRY(load_camera(L, &root));
    TRY(load_integrator(L, &root));
    TRY(load_renderer(L, &root));
    TRY(load_transient(L, &root));
    accept_keys(&root, top);
    params_warn_unused(&root);
    if (L->s->n_lights == 0)
        warn("%s: the scene has no light (it renders black)", L->file);
    TRY(scene_finalize(L->s));
    if (L->s->camera.nlos)
        TRY(nlos_setup(L->s));
    scene_parse_fn parse = NULL;
    L->methods->find(L->s->integrator.type, NULL, &parse);
    return parse ? parse(L->s, &L->s->integrator.settings) : PTPB_OK;
}

static ptpb_status load(const struct scene_source *src, const char *const *overrides, int n_overrides,
                        const struct scene_methods *methods, struct ptpb_scene *s)
{
    const char *path = src->path;
    s->path = strdup(path);
    s->dir = src->text ? strdup(src->base_dir ? src->base_dir : "") : dir_of(path);
    if (!s->path || !s->dir)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", path);
    TRY(src->text ? parse_text(path, src->text, &s->root) : parse_file(path, &s->root));
    for (int i = 0; i < n_overrides; i++)
        TRY(apply_override(s->root, overrides[i]));
    struct loader L = {s, methods, s->path, 0, -1, src->allow_outside};
    return interpret(&L);
}

ptpb_status scene_load(const struct scene_source *src, const char *const *overrides, int n_overrides,
                       FILE *warn_stream, const struct scene_methods *methods, ptpb_scene **out)
{
    const char *path = src->path;
    if (out)
        *out = NULL;
    if (!path || !out || !methods || n_overrides < 0 || (n_overrides > 0 && !overrides))
        return error_set(PTPB_ERR_ARGUMENT, "ptpb_scene_load: bad arguments");
    struct ptpb_scene *s = calloc(1, sizeof *s);
    if (!s)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", path);
    s->camera.medium = -1;
    warn_set_stream(warn_stream);
    ptpb_status st = load(src, overrides, n_overrides, methods, s);
    warn_set_stream(NULL); /* the caller's stream may close after this call */
    if (st != PTPB_OK) {
        ptpb_scene_destroy(s);
        return st;
    }
    *out = s;
    return PTPB_OK;
}

void ptpb_load_options_default(ptpb_load_options *opts)
{
    memset(opts, 0, sizeof *opts);
}
