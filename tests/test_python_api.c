/* test_python_api.c - the C API the Python module (python/ptpbmodule.c) stands on, here
 * so that it also runs under ASan/UBSan (the module itself is not built there):
 * ptpb_scene_load_text gives the same film as ptpb_scene_load of the same JSON and its
 * errors name the scene and the JSON path; ptpb_meta_json is the text ptpb_write_outputs
 * writes to meta.json; ptpb_exr_read_rgb reads steady.exr back exactly (the film's
 * steady image in float32); on_progress reports monotone work ending at done == total. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "ptpb.h"

static char tmpdir[256];

static char *read_all(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)n + 1);
    if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        buf = NULL;
    }
    fclose(f);
    if (buf) {
        buf[n] = 0;
        *size = (size_t)n;
    }
    return buf;
}

static const char *tiny_path(void)
{
    static char p[512];
    snprintf(p, sizeof p, "%s/tests/scenes/tiny_plane.json", check_source_dir());
    return p;
}

struct progress_log {
    int calls, monotone, unit_ok;
    double last_done, last_total;
};

static void on_progress(void *user, double done, double total, const char *unit)
{
    struct progress_log *l = user;
    l->monotone &= done >= l->last_done;
    l->unit_ok &= unit != NULL && strcmp(unit, "samples") == 0; /* the path tracer's unit */
    l->calls++;
    l->last_done = done;
    l->last_total = total;
}

static ptpb_film *render(ptpb_scene *s, struct progress_log *log)
{
    ptpb_render_options ro;
    ptpb_render_options_default(&ro);
    ro.threads = 2;
    ro.on_progress = log ? on_progress : NULL;
    ro.user = log;
    ptpb_film *f = NULL;
    CHECK(ptpb_render(s, &ro, &f) == PTPB_OK);
    return f;
}

static void test_text_equals_file(void)
{
    size_t size;
    char *text = read_all(tiny_path(), &size);
    CHECK(text != NULL);
    if (!text)
        return;
    const char *sets[] = {"renderer.spp=8"};
    ptpb_scene *a = NULL, *b = NULL;
    ptpb_scene_text src = {text, "tiny", NULL};
    CHECK(ptpb_scene_load(tiny_path(), sets, 1, NULL, &a) == PTPB_OK);
    CHECK(ptpb_scene_load_text(&src, sets, 1, NULL, &b) == PTPB_OK);
    struct progress_log log = {0, 1, 1, 0, 0};
    ptpb_film *fa = a ? render(a, NULL) : NULL, *fb = b ? render(b, &log) : NULL;
    if (fa && fb) {
        int w, h, t;
        ptpb_film_dims(fa, &w, &h, &t);
        CHECK(memcmp(ptpb_film_data(fa), ptpb_film_data(fb), (size_t)w * h * t * 3 * sizeof(float)) == 0);
    }
    CHECK(log.calls >= 1 && log.monotone && log.unit_ok);
    CHECK(log.last_done == log.last_total && log.last_total == 8.0 * 6 * 8); /* samples */
    ptpb_film_destroy(fa);
    ptpb_film_destroy(fb);
    ptpb_scene_destroy(a);
    ptpb_scene_destroy(b);
    free(text);
}

static void test_text_errors(void)
{
    ptpb_scene *s = (ptpb_scene *)1;
    ptpb_scene_text bad = {"{\"camera\": {\"fov\": \"wide\"}, \"primitives\": []}", NULL, NULL};
    ptpb_error_clear();
    CHECK(ptpb_scene_load_text(&bad, NULL, 0, NULL, &s) == PTPB_ERR_SCENE && s == NULL);
    const char *msg = ptpb_error_message();
    CHECK(strstr(msg, "<scene>") && strstr(msg, "camera.fov") && strstr(msg, "wide"));
    ptpb_scene_text syntax = {"{\"camera\": ", "mine", NULL};
    ptpb_error_clear();
    CHECK(ptpb_scene_load_text(&syntax, NULL, 0, NULL, &s) == PTPB_ERR_SYNTAX && s == NULL);
    CHECK(strstr(ptpb_error_message(), "mine:1:") != NULL);
    ptpb_error_clear();
    CHECK(ptpb_scene_load_text(NULL, NULL, 0, NULL, &s) == PTPB_ERR_ARGUMENT && s == NULL);
    ptpb_error_clear();
}

static void test_meta_and_exr(void)
{
    ptpb_scene *s = NULL;
    CHECK(ptpb_scene_load(tiny_path(), NULL, 0, NULL, &s) == PTPB_OK);
    ptpb_film *f = s ? render(s, NULL) : NULL;
    if (!f) {
        ptpb_scene_destroy(s);
        return;
    }
    CHECK(ptpb_write_outputs(f, s, NULL, tmpdir) == PTPB_OK);
    char path[512], *meta = NULL;
    size_t size = 0;
    CHECK(ptpb_meta_json(f, s, NULL, &meta) == PTPB_OK && meta != NULL);
    snprintf(path, sizeof path, "%s/meta.json", tmpdir);
    char *written = read_all(path, &size);
    CHECK(written && meta && size == strlen(meta) + 1 && strncmp(written, meta, size - 1) == 0);
    free(written);
    ptpb_free(meta);

    int w, h, t, ew = 0, eh = 0;
    float *rgb = NULL;
    ptpb_film_dims(f, &w, &h, &t);
    snprintf(path, sizeof path, "%s/steady.exr", tmpdir);
    CHECK(ptpb_exr_read_rgb(path, &rgb, &ew, &eh) == PTPB_OK && ew == w && eh == h);
    const double *steady = ptpb_film_steady(f);
    int same = rgb != NULL;
    for (size_t i = 0; same && i < (size_t)w * h * 3; i++)
        same = rgb[i] == (float)steady[i];
    CHECK(same);
    ptpb_free(rgb);
    snprintf(path, sizeof path, "%s/meta.json", tmpdir);
    rgb = (float *)1;
    ptpb_error_clear();
    CHECK(ptpb_exr_read_rgb(path, &rgb, &ew, &eh) == PTPB_ERR_IO && rgb == NULL);
    ptpb_error_clear();
    ptpb_film_destroy(f);
    ptpb_scene_destroy(s);
}

int main(void)
{
    const char *base = getenv("TMPDIR");
    snprintf(tmpdir, sizeof tmpdir, "%s/ptpb_test_python_api_XXXXXX", base && *base ? base : "/tmp");
    if (!mkdtemp(tmpdir)) {
        perror("mkdtemp");
        return 1;
    }
    test_text_equals_file();
    test_text_errors();
    test_meta_and_exr();
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    if (system(cmd) != 0)
        fprintf(stderr, "note: could not remove %s\n", tmpdir);
    return check_summary("test_python_api");
}
