/* transport.h - light-transport pieces shared by the integrators and the photon tracer
 * (scene level, so photons/ need not reach up into integrators/): the region a ray
 * travels through (medium + index of refraction for time of flight), crossing surfaces,
 * ray offsets, and shadow rays that pass null boundaries while accumulating
 * transmittance and optical path length. */
#ifndef PTPB_SCENE_TRANSPORT_H
#define PTPB_SCENE_TRANSPORT_H

#include "core/rng.h"
#include "core/spectrum.h"
#include "core/vec.h"

struct ptpb_scene;
struct shape;

struct region {
    int medium;  /* index into scene media, -1 = vacuum */
    double eta;  /* index of refraction for time of flight: a segment of length l takes
                    eta * l / c */
};

/* eta of a medium (1 for vacuum). */
double region_medium_eta(const struct ptpb_scene *s, int medium);
/* The region a ray enters when it crosses shape sh (entering = it goes to the back side
 * of the front normal). Dielectrics: inside travels at the dielectric's ior. */
void region_cross(const struct ptpb_scene *s, const struct shape *sh, int entering, struct region *r);
/* A point just off the surface at p (normal n) on the side that dir points to. */
vec3 offset_origin(vec3 p, vec3 n, vec3 dir);
/* A shadow ray: from x along the unit direction wi, distance dist, starting in region
 * reg; r draws the grid media's ratio tracking (homogeneous media draw nothing). */
struct shadow_ray {
    vec3 x, wi;
    double dist;
    struct region reg;
    rng *r;
};
/* Transmittance (an unbiased estimate in grid media) and optical path length (metres)
 * along x + t wi, t in [0, dist), through null boundaries (which may switch the region).
 * Returns 0 if an opaque surface blocks. */
int transport_shadow(const struct ptpb_scene *s, const struct shadow_ray *sr, rgb *tr, double *opl);
/* Russian roulette for a path (camera or light) after `events` scattering events with
 * weight beta: before rr_depth events it always survives (factor 1, no random number);
 * then it survives with q = min(0.95, max channel of beta). Returns the factor 1/q that
 * the survivor's weight takes, or 0 if the path ends. */
double russian_roulette(int events, int rr_depth, rgb beta, rng *r);

#endif
