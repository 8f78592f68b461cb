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
/* The image point (fx, fy) = (px + u, py + v) whose camera_ray_dir is the unit direction
 * d, the inverse of camera_ray_dir. Returns 0 (and leaves fx, fy) if d points behind the
 * camera or outside the image [0, width) x [0, height). */
int camera_raster(const struct camera *c, vec3 d, double *fx, double *fy);
/* Solid-angle density of the direction of a camera ray whose image point is uniform over
 * the whole image: 1 / (A cos^3 theta), A = 4 tan_half_x tan_half_y the image's area at
 * unit distance, theta the angle between d and forward; 0 outside the image. With the box
 * pixel filter this is also the pinhole's importance We(d) (per steradian, for the
 * pinhole's delta position): a light path that reaches the camera along -d adds
 * We(d) L to the pixel camera_raster names, as a sum over one light path per camera
 * sample (then divided by the pixel's sample count like any camera sample). */
double camera_pdf_dir(const struct camera *c, vec3 d);

#endif
