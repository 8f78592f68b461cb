/* bench_peer.c - the peer case of issue 8 (bench/scenes/peer_infinite.json): an infinite
 * medium (sigma_s 0.5, sigma_a 0.1 /m, isotropic), a point light, the camera inside,
 * 64 x 64 pixels, 200 bins of 0.1 ns (0-20 ns, unwarped), beam x beam 1D, 1e5 light paths
 * per iteration, max_bounces 1, R_1 5 cm, temporal box T_1 0.15 ns.
 * Prints, for 1 and 2 threads: seconds per iteration of the whole cube (two runs each,
 * in turn: the faster counts); seconds per iteration of one 0.1 ns gate at 8 ns (t_min
 * 7.95, t_max 8.05, 1 bin); the peak resident memory of a render of the cube (2 threads,
 * in a child process, less that of a 4 x 4 pixel render of 10 light paths: the libraries
 * and the scene) next to film + one iteration's beams and BVH as the renderer holds them
 * (capacities); the image means at 6, 8 and 10 ns against the exact single scattering
 * (tests/physics_util.c, equiangular quadrature).
 * The accuracy: one run's image means scatter (a single 16-iteration run by about 1% at
 * 8 and 10 ns, see docs/benchmarks.md), so they are given for seeds 1 .. SEEDS (2 threads;
 * seed 1 is the scene's own, the 2-thread render above), with their average, its standard
 * error, one run's standard deviation, and the seed average's distance to the exact value
 * in standard errors: the estimator is centred on the exact value when that is small.
 * Ends with two "peer bars" lines: each of issue 8's bars (time, scaling, memory, the gate's
 * share, the seed average's accuracy) with the figure it is read from and yes / NO.
 * Usage: bench_peer [SCENE] [CSV] [ITERATIONS (16)] [SEEDS (8)] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "film/film.h"
#include "integrators/integrator.h"
#include "photons/beam_bvh.h"
#include "photons/photon_tracer.h"
#include "photons/progressive.h"
#include "physics_util.h"
#include "scene/scene.h"

/* Render (seed 0: the scene's own); returns the wall seconds. */
static double render_seed(const char *path, const char *const *set, int n_set, int threads, uint64_t seed,
                          ptpb_film **out)
{
    ptpb_scene *s;
    if (ptpb_scene_load(path, set, n_set, NULL, &s) != PTPB_OK) {
        fprintf(stderr, "bench_peer: %s\n", ptpb_error_message());
        exit(2);
    }
    ptpb_render_options o;
    ptpb_render_options_default(&o);
    o.threads = threads;
    o.seed_set = seed != 0;
    o.seed = seed;
    double t0 = render_now_seconds();
    if (ptpb_render(s, &o, out) != PTPB_OK) {
        fprintf(stderr, "bench_peer: %s\n", ptpb_error_message());
        exit(2);
    }
    double t = render_now_seconds() - t0;
    ptpb_scene_destroy(s);
    return t;
}

/* Peak resident memory (KiB) of one render in a child process. */
static long child_peak_kib(const char *path, const char *const *set, int n_set, int threads)
{
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0) {
        ptpb_film *f;
        render_seed(path, set, n_set, threads, 0, &f);
        ptpb_film_destroy(f);
        _exit(0);
    }
    int status;
    struct rusage ru;
    if (pid < 0 || wait4(pid, &status, 0, &ru) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
        return -1;
    return ru.ru_maxrss;
}

/* Mean over pixels and channels of bin j. */
static double image_mean(const float *d, int w, int h, int bins, int j)
{
    double sum = 0;
    for (int p = 0; p < w * h; p++)
        for (int k = 0; k < 3; k++)
            sum += d[((size_t)p * bins + j) * 3 + k];
    return sum / (3.0 * w * h);
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 && argv[1][0] ? argv[1] : "bench/scenes/peer_infinite.json";
    FILE *csv = argc > 2 && argv[2][0] ? fopen(argv[2], "a") : NULL;
    int iterations = argc > 3 && atoi(argv[3]) > 0 ? atoi(argv[3]) : 16;
    int n_seeds = argc > 4 && argv[4][0] ? atoi(argv[4]) : 8;
    char it[64];
    snprintf(it, sizeof it, "integrator.iterations=%d", iterations);
    const char *cube[] = {it};
    const char *gate[] = {it, "transient.t_min=7.95", "transient.t_max=8.05", "transient.bins=1"};
    /* the memory first, from a small process */
    const char *tiny[] = {"integrator.iterations=1", "integrator.photons_per_iteration=10", "camera.resolution=[4,4]",
                          "transient.bins=2"};
    long peak_kib = child_peak_kib(path, cube, 1, 2), floor_kib = child_peak_kib(path, tiny, 4, 2);
    ptpb_scene *s;
    if (ptpb_scene_load(path, cube, 1, NULL, &s) != PTPB_OK) {
        fprintf(stderr, "bench_peer: %s\n", ptpb_error_message());
        return 2;
    }
    int w = s->camera.width, h = s->camera.height, bins = s->transient.bins;
    double *ref = malloc(sizeof(double) * (size_t)w * h * bins * 3);
    phys_single_scatter_reference(s, 2, 4000, NULL, ref);
    double ref_mean[3];
    float *reff = malloc(sizeof(float) * (size_t)w * h * bins * 3);
    for (size_t i = 0; i < (size_t)w * h * bins * 3; i++)
        reff[i] = (float)ref[i];
    const int at[3] = {60, 80, 100}; /* bins [6, 6.1), [8, 8.1), [10, 10.1) ns */
    for (int k = 0; k < 3; k++)
        ref_mean[k] = image_mean(reff, w, h, bins, at[k]);
    /* the cube with 1 and 2 threads, twice in turn (1, 2, 1, 2): the host's speed drifts,
     * so each count keeps its faster run and the scaling compares those */
    double cube_s[2] = {INFINITY, INFINITY};
    double schedule[5]; /* R_1, T_1, alpha, beta_R, beta_T as the render ran them */
    ptpb_film *seed1 = NULL; /* the 2-thread cube: the scene's seed 1 */
    for (int run = 0; run < 2; run++)
        for (int threads = 1; threads <= 2; threads++) {
            ptpb_film *f;
            double t = render_seed(path, cube, 1, threads, 0, &f) / iterations;
            printf("peer threads=%d cube, run %d: %.3f s/iteration\n", threads, run + 1, t);
            cube_s[threads - 1] = fmin(cube_s[threads - 1], t);
            memcpy(schedule, f->schedule, sizeof schedule);
            if (threads == 2 && !seed1)
                seed1 = f;
            else
                ptpb_film_destroy(f);
        }
    double gate_share[2] = {0, 0}; /* the gate's time per iteration over the cube's */
    for (int threads = 1; threads <= 2; threads++) {
        ptpb_film *g;
        double t = cube_s[threads - 1], tg = render_seed(path, gate, 4, threads, 0, &g) / iterations;
        gate_share[threads - 1] = tg / t;
        printf("peer threads=%d cube: %.3f s/iteration (the faster run); gate (1 bin at 8 ns): %.3f s/iteration "
               "(%.3f of the cube)\n",
               threads, t, tg, tg / t);
        if (csv) {
            fprintf(csv, "peer_cube,%d,%d,%d,%d,%d,%.4f,%.4f\n", threads, w, h, bins, iterations, t, 1.0 / t);
            fprintf(csv, "peer_gate,%d,%d,%d,1,%d,%.4f,%.4f\n", threads, w, h, iterations, tg, 1.0 / tg);
        }
        ptpb_film_destroy(g);
    }
    printf("peer scaling 1 -> 2 threads: %.2fx\n", cube_s[0] / cube_s[1]);
    /* the estimator's accuracy over seeds 1 .. n_seeds (the same for any thread count: the
     * render's random numbers depend on the indices only) */
    if (n_seeds < 1)
        n_seeds = 1;
    double sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0};
    const double tol[3] = {0.02, 0.01, 0.01}; /* issue 8: 2% at 6 ns, 1% at 8 and 10 ns */
    int inside[3] = {0, 0, 0};
    for (int k = 1; k <= n_seeds; k++) {
        ptpb_film *f = seed1;
        if (k > 1)
            render_seed(path, cube, 1, 2, (uint64_t)k, &f);
        const float *d = ptpb_film_data(f);
        printf("peer seed %d image means against the exact single scattering:", k);
        for (int j = 0; j < 3; j++) {
            double e = image_mean(d, w, h, bins, at[j]) / ref_mean[j] - 1.0;
            sum[j] += e;
            sum2[j] += e * e;
            inside[j] += fabs(e) <= tol[j];
            printf(" %+.2f%%", 100.0 * e);
        }
        printf(" (6, 8, 10 ns)\n");
        ptpb_film_destroy(f);
    }
    double acc_m[3];
    for (int j = 0; j < 3; j++) {
        double m = acc_m[j] = sum[j] / n_seeds;
        double sd = n_seeds > 1 ? sqrt(fmax(0.0, (sum2[j] - n_seeds * m * m) / (n_seeds - 1))) : 0.0;
        double se = sd / sqrt((double)n_seeds);
        printf("peer image mean at %d ns over %d seeds: %+.2f%% +- %.2f%% (standard error, %.1f of them from the exact "
               "value; one run's standard deviation %.2f%%; %d of %d runs within %.0f%%)\n",
               at[j] / 10, n_seeds, 100.0 * m, 100.0 * se, se > 0 ? fabs(m) / se : 0.0, 100.0 * sd, inside[j], n_seeds,
               100.0 * tol[j]);
        if (csv)
            fprintf(csv, "peer_accuracy_%dns,2,%d,%d,%d,%d,%.5f,%.5f\n", at[j] / 10, w, h, n_seeds, iterations, m, se);
    }
    /* what one iteration holds: the film, the beams, the BVH (as the renderer builds it in
     * its last, largest iteration) */
    /* the scene's own light paths, R and T_1 (the renderer ends light paths at t_max + T_1) */
    const cJSON *ij = s->integrator.json;
    int paths = cJSON_GetNumberValue(cJSON_GetObjectItemCaseSensitive(ij, "photons_per_iteration")) > 0
                    ? (int)cJSON_GetNumberValue(cJSON_GetObjectItemCaseSensitive(ij, "photons_per_iteration"))
                    : 10000;
    double T1 = schedule[1];
    struct photon_settings ps = {paths, s->integrator.max_bounces, s->integrator.rr_depth, 0, 0, 1,
                                 s->transient.t_max_ns + (T1 > 0 ? T1 : 0.0), 0};
    struct photon_tracer pt;
    photon_tracer_init(&pt, s, &ps);
    photon_tracer_run(&pt, s, iterations - 1, 2);
    /* the last iteration's R, by the render's own schedule: the smallest R dices beams into
     * the most pieces, the largest BVH */
    struct progressive sched;
    progressive_init(&sched, schedule[0], schedule[1], schedule[2], schedule[3], schedule[4]);
    for (int i = 1; i < iterations; i++)
        progressive_advance(&sched);
    struct beam_bvh bvh;
    beam_bvh_init(&bvh);
    beam_bvh_build(&bvh, pt.beams.beams, pt.beams.n, sched.R, 2);
    double film_mb = ptpb_scene_film_bytes(s) / 1048576.0;
    double beams_mb = beam_arena_bytes(&pt.beams) / 1048576.0, bvh_mb = beam_bvh_bytes(&bvh) / 1048576.0;
    double held = film_mb + beams_mb + bvh_mb, peak = (peak_kib - floor_kib) / 1024.0;
    printf("peer memory: film %.1f + beams %.1f (%zu) + BVH %.1f (%zu pieces, R %.4f m) = %.1f MiB (capacities); peak "
           "resident of the render (2 threads) %.1f MiB less %.1f MiB of a tiny render = %.1f MiB (%.3f x)\n",
           film_mb, beams_mb, pt.beams.n, bvh_mb, bvh.n_pieces, sched.R, held, peak_kib / 1024.0, floor_kib / 1024.0,
           peak, peak / held);
    if (csv)
        fprintf(csv, "peer_memory,%.1f,%.1f,%.4f\n", held, peak, peak / held);
    /* issue 8's bars (must-shows 2 and 5), each with the figure it is read from */
    printf("peer bars: 2 threads %.3f s/iteration <= 0.74: %s; 1 -> 2 threads %.2fx >= 1.8: %s; memory %.3f x <= 1.10: "
           "%s; gate %.3f / %.3f of the cube (1 / 2 threads) <= 0.2: %s\n",
           cube_s[1], cube_s[1] <= 0.74 ? "yes" : "NO", cube_s[0] / cube_s[1], cube_s[0] / cube_s[1] >= 1.8 ? "yes" : "NO",
           peak / held, peak / held <= 1.10 ? "yes" : "NO", gate_share[0], gate_share[1],
           gate_share[0] <= 0.2 && gate_share[1] <= 0.2 ? "yes" : "NO");
    printf("peer bars: the %d-seed average at 6 / 8 / 10 ns %+.2f / %+.2f / %+.2f%% within 2 / 1 / 1%%: %s; single runs "
           "within: %d, %d, %d of %d\n",
           n_seeds, 100.0 * acc_m[0], 100.0 * acc_m[1], 100.0 * acc_m[2],
           fabs(acc_m[0]) <= tol[0] && fabs(acc_m[1]) <= tol[1] && fabs(acc_m[2]) <= tol[2] ? "yes" : "NO", inside[0],
           inside[1], inside[2], n_seeds);
    beam_bvh_fini(&bvh);
    photon_tracer_fini(&pt);
    if (csv)
        fclose(csv);
    free(ref);
    free(reff);
    ptpb_scene_destroy(s);
    return 0;
}
