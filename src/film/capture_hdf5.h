/* capture_hdf5.h - capture.hdf5, the nlos camera's capture in the layout of tal (the NLOS
 * toolkit, tal/io/capture_data.py: NLOSCaptureData), written with the HDF5 C API when
 * ptpb is built with it (PTPB_HAVE_HDF5; CMake finds libhdf5-dev), atomically (a
 * temporary name in the directory, then rename).
 *
 * Root datasets, and only these (tal's reader rejects any other key):
 *   H                                  float32 (T, Sx, Sy): the film summed over RGB
 *   H_format                           int32 1 (T_Sx_Sy)
 *   sensor_xyz, laser_xyz              float32 (3,): sensor_origin, laser_origin
 *   sensor_grid_xyz, sensor_grid_normals  float32 (Sx, Sy, 3)
 *   laser_grid_xyz, laser_grid_normals    confocal: the sensor grid; single: (1, 1, 3)
 *   sensor_grid_format, laser_grid_format int32 2 (X_Y_3)
 *   delta_t, t_start                   float64, metres of optical path (bin width, t_min)
 *   t_accounts_first_and_last_bounces  bool (an HDF5 enum FALSE/TRUE over int8, h5py's bool)
 *   scene_info                         a YAML string (fixed-length) */
#ifndef PTPB_FILM_CAPTURE_HDF5_H
#define PTPB_FILM_CAPTURE_HDF5_H

#include "ptpb.h"

struct ptpb_film;
struct nlos_camera;

/* 1 if this build writes HDF5. */
int capture_hdf5_available(void);
/* DIR/capture.hdf5 from a finished film of the nlos camera n; scene_info: YAML text.
 * Without HDF5: a warning, nothing written, PTPB_OK. PTPB_ERR_IO or PTPB_ERR_MEMORY on
 * failure (the temporary is removed). */
ptpb_status capture_hdf5_write(const struct ptpb_film *f, const struct nlos_camera *n, const char *scene_info,
                               const char *dir);

#endif
