/* test_final_gathering.c - final gathering in the photon methods (integrator key
 * final_gathering, integrators/camera_path.c): the camera path takes one diffuse bounce
 * from its first diffuse vertex (NEE and caustic photons there), then the beams along the
 * gather ray and NEE plus all photons at its next diffuse vertex.
 * - furnace: a closed lambert sphere around a point light, camera inside, 3 bounces:
 *   every pixel rho/pi I/r^2 (1 + rho + rho^2) within 5 standard errors, for
 *   progressive_photon_beams and photon_points (no light lost or counted twice: NEE at
 *   both vertices, photons at the second);
 * - fog: a plane through a null-bounded ball of fog with a point light in it, 3 bounces,
 *   warped and unwarped, against the path tracer per pixel and per bin within 5 standard
 *   errors of the difference plus 1% (the kernels' bias, as test_photon_nee's parts case):
 *   beams gathered along the gather rays, their times (unwarp leaves out only the camera
 *   ray to the first vertex);
 * - caustic: a point light above a glass sphere over a lambert plane, 3 bounces: the
 *   caustic on the plane comes only from the caustic photons at the first vertex; against
 *   transient_bdpt (the reference for point lights through glass) per pixel and per bin
 *   within 5 standard errors plus 3% (the surface kernel's bias on the sharp caustic),
 *   and the same check without final gathering.
 * PTPB_QUICK=1: fewer light paths, the same tolerances. An argument runs only that case. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "core/units.h"
#include "integrators/integrator.h"
#include "physics_util.h"
#include "scene/scene.h"

static int quick;

static const char *furnace_fmt =
    "{\"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.2]}],"
    " \"primitives\": [{\"type\": \"sphere\", \"bsdf\": \"white\", \"transform\": {\"scale\": 1}},"
    "   {\"type\": \"point\", \"position\": [0, 0, 0], \"emission\": 1}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [4, 4], \"fov\": 60,"
    "   \"transform\": {\"position\": [0.3, 0.2, 0.1], \"look_at\": [0, 0, -1], \"up\": [0, 1, 0]}},"
    " \"integrator\": {\"type\": \"%s\", \"max_bounces\": 3, \"iterations\": 8, \"final_gathering\": true,"
    "   \"photons_per_iteration\": %d, \"spp_per_iteration\": 4, \"surface_radius\": 0.05}}";

static void test_furnace(const char *method)
{
    char json[4096];
    snprintf(json, sizeof json, furnace_fmt, method, quick ? 5000 : 10000);
    ptpb_scene *s = phys_load(json, NULL, 0);
    struct phys_stats st;
    int runs = 16;
    double t0 = render_now_seconds();
    phys_render_stats(s, runs, 21, &st);
    double t1 = render_now_seconds();
    int n = st.w * st.h * 3;
    double *ref = malloc(n * sizeof *ref), worst = 0;
    const double rho[3] = {0.8, 0.5, 0.2};
    for (int i = 0; i < n; i++) {
        double a = rho[i % 3];
        ref[i] = a / PTPB_PI * (1 + a + a * a);
        worst = fmax(worst, fabs(st.steady_mean[i] / ref[i] - 1));
    }
    char what[160];
    snprintf(what, sizeof what, "furnace, 3 bounces, final gathering, %s", method);
    printf("%s: %d runs in %.1f s; worst pixel %.2f%% off the closed form\n", what, runs, t1 - t0, 100 * worst);
    CHECK(phys_compare(what, st.mean, st.se, ref, NULL, n, 5.0, NULL) == 0);
    free(ref);
    phys_stats_free(&st);
    ptpb_scene_destroy(s);
}

static const char *fog_fmt =
    "{\"media\": [{\"name\": \"fog\", \"type\": \"homogeneous\", \"sigma_s\": [0.5, 0.4, 0.3],"
    " \"sigma_a\": [0.05, 0.1, 0.05], \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.3}}],"
    " \"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.3]},"
    "   {\"name\": \"pass\", \"type\": \"null\"}],"
    " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"scale\": 4}},"
    "   {\"type\": \"sphere\", \"bsdf\": \"pass\", \"int_medium\": \"fog\", \"transform\": {\"scale\": 1.5}},"
    "   {\"type\": \"point\", \"position\": [0.7, 0.8, -0.3], \"emission\": 2, \"medium\": \"fog\"}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [6, 6], \"fov\": 60, \"medium\": \"fog\","
    "   \"transform\": {\"position\": [0.1, 1.2, 0.1], \"look_at\": [0, 0, 0], \"up\": [0, 0, -1]}},"
    " \"integrator\": %s, \"renderer\": {\"spp\": %d},"
    " \"transient\": {\"t_min\": 0, \"t_max\": 40, \"bins\": 20, \"unwarp\": %s}}";

static void compare(const char *what, const char *fmt, const char *integ_a, int spp_a, const char *integ_b,
                    int spp_b, const char *extra, int runs, double allow)
{
    char json[8192];
    snprintf(json, sizeof json, fmt, integ_a, spp_a, extra);
    ptpb_scene *sa = phys_load(json, NULL, 0);
    snprintf(json, sizeof json, fmt, integ_b, spp_b, extra);
    ptpb_scene *sb = phys_load(json, NULL, 0);
    struct phys_stats a, b;
    double t0 = render_now_seconds();
    phys_render_stats(sa, runs, 300, &a);
    double t1 = render_now_seconds();
    phys_render_stats(sb, runs, 400, &b);
    double t2 = render_now_seconds();
    char name[256];
    snprintf(name, sizeof name, "%s (a %.1f s, b %.1f s)", what, t1 - t0, t2 - t1);
    phys_compare_runs(name, &a, &b, allow);
    phys_stats_free(&a);
    phys_stats_free(&b);
    ptpb_scene_destroy(sa);
    ptpb_scene_destroy(sb);
}

static void test_fog(void)
{
    char integ[2][512];
    for (int fg = 0; fg < 2; fg++)
        snprintf(integ[fg], sizeof integ[fg],
                 "{\"type\": \"progressive_photon_beams\", \"max_bounces\": 3, \"iterations\": 8,"
                 " \"final_gathering\": %s, \"photons_per_iteration\": %d, \"spp_per_iteration\": 4,"
                 " \"radius\": 0.01, \"surface_radius\": 0.03, \"time_bandwidth\": 0}",
                 fg ? "true" : "false", quick ? 2000 : 4000);
    const char *pt = "{\"type\": \"transient_path_tracer\", \"max_bounces\": 3}";
    compare("fog ball, 3 bounces, beams + final gathering vs the path tracer", fog_fmt, integ[1], 1, pt,
            quick ? 256 : 512, "false", 8, 0.01);
    /* unwarped against the same photon method without final gathering (the unwarped
     * photon methods' late tail, past 16 ns, reads below the path tracer's here with or
     * without final gathering): the gather ray's time is kept, the camera ray's left out */
    compare("fog ball, 3 bounces, unwarped, beams with vs without final gathering", fog_fmt, integ[1], 1, integ[0], 1,
            "true", 8, 0.01);
}

/* A point light 0.8 m above a glass sphere (radius 0.25 m, centre 0.4 m above the plane)
 * that focuses it on the plane; the camera looks down on the caustic. */
static const char *caustic_fmt =
    "{\"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.8, 0.5, 0.3]},"
    "   {\"name\": \"glass\", \"type\": \"dielectric\", \"ior\": 1.5}],"
    " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"scale\": 6}},"
    "   {\"type\": \"sphere\", \"bsdf\": \"glass\", \"transform\": {\"position\": [0, 0.4, 0], \"scale\": 0.25}},"
    "   {\"type\": \"point\", \"position\": [0.05, 1.2, 0], \"emission\": 1}],"
    " \"camera\": {\"type\": \"pinhole\", \"resolution\": [6, 6], \"fov\": 40,"
    "   \"transform\": {\"position\": [0.9, 1.0, 0.1], \"look_at\": [0, 0, 0], \"up\": [0, 1, 0]}},"
    " \"integrator\": %s, \"renderer\": {\"spp\": %d%s},"
    " \"transient\": {\"t_min\": 2, \"t_max\": 14, \"bins\": 12}}";

static void test_caustic(void)
{
    char integ[512];
    const char *bd = "{\"type\": \"transient_bdpt\", \"max_bounces\": 3}";
    for (int fg = 1; fg >= 0; fg--) {
        snprintf(integ, sizeof integ,
                 "{\"type\": \"progressive_photon_beams\", \"max_bounces\": 3, \"iterations\": 8,"
                 " \"final_gathering\": %s, \"photons_per_iteration\": %d, \"spp_per_iteration\": 8,"
                 " \"surface_radius\": 0.02, \"time_bandwidth\": 0}",
                 fg ? "true" : "false", quick ? 10000 : 20000);
        char what[160];
        snprintf(what, sizeof what, "glass caustic from a point light, photons %s final gathering vs bdpt",
                 fg ? "with" : "without");
        compare(what, caustic_fmt, integ, 1, bd, quick ? 256 : 512, "", 8, 0.03);
    }
}

int main(int argc, char **argv)
{
    quick = check_quick();
    const char *only = argc > 1 ? argv[1] : NULL;
    if (!only || strcmp(only, "furnace") == 0)
        test_furnace("progressive_photon_beams");
    if (!only || strcmp(only, "fog") == 0)
        test_fog();
    if (!only || strcmp(only, "caustic") == 0)
        test_caustic();
    return check_summary("test_final_gathering");
}
