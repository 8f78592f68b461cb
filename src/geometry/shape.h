/* shape.h - primitives of a scene in world space: quad (unit square in the local xz
 * plane, normal +y), sphere (unit radius; radius = largest scale component), cube (unit,
 * [-0.5, 0.5]^3) and triangle mesh (OBJ, PLY, ... through assimp). Every shape is stored
 * with its world-space triangles (spheres: centre and radius, intersected analytically)
 * so the Embree bridge and area-light sampling read one representation. */
#ifndef PTPB_GEOMETRY_SHAPE_H
#define PTPB_GEOMETRY_SHAPE_H

#include <stdint.h>

#include "core/vec.h"
#include "ptpb.h"

enum shape_type { SHAPE_QUAD, SHAPE_SPHERE, SHAPE_CUBE, SHAPE_MESH };

struct shape {
    enum shape_type type;
    char name[64];
    mat4 xform;      /* local -> world */
    int bsdf;        /* index into the scene's bsdfs */
    int int_medium;  /* medium index inside (-1 = vacuum) */
    int ext_medium;  /* medium index outside (-1 = vacuum) */
    int has_media;   /* 0: neither key given; crossing leaves the medium unchanged */
    int light;       /* index of its area light, -1 if not an emitter */

    /* sphere (world space) */
    vec3 center;
    double radius;

    /* triangles (world space; quad: 2, cube: 12, mesh: any). Winding is counter-clockwise
     * seen from the front: the normal cross(v1 - v0, v2 - v0) points outwards (+y for a
     * quad). */
    int n_verts, n_tris;
    float *verts;    /* 3 * n_verts */
    uint32_t *tris;  /* 3 * n_tris */
    double *tri_cdf; /* n_tris + 1 area CDF, for sampling points (emitters) */
    double area;     /* world-space surface area, m^2 */
};

/* Build the world-space data of a quad, sphere or cube from type and xform. */
ptpb_status shape_build_analytic(struct shape *s);
/* Load a triangle mesh file (all meshes of the file merged), apply xform. On failure the
 * error names the path. */
ptpb_status shape_load_mesh(struct shape *s, const char *path);
void shape_fini(struct shape *s);

/* Sample a point uniformly by area: position, unit outward normal, *pdf_area = 1/area. */
void shape_sample_point(const struct shape *s, double u1, double u2, double u3, vec3 *p, vec3 *n,
                        double *pdf_area);

#endif
