/* ptpb.h - the public API of libptpb, a renderer of time-resolved (transient) light
 * transport in participating media.
 *
 * Units: lengths in metres, times in nanoseconds (c = 0.299792458 m/ns), coefficients
 * per metre, radiance in W / (sr m^2). Handles are opaque. Every fallible call returns a
 * ptpb_status; the first error's message (file, line, JSON path) is kept per thread and
 * read with ptpb_error_message(). Nothing here is thread safe on one handle unless said.
 */
#ifndef PTPB_H
#define PTPB_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

#define PTPB_VERSION "0.1.0"
#define PTPB_SPEED_OF_LIGHT_M_PER_NS 0.299792458
/* Bounds of the input (docs/hardening.md, "Input validation"): worker threads
 * (--threads, renderer.threads, ptpb_render_options.threads: 0 = all cores, at most
 * PTPB_THREADS_MAX; more is PTPB_ERR_ARGUMENT) and the PNG exposure in stops (--exposure,
 * ptpb_output_options.exposure_ev, within +-PTPB_EXPOSURE_EV_MAX). ptpb_scene_film_bytes
 * returns SIZE_MAX for a film whose size does not fit in size_t. */
#define PTPB_THREADS_MAX 1024
#define PTPB_EXPOSURE_EV_MAX 64.0

typedef enum ptpb_status {
    PTPB_OK = 0,
    PTPB_ERR_IO,          /* a file could not be read or written */
    PTPB_ERR_SYNTAX,      /* malformed JSON */
    PTPB_ERR_SCENE,       /* a scene that parses but means nothing valid */
    PTPB_ERR_ARGUMENT,    /* a bad option or argument */
    PTPB_ERR_MEMORY,      /* out of memory, or above the memory limit */
    PTPB_ERR_INTERNAL     /* a library failure (Embree, OpenEXR, ...) */
} ptpb_status;

typedef struct ptpb_scene ptpb_scene;
typedef struct ptpb_film ptpb_film;

/* The message of the first error since the last ptpb_error_clear() on this thread
 * ("" if none). The pointer stays valid until the next error or clear. */
const char *ptpb_error_message(void);
void ptpb_error_clear(void);

/* Load a scene file. overrides: n strings "key.path=value" (value parsed as JSON, else
 * taken as a string) applied to the JSON tree before it is interpreted; may be NULL.
 * Warnings (unknown keys) go to warn_stream (NULL = stderr). On success *out owns the
 * scene; release it with ptpb_scene_destroy. */
ptpb_status ptpb_scene_load(const char *path, const char *const *overrides, int n_overrides,
                            FILE *warn_stream, ptpb_scene **out);
void ptpb_scene_destroy(ptpb_scene *scene);

/* A scene given as JSON text rather than a file (e.g. from the Python module). */
typedef struct ptpb_scene_text {
    const char *text;     /* the scene's JSON (UTF-8, NUL-terminated) */
    const char *name;     /* names the scene in messages and meta.json (NULL = "<scene>") */
    const char *base_dir; /* relative mesh paths are read from here (NULL or "" = the
                           * working directory) */
} ptpb_scene_text;

/* As ptpb_scene_load, from text instead of a file. */
ptpb_status ptpb_scene_load_text(const ptpb_scene_text *text, const char *const *overrides, int n_overrides,
                                 FILE *warn_stream, ptpb_scene **out);

/* Files a scene names (a mesh's "file") are relative paths inside the scene's directory
 * (text: base_dir); absolute paths, ".." that climbs out and symbolic links that lead
 * out are refused unless allow_outside (docs/scene-format.md, "File paths"). The two
 * calls above use the defaults (ptpb_load_options_default: no overrides, stderr, 0). */
typedef struct ptpb_load_options {
    const char *const *overrides; /* n_overrides strings "key.path=value", as above */
    int n_overrides;
    FILE *warn_stream;            /* NULL = stderr */
    int allow_outside;            /* nonzero: files anywhere (`--allow-outside`) */
} ptpb_load_options;

void ptpb_load_options_default(ptpb_load_options *opts);
/* Load the scene file `path`, or (path NULL) the scene `text`, with opts (NULL = the
 * defaults). Ownership of *out as for ptpb_scene_load. */
ptpb_status ptpb_scene_load_with(const char *path, const ptpb_scene_text *text, const ptpb_load_options *opts,
                                 ptpb_scene **out);

/* Print a human-readable summary of the scene (objects, settings, film memory). */
void ptpb_scene_print_info(const ptpb_scene *scene, FILE *stream);

/* The name of the scene's integrator ("transient_path_tracer", ...), and its
 * integrator.max_bounces and integrator.rr_depth. */
const char *ptpb_scene_integrator(const ptpb_scene *scene);
int ptpb_scene_max_bounces(const ptpb_scene *scene);
int ptpb_scene_rr_depth(const ptpb_scene *scene);

/* Bytes the film of this scene needs (transient cube + steady image + counters). */
size_t ptpb_scene_film_bytes(const ptpb_scene *scene);
/* The film this scene renders: width, height (pixels) and time bins (1 for a steady
 * render); the cube is (height, width, bins, 3). */
void ptpb_scene_film_dims(const ptpb_scene *scene, int *width, int *height, int *bins);

typedef struct ptpb_work ptpb_work;

typedef struct ptpb_render_options {
    int threads;                 /* 0 = the scene's renderer.threads, else all cores */
    int seed_set;                /* nonzero: seed overrides renderer.seed */
    uint64_t seed;
    double memory_limit_bytes;   /* 0 = default: half of physical memory */
    volatile int *interrupt;     /* set to nonzero (e.g. from SIGINT) to stop early */
    /* Called (from the rendering thread, between iterations) after each iteration of a
     * progressive method (for the path tracer: each pass of samples) with the film as
     * it stands; read it with ptpb_film_mse. seconds: wall time since the start. */
    void (*on_iteration)(void *user, const struct ptpb_film *film, int iteration, double seconds);
    void *user;
    /* Called (from the thread that called ptpb_render, at most 4 times a second, and once
     * at the end) with the work done so far and the total, in the integrator's units
     * (unit: "samples" or "iterations", static), e.g. for a progress bar (the CLI's:
     * apps/progress_bar.c); may be NULL. The library itself prints nothing. */
    void (*on_progress)(void *user, double done, double total, const char *unit);
    /* NULL (default): the whole render in this process, and ptpb_render returns a
     * finished film. Else this process's share of it (ptpb_work below) and ptpb_render
     * returns the film's sums, unfinished: the caller reduces them and calls
     * ptpb_film_finish. */
    const ptpb_work *work;
} ptpb_render_options;

void ptpb_render_options_default(ptpb_render_options *opts);

/* Render the scene with its integrator. On success *out owns the film (release with
 * ptpb_film_destroy). An interrupted or timed-out render still succeeds, with what was
 * accumulated. A stop by opts->interrupt (Ctrl-C) is an interruption:
 * ptpb_film_interrupted() is 1. A stop at renderer.timeout is a normal end (an
 * equal-time render): ptpb_film_interrupted() is 0 and ptpb_film_timed_out() is 1. */
ptpb_status ptpb_render(ptpb_scene *scene, const ptpb_render_options *opts, ptpb_film **out);
void ptpb_film_destroy(ptpb_film *film);

/* Film access. Data layout: float32, shape (H, W, T, 3), C order; a bin holds the
 * pixel's radiance integrated over the bin's duration (W sr^-1 m^-2 ns). steady: double,
 * (H, W, 3), radiance integrated over all times (for a pulse: the steady-state image). */
void ptpb_film_dims(const ptpb_film *film, int *width, int *height, int *bins);
const float *ptpb_film_data(const ptpb_film *film);
const double *ptpb_film_steady(const ptpb_film *film);
void ptpb_film_time_axis(const ptpb_film *film, double *t_min_ns, double *t_max_ns);
int ptpb_film_interrupted(const ptpb_film *film);
int ptpb_film_timed_out(const ptpb_film *film);
/* "completed", "timeout" (renderer.timeout) or "interrupt" (opts->interrupt); static */
const char *ptpb_film_stop_reason(const ptpb_film *film);
double ptpb_film_wall_seconds(const ptpb_film *film);
uint64_t ptpb_film_samples(const ptpb_film *film); /* camera samples per pixel (mean) */
/* Mean squared error of the film's current estimate (finished or still accumulating)
 * against ref, a float32 (H, W, T, 3) array of the same shape, over all cells. */
double ptpb_film_mse(const ptpb_film *film, const float *ref);

typedef struct ptpb_output_options {
    double exposure_ev;    /* added to the automatic exposure of the PNGs */
    int auto_exposure;     /* nonzero (default): scale PNGs so the 99.5th percentile is 1 */
    int frames_every;      /* write every k-th bin into frames/ (default 1; 0 = none) */
    const char *command_line; /* recorded in meta.json; may be NULL */
} ptpb_output_options;

void ptpb_output_options_default(ptpb_output_options *opts);

/* An output directory opened for writing (docs/hardening.md#outputs). Open it BEFORE
 * rendering: it is created if missing (mkdir -p), checked writable, and locked
 * (flock on DIR/.ptpb.lock) until ptpb_output_dir_close, so a second writer (another
 * render, ptpb_write_outputs, Python's save()) into the same directory fails at once
 * with PTPB_ERR_IO naming it; the temporaries a killed writer left there are removed.
 * Failures (a path that exists and is not a directory, a read-only or unwritable
 * directory, the lock held) are PTPB_ERR_IO with the path in the message. The lock dies
 * with the process. close(NULL) is a no-op. */
typedef struct ptpb_output_dir ptpb_output_dir;
ptpb_status ptpb_output_dir_open(const char *dir, ptpb_output_dir **out);
/* Remove DIR/meta.json now (the first step of ptpb_output_dir_write, also done by it): for
 * a caller that writes other files of this render into DIR before the outputs (the CLI's
 * checkpoints), so that meta.json never stands beside a file of another render. */
ptpb_status ptpb_output_dir_begin(ptpb_output_dir *dir);
void ptpb_output_dir_close(ptpb_output_dir *dir);

/* Write transient.npy, steady.exr, steady.png, frames/ and meta.json into an open output
 * directory. meta.json is removed first and written last: its presence means every other
 * file is complete and of this render. Each file is written into an exclusive temporary
 * beside it, fsync'ed and renamed; a failed write (ENOSPC, ...) removes its temporary
 * and returns PTPB_ERR_IO naming the file, leaving no meta.json. */
ptpb_status ptpb_output_dir_write(ptpb_output_dir *dir, const ptpb_film *film, const ptpb_scene *scene,
                                  const ptpb_output_options *opts);
/* ptpb_output_dir_open + ptpb_output_dir_write + ptpb_output_dir_close. */
ptpb_status ptpb_write_outputs(const ptpb_film *film, const ptpb_scene *scene,
                               const ptpb_output_options *opts, const char *dir);

/* The text of the meta.json that ptpb_write_outputs would write for these arguments
 * (same keys and values; wall time and the like as recorded in the film). On success
 * *text owns the string (release with ptpb_free). */
ptpb_status ptpb_meta_json(const ptpb_film *film, const ptpb_scene *scene, const ptpb_output_options *opts,
                           char **text);

/* ---------------------------------------------------------------------------------- */
/* Sharing a render between processes (MPI) and checkpoints. The library knows no MPI:
 * the caller (apps/) passes its share and the callbacks that talk to the other ranks.
 *
 * A render is a sequence of work units: an iteration of a progressive method (photon
 * beams, photon points, PTPT; iteration i depends only on (seed, i) and the schedule
 * R_i, T_i), or one sample per pixel of the path tracer (sample k of pixel p depends only
 * on (seed, p, k)). Units start .. end (end: integrator.iterations or renderer.spp) are
 * dealt out in rounds: in round j, rank r renders unit start + j ranks + r (the path
 * tracer: a block of samples per unit slot). After every round every rank calls sync
 * (the same number of times on every rank), so that all ranks stop after the same round
 * and write checkpoints at the same round. The film's sums then hold exactly the units
 * rendered (plus, after a stop inside a unit, the part of it that was rendered: each
 * pixel is normalised by its own sample count, so the result stays a correct estimate). */
#define PTPB_SYNC_INTERRUPT 1  /* stop: interrupted (Ctrl-C) */
#define PTPB_SYNC_TIMEOUT 2    /* stop: renderer.timeout passed */
#define PTPB_SYNC_PARTIAL 4    /* a film holds part of a unit (stopped inside it) */
#define PTPB_SYNC_CHECKPOINT 8 /* write a checkpoint after this round */

struct ptpb_work {
    int rank, ranks;        /* this process renders share `rank` of `ranks` (0 of 1: all) */
    int64_t start;          /* units already done (ptpb_film_units_done of a checkpoint) */
    ptpb_film *base;        /* NULL, or a checkpoint's film (ptpb_checkpoint_read) whose sums
                             * this process starts from (give it to one rank only): they are
                             * moved into the render's film, base keeps none (destroy it) */
    /* Called on every rank after every round with this rank's PTPB_SYNC_* flags; returns
     * the flags agreed by all ranks (their OR, plus PTPB_SYNC_CHECKPOINT when one is due).
     * NULL: the flags are this rank's. */
    int (*sync)(void *user, int flags);
    /* Called on every rank when the agreed flags hold PTPB_SYNC_CHECKPOINT, with this
     * rank's film (sums, unfinished; not to be changed). NULL: no checkpoints. */
    ptpb_status (*checkpoint)(void *user, const ptpb_film *film);
    void *user;
};

/* The film's sums before ptpb_film_finish, in double (layout as ptpb_film_data; steady
 * (H, W, 3); samples: camera samples per pixel). Pointers into the film, to be reduced in
 * place. */
typedef struct ptpb_film_sums {
    double *data;
    double *steady;
    uint32_t *samples;
    size_t n_data, n_steady, n_pixels;
} ptpb_film_sums;

/* The sums of an unfinished film (PTPB_ERR_ARGUMENT if it is finished). */
ptpb_status ptpb_film_get_sums(ptpb_film *film, ptpb_film_sums *out);
/* Complete work units the film holds ("iterations" or "samples" per pixel, as
 * ptpb_film_units says), and setting it after a reduction (the sum over the ranks). */
int64_t ptpb_film_units_done(const ptpb_film *film);
const char *ptpb_film_units(const ptpb_film *film);
void ptpb_film_set_units_done(ptpb_film *film, int64_t units);
/* 1 if the film holds part of a unit (a stop inside one): no checkpoint can continue it. */
int ptpb_film_partial(const ptpb_film *film);
/* A copy of the film (sums or finished values, settings, counters); *out owns it. */
ptpb_status ptpb_film_clone(const ptpb_film *film, ptpb_film **out);
/* Divide the sums by the sample counts (idempotent), then check that no value is inf or
 * NaN: PTPB_ERR_SCENE naming the first such pixel and bin if one is (the scene's
 * magnitudes overflowed; write no outputs of such a film). */
ptpb_status ptpb_film_finish(ptpb_film *film);

/* Write a checkpoint of the film's sums (unfinished film) to path, atomically (a
 * temporary file in the same directory, then renamed; the directory is created if
 * missing): the sums, the units done, the schedule state, the seed, and a fingerprint of
 * the scene (its effective settings without the iteration and sample counts, the seed,
 * threads and timeout), the film shape and the method. */
ptpb_status ptpb_checkpoint_write(const ptpb_film *film, const ptpb_scene *scene, const char *path);
/* Read a checkpoint for continuing a render of scene with opts (its seed): refused with
 * PTPB_ERR_ARGUMENT and a message naming what differs (method, film shape, seed,
 * settings) if it belongs to another render (ptpb_render refuses one that holds more
 * units than the scene asks for, also PTPB_ERR_ARGUMENT); PTPB_ERR_IO if it cannot be read. On success *out owns a film of sums to pass
 * as ptpb_work.base, with ptpb_film_units_done units. */
ptpb_status ptpb_checkpoint_read(const char *path, const ptpb_scene *scene, const ptpb_render_options *opts,
                                 ptpb_film **out);

/* ---------------------------------------------------------------------------------- */
/* Utilities for tools (apps/: video, profile, streak, view). Thin wrappers over the
 * library's own writers, so that the tools read and write exactly what ptpb render
 * does. Errors are recorded as for every other call (ptpb_error_message). Thread safe
 * on distinct arguments. */

/* Read a float32 ('<f4', C order) .npy file, format 1.0 or 2.0. On success *data owns
 * the array (release with ptpb_free), *ndim and shape[0 .. *ndim) hold its shape. */
ptpb_status ptpb_npy_read_f32(const char *path, float **data, int *ndim, size_t shape[8]);
/* Write a float32 .npy (format 1.0, C order) of shape shape[0 .. ndim) under a temporary
 * name, then rename it to path. */
ptpb_status ptpb_npy_write_f32(const char *path, const float *data, int ndim, const size_t *shape);
/* 1 if this build writes HDF5 (the nlos camera's capture.hdf5). */
int ptpb_have_hdf5(void);
/* Copy the tal capture src (an nlos render's capture.hdf5) to dst, written atomically,
 * with H replaced by h (float32, the shape of src's H: (T, Sx, Sy)) and scene_info given
 * the extra key "sensor" = the JSON object text sensor_json. PTPB_ERR_ARGUMENT without
 * HDF5 or when src's H has another size than h_count; PTPB_ERR_IO on I/O failures. */
ptpb_status ptpb_capture_hdf5_replace_h(const char *src, const char *dst, const float *h, size_t h_count,
                                        const char *sensor_json);
/* Read the R, G, B channels of an OpenEXR image (e.g. steady.exr) as float32. On success
 * *rgb owns w * h * 3 floats, row 0 at the top (release with ptpb_free). */
ptpb_status ptpb_exr_read_rgb(const char *path, float **rgb, int *w, int *h);
/* Write an 8-bit RGB PNG (rgb: w * h * 3 bytes, row 0 at the top) under a temporary
 * name, then rename it to path. */
ptpb_status ptpb_png_write_rgb8(const char *path, const uint8_t *rgb, int w, int h);
/* Write size bytes to path atomically (temporary name + rename). */
ptpb_status ptpb_file_write_atomic(const char *path, const void *data, size_t size);
/* The temporary file every writer above uses, for a tool whose file another program
 * writes (ptpb video's ffmpeg): created in path's directory with an unpredictable name
 * ".NAME.tmp-XXXXXXXXXXXX", O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, mode 0666 less the
 * umask. On success *fd is open for writing and tmp (size bytes; PATH_MAX + 32 is enough)
 * holds the name: rename it onto path when complete, or remove it. */
ptpb_status ptpb_file_create_temp(const char *path, char *tmp, size_t size, int *fd);
/* The scale that maps the given percentile (e.g. 0.995) of the channel maxima of the
 * non-zero pixels to 1 (1 if all are zero). n_pixels pixels of 3 floats, `stride` floats
 * from one pixel's first channel to the next's. The scale ptpb render uses for PNGs. */
double ptpb_tonemap_auto_scale(const float *rgb, size_t n_pixels, size_t stride, double percentile);
/* out[3 i + c] = round(255 * srgb(clamp(scale * rgb[i * stride + c], 0, 1))); non-finite
 * values become 0. out holds n_pixels * 3 bytes. */
void ptpb_tonemap_srgb8(const float *rgb, size_t n_pixels, size_t stride, double scale, uint8_t *out);
/* Release memory the library allocated for the caller (NULL is a no-op). */
void ptpb_free(void *ptr);

#ifdef __cplusplus
}
#endif
#endif
