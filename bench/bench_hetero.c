/* bench_hetero.c - the cost of heterogeneous media: the smoke plume of
 * bench/scenes/smoke_bench.json (a 40 x 56 x 40 .vol grid, sigma_t 14 /m per unit density,
 * inside a null cube over a floor and a wall, point light in the plume) against its
 * homogeneous equivalent (the same cube filled with the grid's mean density), with 1 and 2
 * threads:
 *   - path tracer camera paths per second (renderer.spp samples over the image),
 *   - photon tracer light paths and beams stored per second (short beams, and long beams),
 *   - one progressive_photon_beams iteration (trace, BVH, camera pass): short beams need
 *     no transmittance at query time in grey media, long beams ratio-track it along the
 *     beam at every query (the choice measured: tabulating it per beam is not done).
 * Prints one line per figure and appends CSV lines. Usage: bench_hetero [SCENE] [CSV] */
#include <stdio.h>
#include <stdlib.h>

#include "integrators/integrator.h"
#include "media/grid.h"
#include "photons/photon_tracer.h"
#include "scene/scene.h"

static ptpb_scene *load(const char *path, const char *const *sets, int n)
{
    ptpb_scene *s;
    /* the bench scene reads scenes/smoke_plume.vol, outside bench/scenes/ */
    ptpb_load_options o;
    ptpb_load_options_default(&o);
    o.overrides = sets;
    o.n_overrides = n;
    o.allow_outside = 1;
    if (ptpb_scene_load_with(path, NULL, &o, &s) != PTPB_OK) {
        fprintf(stderr, "bench_hetero: %s\n", ptpb_error_message());
        exit(2);
    }
    return s;
}

static double render_seconds(ptpb_scene *s, int threads, double *samples)
{
    ptpb_render_options o;
    ptpb_render_options_default(&o);
    o.threads = threads;
    ptpb_film *f;
    if (ptpb_render(s, &o, &f) != PTPB_OK) {
        fprintf(stderr, "bench_hetero: %s\n", ptpb_error_message());
        exit(1);
    }
    int w, h, t;
    ptpb_film_dims(f, &w, &h, &t);
    *samples = (double)w * h * (double)ptpb_film_samples(f);
    double secs = ptpb_film_wall_seconds(f);
    ptpb_film_destroy(f);
    return secs;
}

static void bench(const char *what, const char *path, const char *const *sets, int n, FILE *csv)
{
    ptpb_scene *s = load(path, sets, n);
    for (int threads = 1; threads <= 2; threads++) {
        double samples, secs = render_seconds(s, threads, &samples);
        printf("%s path_tracer threads=%d time=%.3fs paths/s=%.0f\n", what, threads, secs, samples / secs);
        if (csv)
            fprintf(csv, "%s_path_tracer,%d,%.0f,%.4f,%.0f\n", what, threads, samples, secs, samples / secs);
        for (int long_beams = 0; long_beams <= 1; long_beams++) {
            int paths = 20000, iters = 3;
            struct photon_settings set = {paths, 8, 5, long_beams, 0, 1, INFINITY, 0};
            struct photon_tracer pt;
            if (photon_tracer_init(&pt, s, &set) != PTPB_OK)
                exit(1);
            photon_tracer_run(&pt, s, 0, threads); /* warm-up: arenas grow once */
            double t0 = render_now_seconds();
            for (int i = 1; i <= iters; i++)
                photon_tracer_run(&pt, s, i, threads);
            double trace = (render_now_seconds() - t0) / iters;
            const char *kind = long_beams ? "long" : "short";
            printf("%s photon_tracer %s beams threads=%d paths/s=%.0f beams=%zu beams/s=%.0f\n", what, kind, threads,
                   paths / trace, pt.beams.n, pt.beams.n / trace);
            if (csv)
                fprintf(csv, "%s_beams_%s,%d,%d,%zu,%.4f,%.0f\n", what, kind, threads, paths, pt.beams.n, trace,
                        pt.beams.n / trace);
            photon_tracer_fini(&pt);
        }
    }
    ptpb_scene_destroy(s);
    /* one progressive photon beams iteration per beam kind, 2 threads */
    for (int long_beams = 0; long_beams <= 1; long_beams++) {
        const char *pb[8];
        int k = 0;
        for (int i = 0; i < n; i++)
            pb[k++] = sets[i];
        pb[k++] = "integrator={\"type\": \"progressive_photon_beams\", \"max_bounces\": 8, \"iterations\": 2,"
                  " \"photons_per_iteration\": 20000, \"spp_per_iteration\": 2}";
        pb[k++] = long_beams ? "integrator.long_beams=true" : "integrator.long_beams=false";
        ptpb_scene *p = load(path, pb, k);
        double samples, secs = render_seconds(p, 2, &samples);
        printf("%s progressive_photon_beams %s beams threads=2 time/iteration=%.3fs\n", what,
               long_beams ? "long" : "short", secs / 2);
        if (csv)
            fprintf(csv, "%s_pb_%s,2,%.0f,%.4f,%.4f\n", what, long_beams ? "long" : "short", samples, secs,
                    secs / 2);
        ptpb_scene_destroy(p);
    }
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 && argv[1][0] ? argv[1] : "bench/scenes/smoke_bench.json";
    FILE *csv = argc > 2 && argv[2][0] ? fopen(argv[2], "a") : NULL;
    ptpb_scene *s = load(path, NULL, 0);
    const struct medium *m = &s->media[0];
    if (m->type != MEDIUM_GRID) {
        fprintf(stderr, "bench_hetero: %s: media[0] is not a grid\n", path);
        return 2;
    }
    /* the homogeneous equivalent: the grid's mean density over its box */
    double mean = m->grid->d_mean;
    char hom[512];
    snprintf(hom, sizeof hom,
             "media[0]={\"name\": \"%s\", \"type\": \"homogeneous\", \"sigma_s\": [%.9g, %.9g, %.9g],"
             " \"sigma_a\": [%.9g, %.9g, %.9g], \"phase_function\": {\"type\": \"henyey_greenstein\", \"g\": %g}}",
             m->name, m->sigma_s.r * mean, m->sigma_s.g * mean, m->sigma_s.b * mean, m->sigma_a.r * mean,
             m->sigma_a.g * mean, m->sigma_a.b * mean, m->phase.g);
    printf("grid %d x %d x %d, mean density %.4g, majorant %.4g /m; homogeneous equivalent sigma_t %.4g /m\n",
           m->grid->nx, m->grid->ny, m->grid->nz, mean, rgb_max(medium_majorant(m)), rgb_max(m->sigma_t) * mean);
    ptpb_scene_destroy(s);
    bench("grid", path, NULL, 0, csv);
    const char *sets[] = {hom};
    bench("homogeneous", path, sets, 1, csv);
    if (csv)
        fclose(csv);
    return 0;
}
