/* output_dir.h - the output directory of a render, opened before the render starts and
 * held until its outputs are written (struct ptpb_output_dir of include/ptpb.h):
 * created (mkdir -p) and checked writable, locked against a second writer, cleaned of
 * the temporaries a killed render left. See output_dir.c for the protocol. */
#ifndef PTPB_FILM_OUTPUT_DIR_H
#define PTPB_FILM_OUTPUT_DIR_H

#include "ptpb.h"

/* The directory as given to ptpb_output_dir_open. */
const char *output_dir_path(const ptpb_output_dir *d);

/* Remove DIR/meta.json: the first step of writing outputs, so that from now until the
 * new meta.json is renamed into place the directory does not claim to hold a complete
 * render. ENOENT is fine. */
ptpb_status output_dir_begin(ptpb_output_dir *d);
/* fsync the directory (and DIR/frames when it exists): the renames are durable. */
ptpb_status output_dir_sync(ptpb_output_dir *d);

/* mkdir of one directory; an existing directory is fine, an existing non-directory an
 * error naming `shown` (PTPB_ERR_IO). */
ptpb_status output_dir_make_one(const char *path, const char *shown);

/* "frame_" + at least four digits + ".exr" or ".png" */
int output_dir_is_frame_name(const char *name);

#endif
