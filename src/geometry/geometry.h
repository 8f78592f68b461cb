/* geometry.h - the bridge to Embree 3, the only module that includes embree3: builds one
 * Embree scene from all shapes (triangles, refined in double; spheres as Embree user
 * geometry intersected in double) and answers closest-hit queries. Thread safe after
 * creation. */
#ifndef PTPB_GEOMETRY_GEOMETRY_H
#define PTPB_GEOMETRY_GEOMETRY_H

#include "core/vec.h"
#include "geometry/shape.h"
#include "ptpb.h"

struct geometry;

struct hit {
    double t;  /* distance along the (unit) ray direction, metres */
    vec3 p;    /* hit point */
    vec3 n;    /* unit geometric normal on the shape's front (outward) side */
    int shape; /* index into the shapes array */
    int prim;  /* triangle index (0 for spheres) */
};

/* Borrowed: shapes must outlive the geometry. */
ptpb_status geometry_create(const struct shape *shapes, int n_shapes, struct geometry **out);
void geometry_destroy(struct geometry *g);

/* Closest hit of o + t d with t in (tmin, tmax); d must be unit length. Returns 1 and
 * fills *h on a hit, 0 otherwise. */
int geometry_intersect(const struct geometry *g, vec3 o, vec3 d, double tmin, double tmax,
                       struct hit *h);

/* Bounding box of all shapes. */
bbox geometry_bounds(const struct geometry *g);

#endif
