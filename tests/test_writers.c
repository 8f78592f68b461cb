/* test_writers.c - the writers round-trip: .npy (bytes of the header, shape and values
 * exact), OpenEXR read back through OpenEXRCore (float values exact, multi-chunk image),
 * PNG read back through libpng (pixels == tonemap_srgb8), tone-mapping numbers,
 * atomicity (no "*.tmp-*" left; a failed write leaves nothing), the temporaries
 * (exclusive, unpredictable names, never written through a planted symlink at the old
 * predictable name, recognised when stale), the output directory (a second open of a
 * locked directory fails, no lock file left, stale temporaries removed, a failed write
 * leaves no meta.json), and the outputs driver on a small hand-made film (files
 * present, frames = bin / bin width, meta.json). */
#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cjson/cJSON.h>
/* Tests are not given the OpenEXR include directory; the headers include each other
 * by relative name, so the prefixed path works. */
#include <OpenEXR/openexr.h>
#include <png.h>

#include "check.h"
#include "core/status.h"
#include "film/film.h"
#include "film/output_dir.h"
#include "film/writers.h"

static char tmpdir[256];

static const char *tpath(const char *name)
{
    static char buf[4][512];
    static int next;
    char *p = buf[next++ & 3];
    snprintf(p, 512, "%s/%s", tmpdir, name);
    return p;
}

static int count_tmp_files(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d)) != NULL)
        n += strstr(e->d_name, ".tmp-") != NULL;
    if (d)
        closedir(d);
    return n;
}

static int file_exists(const char *path)
{
    struct stat sb;
    return stat(path, &sb) == 0;
}

static float pattern(size_t i) { return (float)sin(0.37 * (double)i) * (float)(1 + i % 7) * 1e-3f; }

/* ---------------------------------------------------------------------------------- */

static void test_npy(void)
{
    size_t shape[4] = {3, 5, 7, 3}, n = 3 * 5 * 7 * 3;
    float *data = malloc(n * sizeof(float));
    for (size_t i = 0; i < n; i++)
        data[i] = pattern(i);
    const char *path = tpath("a.npy");
    CHECK(npy_write_f32(path, data, 4, shape) == PTPB_OK);

    FILE *f = fopen(path, "rb");
    unsigned char pre[10];
    CHECK(f && fread(pre, 1, 10, f) == 10);
    CHECK(memcmp(pre, "\x93NUMPY", 6) == 0 && pre[6] == 1 && pre[7] == 0);
    size_t hlen = pre[8] | (size_t)pre[9] << 8;
    CHECK((10 + hlen) % 64 == 0);
    char header[512] = "";
    CHECK(hlen < sizeof header && fread(header, 1, hlen, f) == hlen);
    CHECK(header[hlen - 1] == '\n');
    CHECK(strstr(header, "{'descr': '<f4', 'fortran_order': False, 'shape': (3, 5, 7, 3), }") == header);
    fseek(f, 0, SEEK_END);
    CHECK((size_t)ftell(f) == 10 + hlen + n * 4);
    fclose(f);

    float *back = NULL;
    int ndim = 0;
    size_t bshape[8];
    CHECK(npy_read_f32(path, &back, &ndim, bshape) == PTPB_OK);
    CHECK(ndim == 4 && bshape[0] == 3 && bshape[1] == 5 && bshape[2] == 7 && bshape[3] == 3);
    CHECK(back && memcmp(back, data, n * sizeof(float)) == 0);
    free(back);

    size_t one[1] = {4};
    CHECK(npy_write_f32(tpath("b.npy"), data, 1, one) == PTPB_OK);
    CHECK(npy_read_f32(tpath("b.npy"), &back, &ndim, bshape) == PTPB_OK);
    CHECK(ndim == 1 && bshape[0] == 4 && back && back[3] == data[3]);
    free(back);
    free(data);

    CHECK(file_write_atomic(tpath("junk.npy"), "not an npy file", 15) == PTPB_OK);
    ptpb_error_clear();
    CHECK(npy_read_f32(tpath("junk.npy"), &back, &ndim, bshape) == PTPB_ERR_SYNTAX);
    CHECK(strstr(ptpb_error_message(), "junk.npy") != NULL);
    ptpb_error_clear();
}

/* ---------------------------------------------------------------------------------- */

/* Decode one scanline chunk starting at row y into the interleaved image. */
static exr_result_t exr_read_rows(exr_context_t ctxt, int y, int w, float *rgb, exr_decode_pipeline_t *dec,
                                  int *started)
{
    exr_chunk_info_t cinfo;
    exr_result_t rv = exr_read_scanline_chunk_info(ctxt, 0, y, &cinfo);
    if (rv == EXR_ERR_SUCCESS)
        rv = *started ? exr_decoding_update(ctxt, 0, &cinfo, dec) : exr_decoding_initialize(ctxt, 0, &cinfo, dec);
    if (rv != EXR_ERR_SUCCESS)
        return rv;
    for (int c = 0; c < dec->channel_count; c++) {
        exr_coding_channel_info_t *ch = &dec->channels[c];
        int off = ch->channel_name[0] == 'R' ? 0 : ch->channel_name[0] == 'G' ? 1 : 2;
        ch->decode_to_ptr = (uint8_t *)(rgb + (size_t)y * w * 3 + off);
        ch->user_pixel_stride = 12;
        ch->user_line_stride = 12 * w;
        ch->user_data_type = EXR_PIXEL_FLOAT;
        ch->user_bytes_per_element = 4;
    }
    if (!*started)
        rv = exr_decoding_choose_default_routines(ctxt, 0, dec);
    *started = 1;
    return rv == EXR_ERR_SUCCESS ? exr_decoding_run(ctxt, 0, dec) : rv;
}

/* Read an RGB float EXR; returns malloc'ed w * h * 3 or NULL. */
static float *exr_read(const char *path, int *w, int *h, int *n_channels, int *pixel_type)
{
    exr_context_t ctxt;
    if (exr_start_read(&ctxt, path, NULL) != EXR_ERR_SUCCESS)
        return NULL;
    exr_attr_box2i_t dw, disp;
    const exr_attr_chlist_t *chl;
    int32_t lines;
    exr_get_data_window(ctxt, 0, &dw);
    exr_get_display_window(ctxt, 0, &disp);
    exr_get_channels(ctxt, 0, &chl);
    exr_get_scanlines_per_chunk(ctxt, 0, &lines);
    *w = dw.max.x - dw.min.x + 1;
    *h = dw.max.y - dw.min.y + 1;
    *n_channels = chl->num_channels;
    *pixel_type = chl->entries[0].pixel_type;
    CHECK(dw.min.x == disp.min.x && dw.min.y == disp.min.y && dw.max.x == disp.max.x && dw.max.y == disp.max.y);
    float *rgb = calloc((size_t)*w * *h * 3, sizeof(float));
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    int started = 0;
    exr_result_t rv = EXR_ERR_SUCCESS;
    for (int y = 0; y < *h && rv == EXR_ERR_SUCCESS; y += lines)
        rv = exr_read_rows(ctxt, y, *w, rgb, &dec, &started);
    if (started)
        exr_decoding_destroy(ctxt, &dec);
    exr_finish(&ctxt);
    if (rv != EXR_ERR_SUCCESS) {
        free(rgb);
        return NULL;
    }
    return rgb;
}

static void test_exr(void)
{
    int w = 13, h = 37; /* not a multiple of the 16-line ZIP chunks */
    size_t n = (size_t)w * h * 3;
    float *rgb = malloc(n * sizeof(float));
    for (size_t i = 0; i < n; i++)
        rgb[i] = pattern(i) * 1e3f + (float)(i % 3);
    rgb[0] = 1e30f;
    rgb[1] = -2.5f;
    const char *path = tpath("a.exr");
    CHECK(exr_write_rgb(path, rgb, w, h) == PTPB_OK);
    int rw = 0, rh = 0, nc = 0, pt = -1;
    float *back = exr_read(path, &rw, &rh, &nc, &pt);
    CHECK(back != NULL);
    CHECK(rw == w && rh == h && nc == 3 && pt == EXR_PIXEL_FLOAT);
    if (back && rw == w && rh == h)
        CHECK(memcmp(back, rgb, n * sizeof(float)) == 0);
    free(back);
    free(rgb);
}

/* ---------------------------------------------------------------------------------- */

static void test_png(void)
{
    int w = 9, h = 4;
    size_t np = (size_t)w * h;
    float *rgb = malloc(np * 3 * sizeof(float));
    uint8_t *want = malloc(np * 3);
    for (size_t i = 0; i < np * 3; i++)
        rgb[i] = (float)(i % 11) / 10.0f;
    tonemap_srgb8(rgb, np, 3, 1.0, want);
    const char *path = tpath("a.png");
    CHECK(png_write_rgb8(path, want, w, h) == PTPB_OK);

    png_image img;
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    CHECK(png_image_begin_read_from_file(&img, path) != 0);
    CHECK(img.width == (png_uint_32)w && img.height == (png_uint_32)h);
    img.format = PNG_FORMAT_RGB;
    uint8_t *back = malloc(PNG_IMAGE_SIZE(img));
    CHECK(png_image_finish_read(&img, NULL, back, 0, NULL) != 0);
    CHECK(memcmp(back, want, np * 3) == 0);
    CHECK(back[0] == 0 && back[10] == 255 && back[5] == want[5]);
    free(back);
    free(want);
    free(rgb);
}

/* ---------------------------------------------------------------------------------- */

static void test_tonemap(void)
{
    float v[] = {0.0f, 1.0f, 0.5f, 2.0f, -1.0f, NAN, INFINITY, -INFINITY, 0.002f};
    uint8_t out[9];
    tonemap_srgb8(v, 3, 3, 1.0, out);
    CHECK(out[0] == 0 && out[1] == 255 && out[2] == 188);
    CHECK(out[3] == 255 && out[4] == 0 && out[5] == 0);
    CHECK(out[6] == 0 && out[7] == 0);
    CHECK(out[8] == (uint8_t)(12.92 * 0.002 * 255 + 0.5));
    tonemap_srgb8(v, 1, 3, 2.0, out); /* 0.5 * 2 = 1 */
    CHECK(out[2] == 255);
    tonemap_srgb8(v, 1, 3, NAN, out);
    CHECK(out[0] == 0 && out[1] == 0 && out[2] == 0);

    /* Auto scale: the 99.5th percentile of 1..1000 (one channel each) -> 1 / 995. */
    size_t n = 1000;
    float *p = calloc(n * 4 + 8, sizeof(float));
    for (size_t i = 0; i < n; i++)
        p[4 * ((i * 37) % n) + (i % 3)] = (float)(i + 1);
    for (size_t i = n; i < n + 2; i++)
        p[4 * i] = 0.0f; /* zero pixels are ignored */
    CHECK_NEAR(tonemap_auto_scale(p, n + 2, 4, 0.995), 1.0 / 995.0, 1e-12);
    CHECK_NEAR(tonemap_auto_scale(p, n, 4, 1.0), 1.0 / 1000.0, 1e-12);
    CHECK_NEAR(tonemap_auto_scale(p, n, 4, 0.0), 1.0, 1e-12);
    p[0] = NAN;
    p[1] = INFINITY;
    CHECK(isfinite(tonemap_auto_scale(p, n, 4, 0.5)));
    memset(p, 0, (n * 4 + 8) * sizeof(float));
    CHECK(tonemap_auto_scale(p, n, 4, 0.995) == 1.0);
    free(p);
}

/* ---------------------------------------------------------------------------------- */

static void test_atomic(void)
{
    CHECK(count_tmp_files(tmpdir) == 0);
    const char *text = "hello\n";
    CHECK(file_write_atomic(tpath("t.txt"), text, 6) == PTPB_OK);
    CHECK(file_write_atomic(tpath("t.txt"), text, 3) == PTPB_OK); /* replaces */
    FILE *f = fopen(tpath("t.txt"), "rb");
    char buf[16] = "";
    CHECK(f && fread(buf, 1, sizeof buf, f) == 3 && memcmp(buf, "hel", 3) == 0);
    if (f)
        fclose(f);
    CHECK(count_tmp_files(tmpdir) == 0);

    const char *bad[4] = {tpath("missing/x.npy"), tpath("missing/x.exr"), tpath("missing/x.png"),
                          tpath("missing/x.txt")};
    float px[3] = {1, 2, 3};
    uint8_t px8[3] = {1, 2, 3};
    size_t shape[1] = {3};
    ptpb_status st[4];
    ptpb_error_clear();
    st[0] = npy_write_f32(bad[0], px, 1, shape);
    CHECK(strstr(ptpb_error_message(), bad[0]) != NULL);
    ptpb_error_clear();
    st[1] = exr_write_rgb(bad[1], px, 1, 1);
    CHECK(strstr(ptpb_error_message(), bad[1]) != NULL);
    ptpb_error_clear();
    st[2] = png_write_rgb8(bad[2], px8, 1, 1);
    ptpb_error_clear();
    st[3] = file_write_atomic(bad[3], "x", 1);
    ptpb_error_clear();
    for (int i = 0; i < 4; i++) {
        CHECK(st[i] == PTPB_ERR_IO);
        CHECK(!file_exists(bad[i]));
    }
    CHECK(!file_exists(tpath("missing")));
    CHECK(count_tmp_files(tmpdir) == 0);
}

/* ---------------------------------------------------------------------------------- */

static struct ptpb_film *make_film(int w, int h, int bins)
{
    struct ptpb_film *f = calloc(1, sizeof *f);
    f->width = w;
    f->height = h;
    f->bins = bins;
    f->windowed = 1;
    f->t_min_ns = 1.0;
    f->t_max_ns = 1.0 + 0.25 * bins;
    f->bin_ns = 0.25;
    f->data = calloc((size_t)w * h * bins * 3, sizeof(float));
    f->steady = calloc((size_t)w * h * 3, sizeof(double));
    f->samples = calloc((size_t)w * h, sizeof(uint32_t));
    for (size_t i = 0; i < (size_t)w * h * bins * 3; i++)
        f->data[i] = fabsf(pattern(i));
    for (size_t i = 0; i < (size_t)w * h * 3; i++)
        f->steady[i] = 0.1 * (double)(i % 5);
    for (size_t i = 0; i < (size_t)w * h; i++)
        f->samples[i] = 4 + (uint32_t)(i % 2);
    f->wall_s = 1.5;
    f->seed = 42;
    f->threads = 3;
    f->in_window_fraction = 0.9;
    return f;
}

static void free_film(struct ptpb_film *f)
{
    free(f->data);
    free(f->steady);
    free(f->samples);
    free(f);
}

static cJSON *read_json(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    static char buf[1 << 16];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = 0;
    return cJSON_Parse(buf);
}

static void check_frame_values(const struct ptpb_film *f, int bin, const char *path)
{
    int w, h, nc, pt;
    float *img = exr_read(path, &w, &h, &nc, &pt);
    CHECK(img && w == f->width && h == f->height);
    if (!img)
        return;
    size_t x = 3, y = 2, c = 1; /* one pixel */
    float want = f->data[((y * f->width + x) * f->bins + bin) * 3 + c] * (float)(1.0 / f->bin_ns);
    CHECK(img[(y * w + x) * 3 + c] == want);
    free(img);
}

static void test_outputs(void)
{
    struct ptpb_film *f = make_film(6, 4, 10);
    const char *dir = tpath("out/nested");
    ptpb_output_options o;
    ptpb_output_options_default(&o);
    CHECK(o.exposure_ev == 0.0 && o.auto_exposure == 1 && o.frames_every == 1 && o.command_line == NULL);
    o.frames_every = 3;
    o.command_line = "ptpb render x.json -o out";
    /* a stale frame from an earlier render */
    mkdir(tpath("out"), 0777);
    mkdir(dir, 0777);
    mkdir(tpath("out/nested/frames"), 0777);
    CHECK(file_write_atomic(tpath("out/nested/frames/frame_0001.png"), "x", 1) == PTPB_OK);
    CHECK(ptpb_write_outputs(f, NULL, &o, dir) == PTPB_OK);
    const char *files[] = {"transient.npy", "steady.exr", "steady.png", "meta.json", "frames/frame_0000.exr",
                           "frames/frame_0003.png", "frames/frame_0009.exr", "frames/frame_0009.png"};
    char p[600];
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        snprintf(p, sizeof p, "%s/%s", dir, files[i]);
        CHECK(file_exists(p));
    }
    snprintf(p, sizeof p, "%s/frames/frame_0001.png", dir);
    CHECK(!file_exists(p));
    snprintf(p, sizeof p, "%s/frames/frame_0004.exr", dir);
    CHECK(!file_exists(p));
    snprintf(p, sizeof p, "%s/frames/frame_0003.exr", dir);
    check_frame_values(f, 3, p);

    float *cube = NULL;
    int ndim;
    size_t shape[8];
    snprintf(p, sizeof p, "%s/transient.npy", dir);
    CHECK(npy_read_f32(p, &cube, &ndim, shape) == PTPB_OK);
    CHECK(ndim == 4 && shape[0] == 4 && shape[1] == 6 && shape[2] == 10 && shape[3] == 3);
    CHECK(cube && memcmp(cube, f->data, 4 * 6 * 10 * 3 * sizeof(float)) == 0);
    free(cube);

    snprintf(p, sizeof p, "%s/meta.json", dir);
    cJSON *m = read_json(p);
    CHECK(m != NULL);
    CHECK(cJSON_IsString(cJSON_GetObjectItem(m, "version")));
    CHECK_NEAR(cJSON_GetNumberValue(cJSON_GetObjectItem(m, "samples_per_pixel")), 4.5, 1e-12);
    CHECK(cJSON_GetNumberValue(cJSON_GetObjectItem(m, "seed")) == 42);
    CHECK(cJSON_IsFalse(cJSON_GetObjectItem(m, "interrupted")));
    CHECK(cJSON_GetNumberValue(cJSON_GetObjectItem(m, "frames_written")) == 4);
    CHECK(cJSON_GetArraySize(cJSON_GetObjectItem(m, "shape")) == 4);
    CHECK(cJSON_GetNumberValue(cJSON_GetObjectItem(cJSON_GetObjectItem(m, "time"), "bin_width_ns")) == 0.25);
    CHECK(strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(m, "command_line")), o.command_line) == 0);
    cJSON_Delete(m);
    snprintf(p, sizeof p, "%s/frames", dir);
    CHECK(count_tmp_files(dir) == 0 && count_tmp_files(p) == 0);

    /* A steady film: no frames at all (stale ones removed). */
    f->windowed = 0;
    CHECK(ptpb_write_outputs(f, NULL, &o, dir) == PTPB_OK);
    snprintf(p, sizeof p, "%s/frames/frame_0000.png", dir);
    CHECK(!file_exists(p));
    free_film(f);
}

/* ---------------------------------------------------------------------------------- */

static int read_text(const char *path, char *buf, size_t size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return -1;
    size_t n = fread(buf, 1, size - 1, f);
    fclose(f);
    buf[n] = 0;
    return (int)n;
}

static void test_temp_files(void)
{
    char a[PATH_MAX + 32], b[PATH_MAX + 32], prefix[600];
    int fa, fb;
    mode_t mask = umask(022);
    CHECK(file_temp_create(tpath("x.bin"), a, sizeof a, &fa) == PTPB_OK && fa >= 0);
    CHECK(file_temp_create(tpath("x.bin"), b, sizeof b, &fb) == PTPB_OK && fb >= 0);
    umask(mask);
    snprintf(prefix, sizeof prefix, "%s/.x.bin.tmp-", tmpdir);
    size_t pl = strlen(prefix);
    CHECK(strncmp(a, prefix, pl) == 0 && strlen(a + pl) == 12 && strcmp(a, b) != 0);
    struct stat sb;
    CHECK(lstat(a, &sb) == 0 && S_ISREG(sb.st_mode) && (sb.st_mode & 0777) == 0644);
    char name[64];
    const char *slash = strrchr(a, '/');
    CHECK(slash && file_temp_target(slash + 1, name, sizeof name) && strcmp(name, "x.bin") == 0);
    close(fa);
    close(fb);
    remove(a);
    remove(b);

    CHECK(file_temp_target("meta.json.tmp-4242", name, sizeof name) && strcmp(name, "meta.json") == 0);
    CHECK(file_temp_target(".frame_0003.png.tmp-AbCdEfGhIj09", name, sizeof name) &&
          strcmp(name, "frame_0003.png") == 0);
    CHECK(!file_temp_target("meta.json.tmp-42a", name, sizeof name));
    CHECK(!file_temp_target(".meta.json.tmp-short", name, sizeof name));
    CHECK(!file_temp_target("notes.txt", name, sizeof name));
    CHECK(!file_temp_target(".tmp-123", name, sizeof name));

    /* Issue 14 row 9: a symlink planted at the old predictable temporary name
     * "NAME.tmp-PID" is not written through by any writer. */
    CHECK(file_write_atomic(tpath("victim"), "keep", 4) == PTPB_OK);
    const char *names[4] = {"s.npy", "s.exr", "s.png", "s.txt"};
    char link[600];
    for (int i = 0; i < 4; i++) {
        snprintf(link, sizeof link, "%s/%s.tmp-%ld", tmpdir, names[i], (long)getpid());
        CHECK(symlink(tpath("victim"), link) == 0);
    }
    float px[3] = {1, 2, 3};
    uint8_t px8[3] = {1, 2, 3};
    size_t shape[1] = {3};
    CHECK(npy_write_f32(tpath("s.npy"), px, 1, shape) == PTPB_OK);
    CHECK(exr_write_rgb(tpath("s.exr"), px, 1, 1) == PTPB_OK);
    CHECK(png_write_rgb8(tpath("s.png"), px8, 1, 1) == PTPB_OK);
    CHECK(file_write_atomic(tpath("s.txt"), "new", 3) == PTPB_OK);
    char buf[64];
    CHECK(read_text(tpath("victim"), buf, sizeof buf) == 4 && strcmp(buf, "keep") == 0);
    for (int i = 0; i < 4; i++) {
        snprintf(link, sizeof link, "%s/%s.tmp-%ld", tmpdir, names[i], (long)getpid());
        remove(link);
        remove(tpath(names[i]));
    }
    remove(tpath("victim"));
}

static void plant(const char *dir, const char *name)
{
    char p[600];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *f = fopen(p, "wb");
    CHECK(f != NULL);
    if (f)
        fclose(f);
}

static int exists_in(const char *dir, const char *name)
{
    char p[600];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    return file_exists(p);
}

static void test_output_dir(void)
{
    const char *dir = tpath("locked");
    char frames[600];
    snprintf(frames, sizeof frames, "%s/frames", dir);
    ptpb_output_dir *d = NULL, *d2 = NULL;
    CHECK(ptpb_output_dir_open(dir, &d) == PTPB_OK && d);
    CHECK(exists_in(dir, ".ptpb.lock"));
    /* Issue 14 row 7: a second writer into a locked directory fails at once. */
    ptpb_error_clear();
    CHECK(ptpb_output_dir_open(dir, &d2) == PTPB_ERR_IO && !d2);
    CHECK(strstr(ptpb_error_message(), dir) && strstr(ptpb_error_message(), "another render"));
    struct ptpb_film *f = make_film(6, 4, 3);
    ptpb_output_options o;
    ptpb_output_options_default(&o);
    ptpb_error_clear();
    CHECK(ptpb_write_outputs(f, NULL, &o, dir) == PTPB_ERR_IO);
    CHECK(!exists_in(dir, "meta.json") && !exists_in(dir, "transient.npy"));
    CHECK(ptpb_output_dir_write(d, f, NULL, &o) == PTPB_OK);
    CHECK(exists_in(dir, "meta.json") && exists_in(frames, "frame_0002.png"));
    ptpb_output_dir_close(d);
    CHECK(!exists_in(dir, ".ptpb.lock"));

    /* Issue 14 row 12: the temporaries a killed writer left are removed by the next open,
     * nothing else. */
    plant(dir, ".transient.npy.tmp-AbCdEfGhIjKl");
    plant(dir, "meta.json.tmp-4242");
    plant(frames, ".frame_0001.exr.tmp-ZZZZZZZZZZZZ");
    plant(frames, "frame_0002.png.tmp-77");
    plant(dir, "notes.txt.tmp-12");
    plant(dir, "keep.txt");
    CHECK(ptpb_output_dir_open(dir, &d) == PTPB_OK);
    CHECK(!exists_in(dir, ".transient.npy.tmp-AbCdEfGhIjKl") && !exists_in(dir, "meta.json.tmp-4242"));
    CHECK(!exists_in(frames, ".frame_0001.exr.tmp-ZZZZZZZZZZZZ") && !exists_in(frames, "frame_0002.png.tmp-77"));
    CHECK(exists_in(dir, "notes.txt.tmp-12") && exists_in(dir, "keep.txt") && exists_in(dir, "meta.json"));

    /* Issue 14 row 8: a write that fails part-way (here frame_0001.png cannot be
     * replaced: a directory holds its name) leaves no meta.json, no temporary. */
    char blocker[700];
    snprintf(blocker, sizeof blocker, "%s/frame_0001.png", frames);
    remove(blocker);
    CHECK(mkdir(blocker, 0777) == 0);
    ptpb_error_clear();
    CHECK(ptpb_output_dir_write(d, f, NULL, &o) == PTPB_ERR_IO);
    CHECK(strstr(ptpb_error_message(), "frame_0001.png") != NULL);
    CHECK(!exists_in(dir, "meta.json"));
    CHECK(count_tmp_files(dir) == 1 && count_tmp_files(frames) == 0); /* notes.txt.tmp-12 */
    rmdir(blocker);
    CHECK(ptpb_output_dir_write(d, f, NULL, &o) == PTPB_OK && exists_in(dir, "meta.json"));
    ptpb_output_dir_close(d);

    /* Issue 14 row 13: a path that is a file, or under one, is refused when opened. */
    ptpb_error_clear();
    CHECK(ptpb_output_dir_open(tpath("locked/keep.txt"), &d) == PTPB_ERR_IO && !d);
    CHECK(strstr(ptpb_error_message(), "keep.txt") && strstr(ptpb_error_message(), "not a directory"));
    ptpb_error_clear();
    CHECK(ptpb_output_dir_open(tpath("locked/keep.txt/sub"), &d) == PTPB_ERR_IO && !d);
    ptpb_error_clear();
    ptpb_output_dir_close(NULL);
    free_film(f);
}

/* ---------------------------------------------------------------------------------- */

static void remove_tree(const char *path)
{
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", path);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", path);
}

int main(void)
{
    const char *base = getenv("TMPDIR");
    snprintf(tmpdir, sizeof tmpdir, "%s/ptpb_test_writers_XXXXXX", base && *base ? base : "/tmp");
    if (!mkdtemp(tmpdir)) {
        perror("mkdtemp");
        return 1;
    }
    test_npy();
    test_exr();
    test_png();
    test_tonemap();
    test_atomic();
    test_temp_files();
    test_output_dir();
    test_outputs();
    remove_tree(tmpdir);
    return check_summary("test_writers");
}
