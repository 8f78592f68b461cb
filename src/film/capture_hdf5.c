/* capture_hdf5.c - capture.hdf5 in tal's layout (see capture_hdf5.h). H[t, x, y] is the
 * sum over the channels of film bin t of pixel (x, y) (pixel x = u index, y = v index). */
#include "film/capture_hdf5.h"
#include "film/writers.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "camera/nlos.h"
#include "core/status.h"
#include "core/units.h"
#include "film/film.h"

#ifdef PTPB_HAVE_HDF5
#include <hdf5.h>

int capture_hdf5_available(void) { return 1; }

/* One dataset of native type `type` (a copy of it is not needed: HDF5 copies). */
static int put(hid_t file, const char *name, hid_t type, int rank, const hsize_t *dims, const void *data)
{
    hid_t space = rank ? H5Screate_simple(rank, dims, NULL) : H5Screate(H5S_SCALAR);
    if (space < 0)
        return 0;
    hid_t ds = H5Dcreate2(file, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    int ok = ds >= 0 && H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0;
    if (ds >= 0)
        ok = H5Dclose(ds) >= 0 && ok;
    H5Sclose(space);
    return ok;
}

static int put_string(hid_t file, const char *name, const char *text)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    if (t < 0)
        return 0;
    int ok = H5Tset_size(t, strlen(text) + 1) >= 0 && H5Tset_strpad(t, H5T_STR_NULLTERM) >= 0 &&
             put(file, name, t, 0, NULL, text);
    H5Tclose(t);
    return ok;
}

static int put_bool(hid_t file, const char *name, int v)
{
    hid_t t = H5Tenum_create(H5T_NATIVE_INT8);
    signed char f = 0, tr = 1, val = v ? 1 : 0;
    if (t < 0)
        return 0;
    int ok = H5Tenum_insert(t, "FALSE", &f) >= 0 && H5Tenum_insert(t, "TRUE", &tr) >= 0 &&
             put(file, name, t, 0, NULL, &val);
    H5Tclose(t);
    return ok;
}

struct capture_arrays {
    float *H, *sensor, *sensor_n, *laser, *laser_n;
};

static void arrays_free(struct capture_arrays *a)
{
    free(a->H), free(a->sensor), free(a->sensor_n), free(a->laser), free(a->laser_n);
}

static void put_vec(float *dst, vec3 v)
{
    dst[0] = (float)v.x, dst[1] = (float)v.y, dst[2] = (float)v.z;
}

static int fill(const struct ptpb_film *f, const struct nlos_camera *n, struct capture_arrays *a)
{
    int sx = n->res[0], sy = n->res[1], T = f->bins, confocal = n->scan == NLOS_CONFOCAL;
    size_t grid = (size_t)sx * sy * 3, lgrid = confocal ? grid : 3;
    a->H = malloc(sizeof(float) * (size_t)T * sx * sy);
    a->sensor = malloc(sizeof(float) * grid), a->sensor_n = malloc(sizeof(float) * grid);
    a->laser = malloc(sizeof(float) * lgrid), a->laser_n = malloc(sizeof(float) * lgrid);
    if (!a->H || !a->sensor || !a->sensor_n || !a->laser || !a->laser_n)
        return 0;
    for (int y = 0; y < sy; y++)
        for (int x = 0; x < sx; x++) {
            const float *bins = f->data + ((size_t)y * f->width + x) * (size_t)T * 3;
            for (int t = 0; t < T; t++)
                a->H[((size_t)t * sx + x) * sy + y] = bins[3 * t] + bins[3 * t + 1] + bins[3 * t + 2];
            size_t k = (size_t)y * sx + x, g = ((size_t)x * sy + y) * 3;
            put_vec(a->sensor + g, n->points[k]);
            put_vec(a->sensor_n + g, n->normals[k]);
            if (confocal) {
                put_vec(a->laser + g, n->points[k]);
                put_vec(a->laser_n + g, n->normals[k]);
            }
        }
    if (!confocal) {
        put_vec(a->laser, n->spot);
        put_vec(a->laser_n, n->spot_normal);
    }
    return 1;
}

static int write_file(hid_t file, const struct ptpb_film *f, const struct nlos_camera *n, const char *info,
                      const struct capture_arrays *a)
{
    int sx = n->res[0], sy = n->res[1], confocal = n->scan == NLOS_CONFOCAL;
    hsize_t h_dims[3] = {(hsize_t)f->bins, (hsize_t)sx, (hsize_t)sy};
    hsize_t g_dims[3] = {(hsize_t)sx, (hsize_t)sy, 3}, l_dims[3] = {1, 1, 3}, v_dims[1] = {3};
    const hsize_t *ld = confocal ? g_dims : l_dims;
    int h_format = 1, grid_format = 2;
    float so[3], lo[3];
    put_vec(so, n->sensor_origin);
    put_vec(lo, n->laser_origin);
    double delta_t = units_ns_to_opl(f->bin_ns), t_start = units_ns_to_opl(f->t_min_ns);
    return put(file, "H", H5T_NATIVE_FLOAT, 3, h_dims, a->H) &&
           put(file, "H_format", H5T_NATIVE_INT32, 0, NULL, &h_format) &&
           put(file, "sensor_xyz", H5T_NATIVE_FLOAT, 1, v_dims, so) &&
           put(file, "sensor_grid_xyz", H5T_NATIVE_FLOAT, 3, g_dims, a->sensor) &&
           put(file, "sensor_grid_normals", H5T_NATIVE_FLOAT, 3, g_dims, a->sensor_n) &&
           put(file, "sensor_grid_format", H5T_NATIVE_INT32, 0, NULL, &grid_format) &&
           put(file, "laser_xyz", H5T_NATIVE_FLOAT, 1, v_dims, lo) &&
           put(file, "laser_grid_xyz", H5T_NATIVE_FLOAT, 3, ld, a->laser) &&
           put(file, "laser_grid_normals", H5T_NATIVE_FLOAT, 3, ld, a->laser_n) &&
           put(file, "laser_grid_format", H5T_NATIVE_INT32, 0, NULL, &grid_format) &&
           put(file, "delta_t", H5T_NATIVE_DOUBLE, 0, NULL, &delta_t) &&
           put(file, "t_start", H5T_NATIVE_DOUBLE, 0, NULL, &t_start) &&
           put_bool(file, "t_accounts_first_and_last_bounces", n->legs) && put_string(file, "scene_info", info);
}

ptpb_status capture_hdf5_write(const struct ptpb_film *f, const struct nlos_camera *n, const char *scene_info,
                               const char *dir)
{
    char path[PATH_MAX], tmp[PATH_MAX + 32];
    if (snprintf(path, sizeof path, "%s/capture.hdf5", dir) >= (int)sizeof path)
        return error_set(PTPB_ERR_IO, "%s/capture.hdf5: path too long", dir);
    struct capture_arrays a = {NULL, NULL, NULL, NULL, NULL};
    if (!fill(f, n, &a)) {
        arrays_free(&a);
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", path);
    }
    /* the writers' exclusive temporary (named so that a killed render's is cleaned);
     * libhdf5 then reopens it by name */
    int fd;
    ptpb_status st = file_temp_create(path, tmp, sizeof tmp, &fd);
    if (st != PTPB_OK) {
        arrays_free(&a);
        return st;
    }
    close(fd);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* errors come back as statuses, not printed */
    hid_t file = H5Fcreate(tmp, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    int ok = file >= 0 && write_file(file, f, n, scene_info, &a);
    if (file >= 0)
        ok = H5Fclose(file) >= 0 && ok;
    arrays_free(&a);
    if (!ok || rename(tmp, path) != 0) {
        remove(tmp);
        return error_set(PTPB_ERR_IO, "%s: cannot write the HDF5 capture (libhdf5 failed or rename failed)", path);
    }
    return PTPB_OK;
}

/* scene_info of src with "sensor": sensor_json added (malloc'ed), or NULL. */
static char *scene_info_with(hid_t src, const char *sensor_json)
{
    hid_t ds = H5Dopen2(src, "scene_info", H5P_DEFAULT);
    if (ds < 0)
        return NULL;
    hid_t t = H5Dget_type(ds);
    size_t n = t >= 0 ? H5Tget_size(t) : 0;
    char *text = n > 0 ? calloc(n + 1, 1) : NULL;
    hid_t mem = H5Tcopy(H5T_C_S1);
    int ok = text && mem >= 0 && H5Tget_class(t) == H5T_STRING && !H5Tis_variable_str(t) && H5Tset_size(mem, n) >= 0 &&
             H5Dread(ds, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, text) >= 0;
    if (mem >= 0)
        H5Tclose(mem);
    if (t >= 0)
        H5Tclose(t);
    H5Dclose(ds);
    cJSON *info = ok ? cJSON_Parse(text) : NULL, *sensor = cJSON_Parse(sensor_json);
    free(text);
    char *out = NULL;
    if (cJSON_IsObject(info) && sensor) {
        cJSON_AddItemToObject(info, "sensor", sensor);
        sensor = NULL;
        out = cJSON_PrintUnformatted(info);
    }
    cJSON_Delete(info);
    cJSON_Delete(sensor);
    return out;
}

/* The number of values of src's H, or 0. */
static size_t h_size(hid_t src)
{
    hid_t ds = H5Dopen2(src, "H", H5P_DEFAULT);
    if (ds < 0)
        return 0;
    hid_t sp = H5Dget_space(ds);
    hssize_t n = sp >= 0 ? H5Sget_simple_extent_npoints(sp) : 0;
    if (sp >= 0)
        H5Sclose(sp);
    H5Dclose(ds);
    return n > 0 ? (size_t)n : 0;
}

/* Every root dataset of src but H and scene_info, then the new H and scene_info. */
static int copy_capture(hid_t src, hid_t dst, const float *h, const char *info)
{
    static const char *const keep[] = {"H_format", "sensor_xyz", "sensor_grid_xyz", "sensor_grid_normals",
                                       "sensor_grid_format", "laser_xyz", "laser_grid_xyz", "laser_grid_normals",
                                       "laser_grid_format", "delta_t", "t_start",
                                       "t_accounts_first_and_last_bounces"};
    for (size_t i = 0; i < sizeof keep / sizeof keep[0]; i++)
        if (H5Lexists(src, keep[i], H5P_DEFAULT) > 0 &&
            H5Ocopy(src, keep[i], dst, keep[i], H5P_DEFAULT, H5P_DEFAULT) < 0)
            return 0;
    hid_t ds = H5Dopen2(src, "H", H5P_DEFAULT);
    hid_t sp = ds >= 0 ? H5Dget_space(ds) : -1;
    hsize_t dims[3];
    int ok = sp >= 0 && H5Sget_simple_extent_ndims(sp) == 3 && H5Sget_simple_extent_dims(sp, dims, NULL) == 3;
    if (sp >= 0)
        H5Sclose(sp);
    if (ds >= 0)
        H5Dclose(ds);
    return ok && put(dst, "H", H5T_NATIVE_FLOAT, 3, dims, h) && put_string(dst, "scene_info", info);
}

ptpb_status ptpb_capture_hdf5_replace_h(const char *src_path, const char *dst_path, const float *h, size_t h_count,
                                        const char *sensor_json)
{
    char tmp[PATH_MAX + 32];
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t src = H5Fopen(src_path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (src < 0)
        return error_set(PTPB_ERR_IO, "%s: cannot open it as HDF5", src_path);
    size_t n = h_size(src);
    char *info = n == h_count ? scene_info_with(src, sensor_json) : NULL;
    if (!info) {
        H5Fclose(src);
        return n != h_count ? error_set(PTPB_ERR_ARGUMENT, "%s: H holds %zu values, not %zu", src_path, n, h_count)
                            : error_set(PTPB_ERR_IO, "%s: no readable scene_info (not a ptpb capture?)", src_path);
    }
    int fd = -1;
    hid_t dst = -1;
    if (file_temp_create(dst_path, tmp, sizeof tmp, &fd) == PTPB_OK) {
        close(fd);
        dst = H5Fcreate(tmp, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    } else {
        ptpb_error_clear();
    }
    int ok = dst >= 0 && copy_capture(src, dst, h, info);
    if (dst >= 0)
        ok = H5Fclose(dst) >= 0 && ok;
    H5Fclose(src);
    free(info);
    if (!ok || rename(tmp, dst_path) != 0) {
        if (fd >= 0)
            remove(tmp);
        return error_set(PTPB_ERR_IO, "%s: cannot write the HDF5 capture", dst_path);
    }
    return PTPB_OK;
}

#else

int capture_hdf5_available(void) { return 0; }

ptpb_status ptpb_capture_hdf5_replace_h(const char *src_path, const char *dst_path, const float *h, size_t h_count,
                                        const char *sensor_json)
{
    return error_set(PTPB_ERR_ARGUMENT, "%s: ptpb was built without HDF5 (install libhdf5-dev and rebuild)", dst_path);
}

ptpb_status capture_hdf5_write(const struct ptpb_film *f, const struct nlos_camera *n, const char *scene_info,
                               const char *dir)
{
    warn("ptpb: built without HDF5 (install libhdf5-dev and rebuild): %s/capture.hdf5 not written", dir);
    return PTPB_OK;
}

#endif

int ptpb_have_hdf5(void) { return capture_hdf5_available(); }
