/* vdb.h - OpenVDB .vdb density grids for "grid" media, through the only file that
 * includes OpenVDB (media/vdb.cpp; built when CMake finds libopenvdb-dev and the Boost
 * headers, which defines PTPB_HAVE_OPENVDB). A .vdb float grid becomes the same dense
 * lattice as a .vol file (media/grid.h): its voxel centres are the lattice vertices over
 * the active voxels' bounding box grown by one voxel (so the density falls to the
 * background, 0, at the edges, as OpenVDB's trilinear sampler does), trilinear between. */
#ifndef PTPB_MEDIA_VDB_H
#define PTPB_MEDIA_VDB_H

#include <stddef.h>

#include "ptpb.h"

#ifdef __cplusplus
extern "C" {
#endif

struct medium_grid;

/* Read the float grid called `name` from path. Only linear, axis-aligned transforms
 * (scale and translation) and a background of 0 are accepted. On failure returns
 * PTPB_ERR_SCENE with the reason in why (no error is set: the caller names the scene
 * file and the key), *out NULL. The caller owns *out (medium_grid_destroy). Thread safe
 * against other readers. */
ptpb_status medium_grid_load_vdb(const char *path, const char *name, struct medium_grid **out, char *why,
                                 size_t why_size);
/* Write g's lattice as a float grid `name` (vertex (i, j, k) as voxel (i, j, k), zeros
 * inactive), for tests and tools. PTPB_ERR_IO with the reason in why on failure. */
ptpb_status medium_grid_write_vdb(const char *path, const char *name, const struct medium_grid *g, char *why,
                                  size_t why_size);

#ifdef __cplusplus
}
#endif

#endif
