/* scene.c - the scene object after loading: light powers and the light-selection CDF,
 * the Embree geometry and the bounds (scene_finalize), light picking, destruction, the
 * human-readable summary of `ptpb info` and the film memory estimate.
 *
 * Light selection: light i is picked with probability power_i / sum(power) (power = the
 * channel average of light_total_power), uniformly when every power is zero. light_cdf
 * has n_lights + 1 entries, light_cdf[0] = 0 and light_cdf[n_lights] = 1 exactly. */
#include "scene/scene.h"


#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "camera/nlos.h"
#include "core/status.h"

static ptpb_status build_light_cdf(struct ptpb_scene *s)
{
    double total = 0;
    s->light_cdf = malloc(sizeof *s->light_cdf * (size_t)(s->n_lights + 1));
    if (!s->light_cdf)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", s->path);
    for (int i = 0; i < s->n_lights; i++) {
        light_total_power(&s->lights[i], s->shapes);
        double p = s->lights[i].power;
        total += isfinite(p) && p > 0 ? p : 0;
    }
    s->light_cdf[0] = 0;
    for (int i = 0; i < s->n_lights; i++) {
        double p = s->lights[i].power;
        double w = total > 0 ? (isfinite(p) && p > 0 ? p / total : 0) : 1.0 / s->n_lights;
        s->light_cdf[i + 1] = s->light_cdf[i] + w;
    }
    if (s->n_lights > 0)
        s->light_cdf[s->n_lights] = 1.0;
    return PTPB_OK;
}

static bbox shape_bounds(const struct shape *sh)
{
    bbox b = bbox_empty();
    if (sh->type == SHAPE_SPHERE) {
        vec3 r = v3(sh->radius, sh->radius, sh->radius);
        b = bbox_grow(b, v3_sub(sh->center, r));
        return bbox_grow(b, v3_add(sh->center, r));
    }
    for (int i = 0; i < sh->n_verts; i++) {
        const float *v = sh->verts + 3 * i;
        b = bbox_grow(b, v3(v[0], v[1], v[2]));
    }
    return b;
}

static void compute_bounds(struct ptpb_scene *s)
{
    bbox b = bbox_empty();
    for (int i = 0; i < s->n_shapes; i++)
        b = bbox_union(b, shape_bounds(&s->shapes[i]));
    for (int i = 0; i < s->n_lights; i++)
        if (s->lights[i].type != LIGHT_AREA)
            b = bbox_grow(b, s->lights[i].position);
    s->bounds = bbox_grow(b, s->camera.position);
}

ptpb_status scene_finalize(struct ptpb_scene *s)
{
    for (int i = 0; i < s->n_shapes; i++)
        s->shapes[i].light = -1;
    for (int i = 0; i < s->n_lights; i++)
        if (s->lights[i].type == LIGHT_AREA)
            s->shapes[s->lights[i].shape].light = i;
    ptpb_status st = build_light_cdf(s);
    if (st != PTPB_OK)
        return st;
    compute_bounds(s);
    return geometry_create(s->shapes, s->n_shapes, &s->geometry);
}

int scene_pick_light(const struct ptpb_scene *s, double u, double *pmf)
{
    if (s->n_lights <= 0) {
        if (pmf)
            *pmf = 0;
        return -1;
    }
    if (!(u >= 0))
        u = 0;
    if (u >= 1)
        u = nextafter(1.0, 0.0);
    /* The largest i with cdf[i] <= u, among entries of non-zero width. */
    int lo = 0, hi = s->n_lights;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (s->light_cdf[mid] <= u)
            lo = mid;
        else
            hi = mid;
    }
    while (lo > 0 && s->light_cdf[lo + 1] - s->light_cdf[lo] <= 0)
        lo--;
    while (lo < s->n_lights - 1 && s->light_cdf[lo + 1] - s->light_cdf[lo] <= 0)
        lo++;
    if (pmf)
        *pmf = s->light_cdf[lo + 1] - s->light_cdf[lo];
    return lo;
}

double scene_light_pmf(const struct ptpb_scene *s, int light)
{
    if (!s || light < 0 || light >= s->n_lights || !s->light_cdf)
        return 0.0;
    return s->light_cdf[light + 1] - s->light_cdf[light];
}

void ptpb_scene_destroy(ptpb_scene *scene)
{
    if (!scene)
        return;
    for (int i = 0; scene->shapes && i < scene->n_shapes; i++)
        shape_fini(&scene->shapes[i]);
    geometry_destroy(scene->geometry);
    free(scene->shapes);
    free(scene->lights);
    nlos_camera_destroy(scene->camera.nlos);
    free(scene->light_cdf);
    free(scene->bsdfs);
    for (int i = 0; scene->media && i < scene->n_media; i++)
        medium_fini(&scene->media[i]);
    free(scene->media);
    cJSON_Delete(scene->root);
    free(scene->integrator.settings);
    free(scene->path);
    free(scene->dir);
    free(scene);
}

void ptpb_scene_film_dims(const ptpb_scene *scene, int *width, int *height, int *bins)
{
    *width = scene->camera.width;
    *height = scene->camera.height;
    *bins = scene->transient.enabled ? scene->transient.bins : 1;
}

size_t ptpb_scene_film_bytes(const ptpb_scene *scene)
{
    int w, h, bins;
    ptpb_scene_film_dims(scene, &w, &h, &bins);
    return film_bytes(w, h, bins);
}

/* ---------------------------------------------------------------- ptpb info */

static const char *medium_name(const struct ptpb_scene *s, int m)
{
    return m >= 0 && m < s->n_media ? s->media[m].name : "vacuum";
}

static void print_rgb(FILE *f, rgb c)
{
    if (c.r == c.g && c.g == c.b)
        fprintf(f, "%g", c.r);
    else
        fprintf(f, "[%g, %g, %g]", c.r, c.g, c.b);
}

static void print_media(const struct ptpb_scene *s, FILE *f)
{
    fprintf(f, "media: %d\n", s->n_media);
    for (int i = 0; i < s->n_media; i++) {
        const struct medium *m = &s->media[i];
        char kind[512];
        const char *unit = medium_describe(m, kind, sizeof kind);
        fprintf(f, "  [%d] %s: %s", i, m->name, kind);
        fprintf(f, "sigma_s ");
        print_rgb(f, m->sigma_s);
        fprintf(f, "%s, sigma_a ", unit);
        print_rgb(f, m->sigma_a);
        fprintf(f, "%s, sigma_t ", unit);
        print_rgb(f, m->sigma_t);
        fprintf(f, "%s, phase %s", unit, m->phase.type == PHASE_HG ? "henyey_greenstein" : "isotropic");
        if (m->phase.type == PHASE_HG)
            fprintf(f, " (g = %g)", m->phase.g);
        fprintf(f, ", ior %g", m->ior);
        if (m->delay.type == DELAY_EXPONENTIAL)
            fprintf(f, ", exponential delay (mean %g ns)", m->delay.mean_ns);
        fputc('\n', f);
    }
}

static const char *bsdf_type_name(enum bsdf_type t)
{
    switch (t) {
    case BSDF_LAMBERT:
        return "lambert";
    case BSDF_MIRROR:
        return "mirror";
    case BSDF_DIELECTRIC:
        return "dielectric";
    case BSDF_NULL:
        return "null";
    }
    return "?";
}

static void print_bsdfs(const struct ptpb_scene *s, FILE *f)
{
    fprintf(f, "bsdfs: %d\n", s->n_bsdfs);
    for (int i = 0; i < s->n_bsdfs; i++) {
        const struct bsdf *b = &s->bsdfs[i];
        fprintf(f, "  [%d] %s: %s, albedo ", i, b->name, bsdf_type_name(b->type));
        print_rgb(f, b->albedo);
        if (b->type == BSDF_DIELECTRIC)
            fprintf(f, ", ior %g", b->ior);
        fputc('\n', f);
    }
}

static const char *shape_type_name(enum shape_type t)
{
    switch (t) {
    case SHAPE_QUAD:
        return "quad";
    case SHAPE_SPHERE:
        return "sphere";
    case SHAPE_CUBE:
        return "cube";
    case SHAPE_MESH:
        return "mesh";
    }
    return "?";
}

static void print_shapes(const struct ptpb_scene *s, FILE *f)
{
    fprintf(f, "shapes: %d\n", s->n_shapes);
    for (int i = 0; i < s->n_shapes; i++) {
        const struct shape *sh = &s->shapes[i];
        fprintf(f, "  [%d] %s: %s, %d triangles, area %.4g m^2, bsdf %s", i, sh->name,
                shape_type_name(sh->type), sh->n_tris, sh->area, s->bsdfs[sh->bsdf].name);
        if (sh->has_media)
            fprintf(f, ", media in %s / out %s", medium_name(s, sh->int_medium), medium_name(s, sh->ext_medium));
        if (sh->light >= 0)
            fprintf(f, ", light [%d]", sh->light);
        fputc('\n', f);
    }
}

static void print_profile(FILE *f, const struct emission_profile *p)
{
    switch (p->type) {
    case PROFILE_PULSE:
        fprintf(f, "pulse at %g ns", p->t0_ns);
        break;
    case PROFILE_CONTINUOUS:
        fprintf(f, "continuous from %g ns", p->t0_ns);
        break;
    case PROFILE_GAUSSIAN:
        fprintf(f, "gaussian at %g ns, fwhm %g ns", p->t0_ns, p->fwhm_ns);
        break;
    }
}

static void print_light(const struct ptpb_scene *s, const struct light *l, FILE *f)
{
    switch (l->type) {
    case LIGHT_POINT:
        fprintf(f, "point at (%g, %g, %g), intensity ", l->position.x, l->position.y, l->position.z);
        print_rgb(f, l->intensity);
        fprintf(f, " W/sr");
        break;
    case LIGHT_SPOT:
        fprintf(f, "spot at (%g, %g, %g) towards (%.3g, %.3g, %.3g), cone %.3g deg, intensity ",
                l->position.x, l->position.y, l->position.z, l->axis.x, l->axis.y, l->axis.z,
                acos(l->cos_end) * 180.0 / PTPB_PI);
        print_rgb(f, l->intensity);
        fprintf(f, " W/sr");
        break;
    case LIGHT_LASER:
        fprintf(f, "laser spot at (%g, %g, %g), normal (%.3g, %.3g, %.3g), intensity ", l->position.x,
                l->position.y, l->position.z, l->axis.x, l->axis.y, l->axis.z);
        print_rgb(f, l->intensity);
        fprintf(f, " W/sr along the normal");
        break;
    case LIGHT_AREA:
        fprintf(f, "area (shape [%d]), radiance ", l->shape);
        print_rgb(f, l->radiance);
        fprintf(f, " W/(sr m^2)");
        break;
    }
    fprintf(f, ", power %.4g W, in %s, ", l->power, medium_name(s, l->medium));
    print_profile(f, &l->profile);
}

static void print_lights(const struct ptpb_scene *s, FILE *f)
{
    fprintf(f, "lights: %d\n", s->n_lights);
    for (int i = 0; i < s->n_lights; i++) {
        fprintf(f, "  [%d] %s: ", i, s->lights[i].name);
        print_light(s, &s->lights[i], f);
        fprintf(f, ", pick %.3g\n", scene_light_pmf(s, i));
    }
}

static void print_settings(const struct ptpb_scene *s, FILE *f)
{
    const struct camera *c = &s->camera;
    const struct transient_settings *t = &s->transient;
    const struct nlos_camera *n = c->nlos;
    if (n)
        fprintf(f, "camera: nlos %s scan, %dx%d sensor points over %g x %g m around (%g, %g, %g), sensor at (%g, %g, "
                "%g), laser at (%g, %g, %g), first and last legs %s, wall front in %s\n",
                n->scan == NLOS_CONFOCAL ? "confocal" : "single", n->res[0], n->res[1], n->size[0], n->size[1],
                n->center.x, n->center.y, n->center.z, n->sensor_origin.x, n->sensor_origin.y, n->sensor_origin.z,
                n->laser_origin.x, n->laser_origin.y, n->laser_origin.z, n->legs ? "timed" : "not timed",
                medium_name(s, n->medium));
    else
        fprintf(f, "camera: pinhole %dx%d, fov %g deg, at (%g, %g, %g) looking (%.3g, %.3g, %.3g), in %s\n",
                c->width, c->height, c->fov_deg, c->position.x, c->position.y, c->position.z, c->forward.x,
                c->forward.y, c->forward.z, medium_name(s, c->medium));
    if (t->enabled)
        fprintf(f, "transient: %g .. %g ns, %d bins of %.4g ns%s\n", t->t_min_ns, t->t_max_ns, t->bins,
                (t->t_max_ns - t->t_min_ns) / t->bins, t->unwarp ? ", unwarped" : "");
    else
        fprintf(f, "transient: off (steady state, 1 bin)\n");
    fprintf(f, "integrator: %s, max_bounces %d, rr_depth %d\n", s->integrator.type,
            s->integrator.max_bounces, s->integrator.rr_depth);
    fprintf(f, "renderer: spp %d, seed %llu, threads %d%s", s->renderer.spp,
            (unsigned long long)s->renderer.seed, s->renderer.threads,
            s->renderer.threads ? "" : " (all cores)");
    if (s->renderer.timeout_s > 0)
        fprintf(f, ", timeout %g s", s->renderer.timeout_s);
    fputc('\n', f);
}

void ptpb_scene_print_info(const ptpb_scene *scene, FILE *stream)
{
    FILE *f = stream ? stream : stdout;
    const bbox *b = &scene->bounds;
    fprintf(f, "scene: %s\n", scene->path);
    print_media(scene, f);
    print_bsdfs(scene, f);
    print_shapes(scene, f);
    print_lights(scene, f);
    print_settings(scene, f);
    if (b->lo.x <= b->hi.x)
        fprintf(f, "bounds: (%g, %g, %g) .. (%g, %g, %g)\n", b->lo.x, b->lo.y, b->lo.z, b->hi.x, b->hi.y,
                b->hi.z);
    size_t bytes = ptpb_scene_film_bytes(scene);
    if (bytes == SIZE_MAX)
        fprintf(f, "film memory: too large to address (the size overflows 64 bits)\n");
    else
        fprintf(f, "film memory: %.1f MiB\n", (double)bytes / (1024.0 * 1024.0));
}

const char *ptpb_scene_integrator(const struct ptpb_scene *s) { return s->integrator.type; }
int ptpb_scene_max_bounces(const struct ptpb_scene *s) { return s->integrator.max_bounces; }
int ptpb_scene_rr_depth(const struct ptpb_scene *s) { return s->integrator.rr_depth; }
