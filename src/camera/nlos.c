/* nlos.c - the nlos camera's grid (see nlos.h). */
#include "camera/nlos.h"

#include <stdlib.h>

vec3 nlos_grid_point(const struct nlos_camera *n, int i, int j)
{
    double a = ((i + 0.5) / n->res[0] - 0.5) * n->size[0], b = ((j + 0.5) / n->res[1] - 0.5) * n->size[1];
    return v3_add(n->center, v3_add(v3_scale(n->u, a), v3_scale(n->v, b)));
}

void nlos_camera_destroy(struct nlos_camera *n)
{
    if (!n)
        return;
    free(n->points);
    free(n->normals);
    free(n->shapes);
    free(n->dist);
    free(n->sensor_opl);
    free(n->spots);
    free(n);
}
