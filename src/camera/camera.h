/* camera.h - pinhole camera. Right-handed world: the image's right is
 * cross(forward, up), column 0 looks towards -right, row 0 is the top. fov is the full
 * horizontal angle (degrees). Box pixel filter: a sample is uniform in the pixel. */
#ifndef PTPB_CAMERA_CAMERA_H
#define PTPB_CAMERA_CAMERA_H

#include "core/vec.h"

struct nlos_camera;

struct camera {
    int width, height;
    double fov_deg;
    vec3 position, forward, right, up; /* orthonormal */
    double tan_half_x, tan_half_y;
    int medium; /* medium the camera sits in (-1 vacuum) */
    struct nlos_camera *nlos; /* type "nlos" (camera/nlos.h; owned); NULL: the pinhole */
};

/* Set up the basis from position, look_at and up; tan_half_* from fov and resolution. */
void camera_setup(struct camera *c, vec3 position, vec3 look_at, vec3 up);
/* Unit direction through image point (px + u, py + v), u, v in [0, 1). */
vec3 camera_ray_dir(const struct camera *c, int px, int py, double u, double v);

#endif
