/* bench_path_tracer.c - throughput of the reference transient path tracer on a fixed
 * scene (bench/scenes/cornell_fog_bench.json: foggy Cornell box, glass and mirror
 * spheres, point light, 64 x 64 x 128 bins, max_bounces 8), with 1 and 2 threads.
 * Prints camera paths per second and writes a CSV line per thread count.
 * Usage: bench_path_tracer [SCENE] [CSV] [SPP] */
#include <stdio.h>
#include <stdlib.h>

#include "ptpb.h"

int main(int argc, char **argv)
{
    const char *path = argc > 1 && argv[1][0] ? argv[1] : "bench/scenes/cornell_fog_bench.json";
    const char *csv = argc > 2 ? argv[2] : NULL;
    const char *spp = argc > 3 ? argv[3] : "128";
    char set_spp[64];
    snprintf(set_spp, sizeof set_spp, "renderer.spp=%s", spp);
    const char *overrides[] = {set_spp};
    ptpb_scene *s;
    if (ptpb_scene_load(path, overrides, 1, NULL, &s) != PTPB_OK) {
        fprintf(stderr, "bench: %s\n", ptpb_error_message());
        return 2;
    }
    FILE *out = csv ? fopen(csv, "a") : NULL;
    for (int threads = 1; threads <= 2; threads++) {
        ptpb_render_options o;
        ptpb_render_options_default(&o);
        o.threads = threads;
        ptpb_film *f;
        if (ptpb_render(s, &o, &f) != PTPB_OK) {
            fprintf(stderr, "bench: %s\n", ptpb_error_message());
            return 1;
        }
        int w, h, t;
        ptpb_film_dims(f, &w, &h, &t);
        double paths = (double)w * h * (double)ptpb_film_samples(f), secs = ptpb_film_wall_seconds(f);
        printf("path_tracer threads=%d pixels=%dx%d bins=%d spp=%llu time=%.3fs paths/s=%.0f\n", threads, w, h, t,
               (unsigned long long)ptpb_film_samples(f), secs, paths / secs);
        if (out)
            fprintf(out, "path_tracer,%d,%d,%d,%d,%llu,%.4f,%.0f\n", threads, w, h, t,
                    (unsigned long long)ptpb_film_samples(f), secs, paths / secs);
        ptpb_film_destroy(f);
    }
    if (out)
        fclose(out);
    ptpb_scene_destroy(s);
    return 0;
}
