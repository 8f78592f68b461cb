/* writers.h - image and array writers: NumPy .npy (format 1.0, float32, C order),
 * OpenEXR through OpenEXRCore (RGB float32), PNG through libpng (8-bit sRGB), and the
 * tone mapping used for PNGs. Every writer writes into a temporary file made by
 * file_temp_create (exclusive, unpredictable name, beside path), fsyncs it and renames
 * it to path on success, so no half-written file is ever left under the final name. */
#ifndef PTPB_FILM_WRITERS_H
#define PTPB_FILM_WRITERS_H

#include <stddef.h>
#include <stdint.h>

#include "ptpb.h"

ptpb_status npy_write_f32(const char *path, const float *data, int ndim, const size_t *shape);
/* Read back a float32 .npy (for tests and tools); *data malloc'ed, caller frees. */
ptpb_status npy_read_f32(const char *path, float **data, int *ndim, size_t shape[8]);
/* rgb: interleaved float32, w * h * 3, row 0 at the top. */
ptpb_status exr_write_rgb(const char *path, const float *rgb, int w, int h);
/* Read the R, G, B channels of a scanline EXR as float32 (as exr_write_rgb writes);
 * *rgb malloc'ed (w * h * 3, row 0 at the top), caller frees. */
ptpb_status exr_read_rgb(const char *path, float **rgb, int *w, int *h);
ptpb_status png_write_rgb8(const char *path, const uint8_t *rgb, int w, int h);

/* Scale so that the given percentile (e.g. 0.995) of the channel maxima of the non-zero
 * pixels maps to 1; returns 1 if all are zero. n_pixels pixels of 3 floats, with stride
 * `stride` floats between consecutive pixels' first channel. */
double tonemap_auto_scale(const float *rgb, size_t n_pixels, size_t stride, double percentile);
/* Linear -> sRGB 8-bit with scale (exposure), clamped. */
void tonemap_srgb8(const float *rgb, size_t n_pixels, size_t stride, double scale, uint8_t *out);

/* Write a whole text buffer atomically (temporary name + rename). */
ptpb_status file_write_atomic(const char *path, const void *data, size_t size);

/* Create the temporary file for path: in path's directory, named ".NAME.tmp-" and 12
 * random characters, opened for writing with O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC
 * (mode 0666 less the umask). On success *fd is open and tmp (size bytes, PATH_MAX + 32
 * is enough) holds the name: rename it onto path when complete, or remove it. On failure
 * PTPB_ERR_IO naming path, *fd = -1. Thread safe. */
/* 1: this thread's writers skip the fsync of each file, because the caller syncs the
 * filesystem once before it writes the file that declares the others complete
 * (ptpb_output_dir_write: 200 frames cost 200 fsyncs, ~6 ms each, otherwise); 0: each
 * file is fsync'ed before its rename (the default). */
void file_sync_defer(int on);
ptpb_status file_temp_create(const char *path, char *tmp, size_t size, int *fd);
/* If `entry` (a directory entry's name) is a temporary of a file NAME, as
 * file_temp_create names them or as earlier versions did ("NAME.tmp-PID"), copy NAME
 * into name (size bytes) and return it; else NULL. */
const char *file_temp_target(const char *entry, char *name, size_t size);

#endif
