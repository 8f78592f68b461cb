/* outputs.c - the outputs of a render, written into one directory:
 *
 *   transient.npy        the film cube, float32 (H, W, T, 3), C order; a bin holds the
 *                        radiance integrated over the bin (W sr^-1 m^-2 ns)
 *   steady.exr / .png    radiance integrated over all times (for a pulse: the
 *                        steady-state image), float RGB / tone-mapped 8-bit sRGB
 *   frames/frame_NNNN.exr / .png
 *                        every frames_every-th bin NNNN (the bin index), DIVIDED BY THE BIN
 *                        WIDTH: the mean radiance over the bin (W sr^-1 m^-2), so a frame
 *                        does not depend on how many bins the window is cut into
 *   meta.json            units, time axis, shape, render statistics, exposure, the command
 *                        line and the effective scene settings; removed first and
 *                        written last, so its presence means the other files are
 *                        complete and of this render
 *
 * Exposure: steady.png uses scale = 2^exposure_ev * (auto ? auto scale of the steady
 * image : 1). All frame PNGs share ONE scale, computed over all written frames together
 * (99.5th percentile of the channel maxima of their non-zero pixels; at most
 * AUTO_SAMPLE_CAP pixels, taken at a fixed stride), so brightness compares across frames.
 * frames/ is written only for a windowed film (a steady render has one bin holding all
 * times); frame_NNNN files left there by an earlier render are removed, so frames/
 * always holds exactly this render's frames. Every file goes through the atomic
 * writers (exclusive temporary + fsync + rename), into a directory opened and locked by
 * ptpb_output_dir_open (output_dir.c: created, checked writable, locked, stale
 * temporaries removed); ptpb_write_outputs opens, writes and closes one itself. */
#include "ptpb.h"

#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>

#include <cjson/cJSON.h>

#include "camera/nlos.h"
#include "core/status.h"
#include "film/film.h"
#include "film/capture_hdf5.h"
#include "film/output_dir.h"
#include "film/writers.h"
#include "scene/scene.h"

#define AUTO_PERCENTILE 0.995
#define AUTO_SAMPLE_CAP ((size_t)1 << 22) /* pixels sampled for the frames' exposure */

void ptpb_output_options_default(ptpb_output_options *opts)
{
    opts->exposure_ev = 0.0;
    opts->auto_exposure = 1;
    opts->frames_every = 1;
    opts->command_line = NULL;
}

/* ---------------------------------------------------------------------------------- */
/* Paths and directories */

static ptpb_status join(char *buf, const char *dir, const char *name)
{
    int n = snprintf(buf, PATH_MAX, "%s/%s", dir, name);
    if (n < 0 || n >= PATH_MAX)
        return error_set(PTPB_ERR_IO, "%s/%s: path too long", dir, name);
    return PTPB_OK;
}

static int frame_wanted(const char *name, int every, int bins)
{
    int bin = atoi(name + 6);
    return every > 0 && bin < bins && bin % every == 0;
}

/* Remove frame files of an earlier render that this one does not overwrite. */
static ptpb_status remove_stale_frames(const char *frames_dir, int every, int bins)
{
    DIR *d = opendir(frames_dir);
    if (!d)
        return errno == ENOENT ? PTPB_OK : error_set(PTPB_ERR_IO, "%s: cannot list: %s", frames_dir, strerror(errno));
    ptpb_status st = PTPB_OK;
    struct dirent *e;
    char path[PATH_MAX];
    while (st == PTPB_OK && (e = readdir(d)) != NULL) {
        if (!output_dir_is_frame_name(e->d_name) || frame_wanted(e->d_name, every, bins))
            continue;
        st = join(path, frames_dir, e->d_name);
        if (st == PTPB_OK && remove(path) != 0 && errno != ENOENT)
            st = error_set(PTPB_ERR_IO, "%s: cannot remove stale frame: %s", path, strerror(errno));
    }
    closedir(d);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Images */

struct image_buffers {
    float *rgb;    /* W * H * 3 */
    uint8_t *srgb; /* W * H * 3 */
};

static void buffers_free(struct image_buffers *b)
{
    free(b->rgb);
    free(b->srgb);
}

static ptpb_status buffers_alloc(struct image_buffers *b, size_t n_pixels)
{
    b->rgb = malloc(n_pixels * 3 * sizeof(float));
    b->srgb = malloc(n_pixels * 3);
    if (!b->rgb || !b->srgb) {
        buffers_free(b);
        b->rgb = NULL;
        b->srgb = NULL;
        return error_set(PTPB_ERR_MEMORY, "out of memory for a %zu-pixel output image", n_pixels);
    }
    return PTPB_OK;
}


/* stem.exr from b->rgb and stem.png tone-mapped with scale. */
static ptpb_status write_image_pair(const struct ptpb_film *f, struct image_buffers *b, const char *dir,
                                    const char *stem, double scale)
{
    char name[64], path[PATH_MAX];
    snprintf(name, sizeof name, "%s.exr", stem);
    ptpb_status st = join(path, dir, name);
    if (st == PTPB_OK)
        st = exr_write_rgb(path, b->rgb, f->width, f->height);
    snprintf(name, sizeof name, "%s.png", stem);
    if (st == PTPB_OK)
        st = join(path, dir, name);
    if (st == PTPB_OK) {
        tonemap_srgb8(b->rgb, (size_t)f->width * f->height, 3, scale, b->srgb);
        st = png_write_rgb8(path, b->srgb, f->width, f->height);
    }
    return st;
}

static double frame_norm(const struct ptpb_film *f)
{
    return f->bin_ns > 0.0 && isfinite(f->bin_ns) ? 1.0 / f->bin_ns : 1.0;
}

/* Bin `bin` of every pixel, divided by the bin width, into out (W * H * 3). */
static void extract_frame(const struct ptpb_film *f, int bin, float *out)
{
    size_t n = (size_t)f->width * f->height;
    float norm = (float)frame_norm(f);
    const float *src = f->data + (size_t)bin * 3;
    size_t step = (size_t)f->bins * 3;
    for (size_t i = 0; i < n; i++, src += step) {
        out[3 * i + 0] = src[0] * norm;
        out[3 * i + 1] = src[1] * norm;
        out[3 * i + 2] = src[2] * norm;
    }
}

static int frame_count(const struct ptpb_film *f, int every)
{
    return f->windowed && every > 0 ? (f->bins + every - 1) / every : 0;
}

/* The common frame scale: auto scale over a strided sample of all written frames. */
static double frames_auto_scale(const struct ptpb_film *f, int every)
{
    size_t n_pix = (size_t)f->width * f->height;
    size_t total = n_pix * (size_t)frame_count(f, every);
    size_t stride = total > AUTO_SAMPLE_CAP ? (total + AUTO_SAMPLE_CAP - 1) / AUTO_SAMPLE_CAP : 1;
    float *s = malloc((total / stride + 1) * 3 * sizeof(float));
    if (!s)
        return 1.0;
    float norm = (float)frame_norm(f);
    size_t m = 0;
    for (size_t k = 0; k < total; k += stride) {
        size_t pixel = k % n_pix, bin = k / n_pix * (size_t)every;
        const float *p = f->data + (pixel * (size_t)f->bins + bin) * 3;
        for (int c = 0; c < 3; c++)
            s[3 * m + c] = p[c] * norm;
        m++;
    }
    double scale = tonemap_auto_scale(s, m, 3, AUTO_PERCENTILE);
    free(s);
    return scale;
}

static ptpb_status write_frames(const struct ptpb_film *f, struct image_buffers *b, const char *dir,
                                int every, double scale)
{
    ptpb_status st = PTPB_OK;
    for (int bin = 0; bin < f->bins && st == PTPB_OK; bin += every) {
        char stem[32];
        snprintf(stem, sizeof stem, "frame_%04d", bin);
        extract_frame(f, bin, b->rgb);
        st = write_image_pair(f, b, dir, stem, scale);
    }
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* meta.json */

struct exposure_info {
    double steady_scale, frames_scale;
    int frames_written;
};

static cJSON *meta_units(void)
{
    cJSON *u = cJSON_CreateObject();
    cJSON_AddStringToObject(u, "time", "ns");
    cJSON_AddStringToObject(u, "length", "m");
    cJSON_AddStringToObject(u, "transient", "radiance integrated over each bin, W sr^-1 m^-2 ns");
    cJSON_AddStringToObject(u, "frames", "mean radiance over the bin, W sr^-1 m^-2");
    cJSON_AddStringToObject(u, "steady", "radiance integrated over all times (pulse: steady-state radiance)");
    return u;
}

static cJSON *meta_time(const struct ptpb_film *f)
{
    cJSON *t = cJSON_CreateObject();
    cJSON_AddNumberToObject(t, "t_min_ns", f->t_min_ns);
    cJSON_AddNumberToObject(t, "t_max_ns", f->t_max_ns);
    cJSON_AddNumberToObject(t, "bins", f->bins);
    cJSON_AddNumberToObject(t, "bin_width_ns", f->bin_ns);
    cJSON_AddBoolToObject(t, "unwarp", f->unwarp);
    cJSON_AddBoolToObject(t, "windowed", f->windowed);
    cJSON_AddStringToObject(t, "bin_centers_note",
                            f->windowed ? "bin i covers [t_min_ns + i * bin_width_ns, "
                                          "t_min_ns + (i + 1) * bin_width_ns); "
                                          "its centre is t_min_ns + (i + 0.5) * bin_width_ns"
                                        : "steady render: one bin holding all times");
    cJSON_AddStringToObject(t, "time_origin_note",
                            f->unwarp ? "unwarped: time of the light subpath only (camera subpath time left out)"
                                      : "time of flight from emission (t = 0) to the sensor");
    return t;
}

static cJSON *meta_shape(const struct ptpb_film *f)
{
    int dims[4] = {f->height, f->width, f->bins, 3};
    return cJSON_CreateIntArray(dims, 4);
}

static double mean_samples(const struct ptpb_film *f)
{
    size_t n = (size_t)f->width * f->height;
    if (!f->samples || n == 0)
        return 0.0;
    double sum = 0.0;
    for (size_t i = 0; i < n; i++)
        sum += f->samples[i];
    return sum / (double)n;
}

/* A JSON number when exact in a double, else a decimal string. */
static void add_u64(cJSON *o, const char *key, uint64_t v)
{
    if (v <= ((uint64_t)1 << 53)) {
        cJSON_AddNumberToObject(o, key, (double)v);
    } else {
        char s[24];
        snprintf(s, sizeof s, "%llu", (unsigned long long)v);
        cJSON_AddStringToObject(o, key, s);
    }
}

static cJSON *meta_exposure(const ptpb_output_options *o, const struct exposure_info *x)
{
    cJSON *e = cJSON_CreateObject();
    cJSON_AddNumberToObject(e, "exposure_ev", o->exposure_ev);
    cJSON_AddBoolToObject(e, "auto_exposure", o->auto_exposure);
    cJSON_AddNumberToObject(e, "percentile", AUTO_PERCENTILE);
    cJSON_AddNumberToObject(e, "steady_png_scale", x->steady_scale);
    if (x->frames_written)
        cJSON_AddNumberToObject(e, "frames_png_scale", x->frames_scale);
    cJSON_AddStringToObject(e, "note",
                            "png = round(255 * srgb(clamp(scale * linear, 0, 1))); "
                            "scale = 2^exposure_ev * (auto_exposure ? 1 / (percentile of the channel maxima "
                            "of the non-zero pixels) : 1); one scale for all frames");
    return e;
}

/* The integrator's effective settings as one object: numbers as numbers, units in keys. */
static cJSON *meta_method_settings(const struct ptpb_film *f)
{
    cJSON *o = cJSON_CreateObject();
    for (int i = 0; i < f->n_method_settings; i++) {
        const struct film_setting *e = &f->method_settings[i];
        switch (e->type) {
        case FILM_SETTING_NUMBER:
            cJSON_AddNumberToObject(o, e->key, e->number);
            break;
        case FILM_SETTING_BOOL:
            cJSON_AddBoolToObject(o, e->key, e->number != 0);
            break;
        case FILM_SETTING_STRING:
            cJSON_AddStringToObject(o, e->key, e->string);
            break;
        }
    }
    return o;
}

static void meta_stats(cJSON *m, const struct ptpb_film *f)
{
    cJSON_AddNumberToObject(m, "samples_per_pixel", mean_samples(f));
    cJSON_AddNumberToObject(m, "wall_time_s", f->wall_s);
    add_u64(m, "seed", f->seed);
    cJSON_AddNumberToObject(m, "threads", f->threads);
    cJSON_AddBoolToObject(m, "interrupted", f->interrupted);
    cJSON_AddStringToObject(m, "stop_reason", ptpb_film_stop_reason(f));
    if (f->n_method_settings > 0)
        cJSON_AddItemToObject(m, "method_settings", meta_method_settings(f));
    cJSON_AddNumberToObject(m, "in_window_fraction", f->in_window_fraction);
}

#define META_KEY_MAX 64 /* longer keys (unknown keys of the scene) are cut, "..." appended */

/* meta.json holds no null for a number and no endless key: a non-finite number (a steady
 * render's t_max_ns, an unknown scene key of 1e999) becomes the string "inf", "-inf" or
 * "nan"; a key longer than META_KEY_MAX is cut. */
static void meta_sanitize(cJSON *o)
{
    for (cJSON *c = o ? o->child : NULL; c; c = c->next) {
        if (c->string && !(c->type & cJSON_StringIsConst) && strlen(c->string) > META_KEY_MAX)
            memcpy(c->string + META_KEY_MAX - 3, "...", 4);
        if (cJSON_IsNumber(c) && !isfinite(c->valuedouble)) {
            const char *t = isnan(c->valuedouble) ? "nan" : (c->valuedouble > 0 ? "inf" : "-inf");
            char *str = cJSON_malloc(strlen(t) + 1);
            if (!str)
                continue;
            memcpy(str, t, strlen(t) + 1);
            c->type = cJSON_String | (c->type & cJSON_StringIsConst);
            c->valuestring = str;
            c->valuedouble = 0;
            c->valueint = 0;
        } else if (cJSON_IsArray(c) || cJSON_IsObject(c)) {
            meta_sanitize(c);
        }
    }
}

static cJSON *vec3_json(vec3 v)
{
    double d[3] = {v.x, v.y, v.z};
    return cJSON_CreateDoubleArray(d, 3);
}

/* The nlos camera's geometry, for `ptpb backproject` (sensor points: the grid's cell
 * centres, on the wall within NLOS_TOLERANCE_M). */
static cJSON *meta_nlos(const struct ptpb_scene *s)
{
    const struct nlos_camera *n = s->camera.nlos;
    cJSON *o = cJSON_CreateObject(), *g = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "scan", n->scan == NLOS_CONFOCAL ? "confocal" : "single");
    cJSON_AddBoolToObject(o, "first_and_last_legs", n->legs);
    cJSON_AddItemToObject(o, "sensor_origin", vec3_json(n->sensor_origin));
    cJSON_AddItemToObject(o, "laser_origin", vec3_json(n->laser_origin));
    if (n->scan == NLOS_SINGLE)
        cJSON_AddItemToObject(o, "laser_spot", vec3_json(n->spot));
    cJSON_AddNumberToObject(o, "front_eta", n->medium >= 0 ? s->media[n->medium].ior : 1.0);
    cJSON_AddItemToObject(g, "center", vec3_json(n->center));
    cJSON_AddItemToObject(g, "u", vec3_json(n->u));
    cJSON_AddItemToObject(g, "v", vec3_json(n->v));
    cJSON_AddItemToObject(g, "size", cJSON_CreateDoubleArray(n->size, 2));
    cJSON_AddItemToObject(g, "resolution", cJSON_CreateIntArray(n->res, 2));
    cJSON_AddItemToObject(o, "grid", g);
    return o;
}

static cJSON *meta_build(const struct ptpb_film *f, const struct ptpb_scene *s, const ptpb_output_options *o,
                         const struct exposure_info *x)
{
    cJSON *m = cJSON_CreateObject();
    cJSON_AddStringToObject(m, "version", PTPB_VERSION);
    cJSON_AddItemToObject(m, "units", meta_units());
    cJSON_AddItemToObject(m, "time", meta_time(f));
    cJSON_AddItemToObject(m, "shape", meta_shape(f));
    cJSON_AddStringToObject(m, "layout", "(H, W, T, 3) float32, C order");
    meta_stats(m, f);
    if (s)
        cJSON_AddStringToObject(m, "integrator", s->integrator.type);
    if (o->command_line)
        cJSON_AddStringToObject(m, "command_line", o->command_line);
    cJSON_AddNumberToObject(m, "frames_every", o->frames_every);
    cJSON_AddNumberToObject(m, "frames_written", x->frames_written);
    cJSON_AddItemToObject(m, "exposure", meta_exposure(o, x));
    if (s && s->camera.nlos)
        cJSON_AddItemToObject(m, "nlos", meta_nlos(s));
    if (s && s->root)
        cJSON_AddItemToObject(m, "settings", cJSON_Duplicate(s->root, 1));
    meta_sanitize(m);
    return m;
}

static ptpb_status write_meta(const struct ptpb_film *f, const struct ptpb_scene *s, const ptpb_output_options *o,
                              const struct exposure_info *x, const char *dir)
{
    char path[PATH_MAX];
    ptpb_status st = join(path, dir, "meta.json");
    if (st != PTPB_OK)
        return st;
    cJSON *m = meta_build(f, s, o, x);
    char *text = m ? cJSON_Print(m) : NULL;
    cJSON_Delete(m);
    if (!text)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory building meta.json", path);
    size_t len = strlen(text);
    char *buf = realloc(text, len + 2);
    if (!buf) {
        free(text);
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory building meta.json", path);
    }
    buf[len] = '\n';
    st = file_write_atomic(path, buf, len + 1);
    free(buf);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Driver */

static ptpb_status write_transient(const struct ptpb_film *f, const char *dir)
{
    char path[PATH_MAX];
    size_t shape[4] = {(size_t)f->height, (size_t)f->width, (size_t)f->bins, 3};
    ptpb_status st = join(path, dir, "transient.npy");
    return st == PTPB_OK ? npy_write_f32(path, f->data, 4, shape) : st;
}

static ptpb_status write_steady(const struct ptpb_film *f, const ptpb_output_options *o, struct image_buffers *b,
                                const char *dir, struct exposure_info *x)
{
    size_t n = (size_t)f->width * f->height * 3;
    for (size_t i = 0; i < n; i++)
        b->rgb[i] = (float)f->steady[i];
    x->steady_scale = exp2(o->exposure_ev);
    if (o->auto_exposure)
        x->steady_scale *= tonemap_auto_scale(b->rgb, n / 3, 3, AUTO_PERCENTILE);
    return write_image_pair(f, b, dir, "steady", x->steady_scale);
}

static ptpb_status write_all_frames(const struct ptpb_film *f, const ptpb_output_options *o, struct image_buffers *b,
                                    const char *dir, struct exposure_info *x)
{
    int every = f->windowed ? o->frames_every : 0;
    char frames_dir[PATH_MAX];
    ptpb_status st = join(frames_dir, dir, "frames");
    if (st == PTPB_OK && every > 0)
        st = output_dir_make_one(frames_dir, frames_dir);
    if (st == PTPB_OK)
        st = remove_stale_frames(frames_dir, every, f->bins);
    if (st != PTPB_OK || every <= 0)
        return st;
    x->frames_scale = exp2(o->exposure_ev);
    if (o->auto_exposure)
        x->frames_scale *= frames_auto_scale(f, every);
    x->frames_written = frame_count(f, every);
    return write_frames(f, b, frames_dir, every, x->frames_scale);
}

/* The nlos camera's capture.hdf5 (film/capture_hdf5.h); scene_info: the scene in JSON
 * flow style, which is YAML. */
static ptpb_status write_capture(const struct ptpb_film *f, const struct ptpb_scene *s, const char *dir)
{
    cJSON *info = cJSON_CreateObject();
    cJSON_AddStringToObject(info, "original_format", "HDF5_TAL");
    cJSON_AddStringToObject(info, "generator", "ptpb " PTPB_VERSION);
    cJSON_AddStringToObject(info, "scene_file", s->path);
    cJSON_AddStringToObject(info, "integrator", s->integrator.type);
    cJSON_AddStringToObject(info, "scan", s->camera.nlos->scan == NLOS_CONFOCAL ? "confocal" : "single");
    cJSON_AddNumberToObject(info, "t_start_ns", f->t_min_ns);
    cJSON_AddNumberToObject(info, "delta_t_ns", f->bin_ns);
    if (s->root)
        cJSON_AddItemToObject(info, "config", cJSON_Duplicate(s->root, 1));
    char *text = cJSON_PrintUnformatted(info);
    cJSON_Delete(info);
    if (!text)
        return error_set(PTPB_ERR_MEMORY, "%s/capture.hdf5: out of memory", dir);
    ptpb_status st = capture_hdf5_write(f, s->camera.nlos, text, dir);
    free(text);
    return st;
}

static ptpb_status check_args(const struct ptpb_film *f, const ptpb_output_options *o, const char *dir)
{
    if (!f || !dir)
        return error_set(PTPB_ERR_ARGUMENT, "ptpb_write_outputs: no film or no directory");
    if (f->width <= 0 || f->height <= 0 || f->bins <= 0 || !f->data || !f->steady)
        return error_set(PTPB_ERR_ARGUMENT, "ptpb_write_outputs: empty film (%d x %d x %d)", f->width, f->height,
                         f->bins);
    if (o->frames_every < 0)
        return error_set(PTPB_ERR_ARGUMENT, "ptpb_write_outputs: frames_every must be >= 0, got %d", o->frames_every);
    if (!(fabs(o->exposure_ev) <= PTPB_EXPOSURE_EV_MAX))
        return error_set(PTPB_ERR_ARGUMENT, "ptpb_write_outputs: exposure_ev must be in [-%g, %g] stops, got %g",
                         PTPB_EXPOSURE_EV_MAX, PTPB_EXPOSURE_EV_MAX, o->exposure_ev);
    return PTPB_OK;
}

/* The order is the guarantee: meta.json removed, the data files, fsync of the
 * directories, meta.json, fsync again. The data files are not fsync'ed one by one: one
 * syncfs before meta.json makes them all durable (200 frames: 200 fsyncs of ~6 ms). */
ptpb_status ptpb_output_dir_write(ptpb_output_dir *d, const ptpb_film *film, const ptpb_scene *scene,
                                  const ptpb_output_options *opts)
{
    ptpb_output_options defaults;
    if (!opts) {
        ptpb_output_options_default(&defaults);
        opts = &defaults;
    }
    if (!d)
        return error_set(PTPB_ERR_ARGUMENT, "ptpb_output_dir_write: no output directory");
    const char *dir = output_dir_path(d);
    ptpb_status st = check_args(film, opts, dir);
    if (st == PTPB_OK)
        st = output_dir_begin(d);
    file_sync_defer(1); /* one syncfs (output_dir_sync) for all the data files */
    if (st == PTPB_OK)
        st = write_transient(film, dir);
    struct image_buffers b = {NULL, NULL};
    if (st == PTPB_OK)
        st = buffers_alloc(&b, (size_t)film->width * film->height);
    struct exposure_info x = {1.0, 1.0, 0};
    if (st == PTPB_OK)
        st = write_steady(film, opts, &b, dir, &x);
    if (st == PTPB_OK)
        st = write_all_frames(film, opts, &b, dir, &x);
    buffers_free(&b);
    if (st == PTPB_OK && scene && scene->camera.nlos)
        st = write_capture(film, scene, dir);
    file_sync_defer(0);
    if (st == PTPB_OK)
        st = output_dir_sync(d);
    if (st == PTPB_OK)
        st = write_meta(film, scene, opts, &x, dir);
    if (st == PTPB_OK)
        st = output_dir_sync(d);
    return st;
}

ptpb_status ptpb_write_outputs(const ptpb_film *film, const ptpb_scene *scene, const ptpb_output_options *opts,
                               const char *dir)
{
    ptpb_output_options defaults;
    if (!opts) {
        ptpb_output_options_default(&defaults);
        opts = &defaults;
    }
    ptpb_status st = check_args(film, opts, dir);
    ptpb_output_dir *d = NULL;
    if (st == PTPB_OK)
        st = ptpb_output_dir_open(dir, &d);
    if (st == PTPB_OK)
        st = ptpb_output_dir_write(d, film, scene, opts);
    ptpb_output_dir_close(d);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* meta.json without writing (for the Python module's result.meta) */

/* The exposure scales and frame count ptpb_write_outputs would record. */
static ptpb_status exposure_of(const struct ptpb_film *f, const ptpb_output_options *o, struct exposure_info *x)
{
    size_t n = (size_t)f->width * f->height * 3;
    float *rgb = malloc(n * sizeof(float));
    if (!rgb)
        return error_set(PTPB_ERR_MEMORY, "out of memory for a %zu-pixel image", n / 3);
    for (size_t i = 0; i < n; i++)
        rgb[i] = (float)f->steady[i];
    x->steady_scale = exp2(o->exposure_ev);
    if (o->auto_exposure)
        x->steady_scale *= tonemap_auto_scale(rgb, n / 3, 3, AUTO_PERCENTILE);
    free(rgb);
    int every = f->windowed ? o->frames_every : 0;
    x->frames_written = frame_count(f, every);
    x->frames_scale = exp2(o->exposure_ev);
    if (every > 0 && o->auto_exposure)
        x->frames_scale *= frames_auto_scale(f, every);
    return PTPB_OK;
}

ptpb_status ptpb_meta_json(const ptpb_film *film, const ptpb_scene *scene, const ptpb_output_options *opts,
                           char **text)
{
    ptpb_output_options defaults;
    if (!opts) {
        ptpb_output_options_default(&defaults);
        opts = &defaults;
    }
    if (!text)
        return error_set(PTPB_ERR_ARGUMENT, "ptpb_meta_json: no output pointer");
    *text = NULL;
    struct exposure_info x = {1.0, 1.0, 0};
    ptpb_status st = check_args(film, opts, "");
    if (st == PTPB_OK)
        st = exposure_of(film, opts, &x);
    if (st != PTPB_OK)
        return st;
    cJSON *m = meta_build(film, scene, opts, &x);
    *text = m ? cJSON_Print(m) : NULL;
    cJSON_Delete(m);
    return *text ? PTPB_OK : error_set(PTPB_ERR_MEMORY, "out of memory building meta.json");
}
