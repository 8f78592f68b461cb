/* bench_beams.c - throughput of the photon-beam machinery on the fixed benchmark scene
 * (bench/scenes/cornell_fog_bench.json), with 1 and 2 threads:
 *   - light paths traced per second and beams stored per second (photon_tracer_run),
 *   - BVH build time over the beams,
 *   - camera-ray x beam queries per second (1D: every camera ray of the image, its
 *     first medium segment to the first surface, all beams within R reported), with
 *     the mean number of beams found per query: one ray at a time, and 2 x 2 and
 *     8 x 8 pixel tiles of rays walking the tree together;
 *   - the same for photon points (photon_points: scattering vertices stored instead of
 *     beams, point x beam 2D queries).
 * Prints one line per figure and appends CSV lines. Usage: bench_beams [SCENE] [CSV] [PATHS] */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>

#include "camera/camera.h"
#include "geometry/geometry.h"
#include "integrators/integrator.h"
#include "photons/beam_bvh.h"
#include "photons/photon_tracer.h"
#include "scene/scene.h"

struct counter {
    long found;
};

static void visit(void *ctx, const struct beam_hit *hit)
{
    (void)hit;
    ((struct counter *)ctx)->found++;
}

/* The query of camera ray p (pixel index): its first medium segment, from the open front
 * of the box to the first surface. */
static struct beam_query query_of(const struct ptpb_scene *s, int p, enum beam_query_kind kind)
{
    const struct camera *c = &s->camera;
    vec3 d = camera_ray_dir(c, p % c->width, p / c->width, 0.5, 0.5);
    struct hit h;
    /* the camera sits outside the box: start the segment at the open front */
    int hit = geometry_intersect(s->geometry, c->position, d, 0.0, INFINITY, &h);
    vec3 o = hit ? v3_madd(h.p, d, 1e-5) : c->position;
    int hit2 = geometry_intersect(s->geometry, o, d, 0.0, INFINITY, &h);
    struct beam_query q = {o, d, hit2 ? h.t : 10.0, 0, 1 << 30, kind};
    return q;
}

/* Every camera ray of the image, `repeat` times, in side x side pixel tiles: side 1 one
 * ray at a time (beam_bvh_query), else the tile's rays walk the tree together
 * (beam_bvh_query_batch). Returns seconds. */
static double query_all(const struct ptpb_scene *s, const struct beam_bvh *bvh, enum beam_query_kind kind,
                        int threads, int repeat, int side, long *found)
{
    const struct camera *c = &s->camera;
    int qw = (c->width + side - 1) / side, qh = (c->height + side - 1) / side;
    long total = 0;
    double t0 = render_now_seconds();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) reduction(+ : total)
    for (int i = 0; i < qw * qh * repeat; i++) {
        int tile = i % (qw * qh), x = side * (tile % qw), y = side * (tile / qw);
        struct beam_query q[BEAM_BATCH];
        struct counter k[BEAM_BATCH];
        void *ctx[BEAM_BATCH];
        int n = 0;
        for (int dy = 0; dy < side; dy++)
            for (int dx = 0; dx < side; dx++)
                if (x + dx < c->width && y + dy < c->height) {
                    q[n] = query_of(s, (y + dy) * c->width + x + dx, kind);
                    k[n].found = 0;
                    ctx[n] = &k[n];
                    n++;
                }
        if (side > 1)
            beam_bvh_query_batch(bvh, q, n, visit, ctx);
        else
            beam_bvh_query(bvh, &q[0], visit, ctx[0]);
        for (int j = 0; j < n; j++)
            total += k[j].found;
    }
    *found = total;
    return render_now_seconds() - t0;
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 && argv[1][0] ? argv[1] : "bench/scenes/cornell_fog_bench.json";
    FILE *csv = argc > 2 && argv[2][0] ? fopen(argv[2], "a") : NULL;
    int paths = argc > 3 ? atoi(argv[3]) : 20000;
    ptpb_scene *s;
    if (ptpb_scene_load(path, NULL, 0, NULL, &s) != PTPB_OK) {
        fprintf(stderr, "bench_beams: %s\n", ptpb_error_message());
        return 2;
    }
    double radius = 0.01 * bbox_diagonal(s->bounds);
    for (int points = 0; points <= 1; points++)
    for (int threads = 1; threads <= 2; threads++) {
        const char *what = points ? "points" : "beams";
        struct photon_settings set = {paths, 8, 5, 0, 0, 1, INFINITY, points};
        struct photon_tracer pt;
        if (photon_tracer_init(&pt, s, &set) != PTPB_OK)
            return 1;
        photon_tracer_run(&pt, s, 0, threads); /* warm-up: arenas grow once */
        double t0 = render_now_seconds();
        int iters = 3;
        for (int i = 1; i <= iters; i++)
            photon_tracer_run(&pt, s, i, threads);
        double trace = (render_now_seconds() - t0) / iters;
        size_t beams = pt.beams.n;
        struct beam_bvh bvh;
        beam_bvh_init(&bvh);
        t0 = render_now_seconds();
        beam_bvh_build(&bvh, pt.beams.beams, beams, radius, threads);
        double build = render_now_seconds() - t0;
        int repeat = 2;
        double queries = (double)s->camera.width * s->camera.height * repeat;
        printf("%s threads=%d paths=%d stored=%zu trace=%.3fs paths/s=%.0f stored/s=%.0f\n", what, threads, paths,
               beams, trace, paths / trace, beams / trace);
        printf("%s threads=%d bvh_build=%.3fs (%zu stored, R=%.4g m, %zu pieces, %.1f MB)\n", what, threads, build,
               beams, radius, bvh.n_pieces, beam_bvh_bytes(&bvh) / 1e6);
        static const int sides[3] = {1, 2, 8};
        static const char *const label[3] = {"", " batched (2x2 rays)", " batched (8x8 rays)"};
        double qt[3];
        long found[3];
        for (int v = 0; v < 3; v++) {
            qt[v] = query_all(s, &bvh, points ? BEAM_QUERY_POINT : BEAM_QUERY_1D, threads, repeat, sides[v], &found[v]);
            printf("%s threads=%d%s queries=%.0f time=%.3fs queries/s=%.0f found/query=%.1f\n", what, threads, label[v],
                   queries, qt[v], queries / qt[v], found[v] / queries);
        }
        if (csv) {
            static const char *const tag[3] = {"", "_batched", "_batched8"};
            fprintf(csv, "%s_trace,%d,%d,%zu,%.4f,%.0f\n", what, threads, paths, beams, trace, beams / trace);
            for (int v = 0; v < 3; v++)
                fprintf(csv, "%s_query%s,%d,%.0f,%.1f,%.4f,%.0f\n", what, tag[v], threads, queries,
                        found[v] / queries, qt[v], queries / qt[v]);
        }
        beam_bvh_fini(&bvh);
        photon_tracer_fini(&pt);
    }
    if (csv)
        fclose(csv);
    ptpb_scene_destroy(s);
    return 0;
}
