/* physics_util.c - see physics_util.h. */
#include "physics_util.h"

#include "check.h"

#include "core/units.h"
#include "film/film.h"
#include "film/temporal.h"
#include "lights/light.h"
#include "media/medium.h"
#include "scene/scene.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

ptpb_scene *phys_load(const char *json, const char *const *overrides, int n_overrides)
{
    char path[] = "/tmp/ptpb_test_XXXXXX.json";
    int fd = mkstemps(path, 5);
    if (fd < 0 || write(fd, json, strlen(json)) != (ssize_t)strlen(json)) {
        perror("phys_load");
        exit(2);
    }
    close(fd);
    ptpb_scene *s = NULL;
    if (ptpb_scene_load(path, overrides, n_overrides, NULL, &s) != PTPB_OK) {
        fprintf(stderr, "phys_load: %s\n", ptpb_error_message());
        exit(2);
    }
    unlink(path);
    return s;
}

void phys_render_stats(ptpb_scene *scene, int runs, uint64_t seed0, struct phys_stats *out)
{
    double *sum = NULL, *sum2 = NULL;
    out->run_data = NULL;
    out->runs = runs;
    size_t n = 0, np = 0;
    for (int k = 0; k < runs; k++) {
        ptpb_render_options o;
        ptpb_render_options_default(&o);
        o.seed_set = 1;
        o.seed = seed0 + (uint64_t)k;
        ptpb_film *f;
        if (ptpb_render(scene, &o, &f) != PTPB_OK) {
            fprintf(stderr, "render: %s\n", ptpb_error_message());
            exit(2);
        }
        if (!sum) {
            ptpb_film_dims(f, &out->w, &out->h, &out->bins);
            n = (size_t)out->w * out->h * out->bins * 3;
            np = (size_t)out->w * out->h * 3;
            sum = calloc(n, sizeof *sum);
            sum2 = calloc(n, sizeof *sum2);
            out->steady_mean = calloc(np, sizeof(double));
        }
        const float *d = ptpb_film_data(f);
        for (size_t i = 0; i < n; i++) {
            sum[i] += d[i];
            sum2[i] += (double)d[i] * d[i];
        }
        if (!out->run_data)
            out->run_data = calloc(n * (size_t)runs, sizeof(double));
        for (size_t i = 0; i < n; i++)
            out->run_data[(size_t)k * n + i] = d[i];
        const double *st = ptpb_film_steady(f);
        for (size_t i = 0; i < np; i++)
            out->steady_mean[i] += st[i] / runs;
        ptpb_film_destroy(f);
    }
    for (size_t i = 0; i < n; i++) {
        double m = sum[i] / runs, var = fmax(0.0, sum2[i] / runs - m * m) * runs / (runs - 1.0);
        sum[i] = m;
        sum2[i] = sqrt(var / runs);
    }
    out->mean = sum;
    out->se = sum2;
}

void phys_stats_free(struct phys_stats *s)
{
    free(s->mean);
    free(s->se);
    free(s->steady_mean);
    free(s->run_data);
}

void phys_group_stats(const struct phys_stats *s, const int *group, int n_groups, double *mean, double *se)
{
    size_t n = (size_t)s->w * s->h * s->bins * 3;
    double *acc = calloc((size_t)n_groups, sizeof *acc);
    int *nonzero = calloc((size_t)n_groups, sizeof *nonzero);
    for (int g = 0; g < n_groups; g++)
        mean[g] = se[g] = 0;
    for (int k = 0; k < s->runs; k++) {
        for (int g = 0; g < n_groups; g++)
            acc[g] = 0;
        for (size_t i = 0; i < n; i++)
            if (group[i] >= 0)
                acc[group[i]] += s->run_data[(size_t)k * n + i];
        for (int g = 0; g < n_groups; g++) {
            mean[g] += acc[g];
            se[g] += acc[g] * acc[g];
            nonzero[g] += acc[g] != 0;
        }
    }
    for (int g = 0; g < n_groups; g++) {
        double m = mean[g] / s->runs, var = fmax(0.0, se[g] / s->runs - m * m) * s->runs / (s->runs - 1.0);
        mean[g] = m;
        se[g] = sqrt(var / s->runs);
        /* too few runs saw this cell for a standard error: unresolved */
        if (2 * nonzero[g] < s->runs)
            se[g] = INFINITY;
    }
    free(acc);
    free(nonzero);
}

int phys_compare(const char *what, const double *mean, const double *se, const double *ref,
                 const double *qerr, int n, double z_max, double *chi2)
{
    int fails = 0, worst = -1, counted = 0, skipped = 0;
    double worst_z = 0, z2 = 0, ref_total = 0, ref_skipped = 0;
    for (int i = 0; i < n; i++) {
        ref_total += fabs(ref[i]);
        if (isinf(se[i])) {
            skipped++;
            ref_skipped += fabs(ref[i]);
            continue;
        }
        double tol = z_max * se[i] + (qerr ? qerr[i] : 0.0) + 1e-12;
        double diff = fabs(mean[i] - ref[i]);
        if (diff > tol)
            fails++;
        double z = diff / tol * z_max;
        if (z > worst_z) {
            worst_z = z;
            worst = i;
        }
        if (se[i] > 0) {
            double zz = fmax(0.0, diff - (qerr ? qerr[i] : 0.0)) / se[i];
            z2 += zz * zz;
            counted++;
        }
    }
    if (chi2)
        *chi2 = counted ? z2 / counted : 0.0;
    /* unresolved cells may hold only a sliver of the reference */
    if (ref_skipped > 0.01 * ref_total) {
        printf("%s: %d unresolved cells hold %.2f%% of the reference\n", what, skipped, 100 * ref_skipped / ref_total);
        fails++;
    }
    if (worst >= 0)
        printf("%s: %d cells, worst cell %d: mean %.6g ref %.6g se %.3g (%.2f of the %.1f-sigma tolerance), "
               "mean z^2 %.3f, %d unresolved, %d failing\n",
               what, n, worst, mean[worst], ref[worst], se[worst], worst_z / z_max, z_max,
               counted ? z2 / counted : 0.0, skipped, fails);
    return fails;
}

/* A pulse contribution at t_ns delayed by an exponential of mean tau: bin [a, b) gets the
 * exponential's integral over it. */
static void deposit_delayed(struct ptpb_film *f, int px, int py, double t_ns, rgb w, double tau)
{
    double *bins = film_pixel_bins(f, px, py);
    for (int j = 0; j < f->bins; j++) {
        double a = f->t_min_ns + j * f->bin_ns, b = a + f->bin_ns;
        if (b <= t_ns)
            continue;
        double frac = exp(-(fmax(a, t_ns) - t_ns) / tau) - exp(-(b - t_ns) / tau);
        bins[3 * j] += w.r * frac, bins[3 * j + 1] += w.g * frac, bins[3 * j + 2] += w.b * frac;
    }
    size_t pix = (size_t)py * f->width + px;
    f->steady[3 * pix] += w.r, f->steady[3 * pix + 1] += w.g, f->steady[3 * pix + 2] += w.b;
}

void phys_film_to_cells(struct ptpb_film *f, double *out)
{
    film_finish(f);
    size_t cells = (size_t)f->width * f->height * f->bins * 3;
    for (size_t i = 0; i < cells; i++)
        out[i] = f->data[i];
    ptpb_film_destroy(f);
}

void phys_single_scatter_reference(const struct ptpb_scene *s, int sub, int n, const struct phys_kernel *k,
                                   double *out)
{
    const struct medium *m = &s->media[0];
    const struct light *l = &s->lights[0];
    const struct camera *cam = &s->camera;
    struct ptpb_film *f;
    film_create(cam->width, cam->height, &s->transient, &f);
    for (int py = 0; py < cam->height; py++)
        for (int px = 0; px < cam->width; px++) {
            for (int a = 0; a < sub; a++)
                for (int b = 0; b < sub; b++) {
                    vec3 d = camera_ray_dir(cam, px, py, (a + 0.5) / sub, (b + 0.5) / sub);
                    vec3 oc = v3_sub(l->position, cam->position);
                    double delta = v3_dot(oc, d), D = v3_length(v3_sub(oc, v3_scale(d, delta)));
                    double th0 = atan2(-delta, D), th1 = 0.5 * PTPB_PI, dth = (th1 - th0) / n;
                    for (int i = 0; i < n; i++) {
                        double th = th0 + (i + 0.5) * dth, sr = delta + D * tan(th);
                        vec3 x = v3_madd(cam->position, d, sr);
                        vec3 to_light = v3_sub(l->position, x);
                        double r = v3_length(to_light);
                        double ph = phase_eval(&m->phase, v3_dot(d, v3_scale(to_light, 1.0 / r)));
                        rgb w = rgb_scale(rgb_mul(rgb_mul(m->sigma_s, l->intensity), rgb_exp_neg(m->sigma_t, sr + r)),
                                          ph / D * dth / (sub * sub));
                        double opl = m->ior * (s->transient.unwarp ? r : sr + r);
                        if (k && k->delay_ns > 0)
                            deposit_delayed(f, px, py, units_opl_to_ns(opl) + l->profile.t0_ns, w, k->delay_ns);
                        else if (k)
                            film_deposit_kernel(f, px, py, units_opl_to_ns(opl), w, &l->profile, k->kernel, k->h_ns,
                                                0.5, 0.25);
                        else
                            film_deposit(f, px, py, units_opl_to_ns(opl), w, &l->profile);
                    }
                }
            f->samples[py * cam->width + px] = 1;
        }
    phys_film_to_cells(f, out);
}

void phys_plane_reference(const struct ptpb_scene *s, int sub, double *out)
{
    const struct camera *cam = &s->camera;
    const struct light *l = &s->lights[0];
    rgb albedo = s->bsdfs[s->shapes[0].bsdf].albedo;
    struct ptpb_film *f;
    film_create(cam->width, cam->height, &s->transient, &f);
    for (int py = 0; py < cam->height; py++)
        for (int px = 0; px < cam->width; px++) {
            for (int a = 0; a < sub; a++)
                for (int b = 0; b < sub; b++) {
                    vec3 d = camera_ray_dir(cam, px, py, (a + 0.5) / sub, (b + 0.5) / sub);
                    if (d.y >= 0)
                        continue;
                    double t = -cam->position.y / d.y;
                    vec3 x = v3_madd(cam->position, d, t), tl = v3_sub(l->position, x);
                    double r = v3_length(tl), cosl = tl.y / r;
                    rgb v = rgb_scale(rgb_mul(albedo, l->intensity), PTPB_INV_PI * cosl / (r * r) / (sub * sub));
                    double opl = s->transient.unwarp ? r : t + r;
                    film_deposit(f, px, py, units_opl_to_ns(opl), v, &l->profile);
                }
            f->samples[py * cam->width + px] = 1;
        }
    phys_film_to_cells(f, out);
}

void phys_compare_runs(const char *what, const struct phys_stats *a, const struct phys_stats *b, double allow)
{
    int np = a->w * a->h, T = a->bins;
    size_t n = (size_t)np * T * 3;
    int *gp = malloc(n * sizeof *gp), *gb = malloc(n * sizeof *gb), *gt = malloc(n * sizeof *gt);
    for (int p = 0; p < np; p++)
        for (int j = 0; j < T; j++)
            for (int c = 0; c < 3; c++) {
                size_t i = ((size_t)p * T + j) * 3 + c;
                gp[i] = p * 3 + c;
                gb[i] = j * 3 + c;
                gt[i] = 0;
            }
    const struct {
        const char *name;
        const int *g;
        int n;
    } sets[3] = {{"per pixel", gp, np * 3}, {"per time bin", gb, T * 3}, {"total", gt, 1}};
    for (int k = 0; k < 3; k++) {
        int m = sets[k].n;
        double *ma = malloc(m * 8 * 5), *sa = ma + m, *mb = sa + m, *sb = mb + m, *q = sb + m;
        phys_group_stats(a, sets[k].g, m, ma, sa);
        phys_group_stats(b, sets[k].g, m, mb, sb);
        for (int i = 0; i < m; i++) {
            sa[i] = sqrt(sa[i] * sa[i] + sb[i] * sb[i]);
            q[i] = allow * mb[i];
        }
        char name[256];
        snprintf(name, sizeof name, "%s: %s", what, sets[k].name);
        if (k == 2)
            printf("%s: a %.6g, b %.6g: %+.2f%% +- %.2f%%\n", name, ma[0], mb[0],
                   100 * (ma[0] / mb[0] - 1), 100 * sa[0] / mb[0]);
        CHECK(phys_compare(name, ma, sa, mb, q, m, 5.0, NULL) == 0);
        free(ma);
    }
    free(gp), free(gb), free(gt);
}
