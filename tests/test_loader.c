/* test_loader.c - the scene loader against numbers: Tungsten's transform convention (the
 * Cornell box of the Tungsten format notes and the demo scene, wall by wall), density
 * scaling, power -> radiance / intensity of area, point and spot lights, defaults,
 * --set overrides, counted warnings, error kinds and messages, light selection, and a
 * mesh file resolved relative to the scene's directory. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "core/status.h"
#include "scene/scene.h"

static char tmpdir[256];

static const char *write_file(const char *name, const char *text)
{
    static char path[512];
    snprintf(path, sizeof path, "%s/%s", tmpdir, name);
    FILE *f = fopen(path, "w");
    if (!f) {
        perror(path);
        exit(1);
    }
    fputs(text, f);
    fclose(f);
    return path;
}

/* Load a scene from text; *warnings = the number of warning lines it printed. */
static ptpb_status load_text(const char *json, const char *const *ov, int n_ov, ptpb_scene **s,
                             int *warnings)
{
    const char *path = write_file("scene.json", json);
    FILE *w = tmpfile();
    ptpb_error_clear();
    ptpb_status st = ptpb_scene_load(path, ov, n_ov, w, s);
    int lines = 0, c;
    rewind(w);
    while ((c = fgetc(w)) != EOF)
        lines += c == '\n';
    fclose(w);
    if (warnings)
        *warnings = lines;
    if (st != PTPB_OK && !warnings)
        fprintf(stderr, "load failed: %s\n", ptpb_error_message());
    return st;
}

static vec3 quad_normal(const struct shape *sh)
{
    const float *v = sh->verts;
    const uint32_t *t = sh->tris;
    vec3 a = v3(v[3 * t[0]], v[3 * t[0] + 1], v[3 * t[0] + 2]);
    vec3 b = v3(v[3 * t[1]], v[3 * t[1] + 1], v[3 * t[1] + 2]);
    vec3 c = v3(v[3 * t[2]], v[3 * t[2] + 1], v[3 * t[2] + 2]);
    return v3_normalize(v3_cross(v3_sub(b, a), v3_sub(c, a)));
}

static vec3 quad_center(const struct shape *sh)
{
    vec3 c = v3(0, 0, 0);
    for (int i = 0; i < sh->n_verts; i++)
        c = v3_add(c, v3(sh->verts[3 * i], sh->verts[3 * i + 1], sh->verts[3 * i + 2]));
    return v3_scale(c, 1.0 / sh->n_verts);
}

static const struct shape *shape_named(const ptpb_scene *s, const char *name)
{
    for (int i = 0; i < s->n_shapes; i++)
        if (strcmp(s->shapes[i].name, name) == 0)
            return &s->shapes[i];
    fprintf(stderr, "no shape named %s\n", name);
    return NULL;
}

static void check_vec(vec3 a, vec3 b, double tol)
{
    CHECK_NEAR(a.x, b.x, tol);
    CHECK_NEAR(a.y, b.y, tol);
    CHECK_NEAR(a.z, b.z, tol);
}

/* A wall: its centre and unit front normal. */
static void check_wall(const ptpb_scene *s, const char *name, vec3 center, vec3 normal)
{
    const struct shape *sh = shape_named(s, name);
    CHECK(sh != NULL);
    if (!sh)
        return;
    CHECK_NEAR(sh->area, 1.0, 1e-6);
    check_vec(quad_center(sh), center, 1e-6);
    check_vec(quad_normal(sh), normal, 1e-6);
}

/* The Cornell box of /work/shared/formats/tungsten-scene-format.md, verbatim but for the
 * integrator (progressive_photon_map is not a ptpb method; --set replaces it). */
static const char *tungsten_cbox =
    "{\"media\": [{\"name\": \"fog\", \"type\": \"homogeneous\", \"sigma_a\": 0.05, \"sigma_s\": 0.5, \"density\": 1.0,\n"
    "  \"phase_function\": {\"type\": \"isotropic\"}, \"max_bounces\": 1024}],\n"
    " \"bsdfs\": [\n"
    "  {\"name\": \"white\", \"type\": \"lambert\", \"albedo\": [0.725, 0.71, 0.68]},\n"
    "  {\"name\": \"red\",   \"type\": \"lambert\", \"albedo\": [0.63, 0.065, 0.05]},\n"
    "  {\"name\": \"green\", \"type\": \"lambert\", \"albedo\": [0.14, 0.45, 0.091]},\n"
    "  {\"name\": \"glass\", \"type\": \"dielectric\", \"ior\": 1.5, \"albedo\": 1, \"enable_refraction\": true},\n"
    "  {\"name\": \"mirror\", \"type\": \"mirror\", \"albedo\": 1},\n"
    "  {\"name\": \"open\", \"type\": \"forward\", \"albedo\": 1},\n"
    "  {\"name\": \"lightbsdf\", \"type\": \"null\", \"albedo\": 1}],\n"
    " \"primitives\": [\n"
    "  {\"name\": \"floor\", \"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"position\": [0,0,0], \"scale\": [1,1,1], \"rotation\": [0,90,0]}},\n"
    "  {\"name\": \"ceiling\", \"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"position\": [0,1,0], \"scale\": [1,1,1], \"rotation\": [0,0,180]}},\n"
    "  {\"name\": \"backWall\", \"type\": \"quad\", \"bsdf\": \"white\", \"transform\": {\"position\": [0,0.5,-0.5], \"scale\": [1,1,1], \"rotation\": [0,90,90]}},\n"
    "  {\"name\": \"rightWall\", \"type\": \"quad\", \"bsdf\": \"green\", \"transform\": {\"position\": [0.5,0.5,0], \"scale\": [1,1,1], \"rotation\": [0,-180,90]}},\n"
    "  {\"name\": \"leftWall\", \"type\": \"quad\", \"bsdf\": \"red\", \"transform\": {\"position\": [-0.5,0.5,0], \"scale\": [1,1,1], \"rotation\": [0,0,90]}},\n"
    "  {\"name\": \"frontWall\", \"type\": \"quad\", \"bsdf\": \"open\", \"int_medium\": \"fog\",\n"
    "   \"transform\": {\"position\": [0,0.5,0.5], \"scale\": [1,1,1], \"rotation\": [0,90,-90]}},\n"
    "  {\"name\": \"glassSphere\", \"type\": \"sphere\", \"bsdf\": \"glass\", \"ext_medium\": \"fog\", \"transform\": {\"position\": [-0.22,0.18,-0.12], \"scale\": 0.18}},\n"
    "  {\"name\": \"mirrorSphere\", \"type\": \"sphere\", \"bsdf\": \"mirror\", \"ext_medium\": \"fog\", \"transform\": {\"position\": [0.22,0.18,0.12], \"scale\": 0.18}},\n"
    "  {\"name\": \"light\", \"type\": \"sphere\", \"bsdf\": \"lightbsdf\", \"ext_medium\": \"fog\", \"power\": [6,6,6],\n"
    "   \"transform\": {\"position\": [0,0.9,0], \"scale\": 0.03}}],\n"
    " \"camera\": {\"type\": \"pinhole\", \"fov\": 35, \"resolution\": [256,256], \"tonemap\": \"filmic\",\n"
    "            \"reconstruction_filter\": \"tent\",\n"
    "            \"transform\": {\"position\": [0,0.5,2.0], \"look_at\": [0,0.5,0], \"up\": [0,1,0]}},\n"
    " \"integrator\": {\"type\": \"progressive_photon_map\", \"min_bounces\": 0, \"max_bounces\": 16},\n"
    " \"renderer\": {\"spp\": 16, \"spp_step\": 1, \"output_file\": \"cbox_fog_ppb.png\", \"hdr_output_file\": \"cbox_fog_ppb.pfm\",\n"
    "   \"overwrite_output_files\": true, \"adaptive_sampling\": false, \"enable_resume_render\": false,\n"
    "   \"stratified_sampler\": true, \"scene_bvh\": true, \"checkpoint_interval\": \"0\", \"timeout\": \"0\"}\n"
    "}\n";

/* Tungsten's rotYXZ turns local +y (the quad's front) into these normals: floor and
 * ceiling face into the box, the four side quads face out of it. The open front facing
 * out (+z) is what makes its int_medium (fog) the inside of the box. Lambert is
 * two-sided, so the outward walls still reflect; only media and emitters care. */
static void test_tungsten_cbox(void)
{
    ptpb_scene *s = NULL;
    const char *ov[] = {"integrator={\"type\": \"path_tracer\", \"max_bounces\": 16}"};
    int warnings = 0;
    CHECK(load_text(tungsten_cbox, ov, 1, &s, &warnings) == PTPB_OK);
    if (!s)
        return;
    CHECK(warnings == 1); /* the tent reconstruction filter */
    CHECK(strcmp(s->integrator.type, "transient_path_tracer") == 0);
    check_wall(s, "floor", v3(0, 0, 0), v3(0, 1, 0));
    check_wall(s, "ceiling", v3(0, 1, 0), v3(0, -1, 0));
    check_wall(s, "backWall", v3(0, 0.5, -0.5), v3(0, 0, -1));
    check_wall(s, "rightWall", v3(0.5, 0.5, 0), v3(1, 0, 0));
    check_wall(s, "leftWall", v3(-0.5, 0.5, 0), v3(-1, 0, 0));
    check_wall(s, "frontWall", v3(0, 0.5, 0.5), v3(0, 0, 1));
    const struct shape *front = shape_named(s, "frontWall");
    CHECK(front && front->has_media && front->int_medium == 0 && front->ext_medium == -1);
    const struct shape *light = shape_named(s, "light");
    CHECK(light && light->light == 0 && s->n_lights == 1);
    if (light && s->n_lights == 1) {
        CHECK_NEAR(light->radius, 0.03, 1e-12);
        CHECK_NEAR(s->lights[0].radiance.g, 6.0 / (PTPB_PI * light->area), 1e-9);
        CHECK_NEAR(s->lights[0].power, 6.0, 1e-9);
        CHECK(s->lights[0].medium == 0);
    }
    CHECK_NEAR(s->renderer.timeout_s, 0, 0);
    check_vec(s->camera.forward, v3(0, 0, -1), 1e-12);
    check_vec(s->camera.right, v3(1, 0, 0), 1e-12);
    ptpb_scene_destroy(s);
}

/* The demo faces every wall into the box and its open front out of it. */
static void test_demo_scene(void)
{
    char path[512];
    ptpb_scene *s = NULL;
    snprintf(path, sizeof path, "%s/scenes/cornell_fog.json", check_source_dir());
    ptpb_error_clear();
    FILE *w = tmpfile();
    CHECK(ptpb_scene_load(path, NULL, 0, w, &s) == PTPB_OK);
    CHECK(ftell(w) == 0); /* no warnings */
    fclose(w);
    if (!s)
        return;
    check_wall(s, "floor", v3(0, 0, 0), v3(0, 1, 0));
    check_wall(s, "ceiling", v3(0, 1, 0), v3(0, -1, 0));
    check_wall(s, "backWall", v3(0, 0.5, -0.5), v3(0, 0, 1));
    check_wall(s, "leftWall", v3(-0.5, 0.5, 0), v3(1, 0, 0));
    check_wall(s, "rightWall", v3(0.5, 0.5, 0), v3(-1, 0, 0));
    check_wall(s, "frontOpening", v3(0, 0.5, 0.5), v3(0, 0, 1));
    CHECK(s->n_lights == 1 && s->lights[0].type == LIGHT_POINT && s->lights[0].medium == 0);
    CHECK(s->camera.medium == -1);
    /* the window must hold the first arrival: light -> camera is 2.04 m, 6.8 ns */
    CHECK(s->transient.enabled && s->transient.bins >= 1);
    CHECK(s->transient.t_min_ns <= 6.8 && s->transient.t_max_ns > 6.8);
    CHECK(s->camera.width == 128 && s->camera.height == 128);
    ptpb_scene_destroy(s);
}

/* One rotation with all three angles against Tungsten's closed-form rotYXZ column 1. */
static void test_rotation_order(void)
{
    ptpb_scene *s = NULL;
    CHECK(load_text("{\"primitives\": [{\"type\": \"quad\", \"transform\": {\"rotation\": [30, 40, 50]}},"
                    " {\"type\": \"point\", \"position\": [0, 2, 0], \"power\": 1}],"
                    " \"camera\": {\"resolution\": 4}}",
                    NULL, 0, &s, NULL) == PTPB_OK);
    if (!s)
        return;
    double k = PTPB_PI / 180, c0 = cos(30 * k), s0 = sin(30 * k), c1 = cos(40 * k), s1 = sin(40 * k);
    double c2 = cos(50 * k), s2 = sin(50 * k);
    vec3 want = v3(-c1 * s2 - s1 * s0 * c2, c0 * c2, -s1 * s2 + c1 * s0 * c2);
    check_vec(quad_normal(&s->shapes[0]), want, 1e-6);
    ptpb_scene_destroy(s);
}

static void test_media_and_lights(void)
{
    ptpb_scene *s = NULL;
    const char *json =
        "{\"media\": [{\"name\": \"m\", \"type\": \"homogeneous\", \"sigma_s\": [0.5, 1, 2], \"sigma_a\": 0.1,"
        "   \"density\": 2, \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": 0.3}, \"ior\": 1.33,"
        "   \"delay\": {\"type\": \"exponential\", \"mean_ns\": 0.5}, \"transmittance\": {\"type\": \"exponential\"}}],"
        " \"primitives\": ["
        "  {\"name\": \"panel\", \"type\": \"quad\", \"power\": [6, 12, 18], \"transform\": {\"scale\": [2, 1, 3]}},"
        "  {\"name\": \"bulb\", \"type\": \"point\", \"power\": 10, \"medium\": \"m\", \"transform\": {\"position\": [1, 2, 3]}},"
        "  {\"name\": \"spot\", \"type\": \"spot\", \"power\": 5, \"angle\": 40, \"falloff\": 10,"
        "   \"transform\": {\"position\": [0, 1, 0], \"look_at\": [0, 0, 0], \"up\": [0, 0, 1]}},"
        "  {\"name\": \"bulb2\", \"type\": \"point\", \"emission\": [1, 2, 3],"
        "   \"transform\": [1,0,0,4, 0,1,0,5, 0,0,1,6, 0,0,0,1],"
        "   \"emission_profile\": {\"type\": \"gaussian\", \"t0\": 2, \"fwhm\": 0.5}}],"
        " \"camera\": {\"resolution\": [8, 4]}}";
    CHECK(load_text(json, NULL, 0, &s, NULL) == PTPB_OK);
    if (!s)
        return;
    const struct medium *m = &s->media[0];
    CHECK_NEAR(m->sigma_s.r, 1.0, 1e-12);
    CHECK_NEAR(m->sigma_s.b, 4.0, 1e-12);
    CHECK_NEAR(m->sigma_a.g, 0.2, 1e-12);
    CHECK_NEAR(m->sigma_t.g, 2.2, 1e-12);
    CHECK(m->phase.type == PHASE_HG);
    CHECK_NEAR(m->phase.g, 0.3, 0);
    CHECK_NEAR(m->ior, 1.33, 0);
    CHECK(m->delay.type == DELAY_EXPONENTIAL);
    CHECK_NEAR(m->delay.mean_ns, 0.5, 0);
    CHECK(s->n_lights == 4);
    if (s->n_lights != 4) {
        ptpb_scene_destroy(s);
        return;
    }
    const struct light *area = &s->lights[0], *pt = &s->lights[1], *spot = &s->lights[2], *pt2 = &s->lights[3];
    CHECK(area->type == LIGHT_AREA && area->shape == 0 && s->shapes[0].light == 0);
    CHECK_NEAR(s->shapes[0].area, 6.0, 1e-9);
    CHECK_NEAR(area->radiance.r, 6.0 / (PTPB_PI * 6.0), 1e-9);
    CHECK_NEAR(area->radiance.b, 18.0 / (PTPB_PI * 6.0), 1e-9);
    CHECK_NEAR(area->power, 12.0, 1e-9);
    CHECK(pt->type == LIGHT_POINT && pt->medium == 0);
    CHECK_NEAR(pt->intensity.g, 10.0 / (4 * PTPB_PI), 1e-12);
    CHECK_NEAR(pt->power, 10.0, 1e-9);
    check_vec(pt->position, v3(1, 2, 3), 0);
    CHECK(pt->profile.type == PROFILE_PULSE);
    CHECK_NEAR(spot->cos_end, cos(40 * PTPB_PI / 180), 1e-12);
    CHECK_NEAR(spot->cos_start, cos(30 * PTPB_PI / 180), 1e-12);
    double solid = 2 * PTPB_PI * (1 - 0.5 * (spot->cos_start + spot->cos_end));
    CHECK_NEAR(spot->intensity.r, 5.0 / solid, 1e-12);
    CHECK_NEAR(spot->power, 5.0, 1e-9);
    check_vec(spot->axis, v3(0, -1, 0), 1e-12);
    check_vec(spot->position, v3(0, 1, 0), 0);
    check_vec(pt2->position, v3(4, 5, 6), 0);
    CHECK_NEAR(pt2->intensity.b, 3.0, 0);
    CHECK(pt2->profile.type == PROFILE_GAUSSIAN);
    CHECK_NEAR(pt2->profile.t0_ns, 2, 0);
    CHECK_NEAR(pt2->profile.fwhm_ns, 0.5, 0);
    /* light selection proportional to power: 12, 10, 5, 4 */
    double total = 12 + 10 + 5 + 4 * PTPB_PI * 2, pmf;
    CHECK_NEAR(scene_light_pmf(s, 0), 12 / total, 1e-9);
    CHECK_NEAR(scene_light_pmf(s, 3), 4 * PTPB_PI * 2 / total, 1e-9);
    CHECK(scene_pick_light(s, 0.0, &pmf) == 0);
    CHECK_NEAR(pmf, 12 / total, 1e-9);
    CHECK(scene_pick_light(s, 12 / total + 1e-9, &pmf) == 1);
    CHECK(scene_pick_light(s, 0.999999, &pmf) == 3);
    CHECK(scene_pick_light(s, 1.0, &pmf) == 3);
    CHECK_NEAR(s->light_cdf[s->n_lights], 1.0, 0);
    ptpb_scene_destroy(s);
}

/* Methods with settings of their own parse them once, at load, into integrator.settings. */
static void test_method_settings(void)
{
    static const char *const types[] = {"progressive_photon_beams", "photon_beams", "photon_points", "ptpt"};
    for (int i = 0; i < 4; i++) {
        static const char json[] = "{\"primitives\": [{\"type\": \"sphere\"}, {\"type\": \"spot\", \"emission\": 1}],"
                                   " \"camera\": {\"resolution\": [8, 8]}, \"integrator\": {\"iterations\": 3}}";
        char ov[64];
        snprintf(ov, sizeof ov, "integrator.type=%s", types[i]);
        const char *ovs[] = {ov};
        ptpb_scene *s = NULL;
        CHECK(load_text(json, ovs, 1, &s, NULL) == PTPB_OK);
        if (!s)
            continue;
        CHECK(s->integrator.settings != NULL);
        ptpb_scene_destroy(s);
    }
}

static void test_defaults(void)
{
    ptpb_scene *s = NULL;
    int warnings = -1;
    CHECK(load_text("{\"primitives\": [{\"type\": \"sphere\"}, {\"type\": \"spot\", \"emission\": 1}],"
                    " \"camera\": {}}",
                    NULL, 0, &s, &warnings) == PTPB_OK);
    CHECK(warnings == 0);
    if (!s)
        return;
    CHECK(s->renderer.spp == 64 && s->renderer.seed == 1 && s->renderer.threads == 0);
    CHECK_NEAR(s->renderer.timeout_s, 0, 0);
    CHECK(strcmp(s->integrator.type, "transient_path_tracer") == 0);
    CHECK(s->integrator.max_bounces == 64 && s->integrator.rr_depth == 5);
    CHECK(s->integrator.json == NULL);
    CHECK(s->integrator.settings == NULL); /* the path tracer has no settings of its own */
    CHECK(!s->transient.enabled && s->transient.bins == 1);
    CHECK(s->camera.width == 512 && s->camera.height == 512 && s->camera.medium == -1);
    CHECK_NEAR(s->camera.fov_deg, 45, 0);
    CHECK(s->n_bsdfs == 1 && s->bsdfs[0].type == BSDF_LAMBERT && s->shapes[0].bsdf == 0);
    CHECK_NEAR(s->bsdfs[0].albedo.g, 0.5, 0);
    CHECK(s->shapes[0].has_media == 0 && s->shapes[0].int_medium == -1 && s->shapes[0].ext_medium == -1);
    CHECK(s->shapes[0].light == -1);
    CHECK_NEAR(s->lights[0].cos_end, cos(30 * PTPB_PI / 180), 1e-12);
    CHECK_NEAR(s->lights[0].cos_start, cos(25 * PTPB_PI / 180), 1e-12);
    check_vec(s->lights[0].axis, v3(0, 0, 1), 0);
    CHECK(s->lights[0].medium == -1);
    CHECK_NEAR(scene_light_pmf(s, 0), 1.0, 0);
    CHECK(ptpb_scene_film_bytes(s) == film_bytes(512, 512, 1));
    ptpb_scene_destroy(s);
}

static const char *override_scene =
    "{\"bsdfs\": [{\"name\": \"white\", \"type\": \"lambert\"}, {\"name\": \"red\", \"type\": \"lambert\", \"albedo\": [0.6, 0.1, 0.1]}],"
    " \"primitives\": [{\"type\": \"quad\", \"bsdf\": \"white\"}, {\"type\": \"quad\", \"bsdf\": \"white\"},"
    "   {\"type\": \"point\", \"power\": 1, \"position\": [0, 1, 0]}],"
    " \"camera\": {\"resolution\": 4}, \"renderer\": {\"spp\": 3}}";

static void test_overrides(void)
{
    ptpb_scene *s = NULL;
    const char *ov[] = {"renderer.spp=7", "primitives[1].bsdf=red", "primitives.0.bsdf=\"red\"",
                        "transient.t_max=10", "renderer.timeout=\"2.5\""};
    CHECK(load_text(override_scene, ov, 5, &s, NULL) == PTPB_OK);
    if (!s)
        return;
    CHECK(s->renderer.spp == 7);
    CHECK(s->shapes[0].bsdf == 1 && s->shapes[1].bsdf == 1);
    CHECK(s->transient.enabled && s->transient.bins == 256);
    CHECK_NEAR(s->transient.t_max_ns, 10, 0);
    CHECK_NEAR(s->renderer.timeout_s, 2.5, 0);
    const cJSON *r = cJSON_GetObjectItem(s->root, "renderer");
    CHECK(r && cJSON_GetObjectItem(r, "spp")->valuedouble == 7);
    ptpb_scene_destroy(s);

    const char *bad[] = {"primitives.5.bsdf=red", "renderer.spp.x=1", "nokey", "a..b=1"};
    for (int i = 0; i < 4; i++) {
        int w;
        s = (ptpb_scene *)1;
        CHECK(load_text(override_scene, bad + i, 1, &s, &w) == PTPB_ERR_ARGUMENT);
        CHECK(s == NULL);
        CHECK(strstr(ptpb_error_message(), "--set ") != NULL);
    }
}

static void test_warnings(void)
{
    ptpb_scene *s = NULL;
    int warnings = 0;
    CHECK(load_text("{\"primitives\": [{\"type\": \"quad\", \"colour\": 1, \"transform\": {\"positon\": [0, 1, 0]}}],"
                    " \"camera\": {\"resolution\": 4, \"reconstruction_filter\": \"gaussian\"},"
                    " \"integrator\": {\"type\": \"path_tracer\", \"enable_light_sampling\": true, \"foo\": 1},"
                    " \"renderer\": {\"output_file\": \"x.png\"}, \"extra\": {}, \"extra\": 2}",
                    NULL, 0, &s, &warnings) == PTPB_OK);
    /* colour, positon, gaussian filter, foo, extra, duplicate extra, no light */
    CHECK(warnings == 7);
    ptpb_scene_destroy(s);
}

struct bad_case {
    const char *json;
    ptpb_status status;
    const char *text;
};

static void test_errors(void)
{
    static const struct bad_case cases[] = {
        {"{\n  \"camera\": {\n    \"fov\": 40,,\n  }\n}", PTPB_ERR_SYNTAX, "scene.json:3:16: syntax error"},
        {"[1, 2]", PTPB_ERR_SCENE, "top level"},
        {"{\"camera\": {\"resolution\": -3}}", PTPB_ERR_SCENE, "camera.resolution"},
        {"{\"camera\": {}, \"media\": [{\"name\": \"a\", \"type\": \"homogeneous\"}, {\"name\": \"a\", \"type\": \"homogeneous\"}]}",
         PTPB_ERR_SCENE, "media[1].name"},
        {"{\"camera\": {}, \"bsdfs\": [{\"type\": \"dielectric\", \"enable_refraction\": false}]}", PTPB_ERR_SCENE,
         "bsdfs[0].enable_refraction"},
        {"{\"camera\": {}, \"media\": [{\"name\": \"a\", \"type\": \"homogeneous\", \"transmittance\": {\"type\": \"linear\"}}]}",
         PTPB_ERR_SCENE, "media[0].transmittance.type"},
        {"{\"camera\": {}, \"primitives\": [{\"type\": \"spot\", \"power\": 1, \"angle\": 95}]}", PTPB_ERR_SCENE,
         "primitives[0].angle"},
        {"{\"camera\": {}, \"primitives\": [{\"type\": \"quad\", \"transform\": [1, 2, 3]}]}", PTPB_ERR_SCENE,
         "primitives[0].transform"},
        {"{\"camera\": {}, \"primitives\": [{\"type\": \"quad\", \"bsdf\": {\"type\": \"lambert\", \"albedo\": -0.5}}]}",
         PTPB_ERR_SCENE, "primitives[0].bsdf.albedo"},
        {"{\"camera\": {}, \"renderer\": {\"timeout\": \"soon\"}}", PTPB_ERR_SCENE, "renderer.timeout"},
        {"{\"camera\": {}, \"transient\": {\"t_min\": 1}}", PTPB_ERR_SCENE, "transient.t_max: missing"},
        {"{\"camera\": {\"fov\": 180}}", PTPB_ERR_SCENE, "camera.fov"},
        /* late errors: shapes, lights and inline bsdfs already built are released */
        {"{\"media\": [{\"name\": \"m\", \"type\": \"homogeneous\"}], \"primitives\": ["
         "{\"type\": \"sphere\", \"power\": 3, \"bsdf\": {\"type\": \"null\"}},"
         "{\"type\": \"cube\", \"ext_medium\": \"m\"}, {\"type\": \"point\", \"power\": 1}],"
         " \"camera\": {\"medium\": \"fog\"}}",
         PTPB_ERR_SCENE, "camera.medium: no medium named \"fog\""},
        {"{\"primitives\": [{\"type\": \"quad\", \"emission\": 1}, {\"type\": \"quad\", \"emission\": 1, \"power\": 2}],"
         " \"camera\": {}}",
         PTPB_ERR_SCENE, "primitives[1]: give \"emission\" or \"power\""},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        ptpb_scene *s = (ptpb_scene *)1;
        int w;
        ptpb_status st = load_text(cases[i].json, NULL, 0, &s, &w);
        CHECK(st == cases[i].status);
        CHECK(s == NULL);
        if (!strstr(ptpb_error_message(), cases[i].text) || !strstr(ptpb_error_message(), "scene.json")) {
            check_failed++;
            fprintf(stderr, "case %zu: message \"%s\" lacks \"%s\"\n", i, ptpb_error_message(), cases[i].text);
        } else {
            check_passed++;
        }
    }
    ptpb_scene *s = (ptpb_scene *)1;
    ptpb_error_clear();
    CHECK(ptpb_scene_load("/nonexistent/dir/x.json", NULL, 0, NULL, &s) == PTPB_ERR_IO);
    CHECK(s == NULL);
    CHECK(strstr(ptpb_error_message(), "/nonexistent/dir/x.json: cannot read scene: No such file") != NULL);
    ptpb_scene_destroy(NULL);
}

/* A mesh named relative to the scene file's directory, with Tungsten's mesh keys. */
static void test_mesh(void)
{
    ptpb_scene *s = NULL;
    write_file("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    CHECK(load_text("{\"primitives\": [{\"type\": \"mesh\", \"file\": \"tri.obj\", \"smooth\": true,"
                    " \"backface_culling\": false, \"recompute_normals\": false, \"emission\": 2,"
                    " \"transform\": {\"scale\": 2}}], \"camera\": {}}",
                    NULL, 0, &s, NULL) == PTPB_OK);
    if (!s)
        return;
    CHECK(s->n_shapes == 1 && s->shapes[0].type == SHAPE_MESH && s->shapes[0].n_tris == 1);
    CHECK_NEAR(s->shapes[0].area, 2.0, 1e-6);
    CHECK(s->n_lights == 1 && s->lights[0].type == LIGHT_AREA);
    CHECK_NEAR(s->lights[0].power, 2.0 * PTPB_PI * 2.0, 1e-6);
    CHECK_NEAR(s->bounds.hi.y, 2.0, 1e-6);
    ptpb_scene_destroy(s);
}

int main(void)
{
    snprintf(tmpdir, sizeof tmpdir, "%s/ptpb_test_loader.XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    if (!mkdtemp(tmpdir)) {
        perror("mkdtemp");
        return 1;
    }
    test_tungsten_cbox();
    test_demo_scene();
    test_rotation_order();
    test_media_and_lights();
    test_defaults();
    test_method_settings();
    test_overrides();
    test_warnings();
    test_errors();
    test_mesh();
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", tmpdir);
    return check_summary("test_loader");
}
