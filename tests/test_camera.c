/* test_camera.c - the pinhole camera's conventions: right = cross(forward, up), column 0
 * looks towards -right, row 0 is the top, fov spans the image width; camera_raster
 * inverts camera_ray_dir and rejects directions behind or outside; camera_pdf_dir is a
 * density over the sphere (integrates to 1) equal to the Jacobian of the image-plane
 * sampling; and a render-level check that a light on the right lights the right of the
 * image. */
#include <math.h>

#include "camera/camera.h"
#include "check.h"
#include "core/rng.h"
#include "core/sampling.h"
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

    /* camera_raster is the inverse of camera_ray_dir, on a tilted camera */
    struct camera t = {0};
    t.width = 7;
    t.height = 5;
    t.fov_deg = 70;
    camera_setup(&t, v3(0.3, -0.2, 1.0), v3(1.0, 0.4, -0.5), v3(0.1, 1, 0));
    double worst = 0;
    int inside = 1;
    for (int k = 0; k < 200; k++) {
        int px = k % 7, py = (k / 7) % 5;
        double u = (k * 0.618034) - floor(k * 0.618034), v = (k * 0.414214) - floor(k * 0.414214), fx, fy;
        vec3 d = camera_ray_dir(&t, px, py, u, v);
        inside &= camera_raster(&t, d, &fx, &fy);
        worst = fmax(worst, fmax(fabs(fx - (px + u)), fabs(fy - (py + v))));
        /* any positive multiple of d names the same point */
        double gx, gy;
        inside &= camera_raster(&t, v3_scale(d, 3.5), &gx, &gy) && fabs(gx - fx) < 1e-12 && fabs(gy - fy) < 1e-12;
    }
    CHECK(inside);
    CHECK(worst < 1e-10);
    double fx, fy;
    CHECK(!camera_raster(&t, v3_neg(t.forward), &fx, &fy));                       /* behind */
    CHECK(!camera_raster(&t, v3_normalize(v3_add(t.forward, v3_scale(t.right, 2 * t.tan_half_x))), &fx, &fy));
    CHECK(camera_pdf_dir(&t, v3_neg(t.forward)) == 0);
    /* the density on the axis is 1 / A (A = the image's area at unit distance), and the
     * density integrates to 1 over the sphere (uniform directions, 400k samples: the
     * estimate's relative standard error is about sqrt(4 pi A / N) < 0.5%) */
    CHECK_NEAR(camera_pdf_dir(&t, t.forward), 1.0 / (4 * t.tan_half_x * t.tan_half_y), 1e-12);
    rng r = rng_make(5, 0, 0);
    int n = 400000;
    double sum = 0, sum2 = 0;
    for (int k = 0; k < n; k++) {
        double p = camera_pdf_dir(&t, sample_uniform_sphere(rng_uniform(&r), rng_uniform(&r))) * 4 * PTPB_PI;
        sum += p, sum2 += p * p;
    }
    double mean = sum / n, se = sqrt((sum2 / n - mean * mean) / (n - 1));
    printf("camera_pdf_dir over the sphere: %.5f +- %.5f\n", mean, se);
    CHECK_NEAR(mean, 1.0, 5 * se);
    /* Jacobian: a small patch of the image (du dv, in image units at unit distance) maps
     * to a solid angle pdf^-1 du dv / A */
    vec3 c0 = camera_ray_dir(&t, 5, 1, 0.25, 0.75), cx = camera_ray_dir(&t, 5, 1, 0.2501, 0.75),
         cy = camera_ray_dir(&t, 5, 1, 0.25, 0.7501);
    double omega = v3_length(v3_cross(v3_sub(cx, c0), v3_sub(cy, c0)));
    double frac = (0.0001 / t.width) * (0.0001 / t.height); /* the patch's share of the image */
    CHECK_NEAR(camera_pdf_dir(&t, c0) * omega / frac, 1.0, 1e-3);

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
