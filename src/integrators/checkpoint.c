/* checkpoint.c - DIR/checkpoint: the state of a render that `ptpb render --resume`
 * continues (ptpb_checkpoint_write / ptpb_checkpoint_read in ptpb.h).
 *
 * A render's result is a sum over work units (an iteration of a progressive method, a
 * sample per pixel of the path tracer) that depend only on the seed and their index (and,
 * for the progressive methods, on the schedule R_i, T_i, which is recomputed from R_1, T_1
 * by the same advances), so the film's sums after units 0 .. K-1 plus the number K are
 * the whole state: a resumed render that adds units K .. N-1 equals the render of N
 * units (bit for bit in one process; to double rounding when ranks split the sums).
 *
 * File layout (native byte order: written and read on the same kind of machine):
 *   8 bytes   "PTPBCKPT"
 *   uint64    n: bytes of the header, its terminating NUL included
 *   n bytes   header: JSON (format, method, fingerprint, film shape, seed, units,
 *             units_done, the schedule at the next iteration, the scene's path)
 *   double    H * W * T * 3 film sums (the unfinished film's)
 *   double    H * W * 3 steady sums
 *   uint32    H * W camera samples per pixel
 * The fingerprint is FNV-1a (64 bit) of the effective scene JSON (after --set) without
 * the keys that may change between a render and its continuation: integrator.iterations,
 * renderer.spp, renderer.seed (checked on its own), renderer.threads, renderer.timeout.
 * Written with file_write_atomic (a temporary file in the same directory, renamed). */
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>

#include "core/status.h"
#include "film/film.h"
#include "film/writers.h"
#include "photons/progressive.h"
#include "scene/scene.h"

#define MAGIC "PTPBCKPT"
#define FORMAT 1

static uint64_t fnv1a(const char *s)
{
    uint64_t h = 0xcbf29ce484222325ULL;
    for (; *s; s++) {
        h ^= (unsigned char)*s;
        h *= 0x100000001b3ULL;
    }
    return h;
}

/* The scene's fingerprint as 16 hex digits into out[17]. */
static ptpb_status fingerprint(const struct ptpb_scene *s, char out[17])
{
    cJSON *j = s->root ? cJSON_Duplicate(s->root, 1) : cJSON_CreateObject();
    if (!j)
        return error_set(PTPB_ERR_MEMORY, "out of memory fingerprinting the scene");
    cJSON *in = cJSON_GetObjectItemCaseSensitive(j, "integrator"), *r = cJSON_GetObjectItemCaseSensitive(j, "renderer");
    if (cJSON_IsObject(in))
        cJSON_DeleteItemFromObjectCaseSensitive(in, "iterations");
    static const char *const renderer_keys[] = {"spp", "seed", "threads", "timeout"};
    for (int i = 0; i < 4 && cJSON_IsObject(r); i++)
        cJSON_DeleteItemFromObjectCaseSensitive(r, renderer_keys[i]);
    char *text = cJSON_PrintUnformatted(j);
    cJSON_Delete(j);
    if (!text)
        return error_set(PTPB_ERR_MEMORY, "out of memory fingerprinting the scene");
    snprintf(out, 17, "%016" PRIx64, fnv1a(text));
    cJSON_free(text);
    return PTPB_OK;
}

/* mkdir -p of the directory part of path. */
static ptpb_status make_parent_dirs(const char *path)
{
    char buf[4096];
    size_t n = strlen(path);
    if (n >= sizeof buf)
        return error_set(PTPB_ERR_IO, "%s: path too long", path);
    memcpy(buf, path, n + 1);
    char *slash = strrchr(buf, '/');
    if (!slash || slash == buf)
        return PTPB_OK;
    *slash = 0;
    for (char *p = buf + 1; ; p++) {
        if (*p == '/' || *p == 0) {
            char c = *p;
            *p = 0;
            if (mkdir(buf, 0777) != 0 && errno != EEXIST)
                return error_set(PTPB_ERR_IO, "%s: cannot create the directory: %s", buf, strerror(errno));
            *p = c;
            if (!c)
                break;
        }
    }
    return PTPB_OK;
}

static cJSON *header_json(const struct ptpb_film *f, const struct ptpb_scene *s, const char *fp)
{
    cJSON *h = cJSON_CreateObject();
    char seed[24];
    snprintf(seed, sizeof seed, "%" PRIu64, f->seed);
    cJSON_AddNumberToObject(h, "format", FORMAT);
    cJSON_AddStringToObject(h, "version", PTPB_VERSION);
    cJSON_AddStringToObject(h, "scene", s->path ? s->path : "");
    cJSON_AddStringToObject(h, "method", s->integrator.type);
    cJSON_AddStringToObject(h, "fingerprint", fp);
    cJSON_AddNumberToObject(h, "width", f->width);
    cJSON_AddNumberToObject(h, "height", f->height);
    cJSON_AddNumberToObject(h, "bins", f->bins);
    cJSON_AddStringToObject(h, "seed", seed);
    cJSON_AddStringToObject(h, "units", f->units ? f->units : "samples");
    cJSON_AddNumberToObject(h, "units_done", (double)f->units_done);
    if (f->has_schedule) {
        /* the schedule at the next iteration (1-based), as the render advances it */
        struct progressive p;
        progressive_init(&p, f->schedule[0], f->schedule[1], f->schedule[2], f->schedule[3], f->schedule[4]);
        for (int64_t i = 0; i < f->units_done; i++)
            progressive_advance(&p);
        cJSON *sc = cJSON_AddObjectToObject(h, "schedule");
        cJSON_AddNumberToObject(sc, "next_iteration", (double)(f->units_done + 1));
        cJSON_AddNumberToObject(sc, "R_m", p.R);
        cJSON_AddNumberToObject(sc, "T_ns", p.T);
        cJSON_AddNumberToObject(sc, "R1_m", f->schedule[0]);
        cJSON_AddNumberToObject(sc, "T1_ns", f->schedule[1]);
        cJSON_AddNumberToObject(sc, "alpha", f->schedule[2]);
        cJSON_AddNumberToObject(sc, "beta_r", f->schedule[3]);
        cJSON_AddNumberToObject(sc, "beta_t", f->schedule[4]);
    }
    return h;
}

ptpb_status ptpb_checkpoint_write(const struct ptpb_film *f, const struct ptpb_scene *s, const char *path)
{
    if (f->finished)
        return error_set(PTPB_ERR_ARGUMENT, "%s: a checkpoint needs the film's sums, this film is finished", path);
    char fp[17];
    ptpb_status st = fingerprint(s, fp);
    if (st != PTPB_OK)
        return st;
    cJSON *h = header_json(f, s, fp);
    char *text = h ? cJSON_Print(h) : NULL;
    cJSON_Delete(h);
    if (!text)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", path);
    size_t px = (size_t)f->width * f->height, nd = px * (size_t)f->bins * 3;
    uint64_t hn = strlen(text) + 1;
    size_t size = 8 + 8 + hn + nd * sizeof(double) + px * 3 * sizeof(double) + px * sizeof(uint32_t);
    char *buf = malloc(size), *p = buf;
    if (!buf) {
        cJSON_free(text);
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory for a checkpoint of %.1f MiB", path, size / 1048576.0);
    }
    memcpy(p, MAGIC, 8);
    memcpy(p += 8, &hn, 8);
    memcpy(p += 8, text, hn);
    memcpy(p += hn, f->sums, nd * sizeof(double));
    memcpy(p += nd * sizeof(double), f->steady, px * 3 * sizeof(double));
    memcpy(p += px * 3 * sizeof(double), f->samples, px * sizeof(uint32_t));
    cJSON_free(text);
    if ((st = make_parent_dirs(path)) == PTPB_OK)
        st = file_write_atomic(path, buf, size);
    free(buf);
    return st;
}

/* The whole file into *buf (malloc'd). */
static ptpb_status read_all(const char *path, char **buf, size_t *size)
{
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return error_set(errno == ENOENT ? PTPB_ERR_ARGUMENT : PTPB_ERR_IO, "%s: %s%s", path, strerror(errno),
                         errno == ENOENT ? " (no checkpoint to resume: render without --resume first)" : "");
    long n = fseek(fp, 0, SEEK_END) == 0 ? ftell(fp) : -1;
    char *b = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (!b || fseek(fp, 0, SEEK_SET) != 0 || fread(b, 1, (size_t)n, fp) != (size_t)n) {
        free(b);
        fclose(fp);
        return error_set(n < 0 ? PTPB_ERR_IO : PTPB_ERR_MEMORY, "%s: cannot read the checkpoint", path);
    }
    fclose(fp);
    *buf = b;
    *size = (size_t)n;
    return PTPB_OK;
}

static double num(const cJSON *h, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(h, key);
    return cJSON_IsNumber(v) ? v->valuedouble : -1.0;
}

static const char *str(const cJSON *h, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(h, key);
    return cJSON_IsString(v) ? v->valuestring : "";
}

/* Is the checkpoint's header one for this scene and seed? */
static ptpb_status check_header(const char *path, const cJSON *h, const struct ptpb_scene *s, uint64_t seed)
{
    char fp[17], want_seed[24];
    ptpb_status st = fingerprint(s, fp);
    if (st != PTPB_OK)
        return st;
    int bins = s->transient.enabled ? s->transient.bins : 1;
    if (num(h, "format") != FORMAT)
        return error_set(PTPB_ERR_ARGUMENT, "%s: checkpoint format %g, this ptpb reads format %d", path,
                         num(h, "format"), FORMAT);
    if (strcmp(str(h, "method"), s->integrator.type) != 0)
        return error_set(PTPB_ERR_ARGUMENT,
                         "%s: checkpoint of another method: integrator.type \"%s\", this render's is \"%s\" "
                         "(render without --resume to start over)", path, str(h, "method"), s->integrator.type);
    if (num(h, "width") != s->camera.width || num(h, "height") != s->camera.height || num(h, "bins") != bins)
        return error_set(PTPB_ERR_ARGUMENT,
                         "%s: checkpoint of another film shape: %g x %g pixels x %g bins, this render's is "
                         "%d x %d x %d (camera.resolution, transient.bins)", path, num(h, "width"), num(h, "height"),
                         num(h, "bins"), s->camera.width, s->camera.height, bins);
    snprintf(want_seed, sizeof want_seed, "%" PRIu64, seed);
    if (strcmp(str(h, "seed"), want_seed) != 0)
        return error_set(PTPB_ERR_ARGUMENT, "%s: checkpoint rendered with seed %s, this render's is %s (give --seed %s)",
                         path, str(h, "seed"), want_seed, str(h, "seed"));
    if (strcmp(str(h, "fingerprint"), fp) != 0)
        return error_set(PTPB_ERR_ARGUMENT,
                         "%s: checkpoint of another scene: settings fingerprint %s (scene %s), this render's is %s "
                         "(only integrator.iterations, renderer.spp, renderer.threads and renderer.timeout may change)",
                         path, str(h, "fingerprint"), str(h, "scene"), fp);
    if (!(num(h, "units_done") >= 0) || (strcmp(str(h, "units"), "iterations") != 0 && strcmp(str(h, "units"), "samples") != 0))
        return error_set(PTPB_ERR_ARGUMENT, "%s: checkpoint header without units_done and units", path);
    return PTPB_OK;
}

/* Fill film f from the arrays after the header (p .. end). */
static ptpb_status take_arrays(const char *path, struct ptpb_film *f, const char *p, size_t left)
{
    size_t px = (size_t)f->width * f->height, nd = px * (size_t)f->bins * 3;
    size_t need = nd * sizeof(double) + px * 3 * sizeof(double) + px * sizeof(uint32_t);
    if (left != need)
        return error_set(PTPB_ERR_ARGUMENT, "%s: checkpoint of %zu bytes of sums, %zu expected (a damaged file)",
                         path, left, need);
    memcpy(f->sums, p, nd * sizeof(double));
    memcpy(f->steady, p += nd * sizeof(double), px * 3 * sizeof(double));
    memcpy(f->samples, p += px * 3 * sizeof(double), px * sizeof(uint32_t));
    return PTPB_OK;
}

ptpb_status ptpb_checkpoint_read(const char *path, const struct ptpb_scene *s, const ptpb_render_options *opts,
                                 struct ptpb_film **out)
{
    char *buf = NULL;
    size_t size = 0;
    *out = NULL;
    ptpb_status st = read_all(path, &buf, &size);
    if (st != PTPB_OK)
        return st;
    uint64_t hn = 0;
    if (size < 16 || memcmp(buf, MAGIC, 8) != 0 || (memcpy(&hn, buf + 8, 8), hn > size - 16) || hn == 0 ||
        buf[16 + hn - 1] != 0) {
        free(buf);
        return error_set(PTPB_ERR_ARGUMENT, "%s: not a ptpb checkpoint (or a damaged one)", path);
    }
    cJSON *h = cJSON_Parse(buf + 16);
    uint64_t seed = opts && opts->seed_set ? opts->seed : s->renderer.seed;
    struct ptpb_film *f = NULL;
    if (!h)
        st = error_set(PTPB_ERR_ARGUMENT, "%s: checkpoint header is not JSON (a damaged file)", path);
    else if ((st = check_header(path, h, s, seed)) == PTPB_OK &&
             (st = film_create(s->camera.width, s->camera.height, &s->transient, &f)) == PTPB_OK &&
             (st = take_arrays(path, f, buf + 16 + hn, size - 16 - hn)) == PTPB_OK) {
        f->units_done = (int64_t)num(h, "units_done");
        f->units = strcmp(str(h, "units"), "iterations") == 0 ? "iterations" : "samples";
        f->seed = seed;
    }
    cJSON_Delete(h);
    free(buf);
    if (st != PTPB_OK) {
        ptpb_film_destroy(f);
        return st;
    }
    *out = f;
    return PTPB_OK;
}
