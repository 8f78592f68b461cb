/* loader.h - the scene loader's entry point below the library's API. The public
 * ptpb_scene_load* functions (include/ptpb.h) live in integrators/registry.c, which hands
 * the loader the table of rendering methods: the loader checks "integrator.type"
 * against it, accepts the method's own keys and runs its settings parser once, so that
 * scene/ does not depend on integrators/. */
#ifndef PTPB_SCENE_LOADER_H
#define PTPB_SCENE_LOADER_H

#include <stdio.h>

#include "ptpb.h"

struct ptpb_scene;

/* A method's parser of its own "integrator" keys (integrators/integrator.h). */
typedef ptpb_status (*scene_parse_fn)(const struct ptpb_scene *scene, void **out);

/* The rendering methods a scene may name. */
struct scene_methods {
    /* 1 if name is a method; then *keys (if keys) gets its own NULL-terminated keys (may
     * be NULL) and *parse (if parse) its parser (may be NULL) */
    int (*find)(const char *name, const char *const **keys, scene_parse_fn *parse);
    /* the i-th method's name (for the message about an unknown one); NULL past the end */
    const char *(*name)(int i);
};

/* The scene from the file `path`, or (text not NULL) from text, named `path` in messages
 * and reading relative mesh paths from base_dir ("" = the working directory). */
struct scene_source {
    const char *path, *text, *base_dir;
    int allow_outside;
};

/* Load src with the --set overrides, warnings to warn_stream (NULL: stderr). On success
 * *out owns the scene; on failure *out is NULL and the status says why. */
ptpb_status scene_load(const struct scene_source *src, const char *const *overrides, int n_overrides,
                       FILE *warn_stream, const struct scene_methods *methods, ptpb_scene **out);

#endif
