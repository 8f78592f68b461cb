/* camera.c - pinhole camera basis and primary ray directions. */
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
