/* camera.c - pinhole camera basis, primary ray directions and their inverse (the image
 * point of a direction), and the directional density / importance of the pinhole. */
#include "camera/camera.h"

#include <math.h>

void camera_setup(struct camera *c, vec3 position, vec3 look_at, vec3 up)
{
    c->position = position;
    c->forward = v3_normalize(v3_sub(look_at, position));
    c->right = v3_normalize(v3_cross(c->forward, up));
    c->up = v3_cross(c->right, c->forward);
    c->tan_half_x = tan(0.5 * c->fov_deg * PTPB_PI / 180.0);
    c->tan_half_y = c->tan_half_x * (double)c->height / (double)c->width;
}

vec3 camera_ray_dir(const struct camera *c, int px, int py, double u, double v)
{
    double x = (2.0 * (px + u) / c->width - 1.0) * c->tan_half_x;
    double y = (1.0 - 2.0 * (py + v) / c->height) * c->tan_half_y;
    return v3_normalize(v3_add(c->forward, v3_add(v3_scale(c->right, x), v3_scale(c->up, y))));
}

int camera_raster(const struct camera *c, vec3 d, double *fx, double *fy)
{
    double z = v3_dot(d, c->forward);
    if (!(z > 0))
        return 0;
    double x = v3_dot(d, c->right) / (z * c->tan_half_x), y = v3_dot(d, c->up) / (z * c->tan_half_y);
    double px = 0.5 * (x + 1.0) * c->width, py = 0.5 * (1.0 - y) * c->height;
    if (!(px >= 0 && px < c->width && py >= 0 && py < c->height))
        return 0;
    *fx = px;
    *fy = py;
    return 1;
}

double camera_pdf_dir(const struct camera *c, vec3 d)
{
    double fx, fy;
    if (!camera_raster(c, d, &fx, &fy))
        return 0.0;
    double cos_t = v3_dot(d, c->forward) / v3_length(d);
    return 1.0 / (4.0 * c->tan_half_x * c->tan_half_y * cos_t * cos_t * cos_t);
}
