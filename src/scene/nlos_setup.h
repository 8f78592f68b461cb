/* nlos_setup.h - the nlos camera (camera/nlos.h) against the scene: its keys, read once by
 * the loader, and the sensor points and laser spots found on the scene's surfaces once the
 * geometry is built. */
#ifndef PTPB_SCENE_NLOS_SETUP_H
#define PTPB_SCENE_NLOS_SETUP_H

#include "ptpb.h"

struct params;
struct ptpb_scene;
struct nlos_camera;

/* The keys of the "camera" object p of type "nlos" (medium: the resolved index of its
 * "medium" key). *out malloc'ed (the scene owns it, nlos_camera_destroy); errors name the
 * file and the JSON path (PTPB_ERR_SCENE). */
ptpb_status nlos_parse(struct params *p, int medium, struct nlos_camera **out);
/* After scene_finalize: every sensor point must be the first surface seen from
 * sensor_origin and from laser_origin (confocal) within NLOS_TOLERANCE_M, on a lambert
 * BSDF, else a scene error naming camera.grid (or camera.laser_point / laser_origin).
 * Fills the per-point arrays and the laser light(s): s->lights[0] is the laser (the
 * loader adds it; confocal: sensor point 0's spot), confocal spots in nlos->spots. */
ptpb_status nlos_setup(struct ptpb_scene *s);

#define NLOS_TOLERANCE_M 1e-3

#endif
