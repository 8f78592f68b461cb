/* test_camera.c - the pinhole camera's conventions: right = cross(forward, up), column 0
 * looks towards -right, row 0 is the top, fov spans the image width; and a render-level
 * check that a light on the right lights the right of the image. */
#include <math.h>

#include "camera/camera.h"
#include "check.h"
#include "physics_util.h"

int main(void)
{
    struct camera c = {0};
    c.width = 40;
    c.height = 20;
    c.fov_deg = 90;
    camera_setup(&c, v3(0, 0, 0), v3(0, 0, -1), v3(0, 1, 0));
    CHECK_NEAR(c.right.x, 1, 1e-15);
    CHECK_NEAR(c.up.y, 1, 1e-15);
    vec3 tl = camera_ray_dir(&c, 0, 0, 0, 0), br = camera_ray_dir(&c, 39, 19, 1, 1);
    CHECK(tl.x < 0 && tl.y > 0 && br.x > 0 && br.y < 0);
    /* fov 90 across the width: the left edge is at 45 degrees, the top at atan(1/2) */
    CHECK_NEAR(tl.x / -tl.z, -1.0, 1e-12);
    CHECK_NEAR(tl.y / -tl.z, 0.5, 1e-12);
    vec3 centre = camera_ray_dir(&c, 20, 10, 0, 0);
    CHECK_NEAR(centre.z, -1.0, 1e-12);

    /* a plane below the camera, a light to the right (+x): the right half is brighter */
    ptpb_scene *s = phys_load(
        "{\"bsdfs\": [{\"name\": \"w\", \"type\": \"lambert\", \"albedo\": 0.5}],"
        " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"w\", \"transform\": {\"scale\": 10}},"
        "  {\"type\": \"point\", \"position\": [1.5, 0.5, 0], \"emission\": 1}],"
        " \"camera\": {\"resolution\": [8, 4], \"fov\": 60,"
        "  \"transform\": {\"position\": [0, 2, 0.01], \"look_at\": [0, 0, 0], \"up\": [0, 0, -1]}},"
        " \"renderer\": {\"spp\": 4}}",
        NULL, 0);
    ptpb_render_options o;
    ptpb_render_options_default(&o);
    o.quiet = 1;
    ptpb_film *f;
    CHECK(ptpb_render(s, &o, &f) == PTPB_OK);
    const double *st = ptpb_film_steady(f);
    double left = 0, right = 0;
    for (int y = 0; y < 4; y++)
        for (int x = 0; x < 8; x++)
            *(x < 4 ? &left : &right) += st[3 * (y * 8 + x) + 1];
    CHECK(right > 2 * left);
    ptpb_film_destroy(f);
    ptpb_scene_destroy(s);
    return check_summary("test_camera");
}
