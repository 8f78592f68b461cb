/* scene.h - everything a render needs, owned by one struct ptpb_scene: media, BSDFs,
 * shapes (with the Embree geometry built over them), lights, camera, transient window,
 * integrator and renderer settings, and the effective JSON (after --set overrides) that
 * goes into every output's metadata. Loaded by scene_load (loader.c). */
#ifndef PTPB_SCENE_SCENE_H
#define PTPB_SCENE_SCENE_H

#include <cjson/cJSON.h>

#include "camera/camera.h"
#include "film/film.h"
#include "geometry/geometry.h"
#include "geometry/shape.h"
#include "lights/light.h"
#include "materials/bsdf.h"
#include "media/medium.h"

struct integrator_settings {
    char type[48];        /* "transient_path_tracer", ... */
    int max_bounces;      /* scattering events (surface or medium) per path; 1 = single */
    int rr_depth;         /* Russian roulette starts after this many events */
    const cJSON *json;    /* the integrator object (borrowed from root) for method keys */
    void *settings;       /* the method's settings, parsed once at load by its
                             integrator_desc.parse (owned, free()); NULL if it has none */
};

struct renderer_settings {
    int spp;
    uint64_t seed;
    int threads;          /* 0 = all cores */
    double timeout_s;     /* 0 = none */
};

struct ptpb_scene {
    char *path;           /* the scene file as given */
    char *dir;            /* its directory, for relative paths */
    struct medium *media;
    int n_media;
    struct bsdf *bsdfs;
    int n_bsdfs;
    struct shape *shapes;
    int n_shapes;
    struct light *lights;
    int n_lights;
    double *light_cdf;    /* n_lights + 1, proportional to power */
    struct camera camera;
    struct transient_settings transient;
    struct integrator_settings integrator;
    struct renderer_settings renderer;
    struct geometry *geometry;
    bbox bounds;          /* of the shapes, lights and camera */
    cJSON *root;          /* the effective scene JSON, owned */
};

/* Build light_cdf and bounds after loading (called by the loader). */
ptpb_status scene_finalize(struct ptpb_scene *s);
/* Pick a light proportionally to power; *pmf its probability. -1 if none. */
int scene_pick_light(const struct ptpb_scene *s, double u, double *pmf);
double scene_light_pmf(const struct ptpb_scene *s, int light);

#endif
