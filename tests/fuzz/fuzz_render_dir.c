/* fuzz_render_dir.c - libFuzzer target: the tools' reader of a render directory
 * (apps/render_dir.c: meta.json through cJSON, transient.npy through ptpb_npy_read_f32,
 * which `ptpb converge` also uses for its reference). Input: meta.json, a NUL byte, then
 * transient.npy. A loaded render is read as the tools read it (every frame's last bin,
 * the exposure, the time decimals, the corner pixels). */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_util.h"
#include "ptpb.h"
#include "render_dir.h"

static volatile float sink;

static void read_render(const struct render_dir *r)
{
    (void)render_dir_time_decimals(r);
    (void)render_dir_frames_scale(r, 1);
    float *frame = malloc((size_t)r->width * (size_t)r->height * 3 * sizeof(float));
    if (frame) {
        render_dir_frame(r, r->bins - 1, frame);
        sink = frame[0];
        free(frame);
    }
    sink = render_dir_pixel(r, r->width - 1, r->height - 1)[3 * r->bins - 1] + render_dir_pixel(r, 0, 0)[0];
    sink = (float)render_dir_bin_center(r, r->bins - 1);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char meta[PATH_MAX], npy[PATH_MAX];
    size_t n = fuzz_split(data, size);
    fuzz_write_file("meta.json", data, n, meta);
    fuzz_write_file("transient.npy", data + n + (n < size), size - n - (n < size), npy);
    struct render_dir r;
    if (render_dir_load(&r, fuzz_scratch_dir(), "fuzz") == 0) {
        read_render(&r);
        render_dir_fini(&r);
    }
    float *cube;
    int ndim;
    size_t shape[8];
    ptpb_error_clear();
    if (ptpb_npy_read_f32(npy, &cube, &ndim, shape) == PTPB_OK) {
        size_t count = 1;
        for (int i = 0; i < ndim; i++)
            count *= shape[i];
        if (count)
            sink = cube[count - 1];
        ptpb_free(cube);
    } else {
        fuzz_check_message(ptpb_error_message());
    }
    ptpb_error_clear();
    return 0;
}
