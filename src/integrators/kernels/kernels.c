/* kernels.c - the table of estimator kernels (one line per kernel; kernel.h). */
#include <string.h>

#include "integrators/kernels/kernel.h"

extern const struct estimator_kernel estimator_beam_beam_1d;
extern const struct estimator_kernel estimator_beam_beam_2d;
extern const struct estimator_kernel estimator_point_beam_2d;
extern const struct estimator_kernel estimator_surface_photon_2d;

static const struct estimator_kernel *const table[] = {
    &estimator_beam_beam_1d,
    &estimator_beam_beam_2d,
    &estimator_point_beam_2d,
    &estimator_surface_photon_2d,
    NULL,
};

const struct estimator_kernel *estimator_kernel_find(const char *key)
{
    for (int i = 0; table[i]; i++)
        if (strcmp(table[i]->key, key) == 0)
            return table[i];
    return NULL;
}

const struct estimator_kernel *const *estimator_kernel_list(void) { return table; }
