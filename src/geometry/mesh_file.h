/* mesh_file.h - a mesh file read into memory and checked before assimp parses it.
 *
 * Assimp's PLY reader loops forever on a header cut short and its post-processing reads
 * out of bounds on data cut short or on face indices past the vertices (issue 14), so
 * ptpb reads the file itself (a regular file of at most MESH_FILE_MAX_BYTES), walks
 * every byte the header declares and hands assimp only what passed, from memory. PLY
 * (ascii, binary little or big endian) is recognised by its "ply" magic, OBJ by the
 * extension .obj; other formats are refused. Messages name the path and what is wrong,
 * never the file's content. */
#ifndef PTPB_GEOMETRY_MESH_FILE_H
#define PTPB_GEOMETRY_MESH_FILE_H

#include <stddef.h>

#include "ptpb.h"

#define MESH_FILE_MAX_BYTES ((size_t)1 << 30) /* 1 GiB */

enum mesh_format { MESH_PLY, MESH_OBJ };

struct mesh_file {
    char *data;  /* size bytes and a NUL; owned */
    size_t size;
    enum mesh_format format;
};

/* Read path into m (regular files only, at most MESH_FILE_MAX_BYTES) and check it
 * (mesh_file_check). On failure m->data is NULL and the error names path. */
ptpb_status mesh_file_read(const char *path, struct mesh_file *m);
/* Check data of the given format. PLY: a complete header (magic, format, elements with
 * counts, properties of known types, end_header) and data holding every declared
 * value; finite x, y, z; every vertex index of a face in [0, vertex count). OBJ: finite
 * vertices; every face, line and point index (positive or negative) naming a vertex,
 * texture coordinate or normal defined before it; "mtllib" lines are blanked (no other
 * file is opened). `what` names the data in messages. May modify data (OBJ). */
ptpb_status mesh_file_check(struct mesh_file *m, const char *what);
void mesh_file_fini(struct mesh_file *m);

#endif
