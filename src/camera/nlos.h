/* nlos.h - the "nlos" camera: a non-line-of-sight capture on a relay wall.
 *
 * Sensor points are the cell centres of a grid on the wall (centre, unit axes u and v,
 * size in metres, resolution Sx x Sy); film pixel (x, y) is sensor point (u index x,
 * v index y), so the film is (Sx, Sy, T). Each pixel measures the radiance leaving its
 * wall point towards sensor_origin (a point measurement: no pixel footprint). The laser
 * is a light of kind LIGHT_LASER at its spot on the wall (lights/light.h): the pulse of
 * power laser_power from laser_origin, reflected by the wall's diffuse BSDF. "single":
 * one spot (laser_point) for every pixel; "confocal": pixel p's spot is its own sensor
 * point. The legs laser_origin -> spot and wall point -> sensor_origin are idealised:
 * with first_and_last_legs they add their optical length (eta of the front medium times
 * the distance) to the time, and nothing else (no attenuation, no scattering on them).
 *
 * The struct is filled in two steps: the loader parses the keys (scene/nlos_setup.c),
 * then nlos_setup finds every sensor point (and laser spot) on the scene's surfaces. */
#ifndef PTPB_CAMERA_NLOS_H
#define PTPB_CAMERA_NLOS_H

#include "core/vec.h"

struct light;

enum nlos_scan { NLOS_SINGLE, NLOS_CONFOCAL };

struct nlos_camera {
    enum nlos_scan scan;
    vec3 center, u, v;          /* grid centre and unit axes */
    double size[2];             /* metres along u, v */
    int res[2];                 /* Sx, Sy */
    vec3 laser_origin, sensor_origin;
    vec3 laser_point;           /* single: the spot as given */
    int legs;                   /* first_and_last_legs */
    double laser_power;         /* W */
    int medium;                 /* the medium at the wall's front (-1 vacuum) */
    /* per sensor point (pixel index y * Sx + x), set by nlos_setup */
    vec3 *points;               /* on the wall */
    vec3 *normals;              /* unit, facing sensor_origin */
    int *shapes;                /* the wall shape hit */
    double *dist;               /* |point - sensor_origin| */
    double *sensor_opl;         /* metres added to every time of the pixel (legs, else 0) */
    struct light *spots;        /* confocal: the pixel's laser light (Sx * Sy); single: NULL */
    vec3 spot, spot_normal;     /* single: the laser spot found on the wall */
};

/* The cell centre of sensor point (i, j), not yet projected on the wall. */
vec3 nlos_grid_point(const struct nlos_camera *n, int i, int j);
/* Frees the per-point arrays and the struct (NULL: no-op). */
void nlos_camera_destroy(struct nlos_camera *n);

#endif
