/* nee.h - next-event estimation from a diffuse surface vertex, shared by the reference
 * path tracer (path_tracer.c) and the camera paths of the photon methods (camera_path.c).
 *
 * One light picked by power, one point on it (light_sample_from), a shadow ray that
 * passes null boundaries and carries the media's transmittance and optical path length
 * (transport_shadow). With mis, an area light's sample is weighted against BSDF sampling
 * at the vertex by the power heuristic, for tracers that also continue from the vertex
 * by BSDF sampling and add the emitters they hit (the path tracer); without, the weight
 * is 1, for camera paths that end at the vertex (the photon methods: NEE is then the
 * only technique for direct light there). Delta lights (point, spot) always weigh 1. */
#ifndef PTPB_INTEGRATORS_NEE_H
#define PTPB_INTEGRATORS_NEE_H

#include "core/rng.h"
#include "core/spectrum.h"
#include "core/vec.h"
#include "scene/transport.h"

struct ptpb_scene;
struct bsdf;

/* A non-specular surface vertex of a camera path. */
struct nee_vertex {
    vec3 x, n, wo;        /* point, geometric normal, unit direction towards the camera */
    const struct bsdf *b; /* its (non-delta) BSDF */
    struct region reg;    /* the region on wo's side, where the shadow ray starts */
    rgb beta;             /* camera throughput up to x */
    int mis;              /* 1: MIS weight against BSDF sampling (area lights) */
};

/* What one light sample adds: v = beta f cos Li Tr w / pmf, arriving opl metres (optical
 * path length x -> light, eta times length per region) after leaving the light. */
struct nee_contrib {
    rgb v;
    double opl;
    int light;
};

/* Samples one light from x with four numbers of r (always four, whatever happens).
 * Returns 1 and fills *out when the light is unoccluded and contributes, else 0.
 * Thread safe (reads the scene only). */
int nee_surface(const struct ptpb_scene *s, const struct nee_vertex *x, rng *r, struct nee_contrib *out);

#endif
