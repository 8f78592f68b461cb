/* scene_path.h - where a file that a scene names (a mesh's "file") is read from.
 *
 * Policy (docs/scene-format.md, "File paths"): a path is relative and resolved against
 * the scene's directory (for a scene given as text: its base_dir, "" = the working
 * directory). Refused unless allow_outside: an absolute path, a path whose ".."
 * segments climb above that directory, and a path that resolves (through symbolic links)
 * outside it. */
#ifndef PTPB_SCENE_SCENE_PATH_H
#define PTPB_SCENE_SCENE_PATH_H

#include <stddef.h>

/* Write the path to open into out (size bytes). Returns NULL, or why the path is refused
 * (a static string for the message). A file that does not exist is not refused here: it
 * fails when opened. */
const char *scene_path_resolve(const char *dir, const char *file, int allow_outside, char *out, size_t size);

#endif
