/* registry.c - the table of integrators (one line per method). */
#include <string.h>

#include "integrators/integrator.h"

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
