/* registry.c - the table of integrators (one line per method), and the library's scene
 * entry points (ptpb_scene_load*, include/ptpb.h), which hand the table to the loader
 * (scene/loader.h) so that scene/ need not know integrators/. */
#include <string.h>

#include "core/status.h"
#include "integrators/integrator.h"
#include "scene/loader.h"

extern const struct integrator_desc integrator_transient_path_tracer;
extern const struct integrator_desc integrator_progressive_photon_beams;
extern const struct integrator_desc integrator_ptpt;
extern const struct integrator_desc integrator_photon_beams;
extern const struct integrator_desc integrator_photon_points;
extern const struct integrator_desc integrator_transient_bdpt;

static const struct integrator_desc *const table[] = {
    &integrator_transient_path_tracer,
    &integrator_progressive_photon_beams,
    &integrator_ptpt,
    &integrator_photon_beams,
    &integrator_photon_points,
    &integrator_transient_bdpt,
    NULL,
};

const struct integrator_desc *integrator_find(const char *name)
{
    for (int i = 0; table[i]; i++)
        if (strcmp(table[i]->name, name) == 0)
            return table[i];
    return NULL;
}

const struct integrator_desc *const *integrator_list(void) { return table; }

/* ---------------------------------------------------------------- for the loader */

static int method_find(const char *name, const char *const **keys, scene_parse_fn *parse)
{
    const struct integrator_desc *d = integrator_find(name);
    if (!d)
        return 0;
    if (keys)
        *keys = d->keys;
    if (parse)
        *parse = d->parse;
    return 1;
}

static const char *method_name(int i)
{
    int n = (int)(sizeof table / sizeof *table) - 1; /* less the NULL */
    return i >= 0 && i < n ? table[i]->name : NULL;
}

static const struct scene_methods methods = {method_find, method_name};

ptpb_status ptpb_scene_load(const char *path, const char *const *overrides, int n_overrides,
                            FILE *warn_stream, ptpb_scene **out)
{
    struct scene_source src = {path, NULL, NULL, 0};
    return scene_load(&src, overrides, n_overrides, warn_stream, &methods, out);
}

ptpb_status ptpb_scene_load_with(const char *path, const ptpb_scene_text *text, const ptpb_load_options *opts,
                                 ptpb_scene **out)
{
    ptpb_load_options none;
    if (!opts) {
        ptpb_load_options_default(&none);
        opts = &none;
    }
    if (!path && (!text || !text->text)) {
        if (out)
            *out = NULL;
        return error_set(PTPB_ERR_ARGUMENT, "ptpb_scene_load_with: no path and no text");
    }
    struct scene_source src = {path, NULL, NULL, opts->allow_outside};
    if (!path)
        src = (struct scene_source){text->name ? text->name : "<scene>", text->text, text->base_dir,
                                    opts->allow_outside};
    return scene_load(&src, opts->overrides, opts->n_overrides, opts->warn_stream, &methods, out);
}

ptpb_status ptpb_scene_load_text(const ptpb_scene_text *text, const char *const *overrides, int n_overrides,
                                 FILE *warn_stream, ptpb_scene **out)
{
    if (!text || !text->text) {
        if (out)
            *out = NULL;
        return error_set(PTPB_ERR_ARGUMENT, "ptpb_scene_load_text: no text");
    }
    struct scene_source src = {text->name ? text->name : "<scene>", text->text, text->base_dir, 0};
    return scene_load(&src, overrides, n_overrides, warn_stream, &methods, out);
}
