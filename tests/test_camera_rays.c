/* test_camera_rays.c - short camera rays ("camera_rays": "short") are unbiased: each
 * medium segment of a camera path gathers only up to a free flight drawn per segment and
 * weights what it finds by Tr(s) / P(flight > s); the path reaches the surface behind
 * with weight Tr / avg(Tr). In a chromatic medium (where that weight is not 1) with a
 * diffuse wall behind the light (surface photons gathered through the medium), the short
 * rays' image equals the long rays' within the noise: per pixel and per group of 4 time
 * bins, |mean_short - mean_long| <= 5 sqrt(se_short^2 + se_long^2) over independent
 * runs, for the 1D kernel and the 2D kernel (exponential footprint). The uniform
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
    int w = st[0].w, h = st[0].h, bins = st[0].bins;
    size_t n = (size_t)w * h * bins * 3;
    /* groups: per pixel, then per 4 time bins */
    int n_pix = w * h, n_time = bins / 4;
    int *gp = malloc(n * sizeof *gp), *gt = malloc(n * sizeof *gt);
    for (size_t i = 0; i < n; i++) {
        size_t cell = i / 3;
        gp[i] = (int)(cell / (size_t)bins);
        gt[i] = (int)(cell % (size_t)bins) / 4;
    }
    double mp[2][64], sp[2][64], mt[2][16], stt[2][16], mi[2], si[2];
    int *gi = calloc(n, sizeof *gi);
    for (int k = 0; k < 2; k++) {
        phys_group_stats(&st[k], gp, n_pix, mp[k], sp[k]);
        phys_group_stats(&st[k], gt, n_time, mt[k], stt[k]);
        phys_group_stats(&st[k], gi, 1, &mi[k], &si[k]);
    }
    free(gi);
    double zi = fabs(mi[1] - mi[0]) / sqrt(si[0] * si[0] + si[1] * si[1]);
    printf("%s kernel: whole image short %.5g +- %.2g, long %.5g +- %.2g (%.2f standard errors)\n", kernel, mi[1],
           si[1], mi[0], si[0], zi);
    CHECK(zi <= 5.0);
    int fails = 0;
    double worst = 0, total_l = 0, total_s = 0;
    for (int g = 0; g < n_pix; g++) {
        double z = fabs(mp[1][g] - mp[0][g]) / sqrt(sp[0][g] * sp[0][g] + sp[1][g] * sp[1][g] + 1e-30);
        worst = fmax(worst, z);
        fails += !(z <= 5.0);
        total_l += mp[0][g];
        total_s += mp[1][g];
    }
    for (int g = 0; g < n_time; g++) {
        double z = fabs(mt[1][g] - mt[0][g]) / sqrt(stt[0][g] * stt[0][g] + stt[1][g] * stt[1][g] + 1e-30);
        if (mt[0][g] == 0 && mt[1][g] == 0)
            continue;
        worst = fmax(worst, z);
        fails += !(z <= 5.0);
    }
    printf("%s kernel, short vs long camera rays over %d runs each: image %.5g vs %.5g, worst pixel or time group "
           "%.2f standard errors, %d beyond 5\n",
           kernel, runs, total_s, total_l, worst, fails);
    CHECK(total_l > 0);
    CHECK(fails == 0);
    free(gp);
    free(gt);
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
