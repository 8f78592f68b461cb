/* render_dir.h - a render directory written by `ptpb render` (see src/output/outputs.c),
 * read back for the tools: meta.json's time axis (through cJSON) and the cube
 * transient.npy, float32 (H, W, T, 3), C order, where a bin holds the radiance
 * integrated over the bin (W sr^-1 m^-2 ns). The tools show bins divided by the bin
 * width: the mean radiance over the bin (W sr^-1 m^-2), as frames/ does. Bin i covers
 * [t_min_ns + i * bin_ns, t_min_ns + (i + 1) * bin_ns). */
#ifndef PTPB_APPS_RENDER_DIR_H
#define PTPB_APPS_RENDER_DIR_H

#include <stddef.h>

#define RENDER_DIR_LABEL 64
#define RENDER_DIR_PERCENTILE 0.995 /* the auto exposure of ptpb render's PNGs */

struct render_dir {
    const char *path;               /* borrowed: the directory as given */
    char label[RENDER_DIR_LABEL];   /* the directory's name, or --labels */
    int width, height, bins;
    size_t meta_shape[4];           /* meta.json's "shape", checked against the cube */
    double t_min_ns, t_max_ns, bin_ns;
    int unwarp;
    char integrator[64];            /* "" when meta.json does not say */
    double samples_per_pixel;
    float *cube;                    /* (H, W, T, 3); owned */
};

/* Read dir/meta.json and dir/transient.npy. A steady render (no time window) is refused,
 * and so is a cube whose shape is not meta.json's "shape" (H, W, time.bins, 3). On
 * failure prints one line "ptpb: CMD: DIR: ..." and returns the exit code (2 for a
 * directory that is not a usable render, 1 when out of memory or when meta.json changed
 * while it was read, i.e. a render was writing the directory); 0 on success. */
int render_dir_load(struct render_dir *r, const char *dir, const char *cmd);
void render_dir_fini(struct render_dir *r);

/* The 3 * bins floats of pixel (x, y) (column x, row y from the top). */
const float *render_dir_pixel(const struct render_dir *r, int x, int y);
double render_dir_bin_center(const struct render_dir *r, int bin);
/* Bin `bin` of every pixel divided by the bin width into out (W * H * 3, rows from the
 * top). */
void render_dir_frame(const struct render_dir *r, int bin, float *out);
/* Same t_min, bin width and bin count (to 1e-9 of the window). */
int render_dir_same_axis(const struct render_dir *a, const struct render_dir *b);
/* Decimals that print every bin centre exactly (at most 6). */
int render_dir_time_decimals(const struct render_dir *r);

/* The common auto exposure of the frames (bins / bin width) of n renders: the scale that
 * maps the 99.5th percentile of the channel maxima of the non-zero values to 1, over a
 * strided sample of at most 2^22 pixel-bins. 1 when all are zero. */
double render_dir_frames_scale(const struct render_dir *r, int n);

/* Set the labels of r[0 .. n): from `labels` ("a,b,c", exactly n names) when not NULL,
 * else each directory's name. Returns 0, or prints a usage error and returns 2. */
int render_dir_set_labels(struct render_dir *r, int n, const char *labels, const char *cmd);

#endif
