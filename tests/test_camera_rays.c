/* test_camera_rays.c - short camera rays ("camera_rays": "short") are unbiased: each
 * medium segment of a camera path gathers only up to a free flight drawn per segment and
 * weights what it finds by Tr(s) / P(flight > s); the path reaches the surface behind
 * with weight Tr / avg(Tr). In a chromatic medium (where that weight is not 1) with a
 * diffuse wall behind the light (surface photons gathered through the medium), the short
 * rays' image equals the long rays' within the noise (phys_compare_runs: per pixel, per
 * time bin, per channel and in total, |mean_short - mean_long| <= 5 sqrt(se_short^2 +
 * se_long^2) over independent runs), for the 1D kernel and the 2D kernel (exponential
 * footprint). The uniform
 * footprint with short rays is refused at load. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "physics_util.h"
#include "ptpb.h"

static const char *scene_fmt =
    "{\"media\": [{\"name\": \"m\", \"type\": \"homogeneous\", \"sigma_s\": [0.5, 0.8, 0.3],"
    " \"sigma_a\": [0.1, 0.05, 0.6], \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.3}}],"
    " \"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": 0.8}],"
    " \"primitives\": [{\"type\": \"point\", \"position\": [0.3, 0.1, 1.2], \"emission\": [1, 2, 3], \"medium\": \"m\"},"
    "   {\"type\": \"quad\", \"bsdf\": \"white\", \"ext_medium\": \"m\", \"int_medium\": \"m\","
    "    \"transform\": {\"position\": [0, 0, 2.0], \"scale\": 4, \"rotation\": [-90, 0, 0]}}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [6, 4], \"fov\": 40, \"medium\": \"m\","
    "   \"transform\": {\"position\": [0, 0, 0], \"look_at\": [0, 0, 1], \"up\": [0, 1, 0]}},"
    " \"integrator\": {\"type\": \"progressive_photon_beams\", \"max_bounces\": 3, \"iterations\": 2,"
    "   \"photons_per_iteration\": 3000, \"radius\": 0.05, \"surface_radius\": 0.1, \"kernel\": \"%s\","
    "   \"camera_rays\": \"%s\", \"progressive\": false},"
    " \"renderer\": {\"seed\": 1, \"threads\": 2},"
    " \"transient\": {\"t_min\": 0, \"t_max\": 16, \"bins\": 32}}";

static void compare(const char *kernel, int runs)
{
    char json[4096];
    struct phys_stats st[2];
    const char *modes[2] = {"long", "short"};
    for (int k = 0; k < 2; k++) {
        snprintf(json, sizeof json, scene_fmt, kernel, modes[k]);
        ptpb_scene *s = phys_load(json, NULL, 0);
        phys_render_stats(s, runs, 40 + (uint64_t)k * 1000, &st[k]);
        ptpb_scene_destroy(s);
    }
    char what[128];
    snprintf(what, sizeof what, "%s kernel, short (a) vs long (b) camera rays, %d runs each", kernel, runs);
    /* the same estimator on both sides: no bias allowance */
    phys_compare_runs(what, &st[1], &st[0], 0.0);
    phys_stats_free(&st[0]);
    phys_stats_free(&st[1]);
}

int main(void)
{
    int runs = check_quick() ? 8 : 16;
    compare("1d", runs);
    compare("2d", runs);
    /* the uniform footprint spreads a chord's integral in time: no short rays with it */
    char json[4096];
    snprintf(json, sizeof json, scene_fmt, "2d", "short");
    char *p = strstr(json, "\"camera_rays\"");
    CHECK(p != NULL);
    char bad[4200];
    snprintf(bad, sizeof bad, "%.*s\"footprint\": \"uniform\", %s", (int)(p - json), json, p);
    ptpb_scene *s = NULL;
    FILE *f = fopen("/tmp/ptpb_test_camera_rays.json", "w");
    CHECK(f != NULL);
    if (f) {
        fputs(bad, f);
        fclose(f);
        CHECK(ptpb_scene_load("/tmp/ptpb_test_camera_rays.json", NULL, 0, NULL, &s) != PTPB_OK);
        printf("uniform footprint with short rays: %s\n", ptpb_error_message());
        CHECK(strstr(ptpb_error_message(), "camera_rays") != NULL);
        remove("/tmp/ptpb_test_camera_rays.json");
    }
    if (s)
        ptpb_scene_destroy(s);
    return check_summary("test_camera_rays");
}
