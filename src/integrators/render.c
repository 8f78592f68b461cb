/* render.c - the render driver behind ptpb_render: memory check, film, integrator
 * dispatch, timing; plus the progress bar and stop checks shared by the integrators. */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "core/status.h"
#include "film/film.h"
#include "integrators/integrator.h"
#include "scene/scene.h"

/* The render running on this thread (set by ptpb_render around the integrator), so that
 * the progress bar can report to its on_progress without a change to the integrators. */
static _Thread_local const struct render_context *rendering;

double render_now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int render_should_stop(const struct render_context *ctx)
{
    if (ctx->interrupt && *ctx->interrupt)
        return 1;
    return ctx->deadline > 0 && render_now_seconds() > ctx->deadline;
}

void ptpb_render_options_default(ptpb_render_options *o)
{
    o->threads = 0;
    o->seed_set = 0;
    o->seed = 0;
    o->memory_limit_bytes = 0;
    o->interrupt = NULL;
    o->on_iteration = NULL;
    o->user = NULL;
    o->on_progress = NULL;
    o->work = NULL;
}

void render_iteration_done(const struct render_context *ctx, const struct ptpb_film *film, int iteration)
{
    if (ctx->on_iteration)
        ctx->on_iteration(ctx->user, film, iteration, render_now_seconds() - ctx->start);
}

static double default_memory_limit(void)
{
    long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
    if (pages <= 0 || size <= 0)
        return 4.0 * 1024 * 1024 * 1024;
    return 0.5 * (double)pages * (double)size;
}

static ptpb_status check_memory(const struct ptpb_scene *s, const ptpb_render_options *o)
{
    int w, h, bins;
    ptpb_scene_film_dims(s, &w, &h, &bins);
    size_t size = ptpb_scene_film_bytes(s);
    double bytes = (double)size;
    double limit = o->memory_limit_bytes > 0 ? o->memory_limit_bytes : default_memory_limit();
    if (size == SIZE_MAX)
        return error_set(PTPB_ERR_MEMORY,
                         "%s: film of %d x %d x %d bins is too large to address (its size overflows 64 bits; "
                         "lower camera.resolution or transient.bins)",
                         s->path, s->camera.width, s->camera.height, bins);
    if (bytes > limit)
        return error_set(PTPB_ERR_MEMORY,
                         "%s: film of %d x %d x %d bins needs %.1f MiB, above the memory limit of %.1f MiB "
                         "(lower camera.resolution or transient.bins, or raise --memory-limit)",
                         s->path, s->camera.width, s->camera.height, bins, bytes / 1048576.0, limit / 1048576.0);
    return PTPB_OK;
}

static ptpb_status film_start_from(struct ptpb_film *f, struct ptpb_film *base, const char *scene);

ptpb_status ptpb_render(struct ptpb_scene *s, const ptpb_render_options *opts, struct ptpb_film **out)
{
    ptpb_render_options defaults;
    if (!opts) {
        ptpb_render_options_default(&defaults);
        opts = &defaults;
    }
    *out = NULL;
    const struct integrator_desc *desc = integrator_find(s->integrator.type);
    if (!desc)
        return error_set(PTPB_ERR_SCENE, "%s: integrator.type: unknown integrator \"%s\"", s->path,
                         s->integrator.type);
    if (desc->parse && !s->integrator.settings)
        return error_set(PTPB_ERR_SCENE, "%s: integrator: the settings of \"%s\" were not parsed (load the scene "
                         "with ptpb_scene_load)", s->path, s->integrator.type);
    if (opts->threads < 0 || opts->threads > PTPB_THREADS_MAX)
        return error_set(PTPB_ERR_ARGUMENT, "ptpb_render: threads must be in [0, %d], got %d", PTPB_THREADS_MAX,
                         opts->threads);
    if (s->renderer.threads < 0 || s->renderer.threads > PTPB_THREADS_MAX)
        return error_set(PTPB_ERR_SCENE, "%s: renderer.threads must be in [0, %d], got %d", s->path, PTPB_THREADS_MAX,
                         s->renderer.threads);
    ptpb_status st = check_memory(s, opts);
    if (st != PTPB_OK)
        return st;
    struct ptpb_film *film;
    if ((st = film_create(s->camera.width, s->camera.height, &s->transient, &film)) != PTPB_OK)
        return st;
    struct render_context ctx;
    ctx.threads = opts->threads > 0 ? opts->threads : (s->renderer.threads > 0 ? s->renderer.threads : omp_get_num_procs());
    if (ctx.threads > PTPB_THREADS_MAX) /* a machine with more cores than the bound */
        ctx.threads = PTPB_THREADS_MAX;
    ctx.seed = opts->seed_set ? opts->seed : s->renderer.seed;
    ctx.interrupt = opts->interrupt;
    ctx.progress = opts->on_progress != NULL;
    double start = render_now_seconds();
    ctx.start = start;
    ctx.on_iteration = opts->on_iteration;
    ctx.user = opts->user;
    ctx.on_progress = opts->on_progress;
    ctx.deadline = s->renderer.timeout_s > 0 ? start + s->renderer.timeout_s : 0;
    const ptpb_work *work = opts->work;
    ctx.work = work;
    ctx.rank = work ? work->rank : 0;
    ctx.ranks = work && work->ranks > 0 ? work->ranks : 1;
    ctx.start_unit = work && work->start > 0 ? work->start : 0;
    if (work && work->base && (st = film_start_from(film, work->base, s->path)) != PTPB_OK) {
        ptpb_film_destroy(film);
        return st;
    }
    film->seed = ctx.seed;
    film->threads = ctx.threads;
    rendering = &ctx;
    st = desc->render(s, film, &ctx);
    rendering = NULL;
    /* an early stop: Ctrl-C (the interrupt flag) is an interruption; else it was the
     * deadline, renderer.timeout, which ends an equal-time render normally */
    if (film->stopped && !film->interrupted && !film->timed_out) {
        film->interrupted = ctx.interrupt && *ctx.interrupt;
        film->timed_out = !film->interrupted;
    }
    film->wall_s = render_now_seconds() - start;
    if (st != PTPB_OK) {
        ptpb_film_destroy(film);
        return st;
    }
    if (!work) {
        film_finish(film);
        if ((st = film_check_finite(film, s->path)) != PTPB_OK) {
            ptpb_film_destroy(film);
            return st;
        }
    }
    *out = film;
    return PTPB_OK;
}

/* The sums of a checkpoint's film (ptpb_work.base) moved in as the start of this one
 * (this film's own arrays, zero pages never touched, are freed). */
static ptpb_status film_start_from(struct ptpb_film *f, struct ptpb_film *base, const char *scene)
{
    if (base->width != f->width || base->height != f->height || base->bins != f->bins || base->finished ||
        !base->sums)
        return error_set(PTPB_ERR_ARGUMENT, "%s: the film to resume from is %d x %d x %d bins%s, this render's %d x %d x %d",
                         scene, base->width, base->height, base->bins, base->finished ? " (finished)" : "",
                         f->width, f->height, f->bins);
    free(f->sums);
    free(f->steady);
    free(f->samples);
    f->sums = base->sums;
    f->steady = base->steady;
    f->samples = base->samples;
    base->sums = NULL;
    base->steady = NULL;
    base->samples = NULL;
    f->units_done = base->units_done;
    return PTPB_OK;
}

/* ---------------------------------------------------------------- work units in rounds */

ptpb_status render_units_begin(const struct render_context *ctx, struct ptpb_film *film, int64_t end,
                               const char *units)
{
    film->units = units;
    if (ctx->start_unit > end)
        return error_set(PTPB_ERR_ARGUMENT,
                         "the checkpoint holds %lld %s, more than this render's %lld (raise %s to continue it)",
                         (long long)ctx->start_unit, units, (long long)end,
                         strcmp(units, "iterations") == 0 ? "integrator.iterations" : "renderer.spp");
    return PTPB_OK;
}

int64_t render_rounds(const struct render_context *ctx, int64_t end, int64_t per_slot)
{
    int64_t left = end - ctx->start_unit, per_round = per_slot * ctx->ranks;
    return left > 0 ? (left + per_round - 1) / per_round : 0;
}

int64_t render_slot(const struct render_context *ctx, int64_t j, int64_t end, int64_t per_slot)
{
    int64_t u = ctx->start_unit + (j * ctx->ranks + ctx->rank) * per_slot;
    return u < end ? u : -1;
}

int render_round_end(const struct render_context *ctx, struct ptpb_film *film, int stopped, int partial,
                     ptpb_status *st)
{
    int flags = 0;
    if (stopped)
        flags |= ctx->interrupt && *ctx->interrupt ? PTPB_SYNC_INTERRUPT : PTPB_SYNC_TIMEOUT;
    if (partial)
        flags |= PTPB_SYNC_PARTIAL;
    const ptpb_work *w = ctx->work;
    int agreed = w && w->sync ? w->sync(w->user, flags) : flags;
    film->partial = (agreed & PTPB_SYNC_PARTIAL) != 0;
    /* every rank sees the same agreed flags, so all or none write (a checkpoint of a film
     * with part of a unit in it could not be continued: none) */
    if ((agreed & PTPB_SYNC_CHECKPOINT) && !film->partial && w && w->checkpoint) {
        ptpb_status c = w->checkpoint(w->user, film);
        if (c != PTPB_OK) {
            *st = c;
            return 1;
        }
    }
    if (!(agreed & (PTPB_SYNC_INTERRUPT | PTPB_SYNC_TIMEOUT)))
        return 0;
    film->stopped = 1;
    film->interrupted = (agreed & PTPB_SYNC_INTERRUPT) != 0;
    film->timed_out = !film->interrupted;
    return 1;
}

#define TILE 8
_Static_assert(TILE * TILE <= RENDER_BATCH, "a batch holds a whole tile");

int render_items(const struct render_context *ctx, int threads, int n, render_item_fn fn, void *user)
{
    int stop = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int i = 0; i < n; i++) {
        int stop_now;
#pragma omp atomic read
        stop_now = stop;
        if (stop_now)
            continue;
        if (render_should_stop(ctx) || fn(user, i, omp_get_thread_num())) {
#pragma omp atomic write
            stop = 1;
        }
    }
    return stop;
}

struct tile_loop {
    int w, h, tx;
    render_tile_fn fn;
    void *user;
    struct progress *prog;
    double *done, work_per_pixel;
};

static int tile_item(void *user, int i, int thread)
{
    const struct tile_loop *t = user;
    int x0 = (i % t->tx) * TILE, y0 = (i / t->tx) * TILE;
    int x1 = x0 + TILE < t->w ? x0 + TILE : t->w, y1 = y0 + TILE < t->h ? y0 + TILE : t->h;
    t->fn(t->user, x0, y0, x1, y1);
    if (t->done) {
        double add = (double)(x1 - x0) * (y1 - y0) * t->work_per_pixel;
#pragma omp atomic
        *t->done += add;
    }
    if (t->prog && t->done && thread == 0)
        progress_update(t->prog, *t->done);
    return 0;
}

int render_tiles(const struct render_context *ctx, int w, int h, render_tile_fn fn, void *user,
                 struct progress *prog, double *done, double work_per_pixel)
{
    int tx = (w + TILE - 1) / TILE, ty = (h + TILE - 1) / TILE;
    struct tile_loop t = {w, h, tx, fn, user, prog, done, work_per_pixel};
    int stop = render_items(ctx, ctx->threads, tx * ty, tile_item, &t);
    /* on_progress is called from this (the calling) thread only: inside the loop by
     * thread 0 when it finishes a tile, and here, so that a pass whose tiles all went to
     * other threads (one tile: an 8 x 8 image) is reported too */
    if (prog && done)
        progress_update(prog, *done);
    return stop;
}

void progress_begin(struct progress *p, double total, const char *unit, int enabled)
{
    p->start_s = p->last_draw_s = render_now_seconds();
    p->total = total;
    p->unit = unit;
    p->enabled = enabled;
    p->ctx = rendering;
}

static void report(const struct progress *p, double done)
{
    if (p->enabled && p->ctx && p->ctx->on_progress)
        p->ctx->on_progress(p->ctx->user, done, p->total, p->unit);
}

void progress_update(struct progress *p, double done)
{
    if (!p->enabled)
        return;
    double now = render_now_seconds();
    if (now - p->last_draw_s < 0.25)
        return;
    p->last_draw_s = now;
    report(p, done);
}

void progress_end(struct progress *p, double done) { report(p, done); }

struct sample_pass {
    struct ptpb_film *film;
    int k0, k1;
    render_sample_fn fn;
    render_batch_fn batch;
    const void *user;
};

void render_pixel_samples(struct ptpb_film *film, int px, int py, int k0, int k1, render_sample_fn fn,
                          const void *user)
{
    uint64_t pix = (uint64_t)py * film->width + px;
    for (int k = k0; k < k1; k++) {
        rng r = rng_make(film->seed, pix, (uint64_t)k);
        double u = rng_uniform(&r), v = rng_uniform(&r);
        fn(user, px, py, &r, u, v);
    }
    film->samples[pix] += (uint32_t)(k1 - k0);
}

static void sample_tile(void *user, int x0, int y0, int x1, int y1)
{
    const struct sample_pass *p = user;
    for (int py = y0; py < y1; py++)
        for (int px = x0; px < x1; px++)
            render_pixel_samples(p->film, px, py, p->k0, p->k1, p->fn, p->user);
}

int render_samples(const struct render_context *ctx, struct ptpb_film *film, int k0, int k1, render_sample_fn fn,
                   const void *user, struct progress *prog, double *done)
{
    struct sample_pass p = {film, k0, k1, fn, NULL, user};
    return render_tiles(ctx, film->width, film->height, sample_tile, &p, prog, done, k1 - k0);
}

/* The whole tile (TILE x TILE <= RENDER_BATCH pixels) at once; each pixel's streams and
 * sample count as in sample_tile. */
static void batch_tile(void *user, int x0, int y0, int x1, int y1)
{
    const struct sample_pass *p = user;
    int px[RENDER_BATCH], py[RENDER_BATCH], n = 0;
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++) {
            px[n] = x;
            py[n] = y;
            n++;
        }
    for (int k = p->k0; k < p->k1; k++) {
        rng r[RENDER_BATCH];
        double u[RENDER_BATCH], v[RENDER_BATCH];
        for (int i = 0; i < n; i++) {
            uint64_t pix = (uint64_t)py[i] * p->film->width + px[i];
            r[i] = rng_make(p->film->seed, pix, (uint64_t)k);
            u[i] = rng_uniform(&r[i]);
            v[i] = rng_uniform(&r[i]);
        }
        p->batch(p->user, n, px, py, r, u, v);
    }
    for (int i = 0; i < n; i++)
        p->film->samples[(size_t)py[i] * p->film->width + px[i]] += (uint32_t)(p->k1 - p->k0);
}

int render_samples_batch(const struct render_context *ctx, struct ptpb_film *film, int k0, int k1, render_batch_fn fn,
                         const void *user, struct progress *prog, double *done)
{
    struct sample_pass p = {film, k0, k1, NULL, fn, user};
    return render_tiles(ctx, film->width, film->height, batch_tile, &p, prog, done, k1 - k0);
}

/* ---------------------------------------------------------------- samples per pixel */

/* Largest pass, in samples per pixel: a power of two >= 4, large enough that a pass
 * holds at least 64k samples (a parallel region per pass costs a thread wake-up). */
static int pass_size(int pixels)
{
    int pass = 4;
    while ((double)pass * pixels < 65536.0 && pass < (1 << 20))
        pass *= 2;
    return pass;
}

/* Samples per pixel in one rank's slot of a round when several ranks share the work:
 * about four rounds' worth of the samples left, at most a pass, at least 1. */
static int64_t block_size(int left, int ranks, int pass)
{
    int64_t b = ((int64_t)left + 4 * ranks - 1) / (4 * ranks);
    return b < 1 ? 1 : b > pass ? pass : b;
}

ptpb_status render_spp(const struct render_context *ctx, struct ptpb_film *film, int spp, render_pass_fn fn,
                       void *user)
{
    ptpb_status st = render_units_begin(ctx, film, spp, "samples");
    if (st != PTPB_OK)
        return st;
    int pixels = film->width * film->height, pass = pass_size(pixels), stop = 0;
    struct progress prog;
    progress_begin(&prog, (double)pixels * (double)(spp - ctx->start_unit) / ctx->ranks, "samples", ctx->progress);
    double done = 0;
    if (ctx->ranks == 1) {
        /* passes grow from 4 samples to `pass` (from a checkpoint: as they would have) */
        for (int s0 = (int)ctx->start_unit, s1; s0 < spp && !stop; s0 = s1) {
            int step = s0 < 4 ? 4 : (s0 < pass ? s0 : pass), stopped = render_should_stop(ctx), partial = 0;
            s1 = s0 + step < spp ? s0 + step : spp;
            if (!stopped && !(stopped = partial = fn(user, s0, s1, &prog, &done))) {
                film->units_done += s1 - s0;
                if (s1 % 4 == 0)
                    render_iteration_done(ctx, film, s1 / 4);
            }
            stop = render_round_end(ctx, film, stopped, partial, &st);
        }
    } else {
        /* several ranks: slots of `block` samples per pixel, dealt out in rounds */
        int64_t block = block_size(spp - (int)ctx->start_unit, ctx->ranks, pass), rounds = render_rounds(ctx, spp, block);
        for (int64_t j = 0; j < rounds && !stop; j++) {
            int64_t s0 = render_slot(ctx, j, spp, block);
            int stopped = 0, partial = 0;
            if (s0 >= 0) {
                int s1 = s0 + block < spp ? (int)(s0 + block) : spp;
                stopped = render_should_stop(ctx);
                if (!stopped && !(stopped = partial = fn(user, (int)s0, s1, &prog, &done)))
                    film->units_done += s1 - s0;
            }
            stop = render_round_end(ctx, film, stopped, partial, &st);
        }
    }
    progress_end(&prog, done);
    film_setting_number(film, "spp_done", (double)film->units_done);
    return st;
}
