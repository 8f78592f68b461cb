/* vec.h - 3-vectors, orthonormal frames and bounding boxes (double precision).
 * All static inline; no rendering policy. */
#ifndef PTPB_CORE_VEC_H
#define PTPB_CORE_VEC_H

#include <math.h>

#define PTPB_PI 3.14159265358979323846
#define PTPB_INV_PI 0.31830988618379067154
#define PTPB_INV_4PI 0.07957747154594767280

typedef struct vec3 {
    double x, y, z;
} vec3;

static inline vec3 v3(double x, double y, double z) { vec3 r = {x, y, z}; return r; }
static inline vec3 v3_add(vec3 a, vec3 b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline vec3 v3_sub(vec3 a, vec3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline vec3 v3_mul(vec3 a, vec3 b) { return v3(a.x * b.x, a.y * b.y, a.z * b.z); }
static inline vec3 v3_scale(vec3 a, double s) { return v3(a.x * s, a.y * s, a.z * s); }
static inline vec3 v3_neg(vec3 a) { return v3(-a.x, -a.y, -a.z); }
static inline vec3 v3_madd(vec3 a, vec3 b, double s) { return v3(a.x + b.x * s, a.y + b.y * s, a.z + b.z * s); }
static inline double v3_dot(vec3 a, vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline vec3 v3_cross(vec3 a, vec3 b)
{
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline double v3_length2(vec3 a) { return v3_dot(a, a); }
static inline double v3_length(vec3 a) { return sqrt(v3_dot(a, a)); }
static inline vec3 v3_normalize(vec3 a)
{
    double l = v3_length(a);
    return l > 0 ? v3_scale(a, 1.0 / l) : a;
}
static inline double v3_max_comp(vec3 a) { return fmax(a.x, fmax(a.y, a.z)); }
static inline vec3 v3_min(vec3 a, vec3 b) { return v3(fmin(a.x, b.x), fmin(a.y, b.y), fmin(a.z, b.z)); }
static inline vec3 v3_max(vec3 a, vec3 b) { return v3(fmax(a.x, b.x), fmax(a.y, b.y), fmax(a.z, b.z)); }

/* An orthonormal frame whose z axis is n (Duff et al. 2017, branchless). */
typedef struct frame {
    vec3 s, t, n;
} frame;

static inline frame frame_from_normal(vec3 n)
{
    double sign = copysign(1.0, n.z);
    double a = -1.0 / (sign + n.z);
    double b = n.x * n.y * a;
    frame f;
    f.s = v3(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    f.t = v3(b, sign + n.y * n.y * a, -n.y);
    f.n = n;
    return f;
}
static inline vec3 frame_to_world(const frame *f, vec3 l)
{
    return v3_add(v3_add(v3_scale(f->s, l.x), v3_scale(f->t, l.y)), v3_scale(f->n, l.z));
}
static inline vec3 frame_to_local(const frame *f, vec3 w)
{
    return v3(v3_dot(w, f->s), v3_dot(w, f->t), v3_dot(w, f->n));
}

typedef struct bbox {
    vec3 lo, hi;
} bbox;

static inline bbox bbox_empty(void)
{
    bbox b = {v3(INFINITY, INFINITY, INFINITY), v3(-INFINITY, -INFINITY, -INFINITY)};
    return b;
}
static inline bbox bbox_grow(bbox b, vec3 p)
{
    b.lo = v3_min(b.lo, p);
    b.hi = v3_max(b.hi, p);
    return b;
}
static inline bbox bbox_union(bbox a, bbox b)
{
    a.lo = v3_min(a.lo, b.lo);
    a.hi = v3_max(a.hi, b.hi);
    return a;
}
static inline double bbox_diagonal(bbox b)
{
    return b.hi.x >= b.lo.x ? v3_length(v3_sub(b.hi, b.lo)) : 0.0;
}

/* A 4x4 affine transform, row-major, applied to column vectors: p' = M p. */
typedef struct mat4 {
    double m[4][4];
} mat4;

static inline mat4 mat4_identity(void)
{
    mat4 r = {{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}};
    return r;
}
static inline mat4 mat4_mul(mat4 a, mat4 b)
{
    mat4 r;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            double s = 0;
            for (int k = 0; k < 4; k++)
                s += a.m[i][k] * b.m[k][j];
            r.m[i][j] = s;
        }
    return r;
}
static inline vec3 mat4_point(const mat4 *a, vec3 p)
{
    return v3(a->m[0][0] * p.x + a->m[0][1] * p.y + a->m[0][2] * p.z + a->m[0][3],
              a->m[1][0] * p.x + a->m[1][1] * p.y + a->m[1][2] * p.z + a->m[1][3],
              a->m[2][0] * p.x + a->m[2][1] * p.y + a->m[2][2] * p.z + a->m[2][3]);
}
static inline vec3 mat4_vector(const mat4 *a, vec3 v)
{
    return v3(a->m[0][0] * v.x + a->m[0][1] * v.y + a->m[0][2] * v.z,
              a->m[1][0] * v.x + a->m[1][1] * v.y + a->m[1][2] * v.z,
              a->m[2][0] * v.x + a->m[2][1] * v.y + a->m[2][2] * v.z);
}

#endif
