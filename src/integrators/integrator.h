/* integrator.h - the integrator registry: each method is a const table entry with a
 * render function; the driver (render.c) owns threads, passes, progress, interruption
 * and the film. Adding a method touches its file and one line in registry.c. */
#ifndef PTPB_INTEGRATORS_INTEGRATOR_H
#define PTPB_INTEGRATORS_INTEGRATOR_H

#include "core/rng.h"
#include "ptpb.h"

struct ptpb_scene;
struct ptpb_film;

/* What the driver hands an integrator. */
struct render_context {
    int threads;
    uint64_t seed;
    volatile int *interrupt;   /* may be NULL */
    int progress;              /* report progress (on_progress is set) */
    double deadline;           /* monotonic seconds; 0 = none */
    double start;              /* monotonic seconds at the start of the render */
    void (*on_iteration)(void *user, const struct ptpb_film *film, int iteration, double seconds);
    void *user;
    void (*on_progress)(void *user, double done, double total, const char *unit); /* may be NULL */
    /* this process's share of the work units (ptpb_work; 0 of 1 from 0 without one) */
    int rank, ranks;
    int64_t start_unit;    /* units already done (a checkpoint's) */
    const ptpb_work *work; /* NULL: the whole render here */
};

/* ---- Work units in rounds (ptpb_work in ptpb.h). An integrator renders units
 * ctx->start_unit .. end: it calls render_units_begin once, then for each round j <
 * render_rounds its slot render_slot (units [u, u + per_slot) clipped to end, or none),
 * adds the units it completed to film->units_done, and calls render_round_end after
 * every round, on every rank, stopping when that returns nonzero. */
ptpb_status render_units_begin(const struct render_context *ctx, struct ptpb_film *film, int64_t end,
                               const char *units);
int64_t render_rounds(const struct render_context *ctx, int64_t end, int64_t per_slot);
/* The first unit of this rank's slot in round j, or -1 if it has none. */
int64_t render_slot(const struct render_context *ctx, int64_t j, int64_t end, int64_t per_slot);
/* After a round: stopped (this rank stopped: interrupt or timeout) and partial (inside a
 * unit) are agreed with the other ranks (ptpb_work.sync), a checkpoint is written when
 * asked, and the agreed stop is recorded in the film (stopped, interrupted, timed_out,
 * partial). Returns 1 to stop; *st gets a failed checkpoint's status. */
int render_round_end(const struct render_context *ctx, struct ptpb_film *film, int stopped, int partial,
                     ptpb_status *st);

struct progress;

/* One pass of the samples [s0, s1) of every pixel (render_samples); returns 1 if it
 * stopped inside (interrupt or timeout). */
typedef int (*render_pass_fn)(void *user, int s0, int s1, struct progress *prog, double *done);
/* The samples-per-pixel schedule of the per-sample methods (transient_path_tracer,
 * transient_bdpt): samples ctx->start_unit .. spp; one rank: in passes that double from
 * 4 samples up to a pass of at least 64k samples (so the progressive callbacks fall on
 * 4, 8, 16, ... spp; iterations are reported in units of 4 spp); several ranks: blocks of
 * about a quarter of each rank's share (at most a pass) dealt out in rounds. Counts
 * film->units_done and "spp_done", runs the progress bar, stops as render_round_end
 * says. Returns a failed checkpoint's status, else PTPB_OK. */
ptpb_status render_spp(const struct render_context *ctx, struct ptpb_film *film, int spp, render_pass_fn fn,
                       void *user);

/* The pixels of a w x h image in 8 x 8 tiles, rendered in parallel (dynamic schedule,
 * one tile per thread at a time, so a pixel is only ever written by one thread) until
 * all are done or render_should_stop; fn(user, x0, y0, x1, y1) renders one tile. Each
 * finished tile adds its pixel count times work_per_pixel to *done and draws the
 * progress bar (prog may be NULL). Returns 1 if stopped early. */
struct progress;
typedef void (*render_tile_fn)(void *user, int x0, int y0, int x1, int y1);

/* The parallel loop under render_tiles (and the confocal scan points): fn(user, i,
 * thread) for i in [0, n) on `threads` threads, dynamic schedule, one item at a time,
 * until all are done, render_should_stop says stop, or an fn returns nonzero (then the
 * items not yet started are skipped). Returns 1 if stopped early. */
typedef int (*render_item_fn)(void *user, int i, int thread);
int render_items(const struct render_context *ctx, int threads, int n, render_item_fn fn, void *user);
int render_tiles(const struct render_context *ctx, int w, int h, render_tile_fn fn, void *user,
                 struct progress *prog, double *done, double work_per_pixel);

/* Camera samples k0 .. k1 of every pixel of the film, in tiles (render_tiles): sample k
 * of pixel p draws from its own stream rng_make(film seed, p, k), whose first two numbers
 * are the offset (u, v) in the pixel; fn(user, px, py, &stream, u, v) traces it. Each
 * pixel's sample count grows by k1 - k0, so results do not depend on the thread count.
 * prog and done as for render_tiles (work: samples). Returns 1 if stopped early. */
typedef void (*render_sample_fn)(const void *user, int px, int py, rng *r, double u, double v);
int render_samples(const struct render_context *ctx, struct ptpb_film *film, int k0, int k1, render_sample_fn fn,
                   const void *user, struct progress *prog, double *done);
/* The samples k0 .. k1 of one pixel with those streams (what render_samples does for
 * each pixel; the caller owns the pixel, e.g. a confocal scan point's thread). */
void render_pixel_samples(struct ptpb_film *film, int px, int py, int k0, int k1, render_sample_fn fn,
                          const void *user);

/* The same, with the samples of a whole tile (8 x 8 pixels) handed over together (sample
 * k of up to RENDER_BATCH neighbouring pixels, each with its own stream as above), so
 * that a method can trace coherent rays together. fn(user, n, px, py, streams, u, v). */
#define RENDER_BATCH 64
typedef void (*render_batch_fn)(const void *user, int n, const int *px, const int *py, rng *r, const double *u,
                                const double *v);
int render_samples_batch(const struct render_context *ctx, struct ptpb_film *film, int k0, int k1, render_batch_fn fn,
                         const void *user, struct progress *prog, double *done);

/* Integrators call this after each iteration (1-based) or pass. */
void render_iteration_done(const struct render_context *ctx, const struct ptpb_film *film, int iteration);

struct integrator_desc {
    const char *name;
    const char *summary;
    /* NULL-terminated keys of the "integrator" object this method reads beyond the common
     * ones (type, max_bounces, rr_depth); the loader warns about any other key. */
    const char *const *keys;
    /* Render into film (sums + sample counts; the driver calls film_finish) with the
     * settings parse stored in scene->integrator.settings. Sets film->stopped when
     * stopped early (render_should_stop); ptpb_render then tells an interruption from a
     * timeout. */
    ptpb_status (*render)(struct ptpb_scene *scene, struct ptpb_film *film,
                          const struct render_context *ctx);
    /* Optional: read and validate the method's keys once, when the scene is loaded (errors
     * name the file and the JSON path, like the loader's), into a new settings struct
     * *out (malloc'd, owning no memory of its own: the scene takes ownership, keeps it as
     * scene->integrator.settings and frees it with free()). On failure *out is left
     * unchanged. NULL = the method has no settings of its own. */
    ptpb_status (*parse)(const struct ptpb_scene *scene, void **out);
};

const struct integrator_desc *integrator_find(const char *name);
/* NULL-terminated list, for help and error messages. */
const struct integrator_desc *const *integrator_list(void);

/* Shared by the integrators: 1 if the render should stop now (interrupt or timeout). */
int render_should_stop(const struct render_context *ctx);
double render_now_seconds(void);

/* Progress reports to the render's on_progress (at most 4 a second, and one at the end);
 * enabled = ctx->progress. Work units are the integrator's (samples, iterations). */
struct progress {
    double start_s, last_draw_s;
    double total;
    const char *unit;
    int enabled;
    const struct render_context *ctx; /* the render on this thread: its on_progress */
};
void progress_begin(struct progress *p, double total, const char *unit, int enabled);
void progress_update(struct progress *p, double done);
void progress_end(struct progress *p, double done);

#endif
