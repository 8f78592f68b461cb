/* scene_path.c - the path policy for files a scene names (scene_path.h).
 * First a lexical check (absolute? does a ".." segment climb above the start?), then,
 * for a file that exists, realpath() of the file must lie in realpath() of the
 * directory, which also catches a symbolic link that leads out. */
#include "scene/scene_path.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Whether the relative path's ".." segments climb above its start ("a/../../b": yes). */
static int climbs_out(const char *file)
{
    int depth = 0;
    for (const char *p = file; *p;) {
        size_t n = strcspn(p, "/");
        if (n == 2 && p[0] == '.' && p[1] == '.') {
            if (--depth < 0)
                return 1;
        } else if (n > 0 && !(n == 1 && p[0] == '.')) {
            depth++;
        }
        p += n;
        while (*p == '/')
            p++;
    }
    return 0;
}

/* realpath(path) lies in realpath(dir); 1 when the file does not exist (yet). */
static int resolves_inside(const char *dir, const char *path)
{
    char real_dir[PATH_MAX], real_file[PATH_MAX];
    if (!realpath(path, real_file))
        return 1;
    if (!realpath(dir[0] ? dir : ".", real_dir))
        return 0;
    size_t n = strlen(real_dir);
    if (n == 1 && real_dir[0] == '/')
        return 1;
    return strncmp(real_file, real_dir, n) == 0 && real_file[n] == '/';
}

const char *scene_path_resolve(const char *dir, const char *file, int allow_outside, char *out, size_t size)
{
    if (!file[0])
        return "an empty path";
    int absolute = file[0] == '/';
    if (absolute && !allow_outside)
        return "an absolute path (a scene names files relative to its directory; --allow-outside lifts this)";
    if (!absolute && !allow_outside && climbs_out(file))
        return "a path that leaves the scene's directory through \"..\" (--allow-outside lifts this)";
    int n = absolute || !dir[0] ? snprintf(out, size, "%s", file) : snprintf(out, size, "%s/%s", dir, file);
    if (n < 0 || (size_t)n >= size)
        return "a path too long";
    if (!allow_outside && !resolves_inside(dir, out))
        return "a path that resolves (through a symbolic link) outside the scene's directory (--allow-outside "
               "lifts this)";
    return NULL;
}
