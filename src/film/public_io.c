/* public_io.c - the "utilities for tools" section of include/ptpb.h: thin public
 * wrappers over the writers (film/writers.h), so that the CLI's tools (apps/) read
 * .npy files, write PNGs and tone-map exactly as ptpb render does, while reaching the
 * library only through its public header. No logic of its own. */
#include "ptpb.h"

#include <stdlib.h>

#include "film/writers.h"

ptpb_status ptpb_npy_read_f32(const char *path, float **data, int *ndim, size_t shape[8])
{
    return npy_read_f32(path, data, ndim, shape);
}

ptpb_status ptpb_npy_write_f32(const char *path, const float *data, int ndim, const size_t *shape)
{
    return npy_write_f32(path, data, ndim, shape);
}

ptpb_status ptpb_exr_read_rgb(const char *path, float **rgb, int *w, int *h)
{
    return exr_read_rgb(path, rgb, w, h);
}

ptpb_status ptpb_png_write_rgb8(const char *path, const uint8_t *rgb, int w, int h)
{
    return png_write_rgb8(path, rgb, w, h);
}

ptpb_status ptpb_file_write_atomic(const char *path, const void *data, size_t size)
{
    return file_write_atomic(path, data, size);
}

ptpb_status ptpb_file_create_temp(const char *path, char *tmp, size_t size, int *fd)
{
    return file_temp_create(path, tmp, size, fd);
}

double ptpb_tonemap_auto_scale(const float *rgb, size_t n_pixels, size_t stride, double percentile)
{
    return tonemap_auto_scale(rgb, n_pixels, stride, percentile);
}

void ptpb_tonemap_srgb8(const float *rgb, size_t n_pixels, size_t stride, double scale, uint8_t *out)
{
    tonemap_srgb8(rgb, n_pixels, stride, scale, out);
}

void ptpb_free(void *ptr)
{
    free(ptr);
}
